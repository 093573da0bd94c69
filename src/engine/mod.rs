//! The Monte Carlo engine.
//!
//! A study is a list of [`Cell`]s, each a location, an instrument with its
//! random errors ([`ReadingModel`]) and the estimators to run. Every cell runs
//! `trials` trials in batches of [`BATCH`]; a batch's random stream depends
//! only on (seed, cell index, batch index) and batch statistics are merged in
//! batch order, so results are identical on any number of threads and for
//! any split of the cells into shards. Memory is O(cells): a cell keeps one
//! accumulator per estimator, whatever the number of trials.

pub mod fast;
mod theory;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::estimators::{Estimator, EstimatorId, Quantity, SetupError, Undefined};
use crate::model::earth::Latitude;
use crate::model::instrument::Instrument;
pub use crate::model::reading::{ReadingModel, Streams, WhiteNoise};
use crate::model::sensor::Calibration;
use crate::num::stats::{Moments, PowerSums};
use crate::random::BATCH;

/// One grid cell: where, what is drawn, and what is estimated. Made by
/// [`Cell::new`] (or [`Cell::white_noise`]), which binds every estimator to
/// the instrument, its calibration and the readings' covariance.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Index in the study grid: part of the random-stream key.
    index: u64,
    lat: Latitude,
    az_deg: f64,
    model: Arc<dyn ReadingModel>,
    estimators: Vec<Estimator>,
}

/// Monte Carlo statistics of one estimator in one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatorStats {
    /// Which estimator.
    pub id: EstimatorId,
    /// What it estimates.
    pub quantity: Quantity,
    /// Trials run.
    pub trials: u64,
    /// Trials where it was undefined (counted, excluded from the moments).
    pub undefined: u64,
    /// Moments of the error (radians) over the defined trials.
    pub moments: Moments,
    /// Error on the noise-free readings, radians, or why there is none (in
    /// JSON a number, or `{"undefined": "pole"}` and the like).
    #[serde(with = "value_or_undefined")]
    pub noise_free_error: Result<f64, Undefined>,
}

/// A `Result<f64, Undefined>` in JSON as the number itself, or
/// `{"undefined": reason}` (not serde's `{"Ok": …}`).
mod value_or_undefined {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::estimators::Undefined;

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Value(f64),
        Undefined { undefined: Undefined },
    }

    pub fn serialize<S: Serializer>(v: &Result<f64, Undefined>, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            Ok(x) => Repr::Value(x),
            Err(u) => Repr::Undefined { undefined: u },
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Result<f64, Undefined>, D::Error> {
        Ok(match Repr::deserialize(d)? {
            Repr::Value(x) => Ok(x),
            Repr::Undefined { undefined } => Err(undefined),
        })
    }
}

/// The statistics of one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// Index in the study grid.
    pub index: u64,
    /// One entry per estimator, in the cell's order.
    pub estimators: Vec<EstimatorStats>,
}

/// Why a run stopped without results.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum RunError {
    /// The stop flag was raised (e.g. by SIGINT).
    #[error("interrupted")]
    Interrupted,
    /// The fast kernel declined estimators it had reported it runs (a bug:
    /// reported, where the cell's statistics would have stayed zero).
    #[error("cell {0}: the fast kernel declined estimators it reported supported")]
    Kernel(u64),
    /// An estimator needs every reading drawn where the model cannot draw
    /// them one by one (too many correlated readings).
    #[error("estimator {estimator} needs every reading drawn ({path}), and {why}")]
    PerReading {
        /// The estimator.
        estimator: EstimatorId,
        /// Why it takes the per-reading path.
        path: String,
        /// Why the model cannot draw readings one by one.
        why: String,
    },
}

/// Told how many trials are done, as they are done: a progress bar, a log,
/// a test's counter. Called from the worker threads.
pub trait Progress: Send + Sync + std::fmt::Debug {
    /// `n` more trials are done.
    fn advance(&self, n: u64);
    /// `n` more trials are planned beyond those announced so far (a study
    /// that decides as it goes, like Fig. 2's validity search, says so
    /// before each step, so that a bar never passes its end).
    fn planned(&self, _n: u64) {}
    /// What the run is doing before or between its trials (a scheme
    /// search's candidate), for a display that shows it.
    fn doing(&self, _what: &str) {}
}

/// Progress and cancellation for a run.
#[derive(Debug, Clone, Default)]
pub struct Control {
    /// Told of the trials done.
    pub progress: Option<Arc<dyn Progress>>,
    /// Raised to stop the workers at the next batch.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Control {
    /// Tells the progress what the run is doing (`what` formatted only
    /// where there is a progress to tell).
    pub fn doing(&self, what: impl FnOnce() -> String) {
        if let Some(p) = &self.progress {
            p.doing(&what());
        }
    }

    /// Whether the stop flag is raised.
    pub fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }
    fn advance(&self, n: u64) {
        if let Some(p) = &self.progress {
            p.advance(n);
        }
    }
}

/// How a cell's trials are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KernelChoice {
    /// The fast kernel ([`fast`]) where it applies (the `atan2` closed
    /// forms and single-sensor least squares, any reading model), the
    /// per-trial path elsewhere.
    #[default]
    Auto,
    /// The fast kernel without its reduced path: every reading an
    /// estimator uses drawn, the same readings as the per-trial path (the
    /// reference the reduced path is checked against).
    #[serde(rename = "per_reading")]
    PerReading,
    /// Always the per-trial path: any reading model, any estimator, each
    /// trial's readings through [`Estimator::evaluate`] (the reference the
    /// fast kernel is checked against).
    General,
}

/// Batches merged per parallel chunk: bounds memory for any trial count.
const CHUNK_BATCHES: u64 = 64;

/// Per-batch statistics: moments and undefined counts per estimator.
#[derive(Debug, Clone, Default)]
pub(crate) struct BatchStats {
    pub moments: Vec<Moments>,
    pub undefined: Vec<u64>,
}

impl Cell {
    /// A cell of `instrument` whose readings carry independent white noise
    /// `sigma_rad_s`, with the estimators `ids` bound to calibration `cal`.
    pub fn white_noise(
        index: u64,
        instrument: &Instrument,
        lat: Latitude,
        az_deg: f64,
        sigma_rad_s: f64,
        cal: Calibration,
        ids: &[EstimatorId],
    ) -> Result<Self, SetupError> {
        let u = instrument.readings(lat, az_deg);
        let sigma = vec![sigma_rad_s; u.len()];
        Self::new(
            index,
            instrument,
            lat,
            az_deg,
            Arc::new(WhiteNoise::new(u, sigma)),
            cal,
            ids,
        )
    }

    /// A cell of `instrument` whose readings `model` draws, with the
    /// estimators `ids` bound to calibration `cal`; generalised least
    /// squares (`gls_*`) weighs by the model's covariance
    /// ([`ReadingModel::covariance`], fixed for the cell).
    pub fn new(
        index: u64,
        instrument: &Instrument,
        lat: Latitude,
        az_deg: f64,
        model: Arc<dyn ReadingModel>,
        cal: Calibration,
        ids: &[EstimatorId],
    ) -> Result<Self, SetupError> {
        let cov = ids
            .iter()
            .any(|id| id.is_generalised())
            .then(|| model.covariance());
        let estimators = ids
            .iter()
            .map(|&id| match &cov {
                Some(c) => Estimator::for_readings(id, instrument, cal, c),
                None => Estimator::new(id, instrument, cal),
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            index,
            lat,
            az_deg,
            model,
            estimators,
        })
    }

    /// The same instrument and estimators at another initial azimuth,
    /// `model` its readings there and `cal` its calibration: each
    /// estimator's map is shared ([`Estimator::with_calibration`]), which
    /// is bit for bit what [`Self::new`] would bind. `None` where an
    /// estimator weighs by the readings' covariance (`gls_*`).
    pub fn at_azimuth(
        &self,
        az_deg: f64,
        model: Arc<dyn ReadingModel>,
        cal: Calibration,
    ) -> Option<Self> {
        if model.noise_free().len() != self.model.noise_free().len() {
            return None;
        }
        let estimators = self
            .estimators
            .iter()
            .map(|e| e.with_calibration(cal))
            .collect::<Option<_>>()?;
        Some(Self {
            index: self.index,
            lat: self.lat,
            az_deg,
            model,
            estimators,
        })
    }

    /// Its index in the study grid: part of the random-stream key.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The same cell at another index, i.e. with other random streams.
    pub fn with_index(self, index: u64) -> Self {
        Self { index, ..self }
    }

    /// True latitude.
    pub fn lat(&self) -> Latitude {
        self.lat
    }

    /// True initial azimuth, degrees.
    pub fn az_deg(&self) -> f64 {
        self.az_deg
    }

    /// How readings are drawn.
    pub fn model(&self) -> &Arc<dyn ReadingModel> {
        &self.model
    }

    /// The estimators, bound to the instrument and its calibration.
    pub fn estimators(&self) -> &[Estimator] {
        &self.estimators
    }

    /// The white-noise σ of each reading, if that is the model.
    pub fn sigma(&self) -> Option<&[f64]> {
        self.model.white_noise()
    }

    /// The σ of every reading when all carry the same white noise (what the
    /// paper's formulas (10)–(13) assume), else `None`.
    pub fn uniform_sigma(&self) -> Option<f64> {
        self.sigma()
            .filter(|s| s.iter().all(|&x| x == s[0]))
            .and_then(|s| s.first().copied())
    }

    /// The truth each estimator is compared with (`None` at a pole for azimuth).
    fn truths(&self) -> Vec<Option<f64>> {
        self.estimators
            .iter()
            .map(|e| e.truth(self.lat, self.az_deg))
            .collect()
    }

    /// Errors on the noise-free readings.
    pub fn noise_free_errors(&self) -> Vec<Result<f64, Undefined>> {
        let u = self.model.noise_free();
        self.estimators
            .iter()
            .map(|e| e.error_at(u, self.lat, self.az_deg))
            .collect()
    }

    /// Shifts for the power sums: the noise-free error where it is defined.
    fn shifts(&self) -> Vec<f64> {
        self.noise_free_errors()
            .into_iter()
            .map(|r| r.ok().filter(|x| x.is_finite()).unwrap_or(0.0))
            .collect()
    }

    /// The general path for estimators `which`: readings drawn by the model,
    /// every estimator evaluated per trial.
    fn general_batch(&self, job: &fast::Job, which: &[usize]) -> BatchStats {
        let n = job.n as usize;
        let streams = Streams {
            seed: job.seed,
            cell: job.cell,
            batch: job.batch,
        };
        let m = self.model.noise_free().len();
        let mut readings = vec![vec![0.0; n]; m];
        self.model.draw(&streams, &mut readings);
        let mut sums = vec![PowerSums::default(); which.len()];
        let mut undefined = vec![0u64; which.len()];
        let mut u = vec![0.0; m];
        for t in 0..n {
            for (x, col) in u.iter_mut().zip(&readings) {
                *x = col[t];
            }
            for (k, &j) in which.iter().enumerate() {
                let e = &self.estimators[j];
                let Some(truth) = job.truths[j] else {
                    undefined[k] += 1;
                    continue;
                };
                match e.evaluate(&u) {
                    Ok(v) if v.is_finite() => {
                        let err = e.error(v, truth);
                        sums[k].push(err - job.shifts[j], err.abs());
                    }
                    _ => undefined[k] += 1,
                }
            }
        }
        BatchStats {
            moments: sums
                .iter()
                .zip(which)
                .map(|(s, &j)| s.moments(job.shifts[j]))
                .collect(),
            undefined,
        }
    }

    /// The path each estimator's Monte Carlo takes on `engine`, in the
    /// cell's order: the fast kernel's reduced draw of its `w`, or every
    /// reading it uses drawn (on the fast kernel or per trial), with why.
    pub fn kernel_paths(&self, engine: KernelChoice) -> Vec<fast::KernelPath> {
        let fast_idx = match engine {
            KernelChoice::Auto | KernelChoice::PerReading => fast::FastKernel::supported(self),
            KernelChoice::General => Vec::new(),
        };
        let reduce = engine == KernelChoice::Auto;
        let kernel = fast::FastKernel::for_estimators(self, &fast_idx, reduce);
        self.paths_of(engine, &fast_idx, kernel.as_ref())
    }

    /// Each estimator's path, those in `fast_idx` on `kernel`.
    fn paths_of(
        &self,
        engine: KernelChoice,
        fast_idx: &[usize],
        kernel: Option<&fast::FastKernel>,
    ) -> Vec<fast::KernelPath> {
        let paths = kernel.map(|k| k.paths()).unwrap_or_default();
        (0..self.estimators.len())
            .map(|j| match fast_idx.iter().position(|&f| f == j) {
                Some(k) if k < paths.len() => paths[k].clone(),
                _ => fast::KernelPath::PerReading {
                    why: match engine {
                        KernelChoice::General => "the general path was chosen".into(),
                        KernelChoice::PerReading => "the per-reading path was chosen".into(),
                        KernelChoice::Auto => "per trial: the estimator has no fast form".into(),
                    },
                },
            })
            .collect()
    }

    /// Whether every estimator's path on `engine` can run: one that draws
    /// every reading needs a model that can ([`ReadingModel::per_reading_refused`]).
    pub fn check_paths(&self, engine: KernelChoice) -> Result<(), RunError> {
        self.check(&self.kernel_paths(engine))
    }

    /// [`Self::check_paths`] for the estimators' `paths`.
    fn check(&self, paths: &[fast::KernelPath]) -> Result<(), RunError> {
        let Some(why) = self.model.per_reading_refused() else {
            return Ok(());
        };
        for (e, p) in self.estimators.iter().zip(paths) {
            if let fast::KernelPath::PerReading { why: path } = p {
                return Err(RunError::PerReading {
                    estimator: e.id(),
                    path: path.clone(),
                    why,
                });
            }
        }
        Ok(())
    }

    /// Runs `trials` trials of this cell.
    pub fn run(
        &self,
        seed: u64,
        trials: u64,
        engine: KernelChoice,
        ctl: &Control,
    ) -> Result<CellResult, RunError> {
        let shifts = self.shifts();
        let truths = self.truths();
        // Each estimator on the fast kernel if it can, else on the general
        // path; both draw the same readings, so an estimator's numbers do not
        // depend on which others are listed beside it.
        let ne = self.estimators.len();
        let fast_idx = match engine {
            KernelChoice::Auto | KernelChoice::PerReading => fast::FastKernel::supported(self),
            KernelChoice::General => Vec::new(),
        };
        let general_idx: Vec<usize> = (0..ne).filter(|j| !fast_idx.contains(j)).collect();
        let kernel = if fast_idx.is_empty() {
            None
        } else {
            Some(
                fast::FastKernel::for_estimators(self, &fast_idx, engine == KernelChoice::Auto)
                    .ok_or(RunError::Kernel(self.index))?,
            )
        };
        self.check(&self.paths_of(engine, &fast_idx, kernel.as_ref()))?;
        let (fast_shifts, fast_truths) = (pick(&shifts, &fast_idx), pick(&truths, &fast_idx));
        let mut total = BatchStats {
            moments: vec![Moments::default(); ne],
            undefined: vec![0; ne],
        };
        let n_batches = trials.div_ceil(BATCH);
        let mut b0 = 0;
        while b0 < n_batches {
            if ctl.stopped() {
                return Err(RunError::Interrupted);
            }
            let b1 = (b0 + CHUNK_BATCHES).min(n_batches);
            let chunk: Vec<BatchStats> = (b0..b1)
                .into_par_iter()
                .map(|b| {
                    let n = BATCH.min(trials - b * BATCH);
                    let job = fast::Job {
                        seed,
                        cell: self.index,
                        batch: b,
                        n,
                        shifts: &shifts,
                        truths: &truths,
                    };
                    let mut r = BatchStats {
                        moments: vec![Moments::default(); ne],
                        undefined: vec![0; ne],
                    };
                    let parts = [
                        (
                            &fast_idx,
                            kernel.as_ref().map(|k| {
                                k.batch(&fast::Job {
                                    shifts: &fast_shifts,
                                    truths: &fast_truths,
                                    ..job
                                })
                            }),
                        ),
                        (
                            &general_idx,
                            (!general_idx.is_empty())
                                .then(|| self.general_batch(&job, &general_idx)),
                        ),
                    ];
                    for (idx, part) in parts {
                        if let Some(p) = part {
                            for (k, &j) in idx.iter().enumerate() {
                                r.moments[j] = p.moments[k];
                                r.undefined[j] = p.undefined[k];
                            }
                        }
                    }
                    ctl.advance(n);
                    r
                })
                .collect();
            for bs in &chunk {
                for j in 0..ne {
                    total.moments[j].merge(&bs.moments[j]);
                    total.undefined[j] += bs.undefined[j];
                }
            }
            b0 = b1;
        }
        let nf = self.noise_free_errors();
        Ok(CellResult {
            index: self.index,
            estimators: self
                .estimators
                .iter()
                .enumerate()
                .map(|(j, e)| EstimatorStats {
                    id: e.id(),
                    quantity: e.id().quantity(),
                    trials,
                    undefined: total.undefined[j],
                    moments: total.moments[j],
                    noise_free_error: nf[j],
                })
                .collect(),
        })
    }
}

/// The elements of `v` at `idx`.
fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
    idx.iter().map(|&i| v[i]).collect()
}

/// Runs every cell; results in the order of `cells`.
pub fn run(
    cells: &[Cell],
    seed: u64,
    trials: u64,
    engine: KernelChoice,
    ctl: &Control,
) -> Result<Vec<CellResult>, RunError> {
    cells
        .par_iter()
        .map(|c| c.run(seed, trials, engine, ctl))
        .collect()
}
