//! One-dimensional solvers, apart from the problems they solve (argmin's
//! golden-section search and bisection): each takes the function and a
//! bracket, and says what it needs of them.

/// The golden ratio's conjugate, `(√5 − 1)/2`.
const R: f64 = 0.618_033_988_749_894_9;

/// The minimum of `f` on `[a, b]` by golden-section search: `iters`
/// iterations, one new evaluation each, shrinking the bracket by `R` each.
/// `f` must be unimodal on the bracket. Returns `(x, f(x))` at the final
/// bracket's best point.
///
/// ```
/// use gyrolat::num::solve::golden_min;
/// let (x, fx) = golden_min(|x| (x - 2.0) * (x - 2.0) + 1.0, 0.0, 5.0, 80);
/// assert!((x - 2.0).abs() < 1e-7 && (fx - 1.0).abs() < 1e-14);
/// ```
pub fn golden_min(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    iters: usize,
) -> (f64, f64) {
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iters {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - R * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + R * (b - a);
            fd = f(d);
        }
    }
    if fc < fd { (c, fc) } else { (d, fd) }
}

/// The point where `above` turns from false to true on `[a, b]`
/// (`above(a)` false, `above(b)` true), by `iters` halvings: the upper end
/// of the final bracket.
///
/// ```
/// use gyrolat::num::solve::bisect;
/// let x = bisect(|x| x * x >= 2.0, 0.0, 2.0, 60);
/// assert!((x - 2f64.sqrt()).abs() < 1e-15);
/// ```
pub fn bisect(mut above: impl FnMut(f64) -> bool, mut a: f64, mut b: f64, iters: usize) -> f64 {
    for _ in 0..iters {
        let m = 0.5 * (a + b);
        if above(m) {
            b = m;
        } else {
            a = m;
        }
    }
    b
}
