//! Dual numbers: the number type the estimators and the reading model are
//! generic over, and elementary functions whose value and derivatives come
//! from the pure-Rust `libm` crate, so the same bits come out on every CPU.

use num_dual::DualNum;

/// The number type estimators are generic over: `f64` for estimates, a dual
/// number for exact derivatives (first order: `Dual64`; second order:
/// `Dual2_64` or `HyperDual64`).
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// `f(x)` with value and derivatives from the pure-Rust `libm` crate, so the
/// same bits come out on every CPU.
///
/// # Formula
/// With `d = x − x₀` the nilpotent part of `x` (`x₀` its real part):
/// `f(x₀) + f′(x₀)·d` for first-order dual numbers, and
/// `f(x₀) + f′(x₀)·d + ½f″(x₀)·d²` for second-order ones (`Dual2_64`,
/// `HyperDual64`). Both are exact: `d² = 0` in the first case and `d³ = 0`
/// in the second. The first-order branch is the only one a first-order
/// dual number takes, so its bits do not depend on `d2f`.
///
/// ```
/// use gyrolat::num::dual::chain;
/// use num_dual::{Dual2_64, Dual64};
/// // sin along x = 0.3 + t: value, first and second derivative.
/// let x = Dual2_64::new(0.3, 1.0, 0.0);
/// let y = chain(x, libm::sin, libm::cos, |r| -libm::sin(r));
/// assert_eq!((y.re, y.v1, y.v2), (libm::sin(0.3), libm::cos(0.3), -libm::sin(0.3)));
/// let z = chain(Dual64::new(0.3, 1.0), libm::sin, libm::cos, |_| f64::NAN);
/// assert_eq!(z.eps, libm::cos(0.3));
/// ```
pub fn chain<D: Scalar>(
    x: D,
    f: fn(f64) -> f64,
    df: impl Fn(f64) -> f64,
    d2f: impl Fn(f64) -> f64,
) -> D {
    debug_assert!(D::NDERIV <= 2, "dual numbers of first or second order only");
    let r = x.re();
    let v = D::from(f(r));
    match D::NDERIV {
        0 => v,
        1 => v + (x - r) * df(r),
        _ => {
            let d = x - r;
            v + d * df(r) + d * d * (0.5 * d2f(r))
        }
    }
}

/// `arccos x` through [`chain`].
pub fn acos<D: Scalar>(x: D) -> D {
    chain(
        x,
        libm::acos,
        |r| -1.0 / (1.0 - r * r).sqrt(),
        |r| -r / ((1.0 - r * r) * (1.0 - r * r).sqrt()),
    )
}

/// `arcsin x` through [`chain`].
pub fn asin<D: Scalar>(x: D) -> D {
    chain(
        x,
        libm::asin,
        |r| 1.0 / (1.0 - r * r).sqrt(),
        |r| r / ((1.0 - r * r) * (1.0 - r * r).sqrt()),
    )
}

/// `arctan x` through [`chain`].
pub fn atan<D: Scalar>(x: D) -> D {
    chain(
        x,
        libm::atan,
        |r| 1.0 / (1.0 + r * r),
        |r| -2.0 * r / ((1.0 + r * r) * (1.0 + r * r)),
    )
}

/// `cos x` through [`chain`].
pub fn cos<D: Scalar>(x: D) -> D {
    chain(x, libm::cos, |r| -libm::sin(r), |r| -libm::cos(r))
}

/// `sin x` through [`chain`].
pub fn sin<D: Scalar>(x: D) -> D {
    chain(x, libm::sin, libm::cos, |r| -libm::sin(r))
}

#[cfg(test)]
mod tests {
    use num_dual::{Dual2_64, Dual64, HyperDual64};

    use super::*;

    /// Each function's derivatives against num-dual's own second-order
    /// arithmetic (std-library functions, so equal to rounding only), and
    /// the hyper-dual cross term against the second-order dual's.
    macro_rules! check {
        ($ours:ident, $theirs:ident) => {
            for x0 in [-0.83, -0.2, 0.0, 0.41, 0.97] {
                let x = Dual2_64::new(x0, 1.7, -0.4);
                let (a, b) = ($ours(x), x.$theirs());
                for (p, q) in [(a.re, b.re), (a.v1, b.v1), (a.v2, b.v2)] {
                    assert!(
                        (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                        "{} at {x0}: {p} vs {q}",
                        stringify!($ours)
                    );
                }
                let second = $ours(Dual2_64::new(x0, 1.0, 0.0)).v2;
                let h = $ours(HyperDual64::new(x0, 1.7, 0.9, 0.0));
                assert_eq!(h.re, a.re);
                assert!(
                    (h.eps1eps2 - 1.7 * 0.9 * second).abs() <= 1e-12 * second.abs().max(1.0),
                    "{} at {x0}",
                    stringify!($ours)
                );
            }
        };
    }

    #[test]
    fn second_derivatives_are_exact() {
        check!(acos, acos);
        check!(asin, asin);
        check!(atan, atan);
        check!(cos, cos);
        check!(sin, sin);
    }

    /// The first-order branch is the first-order chain rule, bit for bit.
    #[test]
    fn first_order_bits_are_unchanged() {
        for x0 in [-0.83f64, 0.0, 0.41] {
            let x = Dual64::new(x0, 2.5);
            let y = acos(x);
            let want = Dual64::from(libm::acos(x0)) + (x - x0) * (-1.0 / (1.0 - x0 * x0).sqrt());
            assert_eq!((y.re, y.eps), (want.re, want.eps));
        }
    }
}
