//! Analytic error propagation: the paper's formulas as published, and exact
//! first-order (delta-method) theory for every estimator.
//!
//! First order: an estimator `f` of readings `u` has, at the noise-free
//! readings `u₀`, `σ² = ∇fᵀ Σ ∇f` with `Σ` the readings' covariance. The
//! gradient is exact to rounding: forward-mode dual numbers (num-dual)
//! carried through the very code that computes the estimate, one pass per
//! reading, so there is no step size to tune and no second implementation
//! to drift from the first.

pub mod published;

use nalgebra::DMatrix;
use num_dual::{Dual64, DualStruct};

use crate::estimators::closed_form::Believed;
use crate::estimators::{Estimator, Undefined};
use crate::sensor::Calibration;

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
pub fn linear_cov(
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
pub fn linear_std(est: &Estimator, u0: &[f64], sigma: &[f64]) -> Result<f64, Undefined> {
    let g = gradient(est, u0)?;
    Ok(g.iter()
        .zip(sigma)
        .map(|(g, s)| (g * s).powi(2))
        .sum::<f64>()
        .sqrt())
}

/// First-order σ of estimator `j` of a white-noise cell at its noise-free
/// readings; `None` where the estimator has no truth (azimuth at a pole),
/// is not differentiable, or the cell's noise is not white.
pub fn cell_linear_std(c: &crate::mc::Cell, j: usize) -> Option<f64> {
    let e = &c.estimators[j];
    e.truth(c.lat, c.az_deg)?;
    match c.sigma() {
        Some(sigma) => linear_std(e, c.model.noise_free(), sigma).ok(),
        None => linear_cov(e, e, c.model.noise_free(), &c.model.covariance())
            .ok()
            .map(|v| v.max(0.0).sqrt()),
    }
}

/// First-order σ of estimator `j` of a cell from each source of random
/// error alone (their squares sum to the square of [`cell_linear_std`]).
pub fn cell_noise_budget(c: &crate::mc::Cell, j: usize) -> Option<Vec<(&'static str, f64)>> {
    let e = &c.estimators[j];
    e.truth(c.lat, c.az_deg)?;
    let g = gradient(e, c.model.noise_free()).ok()?;
    Some(
        c.model
            .noise_parts()
            .iter()
            .map(|p| (p.name, quadratic(&g, &p.cov).max(0.0).sqrt()))
            .collect(),
    )
}

/// First-order sensitivity of estimator `j` to each systematic error of
/// the cell's model: `(key, value, ∂error/∂p per user unit, × the value)`,
/// radians, from the gradient at the error-free readings.
pub fn cell_sensitivities(
    c: &crate::mc::Cell,
    j: usize,
) -> Option<Vec<(&'static str, f64, f64, f64)>> {
    let e = &c.estimators[j];
    e.truth(c.lat, c.az_deg)?;
    let sens = c.model.sensitivities();
    if sens.is_empty() {
        return Some(Vec::new());
    }
    let g = gradient(e, c.model.nominal()).ok()?;
    Some(
        sens.iter()
            .map(|s| {
                let d: f64 = g.iter().zip(&s.d_readings).map(|(a, b)| a * b).sum();
                (s.key, s.value, d, d * s.value)
            })
            .collect(),
    )
}

/// First-order systematic error of estimator `j` of a cell, radians: the
/// calibration errors' (`believed` against `truth`, see [`systematic`]) plus
/// every systematic sensor and scan error's contribution
/// ([`cell_sensitivities`]); `None` where the estimator has no truth or no
/// derivative.
pub fn cell_linear_systematic(
    c: &crate::mc::Cell,
    j: usize,
    truth: &Calibration,
    believed: &Calibration,
) -> Option<f64> {
    let e = &c.estimators[j];
    e.truth(c.lat, c.az_deg)?;
    let cal = systematic(e, c.model.noise_free(), truth, believed).ok()?;
    let sens = cell_sensitivities(c, j)?;
    Some(cal + sens.iter().map(|x| x.3).sum::<f64>())
}

/// `gᵀ Σ g`.
fn quadratic(g: &[f64], cov: &DMatrix<f64>) -> f64 {
    let mut s = 0.0;
    for (i, &x) in g.iter().enumerate() {
        for (j, &y) in g.iter().enumerate() {
            s += x * cov[(i, j)] * y;
        }
    }
    s
}

/// The readings' covariance for independent noise.
pub fn diagonal(sigma: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        sigma.len(),
        sigma.iter().map(|s| s * s),
    ))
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
