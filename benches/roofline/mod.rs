//! A roofline of the Fig. 2 kernel, written here as plainly as the machine
//! allows and independent of the library's kernel, so that every bench run
//! says how far the kernel is from its parts on the machine it runs on.
//!
//! Explicit AVX-512, eight trials (one per lane) at a time, everything in
//! registers or L1: eight xoshiro256++ lanes; the ziggurat's fast path on
//! the library's own 4096-layer table (`q·entry`, accepted below the
//! entry's code; its table read by one gather or by eight scalar loads),
//! with the 0.12 % of rejected lanes redrawn by a scalar fallback as cheap
//! as the library's slow path's usual case; the readings `u0 + σ·z`; (7)
//! and (9) with the library's branch-free `atan2` polynomial (separate
//! multiplies and adds, or fused); `hypot` by a square root; and the
//! shifted power sums s1…s4 and the maximum of both errors. The numbers
//! are not the library's (its slow path, stream keys and block structure
//! are left out): this measures speed only.
//!
//! Every function is `unsafe`: the caller checks [`available`].

#![allow(unsafe_op_in_unsafe_fn)]
#![allow(clippy::missing_safety_doc)]

use std::arch::x86_64::*;

/// Layers of the table, and the mask of a word's layer bits.
const N: usize = 4096;
const LAYER: i64 = N as i64 - 1;
/// A layer's core code, in the low bits of its entry.
const CODE: i64 = (1 << 20) - 1;

/// Whether this CPU runs the roofline (AVX-512 F, DQ, VL).
pub fn available() -> bool {
    is_x86_feature_detected!("avx512f")
        && is_x86_feature_detected!("avx512dq")
        && is_x86_feature_detected!("avx512vl")
}

/// Eight xoshiro256++ generators in four registers.
#[derive(Clone, Copy)]
pub struct Rng8([__m512i; 4]);

impl Rng8 {
    /// Eight streams seeded by SplitMix64 from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut k = seed;
        let mut s = [[0u64; 8]; 4];
        for word in s.iter_mut() {
            for w in word.iter_mut() {
                *w = gyrolat::random::splitmix64(&mut k) | 1;
            }
        }
        // SAFETY: `[u64; 8]` and `__m512i` are 64 bytes, any bits valid.
        Self(s.map(|w| unsafe { std::mem::transmute::<[u64; 8], __m512i>(w) }))
    }

    /// The next word of each lane.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq")]
    pub fn next(&mut self) -> __m512i {
        let [s0, s1, s2, s3] = &mut self.0;
        let w = _mm512_add_epi64(_mm512_rol_epi64::<23>(_mm512_add_epi64(*s0, *s3)), *s0);
        let t = _mm512_slli_epi64::<17>(*s1);
        *s2 = _mm512_xor_si512(*s2, *s0);
        *s3 = _mm512_xor_si512(*s3, *s1);
        *s1 = _mm512_xor_si512(*s1, *s2);
        *s0 = _mm512_xor_si512(*s0, *s3);
        *s2 = _mm512_xor_si512(*s2, t);
        *s3 = _mm512_rol_epi64::<45>(*s3);
        w
    }
}

/// The ziggurat table the library draws from.
pub fn table() -> &'static [f64; N] {
    gyrolat::random::normal::table_entries()
}

/// Eight standard normals: the fast path on whole vectors, rejected lanes
/// redrawn by [`redraw`]. `GATHER`: the table read by `vgatherqpd`, else
/// by eight scalar loads.
#[inline]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub unsafe fn normals8<const GATHER: bool>(r: &mut Rng8, t: &[f64; N]) -> __m512d {
    let w = r.next();
    let i = _mm512_and_si512(w, _mm512_set1_epi64(LAYER));
    let q = _mm512_srai_epi64::<12>(w);
    let e = if GATHER {
        _mm512_i64gather_pd::<8>(i, t.as_ptr())
    } else {
        let mut idx = [0u64; 8];
        _mm512_storeu_si512(idx.as_mut_ptr() as *mut __m512i, i);
        let e = idx.map(|k| t[k as usize & (N - 1)]);
        _mm512_set_pd(e[7], e[6], e[5], e[4], e[3], e[2], e[1], e[0])
    };
    let z = _mm512_mul_pd(_mm512_cvtepi64_pd(q), e);
    let inside = _mm512_cmplt_epu64_mask(
        _mm512_srli_epi64::<31>(_mm512_abs_epi64(q)),
        _mm512_and_si512(_mm512_castpd_si512(e), _mm512_set1_epi64(CODE)),
    );
    if inside == 0xff {
        z
    } else {
        patch(z, w, inside, t)
    }
}

/// `z` with its lanes outside `inside` redrawn.
#[cold]
#[inline(never)]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
unsafe fn patch(z: __m512d, w: __m512i, inside: u8, t: &[f64; N]) -> __m512d {
    let mut zs = [0.0; 8];
    let mut ws = [0u64; 8];
    _mm512_storeu_pd(zs.as_mut_ptr(), z);
    _mm512_storeu_si512(ws.as_mut_ptr() as *mut __m512i, w);
    for l in 0..8 {
        if inside & (1 << l) == 0 {
            zs[l] = redraw(ws[l], t);
        }
    }
    _mm512_loadu_pd(zs.as_ptr())
}

/// A rejected candidate's replacement: fresh scalar candidates from a
/// SplitMix64 stream on its word until one is inside its core (the work of
/// the library's slow path when its wedge pre-test decides, as it nearly
/// always does).
#[inline(never)]
fn redraw(w: u64, t: &[f64; N]) -> f64 {
    let mut k = w;
    loop {
        let w = gyrolat::random::splitmix64(&mut k);
        let e = t[(w & LAYER as u64) as usize];
        let q = (w as i64) >> 12;
        if q.unsigned_abs() >> 31 < e.to_bits() & CODE as u64 {
            return q as f64 * e;
        }
    }
}

/// `atan t = t + t³·P(t²)` on `|t| ≤ tan(π/8)`: the library's coefficients.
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

/// `a·b + c`, fused if `FMA`.
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn madd<const FMA: bool>(a: __m512d, b: __m512d, c: __m512d) -> __m512d {
    if FMA {
        _mm512_fmadd_pd(a, b, c)
    } else {
        _mm512_add_pd(_mm512_mul_pd(a, b), c)
    }
}

/// The library's branch-free `atan2` on `K` vectors of eight lanes with no
/// undefined one (`x = y = 0`), each step for all `K` before the next (so
/// that their dependency chains overlap); `signless[k]`: no lane of `x[k]`
/// has its sign bit set.
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
pub fn atan2<const K: usize, const FMA: bool>(
    y: [__m512d; K],
    x: [__m512d; K],
    signless: [bool; K],
) -> [__m512d; K] {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ks: [usize; K] = std::array::from_fn(|k| k);
    let ax = x.map(|v| _mm512_abs_pd(v));
    let ay = y.map(|v| _mm512_abs_pd(v));
    let lt = ks.map(|k| _mm512_cmp_pd_mask::<_CMP_LT_OQ>(ax[k], ay[k]));
    let mn = ks.map(|k| _mm512_mask_blend_pd(lt[k], ay[k], ax[k]));
    let mx = ks.map(|k| _mm512_mask_blend_pd(lt[k], ax[k], ay[k]));
    let tan_pi_8 = _mm512_set1_pd(TAN_PI_8);
    let big = ks.map(|k| _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mn[k], _mm512_mul_pd(tan_pi_8, mx[k])));
    let num = ks.map(|k| _mm512_mask_blend_pd(big[k], mn[k], _mm512_sub_pd(mn[k], mx[k])));
    let den = ks.map(|k| _mm512_mask_blend_pd(big[k], mx[k], _mm512_add_pd(mn[k], mx[k])));
    let t = ks.map(|k| _mm512_div_pd(num[k], den[k]));
    let s = t.map(|t| _mm512_mul_pd(t, t));
    let c = |k: usize| _mm512_set1_pd(ATAN_C[k]);
    let m = madd::<FMA>;
    let s2 = s.map(|s| _mm512_mul_pd(s, s));
    let s4 = s2.map(|s| _mm512_mul_pd(s, s));
    let s8 = s4.map(|s| _mm512_mul_pd(s, s));
    let q0 = s.map(|s| m(c(1), s, c(0)));
    let q1 = s.map(|s| m(c(3), s, c(2)));
    let q2 = s.map(|s| m(c(5), s, c(4)));
    let q3 = s.map(|s| m(c(7), s, c(6)));
    let q4 = s.map(|s| m(c(9), s, c(8)));
    let r0 = ks.map(|k| m(q1[k], s2[k], q0[k]));
    let r1 = ks.map(|k| m(q3[k], s2[k], q2[k]));
    let r2 = ks.map(|k| m(c(10), s2[k], q4[k]));
    let t0 = ks.map(|k| m(r1[k], s4[k], r0[k]));
    let p = ks.map(|k| m(r2[k], s8[k], t0[k]));
    let a = ks.map(|k| m(t[k], _mm512_mul_pd(s[k], p[k]), t[k]));
    let a = ks.map(|k| _mm512_mask_add_pd(a[k], big[k], a[k], _mm512_set1_pd(FRAC_PI_4)));
    let a = ks.map(|k| {
        let gt = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(ay[k], ax[k]);
        _mm512_mask_sub_pd(a[k], gt, _mm512_set1_pd(FRAC_PI_2), a[k])
    });
    let a = ks.map(|k| {
        if signless[k] {
            a[k]
        } else {
            let neg = _mm512_movepi64_mask(_mm512_castpd_si512(x[k]));
            _mm512_mask_sub_pd(a[k], neg, _mm512_set1_pd(PI), a[k])
        }
    });
    let sign = _mm512_set1_pd(-0.0);
    ks.map(|k| _mm512_or_pd(_mm512_andnot_pd(sign, a[k]), _mm512_and_pd(sign, y[k])))
}

/// `atan2(y[i], x[i])` into `out` for whole vectors of eight.
#[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
pub unsafe fn atan2_slice<const FMA: bool>(y: &[f64], x: &[f64], out: &mut [f64]) {
    for ((y, x), o) in y
        .chunks_exact(8)
        .zip(x.chunks_exact(8))
        .zip(out.chunks_exact_mut(8))
    {
        let [a] = atan2::<1, FMA>(
            [_mm512_loadu_pd(y.as_ptr())],
            [_mm512_loadu_pd(x.as_ptr())],
            [false],
        );
        _mm512_storeu_pd(o.as_mut_ptr(), a);
    }
}

/// `n` normals (a multiple of 8) into `out`.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub unsafe fn fill<const GATHER: bool>(r: &mut Rng8, out: &mut [f64]) {
    let t = table();
    for o in out.chunks_exact_mut(8) {
        _mm512_storeu_pd(o.as_mut_ptr(), normals8::<GATHER>(r, t));
    }
}

/// [`fill`] as readings `mu + s·z`.
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
pub unsafe fn fill_affine(r: &mut Rng8, out: &mut [f64], mu: f64, s: f64) {
    let t = table();
    let (mu, s) = (_mm512_set1_pd(mu), _mm512_set1_pd(s));
    for o in out.chunks_exact_mut(8) {
        _mm512_storeu_pd(
            o.as_mut_ptr(),
            _mm512_add_pd(mu, _mm512_mul_pd(s, normals8::<false>(r, t))),
        );
    }
}

/// The xor of `n` words of each of the eight lanes (the generator alone).
#[target_feature(enable = "avx512f,avx512dq")]
pub unsafe fn words(r: &mut Rng8, n: usize) -> u64 {
    let mut acc = _mm512_setzero_si512();
    for _ in 0..n {
        acc = _mm512_xor_si512(acc, r.next());
    }
    _mm512_reduce_or_epi64(acc) as u64
}

/// One Fig. 2 cell: noise-free readings and σ of positions 1, 3, 4, 5, and
/// each estimator's truth and power-sum shift.
#[derive(Debug, Clone, Copy)]
pub struct Fig2 {
    pub u0: [f64; 4],
    pub sigma: f64,
    pub truth: [f64; 2],
    pub shift: [f64; 2],
}

/// Shifted power sums and maximum of one estimator's errors, eight lanes.
#[derive(Clone, Copy)]
struct Sums {
    s: [__m512d; 4],
    mx: __m512d,
    truth: __m512d,
    shift: __m512d,
}

impl Sums {
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn new(truth: f64, shift: f64) -> Self {
        let z = _mm512_setzero_pd();
        Self {
            s: [z; 4],
            mx: z,
            truth: _mm512_set1_pd(truth),
            shift: _mm512_set1_pd(shift),
        }
    }

    /// Adds the errors of estimates `a`, wrapped to (−π, π] if `AZ`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn add<const AZ: bool>(&mut self, a: __m512d) {
        use std::f64::consts::{PI, TAU};
        let mut e = _mm512_sub_pd(a, self.truth);
        if AZ {
            let hi = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(e, _mm512_set1_pd(PI));
            e = _mm512_mask_sub_pd(e, hi, e, _mm512_set1_pd(TAU));
            let lo = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(e, _mm512_set1_pd(-PI));
            e = _mm512_mask_add_pd(e, lo, e, _mm512_set1_pd(TAU));
        }
        let d = _mm512_sub_pd(e, self.shift);
        let d2 = _mm512_mul_pd(d, d);
        self.s[0] = _mm512_add_pd(self.s[0], d);
        self.s[1] = _mm512_add_pd(self.s[1], d2);
        self.s[2] = _mm512_add_pd(self.s[2], _mm512_mul_pd(d2, d));
        self.s[3] = _mm512_add_pd(self.s[3], _mm512_mul_pd(d2, d2));
        self.mx = _mm512_max_pd(_mm512_abs_pd(e), self.mx);
    }

    #[target_feature(enable = "avx512f")]
    fn total(&self) -> f64 {
        let mut v = _mm512_reduce_add_pd(_mm512_add_pd(self.s[0], self.s[1]));
        v += _mm512_reduce_add_pd(_mm512_add_pd(self.s[2], self.s[3]));
        v + _mm512_reduce_max_pd(self.mx)
    }
}

/// Trials per block: four positions' normals, 8 KiB, stay in L1.
pub const BLOCK: usize = 256;

/// (7) and (9) of a block of trials from its four positions' normals into
/// the sums (in registers for the block), two vectors (16 trials) a step
/// with their four `atan2`s interleaved; a step with an undefined trial
/// (`x = y = 0`) is left out, as the library counts it apart (never, in
/// practice).
#[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
unsafe fn estimators<const FMA: bool>(c: &Fig2, z: &[[f64; BLOCK]; 4], sums: &mut [Sums; 2]) {
    let [mut s7, mut s9] = *sums;
    let sv = _mm512_set1_pd(c.sigma);
    let u0 = c.u0.map(|u| _mm512_set1_pd(u));
    let two = _mm512_set1_pd(2.0);
    let operands = |b: usize| {
        let [u1, u3, u4, u5] = std::array::from_fn(|p| {
            _mm512_add_pd(
                u0[p],
                _mm512_mul_pd(sv, _mm512_loadu_pd(z[p].as_ptr().add(b))),
            )
        });
        let x = _mm512_sub_pd(u1, u3);
        let y = _mm512_sub_pd(_mm512_sub_pd(_mm512_mul_pd(u4, two), u1), u3);
        let y9 = _mm512_sub_pd(_mm512_sub_pd(_mm512_mul_pd(u5, two), u1), u3);
        let h = _mm512_sqrt_pd(madd::<FMA>(x, x, _mm512_mul_pd(y, y)));
        (x, y, y9, h)
    };
    for b in (0..BLOCK).step_by(16) {
        let (xa, ya, y9a, ha) = operands(b);
        let (xb, yb, y9b, hb) = operands(b + 8);
        let v = [(xa, ya), (xb, yb)].map(|(x, y)| _mm512_or_pd(_mm512_abs_pd(x), _mm512_abs_pd(y)));
        let zero = _mm512_setzero_pd();
        if _mm512_cmp_pd_mask::<_CMP_EQ_UQ>(v[0], zero)
            | _mm512_cmp_pd_mask::<_CMP_EQ_UQ>(v[1], zero)
            != 0
        {
            continue;
        }
        let [a7, b7, a9, b9] = atan2::<4, FMA>(
            [ya, yb, y9a, y9b],
            [xa, xb, ha, hb],
            [false, false, true, true],
        );
        s7.add::<true>(a7);
        s7.add::<true>(b7);
        s9.add::<false>(a9);
        s9.add::<false>(b9);
    }
    *sums = [s7, s9];
}

/// `n` trials (a multiple of [`BLOCK`]) of the fused kernel: per block,
/// four positions' normals drawn into an L1-resident buffer, then (7) and
/// (9) over it; a checksum of the sums.
#[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
pub unsafe fn fused<const GATHER: bool, const FMA: bool>(
    c: &Fig2,
    rng: &mut [Rng8; 4],
    n: usize,
) -> f64 {
    let mut sums = [
        Sums::new(c.truth[0], c.shift[0]),
        Sums::new(c.truth[1], c.shift[1]),
    ];
    let mut z = [[0.0; BLOCK]; 4];
    for _ in 0..n / BLOCK {
        for (r, z) in rng.iter_mut().zip(&mut z) {
            fill::<GATHER>(r, z);
        }
        estimators::<FMA>(c, &z, &mut sums);
    }
    sums[0].total() + sums[1].total()
}

/// `n` trials of the same kernel with its normals read from `table` (four
/// positions' normals, the same block each time): the cost of everything
/// but the generator.
#[target_feature(enable = "avx512f,avx512dq,avx512vl,fma")]
pub unsafe fn fused_table<const FMA: bool>(c: &Fig2, table: &[[f64; BLOCK]; 4], n: usize) -> f64 {
    let mut sums = [
        Sums::new(c.truth[0], c.shift[0]),
        Sums::new(c.truth[1], c.shift[1]),
    ];
    for _ in 0..n / BLOCK {
        estimators::<FMA>(c, table, &mut sums);
    }
    sums[0].total() + sums[1].total()
}
