//! Ordinary least squares for the zero offset(s) and the Earth-rate vector
//! in the instrument frame, from any scan: the generalisation of the
//! paper's estimators its conclusion calls for.
//!
//! `lsq_*` are ordinary least squares (equal weights, [`crate::estimators::Estimator::new`]);
//! [`LinearLsq::new`] also takes per-reading weights. `gls_*` are
//! generalised least squares ([`LinearLsq::generalised`]): weighted by the
//! inverse of the readings' full covariance `Σ`, through its Cholesky
//! factor `Σ = LLᵀ` (whitened design `L⁻¹A`), so that unequal variances and
//! correlations between readings are weighted in. Either is a fixed matrix
//! applied to the readings, followed by the same `atan2`'s.
//!
//! One sensor: the model `U_r = U0 + n_r · w` with `w = k·Ω` (instrument
//! frame) is linear in `(U0, w)`, so the weighted solution is a fixed
//! `4 × m` matrix applied to the readings. The directions must not all lie
//! on one plane (a plane through the origin leaves a component of `w`
//! unseen; any other plane, e.g. a cone, confounds it with `U0`).
//!
//! Azimuth alone ([`LinearLsq::level`]): directions all at one elevation
//! `e` (a horizontal ring, `e = 0`, or a cone) fit `U0 + w_z sin e` and the
//! two horizontal components `(w_x, w_y)`, a fixed `3 × m` matrix; the
//! azimuth follows from them as below, the latitude not at all.
//!
//! Carousel (`carousel_az`): a table turning at a constant rate, sampled
//! back to back, `n` samples of `Δ` seconds sweeping `s` each
//! ([`crate::model::scan::Scan::carousel`]). Sample `j` averages the rate
//! over its sweep: `U_j = U0 + h·kU cos φ cos(A + θ_j) + …` with `θ_j` its
//! mid-angle and `h = sinc(s/2)`, the attenuation the design matrix carries
//! in its directions. The fit is the level one above (`U0`, `a = w_x`,
//! `b = w_y`), and `A = atan2(−b, a)`: `h` scales `a` and `b` alike and does
//! not bias `A`. White-noise first order, angle random walk `N` (rad/√s),
//! whole turns, `|s| < 180°`: the samples' noise is independent with
//! `σ² = k²N²/Δ`, and over whole turns `Σ cos θ_j = Σ sin θ_j = Σ cos 2θ_j =
//! Σ sin 2θ_j = 0` (geometric sums of `e^{iθ_j}`, `e^{2iθ_j}` with ratio
//! `e^{is} ≠ 1`, `e^{2is} ≠ 1`), so the columns `1, h cos θ_j, h sin θ_j`
//! are orthogonal with `Σ h² cos² θ_j = Σ h² sin² θ_j = n h²/2`. Then
//! `var a = var b = 2σ²/(n h²)`, independent, and with `a = kU cos φ cos A`,
//! `b = −kU cos φ sin A`: `σ_A² = var a·sin²A/c² + var b·cos²A/c²` with
//! `c = kU cos φ`, that is
//!
//! ```text
//! σ_A = √(2/n)·σ/(h·kU cos φ) = N·√(2/T)/(U cos φ · sinc(s/2)),  T = nΔ,
//! ```
//!
//! independent of `A`: `sinc(s/2)` is the sample-interval attenuation (1 −
//! s²/24 for small sweeps). `tests/schemes.rs` checks it against the
//! propagated first order and Monte Carlo.
//!
//! Several sensors, each with its own zero offset `b_j` and scale factor
//! `k_j`: `U_r = b_j + ρ_j (n_r · w)` with `ρ_j = k_j/k_0` (`ρ_0 = 1`), solved
//! by Gauss–Newton from the primary sensor's linear solution.
//!
//! Azimuth and latitude follow from `w = kU(cos φ cos A, −cos φ sin A, sin φ)`:
//! `A = atan2(−s·w_y, s·w_x)`, `φ = atan2(s·w_z, √(w_x² + w_y²))`.

use nalgebra::{DMatrix, DVector};

use super::closed_form::atan2_checked;
use super::{Scalar, Undefined};
use crate::model::covariance::{Covariance, dot};

/// Smallest ratio of singular values of the weighted design matrix below
/// which the direction set counts as degenerate.
pub const RANK_TOLERANCE: f64 = 1e-9;

fn check_rank(design: &DMatrix<f64>) -> Result<(), Undefined> {
    let sv = design.clone().svd(false, false).singular_values;
    let max = sv.max();
    let min = sv.min();
    if design.nrows() < design.ncols() || max.is_nan() || max <= 0.0 || min / max < RANK_TOLERANCE {
        Err(Undefined::Degenerate)
    } else {
        Ok(())
    }
}

/// Weighted linear least squares for one sensor: `(U0, w)` from the readings.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLsq {
    /// `(AᵀWA)⁻¹AᵀW`, 4 × m (rows `U0, w_x, w_y, w_z`), or 3 × m for
    /// [`Self::level`] (rows `U0 + w_z sin e, w_x, w_y`).
    pinv: DMatrix<f64>,
}

impl LinearLsq {
    /// Prepares the solution for sensing directions `dirs` (instrument frame)
    /// with weights `weights` (e.g. `1/σ_r²`; all equal for ordinary least squares).
    pub fn new(dirs: &[[f64; 3]], weights: &[f64]) -> Result<Self, Undefined> {
        Self::fit(dirs, weights, 4)
    }

    /// The azimuth-only fit for directions all at one elevation (the same
    /// `z` component, e.g. a horizontal ring): `U0 + w_z sin e`, `w_x`,
    /// `w_y`. Refused (degenerate) for directions at several elevations,
    /// which [`Self::new`] serves, and for ones that do not determine the
    /// horizontal components (fewer than three distinct azimuths).
    pub fn level(dirs: &[[f64; 3]], weights: &[f64]) -> Result<Self, Undefined> {
        if !is_level(dirs) {
            return Err(Undefined::Degenerate);
        }
        Self::fit(dirs, weights, 3)
    }

    /// Generalised least squares: `(AᵀΣ⁻¹A)⁻¹AᵀΣ⁻¹` for directions `dirs`
    /// and the readings' covariance `cov` (m × m, positive definite), the
    /// full fit or, with `level`, the azimuth-only fit of [`Self::level`].
    /// Computed through the Cholesky factor `Σ = LLᵀ`: with `Ã = L⁻¹A`, the
    /// matrix is `(ÃᵀÃ)⁻¹Ãᵀ L⁻¹`, and the rank test is on `Ã`. A covariance
    /// that is not positive definite (or not m × m, or not finite) is
    /// degenerate.
    pub fn generalised(
        dirs: &[[f64; 3]],
        cov: &DMatrix<f64>,
        level: bool,
    ) -> Result<Self, Undefined> {
        let m = dirs.len();
        if cov.nrows() != m || cov.ncols() != m || cov.iter().any(|x| !x.is_finite()) {
            return Err(Undefined::Degenerate);
        }
        if level && !is_level(dirs) {
            return Err(Undefined::Degenerate);
        }
        let cols = if level { 3 } else { 4 };
        let a = DMatrix::from_fn(m, cols, |r, c| if c == 0 { 1.0 } else { dirs[r][c - 1] });
        let chol = cov.clone().cholesky().ok_or(Undefined::Degenerate)?;
        let l = chol.l();
        let l_inv = l
            .solve_lower_triangular(&DMatrix::identity(m, m))
            .ok_or(Undefined::Degenerate)?;
        let aw = &l_inv * &a;
        check_rank(&aw)?;
        let normal = aw.transpose() * &aw;
        let inv = normal.try_inverse().ok_or(Undefined::Degenerate)?;
        Ok(Self {
            pinv: inv * aw.transpose() * l_inv,
        })
    }

    /// [`Self::generalised`] for a structured covariance, with no `m × m`
    /// matrix: each column `a_c` of the design matrix gives `y_c = Σ⁻¹a_c`
    /// by conjugate gradients ([`Covariance::solve`]), and the map is
    /// `(AᵀY)⁻¹Yᵀ`. It is unbiased exactly (`(AᵀY)⁻¹YᵀA = I` whatever the
    /// solves' rounding), and generalised least squares to their
    /// tolerance. The rank test is on `AᵀΣ⁻¹A`, whose eigenvalues are the
    /// squared singular values of `L⁻¹A`. `Err` says why the solves fail,
    /// or that the directions are degenerate.
    pub fn generalised_structured(
        dirs: &[[f64; 3]],
        cov: &Covariance,
        level: bool,
    ) -> Result<Self, String> {
        let m = dirs.len();
        let degenerate = || Undefined::Degenerate.to_string();
        if cov.len() != m || (level && !is_level(dirs)) {
            return Err(degenerate());
        }
        let cols = if level { 3 } else { 4 };
        let col = |c: usize| -> Vec<f64> {
            dirs.iter()
                .map(|d| if c == 0 { 1.0 } else { d[c - 1] })
                .collect()
        };
        let a: Vec<Vec<f64>> = (0..cols).map(col).collect();
        let y = a
            .iter()
            .map(|a| cov.solve(a))
            .collect::<Result<Vec<_>, _>>()?;
        let normal = DMatrix::from_fn(cols, cols, |i, j| {
            0.5 * (dot(&a[i], &y[j]) + dot(&a[j], &y[i]))
        });
        let eig = normal.clone().symmetric_eigen().eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        if !(hi > 0.0 && lo / hi >= RANK_TOLERANCE * RANK_TOLERANCE) {
            return Err(degenerate());
        }
        let inv = normal.try_inverse().ok_or_else(degenerate)?;
        let yt = DMatrix::from_fn(cols, m, |c, r| y[c][r]);
        Ok(Self { pinv: inv * yt })
    }

    /// The fit of the first `cols` of `1, n_x, n_y, n_z`.
    fn fit(dirs: &[[f64; 3]], weights: &[f64], cols: usize) -> Result<Self, Undefined> {
        assert_eq!(dirs.len(), weights.len(), "one weight per direction");
        let m = dirs.len();
        let a = DMatrix::from_fn(m, cols, |r, c| if c == 0 { 1.0 } else { dirs[r][c - 1] });
        let sw = DVector::from_iterator(m, weights.iter().map(|w| w.sqrt()));
        if weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(Undefined::Degenerate);
        }
        let aw = DMatrix::from_fn(m, cols, |r, c| a[(r, c)] * sw[r]);
        check_rank(&aw)?;
        let normal = aw.transpose() * &aw;
        let inv = normal.try_inverse().ok_or(Undefined::Degenerate)?;
        let mut atw = a.transpose();
        for r in 0..m {
            for c in 0..cols {
                atw[(c, r)] *= weights[r];
            }
        }
        Ok(Self { pinv: inv * atw })
    }

    /// Whether this is the azimuth-only fit of [`Self::level`].
    pub fn is_level(&self) -> bool {
        self.pinv.nrows() == 3
    }

    /// Number of readings it expects.
    pub fn len(&self) -> usize {
        self.pinv.ncols()
    }

    /// Always false: a solver has at least four readings.
    pub fn is_empty(&self) -> bool {
        self.pinv.ncols() == 0
    }

    /// `[U0, w_x, w_y, w_z]` for readings `u`; for [`Self::level`],
    /// `[U0 + w_z sin e, w_x, w_y, 0]`.
    pub fn solve<D: Scalar>(&self, u: &[D]) -> [D; 4] {
        let mut x = [D::from(0.0); 4];
        for (row, xr) in x.iter_mut().enumerate().take(self.pinv.nrows()) {
            let mut acc = D::from(0.0);
            for (c, &ur) in u.iter().enumerate() {
                acc += ur * self.pinv[(row, c)];
            }
            *xr = acc;
        }
        x
    }

    /// The coefficient matrix `(AᵀWA)⁻¹AᵀW` (4 × m, or 3 × m for [`Self::level`]).
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.pinv
    }
}

/// Whether every direction has the same `z` component (one elevation): the
/// directions then lie on one plane, which the full fit cannot use.
pub fn is_level(dirs: &[[f64; 3]]) -> bool {
    dirs.iter().all(|d| d[2] == dirs[0][2])
}

/// Least squares for several sensors with their own zero offsets and scale factors.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiLsq {
    sensor_of: Vec<usize>,
    n_sensors: usize,
    dirs: Vec<[f64; 3]>,
    weights: Vec<f64>,
    primary: LinearLsq,
    primary_rows: Vec<usize>,
}

/// Most Gauss–Newton iterations before giving up.
const GN_MAX_ITER: usize = 50;

/// A last Gauss–Newton step below this fraction of `|p|` is rounding: the
/// iteration has converged even if it never reached 1e-15.
const GN_ROUNDING_FLOOR: f64 = 1e-13;

impl MultiLsq {
    /// Prepares the solution; `sensor_of[r]` is the sensor of reading `r`
    /// (sensor 0 is the reference, whose directions must not be coplanar).
    pub fn new(
        dirs: &[[f64; 3]],
        weights: &[f64],
        sensor_of: &[usize],
        n_sensors: usize,
    ) -> Result<Self, Undefined> {
        let primary_rows: Vec<usize> = (0..dirs.len()).filter(|&r| sensor_of[r] == 0).collect();
        let pd: Vec<[f64; 3]> = primary_rows.iter().map(|&r| dirs[r]).collect();
        let pw: Vec<f64> = primary_rows.iter().map(|&r| weights[r]).collect();
        let primary = LinearLsq::new(&pd, &pw)?;
        for j in 1..n_sensors {
            if sensor_of.iter().filter(|&&s| s == j).count() < 2 {
                return Err(Undefined::Degenerate);
            }
        }
        Ok(Self {
            sensor_of: sensor_of.to_vec(),
            n_sensors,
            dirs: dirs.to_vec(),
            weights: weights.to_vec(),
            primary,
            primary_rows,
        })
    }

    fn n_params(&self) -> usize {
        2 * self.n_sensors + 2
    }

    /// Model values and Jacobian at parameters `p = [b_0..b_{S−1}, ρ_1..ρ_{S−1}, w]`.
    fn model(&self, p: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let s = self.n_sensors;
        let m = self.dirs.len();
        let w = [p[2 * s - 1], p[2 * s], p[2 * s + 1]];
        let mut h = DVector::zeros(m);
        let mut jac = DMatrix::zeros(m, self.n_params());
        for r in 0..m {
            let j = self.sensor_of[r];
            let d = self.dirs[r];
            let nw = d[0] * w[0] + d[1] * w[1] + d[2] * w[2];
            let rho = if j == 0 { 1.0 } else { p[s + j - 1] };
            h[r] = p[j] + rho * nw;
            jac[(r, j)] = 1.0;
            if j > 0 {
                jac[(r, s + j - 1)] = nw;
            }
            for c in 0..3 {
                jac[(r, 2 * s - 1 + c)] = rho * d[c];
            }
        }
        (h, jac)
    }

    /// The Gauss–Newton step matrix `(JᵀWJ)⁻¹JᵀW` at `p`.
    fn step_matrix(&self, jac: &DMatrix<f64>) -> Result<DMatrix<f64>, Undefined> {
        let mut jtw = jac.transpose();
        for r in 0..jac.nrows() {
            for c in 0..jac.ncols() {
                jtw[(c, r)] *= self.weights[r];
            }
        }
        let normal = &jtw * jac;
        let inv = normal.try_inverse().ok_or(Undefined::Degenerate)?;
        Ok(inv * jtw)
    }

    /// `w` (the reference sensor's `k_0·Ω`) for readings `u`.
    ///
    /// Iterates in `f64`; the result is then carried through one final step
    /// in `D`, so dual-number inputs get the exact first-order derivative
    /// (the implicit-function derivative at the solution). Second-order dual
    /// numbers take further chord steps on the normal equations
    /// `Jᵀ(p)W(u − h(p)) = 0` in `D` (the model and its Jacobian evaluated
    /// in `D`, the step matrix fixed at the solution): where the readings fit
    /// the model exactly, as noise-free readings do, each step makes one more
    /// order of the derivative parts exact, so they end with the exact
    /// second derivative of the least-squares solution.
    pub fn solve<D: Scalar>(&self, u: &[D]) -> Result<[D; 3], Undefined> {
        let s = self.n_sensors;
        let m = self.dirs.len();
        let re: Vec<f64> = u.iter().map(|x| x.re()).collect();
        let pu: Vec<f64> = self.primary_rows.iter().map(|&r| re[r]).collect();
        let x0 = self.primary.solve(&pu);
        let w = [x0[1], x0[2], x0[3]];
        let mut p = DVector::zeros(self.n_params());
        p[0] = x0[0];
        p[2 * s - 1] = w[0];
        p[2 * s] = w[1];
        p[2 * s + 1] = w[2];
        // Each further sensor: a line fit of its readings against n·w.
        for j in 1..s {
            let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for r in (0..m).filter(|&r| self.sensor_of[r] == j) {
                let d = self.dirs[r];
                let x = d[0] * w[0] + d[1] * w[1] + d[2] * w[2];
                let wt = self.weights[r];
                sw += wt;
                sx += wt * x;
                sy += wt * re[r];
                sxx += wt * x * x;
                sxy += wt * x * re[r];
            }
            let det = sw * sxx - sx * sx;
            if det.is_nan() || det == 0.0 {
                return Err(Undefined::Degenerate);
            }
            p[s + j - 1] = (sw * sxy - sx * sy) / det;
            p[j] = (sy - p[s + j - 1] * sx) / sw;
        }
        let uvec = DVector::from_vec(re);
        let mut converged = false;
        let mut last_step = f64::INFINITY;
        for _ in 0..GN_MAX_ITER {
            let (h, jac) = self.model(&p);
            let dp = self.step_matrix(&jac)? * (&uvec - h);
            p += &dp;
            last_step = dp.norm() / p.norm();
            if dp.norm() <= 1e-15 * p.norm() {
                converged = true;
                break;
            }
        }
        // Readings that do not fit the model exactly (noise) can leave the
        // steps hovering just above 1e-15·|p| at the rounding floor (seen at
        // 1.4e-15–2.7e-15): converged all the same, not degenerate.
        converged |= last_step <= GN_ROUNDING_FLOOR;
        if !converged || p.iter().any(|x| !x.is_finite()) {
            return Err(Undefined::Degenerate);
        }
        let (h, jac) = self.model(&p);
        let step = self.step_matrix(&jac)?;
        if D::NDERIV >= 2 {
            return self.refine(u, &p, &h, &jac, &step);
        }
        let mut out = [D::from(0.0); 3];
        for (c, o) in out.iter_mut().enumerate() {
            let row = 2 * s - 1 + c;
            let mut acc = D::from(p[row]);
            for r in 0..m {
                acc += (u[r] - h[r]) * step[(row, r)];
            }
            *o = acc;
        }
        Ok(out)
    }

    /// The last steps of [`Self::solve`] for second-order dual numbers: the
    /// first-order step for every parameter, then `D::NDERIV` chord steps
    /// `p ← p + (JᵀWJ)⁻¹·Jᵀ(p)W(u − h(p))` with `J(p)`, `h(p)` in `D`.
    fn refine<D: Scalar>(
        &self,
        u: &[D],
        p: &DVector<f64>,
        h: &DVector<f64>,
        jac: &DMatrix<f64>,
        step: &DMatrix<f64>,
    ) -> Result<[D; 3], Undefined> {
        let s = self.n_sensors;
        let np = self.n_params();
        let mut pd: Vec<D> = (0..np)
            .map(|row| {
                let mut acc = D::from(p[row]);
                for (r, &ur) in u.iter().enumerate() {
                    acc += (ur - h[r]) * step[(row, r)];
                }
                acc
            })
            .collect();
        let mut jtw = jac.transpose();
        for r in 0..jac.nrows() {
            for c in 0..jac.ncols() {
                jtw[(c, r)] *= self.weights[r];
            }
        }
        let inv = (&jtw * jac).try_inverse().ok_or(Undefined::Degenerate)?;
        for _ in 0..D::NDERIV {
            // Jᵀ(p)·W·(u − h(p)) in D.
            let mut g = vec![D::from(0.0); np];
            for (r, &ur) in u.iter().enumerate() {
                let j = self.sensor_of[r];
                let d = self.dirs[r];
                let nw = pd[2 * s - 1] * d[0] + pd[2 * s] * d[1] + pd[2 * s + 1] * d[2];
                let rho = if j == 0 { D::from(1.0) } else { pd[s + j - 1] };
                let wres = (ur - pd[j] - rho * nw) * self.weights[r];
                g[j] += wres;
                if j > 0 {
                    g[s + j - 1] += wres * nw;
                }
                for c in 0..3 {
                    g[2 * s - 1 + c] += wres * rho * d[c];
                }
            }
            let dp: Vec<D> = (0..np)
                .map(|row| {
                    g.iter()
                        .enumerate()
                        .fold(D::from(0.0), |acc, (c, &x)| acc + x * inv[(row, c)])
                })
                .collect();
            for (x, d) in pd.iter_mut().zip(dp) {
                *x += d;
            }
        }
        Ok([pd[2 * s - 1], pd[2 * s], pd[2 * s + 1]])
    }
}

/// Azimuth from `w`: `atan2(−s·w_y, s·w_x)`.
pub fn azimuth<D: Scalar>(w: [D; 3], s: f64) -> Result<D, Undefined> {
    atan2_checked(-w[1] * s, w[0] * s)
}

/// Latitude from `w`: `atan2(s·w_z, √(w_x² + w_y²))`.
pub fn latitude<D: Scalar>(w: [D; 3], s: f64) -> Result<D, Undefined> {
    atan2_checked(w[2] * s, (w[0] * w[0] + w[1] * w[1]).sqrt())
}
