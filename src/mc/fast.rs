//! The fast kernel for the white-noise workload of Fig. 2.
//!
//! It applies when a cell's readings carry only independent white noise and
//! every estimator is one of the `atan2` closed forms (5), (7), (9), (8)∘(7)
//! and the six-position latitude. Per batch it draws the noisy readings
//! position by position into buffers, then runs one tight loop per
//! estimator over the buffers with a branch-free `atan2`, accumulating
//! shifted power sums in [`LANES`] independent lanes that are added in a
//! fixed order. No step depends on the machine's vector width, so the result
//! is the same bit for bit on every CPU and thread count.
//!
//! It draws its normals in a different order than the general path, so the
//! two agree statistically, not bit for bit (see the tests).

use rand::RngExt;
use rand_distr::StandardNormal;

use super::{BatchStats, Cell};
use crate::earth::wrap_pi;
use crate::estimators::{EstimatorId, Quantity};
use crate::rng::batch_rng;
use crate::stats::PowerSums;

/// Independent accumulation lanes.
pub const LANES: usize = 8;

/// Minimax coefficients of `atan t = t + t³·P(t²)` on `|t| ≤ tan(π/8)`
/// (Remez in relative error, 1.3e-18 in exact arithmetic; each rounded to
/// f64 with the rest re-fitted).
#[allow(clippy::excessive_precision)]
const ATAN_C: [f64; 11] = [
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

const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// The branch-free `atan2` of the fast kernel: selects instead of branches,
/// no libm call, so it vectorises and gives the same bits on every CPU.
///
/// # Formula
/// `r = min(|x|,|y|)/max(|x|,|y|)`; for `r > tan(π/8)`, `atan r = π/4 +
/// atan((r − 1)/(r + 1))`; then the octant and quadrant by reflection.
/// Measured against a 40-digit reference: at most 2.7 ulp (4.7e-16 rad).
/// `atan2(±0, ±0)` is 0 or ±π like libm; the callers count it as undefined.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let ay = y.abs();
    let mn = if ax < ay { ax } else { ay };
    let mx = if ax < ay { ay } else { ax };
    let r = mn / mx;
    let r = if mx == 0.0 { 0.0 } else { r };
    let big = r > TAN_PI_8;
    let t = if big { (r - 1.0) / (r + 1.0) } else { r };
    let s = t * t;
    let mut p = ATAN_C[10];
    for &c in ATAN_C[..10].iter().rev() {
        p = p * s + c;
    }
    let a = t + t * (s * p);
    let a = if big { a + FRAC_PI_4 } else { a };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x.is_sign_negative() { PI - a } else { a };
    a.copysign(y)
}

/// One estimator's form `atan2(Y, X)` over paper-position readings.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    /// (5): `Y = s(U4 − U2)`, `X = s(U1 − U3)`.
    Eq5,
    /// (7): `Y = s(2U4 − U1 − U3)`, `X = s(U1 − U3)`.
    Eq7,
    /// (9), and (8) with (7): `Y = s(2U5 − U1 − U3)`, `X = √((2U4 − U1 − U3)² + (U1 − U3)²)`.
    Eq9,
    /// Six-position latitude: `Y = s(U5 − U6)`, `X = √((U4 − U2)² + (U1 − U3)²)`.
    SixLat,
}

/// A prepared fast kernel for one cell.
#[derive(Debug, Clone)]
pub struct FastKernel {
    /// Noise-free reading and σ at each paper position (index 0 = P1), if scanned.
    u0: [f64; 6],
    sigma: [f64; 6],
    needed: [bool; 6],
    forms: Vec<(Form, f64, Quantity)>,
}

impl FastKernel {
    /// The kernel for `cell`, if the fast path applies to it.
    pub fn for_cell(cell: &Cell) -> Option<Self> {
        let sigma_all = cell.model.white_noise()?;
        let u_all = cell.model.noise_free();
        let mut u0 = [0.0; 6];
        let mut sigma = [0.0; 6];
        let mut needed = [false; 6];
        let mut forms = Vec::new();
        for e in &cell.estimators {
            let form = match e.id() {
                EstimatorId::Eq5 => Form::Eq5,
                EstimatorId::Eq7 => Form::Eq7,
                EstimatorId::Eq9 | EstimatorId::Eq8Eq7 => Form::Eq9,
                EstimatorId::SixLat => Form::SixLat,
                _ => return None,
            };
            for (&p, &r) in e.id().positions().iter().zip(e.inputs()) {
                let i = p as usize - 1;
                needed[i] = true;
                u0[i] = u_all[r];
                sigma[i] = sigma_all[r];
            }
            forms.push((form, e.calibration().polarity(), e.id().quantity()));
        }
        Some(Self {
            u0,
            sigma,
            needed,
            forms,
        })
    }

    /// One batch: `n` trials of cell `cell` with the batch's own stream.
    pub(crate) fn batch(
        &self,
        seed: u64,
        cell: u64,
        batch: u64,
        n: u64,
        shifts: &[f64],
        truths: &[Option<f64>],
    ) -> BatchStats {
        let n = n as usize;
        let mut rng = batch_rng(seed, cell, batch);
        let mut u: [Vec<f64>; 6] = Default::default();
        for (i, buf) in u.iter_mut().enumerate() {
            if !self.needed[i] {
                continue;
            }
            buf.reserve_exact(n);
            let (m, s) = (self.u0[i], self.sigma[i]);
            for _ in 0..n {
                let z: f64 = rng.sample(StandardNormal);
                buf.push(m + s * z);
            }
        }
        let mut out = BatchStats::default();
        for (j, &(form, pol, q)) in self.forms.iter().enumerate() {
            let Some(truth) = truths[j] else {
                out.moments.push(Default::default());
                out.undefined.push(n as u64);
                continue;
            };
            let t = wrap_pi(truth);
            let (sums, undefined) = match form {
                Form::Eq5 => accumulate(n, q, t, shifts[j], |i| {
                    (pol * (u[3][i] - u[1][i]), pol * (u[0][i] - u[2][i]))
                }),
                Form::Eq7 => accumulate(n, q, t, shifts[j], |i| {
                    let (a, b, c) = (u[0][i], u[2][i], u[3][i]);
                    (pol * (c * 2.0 - a - b), pol * (a - b))
                }),
                Form::Eq9 => accumulate(n, q, t, shifts[j], |i| {
                    let (a, b, c, d) = (u[0][i], u[2][i], u[3][i], u[4][i]);
                    let x = a - b;
                    let y = c * 2.0 - a - b;
                    (pol * (d * 2.0 - a - b), (x * x + y * y).sqrt())
                }),
                Form::SixLat => accumulate(n, q, t, shifts[j], |i| {
                    let x = u[0][i] - u[2][i];
                    let y = u[3][i] - u[1][i];
                    (pol * (u[4][i] - u[5][i]), (x * x + y * y).sqrt())
                }),
            };
            out.moments.push(sums.moments(shifts[j]));
            out.undefined.push(undefined);
        }
        out
    }
}

/// Accumulates the errors `atan2(Y, X) − truth` of `n` trials in lanes.
#[inline(always)]
fn accumulate(
    n: usize,
    q: Quantity,
    truth: f64,
    shift: f64,
    yx: impl Fn(usize) -> (f64, f64),
) -> (PowerSums, u64) {
    use std::f64::consts::{PI, TAU};
    let mut s1 = [0.0; LANES];
    let mut s2 = [0.0; LANES];
    let mut s3 = [0.0; LANES];
    let mut s4 = [0.0; LANES];
    let mut mx = [0.0f64; LANES];
    let mut undef = [0u64; LANES];
    let azimuth = q == Quantity::Azimuth;
    let mut lane_step = |l: usize, i: usize| {
        let (y, x) = yx(i);
        let zero = y == 0.0 && x == 0.0;
        let mut e = atan2(y, x) - truth;
        if azimuth {
            e = if e > PI { e - TAU } else { e };
            e = if e <= -PI { e + TAU } else { e };
        }
        let d = if zero { 0.0 } else { e - shift };
        let d2 = d * d;
        s1[l] += d;
        s2[l] += d2;
        s3[l] += d2 * d;
        s4[l] += d2 * d2;
        let a = if zero { 0.0 } else { e.abs() };
        mx[l] = if a > mx[l] { a } else { mx[l] };
        undef[l] += u64::from(zero);
    };
    let full = n / LANES * LANES;
    let mut i = 0;
    while i < full {
        for l in 0..LANES {
            lane_step(l, i + l);
        }
        i += LANES;
    }
    for (l, i) in (full..n).enumerate() {
        lane_step(l, i);
    }
    let mut p = PowerSums::default();
    let mut und = 0;
    for l in 0..LANES {
        p.s[0] += s1[l];
        p.s[1] += s2[l];
        p.s[2] += s3[l];
        p.s[3] += s4[l];
        p.max_abs = p.max_abs.max(mx[l]);
        und += undef[l];
    }
    p.n = n as u64 - und;
    (p, und)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against libm over all quadrants and many magnitudes: within a few ulp
    /// (libm itself is within 1 ulp of the truth).
    #[test]
    fn atan2_matches_libm() {
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut worst: f64 = 0.0;
        for _ in 0..2_000_000 {
            let a = next();
            let b = next();
            let mag =
                |w: u64| 10f64.powi((w % 40) as i32 - 20) * ((w >> 8) as f64 / (1u64 << 56) as f64);
            let yv = if a & (1 << 63) != 0 { -mag(a) } else { mag(a) };
            let xv = if b & (1 << 63) != 0 { -mag(b) } else { mag(b) };
            let want = yv.atan2(xv);
            let got = atan2(yv, xv);
            let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
            worst = worst.max((got - want).abs() / ulp);
        }
        assert!(worst <= 4.0, "worst {worst} ulp");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 1.0),
            (-3.0, -3.0),
        ] {
            assert!(
                (atan2(y, x) - f64::atan2(y, x)).abs() <= 2.0 * f64::EPSILON,
                "{y} {x}"
            );
        }
    }
}
