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

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::earth::Latitude;
use crate::estimators::{Estimator, EstimatorId, Quantity, SetupError, Undefined};
use crate::instrument::Instrument;
use crate::rng::{BATCH, batch_rng};
use crate::sensor::Calibration;
use crate::stats::{Moments, PowerSums};

/// How readings are drawn in one trial.
pub trait ReadingModel: Send + Sync + std::fmt::Debug {
    /// The noise-free readings (rad/s).
    fn noise_free(&self) -> &[f64];
    /// Fills `out` with one trial's readings.
    fn draw(&self, rng: &mut Xoshiro256PlusPlus, out: &mut [f64]);
    /// Standard deviations of independent white noise on each reading, if
    /// that is all this model adds (the fast path's precondition).
    fn white_noise(&self) -> Option<&[f64]> {
        None
    }
}

/// Independent Gaussian noise on each reading.
#[derive(Debug, Clone, PartialEq)]
pub struct WhiteNoise {
    u0: Vec<f64>,
    sigma: Vec<f64>,
}

impl WhiteNoise {
    /// Noise `sigma[r]` (rad/s, ≥ 0) on noise-free readings `u0`.
    pub fn new(u0: Vec<f64>, sigma: Vec<f64>) -> Self {
        assert_eq!(u0.len(), sigma.len());
        Self { u0, sigma }
    }
}

impl ReadingModel for WhiteNoise {
    fn noise_free(&self) -> &[f64] {
        &self.u0
    }
    fn draw(&self, rng: &mut Xoshiro256PlusPlus, out: &mut [f64]) {
        for ((o, &u), &s) in out.iter_mut().zip(&self.u0).zip(&self.sigma) {
            let z: f64 = rng.sample(StandardNormal);
            *o = u + s * z;
        }
    }
    fn white_noise(&self) -> Option<&[f64]> {
        Some(&self.sigma)
    }
}

/// One grid cell: where, what is drawn, and what is estimated.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Index in the study grid: part of the random-stream key.
    pub index: u64,
    /// True latitude.
    pub lat: Latitude,
    /// True initial azimuth, degrees.
    pub az_deg: f64,
    /// How readings are drawn.
    pub model: Arc<dyn ReadingModel>,
    /// The estimators, bound to the instrument and its calibration.
    pub estimators: Vec<Estimator>,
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
    /// Error on the noise-free readings, radians, or why there is none.
    pub noise_free_error: Result<f64, Undefined>,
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
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq)]
pub enum RunError {
    /// The stop flag was raised (e.g. by SIGINT).
    #[error("interrupted")]
    Interrupted,
}

/// Progress and cancellation for a run.
#[derive(Debug, Clone, Default)]
pub struct Control {
    /// Advanced by the number of trials done.
    pub progress: Option<indicatif::ProgressBar>,
    /// Raised to stop the workers at the next batch.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Control {
    fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }
    fn advance(&self, n: u64) {
        if let Some(p) = &self.progress {
            p.inc(n);
        }
    }
}

/// How a cell's trials are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The fast kernel where it applies (white noise, difference-based
    /// estimators), the general one elsewhere.
    #[default]
    Auto,
    /// Always the general path: any reading model, any estimator.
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
        let estimators = ids
            .iter()
            .map(|&id| Estimator::new(id, instrument, cal))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            index,
            lat,
            az_deg,
            model: Arc::new(WhiteNoise::new(u, sigma)),
            estimators,
        })
    }

    /// The white-noise σ of each reading, if that is the model.
    pub fn sigma(&self) -> Option<&[f64]> {
        self.model.white_noise()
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

    fn general_batch(&self, job: &fast::Job) -> BatchStats {
        let &fast::Job {
            seed,
            batch,
            n,
            shifts,
            truths,
            ..
        } = job;
        let mut rng = batch_rng(seed, self.index, batch);
        let ne = self.estimators.len();
        let mut sums = vec![PowerSums::default(); ne];
        let mut undefined = vec![0u64; ne];
        let mut u = vec![0.0; self.model.noise_free().len()];
        for _ in 0..n {
            self.model.draw(&mut rng, &mut u);
            for (j, e) in self.estimators.iter().enumerate() {
                let Some(t) = truths[j] else {
                    undefined[j] += 1;
                    continue;
                };
                match e.evaluate(&u) {
                    Ok(v) if v.is_finite() => {
                        let err = e.error(v, t);
                        sums[j].push(err - shifts[j], err.abs());
                    }
                    _ => undefined[j] += 1,
                }
            }
        }
        BatchStats {
            moments: sums
                .iter()
                .zip(shifts)
                .map(|(s, &sh)| s.moments(sh))
                .collect(),
            undefined,
        }
    }

    /// Runs `trials` trials of this cell.
    pub fn run(
        &self,
        seed: u64,
        trials: u64,
        engine: Engine,
        ctl: &Control,
    ) -> Result<CellResult, RunError> {
        let shifts = self.shifts();
        let truths = self.truths();
        let fast = match engine {
            Engine::Auto => fast::FastKernel::for_cell(self),
            Engine::General => None,
        };
        let ne = self.estimators.len();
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
                    let r = match &fast {
                        Some(k) => k.batch(&job),
                        None => self.general_batch(&job),
                    };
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

/// Runs every cell; results in the order of `cells`.
pub fn run(
    cells: &[Cell],
    seed: u64,
    trials: u64,
    engine: Engine,
    ctl: &Control,
) -> Result<Vec<CellResult>, RunError> {
    cells
        .par_iter()
        .map(|c| c.run(seed, trials, engine, ctl))
        .collect()
}
