//! Sample-level mode: one sensor's output at a sampling rate, to validate
//! the averaged (per-reading) model of [`crate::model::imperfections`].
//!
//! Sample `j` is the sensor's output averaged over its sampling interval
//! `[jΔ, (j + 1)Δ]` — what an integrating gyro's angle increment over `Δ`
//! is — drawn from the exact one-step laws of [`process`]: angle random walk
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
//! [`allan`] computes the overlapping Allan deviation of a record, and
//! [`fit_allan`] recovers the noise coefficients from it.

use serde::Serialize;

use crate::model::earth::DEG_PER_H;
use crate::model::imperfections::process::{self, GmStep};
use crate::model::imperfections::{
    DEG_H_PER_H, DEG_H_PER_RT_H, DEG_PER_RT_H, Schedule, SensorErrors,
};
use crate::num::show::Short;
use crate::random::key;
use crate::random::normal;
use crate::studies::StudyError;
use crate::studies::spec::{Invalid, Param, Study};

pub use crate::model::imperfections::BiasProcess;

/// Normals from one stream, refilled in blocks.
struct Normals {
    key_seed: u64,
    cell: u64,
    stream: u64,
    block: u64,
    buf: Vec<f64>,
    pos: usize,
}

impl Normals {
    fn new(seed: u64, cell: u64, stream: u64) -> Self {
        Self {
            key_seed: seed,
            cell,
            stream,
            block: 0,
            buf: vec![0.0; 4096],
            pos: 4096,
        }
    }
    fn next(&mut self) -> f64 {
        if self.pos == self.buf.len() {
            normal::fill(
                key(self.key_seed, self.cell, self.block, self.stream),
                &mut self.buf,
            );
            self.block += 1;
            self.pos = 0;
        }
        self.pos += 1;
        self.buf[self.pos - 1]
    }
}

/// A running realisation of the bias process.
struct Realisation {
    p: BiasProcess,
    t: f64,
    rrw_b: f64,
    gm_x: f64,
    on: f64,
    z: Normals,
}

impl Realisation {
    fn new(p: BiasProcess, seed: u64, run: u64) -> Self {
        let mut z = Normals::new(seed, run, 0x5a4d_504c);
        let on = p.turn_on * z.next();
        let gm_x = p.gm_sigma * z.next();
        Self {
            p,
            t: 0.0,
            rrw_b: 0.0,
            gm_x,
            on,
            z,
        }
    }

    /// The bias averaged over the next `dt` seconds (`gm` its GM step).
    fn sample(&mut self, dt: f64, gm: &GmStep) -> f64 {
        let p = self.p;
        let mut y = self.on + p.drift * (self.t + 0.5 * dt);
        if p.arw != 0.0 {
            y += p.arw / dt.sqrt() * self.z.next();
        }
        if p.rrw != 0.0 {
            let (db, int) = process::rrw_step(p.rrw, dt, self.z.next(), self.z.next());
            y += self.rrw_b + int / dt;
            self.rrw_b += db;
        }
        if p.gm_sigma != 0.0 {
            let (x, int) = gm.step(self.gm_x, self.z.next(), self.z.next());
            y += int / dt;
            self.gm_x = x;
        }
        self.t += dt;
        y
    }

    /// Lets `dt` seconds pass without sampling.
    fn skip(&mut self, dt: f64) {
        if dt == 0.0 {
            return;
        }
        let p = self.p;
        if p.rrw != 0.0 {
            self.rrw_b += p.rrw * dt.sqrt() * self.z.next();
        }
        if p.gm_sigma != 0.0 {
            let (x, _) = GmStep::new(p.gm_sigma, p.tau_c, dt).step(self.gm_x, self.z.next(), 0.0);
            self.gm_x = x;
        }
        self.t += dt;
    }
}

fn gm_step(p: &BiasProcess, dt: f64) -> GmStep {
    if p.gm_sigma != 0.0 {
        GmStep::new(p.gm_sigma, p.tau_c, dt)
    } else {
        GmStep::new(0.0, 1.0, dt)
    }
}

/// A static record: `n` samples at `rate_hz` of the bias process of run `run`.
pub fn record(p: BiasProcess, rate_hz: f64, n: usize, seed: u64, run: u64) -> Vec<f64> {
    let dt = 1.0 / rate_hz;
    let gm = gm_step(&p, dt);
    let mut r = Realisation::new(p, seed, run);
    (0..n).map(|_| r.sample(dt, &gm)).collect()
}

/// The readings of run `run` taken sample by sample: for each scan position
/// (indexed like the scan) the average of its dwell's samples, each sample
/// the noise-free reading `u0[i]` plus the bias process, and then the
/// per-reading white noise `noise_rad_s` (the study's `sensor.noise_deg_h`,
/// σ of one reading: noise of the read-out, not of the rate, so it is
/// added to the reading, not to each sample). Every dwell must be a whole
/// number of sampling intervals.
pub fn scan_readings(
    p: BiasProcess,
    noise_rad_s: f64,
    schedule: &Schedule,
    u0: &[f64],
    rate_hz: f64,
    seed: u64,
    run: u64,
) -> Result<Vec<f64>, Invalid> {
    let dt = 1.0 / rate_hz;
    let gm = gm_step(&p, dt);
    let mut r = Realisation::new(p, seed, run);
    let mut out = vec![0.0; u0.len()];
    for (step, &i) in schedule.order().iter().enumerate() {
        if step > 0 {
            r.skip(schedule.transition_s());
        }
        let n = schedule.dwell_s()[i] * rate_hz;
        if (n - n.round()).abs() > 1e-9 * n || n < 1.0 {
            return Err(Invalid::new(
                "schedule.dwell_s",
                schedule.dwell_s()[i],
                format!("must be a whole number of samples at {rate_hz} Hz"),
            ));
        }
        let n = n.round() as usize;
        let mut s = 0.0;
        for _ in 0..n {
            s += u0[i] + r.sample(dt, &gm);
        }
        out[i] = s / n as f64;
    }
    if noise_rad_s != 0.0 {
        // Its own stream: the bias process draws the same numbers with or without it.
        let mut z = Normals::new(seed, run, 0x5748_4954);
        for x in &mut out {
            *x += noise_rad_s * z.next();
        }
    }
    Ok(out)
}

/// A scan of run `run` sample by sample, as a recording would hold it:
/// for each dwell in visiting order, its scan position index, its start
/// time (s, from the first dwell's start) and its samples (rad/s), each the
/// noise-free reading `u0[i]` plus the bias process. Every dwell must be a
/// whole number of sampling intervals.
pub fn scan_samples(
    p: BiasProcess,
    schedule: &Schedule,
    u0: &[f64],
    rate_hz: f64,
    seed: u64,
    run: u64,
) -> Result<Vec<(usize, f64, Vec<f64>)>, Invalid> {
    let dt = 1.0 / rate_hz;
    let gm = gm_step(&p, dt);
    let mut r = Realisation::new(p, seed, run);
    let windows = schedule.windows();
    let mut out = Vec::new();
    for (step, &i) in schedule.order().iter().enumerate() {
        if step > 0 {
            r.skip(schedule.transition_s());
        }
        let n = schedule.dwell_s()[i] * rate_hz;
        if (n - n.round()).abs() > 1e-9 * n || n < 1.0 {
            return Err(Invalid::new(
                "schedule.dwell_s",
                schedule.dwell_s()[i],
                format!("must be a whole number of samples at {rate_hz} Hz"),
            ));
        }
        let samples = (0..n.round() as usize)
            .map(|_| u0[i] + r.sample(dt, &gm))
            .collect();
        out.push((i, windows[i].start_s, samples));
    }
    Ok(out)
}

/// A recorded scan of run `run` of `study`'s sensor (its bias process:
/// angle and rate random walk, bias instability, turn-on bias, drift) along
/// its scan and schedule at (`lat`, `az_deg`), sample by sample: rows of
/// (time s, table angle °, elevation °, rate rad/s), the form `gyrolat
/// estimate` reads.
pub fn recorded_scan(
    study: &Study,
    lat: crate::model::earth::Latitude,
    az_deg: f64,
    rate_hz: f64,
    run: u64,
) -> Result<Vec<(f64, f64, f64, f64)>, Invalid> {
    let c = study.cell(0);
    let (_, ins, _, _) = study.model(&c)?;
    let schedule = study.schedule(&c, ins.scan().len())?;
    let k = ins.sensors()[0].sensor.scale_factor();
    let p = BiasProcess::new(&bias_terms(&study.sensor_errors(&c))).scaled(k);
    let nominal = ins.readings(lat, az_deg);
    let dt = 1.0 / rate_hz;
    let mut rows = Vec::new();
    for (i, start, samples) in scan_samples(p, &schedule, &nominal, rate_hz, study.seed(), run)? {
        let pos = &ins.scan().positions()[i];
        for (j, y) in samples.into_iter().enumerate() {
            rows.push((
                start + j as f64 * dt,
                pos.az_offset_deg(),
                pos.elev_deg(),
                y,
            ));
        }
    }
    Ok(rows)
}

/// One point of an Allan-deviation curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AllanPoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Clusters of length τ the estimate overlaps (`N − 2m + 1`).
    pub terms: u64,
    /// Overlapping Allan variance, (rad/s)².
    pub avar: f64,
}

/// Overlapping Allan variance of rate samples `y` at `rate_hz`, for cluster
/// sizes `m` spaced about 10 per decade up to `N/10`.
///
/// # Formula
/// With `θ_k = Δ·Σ_{j<k} y_j`: `σ²(mΔ) = Σ_k (θ_{k+2m} − 2θ_{k+m} + θ_k)² / (2(mΔ)²(N − 2m + 1))`.
pub fn allan(y: &[f64], rate_hz: f64) -> Vec<AllanPoint> {
    let dt = 1.0 / rate_hz;
    let n = y.len();
    let mean = y.iter().sum::<f64>() / n.max(1) as f64;
    let mut theta = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    theta.push(0.0);
    for &v in y {
        acc += (v - mean) * dt;
        theta.push(acc);
    }
    let mut ms = Vec::new();
    let mut m = 1.0f64;
    while (m as usize) <= n / 10 {
        let mi = m.round() as usize;
        if ms.last() != Some(&mi) {
            ms.push(mi);
        }
        m *= libm::pow(10.0, 0.1);
    }
    ms.into_iter()
        .map(|m| {
            let terms = n - 2 * m + 1;
            let s: f64 = (0..terms)
                .map(|k| {
                    let d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
                    d * d
                })
                .sum();
            let tau = m as f64 * dt;
            AllanPoint {
                tau_s: tau,
                terms: terms as u64,
                avar: s / (2.0 * tau * tau * terms as f64),
            }
        })
        .collect()
}

/// The model Allan variance of a bias process (turn-on bias does not
/// appear; linear drift adds `d²τ²/2`).
pub fn model_avar(p: &BiasProcess, tau: f64) -> f64 {
    let mut v =
        p.arw * p.arw / tau + p.rrw * p.rrw * tau / 3.0 + 0.5 * p.drift * p.drift * tau * tau;
    if p.gm_sigma != 0.0 {
        v += p.gm_sigma * p.gm_sigma * process::gm_avar(tau, p.tau_c);
    }
    v
}

/// Noise coefficients recovered from an Allan-variance curve.
/// The noise coefficients an Allan deviation is about: configured, or
/// recovered by [`fit_allan`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coefficients {
    /// Angle random walk, °/√h.
    pub arw_deg_rt_h: f64,
    /// Bias instability (the Gauss–Markov Allan-deviation peak), °/h.
    pub bias_instability_deg_h: f64,
    /// Its correlation time, s.
    pub correlation_time_s: f64,
    /// Rate random walk, °/h/√h.
    pub rrw_deg_h_rt_h: f64,
    /// Linear drift (rate ramp), °/h per hour.
    pub drift_deg_h_per_h: f64,
}

impl Coefficients {
    /// What each value is, in [`Self::values`] order.
    pub const LABELS: [&str; 5] = [
        "ARW (deg/rt-h)",
        "bias instability (deg/h)",
        "correlation time (s)",
        "RRW (deg/h/rt-h)",
        "drift (deg/h/h)",
    ];

    /// The coefficients of a sensor's errors.
    pub fn of(e: &SensorErrors) -> Self {
        Self::from_values([
            e.arw_deg_rt_h,
            e.bias_instability_deg_h,
            e.correlation_time_s,
            e.rrw_deg_h_rt_h,
            e.drift_deg_h_per_h,
        ])
    }

    /// The values in [`Self::LABELS`] order.
    pub fn values(&self) -> [f64; 5] {
        [
            self.arw_deg_rt_h,
            self.bias_instability_deg_h,
            self.correlation_time_s,
            self.rrw_deg_h_rt_h,
            self.drift_deg_h_per_h,
        ]
    }

    /// From values in [`Self::LABELS`] order.
    pub fn from_values(v: [f64; 5]) -> Self {
        Self {
            arw_deg_rt_h: v[0],
            bias_instability_deg_h: v[1],
            correlation_time_s: v[2],
            rrw_deg_h_rt_h: v[3],
            drift_deg_h_per_h: v[4],
        }
    }

    /// A sensor with these coefficients and no other error.
    pub fn errors(&self) -> SensorErrors {
        SensorErrors {
            arw_deg_rt_h: self.arw_deg_rt_h,
            bias_instability_deg_h: self.bias_instability_deg_h,
            correlation_time_s: self.correlation_time_s,
            rrw_deg_h_rt_h: self.rrw_deg_h_rt_h,
            drift_deg_h_per_h: self.drift_deg_h_per_h,
            ..SensorErrors::default()
        }
    }
}

/// Fits `σ²(τ) = N²/τ + σ_B²·gm(τ/τc) + K²τ/3 + d²τ²/2` to a curve by least squares
/// on relative residuals weighted by each point's number of independent
/// clusters (`N/m`, the estimate's degrees of freedom up to a constant);
/// linear in `(N², σ_B², K², d²)` for each `τc` on a log grid over the
/// curve's span, the best `τc` kept. Coefficients are kept non-negative by
/// also trying every subset of the four terms.
pub fn fit_allan(curve: &[AllanPoint]) -> Option<Coefficients> {
    let (t0, t1) = (curve.first()?.tau_s, curve.last()?.tau_s);
    let n_total = curve.first()?.terms as f64;
    let rows: Vec<(f64, f64, f64)> = curve
        .iter()
        .filter(|p| p.avar > 0.0)
        .map(|p| (p.tau_s, p.avar, n_total * t0 / p.tau_s))
        .collect();
    let basis = |tau: f64, tau_c: f64| {
        [
            1.0 / tau,
            process::gm_avar(tau, tau_c),
            tau / 3.0,
            0.5 * tau * tau,
        ]
    };
    let model = |c: &[f64; 4], tau: f64, tau_c: f64| -> f64 {
        c.iter().zip(&basis(tau, tau_c)).map(|(c, f)| c * f).sum()
    };
    // Relative residuals scaled by the measured values first, then (twice)
    // by the previous fit's values: scaling by the measurement alone favours
    // points that came out low and biases the coefficients down.
    let mut scale: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let mut best: Option<(f64, [f64; 4], f64)> = None;
    for _pass in 0..3 {
        best = None;
        let steps = 400;
        for s in 0..=steps {
            let tau_c = t0 * libm::pow(t1 / t0, s as f64 / steps as f64);
            // The basis at every τ, once per τc (the Gauss–Markov term is the costly one).
            let fs: Vec<[f64; 4]> = rows.iter().map(|r| basis(r.0, tau_c)).collect();
            // The normal equations of all four terms; each subset takes its rows
            // and columns (every entry is the same sum, in the same order).
            let mut a4 = [[0.0f64; 4]; 4];
            let mut b4 = [0.0f64; 4];
            for ((&(_, v, w), &sc), f) in rows.iter().zip(&scale).zip(&fs) {
                for i in 0..4 {
                    b4[i] += w * f[i] * v / (sc * sc);
                    for j in 0..4 {
                        a4[i][j] += w * f[i] * f[j] / (sc * sc);
                    }
                }
            }
            for mask in 1u8..16 {
                let on: Vec<usize> = (0..4).filter(|i| mask & (1 << i) != 0).collect();
                let k = on.len();
                let a = nalgebra::DMatrix::<f64>::from_fn(k, k, |r, c| a4[on[r]][on[c]]);
                let b = nalgebra::DVector::<f64>::from_fn(k, |r, _| b4[on[r]]);
                let Some(x) = a.lu().solve(&b) else { continue };
                if x.iter().any(|&c| c < 0.0) {
                    continue;
                }
                let mut coef = [0.0; 4];
                for (r, &i) in on.iter().enumerate() {
                    coef[i] = x[r];
                }
                let sse: f64 = rows
                    .iter()
                    .zip(&scale)
                    .zip(&fs)
                    .map(|((&(_, v, w), &sc), f)| {
                        let m: f64 = coef.iter().zip(f).map(|(c, f)| c * f).sum();
                        w * ((m - v) / sc).powi(2)
                    })
                    .sum();
                if best.is_none_or(|b| sse < b.0) {
                    best = Some((sse, coef, tau_c));
                }
            }
        }
        let (_, c, tau_c) = best?;
        scale = rows
            .iter()
            .map(|r| model(&c, r.0, tau_c).max(1e-300))
            .collect();
    }
    let (_, c, tau_c) = best?;
    Some(Coefficients {
        arw_deg_rt_h: c[0].sqrt() / DEG_PER_RT_H,
        bias_instability_deg_h: c[1].sqrt() * process::gm_adev_peak().1 / DEG_PER_H,
        correlation_time_s: tau_c,
        rrw_deg_h_rt_h: c[2].sqrt() / DEG_H_PER_RT_H,
        drift_deg_h_per_h: c[3].sqrt() / DEG_H_PER_H,
    })
}

/// Monte Carlo statistics of one estimator's error in one mode, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean error.
    pub mean_deg: f64,
    /// Standard error of the mean.
    pub mean_se_deg: f64,
    /// Standard deviation.
    pub std_deg: f64,
    /// Lower end of the σ's 95 % interval (kurtosis-based).
    pub std_lo_deg: f64,
    /// Upper end of it.
    pub std_hi_deg: f64,
}

impl Spread {
    /// The standard error of σ implied by its 95 % interval.
    pub fn std_se_deg(&self) -> f64 {
        (self.std_hi_deg - self.std_lo_deg) / 3.92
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
    pub linear_std_deg: Option<f64>,
}

fn summary(m: &crate::num::stats::Moments) -> Spread {
    let (lo, hi) = m.std_ci95().unwrap_or((f64::NAN, f64::NAN));
    Spread {
        mean_deg: m.mean.to_degrees(),
        mean_se_deg: m.mean_se().unwrap_or(f64::NAN).to_degrees(),
        std_deg: m.std().unwrap_or(f64::NAN).to_degrees(),
        std_lo_deg: lo.to_degrees(),
        std_hi_deg: hi.to_degrees(),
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
                    let u = scan_readings(p, noise_rad_s, schedule, nominal, rate_hz, seed, run)?;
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
    let model = cell.run(seed, trials, crate::engine::Engine::General, ctl)?;
    Ok((0..ne)
        .map(|j| ModeComparison {
            estimator: cell.estimators()[j].id(),
            trials,
            samples: summary(&total[j]),
            readings: summary(&model.estimators[j].moments),
            linear_std_deg: cell.linear_std(j).map(f64::to_degrees),
        })
        .collect())
}

/// Only the bias-process terms of `e` (what the sample-level mode draws).
pub fn bias_terms(e: &SensorErrors) -> SensorErrors {
    SensorErrors {
        arw_deg_rt_h: e.arw_deg_rt_h,
        turn_on_bias_deg_h: e.turn_on_bias_deg_h,
        drift_deg_h_per_h: e.drift_deg_h_per_h,
        rrw_deg_h_rt_h: e.rrw_deg_h_rt_h,
        bias_instability_deg_h: e.bias_instability_deg_h,
        correlation_time_s: e.correlation_time_s,
        ..SensorErrors::default()
    }
}

/// One row of `allan.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AllanRow {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Overlapping clusters in the estimate.
    pub terms: u64,
    /// Measured Allan deviation, °/h.
    pub adev_deg_h: f64,
    /// The configured process's Allan deviation, °/h.
    pub model_adev_deg_h: f64,
    /// The fitted coefficients' Allan deviation, °/h; none without a fit
    /// (a record with no bias terms to fit).
    pub fit_adev_deg_h: Option<f64>,
}

/// What `samples` reports.
#[derive(Debug, Clone, Serialize)]
pub struct SamplesReport {
    /// The configured coefficients.
    pub configured: Coefficients,
    /// Recovered from the record's Allan deviation.
    pub recovered: Option<Coefficients>,
    /// recovered / configured − 1, where configured ≠ 0.
    pub relative_error: Option<Coefficients>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Samples in the record.
    pub samples: usize,
    /// The curve.
    pub curve: Vec<AllanRow>,
    /// Sample-level scans against the per-reading model.
    pub modes: Vec<ModeComparison>,
    /// The static record, rad/s, if it was asked for.
    #[serde(skip)]
    pub record: Vec<f64>,
}

impl SamplesReport {
    /// Assembles the report.
    pub fn new(
        e: &SensorErrors,
        rate_hz: f64,
        samples: usize,
        curve: &[AllanPoint],
        fit: Option<Coefficients>,
        modes: Vec<ModeComparison>,
    ) -> Self {
        let configured = Coefficients::of(e);
        let rel = |a: f64, b: f64| if b != 0.0 { a / b - 1.0 } else { f64::NAN };
        let relative_error = fit.map(|r| {
            let (r, c) = (r.values(), configured.values());
            Coefficients::from_values(std::array::from_fn(|i| rel(r[i], c[i])))
        });
        let p = BiasProcess::new(&bias_terms(e));
        let fitted = fit.map(|f| BiasProcess::new(&f.errors()));
        let curve = curve
            .iter()
            .map(|q| AllanRow {
                tau_s: q.tau_s,
                terms: q.terms,
                adev_deg_h: q.avar.sqrt() / DEG_PER_H,
                model_adev_deg_h: model_avar(&p, q.tau_s).sqrt() / DEG_PER_H,
                fit_adev_deg_h: fitted.map(|f| model_avar(&f, q.tau_s).sqrt() / DEG_PER_H),
            })
            .collect();
        Self {
            configured,
            recovered: fit,
            relative_error,
            rate_hz,
            samples,
            curve,
            modes,
            record: Vec::new(),
        }
    }

    /// A terminal summary.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "static record: {} samples at {} Hz ({:.1} h)",
            self.samples,
            self.rate_hz,
            self.samples as f64 / self.rate_hz / 3600.0
        );
        let (c, rc, re) = (
            self.configured.values(),
            self.recovered.map(|x| x.values()),
            self.relative_error.map(|x| x.values()),
        );
        for (i, name) in Coefficients::LABELS.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {name:<28} configured {:>12.6}  recovered {:>12}  ({})",
                c[i],
                rc.map_or("-".into(), |b| format!("{:.6}", b[i])),
                re.map(|r| r[i])
                    .filter(|r| r.is_finite())
                    .map_or("-".into(), |r| format!("{:+.1} %", 100.0 * r))
            );
        }
        if !self.modes.is_empty() {
            let _ = writeln!(
                s,
                "\nscans taken sample by sample vs the per-reading model ({} each):",
                self.modes[0].trials
            );
            for m in &self.modes {
                let _ = writeln!(
                    s,
                    "  {:<8} mean {:+.4e} ± {:.1e} vs {:+.4e} ± {:.1e};  σ {:.5e} [{:.5e}, {:.5e}] vs {:.5e} [{:.5e}, {:.5e}];  first order {}",
                    m.estimator.name(),
                    m.samples.mean_deg,
                    m.samples.mean_se_deg,
                    m.readings.mean_deg,
                    m.readings.mean_se_deg,
                    m.samples.std_deg,
                    m.samples.std_lo_deg,
                    m.samples.std_hi_deg,
                    m.readings.std_deg,
                    m.readings.std_lo_deg,
                    m.readings.std_hi_deg,
                    m.linear_std_deg.map_or("-".into(), |x| format!("{x:.5e}"))
                );
            }
        }
        s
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
        let scan = study.scan(c[Param::RingPositions])?;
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
    let rec = record(p, req.rate_hz, req.samples, req.seed, u64::MAX);
    let curve = allan(&rec, req.rate_hz);
    let fit = fit_allan(&curve);
    if ctl.stopped() {
        return Err(StudyError::Run(crate::engine::RunError::Interrupted));
    }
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
            p.scaled(k),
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
    let mut report = SamplesReport::new(&errors, req.rate_hz, req.samples, &curve, fit, comparison);
    if req.keep_record {
        report.record = rec;
    }
    Ok(report)
}
