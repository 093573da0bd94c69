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
}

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
    /// The whole scan, s.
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
    /// Total time, s.
    pub budget_s: f64,
    /// Transition between positions, s.
    pub transition_s: f64,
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
}

/// A scheme's concrete set-up.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Setup {
    free: Option<usize>,
    positions: usize,
    dwell_s: f64,
    sample_rate_hz: f64,
}

/// The study of `scheme` at `setup`, with `estimators` (the scheme's, or
/// its first alone).
fn study_of(req: &SchemesRequest, scheme: &Scheme, s: &Setup, estimators: &[EstimatorId]) -> Study {
    let t = req.budget_s;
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
    req.study.on_setup(
        scan,
        schedule,
        &[
            (Param::Dwell, s.dwell_s),
            (Param::RingPositions, free(Free::RingPositions)),
            (Param::Flips, free(Free::Flips)),
            (Param::CarouselRate, 360.0 * free(Free::Turns) / t),
            (Param::SampleRate, carousel(s.sample_rate_hz)),
            (Param::Duration, carousel(t)),
        ],
        estimators,
    )
}

/// The set-ups tried for `scheme`.
fn setups(req: &SchemesRequest, scheme: &Scheme) -> Vec<Setup> {
    let t = req.budget_s;
    let tau = req.study.values(Param::Transition)[0];
    let stop_and_go = |free: Option<usize>, positions: usize| {
        let dwell_s = (t - tau * (positions - 1) as f64) / positions as f64;
        (dwell_s >= MIN_DWELL_S).then_some(Setup {
            free,
            positions,
            dwell_s,
            sample_rate_hz: 0.0,
        })
    };
    match scheme.free {
        Free::None => {
            let n = match scheme.kind {
                ScanKind::TwoPosition => 2,
                ScanKind::Paper4 => 4,
                _ => 6,
            };
            stop_and_go(None, n).into_iter().collect()
        }
        Free::Flips => (2..=MAX_FLIPS_TRIED)
            .filter_map(|f| stop_and_go(Some(f), f + 1))
            .collect(),
        Free::RingPositions => RING_SIZES
            .iter()
            .filter_map(|&n| stop_and_go(Some(n), n + if scheme.vertical { 2 } else { 0 }))
            .collect(),
        Free::Turns => {
            let (samples, max_turns) = carousel_turns(req);
            (1..=max_turns.min(turns_tried_each(samples)))
                .map(|r| turns_setup(req, samples, r))
                .collect()
        }
    }
}

/// The memory a comparison's cells take at once, bytes: its longest scan
/// (the carousel's samples, or a set-up's positions) in a cell per
/// azimuth built side by side on `threads` threads, each
/// [`BYTES_PER_READING`](crate::studies::spec::BYTES_PER_READING) a
/// reading plus the solves of generalised least squares (ten vectors).
pub fn cell_bytes(req: &SchemesRequest, threads: usize) -> u64 {
    let n = carousel_turns(req).0.max(MAX_POSITIONS_TRIED) as u64;
    let side_by_side = threads.clamp(1, AZIMUTHS_DEG.len()) as u64;
    side_by_side * n * (crate::studies::spec::BYTES_PER_READING + 80)
}

/// A carousel's samples within the budget at the asked rate, and the most
/// whole turns it may take (a step under 180°): zero turns for fewer
/// than 3 samples.
fn carousel_turns(req: &SchemesRequest) -> (usize, usize) {
    let samples = ((req.budget_s * req.sample_rate_hz).floor() as usize).min(MAX_CAROUSEL_SAMPLES);
    if samples < 3 {
        return (samples, 0);
    }
    // 360·r/samples < 180 ⇔ 2r < samples.
    (samples, (samples - 1) / 2)
}

/// The carousel of `samples` samples over the budget and `turns` turns.
fn turns_setup(req: &SchemesRequest, samples: usize, turns: usize) -> Setup {
    let fs = samples as f64 / req.budget_s;
    Setup {
        free: Some(turns),
        positions: samples,
        dwell_s: 1.0 / fs,
        sample_rate_hz: fs,
    }
}

/// The whole numbers of turns beyond the first [`TURNS_TRIED_EACH`] that
/// the search tries, given the `merit` of a number of turns and the
/// merits `tried` so far (each number evaluated once, into `tried`):
/// none unless the best is the last tried; else doubling (capped at
/// `max_turns`) while that gives a new best, then a golden-section
/// narrowing over the whole numbers between the best's neighbours, and
/// every number of the last bracket.
fn turn_search(
    max_turns: usize,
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
        eval(next, tried);
        if best(tried) != Some(next) {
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
    req: &SchemesRequest,
    scheme: &Scheme,
    tried: &[Setup],
    mut merit: impl FnMut(&Setup) -> f64,
) -> Vec<(Setup, f64)> {
    let evaluated: Vec<(Setup, f64)> = tried.iter().map(|s| (*s, merit(s))).collect();
    if scheme.free != Free::Turns {
        return evaluated;
    }
    let (samples, max_turns) = carousel_turns(req);
    let mut by_turns: BTreeMap<usize, f64> = evaluated
        .iter()
        .filter_map(|(s, m)| Some((s.free?, *m)))
        .collect();
    turn_search(max_turns, &mut by_turns, |r| {
        merit(&turns_setup(req, samples, r))
    });
    by_turns
        .into_iter()
        .map(|(r, m)| (turns_setup(req, samples, r), m))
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

/// The median over [`AZIMUTHS_DEG`] of each estimator's first-order RMS
/// (with `linear`; else `None`) and expected RMS, radians (`None` where it
/// is undefined at any of them). A split's merit needs the expected RMS
/// alone, and the first-order RMS's systematic part costs the cell its
/// sensitivities (a vector-dual pass over every reading).
#[allow(clippy::type_complexity)] // two parallel columns of medians
fn medians(
    study: &Study,
    lat_deg: f64,
    linear: bool,
) -> Result<(Vec<Option<f64>>, Vec<Option<f64>>), Invalid> {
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
    let median = |col: Vec<Option<f64>>| {
        let mut x: Vec<f64> = col.into_iter().collect::<Option<_>>()?;
        x.sort_by(f64::total_cmp);
        let m = x.len() / 2;
        Some(0.5 * (x[m - 1] + x[m]))
    };
    Ok((
        lin.into_iter().map(median).collect(),
        exp.into_iter().map(median).collect(),
    ))
}

/// Why no set-up of `scheme` (`tried`, not empty) has a median expected
/// RMS: its first estimator is undefined, or has no first order, at some
/// azimuth of [`AZIMUTHS_DEG`] in each of them (said for the first).
fn why_undefined(req: &SchemesRequest, scheme: &Scheme, tried: &[Setup]) -> String {
    let id = scheme.estimators[0];
    let study = study_of(req, scheme, &tried[0], &scheme.estimators[..1]);
    for az in AZIMUTHS_DEG {
        let why = match cell_at(&study, req.lat_deg, az, 0) {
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

/// What [`run`] of `req` will take on this machine. The search is timed
/// at one azimuth of the twelve (every set-up of every scheme built and its
/// expected RMS taken there) and counted twelve times; the set-up that is
/// best at that azimuth stands for the chosen one, whose medians, cell and
/// Monte Carlo are timed (the Monte Carlo by [`cost::probe`]).
pub fn estimate(req: &SchemesRequest, ctl: &Control) -> Result<cost::Estimate, StudyError> {
    check(req)?;
    let az = AZIMUTHS_DEG[0];
    let n_az = AZIMUTHS_DEG.len() as f64;
    let mut seconds = 0.0;
    let mut tried_n = 0;
    for (index, scheme) in SCHEMES.iter().enumerate() {
        let merit_at_az = |s: &Setup| {
            tried_n += 1;
            let study = study_of(req, scheme, s, &scheme.estimators[..1]);
            let t0 = std::time::Instant::now();
            let e = cell_at(&study, req.lat_deg, az, 0)
                .ok()
                .and_then(|(c, _, _)| expected_rms(&c, study.estimators(), az)[0]);
            seconds += n_az * t0.elapsed().as_secs_f64();
            e.unwrap_or(f64::INFINITY)
        };
        // The run's search, its merit here at one azimuth.
        let evaluated = evaluate_setups(req, scheme, &setups(req, scheme), merit_at_az);
        let mut best: Option<(Setup, f64)> = None;
        for (s, e) in evaluated {
            if e.is_finite() && best.is_none_or(|b| e < b.1) {
                best = Some((s, e));
            }
        }
        let Some((s, _)) = best else { continue };
        let study = study_of(req, scheme, &s, scheme.estimators);
        let t0 = std::time::Instant::now();
        let (cell, _, _) = cell_at(&study, req.lat_deg, req.az_deg, index as u64)?;
        seconds += (n_az + 1.0) * t0.elapsed().as_secs_f64();
        if study.trials() > 0 {
            seconds +=
                cost::probe(&cell, study.seed(), study.trials(), ctl)?.seconds(1, study.trials());
        }
    }
    Ok(cost::Estimate {
        what: format!(
            "schemes: {tried_n} set-ups at {} azimuths, Monte Carlo of {} trials for each of {} schemes",
            AZIMUTHS_DEG.len(),
            req.study.trials(),
            SCHEMES.len()
        ),
        seconds,
    })
}

/// Refuses what [`run`] cannot compare: a budget or sampling rate that is
/// not finite and positive, a latitude out of range, an azimuth that
/// `two_pos_az` cannot tell from its mirror, several sensors.
fn check(req: &SchemesRequest) -> Result<(), StudyError> {
    let budget = req.budget_s;
    if !(budget.is_finite() && budget > 0.0 && budget <= 1e7) {
        return Err(
            Invalid::new("budget_s", budget, "must be finite, > 0 and at most 10⁷ s").into(),
        );
    }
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

/// Runs the comparison.
pub fn run(req: &SchemesRequest, ctl: &Control) -> Result<SchemesReport, StudyError> {
    check(req)?;
    let budget = req.budget_s;
    let tau = req.study.values(Param::Transition)[0];
    let mut rows = Vec::new();
    let mut search = Vec::new();
    let mut left_out = Vec::new();
    let mut undefined = Vec::new();
    for (index, scheme) in SCHEMES.iter().enumerate() {
        // The split: the least median expected RMS of the first estimator.
        // The first estimator alone chooses; a set-up it cannot read (a
        // degenerate one) is not chosen.
        let merit = |s: &Setup| {
            let study = study_of(req, scheme, s, &scheme.estimators[..1]);
            medians(&study, req.lat_deg, false)
                .ok()
                .and_then(|v| v.1[0])
                .unwrap_or(f64::INFINITY)
        };
        let tried = setups(req, scheme);
        let evaluated = evaluate_setups(req, scheme, &tried, merit);
        let mut best: Option<(Setup, f64)> = None;
        for &(s, m) in &evaluated {
            if let Some(v) = s.free {
                search.push(SearchPoint {
                    scheme: scheme.name,
                    parameter: scheme.free,
                    value: v as f64,
                    dwell_s: (scheme.kind != ScanKind::Carousel).then_some(s.dwell_s),
                    expected_median_rms_deg: m.to_degrees(),
                });
            }
            if m.is_finite() && best.is_none_or(|(_, b)| m < b) {
                best = Some((s, m));
            }
        }
        let Some((s, _)) = best else {
            let reason = if tried.is_empty() {
                if scheme.kind == ScanKind::Carousel {
                    format!(
                        "the budget gives fewer than 3 samples at {} Hz",
                        req.sample_rate_hz
                    )
                } else {
                    format!("the budget leaves no dwell of {MIN_DWELL_S} s per position")
                }
            } else {
                let why = why_undefined(req, scheme, &tried);
                undefined.push(format!("{}: {why}", scheme.name));
                why
            };
            left_out.push(LeftOut {
                scheme: scheme.name,
                reason,
            });
            continue;
        };
        // Above the dense cap an estimator that needs every reading or the
        // dense covariance (gls_* over correlated readings) is left out.
        let mut estimators = Vec::new();
        for &id in scheme.estimators {
            let one = study_of(req, scheme, &s, &[id]);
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
        let study = study_of(req, scheme, &s, &estimators);
        let (lin_medians, exp_medians) = medians(&study, req.lat_deg, true)?;
        let (cell, truth, cal) = cell_at(&study, req.lat_deg, req.az_deg, index as u64)?;
        let expected = expected_rms(&cell, study.estimators(), req.az_deg);
        let noise_free = noise_free(&cell, study.estimators(), req.az_deg);
        let mc = if study.trials() > 0 {
            Some(cell.run(study.seed(), study.trials(), KernelChoice::Auto, ctl)?)
        } else {
            None
        };
        let carousel = scheme.kind == ScanKind::Carousel;
        let scan_s = if carousel {
            budget
        } else {
            s.dwell_s * s.positions as f64 + tau * (s.positions - 1) as f64
        };
        for (j, &id) in study.estimators().iter().enumerate() {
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
                transition_s: (!carousel).then_some(tau),
                flips: s.free.filter(|_| scheme.free == Free::Flips),
                ring_positions: s.free.filter(|_| scheme.free == Free::RingPositions),
                turns: s.free.filter(|_| scheme.free == Free::Turns),
                rate_deg_s: carousel.then_some(study.values(Param::CarouselRate)[0]),
                sample_rate_hz: carousel.then_some(s.sample_rate_hz),
                scan_s,
                noise_free_err_deg: deg(noise_free[j].ok()),
                expected_rms_deg: deg(expected[j]),
                expected_median_rms_deg: deg(exp_medians[j]),
                first_order_std_deg: deg(sd),
                first_order_systematic_deg: deg(sys),
                first_order_rms_deg: deg(rms),
                first_order_median_rms_deg: deg(lin_medians[j]),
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
    }
    if let (true, Some(first)) = (rows.is_empty(), undefined.first()) {
        return Err(Invalid::new(
            "lat_deg",
            req.lat_deg,
            format!("no scheme that fits the budget has a defined first order here ({first})"),
        )
        .into());
    }
    if rows.is_empty() {
        return Err(Invalid::new(
            "budget_s",
            budget,
            format!(
                "leaves no scheme a dwell of {MIN_DWELL_S} s per position, or a carousel 3 samples at the sampling rate {} Hz",
                req.sample_rate_hz
            ),
        )
        .into());
    }
    Ok(SchemesReport {
        lat_deg: req.lat_deg,
        az_deg: req.az_deg,
        budget_s: budget,
        transition_s: tau,
        preset: req.study.preset().map(str::to_string),
        sensor_file: req.study.sensor_file().cloned(),
        trials: req.study.trials(),
        seed: req.study.seed(),
        azimuths_deg: AZIMUTHS_DEG.to_vec(),
        rows,
        search,
        left_out,
    })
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
            turn_search(max, &mut tried, |r| {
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
        turn_search(max, &mut tried, |_| {
            panic!("an interior best needs no more")
        });
        assert_eq!(tried.len(), TURNS_TRIED_EACH);
    }
}
