//! One declaration per error term of the sensor and the gimbal.
//!
//! `error_terms!` is the table: one row per term, with its study key,
//! its name and unit, the values it admits, its role in the first-order
//! theory and the factor to SI units. Every layer that needs the terms
//! expands the table with a generator of its own: here the structs
//! [`SensorErrors`] and [`ScanErrors`] and the enum [`Term`]; in
//! `io::study_file` the fields of the `[sensor]` and `[scan]` tables. A
//! new term is one row here plus its physics (its term in the reading
//! function and its covariance in `ErrorModel`); everything else is
//! generated, or an exhaustive match over [`Term`] that the compiler holds
//! to the table.

use serde::Serialize;

use crate::model::earth::{ARCSEC, DEG_PER_H};

/// One degree per square-root hour (angle random walk) in rad/√s.
pub const DEG_PER_RT_H: f64 = std::f64::consts::PI / 180.0 / 60.0;
/// One °/h/√h (rate random walk) in rad/s/√s.
pub const DEG_H_PER_RT_H: f64 = DEG_PER_H / 60.0;
/// One °/h per hour (linear drift) in rad/s².
pub const DEG_H_PER_H: f64 = DEG_PER_H / 3600.0;
/// One part per million.
pub const PPM: f64 = 1e-6;

/// The table of error terms: `$generator! { sensor { rows } scan { rows } }`.
///
/// A row is `Variant = field: "name", "unit", Admits, Role, si;` after its
/// doc comment: the [`Term`] variant, the struct field and file key (the
/// study key is `sensor.field` or `scan.field`), the name and unit of plots
/// and tables, what values it admits ([`Admits`]), what it is to the
/// first-order theory ([`Role`]), and SI units (rad, s) per unit of the key.
macro_rules! error_terms {
    ($generator:path) => {
        $generator! {
            sensor {
                /// Angle random walk `N`, °/√h: white rate noise, averaged
                /// over each dwell (variance `N²/T`).
                Arw = arw_deg_rt_h: "angle random walk", "°/√h", NonNegative, Random, DEG_PER_RT_H;
                /// σ of the turn-on bias (random per run, constant during it), °/h.
                TurnOnBias = turn_on_bias_deg_h: "turn-on bias σ", "°/h", NonNegative, Random, DEG_PER_H;
                /// Linear bias drift, °/h per hour.
                Drift = drift_deg_h_per_h: "drift", "°/h per h", Any, Systematic, DEG_H_PER_H;
                /// Rate random walk `K`, °/h/√h.
                Rrw = rrw_deg_h_rt_h: "rate random walk", "°/h/√h", NonNegative, Random, DEG_H_PER_RT_H;
                /// Bias instability: the floor of the Allan deviation, °/h,
                /// modelled as a Gauss–Markov process whose Allan deviation
                /// peaks at this value (σ = value / 0.6174). A datasheet's
                /// IEEE-952 coefficient `B` has a floor of `0.664·B`.
                BiasInstability = bias_instability_deg_h: "bias instability", "°/h", NonNegative, Random, DEG_PER_H;
                /// Correlation time of the bias instability, s (> 0 when it is given).
                CorrelationTime = correlation_time_s: "bias correlation time", "s", NonNegative, Shape, 1.0;
                /// Scale-factor asymmetry, ppm: `k(1 ± a/2)` for positive / negative rates.
                SfAsymmetry = sf_asymmetry_ppm: "scale-factor asymmetry", "ppm", Any, Systematic, PPM;
                /// Scale-factor non-linearity, ppm at one Earth rate of input:
                /// the scale factor is `k(1 + n·|ω|/U)`. A datasheet's ε ppm of
                /// full scale `R` (a quadratic deviation reaching ε·R at R) is
                /// `n = ε·U/R`.
                SfNonlinearity = sf_nonlinearity_ppm: "scale-factor non-linearity", "ppm", Any, Systematic, PPM;
                /// σ of the scale factor's random part per run, ppm.
                SfRandom = sf_random_ppm: "scale-factor random part", "ppm", NonNegative, Random, PPM;
                /// g-sensitivity, °/h per g of specific force along the sensing axis.
                GSensitivity = g_sensitivity_deg_h_g: "g-sensitivity", "°/h/g", Any, Systematic, DEG_PER_H;
                /// Angle quantum of the output, arcsec (0: none).
                Quantization = quantization_arcsec: "quantisation", "″", NonNegative, Random, ARCSEC;
            }
            scan {
                /// Systematic indexing error, arcsec per 90° of azimuth offset
                /// from the initial axis (θ = 0; a gear-ratio error): a position
                /// at offset θ is turned by θ·(1 + e/(90°·3600″)).
                IndexingError = indexing_error_arcsec: "indexing error", "″ per 90°", Any, Systematic, ARCSEC;
                /// σ of each position's random indexing error, arcsec (per run).
                IndexingNoise = indexing_noise_arcsec: "indexing noise σ", "″", NonNegative, Random, ARCSEC;
                /// Levelling error: the rotation axis tilted towards North, arcsec.
                TiltNorth = tilt_north_arcsec: "tilt towards North", "″", Any, Systematic, ARCSEC;
                /// Levelling error: the rotation axis tilted towards East, arcsec.
                TiltEast = tilt_east_arcsec: "tilt towards East", "″", Any, Systematic, ARCSEC;
                /// Elevation error of the positions above the horizon (up), arcsec.
                VerticalUpError = vertical_up_error_arcsec: "up-position elevation error", "″", Any, Systematic, ARCSEC;
                /// Elevation error of the positions below the horizon (down), arcsec.
                VerticalDownError = vertical_down_error_arcsec: "down-position elevation error", "″", Any, Systematic, ARCSEC;
            }
        }
    };
}
pub(crate) use error_terms;

/// What values a term admits beyond being finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admits {
    /// Any finite value.
    Any,
    /// Finite and ≥ 0 (a standard deviation, a time).
    NonNegative,
}

/// What a term is to the first-order theory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A random source: part of the readings' covariance.
    Random,
    /// A constant parameter of the readings: its first-order effect is its
    /// sensitivity times its value.
    Systematic,
    /// A parameter of another term's process (a correlation time).
    Shape,
}

/// Which table of a study file a term belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// `[sensor]`: the sensor's errors.
    Sensor,
    /// `[scan]`: the gimbal's errors.
    Scan,
}

macro_rules! define_terms {
    (
        sensor { $( $(#[doc = $sdoc:literal])+ $svar:ident = $sfield:ident:
            $sname:literal, $sunit:literal, $sadmits:ident, $srole:ident, $ssi:expr; )+ }
        scan { $( $(#[doc = $gdoc:literal])+ $gvar:ident = $gfield:ident:
            $gname:literal, $gunit:literal, $gadmits:ident, $grole:ident, $gsi:expr; )+ }
    ) => {
        /// The sensor's errors beyond eq. (1), in datasheet units. Zero: absent.
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
        pub struct SensorErrors {
            $( $(#[doc = $sdoc])+ pub $sfield: f64, )+
        }

        /// Errors of the gimbal's turns and of its levelling. Zero: absent.
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
        pub struct ScanErrors {
            $( $(#[doc = $gdoc])+ pub $gfield: f64, )+
        }

        /// An error term of the sensor or of the gimbal: a field of
        /// [`SensorErrors`] or [`ScanErrors`] and its study key.
        ///
        /// ```
        /// use gyrolat::model::imperfections::{Role, SensorErrors, Term};
        ///
        /// assert_eq!(Term::Rrw.key(), "sensor.rrw_deg_h_rt_h");
        /// assert_eq!(Term::from_key("scan.tilt_east_arcsec"), Some(Term::TiltEast));
        /// assert_eq!(Term::Drift.role(), Role::Systematic);
        /// let mut e = SensorErrors::default();
        /// Term::Rrw.set_sensor(&mut e, 0.01);
        /// assert_eq!(e.rrw_deg_h_rt_h, 0.01);
        /// ```
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Term {
            $( $(#[doc = $sdoc])+ $svar, )+
            $( $(#[doc = $gdoc])+ $gvar, )+
        }

        impl Term {
            /// Every term: the sensor's, then the gimbal's, in table order.
            pub const ALL: [Term; [$(Term::$svar),+ , $(Term::$gvar),+].len()] =
                [$(Term::$svar),+ , $(Term::$gvar),+];
            /// How many there are.
            pub const COUNT: usize = Self::ALL.len();

            /// Its study key, e.g. `sensor.drift_deg_h_per_h`.
            pub const fn key(self) -> &'static str {
                match self {
                    $( Term::$svar => concat!("sensor.", stringify!($sfield)), )+
                    $( Term::$gvar => concat!("scan.", stringify!($gfield)), )+
                }
            }

            /// Its key within its table (the struct field), e.g. `drift_deg_h_per_h`.
            pub const fn field(self) -> &'static str {
                match self {
                    $( Term::$svar => stringify!($sfield), )+
                    $( Term::$gvar => stringify!($gfield), )+
                }
            }

            /// Its name and unit for plots and tables, e.g. `drift (°/h per h)`.
            pub const fn label(self) -> &'static str {
                match self {
                    $( Term::$svar => concat!($sname, " (", $sunit, ")"), )+
                    $( Term::$gvar => concat!($gname, " (", $gunit, ")"), )+
                }
            }

            /// Its unit, e.g. `°/h`.
            pub const fn unit(self) -> &'static str {
                match self {
                    $( Term::$svar => $sunit, )+
                    $( Term::$gvar => $gunit, )+
                }
            }

            /// The table it belongs to.
            pub const fn group(self) -> Group {
                match self {
                    $( Term::$svar => Group::Sensor, )+
                    $( Term::$gvar => Group::Scan, )+
                }
            }

            /// The values it admits beyond being finite.
            pub const fn admits(self) -> Admits {
                match self {
                    $( Term::$svar => Admits::$sadmits, )+
                    $( Term::$gvar => Admits::$gadmits, )+
                }
            }

            /// What it is to the first-order theory.
            pub const fn role(self) -> Role {
                match self {
                    $( Term::$svar => Role::$srole, )+
                    $( Term::$gvar => Role::$grole, )+
                }
            }

            /// SI units (rad, s) per unit of its key.
            pub fn si(self) -> f64 {
                match self {
                    $( Term::$svar => $ssi, )+
                    $( Term::$gvar => $gsi, )+
                }
            }

            /// Its value in `sensor` or `scan`, in the units of its key.
            pub fn value(self, sensor: &SensorErrors, scan: &ScanErrors) -> f64 {
                match self {
                    $( Term::$svar => sensor.$sfield, )+
                    $( Term::$gvar => scan.$gfield, )+
                }
            }

            /// Its value in `sensor`, if it is a sensor term.
            pub fn of_sensor(self, sensor: &SensorErrors) -> Option<f64> {
                match self.group() {
                    Group::Sensor => Some(self.value(sensor, &ScanErrors::default())),
                    Group::Scan => None,
                }
            }

            /// Sets it in `sensor` or `scan`.
            pub fn set(self, sensor: &mut SensorErrors, scan: &mut ScanErrors, v: f64) {
                match self {
                    $( Term::$svar => sensor.$sfield = v, )+
                    $( Term::$gvar => scan.$gfield = v, )+
                }
            }

            /// Sets it in `sensor`; a gimbal term is left alone.
            pub fn set_sensor(self, sensor: &mut SensorErrors, v: f64) {
                self.set(sensor, &mut ScanErrors::default(), v);
            }
        }
    };
}

error_terms!(define_terms);

impl Term {
    /// The systematic terms, in table order: the parameters whose
    /// sensitivities [`super::ErrorModel`] reports.
    pub const SYSTEMATIC: [Term; count(Role::Systematic)] = of_role(Role::Systematic);

    /// The term with this study key.
    pub fn from_key(key: &str) -> Option<Term> {
        Self::ALL.into_iter().find(|t| t.key() == key)
    }

    /// The sensor term with this key in a `[sensor]` table.
    pub fn sensor_field(field: &str) -> Option<Term> {
        Self::ALL
            .into_iter()
            .find(|t| t.group() == Group::Sensor && t.field() == field)
    }

    /// The sensor's terms, in table order.
    pub fn sensor_terms() -> impl Iterator<Item = Term> {
        Self::ALL.into_iter().filter(|t| t.group() == Group::Sensor)
    }

    /// Its place in [`Term::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }
}

const fn count(role: Role) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < Term::COUNT {
        if matches_role(Term::ALL[i], role) {
            n += 1;
        }
        i += 1;
    }
    n
}

const fn matches_role(t: Term, role: Role) -> bool {
    matches!(
        (t.role(), role),
        (Role::Random, Role::Random)
            | (Role::Systematic, Role::Systematic)
            | (Role::Shape, Role::Shape)
    )
}

const fn of_role<const N: usize>(role: Role) -> [Term; N] {
    let mut out = [Term::Arw; N];
    let (mut i, mut j) = (0, 0);
    while i < Term::COUNT {
        if matches_role(Term::ALL[i], role) {
            out[j] = Term::ALL[i];
            j += 1;
        }
        i += 1;
    }
    out
}

impl SensorErrors {
    /// The errors with `values` set, the rest zero.
    pub fn from_values(values: &[(Term, f64)]) -> Self {
        let mut e = Self::default();
        for &(t, v) in values {
            t.set_sensor(&mut e, v);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_are_in_index_order_with_unique_keys() {
        for (i, t) in Term::ALL.into_iter().enumerate() {
            assert_eq!(t.index(), i);
            assert_eq!(Term::from_key(t.key()), Some(t));
            assert!(t.key().ends_with(t.field()));
            assert!(t.label().ends_with(&format!("({})", t.unit())));
        }
    }

    #[test]
    fn set_and_value_address_the_same_field() {
        for t in Term::ALL {
            let (mut s, mut g) = (SensorErrors::default(), ScanErrors::default());
            t.set(&mut s, &mut g, 2.5);
            for u in Term::ALL {
                let want = if u == t { 2.5 } else { 0.0 };
                assert_eq!(
                    u.value(&s, &g),
                    want,
                    "{} after setting {}",
                    u.key(),
                    t.key()
                );
            }
        }
    }

    #[test]
    fn systematic_terms_are_those_of_the_role() {
        let want: Vec<_> = Term::ALL
            .into_iter()
            .filter(|t| t.role() == Role::Systematic)
            .collect();
        assert_eq!(Term::SYSTEMATIC.to_vec(), want);
    }
}
