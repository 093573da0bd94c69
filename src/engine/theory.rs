//! Theory of a cell: its estimators' first-order σ, noise budget and
//! systematic errors, and the second-order mean error the noise causes, from
//! the cell's reading model, by the propagation layer.

use super::Cell;
use crate::estimators::Undefined;
use crate::model::sensor::Calibration;
use crate::propagation::{first_order_cov, first_order_std, gradient, second_order, systematic};

impl Cell {
    /// First-order σ of estimator `j` of a white-noise cell at its noise-free
    /// readings; `None` where the estimator has no truth (azimuth at a pole),
    /// is not differentiable, or the cell's noise is not white.
    pub fn first_order_std(&self, j: usize) -> Option<f64> {
        self.first_order_std_or_why(j).ok()
    }

    /// [`Self::first_order_std`], or why it is undefined: [`Undefined::Pole`] for
    /// an azimuth at a pole, [`Undefined::Singular`] where the estimator
    /// has no derivative (an arccos at ±1), or why the estimator itself is
    /// undefined at the noise-free readings.
    pub fn first_order_std_or_why(&self, j: usize) -> Result<f64, Undefined> {
        let e = &self.estimators[j];
        e.truth(self.lat, self.az_deg).ok_or(Undefined::Pole)?;
        match self.sigma() {
            Some(sigma) => first_order_std(e, self.model.noise_free(), sigma),
            None => first_order_cov(e, e, self.model.noise_free(), &self.model.covariance())
                .map(|v| v.max(0.0).sqrt()),
        }
    }

    /// First-order σ of estimator `j` of a cell from each source of random
    /// error alone (their squares sum to the square of [`Self::first_order_std`]).
    pub fn noise_budget(&self, j: usize) -> Option<Vec<(String, f64)>> {
        let e = &self.estimators[j];
        e.truth(self.lat, self.az_deg)?;
        let g = gradient(e, self.model.noise_free()).ok()?;
        Some(
            self.model
                .covariance()
                .parts()
                .iter()
                .map(|p| {
                    let mut s = vec![0.0; g.len()];
                    p.cov.apply_add(&g, &mut s);
                    let v: f64 = g.iter().zip(&s).map(|(a, b)| a * b).sum();
                    (p.name.to_string(), v.max(0.0).sqrt())
                })
                .collect(),
        )
    }

    /// Second-order mean error of estimator `j` that the cell's random
    /// errors cause, radians: `E[error] − error at the noise-free readings ≈
    /// ½ tr(H Σ)`, `H` the estimator's Hessian at the noise-free readings and
    /// `Σ` the readings' covariance (the white-noise σ's where the model is
    /// white); `None` where the estimator has no truth or is not twice
    /// differentiable. Add the noise-free error for the expected error.
    pub fn second_order_mean(&self, j: usize) -> Option<f64> {
        let e = &self.estimators[j];
        e.truth(self.lat, self.az_deg)?;
        let u = self.model.noise_free();
        match self.sigma() {
            Some(sigma) => second_order::mean_white(e, u, sigma).ok(),
            None => second_order::mean_cov(e, u, &self.model.covariance()).ok(),
        }
    }

    /// First-order sensitivity of estimator `j` to each systematic error of
    /// the cell's model: `(key, value, ∂error/∂p per user unit, × the value)`,
    /// radians, from the gradient at the error-free readings.
    pub fn sensitivities(&self, j: usize) -> Option<Vec<(String, f64, f64, f64)>> {
        let e = &self.estimators[j];
        e.truth(self.lat, self.az_deg)?;
        let sens = self.model.sensitivities();
        if sens.is_empty() {
            return Some(Vec::new());
        }
        let g = gradient(e, self.model.nominal()).ok()?;
        Some(
            sens.iter()
                .map(|s| {
                    let d: f64 = g.iter().zip(&s.d_readings).map(|(a, b)| a * b).sum();
                    (s.key.clone(), s.value, d, d * s.value)
                })
                .collect(),
        )
    }

    /// First-order systematic error of estimator `j` of a cell, radians: the
    /// calibration errors' (`believed` against `truth`, see [`systematic`]) plus
    /// every systematic sensor and scan error's contribution
    /// ([`Self::sensitivities`]); `None` where the estimator has no truth or no
    /// derivative.
    pub fn first_order_systematic(
        &self,
        j: usize,
        truth: &Calibration,
        believed: &Calibration,
    ) -> Option<f64> {
        let e = &self.estimators[j];
        e.truth(self.lat, self.az_deg)?;
        let cal = systematic(e, self.model.noise_free(), truth, believed).ok()?;
        let sens = self.sensitivities(j)?;
        Some(cal + sens.iter().map(|x| x.3).sum::<f64>())
    }
}
