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

pub use crate::num::gauss_markov::{g1, g2, gm_adev_peak, gm_avar, gm_integral_var};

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
}
