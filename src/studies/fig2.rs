//! Fig. 2 of the paper, recomputed: the normalised σ of azimuth (7) and
//! latitude (9) over latitude, one curve per initial azimuth — published
//! formula, exact first-order theory and Monte Carlo side by side.
//!
//! Every σ here is normalised by `σ_U/(kU)`, so Fig. 2a is `σ_A·U/σ_U` and
//! Fig. 2b `σ_φ·U/σ_U` at `k = 1`, as in the paper.

use serde::Serialize;

use crate::engine::{self, Cell, Control, KernelChoice, RunError};
use crate::estimators::EstimatorId;
use crate::model::earth::{DEG_PER_H, Latitude};
use crate::model::instrument::Instrument;
use crate::model::scan::{PaperPosition::*, Scan};
use crate::model::sensor::{Calibration, Sensor};
use crate::num::stats::{FAMILY_ALPHA, FamilyTest};
use crate::propagation::published;
use crate::studies::cost;
use crate::studies::spec::{Invalid, azimuth, latitude, noise_for_ratio};

/// What a Fig. 2 run computes, as given: [`Fig2Config::new`] validates it.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig2Parts {
    /// Master seed.
    pub seed: u64,
    /// Trials per cell, ≥ 1.
    pub trials: u64,
    /// Latitudes, degrees, each in [−90, 90].
    pub lat_deg: Vec<f64>,
    /// Initial azimuths, degrees (one curve each), finite.
    pub az_deg: Vec<f64>,
    /// True zero offset, °/h (larger than the Earth rate, to show the invariance).
    pub bias_deg_h: f64,
    /// True scale factor (≠ 1, to show the invariance), finite and non-zero.
    pub scale_factor: f64,
    /// Noise `σ_U/(kU)` of one reading, > 0.
    pub noise_ratio: f64,
    /// The published formulas' constant `C`, finite.
    pub c_published: f64,
    /// Trials per cell and noise level of the validity search, ≥ 1.
    pub validity_trials: u64,
}

impl Default for Fig2Parts {
    /// The paper's figure: φ = 0°…85° by 1°, A = 0°…90° by 15°, 10⁶
    /// trials per cell at σ_U/(kU) = 10⁻³.
    fn default() -> Self {
        Self {
            seed: 42,
            trials: 1_000_000,
            lat_deg: (0..=85).map(f64::from).collect(),
            az_deg: (0..=6).map(|i| 15.0 * f64::from(i)).collect(),
            bias_deg_h: 50.0,
            scale_factor: 1.3,
            noise_ratio: 1e-3,
            c_published: published::C_PUBLISHED,
            validity_trials: 100_000,
        }
    }
}

/// What a Fig. 2 run computes, validated ([`Fig2Config::new`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2Config {
    seed: u64,
    trials: u64,
    lat_deg: Vec<f64>,
    az_deg: Vec<f64>,
    bias_deg_h: f64,
    scale_factor: f64,
    noise_ratio: f64,
    c_published: f64,
    validity_trials: u64,
}

impl Default for Fig2Config {
    fn default() -> Self {
        Self::new(Fig2Parts::default()).expect("the paper's figure is a valid configuration")
    }
}

impl Fig2Config {
    /// Validates `p`: trials ≥ 1, latitudes in [−90°, 90°], finite
    /// azimuths (taken mod 360), a finite zero offset, a finite non-zero
    /// scale factor, a noise ratio > 0, a finite `C`.
    pub fn new(p: Fig2Parts) -> Result<Self, Invalid> {
        for (key, n) in [("trials", p.trials), ("validity_trials", p.validity_trials)] {
            if n == 0 {
                return Err(Invalid::new(key, n, "must be an integer >= 1"));
            }
        }
        if p.lat_deg.is_empty() || p.az_deg.is_empty() {
            return Err(Invalid::new(
                "grid",
                "[]",
                "needs at least one latitude and azimuth",
            ));
        }
        for &l in &p.lat_deg {
            latitude("lat_deg", l)?;
        }
        let az_deg = p
            .az_deg
            .iter()
            .map(|&a| azimuth("az_deg", a))
            .collect::<Result<Vec<_>, _>>()?;
        Sensor::new(p.bias_deg_h, p.scale_factor)
            .map_err(|e| Invalid::new("scale_factor", p.scale_factor, e.to_string()))?;
        if !(p.noise_ratio.is_finite() && p.noise_ratio > 0.0) {
            return Err(Invalid::new(
                "noise_ratio",
                p.noise_ratio,
                "must be finite and > 0",
            ));
        }
        if !p.c_published.is_finite() {
            return Err(Invalid::new("c_published", p.c_published, "must be finite"));
        }
        Ok(Self {
            seed: p.seed,
            trials: p.trials,
            lat_deg: p.lat_deg,
            az_deg,
            bias_deg_h: p.bias_deg_h,
            scale_factor: p.scale_factor,
            noise_ratio: p.noise_ratio,
            c_published: p.c_published,
            validity_trials: p.validity_trials,
        })
    }

    /// Master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Trials per cell.
    pub fn trials(&self) -> u64 {
        self.trials
    }
    /// Latitudes, degrees.
    pub fn lat_deg(&self) -> &[f64] {
        &self.lat_deg
    }
    /// Initial azimuths, degrees.
    pub fn az_deg(&self) -> &[f64] {
        &self.az_deg
    }
    /// True zero offset, °/h.
    pub fn bias_deg_h(&self) -> f64 {
        self.bias_deg_h
    }
    /// True scale factor.
    pub fn scale_factor(&self) -> f64 {
        self.scale_factor
    }
    /// Noise `σ_U/(kU)` of one reading.
    pub fn noise_ratio(&self) -> f64 {
        self.noise_ratio
    }
    /// The published formulas' constant `C`.
    pub fn c_published(&self) -> f64 {
        self.c_published
    }
    /// Trials per cell and noise level of the validity search.
    pub fn validity_trials(&self) -> u64 {
        self.validity_trials
    }
}

/// The two panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Panel {
    /// Fig. 2a: azimuth by (7).
    #[serde(rename = "2a")]
    A,
    /// Fig. 2b: latitude by (9).
    #[serde(rename = "2b")]
    B,
}

impl Panel {
    /// Both, in order.
    pub const BOTH: [Panel; 2] = [Panel::A, Panel::B];

    /// `2a` or `2b`.
    pub fn name(self) -> &'static str {
        match self {
            Panel::A => "2a",
            Panel::B => "2b",
        }
    }

    /// Its estimator.
    pub fn estimator(self) -> EstimatorId {
        match self {
            Panel::A => EstimatorId::Eq7,
            Panel::B => EstimatorId::Eq9,
        }
    }

    /// The published normalised σ (eq. 11 or 13).
    pub fn published(self, lat_deg: f64, az_deg: f64, c: f64) -> f64 {
        match self {
            Panel::A => published::eq11(lat_deg, az_deg, c),
            Panel::B => published::eq13(lat_deg, az_deg, c),
        }
    }

    /// The paper's equation number of that formula.
    pub fn published_eq(self) -> &'static str {
        match self {
            Panel::A => "(11)",
            Panel::B => "(13)",
        }
    }

    /// Axis label of the normalised σ.
    pub fn y_label(self) -> &'static str {
        match self {
            Panel::A => "σ_A·U/σ_U",
            Panel::B => "σ_φ·U/σ_U",
        }
    }
}

/// One row of `fig2.csv`: a panel, a latitude, an azimuth. σ values are
/// normalised by `σ_U/(kU)`; `None` where undefined.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// `2a` or `2b`.
    pub figure: Panel,
    /// `eq7` or `eq9`.
    pub estimator: EstimatorId,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Initial azimuth, degrees.
    pub az_deg: f64,
    /// Trials.
    pub trials: u64,
    /// Undefined trials.
    pub undefined: u64,
    /// Mean error (the systematic part).
    pub mc_mean_norm: Option<f64>,
    /// Monte Carlo σ.
    pub mc_std_norm: Option<f64>,
    /// Lower end of its 95 % interval.
    pub mc_std_lo_norm: Option<f64>,
    /// Upper end of its 95 % interval.
    pub mc_std_hi_norm: Option<f64>,
    /// First-order σ.
    pub first_order_std_norm: Option<f64>,
    /// Published σ, eq. (11) or (13); `+∞` where the formula diverges.
    pub published_std_norm: f64,
    /// Standard error of `mc_mean_norm`.
    pub mc_mean_se_norm: Option<f64>,
    /// Sample kurtosis of the error (3 for normal errors).
    pub mc_kurtosis: Option<f64>,
    /// Second-order mean error, `½ tr(HΣ)`, normalised like `mc_mean_norm`
    /// (the noise-free error, which it adds to, is zero to rounding here).
    pub second_order_mean_norm: Option<f64>,
}

impl Row {
    /// Standard error of `mc_std`, from its interval.
    pub fn std_se(&self) -> Option<f64> {
        Some((self.mc_std_hi_norm? - self.mc_std_lo_norm?) / (2.0 * crate::num::stats::Z_975))
    }
}

/// Where first-order theory stops describing a cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validity {
    /// Panel.
    pub figure: Panel,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Smallest `σ_U/(kU)` tried at which the Monte Carlo σ or mean
    /// departs from first order by [`Fig2::validity_test`]; `None` if
    /// neither does up to the largest tried.
    pub departs_at: Option<f64>,
    /// Ratio Monte Carlo / first order σ at that level.
    pub ratio_there: Option<f64>,
    /// What departed at that level.
    pub departed: Option<Departure>,
    /// The Monte Carlo mean error at that level, normalised by its
    /// `σ_U/(kU)` like `mc_mean_norm` (first order's is the noise-free
    /// error, zero here).
    pub mean_there_norm: Option<f64>,
}

/// What departed from first order at a place of the validity map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Departure {
    /// The σ alone.
    Std,
    /// The mean alone.
    Mean,
    /// Both.
    Both,
}

impl Departure {
    /// Whether the mean departed (alone or with the σ).
    pub fn mean(self) -> bool {
        matches!(self, Departure::Mean | Departure::Both)
    }

    /// Whether the σ departed (alone or with the mean).
    pub fn std(self) -> bool {
        matches!(self, Departure::Std | Departure::Both)
    }
}

/// A computed Fig. 2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2 {
    /// Its configuration.
    pub config: Fig2Config,
    /// Rows, panel by panel, azimuth by azimuth, latitude by latitude.
    pub rows: Vec<Row>,
    /// The validity map: where first order stops holding, per panel,
    /// latitude of the map and azimuth of the figure.
    pub validity: Vec<Validity>,
    /// Noise levels the validity search tried.
    pub validity_ratios: Vec<f64>,
    /// Trials per level of the validity search.
    pub validity_trials: u64,
    /// The test that decides a departure: two comparisons (σ and mean) per
    /// panel, place and level of the search, 5 % family-wise.
    pub validity_test: FamilyTest,
}

fn cell(cfg: &Fig2Config, index: u64, lat_deg: f64, az_deg: f64, ratio: f64) -> Cell {
    let sensor = Sensor::new(cfg.bias_deg_h, cfg.scale_factor).expect("Fig2Config::new checked it");
    let lat = Latitude::from_deg(lat_deg).expect("Fig2Config::new checked it");
    let ins = Instrument::single(sensor, Scan::paper_subset(&[P1, P3, P4, P5]));
    let sigma = noise_for_ratio(ratio, cfg.scale_factor) * DEG_PER_H;
    let cal = Calibration::perfect(&sensor, lat, az_deg);
    Cell::white_noise(
        index,
        &ins,
        lat,
        az_deg,
        sigma,
        cal,
        &Panel::BOTH.map(Panel::estimator),
    )
    .expect("positions 1, 3, 4, 5 serve (7) and (9)")
}

/// Runs Fig. 2: the Monte Carlo grid, first order and the published curves.
pub fn compute(cfg: &Fig2Config, ctl: &Control) -> Result<Fig2, RunError> {
    let na = cfg.az_deg.len();
    let mut cells = Vec::new();
    for (i, &lat) in cfg.lat_deg.iter().enumerate() {
        for (j, &az) in cfg.az_deg.iter().enumerate() {
            cells.push(cell(cfg, (i * na + j) as u64, lat, az, cfg.noise_ratio));
        }
    }
    let results = engine::run(&cells, cfg.seed, cfg.trials, KernelChoice::Auto, ctl)?;
    let mut rows = Vec::new();
    for (k, panel) in Panel::BOTH.into_iter().enumerate() {
        for j in 0..na {
            for i in 0..cfg.lat_deg.len() {
                let c = i * na + j;
                let st = &results[c].estimators[k];
                let m = st.moments;
                let norm = |x: f64| x / cfg.noise_ratio;
                let defined = m.n > 0;
                let ci = m.std_ci95();
                rows.push(Row {
                    figure: panel,
                    estimator: panel.estimator(),
                    lat_deg: cfg.lat_deg[i],
                    az_deg: cfg.az_deg[j],
                    trials: st.trials,
                    undefined: st.undefined,
                    mc_mean_norm: defined.then(|| norm(m.mean)),
                    mc_std_norm: m.std().map(norm),
                    mc_std_lo_norm: ci.map(|c| norm(c.0)),
                    mc_std_hi_norm: ci.map(|c| norm(c.1)),
                    first_order_std_norm: cells[c].first_order_std(k).map(norm),
                    published_std_norm: panel.published(
                        cfg.lat_deg[i],
                        cfg.az_deg[j],
                        cfg.c_published,
                    ),
                    mc_mean_se_norm: m.mean_se().map(norm),
                    mc_kurtosis: m.kurtosis(),
                    second_order_mean_norm: cells[c].second_order_mean(k).map(norm),
                });
            }
        }
    }
    let v = validity(cfg, ctl)?;
    Ok(Fig2 {
        config: cfg.clone(),
        rows,
        validity: v.map,
        validity_ratios: v.ratios,
        validity_trials: v.trials,
        validity_test: v.test,
    })
}

/// The noise levels of the validity search, σ_U/(kU): 10⁻³ doubled ten times.
fn validity_ratios() -> Vec<f64> {
    (0..11).map(|k| 1e-3 * 2f64.powi(k)).collect()
}

/// The trials a run of `cfg` takes: the figure's (cells × trials), and at
/// most the validity search's (every place at every level; it stops at a
/// place once both panels have departed, so it usually takes fewer).
pub fn planned_trials(cfg: &Fig2Config) -> (u64, u64) {
    let cells = (cfg.lat_deg.len() * cfg.az_deg.len()) as u64;
    let places = (validity_lats(cfg).len() * cfg.az_deg.len()) as u64;
    (
        cells * cfg.trials,
        places * validity_ratios().len() as u64 * cfg.validity_trials,
    )
}

/// What a run of `cfg` will take on this machine: the figure, and at most
/// the validity search (it stops at a place once both panels have
/// departed). Timed on the first cell: its trial rate after a warm-up,
/// and a cell's set-up (model, first and second order) and one run's
/// overhead, spread over the pool's threads as the run spreads its cells.
pub fn estimate(
    cfg: &Fig2Config,
    ctl: &Control,
) -> Result<(cost::Probe, [cost::Estimate; 2]), RunError> {
    let (figure, validity) = planned_trials(cfg);
    let (lat, az) = (cfg.lat_deg[0], cfg.az_deg[0]);
    let first = cell(cfg, 0, lat, az, cfg.noise_ratio);
    let probe = cost::probe(&first, cfg.seed, figure, ctl)?;
    let setup = cost::median_time(5, || {
        let c = cell(cfg, 0, lat, az, cfg.noise_ratio);
        let _ = (c.first_order_std(0), c.second_order_mean(1));
        Ok::<(), RunError>(())
    })?;
    let threads = rayon::current_num_threads().max(1) as f64;
    let cells = (cfg.lat_deg.len() * cfg.az_deg.len()) as f64;
    let runs = (validity / cfg.validity_trials.max(1)) as f64;
    Ok((
        probe,
        [
            cost::Estimate {
                what: "the figure".into(),
                seconds: cells * (setup + probe.overhead_s) / threads + figure as f64 / probe.rate,
            },
            cost::Estimate {
                what: "the validity search at most".into(),
                seconds: runs * (setup + probe.overhead_s) / threads + validity as f64 / probe.rate,
            },
        ],
    ))
}

/// The latitudes of the validity map: those of the grid on a 5° step.
pub fn validity_lats(cfg: &Fig2Config) -> Vec<f64> {
    cfg.lat_deg
        .iter()
        .copied()
        .filter(|l| l.rem_euclid(5.0) == 0.0)
        .collect()
}

struct ValiditySearch {
    map: Vec<Validity>,
    ratios: Vec<f64>,
    trials: u64,
    test: FamilyTest,
}

/// The validity search: at every latitude of [`validity_lats`] and every
/// azimuth of the figure, raise the noise by factors of 2 from
/// `σ_U/(kU)` = 1e-3 and find the first level at which the Monte Carlo σ
/// or mean departs from first order.
///
/// First order predicts the σ ([`Cell::first_order_std`]) and a mean error
/// equal to the noise-free error (zero in Fig. 2's cells): the noise's
/// own mean error, ½ tr(HΣ), grows as (σ_U/(kU))² and is what first order
/// leaves out. So a level departs when the σ lies outside its interval
/// ([`FamilyTest::std_departs`]) or the mean is further from the
/// noise-free error than z standard errors ([`FamilyTest::mean_departs`]).
/// Both are decided by one [`FamilyTest`] over every comparison the search
/// could make (2 × places × panels × levels) at 5 % family-wise, so that if
/// first order held everywhere the whole map would show a spurious
/// threshold with at most 5 % probability. A place runs level by level until both
/// panels have departed: the levels above cannot change the answer. Each
/// cell keeps its own index, hence its own random streams, so the levels
/// that run give the same numbers as running them all.
fn validity(cfg: &Fig2Config, ctl: &Control) -> Result<ValiditySearch, RunError> {
    let ratios = validity_ratios();
    let trials = cfg.validity_trials;
    let lats = validity_lats(cfg);
    // One Monte Carlo run per (place, level) serves both panels.
    let places: Vec<(f64, f64)> = lats
        .iter()
        .flat_map(|&l| cfg.az_deg.iter().map(move |&a| (l, a)))
        .collect();
    let nl = ratios.len();
    let test = FamilyTest::new(
        FAMILY_ALPHA,
        (2 * places.len() * Panel::BOTH.len() * nl) as u64,
    );
    let cell_at = |p: usize, level: usize| {
        let (lat, az) = places[p];
        cell(cfg, (p * nl + level) as u64, lat, az, ratios[level])
    };
    // Per panel and place: the first level that departs, MC/first order
    // there, what departed and the normalised mean.
    type Found = Option<(usize, Option<f64>, Departure, f64)>;
    let mut found: [Vec<Found>; 2] = [vec![None; places.len()], vec![None; places.len()]];
    let mut active: Vec<usize> = (0..places.len()).collect();
    for (level, &ratio) in ratios.iter().enumerate() {
        if active.is_empty() {
            break;
        }
        let todo: Vec<Cell> = active.iter().map(|&p| cell_at(p, level)).collect();
        if let Some(p) = &ctl.progress {
            p.planned(todo.len() as u64 * trials);
        }
        let done = engine::run(&todo, cfg.seed ^ 0x5a11d17, trials, KernelChoice::Auto, ctl)?;
        for ((&p, c), r) in active.iter().zip(&todo).zip(&done) {
            for (k, f) in found.iter_mut().enumerate() {
                if f[p].is_some() {
                    continue;
                }
                let m = r.estimators[k].moments;
                let std = match c.first_order_std(k) {
                    Some(l) => test.std_departs(&m, l).unwrap_or(true),
                    None => true,
                };
                let mean = match c.noise_free_errors()[k] {
                    Ok(e) => test.mean_departs(&m, e).unwrap_or(true),
                    Err(_) => true,
                };
                let what = match (std, mean) {
                    (true, true) => Some(Departure::Both),
                    (true, false) => Some(Departure::Std),
                    (false, true) => Some(Departure::Mean),
                    (false, false) => None,
                };
                if let Some(what) = what {
                    let sd_ratio = c.first_order_std(k).zip(m.std()).map(|(l, sd)| sd / l);
                    f[p] = Some((level, sd_ratio, what, m.mean / ratio));
                }
            }
        }
        active.retain(|&p| found.iter().any(|f| f[p].is_none()));
    }
    let mut map = Vec::new();
    for panel in Panel::BOTH {
        for (p, &(lat, az)) in places.iter().enumerate() {
            let at = found[panel as usize][p];
            map.push(Validity {
                figure: panel,
                lat_deg: lat,
                az_deg: az,
                departs_at: at.map(|x| ratios[x.0]),
                ratio_there: at.and_then(|x| x.1),
                departed: at.map(|x| x.2),
                mean_there_norm: at.map(|x| x.3).filter(|v| v.is_finite()),
            });
        }
    }
    Ok(ValiditySearch {
        map,
        ratios,
        trials,
        test,
    })
}

/// First-order normalised σ of a panel's estimator at any location, for the
/// report's checks beyond the grid (negative azimuths, finer steps).
pub fn first_order_at(cfg: &Fig2Config, panel: Panel, lat_deg: f64, az_deg: f64) -> Option<f64> {
    cell(cfg, 0, lat_deg, az_deg, cfg.noise_ratio)
        .first_order_std(panel as usize)
        .map(|x| x / cfg.noise_ratio)
}

/// Monte Carlo means against the second-order prediction over a set of rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanCheck {
    /// Cells compared (where both are defined and the standard error is > 0).
    pub cells: usize,
    /// `Σ((mc_mean_norm − second_order_mean_norm)/mc_mean_se_norm)²`: χ² with `cells`
    /// degrees of freedom if the prediction is right.
    pub chi2: f64,
    /// The same against a zero mean (what first order predicts).
    pub chi2_zero: f64,
    /// Rows of largest `|z|`, `z = (mc_mean_norm − second_order_mean_norm)/mc_mean_se_norm`,
    /// largest first: (index into the rows, z).
    pub worst: Vec<(usize, f64)>,
}

impl MeanCheck {
    /// `χ²/dof`.
    pub fn chi2_per_dof(&self) -> f64 {
        self.chi2 / self.cells as f64
    }
}

/// Compares the Monte Carlo means of `rows` with their second-order mean;
/// keeps the `n_worst` largest deviations.
pub fn mean_check<'a>(
    rows: impl IntoIterator<Item = (usize, &'a Row)>,
    n_worst: usize,
) -> MeanCheck {
    let mut z = Vec::new();
    let mut chi2_zero = 0.0;
    for (i, r) in rows {
        let (Some(mc), Some(se), Some(so)) =
            (r.mc_mean_norm, r.mc_mean_se_norm, r.second_order_mean_norm)
        else {
            continue;
        };
        if se > 0.0 {
            z.push((i, (mc - so) / se));
            chi2_zero += (mc / se).powi(2);
        }
    }
    let chi2 = z.iter().map(|x| x.1 * x.1).sum();
    let cells = z.len();
    z.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
    z.truncate(n_worst);
    MeanCheck {
        cells,
        chi2,
        chi2_zero,
        worst: z,
    }
}

/// The noise level `σ_U/(kU)` at which a cell's second-order mean error
/// reaches the fraction `frac` of its first-order σ: the bias grows as
/// `(σ_U/(kU))²` and σ as `σ_U/(kU)`, so their ratio is linear in the noise.
/// `None` where there is no bias (or no σ).
///
/// # Formula
/// `frac · r · σ₁/|b₂|`, `r` the run's `σ_U/(kU)`, `σ₁` and `b₂` the row's
/// normalised first-order σ and second-order mean.
pub fn bias_reaches(row: &Row, noise_ratio: f64, frac: f64) -> Option<f64> {
    let (b, s) = (row.second_order_mean_norm?, row.first_order_std_norm?);
    (b != 0.0 && s > 0.0).then(|| frac * noise_ratio * s / b.abs())
}
