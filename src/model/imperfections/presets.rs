//! Sensor grades: typical error budgets, each value with where it comes from.
//!
//! A preset fills every `[sensor]` error key a study does not give; any
//! key the study gives overrides it. Values marked *datasheet* are the
//! published specification of the example part named; values marked
//! *assumed* are the order of magnitude usual for the grade where
//! datasheets are silent (rate random walk, correlation time, drift during
//! a scan, g-sensitivity of optical gyros). Check them against your part.

use super::SensorErrors;

/// A named sensor grade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    /// Its name in study files.
    pub name: &'static str,
    /// What it stands for.
    pub description: &'static str,
    /// The error budget.
    pub errors: SensorErrors,
    /// Where each value comes from, one line per key.
    pub sources: &'static [(&'static str, &'static str)],
}

/// Every preset.
pub const PRESETS: [Preset; 4] = [
    Preset {
        name: "navigation_rlg",
        description: "navigation-grade ring-laser gyro (Honeywell HG9900 class)",
        errors: SensorErrors {
            arw_deg_rt_h: 0.002,
            turn_on_bias_deg_h: 0.003,
            drift_deg_h_per_h: 0.0,
            rrw_deg_h_rt_h: 0.0005,
            bias_instability_deg_h: 0.003,
            correlation_time_s: 3600.0,
            sf_asymmetry_ppm: 1.0,
            sf_nonlinearity_ppm: 1.0,
            sf_random_ppm: 5.0,
            g_sensitivity_deg_h_g: 0.0,
            quantization_arcsec: 1.0,
        },
        sources: &[
            (
                "arw_deg_rt_h",
                "datasheet: HG9900 angle random walk < 0.002 deg/rt-h",
            ),
            (
                "bias_instability_deg_h",
                "datasheet: HG9900 bias stability < 0.003 deg/h",
            ),
            (
                "turn_on_bias_deg_h",
                "assumed: of the order of the bias stability",
            ),
            (
                "drift_deg_h_per_h",
                "assumed: none in a thermally stabilised unit",
            ),
            ("rrw_deg_h_rt_h", "assumed: not specified; small for RLGs"),
            ("correlation_time_s", "assumed: hour-scale bias wander"),
            (
                "sf_random_ppm",
                "datasheet: HG9900 scale factor stability < 5 ppm",
            ),
            ("sf_asymmetry_ppm", "assumed: ~1 ppm, typical of RLGs"),
            ("sf_nonlinearity_ppm", "assumed: ~1 ppm, typical of RLGs"),
            (
                "g_sensitivity_deg_h_g",
                "assumed: RLGs are practically g-insensitive",
            ),
            (
                "quantization_arcsec",
                "assumed: ~1 arcsec per pulse of a dithered RLG readout",
            ),
        ],
    },
    Preset {
        name: "tactical_fog",
        description: "tactical-grade fibre-optic gyro (KVH DSP-1760 class)",
        errors: SensorErrors {
            arw_deg_rt_h: 0.012,
            turn_on_bias_deg_h: 0.5,
            drift_deg_h_per_h: 0.02,
            rrw_deg_h_rt_h: 0.01,
            bias_instability_deg_h: 0.05,
            correlation_time_s: 300.0,
            sf_asymmetry_ppm: 50.0,
            sf_nonlinearity_ppm: 50.0,
            sf_random_ppm: 100.0,
            g_sensitivity_deg_h_g: 0.1,
            quantization_arcsec: 0.0,
        },
        sources: &[
            (
                "arw_deg_rt_h",
                "datasheet: DSP-1760 angle random walk <= 0.012 deg/rt-h",
            ),
            (
                "bias_instability_deg_h",
                "datasheet: DSP-1760 bias instability <= 0.05 deg/h",
            ),
            (
                "turn_on_bias_deg_h",
                "assumed: a few tenths of deg/h run to run",
            ),
            (
                "drift_deg_h_per_h",
                "assumed: residual thermal drift during a scan",
            ),
            (
                "rrw_deg_h_rt_h",
                "assumed: not specified; 0.01 deg/h/rt-h is usual",
            ),
            ("correlation_time_s", "assumed: minutes"),
            ("sf_random_ppm", "assumed: ~100 ppm run to run"),
            ("sf_asymmetry_ppm", "assumed: tens of ppm"),
            ("sf_nonlinearity_ppm", "assumed: tens of ppm"),
            (
                "g_sensitivity_deg_h_g",
                "assumed: FOGs are weakly g-sensitive",
            ),
            (
                "quantization_arcsec",
                "assumed: none (high-resolution digital output)",
            ),
        ],
    },
    Preset {
        name: "tactical_mems",
        description: "tactical-grade MEMS gyro (Analog Devices ADIS16495 class)",
        errors: SensorErrors {
            arw_deg_rt_h: 0.09,
            turn_on_bias_deg_h: 10.0,
            drift_deg_h_per_h: 0.5,
            rrw_deg_h_rt_h: 0.5,
            bias_instability_deg_h: 0.8,
            correlation_time_s: 100.0,
            sf_asymmetry_ppm: 500.0,
            sf_nonlinearity_ppm: 100.0,
            sf_random_ppm: 1000.0,
            g_sensitivity_deg_h_g: 10.0,
            quantization_arcsec: 0.0,
        },
        sources: &[
            (
                "arw_deg_rt_h",
                "datasheet: ADIS16495-1 angular random walk 0.09 deg/rt-h",
            ),
            (
                "bias_instability_deg_h",
                "datasheet: ADIS16495-1 in-run bias stability 0.8 deg/h",
            ),
            (
                "turn_on_bias_deg_h",
                "assumed: ~10 deg/h run to run after calibration",
            ),
            ("drift_deg_h_per_h", "assumed: thermal drift during a scan"),
            ("rrw_deg_h_rt_h", "assumed: not specified"),
            ("correlation_time_s", "assumed: ~100 s"),
            ("sf_random_ppm", "assumed: ~0.1 % run to run"),
            ("sf_asymmetry_ppm", "assumed"),
            (
                "sf_nonlinearity_ppm",
                "assumed (datasheet figures are % of full scale)",
            ),
            (
                "g_sensitivity_deg_h_g",
                "assumed: MEMS gyros are g-sensitive",
            ),
            ("quantization_arcsec", "assumed: none (32-bit output)"),
        ],
    },
    Preset {
        name: "consumer_mems",
        description: "consumer MEMS gyro (InvenSense MPU-6050 class)",
        errors: SensorErrors {
            arw_deg_rt_h: 0.3,
            turn_on_bias_deg_h: 100.0,
            drift_deg_h_per_h: 10.0,
            rrw_deg_h_rt_h: 5.0,
            bias_instability_deg_h: 10.0,
            correlation_time_s: 30.0,
            sf_asymmetry_ppm: 1000.0,
            sf_nonlinearity_ppm: 2000.0,
            sf_random_ppm: 10000.0,
            g_sensitivity_deg_h_g: 360.0,
            quantization_arcsec: 0.0,
        },
        sources: &[
            (
                "arw_deg_rt_h",
                "datasheet: MPU-6050 rate noise 0.005 deg/s/rt-Hz = 0.3 deg/rt-h",
            ),
            (
                "bias_instability_deg_h",
                "assumed: not specified; Allan analyses of the class give 5-20 deg/h",
            ),
            (
                "turn_on_bias_deg_h",
                "assumed: residual after a power-on calibration",
            ),
            ("drift_deg_h_per_h", "assumed: thermal drift"),
            ("rrw_deg_h_rt_h", "assumed"),
            ("correlation_time_s", "assumed"),
            (
                "sf_random_ppm",
                "assumed: ~1 % (datasheet sensitivity tolerance is +-3 %)",
            ),
            ("sf_asymmetry_ppm", "assumed"),
            (
                "sf_nonlinearity_ppm",
                "assumed (datasheet: 0.2 % of full scale)",
            ),
            (
                "g_sensitivity_deg_h_g",
                "assumed: ~0.1 deg/s/g, usual for the class",
            ),
            ("quantization_arcsec", "assumed: negligible at Earth rate"),
        ],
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
            "# {}: {}\n[sensor]\npreset = \"{}\"",
            p.name, p.description, p.name
        );
        let e = &p.errors;
        for (key, value) in [
            ("arw_deg_rt_h", e.arw_deg_rt_h),
            ("turn_on_bias_deg_h", e.turn_on_bias_deg_h),
            ("drift_deg_h_per_h", e.drift_deg_h_per_h),
            ("rrw_deg_h_rt_h", e.rrw_deg_h_rt_h),
            ("bias_instability_deg_h", e.bias_instability_deg_h),
            ("correlation_time_s", e.correlation_time_s),
            ("sf_asymmetry_ppm", e.sf_asymmetry_ppm),
            ("sf_nonlinearity_ppm", e.sf_nonlinearity_ppm),
            ("sf_random_ppm", e.sf_random_ppm),
            ("g_sensitivity_deg_h_g", e.g_sensitivity_deg_h_g),
            ("quantization_arcsec", e.quantization_arcsec),
        ] {
            let src = p
                .sources
                .iter()
                .find(|(k, _)| *k == key)
                .map_or("", |(_, s)| *s);
            let _ = writeln!(s, "# {key} = {value}    # {src}");
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_has_a_source() {
        for p in &PRESETS {
            assert_eq!(p.sources.len(), 11, "{}", p.name);
            assert!(p.errors.bias_instability_deg_h == 0.0 || p.errors.correlation_time_s > 0.0);
        }
        assert!(preset("tactical_fog").is_some() && preset("fog").is_none());
    }
}
