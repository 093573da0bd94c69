//! The Earth, its rotation rate, the local (North, East, Up) frame and angle units.
//!
//! Everything inside the crate is SI: radians and seconds. Degrees and
//! degrees per hour are converted here, once, at the edge.

use thiserror::Error;

use crate::num::show::Short;

/// WGS-84 rotation rate of the Earth, `U`, in rad/s.
pub const EARTH_RATE_RAD_S: f64 = 7.292_115_0e-5;

/// One degree per hour in rad/s.
pub const DEG_PER_H: f64 = std::f64::consts::PI / 180.0 / 3600.0;

/// One arcsecond in radians.
pub const ARCSEC: f64 = std::f64::consts::PI / 180.0 / 3600.0;

/// The Earth rate in degrees per hour (≈ 15.041 °/h).
pub fn earth_rate_deg_h() -> f64 {
    EARTH_RATE_RAD_S / DEG_PER_H
}

/// Errors of the model's validated constructors.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A latitude outside [−90°, 90°] or not finite.
    #[error("latitude {}° is outside [-90, 90] or not finite", Short(*.0))]
    Latitude(f64),
    /// A non-finite angle.
    #[error("{name} = {} is not a finite angle", Short(*.value))]
    Angle {
        /// Which angle.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A scale factor that is zero or not finite.
    #[error("scale factor {} must be finite and non-zero", Short(*.0))]
    ScaleFactor(f64),
    /// A non-finite quantity that must be finite.
    #[error("{name} = {} must be finite", Short(*.value))]
    NotFinite {
        /// Which quantity.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A standard deviation that is negative or not finite.
    #[error("{name} = {} must be finite and >= 0", Short(*.value))]
    Sigma {
        /// Which quantity.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A believed latitude (true plus the calibration's error) outside [−90°, 90°].
    #[error(
        "calibration.lat_error_deg = {}: the believed latitude {}° is outside [-90, 90]",
        Short(*.error_deg),
        Short(*.believed_deg)
    )]
    BelievedLatitude {
        /// The latitude error.
        error_deg: f64,
        /// True latitude plus that error.
        believed_deg: f64,
    },
    /// A scan with no positions, or a position that is not usable.
    #[error("scan: {0}")]
    Scan(String),
}

/// A geodetic latitude in [−90°, 90°]; positive north.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Latitude {
    deg: f64,
}

impl Latitude {
    /// A latitude from degrees.
    ///
    /// ```
    /// use gyrolat::model::earth::Latitude;
    /// assert!(Latitude::from_deg(45.0).is_ok());
    /// assert!(Latitude::from_deg(90.5).is_err());
    /// assert!(Latitude::from_deg(f64::NAN).is_err());
    /// ```
    pub fn from_deg(deg: f64) -> Result<Self, ModelError> {
        if deg.is_finite() && (-90.0..=90.0).contains(&deg) {
            Ok(Self { deg })
        } else {
            Err(ModelError::Latitude(deg))
        }
    }

    /// The latitude in degrees.
    pub fn deg(self) -> f64 {
        self.deg
    }

    /// The latitude in radians.
    pub fn rad(self) -> f64 {
        self.deg.to_radians()
    }

    /// `(sin φ, cos φ)`, exact at 0° and ±90° so that the poles and the
    /// equator have no spurious horizontal or vertical component.
    pub fn sin_cos(self) -> (f64, f64) {
        sin_cos_deg(self.deg)
    }

    /// True at the geographic poles, where azimuth is undefined.
    pub fn is_pole(self) -> bool {
        self.deg.abs() == 90.0
    }
}

/// The Earth-rate vector `Ω = U·(cos φ, 0, sin φ)` in the local (North, East, Up) frame, rad/s.
pub fn earth_rate_neu(lat: Latitude) -> [f64; 3] {
    let (s, c) = lat.sin_cos();
    [EARTH_RATE_RAD_S * c, 0.0, EARTH_RATE_RAD_S * s]
}

/// `(sin x, cos x)` for `x` in degrees, exact for multiples of 90°.
///
/// Every transcendental function in the model, the estimators and the
/// generators comes from the pure-Rust `libm` crate, not the system library,
/// whose last bits vary with the CPU (glibc picks FMA variants at run time):
/// results must be the same on every machine of a cluster.
///
/// The paper's positions are 90° apart; exact values there keep the
/// dependences (6) `U1 + U3 = U2 + U4 = U5 + U6` free of a 1e-16 leak.
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    if r == 0.0 {
        (0.0, 1.0)
    } else if r == 90.0 {
        (1.0, 0.0)
    } else if r == 180.0 {
        (0.0, -1.0)
    } else if r == 270.0 {
        (-1.0, 0.0)
    } else {
        let x = r.to_radians();
        (libm::sin(x), libm::cos(x))
    }
}

/// An angle difference in radians wrapped to (−π, π].
///
/// ```
/// use gyrolat::model::earth::wrap_pi;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_pi(PI), PI);
/// assert_eq!(wrap_pi(-PI), PI);
/// assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
pub fn wrap_pi(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if x > -PI && x <= PI {
        return x;
    }
    let r = x.rem_euclid(TAU); // [0, 2π)
    if r > PI { r - TAU } else { r }
}

/// An angle in degrees wrapped to (−180°, 180°].
pub fn wrap_180(deg: f64) -> f64 {
    let r = deg.rem_euclid(360.0);
    if r > 180.0 { r - 360.0 } else { r }
}

/// Checks that an angle is finite and returns it.
pub fn finite_angle(name: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::Angle { name, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn earth_rate_is_15_041_deg_per_hour() {
        assert!((earth_rate_deg_h() - 15.041).abs() < 1e-3);
    }

    #[test]
    fn wrap_is_half_open() {
        use std::f64::consts::PI;
        for k in -5..=5 {
            let x = 0.3 + f64::from(k) * 2.0 * PI;
            assert!((wrap_pi(x) - 0.3).abs() < 1e-12, "{k}");
        }
        assert_eq!(wrap_180(180.0), 180.0);
        assert_eq!(wrap_180(-180.0), 180.0);
        assert_eq!(wrap_180(190.0), -170.0);
    }

    #[test]
    fn exact_quadrants() {
        assert_eq!(sin_cos_deg(-90.0), (-1.0, 0.0));
        assert_eq!(sin_cos_deg(450.0), (1.0, 0.0));
        let (s, c) = sin_cos_deg(30.0);
        assert!((s - 0.5).abs() < 1e-15 && (c - 0.75f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn pole_and_equator() {
        let p = Latitude::from_deg(-90.0).unwrap();
        assert!(p.is_pole());
        assert_eq!(earth_rate_neu(p), [0.0, 0.0, -EARTH_RATE_RAD_S]);
        assert!(Latitude::from_deg(-90.000_001).is_err());
    }
}
