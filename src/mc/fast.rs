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

/// The branch-free `atan2` used by the fast kernel.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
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
