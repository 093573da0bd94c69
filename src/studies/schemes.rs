//! Which scheme to build: for one sensor and a total time budget, every
//! scan scheme at its best split of the budget, first order then Monte
//! Carlo at the chosen point.
//!
//! The budget `T` is the whole scan, first reading to last: a stop-and-go
//! scheme of `n` positions dwells `(T − (n − 1)τ)/n` at each (`τ` the
//! transition of the sensor's study, default 10 s); a carousel samples for
//! all of `T`. A scheme's free parameter — the flips of maytagging, the
//! positions of a ring, the turns of a carousel — is chosen to minimise its
//! first estimator's first-order RMS error (σ and systematic error,
//! `√(σ² + b²)`) *averaged over the unknown initial azimuth*: the median
//! over the twelve azimuths 15°, 45°, …, 345° (some schemes' σ depends on
//! `A`: `two_pos_az` grows as `1/|sin A|`, so its mean over `A` is
//! unbounded, while the median is what half of all set-ups beat). Monte
//! Carlo then runs at the requested azimuth only.
//!
//! `two_pos_az` cannot tell `A` from `−A`: the two-position and maytag
//! rows presuppose that a coarse azimuth resolves it, and the Monte Carlo
//! azimuth is in (0°, 180°).
//!
//! Errors drawn independently per reading (`sensor.noise_deg_h`, random
//! indexing, quantisation) are per sample on a carousel and per visit on a
//! maytag sequence, so they average down with the number of samples or
//! flips: a sensor with such errors favours those schemes by that count
//! (the presets have none of them).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::engine::{Cell, Control, KernelChoice};
use crate::estimators::{EstimatorId, Quantity, Undefined};
use crate::model::imperfections::MAX_DENSE_READINGS;
use crate::model::scan::Position;
use crate::model::sensor::Calibration;
use crate::studies::StudyError;
use crate::studies::cost;
use crate::studies::spec::{
    CellPoint, Invalid, MAX_CAROUSEL_SAMPLES, Param, ScanKind, ScanSpec, ScheduleSpec, Study,
};

/// The azimuths a scheme's error is averaged over (median), degrees.
pub const AZIMUTHS_DEG: [f64; 12] = [
    15.0, 45.0, 75.0, 105.0, 135.0, 165.0, 195.0, 225.0, 255.0, 285.0, 315.0, 345.0,
];
/// Shortest dwell a stop-and-go split may give, s.
pub const MIN_DWELL_S: f64 = 1.0;

/// What to compute.
#[derive(Debug, Clone)]
pub struct SchemesRequest {
    /// The sensor, calibration and gimbal errors, seed and trials (one value
    /// per parameter; its scan and dwell are replaced by each scheme's).
    pub study: Study,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Initial azimuth of the Monte Carlo check, degrees.
    pub az_deg: f64,
    /// Total time, s.
    pub budget_s: f64,
    /// A carousel's samples per second (lowered where the budget would
    /// give more than [`MAX_CAROUSEL_SAMPLES`]).
    pub sample_rate_hz: f64,
    /// What the table can do.
    pub table: Table,
    /// Instead of the best accuracy in `budget_s`, the shortest time to
    /// an accuracy (`budget_s` is then unused).
    pub target: Option<Target>,
    /// Choose by the worst azimuth of [`AZIMUTHS_DEG`] rather than the median.
    pub worst_azimuth: bool,
    /// What the cells may take at once, bytes (what the process may still
    /// allocate; `None`: unknown): a target search's answer, set up at
    /// the sensor's rate, is refused beyond it.
    pub memory_bytes: Option<u64>,
}

impl SchemesRequest {
    /// The comparison of `study` at a budget, on a table without limits,
    /// by the median over azimuth.
    pub fn at_budget(
        study: Study,
        lat_deg: f64,
        az_deg: f64,
        budget_s: f64,
        sample_rate_hz: f64,
    ) -> Self {
        Self {
            study,
            lat_deg,
            az_deg,
            budget_s,
            sample_rate_hz,
            table: Table::default(),
            target: None,
            worst_azimuth: false,
            memory_bytes: None,
        }
    }
}

/// The table a scheme runs on (`[table]` of a study file): its limits
/// bound every scheme's search, and where no flat `transition_s` is given
/// they set the time between positions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Table {
    /// The fastest it turns, °/s.
    pub max_rate_deg_s: Option<f64>,
    /// Its largest angular acceleration, °/s².
    pub max_accel_deg_s2: Option<f64>,
    /// Settling after each stop, s, added to every transition.
    pub settle_s: f64,
    /// Whether it turns without end (slip rings).
    pub continuous: bool,
    /// Without slip rings, the farthest it turns either way from its
    /// zero, degrees.
    pub max_angle_deg: Option<f64>,
    /// A flat transition between positions, s (settling included only as
    /// `settle_s` adds to it), where the study gives one
    /// (`[schedule] transition_s`); else derived from the limits, else
    /// the study's default.
    pub transition_s: Option<f64>,
}

impl Default for Table {
    fn default() -> Self {
        Self {
            max_rate_deg_s: None,
            max_accel_deg_s2: None,
            settle_s: 0.0,
            continuous: true,
            max_angle_deg: None,
            transition_s: None,
        }
    }
}

impl Table {
    /// Refuses limits that are not finite and positive (a settle time
    /// below 0), a turn limit on a table with slip rings, and a table
    /// without them and without its turn limit; keys `table.…`.
    pub fn check(&self) -> Result<(), Invalid> {
        let positive = |key: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(Invalid::new(key, x, "must be finite and > 0"))
            }
            _ => Ok(()),
        };
        positive("table.max_rate_deg_s", self.max_rate_deg_s)?;
        positive("table.max_accel_deg_s2", self.max_accel_deg_s2)?;
        positive("table.max_angle_deg", self.max_angle_deg)?;
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0) {
            return Err(Invalid::new(
                "table.settle_s",
                self.settle_s,
                "must be finite and >= 0",
            ));
        }
        match (self.continuous, self.max_angle_deg) {
            (true, Some(m)) => Err(Invalid::new(
                "table.max_angle_deg",
                m,
                "applies only to a table without slip rings (table.continuous = false)",
            )),
            (false, None) => Err(Invalid::new(
                "table.continuous",
                "false",
                "a table without slip rings needs table.max_angle_deg, how far it turns either way",
            )),
            _ => Ok(()),
        }
    }

    /// This table with each limit given replaced (the command line's flags
    /// or the Python keywords over a study file's `[table]`); a
    /// `max_angle_deg` makes it a table without slip rings.
    pub fn with_limits(
        mut self,
        max_rate_deg_s: Option<f64>,
        max_accel_deg_s2: Option<f64>,
        settle_s: Option<f64>,
        max_angle_deg: Option<f64>,
    ) -> Self {
        self.max_rate_deg_s = max_rate_deg_s.or(self.max_rate_deg_s);
        self.max_accel_deg_s2 = max_accel_deg_s2.or(self.max_accel_deg_s2);
        self.settle_s = settle_s.unwrap_or(self.settle_s);
        if let Some(m) = max_angle_deg {
            self.continuous = false;
            self.max_angle_deg = Some(m);
        }
        self
    }

    /// Whether it limits the rate or acceleration of a turn.
    pub fn limits_motion(&self) -> bool {
        self.max_rate_deg_s.is_some() || self.max_accel_deg_s2.is_some()
    }

    /// The shortest turn through `angle_deg` from rest to rest, s: at the
    /// rate limit after a constant acceleration, or accelerating half way
    /// and braking the rest (a triangular profile) where the angle is too
    /// short to reach it; `None` without a rate or acceleration limit.
    pub fn move_s(&self, angle_deg: f64) -> Option<f64> {
        let a = angle_deg.abs();
        Some(match (self.max_rate_deg_s, self.max_accel_deg_s2) {
            (None, None) => return None,
            (Some(w), None) => a / w,
            (None, Some(acc)) => 2.0 * (a / acc).sqrt(),
            (Some(w), Some(acc)) if a >= w * w / acc => a / w + w / acc,
            (Some(_), Some(acc)) => 2.0 * (a / acc).sqrt(),
        })
    }

    /// Where position `p` is on the table, degrees: in (−180°, 180°].
    fn offset_deg(p: &Position) -> f64 {
        let a = p.az_offset_deg().rem_euclid(360.0);
        if a > 180.0 { a - 360.0 } else { a }
    }

    /// The transition between consecutive positions of `positions`
    /// (visited in that order), s: where the table limits motion, the mean
    /// of the turns between them (azimuth and elevation axes moving at
    /// once; a table with slip rings takes the shorter way) — the schedule
    /// has one transition, so the gaps are evened out and the total time
    /// is exact — and never less than a flat one given; else the flat one,
    /// else `default_s`; plus `settle_s`. `Err` where a position lies
    /// beyond a table's `max_angle_deg`.
    fn transition_of(&self, positions: &[Position], default_s: f64) -> Result<f64, String> {
        if let Some(m) = self.max_angle_deg.filter(|_| !self.continuous)
            && let Some(p) = positions
                .iter()
                .find(|p| Self::offset_deg(p).abs() > m + 1e-9)
        {
            return Err(format!(
                "a position at {}° is beyond table.max_angle_deg = {m}°",
                Self::offset_deg(p)
            ));
        }
        let turn = |a: &Position, b: &Position| {
            let d = if self.continuous {
                let d = (b.az_offset_deg() - a.az_offset_deg()).rem_euclid(360.0);
                d.min(360.0 - d)
            } else {
                (Self::offset_deg(b) - Self::offset_deg(a)).abs()
            };
            let e = (b.elev_deg() - a.elev_deg()).abs();
            self.move_s(d)
                .unwrap_or(0.0)
                .max(self.move_s(e).unwrap_or(0.0))
        };
        let gaps = positions.len().saturating_sub(1).max(1) as f64;
        let derived = self.limits_motion().then(|| {
            positions
                .windows(2)
                .map(|w| turn(&w[0], &w[1]))
                .sum::<f64>()
                / gaps
        });
        let flat = match (self.transition_s, derived) {
            (Some(t), Some(d)) => t.max(d),
            (None, Some(d)) => d,
            (Some(t), None) => t,
            (None, None) => default_s,
        };
        Ok(flat + self.settle_s)
    }
}

/// What accuracy to reach, and within how long.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Target {
    /// The RMS error to reach, degrees (median over azimuth, or worst).
    pub deg: f64,
    /// Only this quantity (both without).
    pub quantity: Option<Quantity>,
    /// The longest total time searched, s.
    pub max_budget_s: f64,
}

impl Target {
    /// The quantities it seeks, in report order.
    pub fn quantities(&self) -> Vec<Quantity> {
        match self.quantity {
            Some(q) => vec![q],
            None => vec![Quantity::Azimuth, Quantity::Latitude],
        }
    }
}

/// The (scheme, quantity) pairs a target search answers: the quantity,
/// the scheme's index and the scheme, and its first estimator of the
/// quantity, which chooses its set-up.
fn target_searches(target: &Target) -> Vec<(Quantity, usize, &'static Scheme, EstimatorId)> {
    let mut out = Vec::new();
    for q in target.quantities() {
        for (index, scheme) in SCHEMES.iter().enumerate() {
            if let Some(&chooser) = scheme.estimators.iter().find(|id| id.quantity() == q) {
                out.push((q, index, scheme, chooser));
            }
        }
    }
    out
}

/// How many answers (each with its Monte Carlo) `req` gives at most: a
/// budget's one per scheme, a target search's one per scheme and quantity.
pub fn planned_answers(req: &SchemesRequest) -> usize {
    req.target
        .map_or(SCHEMES.len(), |t| target_searches(&t).len())
}

/// The default longest total time of a target search: one day, s.
pub const DEFAULT_MAX_BUDGET_S: f64 = 86_400.0;

/// The free parameter of a scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Free {
    /// None: the split is fixed.
    None,
    /// The number of 180° flips.
    Flips,
    /// The number of horizontal positions.
    RingPositions,
    /// Whole turns of the table.
    Turns,
}

/// A scheme: a scan kind, its estimators (the first chooses the split) and
/// what is free in it.
#[derive(Debug, Clone, Copy)]
pub struct Scheme {
    /// Its name in the outputs.
    pub name: &'static str,
    /// The scan.
    pub kind: ScanKind,
    /// For rings: with up and down.
    pub vertical: bool,
    /// Its estimators.
    pub estimators: &'static [EstimatorId],
    /// What is chosen.
    pub free: Free,
    /// One line on it.
    pub about: &'static str,
}

/// The schemes compared, in report order.
pub const SCHEMES: [Scheme; 7] = {
    use EstimatorId::*;
    [
        Scheme {
            name: "two_position",
            kind: ScanKind::TwoPosition,
            vertical: false,
            estimators: &[TwoPosAz],
            free: Free::None,
            about: "A, A+180°; known latitude and scale factor",
        },
        Scheme {
            name: "maytag",
            kind: ScanKind::Maytag,
            vertical: false,
            estimators: &[TwoPosAz],
            free: Free::Flips,
            about: "repeated 180° flips; two_pos_az over the means of every visit",
        },
        Scheme {
            name: "paper4",
            kind: ScanKind::Paper4,
            vertical: false,
            estimators: &[Eq7, Eq9],
            free: Free::None,
            about: "the paper's positions 1, 3, 4, 5: eqs. (7) and (9)",
        },
        Scheme {
            name: "paper6",
            kind: ScanKind::Paper,
            vertical: false,
            estimators: &[Eq5, SixLat, LsqAz, LsqLat],
            free: Free::None,
            about: "the paper's six positions",
        },
        Scheme {
            name: "ring",
            kind: ScanKind::Ring,
            vertical: false,
            estimators: &[LsqAz, GlsAz],
            free: Free::RingPositions,
            about: "n horizontal positions (azimuth only)",
        },
        Scheme {
            name: "ring_updown",
            kind: ScanKind::Ring,
            vertical: true,
            estimators: &[LsqAz, LsqLat, GlsAz, GlsLat],
            free: Free::RingPositions,
            about: "n horizontal positions, up and down",
        },
        Scheme {
            name: "carousel",
            kind: ScanKind::Carousel,
            vertical: false,
            estimators: &[CarouselAz, GlsAz],
            free: Free::Turns,
            about: "continuous rotation, whole turns",
        },
    ]
};

/// A carousel's samples per second where none is asked for and the
/// study does not know its sensor's rate.
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 0.5;

/// The samples per second a scheme comparison of `study` takes unless
/// asked for others: its sensor's rate ([`Study::sensor_rate_hz`]: a
/// preset's, a sensor file's, `[sensor] sample_rate_hz`), else
/// [`DEFAULT_SAMPLE_RATE_HZ`].
pub fn default_sample_rate_hz(study: &Study) -> f64 {
    study.sensor_rate_hz().unwrap_or(DEFAULT_SAMPLE_RATE_HZ)
}

/// Ring sizes tried.
const RING_SIZES: [usize; 9] = [3, 4, 5, 6, 8, 10, 12, 16, 24];
/// Carousel turns tried one by one: every whole number from 1 up to this
/// (and below half the samples, so that a step stays under 180°) for a
/// carousel of up to [`TURNS_WORK`]`/64` samples, fewer for longer ones
/// ([`turns_tried_each`]); above them, where the best so far is the last,
/// the search doubles the turns while that improves and then narrows to
/// the best whole number in the bracket ([`turn_search`]).
const TURNS_TRIED_EACH: usize = 64;
/// The fewest turns tried one by one, however long the carousel.
const MIN_TURNS_TRIED_EACH: usize = 8;
/// Samples × turns the one-by-one part of a carousel's search may cost:
/// each number of turns is a set-up of every sample at each of the
/// twelve azimuths, so at 100 Hz for 600 s (6·10⁴ samples) 64 of them
/// were three quarters of a comparison's time. The merit is smooth in
/// the turns (a sum of the noise's spectrum at the turn rate and the sweep's
/// sinc), which the doubling and golden section follow.
const TURNS_WORK: usize = 64 * 4096;

/// How many turns a carousel of `samples` samples tries one by one.
fn turns_tried_each(samples: usize) -> usize {
    (TURNS_WORK / samples.max(1)).clamp(MIN_TURNS_TRIED_EACH, TURNS_TRIED_EACH)
}
/// Most flips tried.
const MAX_FLIPS_TRIED: usize = 63;
/// The most positions of a stop-and-go set-up tried: the largest ring
/// with up and down, or the most flips' sequence.
const MAX_POSITIONS_TRIED: usize = {
    let ring = RING_SIZES[RING_SIZES.len() - 1] + 2;
    if ring > MAX_FLIPS_TRIED + 1 {
        ring
    } else {
        MAX_FLIPS_TRIED + 1
    }
};

/// One value of a scheme's free parameter and its first-order merit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchPoint {
    /// The scheme.
    pub scheme: &'static str,
    /// What was varied.
    pub parameter: Free,
    /// Its value.
    pub value: f64,
    /// Dwell per position, s (none for a carousel).
    pub dwell_s: Option<f64>,
    /// The first estimator's median over azimuth of the expected RMS, degrees.
    pub expected_median_rms_deg: f64,
    /// Its worst over azimuth, degrees.
    pub expected_worst_rms_deg: f64,
}

/// A target search's candidate: a scheme's least merit at one total time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimePoint {
    /// The scheme.
    pub scheme: &'static str,
    /// The estimator that chooses its set-up.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// The whole time, s.
    pub scan_s: f64,
    /// The median over azimuth of the expected RMS at the best set-up, degrees.
    pub expected_median_rms_deg: f64,
    /// Its worst over azimuth, degrees.
    pub expected_worst_rms_deg: f64,
}

/// One source's share of a chosen design's error at the Monte Carlo
/// azimuth, to first order: a random process's σ alone, or a systematic
/// term's error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BudgetBar {
    /// The scheme.
    pub scheme: &'static str,
    /// The estimator.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// The source: a random process by name, a systematic term by its
    /// study key.
    pub source: String,
    /// σ from this source alone, degrees (a random source).
    pub first_order_std_deg: Option<f64>,
    /// The error it causes, degrees, signed (a systematic term).
    pub first_order_systematic_deg: Option<f64>,
}

/// The rows of quantity `q`, best first: by the median (or with `worst`
/// the worst) expected RMS; in a target search (`by_time`), by the time
/// each needs, then that.
pub fn ranked(rows: &[SchemeRow], q: Quantity, worst: bool, by_time: bool) -> Vec<&SchemeRow> {
    let mut rows: Vec<&SchemeRow> = rows.iter().filter(|x| x.quantity == q).collect();
    let merit = |x: &SchemeRow| {
        if worst {
            x.expected_worst_rms_deg
        } else {
            x.expected_median_rms_deg
        }
        .unwrap_or(f64::INFINITY)
    };
    rows.sort_by(|a, b| {
        if by_time {
            a.scan_s
                .total_cmp(&b.scan_s)
                .then(merit(a).total_cmp(&merit(b)))
        } else {
            merit(a).total_cmp(&merit(b))
        }
    });
    rows
}

/// The error budgets of the best row of each quantity ([`ranked`]), from
/// the budgets of every row (`budgets[i]` that of `rows[i]`).
fn chosen_budgets(
    req: &SchemesRequest,
    rows: &[SchemeRow],
    budgets: &[Vec<BudgetBar>],
) -> Vec<BudgetBar> {
    let mut out = Vec::new();
    for q in [Quantity::Azimuth, Quantity::Latitude] {
        if let Some(best) = ranked(rows, q, req.worst_azimuth, req.target.is_some()).first()
            && let Some(i) = rows.iter().position(|x| std::ptr::eq(x, *best))
        {
            out.extend(budgets[i].iter().cloned());
        }
    }
    out
}

/// A scheme that does not reach the target within the longest time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unreached {
    /// The scheme.
    pub scheme: &'static str,
    /// The estimator that chooses its set-up.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// The least merit it reaches on the search's grid, degrees (none
    /// where no set-up has one).
    pub best_rms_deg: Option<f64>,
    /// At what total time, s.
    pub at_s: Option<f64>,
}

/// One scheme at its chosen split and one of its estimators.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SchemeRow {
    /// The scheme.
    pub scheme: &'static str,
    /// The estimator.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// Readings per scan (positions or samples).
    pub readings: usize,
    /// Dwell per position, s (none for a carousel).
    pub dwell_s: Option<f64>,
    /// Transition between positions, s (none for a carousel).
    pub transition_s: Option<f64>,
    /// Maytag flips.
    pub flips: Option<usize>,
    /// Ring positions (horizontal).
    pub ring_positions: Option<usize>,
    /// Carousel turns.
    pub turns: Option<usize>,
    /// Carousel rate, °/s.
    pub rate_deg_s: Option<f64>,
    /// Carousel samples per second.
    pub sample_rate_hz: Option<f64>,
    /// A carousel's spin-up before its first sample at the table's
    /// acceleration limit, s (0 without one).
    pub spin_up_s: Option<f64>,
    /// The whole time, s: dwells and transitions, or a carousel's spin-up
    /// and sampling.
    pub scan_s: f64,
    /// The error on the noise-free readings at the Monte Carlo azimuth
    /// (the exact systematic error), degrees.
    pub noise_free_err_deg: Option<f64>,
    /// The expected RMS there, `√(noise-free error² + first-order σ²)`,
    /// degrees.
    pub expected_rms_deg: Option<f64>,
    /// Median over [`AZIMUTHS_DEG`] of the expected RMS, degrees: what
    /// chooses the split and ranks the schemes.
    pub expected_median_rms_deg: Option<f64>,
    /// The worst over [`AZIMUTHS_DEG`] of the expected RMS, degrees (what
    /// chooses with `--worst-azimuth`).
    pub expected_worst_rms_deg: Option<f64>,
    /// In a target search, whether the merit at the answer, set up at the
    /// sensor's rate, meets the target (`None` without a target).
    pub meets_target: Option<bool>,
    /// First-order σ at the Monte Carlo azimuth, degrees.
    pub first_order_std_deg: Option<f64>,
    /// First-order systematic error there, degrees.
    pub first_order_systematic_deg: Option<f64>,
    /// `√(σ² + systematic²)` there, degrees.
    pub first_order_rms_deg: Option<f64>,
    /// Median over [`AZIMUTHS_DEG`] of the first-order RMS, degrees.
    pub first_order_median_rms_deg: Option<f64>,
    /// Monte Carlo trials.
    pub trials: u64,
    /// Trials where it was undefined.
    pub undefined: u64,
    /// Monte Carlo mean error, degrees.
    pub mc_mean_deg: Option<f64>,
    /// Monte Carlo σ, degrees.
    pub mc_std_deg: Option<f64>,
    /// Its 95 % interval, degrees.
    pub mc_std_lo_deg: Option<f64>,
    /// Its 95 % interval, degrees.
    pub mc_std_hi_deg: Option<f64>,
    /// Monte Carlo RMS error, degrees.
    pub mc_rms_deg: Option<f64>,
    /// Lower end of its 95 % interval ([`crate::num::stats::Moments::rms_ci95`]), degrees.
    pub mc_rms_lo_deg: Option<f64>,
    /// Upper end of it, degrees.
    pub mc_rms_hi_deg: Option<f64>,
    /// Whether `expected_rms_deg` lies in the Monte Carlo RMS's 95 %
    /// interval (`None` without Monte Carlo): `false` flags a row where the
    /// expectation does not describe the scheme.
    pub expected_rms_in_ci: Option<bool>,
}

/// A scheme the comparison leaves out, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeftOut {
    /// The scheme.
    pub scheme: &'static str,
    /// Why it has no row.
    pub reason: String,
}

/// Everything `schemes` writes.
#[derive(Debug, Clone, Serialize)]
pub struct SchemesReport {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Monte Carlo azimuth, degrees.
    pub az_deg: f64,
    /// Total time, s (a target search's longest).
    pub budget_s: f64,
    /// The RMS error a target search seeks, degrees (absent without).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_deg: Option<f64>,
    /// Whether the worst azimuth chooses rather than the median.
    pub worst_azimuth: bool,
    /// The study's transition between positions, s (a table's limits
    /// derive each scheme's own: its rows' `transition_s`).
    pub transition_s: f64,
    /// The table's limits.
    pub table: Table,
    /// The sensor preset, if one.
    pub preset: Option<String>,
    /// The sensor file that gave error terms, and which (absent without).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_file: Option<crate::studies::spec::SensorFileTerms>,
    /// Monte Carlo trials per scheme.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// The azimuths of the median, degrees.
    pub azimuths_deg: Vec<f64>,
    /// Every scheme and estimator at its chosen split, in scheme order.
    pub rows: Vec<SchemeRow>,
    /// The search over each free parameter.
    pub search: Vec<SearchPoint>,
    /// The schemes that have no row, with the reason (absent when every
    /// scheme has its rows).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<LeftOut>,
    /// A target search's schemes that do not reach it.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unreached: Vec<Unreached>,
    /// A target search's candidates: each scheme's least merit against
    /// its total time.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub time_curve: Vec<TimePoint>,
    /// The error budget of the best row of each quantity at the Monte
    /// Carlo azimuth, source by source.
    pub budget: Vec<BudgetBar>,
}

/// A scheme's concrete set-up.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Setup {
    free: Option<usize>,
    positions: usize,
    dwell_s: f64,
    sample_rate_hz: f64,
    /// Between positions, s (a carousel: the study's, unused).
    transition_s: f64,
    /// First reading to last, s.
    span_s: f64,
    /// The whole time: a carousel's spin-up and its span, s.
    total_s: f64,
}

/// A request at one total time: its budget, or a candidate time of a
/// target search, whose carousels may be sampled coarsely.
#[derive(Debug, Clone, Copy)]
struct At<'a> {
    req: &'a SchemesRequest,
    budget_s: f64,
    /// A carousel sampled at [`COARSE_SAMPLES_PER_TURN`] a turn (at least
    /// [`COARSE_MIN_SAMPLES`]) where the sensor's rate gives more: a
    /// target search's candidates, where [`coarse_is_exact`] holds.
    coarse: bool,
}

/// Samples a turn of a target search's candidate carousels. Each sample
/// is the mean rate over its window (the model integrates the sweep), so
/// fewer, longer samples are the same sensor's output averaged in blocks:
/// every noise process that is a rate density (ARW, bias instability,
/// flicker, rate random walk) and every systematic term keep their
/// effect, and the signal loses `1 − sinc(π/32)` = 0.16 % to the longer
/// sweep of each sample. The answer is evaluated at the sensor's own rate.
const COARSE_SAMPLES_PER_TURN: usize = 32;
/// The fewest samples of a coarse candidate carousel.
const COARSE_MIN_SAMPLES: usize = 1024;
/// The relative gain below which a target search's turn search stops
/// doubling the turns: a carousel's merit flattens once the turn rate is
/// far above the noise's correlated part, and a slower table is easier
/// to build.
const COARSE_MIN_GAIN: f64 = 1e-3;

/// Whether a carousel sampled coarsely has the first order of the
/// sensor's own rate (see [`COARSE_SAMPLES_PER_TURN`]): not with noise
/// drawn per reading (`noise_deg_h`, quantisation, random or fixed
/// indexing errors per sample), which a coarser rate would average less.
fn coarse_is_exact(study: &Study) -> bool {
    use crate::model::imperfections::Term;
    let zero = |p: Param| study.values(p).iter().all(|&v| v == 0.0);
    zero(Param::Noise)
        && [Term::Quantization, Term::IndexingNoise, Term::IndexingError]
            .into_iter()
            .all(|t| zero(Param::of_term(t)))
}

/// The study of `scheme` at `setup`, with `estimators` (the scheme's, or
/// its first alone).
fn study_of(at: &At, scheme: &Scheme, s: &Setup, estimators: &[EstimatorId]) -> Study {
    let t = s.span_s;
    let n = s.free.unwrap_or(0);
    let scan = ScanSpec {
        kind: scheme.kind,
        vertical: scheme.vertical,
        positions: Vec::new(),
    };
    let schedule = ScheduleSpec {
        dwell_factors: None,
        order: None,
    };
    let free = |f: Free| if scheme.free == f { n as f64 } else { 0.0 };
    let carousel = |x: f64| {
        if scheme.kind == ScanKind::Carousel {
            x
        } else {
            0.0
        }
    };
    at.req.study.on_setup(
        scan,
        schedule,
        &[
            (Param::Dwell, s.dwell_s),
            (Param::Transition, s.transition_s),
            (Param::RingPositions, free(Free::RingPositions)),
            (Param::Flips, free(Free::Flips)),
            (Param::CarouselRate, 360.0 * free(Free::Turns) / t),
            (Param::SampleRate, carousel(s.sample_rate_hz)),
            (Param::Duration, carousel(t)),
        ],
        estimators,
    )
}

/// The positions of `scheme` with free parameter `free` (stop-and-go).
fn positions_of(at: &At, scheme: &Scheme, free: Option<usize>) -> Result<Vec<Position>, String> {
    let s = Setup {
        free,
        positions: 0,
        dwell_s: 1.0,
        sample_rate_hz: 0.0,
        transition_s: 0.0,
        span_s: 1.0,
        total_s: 1.0,
    };
    let study = study_of(at, scheme, &s, &scheme.estimators[..1]);
    let scan = study.scan(&study.cell(0)).map_err(|e| e.to_string())?;
    Ok(scan.positions().to_vec())
}

/// The set-ups tried for `scheme`, or why the table cannot run it.
fn setups(at: &At, scheme: &Scheme) -> Result<Vec<Setup>, String> {
    let t = at.budget_s;
    let table = &at.req.table;
    let default_tau = at.req.study.values(Param::Transition)[0];
    let stop_and_go = |free: Option<usize>| -> Result<Option<Setup>, String> {
        let pos = positions_of(at, scheme, free)?;
        let positions = pos.len();
        let tau = table.transition_of(&pos, default_tau)?;
        let dwell_s = (t - tau * (positions - 1) as f64) / positions as f64;
        Ok((dwell_s >= MIN_DWELL_S).then_some(Setup {
            free,
            positions,
            dwell_s,
            sample_rate_hz: 0.0,
            transition_s: tau,
            span_s: t,
            total_s: t,
        }))
    };
    let collect = |free: &mut dyn Iterator<Item = Option<usize>>| {
        let mut v = Vec::new();
        for f in free {
            v.extend(stop_and_go(f)?);
        }
        Ok(v)
    };
    match scheme.free {
        Free::None => collect(&mut std::iter::once(None)),
        Free::Flips => collect(&mut (2..=MAX_FLIPS_TRIED).map(Some)),
        Free::RingPositions => collect(&mut RING_SIZES.iter().map(|&n| Some(n))),
        Free::Turns => {
            if !table.continuous {
                return Err(
                    "the table has no slip rings (table.continuous = false): whole turns need them, and a sweep that reverses within ±table.max_angle_deg is not modelled yet"
                        .into(),
                );
            }
            let max_turns = max_turns(at);
            let each = turns_setup(at, 1).map_or(0, |s| turns_tried_each(s.positions));
            Ok((1..=max_turns.min(each))
                .filter_map(|r| turns_setup(at, r))
                .collect())
        }
    }
}

/// The memory a comparison's cells take at once, bytes: its longest scan
/// (the carousel's samples at `budget_s`, or a set-up's positions) in a
/// cell per azimuth built side by side on `threads` threads, each
/// [`BYTES_PER_READING`](crate::studies::spec::BYTES_PER_READING) a
/// reading plus the solves of generalised least squares (ten vectors).
pub fn cell_bytes(req: &SchemesRequest, budget_s: f64, threads: usize) -> u64 {
    bytes_of(samples_in(req, budget_s), threads)
}

/// The memory of a scan of `readings` readings (at least the longest
/// stop-and-go set-up's) in a cell per azimuth on `threads` threads, bytes.
fn bytes_of(readings: usize, threads: usize) -> u64 {
    let side_by_side = threads.clamp(1, AZIMUTHS_DEG.len()) as u64;
    side_by_side
        * readings.max(MAX_POSITIONS_TRIED) as u64
        * (crate::studies::spec::BYTES_PER_READING + 80)
}

/// The memory a carousel of `samples` samples takes in its cells at once
/// on this process's threads ([`cell_bytes`]), bytes.
fn samples_bytes(samples: usize) -> u64 {
    bytes_of(samples, rayon::current_num_threads())
}

/// A carousel's samples over `span_s` at the asked rate, at most
/// [`MAX_CAROUSEL_SAMPLES`].
fn samples_in(req: &SchemesRequest, span_s: f64) -> usize {
    ((span_s * req.sample_rate_hz).floor() as usize).min(MAX_CAROUSEL_SAMPLES)
}

/// The carousel of `turns` turns in `at`'s total time: after spinning up
/// (at the table's acceleration limit) it samples the rest at a constant
/// rate, at the sensor's rate (coarser for a coarse search); `None` where
/// the table cannot (above its rate limit, no time left to spin up) or a
/// step would reach 180° or there are fewer than 3 samples.
fn turns_setup(at: &At, turns: usize) -> Option<Setup> {
    let t = at.budget_s;
    let table = &at.req.table;
    let r = turns as f64;
    // total = span + spin-up, spin-up = (360 r / span) / acceleration.
    let span = match table.max_accel_deg_s2 {
        None => t,
        Some(a) => {
            let disc = t * t - 4.0 * 360.0 * r / a;
            if disc < 0.0 {
                return None;
            }
            0.5 * (t + disc.sqrt())
        }
    };
    let rate = 360.0 * r / span;
    if table
        .max_rate_deg_s
        .is_some_and(|w| rate > w * (1.0 + 1e-12))
    {
        return None;
    }
    let full = samples_in(at.req, span);
    let samples = if at.coarse {
        full.min((COARSE_SAMPLES_PER_TURN * turns).max(COARSE_MIN_SAMPLES))
    } else {
        full
    };
    // 360·r/samples < 180 ⇔ 2r < samples.
    if samples < 3 || 2 * turns >= samples || turns == 0 {
        return None;
    }
    // No candidate beyond the memory its cells take at once.
    if at
        .req
        .memory_bytes
        .is_some_and(|m| samples_bytes(samples) > m)
    {
        return None;
    }
    let fs = samples as f64 / span;
    Some(Setup {
        free: Some(turns),
        positions: samples,
        dwell_s: 1.0 / fs,
        sample_rate_hz: fs,
        transition_s: at.req.study.values(Param::Transition)[0],
        span_s: span,
        total_s: t,
    })
}

/// The most whole turns a carousel may take in `at` ([`turns_setup`] is
/// `Some` for every number up to it and none above: each limit only
/// tightens with the turns).
fn max_turns(at: &At) -> usize {
    let all = samples_in(at.req, at.budget_s);
    let (mut lo, mut hi) = (0, all / 2 + 1);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if turns_setup(at, mid).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The whole numbers of turns beyond the first [`TURNS_TRIED_EACH`] that
/// the search tries, given the `merit` of a number of turns and the
/// merits `tried` so far (each number evaluated once, into `tried`):
/// none unless the best is the last tried; else doubling (capped at
/// `max_turns`) while that gives a new best better by more than the
/// fraction `min_gain`, then a golden-section narrowing over the whole
/// numbers between the best's neighbours, and every number of the last
/// bracket.
fn turn_search(
    max_turns: usize,
    min_gain: f64,
    tried: &mut BTreeMap<usize, f64>,
    mut merit: impl FnMut(usize) -> f64,
) {
    // The first of equal merits, as the one-by-one search keeps.
    let best =
        |t: &BTreeMap<usize, f64>| t.iter().min_by(|a, b| a.1.total_cmp(b.1)).map(|(&r, _)| r);
    let Some(first) = best(tried) else {
        return;
    };
    let last = tried.keys().next_back().copied().unwrap_or(0);
    if first != last || last >= max_turns {
        return;
    }
    let mut eval = |r: usize, t: &mut BTreeMap<usize, f64>| *t.entry(r).or_insert_with(|| merit(r));
    let mut r = last;
    while r < max_turns {
        let next = (2 * r).min(max_turns);
        let before = tried[&r];
        let m = eval(next, tried);
        if best(tried) != Some(next) || m > before * (1.0 - min_gain) {
            break;
        }
        r = next;
    }
    let rb = best(tried).expect("a merit");
    let mut lo = tried.range(..rb).next_back().map_or(rb, |(&k, _)| k);
    let mut hi = tried.range(rb + 1..).next().map_or(rb, |(&k, _)| k);
    while hi - lo > 3 {
        let d = ((hi - lo) as f64 * 0.381_966).round().max(1.0) as usize;
        let (a, b) = (lo + d, hi - d);
        if a >= b {
            break;
        }
        if eval(a, tried) <= eval(b, tried) {
            hi = b;
        } else {
            lo = a;
        }
    }
    for r in lo..=hi {
        eval(r, tried);
    }
}

/// Each set-up of `tried` (the [`setups`] of `scheme`) with its `merit`,
/// and for a carousel the turns [`turn_search`] goes on to, in order of
/// the turns: what [`run`] chooses from and [`estimate`] times.
fn evaluate_setups(
    at: &At,
    scheme: &Scheme,
    tried: &[Setup],
    mut merit: impl FnMut(&Setup) -> f64,
) -> Vec<(Setup, f64)> {
    let evaluated: Vec<(Setup, f64)> = tried.iter().map(|s| (*s, merit(s))).collect();
    if scheme.free != Free::Turns {
        return evaluated;
    }
    let mut by_turns: BTreeMap<usize, f64> = evaluated
        .iter()
        .filter_map(|(s, m)| Some((s.free?, *m)))
        .collect();
    let min_gain = if at.coarse { COARSE_MIN_GAIN } else { 0.0 };
    turn_search(max_turns(at), min_gain, &mut by_turns, |r| {
        turns_setup(at, r).map_or(f64::INFINITY, |s| merit(&s))
    });
    by_turns
        .into_iter()
        .filter_map(|(r, m)| Some((turns_setup(at, r)?, m)))
        .collect()
}

/// A cell of `study` at `(lat, az)` and the calibrations of its systematic error.
fn cell_at(
    study: &Study,
    lat_deg: f64,
    az_deg: f64,
    index: u64,
) -> Result<(Cell, Calibration, Calibration), Invalid> {
    cell_like(study, lat_deg, az_deg, index, None)
}

/// [`cell_at`], sharing the estimators of `like` (a cell of the same
/// study at another azimuth) where they can be ([`Cell::at_azimuth`]):
/// the twelve azimuths of a median need one least-squares map, not twelve.
fn cell_like(
    study: &Study,
    lat_deg: f64,
    az_deg: f64,
    index: u64,
    like: Option<&Cell>,
) -> Result<(Cell, Calibration, Calibration), Invalid> {
    let mut c: CellPoint = study.cell(0);
    (c.lat_deg, c.az_deg) = (lat_deg, az_deg);
    let (spec, ins, cal, lat) = study.model(&c)?;
    let model = study.reading_model(&c, &ins, &spec, lat)?;
    let shared = like.and_then(|l| l.at_azimuth(az_deg, model.clone(), cal));
    let cell = match shared {
        Some(cell) => cell,
        None => Cell::new(index, &ins, lat, az_deg, model, cal, study.estimators())
            .map_err(|e| Invalid::new("estimators", "", e.to_string()))?,
    };
    Ok((cell, Calibration::perfect(&spec.sensor, lat, az_deg), cal))
}

/// First-order `(σ, systematic, rms)` of estimator `j`, radians.
fn first_order(
    cell: &Cell,
    j: usize,
    truth: &Calibration,
    cal: &Calibration,
) -> (Option<f64>, Option<f64>, Option<f64>) {
    let sd = cell.first_order_std(j);
    let sys = cell.first_order_systematic(j, truth, cal);
    let rms = sd.map(|s| (s * s + sys.unwrap_or(0.0).powi(2)).sqrt());
    (sd, sys, rms)
}

/// The error on the noise-free readings of each estimator of `cell` at
/// azimuth `az_deg`, radians. An estimator that cannot tell `A` from `−A`
/// ([`EstimatorId::sign_ambiguous`]) is taken with the sign resolved, as
/// its schemes presuppose: at `A ∈ (180°, 360°)` it returns about `−A`, and
/// its error is that of the mirrored estimate.
fn noise_free(cell: &Cell, ids: &[EstimatorId], az_deg: f64) -> Vec<Result<f64, Undefined>> {
    let mirrored = az_deg.to_radians().sin() < 0.0;
    cell.noise_free_errors()
        .into_iter()
        .zip(ids)
        .map(|(e0, id)| {
            e0.map(|e| {
                if id.sign_ambiguous() && mirrored {
                    // Estimate −A + δ, error e = −2A + δ (mod 2π): the
                    // mirrored estimate A − δ errs by −δ.
                    let d = e + 2.0 * az_deg.to_radians();
                    -(d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round())
                } else {
                    e
                }
            })
        })
        .collect()
}

/// The expected RMS of each estimator of `cell` at `az_deg`, radians:
/// `√(e₀² + σ²)`, `e₀` its exact error on the noise-free readings
/// ([`noise_free`]) and `σ` its first-order σ (`None` where either is
/// undefined). Unlike the first-order RMS, whose systematic part is
/// linearised, it stays right where the systematic errors are large.
fn expected_rms(cell: &Cell, ids: &[EstimatorId], az_deg: f64) -> Vec<Option<f64>> {
    noise_free(cell, ids, az_deg)
        .into_iter()
        .enumerate()
        .map(|(j, e0)| Some(e0.ok()?.hypot(cell.first_order_std(j)?)))
        .collect()
}

/// Each estimator's errors over [`AZIMUTHS_DEG`], radians (`None` where
/// undefined at any of them).
#[derive(Debug, Clone)]
struct OverAzimuth {
    /// The median of the first-order RMS (only where asked for: its
    /// systematic part costs the cell its sensitivities, a vector-dual
    /// pass over every reading).
    first_order_median: Vec<Option<f64>>,
    /// The median of the expected RMS.
    expected_median: Vec<Option<f64>>,
    /// The largest expected RMS.
    expected_worst: Vec<Option<f64>>,
}

impl OverAzimuth {
    /// What chooses: the median, or with `worst` the worst, expected RMS.
    fn merit(&self, worst: bool) -> &[Option<f64>] {
        if worst {
            &self.expected_worst
        } else {
            &self.expected_median
        }
    }
}

/// Each estimator's errors over [`AZIMUTHS_DEG`] ([`OverAzimuth`]), the
/// first-order RMS's median with `linear`.
fn medians(study: &Study, lat_deg: f64, linear: bool) -> Result<OverAzimuth, Invalid> {
    use rayon::prelude::*;
    let ne = study.estimators().len();
    let (mut lin, mut exp) = (vec![Vec::new(); ne], vec![Vec::new(); ne]);
    // The azimuths' cells side by side (a long carousel's set-up is most
    // of a scheme search), gathered in azimuth order; the first one's
    // estimators serve the others.
    let first = cell_at(study, lat_deg, AZIMUTHS_DEG[0], 0)?;
    let per_az = AZIMUTHS_DEG
        .par_iter()
        .enumerate()
        .map(|(i, &az)| {
            let (cell, truth, cal) = if i == 0 {
                first.clone()
            } else {
                cell_like(study, lat_deg, az, 0, Some(&first.0))?
            };
            let e = expected_rms(&cell, study.estimators(), az);
            let l: Vec<Option<f64>> = (0..ne)
                .map(|j| {
                    linear
                        .then(|| first_order(&cell, j, &truth, &cal).2)
                        .flatten()
                })
                .collect();
            Ok((l, e))
        })
        .collect::<Vec<Result<_, Invalid>>>();
    for r in per_az {
        let (l, e) = r?;
        for j in 0..ne {
            lin[j].push(l[j]);
            exp[j].push(e[j]);
        }
    }
    let sorted = |col: &Vec<Option<f64>>| {
        let mut x: Vec<f64> = col.iter().copied().collect::<Option<_>>()?;
        x.sort_by(f64::total_cmp);
        Some(x)
    };
    let median = |col: &Vec<Option<f64>>| {
        let x = sorted(col)?;
        let m = x.len() / 2;
        Some(0.5 * (x[m - 1] + x[m]))
    };
    let worst = |col: &Vec<Option<f64>>| sorted(col)?.last().copied();
    Ok(OverAzimuth {
        first_order_median: lin.iter().map(median).collect(),
        expected_median: exp.iter().map(median).collect(),
        expected_worst: exp.iter().map(worst).collect(),
    })
}

/// Why no set-up of `scheme` (`tried`, not empty) has a median expected
/// RMS: its estimator `id` is undefined, or has no first order, at some
/// azimuth of [`AZIMUTHS_DEG`] in each of them (said for the first).
fn why_undefined(at: &At, scheme: &Scheme, id: EstimatorId, tried: &[Setup]) -> String {
    let study = study_of(at, scheme, &tried[0], &[id]);
    for az in AZIMUTHS_DEG {
        let why = match cell_at(&study, at.req.lat_deg, az, 0) {
            Err(e) => format!("it cannot be set up at A = {az}°: {e}"),
            Ok((cell, _, _)) => match cell.first_order_std_or_why(0) {
                Err(u) => format!("{} has no first order at A = {az}° ({u})", id.name()),
                Ok(_) => match &noise_free(&cell, &[id], az)[0] {
                    Err(u) => format!(
                        "{} is undefined on the noise-free readings at A = {az}° ({u})",
                        id.name()
                    ),
                    Ok(_) => continue,
                },
            },
        };
        let hint = if why.contains(&Undefined::OutOfDomain.to_string()) {
            ": the sensor's systematic errors put the noise-free reading outside what its formula admits"
        } else {
            ""
        };
        return format!(
            "{why}{hint}, so its median over azimuth, which chooses the split, is undefined at every split tried"
        );
    }
    format!(
        "{}'s median expected RMS is undefined at every split tried",
        id.name()
    )
}

/// One scheme's search at one total time.
struct Choice {
    /// Every set-up tried, with its median and worst expected RMS over
    /// azimuth (radians, infinite where undefined), in the order tried.
    evaluated: Vec<(Setup, f64, f64)>,
    /// The chosen set-up and its merit, if any set-up has one.
    best: Option<(Setup, f64)>,
    /// Why there is none: no set-up fits (`None`), or every one's merit is
    /// undefined (the reason).
    undefined: Option<String>,
}

/// The search of `scheme` at `at`, chosen by estimator `chooser`'s least
/// median (or worst, [`SchemesRequest::worst_azimuth`]) expected RMS; a
/// set-up it cannot read (a degenerate one) is not chosen. `Err` where the
/// table cannot run the scheme.
fn choose(at: &At, scheme: &Scheme, chooser: EstimatorId) -> Result<Choice, String> {
    let tried = setups(at, scheme)?;
    let worst = at.req.worst_azimuth;
    let mut both = Vec::new();
    let merit = |s: &Setup| {
        let study = study_of(at, scheme, s, &[chooser]);
        let v = medians(&study, at.req.lat_deg, false).ok();
        let pick = |x: Option<&OverAzimuth>, w: bool| {
            x.and_then(|v| v.merit(w)[0]).unwrap_or(f64::INFINITY)
        };
        let (med, wst) = (pick(v.as_ref(), false), pick(v.as_ref(), true));
        both.push((s.free, med, wst));
        if worst { wst } else { med }
    };
    let evaluated = evaluate_setups(at, scheme, &tried, merit);
    let of = |s: &Setup| {
        both.iter()
            .find(|b| b.0 == s.free)
            .map_or((f64::INFINITY, f64::INFINITY), |b| (b.1, b.2))
    };
    let mut best: Option<(Setup, f64)> = None;
    let mut all = Vec::new();
    for &(s, m) in &evaluated {
        let (med, wst) = of(&s);
        all.push((s, med, wst));
        if m.is_finite() && best.is_none_or(|(_, b)| m < b) {
            best = Some((s, m));
        }
    }
    let undefined =
        (best.is_none() && !tried.is_empty()).then(|| why_undefined(at, scheme, chooser, &tried));
    Ok(Choice {
        evaluated: all,
        best,
        undefined,
    })
}

/// Why `scheme` has no set-up at `at` where none fits.
fn none_fits(at: &At, scheme: &Scheme) -> String {
    if scheme.kind == ScanKind::Carousel {
        let samples = samples_in(at.req, at.budget_s);
        let memory = match at.req.memory_bytes {
            Some(m) if samples_bytes(samples) > m => format!(
                " within the memory the process may use ({samples} samples take about {:.1} GB at once, {:.1} GB are left)",
                samples_bytes(samples) as f64 / 1e9,
                m as f64 / 1e9
            ),
            _ => String::new(),
        };
        format!(
            "{} s gives no carousel of 3 samples at {} Hz{}{memory}",
            at.budget_s,
            at.req.sample_rate_hz,
            if at.req.table.limits_motion() {
                " within the table's limits"
            } else {
                ""
            }
        )
    } else {
        format!(
            "{} s leaves no dwell of {MIN_DWELL_S} s per position",
            at.budget_s
        )
    }
}

/// The rows of `scheme` at set-up `s` for `ids` (index `index` keys its
/// Monte Carlo streams), each row's error budget, and the estimators it
/// leaves out with why: above
/// the dense cap an estimator that needs every reading or the dense
/// covariance (gls_* over correlated readings).
fn rows_at(
    at: &At,
    scheme: &Scheme,
    index: u64,
    s: &Setup,
    ids: &[EstimatorId],
    ctl: &Control,
) -> Result<RowsAt, StudyError> {
    let req = at.req;
    let mut left_out = Vec::new();
    let mut estimators = Vec::new();
    for &id in ids {
        let one = study_of(at, scheme, s, &[id]);
        let dense = s.positions > MAX_DENSE_READINGS && one.first_non_white().is_some();
        match one.reduced_only(s.positions).err().filter(|_| dense) {
            Some(e) => {
                left_out.push(LeftOut {
                    scheme: scheme.name,
                    reason: format!("{id} at {} readings: {}", s.positions, e.allowed),
                });
            }
            _ => estimators.push(id),
        }
    }
    let study = study_of(at, scheme, s, &estimators);
    let over = medians(&study, req.lat_deg, true)?;
    let (cell, truth, cal) = cell_at(&study, req.lat_deg, req.az_deg, index)?;
    let expected = expected_rms(&cell, study.estimators(), req.az_deg);
    let noise_free = noise_free(&cell, study.estimators(), req.az_deg);
    let mc = if study.trials() > 0 {
        Some(cell.run(study.seed(), study.trials(), KernelChoice::Auto, ctl)?)
    } else {
        None
    };
    let carousel = scheme.kind == ScanKind::Carousel;
    let scan_s = if carousel {
        s.total_s
    } else {
        s.dwell_s * s.positions as f64 + s.transition_s * (s.positions - 1) as f64
    };
    let rate = study.values(Param::CarouselRate)[0];
    let merit = over.merit(req.worst_azimuth);
    let mut rows = Vec::new();
    let mut budgets = Vec::new();
    for (j, &id) in study.estimators().iter().enumerate() {
        let bar = |source: String, sd: Option<f64>, sys: Option<f64>| BudgetBar {
            scheme: scheme.name,
            estimator: id,
            quantity: id.quantity(),
            source,
            first_order_std_deg: sd.map(f64::to_degrees),
            first_order_systematic_deg: sys.map(f64::to_degrees),
        };
        let mut b: Vec<BudgetBar> = cell
            .noise_budget(j)
            .unwrap_or_default()
            .into_iter()
            .map(|(source, sd)| bar(source, Some(sd), None))
            .collect();
        b.extend(
            cell.sensitivities(j)
                .unwrap_or_default()
                .into_iter()
                .filter(|t| t.3 != 0.0)
                .map(|(key, _, _, c)| bar(key, None, Some(c))),
        );
        budgets.push(b);
        let (sd, sys, rms) = first_order(&cell, j, &truth, &cal);
        let st = mc.as_ref().map(|r| &r.estimators[j]);
        let m = st.map(|s| s.moments);
        let deg = |x: Option<f64>| x.map(f64::to_degrees);
        let ci = m.and_then(|m| m.std_ci95());
        let rms_ci = m.and_then(|m| m.rms_ci95());
        rows.push(SchemeRow {
            scheme: scheme.name,
            estimator: id,
            quantity: id.quantity(),
            readings: s.positions,
            dwell_s: (!carousel).then_some(s.dwell_s),
            transition_s: (!carousel).then_some(s.transition_s),
            flips: s.free.filter(|_| scheme.free == Free::Flips),
            ring_positions: s.free.filter(|_| scheme.free == Free::RingPositions),
            turns: s.free.filter(|_| scheme.free == Free::Turns),
            rate_deg_s: carousel.then_some(rate),
            sample_rate_hz: carousel.then_some(s.sample_rate_hz),
            spin_up_s: carousel.then_some(s.total_s - s.span_s),
            scan_s,
            noise_free_err_deg: deg(noise_free[j].ok()),
            expected_rms_deg: deg(expected[j]),
            expected_median_rms_deg: deg(over.expected_median[j]),
            expected_worst_rms_deg: deg(over.expected_worst[j]),
            meets_target: req
                .target
                .map(|t| merit[j].is_some_and(|m| m.to_degrees() <= t.deg)),
            first_order_std_deg: deg(sd),
            first_order_systematic_deg: deg(sys),
            first_order_rms_deg: deg(rms),
            first_order_median_rms_deg: deg(over.first_order_median[j]),
            trials: st.map_or(0, |s| s.trials),
            undefined: st.map_or(0, |s| s.undefined),
            mc_mean_deg: deg(m.filter(|m| m.n > 0).map(|m| m.mean)),
            mc_std_deg: deg(m.and_then(|m| m.std())),
            mc_std_lo_deg: deg(ci.map(|c| c.0)),
            mc_std_hi_deg: deg(ci.map(|c| c.1)),
            mc_rms_deg: deg(m.and_then(|m| m.rms())),
            mc_rms_lo_deg: deg(rms_ci.map(|c| c.0)),
            mc_rms_hi_deg: deg(rms_ci.map(|c| c.1)),
            expected_rms_in_ci: rms_ci
                .zip(expected[j])
                .map(|((lo, hi), e)| lo <= e && e <= hi),
        });
    }
    Ok(RowsAt {
        rows,
        budgets,
        left_out,
    })
}

/// What [`rows_at`] gives: rows, each one's error budget, and what it leaves out.
struct RowsAt {
    rows: Vec<SchemeRow>,
    budgets: Vec<Vec<BudgetBar>>,
    left_out: Vec<LeftOut>,
}

/// What [`run`] of `req` will take on this machine. The search is timed
/// at one azimuth of the twelve (every set-up of every scheme built and its
/// expected RMS taken there) and counted twelve times; the set-up that is
/// best at that azimuth stands for the chosen one, whose medians, cell and
/// Monte Carlo are timed (the Monte Carlo by [`cost::probe`]). A target
/// search is followed so at one azimuth (its grid up to the first time
/// that meets the target there, its bisection counted at that time, the
/// answer set up at the sensor's rate): an estimate, since the median
/// over azimuth may stop the run's walk up the grid earlier or later.
pub fn estimate(req: &SchemesRequest, ctl: &Control) -> Result<cost::Estimate, StudyError> {
    check(req)?;
    let az = AZIMUTHS_DEG[0];
    let n_az = AZIMUTHS_DEG.len() as f64;
    let mut seconds = 0.0;
    let mut tried_n = 0;
    // One scheme's search at `at` by `chooser`, its merit at `az` alone:
    // the time it took (counted for every azimuth) and its best set-up.
    let mut search_at = |at: &At, scheme: &Scheme, chooser: EstimatorId| {
        let mut spent = 0.0;
        let merit_at_az = |s: &Setup| {
            tried_n += 1;
            let study = study_of(at, scheme, s, &[chooser]);
            let t0 = std::time::Instant::now();
            let e = cell_at(&study, req.lat_deg, az, 0)
                .ok()
                .and_then(|(c, _, _)| expected_rms(&c, study.estimators(), az)[0]);
            spent += n_az * t0.elapsed().as_secs_f64();
            e.unwrap_or(f64::INFINITY)
        };
        let tried = setups(at, scheme).unwrap_or_default();
        let mut best: Option<(Setup, f64)> = None;
        for (s, e) in evaluate_setups(at, scheme, &tried, merit_at_az) {
            if e.is_finite() && best.is_none_or(|b| e < b.1) {
                best = Some((s, e));
            }
        }
        (spent, best)
    };
    // The answer's cells and Monte Carlo.
    let answer = |at: &At, scheme: &Scheme, index: usize, s: &Setup, ids: &[EstimatorId]| {
        let study = study_of(at, scheme, s, ids);
        let t0 = std::time::Instant::now();
        let (cell, _, _) = cell_at(&study, req.lat_deg, req.az_deg, index as u64)?;
        let mut t = (n_az + 1.0) * t0.elapsed().as_secs_f64();
        if study.trials() > 0 {
            t += cost::probe(&cell, study.seed(), study.trials(), ctl)?.seconds(1, study.trials());
        }
        Ok::<f64, StudyError>(t)
    };
    let Some(target) = req.target else {
        let at = At {
            req,
            budget_s: req.budget_s,
            coarse: false,
        };
        for (index, scheme) in SCHEMES.iter().enumerate() {
            let (spent, best) = search_at(&at, scheme, scheme.estimators[0]);
            seconds += spent;
            if let Some((s, _)) = best {
                seconds += answer(&at, scheme, index, &s, scheme.estimators)?;
            }
        }
        return Ok(cost::Estimate {
            what: format!(
                "schemes: {tried_n} set-ups at {} azimuths, Monte Carlo of {} trials for each of {} schemes",
                AZIMUTHS_DEG.len(),
                req.study.trials(),
                SCHEMES.len()
            ),
            seconds,
        });
    };
    let coarse = coarse_is_exact(&req.study);
    let x = target.deg.to_radians();
    let searches = target_searches(&target);
    for &(q, index, scheme, chooser) in &searches {
        for t in target_grid(target.max_budget_s) {
            let at = At {
                req,
                budget_s: t,
                coarse,
            };
            let (spent, best) = search_at(&at, scheme, chooser);
            seconds += spent;
            let Some((s, _)) = best.filter(|b| b.1 <= x) else {
                continue;
            };
            seconds += BISECTION_STEPS as f64 * spent;
            let full = At {
                req,
                budget_s: t,
                coarse: false,
            };
            let s = match s.free.filter(|_| scheme.free == Free::Turns) {
                Some(r) => turns_setup(&full, r),
                None => Some(s),
            };
            if let Some(s) = s {
                let ids = answer_estimators(scheme, q, s.positions, &mut Vec::new());
                seconds += answer(&full, scheme, index, &s, &ids)?;
            }
            break;
        }
    }
    Ok(cost::Estimate {
        what: format!(
            "schemes --target-deg {}: {} searches up to {} s followed at one azimuth of {} ({tried_n} set-ups, the grid up to the first time that meets it there, {BISECTION_STEPS} bisection steps), Monte Carlo of {} trials at each answer",
            target.deg,
            searches.len(),
            target.max_budget_s,
            AZIMUTHS_DEG.len(),
            req.study.trials(),
        ),
        seconds,
    })
}

/// Refuses what [`run`] cannot compare: a budget, sampling rate, target
/// or table limit that is not finite and positive, a latitude out of
/// range, an azimuth that `two_pos_az` cannot tell from its mirror,
/// several sensors.
fn check(req: &SchemesRequest) -> Result<(), StudyError> {
    let budget = req.budget_s;
    let positive_time = |key: &str, t: f64| {
        if t.is_finite() && t > 0.0 && t <= 1e7 {
            Ok(())
        } else {
            Err(Invalid::new(
                key,
                t,
                "must be finite, > 0 and at most 10⁷ s",
            ))
        }
    };
    match req.target {
        None => positive_time("budget_s", budget)?,
        Some(t) => {
            if !(t.deg.is_finite() && t.deg > 0.0) {
                return Err(Invalid::new("target_deg", t.deg, "must be finite and > 0").into());
            }
            positive_time("max_budget_s", t.max_budget_s)?;
        }
    }
    req.table.check()?;
    if !(req.sample_rate_hz.is_finite() && req.sample_rate_hz > 0.0) {
        return Err(Invalid::new(
            "sample_rate_hz",
            req.sample_rate_hz,
            "must be finite and > 0",
        )
        .into());
    }
    req.study.location("lat_deg", req.lat_deg)?;
    if !(req.az_deg > 0.0 && req.az_deg < 180.0) {
        return Err(Invalid::new(
            "az_deg",
            req.az_deg,
            "must be in (0, 180): two_pos_az (two_position, maytag) cannot tell A from -A, so its Monte Carlo check needs A there (the ranking covers every azimuth by its median)",
        )
        .into());
    }
    if !req.study.others().is_empty() {
        return Err(Invalid::new(
            "sensors",
            format!("{} tables", req.study.others().len()),
            "schemes compares one-sensor schemes: remove [[sensors]]",
        )
        .into());
    }
    Ok(())
}

/// The error when no scheme has a row: the table's limit that leaves
/// every scheme out where one is set, else the budget, else (a defined
/// first order nowhere) the latitude; `key` names the time asked for.
fn nothing_fits(
    req: &SchemesRequest,
    key: &str,
    t: f64,
    left_out: &[LeftOut],
    undefined: &[String],
) -> StudyError {
    let reasons = left_out
        .iter()
        .map(|l| format!("{}: {}", l.scheme, l.reason))
        .collect::<Vec<_>>()
        .join("; ");
    if let Some(first) = undefined.first() {
        return Invalid::new(
            "lat_deg",
            req.lat_deg,
            format!("no scheme that fits the time has a defined first order here ({first})"),
        )
        .into();
    }
    // The table's limit that leaves every scheme out: the first whose
    // removal lets a scheme fit.
    let table = req.table;
    let fits_with = |relaxed_table: Table| {
        let relaxed = SchemesRequest {
            table: relaxed_table,
            ..req.clone()
        };
        let at = At {
            req: &relaxed,
            budget_s: t,
            coarse: false,
        };
        SCHEMES
            .iter()
            .any(|sc| setups(&at, sc).is_ok_and(|v| !v.is_empty()))
    };
    let candidates: [(&str, Option<f64>, Table); 4] = [
        (
            "table.settle_s",
            (table.settle_s > 0.0).then_some(table.settle_s),
            Table {
                settle_s: 0.0,
                ..table
            },
        ),
        (
            "table.max_rate_deg_s",
            table.max_rate_deg_s,
            Table {
                max_rate_deg_s: None,
                ..table
            },
        ),
        (
            "table.max_accel_deg_s2",
            table.max_accel_deg_s2,
            Table {
                max_accel_deg_s2: None,
                ..table
            },
        ),
        (
            "table.max_angle_deg",
            table.max_angle_deg.filter(|_| !table.continuous),
            Table {
                continuous: true,
                max_angle_deg: None,
                ..table
            },
        ),
    ];
    let limit = candidates
        .into_iter()
        .filter_map(|(k, v, relaxed)| Some((k, v?, relaxed)))
        .find(|(_, _, relaxed)| fits_with(*relaxed))
        .map(|(k, v, _)| (k, v));
    match limit {
        Some((k, v)) => Invalid::new(
            k,
            v,
            format!("with the table's limits no scheme fits {t} s ({reasons})"),
        )
        .into(),
        None => Invalid::new(
            key,
            t,
            format!(
                "leaves no scheme a dwell of {MIN_DWELL_S} s per position, or a carousel 3 samples at the sampling rate {} Hz{}",
                req.sample_rate_hz,
                if reasons.is_empty() {
                    String::new()
                } else {
                    format!(" ({reasons})")
                }
            ),
        )
        .into(),
    }
}

/// Runs the comparison: at the budget, or to the target.
pub fn run(req: &SchemesRequest, ctl: &Control) -> Result<SchemesReport, StudyError> {
    check(req)?;
    if let Some(t) = req.target {
        return run_target(req, &t, ctl);
    }
    let budget = req.budget_s;
    let at = At {
        req,
        budget_s: budget,
        coarse: false,
    };
    let mut rows = Vec::new();
    let mut budgets = Vec::new();
    let mut search = Vec::new();
    let mut left_out = Vec::new();
    let mut undefined = Vec::new();
    for (index, scheme) in SCHEMES.iter().enumerate() {
        ctl.doing(|| format!("{}: its split of {budget} s", scheme.name));
        // The split: the least merit of the first estimator.
        let choice = match choose(&at, scheme, scheme.estimators[0]) {
            Ok(c) => c,
            Err(reason) => {
                left_out.push(LeftOut {
                    scheme: scheme.name,
                    reason,
                });
                continue;
            }
        };
        for &(s, med, worst) in &choice.evaluated {
            if let Some(v) = s.free {
                search.push(SearchPoint {
                    scheme: scheme.name,
                    parameter: scheme.free,
                    value: v as f64,
                    dwell_s: (scheme.kind != ScanKind::Carousel).then_some(s.dwell_s),
                    expected_median_rms_deg: med.to_degrees(),
                    expected_worst_rms_deg: worst.to_degrees(),
                });
            }
        }
        let Some((s, _)) = choice.best else {
            let reason = match choice.undefined {
                Some(why) => {
                    undefined.push(format!("{}: {why}", scheme.name));
                    why
                }
                None => none_fits(&at, scheme),
            };
            left_out.push(LeftOut {
                scheme: scheme.name,
                reason,
            });
            continue;
        };
        let r = rows_at(&at, scheme, index as u64, &s, scheme.estimators, ctl)?;
        rows.extend(r.rows);
        budgets.extend(r.budgets);
        left_out.extend(r.left_out);
    }
    if rows.is_empty() {
        return Err(nothing_fits(req, "budget_s", budget, &left_out, &undefined));
    }
    let bars = chosen_budgets(req, &rows, &budgets);
    Ok(report(
        req,
        budget,
        Found {
            rows,
            search,
            left_out,
            unreached: Vec::new(),
            time_curve: Vec::new(),
            budget: bars,
        },
    ))
}

/// What a comparison found, for its [`report`].
struct Found {
    rows: Vec<SchemeRow>,
    search: Vec<SearchPoint>,
    left_out: Vec<LeftOut>,
    unreached: Vec<Unreached>,
    time_curve: Vec<TimePoint>,
    budget: Vec<BudgetBar>,
}

/// The report of `req` at `budget_s` (a target search's longest time).
fn report(req: &SchemesRequest, budget_s: f64, f: Found) -> SchemesReport {
    SchemesReport {
        lat_deg: req.lat_deg,
        az_deg: req.az_deg,
        budget_s,
        target_deg: req.target.map(|t| t.deg),
        worst_azimuth: req.worst_azimuth,
        transition_s: req.study.values(Param::Transition)[0],
        table: req.table,
        preset: req.study.preset().map(str::to_string),
        sensor_file: req.study.sensor_file().cloned(),
        trials: req.study.trials(),
        seed: req.study.seed(),
        azimuths_deg: AZIMUTHS_DEG.to_vec(),
        rows: f.rows,
        search: f.search,
        left_out: f.left_out,
        unreached: f.unreached,
        time_curve: f.time_curve,
        budget: f.budget,
    }
}

/// The most readings of a target search's answer that generalised least
/// squares is set up for.
const TARGET_GLS_MAX_READINGS: usize = 100_000;

/// The estimators of `scheme` for quantity `q` that a target search's
/// answer of `readings` readings is set up with: generalised least squares
/// above [`TARGET_GLS_MAX_READINGS`] goes to `left_out`, saying why.
fn answer_estimators(
    scheme: &Scheme,
    q: Quantity,
    readings: usize,
    left_out: &mut Vec<LeftOut>,
) -> Vec<EstimatorId> {
    let mut ids = Vec::new();
    for &id in scheme.estimators.iter().filter(|id| id.quantity() == q) {
        if id.is_generalised() && readings > TARGET_GLS_MAX_READINGS {
            left_out.push(LeftOut {
                scheme: scheme.name,
                reason: format!(
                    "{id} at the answer's {readings} readings: above {TARGET_GLS_MAX_READINGS} its conjugate-gradient solves take minutes, and a target search leaves it out (`schemes --budget-s` at that time sets it up)"
                ),
            });
        } else {
            ids.push(id);
        }
    }
    ids
}

/// Steps of a target search's bisection between two times of its grid
/// (a factor 2 apart): 2^(1/2^7) = 1.0054, the answer within 0.6 %.
const BISECTION_STEPS: usize = 7;
/// The shortest time of a target search's grid, s.
const MIN_TARGET_S: f64 = 1.0;

/// The times a target search tries first, s: the longest, halved down to
/// 1 s, shortest first.
pub fn target_grid(max_budget_s: f64) -> Vec<f64> {
    let mut t = vec![max_budget_s];
    while t[t.len() - 1] / 2.0 >= MIN_TARGET_S {
        t.push(t[t.len() - 1] / 2.0);
    }
    t.reverse();
    t
}

/// The target search: for every scheme and quantity, the shortest total
/// time whose least merit (median or worst expected RMS over azimuth of
/// the scheme's first estimator of that quantity) meets the target.
/// The grid of [`target_grid`] is tried shortest first up to the first
/// time that meets it, then bisected in the logarithm of the time for
/// [`BISECTION_STEPS`] steps: the shortest *on that path*, for the merit
/// need not fall monotonically with time (a drift makes long scans
/// worse). The candidates' carousels are sampled coarsely where that is
/// exact ([`coarse_is_exact`]); the answer is set up at the sensor's rate
/// and checked by Monte Carlo.
fn run_target(
    req: &SchemesRequest,
    target: &Target,
    ctl: &Control,
) -> Result<SchemesReport, StudyError> {
    let coarse = coarse_is_exact(&req.study);
    let x = target.deg.to_radians();
    let mut rows = Vec::new();
    let mut budgets = Vec::new();
    let mut left_out = Vec::new();
    let mut unreached = Vec::new();
    let mut curve = Vec::new();
    let mut undefined = Vec::new();
    for &(q, index, scheme, chooser) in &target_searches(target) {
        let mut best_at = |t: f64| -> Result<Option<(Setup, f64)>, String> {
            ctl.doing(|| format!("{} ({q}): its best set-up in {t:.0} s", scheme.name));
            let at = At {
                req,
                budget_s: t,
                coarse,
            };
            let c = choose(&at, scheme, chooser)?;
            if let Some(why) = c.undefined {
                undefined.push(format!("{}: {why}", scheme.name));
            }
            if let Some((s, m)) = c.best {
                let (med, worst) = c
                    .evaluated
                    .iter()
                    .find(|e| e.0 == s)
                    .map_or((m, m), |e| (e.1, e.2));
                curve.push(TimePoint {
                    scheme: scheme.name,
                    estimator: chooser,
                    quantity: q,
                    scan_s: t,
                    expected_median_rms_deg: med.to_degrees(),
                    expected_worst_rms_deg: worst.to_degrees(),
                });
            }
            Ok(c.best)
        };
        // Up the grid to the first time that meets the target.
        let mut below = None;
        let mut met = None;
        let mut reached: Option<(f64, f64)> = None;
        let mut refused = None;
        for t in target_grid(target.max_budget_s) {
            match best_at(t) {
                Err(why) => {
                    refused = Some(why);
                    break;
                }
                Ok(Some((s, m))) => {
                    if reached.is_none_or(|r| m < r.1) {
                        reached = Some((t, m));
                    }
                    if m <= x {
                        met = Some((t, s));
                        break;
                    }
                }
                Ok(None) => {}
            }
            below = Some(t);
        }
        if let Some(reason) = refused {
            left_out.push(LeftOut {
                scheme: scheme.name,
                reason,
            });
            continue;
        }
        let Some((mut hi, mut s)) = met else {
            unreached.push(Unreached {
                scheme: scheme.name,
                estimator: chooser,
                quantity: q,
                best_rms_deg: reached.map(|r| r.1.to_degrees()),
                at_s: reached.map(|r| r.0),
            });
            continue;
        };
        let mut lo = below.unwrap_or(hi / 2.0);
        for _ in 0..BISECTION_STEPS {
            let mid = (lo * hi).sqrt();
            match best_at(mid).ok().flatten() {
                Some((sm, m)) if m <= x => (hi, s) = (mid, sm),
                _ => lo = mid,
            }
        }
        // The answer at the sensor's own rate.
        ctl.doing(|| {
            format!(
                "{} ({q}): {hi:.0} s at the sensor's rate, Monte Carlo",
                scheme.name
            )
        });
        let full = At {
            req,
            budget_s: hi,
            coarse: false,
        };
        if let Some(r) = s.free.filter(|_| scheme.free == Free::Turns) {
            match turns_setup(&full, r) {
                Some(f) => s = f,
                None => {
                    left_out.push(LeftOut {
                        scheme: scheme.name,
                        reason: format!(
                            "its answer, {r} turns in {hi:.1} s, cannot be set up at the sensor's rate: {}",
                            none_fits(&full, scheme)
                        ),
                    });
                    continue;
                }
            }
        }
        let ids = answer_estimators(scheme, q, s.positions, &mut left_out);
        let stream = (q as usize * SCHEMES.len() + index) as u64;
        let r = rows_at(&full, scheme, stream, &s, &ids, ctl)?;
        rows.extend(r.rows);
        budgets.extend(r.budgets);
        left_out.extend(r.left_out);
    }
    if rows.is_empty() {
        // Nothing fits in any time searched (not a target missed).
        let fits_nothing =
            undefined.is_empty() && unreached.iter().all(|u| u.best_rms_deg.is_none());
        if unreached.is_empty() || fits_nothing {
            // Why each scheme fits nothing in the longest time.
            let longest = At {
                req,
                budget_s: target.max_budget_s,
                coarse,
            };
            let mut why = left_out.clone();
            for u in &unreached {
                if let Some(scheme) = SCHEMES.iter().find(|sc| sc.name == u.scheme)
                    && !why.iter().any(|l| l.scheme == u.scheme)
                {
                    why.push(LeftOut {
                        scheme: u.scheme,
                        reason: none_fits(&longest, scheme),
                    });
                }
            }
            return Err(nothing_fits(
                req,
                "max_budget_s",
                target.max_budget_s,
                &why,
                &undefined,
            ));
        }
        let reached = unreached
            .iter()
            .map(|u| match (u.best_rms_deg, u.at_s) {
                (Some(e), Some(t)) => format!("{} {} {e:.3}° in {t} s", u.scheme, u.estimator),
                _ => format!(
                    "{} {} no set-up with a defined error",
                    u.scheme, u.estimator
                ),
            })
            .collect::<Vec<_>>()
            .join("; ");
        return Err(Invalid::new(
            "target_deg",
            target.deg,
            format!(
                "no scheme reaches it within --max-budget-s {} s; the best each reaches on the search's grid: {reached}",
                target.max_budget_s
            ),
        )
        .into());
    }
    let bars = chosen_budgets(req, &rows, &budgets);
    rows.sort_by(|a, b| {
        (a.quantity as u8)
            .cmp(&(b.quantity as u8))
            .then(a.scan_s.total_cmp(&b.scan_s))
    });
    Ok(report(
        req,
        target.max_budget_s,
        Found {
            rows,
            search: Vec::new(),
            left_out,
            unreached,
            time_curve: curve,
            budget: bars,
        },
    ))
}

/// The set-up of a row in words, e.g. `7 flips, dwell 66.25 s`.
pub fn setup_label(r: &SchemeRow) -> String {
    let g = |x: f64| format!("{}", (x * 1e3).round() / 1e3);
    let mut parts = Vec::new();
    if let Some(f) = r.flips {
        parts.push(format!("{f} flips"));
    }
    if let Some(n) = r.ring_positions {
        parts.push(format!("{n} positions"));
    }
    if let (Some(t), Some(w), Some(f)) = (r.turns, r.rate_deg_s, r.sample_rate_hz) {
        parts.push(format!(
            "{t} turns at {} °/s, {} samples at {} Hz",
            g(w),
            r.readings,
            g(f)
        ));
    }
    if let Some(d) = r.dwell_s {
        parts.push(format!("dwell {} s", g(d)));
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search of many turns finds the least merit among every whole
    /// number of a long carousel's, evaluating each once and a few dozen
    /// in all; where the best is below [`TURNS_TRIED_EACH`] it adds none.
    #[test]
    fn turn_search_finds_the_best_whole_number() {
        let max = 29_999;
        for best in [65, 186, 1000, 4097, max] {
            let merit = |r: usize| ((r as f64).ln() - (best as f64).ln()).powi(2) + 1.0;
            let mut tried: BTreeMap<usize, f64> =
                (1..=TURNS_TRIED_EACH).map(|r| (r, merit(r))).collect();
            let mut calls = 0;
            turn_search(max, 0.0, &mut tried, |r| {
                calls += 1;
                merit(r)
            });
            let found = tried
                .iter()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map(|(&r, _)| r);
            assert_eq!(found, Some(best), "{best}");
            assert_eq!(calls, tried.len() - TURNS_TRIED_EACH, "{best}: memoised");
            assert!(calls < 60, "{best}: {calls} evaluations");
        }
        let mut tried: BTreeMap<usize, f64> = (1..=TURNS_TRIED_EACH)
            .map(|r| (r, (r as f64 - 13.0).abs()))
            .collect();
        turn_search(max, 0.0, &mut tried, |_| {
            panic!("an interior best needs no more")
        });
        assert_eq!(tried.len(), TURNS_TRIED_EACH);
    }

    /// A doubling that gains less than `min_gain` stops the search there.
    #[test]
    fn turn_search_stops_where_the_gain_is_small() {
        // Falls by 1e-4 per doubling beyond 64: flat for a 1e-3 gain.
        let merit = |r: usize| 1.0 - 1e-4 * (r as f64).log2();
        let mut tried: BTreeMap<usize, f64> =
            (1..=TURNS_TRIED_EACH).map(|r| (r, merit(r))).collect();
        turn_search(1 << 20, COARSE_MIN_GAIN, &mut tried, merit);
        assert!(tried.keys().max() < Some(&256), "{:?}", tried.keys().max());
        let mut all: BTreeMap<usize, f64> = (1..=TURNS_TRIED_EACH).map(|r| (r, merit(r))).collect();
        turn_search(1 << 20, 0.0, &mut all, merit);
        assert_eq!(all.keys().max(), Some(&(1 << 20)));
    }

    /// The trapezoidal turn: θ/ω + ω/α above ω²/α, 2√(θ/α) below, each
    /// limit alone, none without limits; the longest gap serves every one.
    #[test]
    fn table_turn_times() {
        let t = Table {
            max_rate_deg_s: Some(30.0),
            max_accel_deg_s2: Some(20.0),
            ..Table::default()
        };
        assert!((t.move_s(180.0).unwrap() - 7.5).abs() < 1e-12);
        assert!(
            (t.move_s(45.0).unwrap() - 3.0).abs() < 1e-12,
            "both forms meet at ω²/α"
        );
        assert!((t.move_s(20.0).unwrap() - 2.0).abs() < 1e-12);
        let rate = Table {
            max_rate_deg_s: Some(30.0),
            ..Table::default()
        };
        assert!((rate.move_s(90.0).unwrap() - 3.0).abs() < 1e-12);
        let acc = Table {
            max_accel_deg_s2: Some(20.0),
            ..Table::default()
        };
        assert!((acc.move_s(180.0).unwrap() - 6.0).abs() < 1e-12);
        assert_eq!(Table::default().move_s(90.0), None);
        let p = |az: f64, el: f64| Position::new(az, el).unwrap();
        // 170° to 190° is 20° on slip rings; without them the table turns
        // back through its zero, 340°.
        let across = [p(170.0, 0.0), p(190.0, 0.0)];
        assert!((t.transition_of(&across, 10.0).unwrap() - 2.0).abs() < 1e-9);
        let no_rings = Table {
            continuous: false,
            max_angle_deg: Some(180.0),
            settle_s: 2.0,
            ..t
        };
        let tau = no_rings.transition_of(&across, 10.0).unwrap();
        assert!((tau - (340.0 / 30.0 + 1.5 + 2.0)).abs() < 1e-9, "{tau}");
        // Elevation and azimuth move at once: the longer of the two.
        let tilt = [p(0.0, 0.0), p(20.0, 90.0)];
        assert!((t.transition_of(&tilt, 10.0).unwrap() - (90.0 / 30.0 + 1.5)).abs() < 1e-9);
        let ring = [p(0.0, 0.0), p(120.0, 0.0), p(240.0, 0.0)];
        assert!(
            Table {
                max_angle_deg: Some(90.0),
                ..no_rings
            }
            .transition_of(&[p(0.0, 0.0), p(180.0, 0.0)], 10.0)
            .is_err()
        );
        // Without motion limits, the study's transition and the settling.
        let settle = Table {
            settle_s: 3.0,
            ..Table::default()
        };
        assert_eq!(settle.transition_of(&ring, 10.0), Ok(13.0));
    }
}
