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
pub use crate::random::isa::{InstructionSet, Isa};
use crate::random::normal::{BLOCK, Stream};

/// Independent accumulation lanes.
pub const LANES: usize = 8;

mod atan;
mod sums;

pub use atan::atan2;
use atan::{ATAN_C, TAN_PI_8};
use sums::{ErrorOf, LaneSums};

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

/// The estimators' loop on explicit AVX-512: the operations of
/// [`Form::operands`], [`atan2`] and [`LaneSums::chunk`] in the same order,
/// eight trials (one per lane) at a time, so the bits are those of the
/// portable loop whatever the compiler's preferred vector width (with
/// `-C target-cpu=native` LLVM vectorises the portable loop with 256-bit
/// registers only).
#[cfg(target_arch = "x86_64")]
mod avx512;

#[cfg(test)]
mod tests;
