//! Sample-level mode: one sensor's output at a sampling rate, to validate
//! the averaged (per-reading) model of [`crate::model::imperfections`].
//!
//! Sample `j` is the sensor's output averaged over its sampling interval
//! `[jΔ, (j + 1)Δ]` — what an integrating gyro's angle increment over `Δ`
//! is — drawn from the exact one-step laws of [`crate::num::gauss_markov`]: angle random walk
//! (variance `N²/Δ`), the Brownian rate random walk and the Gauss–Markov
//! bias instability with their interval integrals, plus turn-on bias and
//! linear drift. Between dwells the processes run on through the
//! transition. Averaging a dwell's samples therefore gives exactly the
//! window average the per-reading model draws in one step, whatever `Δ`.
//! The per-reading white noise (`sensor.noise_deg_h`, σ of one reading, a
//! read-out error rather than a rate process) is added to each scan
//! reading in both modes; the static record, which has no readings, does
//! not carry it.
//!
//! [`crate::num::allan`] computes the overlapping Allan deviation of a
//! record, and [`crate::studies::allan::analyse`] recovers the noise
//! coefficients from it.

use serde::Serialize;

use crate::model::earth::DEG_PER_H;
use crate::model::imperfections::sampled::{
    Normals, NotWhole, record, scan_readings, scan_samples,
};
use crate::model::imperfections::{ErrorModel, ErrorSpec, Schedule, SensorErrors, Term};
use crate::num::allan::{FitOptions, Noise};
use crate::num::show::Short;
use crate::studies::StudyError;
use crate::studies::allan::model_of;
use crate::studies::spec::{Invalid, Study};

pub use crate::model::imperfections::BiasProcess;

/// A recorded scan of run `run` of `study`'s sensor along its scan and
/// schedule at (`lat`, `az_deg`), sample by sample under `seed`, with every
/// error of the model: the systematic sensor and gimbal errors, the run's
/// random scale factor and indexing, the bias process sample by sample
/// (quantised if the sensor has a quantum) and the per-reading noise as a
/// constant over each dwell. Rows of (time s, table angle °, elevation °,
/// scan position from 1, rate rad/s), the form `gyrolat estimate` reads.
pub fn recorded_scan(
    study: &Study,
    lat: crate::model::earth::Latitude,
    az_deg: f64,
    rate_hz: f64,
    seed: u64,
    run: u64,
) -> Result<Vec<ScanRow>, Invalid> {
    let mut c = study.cell(0);
    (c.lat_deg, c.az_deg) = (lat.deg(), az_deg);
    let (spec, ins, _, _) = study.model(&c)?;
    let schedule = study.schedule(&c, ins.scan().len())?;
    let scan_errors = study.scan_errors(&c);
    let model = ErrorModel::new(
        &ins,
        lat,
        az_deg,
        &ErrorSpec {
            noise_rad_s: 0.0,
            sensor: &spec.errors,
            scan: &scan_errors,
            schedule: &schedule,
        },
    )
    .map_err(|e| Invalid::new("sensor", "", e.to_string()))?;
    // The run's own draws, each from a stream of its own.
    let (sf, index) = model.per_run_sigmas();
    let mut z = Normals::new(seed, run, RUN_STREAM);
    let k_rel = sf * z.next();
    let eta: Vec<f64> = (0..ins.scan().len()).map(|_| index * z.next()).collect();
    let u = model.process_free_readings(k_rel, &eta);
    let k = spec.sensor.scale_factor();
    let p = BiasProcess::new(&bias_terms(&spec.errors)).scaled(k);
    let dt = 1.0 / rate_hz;
    let mut rows = Vec::new();
    let dwells = scan_samples(p, &schedule, &u, rate_hz, seed, run).map_err(not_whole)?;
    for (i, start, samples) in dwells {
        let pos = &ins.scan().positions()[i];
        let readout = spec.noise_rad_s * z.next();
        for (j, y) in samples.into_iter().enumerate() {
            rows.push((
                start + j as f64 * dt,
                pos.az_offset_deg(),
                pos.elev_deg(),
                i + 1,
                y + readout,
            ));
        }
    }
    Ok(rows)
}

/// One sample of a recorded scan: time (s), table angle (°), elevation (°),
/// scan position (from 1), rate (rad/s).
pub type ScanRow = (f64, f64, f64, usize, f64);

/// The stream of a recorded scan's per-run draws.
const RUN_STREAM: u64 = 0x5343_414e;

/// A dwell that is not a whole number of samples, as the key it comes from.
fn not_whole(e: NotWhole) -> Invalid {
    Invalid::new(
        "schedule.dwell_s",
        e.0,
        format!("must be a whole number of samples at {} Hz", Short(e.1)),
    )
}

/// Monte Carlo statistics of one estimator's error in one mode, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean error.
    pub mc_mean_deg: f64,
    /// Standard error of the mean.
    pub mc_mean_se_deg: f64,
    /// Standard deviation.
    pub mc_std_deg: f64,
    /// Lower end of the σ's 95 % interval (kurtosis-based).
    pub mc_std_lo_deg: f64,
    /// Upper end of it.
    pub mc_std_hi_deg: f64,
}

impl Spread {
    /// The standard error of σ implied by its 95 % interval.
    pub fn std_se_deg(&self) -> f64 {
        (self.mc_std_hi_deg - self.mc_std_lo_deg) / 3.92
    }
}

/// Statistics of one estimator from both modes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeComparison {
    /// Estimator.
    pub estimator: crate::estimators::EstimatorId,
    /// Trials of each mode.
    pub trials: u64,
    /// Sample-level mode.
    pub samples: Spread,
    /// Per-reading model.
    pub readings: Spread,
    /// First-order σ of the per-reading model, degrees.
    pub first_order_std_deg: Option<f64>,
}

impl ModeComparison {
    /// The two modes' difference in mean and in σ, each in standard errors
    /// of the difference: `(z_mean, z_std)`.
    pub fn z(&self) -> (f64, f64) {
        let (a, b) = (self.samples, self.readings);
        (
            (a.mc_mean_deg - b.mc_mean_deg) / a.mc_mean_se_deg.hypot(b.mc_mean_se_deg),
            (a.mc_std_deg - b.mc_std_deg) / a.std_se_deg().hypot(b.std_se_deg()),
        )
    }
}

fn summary(m: &crate::num::stats::Moments) -> Spread {
    let (lo, hi) = m.std_ci95().unwrap_or((f64::NAN, f64::NAN));
    Spread {
        mc_mean_deg: m.mean.to_degrees(),
        mc_mean_se_deg: m.mean_se().unwrap_or(f64::NAN).to_degrees(),
        mc_std_deg: m.std().unwrap_or(f64::NAN).to_degrees(),
        mc_std_lo_deg: lo.to_degrees(),
        mc_std_hi_deg: hi.to_degrees(),
    }
}

/// Runs `trials` scans sample by sample at `rate_hz` and the same number
/// through the per-reading model (its own random streams), and compares
/// every estimator of `cell`. `cell`'s model must carry the bias process
/// `p` and the per-reading white noise `noise_rad_s` only (no scale-factor,
/// geometric or quantisation errors), and `schedule` must be the one it was
/// built with. The stop flag of `ctl` is polled at every batch of scans.
#[allow(clippy::too_many_arguments)] // the run's inputs, each a different kind
pub fn compare_modes(
    cell: &crate::engine::Cell,
    p: BiasProcess,
    noise_rad_s: f64,
    schedule: &Schedule,
    nominal: &[f64],
    rate_hz: f64,
    trials: u64,
    seed: u64,
    ctl: &crate::engine::Control,
) -> Result<Vec<ModeComparison>, StudyError> {
    use rayon::prelude::*;
    let ne = cell.estimators().len();
    let truths: Vec<Option<f64>> = cell
        .estimators()
        .iter()
        .map(|e| e.truth(cell.lat(), cell.az_deg()))
        .collect();
    // Batches of trials in order, merged in order: the same on any number
    // of threads. Chunks of batches keep memory bounded for any count.
    let per = 256u64;
    let chunk = 64u64;
    let n_batches = trials.div_ceil(per);
    let mut total = vec![crate::num::stats::Moments::default(); ne];
    let mut b0 = 0;
    while b0 < n_batches {
        let b1 = (b0 + chunk).min(n_batches);
        let batches: Vec<Result<Vec<crate::num::stats::Moments>, StudyError>> = (b0..b1)
            .into_par_iter()
            .map(|b| {
                let mut sums = vec![crate::num::stats::PowerSums::default(); ne];
                if ctl.stopped() {
                    return Err(StudyError::Run(crate::engine::RunError::Interrupted));
                }
                for run in b * per..((b + 1) * per).min(trials) {
                    let u = scan_readings(
                        p.clone(),
                        noise_rad_s,
                        schedule,
                        nominal,
                        rate_hz,
                        seed,
                        run,
                    )
                    .map_err(not_whole)?;
                    for (j, e) in cell.estimators().iter().enumerate() {
                        if let (Some(t), Ok(v)) = (truths[j], e.evaluate(&u)) {
                            let err = e.error(v, t);
                            sums[j].push(err, err.abs());
                        }
                    }
                }
                Ok(sums.iter().map(|s| s.moments(0.0)).collect())
            })
            .collect();
        for b in batches {
            for (t, m) in total.iter_mut().zip(b?) {
                t.merge(&m);
            }
        }
        b0 = b1;
    }
    let model = cell.run(seed, trials, crate::engine::KernelChoice::General, ctl)?;
    Ok((0..ne)
        .map(|j| ModeComparison {
            estimator: cell.estimators()[j].id(),
            trials,
            samples: summary(&total[j]),
            readings: summary(&model.estimators[j].moments),
            first_order_std_deg: cell.first_order_std(j).map(f64::to_degrees),
        })
        .collect())
}

/// Only the bias-process terms of `e` (what the sample-level mode draws
/// sample by sample: the rate noises, turn-on bias, drift, the quantiser).
pub fn bias_terms(e: &SensorErrors) -> SensorErrors {
    use Term::*;
    let mut out = SensorErrors::default();
    for t in Term::sensor_terms() {
        let keep = match t {
            Arw | TurnOnBias | Drift | Rrw | BiasInstability | CorrelationTime | Flicker
            | FlickerTauMin | FlickerTauMax | Quantization => true,
            SfAsymmetry | SfNonlinearity | SfRandom | GSensitivity | IndexingError
            | IndexingNoise | TiltNorth | TiltEast | VerticalUpError | VerticalDownError => false,
        };
        if keep {
            t.set_sensor(&mut out, t.value(e, &Default::default()));
        }
    }
    out
}

/// One row of the sample-level `allan.csv`, °/h.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AllanRow {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Overlapping cluster differences in the estimate.
    pub terms: u64,
    /// Equivalent degrees of freedom for the noise ruling this τ.
    pub edf: f64,
    /// Measured Allan deviation.
    pub adev_deg_h: f64,
    /// Lower end of its 95 % interval.
    pub adev_lo_deg_h: f64,
    /// Upper end.
    pub adev_hi_deg_h: f64,
    /// The configured process's Allan deviation.
    pub model_adev_deg_h: f64,
    /// The fitted model's Allan deviation; none without a fit.
    pub fit_adev_deg_h: Option<f64>,
}

/// A coefficient as configured and as recovered from the record, in its
/// IEEE unit ([`crate::studies::allan::ieee_unit`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Recovered {
    /// The noise.
    pub noise: Noise,
    /// The coefficient: the IEEE symbol (`Q`, `N`, `B`, `K`, `R`), `GM`
    /// for a Gauss–Markov term's σ and `τc` for its correlation time.
    pub symbol: &'static str,
    /// Its unit (`°/√h`, …; `s` for `τc`).
    pub unit: &'static str,
    /// Configured.
    pub configured: f64,
    /// Recovered (0 if the fit set it to 0; none without a fit).
    pub recovered: Option<f64>,
    /// recovered / configured − 1, where configured ≠ 0.
    pub relative_error: Option<f64>,
    /// Whether the record determines it.
    pub determined: bool,
}

/// What `samples` reports.
#[derive(Debug, Clone, Serialize)]
pub struct SamplesReport {
    /// The coefficients configured and recovered: `Q, N, B, K, R`, then the
    /// Gauss–Markov bias's σ and correlation time (s) where configured.
    pub coefficients: Vec<Recovered>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Samples in the record.
    pub samples: usize,
    /// The curve.
    pub curve: Vec<AllanRow>,
    /// The record's Allan analysis.
    #[serde(skip)]
    pub allan: crate::studies::allan::AllanReport,
    /// Sample-level scans against the per-reading model.
    pub modes: Vec<ModeComparison>,
    /// The static record, rad/s, if it was asked for.
    #[serde(skip)]
    pub record: Vec<f64>,
}

impl SamplesReport {
    /// Assembles the report of a record of the process of `e` and its analysis `a`.
    pub fn new(
        e: &SensorErrors,
        a: crate::studies::allan::AllanReport,
        modes: Vec<ModeComparison>,
    ) -> Self {
        use crate::studies::allan::ieee_unit;
        let configured = model_of(e);
        let fit = a.fit.as_ref();
        let mut coefficients: Vec<Recovered> = Noise::IEEE
            .iter()
            .enumerate()
            .map(|(i, &noise)| (noise, configured.coef[i]))
            .chain(configured.gm.map(|g| (Noise::GaussMarkov, g.0)))
            .map(|(noise, c)| {
                let (unit, k) = ieee_unit(noise);
                let r = fit.map(|f| f.get(noise).map_or(0.0, |x| x.value));
                Recovered {
                    noise,
                    symbol: noise.symbol(),
                    unit,
                    configured: c * k,
                    recovered: r.map(|r| r * k),
                    relative_error: r.filter(|_| c != 0.0).map(|r| r / c - 1.0),
                    determined: fit.and_then(|f| f.get(noise)).is_some_and(|x| x.determined),
                }
            })
            .collect();
        if let Some((_, tc)) = configured.gm {
            let r = fit.and_then(|f| f.gm_correlation_time_s);
            coefficients.push(Recovered {
                noise: Noise::GaussMarkov,
                symbol: "τc",
                unit: "s",
                configured: tc,
                recovered: r,
                relative_error: r.map(|r| r / tc - 1.0),
                determined: coefficients.last().is_some_and(|c| c.determined),
            });
        }
        let p = BiasProcess::new(&bias_terms(e));
        let curve = a
            .curve
            .iter()
            .map(|q| AllanRow {
                tau_s: q.tau_s,
                terms: q.terms,
                edf: q.edf,
                adev_deg_h: q.adev / DEG_PER_H,
                adev_lo_deg_h: q.adev_lo / DEG_PER_H,
                adev_hi_deg_h: q.adev_hi / DEG_PER_H,
                model_adev_deg_h: p.avar(q.tau_s).sqrt() / DEG_PER_H,
                fit_adev_deg_h: q.fit_adev.map(|f| f / DEG_PER_H),
            })
            .collect();
        Self {
            coefficients,
            rate_hz: a.rate_hz,
            samples: a.samples,
            curve,
            allan: a,
            modes,
            record: Vec::new(),
        }
    }
}

/// What the sample-level mode computes: a static record of `samples`
/// samples at `rate_hz` of the study's sensor, and `scans` scans at
/// (`lat`, `az_deg`) taken each way. Made by [`SamplesRequest::new`],
/// which validates it.
#[derive(Debug, Clone)]
pub struct SamplesRequest {
    pub(crate) study: Study,
    pub(crate) rate_hz: f64,
    pub(crate) samples: usize,
    pub(crate) lat: crate::model::earth::Latitude,
    pub(crate) az_deg: f64,
    pub(crate) scans: u64,
    pub(crate) seed: u64,
    pub(crate) keep_record: bool,
}

/// Most samples the sample-level scans may draw: about three hours of one
/// core at the ~10⁷ samples per second they run at with a full error model
/// (measured: 3.6·10⁸ samples of the tactical FOG preset in 44 s).
pub const MAX_SCAN_SAMPLES: f64 = 1e11;

impl SamplesRequest {
    /// A static record of `hours` at `rate_hz` (100 to 5·10⁷ samples) of
    /// `study`'s sensor, and `scans` scans each way at (`lat_deg`,
    /// `az_deg`), every one of their samples drawn (at most
    /// [`MAX_SCAN_SAMPLES`]); `keep_record` keeps the record for export.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        study: Study,
        rate_hz: f64,
        hours: f64,
        lat_deg: f64,
        az_deg: f64,
        scans: u64,
        seed: u64,
        keep_record: bool,
    ) -> Result<Self, Invalid> {
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1e5) {
            return Err(Invalid::new("rate_hz", rate_hz, "must be in (0, 100000]"));
        }
        let n = hours * 3600.0 * rate_hz;
        if !(n.is_finite() && (100.0..=5e7).contains(&n)) {
            return Err(Invalid::new(
                "hours",
                hours,
                "the record must have 100 to 5e7 samples at the sampling rate (16 bytes of memory each)",
            ));
        }
        let lat = study.location("lat_deg", lat_deg)?;
        let az_deg = crate::studies::spec::azimuth("az_deg", az_deg)?;
        // Each scan is taken sample by sample: bound the samples, not the scans.
        let c = study.cell(0);
        let scan = study.scan(&c)?;
        let per_scan = (study
            .schedule(&c, scan.len())?
            .dwell_s()
            .iter()
            .sum::<f64>()
            * rate_hz)
            .max(1.0);
        if scans as f64 * per_scan > MAX_SCAN_SAMPLES {
            return Err(Invalid::new(
                "scans",
                scans,
                format!(
                    "{scans} scans of {} samples each is {} samples, more than the {} this study draws (hours of one core); give fewer scans or a lower sampling rate",
                    Short(per_scan),
                    Short(scans as f64 * per_scan),
                    Short(MAX_SCAN_SAMPLES)
                ),
            ));
        }
        Ok(Self {
            study,
            rate_hz,
            samples: n as usize,
            lat,
            az_deg,
            scans,
            seed,
            keep_record,
        })
    }
}

/// What [`run`] of `req` will take on this machine: timed on runs of 2 %
/// and 10 % of its record and scans, extrapolated along the line through
/// them (a small study is timed whole).
pub fn estimate(
    req: &SamplesRequest,
    ctl: &crate::engine::Control,
) -> Result<crate::studies::cost::Estimate, StudyError> {
    let time_at = |f: f64| -> Result<f64, StudyError> {
        let mut r = req.clone();
        r.samples = ((req.samples as f64 * f).round() as usize).max(100);
        r.scans = (req.scans as f64 * f).round() as u64;
        r.keep_record = false;
        let t0 = std::time::Instant::now();
        run(&r, ctl)?;
        Ok(t0.elapsed().as_secs_f64())
    };
    let seconds = if req.samples <= 200_000 {
        time_at(1.0)?
    } else {
        // Both parts grow with their count: the record and its analysis
        // with the samples, the scans with their number. A line through
        // two small runs (after a warm-up) gives the fixed and the
        // proportional part.
        let (f1, f2) = (0.02, 0.1);
        time_at(f1)?;
        let (t1, t2) = (time_at(f1)?, time_at(f2)?);
        let slope = ((t2 - t1) / (f2 - f1)).max(0.0);
        (t1 - slope * f1).max(0.0) + slope
    };
    Ok(crate::studies::cost::Estimate {
        what: format!(
            "samples: a record of {} samples and 2 x {} scans",
            req.samples, req.scans
        ),
        seconds,
    })
}

/// Runs the sample-level mode: the record's Allan deviation and fitted
/// coefficients, and the scans compared with the per-reading model.
pub fn run(
    req: &SamplesRequest,
    ctl: &crate::engine::Control,
) -> Result<SamplesReport, StudyError> {
    let study = &req.study;
    let mut c = study.cell(0);
    (c.lat_deg, c.az_deg) = (req.lat.deg(), req.az_deg);
    let errors = study.sensor_errors(&c);
    let p = BiasProcess::new(&errors);
    let rec = record(p.clone(), req.rate_hz, req.samples, req.seed, u64::MAX);
    if ctl.stopped() {
        return Err(StudyError::Run(crate::engine::RunError::Interrupted));
    }
    let fit = FitOptions {
        gauss_markov: p.gm.is_some(),
        ..FitOptions::default()
    };
    let analysis = crate::studies::allan::analyse(
        &crate::studies::allan::AllanRequest::new(
            rec,
            req.rate_hz,
            crate::studies::allan::RecordKind::RateRadS,
            0,
            req.seed,
            fit,
        )?,
        ctl,
    )?;
    let comparison = if req.scans > 0 {
        let (spec, ins, cal, _) = study.model(&c)?;
        let schedule = study.schedule(&c, ins.scan().len())?;
        let bias_only = bias_terms(&errors);
        let model = crate::model::imperfections::reading_model(
            &ins,
            req.lat,
            req.az_deg,
            &crate::model::imperfections::ErrorSpec {
                noise_rad_s: spec.noise_rad_s,
                sensor: &bias_only,
                scan: &crate::model::imperfections::ScanErrors::default(),
                schedule: &schedule,
            },
        )
        .map_err(|e| Invalid::new("sensor", "", e.to_string()))?;
        let cal = crate::model::sensor::Calibration {
            lat_rad: req.lat.rad(),
            az_rad: req.az_deg.to_radians(),
            ..cal
        };
        let cell =
            crate::engine::Cell::new(0, &ins, req.lat, req.az_deg, model, cal, study.estimators())
                .map_err(|e| Invalid::new("estimators", "", e.to_string()))?;
        let nominal = ins.readings(req.lat, req.az_deg);
        let k = ins.sensors()[0].sensor.scale_factor();
        compare_modes(
            &cell,
            p.clone().scaled(k),
            spec.noise_rad_s,
            &schedule,
            &nominal,
            req.rate_hz,
            req.scans,
            req.seed,
            ctl,
        )?
    } else {
        Vec::new()
    };
    let mut report = SamplesReport::new(&errors, analysis, comparison);
    if req.keep_record {
        report.record = record(p, req.rate_hz, req.samples, req.seed, u64::MAX);
    }
    Ok(report)
}
