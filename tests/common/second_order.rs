//! Independent second-order (noise-induced) mean error of eq7 and eq9, used as a
//! **test oracle**.
//!
//! Derived from the measurement model alone, without reading the crate's
//! implementation.  Checked by `tests/common/second_order_check.py` (sympy, two
//! routes, plus plain and antithetic numpy Monte Carlo); rerun with
//! `python3 tests/common/second_order_check.py`.
//!
//! # Model
//! Same as `closed_forms.rs`: `U_i = U0 + kU (n_i·ω) + ε_i`, `ε_i ~ N(0, σ²)`
//! i.i.d.; `U1 = U0 + kU cosφ cosA`, `U3 = U0 − kU cosφ cosA`,
//! `U4 = U0 + kU cosφ sinA`, `U5 = U0 + kU sinφ`.
//!
//! # Normalisation
//! Both functions return `g` with
//! `E[estimate − truth] ≈ (σ/(|k|U))² · g(φ, A)` radians.
//! Arguments are the true latitude and initial azimuth in **degrees**
//! (`closed_forms.rs` takes radians).
//!
//! # Derivation (second-order delta method)
//! `E[f(U)] − f(μ) ≈ ½ tr(H Σ)`, `H` the Hessian at the noise-free readings.
//! Combinations: `x = U1−U3`, `y = 2U4−U1−U3`, `z = 2U5−U1−U3`, so
//! `(x, y, z) = R (cosφ cosA, cosφ sinA, sinφ)`, `R = 2kU`, `ρ = hypot(x, y) = R cosφ`.
//! With `M` the 3×6 matrix of these combinations, `C = M Σ Mᵀ`; for `Σ = σ² I`:
//!
//! ```text
//! C / σ² = [[2, 0, 0],
//!           [0, 6, 2],
//!           [0, 2, 6]]      (cov(x,y) = cov(x,z) = 0, cov(y,z) = 2: shared −U1−U3)
//! ```
//!
//! eq7, `θ = atan2(y, x)`: `θ_xx = −θ_yy = 2xy/r⁴ = sin2A/r²`,
//! `θ_xy = (y²−x²)/r⁴ = −cos2A/r²`, `r = R cosφ`.  General `C`:
//! `bias = [(C_xx − C_yy) sin2A − 2 C_xy cos2A] / (8 k²U² cos²φ)`.
//!
//! eq9, `φ = atan2(z, ρ)`: `R²·H` in (x, y, z), with `t = tanφ`:
//!
//! ```text
//! H_xx = sin2φ cos²A − t sin²A     H_xy = ½ sin2A (sin2φ + t)    H_xz = −cos2φ cosA
//! H_yy = sin2φ sin²A − t cos²A     H_zz = −sin2φ                 H_yz = −cos2φ sinA
//! ```
//!
//! General `C`: `bias = Σ_ij (R²H)_ij C_ij / (8 k²U²)`.
//! Both general formulas hold for any reading covariance `Σ` (correlated,
//! unequal), via `C = M Σ Mᵀ`.
//!
//! # Validity
//! * Needs `σ ≪ |k|U cosφ`; the next term is relatively
//!   `O((σ/(kU cosφ))²)`.  At `σ/(kU) = 1e-2`, A = 30°, the MC mean of eq7
//!   is 2 % smaller than `g` at 85° and 12 % smaller at 88°
//!   (`σ/(kU cosφ) = 0.29`); eq9 holds up longer (0.1 % at 88°, 14 % at 89.5°).
//! * At the pole itself eq9 is biased at *first* order in `σ`: `φ̂ ≤ 90°`
//!   always and `90° − φ̂ ≈ ρ̂/R` with `ρ̂` the length of pure noise.  The
//!   `tanφ` divergence is that regime showing; eq7's azimuth becomes uniform
//!   and its (wrapped) mean error stops growing.
//! * Azimuth errors must be wrapped to (−180°, 180°] before averaging (matters
//!   near A = ±180°); the formula is for the wrapped error.
//! * `k < 0`: the readings flip the signs of `x, y, z`; the sign-corrected
//!   estimators (`atan2(−y, −x)`, `atan2(−z, ρ)`) then have exactly the same
//!   error distribution as for `|k|` (the noise is symmetric), so use `|k|`.
//!   Checked in the MC at (50°, 120°, k = −1.7).

/// eq7 `A = atan2(2U4−U1−U3, U1−U3)`: `g = −sin2A / (2cos²φ)`.
///
/// From the general form with `C_xx = 2σ²`, `C_yy = 6σ²`, `C_xy = 0`:
/// `bias = −4σ² sin2A / (8 k²U² cos²φ)`.  Zero at A = 0°, ±90°, 180°.
pub fn eq7_bias_normalised(lat_deg: f64, az_deg: f64) -> f64 {
    let cos_lat = lat_deg.to_radians().cos();
    -(2.0 * az_deg.to_radians()).sin() / (2.0 * cos_lat * cos_lat)
}

/// eq9 `φ = atan2(2U5−U1−U3, hypot(2U4−U1−U3, U1−U3))`:
/// `g = −½ sin2φ cos²A − ¼ tanφ (1 + 2cos²A) − ½ cos2φ sinA`.
///
/// From `bias = σ² (H_xx + 3H_yy + 3H_zz + 2H_yz)` with `C/σ² = (2, 6, 6; yz 2)`:
/// the `sin2φ` terms give `−2 sin2φ cos²A`, the `tanφ` terms
/// `−tanφ (1 + 2cos²A)`, the `yz` term `−2 cos2φ sinA`; divide by `R² = 4k²U²`.
/// At the equator `g = −½ sinA` (only the `y, z` correlation acts).
pub fn eq9_bias_normalised(lat_deg: f64, az_deg: f64) -> f64 {
    let lat = lat_deg.to_radians();
    let (sin_a, cos_a) = az_deg.to_radians().sin_cos();
    -0.5 * (2.0 * lat).sin() * cos_a * cos_a
        - 0.25 * lat.tan() * (1.0 + 2.0 * cos_a * cos_a)
        - 0.5 * (2.0 * lat).cos() * sin_a
}

// ---------------------------------------------------------------------------
// Reference values (second_order_check.py; sympy exact, MC within its error).
//
//   (φ°, A°)        g7            g9
//   (45, 30)       −0.866025     −1.000000
//   (−20, 135)     +0.566237     +0.071844
//   (70, −100)     −1.461902     −1.115187
//   (0, 90)         0            −0.500000
//
// Antithetic MC, σ/(kU) = 1e-3, 2e6 pairs (g_mc ± se):
//   (45, 30)    eq7 −0.8655 ± 0.0015   eq9 −1.0002 ± 0.0010
//   (70, −100)  eq7 −1.4622 ± 0.0054   eq9 −1.1149 ± 0.0013
// ---------------------------------------------------------------------------
