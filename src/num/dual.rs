//! Dual numbers: the number type the estimators and the reading model are
//! generic over, and elementary functions whose value and derivative come
//! from the pure-Rust `libm` crate, so the same bits come out on every CPU.

use num_dual::DualNum;

/// The number type estimators are generic over: `f64` for estimates, a dual
/// number for exact derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// `f(x)` with value and first derivative from the pure-Rust `libm` crate,
/// so the same bits come out on every CPU: `f(x₀) + f'(x₀)·(x − x₀)`, exact
/// for plain numbers and first-order dual numbers (the only kinds used here).
pub fn chain<D: Scalar>(x: D, f: fn(f64) -> f64, df: impl Fn(f64) -> f64) -> D {
    debug_assert!(D::NDERIV <= 1, "first-order dual numbers only");
    let r = x.re();
    let v = D::from(f(r));
    if D::NDERIV == 0 {
        v
    } else {
        v + (x - r) * df(r)
    }
}

/// `arccos x` through [`chain`].
pub fn acos<D: Scalar>(x: D) -> D {
    chain(x, libm::acos, |r| -1.0 / (1.0 - r * r).sqrt())
}

/// `arcsin x` through [`chain`].
pub fn asin<D: Scalar>(x: D) -> D {
    chain(x, libm::asin, |r| 1.0 / (1.0 - r * r).sqrt())
}

/// `arctan x` through [`chain`].
pub fn atan<D: Scalar>(x: D) -> D {
    chain(x, libm::atan, |r| 1.0 / (1.0 + r * r))
}

/// `cos x` through [`chain`].
pub fn cos<D: Scalar>(x: D) -> D {
    chain(x, libm::cos, |r| -libm::sin(r))
}

/// `sin x` through [`chain`].
pub fn sin<D: Scalar>(x: D) -> D {
    chain(x, libm::sin, libm::cos)
}
