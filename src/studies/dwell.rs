//! The dwell-time trade-off: a longer dwell averages the angle random walk
//! down (σ ∝ 1/√T) but gives the rate random walk, the bias instability
//! and the drift more time to move the bias between positions, so the σ of
//! an estimate has a minimum over the dwell `T`, and its RMS (with the
//! drift's systematic error) another.
//!
//! The curve is first order, exact for the Gaussian part of the error
//! model and cheap, on a fine logarithmic grid; Monte Carlo at a subset of
//! the grid points checks it.

use serde::Serialize;

use crate::engine::{Cell, Control, KernelChoice};
use crate::estimators::{EstimatorId, Quantity};
use crate::model::imperfections::Schedule;
use crate::model::sensor::Calibration;
use crate::num::stats::{FAMILY_ALPHA, FamilyTest, Moments};
use crate::studies::StudyError;
use crate::studies::cost;
use crate::studies::spec::{CellPoint, Invalid, Param, Study};

/// What to compute.
#[derive(Debug, Clone)]
pub struct DwellRequest {
    /// Sensor, scan, schedule shape, seed and trials (one value per parameter).
    pub study: Study,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Initial azimuth, degrees.
    pub az_deg: f64,
    /// Target σ, degrees.
    pub target_deg: Option<f64>,
    /// Shortest and longest dwell per position, s.
    pub range_s: (f64, f64),
    /// First-order grid points over the range (log-spaced).
    pub points: usize,
    /// Monte Carlo at every this-many grid points (0: none).
    pub mc_every: usize,
}

impl DwellRequest {
    /// What the trade-off needs of the request: a location, a target and
    /// range that are positive, a grid of 2 to 100 000 points, and a
    /// sensor with an error that depends on the dwell.
    /// Returns the azimuth, reduced mod 360.
    fn check(&self) -> Result<f64, Invalid> {
        self.study.location("lat_deg", self.lat_deg)?;
        let az_deg = crate::studies::spec::azimuth("az_deg", self.az_deg)?;
        if let Some(t) = self.target_deg.filter(|t| !(t.is_finite() && *t > 0.0)) {
            return Err(Invalid::new("target_deg", t, "must be finite and > 0"));
        }
        let (t0, t1) = self.range_s;
        if !(t0.is_finite() && t0 > 0.0) {
            return Err(Invalid::new("min_dwell_s", t0, "must be finite and > 0"));
        }
        if !(t1.is_finite() && t1 > t0) {
            return Err(Invalid::new(
                "max_dwell_s",
                t1,
                "must be finite and > the shortest dwell",
            ));
        }
        if !(2..=100_000).contains(&self.points) {
            return Err(Invalid::new("points", self.points, "must be in 2..=100000"));
        }
        let c = self.study.cell(0);
        if !self.study.sensor_errors(&c).depends_on_dwell() {
            return Err(Invalid::new(
                "sensor",
                "no dwell-dependent error",
                format!(
                    "no error of the sensor depends on the dwell (angle random walk, bias instability, rate random walk and drift are all 0), so every dwell gives the same σ{}",
                    if c[Param::Noise] > 0.0 {
                        "; sensor.noise_deg_h is the σ of one reading (read-out noise), which does not average with the dwell"
                    } else {
                        ""
                    }
                ),
            ));
        }
        Ok(az_deg)
    }
}

/// One dwell and one estimator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DwellRow {
    /// Dwell per position (the schedule's base dwell), s.
    pub dwell_s: f64,
    /// Whole scan, first dwell to last, s.
    pub scan_s: f64,
    /// Estimator.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// First-order σ, degrees.
    pub first_order_std_deg: Option<f64>,
    /// First-order systematic error, degrees.
    pub first_order_systematic_deg: Option<f64>,
    /// `√(σ² + systematic²)`, degrees.
    pub first_order_rms_deg: Option<f64>,
    /// Monte Carlo trials (0 where none ran).
    pub trials: u64,
    /// Monte Carlo σ, degrees.
    pub mc_std_deg: Option<f64>,
    /// Its 95 % interval.
    pub mc_std_lo_deg: Option<f64>,
    /// Its 95 % interval.
    pub mc_std_hi_deg: Option<f64>,
    /// Monte Carlo mean error, degrees.
    pub mc_mean_deg: Option<f64>,
    /// Its standard error.
    pub mc_mean_se_deg: Option<f64>,
    /// Monte Carlo RMS error, degrees.
    pub mc_rms_deg: Option<f64>,
}

/// A Monte Carlo σ with its 95 % interval (kurtosis-based), degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StdInterval {
    /// The σ.
    pub mc_std_deg: f64,
    /// Lower end of its interval.
    pub mc_std_lo_deg: f64,
    /// Upper end.
    pub mc_std_hi_deg: f64,
}

/// The answer for one estimator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DwellSummary {
    /// Estimator.
    pub estimator: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// Dwell of least first-order σ, s (`None` if σ still falls at the longest dwell).
    pub optimum_dwell_s: Option<f64>,
    /// That σ, degrees (at the longest dwell if there is no interior optimum).
    pub first_order_min_std_deg: f64,
    /// Dwell of least first-order RMS (σ and drift), s.
    pub rms_optimum_dwell_s: Option<f64>,
    /// That RMS, degrees.
    pub first_order_min_rms_deg: f64,
    /// The target σ, degrees.
    pub target_deg: Option<f64>,
    /// Shortest dwell whose first-order σ meets the target, s (`None`: not reachable).
    pub dwell_for_target_s: Option<f64>,
    /// Shortest dwell whose first-order RMS (σ with the systematic errors)
    /// meets the target, s (`None`: not reachable).
    pub dwell_for_target_rms_s: Option<f64>,
    /// Monte Carlo σ at the optimum dwell, degrees, with its 95 % interval.
    pub mc_at_optimum: Option<StdInterval>,
    /// Whether first order holds at every checked dwell (`None` without
    /// Monte Carlo): no checked dwell's Monte Carlo σ departs from first
    /// order by the report's [`DwellReport::first_order_test`] (Bonferroni,
    /// 5 % family-wise over every estimator's checked dwells). Where it does
    /// not hold, the curve is outside first order's regime and only the
    /// Monte Carlo points count.
    pub first_order_holds: Option<bool>,
    /// Checked dwells where first order lies outside the plain 95 %
    /// interval (about 5 % of them by chance when first order is right).
    pub outside_95: usize,
    /// Checked dwells (Monte Carlo points) of this estimator.
    pub checked: usize,
}

/// Everything the command writes.
#[derive(Debug, Clone, Serialize)]
pub struct DwellReport {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Initial azimuth, degrees.
    pub az_deg: f64,
    /// The sensor preset, if one was named.
    pub preset: Option<String>,
    /// The sensor file that gave error terms, and which (absent without).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_file: Option<crate::studies::spec::SensorFileTerms>,
    /// Transition between positions, s.
    pub transition_s: f64,
    /// Monte Carlo trials per checked dwell.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// The test behind `first_order_holds`: one comparison per estimator
    /// and checked dwell (`None` without Monte Carlo).
    pub first_order_test: Option<FamilyTest>,
    /// Per estimator.
    pub summary: Vec<DwellSummary>,
    /// The curves.
    pub rows: Vec<DwellRow>,
}

/// The model at one dwell.
struct AtDwell {
    cell: Cell,
    truth: Calibration,
    believed: Calibration,
    scan_s: f64,
}

fn at_dwell(study: &Study, c: &CellPoint, index: u64, dwell: f64) -> Result<AtDwell, Invalid> {
    let (spec, ins, cal, lat) = study.model(c)?;
    let base = study.schedule(c, ins.scan().len())?;
    let b0 = c[Param::Dwell];
    let schedule = Schedule::new(
        base.dwell_s().iter().map(|d| d / b0 * dwell).collect(),
        base.transition_s(),
        base.order().to_vec(),
    )
    .map_err(|e| Invalid::new("schedule", "", e.to_string()))?;
    let model = study.reading_model_on(c, &ins, &spec, lat, &schedule)?;
    let cell = Cell::new(index, &ins, lat, c.az_deg, model, cal, study.estimators())
        .map_err(|e| Invalid::new("estimators", "", e.to_string()))?;
    Ok(AtDwell {
        cell,
        truth: Calibration::perfect(&spec.sensor, lat, c.az_deg),
        believed: cal,
        scan_s: schedule.duration_s(),
    })
}

/// First-order σ and systematic error of estimator `j`, radians.
fn first_order(a: &AtDwell, j: usize) -> (Option<f64>, Option<f64>) {
    (
        a.cell.first_order_std(j),
        a.cell.first_order_systematic(j, &a.truth, &a.believed),
    )
}

/// `√(σ² + systematic²)`.
fn rms(sd: f64, sys: Option<f64>) -> f64 {
    (sd * sd + sys.unwrap_or(0.0).powi(2)).sqrt()
}

/// The curve's value: σ, or the RMS with `rms`; ∞ where σ is undefined.
fn curve_value((sd, sys): (Option<f64>, Option<f64>), rms_of: bool) -> f64 {
    match sd {
        Some(s) if rms_of => rms(s, sys),
        Some(s) => s,
        None => f64::INFINITY,
    }
}

/// What [`run`] of `req` will take on this machine, timed on the model at
/// the middle of the dwell range: its first-order evaluations (the grid,
/// and at most two golden-section searches of 60 steps and two bisections
/// of 60 per estimator) and its Monte Carlo checks (every `mc_every`-th
/// dwell and each estimator's optimum).
pub fn estimate(req: &DwellRequest, ctl: &Control) -> Result<cost::Estimate, StudyError> {
    let az_deg = req.check()?;
    let study = &req.study;
    let mut c = study.cell(0);
    c.lat_deg = req.lat_deg;
    c.az_deg = az_deg;
    let mid = (req.range_s.0 * req.range_s.1).sqrt();
    let ne = study.estimators().len();
    let eval = cost::median_time(5, || {
        let a = at_dwell(study, &c, 0, mid)?;
        for j in 0..ne {
            let _ = first_order(&a, j);
        }
        Ok::<(), Invalid>(())
    })?;
    let n = req.points.max(2);
    let searches = 2 * 120 + if req.target_deg.is_some() { 2 * 60 } else { 0 };
    let evals = (n + ne * searches) as f64;
    let checks = if req.mc_every > 0 {
        (n.div_ceil(req.mc_every) + ne) as u64
    } else {
        0
    };
    let trials = if checks > 0 { study.trials() } else { 0 };
    let mc = if checks > 0 && trials > 0 {
        let a = at_dwell(study, &c, 0, mid)?;
        cost::probe(&a.cell, study.seed(), checks * trials, ctl)?.seconds(checks, trials)
            + checks as f64 * eval
    } else {
        0.0
    };
    Ok(cost::Estimate {
        what: format!(
            "dwell: first order at {n} dwells and in its searches, Monte Carlo of {trials} trials at {checks} dwells"
        ),
        seconds: evals * eval + mc,
    })
}

/// Runs the trade-off.
pub fn run(req: &DwellRequest, ctl: &Control) -> Result<DwellReport, StudyError> {
    let az_deg = req.check()?;
    let study = &req.study;
    if study.scan_spec().kind == crate::studies::spec::ScanKind::Carousel {
        return Err(Invalid::new(
            "scan.kind",
            "carousel",
            "dwell varies the dwell per position, and a carousel holds none: its samples follow one another (compare carousels of other schedule.duration_s with point or schemes)",
        )
        .into());
    }
    let mut c = study.cell(0);
    c.lat_deg = req.lat_deg;
    c.az_deg = az_deg;
    let (t0, t1) = req.range_s;
    let n = req.points.max(2);
    let grid: Vec<f64> = (0..n)
        .map(|i| t0 * libm::pow(t1 / t0, i as f64 / (n - 1) as f64))
        .collect();
    let ne = study.estimators().len();
    // First order on the grid.
    let mut lin = vec![Vec::with_capacity(n); ne];
    let mut scan_s = Vec::with_capacity(n);
    for &t in &grid {
        let a = at_dwell(study, &c, 0, t)?;
        scan_s.push(a.scan_s);
        for (j, l) in lin.iter_mut().enumerate() {
            l.push(first_order(&a, j));
        }
    }
    // Per estimator: optimum of σ and of RMS, refined by golden section in ln T.
    let sd_at = |j: usize, t: f64, rms: bool| -> f64 {
        let Ok(a) = at_dwell(study, &c, 0, t) else {
            return f64::INFINITY;
        };
        curve_value(first_order(&a, j), rms)
    };
    let value = |j: usize, i: usize, rms: bool| -> f64 { curve_value(lin[j][i], rms) };
    let optimum = |j: usize, rms: bool| -> (Option<f64>, f64) {
        let (imin, vmin) = (0..n)
            .map(|i| (i, value(j, i, rms)))
            .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        if imin == 0 || imin == n - 1 || !vmin.is_finite() {
            return (None, vmin);
        }
        // One model a step (60 steps shrink the bracket 10¹²-fold).
        let (x, v) = crate::num::solve::golden_min(
            |x| sd_at(j, libm::exp(x), rms),
            libm::log(grid[imin - 1]),
            libm::log(grid[imin + 1]),
            60,
        );
        (Some(libm::exp(x)), v.min(vmin))
    };
    let mut summary = Vec::new();
    let mut mc_dwells: Vec<f64> = if req.mc_every > 0 {
        grid.iter().step_by(req.mc_every).copied().collect()
    } else {
        Vec::new()
    };
    for j in 0..ne {
        let (opt, min_sd) = optimum(j, false);
        let (rms_opt, min_rms) = optimum(j, true);
        // Shortest dwell meeting the target: the first grid crossing, bisected.
        let target_dwell = |rms: bool| {
            req.target_deg.and_then(|target| {
                let tr = target.to_radians();
                let i = (0..n).find(|&i| value(j, i, rms) <= tr)?;
                if i == 0 {
                    return Some(grid[0]);
                }
                let b = crate::num::solve::bisect(
                    |m| sd_at(j, libm::exp(m), rms) <= tr,
                    libm::log(grid[i - 1]),
                    libm::log(grid[i]),
                    60,
                );
                Some(libm::exp(b))
            })
        };
        if let Some(t) = opt {
            mc_dwells.push(t);
        }
        summary.push(DwellSummary {
            estimator: study.estimators()[j],
            quantity: study.estimators()[j].quantity(),
            optimum_dwell_s: opt,
            first_order_min_std_deg: min_sd.to_degrees(),
            rms_optimum_dwell_s: rms_opt,
            first_order_min_rms_deg: min_rms.to_degrees(),
            target_deg: req.target_deg,
            dwell_for_target_s: target_dwell(false),
            dwell_for_target_rms_s: target_dwell(true),
            mc_at_optimum: None,
            first_order_holds: None,
            outside_95: 0,
            checked: 0,
        });
    }
    // Monte Carlo where asked, each dwell its own cell index (own streams).
    let trials = if req.mc_every > 0 { study.trials() } else { 0 };
    let mut rows = Vec::new();
    let mut mc_results = Vec::new();
    for (k, &t) in mc_dwells.iter().enumerate() {
        let a = at_dwell(study, &c, k as u64, t)?;
        let r = a.cell.run(study.seed(), trials, KernelChoice::Auto, ctl)?;
        mc_results.push((t, a, r));
    }
    for (i, &t) in grid.iter().enumerate() {
        let mc = mc_results.iter().find(|m| m.0 == t);
        for (j, (l, &id)) in lin.iter().zip(study.estimators()).enumerate() {
            let (sd, sys) = l[i];
            rows.push(row(
                t,
                scan_s[i],
                id,
                sd,
                sys,
                mc.map(|m| &m.2.estimators[j]),
            ));
        }
    }
    for (t, a, r) in &mc_results {
        if grid.contains(t) {
            continue;
        }
        for (j, sm) in summary.iter_mut().enumerate() {
            let (sd, sys) = first_order(a, j);
            rows.push(row(
                *t,
                a.scan_s,
                study.estimators()[j],
                sd,
                sys,
                Some(&r.estimators[j]),
            ));
            if sm.optimum_dwell_s == Some(*t) {
                let m = r.estimators[j].moments;
                sm.mc_at_optimum = m.std().zip(m.std_ci95()).map(|(s, (lo, hi))| StdInterval {
                    mc_std_deg: s.to_degrees(),
                    mc_std_lo_deg: lo.to_degrees(),
                    mc_std_hi_deg: hi.to_degrees(),
                });
            }
        }
    }
    // Every (estimator, checked dwell) with a first-order σ and a Monte
    // Carlo interval is one comparison of the family.
    let compared: Vec<(usize, Moments, f64)> = mc_results
        .iter()
        .flat_map(|(_, a, r)| {
            (0..ne).filter_map(move |j| {
                let m = r.estimators[j].moments;
                let lin = first_order(a, j).0?;
                m.std_ci95().map(|_| (j, m, lin))
            })
        })
        .collect();
    let test =
        (!mc_results.is_empty()).then(|| FamilyTest::new(FAMILY_ALPHA, compared.len() as u64));
    if let Some(test) = test {
        for (j, sm) in summary.iter_mut().enumerate() {
            let mine: Vec<&(usize, Moments, f64)> = compared.iter().filter(|c| c.0 == j).collect();
            sm.checked = mine.len();
            sm.outside_95 = mine
                .iter()
                .filter(|c| c.1.std_ci95().is_some_and(|(lo, hi)| c.2 < lo || c.2 > hi))
                .count();
            sm.first_order_holds = (!mine.is_empty()).then(|| {
                mine.iter()
                    .all(|c| test.std_departs(&c.1, c.2) == Some(false))
            });
        }
    }
    rows.sort_by(|a, b| {
        (a.estimator.name(), a.dwell_s)
            .partial_cmp(&(b.estimator.name(), b.dwell_s))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(DwellReport {
        lat_deg: req.lat_deg,
        az_deg,
        preset: study.preset().map(str::to_string),
        sensor_file: study.sensor_file().cloned(),
        transition_s: c[Param::Transition],
        trials,
        seed: study.seed(),
        first_order_test: test,
        summary,
        rows,
    })
}

fn row(
    t: f64,
    scan_s: f64,
    id: EstimatorId,
    sd: Option<f64>,
    sys: Option<f64>,
    mc: Option<&crate::engine::EstimatorStats>,
) -> DwellRow {
    let deg = |x: Option<f64>| x.map(f64::to_degrees);
    let m = mc.map(|s| s.moments);
    let ci = m.and_then(|m| m.std_ci95());
    DwellRow {
        dwell_s: t,
        scan_s,
        estimator: id,
        quantity: id.quantity(),
        first_order_std_deg: deg(sd),
        first_order_systematic_deg: deg(sys),
        first_order_rms_deg: deg(sd.map(|s| rms(s, sys))),
        trials: mc.map_or(0, |s| s.trials),
        mc_std_deg: deg(m.and_then(|m| m.std())),
        mc_std_lo_deg: deg(ci.map(|c| c.0)),
        mc_std_hi_deg: deg(ci.map(|c| c.1)),
        mc_mean_deg: deg(m.filter(|m| m.n > 0).map(|m| m.mean)),
        mc_mean_se_deg: deg(m.and_then(|m| m.mean_se())),
        mc_rms_deg: deg(m.and_then(|m| m.rms())),
    }
}
