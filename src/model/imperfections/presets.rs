//! Sensor grades: typical error budgets, each value with where it comes from.
//!
//! A preset fills every `[sensor]` error key a study does not give; any
//! key the study gives overrides it. Values marked *datasheet* are the
//! published specification of the example part named; values marked
//! *assumed* are the order of magnitude usual for the grade where
//! datasheets are silent (rate random walk, correlation time, drift during
//! a scan, g-sensitivity of optical gyros). Check them against your part.
//! A preset is data in the terms of the error table ([`Term`]): each
//! value with its term and its source.

use super::{SensorErrors, Term, Term::*};

/// A named sensor grade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    /// Its name in study files.
    pub name: &'static str,
    /// What it stands for.
    pub description: &'static str,
    /// The error budget: each sensor term it sets, its value in the units
    /// of the term's key, and where the value comes from.
    pub values: &'static [(Term, f64, &'static str)],
    /// The rate its readings come at, Hz, and where it comes from (what
    /// `gyrolat schemes` samples a carousel at by default).
    pub sample_rate_hz: (f64, &'static str),
}

/// The output rate every preset assumes.
const RATE: (f64, &str) = (
    100.0,
    "assumed: a usual decimated output rate (the parts offer selectable rates up to kHz)",
);

impl Preset {
    /// The error budget as the sensor's errors (terms it does not set are zero).
    pub fn errors(&self) -> SensorErrors {
        let mut e = SensorErrors::default();
        for &(t, v, _) in self.values {
            t.set_sensor(&mut e, v);
        }
        e
    }
}

/// Every preset.
pub const PRESETS: [Preset; 4] = [
    Preset {
        name: "navigation_rlg",
        description: "navigation-grade ring-laser gyro (Honeywell HG9900 class)",
        values: &[
            (
                Arw,
                0.002,
                "datasheet: HG9900 angle random walk < 0.002 deg/rt-h",
            ),
            (
                TurnOnBias,
                0.003,
                "assumed: of the order of the bias stability",
            ),
            (Drift, 0.0, "assumed: none in a thermally stabilised unit"),
            (Rrw, 0.0005, "assumed: not specified; small for RLGs"),
            (
                BiasInstability,
                0.003,
                "datasheet: HG9900 bias stability < 0.003 deg/h",
            ),
            (CorrelationTime, 3600.0, "assumed: hour-scale bias wander"),
            (
                Flicker,
                0.0,
                "none: the bias instability above is a Gauss-Markov term",
            ),
            (FlickerTauMin, 0.0, "none (no flicker term)"),
            (FlickerTauMax, 0.0, "none (no flicker term)"),
            (SfAsymmetry, 1.0, "assumed: ~1 ppm, typical of RLGs"),
            (SfNonlinearity, 1.0, "assumed: ~1 ppm, typical of RLGs"),
            (
                SfRandom,
                5.0,
                "datasheet: HG9900 scale factor stability < 5 ppm",
            ),
            (
                GSensitivity,
                0.0,
                "assumed: RLGs are practically g-insensitive",
            ),
            (
                Quantization,
                1.0,
                "assumed: ~1 arcsec per pulse of a dithered RLG readout",
            ),
        ],
        sample_rate_hz: RATE,
    },
    Preset {
        name: "tactical_fog",
        description: "tactical-grade fibre-optic gyro (KVH DSP-1760 class)",
        values: &[
            (
                Arw,
                0.012,
                "datasheet: DSP-1760 angle random walk <= 0.012 deg/rt-h",
            ),
            (TurnOnBias, 0.5, "assumed: a few tenths of deg/h run to run"),
            (Drift, 0.02, "assumed: residual thermal drift during a scan"),
            (
                Rrw,
                0.01,
                "assumed: not specified; 0.01 deg/h/rt-h is usual",
            ),
            (
                BiasInstability,
                0.05,
                "datasheet: DSP-1760 bias instability <= 0.05 deg/h",
            ),
            (CorrelationTime, 300.0, "assumed: minutes"),
            (
                Flicker,
                0.0,
                "none: the bias instability above is a Gauss-Markov term",
            ),
            (FlickerTauMin, 0.0, "none (no flicker term)"),
            (FlickerTauMax, 0.0, "none (no flicker term)"),
            (SfAsymmetry, 50.0, "assumed: tens of ppm"),
            (SfNonlinearity, 50.0, "assumed: tens of ppm"),
            (SfRandom, 100.0, "assumed: ~100 ppm run to run"),
            (GSensitivity, 0.1, "assumed: FOGs are weakly g-sensitive"),
            (
                Quantization,
                0.0,
                "assumed: none (high-resolution digital output)",
            ),
        ],
        sample_rate_hz: RATE,
    },
    Preset {
        name: "tactical_mems",
        description: "tactical-grade MEMS gyro (Analog Devices ADIS16495 class)",
        values: &[
            (
                Arw,
                0.09,
                "datasheet: ADIS16495-1 angular random walk 0.09 deg/rt-h",
            ),
            (
                TurnOnBias,
                10.0,
                "assumed: ~10 deg/h run to run after calibration",
            ),
            (Drift, 0.5, "assumed: thermal drift during a scan"),
            (Rrw, 0.5, "assumed: not specified"),
            (
                BiasInstability,
                0.8,
                "datasheet: ADIS16495-1 in-run bias stability 0.8 deg/h",
            ),
            (CorrelationTime, 100.0, "assumed: ~100 s"),
            (
                Flicker,
                0.0,
                "none: the bias instability above is a Gauss-Markov term",
            ),
            (FlickerTauMin, 0.0, "none (no flicker term)"),
            (FlickerTauMax, 0.0, "none (no flicker term)"),
            (SfAsymmetry, 500.0, "assumed"),
            (
                SfNonlinearity,
                100.0,
                "assumed (datasheet figures are % of full scale)",
            ),
            (SfRandom, 1000.0, "assumed: ~0.1 % run to run"),
            (GSensitivity, 10.0, "assumed: MEMS gyros are g-sensitive"),
            (Quantization, 0.0, "assumed: none (32-bit output)"),
        ],
        sample_rate_hz: RATE,
    },
    Preset {
        name: "consumer_mems",
        description: "consumer MEMS gyro (InvenSense MPU-6050 class)",
        values: &[
            (
                Arw,
                0.3,
                "datasheet: MPU-6050 rate noise 0.005 deg/s/rt-Hz = 0.3 deg/rt-h",
            ),
            (
                TurnOnBias,
                100.0,
                "assumed: residual after a power-on calibration",
            ),
            (Drift, 10.0, "assumed: thermal drift"),
            (Rrw, 5.0, "assumed"),
            (
                BiasInstability,
                10.0,
                "assumed: not specified; Allan analyses of the class give 5-20 deg/h",
            ),
            (CorrelationTime, 30.0, "assumed"),
            (
                Flicker,
                0.0,
                "none: the bias instability above is a Gauss-Markov term",
            ),
            (FlickerTauMin, 0.0, "none (no flicker term)"),
            (FlickerTauMax, 0.0, "none (no flicker term)"),
            (SfAsymmetry, 1000.0, "assumed"),
            (
                SfNonlinearity,
                2000.0,
                "assumed (datasheet: 0.2 % of full scale)",
            ),
            (
                SfRandom,
                10000.0,
                "assumed: ~1 % (datasheet sensitivity tolerance is +-3 %)",
            ),
            (
                GSensitivity,
                360.0,
                "assumed: ~0.1 deg/s/g, usual for the class",
            ),
            (Quantization, 0.0, "assumed: negligible at Earth rate"),
        ],
        sample_rate_hz: RATE,
    },
];

/// The preset called `name`.
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// Every preset as a commented `[sensor]` table.
pub fn to_toml() -> String {
    use std::fmt::Write;
    let mut s = String::new();
    for p in &PRESETS {
        let _ = writeln!(
            s,
            "# {}: {}\n[sensor]\npreset = \"{}\"\n# sample_rate_hz = {}    # {}",
            p.name, p.description, p.name, p.sample_rate_hz.0, p.sample_rate_hz.1
        );
        for &(t, value, src) in p.values {
            let _ = writeln!(s, "# {} = {value}    # {src}", t.field());
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sensor_term_has_a_value_and_a_source() {
        for p in &PRESETS {
            let terms: Vec<Term> = p.values.iter().map(|v| v.0).collect();
            assert_eq!(
                terms,
                Term::sensor_terms().collect::<Vec<_>>(),
                "{}",
                p.name
            );
            assert!(p.values.iter().all(|v| !v.2.is_empty()), "{}", p.name);
            let e = p.errors();
            assert!(e.bias_instability_deg_h == 0.0 || e.correlation_time_s > 0.0);
        }
        assert!(preset("tactical_fog").is_some() && preset("fog").is_none());
    }
}
