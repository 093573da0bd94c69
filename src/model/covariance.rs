//! The readings' covariance as a sum of structured parts, one per source of
//! random error, each with its own closed form: a diagonal (white noise,
//! angle random walk, quantisation, random indexing), a constant (turn-on
//! bias), an outer product (the scale factor's random part), and the
//! window-average kernels of a Brownian bias (rate random walk) and of
//! Gauss–Markov biases (bias instability, flicker) over the schedule.
//!
//! Nothing here holds an `n × n` matrix: a product `Σ·a` is `O(n)` for every
//! part (the kernels by prefix sums over the windows in time order), so a
//! quadratic form `aᵀΣb` and the `k × k` law `A·Σ·Aᵀ` of `k` linear
//! combinations cost `O(k·n)` whatever the number of readings. The dense
//! matrix ([`Covariance::dense`]) is for what needs one (a Cholesky factor to
//! draw every reading, generalised least squares over correlated readings),
//! and its entries are [`Kernel::entry`], the exact window integrals of
//! [`crate::model::imperfections::process`].

use std::borrow::Cow;
use std::sync::Arc;

use nalgebra::DMatrix;

use crate::model::imperfections::process::{Window, g1, g2, gm_cov, rrw_cov};

/// The readings' measurement windows and their order in time (the kernels'
/// recursions run over it).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeLine {
    windows: Vec<Window>,
    /// Reading indices by start time.
    order: Vec<usize>,
}

impl TimeLine {
    /// The time line of `windows` (one per reading); `Err` names the first
    /// two that overlap, which no schedule gives.
    pub fn new(windows: Vec<Window>) -> Result<Self, String> {
        let mut order: Vec<usize> = (0..windows.len()).collect();
        order.sort_by(|&a, &b| windows[a].start_s.total_cmp(&windows[b].start_s));
        for p in order.windows(2) {
            let (a, b) = (windows[p[0]], windows[p[1]]);
            if a.end_s() > b.start_s {
                return Err(format!(
                    "the measurement windows of readings {} ({} s from {} s) and {} ({} s from {} s) overlap",
                    p[0] + 1,
                    a.dwell_s,
                    a.start_s,
                    p[1] + 1,
                    b.dwell_s,
                    b.start_s
                ));
            }
        }
        Ok(Self { windows, order })
    }

    /// The windows, in reading order.
    pub fn windows(&self) -> &[Window] {
        &self.windows
    }
}

/// One source's covariance of the readings, in closed form.
#[derive(Debug, Clone, PartialEq)]
pub enum Kernel {
    /// Independent noise: variance `d_i` on reading `i`.
    Diagonal(Vec<f64>),
    /// The same variance between every pair (a bias constant over the run).
    Constant(f64),
    /// `var·v_i·v_j`: one random parameter that moves reading `i` by `v_i`.
    Outer(Vec<f64>, f64),
    /// A Brownian bias of variance `var·t` averaged over each window
    /// ([`rrw_cov`]).
    Brownian(Arc<TimeLine>, f64),
    /// A sum of Gauss–Markov biases `(σ, τc)` averaged over each window
    /// ([`gm_cov`]).
    GaussMarkov(Arc<TimeLine>, Vec<(f64, f64)>),
    /// Any covariance, entry by entry (`n²` doubles: a recorded scan's
    /// fitted noise, a test's matrix).
    Dense(DMatrix<f64>),
    /// One sensor's kernel over its own readings of an instrument of `of`
    /// sensors: reading `i·of + at` is the kernel's `i`-th, and the kernel
    /// has no covariance with the other sensors' readings.
    Interleaved {
        /// Sensors on the instrument.
        of: usize,
        /// Which sensor.
        at: usize,
        /// Its covariance of its own readings.
        kernel: Box<Kernel>,
    },
    /// `var·v_a·v_b` within each group of `size` readings in a row, zero
    /// between groups: one random parameter per gimbal position that moves
    /// each of its sensors' readings `r` by `v_r` (random indexing).
    Grouped(usize, Vec<f64>, f64),
}

impl Kernel {
    /// Entry `(i, j)`.
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        match self {
            Kernel::Diagonal(d) => {
                if i == j {
                    d[i]
                } else {
                    0.0
                }
            }
            Kernel::Constant(c) => *c,
            Kernel::Outer(v, var) => v[i] * v[j] * var,
            Kernel::Brownian(t, var) => var * rrw_cov(t.windows[i], t.windows[j]),
            Kernel::GaussMarkov(t, terms) => terms
                .iter()
                .map(|&(s, tc)| s * s * gm_cov(t.windows[i], t.windows[j], tc))
                .sum(),
            Kernel::Dense(m) => m[(i, j)],
            Kernel::Interleaved { of, at, kernel } => {
                if i % of == *at && j % of == *at {
                    kernel.entry(i / of, j / of)
                } else {
                    0.0
                }
            }
            Kernel::Grouped(size, v, var) => {
                if i / size == j / size {
                    v[i] * v[j] * var
                } else {
                    0.0
                }
            }
        }
    }

    /// Each reading's variance if the kernel has no covariance between
    /// readings (`None` if it may have), for `n` readings.
    pub fn as_diagonal(&self, n: usize) -> Option<Vec<f64>> {
        match self {
            Kernel::Diagonal(d) => Some(d.clone()),
            Kernel::Grouped(1, v, var) => Some(v.iter().map(|x| x * x * var).collect()),
            Kernel::Interleaved { of, at, kernel } => {
                let d = kernel.as_diagonal(n.div_ceil(*of))?;
                Some(
                    (0..n)
                        .map(|r| if r % of == *at { d[r / of] } else { 0.0 })
                        .collect(),
                )
            }
            _ if self.is_zero() => Some(vec![0.0; n]),
            _ => None,
        }
    }

    /// Whether every entry is zero.
    pub fn is_zero(&self) -> bool {
        match self {
            Kernel::Diagonal(d) => d.iter().all(|&x| x == 0.0),
            Kernel::Constant(c) => *c == 0.0,
            Kernel::Outer(v, var) => *var == 0.0 || v.iter().all(|&x| x == 0.0),
            Kernel::Brownian(_, var) => *var == 0.0,
            Kernel::GaussMarkov(_, terms) => terms.iter().all(|&(s, _)| s == 0.0),
            Kernel::Dense(m) => m.iter().all(|&x| x == 0.0),
            Kernel::Interleaved { kernel, .. } => kernel.is_zero(),
            Kernel::Grouped(_, v, var) => *var == 0.0 || v.iter().all(|&x| x == 0.0),
        }
    }

    /// Adds `Σ·a` to `out`, in `O(n)`.
    ///
    /// # Formula
    /// Over the windows in time order `k`: a Brownian bias has
    /// `Cov(k, l) = mid_min(k,l)` off the diagonal, so
    /// `(Σa)_k = Σ_{l<k} mid_l a_l + mid_k Σ_{l>k} a_l + (start_k + T_k/3) a_k`;
    /// a Gauss–Markov bias has `Cov(k, l) = g1_k g1_l e^{−gap/τc}`, so
    /// `(Σa)_k = g1_k (F_k + B_k) + g2_k a_k` with the forward sum
    /// `F_{k+1} = F_k e^{−(s_{k+1} − s_k)/τc} + a_k g1_k e^{−(s_{k+1} − e_k)/τc}`
    /// and the backward `B_{k−1} = B_k e^{−(e_k − e_{k−1})/τc} + a_k g1_k e^{−(s_k − e_{k−1})/τc}`
    /// (`s`, `e` a window's start and end): every exponent is ≤ 0.
    pub fn apply_add(&self, a: &[f64], out: &mut [f64]) {
        match self {
            Kernel::Interleaved { of, at, kernel } => {
                let own: Vec<f64> = a.iter().skip(*at).step_by(*of).copied().collect();
                let mut o = vec![0.0; own.len()];
                kernel.apply_add(&own, &mut o);
                for (x, y) in out.iter_mut().skip(*at).step_by(*of).zip(o) {
                    *x += y;
                }
            }
            Kernel::Grouped(size, v, var) => {
                for ((o, a), v) in out
                    .chunks_mut(*size)
                    .zip(a.chunks(*size))
                    .zip(v.chunks(*size))
                {
                    let s = var * v.iter().zip(a).map(|(x, y)| x * y).sum::<f64>();
                    for (o, x) in o.iter_mut().zip(v) {
                        *o += x * s;
                    }
                }
            }
            Kernel::Dense(m) => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o += (0..a.len()).fold(0.0, |s, j| s + m[(i, j)] * a[j]);
                }
            }
            Kernel::Diagonal(d) => {
                for ((o, x), v) in out.iter_mut().zip(a).zip(d) {
                    *o += v * x;
                }
            }
            Kernel::Constant(c) => {
                let s: f64 = a.iter().sum();
                out.iter_mut().for_each(|o| *o += c * s);
            }
            Kernel::Outer(v, var) => {
                let s = var * v.iter().zip(a).map(|(x, y)| x * y).sum::<f64>();
                for (o, x) in out.iter_mut().zip(v) {
                    *o += x * s;
                }
            }
            Kernel::Brownian(t, var) => {
                let w = &t.windows;
                let mut after: f64 = a.iter().sum();
                let mut before = 0.0;
                for &k in &t.order {
                    after -= a[k];
                    let (mid, diag) = (w[k].mid_s(), w[k].start_s + w[k].dwell_s / 3.0);
                    out[k] += var * (before + mid * after + diag * a[k]);
                    before += mid * a[k];
                }
            }
            Kernel::GaussMarkov(t, terms) => {
                let (w, ord) = (&t.windows, &t.order);
                let n = ord.len();
                let mut fwd = vec![0.0; n];
                for &(s, tc) in terms {
                    let var = s * s;
                    let g1k = |k: usize| g1(w[k].dwell_s / tc);
                    // Forward sums F in time order.
                    let mut f = 0.0;
                    for p in 0..n {
                        let k = ord[p];
                        fwd[p] = f;
                        if p + 1 < n {
                            let next = w[ord[p + 1]].start_s;
                            f = f * (-(next - w[k].start_s) / tc).exp()
                                + a[k] * g1k(k) * (-(next - w[k].end_s()) / tc).exp();
                        }
                    }
                    let mut b = 0.0;
                    for p in (0..n).rev() {
                        let k = ord[p];
                        out[k] += var * (g1k(k) * (fwd[p] + b) + g2(w[k].dwell_s / tc) * a[k]);
                        if p > 0 {
                            let prev = w[ord[p - 1]].end_s();
                            b = b * (-(w[k].end_s() - prev) / tc).exp()
                                + a[k] * g1k(k) * (-(w[k].start_s - prev) / tc).exp();
                        }
                    }
                }
            }
        }
    }
}

/// One source of random error and the covariance it adds to the readings.
#[derive(Debug, Clone, PartialEq)]
pub struct NoisePart {
    /// Its name, e.g. `rate random walk` (with several sensors, the
    /// sensor's table first: `sensors[0]: rate random walk`).
    pub name: Cow<'static, str>,
    /// Its covariance of the readings, (rad/s)².
    pub cov: Kernel,
}

/// The readings' covariance, (rad/s)²: the sum of its sources' parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariance {
    n: usize,
    parts: Vec<NoisePart>,
}

impl Covariance {
    /// The covariance of `n` readings from `parts` (zero parts are dropped).
    pub fn new(n: usize, parts: Vec<NoisePart>) -> Self {
        Self {
            n,
            parts: parts.into_iter().filter(|p| !p.cov.is_zero()).collect(),
        }
    }

    /// Independent readings of standard deviations `sigma`.
    pub fn independent(name: &'static str, sigma: &[f64]) -> Self {
        Self::new(
            sigma.len(),
            vec![NoisePart {
                name: name.into(),
                cov: Kernel::Diagonal(sigma.iter().map(|s| s * s).collect()),
            }],
        )
    }

    /// Entry `(i, j)`, the parts summed in order.
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        self.parts.iter().fold(0.0, |s, p| s + p.cov.entry(i, j))
    }

    /// The dense covariance of the readings `idx`.
    pub fn sub(&self, idx: &[usize]) -> DMatrix<f64> {
        DMatrix::from_fn(idx.len(), idx.len(), |a, b| self.entry(idx[a], idx[b]))
    }

    /// Number of readings.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether it is the covariance of no reading.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The parts, source by source (they sum to the covariance).
    pub fn parts(&self) -> &[NoisePart] {
        &self.parts
    }

    /// Each reading's variance, if the readings are independent (every
    /// part diagonal; no part: all zero).
    pub fn diagonal(&self) -> Option<Vec<f64>> {
        let mut d = vec![0.0; self.n];
        for p in &self.parts {
            for (x, y) in d.iter_mut().zip(p.cov.as_diagonal(self.n)?) {
                *x += y;
            }
        }
        Some(d)
    }

    /// `Σ·a`.
    pub fn apply(&self, a: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for p in &self.parts {
            p.cov.apply_add(a, &mut out);
        }
        out
    }

    /// `aᵀ Σ b`.
    pub fn quadratic(&self, a: &[f64], b: &[f64]) -> f64 {
        dot(a, &self.apply(b))
    }

    /// `A·Σ·Aᵀ` for the rows of `A`, row-major (`O(k·n)` for `k` rows).
    pub fn combinations(&self, rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let sb: Vec<Vec<f64>> = rows.iter().map(|b| self.apply(b)).collect();
        rows.iter()
            .map(|a| sb.iter().map(|s| dot(a, s)).collect())
            .collect()
    }

    /// The dense matrix of the first `parts` parts (all of them with
    /// `usize::MAX`), summed part by part in order: `n²` doubles.
    pub fn dense_of(&self, parts: usize) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for p in self.parts.iter().take(parts) {
            for j in 0..self.n {
                for i in 0..self.n {
                    m[(i, j)] += p.cov.entry(i, j);
                }
            }
        }
        m
    }

    /// The dense matrix: `n²` doubles.
    pub fn dense(&self) -> DMatrix<f64> {
        self.dense_of(usize::MAX)
    }

    /// `Σ⁻¹·b` without an `n × n` matrix: conjugate gradients on the
    /// structured products ([`Self::apply`], `O(n)` each), preconditioned
    /// by the diagonal, from zero, until the residual is at most
    /// [`SOLVE_TOLERANCE`] of `|b|`. Deterministic (every sum in index
    /// order). `Err` says why not: a diagonal entry that is not positive,
    /// or no convergence in [`SOLVE_MAX_ITER`] steps (a covariance close
    /// to singular: a correlated process with no white noise beside it).
    ///
    /// # Formula
    /// `x₀ = 0, r₀ = b, z = D⁻¹r, p₀ = z`; `α = rᵀz / pᵀΣp`, `x += αp`,
    /// `r −= αΣp`, `β = r'ᵀz' / rᵀz`, `p = z' + βp`.
    pub fn solve(&self, b: &[f64]) -> Result<Vec<f64>, String> {
        let n = self.n;
        let d: Vec<f64> = (0..n).map(|i| self.entry(i, i)).collect();
        if let Some(i) = d.iter().position(|&x| !(x.is_finite() && x > 0.0)) {
            return Err(format!(
                "reading {} has variance {}: the covariance is not positive definite",
                i + 1,
                d[i]
            ));
        }
        let norm = |v: &[f64]| dot(v, v).sqrt();
        let target = SOLVE_TOLERANCE * norm(b);
        let mut x = vec![0.0; n];
        let mut r = b.to_vec();
        if norm(&r) <= target {
            return Ok(x);
        }
        let mut z: Vec<f64> = r.iter().zip(&d).map(|(r, d)| r / d).collect();
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        for _ in 0..SOLVE_MAX_ITER {
            let q = self.apply(&p);
            let pq = dot(&p, &q);
            if !(pq.is_finite() && pq > 0.0) {
                return Err(format!(
                    "the covariance is not positive definite (pᵀΣp = {pq:e})"
                ));
            }
            let alpha = rz / pq;
            for ((x, r), (p, q)) in x.iter_mut().zip(&mut r).zip(p.iter().zip(&q)) {
                *x += alpha * p;
                *r -= alpha * q;
            }
            if norm(&r) <= target {
                return Ok(x);
            }
            for ((z, r), d) in z.iter_mut().zip(&r).zip(&d) {
                *z = r / d;
            }
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (p, z) in p.iter_mut().zip(&z) {
                *p = z + beta * *p;
            }
        }
        Err(format!(
            "conjugate gradients did not bring the residual under {SOLVE_TOLERANCE:e} of the right-hand side in {SOLVE_MAX_ITER} steps: the covariance is close to singular (a correlated process with little white noise beside it)"
        ))
    }
}

/// [`Covariance::solve`]'s residual, relative to the right-hand side.
pub const SOLVE_TOLERANCE: f64 = 1e-12;
/// [`Covariance::solve`]'s most steps.
pub const SOLVE_MAX_ITER: usize = 5000;

impl From<DMatrix<f64>> for Covariance {
    /// A dense covariance as one part.
    fn from(m: DMatrix<f64>) -> Self {
        Self::new(
            m.nrows(),
            vec![NoisePart {
                name: "covariance".into(),
                cov: Kernel::Dense(m),
            }],
        )
    }
}

/// `aᵀb`, summed in index order.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A time line with gaps, touching windows and readings out of time order.
    fn line() -> Arc<TimeLine> {
        let w = |start_s, dwell_s| Window { start_s, dwell_s };
        Arc::new(
            TimeLine::new(vec![
                w(30.0, 5.0),
                w(0.0, 2.0),
                w(2.0, 3.0),
                w(12.5, 0.5),
                w(100.0, 40.0),
                w(5.0, 7.0),
            ])
            .unwrap(),
        )
    }

    #[test]
    fn products_are_the_dense_matrix_times_the_vector() {
        let t = line();
        let n = t.windows().len();
        let parts = vec![
            NoisePart {
                name: "d".into(),
                cov: Kernel::Diagonal((0..n).map(|i| 1.0 + i as f64).collect()),
            },
            NoisePart {
                name: "c".into(),
                cov: Kernel::Constant(0.7),
            },
            NoisePart {
                name: "o".into(),
                cov: Kernel::Outer((0..n).map(|i| (i as f64).sin()).collect(), 2.0),
            },
            NoisePart {
                name: "b".into(),
                cov: Kernel::Brownian(t.clone(), 0.3),
            },
            NoisePart {
                name: "g".into(),
                cov: Kernel::GaussMarkov(t.clone(), vec![(1.5, 4.0), (0.2, 0.3), (2.0, 1e4)]),
            },
        ];
        let c = Covariance::new(n, parts);
        let dense = c.dense();
        let a: Vec<f64> = (0..n).map(|i| (i as f64 * 1.7).cos()).collect();
        let want = &dense * nalgebra::DVector::from_column_slice(&a);
        let got = c.apply(&a);
        for i in 0..n {
            assert!(
                (got[i] - want[i]).abs() < 1e-12 * want.amax(),
                "{i}: {} vs {}",
                got[i],
                want[i]
            );
        }
        let rows = vec![a.clone(), (0..n).map(|i| i as f64).collect()];
        let k = c.combinations(&rows);
        let b = nalgebra::DVector::from_column_slice(&rows[1]);
        let want01 = (nalgebra::DVector::from_column_slice(&a).transpose() * &dense * b)[0];
        assert!((k[0][1] - want01).abs() < 1e-12 * want01.abs());
        assert!((k[0][1] - k[1][0]).abs() < 1e-12 * want01.abs());
        // A part that changes nothing is dropped, and only diagonal parts
        // make the readings independent.
        assert_eq!(c.parts().len(), 5);
        assert!(c.diagonal().is_none());
        let d = Covariance::independent("w", &[1.0, 2.0]);
        assert_eq!(d.diagonal(), Some(vec![1.0, 4.0]));
    }

    /// Conjugate gradients solve `Σx = b` to their tolerance on every kind
    /// of part at once (white noise beside the correlated ones), and refuse
    /// a reading with no variance.
    #[test]
    fn solves_are_the_inverse_to_their_tolerance() {
        let t = line();
        let n = t.windows().len();
        let part = |name: &'static str, cov| NoisePart {
            name: name.into(),
            cov,
        };
        let c = Covariance::new(
            n,
            vec![
                part(
                    "d",
                    Kernel::Diagonal((0..n).map(|i| 0.5 + i as f64).collect()),
                ),
                part("c", Kernel::Constant(0.7)),
                part(
                    "o",
                    Kernel::Outer((0..n).map(|i| (i as f64).sin()).collect(), 2.0),
                ),
                part("b", Kernel::Brownian(t.clone(), 0.3)),
                part(
                    "g",
                    Kernel::GaussMarkov(t.clone(), vec![(1.5, 4.0), (2.0, 1e4)]),
                ),
            ],
        );
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).cos()).collect();
        let x = c.solve(&b).unwrap();
        let want = c
            .dense()
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b))
            .unwrap();
        for (g, w) in x.iter().zip(want.iter()) {
            assert!((g - w).abs() <= 1e-9 * want.amax(), "{g} vs {w}");
        }
        let no_white = Covariance::new(n, vec![part("c", Kernel::Constant(0.7))]);
        let mut d = vec![1.0; n];
        d[2] = 0.0;
        let zero = Covariance::new(n, vec![part("d", Kernel::Diagonal(d))]);
        assert!(zero.solve(&b).unwrap_err().contains("reading 3"));
        // A constant alone is singular: the iteration finds a direction of
        // no variance, and says so.
        let e = no_white.solve(&b).unwrap_err();
        assert!(
            e.contains("not positive definite") || e.contains("close to singular"),
            "{e}"
        );
    }

    #[test]
    fn overlapping_windows_are_refused() {
        let w = |start_s, dwell_s| Window { start_s, dwell_s };
        let e = TimeLine::new(vec![w(0.0, 2.0), w(1.0, 2.0)]).unwrap_err();
        assert!(e.contains("readings 1") && e.contains("overlap"), "{e}");
    }
}
