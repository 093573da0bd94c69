//! The main job: what `results/` holds. Fig. 2 of the paper at its top
//! level, and beyond the paper the sensor studies of a tactical
//! fibre-optic gyro, each in a folder of its own: the dwell trade-off at
//! φ = 50°, A = 30°, and the sample-level check of its Allan deviation;
//! and the comparison of scan schemes for it and a tactical MEMS gyro at
//! φ = 45° in a 600 s budget.

use crate::studies::dwell::DwellRequest;
use crate::studies::samples::SamplesRequest;
use crate::studies::schemes::{DEFAULT_MAX_BUDGET_S, SchemesRequest, Table, Target};
use crate::studies::spec::{Invalid, Param, Study};

/// The sensor preset of the sensor studies.
pub const PRESET: &str = "tactical_fog";
/// Monte Carlo trials of the sensor studies' checks.
pub const TRIALS: u64 = 20_000;
/// Folders of the sensor studies beside the figure: the dwell trade-off,
/// then the sample-level mode.
pub const SENSOR_STUDIES: [&str; 2] = ["dwell_tactical_fog", "samples_tactical_fog"];
/// The sample-level study's changes to the preset: no drift and a
/// five-fold rate random walk, so that every Allan term has a range of τ
/// of its own.
pub const SAMPLES_OVERRIDES: [(Param, f64); 2] = [(Param::Drift, 0.0), (Param::Rrw, 0.05)];
/// [`SAMPLES_OVERRIDES`] in words, for the report.
pub const SAMPLES_CHANGE: &str = "no drift and a five-fold rate random walk (0.05 °/h/√h)";

/// The sensors of the scheme comparison, each in a folder `schemes_<preset>`.
pub const SCHEME_PRESETS: [&str; 2] = ["tactical_fog", "tactical_mems"];
/// The scheme comparison's time budget, s.
pub const SCHEME_BUDGET_S: f64 = 600.0;
/// The scheme comparison's latitude, degrees.
pub const SCHEME_LAT_DEG: f64 = 45.0;
/// The scheme comparison's Monte Carlo azimuth, degrees.
pub const SCHEME_AZ_DEG: f64 = 30.0;

/// The scheme comparison of `study` (one preset's sensor) at φ = 45°, a
/// 600 s budget, Monte Carlo at A = 30°, carousels sampled at 0.5 Hz.
pub fn schemes(study: Study) -> SchemesRequest {
    SchemesRequest::at_budget(study, SCHEME_LAT_DEG, SCHEME_AZ_DEG, SCHEME_BUDGET_S, 0.5)
}

/// The design to a target's folder: the tactical FOG to
/// [`SCHEME_TARGET_DEG`] on the table of [`scheme_target`].
pub const SCHEME_TARGET_FOLDER: &str = "schemes_target_tactical_fog";
/// The design to a target's RMS error, degrees.
pub const SCHEME_TARGET_DEG: f64 = 0.25;

/// The design to a target of `study` (the tactical FOG): each scheme's
/// shortest time to [`SCHEME_TARGET_DEG`] at φ = 45° on a table of
/// 30 °/s, 20 °/s² and 2 s settling, searched up to a day, carousels
/// sampled at 0.5 Hz, Monte Carlo at A = 30°.
pub fn scheme_target(study: Study) -> SchemesRequest {
    let mut r = schemes(study);
    r.target = Some(Target {
        deg: SCHEME_TARGET_DEG,
        quantity: None,
        max_budget_s: DEFAULT_MAX_BUDGET_S,
    });
    r.table = Table {
        max_rate_deg_s: Some(30.0),
        max_accel_deg_s2: Some(20.0),
        settle_s: 2.0,
        ..Table::default()
    };
    r
}

/// The dwell trade-off of `study` (the preset's sensor) at φ = 50°,
/// A = 30°, target σ 0.1°, dwells 1 s to 10⁵ s.
pub fn dwell(study: Study) -> DwellRequest {
    DwellRequest {
        study,
        lat_deg: 50.0,
        az_deg: 30.0,
        target_deg: Some(0.1),
        range_s: (1.0, 1e5),
        points: 121,
        mc_every: 10,
    }
}

/// The sample-level check of `study` (the preset's sensor with
/// [`SAMPLES_OVERRIDES`]): 1000 h at 1 Hz, 4000 scans each way at φ = 50°,
/// A = 30°.
pub fn samples(study: Study) -> Result<SamplesRequest, Invalid> {
    let seed = study.seed();
    SamplesRequest::new(study, 1.0, 1000.0, 50.0, 30.0, 4000, seed, false)
}
