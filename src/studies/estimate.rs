//! Azimuth and latitude from a recorded scan, with an uncertainty from the
//! record's own noise.
//!
//! Samples are grouped into positions (consecutive samples at the same
//! table angle and elevation); a position's reading is the mean of its
//! samples. The estimators are those the positions allow: the paper's
//! closed forms where the positions are the paper's, least squares over
//! any scan that determines the unknowns.
//!
//! Uncertainty: the variance of a dwell's mean is the pooled sample
//! variance of the samples over their number (exact for white noise),
//! times a correction for correlated noise from the Allan analysis: the
//! pooled overlapping Allan variance of the dwells (each less its mean) is
//! compared τ by τ with white noise's `s²/(τ·rate)`, and the largest ratio
//! whose lower 95 % bound (IEEE 952 degrees of freedom) exceeds 1 scales
//! the variance. Under white noise nothing changes; under correlated noise
//! within the dwells the σ grows as far as the record shows it. Noise
//! correlated over longer than a dwell is not seen (a record cannot show
//! it); the χ² check below is where it shows up.
//! First order then gives each estimator's σ, readings taken as
//! independent (correlations between positions, e.g. a drift, are not in
//! it: the least-squares residuals' χ² tells whether the scatter between
//! positions is what the noise within them predicts).

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::estimators::{Estimator, EstimatorId, Quantity};
use crate::model::earth::Latitude;
use crate::model::instrument::Instrument;
use crate::model::scan::{Position, Scan};
use crate::model::sensor::{Calibration, Sensor};
use crate::num::allan::{edf, interval};
use crate::propagation;
use crate::studies::samples::allan;
use crate::studies::spec::Invalid;

/// The samples of one position, in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct Dwell {
    /// Table angle from the first horizontal position, degrees.
    pub az_offset_deg: f64,
    /// Elevation, degrees.
    pub elev_deg: f64,
    /// Time of the first sample, s.
    pub start_s: f64,
    /// The samples, rad/s.
    pub samples: Vec<f64>,
}

/// Groups samples `(time, az_offset_deg, elev_deg, rate)` into dwells:
/// a new dwell starts wherever the angles change.
pub fn dwells(rows: &[(f64, f64, f64, f64)]) -> Vec<Dwell> {
    let mut out: Vec<Dwell> = Vec::new();
    for &(t, az, el, rate) in rows {
        match out.last_mut() {
            Some(d) if d.az_offset_deg == az && d.elev_deg == el => d.samples.push(rate),
            _ => out.push(Dwell {
                az_offset_deg: az,
                elev_deg: el,
                start_s: t,
                samples: vec![rate],
            }),
        }
    }
    out
}

/// One estimator's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateRow {
    /// The estimator.
    pub name: EstimatorId,
    /// Azimuth or latitude.
    pub quantity: Quantity,
    /// The estimate, degrees.
    pub estimate_deg: Option<f64>,
    /// Its first-order σ from the record's noise, degrees.
    pub std_deg: Option<f64>,
}

/// The least-squares residuals against the noise within the dwells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Consistency {
    /// `Σ r_i²/σ_i²` of the least-squares fit.
    pub chi2: f64,
    /// Its degrees of freedom (readings − 4; − 3 for directions at one elevation).
    pub dof: u64,
    /// `P(χ² ≥ chi2)`: small values say the readings scatter more than
    /// the noise within each dwell explains (drift, turn errors).
    pub p_value: f64,
}

/// What a recorded scan gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateReport {
    /// Dwells found.
    pub dwells: usize,
    /// Sampling rate inferred from the time stamps, Hz.
    pub rate_hz: f64,
    /// Each dwell's reading, °/h, and its σ, °/h.
    pub readings_deg_h: Vec<(f64, f64)>,
    /// Every estimator the positions allow.
    pub estimators: Vec<EstimateRow>,
    /// The least-squares consistency check, where there are more readings
    /// than fitted unknowns (four; three for directions at one elevation).
    pub consistency: Option<Consistency>,
    /// How the readings' variance was found.
    pub noise_model: String,
}

/// The estimators tried, in report order.
const TRIED: [EstimatorId; 7] = [
    EstimatorId::Eq5,
    EstimatorId::Eq7,
    EstimatorId::Eq9,
    EstimatorId::SixLat,
    EstimatorId::Eq8Eq7,
    EstimatorId::LsqAz,
    EstimatorId::LsqLat,
];

/// Every estimator the dwells allow, from their mean readings, with σ
/// from their own noise. `rate_hz` is the sampling rate; `polarity` the
/// sign of the sensor's scale factor.
pub fn estimate(d: &[Dwell], rate_hz: f64, polarity: f64) -> Result<EstimateReport, Invalid> {
    if d.len() < 3 {
        return Err(Invalid::new(
            "readings",
            format!("{} positions", d.len()),
            "needs at least three positions",
        ));
    }
    let positions = d
        .iter()
        .map(|w| {
            Position::new(w.az_offset_deg, w.elev_deg).map_err(|e| {
                Invalid::new(
                    "readings",
                    format!("[{}, {}]", w.az_offset_deg, w.elev_deg),
                    e.to_string(),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let scan = Scan::new(positions).map_err(|e| Invalid::new("readings", "", e.to_string()))?;
    let sensor = Sensor::new(0.0, polarity)
        .map_err(|e| Invalid::new("polarity", polarity, e.to_string()))?;
    let ins = Instrument::single(sensor, scan);
    let u: Vec<f64> = d
        .iter()
        .map(|w| w.samples.iter().sum::<f64>() / w.samples.len() as f64)
        .collect();
    let (var, noise_model) = reading_variances(d, rate_hz);
    let sigma: Vec<f64> = var.iter().map(|v| v.sqrt()).collect();
    // The calibration is never read by the invariant estimators tried here.
    let cal = Calibration::perfect(&sensor, Latitude::from_deg(0.0).expect("valid"), 0.0);
    let mut rows = Vec::new();
    for id in TRIED {
        let Ok(e) = Estimator::new(id, &ins, cal) else {
            continue;
        };
        let est = e.evaluate(&u).ok().filter(|v| v.is_finite());
        let std = propagation::linear_std(&e, &u, &sigma).ok();
        rows.push(EstimateRow {
            name: id,
            quantity: id.quantity(),
            estimate_deg: est.map(|v| match id.quantity() {
                Quantity::Azimuth => v.to_degrees().rem_euclid(360.0),
                Quantity::Latitude => v.to_degrees(),
            }),
            std_deg: std.map(f64::to_degrees),
        });
    }
    if rows.is_empty() {
        return Err(Invalid::new(
            "readings",
            format!("{} positions", d.len()),
            "no estimator can use these positions (least squares needs four directions not on one plane)",
        ));
    }
    let consistency = consistency(&ins, &u, &var);
    let deg_h = crate::model::earth::DEG_PER_H;
    Ok(EstimateReport {
        dwells: d.len(),
        rate_hz,
        readings_deg_h: u
            .iter()
            .zip(&sigma)
            .map(|(x, s)| (x / deg_h, s / deg_h))
            .collect(),
        estimators: rows,
        consistency,
        noise_model,
    })
}

/// The variance of each dwell's mean reading, (rad/s)², and how it was found.
fn reading_variances(d: &[Dwell], rate_hz: f64) -> (Vec<f64>, String) {
    // White noise: the pooled sample variance over each dwell's samples.
    let n_of = |w: &Dwell| w.samples.len() as f64;
    let ss = |w: &Dwell| {
        let m = w.samples.iter().sum::<f64>() / n_of(w);
        w.samples.iter().map(|x| (x - m).powi(2)).sum::<f64>()
    };
    let s2 = d.iter().map(ss).sum::<f64>() / d.iter().map(|w| n_of(w) - 1.0).sum::<f64>().max(1.0);
    // Correlation: the pooled Allan variance against white noise's, τ by τ;
    // the largest ratio whose lower 95 % bound exceeds 1 scales the variance
    // of the mean (under white noise every bound is below 1 and nothing changes).
    let curves: Vec<_> = d.iter().map(|w| allan(&w.samples, rate_hz)).collect();
    let shortest = curves.iter().map(Vec::len).min().unwrap_or(0);
    let mut factor = 1.0f64;
    let mut at = None;
    for k in 0..shortest {
        let tau = curves[0][k].tau_s;
        let avar: f64 = curves
            .iter()
            .map(|c| c[k].avar * c[k].terms as f64)
            .sum::<f64>()
            / curves.iter().map(|c| c[k].terms as f64).sum::<f64>();
        let m = (tau * rate_hz).round() as u64;
        let nu: f64 = d.iter().map(|w| edf(w.samples.len() as u64, m)).sum();
        let (lo, _) = interval(avar.sqrt(), nu, 0.95);
        let ratio_lo = lo * lo * tau * rate_hz / s2;
        if ratio_lo > factor {
            factor = ratio_lo;
            at = Some(tau);
        }
    }
    let how = match at {
        None => "white (no correlation seen in the Allan deviation)".to_string(),
        Some(tau) => format!(
            "white x {factor:.3} (correlated noise seen in the Allan deviation at τ = {tau} s)"
        ),
    };
    (d.iter().map(|w| s2 * factor / n_of(w)).collect(), how)
}

/// χ² of the weighted least-squares fit of the bias and the Earth-rate
/// vector to the readings; for directions all at one elevation, of the
/// bias and the horizontal components (what `lsq_az` fits there).
fn consistency(ins: &Instrument, u: &[f64], var: &[f64]) -> Option<Consistency> {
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
    let a = nalgebra::DMatrix::from_fn(n, cols, |i, j| if j == 0 { 1.0 } else { dirs[i][j - 1] });
    let w = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        var.iter().map(|v| 1.0 / v),
    ));
    let y = nalgebra::DVector::from_column_slice(u);
    let x = (a.transpose() * &w * &a)
        .lu()
        .solve(&(a.transpose() * &w * &y))?;
    let r = y - &a * x;
    let chi2: f64 = r.iter().zip(var).map(|(r, v)| r * r / v).sum();
    let dof = (n - cols) as u64;
    let p_value = ChiSquared::new(dof as f64)
        .map(|c| 1.0 - c.cdf(chi2))
        .ok()?;
    Some(Consistency { chi2, dof, p_value })
}
