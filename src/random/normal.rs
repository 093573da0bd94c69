//! Standard normal numbers in bulk: eight xoshiro256++ streams side by side
//! and the ziggurat method (Marsaglia & Tsang 2000) with 4096 layers, laid
//! out so the common path vectorises.
//!
//! Numbers are drawn in blocks of [`BLOCK`], each in three passes: the
//! eight generators write raw 64-bit words; each word becomes a candidate
//! `z = u·X_i` (layer `i` from its low 12 bits, `u = q·2⁻⁵¹ ∈ [−1, 1)` from
//! the high 52 as a signed integer `q`), accepted when `|u|` is below the
//! layer's core threshold (99.88 % of words; 98.5 % with 256 layers, whose
//! rejects cost as much as the whole vector pass, 99.57 % with 1024); the
//! rest are completed by the exact ziggurat — wedge test, tail, retries —
//! from a separate scalar stream, in order. One table entry per layer
//! carries both the width `X_i` and the threshold (in the width's low 20
//! mantissa bits; the layers are built around those widths), so a
//! candidate costs one table read. On AVX-512 the first two passes are one
//! explicit 512-bit loop with the same operations (integer steps, exact
//! conversions and one multiply), reading the table by one gather per
//! eight words or, where gathers are slow (AMD Zen 4), by eight scalar
//! loads: [`crate::random::isa::Lookup`], measured once per process
//! ([`faster_lookup`]), the same bits either way. Every output is exactly N(0, 1) (up to the 52-bit resolution
//! of `u` and the rounding of the tables) and the whole buffer is a pure
//! function of its key, whatever the CPU (tables and slow path use the
//! pure-Rust `libm` crate, not the system library).

use std::sync::OnceLock;

use crate::random::isa::{InstructionSet, Isa, Lookup};
use crate::random::{splitmix64, state};

/// Layers.
const N: usize = 4096;
/// Layer index mask: the low 12 bits of a word (`u` takes the high 52).
const LAYER: u64 = N as u64 - 1;
/// A layer's core threshold, in the low bits of its table entry: the core
/// is `|u| < code·2⁻²⁰`.
const CODE: u64 = (1 << 20) - 1;
/// The base layer's right edge and the layer area in the ideal 4096-layer
/// ziggurat (for `f(x) = exp(−x²/2)`: `V = R·f(R) + ∫_R^∞ f`, with `R`
/// such that the layers tile the area under `f`, solved in 40-digit
/// arithmetic); the tables start from them and move `R` by about 1e-9 so
/// that every width sits on the grid its threshold bits leave.
const R0: f64 = 4.385_945_034_871_305;
const V0: f64 = 0.000_306_154_103_278_464_5;

/// Ziggurat tables. Layer `i ≥ 1` is the rectangle `[0, X_i] × [y_i,
/// y_{i+1}]` of area `V`, with `X_i ≥ x_i`, the curve's abscissa at `y_i`,
/// so the layers cover the curve; its core `[0, x_{i+1}]` lies under it.
/// The base layer 0 is `[0, R] × [0, f(R)]` and the tail beyond `R`, seen
/// as one rectangle of width `X_0 = V/f(R)`.
struct Tables {
    /// `X_i·2⁻⁵¹` (so that `z = q·entry`), its low 20 bits the core code:
    /// `code·2⁻²⁰·X_i` is a little below `x_{i+1}` (`R` for the base).
    entry: [f64; N],
    /// Curve abscissae `x_i = f⁻¹(y_i)` (`x_1 = R`, `x_N = 0`; `x_0` unused).
    x: [f64; N + 1],
    /// `f(x_i)`, for the wedge pre-tests.
    f: [f64; N + 1],
    /// Band bounds `y_i` (`y_1 = f(R)`; `y_N` reaches 1, by at most ~5e-8).
    y: [f64; N + 1],
    r: f64,
}

fn f(x: f64) -> f64 {
    libm::exp(-0.5 * x * x)
}

/// `f⁻¹(y)` for `0 < y`, 0 from `y = 1` on.
fn f_inv(y: f64) -> f64 {
    if y < 1.0 {
        (-2.0 * libm::log(y)).sqrt()
    } else {
        0.0
    }
}

/// `x` rounded up to a multiple of 2²⁰ ulps: its low 20 bits free for a code.
fn round_up_20(x: f64) -> f64 {
    let b = x.to_bits();
    f64::from_bits(if b & CODE == 0 { b } else { (b | CODE) + 1 })
}

/// The largest code with `code·2⁻²⁰ ≤ ratio` less one: a margin of 2⁻²⁰,
/// far beyond the rounding of `z`.
fn code(ratio: f64) -> u64 {
    ((ratio * (1u64 << 20) as f64).floor() as u64).saturating_sub(1)
}

/// `w` with `code` in its low 20 bits (which are 0).
fn with_code(w: f64, code: u64) -> f64 {
    f64::from_bits(w.to_bits() | code)
}

/// The `R` whose base layer has width `x0`: `R + T(R)/f(R) = x0` with `T`
/// the tail area, increasing in `R`; bisection to the last bit.
fn base_edge(x0: f64) -> f64 {
    let width = |r: f64| {
        let tail = (std::f64::consts::PI / 2.0).sqrt() * libm::erfc(r / std::f64::consts::SQRT_2);
        r + tail / f(r)
    };
    let (mut lo, mut hi) = (R0 - 0.01, R0 + 0.01);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return hi;
        }
        if width(mid) < x0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
}

impl Tables {
    /// The tower on base width grid point `h0` (a multiple of 2²⁰ ulps),
    /// or `None` if its bands pass 1 before the last layer.
    fn tower(h0: f64) -> Option<Self> {
        let c0 = code(base_edge(h0) / h0);
        let x0 = with_code(h0, c0);
        let r = base_edge(x0);
        let v = x0 * f(r);
        let mut t = Tables {
            entry: [0.0; N],
            x: [0.0; N + 1],
            f: [0.0; N + 1],
            y: [0.0; N + 1],
            r,
        };
        t.entry[0] = x0 * SCALE;
        (t.x[1], t.y[1]) = (r, f(r));
        for i in 1..N {
            let h = round_up_20(t.x[i]);
            // The code from the band `h` would give, then the band of the
            // width with the code (higher by < 2⁻³² relative, so the code
            // keeps its margin).
            let c = code(f_inv(t.y[i] + v / h) / h);
            let w = with_code(h, c);
            t.entry[i] = w * SCALE;
            t.y[i + 1] = t.y[i] + v / w;
            if i + 1 < N && t.y[i + 1] >= 1.0 {
                return None;
            }
            t.x[i + 1] = f_inv(t.y[i + 1]);
        }
        for i in 0..=N {
            t.f[i] = f(t.x[i]);
        }
        Some(t)
    }

    /// The base width on the grid closest below `V0/f(R0)` whose tower
    /// reaches `y = 1` (the widest: its last band overshoots least).
    fn new() -> Self {
        let nominal = f64::from_bits((V0 / f(R0)).to_bits() & !CODE);
        let step = |k: u64| f64::from_bits(nominal.to_bits() - (k << 20));
        (0..64)
            .filter_map(|k| Self::tower(step(k)))
            .find(|t| t.y[N] >= 1.0)
            .expect("a tower near the ideal one closes")
    }

    /// The width `X_i` of layer `i`.
    #[cfg(test)]
    fn width(&self, i: usize) -> f64 {
        self.entry[i] / SCALE
    }

    /// The core code of layer `i`: its core is `|u| < code·2⁻²⁰`.
    #[cfg(test)]
    fn code(&self, i: usize) -> u64 {
        self.entry[i].to_bits() & CODE
    }

    /// The core threshold of layer `i` on `|u|`, `code·2⁻²⁰`.
    #[cfg(test)]
    fn threshold(&self, i: usize) -> f64 {
        self.code(i) as f64 / (1u64 << 20) as f64
    }
}

/// `2⁻⁵¹`: `u = q·2⁻⁵¹`, and entries are widths times it.
const SCALE: f64 = 1.0 / (1u64 << 51) as f64;

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(Tables::new)
}

/// The ziggurat's table as the vector pass reads it: per layer `i`, its
/// width `X_i·2⁻⁵¹` with the core code in the low 20 mantissa bits (for
/// benches that draw as the kernel does).
pub fn table_entries() -> &'static [f64; N] {
    &tables().entry
}

/// Eight xoshiro256++ generators in structure-of-arrays form.
#[derive(Debug, Clone)]
pub struct Lanes {
    s: [[u64; 8]; 4],
}

impl Lanes {
    /// Eight streams from one 64-bit key.
    pub fn new(key: u64) -> Self {
        let mut s = [[0u64; 8]; 4];
        let mut k = key;
        for l in 0..8 {
            for (word, v) in s.iter_mut().zip(state(splitmix64(&mut k))) {
                word[l] = v;
            }
        }
        Self { s }
    }

    /// The next word of each stream (xoshiro256++).
    #[inline(always)]
    pub fn next_words(&mut self) -> [u64; 8] {
        step(&mut self.s)
    }

    /// Fills `words` (a multiple of 8 long) with the next words of the
    /// streams, round-robin: the words of [`Self::next_words`] end to end.
    #[inline(always)]
    pub fn fill_words(&mut self, words: &mut [u64]) {
        // A local copy of the state: LLVM keeps it in vector registers.
        let mut st = self.s;
        for out in words.chunks_exact_mut(8) {
            out.copy_from_slice(&step(&mut st));
        }
        self.s = st;
    }
}

/// One xoshiro256++ step of eight lanes: each lane's output word.
#[inline(always)]
fn step(s: &mut [[u64; 8]; 4]) -> [u64; 8] {
    let [s0, s1, s2, s3] = s;
    let mut out = [0u64; 8];
    for l in 0..8 {
        out[l] = s0[l]
            .wrapping_add(s3[l])
            .rotate_left(23)
            .wrapping_add(s0[l]);
        let t = s1[l] << 17;
        s2[l] ^= s0[l];
        s3[l] ^= s1[l];
        s1[l] ^= s2[l];
        s0[l] ^= s3[l];
        s2[l] ^= t;
        s3[l] = s3[l].rotate_left(45);
    }
    out
}

/// A uniform in (0, 1] from 53 bits.
#[inline]
fn open01(w: u64) -> f64 {
    ((w >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The candidate of word `w`: its layer `i`, `q = w >> 12` (arithmetic,
/// so `u = q·2⁻⁵¹ ∈ [−1, 1)`), `z = u·X_i` (`q` converts exactly), and
/// whether it lies in the layer's core.
#[inline(always)]
fn candidate(t: &Tables, w: u64) -> (usize, i64, f64, bool) {
    let i = (w & LAYER) as usize;
    let q = (w as i64) >> 12;
    let e = t.entry[i];
    let z = q as f64 * e;
    let inside = q.unsigned_abs() >> 31 < e.to_bits() & CODE;
    (i, q, z, inside)
}

/// A scalar xoshiro256++ for the slow path.
struct Scalar([u64; 4]);

impl Scalar {
    fn next(&mut self) -> u64 {
        let s = &mut self.0;
        let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }
}

/// Completes the rejected candidate of word `w`: in the base layer, the
/// core (the threshold is a little conservative) or the tail; above it, the
/// wedge test; then fresh ziggurat draws until one is accepted.
fn slow(t: &Tables, rng: &mut Scalar, mut w: u64) -> f64 {
    loop {
        let (i, q, z, inside) = candidate(t, w);
        if inside {
            return z;
        }
        if i == 0 {
            if z.abs() < t.r {
                return z;
            }
            // Tail beyond R (Marsaglia 1964).
            loop {
                let a = -libm::log(open01(rng.next())) / t.r;
                let b = -libm::log(open01(rng.next()));
                if 2.0 * b > a * a {
                    return if q < 0 { -(t.r + a) } else { t.r + a };
                }
            }
        }
        let y = t.y[i] + open01(rng.next()) * (t.y[i + 1] - t.y[i]);
        if wedge_accepts(t, i, z, y) {
            return z;
        }
        w = rng.next();
    }
}

/// The wedge test `y < f(z)` of layer `i ≥ 1` (`y` in its band, `|z| ≤
/// X_i`), deciding most cases without `exp`: on a layer where `f` is concave
/// (`x ≤ 1`) it lies above the chord through the curve points `x_i`,
/// `x_{i+1}` and below the tangents there; where convex, the other way round
/// (off `[x_{i+1}, x_i]` the chord bound may fail, but only where `y` is
/// outside `f`'s range there, so the answer stands). Only a `y` within
/// [`MARGIN`] of those bounds (far more than their rounding error, and
/// than the few ulps between `f(x_i)` and `y_i`) or on the layer containing
/// `x = 1` calls `exp`, so the answer is that of `y < f(z)` computed in full.
#[inline]
fn wedge_accepts(t: &Tables, i: usize, z: f64, y: f64) -> bool {
    let [chord, ta, tb] = wedge_bounds(t, i, z);
    let (xa, xb) = (t.x[i], t.x[i + 1]);
    if xb > 1.0 + 1e-6 {
        // Convex: max(ta, tb) ≤ f ≤ chord.
        if y > chord + MARGIN {
            return false;
        }
        if y < ta.max(tb) - MARGIN {
            return true;
        }
    } else if xa < 1.0 - 1e-6 {
        // Concave: chord ≤ f ≤ min(ta, tb).
        if y < chord - MARGIN {
            return true;
        }
        if y > ta.min(tb) + MARGIN {
            return false;
        }
    }
    y < f(z)
}

/// How far `y` must be from a bound of [`wedge_bounds`] for the bound to
/// decide: far beyond the few-ulp rounding of the bounds and of `exp`
/// (`f ≤ 1`).
const MARGIN: f64 = 1e-13;

/// At `|z|`, the chord of `f` through the curve points of layer `i` and its
/// tangents there (`f'(x) = −x·f(x)`).
#[inline]
fn wedge_bounds(t: &Tables, i: usize, z: f64) -> [f64; 3] {
    let (xa, xb, fa, fb) = (t.x[i], t.x[i + 1], t.f[i], t.f[i + 1]);
    let az = z.abs();
    let chord = fa + (xa - az) * ((fb - fa) / (xa - xb));
    let ta = fa - xa * fa * (az - xa);
    let tb = fb - xb * fb * (az - xb);
    [chord, ta, tb]
}

/// Normals per pass of [`Stream::fill`]: the words, candidates and output of
/// one pass stay in the L1 cache.
pub const BLOCK: usize = 256;

/// One stream of standard normal numbers, drawn in order in pieces: filling
/// `a` then `b` gives the numbers of one fill of `a` and `b` end to end, as
/// long as every piece but the last is a multiple of 8 long.
pub struct Stream {
    /// The code path of the fast pass: on AVX-512 it is explicit 512-bit
    /// code (same bits: integer operations, exact conversions and one
    /// multiply), with the table read as the token's [`Lookup`] says.
    isa: Isa,
    lanes: Lanes,
    rng: Scalar,
    /// Raw words of the current block, kept here so no block clears them
    /// (on AVX-512 only those of the eights with a rejected word: the slow
    /// path reads no others).
    words: [u64; BLOCK],
    /// The groups of eight words of the current block with a rejected word,
    /// so the slow path visits only those.
    rejects: Rejects,
}

/// The groups of eight words of a block with a rejected word, in order:
/// each group's index and which of its words were rejected (bit `l` for
/// word `l`). About one group in a hundred is listed.
#[derive(Clone)]
struct Rejects {
    group: [u8; BLOCK / 8],
    mask: [u8; BLOCK / 8],
    n: usize,
}

impl Rejects {
    /// Lists group `g` with rejected words `mask` (not 0).
    #[inline(always)]
    fn push(&mut self, g: usize, mask: u8) {
        // `n < BLOCK / 8`: each group is pushed at most once a block.
        self.group[self.n] = g as u8;
        self.mask[self.n] = mask;
        self.n += 1;
    }
}

impl Stream {
    /// The stream of `key`, drawn with the widest instructions this CPU has.
    pub fn new(key: u64) -> Self {
        Self::on(detect(), key)
    }

    /// The stream of `key`, drawn on `isa` (the numbers do not depend on it).
    pub fn on(isa: Isa, key: u64) -> Self {
        Self {
            isa,
            lanes: Lanes::new(key),
            rng: Scalar(state(key ^ 0x6a09_e667_f3bc_c909)),
            words: [0; BLOCK],
            rejects: Rejects {
                group: [0; BLOCK / 8],
                mask: [0; BLOCK / 8],
                n: 0,
            },
        }
    }

    /// The next `out.len()` numbers of the stream. If `out.len()` is not a
    /// multiple of 8, the rest of the last eight words is dropped.
    #[inline(always)]
    pub fn fill(&mut self, out: &mut [f64]) {
        let t = tables();
        for piece in out.chunks_mut(BLOCK) {
            self.block::<false>(t, piece, Affine::default());
        }
    }

    /// [`Self::fill`] with each number `z` written as `mu + s·z` (one
    /// multiply, then one add): the same bits as filling and then scaling,
    /// without a second pass over `out`.
    #[inline(always)]
    pub fn fill_affine(&mut self, out: &mut [f64], mu: f64, s: f64) {
        let t = tables();
        for piece in out.chunks_mut(BLOCK) {
            self.block::<true>(t, piece, Affine { mu, s });
        }
    }

    /// One pass of at most [`BLOCK`] numbers: the eight generators write raw
    /// words, candidates inside their layer's core are accepted, and the rest
    /// are completed by the exact ziggurat in order.
    #[inline(always)]
    fn block<const AFF: bool>(&mut self, t: &Tables, out: &mut [f64], a: Affine) {
        let words = &mut self.words[..out.len().div_ceil(8) * 8];
        let rejects = &mut self.rejects;
        rejects.n = 0;
        #[cfg(target_arch = "x86_64")]
        match (self.isa.set(), self.isa.lookup()) {
            // SAFETY: the token `isa` proves that the CPU runs AVX-512 (F, DQ).
            (InstructionSet::Avx512, Lookup::Gather) => unsafe {
                candidates_avx512::<AFF, true>(&mut self.lanes, t, words, rejects, out, a)
            },
            // SAFETY: as above.
            (InstructionSet::Avx512, Lookup::Loads) => unsafe {
                candidates_avx512::<AFF, false>(&mut self.lanes, t, words, rejects, out, a)
            },
            _ => candidates::<AFF>(&mut self.lanes, t, words, rejects, out, a),
        };
        #[cfg(not(target_arch = "x86_64"))]
        candidates::<AFF>(&mut self.lanes, t, words, rejects, out, a);
        for j in 0..rejects.n {
            let (g, mut r) = (rejects.group[j] as usize, rejects.mask[j]);
            while r != 0 {
                let l = r.trailing_zeros() as usize;
                r &= r - 1;
                out[8 * g + l] = a.apply::<AFF>(slow_path(t, &mut self.rng, words[8 * g + l]));
            }
        }
    }
}

/// `z ↦ mu + s·z`, applied only when `AFF`.
#[derive(Debug, Clone, Copy, Default)]
struct Affine {
    mu: f64,
    s: f64,
}

impl Affine {
    #[inline(always)]
    fn apply<const AFF: bool>(self, z: f64) -> f64 {
        if AFF { self.mu + self.s * z } else { z }
    }
}

/// The vectorisable pass of a block: raw words into `words`, and into `out`
/// each word's candidate (through `a` if `AFF`), which the slow path
/// replaces where it is not in its layer's core; the groups of eight with a
/// rejected word into `rejects` (words past `out` count as accepted).
#[inline(always)]
fn candidates<const AFF: bool>(
    lanes: &mut Lanes,
    t: &Tables,
    words: &mut [u64],
    rejects: &mut Rejects,
    out: &mut [f64],
    a: Affine,
) {
    lanes.fill_words(words);
    for (g, (o, w)) in out.chunks_mut(8).zip(words.chunks(8)).enumerate() {
        let mut m = 0u8;
        for (l, (o, &w)) in o.iter_mut().zip(w).enumerate() {
            let (_, _, z, inside) = candidate(t, w);
            *o = a.apply::<AFF>(z);
            m |= u8::from(!inside) << l;
        }
        if m != 0 {
            rejects.push(g, m);
        }
    }
}

/// [`candidates`] in AVX-512 registers, the same operations in the same
/// order, so the same bits (LLVM does not reliably vectorise the eight
/// xoshiro lanes once the pass is inlined into the kernel); `GATHER`: the
/// table is read by one gather per eight words, else by eight loads. Only
/// the eights with a rejected word store their words.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512DQ.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq")]
unsafe fn candidates_avx512<const AFF: bool, const GATHER: bool>(
    lanes: &mut Lanes,
    t: &Tables,
    words: &mut [u64],
    rejects: &mut Rejects,
    out: &mut [f64],
    a: Affine,
) {
    use std::arch::x86_64::*;
    assert!(words.len() == out.len().div_ceil(8) * 8 && t.entry.len() == N);
    let (mu, sv) = (_mm512_set1_pd(a.mu), _mm512_set1_pd(a.s));
    let st = lanes.s.as_mut_ptr() as *mut __m512i;
    // SAFETY: `lanes.s` is four arrays of eight u64, 64 bytes each; unaligned
    // loads and stores are used throughout.
    let mut s = unsafe { [0, 1, 2, 3].map(|k| _mm512_loadu_si512(st.add(k))) };
    let full = out.len() / 8;
    let (wf, wr) = words.split_at_mut(8 * full);
    let (of, or) = out.split_at_mut(8 * full);
    for (g, (wc, o)) in wf
        .chunks_exact_mut(8)
        .zip(of.chunks_exact_mut(8))
        .enumerate()
    {
        let (w, z, inside) = candidates8::<AFF, GATHER>(&mut s, t, mu, sv);
        // SAFETY: `o` is eight f64.
        unsafe { _mm512_storeu_pd(o.as_mut_ptr(), z) };
        if inside != 0xff {
            // SAFETY: `wc` is eight words.
            unsafe { _mm512_storeu_si512(wc.as_mut_ptr() as *mut __m512i, w) };
            rejects.push(g, !inside);
        }
    }
    if !or.is_empty() {
        let (w, z, inside) = candidates8::<AFF, GATHER>(&mut s, t, mu, sv);
        let m = ((1u16 << or.len()) - 1) as u8;
        // SAFETY: `wr` is eight words; the store writes the first `or.len()` lanes.
        unsafe {
            _mm512_storeu_si512(wr.as_mut_ptr() as *mut __m512i, w);
            _mm512_mask_storeu_pd(or.as_mut_ptr(), m, z);
        }
        if !inside & m != 0 {
            rejects.push(full, !inside & m);
        }
    }
    // SAFETY: as for the loads.
    unsafe {
        for (k, v) in s.into_iter().enumerate() {
            _mm512_storeu_si512(st.add(k), v);
        }
    }
}

/// One xoshiro256++ step of the eight lanes `s` and its words' candidates
/// ([`candidate`]: `q = w >> 12` arithmetic, `z = q·entry` through the
/// affine map if `AFF`, inside when `|q| >> 31` is below the entry's code):
/// the words, the candidates and the mask of those inside. `GATHER`: the
/// entries by one gather, else by eight loads (the same values).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn candidates8<const AFF: bool, const GATHER: bool>(
    s: &mut [std::arch::x86_64::__m512i; 4],
    t: &Tables,
    mu: std::arch::x86_64::__m512d,
    sv: std::arch::x86_64::__m512d,
) -> (std::arch::x86_64::__m512i, std::arch::x86_64::__m512d, u8) {
    use std::arch::x86_64::*;
    let [s0, s1, s2, s3] = s;
    let w = _mm512_add_epi64(_mm512_rol_epi64::<23>(_mm512_add_epi64(*s0, *s3)), *s0);
    let t1 = _mm512_slli_epi64::<17>(*s1);
    *s2 = _mm512_xor_si512(*s2, *s0);
    *s3 = _mm512_xor_si512(*s3, *s1);
    *s1 = _mm512_xor_si512(*s1, *s2);
    *s0 = _mm512_xor_si512(*s0, *s3);
    *s2 = _mm512_xor_si512(*s2, t1);
    *s3 = _mm512_rol_epi64::<45>(*s3);
    let i = _mm512_and_si512(w, _mm512_set1_epi64(LAYER as i64));
    let q = _mm512_srai_epi64::<12>(w);
    let e = if GATHER {
        // SAFETY: every index is `w & LAYER < N`, inside the table.
        unsafe { _mm512_i64gather_pd::<8>(i, t.entry.as_ptr()) }
    } else {
        lookup8(t, i)
    };
    let z = _mm512_mul_pd(_mm512_cvtepi64_pd(q), e);
    let inside = _mm512_cmplt_epu64_mask(
        _mm512_srli_epi64::<31>(_mm512_abs_epi64(q)),
        _mm512_and_si512(_mm512_castpd_si512(e), _mm512_set1_epi64(CODE as i64)),
    );
    let z = if AFF {
        _mm512_add_pd(mu, _mm512_mul_pd(sv, z))
    } else {
        z
    };
    (w, z, inside)
}

/// The table entries at the eight layer indices `i` (each `< N`) by scalar
/// loads: the indices leave the vector through memory, and the entries
/// return by inserts (on AMD Zen 4 twice as fast as `vgatherqpd`).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f,avx512dq")]
fn lookup8(t: &Tables, i: std::arch::x86_64::__m512i) -> std::arch::x86_64::__m512d {
    use std::arch::x86_64::*;
    let mut idx = [0u64; 8];
    // SAFETY: `idx` is eight u64.
    unsafe { _mm512_storeu_si512(idx.as_mut_ptr() as *mut __m512i, i) };
    let e = idx.map(|k| t.entry[k as usize & (N - 1)]);
    _mm512_set_pd(e[7], e[6], e[5], e[4], e[3], e[2], e[1], e[0])
}

/// Fills `out` with standard normal numbers, a pure function of `key`;
/// the same numbers on every instruction set.
pub fn fill(key: u64, out: &mut [f64]) {
    fill_on(detect(), key, out)
}

/// [`fill`] on the code path `isa` (for checking that all agree).
pub fn fill_on(isa: Isa, key: u64, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    match isa.set() {
        // SAFETY: the token `isa` proves that the CPU runs the instruction set.
        InstructionSet::Avx512 => return unsafe { fill_avx512(isa, key, out) },
        // SAFETY: as above.
        InstructionSet::Avx2 => return unsafe { fill_avx2(isa, key, out) },
        InstructionSet::Baseline => {}
    }
    Stream::on(isa, key).fill(out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fill_avx2(isa: Isa, key: u64, out: &mut [f64]) {
    Stream::on(isa, key).fill(out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn fill_avx512(isa: Isa, key: u64, out: &mut [f64]) {
    Stream::on(isa, key).fill(out)
}

/// [`fill`] on the baseline instruction set, for checking that all agree.
pub fn fill_baseline(key: u64, out: &mut [f64]) {
    fill_on(Isa::BASELINE, key, out)
}

/// The path the kernels take on this CPU, chosen once a process:
/// [`Isa::choose`] with the AVX-512 lookup that [`faster_lookup`] measures.
pub fn detect() -> Isa {
    static BEST: OnceLock<Isa> = OnceLock::new();
    *BEST.get_or_init(|| Isa::choose(faster_lookup))
}

/// The faster table lookup of the AVX-512 pass on this CPU (`isa` is an
/// AVX-512 path): both timed over a few blocks, alternately, the best of
/// several rounds each. Both give the same numbers, so a noisy measurement
/// can cost speed, never change a result.
pub fn faster_lookup(isa: Isa) -> Lookup {
    if isa.set() != InstructionSet::Avx512 {
        return isa.lookup();
    }
    let mut buf = [0.0; 8 * BLOCK];
    let mut best = [f64::INFINITY; 2];
    let lookups = [Lookup::Gather, Lookup::Loads];
    for round in 0..7 {
        for (b, &l) in best.iter_mut().zip(&lookups) {
            // SAFETY: `isa` proves AVX-512; the lookup changes no instruction set.
            let variant = unsafe { Isa::new_unchecked(InstructionSet::Avx512, l) };
            let t0 = std::time::Instant::now();
            fill_on(variant, round, &mut buf);
            let dt = t0.elapsed().as_secs_f64();
            std::hint::black_box(&buf);
            // The first round warms the table and the code.
            if round > 0 {
                *b = b.min(dt);
            }
        }
    }
    if best[0] < best[1] {
        Lookup::Gather
    } else {
        Lookup::Loads
    }
}

#[inline(never)]
fn slow_path(t: &Tables, rng: &mut Scalar, w: u64) -> f64 {
    slow(t, rng, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The layers are a ziggurat: equal areas, each covering the curve in
    /// its band, cores under the curve with thresholds hardly below the
    /// ideal ones, a base layer whose core and tail split its area exactly,
    /// and a top that reaches `f(0) = 1` — by the least overshoot the grid
    /// of widths allows (one grid step wider and it would fall short).
    #[test]
    fn tables_are_a_ziggurat() {
        let t = tables();
        let x0 = t.width(0);
        let v = x0 * f(t.r);
        let tail = (std::f64::consts::PI / 2.0).sqrt() * libm::erfc(t.r / std::f64::consts::SQRT_2);
        assert!(((t.r * f(t.r) + tail) / v - 1.0).abs() < 1e-14, "base area");
        assert!((t.r - R0).abs() < 1e-8, "R = {}", t.r);
        let mut lost = 0.0;
        for i in 0..N {
            let (w, thr) = (t.width(i), t.threshold(i));
            let edge = if i == 0 { t.r } else { t.x[i + 1] };
            assert!(
                thr * w <= edge * (1.0 - 1e-7),
                "layer {i}: core past the curve"
            );
            assert!(thr * w >= edge - 3e-6 * w, "layer {i}: core too small");
            lost += edge / w - thr;
            if i >= 1 {
                assert!(w >= t.x[i] && w <= t.x[i] * (1.0 + 1e-9), "layer {i} width");
                // Equal by construction: this bounds the rounding.
                let area = w * (t.y[i + 1] - t.y[i]);
                assert!((area / v - 1.0).abs() < 1e-12, "layer {i} area {area}");
                assert!((t.f[i] - t.y[i]).abs() < 1e-15, "layer {i} on the curve");
                assert!(t.x[i] > t.x[i + 1]);
            }
        }
        assert!(
            lost / (N as f64) < 3e-6,
            "extra rejects {}",
            lost / N as f64
        );
        assert!(
            t.x[N] == 0.0 && t.y[N] >= 1.0 && t.y[N] < 1.0 + 1e-7,
            "top {}",
            t.y[N]
        );
        let wider = f64::from_bits((x0.to_bits() & !CODE) + (1 << 20));
        assert!(Tables::tower(wider).is_none_or(|u| u.y[N] < 1.0));
    }

    /// The wedge pre-tests give the answer of `y < f(z)` itself, on every
    /// layer, for every kind of `z` the slow path can pass them — inside the
    /// core (its threshold is conservative), in the wedge, at the curve
    /// points, in the sliver up to the width — and `y` at the band's ends,
    /// across it, and within a few margins of each bound, where a wrong
    /// bound would show.
    #[test]
    fn wedge_pretest_is_exact() {
        let t = tables();
        let mut k = 5u64;
        let mut next = || open01(splitmix64(&mut k));
        let mut decided = 0usize;
        for i in 1..N {
            let (xa, xb, w) = (t.x[i], t.x[i + 1], t.width(i));
            let thr = t.threshold(i);
            let (lo, hi) = (t.y[i], t.y[i + 1]);
            let mut zs = vec![thr * w, xb, xa, w, 0.5 * (xa + w), w - w * f64::EPSILON];
            zs.extend((0..20).map(|_| thr * w + next() * (w - thr * w)));
            for z in zs {
                let z = if next() < 0.5 { -z } else { z };
                let fz = f(z);
                let mut ys = vec![lo, hi, fz];
                ys.extend((0..4).map(|_| lo + next() * (hi - lo)));
                for b in wedge_bounds(t, i, z) {
                    for m in [-3.0, -1.5, -0.5, 0.5, 1.5, 3.0] {
                        ys.push(b + m * MARGIN);
                    }
                }
                for y in ys.into_iter().filter(|y| (lo..=hi).contains(y)) {
                    let got = wedge_accepts(t, i, z, y);
                    assert_eq!(got, y < fz, "layer {i}, z {z}, y {y}");
                    decided += 1;
                }
            }
        }
        assert!(decided > 100 * N, "{decided} cases");
    }

    /// The slow path's decisions where the vector pass hands over, word by
    /// word on every layer: a candidate rejected only because the core
    /// threshold is conservative (from the first rejected `|q|` to the
    /// curve point) is returned as it is; one in the sliver between the
    /// curve point and the width is never returned; in the base layer, one
    /// short of `R` is returned and one beyond is replaced by a tail number
    /// of its sign.
    #[test]
    fn slow_path_decides_the_hand_over() {
        let t = tables();
        let word = |i: usize, q: i64| ((q as u64) << 12) | i as u64;
        let mut rng = Scalar(state(3));
        for i in 0..N {
            let code = t.code(i) as i64;
            let (w, edge) = (t.width(i), if i == 0 { t.r } else { t.x[i + 1] });
            let last = ((edge / w) * (1u64 << 51) as f64).floor() as i64 - 1;
            // The top layer has no core.
            let conservative = if i + 1 < N {
                vec![code << 31, (code << 31) + 1, last]
            } else {
                vec![]
            };
            for q in conservative {
                for q in [q, -q] {
                    let (j, qq, z, inside) = candidate(t, word(i, q));
                    assert!(
                        j == i && qq == q && !inside && z.abs() < edge,
                        "layer {i}, q {q}"
                    );
                    assert_eq!(
                        slow(t, &mut rng, word(i, q)).to_bits(),
                        z.to_bits(),
                        "layer {i}"
                    );
                }
            }
            let beyond = if i == 0 {
                (1i64 << 51) - 1
            } else {
                // The middle of the sliver, if it holds a representable `u`.
                (0.5 * (t.x[i] / w + 1.0) * (1u64 << 51) as f64) as i64
            };
            for q in [beyond, -beyond] {
                let (_, _, z, _) = candidate(t, word(i, q));
                if i > 0 && z.abs() <= t.x[i] {
                    continue;
                }
                let v = slow(t, &mut rng, word(i, q));
                assert_ne!(v.to_bits(), z.to_bits(), "layer {i}: {z} returned");
                if i == 0 {
                    assert!(v.abs() > t.r && v.signum() == z.signum(), "tail {v}");
                }
            }
        }
    }

    /// Near the layers' edges, where the vector pass hands over to the slow
    /// path, the numbers have the normal's mass: in the strips between each
    /// layer's conservative core threshold and its curve point, in strips
    /// as wide just above (the wedges), and beyond `R` and 5 (the tail
    /// algorithm). The slow path's own share of the strips is too small to
    /// see here (about 1e-3 of them; `slow_path_decides_the_hand_over`
    /// checks it exactly); this checks the tables' edges. 5·10⁷ draws; each
    /// count Binomial, within 5 sd (a correct generator fails one of the
    /// four with probability ≈ 2.3e-6).
    #[test]
    fn mass_at_the_hand_over() {
        let t = tables();
        let phi = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
        // Strips [a, b) on |z| and their exact probability, both signs.
        let below: Vec<(f64, f64)> = (1..N - 1)
            .map(|i| (t.threshold(i) * t.width(i), t.x[i + 1]))
            .collect();
        let above: Vec<(f64, f64)> = below.iter().map(|&(a, b)| (b, 2.0 * b - a)).collect();
        let mass = |s: &[(f64, f64)]| s.iter().map(|&(a, b)| 2.0 * (phi(b) - phi(a))).sum::<f64>();
        // Both kinds of strip, sorted: disjoint, as the layers are far wider.
        let mut strips: Vec<(f64, f64, bool)> = below
            .iter()
            .map(|&(a, b)| (a, b, true))
            .chain(above.iter().map(|&(a, b)| (a, b, false)))
            .collect();
        strips.sort_by(|p, q| p.0.total_cmp(&q.0));
        assert!(strips.windows(2).all(|w| w[0].1 <= w[1].0));
        let n = 50_000_000usize;
        let mut buf = vec![0.0; 8192];
        let (mut nb, mut na, mut nr, mut n5) = (0u64, 0u64, 0u64, 0u64);
        let mut drawn = 0;
        let mut key = 1u64 << 40;
        while drawn < n {
            fill(key, &mut buf);
            key += 1;
            drawn += buf.len();
            for &x in &buf {
                let a = x.abs();
                nr += u64::from(a > t.r);
                n5 += u64::from(a > 5.0);
                let j = strips.partition_point(|s| s.0 <= a);
                if j > 0 && a < strips[j - 1].1 {
                    if strips[j - 1].2 {
                        nb += 1;
                    } else {
                        na += 1;
                    }
                }
            }
        }
        let nf = drawn as f64;
        for (name, k, p) in [
            ("below the edges", nb, mass(&below)),
            ("above the edges", na, mass(&above)),
            ("beyond R", nr, 2.0 * (1.0 - phi(t.r))),
            ("beyond 5", n5, 2.0 * (1.0 - phi(5.0))),
        ] {
            let sd = (nf * p * (1.0 - p)).sqrt();
            let d = (k as f64 - nf * p) / sd;
            assert!(d.abs() < 5.0, "{name}: {k} vs {} ({d:.1} sd)", nf * p);
        }
    }

    #[test]
    fn lanes_are_xoshiro256plusplus() {
        use rand::{Rng, SeedableRng};
        let mut lanes = Lanes::new(77);
        let mut k = 77u64;
        let mut refs: Vec<rand::rngs::Xoshiro256PlusPlus> = (0..8)
            .map(|_| {
                let st = state(splitmix64(&mut k));
                let mut b = [0u8; 32];
                for (i, w) in st.iter().enumerate() {
                    b[8 * i..8 * i + 8].copy_from_slice(&w.to_le_bytes());
                }
                rand::rngs::Xoshiro256PlusPlus::from_seed(b)
            })
            .collect();
        for _ in 0..100 {
            let w = lanes.next_words();
            for l in 0..8 {
                assert_eq!(w[l], refs[l].next_u64());
            }
        }
    }
}
