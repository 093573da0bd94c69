//! Azimuth and latitude from a recorded scan, with an uncertainty from a
//! noise model of the sensor.
//!
//! # Dwells
//! Samples are grouped into dwells by a `position` column if the record has
//! one (a new dwell where its value changes), else by angle: a dwell lasts
//! while the table angle and elevation stay within `angle_tol_deg` of its
//! first sample's (default from the data: five times the finest step below
//! 1°, between 0.05° and 1°, 0.1° where the angles never jitter). A record
//! whose angle moves by a steady step at (nearly) every sample is a
//! carousel: each sample is then a position sweeping that step, and
//! consecutive samples are merged into at most [`MAX_POSITIONS`] longer
//! sweeps. The first `settle_s` seconds of each dwell are dropped, and a
//! dwell with fewer than [`MIN_SAMPLES`] samples left is a transition,
//! dropped and counted. A dwell's mean angles within the tolerance of a
//! multiple of 90° (elevation 0 or ±90°) are taken to be that position.
//!
//! # Uncertainty
//! Each estimator's σ is its first-order σ, `√(gᵀΣg)`, with `Σ` the dwell
//! means' covariance over the recorded time line — correlation between
//! dwells included. `Σ` comes from a noise model:
//! - a sensor's errors (`--sensor`, a study's `[sensor]`): the simulator's
//!   exact window covariances, evaluated at the scan's own estimate;
//! - by default the IEEE model fitted to the record itself: the pooled
//!   Allan variance of the dwells (each less its mean), fitted with a
//!   Gauss–Markov term; each term's covariance over the windows (white angle
//!   noise, angle random walk, flicker through its Gauss–Markov terms, rate
//!   random walk, the Gauss–Markov bias). A rate ramp is systematic and
//!   not in `Σ`; correlation longer than the dwells cannot be seen and is
//!   not in it either (give the sensor's model then);
//! - `white`: independent dwells, the pooled sample variance over each
//!   dwell's count times the Allan ratio at the longest τ within the
//!   dwells (a point estimate, at least 1), for noise correlated within them.
//!
//! `gls_az` and `gls_lat` weigh by `Σ`. A χ² of the generalised
//! least-squares residuals against `Σ` says whether the readings scatter
//! more than the model explains.

use nalgebra::DMatrix;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::engine::{Control, RunError};
use crate::estimators::{Estimator, EstimatorId, Quantity};
use crate::model::earth::{DEG_PER_H, Latitude};
use crate::model::imperfections::process::{self, Window};
use crate::model::imperfections::{ErrorModel, ErrorSpec, ScanErrors, Schedule, SensorErrors};
use crate::model::instrument::Instrument;
use crate::model::scan::{Position, Scan};
use crate::model::sensor::{Calibration, Sensor};
use crate::num::allan::{self, FitOptions, Noise, NoiseModel, cluster_sizes, edf};
use crate::propagation;
use crate::studies::StudyError;
use crate::studies::spec::Invalid;

/// Fewest samples a dwell must keep.
pub const MIN_SAMPLES: usize = 10;
/// Most positions (dwells or carousel sweeps) an estimate takes: their
/// covariance is dense.
pub const MAX_POSITIONS: usize = 2048;

/// One sample of a recorded scan, rates in rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time_s: f64,
    /// Table angle from the first horizontal position, degrees.
    pub az_deg: f64,
    /// Elevation, degrees.
    pub elev_deg: f64,
    /// The `position` column's value, if the record has one.
    pub position: Option<i64>,
    /// The sensor's output, rad/s.
    pub rate: f64,
}

/// Where each estimator's σ comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum NoiseSource {
    /// A sensor's errors (and where they came from).
    Sensor(SensorErrors, String),
    /// The IEEE model fitted to the record itself.
    Fitted,
    /// Independent dwells, the record's own scatter.
    White,
}

/// What to estimate: made by [`EstimateRequest::new`], which validates it.
#[derive(Debug, Clone)]
pub struct EstimateRequest {
    samples: Vec<Sample>,
    polarity: f64,
    angle_tol_deg: Option<f64>,
    settle_s: f64,
    noise: NoiseSource,
    lat_deg: Option<f64>,
    scale_factor: Option<f64>,
}

impl EstimateRequest {
    /// The estimate of `samples` from a sensor of polarity `polarity` (±1),
    /// dwells told apart at `angle_tol_deg` (> 0; default from the data),
    /// `settle_s` (≥ 0) dropped from each, σ from `noise`; `lat_deg` and
    /// `scale_factor` the believed latitude and scale factor that
    /// `two_pos_az` needs (without both it is not tried).
    pub fn new(
        samples: Vec<Sample>,
        polarity: f64,
        angle_tol_deg: Option<f64>,
        settle_s: f64,
        noise: NoiseSource,
        lat_deg: Option<f64>,
        scale_factor: Option<f64>,
    ) -> Result<Self, Invalid> {
        if polarity != 1.0 && polarity != -1.0 {
            return Err(Invalid::new("polarity", polarity, "must be 1 or -1"));
        }
        if let Some(t) = angle_tol_deg.filter(|t| !(t.is_finite() && *t > 0.0 && *t < 45.0)) {
            return Err(Invalid::new(
                "angle_tol_deg",
                t,
                "must be finite, > 0 and < 45",
            ));
        }
        if !(settle_s.is_finite() && settle_s >= 0.0) {
            return Err(Invalid::new(
                "settle_s",
                settle_s,
                "must be finite and >= 0",
            ));
        }
        if let Some(l) = lat_deg {
            crate::studies::spec::latitude("lat_deg", l)?;
        }
        if let Some(k) = scale_factor.filter(|k| !(k.is_finite() && *k != 0.0)) {
            return Err(Invalid::new(
                "scale_factor",
                k,
                "must be finite and non-zero",
            ));
        }
        if samples.len() < 2 * MIN_SAMPLES {
            return Err(Invalid::new(
                "readings",
                format!("{} samples", samples.len()),
                format!("needs at least {}", 2 * MIN_SAMPLES),
            ));
        }
        // Every statistic squares the rates: keep them where that is finite
        // and far from the subnormals.
        let big = samples.iter().map(|s| s.rate.abs()).fold(0.0, f64::max);
        if !(1e-100..1e100).contains(&big) {
            return Err(Invalid::new(
                "readings",
                format!("rates up to {} rad/s", crate::num::show::Short(big)),
                "out of the range a scan can be computed in (1e-100 to 1e100 rad/s): check the rate column's unit",
            ));
        }
        Ok(Self {
            samples,
            polarity,
            angle_tol_deg,
            settle_s,
            noise,
            lat_deg,
            scale_factor,
        })
    }
}

/// One dwell (or carousel sweep) of the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dwell {
    /// Table angle from the first horizontal position, degrees (a sweep's mid-angle).
    pub az_offset_deg: f64,
    /// Elevation, degrees.
    pub elev_deg: f64,
    /// The angle swept while it was read, degrees (0: stop and go).
    pub sweep_deg: f64,
    /// Time of its first kept sample, s from the record's start.
    pub start_s: f64,
    /// Its kept samples.
    pub samples: usize,
    /// Its reading (the samples' mean), °/h.
    pub value_deg_h: f64,
    /// Its σ from the noise model, °/h.
    pub std_deg_h: f64,
}

/// One estimator's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateRow {
    /// The estimator.
    pub estimator: EstimatorId,
    /// Azimuth or latitude.
    pub quantity: Quantity,
    /// The estimate, degrees.
    pub estimate_deg: Option<f64>,
    /// Its first-order σ from the noise model, degrees.
    pub first_order_std_deg: Option<f64>,
}

/// The generalised least-squares residuals against the noise model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Consistency {
    /// `rᵀΣ⁻¹r` of the generalised least-squares fit.
    pub chi2: f64,
    /// Its degrees of freedom (readings − 4; − 3 for directions at one elevation).
    pub dof: u64,
    /// `P(χ² ≥ chi2)`: small values say the readings scatter more than
    /// the noise model explains (drift, turn errors, a model that is wrong).
    pub p_value: f64,
}

/// What a recorded scan gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateReport {
    /// How the samples were grouped.
    pub grouping: String,
    /// Sampling rate inferred from the time stamps, Hz.
    pub rate_hz: f64,
    /// The dwells (or sweeps) used.
    pub dwells: Vec<Dwell>,
    /// Samples dropped: settling and transitions.
    pub dropped_samples: usize,
    /// Every estimator the positions allow.
    pub estimators: Vec<EstimateRow>,
    /// The estimators tried that these positions do not serve, with why.
    pub unavailable: Vec<(EstimatorId, String)>,
    /// The consistency check, where there are more readings than unknowns.
    pub consistency: Option<Consistency>,
    /// The noise model behind every σ.
    pub noise_model: String,
}

/// The estimators tried, in report order.
const TRIED: [EstimatorId; 11] = [
    EstimatorId::Eq5,
    EstimatorId::Eq7,
    EstimatorId::Eq9,
    EstimatorId::SixLat,
    EstimatorId::Eq8Eq7,
    EstimatorId::TwoPosAz,
    EstimatorId::CarouselAz,
    EstimatorId::LsqAz,
    EstimatorId::LsqLat,
    EstimatorId::GlsAz,
    EstimatorId::GlsLat,
];

/// The dwells of a record: grouped, settled, transitions dropped.
struct Grouped {
    how: String,
    /// `(az, elev, sweep, indices of the kept samples)`.
    dwells: Vec<(f64, f64, f64, Vec<usize>)>,
    dropped: usize,
}

/// The angle step between consecutive samples, degrees, unwrapped.
fn step(a: f64, b: f64) -> f64 {
    let d = b - a;
    d - 360.0 * (d / 360.0).round()
}

fn group(req: &EstimateRequest) -> Grouped {
    let s = &req.samples;
    let n = s.len();
    let steps: Vec<(f64, f64)> = s
        .windows(2)
        .map(|w| {
            (
                step(w[0].az_deg, w[1].az_deg),
                w[1].elev_deg - w[0].elev_deg,
            )
        })
        .collect();
    let fine = steps
        .iter()
        .flat_map(|&(a, e)| [a.abs(), e.abs()])
        .filter(|&d| d > 0.0 && d < 1.0)
        .fold(f64::INFINITY, f64::min);
    let tol = req.angle_tol_deg.unwrap_or(if fine.is_finite() {
        (5.0 * fine).clamp(0.05, 1.0)
    } else {
        0.1
    });
    // A carousel: (nearly) every step moves, by a steady amount, at one elevation.
    let moving = steps.iter().filter(|st| st.0.abs() > tol).count();
    let mut az_steps: Vec<f64> = steps.iter().map(|st| st.0).collect();
    az_steps.sort_by(f64::total_cmp);
    let median = az_steps.get(az_steps.len() / 2).copied().unwrap_or(0.0);
    let steady = steps
        .iter()
        .filter(|st| (st.0 - median).abs() <= 0.2 * median.abs() && st.1.abs() <= tol)
        .count();
    if !s.iter().any(|x| x.position.is_some())
        && median.abs() > tol
        && moving as f64 >= 0.9 * steps.len() as f64
        && steady as f64 >= 0.9 * steps.len() as f64
    {
        let per = n.div_ceil(MAX_POSITIONS);
        let dwells = (0..n)
            .step_by(per)
            .map(|i| {
                let idx: Vec<usize> = (i..(i + per).min(n)).collect();
                let k = idx.len() as f64;
                // Each sample's angle is its mid-angle: the merged sweep's
                // mid-angle is their mean, its sweep k steps.
                let first = s[idx[0]].az_deg;
                let mid = first + idx.iter().map(|&j| step(first, s[j].az_deg)).sum::<f64>() / k;
                let el = idx.iter().map(|&j| s[j].elev_deg).sum::<f64>() / k;
                (mid, el, median * k, idx)
            })
            .collect();
        return Grouped {
            how: format!(
                "carousel: {:.6}° a sample{}",
                median,
                if per > 1 {
                    format!(", merged {per} samples a sweep")
                } else {
                    String::new()
                }
            ),
            dwells,
            dropped: 0,
        };
    }
    let by_position = s.iter().any(|x| x.position.is_some());
    let mut runs: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        let new = match runs.last() {
            None => true,
            Some(r) => {
                let f = &s[r[0]];
                if by_position {
                    s[i].position != f.position
                } else {
                    step(f.az_deg, s[i].az_deg).abs() > tol
                        || (s[i].elev_deg - f.elev_deg).abs() > tol
                }
            }
        };
        if new {
            runs.push(vec![i]);
        } else if let Some(r) = runs.last_mut() {
            r.push(i);
        }
    }
    let mut dropped = 0;
    let mut dwells = Vec::new();
    for r in runs {
        let t0 = s[r[0]].time_s;
        let kept: Vec<usize> = r
            .iter()
            .copied()
            .filter(|&j| s[j].time_s - t0 >= req.settle_s)
            .collect();
        dropped += r.len() - kept.len();
        if kept.len() < MIN_SAMPLES {
            dropped += kept.len();
            continue;
        }
        let k = kept.len() as f64;
        let first = s[kept[0]].az_deg;
        let az = first + kept.iter().map(|&j| step(first, s[j].az_deg)).sum::<f64>() / k;
        let el = kept.iter().map(|&j| s[j].elev_deg).sum::<f64>() / k;
        // Within the tolerance of a position of the paper's grid: that position.
        let snap = |x: f64, grid: f64| {
            let g = grid * (x / grid).round();
            if (x - g).abs() <= tol { g } else { x }
        };
        dwells.push((snap(az, 90.0), snap(el, 90.0), 0.0, kept));
    }
    Grouped {
        how: if by_position {
            "by the position column".into()
        } else {
            format!("by angle within {tol}°")
        },
        dwells,
        dropped,
    }
}

/// The covariance of the window means of noise model `m` (rad/s units)
/// over `windows`: every term's exact window covariance; white angle
/// noise makes back-to-back windows share their boundary's angle.
fn model_cov(m: &NoiseModel, flicker_range: (f64, f64), windows: &[Window]) -> DMatrix<f64> {
    let [q, n, b, k, _] = m.coef;
    let flicker = allan::flicker_terms(b, flicker_range.0, flicker_range.1);
    let gms: Vec<(f64, f64)> = m.gm.into_iter().chain(flicker).collect();
    let nw = windows.len();
    DMatrix::from_fn(nw, nw, |i, j| {
        let (a, c) = (windows[i], windows[j]);
        let mut v = k * k * process::rrw_cov(a, c);
        for &(s, tc) in &gms {
            v += s * s * process::gm_cov(a, c, tc);
        }
        if i == j {
            v += n * n / a.dwell_s + 2.0 * q * q / (a.dwell_s * a.dwell_s);
        } else if (a.end_s() - c.start_s).abs() < 1e-9 * a.dwell_s
            || (c.end_s() - a.start_s).abs() < 1e-9 * a.dwell_s
        {
            v -= q * q / (a.dwell_s * c.dwell_s);
        }
        v
    })
}

/// Every estimator the dwells allow, from their mean readings, with σ
/// from the noise model.
pub fn estimate(req: &EstimateRequest, ctl: &Control) -> Result<EstimateReport, StudyError> {
    let s = &req.samples;
    let mut dts: Vec<f64> = s.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts.get(dts.len() / 2).copied().unwrap_or(0.0);
    if !(dt.is_finite() && dt > 0.0) || dts[0] <= 0.0 {
        return Err(
            Invalid::new("readings", "time_s", "must increase from sample to sample").into(),
        );
    }
    let rate_hz = 1.0 / dt;
    let g = group(req);
    if g.dwells.len() > MAX_POSITIONS {
        return Err(Invalid::new(
            "readings",
            format!("{} dwells", g.dwells.len()),
            format!("at most {MAX_POSITIONS}: their covariance is dense"),
        )
        .into());
    }
    if ctl.stopped() {
        return Err(RunError::Interrupted.into());
    }
    let positions = g
        .dwells
        .iter()
        .map(|(az, el, sweep, _)| {
            let p = if *sweep == 0.0 {
                Position::new(*az, *el)
            } else {
                Position::sweeping(*az, *el, *sweep)
            };
            p.map_err(|e| Invalid::new("readings", format!("[{az}, {el}]"), e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if positions.len() < 2 {
        return Err(Invalid::new(
            "readings",
            format!("{} positions", positions.len()),
            format!(
                "needs at least two dwells of {MIN_SAMPLES} samples ({} grouped {}, {} samples dropped as settling or transitions)",
                g.dwells.len(),
                g.how,
                g.dropped
            ),
        )
        .into());
    }
    let scan = Scan::new(positions).map_err(|e| Invalid::new("readings", "", e.to_string()))?;
    let sensor = Sensor::new(0.0, req.polarity)
        .map_err(|e| Invalid::new("polarity", req.polarity, e.to_string()))?;
    let ins = Instrument::single(sensor, scan);
    let t0 = s[0].time_s;
    let seg: Vec<Vec<f64>> = g
        .dwells
        .iter()
        .map(|d| d.3.iter().map(|&j| s[j].rate).collect())
        .collect();
    let u: Vec<f64> = seg
        .iter()
        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
        .collect();
    let windows: Vec<Window> = g
        .dwells
        .iter()
        .zip(&seg)
        .map(|(d, v)| Window {
            start_s: s[d.3[0]].time_s - t0,
            dwell_s: v.len() as f64 * dt,
        })
        .collect();
    let schedule = Schedule::recorded(
        windows.iter().map(|w| w.start_s).collect(),
        windows.iter().map(|w| w.dwell_s).collect(),
    )
    .map_err(|e| Invalid::new("readings", "", e.to_string()))?;
    // The believed calibration two_pos_az needs (the others are invariant).
    let believed = |lat: f64| Calibration {
        bias_rad_s: 0.0,
        scale_factor: req.scale_factor.unwrap_or(req.polarity),
        lat_rad: lat.to_radians(),
        az_rad: 0.0,
    };
    let cal = believed(req.lat_deg.unwrap_or(0.0));
    let (sigma, noise_model) = match &req.noise {
        NoiseSource::White => white(&seg, rate_hz),
        NoiseSource::Fitted => fitted(&seg, rate_hz, &windows).unwrap_or_else(|| {
            let (m, how) = white(&seg, rate_hz);
            (
                m,
                format!("{how} (the record's own noise model could not be fitted)"),
            )
        }),
        NoiseSource::Sensor(e, origin) => {
            // The model's covariance at the scan's own estimate.
            let (lat, az) = rough_location(&ins, cal, &u);
            let model = ErrorModel::new(
                &ins,
                lat,
                az,
                &ErrorSpec {
                    noise_rad_s: 0.0,
                    sensor: e,
                    scan: &ScanErrors::default(),
                    schedule: &schedule,
                },
            )
            .map_err(|e| Invalid::new("sensor", origin.as_str(), e.to_string()))?;
            (
                crate::model::reading::ReadingModel::covariance(&model).dense(),
                format!("the sensor's errors from {origin}, over the recorded time line"),
            )
        }
    };
    let readings_cov = crate::model::covariance::Covariance::from(sigma.clone());
    let mut rows = Vec::new();
    let mut unavailable = Vec::new();
    for id in TRIED {
        if id == EstimatorId::TwoPosAz && (req.lat_deg.is_none() || req.scale_factor.is_none()) {
            unavailable.push((
                id,
                "needs the believed latitude and scale factor (--lat, --scale-factor)".into(),
            ));
            continue;
        }
        let e = match Estimator::with_covariance(id, &ins, cal, &sigma) {
            Ok(e) => e,
            Err(err) => {
                unavailable.push((id, err.to_string()));
                continue;
            }
        };
        let est = e.evaluate(&u).ok().filter(|v| v.is_finite());
        let std = propagation::first_order_cov(&e, &e, &u, &readings_cov)
            .ok()
            .filter(|v| *v >= 0.0)
            .map(f64::sqrt);
        rows.push(EstimateRow {
            estimator: id,
            quantity: id.quantity(),
            estimate_deg: est.map(|v| match id.quantity() {
                Quantity::Azimuth => v.to_degrees().rem_euclid(360.0),
                Quantity::Latitude => v.to_degrees(),
            }),
            first_order_std_deg: std.map(f64::to_degrees),
        });
    }
    if rows.is_empty() {
        return Err(Invalid::new(
            "readings",
            format!("{} positions", u.len()),
            "no estimator can use these positions (least squares needs four directions not on one plane, or three azimuths at one elevation)",
        )
        .into());
    }
    let dwells = g
        .dwells
        .iter()
        .zip(&u)
        .zip(&windows)
        .enumerate()
        .map(|(i, ((d, &ui), w))| Dwell {
            az_offset_deg: d.0,
            elev_deg: d.1,
            sweep_deg: d.2,
            start_s: w.start_s,
            samples: d.3.len(),
            value_deg_h: ui / DEG_PER_H,
            std_deg_h: sigma[(i, i)].max(0.0).sqrt() / DEG_PER_H,
        })
        .collect();
    Ok(EstimateReport {
        grouping: g.how,
        rate_hz,
        dwells,
        dropped_samples: g.dropped,
        estimators: rows,
        unavailable,
        consistency: consistency(&ins, &u, &sigma),
        noise_model,
    })
}

/// The location least squares reads from the readings (for the sensor
/// model's geometry; any azimuth at a pole, 0° latitude where there is no
/// estimate).
fn rough_location(ins: &Instrument, cal: Calibration, u: &[f64]) -> (Latitude, f64) {
    let get = |id| {
        Estimator::new(id, ins, cal)
            .ok()
            .and_then(|e| e.evaluate(u).ok())
            .filter(|v| v.is_finite())
    };
    let lat = get(EstimatorId::LsqLat).map_or(0.0, f64::to_degrees);
    let az = get(EstimatorId::LsqAz).map_or(0.0, f64::to_degrees);
    (
        Latitude::from_deg(lat.clamp(-90.0, 90.0))
            .unwrap_or(Latitude::from_deg(0.0).expect("0° is a latitude")),
        az,
    )
}

/// The pooled Allan variance of the dwells, each less its mean.
fn pooled_curve(seg: &[Vec<f64>], rate_hz: f64) -> (Vec<allan::AllanPoint>, u64) {
    let shortest = seg.iter().map(Vec::len).min().unwrap_or(0);
    let refs: Vec<&[f64]> = seg.iter().map(Vec::as_slice).collect();
    let curve = allan::pooled(&refs, rate_hz, &cluster_sizes(shortest));
    (curve, seg.iter().map(|v| v.len() as u64).sum())
}

/// Independent dwells: the pooled sample variance over each dwell's count,
/// times the Allan ratio at the longest τ within the dwells with two
/// degrees of freedom per dwell (a point estimate, at least 1).
fn white(seg: &[Vec<f64>], rate_hz: f64) -> (DMatrix<f64>, String) {
    let n_of = |w: &Vec<f64>| w.len() as f64;
    let ss = |w: &Vec<f64>| {
        let m = w.iter().sum::<f64>() / n_of(w);
        w.iter().map(|x| (x - m).powi(2)).sum::<f64>()
    };
    let s2 =
        seg.iter().map(ss).sum::<f64>() / seg.iter().map(|w| n_of(w) - 1.0).sum::<f64>().max(1.0);
    let (curve, _) = pooled_curve(seg, rate_hz);
    let shortest = seg.iter().map(Vec::len).min().unwrap_or(0) as u64;
    let at = curve
        .iter()
        .rev()
        .find(|p| edf(shortest, p.m, Noise::AngleRandomWalk) >= 2.0);
    let (factor, tau) = at.map_or((1.0, None), |p| {
        ((p.avar * p.tau_s * rate_hz / s2).max(1.0), Some(p.tau_s))
    });
    let how = match tau {
        Some(t) if factor > 1.0 => format!(
            "white: independent dwells, the pooled sample variance x {factor:.3}, the Allan ratio at τ = {t} s (noise correlated within the dwells)"
        ),
        _ => "white: independent dwells, the pooled sample variance".to_string(),
    };
    let n = seg.len();
    (
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                s2 * factor / n_of(&seg[i])
            } else {
                0.0
            }
        }),
        how,
    )
}

/// The IEEE model (with a Gauss–Markov term) fitted to the dwells' pooled
/// Allan variance, and its covariance over the windows.
fn fitted(seg: &[Vec<f64>], rate_hz: f64, windows: &[Window]) -> Option<(DMatrix<f64>, String)> {
    let (curve, total) = pooled_curve(seg, rate_hz);
    // Degrees of freedom as if the dwells were one record (they add up).
    let f = allan::fit(
        &curve,
        total,
        &FitOptions {
            gauss_markov: true,
            ..FitOptions::default()
        },
    )?;
    // The terms the curve shows (each ruling a range of τ); one it does
    // not show is no part of the noise model.
    let mut model = f.model;
    for (i, &t) in Noise::IEEE.iter().enumerate() {
        if !f.dominates(&curve, t) {
            model.coef[i] = 0.0;
        }
    }
    if !f.dominates(&curve, Noise::GaussMarkov) {
        model.gm = None;
    }
    let f = allan::Fit { model, ..f };
    let cov = model_cov(&f.model, f.tau_range_s, windows);
    let terms: Vec<String> = Noise::IEEE
        .iter()
        .zip(&f.model.coef)
        .filter(|(t, c)| **c > 0.0 && **t != Noise::RateRamp)
        .map(|(t, c)| format!("{} {:.3e}", t.symbol(), c))
        .chain(
            f.model
                .gm
                .map(|(sg, tc)| format!("GM {sg:.3e} over {tc:.3} s")),
        )
        .collect();
    Some((
        cov,
        format!(
            "the IEEE model fitted to the dwells' pooled Allan variance (τ = {} s to {} s; SI units: {}), over the recorded time line",
            f.tau_range_s.0,
            f.tau_range_s.1,
            if terms.is_empty() {
                "none".to_string()
            } else {
                terms.join(", ")
            }
        ),
    ))
}

/// χ² of the generalised least-squares fit of the bias and the Earth-rate
/// vector (for directions all at one elevation, the horizontal components
/// alone) against `cov`.
fn consistency(ins: &Instrument, u: &[f64], cov: &DMatrix<f64>) -> Option<Consistency> {
    let dirs = ins.directions();
    let n = dirs.len();
    let cols = if crate::estimators::lsq::is_level(&dirs) {
        3
    } else {
        4
    };
    if n <= cols {
        return None;
    }
    let chol = cov.clone().cholesky()?;
    let a = DMatrix::from_fn(n, cols, |i, j| if j == 0 { 1.0 } else { dirs[i][j - 1] });
    let y = nalgebra::DVector::from_column_slice(u);
    let wa = chol.l().solve_lower_triangular(&a)?;
    let wy = chol.l().solve_lower_triangular(&y)?;
    let x = (wa.transpose() * &wa).lu().solve(&(wa.transpose() * &wy))?;
    let r = wy - &wa * x;
    let chi2 = r.norm_squared();
    let dof = (n - cols) as u64;
    let p_value = ChiSquared::new(dof as f64)
        .map(|c| 1.0 - c.cdf(chi2))
        .ok()?;
    Some(Consistency { chi2, dof, p_value })
}
