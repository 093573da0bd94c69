//! Study files (TOML): parsed into one serde struct with unknown keys
//! rejected, validated once into a [`Study`] of model types.
//!
//! Every numeric sensor, calibration and scan parameter takes a single
//! value, a list, or a range `{ from, to, step }` / `{ from, to, count }`;
//! the study is the Cartesian product of them all with the latitude and
//! azimuth grid.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::engine::ReadingModel;
use crate::estimators::{Estimator, EstimatorId};
use crate::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S, Latitude};
use crate::model::imperfections::{ErrorSpec, ScanErrors, Schedule, SensorErrors, presets};
use crate::model::instrument::Instrument;
use crate::model::scan::{PaperPosition, Position, Scan};
use crate::model::sensor::{Calibration, CalibrationErrors, Sensor};

/// Most cells a study may have.
pub const MAX_CELLS: u64 = 1_000_000;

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

/// A range of values: `step` or `count`, both ends included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub from: f64,
    /// Last value (included when the steps reach it).
    pub to: f64,
    /// Spacing, > 0.
    pub step: Option<f64>,
    /// Number of evenly spaced values, ≥ 1.
    pub count: Option<i64>,
}

/// A parameter's values as written: one, a list, or a range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number, a list of numbers, or a table { from, to, step } or { from, to, count }"
)]
pub enum Values {
    /// One value.
    One(f64),
    /// Several values.
    List(Vec<f64>),
    /// A range.
    Range(RangeSpec),
}

/// Most values one range may expand to.
const MAX_RANGE: f64 = 1e6;

impl Values {
    /// The values, in order; at least one, all finite.
    pub fn expand(&self, key: &str) -> Result<Vec<f64>, ConfigError> {
        let v = match self {
            Values::One(x) => vec![*x],
            Values::List(v) => v.clone(),
            Values::Range(r) => {
                if !(r.from.is_finite() && r.to.is_finite()) || r.to < r.from {
                    return Err(ConfigError::invalid(
                        key,
                        format!("{{ from = {}, to = {} }}", r.from, r.to),
                        "a range needs finite from <= to",
                    ));
                }
                match (r.step, r.count) {
                    (Some(step), None) => {
                        if !(step.is_finite() && step > 0.0) || (r.to - r.from) / step > MAX_RANGE {
                            return Err(ConfigError::invalid(
                                format!("{key}.step"),
                                step,
                                "must be > 0 and give at most 1e6 values",
                            ));
                        }
                        let n =
                            ((r.to - r.from) / step * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
                        (0..n)
                            .map(|i| (r.from + step * i as f64).min(r.to))
                            .collect()
                    }
                    (None, Some(count)) => {
                        if !(1..=MAX_RANGE as i64).contains(&count) {
                            return Err(ConfigError::invalid(
                                format!("{key}.count"),
                                count,
                                "must be in 1..=1000000",
                            ));
                        }
                        if count == 1 {
                            vec![r.from]
                        } else {
                            (0..count)
                                .map(|i| {
                                    if i == count - 1 {
                                        r.to
                                    } else {
                                        (r.from + (r.to - r.from) * i as f64 / (count - 1) as f64)
                                            .min(r.to)
                                    }
                                })
                                .collect()
                        }
                    }
                    _ => {
                        return Err(ConfigError::invalid(
                            key,
                            "range",
                            "give exactly one of step or count",
                        ));
                    }
                }
            }
        };
        if v.is_empty() {
            return Err(ConfigError::invalid(key, "[]", "needs at least one value"));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(ConfigError::invalid(key, x, "must be finite"));
        }
        Ok(v)
    }
}

impl From<f64> for Values {
    fn from(x: f64) -> Self {
        Values::One(x)
    }
}

/// The `[sensor]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFile {
    /// True zero offset `U0`, °/h.
    #[serde(default = "zero")]
    pub bias_deg_h: Values,
    /// True scale factor `k`, finite and non-zero.
    #[serde(default = "one")]
    pub scale_factor: Values,
    /// Standard deviation of one reading, °/h, ≥ 0.
    #[serde(default = "zero")]
    pub noise_deg_h: Values,
    /// A sensor grade whose error budget fills the error keys not given
    /// (see `gyrolat presets`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Angle random walk, °/√h, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arw_deg_rt_h: Option<Values>,
    /// σ of the turn-on bias, °/h, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_on_bias_deg_h: Option<Values>,
    /// Linear drift, °/h per hour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_deg_h_per_h: Option<Values>,
    /// Rate random walk, °/h/√h, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rrw_deg_h_rt_h: Option<Values>,
    /// Bias instability (Allan-deviation floor), °/h, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_deg_h: Option<Values>,
    /// Its correlation time, s, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_time_s: Option<Values>,
    /// Scale-factor asymmetry, ppm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sf_asymmetry_ppm: Option<Values>,
    /// Scale-factor non-linearity, ppm at one Earth rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sf_nonlinearity_ppm: Option<Values>,
    /// σ of the scale factor's random part per run, ppm, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sf_random_ppm: Option<Values>,
    /// g-sensitivity, °/h per g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_sensitivity_deg_h_g: Option<Values>,
    /// Angle quantum of the output, arcsec, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantization_arcsec: Option<Values>,
}

fn zero() -> Values {
    Values::One(0.0)
}
fn one() -> Values {
    Values::One(1.0)
}

impl Default for SensorFile {
    fn default() -> Self {
        Self {
            bias_deg_h: zero(),
            scale_factor: one(),
            noise_deg_h: zero(),
            preset: None,
            arw_deg_rt_h: None,
            turn_on_bias_deg_h: None,
            drift_deg_h_per_h: None,
            rrw_deg_h_rt_h: None,
            bias_instability_deg_h: None,
            correlation_time_s: None,
            sf_asymmetry_ppm: None,
            sf_nonlinearity_ppm: None,
            sf_random_ppm: None,
            g_sensitivity_deg_h_g: None,
            quantization_arcsec: None,
        }
    }
}

/// The `[calibration]` table: believed minus true.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// Error of the believed zero offset (eqs. 2, 4), °/h.
    #[serde(default = "zero")]
    pub bias_error_deg_h: Values,
    /// Relative error of the believed scale factor (eqs. 2, 4), ppm.
    #[serde(default = "zero")]
    pub scale_factor_error_ppm: Values,
    /// Error of the believed latitude (eq. 2), degrees.
    #[serde(default = "zero")]
    pub lat_error_deg: Values,
    /// Error of the azimuth supplied to eq. (8), degrees.
    #[serde(default = "zero")]
    pub az_error_deg: Values,
}

impl Default for CalibrationFile {
    fn default() -> Self {
        Self {
            bias_error_deg_h: zero(),
            scale_factor_error_ppm: zero(),
            lat_error_deg: zero(),
            az_error_deg: zero(),
        }
    }
}

/// Which scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ScanKind {
    /// The paper's six positions 1..6.
    #[default]
    Paper,
    /// Positions 1, 3, 4, 5: what (7) and (9) need.
    Paper4,
    /// `ring_positions` horizontal positions, plus up and down if `vertical`.
    Ring,
    /// The `positions` list.
    Custom,
}

/// The `[scan]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ScanFile {
    /// Which scan.
    #[serde(default)]
    pub kind: ScanKind,
    /// For `ring`: horizontal positions, an integer ≥ 3.
    pub ring_positions: Option<Values>,
    /// For `ring`: add up and down (default true).
    pub vertical: Option<bool>,
    /// For `custom`: `[azimuth offset, elevation]` pairs in degrees.
    pub positions: Option<Vec<[f64; 2]>>,
    /// Systematic indexing error, arcsec per 90° of table turn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indexing_error_arcsec: Option<Values>,
    /// σ of each position's random indexing error, arcsec, ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indexing_noise_arcsec: Option<Values>,
    /// Levelling error towards North, arcsec.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_north_arcsec: Option<Values>,
    /// Levelling error towards East, arcsec.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_east_arcsec: Option<Values>,
    /// Elevation error of the up position(s), arcsec.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_up_error_arcsec: Option<Values>,
    /// Elevation error of the down position(s), arcsec.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_down_error_arcsec: Option<Values>,
}

/// The `[schedule]` table: the scan's time line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ScheduleFile {
    /// Dwell at each position, s, > 0 (default 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell_s: Option<Values>,
    /// Per-position multipliers of `dwell_s`, one per scan position, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell_factors: Option<Vec<f64>>,
    /// Transition between consecutive positions, s, ≥ 0 (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition_s: Option<Values>,
    /// The order positions are visited in: scan position numbers 1..=n
    /// (the paper's numbers for the paper scan), each once (default 1..=n).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<Vec<i64>>,
}

/// Default dwell per position, s.
pub const DEFAULT_DWELL_S: f64 = 60.0;
/// Default transition between positions, s.
pub const DEFAULT_TRANSITION_S: f64 = 10.0;

/// The `[grid]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridFile {
    /// Latitudes, degrees, each in [−90, 90].
    pub lat_deg: Values,
    /// Initial azimuths, degrees, finite (taken mod 360).
    pub az_deg: Values,
}

/// The `[output]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Write SVG plots (default true).
    pub plots: Option<bool>,
}

/// A study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Master seed (default 42).
    pub seed: Option<u64>,
    /// Trials per grid cell, ≥ 1 (default 100000).
    pub trials: Option<i64>,
    /// Estimator names (default eq7, eq9).
    pub estimators: Option<Vec<String>>,
    /// The latitude × azimuth grid (required by `sweep`).
    pub grid: Option<GridFile>,
    /// The sensor.
    #[serde(default)]
    pub sensor: SensorFile,
    /// What the instrument believes.
    #[serde(default)]
    pub calibration: CalibrationFile,
    /// The scan.
    #[serde(default)]
    pub scan: ScanFile,
    /// The scan's time line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<ScheduleFile>,
    /// Output options.
    #[serde(default)]
    pub output: OutputFile,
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
            message: one_line(&e, text),
        })
    }

    /// A stable 64-bit hash (FNV-1a) of the parsed configuration, to tell
    /// whether shards come from the same study.
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(self).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// A TOML error on one line: where, the source line (which names the
/// key), and what is wrong.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let s = e.to_string();
            let head = s.lines().next().unwrap_or("").trim();
            let at = head.strip_prefix("TOML parse error ").unwrap_or(head);
            let start = span.start.min(text.len());
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let line = text[line_start..].lines().next().unwrap_or("").trim();
            let line: String = line.chars().take(80).collect();
            if line.is_empty() {
                format!("{at}: {msg}")
            } else {
                format!("{at} ({line}): {msg}")
            }
        }
        None => msg,
    }
}

/// Validated sensor parameters of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// The true sensor.
    pub sensor: Sensor,
    /// σ of one reading, rad/s.
    pub noise_rad_s: f64,
    /// Errors beyond white noise.
    pub errors: SensorErrors,
}

/// The noise that makes `σ_U/(kU)` equal `ratio`, in °/h.
pub fn noise_for_ratio(ratio: f64, scale_factor: f64) -> f64 {
    ratio * scale_factor.abs() * EARTH_RATE_RAD_S / DEG_PER_H
}

/// The numeric parameters a study can sweep, in cell-index order.
pub const PARAMS: [&str; 27] = [
    "sensor.bias_deg_h",
    "sensor.scale_factor",
    "sensor.noise_deg_h",
    "calibration.bias_error_deg_h",
    "calibration.scale_factor_error_ppm",
    "calibration.lat_error_deg",
    "calibration.az_error_deg",
    "scan.ring_positions",
    "sensor.arw_deg_rt_h",
    "sensor.turn_on_bias_deg_h",
    "sensor.drift_deg_h_per_h",
    "sensor.rrw_deg_h_rt_h",
    "sensor.bias_instability_deg_h",
    "sensor.correlation_time_s",
    "sensor.sf_asymmetry_ppm",
    "sensor.sf_nonlinearity_ppm",
    "sensor.sf_random_ppm",
    "sensor.g_sensitivity_deg_h_g",
    "sensor.quantization_arcsec",
    "scan.indexing_error_arcsec",
    "scan.indexing_noise_arcsec",
    "scan.tilt_north_arcsec",
    "scan.tilt_east_arcsec",
    "scan.vertical_up_error_arcsec",
    "scan.vertical_down_error_arcsec",
    "schedule.dwell_s",
    "schedule.transition_s",
];

fn check_param(key: &str, x: f64) -> Result<(), ConfigError> {
    let bad = |allowed: &str| Err(ConfigError::invalid(key, x, allowed));
    match key {
        "sensor.scale_factor" if x == 0.0 => bad("must be finite and non-zero"),
        "sensor.noise_deg_h"
        | "sensor.arw_deg_rt_h"
        | "sensor.turn_on_bias_deg_h"
        | "sensor.rrw_deg_h_rt_h"
        | "sensor.bias_instability_deg_h"
        | "sensor.correlation_time_s"
        | "sensor.sf_random_ppm"
        | "sensor.quantization_arcsec"
        | "scan.indexing_noise_arcsec"
        | "schedule.transition_s"
            if x < 0.0 =>
        {
            bad("must be finite and >= 0")
        }
        "schedule.dwell_s" if x <= 0.0 => bad("must be finite and > 0"),
        "calibration.scale_factor_error_ppm" if x <= -1e6 => {
            bad("must be > -1000000 (a believed k of the true sign)")
        }
        "scan.ring_positions" if x.fract() != 0.0 || !(3.0..=3600.0).contains(&x) => {
            bad("must be an integer in 3..=3600")
        }
        _ => Ok(()),
    }
}

/// One numeric parameter and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Its key, one of [`PARAMS`].
    pub key: &'static str,
    /// Its values (at least one).
    pub values: Vec<f64>,
}

/// Where one cell sits in the study.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPoint {
    /// Cell index.
    pub index: u64,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// The value of every parameter, in [`PARAMS`] order.
    pub values: Vec<f64>,
}

/// A validated study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The file it came from (for manifests).
    pub file: StudyFile,
    /// Master seed.
    pub seed: u64,
    /// Trials per cell.
    pub trials: u64,
    /// Estimators, without duplicates.
    pub estimators: Vec<EstimatorId>,
    /// Latitudes, degrees.
    pub lat_deg: Vec<f64>,
    /// Azimuths, degrees.
    pub az_deg: Vec<f64>,
    /// Every numeric parameter, in [`PARAMS`] order.
    pub params: Vec<Param>,
    /// Write plots.
    pub plots: bool,
}

impl Study {
    /// Validates a study file; `need_grid` is false for `point`, which brings its own location.
    pub fn new(file: StudyFile, need_grid: bool) -> Result<Self, ConfigError> {
        let seed = file.seed.unwrap_or(42);
        let trials = trials("trials", file.trials.unwrap_or(100_000))?;
        let names = file
            .estimators
            .clone()
            .unwrap_or_else(|| vec!["eq7".into(), "eq9".into()]);
        let estimators = estimators("estimators", &names)?;
        let (lat_deg, az_deg) = match (&file.grid, need_grid) {
            (Some(g), _) => {
                let lat = g.lat_deg.expand("grid.lat_deg")?;
                for &l in &lat {
                    latitude("grid.lat_deg", l)?;
                }
                (lat, g.az_deg.expand("grid.az_deg")?)
            }
            (None, true) => {
                return Err(ConfigError::invalid(
                    "grid",
                    "missing",
                    "a study needs [grid] with lat_deg and az_deg",
                ));
            }
            (None, false) => (vec![0.0], vec![0.0]),
        };
        let s = &file.sensor;
        let c = &file.calibration;
        let ring = match (file.scan.kind, &file.scan.ring_positions) {
            (ScanKind::Ring, Some(v)) => v.clone(),
            (ScanKind::Ring, None) => Values::One(8.0),
            (_, Some(_)) => {
                return Err(ConfigError::invalid(
                    "scan.ring_positions",
                    "given",
                    "only for scan.kind = \"ring\"",
                ));
            }
            (_, None) => Values::One(0.0),
        };
        let preset = match &s.preset {
            None => None,
            Some(name) => Some(presets::preset(name).ok_or_else(|| {
                let known: Vec<_> = presets::PRESETS.iter().map(|p| p.name).collect();
                ConfigError::invalid(
                    "sensor.preset",
                    format!("{name:?}"),
                    format!("unknown preset; known: {}", known.join(", ")),
                )
            })?),
        };
        let pe = preset.map(|p| p.errors).unwrap_or_default();
        let or = |v: &Option<Values>, d: f64| v.clone().unwrap_or(Values::One(d));
        let g = &file.scan;
        let sched = file.schedule.clone().unwrap_or_default();
        let sources = [
            s.bias_deg_h.clone(),
            s.scale_factor.clone(),
            s.noise_deg_h.clone(),
            c.bias_error_deg_h.clone(),
            c.scale_factor_error_ppm.clone(),
            c.lat_error_deg.clone(),
            c.az_error_deg.clone(),
            ring,
            or(&s.arw_deg_rt_h, pe.arw_deg_rt_h),
            or(&s.turn_on_bias_deg_h, pe.turn_on_bias_deg_h),
            or(&s.drift_deg_h_per_h, pe.drift_deg_h_per_h),
            or(&s.rrw_deg_h_rt_h, pe.rrw_deg_h_rt_h),
            or(&s.bias_instability_deg_h, pe.bias_instability_deg_h),
            or(&s.correlation_time_s, pe.correlation_time_s),
            or(&s.sf_asymmetry_ppm, pe.sf_asymmetry_ppm),
            or(&s.sf_nonlinearity_ppm, pe.sf_nonlinearity_ppm),
            or(&s.sf_random_ppm, pe.sf_random_ppm),
            or(&s.g_sensitivity_deg_h_g, pe.g_sensitivity_deg_h_g),
            or(&s.quantization_arcsec, pe.quantization_arcsec),
            or(&g.indexing_error_arcsec, 0.0),
            or(&g.indexing_noise_arcsec, 0.0),
            or(&g.tilt_north_arcsec, 0.0),
            or(&g.tilt_east_arcsec, 0.0),
            or(&g.vertical_up_error_arcsec, 0.0),
            or(&g.vertical_down_error_arcsec, 0.0),
            or(&sched.dwell_s, DEFAULT_DWELL_S),
            or(&sched.transition_s, DEFAULT_TRANSITION_S),
        ];
        let mut params = Vec::new();
        for (key, v) in PARAMS.iter().zip(&sources) {
            let values = v.expand(key)?;
            if !(*key == "scan.ring_positions" && file.scan.kind != ScanKind::Ring) {
                for &x in &values {
                    check_param(key, x)?;
                }
            }
            params.push(Param { key, values });
        }
        match (file.scan.kind, &file.scan.positions) {
            (ScanKind::Custom, None) => {
                return Err(ConfigError::invalid(
                    "scan.positions",
                    "missing",
                    "scan.kind = \"custom\" needs positions = [[az_offset_deg, elev_deg], ...]",
                ));
            }
            (ScanKind::Custom, Some(p)) if p.is_empty() => {
                return Err(ConfigError::invalid(
                    "scan.positions",
                    "[]",
                    "needs at least one position",
                ));
            }
            (k, Some(_)) if k != ScanKind::Custom => {
                return Err(ConfigError::invalid(
                    "scan.positions",
                    "given",
                    "only for scan.kind = \"custom\"",
                ));
            }
            _ => {}
        }
        if file.scan.vertical.is_some() && file.scan.kind != ScanKind::Ring {
            return Err(ConfigError::invalid(
                "scan.vertical",
                "given",
                "only for scan.kind = \"ring\"",
            ));
        }
        let values_of = |key: &str| {
            params
                .iter()
                .find(|p| p.key == key)
                .map(|p| p.values.clone())
                .unwrap_or_default()
        };
        let bias_instability = values_of("sensor.bias_instability_deg_h");
        if let Some(&t) = values_of("sensor.correlation_time_s")
            .iter()
            .find(|&&t| t <= 0.0 && bias_instability.iter().any(|&b| b != 0.0))
        {
            return Err(ConfigError::invalid(
                "sensor.correlation_time_s",
                t,
                "must be > 0 with a bias instability",
            ));
        }
        let study = Self {
            seed,
            trials,
            estimators,
            lat_deg,
            az_deg,
            params,
            plots: file.output.plots.unwrap_or(true),
            file,
        };
        let n = study.n_cells_f64();
        if n > MAX_CELLS as f64 {
            return Err(ConfigError::invalid(
                "grid",
                format!("{n} cells ({})", study.shape()),
                format!("at most {MAX_CELLS} cells per study"),
            ));
        }
        // Every estimator must be able to read every scan of the study.
        for p in study
            .params
            .iter()
            .find(|p| p.key == "scan.ring_positions")
            .map(|p| p.values.clone())
            .unwrap_or_default()
        {
            let scan = study.scan(p)?;
            study.schedule(&study.cell(0), scan.len())?;
            let ins = Instrument::single(Sensor::ideal(), scan);
            let cal = Calibration::perfect(
                &Sensor::ideal(),
                Latitude::from_deg(10.0).expect("valid"),
                0.0,
            );
            for &id in &study.estimators {
                Estimator::new(id, &ins, cal).map_err(|e| {
                    ConfigError::invalid(
                        "estimators",
                        id,
                        format!("{e} (scan.kind = {:?})", study.file.scan.kind).to_lowercase(),
                    )
                })?;
            }
        }
        Ok(study)
    }

    fn n_cells_f64(&self) -> f64 {
        self.params
            .iter()
            .map(|p| p.values.len() as f64)
            .product::<f64>()
            * self.lat_deg.len() as f64
            * self.az_deg.len() as f64
    }

    fn shape(&self) -> String {
        let mut parts = vec![
            format!("lat {}", self.lat_deg.len()),
            format!("az {}", self.az_deg.len()),
        ];
        for p in self.swept() {
            parts.push(format!("{} {}", p.key, p.values.len()));
        }
        parts.join(" x ")
    }

    /// Number of cells.
    pub fn n_cells(&self) -> u64 {
        self.n_cells_f64() as u64
    }

    /// The systematic sensor and scan errors that are not zero in every cell.
    pub fn systematic_keys(&self) -> Vec<&'static str> {
        crate::model::imperfections::systematic_keys()
            .into_iter()
            .filter(|k| {
                self.params
                    .iter()
                    .any(|p| p.key == *k && p.values.iter().any(|&v| v != 0.0))
            })
            .collect()
    }

    /// The parameters with more than one value: the sweep's columns.
    pub fn swept(&self) -> impl Iterator<Item = &Param> {
        self.params.iter().filter(|p| p.values.len() > 1)
    }

    /// Cell `index`: parameters outermost (in [`PARAMS`] order), then
    /// latitude, then azimuth fastest.
    pub fn cell(&self, index: u64) -> CellPoint {
        let mut i = index;
        let az = (i % self.az_deg.len() as u64) as usize;
        i /= self.az_deg.len() as u64;
        let lat = (i % self.lat_deg.len() as u64) as usize;
        i /= self.lat_deg.len() as u64;
        let mut values = vec![0.0; self.params.len()];
        for (k, p) in self.params.iter().enumerate().rev() {
            let n = p.values.len() as u64;
            values[k] = p.values[(i % n) as usize];
            i /= n;
        }
        CellPoint {
            index,
            lat_deg: self.lat_deg[lat],
            az_deg: self.az_deg[az],
            values,
        }
    }

    /// A parameter's value in a cell.
    pub fn value(&self, c: &CellPoint, key: &str) -> f64 {
        PARAMS
            .iter()
            .position(|k| *k == key)
            .map_or(f64::NAN, |i| c.values[i])
    }

    /// The scan, for a ring size where the kind is `ring`.
    pub fn scan(&self, ring_positions: f64) -> Result<Scan, ConfigError> {
        use PaperPosition::*;
        Ok(match self.file.scan.kind {
            ScanKind::Paper => Scan::paper(),
            ScanKind::Paper4 => Scan::paper_subset(&[P1, P3, P4, P5]),
            ScanKind::Ring => Scan::ring(
                ring_positions as usize,
                self.file.scan.vertical.unwrap_or(true),
            )
            .map_err(|e| {
                ConfigError::invalid("scan.ring_positions", ring_positions, e.to_string())
            })?,
            ScanKind::Custom => {
                let mut v = Vec::new();
                for (i, &[a, e]) in self.file.scan.positions.iter().flatten().enumerate() {
                    v.push(Position::new(a, e).map_err(|err| {
                        ConfigError::invalid(
                            format!("scan.positions[{i}]"),
                            format!("[{a}, {e}]"),
                            err.to_string(),
                        )
                    })?);
                }
                Scan::new(v)
                    .map_err(|e| ConfigError::invalid("scan.positions", "[]", e.to_string()))?
            }
        })
    }

    /// The calibration errors (believed − true) of a cell.
    pub fn calibration_errors(&self, c: &CellPoint) -> CalibrationErrors {
        let v = |k: &str| self.value(c, k);
        CalibrationErrors {
            bias_deg_h: v("calibration.bias_error_deg_h"),
            scale_factor_ppm: v("calibration.scale_factor_error_ppm"),
            lat_deg: v("calibration.lat_error_deg"),
            az_deg: v("calibration.az_error_deg"),
        }
    }

    /// The sensor's errors in a cell.
    pub fn sensor_errors(&self, c: &CellPoint) -> SensorErrors {
        let v = |k: &str| self.value(c, k);
        SensorErrors {
            arw_deg_rt_h: v("sensor.arw_deg_rt_h"),
            turn_on_bias_deg_h: v("sensor.turn_on_bias_deg_h"),
            drift_deg_h_per_h: v("sensor.drift_deg_h_per_h"),
            rrw_deg_h_rt_h: v("sensor.rrw_deg_h_rt_h"),
            bias_instability_deg_h: v("sensor.bias_instability_deg_h"),
            correlation_time_s: v("sensor.correlation_time_s"),
            sf_asymmetry_ppm: v("sensor.sf_asymmetry_ppm"),
            sf_nonlinearity_ppm: v("sensor.sf_nonlinearity_ppm"),
            sf_random_ppm: v("sensor.sf_random_ppm"),
            g_sensitivity_deg_h_g: v("sensor.g_sensitivity_deg_h_g"),
            quantization_arcsec: v("sensor.quantization_arcsec"),
        }
    }

    /// The gimbal's errors in a cell.
    pub fn scan_errors(&self, c: &CellPoint) -> ScanErrors {
        let v = |k: &str| self.value(c, k);
        ScanErrors {
            indexing_error_arcsec: v("scan.indexing_error_arcsec"),
            indexing_noise_arcsec: v("scan.indexing_noise_arcsec"),
            tilt_north_arcsec: v("scan.tilt_north_arcsec"),
            tilt_east_arcsec: v("scan.tilt_east_arcsec"),
            vertical_up_error_arcsec: v("scan.vertical_up_error_arcsec"),
            vertical_down_error_arcsec: v("scan.vertical_down_error_arcsec"),
        }
    }

    /// The time line of a cell's scan of `n` positions.
    pub fn schedule(&self, c: &CellPoint, n: usize) -> Result<Schedule, ConfigError> {
        let f = self.file.schedule.clone().unwrap_or_default();
        let dwell = self.value(c, "schedule.dwell_s");
        let factors = match &f.dwell_factors {
            None => vec![1.0; n],
            Some(v) if v.len() != n => {
                return Err(ConfigError::invalid(
                    "schedule.dwell_factors",
                    format!("{} values", v.len()),
                    format!("needs one per scan position ({n})"),
                ));
            }
            Some(v) => {
                if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                    return Err(ConfigError::invalid(
                        "schedule.dwell_factors",
                        x,
                        "must be finite and > 0",
                    ));
                }
                v.clone()
            }
        };
        let order = match &f.order {
            None => (0..n).collect(),
            Some(o) => o
                .iter()
                .map(|&i| {
                    usize::try_from(i)
                        .ok()
                        .filter(|&i| (1..=n).contains(&i))
                        .map(|i| i - 1)
                        .ok_or_else(|| {
                            ConfigError::invalid(
                                "schedule.order",
                                i,
                                format!("must be a scan position number in 1..={n}"),
                            )
                        })
                })
                .collect::<Result<Vec<_>, _>>()?,
        };
        Schedule::new(
            factors.iter().map(|x| x * dwell).collect(),
            self.value(c, "schedule.transition_s"),
            order,
        )
        .map_err(|e| ConfigError::invalid("schedule", "", e.to_string()))
    }

    /// How a cell's readings are drawn: white noise where that is all the
    /// errors add (the paper's case), the full error model otherwise.
    pub fn reading_model(
        &self,
        c: &CellPoint,
        ins: &Instrument,
        spec: &SensorSpec,
        lat: Latitude,
    ) -> Result<std::sync::Arc<dyn ReadingModel>, ConfigError> {
        let schedule = self.schedule(c, ins.scan().len())?;
        self.reading_model_on(c, ins, spec, lat, &schedule)
    }

    /// [`Self::reading_model`] along another schedule.
    pub fn reading_model_on(
        &self,
        c: &CellPoint,
        ins: &Instrument,
        spec: &SensorSpec,
        lat: Latitude,
        schedule: &Schedule,
    ) -> Result<std::sync::Arc<dyn ReadingModel>, ConfigError> {
        let scan_errors = self.scan_errors(c);
        crate::model::imperfections::reading_model(
            ins,
            lat,
            c.az_deg,
            &ErrorSpec {
                noise_rad_s: spec.noise_rad_s,
                sensor: &spec.errors,
                scan: &scan_errors,
                schedule,
            },
        )
        .map_err(|e| ConfigError::invalid("sensor", "", e.to_string()))
    }

    /// The sensor, noise, instrument and calibration of a cell.
    pub fn model(
        &self,
        c: &CellPoint,
    ) -> Result<(SensorSpec, Instrument, Calibration, Latitude), ConfigError> {
        let v = |k: &str| self.value(c, k);
        let sensor = Sensor::new(v("sensor.bias_deg_h"), v("sensor.scale_factor"))
            .map_err(|e| ConfigError::invalid("sensor", "", e.to_string()))?;
        let lat = latitude("grid.lat_deg", c.lat_deg)?;
        let cal = Calibration::with_errors(&sensor, lat, c.az_deg, &self.calibration_errors(c))
            .map_err(|e| ConfigError::invalid("calibration", "", e.to_string()))?;
        let ins = Instrument::single(sensor, self.scan(v("scan.ring_positions"))?);
        Ok((
            SensorSpec {
                sensor,
                noise_rad_s: v("sensor.noise_deg_h") * DEG_PER_H,
                errors: self.sensor_errors(c),
            },
            ins,
            cal,
            lat,
        ))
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

    fn study(text: &str) -> Result<Study, ConfigError> {
        Study::new(StudyFile::parse(text, "c.toml")?, true)
    }

    const GRID: &str = "[grid]\nlat_deg = [0, 45]\naz_deg = 0\n";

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
    fn values_expand() {
        let v = |t: &str| {
            StudyFile::parse(&format!("{GRID}[sensor]\nnoise_deg_h = {t}\n"), "c")
                .unwrap()
                .sensor
                .noise_deg_h
                .expand("k")
        };
        assert_eq!(v("0.5").unwrap(), vec![0.5]);
        assert_eq!(v("[1, 2]").unwrap(), vec![1.0, 2.0]);
        assert_eq!(
            v("{ from = 0, to = 1, step = 0.25 }").unwrap(),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert_eq!(v("{ from = 0.1, to = 0.3, step = 0.1 }").unwrap().len(), 3);
        assert_eq!(
            v("{ from = 1, to = 3, count = 3 }").unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        // Ranges end exactly at `to`, never a rounding past it (90.00000000000003 is no latitude).
        assert_eq!(
            *v("{ from = -85, to = 90, step = 0.07 }")
                .unwrap()
                .last()
                .unwrap(),
            90.0
        );
        assert_eq!(
            *v("{ from = -1.08, to = 90, count = 91 }")
                .unwrap()
                .last()
                .unwrap(),
            90.0
        );
        assert!(v("{ from = 1, to = 0, count = 3 }").is_err());
        assert!(v("{ from = 0, to = 1, step = 0 }").is_err());
        assert!(v("{ from = 0, to = 1 }").is_err());
        assert!(v("[]").is_err());
    }

    #[test]
    fn cells_are_a_mixed_radix_product() {
        let s = study(&format!(
            "{GRID}[sensor]\nnoise_deg_h = [0.1, 0.2, 0.3]\nscale_factor = [1, 2]\n"
        ))
        .unwrap();
        assert_eq!(s.n_cells(), 2 * 3 * 2);
        let swept: Vec<_> = s.swept().map(|p| p.key).collect();
        assert_eq!(swept, ["sensor.scale_factor", "sensor.noise_deg_h"]);
        let c = s.cell(7); // k index 1 (7 / 6), noise index 0 ((7 / 2) % 3 = 0), lat 1, az 0
        assert_eq!(
            (
                s.value(&c, "sensor.scale_factor"),
                s.value(&c, "sensor.noise_deg_h"),
                c.lat_deg
            ),
            (2.0, 0.1, 45.0)
        );
    }

    #[test]
    fn validation_names_the_key() {
        for (t, key) in [
            (
                "[sensor]\nscale_factor = [1, 0]\n",
                "sensor.scale_factor = 0",
            ),
            ("[sensor]\nnoise_deg_h = -1\n", "sensor.noise_deg_h = -1"),
            ("estimators = [\"eq99\"]\n", "eq99"),
            ("trials = 0\n", "trials = 0"),
            (
                "estimators = [\"eq5\"]\n[scan]\nkind = \"paper4\"\n",
                "estimators = eq5",
            ),
            (
                "estimators = [\"lsq_lat\"]\n[scan]\nkind = \"ring\"\nvertical = false\n",
                "estimators = lsq_lat",
            ),
        ] {
            let text = if t.starts_with('[') {
                format!("{GRID}{t}")
            } else {
                format!("{t}{GRID}")
            };
            let e = study(&text).unwrap_err().to_string();
            assert!(e.contains(key), "{t}: {e}");
        }
        let e = study("[grid]\nlat_deg = 91\naz_deg = 0\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("grid.lat_deg = 91"), "{e}");
        let e = study("[grid]\nlat_deg = { from = -90, to = 90, count = 1000 }\naz_deg = { from = 0, to = 359, count = 1001 }\n").unwrap_err().to_string();
        assert!(e.contains("at most 1000000 cells"), "{e}");
        assert!(Study::new(StudyFile::default(), true).is_err());
    }
}
