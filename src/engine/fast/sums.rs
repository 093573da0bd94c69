//! Shifted power sums of a block's errors in independent lanes, added in a
//! fixed order.

use super::{LANES, atan2};
use crate::estimators::Quantity;
use crate::num::stats::PowerSums;

/// How an estimate becomes an error: its quantity, truth and power-sum shift.
#[derive(Debug, Clone, Copy)]
pub(super) struct ErrorOf {
    pub(super) q: Quantity,
    pub(super) truth: f64,
    pub(super) shift: f64,
}

/// Shifted power sums of the errors `atan2(Y, X) − truth` of one estimator,
/// in [`LANES`] lanes.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneSums {
    pub(super) s1: [f64; LANES],
    pub(super) s2: [f64; LANES],
    pub(super) s3: [f64; LANES],
    pub(super) s4: [f64; LANES],
    pub(super) mx: [f64; LANES],
    pub(super) undef: [f64; LANES],
}

impl LaneSums {
    /// Adds trials `0..m` of a block, trial `i` with operands `yx(i)`; every
    /// block but the last is a multiple of [`LANES`] long. Trials with
    /// `Y = X = 0` are undefined: counted, and left out of the sums.
    #[inline(always)]
    pub(super) fn add(&mut self, m: usize, yx: impl Fn(usize) -> (f64, f64), e: ErrorOf) {
        // A local copy: LLVM keeps it in vector registers.
        let mut st = self.clone();
        let full = m / LANES * LANES;
        for base in (0..full).step_by(LANES) {
            st.chunk(base, LANES, &yx, e);
        }
        st.chunk(full, m - full, &yx, e);
        *self = st;
    }

    #[inline(always)]
    pub(super) fn chunk(
        &mut self,
        base: usize,
        len: usize,
        yx: &impl Fn(usize) -> (f64, f64),
        e: ErrorOf,
    ) {
        use std::f64::consts::{PI, TAU};
        let ErrorOf { q, truth, shift } = e;
        let azimuth = q == Quantity::Azimuth;
        for l in 0..len {
            let (y, x) = yx(base + l);
            let zero = y == 0.0 && x == 0.0;
            let mut e = atan2(y, x) - truth;
            if azimuth {
                e = if e > PI { e - TAU } else { e };
                e = if e <= -PI { e + TAU } else { e };
            }
            let d = if zero { 0.0 } else { e - shift };
            let d2 = d * d;
            self.s1[l] += d;
            self.s2[l] += d2;
            self.s3[l] += d2 * d;
            self.s4[l] += d2 * d2;
            let a = if zero { 0.0 } else { e.abs() };
            self.mx[l] = if a > self.mx[l] { a } else { self.mx[l] };
            self.undef[l] += if zero { 1.0 } else { 0.0 };
        }
    }

    /// The lanes added in a fixed order, and the undefined count, for `n` trials.
    pub(super) fn finish(&self, n: u64) -> (PowerSums, u64) {
        let mut p = PowerSums::default();
        let mut und = 0.0;
        for l in 0..LANES {
            p.s[0] += self.s1[l];
            p.s[1] += self.s2[l];
            p.s[2] += self.s3[l];
            p.s[3] += self.s4[l];
            p.max_abs = p.max_abs.max(self.mx[l]);
            und += self.undef[l];
        }
        let und = und as u64;
        p.n = n - und;
        (p, und)
    }
}
