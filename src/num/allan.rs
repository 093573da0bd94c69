//! The overlapping Allan variance of a rate record, its confidence
//! intervals, and the IEEE Std 952 / 1554 noise model fitted to it.
//!
//! # The curve
//! From `n` rate samples `y_j` at `τ₀` apart, the angle `θ_k = τ₀·Σ_{j<k} y_j`
//! (`n + 1` phase points); at cluster size `m` (`τ = mτ₀`) the overlapping
//! estimate is `σ²(τ) = Σ_k (θ_{k+2m} − 2θ_{k+m} + θ_k)² / (2τ²(n − 2m + 1))`,
//! for `m` about ten per decade up to `n/2`.
//!
//! # Degrees of freedom
//! `σ̂²·ν/σ² ~ χ²(ν)` with the equivalent degrees of freedom `ν` of the
//! overlapping estimator for the noise that rules at that τ (NIST SP 1065,
//! Table 5; Howe, Allan & Barnes 1981): white angle (phase) noise,
//! white rate (the angle random walk), flicker rate (bias instability) and
//! random-walk rate; a rate ramp takes the random walk's, the smallest.
//! The noise at a τ is the term of the fitted model that is largest there.
//!
//! # The model (IEEE Std 952-1997 Annex C)
//! `σ²(τ) = 3Q²/τ² + N²/τ + (2 ln 2/π)·B² + K²τ/3 + R²τ²/2`
//! (quantisation noise `Q`, angle random walk `N`, bias instability `B` of
//! flicker noise — the floor `σ = 0.664·B` —, rate random walk `K`, rate
//! ramp `R`), optionally plus a Gauss–Markov term `σ_gm²·gm(τ/τc)`.
//! Linear in the squared coefficients, which must be ≥ 0.
//!
//! # The fit
//! Least squares on relative residuals `(model − σ̂²)/model` at the points
//! of the fitted τ range (`τ ≥ τ_min`, `τ ≤ τ_max`, and `ν ≥ 2`), each
//! weighted by `1/(2/ν + ε²)`: `2/ν` is the relative variance of `σ̂²`, and
//! `ε` the model's own relative error, chosen by profile likelihood (the
//! fit at each `ε` of a grid, refined; the residuals' Gaussian likelihood
//! with variances `2/ν + ε²`): a random-effects weight, `ε = 0` for a
//! record the model describes, and where it does not — a sensor's filter at
//! the shortest τ — no decade outweighs the others by its number of samples. The non-negative
//! solution is the best of every subset of terms solved without the
//! constraint; the denominators and the noise types (hence `ν`) are
//! updated from the fit and the fit repeated. A Gauss–Markov term's
//! correlation time is found on a log grid (refined by golden section)
//! that puts its Allan peak, at 1.893·τc, inside the fitted range: outside
//! it the term would be indistinguishable from white or random-walk noise.

use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::num::gauss_markov::gm_avar;

/// One point of an Allan-variance curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AllanPoint {
    /// Averaging time `τ = m·τ₀`, s.
    pub tau_s: f64,
    /// Cluster size `m`.
    pub m: u64,
    /// Overlapping cluster differences in the estimate (`n − 2m + 1`,
    /// summed over the segments of a pooled estimate).
    pub terms: u64,
    /// The overlapping Allan variance, (record unit)².
    pub avar: f64,
}

/// Cluster sizes about ten per decade, `1 ≤ m ≤ n/2` for `n` rate samples
/// (the longest τ has one cluster difference).
pub fn cluster_sizes(n: usize) -> Vec<u64> {
    let mut ms: Vec<u64> = Vec::new();
    let top = n / 2;
    let mut m = 1.0f64;
    while m.round() as usize <= top {
        let mi = m.round() as u64;
        if ms.last() != Some(&mi) {
            ms.push(mi);
        }
        m *= libm::pow(10.0, 0.1);
    }
    if top >= 1 && ms.last() != Some(&(top as u64)) {
        ms.push(top as u64);
    }
    ms
}

/// The overlapping Allan variance of the rate samples `y` at `rate_hz`,
/// at the cluster sizes `ms` (each at most `y.len()/2`).
///
/// ```
/// use gyrolat::num::allan::{cluster_sizes, overlapping};
/// // A ±1 square wave of period 2 samples: every cluster of even size
/// // averages to 0, so σ²(2τ₀) = 0, and σ²(τ₀) = 2 (differences of ±2).
/// let y: Vec<f64> = (0..100).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
/// let c = overlapping(&y, 1.0, &[1, 2]);
/// assert_eq!((c[0].avar, c[1].avar), (2.0, 0.0));
/// assert_eq!(cluster_sizes(100).last(), Some(&50));
/// ```
pub fn overlapping(y: &[f64], rate_hz: f64, ms: &[u64]) -> Vec<AllanPoint> {
    pooled(&[y], rate_hz, ms)
}

/// The overlapping Allan variance pooled over `segments` (each less its
/// own mean): every segment's cluster differences at each `m` summed,
/// divided by their total number. Segments shorter than `2m` add nothing
/// at that `m`; a cluster size no segment reaches is left out.
pub fn pooled(segments: &[&[f64]], rate_hz: f64, ms: &[u64]) -> Vec<AllanPoint> {
    let dt = 1.0 / rate_hz;
    // The angle of each segment, its mean removed first: the record's
    // offset is irrelevant and would otherwise cost digits.
    let thetas: Vec<Vec<f64>> = segments
        .iter()
        .map(|y| {
            let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
            let mut theta = Vec::with_capacity(y.len() + 1);
            let mut acc = 0.0;
            theta.push(0.0);
            for &v in *y {
                acc += (v - mean) * dt;
                theta.push(acc);
            }
            theta
        })
        .collect();
    ms.iter()
        .filter_map(|&m| {
            let m = m as usize;
            let mut s = 0.0;
            let mut terms = 0usize;
            for theta in &thetas {
                let n = theta.len() - 1;
                if m == 0 || 2 * m > n {
                    continue;
                }
                let t = n - 2 * m + 1;
                for k in 0..t {
                    let d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
                    s += d * d;
                }
                terms += t;
            }
            (terms > 0).then(|| {
                let tau = m as f64 * dt;
                AllanPoint {
                    tau_s: tau,
                    m: m as u64,
                    terms: terms as u64,
                    avar: s / (2.0 * tau * tau * terms as f64),
                }
            })
        })
        .collect()
}

/// A term of the IEEE noise model, as the type of noise it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Noise {
    /// Quantisation noise `Q`: white angle noise, `σ² = 3Q²/τ²` (slope −1).
    Quantization,
    /// Angle random walk `N`: white rate noise, `σ² = N²/τ` (slope −½).
    AngleRandomWalk,
    /// Bias instability `B`: flicker rate noise, `σ² = (2 ln 2/π)·B²` (slope 0).
    BiasInstability,
    /// Rate random walk `K`: `σ² = K²τ/3` (slope +½).
    RateRandomWalk,
    /// Rate ramp `R`: `σ² = R²τ²/2` (slope +1).
    RateRamp,
    /// A Gauss–Markov bias `σ_gm`, `τc` (peak σ ≈ 0.6174·σ_gm at τ ≈ 1.893·τc).
    GaussMarkov,
}

impl Noise {
    /// The five IEEE terms, in the order of [`NoiseModel::coef`].
    pub const IEEE: [Noise; 5] = [
        Noise::Quantization,
        Noise::AngleRandomWalk,
        Noise::BiasInstability,
        Noise::RateRandomWalk,
        Noise::RateRamp,
    ];

    /// Its symbol in IEEE Std 952: `Q`, `N`, `B`, `K`, `R`, or `GM`.
    pub fn symbol(self) -> &'static str {
        match self {
            Noise::Quantization => "Q",
            Noise::AngleRandomWalk => "N",
            Noise::BiasInstability => "B",
            Noise::RateRandomWalk => "K",
            Noise::RateRamp => "R",
            Noise::GaussMarkov => "GM",
        }
    }

    /// The slope of `log σ(τ)` against `log τ` (a Gauss–Markov term has none).
    pub fn slope(self) -> Option<f64> {
        match self {
            Noise::Quantization => Some(-1.0),
            Noise::AngleRandomWalk => Some(-0.5),
            Noise::BiasInstability => Some(0.0),
            Noise::RateRandomWalk => Some(0.5),
            Noise::RateRamp => Some(1.0),
            Noise::GaussMarkov => None,
        }
    }

    /// Its Allan variance at `tau` per unit squared coefficient (per unit
    /// `σ_gm²` at correlation time `tau_c` for a Gauss–Markov term).
    pub fn basis(self, tau: f64, tau_c: f64) -> f64 {
        match self {
            Noise::Quantization => 3.0 / (tau * tau),
            Noise::AngleRandomWalk => 1.0 / tau,
            Noise::BiasInstability => 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI,
            Noise::RateRandomWalk => tau / 3.0,
            Noise::RateRamp => 0.5 * tau * tau,
            Noise::GaussMarkov => gm_avar(tau, tau_c),
        }
    }
}

/// The equivalent degrees of freedom of the overlapping Allan variance at
/// cluster size `m` from `n` rate samples (`n + 1` angle points) when
/// `noise` rules there, at least 1.
///
/// # Formula
/// NIST SP 1065 Table 5, `N = n + 1`: white angle `(N+1)(N−2m)/(2(N−m))`;
/// white rate `(3(N−1)/(2m) − 2(N−2)/N)·4m²/(4m²+5)`; flicker rate
/// `2(N−2)/(2.3N−4.9)` at `m = 1`, else `5N²/(4m(N+3m))`; random-walk rate
/// `(N−2)/m·((N−1)² − 3m(N−1) + 4m²)/(N−3)²`, which a rate ramp and a
/// Gauss–Markov term (random-walk-like beyond its correlation time) take too.
///
/// ```
/// use gyrolat::num::allan::{Noise, edf};
/// // White rate noise, 10⁴ samples, m = 10: (1500 − 2.0)·400/405.
/// let v = edf(10_000, 10, Noise::AngleRandomWalk);
/// assert!((v - 1479.5).abs() < 0.05, "{v}");
/// ```
pub fn edf(n: u64, m: u64, noise: Noise) -> f64 {
    let nn = n as f64 + 1.0;
    let m = m.max(1) as f64;
    let v = match noise {
        Noise::Quantization => (nn + 1.0) * (nn - 2.0 * m) / (2.0 * (nn - m)),
        Noise::AngleRandomWalk => {
            (3.0 * (nn - 1.0) / (2.0 * m) - 2.0 * (nn - 2.0) / nn) * (4.0 * m * m)
                / (4.0 * m * m + 5.0)
        }
        Noise::BiasInstability => {
            if m == 1.0 {
                2.0 * (nn - 2.0) / (2.3 * nn - 4.9)
            } else {
                5.0 * nn * nn / (4.0 * m * (nn + 3.0 * m))
            }
        }
        Noise::RateRandomWalk | Noise::RateRamp | Noise::GaussMarkov => {
            (nn - 2.0) / m * ((nn - 1.0).powi(2) - 3.0 * m * (nn - 1.0) + 4.0 * m * m)
                / (nn - 3.0).powi(2)
        }
    };
    if v.is_finite() { v.max(1.0) } else { 1.0 }
}

/// The two-sided interval of an Allan deviation `adev` with `edf` degrees
/// of freedom at confidence `level` (e.g. 0.95): `σ̂·√(ν/χ²_{1−α/2}(ν))` to
/// `σ̂·√(ν/χ²_{α/2}(ν))`.
///
/// ```
/// use gyrolat::num::allan::interval;
/// let (lo, hi) = interval(1.0, 99.0, 0.95);
/// assert!(lo < 1.0 && hi > 1.0 && (hi - lo - 0.28).abs() < 0.01);
/// ```
pub fn interval(adev: f64, edf: f64, level: f64) -> (f64, f64) {
    match ChiSquared::new(edf) {
        Ok(chi) => {
            let a = (1.0 - level) / 2.0;
            let (q_lo, q_hi) = (chi.inverse_cdf(a), chi.inverse_cdf(1.0 - a));
            (adev * (edf / q_hi).sqrt(), adev * (edf / q_lo).sqrt())
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// What to fit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitOptions {
    /// Shortest τ fitted, s (default: the curve's shortest).
    pub tau_min_s: Option<f64>,
    /// Longest τ fitted, s (default: the longest with at least 2 degrees of freedom).
    pub tau_max_s: Option<f64>,
    /// Also fit a Gauss–Markov term.
    pub gauss_markov: bool,
    /// Leave the rate ramp out (the null model a ramp is tested against).
    pub no_ramp: bool,
}

/// Least degrees of freedom a point needs to be fitted.
pub const MIN_FIT_EDF: f64 = 2.0;

/// The IEEE noise model: the five coefficients and an optional
/// Gauss–Markov term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseModel {
    /// `Q, N, B, K, R` ([`Noise::IEEE`] order), ≥ 0, in the record's units
    /// (for a rate in rad/s: rad, rad/√s, rad/s, rad/s/√s, rad/s²).
    pub coef: [f64; 5],
    /// The Gauss–Markov term `(σ_gm, τc)`, if any.
    pub gm: Option<(f64, f64)>,
}

impl NoiseModel {
    /// Its Allan variance at `tau`.
    pub fn avar(&self, tau: f64) -> f64 {
        Noise::IEEE
            .iter()
            .zip(&self.coef)
            .map(|(t, c)| c * c * t.basis(tau, 1.0))
            .sum::<f64>()
            + self.term_avar(Noise::GaussMarkov, tau)
    }

    /// One term's Allan variance at `tau` (its part of [`NoiseModel::avar`]).
    pub fn term_avar(&self, noise: Noise, tau: f64) -> f64 {
        match noise {
            Noise::GaussMarkov => self.gm.map_or(0.0, |(s, tc)| s * s * gm_avar(tau, tc)),
            t => {
                let i = Noise::IEEE.iter().position(|&x| x == t).unwrap_or(0);
                self.coef[i] * self.coef[i] * t.basis(tau, 1.0)
            }
        }
    }

    /// The term that is largest at `tau`.
    pub fn ruling(&self, tau: f64) -> Noise {
        let mut best = (Noise::AngleRandomWalk, -1.0);
        for t in Noise::IEEE
            .into_iter()
            .chain(std::iter::once(Noise::GaussMarkov))
        {
            let v = self.term_avar(t, tau);
            if v > best.1 {
                best = (t, v);
            }
        }
        best.0
    }
}

/// The fitted noise model of a curve, and how it was fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The model.
    pub model: NoiseModel,
    /// Per point of the curve: whether it was fitted.
    pub used: Vec<bool>,
    /// Per point: the noise that rules there in the fitted model.
    pub noise: Vec<Noise>,
    /// Per point: its equivalent degrees of freedom for that noise.
    pub edf: Vec<f64>,
    /// The model's own relative error `ε` (0 where the model describes the
    /// record within the estimates' scatter).
    pub model_error: f64,
    /// The fitted range of τ, s.
    pub tau_range_s: (f64, f64),
}

/// The shortest span of τ, as a ratio, over which a term must be the
/// largest for the curve to show it: at ten points a decade, three
/// neighbouring points; one or two estimates of few degrees of freedom at
/// the curve's end are not a range.
pub const MIN_RULING_SPAN: f64 = 1.5;

impl Fit {
    /// Whether `noise` is the largest term of the model over a run of
    /// fitted points spanning at least [`MIN_RULING_SPAN`] in τ.
    pub fn dominates(&self, curve: &[AllanPoint], noise: Noise) -> bool {
        let mut start: Option<f64> = None;
        for (p, &u) in curve.iter().zip(&self.used) {
            let rules = u
                && self.model.ruling(p.tau_s) == noise
                && self.model.term_avar(noise, p.tau_s) > 0.0;
            match (rules, start) {
                (true, None) => start = Some(p.tau_s),
                (true, Some(t0)) if p.tau_s >= MIN_RULING_SPAN * t0 => return true,
                (false, _) => start = None,
                _ => {}
            }
        }
        false
    }
}

/// Fits the IEEE noise model to `curve` (from `n` rate samples), see the
/// module's documentation; `None` if fewer than two points are in range
/// or no term fits.
pub fn fit(curve: &[AllanPoint], n: u64, opts: &FitOptions) -> Option<Fit> {
    let lo = opts.tau_min_s.unwrap_or(0.0);
    let hi = opts.tau_max_s.unwrap_or(f64::INFINITY);
    let in_range = |p: &AllanPoint| {
        p.avar > 0.0 && p.tau_s >= lo * (1.0 - 1e-12) && p.tau_s <= hi * (1.0 + 1e-12)
    };
    // The points every candidate is judged on: in range, with two degrees
    // of freedom as white rate noise.
    let judged: Vec<usize> = (0..curve.len())
        .filter(|&i| {
            in_range(&curve[i]) && edf(n, curve[i].m, Noise::AngleRandomWalk) >= MIN_FIT_EDF
        })
        .collect();
    // The model error by profile likelihood: the fit at each ε of a grid,
    // the one whose residuals are likeliest (a larger ε explains misfit but
    // costs ln(2/ν + ε²) at every point), refined between its neighbours.
    let loglik = |f: &Fit| -> f64 {
        let e2 = f.model_error * f.model_error;
        -0.5 * judged
            .iter()
            .map(|&i| {
                let m = f.model.avar(curve[i].tau_s).max(1e-300);
                let r = (curve[i].avar - m) / m;
                let v = 2.0 / f.edf[i] + e2;
                r * r / v + v.ln()
            })
            .sum::<f64>()
    };
    let at = |eps: f64| fit_at(curve, n, opts, &in_range, eps).map(|f| (loglik(&f), f));
    // ε = 0 is the likeliest where the likelihood falls as ε grows from 0:
    // `Σ (r² − v)/v² ≤ 0`, residuals no larger than their scatter (a record
    // the model describes). Only otherwise is the grid searched.
    let zero = at(0.0)?;
    let score: f64 = judged
        .iter()
        .map(|&i| {
            let m = zero.1.model.avar(curve[i].tau_s).max(1e-300);
            let r = (curve[i].avar - m) / m;
            let v = 2.0 / zero.1.edf[i];
            (r * r - v) / (v * v)
        })
        .sum();
    if score <= 0.0 {
        return Some(zero.1);
    }
    let grid: Vec<f64> = std::iter::once(0.0)
        .chain((0..=10).map(|k| libm::pow(10.0, -4.0 + 0.4 * f64::from(k))))
        .collect();
    let fits: Vec<Option<(f64, Fit)>> = std::iter::once(Some(zero))
        .chain(grid[1..].iter().map(|&e| at(e)))
        .collect();
    let (best_at, _) = fits
        .iter()
        .enumerate()
        .filter_map(|(i, f)| f.as_ref().map(|f| (i, f.0)))
        .fold((usize::MAX, f64::NEG_INFINITY), |b, x| {
            if x.1 > b.1 { x } else { b }
        });
    if best_at == usize::MAX {
        return None;
    }
    let mut best = fits[best_at].clone()?;
    if best_at > 0 {
        let (a, b) = (
            libm::log(grid[best_at - 1].max(1e-5)),
            libm::log(grid[(best_at + 1).min(grid.len() - 1)]),
        );
        let (l, _) = crate::num::solve::golden_min(
            |l| at(libm::exp(l)).map_or(f64::INFINITY, |f| -f.0),
            a,
            b,
            12,
        );
        if let Some(f) = at(libm::exp(l)).filter(|f| f.0 > best.0) {
            best = f;
        }
    }
    Some(best.1)
}

/// The fit at model error `eps`: four passes, each from the previous
/// one's denominators, noise types, degrees of freedom and points.
fn fit_at(
    curve: &[AllanPoint],
    n: u64,
    opts: &FitOptions,
    in_range: &dyn Fn(&AllanPoint) -> bool,
    eps: f64,
) -> Option<Fit> {
    let eps2 = eps * eps;
    // Start as if white rate noise ruled everywhere.
    let mut noise = vec![Noise::AngleRandomWalk; curve.len()];
    let mut used: Vec<bool> = curve
        .iter()
        .map(|p| in_range(p) && edf(n, p.m, Noise::AngleRandomWalk) >= MIN_FIT_EDF)
        .collect();
    let mut scale: Vec<f64> = curve.iter().map(|p| p.avar).collect();
    let mut best: Option<Fit> = None;
    for _pass in 0..4 {
        let nu: Vec<f64> = curve
            .iter()
            .zip(&noise)
            .map(|(p, &t)| edf(n, p.m, t))
            .collect();
        let rows: Vec<usize> = (0..curve.len()).filter(|&i| used[i]).collect();
        if rows.len() < 2 {
            return best;
        }
        let t0 = curve[rows[0]].tau_s;
        let t1 = curve[*rows.last()?].tau_s;
        // Correlation times whose Allan peak (at 1.893·τc) lies in the
        // fitted range: beyond it a Gauss–Markov term is a rate random walk
        // (slope +½) and below it white noise, and could stand for either.
        let (g0, g1) = (t0 / 1.893, t1 / 1.893);
        let grid: Vec<f64> = if opts.gauss_markov && g1 > g0 {
            (0..=40)
                .map(|k| g0 * libm::pow(g1 / g0, k as f64 / 40.0))
                .collect()
        } else {
            vec![f64::NAN]
        };
        let solve = |tau_c: f64| {
            let k = if tau_c.is_nan() { 5 } else { 6 };
            let basis = |i: usize, tau: f64| {
                if i < 5 {
                    Noise::IEEE[i].basis(tau, 1.0)
                } else {
                    Noise::GaussMarkov.basis(tau, tau_c)
                }
            };
            let off = if opts.no_ramp { 1 << 4 } else { 0 };
            weighted_nnls(
                k,
                off,
                &rows,
                |r, j| basis(j, curve[r].tau_s),
                |r| (curve[r].avar, scale[r], 1.0 / (2.0 / nu[r] + eps2)),
            )
        };
        let mut pass_best: Option<(f64, [f64; 6], f64)> = None;
        let mut best_at = 0;
        for (i, &tau_c) in grid.iter().enumerate() {
            if let Some((sse, c)) = solve(tau_c)
                && pass_best.is_none_or(|b| sse < b.0)
            {
                pass_best = Some((sse, c, tau_c));
                best_at = i;
            }
        }
        // The correlation time between the grid's neighbours of the best,
        // by golden section in ln τc.
        if grid.len() > 1 && pass_best.is_some() {
            let lo = libm::log(grid[best_at.saturating_sub(1)]);
            let hi = libm::log(grid[(best_at + 1).min(grid.len() - 1)]);
            let sse = |l: f64| solve(libm::exp(l)).map_or(f64::INFINITY, |x| x.0);
            let (l, v) = crate::num::solve::golden_min(sse, lo, hi, 40);
            if let Some((s0, c)) =
                solve(libm::exp(l)).filter(|_| pass_best.is_some_and(|b| v < b.0))
            {
                pass_best = Some((s0, c, libm::exp(l)));
            }
        }
        let (_, c, tau_c) = pass_best?;
        let model = NoiseModel {
            coef: std::array::from_fn(|i| c[i].sqrt()),
            gm: (!tau_c.is_nan() && c[5] > 0.0).then(|| (c[5].sqrt(), tau_c)),
        };
        // The next pass: denominators from this fit, each point's noise and
        // degrees of freedom from the term ruling it, the points with at
        // least two of them.
        scale = curve
            .iter()
            .map(|p| model.avar(p.tau_s).max(1e-300))
            .collect();
        noise = curve.iter().map(|p| model.ruling(p.tau_s)).collect();
        used = curve
            .iter()
            .zip(&noise)
            .map(|(p, &t)| in_range(p) && edf(n, p.m, t) >= MIN_FIT_EDF)
            .collect();
        best = Some(Fit {
            model,
            used: used.clone(),
            noise: noise.clone(),
            edf: curve
                .iter()
                .zip(&noise)
                .map(|(p, &t)| edf(n, p.m, t))
                .collect(),
            model_error: eps,
            tau_range_s: (t0, t1),
        });
    }
    best
}

/// Non-negative weighted least squares of `k ≤ 6` coefficients on relative
/// residuals: minimises `Σ_r w_r ((Σ_j c_j f_rj − v_r)/s_r)²` over `c ≥ 0`,
/// where `data(r) = (v_r, s_r, w_r)`; the best of every subset's
/// unconstrained solution that is non-negative, among the subsets without
/// the terms of the bit mask `off`. Returns the sum of squares and the
/// coefficients (zero beyond `k` and outside the chosen subset).
fn weighted_nnls(
    k: usize,
    off: u32,
    rows: &[usize],
    f: impl Fn(usize, usize) -> f64,
    data: impl Fn(usize) -> (f64, f64, f64),
) -> Option<(f64, [f64; 6])> {
    let fs: Vec<[f64; 6]> = rows
        .iter()
        .map(|&r| std::array::from_fn(|j| if j < k { f(r, j) } else { 0.0 }))
        .collect();
    let ds: Vec<(f64, f64, f64)> = rows.iter().map(|&r| data(r)).collect();
    let mut a = [[0.0f64; 6]; 6];
    let mut b = [0.0f64; 6];
    for (fr, &(v, s, w)) in fs.iter().zip(&ds) {
        let w = w / (s * s);
        for i in 0..k {
            b[i] += w * fr[i] * v;
            for j in 0..k {
                a[i][j] += w * fr[i] * fr[j];
            }
        }
    }
    let mut best: Option<(f64, [f64; 6])> = None;
    for mask in (1u32..(1 << k)).filter(|m| m & off == 0) {
        let on: Vec<usize> = (0..k).filter(|i| mask & (1 << i) != 0).collect();
        let n = on.len();
        let am = nalgebra::DMatrix::<f64>::from_fn(n, n, |r, c| a[on[r]][on[c]]);
        let bm = nalgebra::DVector::<f64>::from_fn(n, |r, _| b[on[r]]);
        let Some(x) = am.lu().solve(&bm) else {
            continue;
        };
        if x.iter().any(|c| c.is_nan() || *c < 0.0) {
            continue;
        }
        let mut c = [0.0; 6];
        for (r, &i) in on.iter().enumerate() {
            c[i] = x[r];
        }
        let sse: f64 = fs
            .iter()
            .zip(&ds)
            .map(|(fr, &(v, s, w))| {
                let m: f64 = (0..k).map(|j| c[j] * fr[j]).sum();
                w * ((m - v) / s).powi(2)
            })
            .sum();
        if best.is_none_or(|b| sse < b.0) {
            best = Some((sse, c));
        }
    }
    best
}

/// Gauss–Markov terms whose sum approximates flicker rate noise of
/// coefficient `b` (IEEE's `B`) over `[tau_min, tau_max]`: correlation
/// times three per decade from `τ_min/10` to `10·τ_max`, each of variance
/// `B²·ln(r)/π` (`r = 10^{1/3}` their ratio). The sum's spectrum is
/// `B²/(2πf)` between the outermost correlation times, so its Allan
/// deviation is the flicker floor `0.664·B` to within 5 % over the range
/// (a test holds it), falling off beyond. Returns `(σ, τc)` pairs.
///
/// # Formula
/// A Gauss–Markov term of variance `s²` and correlation time `τ` has the
/// two-sided spectrum `2s²τ/(1 + (2πfτ)²)`; summed over `τ_j = τ₀r^j` with
/// equal `s²` it is `≈ (s²/ln r)∫dτ·2/(1 + (2πfτ)²) = s²/(2f·ln r)`, which is
/// `B²/(2πf)` for `s² = B²·ln r/π`.
pub fn flicker_terms(b: f64, tau_min: f64, tau_max: f64) -> Vec<(f64, f64)> {
    if b == 0.0 || !(tau_min > 0.0 && tau_max >= tau_min) {
        return Vec::new();
    }
    let r = libm::pow(10.0, 1.0 / 3.0);
    let sigma = b * (libm::log(r) / std::f64::consts::PI).sqrt();
    let (t0, t1) = (tau_min / 10.0, tau_max * 10.0);
    let count = (libm::log(t1 / t0) / libm::log(r)).ceil() as usize + 1;
    (0..count)
        .map(|j| (sigma, t0 * libm::pow(r, j as f64)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_matches_tabulated_chi_square_quantiles() {
        // χ²(10): 2.5 % = 3.24697, 97.5 % = 20.48318 (standard tables).
        let (lo, hi) = interval(1.0, 10.0, 0.95);
        assert!((lo - (10.0f64 / 20.48318).sqrt()).abs() < 1e-5, "{lo}");
        assert!((hi - (10.0f64 / 3.24697).sqrt()).abs() < 1e-5, "{hi}");
    }

    /// NIST SP 1065 Table 5 at hand-computed points (N = n + 1 = 1001).
    #[test]
    fn degrees_of_freedom_are_the_tabulated_formulas() {
        let n = 1000;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b;
        // White PM, m = 10: 1002·981/(2·991).
        assert!(close(
            edf(n, 10, Noise::Quantization),
            1002.0 * 981.0 / 1982.0
        ));
        // Flicker FM, m = 10: 5·1001²/(40·1031).
        assert!(close(
            edf(n, 10, Noise::BiasInstability),
            5.0 * 1001.0f64.powi(2) / (40.0 * 1031.0)
        ));
        // RW FM, m = 100: 999/100·(1000² − 300·1000 + 40000)/998².
        let rw = 999.0 / 100.0 * (1e6 - 3e5 + 4e4) / 998.0f64.powi(2);
        assert!(close(edf(n, 100, Noise::RateRandomWalk), rw));
        // The random-walk estimate at the longest τ has fewer than 2.
        assert!(edf(n, 500, Noise::RateRandomWalk) < 2.0);
    }

    /// An exact model curve is fitted back exactly, each term with or
    /// without the others, with and without a Gauss–Markov term.
    #[test]
    fn an_exact_curve_is_fitted_back() {
        let n = 10_000_000u64;
        for coef in [
            [1e-6, 3e-5, 2e-6, 4e-8, 1e-10],
            [0.0, 3e-5, 0.0, 4e-8, 0.0],
            [2e-6, 0.0, 5e-6, 0.0, 3e-11],
        ] {
            let truth = NoiseModel { coef, gm: None };
            let curve: Vec<AllanPoint> = cluster_sizes(n as usize)
                .into_iter()
                .map(|m| {
                    let tau = m as f64 * 0.01;
                    AllanPoint {
                        tau_s: tau,
                        m,
                        terms: n - 2 * m + 1,
                        avar: truth.avar(tau),
                    }
                })
                .collect();
            let f = fit(&curve, n, &FitOptions::default()).unwrap();
            for (i, (&got, &want)) in f.model.coef.iter().zip(&coef).enumerate() {
                if want > 0.0 {
                    assert!(
                        (got / want - 1.0).abs() <= 1e-6,
                        "{coef:?}: term {i}: {got} vs {want}"
                    );
                } else {
                    // A term that is not there adds nothing the curve shows.
                    let worst = curve
                        .iter()
                        .map(|p| f.model.term_avar(Noise::IEEE[i], p.tau_s) / p.avar)
                        .fold(0.0, f64::max);
                    assert!(
                        worst < 1e-9,
                        "{coef:?}: term {i}: {got} adds {worst} of the curve"
                    );
                }
            }
            assert_eq!(f.model_error, 0.0);
            // The longest τ fitted has at least two degrees of freedom.
            let last = f.used.iter().rposition(|&u| u).unwrap();
            assert!(f.edf[last] >= 2.0 && last < curve.len() - 1);
        }
    }

    #[test]
    fn the_flicker_approximation_is_flat_over_its_range() {
        let b = 0.3;
        let terms = flicker_terms(b, 1.0, 1e4);
        for k in 0..=40 {
            let tau = libm::pow(10.0, k as f64 / 10.0);
            let v: f64 = terms.iter().map(|&(s, tc)| s * s * gm_avar(tau, tc)).sum();
            let floor = 0.664 * b;
            assert!(
                (v.sqrt() / floor - 1.0).abs() < 0.05,
                "τ = {tau}: {} vs {floor}",
                v.sqrt()
            );
        }
    }

    #[test]
    fn pooled_segments_add_their_differences() {
        let a: Vec<f64> = (0..40).map(|i| ((i * 7) % 11) as f64).collect();
        let b: Vec<f64> = (0..25).map(|i| ((i * 5) % 7) as f64 - 3.0).collect();
        let both = pooled(&[&a, &b], 2.0, &[1, 3, 15]);
        let (ca, cb) = (
            overlapping(&a, 2.0, &[1, 3, 15]),
            overlapping(&b, 2.0, &[1, 3, 15]),
        );
        for (i, p) in both.iter().enumerate() {
            let sum = ca[i].avar * ca[i].terms as f64
                + cb.get(i)
                    .filter(|q| q.m == p.m)
                    .map_or(0.0, |q| q.avar * q.terms as f64);
            assert!(
                (p.avar * p.terms as f64 - sum).abs() < 1e-9 * sum,
                "m = {}",
                p.m
            );
        }
        // m = 15 fits segment a (40 samples) only.
        assert_eq!(both[2].terms, 40 - 30 + 1);
    }
}
