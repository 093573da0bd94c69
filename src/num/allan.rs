//! Confidence intervals of an Allan deviation.
//!
//! Method (IEEE Std 952-1997, Annex C, the convention of inertial-sensor
//! Allan analysis): an Allan variance from `N` samples at cluster size `m`
//! has `ν = N/m − 1` equivalent degrees of freedom, the number of
//! independent (non-overlapping) cluster differences, and
//! `ν·σ̂²/σ² ~ χ²(ν)`. The interval of σ at level `1 − α` is
//! `[σ̂·√(ν/χ²_{1−α/2}(ν)), σ̂·√(ν/χ²_{α/2}(ν))]`. The overlapping estimator
//! has at least these degrees of freedom for white and flicker noise, so
//! the interval is conservative there; for random-walk noise at the
//! longest τ it can be somewhat narrow (Greenhall's noise-dependent
//! degrees of freedom would be sharper, at the cost of identifying the
//! noise type at each τ).

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Equivalent degrees of freedom of the Allan variance at cluster size
/// `m` from `n` samples: `n/m − 1`, at least 1.
pub fn edf(n: u64, m: u64) -> f64 {
    (n as f64 / m.max(1) as f64 - 1.0).max(1.0)
}

/// The two-sided interval of an Allan deviation `adev` with `edf` degrees
/// of freedom at confidence `level` (e.g. 0.95).
///
/// ```
/// use gyrolat::num::allan::interval;
/// let (lo, hi) = interval(1.0, 99.0, 0.95);
/// assert!(lo < 1.0 && hi > 1.0 && (hi - lo - 0.28).abs() < 0.01);
/// ```
pub fn interval(adev: f64, edf: f64, level: f64) -> (f64, f64) {
    match ChiSquared::new(edf) {
        Ok(chi) => {
            let a = (1.0 - level) / 2.0;
            let (q_lo, q_hi) = (chi.inverse_cdf(a), chi.inverse_cdf(1.0 - a));
            (adev * (edf / q_hi).sqrt(), adev * (edf / q_lo).sqrt())
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_matches_tabulated_chi_square_quantiles() {
        // χ²(10): 2.5 % = 3.24697, 97.5 % = 20.48318 (standard tables).
        let (lo, hi) = interval(1.0, 10.0, 0.95);
        assert!((lo - (10.0f64 / 20.48318).sqrt()).abs() < 1e-5, "{lo}");
        assert!((hi - (10.0f64 / 3.24697).sqrt()).abs() < 1e-5, "{hi}");
        assert_eq!(edf(1000, 10), 99.0);
        assert_eq!(edf(10, 10), 1.0);
    }
}
