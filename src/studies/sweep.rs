//! Trade studies: every cell of a [`Study`], optionally one shard of them,
//! and the merge of shards into what one run would have written.

use serde::{Deserialize, Serialize};

use crate::engine::{self, Cell, CellResult, Control, Engine};
use crate::estimators::{EstimatorId, Quantity};
use crate::model::earth::EARTH_RATE_RAD_S;
use crate::model::sensor::Calibration;
use crate::num::stats::{FAMILY_ALPHA, FamilyTest};
use crate::propagation::published;
use crate::studies::StudyError;
use crate::studies::spec::{Invalid, Study};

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
        let bad = || Invalid::new("--shard", s, "must be K/N with integers 1 <= K <= N");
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
}

/// The Monte Carlo cell of study cell `index`.
pub fn cell(study: &Study, index: u64) -> Result<Cell, Invalid> {
    let c = study.cell(index);
    let (spec, ins, cal, lat) = study.model(&c)?;
    let model = study.reading_model(&c, &ins, &spec, lat)?;
    Cell::new(index, &ins, lat, c.az_deg, model, cal, &study.estimators)
        .map_err(|e| Invalid::new("estimators", "", e.to_string()))
}

/// Runs the study's cells (one shard of them, if given), in cell order.
pub fn run(
    study: &Study,
    shard: Option<Shard>,
    ctl: &Control,
) -> Result<Vec<CellResult>, StudyError> {
    let cells = (0..study.n_cells())
        .filter(|&i| shard.is_none_or(|s| s.owns(i)))
        .map(|i| cell(study, i))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(engine::run(
        &cells,
        study.seed,
        study.trials,
        Engine::Auto,
        ctl,
    )?)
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
    pub mean_err_deg: Option<f64>,
    /// Its standard error.
    pub mean_err_se_deg: Option<f64>,
    /// Standard deviation of the error.
    pub std_deg: Option<f64>,
    /// 95 % interval of `std_deg`.
    pub std_lo_deg: Option<f64>,
    /// 95 % interval of `std_deg`.
    pub std_hi_deg: Option<f64>,
    /// Root mean square error.
    pub rms_deg: Option<f64>,
    /// Largest |error|.
    pub max_abs_err_deg: Option<f64>,
    /// Error on the noise-free readings (the exact systematic error).
    pub noise_free_err_deg: Option<f64>,
    /// First-order σ.
    pub linear_std_deg: Option<f64>,
    /// First-order systematic error: from the calibration errors plus the
    /// sum of every systematic sensor and scan error's sensitivity times its value.
    pub linear_systematic_deg: Option<f64>,
    /// First-order systematic error from each of the study's systematic
    /// sensor and scan errors ([`Study::systematic_keys`]), in that order.
    pub linear_systematic_by_deg: Vec<Option<f64>>,
    /// The sensitivity to each of them: degrees per unit of its key.
    pub sensitivity_deg_per_unit: Vec<Option<f64>>,
    /// Published σ, eq. (10) for `eq7`, (12) for `eq9` (may be `inf`).
    pub paper_std_deg: Option<f64>,
    /// Whether first order holds: first-order σ inside the Monte Carlo σ's
    /// interval at the Bonferroni-corrected level of [`flag_test`] (5 %
    /// family-wise over the study's cells × estimators), so that a run where
    /// first order is right everywhere flags no row with 95 % probability.
    /// `false`: first order has stopped describing this cell's σ.
    pub linear_in_ci: Option<bool>,
    /// Second-order mean error the random errors cause, `½ tr(HΣ)`
    /// ([`Cell::second_order_mean`]).
    pub second_order_mean_deg: Option<f64>,
    /// The expected error: the noise-free error (the exact systematic
    /// error) plus the second-order mean error.
    pub expected_err_deg: Option<f64>,
}

/// The test behind `linear_in_ci`: each (cell, estimator) of the study is
/// one comparison of a family of `cells × estimators` at family-wise rate
/// [`FAMILY_ALPHA`]. The family is the whole study's, not a shard's, so a
/// shard flags exactly the rows the whole run flags.
pub fn flag_test(study: &Study) -> FamilyTest {
    FamilyTest::new(
        FAMILY_ALPHA,
        study.n_cells() * study.estimators.len() as u64,
    )
}

/// The rows of computed cells.
pub fn rows(study: &Study, results: &[CellResult]) -> Result<Vec<Row>, Invalid> {
    let test = flag_test(study);
    let swept: Vec<_> = study.swept().map(|(p, _)| p).collect();
    let sys_keys = study.systematic_keys();
    let mut out = Vec::new();
    for r in results {
        let c = cell(study, r.index)?;
        let point = study.cell(r.index);
        let (spec, _, believed, lat) = study.model(&point)?;
        let truth = Calibration::perfect(&spec.sensor, lat, point.az_deg);
        let ratio = c
            .uniform_sigma()
            .map(|s| s / (spec.sensor.scale_factor().abs() * EARTH_RATE_RAD_S));
        for (j, (e, st)) in c.estimators.iter().zip(&r.estimators).enumerate() {
            let m = st.moments;
            let lin = c.linear_std(j);
            let sens = c.sensitivities(j);
            // One value per systematic key of the study, degrees.
            type Sens = (&'static str, f64, f64, f64);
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
                mean_err_deg: deg((m.n > 0).then_some(m.mean)),
                mean_err_se_deg: deg(m.mean_se()),
                std_deg: deg(m.std()),
                std_lo_deg: deg(ci.map(|c| c.0)),
                std_hi_deg: deg(ci.map(|c| c.1)),
                rms_deg: deg(m.rms()),
                max_abs_err_deg: deg((m.n > 0).then_some(m.max_abs)),
                noise_free_err_deg: deg(st.noise_free_error.ok()),
                linear_std_deg: deg(lin),
                linear_systematic_deg: deg(c.linear_systematic(j, &truth, &believed)),
                linear_systematic_by_deg: per_key(&|x| x.3),
                sensitivity_deg_per_unit: per_key(&|x| x.2),
                paper_std_deg: ratio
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
                linear_in_ci: match lin {
                    Some(l) if l > 0.0 => test.std_departs(&m, l).map(|d| !d),
                    _ => None,
                },
                second_order_mean_deg: deg(so),
                expected_err_deg: deg(st.noise_free_error.ok().zip(so).map(|(a, b)| a + b)),
            });
        }
    }
    Ok(out)
}

/// Combines shards' results into the whole run's, in cell order, checking
/// that every cell is there exactly once.
pub fn merge(
    study: &Study,
    shards: Vec<(Shard, Vec<CellResult>)>,
) -> Result<Vec<CellResult>, Invalid> {
    let n = shards.first().map_or(0, |s| s.0.n);
    let mut seen = vec![false; n as usize];
    for (s, _) in &shards {
        if s.n != n {
            return Err(Invalid::new(
                "merge",
                format!("shard {}/{}", s.k, s.n),
                format!("all shards must be of the same split (/{n})"),
            ));
        }
        if std::mem::replace(&mut seen[(s.k - 1) as usize], true) {
            return Err(Invalid::new(
                "merge",
                format!("shard {}/{}", s.k, s.n),
                "given twice",
            ));
        }
    }
    if let Some(k) = seen.iter().position(|&x| !x) {
        return Err(Invalid::new(
            "merge",
            format!("shard {}/{n}", k + 1),
            "missing",
        ));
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
