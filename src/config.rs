//! Study files (TOML): parsed into one serde struct with unknown keys
//! rejected, validated once, and handed on as validated model types.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::earth::{DEG_PER_H, EARTH_RATE_RAD_S, Latitude};
use crate::estimators::EstimatorId;
use crate::sensor::Sensor;

/// Bad input: the message names the key or value and what is allowed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config {path}: {reason}")]
    Read {
        /// The path given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// TOML syntax, unknown key or wrong type.
    #[error("config {path}: {message}")]
    Parse {
        /// The path given.
        path: String,
        /// The parser's message, with the line.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{key} = {value}: {allowed}")]
    Invalid {
        /// The key, e.g. `sensor.scale_factor`.
        key: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl ConfigError {
    /// An out-of-range value.
    pub fn invalid(
        key: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// The `[sensor]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFile {
    /// True zero offset `U0`, °/h.
    #[serde(default = "default_bias")]
    pub bias_deg_h: f64,
    /// True scale factor `k`, finite and non-zero.
    #[serde(default = "default_k")]
    pub scale_factor: f64,
    /// Standard deviation of one reading, °/h, ≥ 0.
    #[serde(default)]
    pub noise_deg_h: f64,
}

fn default_bias() -> f64 {
    0.0
}
fn default_k() -> f64 {
    1.0
}

impl Default for SensorFile {
    fn default() -> Self {
        Self {
            bias_deg_h: default_bias(),
            scale_factor: default_k(),
            noise_deg_h: 0.0,
        }
    }
}

/// The `[grid]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GridFile {
    /// Latitudes, degrees, each in [−90, 90].
    #[serde(default)]
    pub lat_deg: Vec<f64>,
    /// Initial azimuths, degrees, finite.
    #[serde(default)]
    pub az_deg: Vec<f64>,
}

/// A study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Master seed.
    pub seed: Option<u64>,
    /// Trials per grid cell, ≥ 1.
    pub trials: Option<i64>,
    /// Estimator names.
    pub estimators: Option<Vec<String>>,
    /// The latitude × azimuth grid.
    #[serde(default)]
    pub grid: GridFile,
    /// The sensor.
    #[serde(default)]
    pub sensor: SensorFile,
}

impl StudyFile {
    /// Reads and parses a study file (no validation yet).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses study text; `origin` names it in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: one_line(&e),
        })
    }
}

/// A TOML error on one line: the message and its line number.
fn one_line(e: &toml::de::Error) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(_) => {
            let s = e.to_string();
            // toml's Display starts with "TOML parse error at line L, column C".
            let head = s.lines().next().unwrap_or("").trim();
            let at = head.strip_prefix("TOML parse error ").unwrap_or(head);
            format!("{at}: {msg}")
        }
        None => msg,
    }
}

/// Validated sensor parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// The true sensor.
    pub sensor: Sensor,
    /// σ of one reading, rad/s.
    pub noise_rad_s: f64,
}

impl SensorFile {
    /// Validates the table.
    pub fn validate(&self) -> Result<SensorSpec, ConfigError> {
        if !self.bias_deg_h.is_finite() {
            return Err(ConfigError::invalid(
                "sensor.bias_deg_h",
                self.bias_deg_h,
                "must be finite",
            ));
        }
        if !self.scale_factor.is_finite() || self.scale_factor == 0.0 {
            return Err(ConfigError::invalid(
                "sensor.scale_factor",
                self.scale_factor,
                "must be finite and non-zero",
            ));
        }
        if !(self.noise_deg_h.is_finite() && self.noise_deg_h >= 0.0) {
            return Err(ConfigError::invalid(
                "sensor.noise_deg_h",
                self.noise_deg_h,
                "must be finite and >= 0",
            ));
        }
        let sensor = Sensor::new(self.bias_deg_h, self.scale_factor)
            .map_err(|e| ConfigError::invalid("sensor", &e, "see the message"))?;
        Ok(SensorSpec {
            sensor,
            noise_rad_s: self.noise_deg_h * DEG_PER_H,
        })
    }

    /// The noise that makes `σ_U/(kU)` equal `ratio`, in °/h.
    pub fn noise_for_ratio(ratio: f64, scale_factor: f64) -> f64 {
        ratio * scale_factor.abs() * EARTH_RATE_RAD_S / DEG_PER_H
    }
}

/// Validates a latitude key.
pub fn latitude(key: &str, deg: f64) -> Result<Latitude, ConfigError> {
    Latitude::from_deg(deg)
        .map_err(|_| ConfigError::invalid(key, deg, "must be finite and in [-90, 90]"))
}

/// Validates an azimuth key.
pub fn azimuth(key: &str, deg: f64) -> Result<f64, ConfigError> {
    if deg.is_finite() {
        Ok(deg)
    } else {
        Err(ConfigError::invalid(key, deg, "must be finite"))
    }
}

/// Validates a trial count.
pub fn trials(key: &str, n: i64) -> Result<u64, ConfigError> {
    u64::try_from(n)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| ConfigError::invalid(key, n, "must be an integer >= 1"))
}

/// Validates a list of estimator names; duplicates are removed, order kept.
pub fn estimators(key: &str, names: &[String]) -> Result<Vec<EstimatorId>, ConfigError> {
    if names.is_empty() {
        return Err(ConfigError::invalid(
            key,
            "[]",
            "must name at least one estimator",
        ));
    }
    let mut out = Vec::new();
    for n in names {
        let id = EstimatorId::from_name(n).ok_or_else(|| {
            let known: Vec<_> = EstimatorId::ALL.iter().map(|e| e.name()).collect();
            ConfigError::invalid(
                key,
                format!("{n:?}"),
                format!("unknown estimator; known: {}", known.join(", ")),
            )
        })?;
        if !out.contains(&id) {
            out.push(id);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_syntax_name_the_line() {
        let e = StudyFile::parse("seed = 1\n[sensor]\nbias = 3\n", "c.toml").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("line 3") && m.contains("bias"), "{m}");
        assert!(!m.contains('\n'));
        let e = StudyFile::parse("seed = \n", "c.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn sensor_validation_names_the_key() {
        let f = SensorFile {
            scale_factor: 0.0,
            ..Default::default()
        };
        assert!(
            f.validate()
                .unwrap_err()
                .to_string()
                .starts_with("sensor.scale_factor = 0")
        );
        let f = SensorFile {
            noise_deg_h: -1.0,
            ..Default::default()
        };
        assert!(
            f.validate()
                .unwrap_err()
                .to_string()
                .contains("sensor.noise_deg_h")
        );
        assert!(
            estimators("estimators", &["eq99".into()])
                .unwrap_err()
                .to_string()
                .contains("eq99")
        );
        assert!(trials("trials", 0).is_err());
    }
}
