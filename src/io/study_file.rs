//! Study files (TOML) as written: one serde struct with unknown keys
//! rejected, validated once into a [`Study`].
//!
//! Every numeric sensor, calibration, scan and schedule parameter takes a
//! single value, a list, or a range `{ from, to, step }` /
//! `{ from, to, count }`; which parameter a key fills is
//! [`StudyFile::values`], one exhaustive match over [`Param`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::io::input::{self, MAX_STUDY_BYTES, read_text, shown_path};
use crate::model::imperfections::{SensorErrors, Term, sensor_table};
use crate::num::show::Short;
use crate::studies::spec::{
    self, Invalid, Param, PerParam, ScanKind, ScanSpec, ScheduleSpec, Study, StudyParts,
};

/// A study file that cannot be used: unreadable, malformed, or a value out
/// of range. The message names the file and line, or the key and value.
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
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The parsed study could not be serialised again (for its hash).
    #[error("cannot serialise the study: {0}")]
    Serialise(String),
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
    pub fn expand(&self, key: &str) -> Result<Vec<f64>, Invalid> {
        let v = match self {
            Values::One(x) => vec![*x],
            Values::List(v) => v.clone(),
            Values::Range(r) => {
                if !(r.from.is_finite() && r.to.is_finite()) || r.to < r.from {
                    return Err(Invalid::new(
                        key,
                        format!("{{ from = {}, to = {} }}", Short(r.from), Short(r.to)),
                        "a range needs finite from <= to",
                    ));
                }
                match (r.step, r.count) {
                    (Some(step), None) => {
                        if !(step.is_finite() && step > 0.0) || (r.to - r.from) / step > MAX_RANGE {
                            return Err(Invalid::new(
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
                            return Err(Invalid::new(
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
                        return Err(Invalid::new(
                            key,
                            "range",
                            "give exactly one of step or count",
                        ));
                    }
                }
            }
        };
        if v.is_empty() {
            return Err(Invalid::new(key, "[]", "needs at least one value"));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(Invalid::new(key, x, "must be finite"));
        }
        Ok(v)
    }
}

impl From<f64> for Values {
    fn from(x: f64) -> Self {
        Values::One(x)
    }
}

/// The generator of the `[sensor]` and `[scan]` tables' error keys for
/// the error table ([`crate::model::imperfections::terms`]): each term an
/// optional field (a value, a list or a range), read and written by serde
/// with unknown keys refused, and reached by [`Term`] through
/// [`SensorFile::term`] and [`ScanFile::term`].
macro_rules! define_file_tables {
    (
        sensor { $( $(#[doc = $sdoc:literal])+ $svar:ident = $sfield:ident:
            $sname:literal, $sunit:literal, $sadmits:ident, $srole:ident, $ssi:expr; )+ }
        scan { $( $(#[doc = $gdoc:literal])+ $gvar:ident = $gfield:ident:
            $gname:literal, $gunit:literal, $gadmits:ident, $grole:ident, $gsi:expr; )+ }
    ) => {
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
            /// A sensor file (`[sensor]` error keys, e.g. written by `gyrolat
            /// allan`) whose values fill the error keys this table does not give;
            /// relative to the study file's folder.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub file: Option<String>,
            /// The terms the sensor file gave ([`SensorFile::fill_from`]):
            /// not a key, filled when the file is read.
            #[serde(skip)]
            pub file_terms: Vec<Term>,
            /// A sensor grade whose error budget fills the error keys not given
            /// (see `gyrolat presets`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub preset: Option<String>,
            /// Angle random walk as a datasheet's rate noise density, °/s/√Hz, ≥ 0
            /// (the same quantity as °/√s: 1 °/s/√Hz = 60 °/√h). Exclusive with
            /// `arw_deg_rt_h`; [`StudyFile::parse`] converts it into that key.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub arw_deg_s_rt_hz: Option<Values>,
            /// The rate the sensor's readings come at, Hz, > 0 (else its
            /// sensor file's, else its preset's): what `gyrolat schemes`
            /// samples a carousel at by default.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub sample_rate_hz: Option<f64>,
            $(
                #[serde(default, skip_serializing_if = "Option::is_none")]
                $sfield: Option<Values>,
            )+
        }

        /// What a sensor file may set: the `[sensor]` error terms and the
        /// sensor's output rate.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
        #[serde(deny_unknown_fields)]
        struct SensorBudget {
            #[serde(default, skip_serializing_if = "Option::is_none")]
            sample_rate_hz: Option<f64>,
            $(
                #[serde(default, skip_serializing_if = "Option::is_none")]
                $sfield: Option<Values>,
            )+
        }

                impl Default for SensorFile {
            fn default() -> Self {
                Self {
                    bias_deg_h: zero(),
                    scale_factor: one(),
                    noise_deg_h: zero(),
                    file: None,
                    file_terms: Vec::new(),
                    preset: None,
                    arw_deg_s_rt_hz: None,
                    sample_rate_hz: None,
                    $( $sfield: None, )+
                }
            }
        }

        impl SensorFile {
            /// The values this table gives sensor term `t` (`None` for a
            /// gimbal term, which `[scan]` holds).
            pub fn term(&self, t: Term) -> Option<&Values> {
                match t {
                    $( Term::$svar => self.$sfield.as_ref(), )+
                    $( Term::$gvar )|+ => None,
                }
            }

            /// The slot of sensor term `t`, `None` for a gimbal term.
            pub fn term_mut(&mut self, t: Term) -> Option<&mut Option<Values>> {
                match t {
                    $( Term::$svar => Some(&mut self.$sfield), )+
                    $( Term::$gvar )|+ => None,
                }
            }
        }

        /// One `[[sensors]]` table: a sensor beside the primary (`[sensor]`,
        /// along the table's x axis), with its mounting and its own errors:
        /// every `[sensor]` error key, one value each, filled where not
        /// given from its own `preset` or sensor `file` as `[sensor]`'s are.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct OtherSensorFile {
            /// Mounting azimuth in the table frame, degrees (90: the y axis).
            pub az_deg: f64,
            /// Mounting elevation, degrees in [−90, 90] (default 0).
            #[serde(default)]
            pub elev_deg: f64,
            /// True zero offset, °/h (default 0).
            #[serde(default)]
            pub bias_deg_h: f64,
            /// True scale factor, not 0 (default 1).
            #[serde(default = "unit_scale_factor")]
            pub scale_factor: f64,
            /// σ of one reading, °/h, ≥ 0 (default 0).
            #[serde(default)]
            pub noise_deg_h: f64,
            /// A sensor grade whose budget fills the error keys not given.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub preset: Option<String>,
            /// A sensor file whose values fill the error keys not given,
            /// relative to the study file's folder.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub file: Option<String>,
            /// Angle random walk as a noise density, °/s/√Hz (exclusive
            /// with `arw_deg_rt_h`, as in `[sensor]`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub arw_deg_s_rt_hz: Option<Values>,
            $(
                #[serde(default, skip_serializing_if = "Option::is_none")]
                $sfield: Option<Values>,
            )+
        }

        impl OtherSensorFile {
            /// Its error keys as a `[sensor]` table (with its preset, file
            /// and noise density), to be read as `[sensor]`'s are.
            fn sensor_table(&self) -> SensorFile {
                SensorFile {
                    preset: self.preset.clone(),
                    file: self.file.clone(),
                    arw_deg_s_rt_hz: self.arw_deg_s_rt_hz.clone(),
                    $( $sfield: self.$sfield.clone(), )+
                    ..SensorFile::default()
                }
            }

            /// Sets its error keys from a `[sensor]` table's.
            fn set_errors(&mut self, t: &SensorFile) {
                self.arw_deg_s_rt_hz = t.arw_deg_s_rt_hz.clone();
                $( self.$sfield = t.$sfield.clone(); )+
            }
        }

        impl SensorBudget {
            /// Into a `[sensor]` table that gives these terms alone.
            fn into_file(self) -> SensorFile {
                SensorFile {
                    sample_rate_hz: self.sample_rate_hz,
                    $( $sfield: self.$sfield, )+
                    ..SensorFile::default()
                }
            }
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
            /// For `custom`: `[azimuth offset, elevation]` pairs in degrees (read
            /// as lists, so that an entry of another length is refused, not cut).
            pub positions: Option<Vec<Vec<f64>>>,
            /// For `maytag`: the number of 180° flips, integers in 1..=1000.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub flips: Option<Values>,
            /// For `carousel`: the table rate, °/s, finite and not 0 (negative:
            /// turning West).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub rate_deg_s: Option<Values>,
            $(
                #[serde(default, skip_serializing_if = "Option::is_none")]
                $gfield: Option<Values>,
            )+
        }

        impl ScanFile {
            /// The values this table gives gimbal term `t` (`None` for a
            /// sensor term).
            pub fn term(&self, t: Term) -> Option<&Values> {
                match t {
                    $( Term::$gvar => self.$gfield.as_ref(), )+
                    $( Term::$svar )|+ => None,
                }
            }

            /// The slot of gimbal term `t`, `None` for a sensor term.
            pub fn term_mut(&mut self, t: Term) -> Option<&mut Option<Values>> {
                match t {
                    $( Term::$gvar => Some(&mut self.$gfield), )+
                    $( Term::$svar )|+ => None,
                }
            }
        }
    };
}

crate::model::imperfections::terms::error_terms!(define_file_tables);

fn zero() -> Values {
    Values::One(0.0)
}
fn one() -> Values {
    Values::One(1.0)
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
    /// For a carousel: samples per second, > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<Values>,
    /// For a carousel: how long it turns, s, > 0 (`duration_s ·
    /// sample_rate_hz` whole samples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<Values>,
}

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

/// The `[table]` table: what the turntable can do (read by `schemes`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TableFile {
    /// The fastest it turns, °/s, > 0.
    pub max_rate_deg_s: Option<f64>,
    /// Its largest angular acceleration, °/s², > 0.
    pub max_accel_deg_s2: Option<f64>,
    /// Settling after each stop, s, ≥ 0 (default 0), added to every transition.
    pub settle_s: Option<f64>,
    /// Whether it turns without end, on slip rings (default true).
    pub continuous: Option<bool>,
    /// Without slip rings, how far it turns either way from its zero, degrees.
    pub max_angle_deg: Option<f64>,
}

/// A study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Master seed (default 42).
    pub seed: Option<u64>,
    /// Trials per grid cell, ≥ 1 (default 100000).
    pub trials: Option<i64>,
    /// Estimator names (default eq7, eq9 where the scan serves both, else
    /// every estimator it serves).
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
    /// Sensors beside the primary on the same gimbal (`[[sensors]]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<Vec<OtherSensorFile>>,
    /// The turntable's limits (`schemes` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableFile>,
}

fn unit_scale_factor() -> f64 {
    1.0
}

/// `e` of a `[sensor]` key said of `[[sensors]]` table `i`'s.
fn in_table(mut e: Invalid, i: usize) -> Invalid {
    if let Some(field) = e.key.strip_prefix("sensor.") {
        e.key = format!("{}.{field}", sensor_table(i + 1));
    }
    e
}

/// The `[[sensors]]` of `file`, checked: each value finite and in range,
/// at most [`spec::MAX_OTHER_SENSORS`]; each sensor's errors its table's
/// keys, then its preset's, else zero.
fn other_sensors(file: &StudyFile) -> Result<Vec<spec::OtherSensor>, Invalid> {
    let Some(list) = &file.sensors else {
        return Ok(Vec::new());
    };
    if list.len() > spec::MAX_OTHER_SENSORS {
        return Err(Invalid::new(
            "sensors",
            format!("{} tables", list.len()),
            format!(
                "at most {} sensors beside the primary",
                spec::MAX_OTHER_SENSORS
            ),
        ));
    }
    let mut v = Vec::new();
    for (i, o) in list.iter().enumerate() {
        let key = |k: &str| format!("{}.{k}", sensor_table(i + 1));
        for (k, x, ok, rule) in [
            ("az_deg", o.az_deg, o.az_deg.is_finite(), "must be finite"),
            (
                "elev_deg",
                o.elev_deg,
                o.elev_deg.abs() <= 90.0,
                "must be in [-90, 90]",
            ),
            (
                "bias_deg_h",
                o.bias_deg_h,
                o.bias_deg_h.is_finite(),
                "must be finite",
            ),
            (
                "scale_factor",
                o.scale_factor,
                o.scale_factor.is_finite() && o.scale_factor != 0.0,
                "must be finite and not 0",
            ),
            (
                "noise_deg_h",
                o.noise_deg_h,
                o.noise_deg_h.is_finite() && o.noise_deg_h >= 0.0,
                "must be finite and >= 0",
            ),
        ] {
            if !ok {
                return Err(Invalid::new(key(k), x, rule));
            }
        }
        let table = o.sensor_table();
        let given = table.errors().map_err(|e| in_table(e, i))?;
        let mut errors = match &o.preset {
            Some(name) => spec::preset(name).map_err(|e| in_table(e, i))?.errors(),
            None => SensorErrors::default(),
        };
        for t in Term::sensor_terms() {
            if let (Some(_), Some(x)) = (table.term(t), t.of_sensor(&given)) {
                t.set_sensor(&mut errors, x);
            }
        }
        if errors.bias_instability_deg_h != 0.0 && errors.correlation_time_s <= 0.0 {
            return Err(Invalid::new(
                key("correlation_time_s"),
                errors.correlation_time_s,
                "must be > 0 with a bias instability",
            ));
        }
        v.push(spec::OtherSensor {
            az_deg: spec::reduce_azimuth_deg(o.az_deg),
            elev_deg: o.elev_deg,
            bias_deg_h: o.bias_deg_h,
            scale_factor: o.scale_factor,
            noise_deg_h: o.noise_deg_h,
            errors,
            preset: o.preset.clone(),
        });
    }
    Ok(v)
}

/// The text of a study or sensor file: a regular text file of at most
/// [`MAX_STUDY_BYTES`], checked before a byte of it is parsed.
fn read_study_text(path: &Path) -> Result<String, ConfigError> {
    read_text(path, MAX_STUDY_BYTES).map_err(|e| ConfigError::Read {
        path: e.path,
        reason: e.reason,
    })
}

impl StudyFile {
    /// Reads and parses a study file (no validation yet).
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_study_text(path)?;
        Self::parse_in(
            &text,
            &shown_path(path),
            path.parent().unwrap_or(Path::new(".")),
        )
    }

    /// Parses study text (see [`Self::parse`]) whose `[sensor] file` is
    /// relative to the folder `dir`, and fills the sensor keys the text
    /// does not give from that file: what [`Self::load`] does with a study
    /// file's own folder, and the Python module with study text it is given.
    pub fn parse_in(text: &str, origin: &str, dir: &Path) -> Result<Self, ConfigError> {
        let mut file = Self::parse(text, origin)?;
        if let Some(name) = file.sensor.file.clone() {
            let budget = load_sensor_file(&dir.join(&name))?;
            file.sensor.fill_from(&budget);
        }
        for o in file.sensors.iter_mut().flatten() {
            if let Some(name) = &o.file {
                let mut t = o.sensor_table();
                t.fill_from(&load_sensor_file(&dir.join(name))?);
                o.set_errors(&t);
            }
        }
        Ok(file)
    }

    /// Parses study text; `origin` names it in messages. A noise density
    /// `sensor.arw_deg_s_rt_hz` becomes `sensor.arw_deg_rt_h` (× 60) here,
    /// so that the rest of the program, and every output, has one unit.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let mut file: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: origin.to_string(),
            message: one_line(&e, text),
        })?;
        file.sensor.arw_to_deg_rt_h()?;
        for (i, o) in file.sensors.iter_mut().flatten().enumerate() {
            let mut t = o.sensor_table();
            t.arw_to_deg_rt_h().map_err(|e| in_table(e, i))?;
            o.set_errors(&t);
        }
        Ok(file)
    }

    /// A stable 64-bit hash (FNV-1a) of the parsed configuration, to tell
    /// whether shards come from the same study.
    pub fn hash(&self) -> Result<String, ConfigError> {
        let text =
            serde_json::to_string(self).map_err(|e| ConfigError::Serialise(e.to_string()))?;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        Ok(format!("{h:016x}"))
    }
}

/// The sensor a command sets over a study file's `[sensor]` (the command
/// line's sensor flags, the Python module's keyword arguments): a sensor
/// file under the table's own keys, and each value given over both.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorOverrides {
    /// True zero offset U0, °/h.
    pub bias_deg_h: Option<f64>,
    /// True scale factor k.
    pub scale_factor: Option<f64>,
    /// Standard deviation of one reading, °/h.
    pub noise_deg_h: Option<f64>,
    /// Angle random walk, °/√h.
    pub arw_deg_rt_h: Option<f64>,
    /// A sensor grade's name (`sensor.preset`).
    pub preset: Option<String>,
    /// A sensor file (`[sensor]` error keys).
    pub sensor_file: Option<PathBuf>,
}

impl StudyFile {
    /// Sets `o` over this file's `[sensor]`: each value `o` gives replaces
    /// the table's, and `o.sensor_file` fills the keys neither gives (a term
    /// a value sets is not the file's).
    pub fn apply_sensor(&mut self, o: &SensorOverrides) -> Result<(), ConfigError> {
        for (p, v) in [
            (Param::Bias, o.bias_deg_h),
            (Param::ScaleFactor, o.scale_factor),
            (Param::Noise, o.noise_deg_h),
            (Param::Arw, o.arw_deg_rt_h),
        ] {
            if let Some(v) = v {
                self.set(p, Values::One(v));
            }
        }
        if let Some(path) = &o.sensor_file {
            self.sensor.fill_from(&load_sensor_file(path)?);
            self.sensor.file = Some(path.display().to_string());
        }
        if let Some(p) = &o.preset {
            self.sensor.preset = Some(p.clone());
        }
        Ok(())
    }

    /// Sets a command's `trials` and `seed` over the file's; without
    /// `trials` or the file's, `default_trials` (`None`: the study's
    /// default). `trials` must be >= 0 (key `trials`); 0, first order
    /// only, is set as 1 here (the file's rule), and the caller makes the
    /// study of no trial of it with [`Study::with_trials`].
    pub fn set_run(
        &mut self,
        trials: Option<i64>,
        seed: Option<u64>,
        default_trials: Option<i64>,
    ) -> Result<(), Invalid> {
        match trials {
            Some(t) if t < 0 => {
                return Err(Invalid::new(
                    "trials",
                    t,
                    "must be >= 0 (0: first order only)",
                ));
            }
            Some(t) => self.trials = Some(t.max(1)),
            None => self.trials = self.trials.or(default_trials),
        }
        if let Some(s) = seed {
            self.seed = Some(s);
        }
        Ok(())
    }

    /// Takes the `[table]` out of the file, as the scheme search's
    /// [`Table`](crate::studies::schemes::Table): its limits, and the flat
    /// transition where `[schedule] transition_s` gives one (one value).
    /// The limits are checked by the search.
    pub fn take_table(&mut self) -> Result<crate::studies::schemes::Table, ConfigError> {
        let t = self.table.take().unwrap_or_default();
        let transition_s = match self.schedule.as_ref().and_then(|s| s.transition_s.as_ref()) {
            None => None,
            Some(Values::One(v)) => Some(*v),
            Some(_) => {
                return Err(Invalid::new(
                    "schedule.transition_s",
                    "several values",
                    "this command takes one value per parameter (use sweep)",
                )
                .into());
            }
        };
        Ok(crate::studies::schemes::Table {
            max_rate_deg_s: t.max_rate_deg_s,
            max_accel_deg_s2: t.max_accel_deg_s2,
            settle_s: t.settle_s.unwrap_or(0.0),
            continuous: t.continuous.unwrap_or(true),
            max_angle_deg: t.max_angle_deg,
            transition_s,
        })
    }

    /// The study of a file that gives every parameter one value (what the
    /// commands of one location take: `point`, `dwell`, `samples`,
    /// `schemes`); a swept parameter is refused, naming it.
    pub fn one_valued(&self) -> Result<Study, ConfigError> {
        let study = self.study(false)?;
        if let Some((p, n)) = study.first_swept() {
            return Err(Invalid::new(
                p.key(),
                format!("{n} values"),
                "this command takes one value per parameter (use sweep)",
            )
            .into());
        }
        Ok(study)
    }
}

/// A sensor file: only the `[sensor]` error keys (the budget of one
/// sensor), as `gyrolat allan` and `gyrolat presets --toml` write it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SensorFileDoc {
    sensor: SensorBudget,
}

/// Reads a sensor file: a `[sensor]` table of error keys only (not
/// `bias_deg_h`, `scale_factor`, `noise_deg_h`, `preset` or `file`, which
/// belong to a study).
pub fn load_sensor_file(path: &Path) -> Result<SensorFile, ConfigError> {
    let origin = shown_path(path);
    let text = read_study_text(path)?;
    let doc: SensorFileDoc = toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: origin,
        message: one_line(&e, &text),
    })?;
    Ok(doc.sensor.into_file())
}

/// °/√h per °/s/√Hz: a rate density of 1 °/s/√Hz is an angle random walk
/// of 1 °/√s, and √h = 60 √s.
pub const DEG_RT_H_PER_DEG_S_RT_HZ: f64 = 60.0;

impl Values {
    /// Every value times `f` (a range keeps its shape: ends and step scaled).
    fn scaled(&self, f: f64) -> Values {
        match self {
            Values::One(x) => Values::One(x * f),
            Values::List(v) => Values::List(v.iter().map(|x| x * f).collect()),
            Values::Range(r) => Values::Range(RangeSpec {
                from: r.from * f,
                to: r.to * f,
                step: r.step.map(|s| s * f),
                count: r.count,
            }),
        }
    }
}

impl SensorFile {
    /// Moves an angle random walk given as a noise density
    /// (`arw_deg_s_rt_hz`) into `arw_deg_rt_h`, × 60; refuses both at once
    /// and a density that is negative or not finite, naming its key.
    pub fn arw_to_deg_rt_h(&mut self) -> Result<(), Invalid> {
        let Some(density) = self.arw_deg_s_rt_hz.take() else {
            return Ok(());
        };
        const KEY: &str = "sensor.arw_deg_s_rt_hz";
        if self.arw_deg_rt_h.is_some() {
            return Err(Invalid::new(
                KEY,
                "given",
                "sensor.arw_deg_rt_h is given too: give the angle random walk once, in °/√h (arw_deg_rt_h) or as a noise density in °/s/√Hz (arw_deg_s_rt_hz; 1 °/s/√Hz = 60 °/√h)",
            ));
        }
        for x in density.expand(KEY)? {
            if x < 0.0 {
                return Err(Invalid::new(KEY, x, "must be finite and >= 0"));
            }
        }
        self.arw_deg_rt_h = Some(density.scaled(DEG_RT_H_PER_DEG_S_RT_HZ));
        Ok(())
    }

    /// The sensor errors this table gives (one value each, each checked),
    /// every other term zero.
    pub fn errors(&self) -> Result<SensorErrors, Invalid> {
        let mut e = SensorErrors::default();
        for t in Term::sensor_terms() {
            if let Some(v) = self.term(t) {
                let x = v.expand(t.key())?;
                if x.len() != 1 {
                    return Err(Invalid::new(
                        t.key(),
                        format!("{} values", x.len()),
                        "a sensor's model takes one value per key",
                    ));
                }
                Param::of_term(t).check(x[0])?;
                t.set_sensor(&mut e, x[0]);
            }
        }
        Ok(e)
    }

    /// Fills every error key this table does not give, and the output
    /// rate, from `other`'s.
    pub fn fill_from(&mut self, other: &SensorFile) {
        self.sample_rate_hz = self.sample_rate_hz.or(other.sample_rate_hz);
        for t in Term::sensor_terms() {
            if let Some(slot @ None) = self.term_mut(t)
                && let Some(v) = other.term(t)
            {
                *slot = Some(v.clone());
                self.file_terms.push(t);
            }
        }
    }
}

/// A sensor file of `terms` (each sensor term with its value, in table
/// order as given) and the sensor's output rate if known: `comments` as
/// `#` lines (each on one line, whatever it holds), then a `[sensor]`
/// table. It loads as a sensor file and as a study.
pub fn sensor_toml(
    terms: &[(Term, f64)],
    sample_rate_hz: Option<f64>,
    comments: &[String],
) -> String {
    let mut s = String::new();
    for c in comments {
        // One line each, whatever they quote (a file name with a newline).
        s.push_str(&format!("# {}\n", input::one_line(c)));
    }
    s.push_str("[sensor]\n");
    if let Some(r) = sample_rate_hz {
        s.push_str(&format!(
            "sample_rate_hz = {r:?}   # the rate its readings come at, Hz\n"
        ));
    }
    for &(t, v) in terms {
        s.push_str(&format!("{} = {v:?}   # {}\n", t.field(), t.label()));
    }
    s
}

/// The keys of the maytag and carousel scans, checked for their kind: each
/// refused on the other kinds and required on its own, and a carousel
/// refuses the stop-and-go schedule keys (its samples follow one another
/// with no dwell or transition). Their values are parameters, checked
/// with the others ([`spec::carousel_samples`] for a carousel's shape).
fn moving_scan(file: &StudyFile) -> Result<(), Invalid> {
    let kind = file.scan.kind;
    let sched = file.schedule.clone().unwrap_or_default();
    let keys = [
        (
            "scan.flips",
            file.scan.flips.is_some(),
            "the number of 180° flips",
        ),
        (
            "scan.rate_deg_s",
            file.scan.rate_deg_s.is_some(),
            "the table rate, °/s",
        ),
        (
            "schedule.sample_rate_hz",
            sched.sample_rate_hz.is_some(),
            "samples per second",
        ),
        (
            "schedule.duration_s",
            sched.duration_s.is_some(),
            "how long the table turns, s",
        ),
    ];
    for (key, given, what) in keys {
        let p = Param::from_key(key).expect("a parameter");
        let own = p.shapes().expect("a scan's shape");
        if given && kind != own {
            return Err(Invalid::new(
                key,
                "given",
                format!("only for scan.kind = \"{}\"", own.name()),
            ));
        }
        if !given && kind == own {
            return Err(Invalid::new(
                key,
                "missing",
                format!("scan.kind = \"{}\" needs it: {what}", kind.name()),
            ));
        }
    }
    if kind == ScanKind::Carousel {
        for (key, given) in [
            ("schedule.dwell_s", sched.dwell_s.is_some()),
            ("schedule.transition_s", sched.transition_s.is_some()),
            ("schedule.dwell_factors", sched.dwell_factors.is_some()),
            ("schedule.order", sched.order.is_some()),
        ] {
            if given {
                return Err(Invalid::new(
                    key,
                    "given",
                    "only for stop-and-go scans: a carousel samples back to back at schedule.sample_rate_hz for schedule.duration_s",
                ));
            }
        }
    }
    Ok(())
}

/// A TOML error on one line: where, the source line (which names the
/// key), and what is wrong.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg: String = input::one_line(&e.message().trim().replace('\n', " "))
        .chars()
        .take(200)
        .collect();
    match e.span() {
        Some(span) => {
            let s = e.to_string();
            let head = s.lines().next().unwrap_or("").trim();
            let at = head.strip_prefix("TOML parse error ").unwrap_or(head);
            let start = span.start.min(text.len());
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let line = text[line_start..].lines().next().unwrap_or("").trim();
            let line = input::one_line(&line.chars().take(80).collect::<String>());
            // Quoted only where it is TOML-like (a key or a table): a file
            // that is not TOML at all (`/etc/passwd`) is not echoed.
            let toml_like = line.contains('=') || line.starts_with('[');
            if line.is_empty() || !toml_like {
                format!("{at}: {msg}")
            } else {
                format!("{at} ({line}): {msg}")
            }
        }
        None => msg,
    }
}

impl StudyFile {
    /// The values the file gives parameter `p`, if it gives any.
    pub fn given(&self, p: Param) -> Option<Values> {
        let (s, c, g) = (&self.sensor, &self.calibration, &self.scan);
        let sched = self.schedule.as_ref();
        if let Some(t) = p.term() {
            return s.term(t).or(g.term(t)).cloned();
        }
        match p {
            Param::Bias => Some(s.bias_deg_h.clone()),
            Param::ScaleFactor => Some(s.scale_factor.clone()),
            Param::Noise => Some(s.noise_deg_h.clone()),
            Param::BiasError => Some(c.bias_error_deg_h.clone()),
            Param::ScaleFactorError => Some(c.scale_factor_error_ppm.clone()),
            Param::LatError => Some(c.lat_error_deg.clone()),
            Param::AzError => Some(c.az_error_deg.clone()),
            Param::RingPositions => g.ring_positions.clone(),
            Param::Dwell => sched.and_then(|s| s.dwell_s.clone()),
            Param::Transition => sched.and_then(|s| s.transition_s.clone()),
            Param::Flips => g.flips.clone(),
            Param::CarouselRate => g.rate_deg_s.clone(),
            Param::SampleRate => sched.and_then(|s| s.sample_rate_hz.clone()),
            Param::Duration => sched.and_then(|s| s.duration_s.clone()),
            // The error terms, above (`every_param_is_set_and_given` holds both matches whole).
            _ => None,
        }
    }

    /// Sets parameter `p` to `v`, as if the file had said so.
    pub fn set(&mut self, p: Param, v: Values) {
        let (s, c, g) = (&mut self.sensor, &mut self.calibration, &mut self.scan);
        if let Some(t) = p.term() {
            if let Some(slot) = s.term_mut(t).or(g.term_mut(t)) {
                *slot = Some(v);
            }
            return;
        }
        match p {
            Param::Bias => s.bias_deg_h = v,
            Param::ScaleFactor => s.scale_factor = v,
            Param::Noise => s.noise_deg_h = v,
            Param::BiasError => c.bias_error_deg_h = v,
            Param::ScaleFactorError => c.scale_factor_error_ppm = v,
            Param::LatError => c.lat_error_deg = v,
            Param::AzError => c.az_error_deg = v,
            Param::RingPositions => g.ring_positions = Some(v),
            Param::Dwell => self.schedule.get_or_insert_default().dwell_s = Some(v),
            Param::Transition => self.schedule.get_or_insert_default().transition_s = Some(v),
            Param::Flips => g.flips = Some(v),
            Param::CarouselRate => g.rate_deg_s = Some(v),
            Param::SampleRate => self.schedule.get_or_insert_default().sample_rate_hz = Some(v),
            Param::Duration => self.schedule.get_or_insert_default().duration_s = Some(v),
            _ => {}
        }
    }

    /// The values of parameter `p` in this study: the file's, else the
    /// preset's for a sensor error, else the default (8 ring positions for
    /// a ring); 0 for a scan's shape on another kind of scan.
    pub fn values(&self, p: Param, preset: &SensorErrors) -> Values {
        if !p.applies_to(self.scan.kind) {
            return Values::One(0.0);
        }
        self.given(p).unwrap_or_else(|| {
            Values::One(match p {
                Param::RingPositions => 8.0,
                _ => p.preset_value(preset).unwrap_or(p.default_value()),
            })
        })
    }

    /// Validates the file into a study; `need_grid` is false for the
    /// commands that bring their own location (`point`, `dwell`, `samples`).
    pub fn study(&self, need_grid: bool) -> Result<Study, ConfigError> {
        Ok(Study::new(self.parts(need_grid)?)?)
    }

    /// The study as written: every value expanded, the cross-table rules
    /// checked; [`Study::new`] checks the rest.
    fn parts(&self, need_grid: bool) -> Result<StudyParts, Invalid> {
        let file = self;
        if file.table.is_some() {
            return Err(Invalid::new(
                "table",
                "[table]",
                "the turntable's limits are read by `gyrolat schemes` only; elsewhere give [schedule] transition_s",
            ));
        }
        let seed = file.seed.unwrap_or(42);
        let trials = spec::trials("trials", file.trials.unwrap_or(100_000))?;
        // Without a list, the scan decides (below): eq7 and eq9 where it serves them.
        let estimators = match &file.estimators {
            Some(names) => spec::estimators("estimators", names)?,
            None => Vec::new(),
        };
        let (lat_deg, az_deg) = match (&file.grid, need_grid) {
            (Some(g), _) => {
                let lat = g.lat_deg.expand("grid.lat_deg")?;
                for &l in &lat {
                    spec::latitude("grid.lat_deg", l)?;
                }
                let az = g.az_deg.expand("grid.az_deg")?;
                (lat, az.into_iter().map(spec::reduce_azimuth_deg).collect())
            }
            (None, true) => {
                return Err(Invalid::new(
                    "grid",
                    "missing",
                    "a study needs [grid] with lat_deg and az_deg",
                ));
            }
            (None, false) => (vec![0.0], vec![0.0]),
        };
        if file.scan.ring_positions.is_some() && file.scan.kind != ScanKind::Ring {
            return Err(Invalid::new(
                "scan.ring_positions",
                "given",
                "only for scan.kind = \"ring\"",
            ));
        }
        let preset = match &file.sensor.preset {
            None => None,
            Some(name) => Some(spec::preset(name)?),
        };
        let pe = preset.map(|p| p.errors()).unwrap_or_default();
        moving_scan(file)?;
        let mut params = PerParam::from_fn(|_| Vec::new());
        for p in Param::ALL {
            let mut values = file.values(p, &pe).expand(p.key())?;
            if p == Param::AzError {
                values = values
                    .into_iter()
                    .map(spec::reduce_angle_error_deg)
                    .collect();
            }
            params[p] = values;
        }
        if file.grid.is_some() {
            for &lat in &lat_deg {
                for &e in &params[Param::LatError] {
                    spec::believed_latitude(lat, e)?;
                }
            }
        }
        let mut positions = Vec::new();
        for (i, p) in file.scan.positions.iter().flatten().enumerate() {
            match p[..] {
                [a, e] if a.is_finite() && e.is_finite() => positions.push([a, e]),
                _ => {
                    let shown: Vec<String> = p.iter().map(|&x| Short(x).to_string()).collect();
                    return Err(Invalid::new(
                        format!("scan.positions[{i}]"),
                        format!("[{}]", shown.join(", ")),
                        "must be [azimuth offset, elevation]: two finite numbers, degrees",
                    ));
                }
            }
        }
        match (file.scan.kind, &file.scan.positions) {
            (ScanKind::Custom, None) => {
                return Err(Invalid::new(
                    "scan.positions",
                    "missing",
                    "scan.kind = \"custom\" needs positions = [[az_offset_deg, elev_deg], ...]",
                ));
            }
            (ScanKind::Custom, Some(p)) if p.is_empty() => {
                return Err(Invalid::new(
                    "scan.positions",
                    "[]",
                    "needs at least one position",
                ));
            }
            (k, Some(_)) if k != ScanKind::Custom => {
                return Err(Invalid::new(
                    "scan.positions",
                    "given",
                    "only for scan.kind = \"custom\"",
                ));
            }
            _ => {}
        }
        if file.scan.vertical.is_some() && file.scan.kind != ScanKind::Ring {
            return Err(Invalid::new(
                "scan.vertical",
                "given",
                "only for scan.kind = \"ring\"",
            ));
        }
        let others = other_sensors(file)?;
        if let Some(&t) = params[Param::CorrelationTime]
            .iter()
            .find(|&&t| t <= 0.0 && params[Param::BiasInstability].iter().any(|&b| b != 0.0))
        {
            return Err(Invalid::new(
                "sensor.correlation_time_s",
                t,
                "must be > 0 with a bias instability",
            ));
        }
        let sched = file.schedule.clone().unwrap_or_default();
        Ok(StudyParts {
            seed,
            trials,
            estimators,
            lat_deg,
            az_deg,
            params,
            scan: ScanSpec {
                kind: file.scan.kind,
                vertical: file.scan.vertical.unwrap_or(true),
                positions,
            },
            schedule: ScheduleSpec {
                dwell_factors: sched.dwell_factors,
                order: sched.order,
            },
            preset: file.sensor.preset.clone(),
            sensor_rate_hz: match file.sensor.sample_rate_hz {
                Some(r) if !(r.is_finite() && r > 0.0) => {
                    return Err(Invalid::new(
                        "sensor.sample_rate_hz",
                        r,
                        "must be finite and > 0",
                    ));
                }
                Some(r) => Some(r),
                None => preset.map(|p| p.sample_rate_hz.0),
            },
            sensor_file: file.sensor.file.clone().map(|path| spec::SensorFileTerms {
                path,
                keys: file.sensor.file_terms.iter().map(|t| t.key()).collect(),
            }),
            plots: file.output.plots.unwrap_or(true),
            others,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(text: &str) -> Result<Study, ConfigError> {
        StudyFile::parse(text, "c.toml")?.study(true)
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

    /// `set` and `given` reach the same place for every parameter: a
    /// parameter either match leaves out fails here.
    #[test]
    fn every_param_is_set_and_given() {
        for (i, p) in Param::ALL.into_iter().enumerate() {
            let mut f = StudyFile::default();
            let v = Values::One(1.5 + i as f64);
            f.set(p, v.clone());
            assert_eq!(f.given(p), Some(v), "{}", p.key());
            for q in Param::ALL.into_iter().filter(|&q| q != p) {
                assert_ne!(
                    f.given(q),
                    Some(Values::One(1.5 + i as f64)),
                    "{} set {}",
                    p.key(),
                    q.key()
                );
            }
        }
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

    /// A noise density in °/s/√Hz is 60 °/√h: one value, a list and a
    /// range (its ends and step scaled, its count kept).
    #[test]
    fn arw_density_becomes_deg_rt_h() {
        let arw = |t: &str| {
            StudyFile::parse(&format!("[sensor]\narw_deg_s_rt_hz = {t}\n"), "c")
                .unwrap()
                .sensor
        };
        let s = arw("0.5");
        assert_eq!(s.arw_deg_rt_h, Some(Values::One(30.0)));
        assert_eq!(s.arw_deg_s_rt_hz, None);
        assert_eq!(
            arw("[0.25, 1]").arw_deg_rt_h,
            Some(Values::List(vec![15.0, 60.0]))
        );
        let r = arw("{ from = 0.5, to = 1, step = 0.25 }")
            .arw_deg_rt_h
            .unwrap();
        assert_eq!(r.expand("k").unwrap(), vec![30.0, 45.0, 60.0]);
        let r = arw("{ from = 0, to = 1, count = 3 }").arw_deg_rt_h.unwrap();
        assert_eq!(r.expand("k").unwrap(), vec![0.0, 30.0, 60.0]);
        let e = StudyFile::parse("[sensor]\narw_deg_s_rt_hz = 1\narw_deg_rt_h = 60\n", "c")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("sensor.arw_deg_s_rt_hz = given: sensor.arw_deg_rt_h is given too"),
            "{e}"
        );
    }

    /// Without `estimators`, eq7 and eq9 where the scan serves both, else
    /// every estimator it serves.
    #[test]
    fn default_estimators_follow_the_scan() {
        use crate::estimators::EstimatorId::*;
        let names = |scan: &str| {
            study(&format!("{GRID}[scan]\n{scan}\n"))
                .map(|s| s.estimators().to_vec())
                .map_err(|e| e.to_string())
        };
        assert_eq!(names("kind = \"paper\""), Ok(vec![Eq7, Eq9]));
        assert_eq!(names("kind = \"two_position\""), Ok(vec![Eq2, TwoPosAz]));
        assert_eq!(
            names("kind = \"ring\"\nring_positions = 8\nvertical = false"),
            Ok(vec![Eq2, Eq5, Eq7, Eq7Arctg, LsqAz, TwoPosAz])
        );
        let e = names("kind = \"custom\"\npositions = [[45, 0]]").unwrap_err();
        assert!(
            e.starts_with("estimators = missing: no estimator can read this scan"),
            "{e}"
        );
    }

    #[test]
    fn cells_are_a_mixed_radix_product() {
        let s = study(&format!(
            "{GRID}[sensor]\nnoise_deg_h = [0.1, 0.2, 0.3]\nscale_factor = [1, 2]\n"
        ))
        .unwrap();
        assert_eq!(s.n_cells(), 2 * 3 * 2);
        let swept: Vec<_> = s.swept().map(|(p, _)| p.key()).collect();
        assert_eq!(swept, ["sensor.scale_factor", "sensor.noise_deg_h"]);
        let c = s.cell(7); // k index 1 (7 / 6), noise index 0 ((7 / 2) % 3 = 0), lat 1, az 0
        assert_eq!(
            (c[Param::ScaleFactor], c[Param::Noise], c.lat_deg),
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
        assert!(StudyFile::default().study(true).is_err());
    }
}
