//! A study's typed, validated specification, and the model objects each of
//! its cells is built from.
//!
//! The file format lives in [`crate::io::study_file`], which parses a TOML
//! study and validates it into a [`Study`] once. Everything a study can
//! sweep is a [`Param`], declared in one table: its key, its human name and
//! unit, and the values it admits. A study is the Cartesian product of
//! every parameter's values with the latitude × azimuth grid; [`Study::cell`]
//! finds a cell's values by mixed-radix indexing, and the methods below
//! build its sensor, instrument, schedule and reading model.

use std::ops::{Index, IndexMut};
use std::sync::Arc;

use serde::Serialize;
use thiserror::Error;

use crate::estimators::{Estimator, EstimatorId};
use crate::model::covariance::Covariance;
use crate::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S, Latitude};
use crate::model::imperfections::{
    self, Admits, ErrorSpec, MAX_DENSE_READINGS, Role, ScanErrors, Schedule, SensorErrors, Term,
    presets,
};
use crate::model::instrument::{Instrument, MountedSensor};
use crate::model::reading::ReadingModel;
use crate::model::scan::{PaperPosition, Position, Scan};
use crate::model::sensor::{Calibration, CalibrationErrors, Sensor};
use crate::num::show::Short;

/// Most cells a study may have.
pub const MAX_CELLS: u64 = 1_000_000;

/// Default dwell per position, s.
pub const DEFAULT_DWELL_S: f64 = 60.0;
/// Default transition between positions, s.
pub const DEFAULT_TRANSITION_S: f64 = 10.0;

/// A value outside what its key admits: `key = value: allowed`.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{key} = {value}: {allowed}")]
pub struct Invalid {
    /// The key or flag, e.g. `sensor.scale_factor`.
    pub key: String,
    /// The offending value.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl Invalid {
    /// `key = value: allowed`; numbers are shown briefly ([`Short`]).
    pub fn new(key: impl Into<String>, value: impl Shown, allowed: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            value: value.shown(),
            allowed: allowed.into(),
        }
    }
}

/// A value as an [`Invalid`] message shows it: numbers through [`Short`]
/// (no 300-digit decimals), everything else as it prints.
pub trait Shown {
    /// The text of the value.
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        Short(*self).to_string()
    }
}

impl<T: Shown + ?Sized> Shown for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

macro_rules! shown_as_displayed {
    ($($t:ty),*) => {
        $(impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        })*
    };
}

shown_as_displayed!(str, String, i64, u64, usize, EstimatorId);

/// What values a parameter admits, beyond being finite.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    Any,
    NonZero,
    NonNegative,
    Positive,
    /// A believed scale factor of the true sign: a relative error > −10⁶ ppm.
    AbovePpmFloor,
    /// A ring size: an integer in 3..=[`MAX_RING_POSITIONS`].
    RingSize,
    /// A maytag scan's flips: an integer in 1..=[`MAX_FLIPS`].
    FlipCount,
}

impl Rule {
    /// The rule of an error term.
    const fn of(a: Admits) -> Rule {
        match a {
            Admits::Any => Rule::Any,
            Admits::NonNegative => Rule::NonNegative,
        }
    }

    fn check(self, key: &str, x: f64) -> Result<(), Invalid> {
        let bad = |allowed: &str| Err(Invalid::new(key, x, allowed));
        match self {
            Rule::NonZero if x == 0.0 => bad("must be finite and non-zero"),
            Rule::NonNegative if x < 0.0 => bad("must be finite and >= 0"),
            Rule::Positive if x <= 0.0 => bad("must be finite and > 0"),
            Rule::AbovePpmFloor if x <= -1e6 => {
                bad("must be > -1000000 (a believed k of the true sign)")
            }
            Rule::RingSize
                if x.fract() != 0.0 || !(3.0..=MAX_RING_POSITIONS as f64).contains(&x) =>
            {
                bad(&format!("must be an integer in 3..={MAX_RING_POSITIONS}"))
            }
            Rule::FlipCount if x.fract() != 0.0 || !(1.0..=MAX_FLIPS as f64).contains(&x) => {
                bad(&format!("must be an integer in 1..={MAX_FLIPS}"))
            }
            _ => Ok(()),
        }
    }
}

/// Declares the sweepable parameters in cell-index order (the first
/// varies slowest): the rows before the error terms, every term of the
/// error table ([`Term`], whose key, label and rule are the term's), and
/// the rows after them.
macro_rules! params {
    (
        lead { $($(#[$ldoc:meta])* $lvar:ident = $lkey:literal, $llabel:literal, $lrule:ident, $ldefault:expr;)* }
        terms { $($(#[$tdoc:meta])* $tvar:ident)* }
        tail { $($(#[$rdoc:meta])* $rvar:ident = $rkey:literal, $rlabel:literal, $rrule:ident, $rdefault:expr;)* }
    ) => {
        /// A numeric study parameter that takes one value, a list or a range.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Param {
            $($(#[$ldoc])* $lvar,)*
            $($(#[$tdoc])* $tvar,)*
            $($(#[$rdoc])* $rvar,)*
        }

        impl Param {
            /// Every parameter, in cell-index order.
            pub const ALL: [Param; [$(Param::$lvar,)* $(Param::$tvar,)* $(Param::$rvar,)*].len()] =
                [$(Param::$lvar,)* $(Param::$tvar,)* $(Param::$rvar,)*];
            /// The number of parameters.
            pub const COUNT: usize = Self::ALL.len();

            /// The error term it is, if it is one.
            pub const fn term(self) -> Option<Term> {
                match self {
                    $(Param::$tvar => Some(Term::$tvar),)*
                    $(Param::$lvar)|* | $(Param::$rvar)|* => None,
                }
            }

            /// The parameter of an error term.
            pub const fn of_term(t: Term) -> Param {
                match t {
                    $(Term::$tvar => Param::$tvar,)*
                }
            }

            /// The study key, e.g. `sensor.noise_deg_h`.
            pub const fn key(self) -> &'static str {
                match self {
                    $(Param::$lvar => $lkey,)*
                    $(Param::$tvar => Term::$tvar.key(),)*
                    $(Param::$rvar => $rkey,)*
                }
            }

            /// Its name and unit for plots and tables, e.g. `noise σ (°/h)`.
            pub const fn label(self) -> &'static str {
                match self {
                    $(Param::$lvar => $llabel,)*
                    $(Param::$tvar => Term::$tvar.label(),)*
                    $(Param::$rvar => $rlabel,)*
                }
            }

            fn rule(self) -> Rule {
                match self {
                    $(Param::$lvar => Rule::$lrule,)*
                    $(Param::$tvar => Rule::of(Term::$tvar.admits()),)*
                    $(Param::$rvar => Rule::$rrule,)*
                }
            }

            /// Its value where a study does not set it (and no preset does):
            /// zero for every error term.
            pub fn default_value(self) -> f64 {
                match self {
                    $(Param::$lvar => $ldefault,)*
                    $(Param::$tvar => 0.0,)*
                    $(Param::$rvar => $rdefault,)*
                }
            }
        }
    };
}

/// The generator of [`Param`] for the error table
/// ([`imperfections::terms`]): the study's own parameters around its terms.
macro_rules! define_params {
    (
        sensor { $( $(#[doc = $sdoc:literal])+ $svar:ident = $sfield:ident:
            $sname:literal, $sunit:literal, $sadmits:ident, $srole:ident, $ssi:expr; )+ }
        scan { $( $(#[doc = $gdoc:literal])+ $gvar:ident = $gfield:ident:
            $gname:literal, $gunit:literal, $gadmits:ident, $grole:ident, $gsi:expr; )+ }
    ) => {
        params! {
            lead {
                /// True zero offset `U0`, °/h.
                Bias = "sensor.bias_deg_h", "zero offset U0 (°/h)", Any, 0.0;
                /// True scale factor `k`.
                ScaleFactor = "sensor.scale_factor", "scale factor k", NonZero, 1.0;
                /// σ of one reading, °/h.
                Noise = "sensor.noise_deg_h", "noise σ per reading (°/h)", NonNegative, 0.0;
                /// Believed − true zero offset, °/h.
                BiasError = "calibration.bias_error_deg_h", "zero-offset calibration error (°/h)", Any, 0.0;
                /// Believed − true scale factor, ppm.
                ScaleFactorError = "calibration.scale_factor_error_ppm", "scale-factor calibration error (ppm)", AbovePpmFloor, 0.0;
                /// Believed − true latitude, degrees.
                LatError = "calibration.lat_error_deg", "latitude calibration error (°)", Any, 0.0;
                /// Supplied − true azimuth for eq. (8), degrees.
                AzError = "calibration.az_error_deg", "supplied-azimuth error (°)", Any, 0.0;
                /// Horizontal positions of a ring scan.
                RingPositions = "scan.ring_positions", "ring positions", RingSize, 0.0;
            }
            terms {
                $( $(#[doc = $sdoc])+ $svar )+
                $( $(#[doc = $gdoc])+ $gvar )+
            }
            tail {
                /// Dwell per position, s.
                Dwell = "schedule.dwell_s", "dwell per position (s)", Positive, DEFAULT_DWELL_S;
                /// Transition between positions, s.
                Transition = "schedule.transition_s", "transition (s)", NonNegative, DEFAULT_TRANSITION_S;
                /// 180° flips of a maytag scan.
                Flips = "scan.flips", "maytag flips", FlipCount, 0.0;
                /// A carousel's table rate, °/s (negative: turning West).
                CarouselRate = "scan.rate_deg_s", "carousel table rate (°/s)", NonZero, 0.0;
                /// A carousel's samples per second.
                SampleRate = "schedule.sample_rate_hz", "carousel sample rate (Hz)", Positive, 0.0;
                /// How long a carousel turns, s.
                Duration = "schedule.duration_s", "carousel duration (s)", Positive, 0.0;
            }
        }
    };
}

imperfections::terms::error_terms!(define_params);

impl Param {
    /// The parameters that shape the scan: a ring's size, a maytag scan's
    /// flips, a carousel's rate, sample rate and duration.
    pub const SHAPE: [Param; 5] = [
        Param::RingPositions,
        Param::Flips,
        Param::CarouselRate,
        Param::SampleRate,
        Param::Duration,
    ];

    /// The scan kind it shapes, if it shapes one ([`Self::SHAPE`]): on
    /// another kind it has no value (0, unchecked).
    pub const fn shapes(self) -> Option<ScanKind> {
        match self {
            Param::RingPositions => Some(ScanKind::Ring),
            Param::Flips => Some(ScanKind::Maytag),
            Param::CarouselRate | Param::SampleRate | Param::Duration => Some(ScanKind::Carousel),
            _ => None,
        }
    }

    /// Whether it has a value on a scan of `kind`.
    pub fn applies_to(self, kind: ScanKind) -> bool {
        self.shapes().is_none_or(|k| k == kind)
    }

    /// The parameter with this study key.
    ///
    /// ```
    /// use gyrolat::studies::spec::Param;
    /// assert_eq!(Param::from_key("sensor.noise_deg_h"), Some(Param::Noise));
    /// assert_eq!(Param::from_key("sensor.noise"), None);
    /// ```
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.key() == key)
    }

    /// The value a sensor preset's errors give this parameter, if it is
    /// one of the sensor's errors.
    pub fn preset_value(self, e: &SensorErrors) -> Option<f64> {
        self.term().and_then(|t| t.of_sensor(e))
    }

    /// Checks one value against what the parameter admits.
    pub fn check(self, x: f64) -> Result<(), Invalid> {
        if !x.is_finite() {
            return Err(Invalid::new(self.key(), x, "must be finite"));
        }
        self.rule().check(self.key(), x)
    }
}

/// One `T` per [`Param`], indexed by it.
#[derive(Debug, Clone, PartialEq)]
pub struct PerParam<T>([T; Param::COUNT]);

impl<T> PerParam<T> {
    /// `f(p)` for every parameter.
    pub fn from_fn(mut f: impl FnMut(Param) -> T) -> Self {
        Self(Param::ALL.map(&mut f))
    }

    /// Every parameter with its entry, in cell-index order.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = (Param, &T)> {
        Param::ALL.into_iter().zip(self.0.iter())
    }
}

impl<T> Index<Param> for PerParam<T> {
    type Output = T;
    fn index(&self, p: Param) -> &T {
        &self.0[p as usize]
    }
}

impl<T> IndexMut<Param> for PerParam<T> {
    fn index_mut(&mut self, p: Param) -> &mut T {
        &mut self.0[p as usize]
    }
}

/// Which scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScanKind {
    /// The paper's six positions 1..6.
    #[default]
    Paper,
    /// Positions 1, 3, 4, 5: what (7) and (9) need.
    Paper4,
    /// Positions 1 and 3 (`A`, `A + 180°`): the two-position north finder
    /// (`two_pos_az`, and `eq2`).
    #[serde(rename = "two_position")]
    TwoPosition,
    /// `ring_positions` horizontal positions, plus up and down if `vertical`.
    Ring,
    /// A list of positions.
    Custom,
    /// Maytagging: `flips` 180° flips, positions alternating between `A`
    /// and `A + 180°` (`two_pos_az` over every visit).
    Maytag,
    /// Continuous rotation at `rate_deg_s`, sampled at
    /// `[schedule] sample_rate_hz` for `[schedule] duration_s`
    /// (`carousel_az`).
    Carousel,
}

impl ScanKind {
    /// Its name in a study file, e.g. `two_position`.
    pub fn name(self) -> &'static str {
        match self {
            ScanKind::Paper => "paper",
            ScanKind::Paper4 => "paper4",
            ScanKind::TwoPosition => "two_position",
            ScanKind::Ring => "ring",
            ScanKind::Custom => "custom",
            ScanKind::Maytag => "maytag",
            ScanKind::Carousel => "carousel",
        }
    }
}

/// Most samples a carousel may take (its cells are `O(n)` in time and
/// memory on the reduced path; a run's memory is checked up front).
pub const MAX_CAROUSEL_SAMPLES: usize = 10_000_000;
/// Bytes a cell holds per reading besides any dense matrix (see
/// [`Study::cell_bytes`]).
pub const BYTES_PER_READING: u64 = 800;
/// Most horizontal positions of a ring.
pub const MAX_RING_POSITIONS: usize = 1_000_000;
/// Most flips of a maytag scan.
pub const MAX_FLIPS: usize = 1000;

/// The scan's shape (its gimbal errors are parameters).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanSpec {
    /// Which scan.
    pub kind: ScanKind,
    /// For a ring: add up and down.
    pub vertical: bool,
    /// For a custom scan: `[azimuth offset, elevation]` pairs, degrees.
    pub positions: Vec<[f64; 2]>,
}

/// The schedule's shape (its dwell and transition, and a carousel's
/// sample rate and duration, are parameters).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScheduleSpec {
    /// Per-position multipliers of the dwell, if given.
    pub dwell_factors: Option<Vec<f64>>,
    /// Visiting order as scan position numbers 1..=n, if given.
    pub order: Option<Vec<i64>>,
}

/// A carousel's number of samples, `duration_s · sample_rate_hz`, checked:
/// a whole number in 3..=[`MAX_CAROUSEL_SAMPLES`], and less than 180° of
/// turn per sample at `rate_deg_s`.
pub fn carousel_samples(
    rate_deg_s: f64,
    sample_rate_hz: f64,
    duration_s: f64,
) -> Result<usize, Invalid> {
    let n = duration_s * sample_rate_hz;
    if !(3.0..=MAX_CAROUSEL_SAMPLES as f64).contains(&n.round()) || (n - n.round()).abs() > 1e-9 * n
    {
        return Err(Invalid::new(
            "schedule.duration_s",
            duration_s,
            format!(
                "times schedule.sample_rate_hz = {} gives {} samples: must be a whole number in 3..={MAX_CAROUSEL_SAMPLES}",
                Short(sample_rate_hz),
                Short(n),
            ),
        ));
    }
    if (rate_deg_s / sample_rate_hz).abs() >= 180.0 {
        return Err(Invalid::new(
            "scan.rate_deg_s",
            rate_deg_s,
            format!(
                "turns {}° per sample at schedule.sample_rate_hz = {}: must be less than 180° (at 180° the samples point two ways only)",
                Short(rate_deg_s / sample_rate_hz),
                Short(sample_rate_hz)
            ),
        ));
    }
    Ok(n.round() as usize)
}

/// A sensor beside the primary on the same gimbal (`[[sensors]]`): its
/// mounting in the table frame and its own errors (every `[sensor]` term;
/// the gimbal's are the study's `[scan]`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OtherSensor {
    /// Mounting azimuth in the table frame, degrees (90: the table's y axis).
    pub az_deg: f64,
    /// Mounting elevation, degrees.
    pub elev_deg: f64,
    /// True zero offset, °/h.
    pub bias_deg_h: f64,
    /// True scale factor.
    pub scale_factor: f64,
    /// σ of one reading, °/h.
    pub noise_deg_h: f64,
    /// Its sensor errors, in the study's units.
    pub errors: SensorErrors,
    /// The sensor grade whose budget filled the error keys the table does
    /// not give, if one.
    pub preset: Option<String>,
}

/// Most sensors beside the primary.
pub const MAX_OTHER_SENSORS: usize = 15;
/// Most readings (positions × sensors) of an instrument with `[[sensors]]`:
/// its covariance is dense.
pub const MAX_READINGS: usize = 4096;

/// `primary` along the table's x axis and `others` beside it, on `scan`.
pub fn instrument_of(
    primary: Sensor,
    scan: Scan,
    others: &[OtherSensor],
) -> Result<Instrument, crate::model::earth::ModelError> {
    if others.is_empty() {
        return Ok(Instrument::single(primary, scan));
    }
    let mut v = vec![MountedSensor::primary(primary)];
    for o in others {
        v.push(MountedSensor::mounted(
            Sensor::new(o.bias_deg_h, o.scale_factor)?,
            o.az_deg,
            o.elev_deg,
        )?);
    }
    Instrument::new(v, scan)
}

/// The errors of `others`, per-reading noise in internal units.
pub fn other_errors_of(others: &[OtherSensor]) -> Vec<imperfections::OtherErrors> {
    others
        .iter()
        .map(|o| imperfections::OtherErrors {
            noise_rad_s: o.noise_deg_h * DEG_PER_H,
            errors: o.errors,
        })
        .collect()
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

/// Where one cell sits in the study.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPoint {
    /// Cell index.
    pub index: u64,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// The value of every parameter.
    pub values: PerParam<f64>,
}

impl Index<Param> for CellPoint {
    type Output = f64;
    fn index(&self, p: Param) -> &f64 {
        &self.values[p]
    }
}

/// A study as read, not yet validated: what [`Study::new`] checks.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyParts {
    /// Master seed.
    pub seed: u64,
    /// Trials per cell (0: first order only, no Monte Carlo).
    pub trials: u64,
    /// Estimators, without duplicates (empty: the scan's defaults,
    /// [`Study::default_estimators`]).
    pub estimators: Vec<EstimatorId>,
    /// Latitudes, degrees.
    pub lat_deg: Vec<f64>,
    /// Azimuths, degrees.
    pub az_deg: Vec<f64>,
    /// Every parameter's values (at least one each, each checked).
    pub params: PerParam<Vec<f64>>,
    /// The scan's shape.
    pub scan: ScanSpec,
    /// The schedule's shape.
    pub schedule: ScheduleSpec,
    /// The sensor preset the errors came from, if one.
    pub preset: Option<String>,
    /// The rate the sensor's readings come at, Hz, if known (`[sensor]
    /// sample_rate_hz`, its sensor file's or its preset's).
    pub sensor_rate_hz: Option<f64>,
    /// The sensor file that gave error terms, and the terms it gave (those
    /// no table, flag or earlier file had set), if one.
    pub sensor_file: Option<SensorFileTerms>,
    /// Write plots.
    pub plots: bool,
    /// Sensors beside the primary (`[[sensors]]`), none for the paper's instrument.
    pub others: Vec<OtherSensor>,
}

/// Which error terms a sensor file gave a study: what `point`, `dwell` and
/// `schemes` report, so that a term the file left out (an undetermined
/// one, which `allan` does not write) is seen to be absent, not zero by
/// the file's word.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorFileTerms {
    /// The file, as given.
    pub path: String,
    /// The study keys of the terms it gave, in table order.
    pub keys: Vec<&'static str>,
}

impl SensorFileTerms {
    /// One line for a report: the file and its terms.
    pub fn line(&self) -> String {
        format!(
            "sensor file {}: gave {}; every other error term is the study's, a preset's or a flag's, else 0",
            self.path,
            if self.keys.is_empty() {
                "no term (each was set already)".to_string()
            } else {
                self.keys.join(", ")
            }
        )
    }
}

/// A validated study: made by [`Study::new`] only, so every study a
/// command runs has passed its checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    seed: u64,
    trials: u64,
    estimators: Vec<EstimatorId>,
    lat_deg: Vec<f64>,
    az_deg: Vec<f64>,
    params: PerParam<Vec<f64>>,
    scan: ScanSpec,
    schedule: ScheduleSpec,
    preset: Option<String>,
    sensor_rate_hz: Option<f64>,
    sensor_file: Option<SensorFileTerms>,
    plots: bool,
    others: Vec<OtherSensor>,
}

impl Study {
    /// Validates `p`: the cell cap, every parameter's values, and that
    /// every estimator can read every scan of the study along its schedule
    /// (without estimators, the scan's defaults).
    pub fn new(p: StudyParts) -> Result<Self, Invalid> {
        for (param, values) in p.params.iter() {
            if values.is_empty() {
                return Err(Invalid::new(param.key(), "[]", "needs at least one value"));
            }
            if param.applies_to(p.scan.kind) {
                for &x in values {
                    param.check(x)?;
                }
            }
        }
        if p.lat_deg.is_empty() || p.az_deg.is_empty() {
            return Err(Invalid::new(
                "grid",
                "[]",
                "needs at least one latitude and azimuth",
            ));
        }
        let mut study = Study {
            seed: p.seed,
            trials: p.trials,
            estimators: p.estimators,
            lat_deg: p.lat_deg,
            az_deg: p.az_deg,
            params: p.params,
            scan: p.scan,
            schedule: p.schedule,
            preset: p.preset,
            sensor_rate_hz: p.sensor_rate_hz,
            sensor_file: p.sensor_file,
            plots: p.plots,
            others: p.others,
        };
        if study.estimators.is_empty() {
            study.estimators = study.default_estimators()?;
        }
        study.validated()
    }

    /// Master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Trials per cell (0: first order only).
    pub fn trials(&self) -> u64 {
        self.trials
    }

    /// The same study with `trials` trials per cell (0: first order only,
    /// no Monte Carlo).
    pub fn with_trials(mut self, trials: u64) -> Self {
        self.trials = trials;
        self
    }

    /// Estimators, without duplicates.
    pub fn estimators(&self) -> &[EstimatorId] {
        &self.estimators
    }

    /// Latitudes of the grid, degrees.
    pub fn lat_deg(&self) -> &[f64] {
        &self.lat_deg
    }

    /// Azimuths of the grid, degrees (reduced mod 360).
    pub fn az_deg(&self) -> &[f64] {
        &self.az_deg
    }

    /// The values of parameter `p` (at least one).
    pub fn values(&self, p: Param) -> &[f64] {
        &self.params[p]
    }

    /// The scan's shape.
    pub fn scan_spec(&self) -> &ScanSpec {
        &self.scan
    }

    /// The schedule's shape.
    pub fn schedule_spec(&self) -> &ScheduleSpec {
        &self.schedule
    }

    /// The rate the sensor's readings come at, Hz, if the study knows it
    /// (`[sensor] sample_rate_hz`, its sensor file's or its preset's).
    pub fn sensor_rate_hz(&self) -> Option<f64> {
        self.sensor_rate_hz
    }

    /// The sensor preset the errors came from, if one.
    pub fn preset(&self) -> Option<&str> {
        self.preset.as_deref()
    }

    /// The sensor file that gave error terms, and which, if one.
    pub fn sensor_file(&self) -> Option<&SensorFileTerms> {
        self.sensor_file.as_ref()
    }

    /// Whether to write plots.
    pub fn plots(&self) -> bool {
        self.plots
    }

    /// Sensors beside the primary (`[[sensors]]`).
    pub fn others(&self) -> &[OtherSensor] {
        &self.others
    }

    /// This study's sensor on another set-up: the scan and schedule shapes,
    /// one value of each parameter in `values` (the dwell, the scan's
    /// shape), and the estimators. For the scheme comparison, which builds
    /// each set-up's cells and skips those that fail; not validated again
    /// here.
    pub(crate) fn on_setup(
        &self,
        scan: ScanSpec,
        schedule: ScheduleSpec,
        values: &[(Param, f64)],
        estimators: &[EstimatorId],
    ) -> Self {
        let mut study = self.clone();
        study.scan = scan;
        study.schedule = schedule;
        for &(p, v) in values {
            study.params[p] = vec![v];
        }
        study.estimators = estimators.to_vec();
        study
    }
}

impl Study {
    /// Checks what needs the whole study: the cell cap, and that every
    /// estimator can read every scan of the study along its schedule.
    fn validated(self) -> Result<Self, Invalid> {
        let n = self.n_cells_f64();
        if n > MAX_CELLS as f64 {
            return Err(Invalid::new(
                "grid",
                format!("{n} cells ({})", self.shape()),
                format!("at most {MAX_CELLS} cells per study"),
            ));
        }
        for c in self.shapes() {
            let scan = self.scan(&c)?;
            let readings = scan.len() * (1 + self.others.len());
            if !self.others.is_empty() && readings > MAX_READINGS {
                return Err(Invalid::new(
                    "sensors",
                    format!("{} tables", self.others.len()),
                    format!(
                        "{} positions × {} sensors = {readings} readings: at most {MAX_READINGS}",
                        scan.len(),
                        1 + self.others.len()
                    ),
                ));
            }
            self.schedule(&c, scan.len())?;
            if readings > MAX_DENSE_READINGS && self.first_non_white().is_some() {
                self.reduced_only(readings)?;
            }
            for &id in &self.estimators {
                self.bind_probe(id, &scan).map_err(|e| {
                    Invalid::new(
                        "estimators",
                        id,
                        format!("{e} (scan.kind = {})", self.scan.kind.name()),
                    )
                })?;
            }
        }
        Ok(self)
    }

    /// For a scan of `n` correlated readings, more than a dense covariance
    /// is held for: every term and estimator must let the cells draw only
    /// linear combinations of the readings (the reduced path).
    pub(crate) fn reduced_only(&self, n: usize) -> Result<(), Invalid> {
        let why = format!(
            "the scan gives {n} correlated readings: above {MAX_DENSE_READINGS} only linear combinations of them are drawn (the reduced path)"
        );
        for t in Term::ALL.into_iter().filter(|t| t.needs_every_reading()) {
            let p = Param::of_term(t);
            if let Some(&v) = self.params[p].iter().find(|&&v| v != 0.0) {
                return Err(Invalid::new(
                    p.key(),
                    v,
                    format!("needs every reading drawn, and {why}"),
                ));
            }
        }
        // Generalised least squares weighs by Σ⁻¹ through conjugate
        // gradients there (`LinearLsq::generalised_structured`), a fixed
        // map like the other least squares.
        for &id in &self.estimators {
            if id.kernel_form() != crate::estimators::KernelForm::RateMap {
                return Err(Invalid::new(
                    "estimators",
                    id,
                    format!(
                        "needs every reading it reads drawn, and {why}; lsq_*, gls_* and carousel_az run at any size"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Binds `id` to a one-sensor instrument on `scan`: whether the scan
    /// serves it (the sensor, calibration and, for generalised least
    /// squares, a positive-definite covariance do not matter for that).
    fn bind_probe(
        &self,
        id: EstimatorId,
        scan: &Scan,
    ) -> Result<Estimator, crate::estimators::SetupError> {
        let ins = self
            .instrument(Sensor::ideal(), scan.clone())
            .map_err(|_| crate::estimators::SetupError::Degenerate(id))?;
        let cal = Calibration::perfect(
            &Sensor::ideal(),
            Latitude::from_deg(10.0).expect("valid"),
            0.0,
        );
        let white = Covariance::independent("white", &vec![1.0; ins.n_readings()]);
        Estimator::for_readings(id, &ins, cal, &white)
    }

    /// Every estimator that every scan of the study serves, in report order.
    pub fn served_estimators(&self) -> Result<Vec<EstimatorId>, Invalid> {
        // Shape by shape: one scan alive at a time (a long carousel's is
        // large).
        let mut served = EstimatorId::ALL.to_vec();
        for c in self.shapes() {
            let scan = self.scan(&c)?;
            served.retain(|&id| self.bind_probe(id, &scan).is_ok());
        }
        Ok(served)
    }

    /// The estimators of a study that names none: (7) and (9) where the
    /// scan serves both, else every estimator it serves but generalised
    /// least squares, which a study names (with equal dwells and white
    /// noise it repeats `lsq_*`).
    pub fn default_estimators(&self) -> Result<Vec<EstimatorId>, Invalid> {
        let mut served = self.served_estimators()?;
        served.retain(|id| !id.is_generalised());
        let paper = [EstimatorId::Eq7, EstimatorId::Eq9];
        if paper.iter().all(|id| served.contains(id)) {
            Ok(paper.to_vec())
        } else if served.is_empty() {
            Err(Invalid::new(
                "estimators",
                "missing",
                format!(
                    "no estimator can read this scan (scan.kind = {}): give positions that one serves",
                    self.scan.kind.name()
                ),
            ))
        } else {
            Ok(served)
        }
    }

    fn n_cells_f64(&self) -> f64 {
        self.params
            .iter()
            .map(|(_, v)| v.len() as f64)
            .product::<f64>()
            * self.lat_deg.len() as f64
            * self.az_deg.len() as f64
    }

    fn shape(&self) -> String {
        let mut parts = vec![
            format!("lat {}", self.lat_deg.len()),
            format!("az {}", self.az_deg.len()),
        ];
        for (p, v) in self.swept() {
            parts.push(format!("{} {}", p.key(), v.len()));
        }
        parts.join(" x ")
    }

    /// Checks latitude `lat_deg` (a key's value) and the believed latitude
    /// of every latitude error of the study there.
    pub fn location(&self, key: &str, lat_deg: f64) -> Result<Latitude, Invalid> {
        let lat = latitude(key, lat_deg)?;
        for &e in &self.params[Param::LatError] {
            believed_latitude(lat_deg, e)?;
        }
        Ok(lat)
    }

    /// Peak bytes of one cell while it is built and run on `threads`
    /// threads (what a sweep holds per cell in flight): per reading, its
    /// geometry, schedule, structured covariance parts, sensitivities and
    /// estimator maps ([`BYTES_PER_READING`], measured: 635 MB for a
    /// 10⁶-sample carousel with the tactical FOG preset); for correlated
    /// errors over at most [`MAX_DENSE_READINGS`] readings their dense
    /// covariance, its Cholesky factor and the temporaries of building
    /// them, `(sources + 4)·n²` doubles (measured: 9·n² for the tactical
    /// FOG preset); and each thread's batch of readings where they are
    /// drawn one by one (above [`MAX_DENSE_READINGS`] readings only for
    /// the estimators evaluated trial by trial: least squares takes the
    /// reduced path, a closed form draws its few readings).
    pub fn cell_bytes(&self, threads: usize) -> u64 {
        let n = self
            .shapes()
            .iter()
            .map(|c| self.scan_len(c).unwrap_or(0))
            .max()
            .unwrap_or(0) as u64
            * (1 + self.others.len() as u64);
        let any = |p: Param| self.params[p].iter().any(|&v| v != 0.0);
        let random = Term::ALL
            .into_iter()
            .filter(|&t| t.role() == Role::Random && any(Param::of_term(t)))
            .count();
        let sources = (random + usize::from(any(Param::Noise))) as u64;
        let white = self.first_non_white().is_none()
            && self.others.iter().all(|o| {
                imperfections::errors_are_white(&o.errors, &imperfections::ScanErrors::default())
            });
        let dense = !white && n <= MAX_DENSE_READINGS as u64;
        let batch = self.trials.min(crate::random::BATCH);
        let drawn = n <= MAX_DENSE_READINGS as u64
            || !self.others.is_empty()
            || self
                .estimators
                .iter()
                .any(|id| id.kernel_form() == crate::estimators::KernelForm::PerTrial);
        let readings = if drawn {
            16 * n * batch * threads as u64
        } else {
            0
        };
        let dense_bytes = if dense { (sources + 4) * n * n * 8 } else { 0 };
        4096 + BYTES_PER_READING * n + dense_bytes + readings
    }

    /// The first parameter value that makes a cell's errors more than
    /// white noise ([`imperfections::errors_are_white`]), if any: each
    /// error term is either zero or not, so one value at a time decides.
    pub fn first_non_white(&self) -> Option<(Param, f64)> {
        let mut c = self.cell(0);
        Param::ALL.into_iter().find_map(|p| {
            self.params[p].iter().copied().find_map(|v| {
                c.values = PerParam::from_fn(|q| if q == p { v } else { 0.0 });
                let (sensor, scan) = self.errors(&c);
                let white = imperfections::errors_are_white(&sensor, &scan);
                (!white).then_some((p, v))
            })
        })
    }

    /// Number of cells.
    pub fn n_cells(&self) -> u64 {
        self.n_cells_f64() as u64
    }

    /// The systematic sensor and scan errors that are not zero in every cell.
    pub fn systematic_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = imperfections::systematic_keys()
            .into_iter()
            .filter(|k| {
                Param::from_key(k).is_some_and(|p| self.params[p].iter().any(|&v| v != 0.0))
            })
            .map(String::from)
            .collect();
        // Each `[[sensors]]` table's own, under its name.
        for (i, o) in self.others.iter().enumerate() {
            for t in Term::SYSTEMATIC {
                if t.of_sensor(&o.errors).is_some_and(|v| v != 0.0) {
                    keys.push(format!(
                        "{}.{}",
                        imperfections::sensor_table(i + 1),
                        t.field()
                    ));
                }
            }
        }
        keys
    }

    /// The parameters with more than one value: the sweep's columns.
    pub fn swept(&self) -> impl Iterator<Item = (Param, &[f64])> {
        self.params
            .iter()
            .filter(|(_, v)| v.len() > 1)
            .map(|(p, v)| (p, v.as_slice()))
    }

    /// The first parameter with more than one value, if any (commands that
    /// take one location refuse it).
    pub fn first_swept(&self) -> Option<(Param, usize)> {
        self.swept().next().map(|(p, v)| (p, v.len()))
    }

    /// Cell `index`: parameters outermost (in [`Param::ALL`] order), then
    /// latitude, then azimuth fastest.
    pub fn cell(&self, index: u64) -> CellPoint {
        let mut i = index;
        let az = (i % self.az_deg.len() as u64) as usize;
        i /= self.az_deg.len() as u64;
        let lat = (i % self.lat_deg.len() as u64) as usize;
        i /= self.lat_deg.len() as u64;
        let mut values = PerParam::from_fn(|_| 0.0);
        for (p, v) in self.params.iter().rev() {
            let n = v.len() as u64;
            values[p] = v[(i % n) as usize];
            i /= n;
        }
        CellPoint {
            index,
            lat_deg: self.lat_deg[lat],
            az_deg: self.az_deg[az],
            values,
        }
    }

    /// The scan of cell `c` (its shape parameters, [`Param::SHAPE`]).
    pub fn scan(&self, c: &CellPoint) -> Result<Scan, Invalid> {
        use PaperPosition::*;
        let ring_positions = c[Param::RingPositions];
        Ok(match self.scan.kind {
            ScanKind::Paper => Scan::paper(),
            ScanKind::Paper4 => Scan::paper_subset(&[P1, P3, P4, P5]),
            ScanKind::TwoPosition => Scan::paper_subset(&[P1, P3]),
            ScanKind::Ring => Scan::ring(ring_positions as usize, self.scan.vertical)
                .map_err(|e| Invalid::new("scan.ring_positions", ring_positions, e.to_string()))?,
            ScanKind::Custom => {
                let mut v = Vec::new();
                for (i, &[a, e]) in self.scan.positions.iter().enumerate() {
                    v.push(Position::new(reduce_azimuth_deg(a), e).map_err(|err| {
                        Invalid::new(
                            format!("scan.positions[{i}]"),
                            format!("[{}, {}]", Short(a), Short(e)),
                            err.to_string(),
                        )
                    })?);
                }
                Scan::new(v).map_err(|e| Invalid::new("scan.positions", "[]", e.to_string()))?
            }
            ScanKind::Maytag => Scan::maytag(c[Param::Flips] as usize)
                .map_err(|e| Invalid::new("scan.flips", c[Param::Flips], e.to_string()))?,
            ScanKind::Carousel => {
                let (rate, fs) = (c[Param::CarouselRate], c[Param::SampleRate]);
                Scan::carousel(carousel_samples(rate, fs, c[Param::Duration])?, rate / fs)
                    .map_err(|e| Invalid::new("scan.rate_deg_s", rate, e.to_string()))?
            }
        })
    }

    /// The number of positions of cell `c`'s scan, without building it
    /// where its shape gives it (a ring, a maytag scan, a carousel).
    pub fn scan_len(&self, c: &CellPoint) -> Result<usize, Invalid> {
        Ok(match self.scan.kind {
            ScanKind::Ring => {
                c[Param::RingPositions] as usize + if self.scan.vertical { 2 } else { 0 }
            }
            ScanKind::Maytag => c[Param::Flips] as usize + 1,
            ScanKind::Carousel => carousel_samples(
                c[Param::CarouselRate],
                c[Param::SampleRate],
                c[Param::Duration],
            )?,
            _ => self.scan(c)?.len(),
        })
    }

    /// A cell for every scan shape of the study (every combination of the
    /// values of [`Param::SHAPE`]), the other parameters at cell 0's.
    pub fn shapes(&self) -> Vec<CellPoint> {
        let mut out = vec![self.cell(0)];
        for p in Param::SHAPE {
            out = out
                .into_iter()
                .flat_map(|c| {
                    self.params[p].iter().map(move |&v| {
                        let mut c = c.clone();
                        c.values[p] = v;
                        c
                    })
                })
                .collect();
        }
        out
    }

    /// The instrument: `primary` along the table's x axis and the
    /// `[[sensors]]` beside it, on `scan`.
    pub fn instrument(
        &self,
        primary: Sensor,
        scan: Scan,
    ) -> Result<Instrument, crate::model::earth::ModelError> {
        instrument_of(primary, scan, &self.others)
    }

    /// The errors of the `[[sensors]]` ([`other_errors_of`]).
    pub fn other_errors(&self) -> Vec<imperfections::OtherErrors> {
        other_errors_of(&self.others)
    }

    /// The calibration errors (believed − true) of a cell.
    pub fn calibration_errors(&self, c: &CellPoint) -> CalibrationErrors {
        CalibrationErrors {
            bias_deg_h: c[Param::BiasError],
            scale_factor_ppm: c[Param::ScaleFactorError],
            lat_deg: c[Param::LatError],
            az_deg: c[Param::AzError],
        }
    }

    /// The sensor's and the gimbal's errors in a cell.
    pub fn errors(&self, c: &CellPoint) -> (SensorErrors, ScanErrors) {
        let (mut sensor, mut scan) = (SensorErrors::default(), ScanErrors::default());
        for t in Term::ALL {
            t.set(&mut sensor, &mut scan, c[Param::of_term(t)]);
        }
        (sensor, scan)
    }

    /// The sensor's errors in a cell.
    pub fn sensor_errors(&self, c: &CellPoint) -> SensorErrors {
        self.errors(c).0
    }

    /// The gimbal's errors in a cell.
    pub fn scan_errors(&self, c: &CellPoint) -> ScanErrors {
        self.errors(c).1
    }

    /// The time line of a cell's scan of `n` positions (a carousel's: its
    /// samples back to back, `1/sample_rate_hz` each).
    pub fn schedule(&self, c: &CellPoint, n: usize) -> Result<Schedule, Invalid> {
        let f = &self.schedule;
        if self.scan.kind == ScanKind::Carousel {
            let fs = c[Param::SampleRate];
            return Schedule::uniform(n, 1.0 / fs, 0.0)
                .map_err(|e| Invalid::new("schedule.sample_rate_hz", fs, e.to_string()));
        }
        let dwell = c[Param::Dwell];
        let factors = match &f.dwell_factors {
            None => vec![1.0; n],
            Some(v) if v.len() != n => {
                return Err(Invalid::new(
                    "schedule.dwell_factors",
                    format!("{} values", v.len()),
                    format!("needs one per scan position ({n})"),
                ));
            }
            Some(v) => {
                if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                    return Err(Invalid::new(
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
            Some(o) => {
                let order = o
                    .iter()
                    .map(|&i| {
                        usize::try_from(i)
                            .ok()
                            .filter(|&i| (1..=n).contains(&i))
                            .map(|i| i - 1)
                            .ok_or_else(|| {
                                Invalid::new(
                                    "schedule.order",
                                    i,
                                    format!("must be a scan position number in 1..={n}"),
                                )
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let mut seen = vec![false; n];
                if order.len() != n || order.iter().any(|&i| std::mem::replace(&mut seen[i], true))
                {
                    let list: Vec<String> = o.iter().map(i64::to_string).collect();
                    return Err(Invalid::new(
                        "schedule.order",
                        format!("[{}]", list.join(", ")),
                        format!("must list each of the {n} scan positions 1..={n} once"),
                    ));
                }
                order
            }
        };
        let dwell_s: Vec<f64> = factors.iter().map(|x| x * dwell).collect();
        if let Some(d) = dwell_s.iter().find(|d| !d.is_finite()) {
            return Err(Invalid::new(
                "schedule.dwell_s",
                dwell,
                format!(
                    "times schedule.dwell_factors gives a dwell of {} s: must be finite",
                    Short(*d)
                ),
            ));
        }
        Schedule::new(dwell_s, c[Param::Transition], order)
            .map_err(|e| Invalid::new("schedule.dwell_s", dwell, e.to_string()))
    }

    /// How a cell's readings are drawn: white noise where that is all the
    /// errors add (the paper's case), the full error model otherwise.
    pub fn reading_model(
        &self,
        c: &CellPoint,
        ins: &Instrument,
        spec: &SensorSpec,
        lat: Latitude,
    ) -> Result<Arc<dyn ReadingModel>, Invalid> {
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
    ) -> Result<Arc<dyn ReadingModel>, Invalid> {
        let scan_errors = self.scan_errors(c);
        imperfections::reading_model_of_sensors(
            ins,
            lat,
            c.az_deg,
            &ErrorSpec {
                noise_rad_s: spec.noise_rad_s,
                sensor: &spec.errors,
                scan: &scan_errors,
                schedule,
            },
            &self.other_errors(),
        )
        .map_err(|e| Invalid::new("sensor", "", e.to_string()))
    }

    /// The sensor, noise, instrument and calibration of a cell.
    pub fn model(
        &self,
        c: &CellPoint,
    ) -> Result<(SensorSpec, Instrument, Calibration, Latitude), Invalid> {
        let sensor = Sensor::new(c[Param::Bias], c[Param::ScaleFactor])
            .map_err(|e| Invalid::new("sensor", "", e.to_string()))?;
        let lat = latitude("grid.lat_deg", c.lat_deg)?;
        believed_latitude(c.lat_deg, c[Param::LatError])?;
        let cal = Calibration::with_errors(&sensor, lat, c.az_deg, &self.calibration_errors(c))
            .map_err(|e| Invalid::new("calibration", "", e.to_string()))?;
        let ins = self
            .instrument(sensor, self.scan(c)?)
            .map_err(|e| Invalid::new("sensors", "", e.to_string()))?;
        Ok((
            SensorSpec {
                sensor,
                noise_rad_s: c[Param::Noise] * DEG_PER_H,
                errors: self.sensor_errors(c),
            },
            ins,
            cal,
            lat,
        ))
    }
}

/// The sensor preset `name`, or which presets there are.
pub fn preset(name: &str) -> Result<&'static presets::Preset, Invalid> {
    presets::preset(name).ok_or_else(|| {
        let known: Vec<_> = presets::PRESETS.iter().map(|p| p.name).collect();
        Invalid::new(
            "sensor.preset",
            format!("{name:?}"),
            format!("unknown preset; known: {}", known.join(", ")),
        )
    })
}

/// Validates a latitude key.
pub fn latitude(key: &str, deg: f64) -> Result<Latitude, Invalid> {
    Latitude::from_deg(deg).map_err(|_| Invalid::new(key, deg, "must be finite and in [-90, 90]"))
}

/// Validates an azimuth key: any finite value, taken mod 360
/// ([`reduce_azimuth_deg`]).
pub fn azimuth(key: &str, deg: f64) -> Result<f64, Invalid> {
    if deg.is_finite() {
        Ok(reduce_azimuth_deg(deg))
    } else {
        Err(Invalid::new(key, deg, "must be finite"))
    }
}

/// An azimuth in degrees, mod 360: one turn or more is reduced exactly
/// (the floating-point remainder is exact) into [0, 360) before any
/// conversion to radians, which would keep none of its digits for
/// |A| ≳ 10¹⁴; less than one turn is used as given, bit for bit.
///
/// ```
/// use gyrolat::studies::spec::reduce_azimuth_deg;
/// assert_eq!(reduce_azimuth_deg(-57.0), -57.0);
/// assert_eq!(reduce_azimuth_deg(395824185999390.0), 30.0); // 360·2⁴⁰ + 30
/// assert_eq!(reduce_azimuth_deg(-720.0).to_bits(), 0.0f64.to_bits());
/// assert!((0.0..360.0).contains(&reduce_azimuth_deg(-1e300)));
/// ```
pub fn reduce_azimuth_deg(deg: f64) -> f64 {
    if deg.abs() < 360.0 {
        return deg;
    }
    let r = deg.rem_euclid(360.0);
    // A remainder just below 0 rounds to 360 when it is moved up; +0.0 turns −0 into 0.
    (if r == 360.0 { 0.0 } else { r }) + 0.0
}

/// An angle error in degrees (believed − true), mod 360: outside
/// [−180, 180) it is reduced exactly into that range, so that first-order
/// terms, linear in the error, see the small error it is; inside, it is
/// used as given.
///
/// ```
/// use gyrolat::studies::spec::reduce_angle_error_deg;
/// assert_eq!(reduce_angle_error_deg(1e16), -80.0); // 10¹⁶ ≡ 280
/// assert_eq!(reduce_angle_error_deg(-179.5), -179.5);
/// assert_eq!(reduce_angle_error_deg(180.0), -180.0);
/// ```
pub fn reduce_angle_error_deg(deg: f64) -> f64 {
    if (-180.0..180.0).contains(&deg) {
        return deg;
    }
    let r = reduce_azimuth_deg(deg.rem_euclid(360.0));
    // r − 360 is exact for r in [180, 360) (Sterbenz).
    (if r >= 180.0 { r - 360.0 } else { r }) + 0.0
}

/// Checks that latitude `lat_deg` plus the latitude error `error_deg`
/// (`calibration.lat_error_deg`) is a latitude: what eq. (2) is told.
pub fn believed_latitude(lat_deg: f64, error_deg: f64) -> Result<(), Invalid> {
    let b = lat_deg + error_deg;
    if b.is_finite() && (-90.0..=90.0).contains(&b) {
        Ok(())
    } else {
        Err(Invalid::new(
            "calibration.lat_error_deg",
            error_deg,
            format!(
                "puts the believed latitude at {}° for the latitude {}°: latitude + error must be in [-90, 90]",
                Short(b),
                Short(lat_deg)
            ),
        ))
    }
}

/// Validates a trial count.
pub fn trials(key: &str, n: i64) -> Result<u64, Invalid> {
    u64::try_from(n)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| Invalid::new(key, n, "must be an integer >= 1"))
}

/// Validates a list of estimator names; duplicates are removed, order kept.
pub fn estimators(key: &str, names: &[String]) -> Result<Vec<EstimatorId>, Invalid> {
    if names.is_empty() {
        return Err(Invalid::new(key, "[]", "must name at least one estimator"));
    }
    let mut out = Vec::new();
    for n in names {
        let id = EstimatorId::from_name(n).ok_or_else(|| {
            let known: Vec<_> = EstimatorId::ALL.iter().map(|e| e.name()).collect();
            Invalid::new(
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
    fn params_have_unique_keys_in_index_order() {
        for (i, p) in Param::ALL.iter().enumerate() {
            assert_eq!(*p as usize, i);
            assert_eq!(Param::from_key(p.key()), Some(*p));
        }
    }

    #[test]
    fn every_error_term_is_a_param_of_its_key() {
        for t in Term::ALL {
            let p = Param::of_term(t);
            assert_eq!(
                (p.term(), p.key(), p.label()),
                (Some(t), t.key(), t.label())
            );
        }
    }
}
