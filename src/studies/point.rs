//! One location: every estimator's estimate, error and statistics.

use serde::Serialize;

use crate::engine::{Cell, Control, KernelChoice};
use crate::estimators::{Estimator, EstimatorId, Quantity, Undefined};
use crate::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S, Latitude};
use crate::model::imperfections::{self, ErrorSpec, ScanErrors, Schedule};
use crate::model::scan::Scan;
use crate::model::sensor::{Calibration, CalibrationErrors};
use crate::propagation::{self, published};
use crate::studies::StudyError;
use crate::studies::spec::Invalid;
use crate::studies::spec::{self, OtherSensor, SensorSpec};

/// What to compute at one location.
#[derive(Debug, Clone)]
pub struct PointRequest {
    /// True latitude.
    pub lat: Latitude,
    /// True initial azimuth, degrees.
    pub az_deg: f64,
    /// The sensor and its noise.
    pub sensor: SensorSpec,
    /// Monte Carlo trials (0: noise-free evaluation only).
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// Calibration errors (believed − true) for eqs. (2), (4), (8).
    pub cal_errors: CalibrationErrors,
    /// The gimbal's errors.
    pub scan_errors: ScanErrors,
    /// The positions (the paper's six, or a study's `[scan]`).
    pub scan: Scan,
    /// The time line of the scan's positions.
    pub schedule: Schedule,
    /// Sensors beside the primary on the gimbal (`[[sensors]]`).
    pub others: Vec<OtherSensor>,
    /// The sensor file that gave error terms, and which.
    pub sensor_file: Option<crate::studies::spec::SensorFileTerms>,
    /// The estimators to evaluate (`None`: every one the scan serves); each
    /// must be served by the scan. Numbers do not depend on the choice: all
    /// estimators draw the same readings.
    pub estimators: Option<Vec<EstimatorId>>,
}

impl PointRequest {
    /// The request for `study` (one value per parameter) at (`lat_deg`,
    /// `az_deg`): its sensor, calibration and gimbal errors, scan and
    /// schedule, its trials (0: noise-free evaluation and first order only)
    /// and seed; its estimators if `chosen` (else every one the scan serves).
    pub fn from_study(
        study: &spec::Study,
        lat_deg: f64,
        az_deg: f64,
        chosen: bool,
    ) -> Result<Self, Invalid> {
        let lat = study.location("lat_deg", lat_deg)?;
        let az_deg = spec::azimuth("az_deg", az_deg)?;
        let mut c = study.cell(0);
        (c.lat_deg, c.az_deg) = (lat.deg(), az_deg);
        let (sensor, ins, _, _) = study.model(&c)?;
        let scan = ins.scan().clone();
        Ok(Self {
            lat,
            az_deg,
            sensor,
            trials: study.trials(),
            seed: study.seed(),
            cal_errors: study.calibration_errors(&c),
            scan_errors: study.scan_errors(&c),
            schedule: study.schedule(&c, scan.len())?,
            scan,
            others: study.others().to_vec(),
            sensor_file: study.sensor_file().cloned(),
            estimators: chosen.then(|| study.estimators().to_vec()),
        })
    }
}

/// A systematic error's first-order effect on one estimator.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityReport {
    /// The study key of the error.
    pub key: String,
    /// Its value.
    pub value: f64,
    /// ∂error/∂value, degrees per unit of the key.
    pub per_unit_deg: f64,
    /// The error it causes to first order, degrees.
    pub contribution_deg: f64,
}

/// One random source's first-order share of an estimator's σ.
#[derive(Debug, Clone, Serialize)]
pub struct BudgetReport {
    /// The source.
    pub source: String,
    /// σ from this source alone, degrees.
    pub first_order_std_deg: f64,
}

/// An estimator the scan does not serve, and why.
#[derive(Debug, Clone, Serialize)]
pub struct UnavailableReport {
    /// Estimator name.
    pub estimator: EstimatorId,
    /// Why it cannot read this scan.
    pub reason: String,
}

/// One reading of the scan.
#[derive(Debug, Clone, Serialize)]
pub struct ReadingReport {
    /// Which sensor took it (0: the primary, 1…: the `[[sensors]]` in order).
    pub sensor: usize,
    /// The paper's position number (0 for a position that is none of the paper's).
    pub position: u8,
    /// Azimuth offset from the initial axis, degrees.
    pub az_offset_deg: f64,
    /// Elevation, degrees.
    pub elev_deg: f64,
    /// Noise-free reading, °/h.
    pub value_deg_h: f64,
}

/// One estimator at the location.
#[derive(Debug, Clone, Serialize)]
pub struct EstimatorReport {
    /// Estimator name, e.g. `eq7`.
    pub estimator: EstimatorId,
    /// `azimuth` or `latitude`.
    pub quantity: Quantity,
    /// What it computes.
    pub description: &'static str,
    /// How its Monte Carlo draws ([`crate::engine::fast::KernelPath`]):
    /// `reduced: …` or `per reading: why`.
    pub path: String,
    /// Estimate from the noise-free readings, degrees (`null` if undefined).
    pub estimate_deg: Option<f64>,
    /// Error of that estimate, degrees.
    pub noise_free_err_deg: Option<f64>,
    /// Why the noise-free estimate is undefined, if it is.
    pub noise_free_undefined: Option<Undefined>,
    /// Monte Carlo trials.
    pub trials: u64,
    /// Trials where the estimator was undefined.
    pub undefined: u64,
    /// Monte Carlo mean error over the defined trials (the systematic
    /// part), degrees; `null` when no trials ran (`noise_free_err_deg` and
    /// `expected_mean_deg` are the theory's).
    pub mc_mean_deg: Option<f64>,
    /// Standard error of `mc_mean_deg`, degrees.
    pub mc_mean_se_deg: Option<f64>,
    /// Standard deviation of the error, degrees.
    pub mc_std_deg: Option<f64>,
    /// Lower end of the 95 % confidence interval of `mc_std_deg`
    /// (kurtosis-based), degrees.
    pub mc_std_lo_deg: Option<f64>,
    /// Upper end of it, degrees.
    pub mc_std_hi_deg: Option<f64>,
    /// Root mean square error, degrees.
    pub mc_rms_deg: Option<f64>,
    /// Largest |error|, degrees.
    pub mc_max_abs_err_deg: Option<f64>,
    /// First-order σ, degrees (exact delta method at the noise-free readings).
    pub first_order_std_deg: Option<f64>,
    /// Why the first order (`first_order_std_deg`, and with it the second-order
    /// mean) is undefined where the estimate itself is defined: `singular`
    /// where the estimator has no derivative (`two_pos_az` at A = 0° or
    /// 180°, whose arccos is at ±1: its σ is unbounded there), `pole` for an
    /// azimuth at a pole. Absent where it is defined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_order_undefined: Option<Undefined>,
    /// σ by the paper's formula, degrees: (10) for `eq7`, (12) for `eq9`
    /// (only with the same white noise on every reading).
    pub published_std_deg: Option<f64>,
    /// First-order systematic error, degrees: the calibration errors' and
    /// the sum of the sensitivities' contributions.
    pub first_order_systematic_deg: Option<f64>,
    /// Second-order mean error the random errors cause, `½ tr(HΣ)`,
    /// degrees.
    pub second_order_mean_deg: Option<f64>,
    /// The expected error, degrees: the noise-free error (the exact
    /// systematic error) plus the second-order mean error.
    pub expected_mean_deg: Option<f64>,
    /// Each systematic sensor and scan error's first-order effect.
    pub sensitivities: Vec<SensitivityReport>,
    /// Each random source's first-order σ.
    pub noise_budget: Vec<BudgetReport>,
}

/// First-order correlation of an azimuth and a latitude estimated from the same readings.
#[derive(Debug, Clone, Serialize)]
pub struct CorrelationReport {
    /// The azimuth estimator.
    pub azimuth: EstimatorId,
    /// The latitude estimator.
    pub latitude: EstimatorId,
    /// First-order covariance, degrees².
    pub first_order_cov_deg2: Option<f64>,
    /// First-order correlation coefficient.
    pub first_order_corr: Option<f64>,
}

/// A scan's time line as `point` reports it: the visiting order by
/// position number, 1-based as in a study file's `schedule.order`.
#[derive(Debug, Clone, Serialize)]
pub struct ScheduleReport {
    /// Dwell at each scan position, s (in scan order).
    pub dwell_s: Vec<f64>,
    /// Turning time between positions, s.
    pub transition_s: f64,
    /// Position numbers (1 for the scan's first) in the order visited.
    pub order: Vec<usize>,
}

impl ScheduleReport {
    /// The report of `s`.
    pub fn of(s: &Schedule) -> Self {
        Self {
            dwell_s: s.dwell_s().to_vec(),
            transition_s: s.transition_s(),
            order: s.order().iter().map(|i| i + 1).collect(),
        }
    }
}

/// Everything `point` prints.
#[derive(Debug, Clone, Serialize)]
pub struct PointReport {
    /// True latitude, degrees.
    pub lat_deg: f64,
    /// True initial azimuth, degrees.
    pub az_deg: f64,
    /// True zero offset, °/h.
    pub bias_deg_h: f64,
    /// True scale factor.
    pub scale_factor: f64,
    /// σ of one reading, °/h.
    pub noise_deg_h: f64,
    /// The sensor's errors beyond white noise.
    pub sensor_errors: crate::model::imperfections::SensorErrors,
    /// The sensor file that gave some of them, and which (absent without).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_file: Option<crate::studies::spec::SensorFileTerms>,
    /// The gimbal's errors.
    pub scan_errors: ScanErrors,
    /// The sensors beside the primary (`[[sensors]]`, absent without).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<OtherSensor>,
    /// The scan's time line.
    pub schedule: ScheduleReport,
    /// Master seed.
    pub seed: u64,
    /// Trials.
    pub trials: u64,
    /// The noise-free readings of the scan's positions.
    pub readings: Vec<ReadingReport>,
    /// Every estimator the scan serves.
    pub estimators: Vec<EstimatorReport>,
    /// The estimators it does not serve, with the reason.
    pub unavailable: Vec<UnavailableReport>,
    /// Azimuth–latitude pairs from the same readings.
    pub correlations: Vec<CorrelationReport>,
}

/// Evaluates every estimator the scan serves at one location.
/// Input the model rejects is a [`Invalid`]; an interrupted run a [`crate::engine::RunError`].
pub fn run(req: &PointRequest, ctl: &Control) -> Result<PointReport, StudyError> {
    let scan = &req.scan;
    let ins = spec::instrument_of(req.sensor.sensor, scan.clone(), &req.others)
        .map_err(|e| Invalid::new("sensors", "", e.to_string()))?;
    let cal = Calibration::with_errors(&req.sensor.sensor, req.lat, req.az_deg, &req.cal_errors)
        .map_err(|e| Invalid::new("calibration", req.lat.deg(), e.to_string()))?;
    let model = imperfections::reading_model_of_sensors(
        &ins,
        req.lat,
        req.az_deg,
        &ErrorSpec {
            noise_rad_s: req.sensor.noise_rad_s,
            sensor: &req.sensor.errors,
            scan: &req.scan_errors,
            schedule: &req.schedule,
        },
        &spec::other_errors_of(&req.others),
    )
    .map_err(|e| Invalid::new("sensor", "", e.to_string()))?;
    let mut served = Vec::new();
    let mut unavailable = Vec::new();
    let model_cov = model.covariance();
    for &id in req.estimators.as_deref().unwrap_or(&EstimatorId::ALL) {
        match Estimator::for_readings(id, &ins, cal, &model_cov) {
            Ok(_) => served.push(id),
            Err(e) if req.estimators.is_some() => {
                return Err(Invalid::new(
                    "estimators",
                    id.name(),
                    format!("this cell cannot serve it: {e}"),
                )
                .into());
            }
            Err(e) => unavailable.push(UnavailableReport {
                estimator: id,
                reason: e.to_string(),
            }),
        }
    }
    let cell = Cell::new(0, &ins, req.lat, req.az_deg, model, cal, &served)
        .expect("only the estimators that bind to the instrument");
    let u = cell.model().noise_free().to_vec();
    let truth = Calibration::perfect(&req.sensor.sensor, req.lat, req.az_deg);
    let estimators = cell.estimators().to_vec();
    let mc = if req.trials > 0 {
        Some(cell.run(req.seed, req.trials, KernelChoice::Auto, ctl)?)
    } else {
        None
    };
    let nf = cell.noise_free_errors();
    let ratio = cell
        .uniform_sigma()
        .map(|s| s / (req.sensor.sensor.scale_factor().abs() * EARTH_RATE_RAD_S));
    let defined = |e: &Estimator| e.truth(req.lat, req.az_deg).is_some();
    let cov = cell.model().covariance();
    let by = |id: EstimatorId| estimators.iter().find(|e| e.id() == id);
    let correlations = [
        (EstimatorId::Eq7, EstimatorId::Eq9),
        (EstimatorId::LsqAz, EstimatorId::LsqLat),
    ]
    .into_iter()
    .filter_map(|(a, b)| {
        let (ea, eb) = (by(a)?, by(b)?);
        let ok = defined(ea) && defined(eb);
        let c = propagation::first_order_cov(ea, eb, &u, &cov)
            .ok()
            .filter(|_| ok);
        let va = propagation::first_order_cov(ea, ea, &u, &cov).ok();
        let vb = propagation::first_order_cov(eb, eb, &u, &cov).ok();
        Some(CorrelationReport {
            azimuth: a,
            latitude: b,
            first_order_cov_deg2: c.map(|c| c.to_degrees().to_degrees()),
            first_order_corr: match (c, va, vb) {
                (Some(c), Some(va), Some(vb)) if va > 0.0 && vb > 0.0 => Some(c / (va * vb).sqrt()),
                _ => None,
            },
        })
    })
    .collect();
    let paths = cell.kernel_paths(crate::engine::KernelChoice::Auto);
    let reports = estimators
        .iter()
        .enumerate()
        .map(|(j, e)| {
            let est = e.evaluate(&u);
            let sens = cell.sensitivities(j);
            let st = mc.as_ref().map(|m| &m.estimators[j]);
            let m = st.map(|s| s.moments);
            let deg = |x: Option<f64>| x.map(f64::to_degrees);
            let so = cell.second_order_mean(j);
            EstimatorReport {
                estimator: e.id(),
                quantity: e.id().quantity(),
                description: e.id().description(),
                path: paths[j].to_string(),
                estimate_deg: est.ok().map(f64::to_degrees),
                noise_free_err_deg: nf[j].ok().map(f64::to_degrees),
                noise_free_undefined: nf[j].err(),
                trials: req.trials,
                undefined: st.map_or(0, |s| s.undefined),
                mc_mean_deg: match m {
                    Some(m) if m.n > 0 => Some(m.mean.to_degrees()),
                    _ => None,
                },
                mc_mean_se_deg: deg(m.and_then(|m| m.mean_se())),
                mc_std_deg: deg(m.and_then(|m| m.std())),
                mc_std_lo_deg: deg(m.and_then(|m| m.std_ci95()).map(|c| c.0)),
                mc_std_hi_deg: deg(m.and_then(|m| m.std_ci95()).map(|c| c.1)),
                mc_rms_deg: deg(m.and_then(|m| m.rms())),
                mc_max_abs_err_deg: deg(m.filter(|m| m.n > 0).map(|m| m.max_abs)),
                first_order_std_deg: deg(cell.first_order_std(j)),
                first_order_undefined: cell.first_order_std_or_why(j).err().filter(|_| est.is_ok()),
                published_std_deg: ratio
                    .and_then(|ratio| {
                        published::sigma(
                            e.id(),
                            req.lat.deg(),
                            req.az_deg,
                            published::C_PUBLISHED,
                            ratio,
                        )
                    })
                    .filter(|x| x.is_finite())
                    .map(f64::to_degrees),
                first_order_systematic_deg: cell
                    .first_order_systematic(j, &truth, &cal)
                    .map(f64::to_degrees),
                second_order_mean_deg: deg(so),
                expected_mean_deg: deg(nf[j].ok().zip(so).map(|(a, b)| a + b)),
                sensitivities: sens
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(key, value, d, c)| SensitivityReport {
                        key,
                        value,
                        per_unit_deg: d.to_degrees(),
                        contribution_deg: c.to_degrees(),
                    })
                    .collect(),
                noise_budget: cell
                    .noise_budget(j)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(source, sd)| BudgetReport {
                        source,
                        first_order_std_deg: sd.to_degrees(),
                    })
                    .collect(),
            }
        })
        .collect();
    Ok(PointReport {
        lat_deg: req.lat.deg(),
        az_deg: req.az_deg,
        bias_deg_h: req.sensor.sensor.bias_rad_s() / DEG_PER_H,
        scale_factor: req.sensor.sensor.scale_factor(),
        noise_deg_h: req.sensor.noise_rad_s / DEG_PER_H,
        sensor_errors: req.sensor.errors,
        sensor_file: req.sensor_file.clone(),
        scan_errors: req.scan_errors,
        sensors: req.others.clone(),
        schedule: ScheduleReport::of(&req.schedule),
        seed: req.seed,
        trials: req.trials,
        readings: u
            .iter()
            .enumerate()
            .map(|(r, &v)| (&scan.positions()[r / ins.sensors().len()], r, v))
            .map(|(p, r, v)| ReadingReport {
                sensor: ins.sensor_of(r),
                position: p.paper_position().map_or(0, |q| q.number()),
                az_offset_deg: p.az_offset_deg(),
                elev_deg: p.elev_deg(),
                value_deg_h: v / DEG_PER_H,
            })
            .collect(),
        estimators: reports,
        unavailable,
        correlations,
    })
}
