//! The random bias processes, exactly: covariances of their averages over
//! measurement windows (what a reading is), their Allan variances, and the
//! exact one-step recursions the sample-level mode draws from.
//!
//! Processes, in the units the model works in (rad/s, seconds):
//! - angle random walk: white rate noise of two-sided density `N²`; the
//!   average over `T` seconds has variance `N²/T`;
//! - rate random walk: a Brownian bias `B(t)`, `B(0) = 0` at the start of the
//!   first dwell, `Var B(t) = K²·t`;
//! - bias instability: a stationary first-order Gauss–Markov (Ornstein–
//!   Uhlenbeck) bias `x(t)` of variance `σ²` and correlation time `τc`,
//!   `Cov(x(s), x(t)) = σ²·e^{−|s−t|/τc}`.
//!
//! Every formula is an exact integral of those covariances, so readings
//! (window averages) have their exact joint Gaussian law: nothing depends
//! on an internal sample rate.

/// A measurement window: the sensor dwells from `start_s` for `dwell_s` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// Start, seconds from the start of the first dwell.
    pub start_s: f64,
    /// Length, seconds (> 0).
    pub dwell_s: f64,
}

use serde::Serialize;

impl Window {
    /// End of the window.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.dwell_s
    }
    /// Mid-time: the linear drift's lever arm.
    pub fn mid_s(&self) -> f64 {
        self.start_s + 0.5 * self.dwell_s
    }
}

/// `(1 − e^{−h})/h`, the mean of `e^{−u}` over `u ∈ [0, h]`; 1 at `h = 0`.
pub fn g1(h: f64) -> f64 {
    if h < 1e-300 {
        1.0
    } else {
        -libm::expm1(-h) / h
    }
}

/// `2(h − 1 + e^{−h})/h²`: the variance of a Gauss–Markov average over a
/// window of `h` correlation times, in units of `σ²`; 1 at `h = 0`.
///
/// Summed as its series `2·Σ_{m≥0} (−h)^m/(m+2)!` below `h = 1`, where the
/// closed form cancels.
pub fn g2(h: f64) -> f64 {
    if h < 1.0 {
        let (mut term, mut sum) = (0.5, 0.0);
        for m in 0..40 {
            sum += term;
            term *= -h / (m as f64 + 3.0);
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
        }
        2.0 * sum
    } else {
        2.0 * (h + libm::expm1(-h)) / (h * h)
    }
}

/// Covariance of the averages of a Brownian motion (`K = 1`) over two
/// windows that do not overlap, or one window with itself (s).
///
/// # Formula
/// `Cov = (1/(T_a T_b)) ∫∫ min(s, t)`: for the same window `[a, a + T]`
/// it is `a + T/3`; for `a` wholly before `b` it is `a`'s mid-time.
pub fn rrw_cov(a: Window, b: Window) -> f64 {
    if a == b {
        a.start_s + a.dwell_s / 3.0
    } else if a.end_s() <= b.start_s {
        a.mid_s()
    } else if b.end_s() <= a.start_s {
        b.mid_s()
    } else {
        // Overlapping windows do not occur in a schedule (transitions ≥ 0).
        f64::NAN
    }
}

/// Covariance of the averages of a unit-variance Gauss–Markov process of
/// correlation time `tau_s` over two non-overlapping windows, or one window
/// with itself.
///
/// # Formula
/// Same window: `g2(T/τc)`. `a` before `b`, gap `g = b.start − a.end`:
/// `g1(T_a/τc)·g1(T_b/τc)·e^{−g/τc}`.
pub fn gm_cov(a: Window, b: Window, tau_s: f64) -> f64 {
    if a == b {
        return g2(a.dwell_s / tau_s);
    }
    let (first, second) = if a.start_s <= b.start_s {
        (a, b)
    } else {
        (b, a)
    };
    let gap = second.start_s - first.end_s();
    if gap < 0.0 {
        return f64::NAN;
    }
    g1(first.dwell_s / tau_s) * g1(second.dwell_s / tau_s) * libm::exp(-gap / tau_s)
}

/// Allan variance at averaging time `tau` of a unit-variance Gauss–Markov
/// process of correlation time `tau_c`: `g2(h) − g1(h)²`, `h = τ/τc` (the
/// variance of one average minus the covariance of two adjacent ones).
pub fn gm_avar(tau: f64, tau_c: f64) -> f64 {
    let h = tau / tau_c;
    (g2(h) - g1(h) * g1(h)).max(0.0)
}

/// Where the Allan deviation of a Gauss–Markov process peaks: `(h, ratio)`
/// with `τ = h·τc` and `ratio = σ_A(τ)/σ` (≈ (1.893, 0.6174)).
pub fn gm_adev_peak() -> (f64, f64) {
    // Golden-section search on ln h over [0.1, 10]: the function is unimodal.
    let f = |lh: f64| gm_avar(libm::exp(lh), 1.0);
    let (mut a, mut b) = (libm::log(0.1), libm::log(10.0));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let h = libm::exp(0.5 * (a + b));
    (h, gm_avar(h, 1.0).sqrt())
}

/// `2h − 3 + 4e^{−h} − e^{−2h}`: the variance of the integral of a
/// unit-variance Gauss–Markov process over `h` correlation times, in units
/// of `τc²`. Series `Σ_{n≥3} (−1)^n (4 − 2^n) hⁿ/n!` below `h = 1`.
pub fn gm_integral_var(h: f64) -> f64 {
    if h < 1.0 {
        let mut sum = 0.0;
        let (mut hn, mut fact, mut two_n) = (h * h * h, 6.0, 8.0);
        for n in 3..60 {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            let term = sign * (4.0 - two_n) * hn / fact;
            sum += term;
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
            hn *= h;
            fact *= (n + 1) as f64;
            two_n *= 2.0;
        }
        sum
    } else {
        2.0 * h - 3.0 + 4.0 * libm::exp(-h) - libm::exp(-2.0 * h)
    }
}

/// One exact step of a Gauss–Markov process over `dt`, with its integral:
/// given `x(0) = x0`, returns `(x(dt), ∫₀^dt x)` from two standard normals.
///
/// # Formula
/// With `h = dt/τc`, `ρ = e^{−h}`: `x(dt) = ρ x0 + ξ`,
/// `∫ = τc(1 − ρ) x0 + ζ`; `Var ξ = σ²(1 − ρ²)`,
/// `Var ζ = σ²τc²·gm_integral_var(h)`, `Cov(ξ, ζ) = σ²τc(1 − ρ)²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmStep {
    rho: f64,
    mean_int: f64,
    l11: f64,
    l21: f64,
    l22: f64,
}

impl GmStep {
    /// The step over `dt` for variance `sigma²` and correlation time `tau_s`.
    pub fn new(sigma: f64, tau_s: f64, dt: f64) -> Self {
        let h = dt / tau_s;
        let om = -libm::expm1(-h); // 1 − ρ
        let vx = sigma * sigma * -libm::expm1(-2.0 * h);
        let c = sigma * sigma * tau_s * om * om;
        let vi = sigma * sigma * tau_s * tau_s * gm_integral_var(h);
        let l11 = vx.sqrt();
        let l21 = if l11 > 0.0 { c / l11 } else { 0.0 };
        let l22 = (vi - l21 * l21).max(0.0).sqrt();
        Self {
            rho: 1.0 - om,
            mean_int: tau_s * om,
            l11,
            l21,
            l22,
        }
    }

    /// `(x(dt), ∫ x)` from `x0` and two standard normals.
    pub fn step(&self, x0: f64, z1: f64, z2: f64) -> (f64, f64) {
        (
            self.rho * x0 + self.l11 * z1,
            self.mean_int * x0 + self.l21 * z1 + self.l22 * z2,
        )
    }
}

/// One exact step of a Brownian motion `K·W` over `dt` with its integral:
/// `(B(dt) − B(0), ∫₀^dt (B − B(0)))` from two standard normals
/// (`Var = K²dt`, `K²dt³/3`, covariance `K²dt²/2`).
pub fn rrw_step(k: f64, dt: f64, z1: f64, z2: f64) -> (f64, f64) {
    let s = dt.sqrt();
    (k * s * z1, k * dt * s * (0.5 * z1 + z2 / 12f64.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_closed_forms_agree_where_both_are_accurate() {
        for h in [0.3, 0.7, 0.99, 1.0, 1.01, 2.0] {
            let direct = 2.0 * (h + libm::expm1(-h)) / (h * h);
            assert!((g2(h) - direct).abs() < 1e-14, "{h}");
            let direct = 2.0 * h - 3.0 + 4.0 * libm::exp(-h) - libm::exp(-2.0 * h);
            assert!((gm_integral_var(h) / direct - 1.0).abs() < 1e-12, "{h}");
        }
        // Small-h limits: g2 → 1 − h/3 + h²/12 − h³/60, integral variance → 2h³/3.
        assert!((g2(1e-3) - (1.0 - 1e-3 / 3.0 + 1e-6 / 12.0 - 1e-9 / 60.0)).abs() < 1e-14);
        assert!((gm_integral_var(1e-4) / (2e-12 / 3.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn window_covariances_are_the_integrals_of_the_kernels() {
        // Midpoint-rule double integrals of min(s,t) and e^{−|s−t|/τ}.
        let (a, b) = (
            Window {
                start_s: 2.0,
                dwell_s: 3.0,
            },
            Window {
                start_s: 7.0,
                dwell_s: 1.5,
            },
        );
        let n = 600;
        let avg = |w1: Window, w2: Window, f: &dyn Fn(f64, f64) -> f64| {
            let mut s = 0.0;
            for i in 0..n {
                for j in 0..n {
                    let t1 = w1.start_s + (i as f64 + 0.5) * w1.dwell_s / n as f64;
                    let t2 = w2.start_s + (j as f64 + 0.5) * w2.dwell_s / n as f64;
                    s += f(t1, t2);
                }
            }
            s / (n * n) as f64
        };
        let min = |s: f64, t: f64| s.min(t);
        let tau = 2.5;
        let gm = |s: f64, t: f64| (-(s - t).abs() / tau).exp();
        for (w1, w2) in [(a, a), (a, b), (b, a), (b, b)] {
            assert!((rrw_cov(w1, w2) - avg(w1, w2, &min)).abs() < 1e-4);
            assert!((gm_cov(w1, w2, tau) - avg(w1, w2, &gm)).abs() < 1e-5);
        }
    }

    #[test]
    fn gauss_markov_allan_peak() {
        let (h, r) = gm_adev_peak();
        // Independently: a fine grid over h in Python gives (1.893, 0.617364).
        assert!(
            (h - 1.893).abs() < 2e-3 && (r - 0.617364).abs() < 1e-5,
            "{h} {r}"
        );
    }
}
