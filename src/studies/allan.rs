//! Allan analysis of a user's own static record: the overlapping Allan
//! deviation with confidence intervals ([`crate::num::allan`]), the noise
//! coefficients fitted to it as `samples` fits them ([`fit_allan`]), an
//! uncertainty for each coefficient, and a warning for each term that
//! never dominates the curve (and so is not determined by this record).
//!
//! Uncertainty: a parametric bootstrap. `bootstrap` records of the same
//! length and rate are simulated from the fitted coefficients (each with
//! its own random stream, so the result does not depend on threads), each
//! is analysed the same way, and the standard deviation of each refitted
//! coefficient is its uncertainty (1σ). It accounts for the strong
//! correlation between the overlapping estimates at neighbouring τ, which
//! a least-squares covariance would ignore.

use rayon::prelude::*;
use serde::Serialize;

use crate::engine::{Control, RunError};
use crate::model::imperfections::process;
use crate::num::allan::{edf, interval};
use crate::studies::StudyError;
use crate::studies::samples::{AllanPoint, BiasProcess, Coefficients, allan, fit_allan, record};

/// Confidence level of the Allan deviation's intervals.
pub const LEVEL: f64 = 0.95;

/// What to analyse.
#[derive(Debug, Clone)]
pub struct AllanRequest {
    /// Rate samples, rad/s (any constant offset is irrelevant).
    pub rates_rad_s: Vec<f64>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Simulated records for the coefficients' uncertainty (0: none).
    pub bootstrap: usize,
    /// Seed of the simulated records.
    pub seed: u64,
}

/// One τ of the curve, in the output unit (rad/s scaled by the caller).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Overlapping cluster differences in the estimate.
    pub terms: u64,
    /// Equivalent degrees of freedom (IEEE 952).
    pub edf: f64,
    /// Allan deviation, rad/s.
    pub adev: f64,
    /// Lower end of its 95 % interval.
    pub adev_lo: f64,
    /// Upper end.
    pub adev_hi: f64,
    /// The fitted coefficients' Allan deviation (absent without a fit).
    pub fit_adev: Option<f64>,
}

/// The analysis.
#[derive(Debug, Clone, Serialize)]
pub struct AllanReport {
    /// Samples in the record.
    pub samples: usize,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// The curve.
    pub curve: Vec<CurvePoint>,
    /// Fitted noise coefficients.
    pub fit: Option<Coefficients>,
    /// Their 1σ uncertainty from the bootstrap.
    pub fit_std: Option<Coefficients>,
    /// Bootstrap records that were fitted.
    pub bootstrap: usize,
    /// For each term (ARW, bias instability, RRW, drift): whether it is the
    /// largest of the fitted terms at some τ of the curve.
    pub dominates: [bool; 4],
    /// What the fit cannot tell, in words.
    pub warnings: Vec<String>,
}

/// Each fitted term's Allan variance at `tau`: ARW, bias instability, RRW, drift.
fn terms_avar(c: &Coefficients, tau: f64) -> [f64; 4] {
    let e = BiasProcess::new(&c.errors());
    [
        e.arw * e.arw / tau,
        if e.gm_sigma != 0.0 {
            e.gm_sigma * e.gm_sigma * process::gm_avar(tau, e.tau_c)
        } else {
            0.0
        },
        e.rrw * e.rrw * tau / 3.0,
        0.5 * e.drift * e.drift * tau * tau,
    ]
}

/// The Allan analysis of a record, with the bootstrap's uncertainty.
pub fn analyse(req: &AllanRequest, ctl: &Control) -> Result<AllanReport, StudyError> {
    let n = req.rates_rad_s.len();
    let points = allan(&req.rates_rad_s, req.rate_hz);
    let fit = fit_allan(&points);
    let names = [
        "angle random walk",
        "bias instability",
        "rate random walk",
        "drift",
    ];
    let mut dominates = [false; 4];
    let mut warnings = Vec::new();
    if let Some(c) = &fit {
        for p in &points {
            let t = terms_avar(c, p.tau_s);
            let (best, _) = t
                .iter()
                .enumerate()
                .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
            if t[best] > 0.0 {
                dominates[best] = true;
            }
        }
        let span = match (points.first(), points.last()) {
            (Some(a), Some(b)) => format!("τ = {} s to {} s", a.tau_s, b.tau_s),
            _ => "any τ".into(),
        };
        for (i, name) in names.iter().enumerate() {
            if !dominates[i] {
                warnings.push(format!(
                    "{name} never dominates the curve ({span}): this record does not determine it; treat its value as an upper bound at best"
                ));
            }
        }
    } else {
        warnings.push("the noise model could not be fitted to this curve".into());
    }
    let fit_std = match &fit {
        Some(c) if req.bootstrap >= 2 => Some(bootstrap(c, n, req, ctl)?),
        _ => None,
    };
    let fitted = fit.map(|c| BiasProcess::new(&c.errors()));
    let curve = points
        .iter()
        .map(|p: &AllanPoint| {
            let adev = p.avar.sqrt();
            let m = (p.tau_s * req.rate_hz).round() as u64;
            let nu = edf(n as u64, m);
            let (lo, hi) = interval(adev, nu, LEVEL);
            CurvePoint {
                tau_s: p.tau_s,
                terms: p.terms,
                edf: nu,
                adev,
                adev_lo: lo,
                adev_hi: hi,
                fit_adev: fitted.map(|f| crate::studies::samples::model_avar(&f, p.tau_s).sqrt()),
            }
        })
        .collect();
    Ok(AllanReport {
        samples: n,
        rate_hz: req.rate_hz,
        curve,
        fit,
        fit_std,
        bootstrap: req.bootstrap,
        dominates,
        warnings,
    })
}

/// σ of each coefficient refitted to records simulated from `c`.
fn bootstrap(
    c: &Coefficients,
    n: usize,
    req: &AllanRequest,
    ctl: &Control,
) -> Result<Coefficients, StudyError> {
    let p = BiasProcess::new(&c.errors());
    let fits: Vec<Option<[f64; 5]>> = (0..req.bootstrap as u64)
        .into_par_iter()
        .map(|b| {
            if ctl.stopped() {
                return Err(StudyError::Run(RunError::Interrupted));
            }
            let rec = record(p, req.rate_hz, n, req.seed, b);
            Ok(fit_allan(&allan(&rec, req.rate_hz)).map(|f| f.values()))
        })
        .collect::<Result<_, _>>()?;
    let ok: Vec<[f64; 5]> = fits.into_iter().flatten().collect();
    let k = ok.len() as f64;
    let std = std::array::from_fn(|i| {
        let mean = ok.iter().map(|v| v[i]).sum::<f64>() / k;
        (ok.iter().map(|v| (v[i] - mean).powi(2)).sum::<f64>() / (k - 1.0).max(1.0)).sqrt()
    });
    Ok(Coefficients::from_values(std))
}
