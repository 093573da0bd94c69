//! Streaming, mergeable statistics of estimation errors.
//!
//! Within a batch, errors are accumulated as power sums of `d = e − shift`
//! with a shift close to the mean (the noise-free error), which keeps the
//! sums well conditioned and lets a hot loop add independent lanes. Batches
//! become central moments ([`Moments`]) and merge with Pébay's formulas in
//! a fixed order, so the result does not depend on how work was split.

use serde::{Deserialize, Serialize};

/// Two-sided 97.5 % standard normal quantile.
pub const Z_975: f64 = 1.959_963_984_540_054;

/// Count, mean and central moment sums `M2 = Σ(x − x̄)²`, `M3`, `M4`, and the largest `|x|`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Moments {
    /// Number of values.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    /// `Σ(x − x̄)²`.
    pub m2: f64,
    /// `Σ(x − x̄)³`.
    pub m3: f64,
    /// `Σ(x − x̄)⁴`.
    pub m4: f64,
    /// Largest `|x|`.
    pub max_abs: f64,
}

/// Power sums of shifted values, the hot-loop accumulator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowerSums {
    /// Number of values.
    pub n: u64,
    /// `Σd`, `Σd²`, `Σd³`, `Σd⁴` for `d = x − shift`.
    pub s: [f64; 4],
    /// Largest `|x|`.
    pub max_abs: f64,
}

impl PowerSums {
    /// Adds one value `x`, already shifted into `d = x − shift`.
    #[inline]
    pub fn push(&mut self, d: f64, x_abs: f64) {
        let d2 = d * d;
        self.n += 1;
        self.s[0] += d;
        self.s[1] += d2;
        self.s[2] += d2 * d;
        self.s[3] += d2 * d2;
        if x_abs > self.max_abs {
            self.max_abs = x_abs;
        }
    }

    /// Central moments of the values, given the shift used.
    pub fn moments(&self, shift: f64) -> Moments {
        if self.n == 0 {
            return Moments::default();
        }
        let n = self.n as f64;
        let [s1, s2, s3, s4] = self.s;
        let md = s1 / n;
        let m2 = (s2 - n * md * md).max(0.0);
        let m3 = s3 - 3.0 * md * s2 + 2.0 * n * md * md * md;
        let m4 = (s4 - 4.0 * md * s3 + 6.0 * md * md * s2 - 3.0 * n * md.powi(4)).max(0.0);
        Moments {
            n: self.n,
            mean: shift + md,
            m2,
            m3,
            m4,
            max_abs: self.max_abs,
        }
    }
}

impl Moments {
    /// Moments of a slice, two-pass (the reference for tests).
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        if n == 0 {
            return Self::default();
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let mut m = Self {
            n: n as u64,
            mean,
            ..Self::default()
        };
        for &x in xs {
            let d = x - mean;
            m.m2 += d * d;
            m.m3 += d * d * d;
            m.m4 += d * d * d * d;
            m.max_abs = m.max_abs.max(x.abs());
        }
        m
    }

    /// Merges `other` into `self` (Pébay 2008, eqs. 2.1–2.3).
    pub fn merge(&mut self, other: &Moments) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        let n = na + nb;
        let delta = other.mean - self.mean;
        let d_n = delta / n;
        let d_n2 = d_n * d_n;
        let m2 = self.m2 + other.m2 + delta * d_n * na * nb;
        let m3 = self.m3
            + other.m3
            + d_n2 * delta * na * nb * (na - nb)
            + 3.0 * d_n * (na * other.m2 - nb * self.m2);
        let m4 = self.m4
            + other.m4
            + d_n2 * d_n * delta * na * nb * (na * na - na * nb + nb * nb)
            + 6.0 * d_n2 * (na * na * other.m2 + nb * nb * self.m2)
            + 4.0 * d_n * (na * other.m3 - nb * self.m3);
        self.mean += d_n * nb;
        self.n += other.n;
        self.m2 = m2;
        self.m3 = m3;
        self.m4 = m4.max(0.0);
        self.max_abs = self.max_abs.max(other.max_abs);
    }

    /// Sample variance (`n − 1`), `None` for fewer than two values.
    pub fn variance(&self) -> Option<f64> {
        (self.n >= 2).then(|| self.m2 / (self.n - 1) as f64)
    }

    /// Sample standard deviation.
    pub fn std(&self) -> Option<f64> {
        self.variance().map(f64::sqrt)
    }

    /// Root mean square of the values, `√(x̄² + M2/n)`.
    pub fn rms(&self) -> Option<f64> {
        (self.n >= 1).then(|| (self.mean * self.mean + self.m2 / self.n as f64).sqrt())
    }

    /// 95 % confidence interval for the RMS, from its standard error.
    ///
    /// # Formula
    /// The mean square `q = x̄² + μ₂` has `Var(x²) = μ₄ − μ₂² + 4x̄μ₃ +
    /// 4x̄²μ₂` per value (central moments `μₖ = Mₖ/n`), so `se(q) =
    /// √(Var/n)` and, by the delta method, `se(rms) = se(q)/(2·rms)`; the
    /// interval is `rms ± z·se` (its lower end at least 0). Fewer than four
    /// values give none; a zero RMS gives `[0, 0]`.
    pub fn rms_ci95(&self) -> Option<(f64, f64)> {
        let r = self.rms()?;
        if self.n < 4 {
            return None;
        }
        if r == 0.0 {
            return Some((0.0, 0.0));
        }
        let n = self.n as f64;
        let (m2, m3, m4) = (self.m2 / n, self.m3 / n, self.m4 / n);
        let mu = self.mean;
        let var = (m4 - m2 * m2 + 4.0 * mu * m3 + 4.0 * mu * mu * m2).max(0.0);
        let se = (var / n).sqrt() / (2.0 * r);
        Some(((r - Z_975 * se).max(0.0), r + Z_975 * se))
    }

    /// Sample kurtosis `n·M4/M2²` (3 for a normal distribution).
    pub fn kurtosis(&self) -> Option<f64> {
        (self.n >= 2 && self.m2 > 0.0).then(|| self.n as f64 * self.m4 / (self.m2 * self.m2))
    }

    /// Standard error of the mean.
    pub fn mean_se(&self) -> Option<f64> {
        self.variance().map(|v| (v / self.n as f64).sqrt())
    }

    /// 95 % confidence interval for the standard deviation, valid for
    /// non-normal errors.
    ///
    /// # Formula
    /// Asymptotically `ln s²` is normal with variance
    /// `(κ − (n − 3)/(n − 1))/n`, `κ` the kurtosis (Bonett 2006, without its
    /// small-sample constant), so `σ ∈ s·exp(±z·se/2)`. For normal errors the
    /// variance is `≈ 2/(n − 1)`, the familiar χ² width. A zero spread gives
    /// the degenerate interval `[0, 0]`; fewer than four values give none.
    pub fn std_ci95(&self) -> Option<(f64, f64)> {
        self.std_ci(Z_975)
    }

    /// The interval of [`Self::std_ci95`] for any standard normal quantile
    /// `z` (two-sided level `1 − 2(1 − Φ(z))`).
    pub fn std_ci(&self, z: f64) -> Option<(f64, f64)> {
        let s = self.std()?;
        if self.n < 4 {
            return None;
        }
        if s == 0.0 {
            return Some((0.0, 0.0));
        }
        let n = self.n as f64;
        let kurt = self.kurtosis()?;
        let var_ln = ((kurt - (n - 3.0) / (n - 1.0)) / n).max(0.0);
        let half = z * var_ln.sqrt() / 2.0;
        Some((s * libm::exp(-half), s * libm::exp(half)))
    }
}

/// `z` with `P(Z > z) = p` for a standard normal `Z`, `0 < p ≤ ½`.
///
/// # Formula
/// The root of `½·erfc(z/√2) = p`, by bisection on `[0, 40]` with the
/// pure-Rust `libm::erfc`, so the same bits come out on every CPU.
///
/// ```
/// use gyrolat::num::stats::{Z_975, normal_upper_quantile};
/// assert!((normal_upper_quantile(0.025) - Z_975).abs() < 1e-12);
/// ```
pub fn normal_upper_quantile(p: f64) -> f64 {
    assert!(p > 0.0 && p <= 0.5, "tail probability {p} outside (0, 1/2]");
    let tail = |z: f64| 0.5 * libm::erfc(z / std::f64::consts::SQRT_2);
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if tail(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The family-wise false-alarm rate of the "first order holds" flags: the
/// chance that a run flags any of its comparisons when first order is right
/// in all of them.
pub const FAMILY_ALPHA: f64 = 0.05;

/// A two-sided test of many Monte Carlo σ's (and means), each against its
/// reference (first order), at a family-wise false-alarm rate: Bonferroni's
/// correction, each comparison at level `alpha/family`.
///
/// A comparison departs when the reference lies outside the Monte Carlo
/// σ's interval at that level ([`Moments::std_ci`], valid for non-normal
/// errors through the sample kurtosis). If every reference is right, the
/// chance that any of the `family` comparisons departs is at most `alpha`
/// (to the normal approximation of `ln s²`), however they are correlated.
///
/// ```
/// use gyrolat::num::stats::FamilyTest;
/// let t = FamilyTest::new(0.05, 200);
/// assert!((t.z - 3.662).abs() < 1e-3); // each at 2.5e-4 two-sided
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FamilyTest {
    /// Family-wise false-alarm rate.
    pub alpha: f64,
    /// Number of comparisons in the family.
    pub family: u64,
    /// Standard normal quantile each comparison uses: `Φ⁻¹(1 − alpha/(2·family))`.
    pub z: f64,
}

impl FamilyTest {
    /// The test of `family` comparisons (at least one) at family-wise rate `alpha`.
    pub fn new(alpha: f64, family: u64) -> Self {
        let family = family.max(1);
        Self {
            alpha,
            family,
            z: normal_upper_quantile(alpha / (2.0 * family as f64)),
        }
    }

    /// Whether the Monte Carlo σ of `m` departs from `reference`; `None`
    /// without an interval (fewer than four values).
    pub fn std_departs(&self, m: &Moments, reference: f64) -> Option<bool> {
        let (lo, hi) = m.std_ci(self.z)?;
        Some(reference < lo || reference > hi)
    }

    /// Whether the Monte Carlo mean of `m` departs from `reference`:
    /// `|mean − reference| > z·SE`, SE the mean's standard error (normal by
    /// the central limit theorem); `None` without one (fewer than two
    /// values). A run that tests means too counts them in `family`.
    ///
    /// ```
    /// use gyrolat::num::stats::{FamilyTest, Moments};
    /// let m = Moments::of(&[0.9, 1.1, 0.9, 1.1]); // mean 1, SE 0.0577
    /// let t = FamilyTest::new(0.05, 1); // z = 1.96
    /// assert_eq!(t.mean_departs(&m, 1.1), Some(false));
    /// assert_eq!(t.mean_departs(&m, 1.2), Some(true));
    /// ```
    pub fn mean_departs(&self, m: &Moments, reference: f64) -> Option<bool> {
        let se = m.mean_se()?;
        Some((m.mean - reference).abs() > self.z * se)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(n: usize, seed: u64) -> Vec<f64> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.3).powi(3) * 7.0 + 2.5
            })
            .collect()
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
    }

    #[test]
    fn merging_batches_equals_one_pass_for_any_split() {
        let xs = lcg(10_007, 3);
        let whole = Moments::of(&xs);
        for split in [1usize, 2, 7, 100, 4096, 10_007] {
            let mut m = Moments::default();
            for chunk in xs.chunks(split) {
                let shift = chunk[0];
                let mut p = PowerSums::default();
                for &x in chunk {
                    p.push(x - shift, x.abs());
                }
                m.merge(&p.moments(shift));
            }
            assert_eq!(m.n, whole.n);
            assert!(close(m.mean, whole.mean, 1e-13), "{split}");
            assert!(close(m.m2, whole.m2, 1e-11), "{split}");
            assert!(close(m.m3, whole.m3, 1e-9), "{split}");
            assert!(close(m.m4, whole.m4, 1e-10), "{split}");
            assert_eq!(m.max_abs, whole.max_abs);
        }
    }

    #[test]
    fn degenerate_cases() {
        let m = Moments::of(&[1.0; 10]);
        assert_eq!(m.std(), Some(0.0));
        assert_eq!(m.std_ci95(), Some((0.0, 0.0)));
        assert_eq!(Moments::of(&[1.0]).std(), None);
        assert_eq!(Moments::default().rms(), None);
    }

    /// The interval's width follows the kurtosis: `ln s²` has variance
    /// `(κ − (n−3)/(n−1))/n`, i.e. `≈ 2/(n−1)` for normal errors (κ = 3, the
    /// χ² width) and ≈ 0 for a two-point distribution (κ = 1).
    #[test]
    fn width_follows_the_kurtosis() {
        let n = 100_000;
        let two_point: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let (lo, hi) = Moments::of(&two_point).std_ci95().unwrap();
        assert!(hi / lo - 1.0 < 1e-3, "{lo} {hi}");
        // A sample with exactly normal moments up to the fourth: ±√3 with
        // probability 1/6 each, 0 with 2/3 (κ = 3).
        let three_point: Vec<f64> = (0..n as u64)
            .map(|i| match i % 6 {
                0 => 3f64.sqrt(),
                1 => -(3f64.sqrt()),
                _ => 0.0,
            })
            .collect();
        let m = Moments::of(&three_point);
        assert!((m.kurtosis().unwrap() - 3.0).abs() < 1e-3);
        let (lo, hi) = m.std_ci95().unwrap();
        let half_ln = (hi / lo).ln() / 2.0;
        let chi2 = Z_975 * (2.0 / (n as f64 - 1.0)).sqrt() / 2.0;
        assert!((half_ln / chi2 - 1.0).abs() < 1e-3, "{half_ln} vs {chi2}");
    }

    /// 10¹⁰ values: merge 10⁶ batches of 10⁴ known values and compare with
    /// exact arithmetic. Values are 0, 1, 2, 3 repeated, so every sum is an
    /// exact integer: mean 1.5, M2/n = 1.25, M4/n = 2.5625, M3 = 0.
    #[test]
    fn ten_billion_values_keep_their_precision() {
        let batch: Vec<f64> = (0..10_000).map(|i| (i % 4) as f64).collect();
        let b = Moments::of(&batch);
        let mut m = Moments::default();
        for _ in 0..1_000_000 {
            m.merge(&b);
        }
        assert_eq!(m.n, 10_000_000_000);
        let n = m.n as f64;
        assert!((m.mean - 1.5).abs() < 1e-12, "{}", m.mean);
        assert!((m.m2 / n - 1.25).abs() < 1e-9, "{}", m.m2 / n);
        assert!((m.m4 / n - 2.5625).abs() < 1e-9, "{}", m.m4 / n);
        assert!((m.m3 / n).abs() < 1e-9);
    }

    #[test]
    fn quantiles_and_family_test() {
        for (p, z) in [
            (0.5, 0.0),
            (0.025, Z_975),
            (0.005, 2.575_829_303_548_901),
            (1e-7, 5.199_337_582_192_817),
        ] {
            assert!((normal_upper_quantile(p) - z).abs() < 1e-12, "{p}");
        }
        // A family of one at 5 % is the 95 % interval.
        let m = Moments::of(&lcg(5000, 9));
        let t = FamilyTest::new(0.05, 1);
        assert!((t.z - Z_975).abs() < 1e-12);
        let (lo, hi) = m.std_ci95().unwrap();
        let s = m.std().unwrap();
        assert_eq!(t.std_departs(&m, s), Some(false));
        assert_eq!(t.std_departs(&m, lo * 0.999), Some(true));
        assert_eq!(t.std_departs(&m, hi * 1.001), Some(true));
        // A larger family widens the interval.
        let (lo2, hi2) = m.std_ci(FamilyTest::new(0.05, 1000).z).unwrap();
        assert!(lo2 < lo && hi2 > hi);
        assert_eq!(
            FamilyTest::new(0.05, 1000).std_departs(&m, lo * 0.999),
            Some(false)
        );
    }
}
