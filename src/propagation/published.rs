//! The paper's error formulas (10)–(13), as published (SPEC §3).
//!
//! These are the paper's claim, implemented exactly as reconstructed and
//! never adjusted to match anything. The constant `C` was lost in the text
//! extraction; [`C_PUBLISHED`] is its most plausible reading.
//!
//! What they are worth, measured against exact first-order theory
//! ([`super::first_order_std`]) and the Monte Carlo:
//! - (10)/(11) for (7) *is* the first-order σ of (7), everywhere.
//! - (12)/(13) for (9) agrees with first order only where `sin A = 0`. The
//!   first-order σ of (9) is
//!   `(√2/2)·√(1 + 2cos²φ − 2 sin φ cos φ sin A + 2 sin²φ sin²A)`, finite
//!   everywhere and not even symmetric in `A`; (13) diverges at the
//!   equator as `A → ±90°`, where the true σ is `√2/2·√3` for every `A`.

use crate::model::earth::sin_cos_deg;

/// `C = √2/2`.
pub const C_PUBLISHED: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Eq. (11): `σ_A·U/σ_U` of (7) at `k = 1`.
///
/// # Formula
/// `C · sec φ · √(1 + 2cos²A)`; `+∞` at the poles.
///
/// ```
/// use gyrolat::propagation::published::{eq11, C_PUBLISHED};
/// assert!((eq11(0.0, 90.0, C_PUBLISHED) - 0.5f64.sqrt()).abs() < 1e-15);
/// assert!((eq11(60.0, 0.0, C_PUBLISHED) - 6f64.sqrt()).abs() < 1e-14);
/// ```
pub fn eq11(lat_deg: f64, az_deg: f64, c: f64) -> f64 {
    let (_, cp) = sin_cos_deg(lat_deg);
    let (_, ca) = sin_cos_deg(az_deg);
    c * (1.0 + 2.0 * ca * ca).sqrt() / cp.abs()
}

/// Eq. (10): `σ_A` of (7), radians, for reading noise `σ_U` and scale factor `k`.
///
/// # Formula
/// `C · (σ_U/(kU)) · sec φ · √(1 + 2cos²A)`.
pub fn eq10(lat_deg: f64, az_deg: f64, c: f64, sigma_over_ku: f64) -> f64 {
    sigma_over_ku * eq11(lat_deg, az_deg, c)
}

/// Eq. (13): `σ_φ·U/σ_U` of (9) at `k = 1`.
///
/// # Formula
/// `C · √((1 + 2cos²φ)/(1 − cos²φ sin²A))`; `+∞` at `φ = 0, A = ±90°`.
///
/// ```
/// use gyrolat::propagation::published::{eq13, C_PUBLISHED};
/// assert_eq!(eq13(0.0, 90.0, C_PUBLISHED), f64::INFINITY);
/// assert!((eq13(90.0, 45.0, C_PUBLISHED) - 0.5f64.sqrt()).abs() < 1e-15);
/// ```
pub fn eq13(lat_deg: f64, az_deg: f64, c: f64) -> f64 {
    let (_, cp) = sin_cos_deg(lat_deg);
    let (sa, _) = sin_cos_deg(az_deg);
    let den = 1.0 - cp * cp * sa * sa;
    if den <= 0.0 {
        return f64::INFINITY;
    }
    c * ((1.0 + 2.0 * cp * cp) / den).sqrt()
}

/// Eq. (12): `σ_φ` of (9), radians.
///
/// # Formula
/// `C · (σ_U/(kU)) · √((1 + 2cos²φ)/(1 − cos²φ sin²A))`.
pub fn eq12(lat_deg: f64, az_deg: f64, c: f64, sigma_over_ku: f64) -> f64 {
    sigma_over_ku * eq13(lat_deg, az_deg, c)
}

/// The published σ (radians) of an estimator the paper gives one for:
/// (10) for `eq7`, (12) for `eq9`; `+∞` where the formula diverges.
pub fn sigma(
    id: crate::estimators::EstimatorId,
    lat_deg: f64,
    az_deg: f64,
    c: f64,
    sigma_over_ku: f64,
) -> Option<f64> {
    use crate::estimators::EstimatorId;
    match id {
        EstimatorId::Eq7 => Some(eq10(lat_deg, az_deg, c, sigma_over_ku)),
        EstimatorId::Eq9 => Some(eq12(lat_deg, az_deg, c, sigma_over_ku)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed: at (φ, A) = (45°, 30°), sec φ = √2 and cos²A = 3/4, so
    /// (11) = (√2/2)·√2·√2.5 = √2.5.
    #[test]
    fn hand_computed_points() {
        let c = C_PUBLISHED;
        assert!((eq11(45.0, 30.0, c) - 2.5f64.sqrt()).abs() < 1e-14);
        // (13) at (45°, 30°): (√2/2)·√(2/(7/8)) = (√2/2)·√(16/7) = √(8/7).
        assert!((eq13(45.0, 30.0, c) - (8.0f64 / 7.0).sqrt()).abs() < 1e-14);
        // (13) at the equator with A = 0: (√2/2)·√3.
        assert!((eq13(0.0, 0.0, c) - 1.5f64.sqrt()).abs() < 1e-15);
        // (13) at (0°, 60°): (√2/2)·√(3/(1 − 3/4)) = (√2/2)·√12 = √6.
        assert!((eq13(0.0, 60.0, c) - 6f64.sqrt()).abs() < 1e-14);
        assert_eq!(eq11(90.0, 0.0, c), f64::INFINITY);
        assert!((eq10(45.0, 30.0, c, 1e-3) - 1e-3 * 2.5f64.sqrt()).abs() < 1e-17);
        assert!((eq12(0.0, 0.0, 1.0, 2.0) - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }
}
