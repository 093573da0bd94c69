//! The angular-rate sensor: its true zero offset and scale factor, and what
//! the instrument believes about them (its calibration).

use crate::model::earth::{DEG_PER_H, Latitude, ModelError, finite_angle};

/// A quasi-ideal sensor, eq. (1): `U = U0 + k·(n · Ω)`.
///
/// `U0` is in rad/s (the zero offset expressed as an input rate) and `k` is
/// dimensionless, so readings are in rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    bias_rad_s: f64,
    scale_factor: f64,
}

impl Sensor {
    /// A sensor with zero offset `bias_deg_h` (°/h) and scale factor `k`.
    ///
    /// ```
    /// use gyrolat::model::sensor::Sensor;
    /// let s = Sensor::new(20.0, 1.3).unwrap();
    /// assert_eq!(s.scale_factor(), 1.3);
    /// assert!(Sensor::new(20.0, 0.0).is_err());
    /// assert!(Sensor::new(f64::INFINITY, 1.0).is_err());
    /// ```
    pub fn new(bias_deg_h: f64, scale_factor: f64) -> Result<Self, ModelError> {
        if !bias_deg_h.is_finite() {
            return Err(ModelError::NotFinite {
                name: "bias_deg_h",
                value: bias_deg_h,
            });
        }
        if !scale_factor.is_finite() || scale_factor == 0.0 {
            return Err(ModelError::ScaleFactor(scale_factor));
        }
        Ok(Self {
            bias_rad_s: bias_deg_h * DEG_PER_H,
            scale_factor,
        })
    }

    /// An ideal sensor: no zero offset, unit scale factor.
    pub fn ideal() -> Self {
        Self {
            bias_rad_s: 0.0,
            scale_factor: 1.0,
        }
    }

    /// Zero offset `U0`, rad/s.
    pub fn bias_rad_s(&self) -> f64 {
        self.bias_rad_s
    }

    /// Scale factor `k`.
    pub fn scale_factor(&self) -> f64 {
        self.scale_factor
    }

    /// The output for an input rate `rate_rad_s` along the sensing axis.
    pub fn output(&self, rate_rad_s: f64) -> f64 {
        self.bias_rad_s + self.scale_factor * rate_rad_s
    }
}

/// What the instrument believes: the calibrated zero offset and scale factor
/// that eqs. (2) and (4) subtract and divide by, the latitude that (2)
/// needs, and the azimuth supplied to (8).
///
/// The invariant estimators (5), (7), (9) use only the *sign* of the believed
/// scale factor: the sign of `k` cannot be observed from the readings (see
/// [`crate::estimators`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Believed zero offset, rad/s.
    pub bias_rad_s: f64,
    /// Believed scale factor (finite, non-zero).
    pub scale_factor: f64,
    /// Believed latitude, radians.
    pub lat_rad: f64,
    /// Believed initial azimuth, radians (the "supplied A" of eq. 8).
    pub az_rad: f64,
}

impl Calibration {
    /// A perfect calibration: the believed values equal the truth.
    pub fn perfect(sensor: &Sensor, lat: Latitude, az_deg: f64) -> Self {
        Self {
            bias_rad_s: sensor.bias_rad_s(),
            scale_factor: sensor.scale_factor(),
            lat_rad: lat.rad(),
            az_rad: az_deg.to_radians(),
        }
    }

    /// A calibration off the truth by the given errors (believed − true).
    ///
    /// `scale_factor_error_ppm` is relative: believed `k = k·(1 + ε·1e-6)`.
    pub fn with_errors(
        sensor: &Sensor,
        lat: Latitude,
        az_deg: f64,
        errors: &CalibrationErrors,
    ) -> Result<Self, ModelError> {
        let k = sensor.scale_factor() * (1.0 + errors.scale_factor_ppm * 1e-6);
        if !k.is_finite() || k == 0.0 {
            return Err(ModelError::ScaleFactor(k));
        }
        let bias = sensor.bias_rad_s() + errors.bias_deg_h * DEG_PER_H;
        if !bias.is_finite() {
            return Err(ModelError::NotFinite {
                name: "calibration.bias_error_deg_h",
                value: errors.bias_deg_h,
            });
        }
        Ok(Self {
            bias_rad_s: bias,
            scale_factor: k,
            lat_rad: believed_latitude(lat, errors.lat_deg)?.rad(),
            az_rad: (az_deg + finite_angle("calibration.az_error_deg", errors.az_deg)?)
                .to_radians(),
        })
    }

    /// The sign of the believed scale factor, `±1`.
    pub fn polarity(&self) -> f64 {
        self.scale_factor.signum()
    }
}

/// The latitude the instrument believes: true plus `error_deg`, which must
/// stay in [−90°, 90°].
pub fn believed_latitude(lat: Latitude, error_deg: f64) -> Result<Latitude, ModelError> {
    let deg = lat.deg() + finite_angle("calibration.lat_error_deg", error_deg)?;
    Latitude::from_deg(deg).map_err(|_| ModelError::BelievedLatitude {
        error_deg,
        believed_deg: deg,
    })
}

/// Calibration errors, believed minus true, in the units a study gives them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CalibrationErrors {
    /// Error of the believed zero offset, °/h.
    pub bias_deg_h: f64,
    /// Relative error of the believed scale factor, ppm.
    pub scale_factor_ppm: f64,
    /// Error of the believed latitude, degrees.
    pub lat_deg: f64,
    /// Error of the azimuth supplied to eq. (8), degrees.
    pub az_deg: f64,
}
