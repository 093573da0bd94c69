//! How a cell's readings are drawn: the reading-model trait the engine runs
//! and the error models implement, the random streams it draws from, and
//! the paper's case, independent white noise on each reading.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::random::key;

/// The random streams of one batch of one cell: normal numbers keyed by
/// (seed, cell, batch, stream), whatever computes with them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Streams {
    /// Master seed.
    pub seed: u64,
    /// Cell index.
    pub cell: u64,
    /// Batch index.
    pub batch: u64,
}

impl Streams {
    /// Fills `out` with the normals of stream `stream`.
    pub fn normals(&self, stream: u64, out: &mut [f64]) {
        crate::random::normal::fill(key(self.seed, self.cell, self.batch, stream), out);
    }

    /// The white-noise normals of reading `r` (stream `r + 1`), one per trial.
    pub fn reading_normals(&self, r: usize, out: &mut [f64]) {
        self.normals(r as u64 + 1, out);
    }
}

/// How readings are drawn in a batch of trials.
pub trait ReadingModel: Send + Sync + std::fmt::Debug {
    /// The noise-free readings (rad/s).
    fn noise_free(&self) -> &[f64];
    /// Fills `out[r][t]` with reading `r` of trial `t`, for `out[r].len()` trials.
    fn draw(&self, streams: &Streams, out: &mut [Vec<f64>]);
    /// Standard deviations of independent white noise on each reading, if
    /// that is all this model adds (the fast path's precondition).
    fn white_noise(&self) -> Option<&[f64]> {
        None
    }
    /// First-order covariance of the readings, (rad/s)².
    fn covariance(&self) -> DMatrix<f64> {
        diagonal(self.white_noise().unwrap_or(&[]))
    }
    /// The covariance source by source (they sum to [`Self::covariance`]).
    fn noise_parts(&self) -> Vec<NoisePart> {
        vec![NoisePart {
            name: "white noise (per reading and angle random walk)",
            cov: self.covariance(),
        }]
    }
    /// The readings without any error: where sensitivities are taken.
    fn nominal(&self) -> &[f64] {
        self.noise_free()
    }
    /// How the mean readings move with each systematic error.
    fn sensitivities(&self) -> Vec<Sensitivity> {
        Vec::new()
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
    fn draw(&self, streams: &Streams, out: &mut [Vec<f64>]) {
        for (r, buf) in out.iter_mut().enumerate() {
            streams.reading_normals(r, buf);
            let (u, s) = (self.u0[r], self.sigma[r]);
            for x in buf.iter_mut() {
                *x = u + s * *x;
            }
        }
    }
    fn white_noise(&self) -> Option<&[f64]> {
        Some(&self.sigma)
    }
}

/// A systematic error and how the mean readings move with it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The study key, e.g. `sensor.drift_deg_h_per_h`.
    pub key: &'static str,
    /// Its value in the study, user units.
    pub value: f64,
    /// `∂U_i/∂p` per user unit, rad/s, at zero systematic errors.
    pub d_readings: Vec<f64>,
}

/// One source of random error and the first-order covariance it adds to the readings.
#[derive(Debug, Clone, PartialEq)]
pub struct NoisePart {
    /// Its name, e.g. `rate random walk`.
    pub name: &'static str,
    /// Its covariance of the readings, (rad/s)².
    pub cov: DMatrix<f64>,
}

/// The readings' covariance for independent noise `sigma[r]`, (rad/s)².
pub fn diagonal(sigma: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        sigma.len(),
        sigma.iter().map(|s| s * s),
    ))
}
