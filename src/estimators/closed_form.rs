//! The paper's closed-form estimators, eqs. (2)–(9), the six-position
//! latitude and the two-position azimuth.
//!
//! Each is a pure function of readings, generic over [`Scalar`] so that the
//! same code gives estimates (`f64`) and exact first- and second-order
//! derivatives (dual numbers). Arguments are the readings `U_i` of the paper's
//! positions `i` (see [`crate::model::scan::PaperPosition`]).
//!
//! Quadrants: the paper writes `arctg`; these use `atan2` with its
//! numerator and denominator, which is correct in every quadrant (see
//! [`eq7_arctg`] for the literal version). Latitudes use the half-plane form
//! `atan2(n·sgn d, |d|)`, which returns `atan(n/d)` in [−90°, 90°] and is
//! defined at `d = 0`.
//!
//! Polarity: readings for `(k, φ, A)` and `(−k, −φ, A + 180°)` are identical
//! at every paper position (`U_i = U0 + kU(n_i·ω)` and `n_i·ω` changes sign
//! with both `φ` and `A + 180°` for the horizontal positions, with `φ` for
//! the vertical ones), so no estimator can recover the sign of `k`. The
//! invariant estimators take it as the instrument's known polarity `s = ±1`
//! and are exactly invariant to the magnitude of `k` and to `U0`.
//!
//! Cancellation: the invariance is exact in arithmetic, and in floating
//! point up to the rounding of the readings themselves. A reading of size
//! `|U0|` carries an absolute rounding of at most `ε|U0|/2` (`ε = 2.2e-16`);
//! the difference `U1 − U3` of two such readings is then exact (Sterbenz)
//! but inherits up to `ε|U0|`, against a signal `2|k|U cos φ cos A`. The
//! azimuth error is therefore at most about `ε|U0|/(|k|U cos φ)` and the
//! latitude error `ε|U0|/(|k|U)`: for `U0 = 10⁶ °/h`, `k = 1` (`U0/U ≈ 6.6·10⁴`)
//! that is `1.5e-11 rad / cos φ` — far below any sensor noise, and checked by
//! the tests (`invariant_estimators_are_exact`, `numerics_at_the_edges`).

use super::Undefined;
use crate::model::earth::EARTH_RATE_RAD_S;
use crate::model::sensor::Calibration;
use crate::num::dual::{Scalar, acos, asin, atan, cos};

/// The believed values eqs. (2), (4) and (8) use, generic so that the
/// sensitivity to a calibration error can be differentiated exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Believed<D> {
    /// Zero offset, rad/s.
    pub bias_rad_s: D,
    /// Scale factor.
    pub scale_factor: D,
    /// Latitude, radians.
    pub lat_rad: D,
    /// Supplied azimuth, radians.
    pub az_rad: D,
}

impl<D: Scalar> Believed<D> {
    /// The calibration's values as constants.
    pub fn of(cal: &Calibration) -> Self {
        Self {
            bias_rad_s: D::from(cal.bias_rad_s),
            scale_factor: D::from(cal.scale_factor),
            lat_rad: D::from(cal.lat_rad),
            az_rad: D::from(cal.az_rad),
        }
    }
}

/// `atan2(y, x)`, undefined when both are zero.
///
/// The derivative part is `(x·dy − y·dx)/(x² + y²)`, which holds on the
/// axes too (num-dual's `atan2` differentiates `atan(y/x)`, NaN at `x = 0`).
/// Second-order dual numbers (`dx³ = dy³ = 0`) also get the exact
/// second-order term `[xy·(dx² − dy²) + (y² − x²)·dx·dy]/(x² + y²)²`, half
/// the Hessian's quadratic form. On `f64` the derivative parts are exactly
/// zero and this is plain `atan2`.
pub(crate) fn atan2_checked<D: Scalar>(y: D, x: D) -> Result<D, Undefined> {
    let (yr, xr) = (y.re(), x.re());
    if yr == 0.0 && xr == 0.0 {
        return Err(Undefined::ZeroDenominator);
    }
    let value = D::from(libm::atan2(yr, xr));
    if D::NDERIV == 0 {
        return Ok(value);
    }
    let h = libm::hypot(xr, yr);
    if D::NDERIV == 1 {
        return Ok(value + (y - yr) * (xr / h / h) - (x - xr) * (yr / h / h));
    }
    debug_assert!(D::NDERIV == 2, "dual numbers of first or second order only");
    let (a, b) = (xr / h / h, yr / h / h);
    let (dx, dy) = (x - xr, y - yr);
    Ok(value + dy * a - dx * b + (dx * dx - dy * dy) * (a * b) + dx * dy * (b * b - a * a))
}

/// `atan(n/d)` in [−π/2, π/2] as `atan2(n·sgn d, |d|)`; undefined when both are zero.
pub(crate) fn atan_half_plane<D: Scalar>(n: D, d: D) -> Result<D, Undefined> {
    let s = if d.re() < 0.0 { -1.0 } else { 1.0 };
    atan2_checked(n * s, d * s)
}

/// An `arccos`/`arcsin` argument, checked: undefined outside [−1, 1];
/// within four ulps of ±1 it is ±1 exactly (its rounding error is as
/// large as its distance to the end), where the function has a value but
/// no derivative. So the propagation reports the first and second order
/// there as undefined ([`Undefined::Singular`]) instead of the
/// derivative `1/√(1 − x²)` of a rounding error: `two_pos_az` at
/// `A = 0°` exactly gave a first-order σ of 2·10⁷° and a second-order
/// mean of −2·10²⁰°.
fn unit_interval<D: Scalar>(arg: D) -> Result<D, Undefined> {
    let x = arg.re();
    let end = 1.0f64.copysign(x);
    if (x - end).abs() <= 4.0 * f64::EPSILON {
        // Exact: x − end is (Sterbenz), and so is x − (x − end).
        return Ok(arg - (x - end));
    }
    if x.abs() > 1.0 || x.is_nan() {
        return Err(Undefined::OutOfDomain);
    }
    Ok(arg)
}

/// Eq. (2): azimuth from one reading and the calibration.
///
/// # Formula
/// `A = arccos((U1 − U0) / (k·U·cos φ))` with the *believed* `U0`, `k`, `φ`.
/// Returns `A ∈ [0, π]`: it cannot tell `A` from `−A`.
///
/// First-order systematic error (noise-free, true `U1 = U0 + kU cos φ cos A`):
/// with `ΔU0`, relative `Δk/k` and `Δφ` the calibration errors (believed − true),
/// `δA = [ΔU0/(kU cos φ) + cos A·(Δk/k − tan φ·Δφ)] / sin A`.
///
/// ```
/// use gyrolat::estimators::closed_form::{Believed, eq2};
/// use gyrolat::model::sensor::Calibration;
/// use gyrolat::model::earth::EARTH_RATE_RAD_S as U;
/// let cal = Believed::of(&Calibration { bias_rad_s: 0.0, scale_factor: 1.0, lat_rad: 0.0, az_rad: 0.0 });
/// let a = eq2(U * 0.5, &cal).unwrap();
/// assert!((a.to_degrees() - 60.0).abs() < 1e-12);
/// assert!(eq2(U * 1.5, &cal).is_err()); // arccos argument outside [-1, 1]
/// ```
pub fn eq2<D: Scalar>(u1: D, cal: &Believed<D>) -> Result<D, Undefined> {
    let den = cal.scale_factor * cos(cal.lat_rad) * EARTH_RATE_RAD_S;
    if den.re() == 0.0 || !den.re().is_finite() {
        return Err(Undefined::ZeroDenominator);
    }
    let arg = (u1 - cal.bias_rad_s) / den;
    Ok(acos(unit_interval(arg)?))
}

/// Two-position azimuth (not in the paper): positions at `A` and `A + 180°`
/// and the calibration, the classic single-axis north finder.
///
/// # Formula
/// `A = arccos((U1 − U3) / (2·k·U·cos φ))` with the *believed* `k` and `φ`.
/// The zero offset cancels in `U1 − U3`; like (2) it returns `A ∈ [0, π]`
/// and cannot tell `A` from `−A` (a reading of the cosine alone): at
/// `A ∈ (180°, 360°)` it returns `360° − A`, an error of `−2A` (mod 360°)
/// that no noise level removes.
///
/// First-order σ, independent readings of σ `σ_U`:
/// `σ_A = σ_U / (√2·|k|U·cos φ·|sin A|)` (from `dA = −d(U1 − U3)/(2kU cos φ sin A)`),
/// unbounded at `A = 0°, 180°`. First-order systematic error (noise-free,
/// relative `Δk/k` and `Δφ` the calibration errors, believed − true):
/// `δA = cos A·(Δk/k − tan φ·Δφ) / sin A`.
///
/// ```
/// use gyrolat::estimators::closed_form::{Believed, two_position_az};
/// use gyrolat::model::sensor::Calibration;
/// use gyrolat::model::earth::EARTH_RATE_RAD_S as U;
/// let cal = Believed::of(&Calibration { bias_rad_s: 0.0, scale_factor: 2.0, lat_rad: 0.0, az_rad: 0.0 });
/// // U0 = 9, kU cos φ = 2U, A = 60°: U1 = 9 + U, U3 = 9 − U.
/// let a = two_position_az(9.0 + U, 9.0 - U, &cal).unwrap();
/// assert!((a.to_degrees() - 60.0).abs() < 1e-9);
/// assert!(two_position_az(9.0 + 5.0 * U, 9.0 - 5.0 * U, &cal).is_err()); // |cos A| > 1
/// ```
pub fn two_position_az<D: Scalar>(u1: D, u3: D, cal: &Believed<D>) -> Result<D, Undefined> {
    let den = cal.scale_factor * cos(cal.lat_rad) * (2.0 * EARTH_RATE_RAD_S);
    if den.re() == 0.0 || !den.re().is_finite() {
        return Err(Undefined::ZeroDenominator);
    }
    let arg = (u1 - u3) / den;
    Ok(acos(unit_interval(arg)?))
}

/// Eq. (4): latitude from the vertical reading and the calibration.
///
/// # Formula
/// `φ = arcsin((U5 − U0) / (k·U))` with the believed `U0`, `k`.
///
/// First-order systematic error: `δφ = −[ΔU0/(kU) + sin φ·Δk/k] / cos φ`.
pub fn eq4<D: Scalar>(u5: D, cal: &Believed<D>) -> Result<D, Undefined> {
    let den = cal.scale_factor * EARTH_RATE_RAD_S;
    let arg = (u5 - cal.bias_rad_s) / den;
    Ok(asin(unit_interval(arg)?))
}

/// Eq. (5): azimuth from the four horizontal readings, invariant to `U0`, `k`, `φ`.
///
/// # Formula
/// `A = atan2(s·(U4 − U2), s·(U1 − U3))`.
pub fn eq5<D: Scalar>(u1: D, u2: D, u3: D, u4: D, s: f64) -> Result<D, Undefined> {
    atan2_checked((u4 - u2) * s, (u1 - u3) * s)
}

/// Eq. (7): azimuth from three horizontal readings, invariant to `U0`, `k`, `φ`.
///
/// # Formula
/// `A = atan2(s·(2U4 − U1 − U3), s·(U1 − U3))`.
///
/// ```
/// use gyrolat::estimators::closed_form::eq7;
/// // U0 = 7, kU cos φ = 2, A = 120°: U1 = 7 + 2 cos A, U3 = 7 − 2 cos A, U4 = 7 + 2 sin A.
/// let a = 120f64.to_radians();
/// let est = eq7(7.0 + 2.0 * a.cos(), 7.0 - 2.0 * a.cos(), 7.0 + 2.0 * a.sin(), 1.0).unwrap();
/// assert!((est - a).abs() < 1e-14);
/// ```
pub fn eq7<D: Scalar>(u1: D, u3: D, u4: D, s: f64) -> Result<D, Undefined> {
    atan2_checked((u4 * 2.0 - u1 - u3) * s, (u1 - u3) * s)
}

/// Eq. (7) exactly as printed, with a one-argument `arctg`.
///
/// # Formula
/// `A = atan((2U4 − U1 − U3)/(U1 − U3))`, in (−90°, 90°): 180° wrong for
/// `|A| > 90°` (with `k > 0`). Kept to show the failure.
pub fn eq7_arctg<D: Scalar>(u1: D, u3: D, u4: D) -> Result<D, Undefined> {
    let den = u1 - u3;
    if den.re() == 0.0 {
        return Err(Undefined::ZeroDenominator);
    }
    Ok(atan((u4 * 2.0 - u1 - u3) / den))
}

/// Eq. (8): latitude from `U1`, `U3`, `U5` and an azimuth `A`, invariant to `U0`, `k`.
///
/// # Formula
/// `φ = atan((2U5 − U1 − U3)/(U1 − U3) · cos A)`.
///
/// With `A` from [`eq7`] on the same readings this *is* [`eq9`]: `cos A`
/// from `atan2` equals `s(U1 − U3)/√((2U4 − U1 − U3)² + (U1 − U3)²)`.
/// With `A` from [`eq7_arctg`] it returns `−φ` when `|A| > 90°`.
pub fn eq8<D: Scalar>(u1: D, u3: D, u5: D, az: D) -> Result<D, Undefined> {
    atan_half_plane((u5 * 2.0 - u1 - u3) * cos(az), u1 - u3)
}

/// Eq. (9): latitude from `U1`, `U3`, `U4`, `U5`, invariant to `U0`, `k` and `A`.
///
/// # Formula
/// `φ = atan2(s·(2U5 − U1 − U3), √((2U4 − U1 − U3)² + (U1 − U3)²))`.
pub fn eq9<D: Scalar>(u1: D, u3: D, u4: D, u5: D, s: f64) -> Result<D, Undefined> {
    let x = u1 - u3;
    let y = u4 * 2.0 - u1 - u3;
    atan2_checked((u5 * 2.0 - u1 - u3) * s, (x * x + y * y).sqrt())
}

/// Six-position latitude, the companion of (5) that the paper implies.
///
/// # Formula
/// `φ = atan2(s·(U5 − U6), √((U4 − U2)² + (U1 − U3)²))`.
pub fn six_position_latitude<D: Scalar>(u: [D; 6], s: f64) -> Result<D, Undefined> {
    let [u1, u2, u3, u4, u5, u6] = u;
    let x = u1 - u3;
    let y = u4 - u2;
    atan2_checked((u5 - u6) * s, (x * x + y * y).sqrt())
}
