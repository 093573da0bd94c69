//! Analytic error propagation: the paper's formulas as published, exact
//! first-order (delta-method) theory for every estimator, and the
//! second-order mean error ([`second_order`]).
//!
//! First order: an estimator `f` of readings `u` has, at the noise-free
//! readings `u₀`, `σ² = ∇fᵀ Σ ∇f` with `Σ` the readings' covariance. The
//! gradient is exact to rounding: forward-mode dual numbers (num-dual)
//! carried through the very code that computes the estimate, one pass per
//! reading, so there is no step size to tune and no second implementation
//! to drift from the first.

pub mod published;
pub mod second_order;

use num_dual::{Dual64, DualStruct};

use crate::estimators::closed_form::Believed;
use crate::estimators::{Estimator, Undefined};
use crate::model::covariance::Covariance;
use crate::model::sensor::Calibration;

/// The gradient `∂f/∂u_r` of an estimator at readings `u0`.
///
/// Errors where the estimator is undefined or not differentiable (e.g. the
/// latitude of (9) exactly at a pole, where `√(x² + y²)` has no derivative).
///
/// A single-sensor least squares is `f(w)` of the fixed map `w = M·u`
/// ([`Estimator::rate_map`]): the pass seeded at reading `r` carries
/// `w = (M·u₀, M[·][r])` through `f`, which is what the pass through the
/// whole solve carries (its other terms are zeros), so each reading costs
/// one evaluation of `f` and the gradient is `O(n)` rather than `O(n²)`.
pub fn gradient(est: &Estimator, u0: &[f64]) -> Result<Vec<f64>, Undefined> {
    let finite = |d: f64| {
        if d.is_finite() {
            Ok(d)
        } else {
            Err(Undefined::Singular)
        }
    };
    if let Some(map) = est.rate_map() {
        let w0 = rates(&map, u0);
        return (0..u0.len())
            .map(|r| {
                let w = std::array::from_fn(|k| {
                    Dual64::new(w0[k], map.get(k).map_or(0.0, |row| row[r]))
                });
                finite(est.evaluate_rates(w)?.eps)
            })
            .collect();
    }
    let mut g = Vec::with_capacity(u0.len());
    let mut u: Vec<Dual64> = u0.iter().map(|&x| Dual64::from(x)).collect();
    for r in 0..u0.len() {
        u[r] = Dual64::new(u0[r], 1.0);
        let d = est.evaluate(&u)?.eps;
        u[r] = Dual64::from(u0[r]);
        g.push(finite(d)?);
    }
    Ok(g)
}

/// `w = M·u` for the rows of `map` (zero past them), each sum over the
/// readings in order from zero, as the solve forms it.
pub(crate) fn rates(map: &[Vec<f64>], u: &[f64]) -> [f64; 3] {
    std::array::from_fn(|k| {
        map.get(k).map_or(0.0, |row| {
            row.iter().zip(u).fold(0.0, |s, (m, x)| s + x * m)
        })
    })
}

/// First-order covariance of two estimators' errors from the same readings.
///
/// # Formula
/// `cov = ∇fᵀ Σ ∇g`, `Σ` the readings' covariance (`O(n)` for its
/// structured parts).
pub fn first_order_cov(
    a: &Estimator,
    b: &Estimator,
    u0: &[f64],
    cov: &Covariance,
) -> Result<f64, Undefined> {
    let ga = gradient(a, u0)?;
    let gb = if std::ptr::eq(a, b) {
        ga.clone()
    } else {
        gradient(b, u0)?
    };
    Ok(cov.quadratic(&ga, &gb))
}

/// First-order σ for independent reading noise `sigma[r]`.
///
/// # Formula
/// `σ = √(Σ_r (∂f/∂u_r)² σ_r²)`.
pub fn first_order_std(est: &Estimator, u0: &[f64], sigma: &[f64]) -> Result<f64, Undefined> {
    let g = gradient(est, u0)?;
    Ok(g.iter()
        .zip(sigma)
        .map(|(g, s)| (g * s).powi(2))
        .sum::<f64>()
        .sqrt())
}

/// First-order systematic error from calibration errors: the derivative of
/// the estimate along `believed − true`, at the noise-free readings `u0`.
///
/// # Formula
/// `δ = Σ_p (∂f/∂p)·(p_believed − p_true)` over `p ∈ {U0, k, φ, A}`. It is
/// zero for the invariant estimators, which do not read the calibration.
pub fn systematic(
    est: &Estimator,
    u0: &[f64],
    truth: &Calibration,
    believed: &Calibration,
) -> Result<f64, Undefined> {
    let d = |t: f64, b: f64| Dual64::new(t, b - t);
    let cal = Believed {
        bias_rad_s: d(truth.bias_rad_s, believed.bias_rad_s),
        scale_factor: d(truth.scale_factor, believed.scale_factor),
        lat_rad: d(truth.lat_rad, believed.lat_rad),
        az_rad: d(truth.az_rad, believed.az_rad),
    };
    let u: Vec<Dual64> = u0.iter().map(|&x| Dual64::from(x)).collect();
    let v = est.evaluate_believing(&u, &cal)?;
    if v.eps.is_finite() && v.re().is_finite() {
        Ok(v.eps)
    } else {
        Err(Undefined::Singular)
    }
}
