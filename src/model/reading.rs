//! How a cell's readings are drawn: the reading-model trait the engine runs
//! and the error models implement, the random streams it draws from, and
//! the paper's case, independent white noise on each reading.

use serde::Serialize;

pub use crate::model::covariance::{Covariance, Kernel, NoisePart};
use crate::random::isa::Isa;
use crate::random::key;
use crate::random::normal::{BLOCK, Stream};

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

    /// Stream `stream` to draw piece by piece on `isa` (the numbers of
    /// [`Self::normals`], whatever the instruction set).
    pub fn stream(&self, isa: Isa, stream: u64) -> Stream {
        Stream::on(isa, key(self.seed, self.cell, self.batch, stream))
    }
}

/// A batch's readings a block of at most [`BLOCK`] trials at a time: the
/// numbers [`ReadingModel::draw`] gives for the batch, in trial order.
pub trait Blocks {
    /// Fills `out[r][..len]` with the next `len` trials of every reading `r`
    /// it was asked for (the others are left as they are; the rest of
    /// `out[r]` may change). Every block but the last is [`BLOCK`] long.
    fn next(&mut self, out: &mut [[f64; BLOCK]], len: usize);
}

/// [`Blocks`] served from a whole batch drawn at once by [`ReadingModel::draw`].
#[derive(Debug)]
struct Drawn {
    readings: Vec<Vec<f64>>,
    need: Vec<bool>,
    at: usize,
}

impl Blocks for Drawn {
    fn next(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        for ((o, col), &need) in out.iter_mut().zip(&self.readings).zip(&self.need) {
            if need {
                o[..len].copy_from_slice(&col[self.at..self.at + len]);
            }
        }
        self.at += len;
    }
}

/// How readings are drawn in a batch of trials.
pub trait ReadingModel: Send + Sync + std::fmt::Debug {
    /// The noise-free readings (rad/s).
    fn noise_free(&self) -> &[f64];
    /// Fills `out[r][t]` with reading `r` of trial `t`, for `out[r].len()` trials.
    fn draw(&self, streams: &Streams, out: &mut [Vec<f64>]);
    /// The readings of a batch of `n` trials block by block, the same bits
    /// as [`Self::draw`], with the readings `need[r]` only (a model may then
    /// skip the streams no needed reading uses) and the normals drawn on
    /// `isa` (which changes no bit). By default the batch is drawn at once.
    fn blocks<'a>(
        &'a self,
        streams: &Streams,
        _isa: Isa,
        n: usize,
        need: &[bool],
    ) -> Box<dyn Blocks + Send + 'a> {
        let mut readings = vec![vec![0.0; n]; self.noise_free().len()];
        self.draw(streams, &mut readings);
        Box::new(Drawn {
            readings,
            need: need.to_vec(),
            at: 0,
        })
    }
    /// Standard deviations of independent white noise on each reading, if
    /// that is all this model adds (the fast path's precondition).
    fn white_noise(&self) -> Option<&[f64]> {
        None
    }
    /// The readings' covariance, (rad/s)², source by source (first order
    /// for the random terms that enter non-linearly).
    fn covariance(&self) -> Covariance {
        Covariance::independent(
            "white noise (per reading and angle random walk)",
            self.white_noise().unwrap_or(&[]),
        )
    }
    /// Why the readings cannot be drawn one by one (every reading from a
    /// dense factor of their covariance, which a model may hold only up to
    /// a size), if they cannot: then only the reduced path runs.
    fn per_reading_refused(&self) -> Option<String> {
        None
    }
    /// The readings without any error: where sensitivities are taken.
    fn nominal(&self) -> &[f64] {
        self.noise_free()
    }
    /// How the mean readings move with each systematic error.
    fn sensitivities(&self) -> Vec<Sensitivity> {
        Vec::new()
    }
    /// The exact law of the linear combinations `rows · U` of the readings
    /// when the readings are jointly Gaussian: their mean and covariance
    /// `A·μ`, `A·Σ·Aᵀ` (rows of `A` the length of the readings), in
    /// `O(rows²·n)` from the structured [`Self::covariance`]. `Err` says
    /// why the model's readings are not Gaussian (then only drawing every
    /// reading is exact). The fast kernel's reduced path draws such
    /// combinations directly, with as many normals as rows.
    fn gaussian_combinations(&self, rows: &[Vec<f64>]) -> Result<Gaussian, &'static str> {
        Ok(Gaussian::of(rows, self.noise_free(), &self.covariance()))
    }
}

/// Mean and covariance of linear combinations of Gaussian readings
/// ([`ReadingModel::gaussian_combinations`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Gaussian {
    /// `A·μ`.
    pub mean: Vec<f64>,
    /// `A·Σ·Aᵀ`, row-major.
    pub cov: Vec<Vec<f64>>,
}

impl Gaussian {
    /// The law of `rows · U` for readings of mean `mu` and covariance `cov`.
    pub fn of(rows: &[Vec<f64>], mu: &[f64], cov: &Covariance) -> Self {
        let mean = rows
            .iter()
            .map(|a| a.iter().zip(mu).fold(0.0, |s, (x, m)| s + x * m))
            .collect();
        Self {
            mean,
            cov: cov.combinations(rows),
        }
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
    fn blocks<'a>(
        &'a self,
        streams: &Streams,
        isa: Isa,
        _n: usize,
        need: &[bool],
    ) -> Box<dyn Blocks + Send + 'a> {
        Box::new(WhiteBlocks {
            model: self,
            streams: need
                .iter()
                .enumerate()
                .map(|(r, &need)| need.then(|| streams.stream(isa, r as u64 + 1)))
                .collect(),
        })
    }
    fn white_noise(&self) -> Option<&[f64]> {
        Some(&self.sigma)
    }
}

/// [`WhiteNoise`] block by block: `u0 + σ·z` formed as the normals are
/// drawn (the bits of filling and then scaling).
struct WhiteBlocks<'a> {
    model: &'a WhiteNoise,
    streams: Vec<Option<Stream>>,
}

impl Blocks for WhiteBlocks<'_> {
    fn next(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        for (r, (o, g)) in out.iter_mut().zip(&mut self.streams).enumerate() {
            if let Some(g) = g {
                g.fill_affine(&mut o[..len], self.model.u0[r], self.model.sigma[r]);
            }
        }
    }
}

/// A systematic error and how the mean readings move with it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The study key, e.g. `sensor.drift_deg_h_per_h` (a `[[sensors]]`
    /// table's: `sensors[0].drift_deg_h_per_h`).
    pub key: String,
    /// Its value in the study, user units.
    pub value: f64,
    /// `∂U_i/∂p` per user unit, rad/s, at zero systematic errors.
    pub d_readings: Vec<f64>,
}
