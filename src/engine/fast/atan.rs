//! The fast kernel's `atan2`: branch-free, vectorisable, the same bits on
//! every CPU.

/// Minimax coefficients of `atan t = t + t³·P(t²)` on `|t| ≤ tan(π/8)`
/// (Remez in relative error, 1.3e-18 in exact arithmetic; each rounded to
/// f64 with the rest re-fitted).
#[allow(clippy::excessive_precision)]
pub(super) const ATAN_C: [f64; 11] = [
    -0.33333333333333198,
    0.19999999999953680,
    -0.14285714280200840,
    0.11111110783579232,
    -0.090908977604926985,
    0.076920602699754217,
    -0.066631048379853883,
    0.058478965433983399,
    -0.050393447071050132,
    0.038065771640015504,
    -0.017908750068006674,
];

pub(super) const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// The branch-free `atan2` of the fast kernel: selects instead of branches,
/// one division and no libm call, so it vectorises and gives the same bits
/// on every CPU.
///
/// # Formula
/// With `mn = min(|x|,|y|)`, `mx = max(|x|,|y|)`: if `mn ≤ tan(π/8)·mx`,
/// `a = atan(mn/mx)`, else `a = π/4 + atan((mn − mx)/(mn + mx))`; then the
/// octant and quadrant by reflection. Measured against a 40-digit reference:
/// within a few ulp (the test bounds it by 4 ulp of libm); `mn + mx`
/// overflows only beyond 1.2e308.
/// `atan2(±0, ±0)` is 0 or ±π like libm; the callers count it as undefined.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let ay = y.abs();
    let mn = if ax < ay { ax } else { ay };
    let mx = if ax < ay { ay } else { ax };
    let big = mn > TAN_PI_8 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let t = num / den;
    let t = if den == 0.0 { 0.0 } else { t };
    let s = t * t;
    // Estrin's scheme: four levels of independent multiply-adds instead of
    // a ten-deep Horner chain, so the loop is not held up by latency.
    let c = ATAN_C;
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let q0 = c[0] + c[1] * s;
    let q1 = c[2] + c[3] * s;
    let q2 = c[4] + c[5] * s;
    let q3 = c[6] + c[7] * s;
    let q4 = c[8] + c[9] * s;
    let r0 = q0 + q1 * s2;
    let r1 = q2 + q3 * s2;
    let r2 = q4 + c[10] * s2;
    let t0 = r0 + r1 * s4;
    let p = t0 + r2 * s8;
    let a = t + t * (s * p);
    let a = if big { a + FRAC_PI_4 } else { a };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x.is_sign_negative() { PI - a } else { a };
    a.copysign(y)
}
