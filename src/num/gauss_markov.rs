//! The Gauss–Markov (first-order, exponentially correlated) kernel's
//! integrals: what the model's window covariances and Allan variances of a
//! Gauss–Markov bias are made of, and what the Allan fit's optional
//! Gauss–Markov term and the flicker approximation use.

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
    fn gauss_markov_allan_peak() {
        let (h, r) = gm_adev_peak();
        // Independently: a fine grid over h in Python gives (1.893, 0.617364).
        assert!(
            (h - 1.893).abs() < 2e-3 && (r - 0.617364).abs() < 1e-5,
            "{h} {r}"
        );
    }
}
