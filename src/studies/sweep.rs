//! Trade studies: every cell of a [`Study`], optionally one shard of them,
//! and the merge of shards into what one run would have written.

use serde::{Deserialize, Serialize};

use crate::engine::{self, Cell, CellResult, Control, KernelChoice};
use crate::estimators::{EstimatorId, Quantity};
use crate::model::earth::EARTH_RATE_RAD_S;
use crate::model::sensor::Calibration;
use crate::num::stats::{FAMILY_ALPHA, FamilyTest};
use crate::propagation::published;
use crate::studies::StudyError;
use crate::studies::cost;
use crate::studies::spec::{Invalid, Shown, Study};

/// A deterministic share of the cells: cell `i` belongs to shard
/// `i mod n + 1`, so every shard gets cells from the whole grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1..=n.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// Parses `K/N` with 1 ≤ K ≤ N.
    ///
    /// ```
    /// use gyrolat::studies::sweep::Shard;
    /// assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
    /// assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err() && Shard::parse("3").is_err());
    /// ```
    pub fn parse(s: &str) -> Result<Self, Invalid> {
        let bad = || Invalid::new("shard", s, "must be K/N with integers 1 <= K <= N");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// The shard a Slurm job array asks for: task `(SLURM_ARRAY_TASK_ID −
    /// SLURM_ARRAY_TASK_MIN)/SLURM_ARRAY_TASK_STEP + 1` of
    /// `SLURM_ARRAY_TASK_COUNT`; `None` outside an array.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, Invalid> {
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let min = var("SLURM_ARRAY_TASK_MIN").unwrap_or_else(|| "0".into());
        let step = var("SLURM_ARRAY_TASK_STEP").unwrap_or_else(|| "1".into());
        let num = |name: &str, v: &str| {
            v.trim()
                .parse::<u64>()
                .map_err(|_| Invalid::new(name, v, "must be a non-negative integer"))
        };
        let (id, count, min) = (
            num("SLURM_ARRAY_TASK_ID", &id)?,
            num("SLURM_ARRAY_TASK_COUNT", &count)?,
            num("SLURM_ARRAY_TASK_MIN", &min)?,
        );
        let step = num("SLURM_ARRAY_TASK_STEP", &step)?.max(1);
        let k = id
            .checked_sub(min)
            .filter(|d| d % step == 0)
            .map(|d| d / step + 1)
            .filter(|&k| k <= count && count > 0);
        match k {
            Some(k) => Ok(Some(Self { k, n: count })),
            None => Err(Invalid::new(
                "SLURM_ARRAY_TASK_ID",
                id,
                format!(
                    "must be SLURM_ARRAY_TASK_MIN ({min}) + i * SLURM_ARRAY_TASK_STEP ({step}) with i < SLURM_ARRAY_TASK_COUNT ({count})"
                ),
            )),
        }
    }

    /// Whether cell `index` is this shard's.
    pub fn owns(&self, index: u64) -> bool {
        index % self.n == self.k - 1
    }

    /// How many of `cells_total` cells this shard owns.
    pub fn cells_of(&self, cells_total: u64) -> u64 {
        if self.k > cells_total {
            0
        } else {
            (cells_total - self.k) / self.n + 1
        }
    }

    /// Checks that this split of the study's `n_cells` cells gives every
    /// shard a cell (`N <= cells`): an empty shard is refused when it would
    /// run, not when its output is merged. `key = value` names where the
    /// split came from (`--shard = K/N`, or `SLURM_ARRAY_TASK_COUNT = N`).
    pub fn check_split(&self, key: &str, value: impl Shown, n_cells: u64) -> Result<(), Invalid> {
        if self.n <= n_cells {
            return Ok(());
        }
        Err(Invalid::new(
            key,
            value,
            format!(
                "shard {}/{} of a study of {n_cells} cells: a split into more shards than cells leaves some empty; use at most {n_cells}",
                self.k, self.n
            ),
        ))
    }
}

/// The Slurm array task a shard ran as: what a manifest records so that
/// `merge` can name the task of each missing shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlurmTask {
    /// `SLURM_ARRAY_TASK_ID`.
    pub id: u64,
    /// `SLURM_ARRAY_TASK_MIN`.
    pub min: u64,
    /// `SLURM_ARRAY_TASK_STEP`.
    pub step: u64,
}

impl SlurmTask {
    /// The task of the array that runs this `shard`, if `var` (the
    /// environment) holds a valid Slurm array ([`Shard::from_slurm`]).
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Option<Self> {
        let num = |k: &str, default: Option<u64>| {
            var(k).map_or(default, |v| v.trim().parse::<u64>().ok())
        };
        Some(Self {
            id: num("SLURM_ARRAY_TASK_ID", None)?,
            min: num("SLURM_ARRAY_TASK_MIN", Some(0))?,
            step: num("SLURM_ARRAY_TASK_STEP", Some(1))?.max(1),
        })
    }

    /// The array task id of shard `k` of the same array.
    pub fn task_of(&self, k: u64) -> Option<u64> {
        self.step
            .checked_mul(k.checked_sub(1)?)?
            .checked_add(self.min)
    }
}

/// The Monte Carlo cell of study cell `index`.
pub fn cell(study: &Study, index: u64) -> Result<Cell, Invalid> {
    let c = study.cell(index);
    let (spec, ins, cal, lat) = study.model(&c)?;
    let model = study.reading_model(&c, &ins, &spec, lat)?;
    Cell::new(index, &ins, lat, c.az_deg, model, cal, study.estimators())
        .map_err(|e| Invalid::new("estimators", "", e.to_string()))
}

/// How a sweep runs in bounded memory: its cells are built, run and
/// reduced to results and rows `chunk` at a time, and dropped; what stays
/// is the output. [`Plan::bytes`] is the memory that takes, estimated
/// before anything starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Cells to run (the shard's).
    pub cells: u64,
    /// Cells built at a time.
    pub chunk: u64,
    /// Peak bytes of one cell being built and run.
    pub cell_bytes: u64,
    /// Bytes of the results, rows and files of all cells.
    pub output_bytes: u64,
}

/// Most cells built at a time: enough to keep any node's threads busy on
/// one-batch cells.
const MAX_CHUNK: u64 = 1024;

/// Bytes the cells in flight may take where the available memory is unknown.
const UNKNOWN_ROOM: u64 = 2 << 30;

/// Bytes of one row (a cell and an estimator) of the output, held at
/// once: the row, its line of `sweep.csv`, its entry of `cells.json` and
/// the result it comes from (measured: 1.13–1.17 kB of peak resident
/// memory per row at the tactical FOG preset's 4 systematic keys).
fn row_bytes(study: &Study) -> u64 {
    let keys = study.systematic_keys().len() as u64;
    let swept = study.swept().count() as u64;
    let plots = if study.plots() { 200 } else { 0 };
    900 + 80 * keys + 40 * swept + plots
}

impl Plan {
    /// The plan for `cells` cells of `study` on `threads` threads when
    /// `available` bytes (if known) may be used: as many cells at a time
    /// as fit in half of what the output leaves.
    pub fn new(study: &Study, cells: u64, threads: usize, available: Option<u64>) -> Self {
        let cell_bytes = study.cell_bytes(threads);
        let output_bytes = cells
            .saturating_mul(study.estimators().len() as u64)
            .saturating_mul(row_bytes(study));
        // Unknown memory: assume a modest machine's for the cells in flight.
        let room = available.map_or(UNKNOWN_ROOM, |a| a.saturating_sub(output_bytes) / 2);
        let fit = room / cell_bytes.max(1);
        Self {
            cells,
            chunk: fit.clamp(1, MAX_CHUNK).min(cells.max(1)),
            cell_bytes,
            output_bytes,
        }
    }

    /// Estimated peak memory of the run, bytes.
    pub fn bytes(&self) -> u64 {
        self.output_bytes
            .saturating_add(self.chunk.saturating_mul(self.cell_bytes))
    }
}

/// A sweep's results and rows, in cell order.
#[derive(Debug, Clone, PartialEq)]
pub struct Swept {
    /// Each cell's Monte Carlo statistics.
    pub results: Vec<CellResult>,
    /// The rows of `sweep.csv`.
    pub rows: Vec<Row>,
}

/// Runs the study's cells (one shard of them, if given), in cell order,
/// `plan.chunk` cells at a time: built in parallel, run, turned into rows
/// and dropped. The results do not depend on the chunk (each cell's random
/// streams depend only on the seed and its index); the stop flag is
/// polled while cells are built, as while they run.
pub fn run(
    study: &Study,
    shard: Option<Shard>,
    plan: &Plan,
    ctl: &Control,
) -> Result<Swept, StudyError> {
    use rayon::prelude::*;
    let owned: Vec<u64> = (0..study.n_cells())
        .filter(|&i| shard.is_none_or(|s| s.owns(i)))
        .collect();
    let mut out = Swept {
        results: Vec::with_capacity(owned.len()),
        rows: Vec::new(),
    };
    for idx in owned.chunks(plan.chunk.max(1) as usize) {
        let cells = idx
            .par_iter()
            .map(|&i| {
                if ctl.stopped() {
                    return Err(StudyError::Run(engine::RunError::Interrupted));
                }
                Ok(cell(study, i)?)
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let results = engine::run(
            &cells,
            study.seed(),
            study.trials(),
            KernelChoice::Auto,
            ctl,
        )?;
        let rows = cells
            .par_iter()
            .zip(&results)
            .map(|(c, r)| rows_of(study, c, r))
            .collect::<Result<Vec<_>, _>>()?;
        out.rows.extend(rows.into_iter().flatten());
        out.results.extend(results);
    }
    Ok(out)
}

/// Shards `ks` of `n` as `2/4, 4/4`, the first 20 and a count of the rest.
pub fn list_shards(ks: &[u64], n: u64) -> String {
    let mut parts: Vec<String> = ks.iter().take(20).map(|k| format!("{k}/{n}")).collect();
    if ks.len() > 20 {
        parts.push(format!("and {} more", ks.len() - 20));
    }
    parts.join(", ")
}

/// One row of `sweep.csv`: a cell and an estimator. Angles in degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Cell index.
    pub cell: u64,
    /// Estimator.
    pub estimator: EstimatorId,
    /// Azimuth or latitude.
    pub quantity: Quantity,
    /// Latitude.
    pub lat_deg: f64,
    /// Initial azimuth.
    pub az_deg: f64,
    /// The swept parameters' values, in the study's column order.
    pub params: Vec<f64>,
    /// Trials.
    pub trials: u64,
    /// Undefined trials.
    pub undefined: u64,
    /// Mean error.
    pub mc_mean_deg: Option<f64>,
    /// Its standard error.
    pub mc_mean_se_deg: Option<f64>,
    /// Standard deviation of the error.
    pub mc_std_deg: Option<f64>,
    /// 95 % interval of `std_deg`.
    pub mc_std_lo_deg: Option<f64>,
    /// 95 % interval of `std_deg`.
    pub mc_std_hi_deg: Option<f64>,
    /// Root mean square error.
    pub mc_rms_deg: Option<f64>,
    /// Largest |error|.
    pub mc_max_abs_err_deg: Option<f64>,
    /// Error on the noise-free readings (the exact systematic error).
    pub noise_free_err_deg: Option<f64>,
    /// First-order σ.
    pub first_order_std_deg: Option<f64>,
    /// First-order systematic error: from the calibration errors plus the
    /// sum of every systematic sensor and scan error's sensitivity times its value.
    pub first_order_systematic_deg: Option<f64>,
    /// First-order systematic error from each of the study's systematic
    /// sensor and scan errors ([`Study::systematic_keys`]), in that order.
    pub first_order_systematic_by_deg: Vec<Option<f64>>,
    /// The sensitivity to each of them: degrees per unit of its key.
    pub sensitivity_deg_per_unit: Vec<Option<f64>>,
    /// Published σ, eq. (10) for `eq7`, (12) for `eq9` (may be `inf`).
    pub published_std_deg: Option<f64>,
    /// Whether first order holds: first-order σ inside the Monte Carlo σ's
    /// interval at the Bonferroni-corrected level of [`flag_test`] (5 %
    /// family-wise over the study's cells × estimators), so that a run where
    /// first order is right everywhere flags no row with 95 % probability.
    /// `false`: first order has stopped describing this cell's σ.
    pub first_order_in_ci: Option<bool>,
    /// Second-order mean error the random errors cause, `½ tr(HΣ)`
    /// ([`Cell::second_order_mean`]).
    pub second_order_mean_deg: Option<f64>,
    /// The expected error: the noise-free error (the exact systematic
    /// error) plus the second-order mean error.
    pub expected_mean_deg: Option<f64>,
}

/// The test behind `first_order_in_ci`: each (cell, estimator) of the study is
/// one comparison of a family of `cells × estimators` at family-wise rate
/// [`FAMILY_ALPHA`]. The family is the whole study's, not a shard's, so a
/// shard flags exactly the rows the whole run flags.
pub fn flag_test(study: &Study) -> FamilyTest {
    FamilyTest::new(
        FAMILY_ALPHA,
        study.n_cells() * study.estimators().len() as u64,
    )
}

/// The rows of computed cells (each cell built again for its first-order
/// theory, one at a time).
pub fn rows(study: &Study, results: &[CellResult]) -> Result<Vec<Row>, Invalid> {
    let mut out = Vec::new();
    for r in results {
        out.extend(rows_of(study, &cell(study, r.index)?, r)?);
    }
    Ok(out)
}

/// What a run of `n_run` cells of `study` will take on this machine. The
/// cells' set-up is timed on up to 16 cells spread over the study (swept
/// parameters can make cells differ: a ring's size, a sensor grade), built,
/// run for one trial and given their rows (first-order theory) on the pool
/// and kept alive together, as a chunk of the run is, so that their memory
/// is as fresh as the run's (the median of at least three such chunks);
/// the trial rate is probed on the study's first
/// and last cells ([`cost::probe`]), and their mean time per trial applied
/// to every cell.
pub fn estimate(study: &Study, n_run: u64, ctl: &Control) -> Result<cost::Estimate, StudyError> {
    use rayon::prelude::*;
    let n = study.n_cells().max(1);
    let k = n.min(16);
    let idx: Vec<u64> = (0..k).map(|i| i * (n - 1) / (k - 1).max(1)).collect();
    let chunk = || -> Result<f64, StudyError> {
        let t0 = std::time::Instant::now();
        let built = idx
            .par_iter()
            .map(|&i| {
                let c = cell(study, i)?;
                let r = c.run(study.seed(), 1, KernelChoice::Auto, ctl)?;
                Ok((c, r))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let rows = built
            .par_iter()
            .map(|(c, r)| rows_of(study, c, r))
            .collect::<Result<Vec<_>, _>>()?;
        let dt = t0.elapsed().as_secs_f64();
        drop((built, rows));
        Ok(dt)
    };
    // Chunks until 0.1 s is timed (at most 9), and their median: a moment
    // of load from elsewhere, multiplied by the study's cells, would be
    // the estimate otherwise.
    let mut times = Vec::new();
    while times.len() < 9 && (times.len() < 3 || times.iter().sum::<f64>() < 0.1) {
        times.push(chunk()?);
    }
    times.sort_by(f64::total_cmp);
    let setup = times[times.len() / 2] / k as f64;
    let budget = n_run.saturating_mul(study.trials());
    let mut per_trial = Vec::new();
    for i in if n == 1 { vec![0] } else { vec![0, n - 1] } {
        let probe = cost::probe(&cell(study, i)?, study.seed(), budget, ctl)?;
        per_trial.push(1.0 / probe.rate);
    }
    let per_trial = per_trial.iter().sum::<f64>() / per_trial.len() as f64;
    Ok(cost::Estimate {
        what: format!("{n_run} cells x {} trials", study.trials()),
        seconds: n_run as f64 * (setup + study.trials() as f64 * per_trial),
    })
}

/// The rows of one cell `c` of the study and its result `r`.
pub fn rows_of(study: &Study, c: &Cell, r: &CellResult) -> Result<Vec<Row>, Invalid> {
    let test = flag_test(study);
    let swept: Vec<_> = study.swept().map(|(p, _)| p).collect();
    let sys_keys = study.systematic_keys();
    let mut out = Vec::new();
    {
        let point = study.cell(r.index);
        let (spec, _, believed, lat) = study.model(&point)?;
        let truth = Calibration::perfect(&spec.sensor, lat, point.az_deg);
        let ratio = c
            .uniform_sigma()
            .map(|s| s / (spec.sensor.scale_factor().abs() * EARTH_RATE_RAD_S));
        for (j, (e, st)) in c.estimators().iter().zip(&r.estimators).enumerate() {
            let m = st.moments;
            let lin = c.first_order_std(j);
            let sens = c.sensitivities(j);
            // One value per systematic key of the study, degrees.
            type Sens = (String, f64, f64, f64);
            let per_key = |f: &dyn Fn(&Sens) -> f64| -> Vec<Option<f64>> {
                sys_keys
                    .iter()
                    .map(|k| {
                        let s = sens.as_ref()?;
                        Some(s.iter().find(|x| x.0 == *k).map_or(0.0, f).to_degrees())
                    })
                    .collect()
            };
            let ci = m.std_ci95();
            let deg = |x: Option<f64>| x.map(f64::to_degrees);
            let so = c.second_order_mean(j);
            out.push(Row {
                cell: r.index,
                estimator: e.id(),
                quantity: e.id().quantity(),
                lat_deg: point.lat_deg,
                az_deg: point.az_deg,
                params: swept.iter().map(|&p| point[p]).collect(),
                trials: st.trials,
                undefined: st.undefined,
                mc_mean_deg: deg((m.n > 0).then_some(m.mean)),
                mc_mean_se_deg: deg(m.mean_se()),
                mc_std_deg: deg(m.std()),
                mc_std_lo_deg: deg(ci.map(|c| c.0)),
                mc_std_hi_deg: deg(ci.map(|c| c.1)),
                mc_rms_deg: deg(m.rms()),
                mc_max_abs_err_deg: deg((m.n > 0).then_some(m.max_abs)),
                noise_free_err_deg: deg(st.noise_free_error.ok()),
                first_order_std_deg: deg(lin),
                first_order_systematic_deg: deg(c.first_order_systematic(j, &truth, &believed)),
                first_order_systematic_by_deg: per_key(&|x| x.3),
                sensitivity_deg_per_unit: per_key(&|x| x.2),
                published_std_deg: ratio
                    .and_then(|ratio| {
                        published::sigma(
                            e.id(),
                            point.lat_deg,
                            point.az_deg,
                            published::C_PUBLISHED,
                            ratio,
                        )
                    })
                    .map(f64::to_degrees),
                first_order_in_ci: match lin {
                    Some(l) if l > 0.0 => test.std_departs(&m, l).map(|d| !d),
                    _ => None,
                },
                second_order_mean_deg: deg(so),
                expected_mean_deg: deg(st.noise_free_error.ok().zip(so).map(|(a, b)| a + b)),
            });
        }
    }
    Ok(out)
}

/// Checks one shard's results against the study they claim to be of:
/// each cell inside the study and the shard's, in increasing order, with
/// the study's estimators in the study's order, its trials, and moments a
/// run can give (finite; `n + undefined = trials`; `m2, m4, max_abs >= 0`).
pub fn check_cells(study: &Study, shard: Shard, cells: &[CellResult]) -> Result<(), Invalid> {
    let n_cells = study.n_cells();
    let names: Vec<&str> = study.estimators().iter().map(|e| e.name()).collect();
    let mut last = None;
    for c in cells {
        let at = format!("cell {}", c.index);
        if c.index >= n_cells || !shard.owns(c.index) {
            return Err(Invalid::new(
                "index",
                c.index,
                format!(
                    "not a cell of shard {}/{} of the study's {n_cells} cells",
                    shard.k, shard.n
                ),
            ));
        }
        if last.is_some_and(|l| c.index <= l) {
            return Err(Invalid::new(
                at,
                "given twice or out of order",
                "cells must be in increasing order",
            ));
        }
        last = Some(c.index);
        let ids: Vec<&str> = c.estimators.iter().map(|e| e.id.name()).collect();
        if ids != names {
            return Err(Invalid::new(
                format!("{at} estimators"),
                format!("[{}]", ids.join(", ")),
                format!("the study's are [{}], in that order", names.join(", ")),
            ));
        }
        for e in &c.estimators {
            let m = &e.moments;
            let key = format!("{at} {}", e.id.name());
            let bad = |what: &str, v: &dyn Shown, allowed: String| {
                Err(Invalid::new(format!("{key} {what}"), v, allowed))
            };
            if e.quantity != e.id.quantity() {
                return bad(
                    "quantity",
                    &e.quantity.to_string(),
                    format!("{} estimates {}", e.id.name(), e.id.quantity()),
                );
            }
            if e.trials != study.trials() {
                return bad(
                    "trials",
                    &e.trials,
                    format!("the study runs {} per cell", study.trials()),
                );
            }
            if m.n.checked_add(e.undefined) != Some(e.trials) {
                return bad(
                    "moments.n",
                    &m.n,
                    format!(
                        "plus {} undefined must be the {} trials",
                        e.undefined, e.trials
                    ),
                );
            }
            let values = [
                ("mean", m.mean),
                ("m2", m.m2),
                ("m3", m.m3),
                ("m4", m.m4),
                ("max_abs", m.max_abs),
            ];
            for (what, v) in values {
                if !v.is_finite() {
                    return bad(&format!("moments.{what}"), &v, "must be finite".into());
                }
            }
            for (what, v) in [("m2", m.m2), ("m4", m.m4), ("max_abs", m.max_abs)] {
                if v < 0.0 {
                    return bad(&format!("moments.{what}"), &v, "must be >= 0".into());
                }
            }
            if let Ok(x) = e.noise_free_error
                && !x.is_finite()
            {
                return bad("noise_free_error", &x, "must be finite".into());
            }
        }
    }
    Ok(())
}

/// The shards `1..=n` not in `given`, in order.
pub fn missing_shards(n: u64, given: &[Shard]) -> Vec<u64> {
    let mut ks: Vec<u64> = given.iter().filter(|s| s.n == n).map(|s| s.k).collect();
    ks.sort_unstable();
    let mut missing = Vec::new();
    let mut next = 1;
    for k in ks.into_iter().chain([n + 1]) {
        missing.extend(next..k.min(n + 1));
        next = next.max(k + 1);
    }
    missing
}

/// Combines shards' results into the whole run's, in cell order, checking
/// that every cell is there exactly once. The shards must have been read
/// with their splits bounded (`N <=` the study's cells, which is at most
/// [`crate::studies::spec::MAX_CELLS`]).
pub fn merge(
    study: &Study,
    shards: Vec<(Shard, Vec<CellResult>)>,
) -> Result<Vec<CellResult>, Invalid> {
    let n = shards.first().map_or(0, |s| s.0.n);
    let n_cells = study.n_cells();
    let mut seen = std::collections::BTreeSet::new();
    for (s, _) in &shards {
        if s.n != n {
            return Err(Invalid::new(
                "merge",
                format!("shard {}/{}", s.k, s.n),
                format!("all shards must be of the same split (/{n})"),
            ));
        }
        if s.n > n_cells || s.k == 0 || s.k > s.n {
            return Err(Invalid::new(
                "merge",
                format!("shard {}/{}", s.k, s.n),
                format!("not a split of the study's {n_cells} cells"),
            ));
        }
        if !seen.insert(s.k) {
            return Err(Invalid::new(
                "merge",
                format!("shard {}/{}", s.k, s.n),
                "given twice",
            ));
        }
    }
    let given: Vec<Shard> = shards.iter().map(|s| s.0).collect();
    let missing = missing_shards(n, &given);
    if !missing.is_empty() {
        return Err(Invalid::new("merge", list_shards(&missing, n), "missing"));
    }
    let mut all: Vec<CellResult> = shards.into_iter().flat_map(|(_, r)| r).collect();
    all.sort_by_key(|r| r.index);
    let expected = study.n_cells();
    if all.len() as u64 != expected || all.iter().enumerate().any(|(i, r)| r.index != i as u64) {
        return Err(Invalid::new(
            "merge",
            format!("{} cells", all.len()),
            format!("the shards must hold cells 0..{expected} once each"),
        ));
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::study_file::StudyFile;

    #[test]
    fn shards_own_their_cells_and_name_the_missing() {
        let s = Shard { k: 3, n: 4 };
        assert_eq!(s.cells_of(16), 4);
        assert_eq!(s.cells_of(10), 2); // cells 2 and 6
        assert_eq!(Shard { k: 5, n: 5 }.cells_of(4), 0);
        assert!(
            Shard { k: 1, n: 17 }
                .check_split("shard", "1/17", 16)
                .is_err()
        );
        assert!(
            Shard { k: 16, n: 16 }
                .check_split("shard", "16/16", 16)
                .is_ok()
        );
        let given = [Shard { k: 1, n: 4 }, Shard { k: 3, n: 4 }];
        assert_eq!(missing_shards(4, &given), [2, 4]);
        assert_eq!(missing_shards(2, &[Shard { k: 2, n: 2 }]), [1]);
        assert!(missing_shards(1, &[Shard { k: 1, n: 1 }]).is_empty());
        assert_eq!(list_shards(&[2, 4], 4), "2/4, 4/4");
        // --array=10-16:2 is tasks 10, 12, 14, 16.
        let t = SlurmTask {
            id: 12,
            min: 10,
            step: 2,
        };
        assert_eq!(t.task_of(4), Some(16));
    }

    #[test]
    fn plans_fit_the_cells_in_flight_into_the_memory_left() {
        let ring = StudyFile::parse(
            "trials = 10\nestimators = [\"lsq_az\"]\n[grid]\nlat_deg = [10, 20]\naz_deg = [0, 1, 2, 3]\n\
             [sensor]\npreset = \"tactical_fog\"\n[scan]\nkind = \"ring\"\nring_positions = 1000\n",
            "t",
        )
        .unwrap()
        .study(true)
        .unwrap();
        let cell = ring.cell_bytes(1);
        // (5 random sources + 4) covariances of 1002 readings.
        assert!(
            cell > 9 * 1002 * 1002 * 8 && cell < 10 * 1002 * 1002 * 8,
            "{cell}"
        );
        let p = Plan::new(&ring, 8, 1, Some(10 * cell));
        assert_eq!(p.chunk, 4); // half of the memory left by the output
        assert!(p.bytes() < 10 * cell);
        assert_eq!(Plan::new(&ring, 8, 1, Some(1)).chunk, 1);
        assert_eq!(Plan::new(&ring, 3, 1, None).chunk, 3);
    }

    #[test]
    fn tampered_cells_are_named() {
        let study = StudyFile::parse(
            "trials = 50\nestimators = [\"eq7\", \"eq9\"]\n[grid]\nlat_deg = [10, 20]\naz_deg = 0\n\
             [sensor]\nnoise_deg_h = 0.01\n",
            "t",
        )
        .unwrap()
        .study(true)
        .unwrap();
        let plan = Plan::new(&study, 2, 1, None);
        let all = run(&study, None, &plan, &Control::default())
            .unwrap()
            .results;
        let whole = Shard { k: 1, n: 1 };
        assert!(check_cells(&study, whole, &all).is_ok());
        let mut bad = all.clone();
        bad[1].estimators.swap(0, 1);
        let e = check_cells(&study, whole, &bad).unwrap_err().to_string();
        assert!(e.starts_with("cell 1 estimators = [eq9, eq7]"), "{e}");
        let mut bad = all.clone();
        bad[0].estimators[0].moments.n -= 1;
        assert!(check_cells(&study, whole, &bad).is_err());
        let mut bad = all.clone();
        bad[0].estimators[1].moments.m4 = f64::NAN;
        assert!(check_cells(&study, whole, &bad).is_err());
        let bad = vec![all[1].clone(), all[0].clone()];
        assert!(check_cells(&study, whole, &bad).is_err());
        assert!(check_cells(&study, Shard { k: 2, n: 2 }, &all).is_err());
    }
}
