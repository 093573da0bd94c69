//! The fast kernel: a batch in blocks of trials, every estimator a
//! vectorised loop over the block.
//!
//! It applies to every estimator that is an `atan2` of linear combinations
//! of the readings: the closed forms (5), (7), (9), (8)∘(7) and the
//! six-position latitude, and single-sensor least squares (`lsq_*`,
//! `gls_*`), a fixed linear map per cell (the pseudo-inverse or the GLS
//! weights, [`crate::estimators::Estimator::rate_map`]) followed by
//! [`crate::estimators::lsq::azimuth`] or `latitude`. A batch runs in
//! blocks of [`BLOCK`] trials that stay in the L1 cache. White-noise
//! readings (the paper's case) are drawn straight into the block from each
//! reading's stream; any other reading model fills the block through
//! [`ReadingModel::blocks`] (an error model: mean, exact per-run terms,
//! Cholesky factor times normals, quantisation, only the readings the
//! estimators use). Then one tight loop per estimator (one for both when a
//! cell has just (7) and (9), as in Fig. 2; least squares forms its `w`
//! once for every estimator with the same map) forms its operands, applies
//! a branch-free `atan2` and accumulates shifted power sums in [`LANES`]
//! independent lanes, added in a fixed order at the end. On AVX-512 the
//! generator's vector pass and the estimator loop are explicit 512-bit
//! code performing the portable code's operations in the same order
//! (separate multiplies and adds, never fused), so the result is the same
//! bit for bit on every CPU, instruction set, build flag and thread count;
//! its loops take two vectors of eight trials a step and interleave their
//! `atan2`s (four for the Fig. 2 pair), whose long dependency chains a
//! single vector leaves the core waiting on.
//!
//! Its readings are those of the per-trial path ([`super::KernelChoice::General`],
//! the same streams and the same bits), and so are least squares' `w`; the
//! two differ only in the last bits of the `atan2` and in the order of
//! summation. A trial whose `atan2` operands are both zero is undefined on
//! both; one with non-finite readings (which no validated study has) is
//! undefined on the per-trial path only.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::sync::Arc;

use super::{BatchStats, Cell};
use super::{ReadingModel, Streams};
use crate::estimators::{KernelForm, Quantity};
use crate::model::earth::wrap_pi;
use crate::num::stats::PowerSums;
pub use crate::random::isa::{InstructionSet, Isa};
use crate::random::normal::{BLOCK, Stream};

/// Independent accumulation lanes.
pub const LANES: usize = 8;

/// Minimax coefficients of `atan t = t + t³·P(t²)` on `|t| ≤ tan(π/8)`
/// (Remez in relative error, 1.3e-18 in exact arithmetic; each rounded to
/// f64 with the rest re-fitted).
#[allow(clippy::excessive_precision)]
const ATAN_C: [f64; 11] = [
    -0.33333333333333198,
    0.19999999999953680,
    -0.14285714280200840,
    0.11111110783579232,
    -0.090908977604926985,
    0.076920602699754217,
    -0.066631048379853883,
    0.058478965433983399,
    -0.050393447071050132,
    0.038065771640015504,
    -0.017908750068006674,
];

const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// The branch-free `atan2` of the fast kernel: selects instead of branches,
/// one division and no libm call, so it vectorises and gives the same bits
/// on every CPU.
///
/// # Formula
/// With `mn = min(|x|,|y|)`, `mx = max(|x|,|y|)`: if `mn ≤ tan(π/8)·mx`,
/// `a = atan(mn/mx)`, else `a = π/4 + atan((mn − mx)/(mn + mx))`; then the
/// octant and quadrant by reflection. Measured against a 40-digit reference:
/// within a few ulp (the test bounds it by 4 ulp of libm); `mn + mx`
/// overflows only beyond 1.2e308.
/// `atan2(±0, ±0)` is 0 or ±π like libm; the callers count it as undefined.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let ay = y.abs();
    let mn = if ax < ay { ax } else { ay };
    let mx = if ax < ay { ay } else { ax };
    let big = mn > TAN_PI_8 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let t = num / den;
    let t = if den == 0.0 { 0.0 } else { t };
    let s = t * t;
    // Estrin's scheme: four levels of independent multiply-adds instead of
    // a ten-deep Horner chain, so the loop is not held up by latency.
    let c = ATAN_C;
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let q0 = c[0] + c[1] * s;
    let q1 = c[2] + c[3] * s;
    let q2 = c[4] + c[5] * s;
    let q3 = c[6] + c[7] * s;
    let q4 = c[8] + c[9] * s;
    let r0 = q0 + q1 * s2;
    let r1 = q2 + q3 * s2;
    let r2 = q4 + c[10] * s2;
    let t0 = r0 + r1 * s4;
    let p = t0 + r2 * s8;
    let a = t + t * (s * p);
    let a = if big { a + FRAC_PI_4 } else { a };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x.is_sign_negative() { PI - a } else { a };
    a.copysign(y)
}

/// One estimator's form `atan2(Y, X)` over paper-position readings.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    /// (5): `Y = s(U4 − U2)`, `X = s(U1 − U3)`.
    Eq5,
    /// (7): `Y = s(2U4 − U1 − U3)`, `X = s(U1 − U3)`.
    Eq7,
    /// (9), and (8) with (7): `Y = s(2U5 − U1 − U3)`, `X = √((2U4 − U1 − U3)² + (U1 − U3)²)`.
    Eq9,
    /// Six-position latitude: `Y = s(U5 − U6)`, `X = √((U4 − U2)² + (U1 − U3)²)`.
    SixLat,
}

/// One batch of one cell: its stream key, size and per-estimator references.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Job<'a> {
    pub seed: u64,
    pub cell: u64,
    pub batch: u64,
    pub n: u64,
    /// Power-sum shifts (the noise-free errors).
    pub shifts: &'a [f64],
    /// True values (`None`: undefined, e.g. azimuth at a pole).
    pub truths: &'a [Option<f64>],
}

/// A prepared fast kernel for one cell.
#[derive(Debug, Clone)]
pub struct FastKernel {
    /// Noise-free reading and σ at each paper position (index 0 = P1), if scanned.
    u0: [f64; 6],
    sigma: [f64; 6],
    /// The reading index of each paper position it needs (`usize::MAX`: not needed);
    /// its normals come from that reading's stream, as on the general path.
    reading: [usize; 6],
    /// Each estimator: its operation, polarity and quantity.
    forms: Vec<(Op, f64, Quantity)>,
    /// Indices in `forms` of an (7) and a (9) (the Fig. 2 pair), if they are
    /// the only forms: one AVX-512 loop then runs both, sharing operands.
    pair: Option<(usize, usize)>,
    /// The distinct least-squares maps: per reading, its coefficients in
    /// `w_x`, `w_y`, `w_z` (0 in `w_z` for the azimuth-only fit).
    maps: Vec<Vec<[f64; 3]>>,
    /// Per map, its reduced draw if it has one (else `w` is formed from
    /// the readings).
    reduced: Vec<Option<Reduced>>,
    /// Why the maps without a reduced draw have none (the reading model's
    /// reason), if one has none.
    unreduced_why: Option<&'static str>,
    /// The readings the estimators use.
    need: Vec<bool>,
    /// Where the readings come from, fixed for the cell.
    source: Source,
}

/// The reduced exact path of one least-squares map: `w = M·U` is a fixed
/// linear map of readings that are jointly Gaussian, so `w` is Gaussian
/// with mean `M·μ` and covariance `M·Σ·Mᵀ`, and a trial draws its two or
/// three components directly — `w = mean + L·ζ`, `L` the Cholesky factor,
/// `ζ` as many normals as components — whatever the number of readings.
#[derive(Debug, Clone, PartialEq)]
struct Reduced {
    /// Components drawn: 2 for an azimuth-only map (`w_z` is 0), else 3.
    dims: usize,
    /// `M·μ`.
    mean: [f64; 3],
    /// Lower Cholesky factor of `M·Σ·Mᵀ`.
    chol: [[f64; 3]; 3],
    /// The streams of its normals, keyed by a hash of the map itself: an
    /// estimator's numbers do not depend on which others are listed, and
    /// two estimators with one map draw one `w`.
    streams: [u64; 3],
}

/// First stream id of the reduced draws (readings use `r + 1`, the error
/// model's per-run terms from `1 << 40`).
const REDUCED_STREAM: u64 = 1 << 62;

impl Reduced {
    /// The reduced draw of `map` (per reading, its coefficients in `w_x`,
    /// `w_y`, `w_z`) on `model`, if its readings are Gaussian; else why not.
    fn of(map: &[[f64; 3]], model: &dyn ReadingModel) -> Result<Self, &'static str> {
        let dims = if map.iter().any(|c| c[2] != 0.0) {
            3
        } else {
            2
        };
        let rows: Vec<Vec<f64>> = (0..dims)
            .map(|c| map.iter().map(|r| r[c]).collect())
            .collect();
        let g = model.gaussian_combinations(&rows)?;
        let cov = nalgebra::DMatrix::from_fn(dims, dims, |i, j| g.cov[i][j]);
        let l = crate::model::imperfections::cholesky_psd(&cov);
        let mut mean = [0.0; 3];
        let mut chol = [[0.0; 3]; 3];
        for i in 0..dims {
            mean[i] = g.mean[i];
            for j in 0..=i {
                chol[i][j] = l[i][j];
            }
        }
        // FNV-1a over the map's bits.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for c in map.iter().flatten() {
            for b in c.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        let base = REDUCED_STREAM | ((h & ((1 << 56) - 1)) << 2);
        Ok(Self {
            dims,
            mean,
            chol,
            streams: [base, base + 1, base + 2],
        })
    }

    /// `w` of trials `0..m` from the normals `z` of its streams.
    #[inline(always)]
    fn fill(&self, z: &[[f64; BLOCK]; 3], w: &mut [[f64; BLOCK]; 3], m: usize) {
        for (c, wc) in w.iter_mut().enumerate() {
            if c >= self.dims {
                wc[..m].fill(0.0);
                continue;
            }
            let (mu, l) = (self.mean[c], self.chol[c]);
            for (t, out) in wc[..m].iter_mut().enumerate() {
                let mut a = mu;
                for (lk, zk) in l[..=c].iter().zip(z) {
                    a += lk * zk[t];
                }
                *out = a;
            }
        }
    }
}

impl std::fmt::Display for KernelPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KernelPath::Reduced { normals, readings } => write!(
                f,
                "reduced: {normals} normals a trial for its {readings} readings"
            ),
            KernelPath::PerReading { why } => write!(f, "per reading: {why}"),
        }
    }
}

/// Which path one estimator of a kernel takes.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "path", rename_all = "snake_case")]
pub enum KernelPath {
    /// Its `w` drawn from its exact Gaussian law: `normals` per trial.
    Reduced {
        /// Normals per trial.
        normals: usize,
        /// The readings it combines.
        readings: usize,
    },
    /// Every reading it uses drawn, then combined.
    PerReading {
        /// Why (a closed form reads its positions; a model whose readings
        /// are not Gaussian; a map of no fewer readings than components).
        why: String,
    },
}

/// Where a kernel's readings come from and how they reach the position
/// slots, decided once per cell.
#[derive(Debug, Clone)]
enum Source {
    /// White noise for closed forms alone (Fig. 2): each position's
    /// readings `u0 + σ·z` drawn straight into its slot from its reading's
    /// stream.
    Direct,
    /// Closed forms alone on a model whose readings are the paper's
    /// positions in order (the paper's scan): the model fills the slots.
    InPlace(Arc<dyn ReadingModel>),
    /// White noise for least squares (or positions out of order): every
    /// needed reading into its own buffer from its stream, with its
    /// noise-free value and σ; the positions copied from them.
    White(Vec<(f64, f64)>),
    /// Any other model, through its blocks, into a buffer per reading; the
    /// positions copied from them.
    Model(Arc<dyn ReadingModel>),
    /// No reading is drawn: every estimator's `w` is reduced.
    Nothing,
}

/// What an estimator computes from a block of readings.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    /// A closed form over paper positions.
    Closed(Form),
    /// `atan2` of `w`, least squares' map `maps[i]` of the readings.
    Rate(usize),
}

/// How the kernel runs one estimator, before the maps are shared.
enum Plan {
    Closed(Form),
    /// Least squares' map: per reading, its coefficients in `w_x`, `w_y`,
    /// `w_z`.
    Rate(Vec<[f64; 3]>),
}

impl Plan {
    /// The kernel's plan for estimator `j` of `cell`, if it can run it: its
    /// row of the `estimators!` table ([`EstimatorId::kernel_form`]) says
    /// how, and least squares needs a fixed map of every reading (with
    /// `w_z` for the latitude).
    fn of(cell: &Cell, j: usize) -> Option<Self> {
        let e = &cell.estimators[j];
        let form = match e.id().kernel_form() {
            KernelForm::Eq5 => Form::Eq5,
            KernelForm::Eq7 => Form::Eq7,
            KernelForm::Eq9 => Form::Eq9,
            KernelForm::SixLat => Form::SixLat,
            KernelForm::RateMap => {
                let m = cell.model.noise_free().len();
                let map = e.rate_map()?;
                if map.iter().any(|row| row.len() != m)
                    || (e.id().quantity() == Quantity::Latitude && map.len() < 3)
                {
                    return None;
                }
                return Some(Plan::Rate(
                    (0..m)
                        .map(|r| std::array::from_fn(|c| map.get(c).map_or(0.0, |row| row[r])))
                        .collect(),
                ));
            }
            KernelForm::PerTrial => return None,
        };
        Some(Plan::Closed(form))
    }
}

/// Mutable references to two different elements.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn pair_mut<T>(v: &mut [T], a: usize, b: usize) -> (&mut T, &mut T) {
    assert!(a != b);
    if a < b {
        let (x, y) = v.split_at_mut(b);
        (&mut x[a], &mut y[0])
    } else {
        let (x, y) = v.split_at_mut(a);
        (&mut y[0], &mut x[b])
    }
}

impl FastKernel {
    /// The kernel for `cell`, if the fast path applies to it.
    pub fn for_cell(cell: &Cell) -> Option<Self> {
        let all: Vec<usize> = (0..cell.estimators.len()).collect();
        (Self::supported(cell).len() == all.len())
            .then(|| Self::for_estimators(cell, &all, true))?
    }

    /// Indices of the cell's estimators the kernel can run: the closed
    /// forms it has and single-sensor least squares, for any reading model.
    pub fn supported(cell: &Cell) -> Vec<usize> {
        (0..cell.estimators.len())
            .filter(|&j| Plan::of(cell, j).is_some())
            .collect()
    }

    /// The kernel for estimators `which` of `cell`, drawing a least-squares
    /// map's `w` on the reduced path where the readings allow and `reduce`
    /// asks; `None` if one is not [`Self::supported`].
    pub fn for_estimators(cell: &Cell, which: &[usize], reduce: bool) -> Option<Self> {
        let u_all = cell.model.noise_free();
        let m = u_all.len();
        let sigma_all = cell.model.white_noise();
        let mut u0 = [0.0; 6];
        let mut sigma = [0.0; 6];
        let mut reading = [usize::MAX; 6];
        let mut need = vec![false; m];
        let mut forms = Vec::new();
        let mut maps: Vec<Vec<[f64; 3]>> = Vec::new();
        for &j in which {
            let e = &cell.estimators[j];
            let op = match Plan::of(cell, j)? {
                Plan::Closed(form) => {
                    for (&p, &r) in e.id().positions().iter().zip(e.inputs()) {
                        let i = p as usize - 1;
                        reading[i] = r;
                        need[r] = true;
                        u0[i] = u_all[r];
                        sigma[i] = sigma_all.map_or(0.0, |s| s[r]);
                    }
                    Op::Closed(form)
                }
                Plan::Rate(map) => {
                    need.iter_mut().for_each(|x| *x = true);
                    Op::Rate(maps.iter().position(|x| *x == map).unwrap_or_else(|| {
                        maps.push(map);
                        maps.len() - 1
                    }))
                }
            };
            forms.push((op, e.calibration().polarity(), e.id().quantity()));
        }
        let find = |f: Form| forms.iter().position(|&(g, _, _)| g == Op::Closed(f));
        let pair = match (forms.len(), find(Form::Eq7), find(Form::Eq9)) {
            (2, Some(a), Some(b)) => Some((a, b)),
            _ => None,
        };
        // The maps whose readings are Gaussian and more than `w`'s
        // components are drawn reduced; the readings are then needed only by
        // the closed forms and the other maps.
        let mut unreduced_why = None;
        let reduced: Vec<Option<Reduced>> = maps
            .iter()
            .map(|map| {
                if !reduce {
                    unreduced_why.get_or_insert("the per-reading path was chosen");
                    return None;
                }
                if map.len() <= 3 {
                    unreduced_why.get_or_insert("no more readings than components of w");
                    return None;
                }
                Reduced::of(map, cell.model.as_ref())
                    .map_err(|why| {
                        unreduced_why.get_or_insert(why);
                    })
                    .ok()
            })
            .collect();
        let unreduced = reduced.iter().filter(|r| r.is_none()).count();
        if unreduced == 0 {
            need.iter_mut().for_each(|x| *x = false);
            for (op, e) in forms.iter().zip(which) {
                if let (Op::Closed(_), e) = (op.0, &cell.estimators[*e]) {
                    for &r in e.inputs() {
                        need[r] = true;
                    }
                }
            }
        }
        let in_order = (0..6).all(|i| reading[i] == usize::MAX || reading[i] == i);
        let maps_need_readings = unreduced > 0;
        let source = match sigma_all {
            _ if !need.iter().any(|&x| x) => Source::Nothing,
            Some(_) if !maps_need_readings => Source::Direct,
            Some(s) => Source::White(u_all.iter().copied().zip(s.iter().copied()).collect()),
            None if !maps_need_readings && m <= 6 && in_order => {
                Source::InPlace(cell.model.clone())
            }
            None => Source::Model(cell.model.clone()),
        };
        Some(Self {
            u0,
            sigma,
            reading,
            forms,
            pair,
            maps,
            reduced,
            unreduced_why,
            need,
            source,
        })
    }

    /// The path each of its estimators takes, in the order it was built
    /// with.
    pub fn paths(&self) -> Vec<KernelPath> {
        self.forms
            .iter()
            .map(|&(op, _, _)| match op {
                Op::Closed(_) => KernelPath::PerReading {
                    why: "a closed form reads its positions".into(),
                },
                Op::Rate(i) => match &self.reduced[i] {
                    Some(r) => KernelPath::Reduced {
                        normals: r.dims,
                        readings: self.maps[i].len(),
                    },
                    None => KernelPath::PerReading {
                        why: self.unreduced_why.unwrap_or("").to_string(),
                    },
                },
            })
            .collect()
    }

    /// One batch on the widest vector instructions this CPU has.
    pub(crate) fn batch(&self, job: &Job) -> BatchStats {
        self.batch_on(crate::random::normal::detect(), job)
    }

    /// [`Self::batch`] compiled for `isa`; every `isa` gives the same bits.
    pub(crate) fn batch_on(&self, isa: Isa, job: &Job) -> BatchStats {
        #[cfg(target_arch = "x86_64")]
        match isa.set() {
            // SAFETY: the token `isa` proves that the CPU runs the instruction set.
            InstructionSet::Avx512 => return unsafe { self.batch_avx512(isa, job) },
            // SAFETY: as above.
            InstructionSet::Avx2 => return unsafe { self.batch_avx2(isa, job) },
            InstructionSet::Baseline => {}
        }
        self.batch_body(isa, job)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn batch_avx2(&self, isa: Isa, job: &Job) -> BatchStats {
        self.batch_body(isa, job)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn batch_avx512(&self, isa: Isa, job: &Job) -> BatchStats {
        self.batch_body(isa, job)
    }

    /// The batch in blocks of [`BLOCK`] trials, everything of a block in
    /// the L1 cache: each position's normals are drawn straight into its
    /// reading buffer, then every estimator adds the block to its lanes.
    /// Blocks are multiples of [`LANES`], so trial `t` always lands in lane
    /// `t mod LANES` and the sums do not depend on the block size.
    ///
    /// `isa` must be available (checked by [`Self::batch_on`]); with AVX-512
    /// the generator and the estimators run on explicit 512-bit code, which
    /// performs the portable code's operations in the same order.
    #[inline(always)]
    fn batch_body(&self, isa: Isa, job: &Job) -> BatchStats {
        let &Job {
            seed,
            cell,
            batch,
            n,
            shifts,
            truths,
        } = job;
        let n = n as usize;
        let streams = Streams { seed, cell, batch };
        let mut draws: [Option<Stream>; 6] = Default::default();
        let mut white: Vec<Option<Stream>> = Vec::new();
        let mut blocks = None;
        let mut by_reading = Vec::new();
        match &self.source {
            Source::Direct => {
                for (i, g) in draws.iter_mut().enumerate() {
                    if self.reading[i] != usize::MAX {
                        *g = Some(reading_stream(isa, &streams, self.reading[i]));
                    }
                }
            }
            Source::InPlace(model) => blocks = Some(model.blocks(&streams, isa, n, &self.need)),
            Source::White(_) => {
                by_reading = vec![[0.0; BLOCK]; self.need.len()];
                white = (0..self.need.len())
                    .map(|r| self.need[r].then(|| reading_stream(isa, &streams, r)))
                    .collect();
            }
            Source::Model(model) => {
                by_reading = vec![[0.0; BLOCK]; self.need.len()];
                blocks = Some(model.blocks(&streams, isa, n, &self.need));
            }
            Source::Nothing => {}
        }
        let mut reduced_streams: Vec<Option<[Stream; 3]>> = self
            .reduced
            .iter()
            .map(|r| {
                r.as_ref()
                    .map(|r| r.streams.map(|id| streams.stream(isa, id)))
            })
            .collect();
        let mut z = [[0.0; BLOCK]; 3];
        let nf = self.forms.len();
        let mut acc = vec![LaneSums::default(); nf];
        let wrapped: Vec<Option<f64>> = truths.iter().map(|t| t.map(wrap_pi)).collect();
        let error_of = |j: usize, truth: f64| ErrorOf {
            q: self.forms[j].2,
            truth,
            shift: shifts[j],
        };
        let mut u = [[0.0; BLOCK]; 6];
        let mut w = vec![[[0.0; BLOCK]; 3]; self.maps.len()];
        let mut start = 0;
        while start < n {
            let m = BLOCK.min(n - start);
            if let Source::Direct = self.source {
                for (i, g) in draws.iter_mut().enumerate() {
                    if let Some(g) = g {
                        // Readings `u0 + σ·z`, formed as the normals are drawn.
                        g.fill_affine(&mut u[i][..m], self.u0[i], self.sigma[i]);
                    }
                }
            } else if let (Source::InPlace(_), Some(b)) = (&self.source, &mut blocks) {
                b.next(&mut u[..self.need.len()], m);
            } else if let Source::Nothing = self.source {
            } else {
                if let Some(b) = &mut blocks {
                    b.next(&mut by_reading, m);
                }
                if let Source::White(noise) = &self.source {
                    for ((o, g), &(u0, sigma)) in by_reading.iter_mut().zip(&mut white).zip(noise) {
                        if let Some(g) = g {
                            g.fill_affine(&mut o[..m], u0, sigma);
                        }
                    }
                }
                for (i, &r) in self.reading.iter().enumerate() {
                    if r != usize::MAX {
                        u[i][..m].copy_from_slice(&by_reading[r][..m]);
                    }
                }
                for ((map, w), r) in self.maps.iter().zip(&mut w).zip(&self.reduced) {
                    if r.is_none() {
                        rates(map, &by_reading, w, m);
                    }
                }
            }
            for ((r, g), w) in self.reduced.iter().zip(&mut reduced_streams).zip(&mut w) {
                if let (Some(r), Some(g)) = (r, g) {
                    for (k, gk) in g.iter_mut().enumerate().take(r.dims) {
                        gk.fill(&mut z[k][..m]);
                    }
                    r.fill(&z, w, m);
                }
            }
            #[cfg(target_arch = "x86_64")]
            if isa.set() == InstructionSet::Avx512
                && let Some((a, b)) = self.pair
                && let (Some(ta), Some(tb)) = (wrapped[a], wrapped[b])
            {
                let (pa, pb) = (self.forms[a].1, self.forms[b].1);
                let (ea, eb) = (error_of(a, ta), error_of(b, tb));
                let (la, lb) = pair_mut(&mut acc, a, b);
                // SAFETY: `batch_on` checked that the CPU has AVX-512.
                unsafe { avx512::add_eq7_eq9(la, lb, &u, m, (pa, pb), (ea, eb)) };
                start += m;
                continue;
            }
            for (j, &(op, pol, q)) in self.forms.iter().enumerate() {
                if let Some(truth) = wrapped[j] {
                    let e = error_of(j, truth);
                    match op {
                        Op::Closed(form) => {
                            #[cfg(target_arch = "x86_64")]
                            if isa.set() == InstructionSet::Avx512 {
                                // SAFETY: `batch_on` checked that the CPU has AVX-512.
                                unsafe { avx512::add(form, &mut acc[j], &u, m, pol, e) };
                                continue;
                            }
                            form.add(&mut acc[j], &u, m, pol, e);
                        }
                        Op::Rate(i) => {
                            let w = &w[i];
                            #[cfg(target_arch = "x86_64")]
                            if isa.set() == InstructionSet::Avx512 {
                                // SAFETY: `batch_on` checked that the CPU has AVX-512.
                                unsafe { avx512::add_rate(&mut acc[j], w, m, pol, e) };
                                continue;
                            }
                            match q {
                                Quantity::Azimuth => {
                                    acc[j].add(m, |i| rate_operands::<true>(w, pol, i), e)
                                }
                                Quantity::Latitude => {
                                    acc[j].add(m, |i| rate_operands::<false>(w, pol, i), e)
                                }
                            }
                        }
                    }
                }
            }
            start += m;
        }
        let mut out = BatchStats::default();
        for (j, a) in acc.iter().enumerate() {
            if truths[j].is_none() {
                out.moments.push(Default::default());
                out.undefined.push(n as u64);
            } else {
                let (sums, undefined) = a.finish(n as u64);
                out.moments.push(sums.moments(shifts[j]));
                out.undefined.push(undefined);
            }
        }
        out
    }
}

/// Least squares' `w` for trials `0..m` of the block `u` (by reading):
/// `w[c][t]`, the sum over readings `r` in order of `u[r][t]·map[r][c]`
/// from zero, as [`crate::estimators::lsq::LinearLsq::solve`] forms it.
/// Eight trials at a time, the three sums in registers while the readings
/// stream past once.
#[inline(always)]
fn rates(map: &[[f64; 3]], u: &[[f64; BLOCK]], w: &mut [[f64; BLOCK]; 3], m: usize) {
    const L: usize = LANES;
    for b in (0..m.div_ceil(L) * L).step_by(L) {
        let mut acc = [[0.0; L]; 3];
        for (p, ur) in map.iter().zip(u) {
            let v: &[f64; L] = ur[b..b + L].try_into().expect("eight readings");
            for (a, &p) in acc.iter_mut().zip(p) {
                for l in 0..L {
                    a[l] += v[l] * p;
                }
            }
        }
        for (wc, a) in w.iter_mut().zip(&acc) {
            wc[b..b + L].copy_from_slice(a);
        }
    }
}

/// The `atan2` operands of least squares from `w` (trial `i`), as
/// [`crate::estimators::lsq::azimuth`] (`AZ`) and `latitude` form them:
/// `(−w_y·s, w_x·s)` and `(w_z·s, √(w_x² + w_y²))`.
#[inline(always)]
fn rate_operands<const AZ: bool>(w: &[[f64; BLOCK]; 3], pol: f64, i: usize) -> (f64, f64) {
    let (wx, wy, wz) = (w[0][i], w[1][i], w[2][i]);
    if AZ {
        (-wy * pol, wx * pol)
    } else {
        (wz * pol, (wx * wx + wy * wy).sqrt())
    }
}

/// The normals of [`Streams::reading_normals`] (stream `r + 1`), to draw
/// piece by piece.
fn reading_stream(isa: Isa, streams: &Streams, r: usize) -> Stream {
    let Streams { seed, cell, batch } = *streams;
    Stream::on(isa, crate::random::key(seed, cell, batch, r as u64 + 1))
}

impl Form {
    /// The `atan2` operands `(Y, X)` of trial `i` from the readings `u[p][i]`
    /// of paper position `p + 1`.
    #[inline(always)]
    fn operands(self, u: &[[f64; BLOCK]; 6], pol: f64, i: usize) -> (f64, f64) {
        let [u1, u2, u3, u4, u5, u6] = u.each_ref().map(|b| b[i]);
        match self {
            Form::Eq5 => (pol * (u4 - u2), pol * (u1 - u3)),
            Form::Eq7 => (pol * (u4 * 2.0 - u1 - u3), pol * (u1 - u3)),
            Form::Eq9 => {
                let x = u1 - u3;
                let y = u4 * 2.0 - u1 - u3;
                (pol * (u5 * 2.0 - u1 - u3), (x * x + y * y).sqrt())
            }
            Form::SixLat => {
                let x = u1 - u3;
                let y = u4 - u2;
                (pol * (u5 - u6), (x * x + y * y).sqrt())
            }
        }
    }

    /// Adds trials `0..m` of the block `u` to `acc`, with the form known at
    /// compile time inside each loop.
    #[inline(always)]
    fn add(self, acc: &mut LaneSums, u: &[[f64; BLOCK]; 6], m: usize, pol: f64, e: ErrorOf) {
        match self {
            Form::Eq5 => acc.add(m, |i| Form::Eq5.operands(u, pol, i), e),
            Form::Eq7 => acc.add(m, |i| Form::Eq7.operands(u, pol, i), e),
            Form::Eq9 => acc.add(m, |i| Form::Eq9.operands(u, pol, i), e),
            Form::SixLat => acc.add(m, |i| Form::SixLat.operands(u, pol, i), e),
        }
    }
}

/// How an estimate becomes an error: its quantity, truth and power-sum shift.
#[derive(Debug, Clone, Copy)]
struct ErrorOf {
    q: Quantity,
    truth: f64,
    shift: f64,
}

/// Shifted power sums of the errors `atan2(Y, X) − truth` of one estimator,
/// in [`LANES`] lanes.
#[derive(Debug, Clone, Default)]
struct LaneSums {
    s1: [f64; LANES],
    s2: [f64; LANES],
    s3: [f64; LANES],
    s4: [f64; LANES],
    mx: [f64; LANES],
    undef: [f64; LANES],
}

impl LaneSums {
    /// Adds trials `0..m` of a block, trial `i` with operands `yx(i)`; every
    /// block but the last is a multiple of [`LANES`] long. Trials with
    /// `Y = X = 0` are undefined: counted, and left out of the sums.
    #[inline(always)]
    fn add(&mut self, m: usize, yx: impl Fn(usize) -> (f64, f64), e: ErrorOf) {
        // A local copy: LLVM keeps it in vector registers.
        let mut st = self.clone();
        let full = m / LANES * LANES;
        for base in (0..full).step_by(LANES) {
            st.chunk(base, LANES, &yx, e);
        }
        st.chunk(full, m - full, &yx, e);
        *self = st;
    }

    #[inline(always)]
    fn chunk(&mut self, base: usize, len: usize, yx: &impl Fn(usize) -> (f64, f64), e: ErrorOf) {
        use std::f64::consts::{PI, TAU};
        let ErrorOf { q, truth, shift } = e;
        let azimuth = q == Quantity::Azimuth;
        for l in 0..len {
            let (y, x) = yx(base + l);
            let zero = y == 0.0 && x == 0.0;
            let mut e = atan2(y, x) - truth;
            if azimuth {
                e = if e > PI { e - TAU } else { e };
                e = if e <= -PI { e + TAU } else { e };
            }
            let d = if zero { 0.0 } else { e - shift };
            let d2 = d * d;
            self.s1[l] += d;
            self.s2[l] += d2;
            self.s3[l] += d2 * d;
            self.s4[l] += d2 * d2;
            let a = if zero { 0.0 } else { e.abs() };
            self.mx[l] = if a > self.mx[l] { a } else { self.mx[l] };
            self.undef[l] += if zero { 1.0 } else { 0.0 };
        }
    }

    /// The lanes added in a fixed order, and the undefined count, for `n` trials.
    fn finish(&self, n: u64) -> (PowerSums, u64) {
        let mut p = PowerSums::default();
        let mut und = 0.0;
        for l in 0..LANES {
            p.s[0] += self.s1[l];
            p.s[1] += self.s2[l];
            p.s[2] += self.s3[l];
            p.s[3] += self.s4[l];
            p.max_abs = p.max_abs.max(self.mx[l]);
            und += self.undef[l];
        }
        let und = und as u64;
        p.n = n - und;
        (p, und)
    }
}

/// The estimators' loop on explicit AVX-512: the operations of
/// [`Form::operands`], [`atan2`] and [`LaneSums::chunk`] in the same order,
/// eight trials (one per lane) at a time, so the bits are those of the
/// portable loop whatever the compiler's preferred vector width (with
/// `-C target-cpu=native` LLVM vectorises the portable loop with 256-bit
/// registers only).
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{ATAN_C, BLOCK, ErrorOf, Form, LANES, LaneSums, TAN_PI_8, rate_operands};
    use crate::estimators::Quantity;
    use std::arch::x86_64::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

    const _: () = assert!(LANES == 8);

    /// `if m { b } else { a }`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn sel(m: __mmask8, a: __m512d, b: __m512d) -> __m512d {
        _mm512_mask_blend_pd(m, a, b)
    }

    /// [`super::atan2`] on eight lanes. With `X_SIGNLESS` the caller
    /// guarantees that no `x` has its sign bit set (a square root), so the
    /// reflection for negative `x`, which would change nothing, is left out;
    /// with `DEFINED`, that no lane has `x = y = 0` or a NaN operand, so the
    /// denominator is never 0 and the test for it, which would change
    /// nothing, is left out.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn atan2<const X_SIGNLESS: bool, const DEFINED: bool>(y: __m512d, x: __m512d) -> __m512d {
        // SAFETY: this function runs on AVX-512F and DQ.
        let [a] = unsafe { atan2_n::<1, DEFINED>([y], [x], [X_SIGNLESS]) };
        a
    }

    /// [`atan2`] of `K` vectors at once, each step for all `K` before the
    /// next: the vectors' chains of dependent operations (a division, then
    /// a polynomial and the reflections, about 100 cycles deep) interleave
    /// in program order, so the core overlaps them instead of waiting on
    /// one (1.4× the throughput of one vector at a time on Zen 4). Each
    /// vector gets the operations of [`atan2`] in its order: the same bits.
    /// `signless[k]`: `x[k]` is `X_SIGNLESS`.
    ///
    /// Always inlined, so not a `#[target_feature]` function (which cannot
    /// be): LLVM would otherwise call it, its arrays through memory. Its
    /// steps are loops over `k`, not closures, which would not inherit the
    /// caller's instruction set.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX-512DQ.
    #[inline(always)]
    unsafe fn atan2_n<const K: usize, const DEFINED: bool>(
        y: [__m512d; K],
        x: [__m512d; K],
        signless: [bool; K],
    ) -> [__m512d; K] {
        // SAFETY: the caller runs on AVX-512F and DQ, all these intrinsics need.
        unsafe {
            let zero = _mm512_setzero_pd();
            let c = |k: usize| _mm512_set1_pd(ATAN_C[k]);
            let (mul, add, sub) = (_mm512_mul_pd, _mm512_add_pd, _mm512_sub_pd);
            let (mut ax, mut ay, mut mn, mut mx) = ([zero; K], [zero; K], [zero; K], [zero; K]);
            let (mut lt, mut big) = ([0; K], [0; K]);
            let (mut t, mut s, mut s2, mut s4, mut s8) =
                ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
            let (mut q0, mut q1, mut q2, mut q3, mut q4) =
                ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
            let (mut r0, mut r1, mut r2, mut p, mut a) =
                ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
            for k in 0..K {
                ax[k] = _mm512_abs_pd(x[k]);
                ay[k] = _mm512_abs_pd(y[k]);
            }
            for k in 0..K {
                lt[k] = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(ax[k], ay[k]);
                mn[k] = sel(lt[k], ay[k], ax[k]);
                mx[k] = sel(lt[k], ax[k], ay[k]);
            }
            for k in 0..K {
                let tan_pi_8 = _mm512_set1_pd(TAN_PI_8);
                big[k] = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mn[k], mul(tan_pi_8, mx[k]));
            }
            for k in 0..K {
                let num = sel(big[k], mn[k], sub(mn[k], mx[k]));
                let den = sel(big[k], mx[k], add(mn[k], mx[k]));
                t[k] = _mm512_div_pd(num, den);
                if !DEFINED {
                    let z = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(den, zero);
                    t[k] = sel(z, t[k], zero);
                }
            }
            for k in 0..K {
                s[k] = mul(t[k], t[k]);
            }
            for k in 0..K {
                s2[k] = mul(s[k], s[k]);
                q0[k] = add(c(0), mul(c(1), s[k]));
                q1[k] = add(c(2), mul(c(3), s[k]));
                q2[k] = add(c(4), mul(c(5), s[k]));
                q3[k] = add(c(6), mul(c(7), s[k]));
                q4[k] = add(c(8), mul(c(9), s[k]));
            }
            for k in 0..K {
                s4[k] = mul(s2[k], s2[k]);
                r0[k] = add(q0[k], mul(q1[k], s2[k]));
                r1[k] = add(q2[k], mul(q3[k], s2[k]));
                r2[k] = add(q4[k], mul(c(10), s2[k]));
            }
            for k in 0..K {
                s8[k] = mul(s4[k], s4[k]);
                r0[k] = add(r0[k], mul(r1[k], s4[k]));
            }
            for k in 0..K {
                p[k] = add(r0[k], mul(r2[k], s8[k]));
            }
            for k in 0..K {
                a[k] = add(t[k], mul(t[k], mul(s[k], p[k])));
            }
            for k in 0..K {
                a[k] = sel(big[k], a[k], add(a[k], _mm512_set1_pd(FRAC_PI_4)));
                let up = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(ay[k], ax[k]);
                a[k] = sel(up, a[k], sub(_mm512_set1_pd(FRAC_PI_2), a[k]));
                if !signless[k] {
                    let neg = _mm512_movepi64_mask(_mm512_castpd_si512(x[k]));
                    a[k] = sel(neg, a[k], sub(_mm512_set1_pd(PI), a[k]));
                }
                let sign = _mm512_set1_pd(-0.0);
                a[k] = _mm512_or_pd(_mm512_andnot_pd(sign, a[k]), _mm512_and_pd(sign, y[k]));
            }
            a
        }
    }

    /// [`Form::operands`] of trials `b..b + 8`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn operands(form: Form, u: &[[f64; BLOCK]; 6], pol: f64, b: usize) -> (__m512d, __m512d) {
        assert!(b + 8 <= BLOCK);
        // SAFETY: `b + 8 <= BLOCK`, checked above.
        let [u1, u2, u3, u4, u5, u6] = u
            .each_ref()
            .map(|r| unsafe { _mm512_loadu_pd(r.as_ptr().add(b)) });
        let pol = _mm512_set1_pd(pol);
        let two = _mm512_set1_pd(2.0);
        let (mul, sub, add) = (_mm512_mul_pd, _mm512_sub_pd, _mm512_add_pd);
        match form {
            Form::Eq5 => (mul(pol, sub(u4, u2)), mul(pol, sub(u1, u3))),
            Form::Eq7 => (
                mul(pol, sub(sub(mul(u4, two), u1), u3)),
                mul(pol, sub(u1, u3)),
            ),
            Form::Eq9 => {
                let x = sub(u1, u3);
                let y = sub(sub(mul(u4, two), u1), u3);
                (
                    mul(pol, sub(sub(mul(u5, two), u1), u3)),
                    _mm512_sqrt_pd(add(mul(x, x), mul(y, y))),
                )
            }
            Form::SixLat => {
                let x = sub(u1, u3);
                let y = sub(u4, u2);
                (
                    mul(pol, sub(u5, u6)),
                    _mm512_sqrt_pd(add(mul(x, x), mul(y, y))),
                )
            }
        }
    }

    /// Whether any of the vectors has a lane with `x = y = 0` or a NaN
    /// operand (the lanes of `|x| | |y|` that are 0 or NaN: a NaN `y` with
    /// `x = ±0` gives `atan2` a zero denominator too), as a mask per vector
    /// or'ed together.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn special<const K: usize>(y: [__m512d; K], x: [__m512d; K]) -> __mmask8 {
        let zero = _mm512_setzero_pd();
        (0..K).fold(0, |m, k| {
            let v = _mm512_or_pd(_mm512_abs_pd(x[k]), _mm512_abs_pd(y[k]));
            m | _mm512_cmp_pd_mask::<_CMP_EQ_UQ>(v, zero)
        })
    }

    /// A [`LaneSums`] in registers, with the constants of its error; `AZ`: the
    /// errors are azimuths, wrapped to (−π, π].
    #[derive(Clone, Copy)]
    struct Acc<const AZ: bool> {
        s1: __m512d,
        s2: __m512d,
        s3: __m512d,
        s4: __m512d,
        mx: __m512d,
        undef: __m512d,
        truth: __m512d,
        shift: __m512d,
    }

    impl<const AZ: bool> Acc<AZ> {
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn load(acc: &LaneSums, e: ErrorOf) -> Self {
            assert_eq!(AZ, e.q == Quantity::Azimuth);
            let ld = |a: &[f64; 8]| {
                // SAFETY: eight f64.
                unsafe { _mm512_loadu_pd(a.as_ptr()) }
            };
            Self {
                s1: ld(&acc.s1),
                s2: ld(&acc.s2),
                s3: ld(&acc.s3),
                s4: ld(&acc.s4),
                mx: ld(&acc.mx),
                undef: ld(&acc.undef),
                truth: _mm512_set1_pd(e.truth),
                shift: _mm512_set1_pd(e.shift),
            }
        }

        #[inline]
        #[target_feature(enable = "avx512f")]
        fn store(&self, acc: &mut LaneSums) {
            let st = |a: &mut [f64; 8], v: __m512d| {
                // SAFETY: eight f64.
                unsafe { _mm512_storeu_pd(a.as_mut_ptr(), v) }
            };
            st(&mut acc.s1, self.s1);
            st(&mut acc.s2, self.s2);
            st(&mut acc.s3, self.s3);
            st(&mut acc.s4, self.s4);
            st(&mut acc.mx, self.mx);
            st(&mut acc.undef, self.undef);
        }

        /// [`LaneSums::chunk`] of `K` vectors of eight trials with operands
        /// `(y, x)`, added to the sums in this order, their `atan2`s
        /// interleaved ([`atan2_n`]); `signless[k]`: `x[k]` is never −0 or
        /// negative. Trials with `x = y = 0` are all but impossible, and so
        /// are NaN operands, so vectors without either take a shorter path
        /// that leaves out the operations that would change nothing there
        /// (same bits).
        ///
        /// Always inlined, so that the loops keep their sums in registers.
        ///
        /// # Safety
        /// The CPU must have AVX-512F and AVX-512DQ.
        #[inline(always)]
        unsafe fn add_n<const K: usize>(
            &mut self,
            y: [__m512d; K],
            x: [__m512d; K],
            signless: [bool; K],
        ) {
            // SAFETY: the caller runs on AVX-512F and DQ.
            unsafe {
                if special(y, x) == 0 {
                    for a in atan2_n::<K, true>(y, x, signless) {
                        self.add_defined(a);
                    }
                } else {
                    *self = self.add_special_n(y, x, signless);
                }
            }
        }

        /// Adds estimates `a` of eight defined trials.
        #[inline]
        #[target_feature(enable = "avx512f,avx512dq")]
        fn add_defined(&mut self, a: __m512d) {
            let e = self.error(a);
            self.sums(_mm512_sub_pd(e, self.shift), _mm512_abs_pd(e));
        }

        /// [`Self::add_n`] of vectors one of which may have an undefined
        /// trial or a NaN operand, one at a time with the test of each
        /// lane (by value, as [`Self::add_special`]).
        #[inline]
        #[target_feature(enable = "avx512f,avx512dq")]
        fn add_special_n<const K: usize>(
            mut self,
            y: [__m512d; K],
            x: [__m512d; K],
            signless: [bool; K],
        ) -> Self {
            for k in 0..K {
                self = self.add_special(y[k], x[k], signless[k]);
            }
            self
        }

        /// [`Self::add_n`] of a vector that may have an undefined trial or
        /// a NaN operand: out of line, so that the common path stays small,
        /// and by value, so that the loops keep their sums in registers.
        #[cold]
        #[inline(never)]
        #[target_feature(enable = "avx512f,avx512dq")]
        fn add_special(mut self, y: __m512d, x: __m512d, signless: bool) -> Self {
            let zero = _mm512_setzero_pd();
            let v = _mm512_or_pd(_mm512_abs_pd(x), _mm512_abs_pd(y));
            let z = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(v, zero);
            let a = if signless {
                atan2::<true, false>(y, x)
            } else {
                atan2::<false, false>(y, x)
            };
            let e = self.error(a);
            let d = sel(z, _mm512_sub_pd(e, self.shift), zero);
            self.sums(d, sel(z, _mm512_abs_pd(e), zero));
            self.undef = _mm512_add_pd(self.undef, sel(z, zero, _mm512_set1_pd(1.0)));
            self
        }

        /// The error of estimates `v`, wrapped for an azimuth.
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn error(&self, v: __m512d) -> __m512d {
            let mut e = _mm512_sub_pd(v, self.truth);
            if AZ {
                let tau = _mm512_set1_pd(TAU);
                e = sel(
                    _mm512_cmp_pd_mask::<_CMP_GT_OQ>(e, _mm512_set1_pd(PI)),
                    e,
                    _mm512_sub_pd(e, tau),
                );
                e = sel(
                    _mm512_cmp_pd_mask::<_CMP_LE_OQ>(e, _mm512_set1_pd(-PI)),
                    e,
                    _mm512_add_pd(e, tau),
                );
            }
            e
        }

        /// Adds shifted errors `d` to the power sums and `|e|` values `a`
        /// to the maximum (`vmaxpd(a, m)` is `a > m ? a : m`, as portable).
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn sums(&mut self, d: __m512d, a: __m512d) {
            let d2 = _mm512_mul_pd(d, d);
            self.s1 = _mm512_add_pd(self.s1, d);
            self.s2 = _mm512_add_pd(self.s2, d2);
            self.s3 = _mm512_add_pd(self.s3, _mm512_mul_pd(d2, d));
            self.s4 = _mm512_add_pd(self.s4, _mm512_mul_pd(d2, d2));
            self.mx = _mm512_max_pd(a, self.mx);
        }
    }

    /// [`Form::add`] on AVX-512: whole vectors here, the last partial one
    /// on the portable code.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX-512DQ.
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) unsafe fn add(
        form: Form,
        acc: &mut LaneSums,
        u: &[[f64; BLOCK]; 6],
        m: usize,
        pol: f64,
        e: ErrorOf,
    ) {
        // One loop per form and quantity, each known at compile time.
        let az = e.q == Quantity::Azimuth;
        match (form, az) {
            (Form::Eq5, true) => add_form::<true>(Form::Eq5, acc, u, m, pol, e),
            (Form::Eq7, true) => add_form::<true>(Form::Eq7, acc, u, m, pol, e),
            (Form::Eq9, false) => add_form::<false>(Form::Eq9, acc, u, m, pol, e),
            (Form::SixLat, false) => add_form::<false>(Form::SixLat, acc, u, m, pol, e),
            (form, true) => add_form::<true>(form, acc, u, m, pol, e),
            (form, false) => add_form::<false>(form, acc, u, m, pol, e),
        }
    }

    /// Least squares' estimate from `w` into `acc` on AVX-512: the
    /// operations of [`rate_operands`] on whole vectors, the last partial
    /// one on the portable code.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX-512DQ.
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) unsafe fn add_rate(
        acc: &mut LaneSums,
        w: &[[f64; BLOCK]; 3],
        m: usize,
        pol: f64,
        e: ErrorOf,
    ) {
        if e.q == Quantity::Azimuth {
            rate_loop::<true>(acc, w, m, pol, e);
        } else {
            rate_loop::<false>(acc, w, m, pol, e);
        }
    }

    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn rate_loop<const AZ: bool>(
        acc: &mut LaneSums,
        w: &[[f64; BLOCK]; 3],
        m: usize,
        pol: f64,
        e: ErrorOf,
    ) {
        let mut a = Acc::<AZ>::load(acc, e);
        let full = m / LANES * LANES;
        let p = _mm512_set1_pd(pol);
        let (mul, add) = (_mm512_mul_pd, _mm512_add_pd);
        let operands = |b: usize| {
            assert!(b + 8 <= BLOCK);
            // SAFETY: `b + 8 <= BLOCK`, checked above.
            let [wx, wy, wz] = w
                .each_ref()
                .map(|r| unsafe { _mm512_loadu_pd(r.as_ptr().add(b)) });
            if AZ {
                let minus_wy = _mm512_xor_pd(wy, _mm512_set1_pd(-0.0));
                (mul(minus_wy, p), mul(wx, p))
            } else {
                // `x` is a square root: never −0.
                (mul(wz, p), _mm512_sqrt_pd(add(mul(wx, wx), mul(wy, wy))))
            }
        };
        let mut b = 0;
        while b + 2 * LANES <= full {
            let ((y0, x0), (y1, x1)) = (operands(b), operands(b + LANES));
            // SAFETY: this function runs on AVX-512F and DQ.
            unsafe { a.add_n::<2>([y0, y1], [x0, x1], [!AZ; 2]) };
            b += 2 * LANES;
        }
        if b < full {
            let (y, x) = operands(b);
            // SAFETY: as above.
            unsafe { a.add_n::<1>([y], [x], [!AZ]) };
        }
        a.store(acc);
        let tail = |i| rate_operands::<AZ>(w, pol, i);
        acc.chunk(full, m - full, &tail, e);
    }

    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn add_form<const AZ: bool>(
        form: Form,
        acc: &mut LaneSums,
        u: &[[f64; BLOCK]; 6],
        m: usize,
        pol: f64,
        e: ErrorOf,
    ) {
        let mut a = Acc::<AZ>::load(acc, e);
        let full = m / LANES * LANES;
        // (9) and the six-position latitude take `x` from a square root.
        let signless = matches!(form, Form::Eq9 | Form::SixLat);
        let mut b = 0;
        while b + 2 * LANES <= full {
            let ((y0, x0), (y1, x1)) = (operands(form, u, pol, b), operands(form, u, pol, b + 8));
            // SAFETY: this function runs on AVX-512F and DQ.
            unsafe { a.add_n::<2>([y0, y1], [x0, x1], [signless; 2]) };
            b += 2 * LANES;
        }
        if b < full {
            let (y, x) = operands(form, u, pol, b);
            // SAFETY: as above.
            unsafe { a.add_n::<1>([y], [x], [signless]) };
        }
        a.store(acc);
        let tail = |i| form.operands(u, pol, i);
        acc.chunk(full, m - full, &tail, e);
    }

    /// [`add`] of (7) into `acc7` and (9) into `acc9` in one loop: the
    /// operands `U1 − U3` and `2U4 − U1 − U3` are formed once (the same
    /// operations as each form's own), so each accumulator gets the bits of
    /// its own loop.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX-512DQ.
    #[target_feature(enable = "avx512f,avx512dq")]
    pub(super) unsafe fn add_eq7_eq9(
        acc7: &mut LaneSums,
        acc9: &mut LaneSums,
        u: &[[f64; BLOCK]; 6],
        m: usize,
        (pol7, pol9): (f64, f64),
        (e7, e9): (ErrorOf, ErrorOf),
    ) {
        let mut a7 = Acc::<true>::load(acc7, e7);
        let mut a9 = Acc::<false>::load(acc9, e9);
        let full = m / LANES * LANES;
        // Polarities are ±1; multiplying by +1 changes no bit, so it is left
        // out when both are +1.
        if pol7 == 1.0 && pol9 == 1.0 {
            pair_loop::<true>(&mut a7, &mut a9, u, full, (pol7, pol9));
        } else {
            pair_loop::<false>(&mut a7, &mut a9, u, full, (pol7, pol9));
        }
        a7.store(acc7);
        a9.store(acc9);
        let tail7 = |i| Form::Eq7.operands(u, pol7, i);
        acc7.chunk(full, m - full, &tail7, e7);
        let tail9 = |i| Form::Eq9.operands(u, pol9, i);
        acc9.chunk(full, m - full, &tail9, e9);
    }

    /// The whole vectors of [`add_eq7_eq9`], trials `0..full`; `UNIT`: both
    /// polarities are +1. Two vectors a step, the four `atan2`s interleaved
    /// ([`atan2_n`]; each accumulator still gets its vectors in order).
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn pair_loop<const UNIT: bool>(
        a7: &mut Acc<true>,
        a9: &mut Acc<false>,
        u: &[[f64; BLOCK]; 6],
        full: usize,
        (pol7, pol9): (f64, f64),
    ) {
        let (p7, p9) = (_mm512_set1_pd(pol7), _mm512_set1_pd(pol9));
        let by = |p, v| if UNIT { v } else { _mm512_mul_pd(p, v) };
        let two = _mm512_set1_pd(2.0);
        let (mul, sub, add) = (_mm512_mul_pd, _mm512_sub_pd, _mm512_add_pd);
        // The operands of (7) and of (9) of trials `b..b + 8`.
        let operands = |b: usize| {
            assert!(b + 8 <= BLOCK);
            // SAFETY: `b + 8 <= BLOCK`, checked above.
            let [u1, u3, u4, u5] =
                [0, 2, 3, 4].map(|p| unsafe { _mm512_loadu_pd(u[p].as_ptr().add(b)) });
            let x = sub(u1, u3);
            let y = sub(sub(mul(u4, two), u1), u3);
            // `x` of (9) is a square root of a sum of squares: never −0.
            let y9 = by(p9, sub(sub(mul(u5, two), u1), u3));
            let x9 = _mm512_sqrt_pd(add(mul(x, x), mul(y, y)));
            ((by(p7, y), by(p7, x)), (y9, x9))
        };
        let mut b = 0;
        while b + 2 * LANES <= full {
            let ((y7a, x7a), (y9a, x9a)) = operands(b);
            let ((y7b, x7b), (y9b, x9b)) = operands(b + LANES);
            let (y, x) = ([y7a, y7b, y9a, y9b], [x7a, x7b, x9a, x9b]);
            if special(y, x) == 0 {
                // SAFETY: this function runs on AVX-512F and DQ.
                let [e7a, e7b, e9a, e9b] =
                    unsafe { atan2_n::<4, true>(y, x, [false, false, true, true]) };
                a7.add_defined(e7a);
                a7.add_defined(e7b);
                a9.add_defined(e9a);
                a9.add_defined(e9b);
            } else {
                *a7 = a7.add_special_n([y7a, y7b], [x7a, x7b], [false; 2]);
                *a9 = a9.add_special_n([y9a, y9b], [x9a, x9b], [true; 2]);
            }
            b += 2 * LANES;
        }
        if b < full {
            let ((y7, x7), (y9, x9)) = operands(b);
            // SAFETY: this function runs on AVX-512F and DQ.
            unsafe {
                a7.add_n::<1>([y7], [x7], [false]);
                a9.add_n::<1>([y9], [x9], [true]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimators::EstimatorId;

    /// The same batch on every instruction set this CPU has: equal bits,
    /// for all forms at once and for the Fig. 2 pair (its own AVX-512 loop)
    /// in either order.
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        use EstimatorId::*;
        for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9], &[Eq9, Eq7]] {
            for k in [1.3, -1.3] {
                same_bits_on_every_isa(ids, k, Readings::Physical);
            }
        }
    }

    /// Trials with `x = y = 0` (undefined) and without, mixed within vectors:
    /// equal readings whose noise is below half an ulp in most draws.
    #[test]
    fn every_instruction_set_counts_undefined_trials_alike() {
        use EstimatorId::*;
        for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9]] {
            for k in [1.3, -1.3] {
                let (undefined, n) = same_bits_on_every_isa(ids, k, Readings::Flat);
                assert!(
                    undefined[0] > n / 10 && undefined[0] < n - n / 10,
                    "{undefined:?}"
                );
            }
        }
    }

    /// Operands no study can make (the configuration rejects non-finite
    /// values), still the same bits: noise of σ = f64::MAX (infinite
    /// readings, `∞ − ∞ = NaN` operands, huge finite ones), and a NaN `y`
    /// with `x = 0` (U1 = U3, U4 and U5 NaN).
    #[test]
    fn every_instruction_set_agrees_on_non_finite_operands() {
        use EstimatorId::*;
        let nan = f64::NAN;
        for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9]] {
            same_bits_on_every_isa(ids, 1.3, Readings::Noise(f64::MAX));
            let u = vec![1.0, 2.0, 1.0, nan, nan, 3.0];
            same_bits_on_every_isa(ids, 1.3, Readings::Exact(u));
        }
    }

    /// The noise-free readings and σ of a test batch.
    enum Readings {
        /// The instrument's readings at 61°, A = 140°, σ = 0.01 U.
        Physical,
        /// Every reading 1, σ = 2⁻⁵⁴ (a quarter of an ulp of 1).
        Flat,
        /// The instrument's readings with this σ.
        Noise(f64),
        /// These readings, no noise.
        Exact(Vec<f64>),
    }

    /// The moments' bits, every NaN as one (the sign and payload a NaN
    /// result carries depend on operand order, which compilers may swap).
    fn bits(m: &[crate::num::stats::Moments]) -> Vec<[u64; 6]> {
        let b = |x: f64| if x.is_nan() { f64::NAN } else { x }.to_bits();
        m.iter()
            .map(|m| {
                let f = [m.mean, m.m2, m.m3, m.m4, m.max_abs].map(b);
                [m.n, f[0], f[1], f[2], f[3], f[4]]
            })
            .collect()
    }

    /// The batch on every instruction set against the baseline, bit for
    /// bit; its undefined counts and size.
    fn same_bits_on_every_isa(ids: &[EstimatorId], k: f64, r: Readings) -> (Vec<u64>, u64) {
        use crate::engine::WhiteNoise;
        use crate::estimators::Estimator;
        use crate::model::earth::{EARTH_RATE_RAD_S, Latitude};
        use crate::model::instrument::Instrument;
        use crate::model::scan::Scan;
        use crate::model::sensor::{Calibration, Sensor};
        use std::sync::Arc;
        let s = Sensor::new(50.0, k).unwrap();
        let l = Latitude::from_deg(61.0).unwrap();
        let ins = Instrument::single(s, Scan::paper());
        let u = ins.readings(l, 140.0);
        let cal = Calibration::perfect(&s, l, 140.0);
        let (u, sigma) = match r {
            Readings::Physical => (u, 1e-2 * EARTH_RATE_RAD_S),
            Readings::Flat => (vec![1.0; u.len()], 2f64.powi(-54)),
            Readings::Noise(sigma) => (u, sigma),
            Readings::Exact(u) => (u, 0.0),
        };
        let cell = Cell {
            index: 3,
            lat: l,
            az_deg: 140.0,
            model: Arc::new(WhiteNoise::new(u.clone(), vec![sigma; u.len()])),
            estimators: ids
                .iter()
                .map(|&id| Estimator::new(id, &ins, cal).unwrap())
                .collect(),
        };
        let k = FastKernel::for_cell(&cell).unwrap();
        let shifts = vec![0.0; ids.len()];
        let truths = cell.truths();
        let job = Job {
            seed: 9,
            cell: 3,
            batch: 1,
            n: 8191,
            shifts: &shifts,
            truths: &truths,
        };
        let base = k.batch_on(Isa::BASELINE, &job);
        for &isa in Isa::available() {
            let b = k.batch_on(isa, &job);
            assert_eq!(bits(&b.moments), bits(&base.moments), "{isa:?}");
            assert_eq!(b.undefined, base.undefined, "{isa:?}");
        }
        (base.undefined, job.n)
    }

    /// Least squares (white noise and an error model) and the closed forms
    /// on an error model: the same bits on every instruction set.
    #[test]
    fn every_instruction_set_gives_the_same_bits_on_error_models_and_least_squares() {
        use crate::estimators::Estimator;
        use crate::model::earth::{DEG_PER_H, Latitude};
        use crate::model::imperfections::{
            ErrorSpec, ScanErrors, Schedule, SensorErrors, reading_model,
        };
        use crate::model::instrument::Instrument;
        use crate::model::scan::Scan;
        use crate::model::sensor::{Calibration, Sensor};
        use EstimatorId::*;
        let e = SensorErrors {
            arw_deg_rt_h: 0.012,
            turn_on_bias_deg_h: 0.5,
            rrw_deg_h_rt_h: 0.01,
            bias_instability_deg_h: 0.05,
            correlation_time_s: 300.0,
            sf_random_ppm: 100.0,
            quantization_arcsec: 0.1,
            ..Default::default()
        };
        let l = Latitude::from_deg(61.0).unwrap();
        for (scan, ids, errors) in [
            (
                Scan::ring(8, true).unwrap(),
                &[LsqAz, LsqLat, GlsLat][..],
                e,
            ),
            (
                Scan::ring(8, true).unwrap(),
                &[LsqAz, LsqLat],
                SensorErrors::default(),
            ),
            (Scan::paper(), &[Eq7, Eq9, SixLat, LsqLat], e),
            (Scan::paper(), &[Eq7, Eq9], e),
        ] {
            let s = Sensor::new(50.0, -1.3).unwrap();
            let ins = Instrument::single(s, scan);
            let sch = Schedule::uniform(ins.n_readings(), 30.0, 5.0).unwrap();
            let spec = ErrorSpec {
                noise_rad_s: 0.01 * DEG_PER_H,
                sensor: &errors,
                scan: &ScanErrors::default(),
                schedule: &sch,
            };
            let model = reading_model(&ins, l, 140.0, &spec).unwrap();
            let cov = model.covariance().dense();
            let cal = Calibration::perfect(&s, l, 140.0);
            let cell = Cell {
                index: 3,
                lat: l,
                az_deg: 140.0,
                model,
                estimators: ids
                    .iter()
                    .map(|&id| Estimator::with_covariance(id, &ins, cal, &cov).unwrap())
                    .collect(),
            };
            let k = FastKernel::for_cell(&cell).unwrap();
            let shifts = vec![1e-4; ids.len()];
            let truths = cell.truths();
            let job = Job {
                seed: 9,
                cell: 3,
                batch: 1,
                n: 8191,
                shifts: &shifts,
                truths: &truths,
            };
            let base = k.batch_on(Isa::BASELINE, &job);
            assert!(base.moments.iter().all(|m| m.n == 8191 && m.m2 > 0.0));
            for &isa in Isa::available() {
                let b = k.batch_on(isa, &job);
                assert_eq!(bits(&b.moments), bits(&base.moments), "{isa:?} {ids:?}");
                assert_eq!(b.undefined, base.undefined, "{isa:?}");
            }
        }
    }

    /// Against libm over all quadrants and many magnitudes: within a few ulp
    /// (libm itself is within 1 ulp of the truth).
    #[test]
    fn atan2_matches_libm() {
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut worst: f64 = 0.0;
        for _ in 0..2_000_000 {
            let a = next();
            let b = next();
            let mag =
                |w: u64| 10f64.powi((w % 40) as i32 - 20) * ((w >> 8) as f64 / (1u64 << 56) as f64);
            let yv = if a & (1 << 63) != 0 { -mag(a) } else { mag(a) };
            let xv = if b & (1 << 63) != 0 { -mag(b) } else { mag(b) };
            let want = yv.atan2(xv);
            let got = atan2(yv, xv);
            let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
            worst = worst.max((got - want).abs() / ulp);
        }
        assert!(worst <= 4.0, "worst {worst} ulp");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 1.0),
            (-3.0, -3.0),
        ] {
            assert!(
                (atan2(y, x) - f64::atan2(y, x)).abs() <= 2.0 * f64::EPSILON,
                "{y} {x}"
            );
        }
    }
}
