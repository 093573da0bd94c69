use super::{ATAN_C, BLOCK, ErrorOf, Form, LANES, LaneSums, TAN_PI_8, rate_operands};
use crate::estimators::Quantity;
use std::arch::x86_64::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

const _: () = assert!(LANES == 8);

/// `if m { b } else { a }`.
#[inline]
#[target_feature(enable = "avx512f")]
fn sel(m: __mmask8, a: __m512d, b: __m512d) -> __m512d {
    _mm512_mask_blend_pd(m, a, b)
}

/// [`super::atan2`] on eight lanes. With `X_SIGNLESS` the caller
/// guarantees that no `x` has its sign bit set (a square root), so the
/// reflection for negative `x`, which would change nothing, is left out;
/// with `DEFINED`, that no lane has `x = y = 0` or a NaN operand, so the
/// denominator is never 0 and the test for it, which would change
/// nothing, is left out.
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn atan2<const X_SIGNLESS: bool, const DEFINED: bool>(y: __m512d, x: __m512d) -> __m512d {
    // SAFETY: this function runs on AVX-512F and DQ.
    let [a] = unsafe { atan2_n::<1, DEFINED>([y], [x], [X_SIGNLESS]) };
    a
}

/// [`atan2`] of `K` vectors at once, each step for all `K` before the
/// next: the vectors' chains of dependent operations (a division, then
/// a polynomial and the reflections, about 100 cycles deep) interleave
/// in program order, so the core overlaps them instead of waiting on
/// one (1.4× the throughput of one vector at a time on Zen 4). Each
/// vector gets the operations of [`atan2`] in its order: the same bits.
/// `signless[k]`: `x[k]` is `X_SIGNLESS`.
///
/// Always inlined, so not a `#[target_feature]` function (which cannot
/// be): LLVM would otherwise call it, its arrays through memory. Its
/// steps are loops over `k`, not closures, which would not inherit the
/// caller's instruction set.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512DQ.
#[inline(always)]
unsafe fn atan2_n<const K: usize, const DEFINED: bool>(
    y: [__m512d; K],
    x: [__m512d; K],
    signless: [bool; K],
) -> [__m512d; K] {
    // SAFETY: the caller runs on AVX-512F and DQ, all these intrinsics need.
    unsafe {
        let zero = _mm512_setzero_pd();
        let c = |k: usize| _mm512_set1_pd(ATAN_C[k]);
        let (mul, add, sub) = (_mm512_mul_pd, _mm512_add_pd, _mm512_sub_pd);
        let (mut ax, mut ay, mut mn, mut mx) = ([zero; K], [zero; K], [zero; K], [zero; K]);
        let (mut lt, mut big) = ([0; K], [0; K]);
        let (mut t, mut s, mut s2, mut s4, mut s8) =
            ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
        let (mut q0, mut q1, mut q2, mut q3, mut q4) =
            ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
        let (mut r0, mut r1, mut r2, mut p, mut a) =
            ([zero; K], [zero; K], [zero; K], [zero; K], [zero; K]);
        for k in 0..K {
            ax[k] = _mm512_abs_pd(x[k]);
            ay[k] = _mm512_abs_pd(y[k]);
        }
        for k in 0..K {
            lt[k] = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(ax[k], ay[k]);
            mn[k] = sel(lt[k], ay[k], ax[k]);
            mx[k] = sel(lt[k], ax[k], ay[k]);
        }
        for k in 0..K {
            let tan_pi_8 = _mm512_set1_pd(TAN_PI_8);
            big[k] = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mn[k], mul(tan_pi_8, mx[k]));
        }
        for k in 0..K {
            let num = sel(big[k], mn[k], sub(mn[k], mx[k]));
            let den = sel(big[k], mx[k], add(mn[k], mx[k]));
            t[k] = _mm512_div_pd(num, den);
            if !DEFINED {
                let z = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(den, zero);
                t[k] = sel(z, t[k], zero);
            }
        }
        for k in 0..K {
            s[k] = mul(t[k], t[k]);
        }
        for k in 0..K {
            s2[k] = mul(s[k], s[k]);
            q0[k] = add(c(0), mul(c(1), s[k]));
            q1[k] = add(c(2), mul(c(3), s[k]));
            q2[k] = add(c(4), mul(c(5), s[k]));
            q3[k] = add(c(6), mul(c(7), s[k]));
            q4[k] = add(c(8), mul(c(9), s[k]));
        }
        for k in 0..K {
            s4[k] = mul(s2[k], s2[k]);
            r0[k] = add(q0[k], mul(q1[k], s2[k]));
            r1[k] = add(q2[k], mul(q3[k], s2[k]));
            r2[k] = add(q4[k], mul(c(10), s2[k]));
        }
        for k in 0..K {
            s8[k] = mul(s4[k], s4[k]);
            r0[k] = add(r0[k], mul(r1[k], s4[k]));
        }
        for k in 0..K {
            p[k] = add(r0[k], mul(r2[k], s8[k]));
        }
        for k in 0..K {
            a[k] = add(t[k], mul(t[k], mul(s[k], p[k])));
        }
        for k in 0..K {
            a[k] = sel(big[k], a[k], add(a[k], _mm512_set1_pd(FRAC_PI_4)));
            let up = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(ay[k], ax[k]);
            a[k] = sel(up, a[k], sub(_mm512_set1_pd(FRAC_PI_2), a[k]));
            if !signless[k] {
                let neg = _mm512_movepi64_mask(_mm512_castpd_si512(x[k]));
                a[k] = sel(neg, a[k], sub(_mm512_set1_pd(PI), a[k]));
            }
            let sign = _mm512_set1_pd(-0.0);
            a[k] = _mm512_or_pd(_mm512_andnot_pd(sign, a[k]), _mm512_and_pd(sign, y[k]));
        }
        a
    }
}

/// [`Form::operands`] of trials `b..b + 8`.
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn operands(form: Form, u: &[[f64; BLOCK]; 6], pol: f64, b: usize) -> (__m512d, __m512d) {
    assert!(b + 8 <= BLOCK);
    // SAFETY: `b + 8 <= BLOCK`, checked above.
    let [u1, u2, u3, u4, u5, u6] = u
        .each_ref()
        .map(|r| unsafe { _mm512_loadu_pd(r.as_ptr().add(b)) });
    let pol = _mm512_set1_pd(pol);
    let two = _mm512_set1_pd(2.0);
    let (mul, sub, add) = (_mm512_mul_pd, _mm512_sub_pd, _mm512_add_pd);
    match form {
        Form::Eq5 => (mul(pol, sub(u4, u2)), mul(pol, sub(u1, u3))),
        Form::Eq7 => (
            mul(pol, sub(sub(mul(u4, two), u1), u3)),
            mul(pol, sub(u1, u3)),
        ),
        Form::Eq9 => {
            let x = sub(u1, u3);
            let y = sub(sub(mul(u4, two), u1), u3);
            (
                mul(pol, sub(sub(mul(u5, two), u1), u3)),
                _mm512_sqrt_pd(add(mul(x, x), mul(y, y))),
            )
        }
        Form::SixLat => {
            let x = sub(u1, u3);
            let y = sub(u4, u2);
            (
                mul(pol, sub(u5, u6)),
                _mm512_sqrt_pd(add(mul(x, x), mul(y, y))),
            )
        }
    }
}

/// Whether any of the vectors has a lane with `x = y = 0` or a NaN
/// operand (the lanes of `|x| | |y|` that are 0 or NaN: a NaN `y` with
/// `x = ±0` gives `atan2` a zero denominator too), as a mask per vector
/// or'ed together.
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn special<const K: usize>(y: [__m512d; K], x: [__m512d; K]) -> __mmask8 {
    let zero = _mm512_setzero_pd();
    (0..K).fold(0, |m, k| {
        let v = _mm512_or_pd(_mm512_abs_pd(x[k]), _mm512_abs_pd(y[k]));
        m | _mm512_cmp_pd_mask::<_CMP_EQ_UQ>(v, zero)
    })
}

/// A [`LaneSums`] in registers, with the constants of its error; `AZ`: the
/// errors are azimuths, wrapped to (−π, π].
#[derive(Clone, Copy)]
struct Acc<const AZ: bool> {
    s1: __m512d,
    s2: __m512d,
    s3: __m512d,
    s4: __m512d,
    mx: __m512d,
    undef: __m512d,
    truth: __m512d,
    shift: __m512d,
}

impl<const AZ: bool> Acc<AZ> {
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn load(acc: &LaneSums, e: ErrorOf) -> Self {
        assert_eq!(AZ, e.q == Quantity::Azimuth);
        let ld = |a: &[f64; 8]| {
            // SAFETY: eight f64.
            unsafe { _mm512_loadu_pd(a.as_ptr()) }
        };
        Self {
            s1: ld(&acc.s1),
            s2: ld(&acc.s2),
            s3: ld(&acc.s3),
            s4: ld(&acc.s4),
            mx: ld(&acc.mx),
            undef: ld(&acc.undef),
            truth: _mm512_set1_pd(e.truth),
            shift: _mm512_set1_pd(e.shift),
        }
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn store(&self, acc: &mut LaneSums) {
        let st = |a: &mut [f64; 8], v: __m512d| {
            // SAFETY: eight f64.
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), v) }
        };
        st(&mut acc.s1, self.s1);
        st(&mut acc.s2, self.s2);
        st(&mut acc.s3, self.s3);
        st(&mut acc.s4, self.s4);
        st(&mut acc.mx, self.mx);
        st(&mut acc.undef, self.undef);
    }

    /// [`LaneSums::chunk`] of `K` vectors of eight trials with operands
    /// `(y, x)`, added to the sums in this order, their `atan2`s
    /// interleaved ([`atan2_n`]); `signless[k]`: `x[k]` is never −0 or
    /// negative. Trials with `x = y = 0` are all but impossible, and so
    /// are NaN operands, so vectors without either take a shorter path
    /// that leaves out the operations that would change nothing there
    /// (same bits).
    ///
    /// Always inlined, so that the loops keep their sums in registers.
    ///
    /// # Safety
    /// The CPU must have AVX-512F and AVX-512DQ.
    #[inline(always)]
    unsafe fn add_n<const K: usize>(
        &mut self,
        y: [__m512d; K],
        x: [__m512d; K],
        signless: [bool; K],
    ) {
        // SAFETY: the caller runs on AVX-512F and DQ.
        unsafe {
            if special(y, x) == 0 {
                for a in atan2_n::<K, true>(y, x, signless) {
                    self.add_defined(a);
                }
            } else {
                *self = self.add_special_n(y, x, signless);
            }
        }
    }

    /// Adds estimates `a` of eight defined trials.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn add_defined(&mut self, a: __m512d) {
        let e = self.error(a);
        self.sums(_mm512_sub_pd(e, self.shift), _mm512_abs_pd(e));
    }

    /// [`Self::add_n`] of vectors one of which may have an undefined
    /// trial or a NaN operand, one at a time with the test of each
    /// lane (by value, as [`Self::add_special`]).
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn add_special_n<const K: usize>(
        mut self,
        y: [__m512d; K],
        x: [__m512d; K],
        signless: [bool; K],
    ) -> Self {
        for k in 0..K {
            self = self.add_special(y[k], x[k], signless[k]);
        }
        self
    }

    /// [`Self::add_n`] of a vector that may have an undefined trial or
    /// a NaN operand: out of line, so that the common path stays small,
    /// and by value, so that the loops keep their sums in registers.
    #[cold]
    #[inline(never)]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn add_special(mut self, y: __m512d, x: __m512d, signless: bool) -> Self {
        let zero = _mm512_setzero_pd();
        let v = _mm512_or_pd(_mm512_abs_pd(x), _mm512_abs_pd(y));
        let z = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(v, zero);
        let a = if signless {
            atan2::<true, false>(y, x)
        } else {
            atan2::<false, false>(y, x)
        };
        let e = self.error(a);
        let d = sel(z, _mm512_sub_pd(e, self.shift), zero);
        self.sums(d, sel(z, _mm512_abs_pd(e), zero));
        self.undef = _mm512_add_pd(self.undef, sel(z, zero, _mm512_set1_pd(1.0)));
        self
    }

    /// The error of estimates `v`, wrapped for an azimuth.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn error(&self, v: __m512d) -> __m512d {
        let mut e = _mm512_sub_pd(v, self.truth);
        if AZ {
            let tau = _mm512_set1_pd(TAU);
            e = sel(
                _mm512_cmp_pd_mask::<_CMP_GT_OQ>(e, _mm512_set1_pd(PI)),
                e,
                _mm512_sub_pd(e, tau),
            );
            e = sel(
                _mm512_cmp_pd_mask::<_CMP_LE_OQ>(e, _mm512_set1_pd(-PI)),
                e,
                _mm512_add_pd(e, tau),
            );
        }
        e
    }

    /// Adds shifted errors `d` to the power sums and `|e|` values `a`
    /// to the maximum (`vmaxpd(a, m)` is `a > m ? a : m`, as portable).
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn sums(&mut self, d: __m512d, a: __m512d) {
        let d2 = _mm512_mul_pd(d, d);
        self.s1 = _mm512_add_pd(self.s1, d);
        self.s2 = _mm512_add_pd(self.s2, d2);
        self.s3 = _mm512_add_pd(self.s3, _mm512_mul_pd(d2, d));
        self.s4 = _mm512_add_pd(self.s4, _mm512_mul_pd(d2, d2));
        self.mx = _mm512_max_pd(a, self.mx);
    }
}

/// [`Form::add`] on AVX-512: whole vectors here, the last partial one
/// on the portable code.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512DQ.
#[target_feature(enable = "avx512f,avx512dq")]
pub(super) unsafe fn add(
    form: Form,
    acc: &mut LaneSums,
    u: &[[f64; BLOCK]; 6],
    m: usize,
    pol: f64,
    e: ErrorOf,
) {
    // One loop per form and quantity, each known at compile time.
    let az = e.q == Quantity::Azimuth;
    match (form, az) {
        (Form::Eq5, true) => add_form::<true>(Form::Eq5, acc, u, m, pol, e),
        (Form::Eq7, true) => add_form::<true>(Form::Eq7, acc, u, m, pol, e),
        (Form::Eq9, false) => add_form::<false>(Form::Eq9, acc, u, m, pol, e),
        (Form::SixLat, false) => add_form::<false>(Form::SixLat, acc, u, m, pol, e),
        (form, true) => add_form::<true>(form, acc, u, m, pol, e),
        (form, false) => add_form::<false>(form, acc, u, m, pol, e),
    }
}

/// Least squares' estimate from `w` into `acc` on AVX-512: the
/// operations of [`rate_operands`] on whole vectors, the last partial
/// one on the portable code.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512DQ.
#[target_feature(enable = "avx512f,avx512dq")]
pub(super) unsafe fn add_rate(
    acc: &mut LaneSums,
    w: &[[f64; BLOCK]; 3],
    m: usize,
    pol: f64,
    e: ErrorOf,
) {
    if e.q == Quantity::Azimuth {
        rate_loop::<true>(acc, w, m, pol, e);
    } else {
        rate_loop::<false>(acc, w, m, pol, e);
    }
}

#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn rate_loop<const AZ: bool>(
    acc: &mut LaneSums,
    w: &[[f64; BLOCK]; 3],
    m: usize,
    pol: f64,
    e: ErrorOf,
) {
    let mut a = Acc::<AZ>::load(acc, e);
    let full = m / LANES * LANES;
    let p = _mm512_set1_pd(pol);
    let (mul, add) = (_mm512_mul_pd, _mm512_add_pd);
    let operands = |b: usize| {
        assert!(b + 8 <= BLOCK);
        // SAFETY: `b + 8 <= BLOCK`, checked above.
        let [wx, wy, wz] = w
            .each_ref()
            .map(|r| unsafe { _mm512_loadu_pd(r.as_ptr().add(b)) });
        if AZ {
            let minus_wy = _mm512_xor_pd(wy, _mm512_set1_pd(-0.0));
            (mul(minus_wy, p), mul(wx, p))
        } else {
            // `x` is a square root: never −0.
            (mul(wz, p), _mm512_sqrt_pd(add(mul(wx, wx), mul(wy, wy))))
        }
    };
    let mut b = 0;
    while b + 2 * LANES <= full {
        let ((y0, x0), (y1, x1)) = (operands(b), operands(b + LANES));
        // SAFETY: this function runs on AVX-512F and DQ.
        unsafe { a.add_n::<2>([y0, y1], [x0, x1], [!AZ; 2]) };
        b += 2 * LANES;
    }
    if b < full {
        let (y, x) = operands(b);
        // SAFETY: as above.
        unsafe { a.add_n::<1>([y], [x], [!AZ]) };
    }
    a.store(acc);
    let tail = |i| rate_operands::<AZ>(w, pol, i);
    acc.chunk(full, m - full, &tail, e);
}

#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn add_form<const AZ: bool>(
    form: Form,
    acc: &mut LaneSums,
    u: &[[f64; BLOCK]; 6],
    m: usize,
    pol: f64,
    e: ErrorOf,
) {
    let mut a = Acc::<AZ>::load(acc, e);
    let full = m / LANES * LANES;
    // (9) and the six-position latitude take `x` from a square root.
    let signless = matches!(form, Form::Eq9 | Form::SixLat);
    let mut b = 0;
    while b + 2 * LANES <= full {
        let ((y0, x0), (y1, x1)) = (operands(form, u, pol, b), operands(form, u, pol, b + 8));
        // SAFETY: this function runs on AVX-512F and DQ.
        unsafe { a.add_n::<2>([y0, y1], [x0, x1], [signless; 2]) };
        b += 2 * LANES;
    }
    if b < full {
        let (y, x) = operands(form, u, pol, b);
        // SAFETY: as above.
        unsafe { a.add_n::<1>([y], [x], [signless]) };
    }
    a.store(acc);
    let tail = |i| form.operands(u, pol, i);
    acc.chunk(full, m - full, &tail, e);
}

/// [`add`] of (7) into `acc7` and (9) into `acc9` in one loop: the
/// operands `U1 − U3` and `2U4 − U1 − U3` are formed once (the same
/// operations as each form's own), so each accumulator gets the bits of
/// its own loop.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512DQ.
#[target_feature(enable = "avx512f,avx512dq")]
pub(super) unsafe fn add_eq7_eq9(
    acc7: &mut LaneSums,
    acc9: &mut LaneSums,
    u: &[[f64; BLOCK]; 6],
    m: usize,
    (pol7, pol9): (f64, f64),
    (e7, e9): (ErrorOf, ErrorOf),
) {
    let mut a7 = Acc::<true>::load(acc7, e7);
    let mut a9 = Acc::<false>::load(acc9, e9);
    let full = m / LANES * LANES;
    // Polarities are ±1; multiplying by +1 changes no bit, so it is left
    // out when both are +1.
    if pol7 == 1.0 && pol9 == 1.0 {
        pair_loop::<true>(&mut a7, &mut a9, u, full, (pol7, pol9));
    } else {
        pair_loop::<false>(&mut a7, &mut a9, u, full, (pol7, pol9));
    }
    a7.store(acc7);
    a9.store(acc9);
    let tail7 = |i| Form::Eq7.operands(u, pol7, i);
    acc7.chunk(full, m - full, &tail7, e7);
    let tail9 = |i| Form::Eq9.operands(u, pol9, i);
    acc9.chunk(full, m - full, &tail9, e9);
}

/// The whole vectors of [`add_eq7_eq9`], trials `0..full`; `UNIT`: both
/// polarities are +1. Two vectors a step, the four `atan2`s interleaved
/// ([`atan2_n`]; each accumulator still gets its vectors in order).
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn pair_loop<const UNIT: bool>(
    a7: &mut Acc<true>,
    a9: &mut Acc<false>,
    u: &[[f64; BLOCK]; 6],
    full: usize,
    (pol7, pol9): (f64, f64),
) {
    let (p7, p9) = (_mm512_set1_pd(pol7), _mm512_set1_pd(pol9));
    let by = |p, v| if UNIT { v } else { _mm512_mul_pd(p, v) };
    let two = _mm512_set1_pd(2.0);
    let (mul, sub, add) = (_mm512_mul_pd, _mm512_sub_pd, _mm512_add_pd);
    // The operands of (7) and of (9) of trials `b..b + 8`.
    let operands = |b: usize| {
        assert!(b + 8 <= BLOCK);
        // SAFETY: `b + 8 <= BLOCK`, checked above.
        let [u1, u3, u4, u5] =
            [0, 2, 3, 4].map(|p| unsafe { _mm512_loadu_pd(u[p].as_ptr().add(b)) });
        let x = sub(u1, u3);
        let y = sub(sub(mul(u4, two), u1), u3);
        // `x` of (9) is a square root of a sum of squares: never −0.
        let y9 = by(p9, sub(sub(mul(u5, two), u1), u3));
        let x9 = _mm512_sqrt_pd(add(mul(x, x), mul(y, y)));
        ((by(p7, y), by(p7, x)), (y9, x9))
    };
    let mut b = 0;
    while b + 2 * LANES <= full {
        let ((y7a, x7a), (y9a, x9a)) = operands(b);
        let ((y7b, x7b), (y9b, x9b)) = operands(b + LANES);
        let (y, x) = ([y7a, y7b, y9a, y9b], [x7a, x7b, x9a, x9b]);
        if special(y, x) == 0 {
            // SAFETY: this function runs on AVX-512F and DQ.
            let [e7a, e7b, e9a, e9b] =
                unsafe { atan2_n::<4, true>(y, x, [false, false, true, true]) };
            a7.add_defined(e7a);
            a7.add_defined(e7b);
            a9.add_defined(e9a);
            a9.add_defined(e9b);
        } else {
            *a7 = a7.add_special_n([y7a, y7b], [x7a, x7b], [false; 2]);
            *a9 = a9.add_special_n([y9a, y9b], [x9a, x9b], [true; 2]);
        }
        b += 2 * LANES;
    }
    if b < full {
        let ((y7, x7), (y9, x9)) = operands(b);
        // SAFETY: this function runs on AVX-512F and DQ.
        unsafe {
            a7.add_n::<1>([y7], [x7], [false]);
            a9.add_n::<1>([y9], [x9], [true]);
        }
    }
}
