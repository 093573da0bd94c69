//! Second-order theory: the mean error that reading noise alone causes, by
//! second-order dual numbers through the estimators' own code.
//!
//! An estimator `f` of readings `u` with mean `μ` and covariance `Σ` has,
//! to second order in the noise,
//!
//! ```text
//! E[f(u)] − f(μ) ≈ ½ tr(H Σ) = ½ Σ_k l_kᵀ H l_k,      Σ = L Lᵀ,
//! ```
//!
//! `H` the Hessian of `f` at `μ` and `l_k` the columns of any factor `L`
//! of `Σ`. Each `l_kᵀ H l_k` is one directional second derivative
//! `d²/dt² f(μ + t·l_k)` at `t = 0`: one pass of a second-order dual number
//! (num-dual's `Dual2_64`, seeded with `l_k` as its first-derivative part)
//! through the very code that computes the estimate, exact to rounding, so
//! there is no step size and no second implementation. The whole Hessian
//! ([`hessian`], by hyper-dual numbers) is for checks.
//!
//! The expansion's next term is of relative size `(σ/(kU cos φ))²` for the
//! azimuth estimators (`σ` a reading's noise): it fails near the poles, and
//! at a pole itself (9)'s mean error is of first order in `σ` (see
//! `docs/second_order.md`). Only the covariance enters: for the error
//! models whose readings are themselves non-linear in a random parameter
//! (random indexing, whose `cos(θ + η)` moves the mean reading by
//! `O(σ_η²)`), that shift of the mean readings is not included.

use nalgebra::DMatrix;
use num_dual::{Dual2_64, HyperDual64};

use crate::estimators::{Estimator, Undefined};
use crate::model::covariance::Covariance;
use crate::model::imperfections::cholesky_psd;

/// `d²/dt² f(u0 + t·l)` at `t = 0`, the directional second derivative of
/// estimator `est` along `l`: `lᵀ H l`.
///
/// Errors where the estimator is undefined or not twice differentiable.
pub fn directional_second(est: &Estimator, u0: &[f64], l: &[f64]) -> Result<f64, Undefined> {
    let u: Vec<Dual2_64> = u0
        .iter()
        .zip(l)
        .map(|(&x, &d)| Dual2_64::new(x, d, 0.0))
        .collect();
    let v = est.evaluate(&u)?.v2;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Undefined::Singular)
    }
}

/// The Hessian `∂²f/∂u_r∂u_s` of an estimator at readings `u0`, by
/// hyper-dual numbers (one pass per pair `r ≤ s`).
pub fn hessian(est: &Estimator, u0: &[f64]) -> Result<DMatrix<f64>, Undefined> {
    let m = u0.len();
    let mut h = DMatrix::zeros(m, m);
    let mut u: Vec<HyperDual64> = u0.iter().map(|&x| HyperDual64::from(x)).collect();
    for r in 0..m {
        for s in r..m {
            u[r].eps1 = 1.0;
            u[s].eps2 = 1.0;
            let v = est.evaluate(&u)?.eps1eps2;
            u[r].eps1 = 0.0;
            u[s].eps2 = 0.0;
            if !v.is_finite() {
                return Err(Undefined::Singular);
            }
            h[(r, s)] = v;
            h[(s, r)] = v;
        }
    }
    Ok(h)
}

/// Second-order mean error for a covariance given by the columns `l` of a
/// factor `L` (`Σ = L Lᵀ`).
///
/// # Formula
/// `½ Σ_k l_kᵀ H l_k`, radians.
pub fn mean_from_factor<'a>(
    est: &Estimator,
    u0: &[f64],
    columns: impl IntoIterator<Item = &'a [f64]>,
) -> Result<f64, Undefined> {
    let mut s = 0.0;
    for l in columns {
        if l.iter().any(|&x| x != 0.0) {
            s += directional_second(est, u0, l)?;
        }
    }
    Ok(0.5 * s)
}

/// Second-order mean error for independent reading noise `sigma[r]`.
///
/// # Formula
/// `½ Σ_r σ_r² ∂²f/∂u_r²`: the columns of `L` are `σ_r e_r`.
///
/// ```
/// use gyrolat::estimators::{Estimator, EstimatorId};
/// use gyrolat::model::earth::{EARTH_RATE_RAD_S as U, Latitude};
/// use gyrolat::model::instrument::Instrument;
/// use gyrolat::model::scan::Scan;
/// use gyrolat::model::sensor::{Calibration, Sensor};
/// use gyrolat::propagation::second_order::mean_white;
///
/// let s = Sensor::new(50.0, 1.3).unwrap();
/// let lat = Latitude::from_deg(60.0).unwrap();
/// let ins = Instrument::single(s, Scan::paper());
/// let e = Estimator::new(EstimatorId::Eq7, &ins, Calibration::perfect(&s, lat, 30.0)).unwrap();
/// let u = ins.readings(lat, 30.0);
/// let ratio = 1e-3; // σ_U/(kU)
/// let b = mean_white(&e, &u, &vec![ratio * 1.3 * U; u.len()]).unwrap();
/// // −sin 2A / (2 cos² φ) in units of (σ_U/(kU))²:
/// let g = -(60f64.to_radians()).sin() / (2.0 * 0.25);
/// assert!((b / (ratio * ratio) / g - 1.0).abs() < 1e-9);
/// ```
pub fn mean_white(est: &Estimator, u0: &[f64], sigma: &[f64]) -> Result<f64, Undefined> {
    if est.rate_map().is_some() {
        return mean_cov(est, u0, &Covariance::independent("white", sigma));
    }
    let mut col = vec![0.0; u0.len()];
    let mut s = 0.0;
    let every: Vec<usize> = (0..u0.len()).collect();
    for r in est.reads().unwrap_or(every) {
        let sd = sigma[r];
        if sd == 0.0 {
            continue;
        }
        col[r] = sd;
        s += directional_second(est, u0, &col)?;
        col[r] = 0.0;
    }
    Ok(0.5 * s)
}

/// Second-order mean error for any reading covariance `cov` (positive
/// semi-definite), through a Cholesky factor of the covariance of what the
/// estimate depends on: a single-sensor least squares' `w = M·u`
/// ([`Estimator::rate_map`]; `tr(HΣ) = tr(H_w·MΣMᵀ)`, `O(n)`), else the
/// readings it reads ([`Estimator::reads`]; every reading for a
/// several-sensor fit, whose covariance is then dense).
///
/// # Formula
/// `½ tr(H Σ) = ½ Σ_k l_kᵀ H l_k`, `l_k` the columns of `L`, `Σ = L Lᵀ`.
pub fn mean_cov(est: &Estimator, u0: &[f64], cov: &Covariance) -> Result<f64, Undefined> {
    if let Some(map) = est.rate_map() {
        let w0 = super::rates(&map, u0);
        let l = cholesky_psd(&DMatrix::from_fn(map.len(), map.len(), {
            let c = cov.combinations(&map);
            move |i, j| c[i][j]
        }));
        let mut s = 0.0;
        for k in 0..map.len() {
            let w = std::array::from_fn(|i| {
                Dual2_64::new(w0[i], l.get(i).map_or(0.0, |row| row[k]), 0.0)
            });
            let v = est.evaluate_rates(w)?.v2;
            if !v.is_finite() {
                return Err(Undefined::Singular);
            }
            s += v;
        }
        return Ok(0.5 * s);
    }
    let idx = est.reads().unwrap_or_else(|| (0..u0.len()).collect());
    let l = cholesky_psd(&cov.sub(&idx));
    let columns: Vec<Vec<f64>> = (0..idx.len())
        .map(|k| {
            let mut c = vec![0.0; u0.len()];
            for (a, &r) in idx.iter().enumerate() {
                c[r] = l[a][k];
            }
            c
        })
        .collect();
    mean_from_factor(est, u0, columns.iter().map(Vec::as_slice))
}
