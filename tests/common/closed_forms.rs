//! Independent first-order (delta-method) error formulas for the estimators of
//! a scanning one-component gyrocompass, used as a **test oracle**.
//!
//! This module was derived by hand from the measurement model alone, without
//! reading the crate's implementation, so that the tests compare two
//! independent derivations.  Every formula was checked numerically against
//! central finite differences of the estimators and a small-noise Monte Carlo
//! by `tests/common/closed_forms_check.py` (rerun with
//! `python3 tests/common/closed_forms_check.py`).
//!
//! # Model
//! Frame (North, East, Up); Earth rate `Ω = U (cos φ, 0, sin φ)`.  Reading along
//! unit axis `n`: `U_i = U0 + k (n·Ω) + ε_i`, `ε_i ~ N(0, σ²)` i.i.d.  With
//! initial azimuth `A` (from North toward East):
//!
//! ```text
//! U1 = U0 + kU cosφ cosA      (horizontal, A)
//! U2 = U0 − kU cosφ sinA      (horizontal, A+90°)
//! U3 = U0 − kU cosφ cosA      (horizontal, A+180°)
//! U4 = U0 + kU cosφ sinA      (horizontal, A+270°)
//! U5 = U0 + kU sinφ           (up)
//! U6 = U0 − kU sinφ           (down)
//! ```
//!
//! # Normalisation
//! Every `sigma_*` function returns the first-order standard deviation of the
//! estimate (radians) divided by `σ/(kU)`, i.e. `σ_est · kU / σ`
//! (dimensionless).  Multiply by `σ/(kU)` to get radians.  `corr_eq7_eq9`
//! returns a correlation coefficient (already dimensionless).
//! Arguments are the true latitude and initial azimuth in radians.
//!
//! # Derivation sketch (kU = σ = 1, c = cosφ, s = sinφ)
//! Combinations used: `x = U1−U3 = 2c cosA`, `y5 = U4−U2 = 2c sinA`,
//! `y7 = 2U4−U1−U3 = 2c sinA`, `z9 = 2U5−U1−U3 = 2s`, `z6 = U5−U6 = 2s`.
//! Noise variances: `var x = var y5 = var z6 = 2`, `var y7 = var z9 = 6`;
//! the only non-zero cross covariance among these is `cov(y7, z9) = 2`
//! (shared `−U1−U3`); in particular `cov(x, y7) = cov(x, z9) = 0`.
//! For `θ = atan2(p, q)`: `dθ = (q dp − p dq)/(p²+q²)`; for
//! `ρ = hypot(y, x)`: `dρ = sinA dy + cosA dx`.
//!
//! # Structural identities (exact, not only first order)
//! * eq8 with `A` from eq7 equals eq9: `cos Â = x/hypot(y7, x)`, so
//!   `(z9/x)·cos Â = z9/hypot(y7, x)` (for `x ≠ 0`).
//! * Six-position OLS: the design columns `1, n_x, n_y, n_z` are orthogonal
//!   (normal matrix `diag(6,2,2,2)`), `ŵ = ((U1−U3)/2, (U2−U4)/2, (U5−U6)/2)`,
//!   so the OLS azimuth is eq5 and the OLS latitude is `six_lat`.
//! * Four-position (1,3,4,5) OLS: 4 equations, 4 unknowns, exact solve
//!   `U0 = (U1+U3)/2, w_x = (U1−U3)/2, w_y = (U1+U3)/2 − U4,
//!   w_z = U5 − (U1+U3)/2`, so the azimuth is eq7 and the latitude is eq9.
//!   (Frame: x = initial axis, y = axis after +90°, z = up;
//!   `A = atan2(−w_y, w_x)`, `φ = atan2(w_z, hypot(w_x, w_y))`.)

use std::f64::consts::FRAC_1_SQRT_2;

/// eq5: `A = atan2(U4−U2, U1−U3)`.
///
/// `σ_A · kU/σ = (√2/2) · secφ` (independent of `A`).
///
/// `dA = (cosA·dy5 − sinA·dx)/(2cosφ)`, `var = (2cos²A + 2sin²A)/(4cos²φ)`.
pub fn sigma_eq5(lat_rad: f64, az_rad: f64) -> f64 {
    let _ = az_rad;
    FRAC_1_SQRT_2 / lat_rad.cos()
}

/// eq7: `A = atan2(2U4−U1−U3, U1−U3)`.
///
/// `σ_A · kU/σ = (√2/2) · secφ · √(1 + 2cos²A)`.
///
/// `dA = (cosA·dy7 − sinA·dx)/(2cosφ)`, `var = (6cos²A + 2sin²A)/(4cos²φ)`.
pub fn sigma_eq7(lat_rad: f64, az_rad: f64) -> f64 {
    let ca = az_rad.cos();
    FRAC_1_SQRT_2 / lat_rad.cos() * (1.0 + 2.0 * ca * ca).sqrt()
}

/// eq8 with the true azimuth supplied exactly:
/// `φ = atan( (2U5−U1−U3)/(U1−U3) · cosA )`.
///
/// `σ_φ · kU/σ = (√2/2) · √(3cos²φ + sin²φ·sec²A)`.
///
/// `T = z9·cosA/x = tanφ`, `dφ = cos²φ·dT`,
/// `var T = cos²A(6/x² + 2z9²/x⁴) = 3/(2cos²φ) + sin²φ/(2cos⁴φ cos²A)`.
/// Singular (→ ∞) at `cosA = 0`.
pub fn sigma_eq8_supplied(lat_rad: f64, az_rad: f64) -> f64 {
    let (s, c) = lat_rad.sin_cos();
    let t = s / az_rad.cos();
    FRAC_1_SQRT_2 * (3.0 * c * c + t * t).sqrt()
}

/// eq8 with `A` taken from eq7 on the same readings.
///
/// Algebraically identical to eq9 (see module doc), hence
/// `σ_φ · kU/σ = (√2/2) · √(1 + 2cos²φ + 2 sinφ sinA (sinφ sinA − cosφ))`.
pub fn sigma_eq8_eq7(lat_rad: f64, az_rad: f64) -> f64 {
    sigma_eq9(lat_rad, az_rad)
}

/// eq9: `φ = atan2(2U5−U1−U3, √((2U4−U1−U3)² + (U1−U3)²))`.
///
/// `σ_φ · kU/σ = (√2/2) · √(1 + 2cos²φ + 2 sinφ sinA (sinφ sinA − cosφ))`
/// `= (√2/2) · √(1 + cos²φ + sin²φ sin²A + (cosφ − sinφ sinA)²)`.
///
/// `dφ = (cosφ·dz9 − sinφ·dρ)/2`, `dρ = sinA·dy7 + cosA·dx`,
/// `var dρ = 6sin²A + 2cos²A`, `cov(dz9, dρ) = 2 sinA`, so
/// `var dφ = (6cos²φ + sin²φ(2 + 4sin²A) − 4 sinφ cosφ sinA)/4`.
pub fn sigma_eq9(lat_rad: f64, az_rad: f64) -> f64 {
    let (s, c) = lat_rad.sin_cos();
    let sa = az_rad.sin();
    FRAC_1_SQRT_2 * (1.0 + 2.0 * c * c + 2.0 * s * sa * (s * sa - c)).sqrt()
}

/// six_lat: `φ = atan2(U5−U6, √((U4−U2)² + (U1−U3)²))`.
///
/// `σ_φ · kU/σ = √2/2` (constant).
///
/// `dφ = (cosφ·dz6 − sinφ·dρ)/2` with `z6`, `ρ` independent, each of
/// variance 2: `var dφ = (2cos²φ + 2sin²φ)/4 = 1/2`.
pub fn sigma_six_lat(lat_rad: f64, az_rad: f64) -> f64 {
    let _ = (lat_rad, az_rad);
    FRAC_1_SQRT_2
}

/// OLS over all six positions, azimuth.  The estimator reduces exactly to
/// eq5, so `σ_A · kU/σ = (√2/2) · secφ`.
pub fn sigma_lsq6_az(lat_rad: f64, az_rad: f64) -> f64 {
    sigma_eq5(lat_rad, az_rad)
}

/// OLS over all six positions, latitude.  The estimator reduces exactly to
/// six_lat, so `σ_φ · kU/σ = √2/2`.
pub fn sigma_lsq6_lat(lat_rad: f64, az_rad: f64) -> f64 {
    sigma_six_lat(lat_rad, az_rad)
}

/// OLS over positions 1,3,4,5, azimuth.  Exactly determined; reduces to
/// eq7, so `σ_A · kU/σ = (√2/2) · secφ · √(1 + 2cos²A)`.
pub fn sigma_lsq4_az(lat_rad: f64, az_rad: f64) -> f64 {
    sigma_eq7(lat_rad, az_rad)
}

/// OLS over positions 1,3,4,5, latitude.  Exactly determined; reduces to
/// eq9, so `σ_φ · kU/σ = (√2/2) · √(1 + 2cos²φ + 2 sinφ sinA (sinφ sinA − cosφ))`.
pub fn sigma_lsq4_lat(lat_rad: f64, az_rad: f64) -> f64 {
    sigma_eq9(lat_rad, az_rad)
}

// Added for issue 16 by the engineer who implemented `two_pos_az` and the
// azimuth-only least squares: derived by hand from the measurement model
// above (not from the code), so independent of the dual-number propagation
// they are tested against, though not of their author.

/// two_pos_az: `A = arccos((U1−U3)/(2kU cosφ))`, believed `k`, `φ` exact.
///
/// `σ_A · kU/σ = (√2/2) · secφ / |sinA|` (unbounded at `A = 0°, 180°`).
///
/// `x = U1−U3 = 2c cosA`, `var x = 2`; `dA = −dx/(2c sinA)`,
/// `var = 2/(4c² sin²A)`. The sign of A is not seen (arccos ∈ [0, π]), the
/// magnitude of the derivative is the same on both sides.
pub fn sigma_two_pos_az(lat_rad: f64, az_rad: f64) -> f64 {
    FRAC_1_SQRT_2 / (lat_rad.cos() * az_rad.sin().abs())
}

/// lsq_az (OLS) over `n ≥ 3` horizontal positions evenly spaced in azimuth
/// (a ring without up and down), fitting `U0, w_x, w_y`.
///
/// `σ_A · kU/σ = √(2/n) · secφ` (independent of `A`).
///
/// The design columns `1, cosθ_i, sinθ_i` are orthogonal for `n ≥ 3` evenly
/// spaced `θ_i`, with `Σcos²θ_i = Σsin²θ_i = n/2`, so `var w_x = var w_y =
/// 2/n` (kU = σ = 1), independent. `w = c (cosA, −sinA)`, `A = atan2(−w_y,
/// w_x)`: `dA = (−cosA dw_y − sinA dw_x)/c`, `var = (2/n)/c²`.
pub fn sigma_lsq_ring_az(n: usize, lat_rad: f64, az_rad: f64) -> f64 {
    let _ = az_rad;
    (2.0 / n as f64).sqrt() / lat_rad.cos()
}

/// First-order correlation coefficient between the eq7 azimuth error and the
/// eq9 latitude error (same readings):
///
/// `ρ = cosA (cosφ − 2 sinφ sinA) /
///      √((1 + 2cos²A)(1 + 2cos²φ + 2 sinφ sinA (sinφ sinA − cosφ)))`.
///
/// The normalised covariance is
/// `cov(dA, dφ) · (kU/σ)² = cosA (cosφ − 2 sinφ sinA) / (2cosφ)`,
/// from `dA = (cosA·dy7 − sinA·dx)/(2cosφ)`, `dφ = (cosφ·dz9 − sinφ·dρ)/2`:
/// `cov = [2cosφ cosA − 6 sinφ sinA cosA + 2 sinφ sinA cosA]/(4cosφ)`.
/// Note it vanishes at `cosA = 0` and on `tanφ · sinA = 1/2`
/// (e.g. at φ = 45°, A = 30°).
pub fn corr_eq7_eq9(lat_rad: f64, az_rad: f64) -> f64 {
    let (s, c) = lat_rad.sin_cos();
    let (sa, ca) = az_rad.sin_cos();
    let num = ca * (c - 2.0 * s * sa);
    let den = ((1.0 + 2.0 * ca * ca) * (1.0 + 2.0 * c * c + 2.0 * s * sa * (s * sa - c))).sqrt();
    num / den
}

// ---------------------------------------------------------------------------
// Reference values (from closed_forms_check.py; closed form and central finite
// differences agree to ~1e-9 relative; small-noise Monte Carlo, σ = 1e-4·kU,
// N = 40000, agrees within its ~0.35 % sampling error).
//
//   function             (45°, 30°)    (−20°, 135°)   (70°, −100°)
//   sigma_eq5            1.000000      0.752487       2.067442
//   sigma_eq7            1.581139      1.064178       2.128870
//   sigma_eq8_supplied   1.040833      1.200629       3.849350
//   sigma_eq8_eq7        0.935414      1.291809       1.337866
//   sigma_eq9            0.935414      1.291809       1.337866
//   sigma_six_lat        0.707107      0.707107       0.707107
//   sigma_lsq6_az        1.000000      0.752487       2.067442
//   sigma_lsq6_lat       0.707107      0.707107       0.707107
//   sigma_lsq4_az        1.581139      1.064178       2.128870
//   sigma_lsq4_lat       0.935414      1.291809       1.337866
//   corr_eq7_eq9         0.000000     −0.389563      −0.195450
//
//   (corr is exactly 0 at (45°, 30°) because tan45°·sin30° = 1/2.)
//
// "Published" formulas, for comparison only (NOT used as oracles):
//   eq7: σ_A = (√2/2) secφ √(1 + 2cos²A)
//        → 1.581139      1.064178       2.128870
//        Identical to the first-order result above, for all (φ, A).
//   eq9: σ_φ = (√2/2) √((1 + 2cos²φ) / (1 − cos²φ sin²A))
//        → 1.069045      1.573647       0.834225
//        Disagrees with the first-order result
//        (√2/2) √(1 + 2cos²φ + 2 sinφ sinA (sinφ sinA − cosφ)),
//        confirmed by finite differences and Monte Carlo.  The two agree
//        only at sinA = 0 (A = 0°, 180°), where both give
//        (√2/2) √(1 + 2cos²φ), and otherwise only accidentally on an isolated
//        curve in (φ, A).  E.g. at φ = 0 the published form gives
//        (√2/2)·√3·|secA| (diverging at A = ±90°) whereas the first-order
//        σ is (√2/2)·√3 for every A; at φ = 90° it gives √2/2 whereas
//        the first-order σ is (√2/2)·√(1 + 2sin²A).
// ---------------------------------------------------------------------------
