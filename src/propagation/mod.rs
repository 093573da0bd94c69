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

use nalgebra::DMatrix;
use num_dual::{Dual64, DualStruct};

use crate::estimators::closed_form::Believed;
use crate::estimators::{Estimator, Undefined};
use crate::model::sensor::Calibration;

/// The gradient `∂f/∂u_r` of an estimator at readings `u0`.
///
/// Errors where the estimator is undefined or not differentiable (e.g. the
/// latitude of (9) exactly at a pole, where `√(x² + y²)` has no derivative).
pub fn gradient(est: &Estimator, u0: &[f64]) -> Result<Vec<f64>, Undefined> {
    let mut g = Vec::with_capacity(u0.len());
    let mut u: Vec<Dual64> = u0.iter().map(|&x| Dual64::from(x)).collect();
    for r in 0..u0.len() {
        u[r] = Dual64::new(u0[r], 1.0);
        let d = est.evaluate(&u)?.eps;
        u[r] = Dual64::from(u0[r]);
        if !d.is_finite() {
            return Err(Undefined::Singular);
        }
        g.push(d);
    }
    Ok(g)
}

/// First-order covariance of two estimators' errors from the same readings.
///
/// # Formula
/// `cov = ∇fᵀ Σ ∇g`, `Σ` the readings' covariance matrix.
pub fn first_order_cov(
    a: &Estimator,
    b: &Estimator,
    u0: &[f64],
    cov: &DMatrix<f64>,
) -> Result<f64, Undefined> {
    let ga = gradient(a, u0)?;
    let gb = if std::ptr::eq(a, b) {
        ga.clone()
    } else {
        gradient(b, u0)?
    };
    let mut s = 0.0;
    for (i, &x) in ga.iter().enumerate() {
        for (j, &y) in gb.iter().enumerate() {
            s += x * cov[(i, j)] * y;
        }
    }
    Ok(s)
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

/// `gᵀ Σ g`.
pub fn quadratic(g: &[f64], cov: &DMatrix<f64>) -> f64 {
    let mut s = 0.0;
    for (i, &x) in g.iter().enumerate() {
        for (j, &y) in g.iter().enumerate() {
            s += x * cov[(i, j)] * y;
        }
    }
    s
}

pub use crate::model::reading::diagonal;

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
