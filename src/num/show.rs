//! Numbers in messages: short enough to read on one line.

use std::fmt;

/// A number as a message shows it: as Rust prints it, except that
/// magnitudes beyond 10⁶ or below 10⁻⁶ are in exponent form (`1e300`, not
/// 301 digits).
///
/// ```
/// use gyrolat::num::show::Short;
/// assert_eq!(Short(-1e300).to_string(), "-1e300");
/// assert_eq!(Short(1e-300).to_string(), "1e-300");
/// assert_eq!(Short(45.5).to_string(), "45.5");
/// assert_eq!(Short(-1e6).to_string(), "-1000000");
/// assert_eq!(Short(0.0).to_string(), "0");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && (a > 1e6 || (a != 0.0 && a < 1e-6)) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}
