//! The Allan analysis of a static record: its overlapping Allan deviation
//! with confidence intervals, the IEEE Std 952 noise model fitted to it
//! ([`crate::num::allan`]), each coefficient with an uncertainty and
//! whether the record determines it, and the sensor terms the simulator
//! takes from the determined ones.
//!
//! Uncertainty: a parametric bootstrap. `bootstrap` records of the same
//! length and rate are simulated from the fitted model (each with its own
//! random stream, so the result does not depend on threads; flicker noise
//! through its Gauss–Markov approximation, quantisation noise as white
//! angle noise), each is fitted the same way, and the standard deviation of
//! each refitted coefficient is its uncertainty (1σ): it counts the strong
//! correlation between the overlapping estimates at neighbouring τ, which
//! a least-squares covariance ignores. Without a bootstrap the fit's
//! covariance is given, marked as such.
//!
//! A coefficient is *determined* when its 95 % interval excludes 0
//! (value > 1.96σ) and its term is the largest of the model over a range
//! of fitted τ (a factor 1.5). A rate ramp is deterministic: every record
//! simulated from the model keeps it, so its spread there cannot say
//! whether the record needs one (a random walk's path looks like a ramp).
//! With a bootstrap, a fitted ramp must exceed 95 % of the ramps fitted to
//! records simulated from the model fitted without one; if it does not,
//! that model (whose rate random walk takes what the ramp took) is the fit. An undetermined coefficient is reported with an upper bound
//! — the largest value whose term alone stays under the curve's 95 %
//! upper limit at every fitted τ — and is never written as a value.

use rayon::prelude::*;
use serde::Serialize;

use crate::engine::{Control, RunError};
use crate::model::earth::{ARCSEC, DEG_PER_H};
use crate::model::imperfections::sampled::record;
use crate::model::imperfections::{
    BiasProcess, DEG_H_PER_H, DEG_H_PER_RT_H, DEG_PER_RT_H, SensorErrors, Term,
};
use crate::num::allan::{
    self, AllanPoint, Fit, FitOptions, Noise, NoiseModel, cluster_sizes, edf, interval,
};
use crate::num::gauss_markov::gm_adev_peak;
use crate::studies::StudyError;
use crate::studies::spec::Invalid;

/// Confidence level of the Allan deviation's intervals.
pub const LEVEL: f64 = 0.95;

/// What the record's values are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordKind {
    /// Angular rates in rad/s: the IEEE coefficients have their units and a
    /// sensor file can be written.
    RateRadS,
    /// Values in the record's own unit: coefficients in it.
    Raw,
}

/// Units of a record's values: rates, or angle increments per sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Rates in degrees per hour.
    DegH,
    /// Rates in degrees per second.
    DegS,
    /// Rates in radians per second.
    RadS,
    /// No conversion: the Allan deviation comes out in the record's units
    /// (e.g. a frequency in Hz, or fractional frequency).
    None,
    /// Angle increments in degrees.
    Deg,
    /// Angle increments in radians.
    Rad,
    /// Angle increments in arcseconds.
    Arcsec,
}

impl Units {
    /// Every unit, in the order they are listed.
    pub const ALL: [Units; 7] = [
        Units::DegH,
        Units::DegS,
        Units::RadS,
        Units::None,
        Units::Deg,
        Units::Rad,
        Units::Arcsec,
    ];

    /// Its name: `deg-h`, `deg-s`, `rad-s`, `none`, `deg`, `rad`, `arcsec`
    /// (the command line's `--units`, `allan.json`'s `units`, Python's
    /// `units=`).
    pub fn name(self) -> &'static str {
        match self {
            Units::DegH => "deg-h",
            Units::DegS => "deg-s",
            Units::RadS => "rad-s",
            Units::None => "none",
            Units::Deg => "deg",
            Units::Rad => "rad",
            Units::Arcsec => "arcsec",
        }
    }

    /// What it is, in words.
    pub fn description(self) -> &'static str {
        match self {
            Units::DegH => "Rates in degrees per hour",
            Units::DegS => "Rates in degrees per second",
            Units::RadS => "Rates in radians per second",
            Units::None => {
                "No conversion: the Allan deviation comes out in the record's units (e.g. a frequency in Hz, or fractional frequency)"
            }
            Units::Deg => "Angle increments in degrees (with --increments)",
            Units::Rad => "Angle increments in radians (with --increments)",
            Units::Arcsec => "Angle increments in arcseconds (with --increments)",
        }
    }

    /// The unit called `name` (see [`Self::name`]), refused as `key` otherwise.
    ///
    /// ```
    /// use gyrolat::studies::allan::Units;
    /// assert_eq!(Units::parse("units", "deg-s").unwrap(), Units::DegS);
    /// assert!(Units::parse("units", "furlongs").is_err());
    /// ```
    pub fn parse(key: &str, name: &str) -> Result<Self, Invalid> {
        Self::ALL
            .into_iter()
            .find(|u| u.name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|u| u.name()).collect();
                Invalid::new(key, name, format!("must be one of {}", names.join(", ")))
            })
    }

    /// Whether these are angles (increments) rather than rates.
    pub fn is_angle(self) -> bool {
        matches!(self, Units::Deg | Units::Rad | Units::Arcsec)
    }

    /// rad/s (rad for angles; the record's unit for `none`) per unit of the record.
    pub fn to_si(self) -> f64 {
        match self {
            Units::DegH => DEG_PER_H,
            Units::DegS | Units::Deg => std::f64::consts::PI / 180.0,
            Units::RadS | Units::None | Units::Rad => 1.0,
            Units::Arcsec => ARCSEC,
        }
    }

    /// The units of a record of rates, or of angle increments per sample
    /// (`increments`): `units`, else deg-h for rates and deg for
    /// increments; an angle unit for rates, or a rate unit for
    /// increments, is refused (key `units`).
    pub fn resolve(units: Option<Units>, increments: bool) -> Result<Units, Invalid> {
        let units = units.unwrap_or(if increments { Units::Deg } else { Units::DegH });
        if increments && !units.is_angle() {
            return Err(Invalid::new(
                "units",
                units.name(),
                "angle increments take an angle unit: deg, rad or arcsec (deg-h, deg-s, rad-s and none are rates)",
            ));
        }
        if !increments && units.is_angle() {
            return Err(Invalid::new(
                "units",
                units.name(),
                "an angle unit, which angle increments take: read the record as increments, or give a rate unit (deg-h, deg-s, rad-s, none)",
            ));
        }
        Ok(units)
    }
}

impl Serialize for Units {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// What to analyse: made by [`AllanRequest::new`], which validates it.
#[derive(Debug, Clone)]
pub struct AllanRequest {
    pub(crate) rates: Vec<f64>,
    pub(crate) rate_hz: f64,
    pub(crate) kind: RecordKind,
    pub(crate) bootstrap: usize,
    pub(crate) seed: u64,
    pub(crate) fit: FitOptions,
}

/// Fewest values an Allan analysis takes.
pub const MIN_VALUES: usize = 100;
/// Most bootstrap records.
pub const MAX_BOOTSTRAP: usize = 1000;
/// Fewest records a fitted ramp is tested against.
const NULL_RECORDS: usize = 39;

impl AllanRequest {
    /// The analysis of `rates` sampled at `rate_hz` (in (0, 10⁹] Hz, at
    /// least [`MIN_VALUES`] values, each finite and of a magnitude whose
    /// square is finite), with `bootstrap` simulated records (at most
    /// [`MAX_BOOTSTRAP`]) under `seed`, fitted over `fit`'s τ range.
    pub fn new(
        rates: Vec<f64>,
        rate_hz: f64,
        kind: RecordKind,
        bootstrap: usize,
        seed: u64,
        fit: FitOptions,
    ) -> Result<Self, Invalid> {
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1e9) {
            return Err(Invalid::new("rate_hz", rate_hz, "must be in (0, 1e9]"));
        }
        if rates.len() < MIN_VALUES {
            return Err(Invalid::new(
                "input",
                format!("{} values", rates.len()),
                format!("an Allan analysis needs at least {MIN_VALUES}"),
            ));
        }
        // Differences of the values are squared and summed over up to 10⁸
        // terms: keep them where that stays finite and normal.
        let (lo, hi) = rates
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let span = (hi - lo) / rate_hz;
        if !(span.is_finite() && span < 1e100) || (span > 0.0 && span < 1e-100) {
            return Err(Invalid::new(
                "input",
                format!("values spanning {}", crate::num::show::Short(hi - lo)),
                "out of the range an Allan variance can be computed in (|difference|/rate within 1e-100 .. 1e100): rescale the record or give its units",
            ));
        }
        if bootstrap > MAX_BOOTSTRAP {
            return Err(Invalid::new(
                "bootstrap",
                bootstrap,
                format!("must be in 0..={MAX_BOOTSTRAP}"),
            ));
        }
        for (key, v) in [("tau_min_s", fit.tau_min_s), ("tau_max_s", fit.tau_max_s)] {
            if let Some(t) = v.filter(|t| !(t.is_finite() && *t > 0.0)) {
                return Err(Invalid::new(key, t, "must be finite and > 0"));
            }
        }
        if let (Some(a), Some(b)) = (fit.tau_min_s, fit.tau_max_s)
            && b <= a
        {
            return Err(Invalid::new(
                "tau_max_s",
                b,
                format!("must be > tau_min_s = {a}"),
            ));
        }
        Ok(Self {
            rates,
            rate_hz,
            kind,
            bootstrap,
            seed,
            fit,
        })
    }
}

impl AllanRequest {
    /// The analysis of a record read as `deltas` (each value less the
    /// first, in `units`; angle increments per sample if `increments`)
    /// sampled at `rate_hz`: the values become rad/s (increments divided by
    /// the sampling interval), or stay in the record's units for
    /// [`Units::None`], then as [`Self::new`].
    pub fn of_record(
        deltas: Vec<f64>,
        units: Units,
        increments: bool,
        rate_hz: f64,
        bootstrap: usize,
        seed: u64,
        fit: FitOptions,
    ) -> Result<Self, Invalid> {
        let k = units.to_si() * if increments { rate_hz } else { 1.0 };
        let kind = if units == Units::None {
            RecordKind::Raw
        } else {
            RecordKind::RateRadS
        };
        let rates = deltas.into_iter().map(|d| d * k).collect();
        Self::new(rates, rate_hz, kind, bootstrap, seed, fit)
    }
}

/// One τ of the curve, in the record's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Cluster size `m` (τ = m/rate).
    pub m: u64,
    /// Overlapping cluster differences in the estimate.
    pub terms: u64,
    /// Equivalent degrees of freedom for the noise ruling this τ.
    pub edf: f64,
    /// The noise ruling this τ in the fitted model (white rate without a fit).
    pub noise: Noise,
    /// Whether the fit used this point.
    pub in_fit: bool,
    /// Allan deviation.
    pub adev: f64,
    /// Lower end of its 95 % interval.
    pub adev_lo: f64,
    /// Upper end.
    pub adev_hi: f64,
    /// The fitted model's Allan deviation (absent without a fit).
    pub fit_adev: Option<f64>,
}

/// One coefficient of the fitted model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coefficient {
    /// The noise it is the coefficient of.
    pub noise: Noise,
    /// Its value, in the record's units (rad, rad/√s, rad/s, rad/s/√s,
    /// rad/s² for a rate record; s for a Gauss–Markov correlation time).
    pub value: f64,
    /// Its 1σ uncertainty (`None` if it could not be estimated).
    pub std: Option<f64>,
    /// Its term is the largest of the model at some fitted τ.
    pub dominates: bool,
    /// The record determines it: `value > 1.96σ` and it dominates somewhere.
    pub determined: bool,
    /// For an undetermined coefficient: the largest value the curve allows
    /// (its term alone under the 95 % upper limit at every fitted τ).
    pub upper_bound: Option<f64>,
}

/// The fitted model with what the record determines of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// `Q, N, B, K, R`, then the Gauss–Markov `σ` if one was fitted.
    pub coefficients: Vec<Coefficient>,
    /// The Gauss–Markov correlation time, s, if one was fitted.
    pub gm_correlation_time_s: Option<f64>,
    /// Its 1σ uncertainty (bootstrap only), s.
    pub gm_correlation_time_std_s: Option<f64>,
    /// The rate ramp's sign: that of the record's least-squares slope.
    pub ramp_sign: f64,
    /// The fitted range of τ, s.
    pub tau_range_s: (f64, f64),
    /// The model's relative error `ε` of the fit's weights.
    pub model_error: f64,
    /// How the uncertainties were found: `bootstrap` or `fit covariance`.
    pub uncertainty: &'static str,
    /// Bootstrap records fitted.
    pub bootstrap: usize,
}

impl FitReport {
    /// The coefficient of `noise`.
    pub fn get(&self, noise: Noise) -> Option<&Coefficient> {
        self.coefficients.iter().find(|c| c.noise == noise)
    }
}

/// The analysis.
#[derive(Debug, Clone, Serialize)]
pub struct AllanReport {
    /// Values in the record.
    pub samples: usize,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// What the values are.
    pub kind: RecordKind,
    /// The curve.
    pub curve: Vec<CurvePoint>,
    /// The fitted model.
    pub fit: Option<FitReport>,
    /// What the fit cannot tell, in words.
    pub warnings: Vec<String>,
}

impl AllanReport {
    /// The sensor terms the record determines (a rate record's only),
    /// each with its key: what a sensor file holds.
    pub fn sensor_terms(&self) -> Vec<(Term, f64)> {
        let (Some(f), RecordKind::RateRadS) = (&self.fit, self.kind) else {
            return Vec::new();
        };
        let det = |n: Noise| f.get(n).filter(|c| c.determined).map(|c| c.value);
        let mut v = Vec::new();
        if let Some(q) = det(Noise::Quantization) {
            v.push((Term::Quantization, q * 12f64.sqrt() / ARCSEC));
        }
        if let Some(n) = det(Noise::AngleRandomWalk) {
            v.push((Term::Arw, n / DEG_PER_RT_H));
        }
        if let (Some(s), Some(tc)) = (det(Noise::GaussMarkov), f.gm_correlation_time_s) {
            v.push((Term::BiasInstability, s * gm_adev_peak().1 / DEG_PER_H));
            v.push((Term::CorrelationTime, tc));
        }
        if let Some(b) = det(Noise::BiasInstability) {
            v.push((Term::Flicker, b / DEG_PER_H));
            v.push((Term::FlickerTauMin, f.tau_range_s.0));
            v.push((Term::FlickerTauMax, f.tau_range_s.1));
        }
        if let Some(k) = det(Noise::RateRandomWalk) {
            v.push((Term::Rrw, k / DEG_H_PER_RT_H));
        }
        if let Some(r) = det(Noise::RateRamp) {
            v.push((Term::Drift, f.ramp_sign * r / DEG_H_PER_H));
        }
        v
    }

    /// The sensor errors of [`Self::sensor_terms`].
    pub fn sensor_errors(&self) -> SensorErrors {
        let mut e = SensorErrors::default();
        for (t, v) in self.sensor_terms() {
            t.set_sensor(&mut e, v);
        }
        e
    }
}

/// The IEEE model of a sensor's bias process (rad/s units): `Q = q/√12`
/// of its quantiser, `N`, `B` of its flicker term, `K`, `R = |drift|`, and
/// its bias instability as the Gauss–Markov term.
pub fn model_of(e: &SensorErrors) -> NoiseModel {
    let p = BiasProcess::new(e);
    NoiseModel {
        coef: [
            p.quantum / 12f64.sqrt(),
            p.arw,
            e.flicker_deg_h * DEG_PER_H,
            p.rrw,
            p.drift.abs(),
        ],
        gm: p.gm,
    }
}

/// The process a model simulates: white angle noise for `Q`, flicker
/// through its Gauss–Markov terms over `range`, the ramp with `sign`.
fn process_of(m: &NoiseModel, range: (f64, f64), sign: f64) -> BiasProcess {
    let [q, n, b, k, r] = m.coef;
    BiasProcess {
        arw: n,
        turn_on: 0.0,
        drift: sign * r,
        rrw: k,
        gm: m.gm,
        flicker: allan::flicker_terms(b, range.0, range.1),
        angle_noise: q,
        quantum: 0.0,
    }
}

/// The curve of `y` at `rate_hz`: every cluster size up to `n/2`.
pub fn curve_of(y: &[f64], rate_hz: f64) -> Vec<AllanPoint> {
    allan::overlapping(y, rate_hz, &cluster_sizes(y.len()))
}

/// The least-squares slope of `y` against time, per second.
fn slope(y: &[f64], rate_hz: f64) -> f64 {
    let n = y.len() as f64;
    let tm = (n - 1.0) / 2.0;
    let ym = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &v) in y.iter().enumerate() {
        let d = i as f64 - tm;
        sxy += d * (v - ym);
        sxx += d * d;
    }
    sxy / sxx * rate_hz
}

/// The Allan analysis of a record.
pub fn analyse(req: &AllanRequest, ctl: &Control) -> Result<AllanReport, StudyError> {
    let n = req.rates.len();
    let points = curve_of(&req.rates, req.rate_hz);
    if ctl.stopped() {
        return Err(RunError::Interrupted.into());
    }
    let mut fit = allan::fit(&points, n as u64, &req.fit);
    let mut opts = req.fit;
    // A fitted ramp must beat the ramps a record without one shows: else
    // the model without it is the fit (the rate random walk then takes
    // what the ramp took).
    if let Some(f) = &fit
        && f.model.coef[4] > 0.0
        && req.bootstrap >= 2
    {
        let without = FitOptions {
            no_ramp: true,
            ..req.fit
        };
        if let Some(g) = allan::fit(&points, n as u64, &without) {
            let null = process_of(&g.model, g.tau_range_s, 1.0);
            // 39 null records: the observed ramp beats 95 % of them with
            // probability 2/40 = 5 % when the record has none.
            let req39 = AllanRequest {
                bootstrap: req.bootstrap.max(NULL_RECORDS),
                ..req.clone()
            };
            let mut r: Vec<f64> = refits(
                &null,
                n,
                &req39,
                &req.fit,
                g.model.gm.is_some(),
                1 << 32,
                ctl,
            )?
            .iter()
            .map(|v| v[4])
            .collect();
            r.sort_by(f64::total_cmp);
            let q95 = r.get(((0.95 * r.len() as f64).ceil() as usize).saturating_sub(1));
            if q95.is_none_or(|&q| f.model.coef[4] <= q) {
                fit = Some(g);
                opts = without;
            }
        }
    }
    let mut warnings = Vec::new();
    let report = match &fit {
        Some(f) => {
            let stds = if req.bootstrap >= 2 {
                Some(bootstrap(f, n, req, &opts, ctl)?)
            } else {
                None
            };
            Some(fit_report(f, &points, req, stds))
        }
        None => {
            warnings.push(
                "the noise model could not be fitted to this curve (fewer than two points in the τ range with two degrees of freedom)"
                    .to_string(),
            );
            None
        }
    };
    if let Some(r) = &report {
        let (a, b) = r.tau_range_s;
        for c in &r.coefficients {
            if !c.determined && c.value > 0.0 {
                let (unit, k) = match req.kind {
                    RecordKind::RateRadS => ieee_unit(c.noise),
                    RecordKind::Raw => ("in the record's units", 1.0),
                };
                warnings.push(format!(
                    "{} ({}) is not determined by this record over τ = {a} s to {b} s ({}): it is left out of the sensor file; at most {:.3e} {unit}",
                    c.noise.symbol(),
                    name(c.noise),
                    if c.dominates {
                        "its 95 % interval includes 0"
                    } else {
                        "it never rules the curve over a factor 1.5 in τ"
                    },
                    c.upper_bound.unwrap_or(c.value) * k
                ));
            }
        }
        if r.model_error > 0.1 {
            warnings.push(format!(
                "the model leaves {:.0} % of relative misfit beyond the estimates' scatter: part of the curve is no IEEE term (a filter, a vibration); restrict the fit with --tau-min/--tau-max",
                100.0 * r.model_error
            ));
        }
    }
    let curve = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let adev = p.avar.sqrt();
            let noise = fit.as_ref().map_or(Noise::AngleRandomWalk, |f| f.noise[i]);
            let nu = edf(n as u64, p.m, noise);
            let (lo, hi) = interval(adev, nu, LEVEL);
            CurvePoint {
                tau_s: p.tau_s,
                m: p.m,
                terms: p.terms,
                edf: nu,
                noise,
                in_fit: fit.as_ref().is_some_and(|f| f.used[i]),
                adev,
                adev_lo: lo,
                adev_hi: hi,
                fit_adev: fit.as_ref().map(|f| f.model.avar(p.tau_s).sqrt()),
            }
        })
        .collect();
    Ok(AllanReport {
        samples: n,
        rate_hz: req.rate_hz,
        kind: req.kind,
        curve,
        fit: report,
        warnings,
    })
}

/// A coefficient's IEEE unit for a rate record, and the factor from its
/// SI value to it: `Q` in ″, `N` in °/√h, `B` and a Gauss–Markov σ in
/// °/h, `K` in °/h/√h, `R` in °/h/h.
pub fn ieee_unit(n: Noise) -> (&'static str, f64) {
    match n {
        Noise::Quantization => ("″", 1.0 / ARCSEC),
        Noise::AngleRandomWalk => ("°/√h", 1.0 / DEG_PER_RT_H),
        Noise::BiasInstability | Noise::GaussMarkov => ("°/h", 1.0 / DEG_PER_H),
        Noise::RateRandomWalk => ("°/h/√h", 1.0 / DEG_H_PER_RT_H),
        Noise::RateRamp => ("°/h/h", 1.0 / DEG_H_PER_H),
    }
}

/// The unit the Allan deviation of a `kind` record is reported in, its
/// column suffix in `allan.csv`, and the factor from the analysis' unit
/// (rad/s, or the record's) to it.
pub fn adev_unit(kind: RecordKind) -> (&'static str, &'static str, f64) {
    match kind {
        RecordKind::RateRadS => ("°/h", "deg_h", 1.0 / DEG_PER_H),
        RecordKind::Raw => ("record units", "record", 1.0),
    }
}

/// The sensor term, and its value, of an IEEE coefficient `v` (SI) of `noise`.
pub fn sensor_value(noise: Noise, v: f64) -> (Term, f64) {
    match noise {
        Noise::Quantization => (Term::Quantization, v * 12f64.sqrt() / ARCSEC),
        Noise::AngleRandomWalk => (Term::Arw, v / DEG_PER_RT_H),
        Noise::BiasInstability => (Term::Flicker, v / DEG_PER_H),
        Noise::RateRandomWalk => (Term::Rrw, v / DEG_H_PER_RT_H),
        Noise::RateRamp => (Term::Drift, v / DEG_H_PER_H),
        Noise::GaussMarkov => (Term::BiasInstability, v * gm_adev_peak().1 / DEG_PER_H),
    }
}

/// What each noise is called.
pub fn name(n: Noise) -> &'static str {
    match n {
        Noise::Quantization => "quantisation noise",
        Noise::AngleRandomWalk => "angle random walk",
        Noise::BiasInstability => "bias instability (flicker)",
        Noise::RateRandomWalk => "rate random walk",
        Noise::RateRamp => "rate ramp",
        Noise::GaussMarkov => "Gauss–Markov bias",
    }
}

/// The coefficients of `f` (the IEEE five, then the Gauss–Markov σ) with
/// their uncertainty `stds` (bootstrap) or the fit's covariance.
fn fit_report(
    f: &Fit,
    curve: &[AllanPoint],
    req: &AllanRequest,
    stds: Option<Vec<Option<f64>>>,
) -> FitReport {
    let n = req.rates.len() as u64;
    let mut noises: Vec<Noise> = Noise::IEEE.to_vec();
    if f.model.gm.is_some() {
        noises.push(Noise::GaussMarkov);
    }
    let uncertainty = if stds.is_some() {
        "bootstrap"
    } else {
        "fit covariance"
    };
    let tc_std = stds
        .as_ref()
        .and_then(|s| s.get(noises.len()).copied().flatten());
    let stds = stds.unwrap_or_else(|| covariance_std(f, curve, &noises));
    let coefficients = noises
        .iter()
        .zip(&stds)
        .map(|(&noise, &std)| {
            let value = match noise {
                Noise::GaussMarkov => f.model.gm.map_or(0.0, |g| g.0),
                t => f.model.coef[Noise::IEEE.iter().position(|&x| x == t).unwrap_or(0)],
            };
            let dominates = f.dominates(curve, noise);
            let excludes_zero = value > 0.0 && std.is_some_and(|s| value > 1.96 * s);
            let determined = excludes_zero && dominates;
            CoefficientDraft {
                noise,
                value,
                std,
                dominates,
                determined,
            }
            .finish(f, curve, n)
        })
        .collect();
    FitReport {
        coefficients,
        gm_correlation_time_s: f.model.gm.map(|g| g.1),
        gm_correlation_time_std_s: tc_std,
        ramp_sign: if slope(&req.rates, req.rate_hz) < 0.0 {
            -1.0
        } else {
            1.0
        },
        tau_range_s: f.tau_range_s,
        model_error: f.model_error,
        uncertainty,
        bootstrap: req.bootstrap,
    }
}

struct CoefficientDraft {
    noise: Noise,
    value: f64,
    std: Option<f64>,
    dominates: bool,
    determined: bool,
}

impl CoefficientDraft {
    /// With the upper bound of an undetermined coefficient.
    fn finish(self, f: &Fit, curve: &[AllanPoint], n: u64) -> Coefficient {
        let upper_bound = (!self.determined).then(|| {
            let tc = f.model.gm.map_or(1.0, |g| g.1);
            curve
                .iter()
                .zip(&f.used)
                .filter(|(_, u)| **u)
                .map(|(p, _)| {
                    let nu = edf(n, p.m, self.noise);
                    let (_, hi) = interval(p.avar.sqrt(), nu, LEVEL);
                    (hi * hi / self.noise.basis(p.tau_s, tc)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        });
        Coefficient {
            noise: self.noise,
            value: self.value,
            std: self.std,
            dominates: self.dominates,
            determined: self.determined,
            upper_bound: upper_bound.filter(|u| u.is_finite()),
        }
    }
}

/// σ of each coefficient from the weighted least squares' covariance of
/// the squared coefficients on the fitted terms (those at zero get none):
/// `σ(c) = σ(c²)/(2c)`. It takes the overlapping estimates as independent,
/// so it is optimistic; the bootstrap is the honest one.
fn covariance_std(f: &Fit, curve: &[AllanPoint], noises: &[Noise]) -> Vec<Option<f64>> {
    let value = |t: Noise| match t {
        Noise::GaussMarkov => f.model.gm.map_or(0.0, |g| g.0),
        t => f.model.coef[Noise::IEEE.iter().position(|&x| x == t).unwrap_or(0)],
    };
    let on: Vec<Noise> = noises.iter().copied().filter(|&t| value(t) > 0.0).collect();
    let tc = f.model.gm.map_or(1.0, |g| g.1);
    let k = on.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(k, k);
    for (i, p) in curve.iter().enumerate().filter(|(i, _)| f.used[*i]) {
        let m = f.model.avar(p.tau_s);
        let w = 1.0 / ((2.0 / f.edf[i] + f.model_error * f.model_error) * m * m);
        for (r, tr) in on.iter().enumerate() {
            for (c, tcn) in on.iter().enumerate() {
                a[(r, c)] += w * tr.basis(p.tau_s, tc) * tcn.basis(p.tau_s, tc);
            }
        }
    }
    let cov = a.try_inverse();
    noises
        .iter()
        .map(|&t| {
            let j = on.iter().position(|&x| x == t)?;
            let v = cov.as_ref()?[(j, j)];
            (v >= 0.0).then(|| v.sqrt() / (2.0 * value(t)))
        })
        .collect()
}

/// `req.bootstrap` records simulated from `p` (streams from `stream`), each
/// fitted with `opts` (and a Gauss–Markov term if `gm`): its model's
/// coefficients (and Gauss–Markov σ, τc if `gm`).
fn refits(
    p: &BiasProcess,
    n: usize,
    req: &AllanRequest,
    opts: &FitOptions,
    gm: bool,
    stream: u64,
    ctl: &Control,
) -> Result<Vec<Vec<f64>>, StudyError> {
    let opts = FitOptions {
        gauss_markov: gm,
        ..*opts
    };
    let fits: Vec<Option<Vec<f64>>> = (0..req.bootstrap as u64)
        .into_par_iter()
        .map(|b| {
            if ctl.stopped() {
                return Err(StudyError::Run(RunError::Interrupted));
            }
            let rec = record(p.clone(), req.rate_hz, n, req.seed, stream + b);
            let g = allan::fit(&curve_of(&rec, req.rate_hz), n as u64, &opts);
            if let Some(pr) = &ctl.progress {
                pr.advance(1);
            }
            Ok(g.map(|g| {
                let mut v = g.model.coef.to_vec();
                if gm {
                    let (s, tc) = g.model.gm.unwrap_or((0.0, f64::NAN));
                    v.extend([s, tc]);
                }
                v
            }))
        })
        .collect::<Result<_, _>>()?;
    Ok(fits.into_iter().flatten().collect())
}

/// σ of each coefficient refitted (with `opts`) to records simulated from
/// `f`'s model: the Gauss–Markov σ and correlation time last, where fitted.
fn bootstrap(
    f: &Fit,
    n: usize,
    req: &AllanRequest,
    opts: &FitOptions,
    ctl: &Control,
) -> Result<Vec<Option<f64>>, StudyError> {
    let p = process_of(&f.model, f.tau_range_s, 1.0);
    let has_gm = f.model.gm.is_some();
    let ok = refits(&p, n, req, opts, has_gm, 0, ctl)?;
    let width = 5 + 2 * usize::from(has_gm);
    // The σ of each coefficient over the refits; a correlation time over
    // those that fitted a Gauss–Markov term.
    Ok((0..width)
        .map(|i| {
            let v: Vec<f64> = ok.iter().map(|v| v[i]).filter(|x| x.is_finite()).collect();
            let k = v.len();
            (k >= 2).then(|| {
                let mean = v.iter().sum::<f64>() / k as f64;
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1) as f64).sqrt()
            })
        })
        .collect())
}
