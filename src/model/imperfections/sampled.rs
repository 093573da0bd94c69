//! The sensor sample by sample: its output at a sampling rate, the
//! sample-level counterpart of the averaged (per-reading) model.
//!
//! Sample `j` is the sensor's output averaged over its sampling interval
//! `[jΔ, (j + 1)Δ]` — what an integrating gyro's angle increment over `Δ`
//! is — drawn from the exact one-step laws of [`process`]: angle random
//! walk (variance `N²/Δ`), the Brownian rate random walk and every
//! Gauss–Markov term (the bias instability's and the flicker
//! approximation's) with their interval integrals, white angle noise, plus
//! turn-on bias and linear drift. Between dwells the processes run on
//! through the transition. Averaging a dwell's samples therefore gives
//! exactly the window average the per-reading model draws in one step,
//! whatever `Δ`. A quantiser counts whole quanta of the output angle
//! (restarting at each dwell, as the per-reading model's reading does).

use super::BiasProcess;
use super::process::{self, GmStep};
use crate::random::{key, normal};

/// Normals from one stream, refilled in blocks.
pub(crate) struct Normals {
    key_seed: u64,
    cell: u64,
    stream: u64,
    block: u64,
    buf: Vec<f64>,
    pos: usize,
}

impl Normals {
    /// The normals of stream `stream` of run `cell` under `seed`.
    pub(crate) fn new(seed: u64, cell: u64, stream: u64) -> Self {
        Self {
            key_seed: seed,
            cell,
            stream,
            block: 0,
            buf: vec![0.0; 4096],
            pos: 4096,
        }
    }

    /// The next normal.
    pub(crate) fn next(&mut self) -> f64 {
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

/// The stream of a run's bias process.
const BIAS_STREAM: u64 = 0x5a4d_504c;

/// A running realisation of a bias process.
pub struct Realisation {
    p: BiasProcess,
    t: f64,
    rrw_b: f64,
    /// The Gauss–Markov states, in [`BiasProcess::gm_terms`] order.
    gm_x: Vec<f64>,
    /// The white angle noise at the start of the next sample, rad.
    theta: f64,
    on: f64,
    z: Normals,
}

/// The exact steps of a process's Gauss–Markov terms over `dt`.
pub struct Steps(Vec<GmStep>);

impl Steps {
    /// The steps of `p` over `dt` seconds.
    pub fn new(p: &BiasProcess, dt: f64) -> Self {
        Self(p.gm_terms().map(|(s, tc)| GmStep::new(s, tc, dt)).collect())
    }
}

impl Realisation {
    /// Run `run` of `p` under `seed`.
    pub fn new(p: BiasProcess, seed: u64, run: u64) -> Self {
        let mut z = Normals::new(seed, run, BIAS_STREAM);
        let on = p.turn_on * z.next();
        // One normal for the bias instability's start whether or not there
        // is one, so that the other terms' streams do not depend on it.
        let first = z.next();
        let mut gm_x = Vec::new();
        if let Some((s, _)) = p.gm {
            gm_x.push(s * first);
        }
        for &(s, _) in &p.flicker {
            gm_x.push(s * z.next());
        }
        let theta = if p.angle_noise != 0.0 {
            p.angle_noise * z.next()
        } else {
            0.0
        };
        Self {
            p,
            t: 0.0,
            rrw_b: 0.0,
            gm_x,
            theta,
            on,
            z,
        }
    }

    /// The bias averaged over the next `dt` seconds (`steps` over `dt`).
    pub fn sample(&mut self, dt: f64, steps: &Steps) -> f64 {
        let p = &self.p;
        let mut y = self.on + p.drift * (self.t + 0.5 * dt);
        if p.arw != 0.0 {
            y += p.arw / dt.sqrt() * self.z.next();
        }
        if p.rrw != 0.0 {
            let (db, int) = process::rrw_step(p.rrw, dt, self.z.next(), self.z.next());
            y += self.rrw_b + int / dt;
            self.rrw_b += db;
        }
        for (x, step) in self.gm_x.iter_mut().zip(&steps.0) {
            let (x1, int) = step.step(*x, self.z.next(), self.z.next());
            y += int / dt;
            *x = x1;
        }
        if p.angle_noise != 0.0 {
            let next = p.angle_noise * self.z.next();
            y += (next - self.theta) / dt;
            self.theta = next;
        }
        self.t += dt;
        y
    }

    /// Lets `dt` seconds pass without sampling.
    pub fn skip(&mut self, dt: f64) {
        if dt == 0.0 {
            return;
        }
        let p = &self.p;
        if p.rrw != 0.0 {
            self.rrw_b += p.rrw * dt.sqrt() * self.z.next();
        }
        let terms: Vec<(f64, f64)> = p.gm_terms().collect();
        for (x, (s, tc)) in self.gm_x.iter_mut().zip(terms) {
            let (x1, _) = GmStep::new(s, tc, dt).step(*x, self.z.next(), 0.0);
            *x = x1;
        }
        if p.angle_noise != 0.0 {
            self.theta = p.angle_noise * self.z.next();
        }
        self.t += dt;
    }
}

/// A quantiser of the output angle: each sample is the whole quanta the
/// accumulated angle crossed during it, over the sampling interval.
pub struct Quantiser {
    q: f64,
    angle: f64,
    count: f64,
}

impl Quantiser {
    /// A quantiser of quantum `q` rad (0: none), its count at zero.
    pub fn new(q: f64) -> Self {
        Self {
            q,
            angle: 0.0,
            count: 0.0,
        }
    }

    /// Restarts the count (a new reading).
    pub fn restart(&mut self) {
        (self.angle, self.count) = (0.0, 0.0);
    }

    /// The quantised rate of a sample of rate `y` over `dt`.
    pub fn sample(&mut self, y: f64, dt: f64) -> f64 {
        if self.q == 0.0 {
            return y;
        }
        self.angle += y * dt;
        let c = (self.angle / self.q).round();
        let out = (c - self.count) * self.q / dt;
        self.count = c;
        out
    }
}

/// A static record: `n` samples at `rate_hz` of the bias process of run
/// `run` (quantised if the process has a quantum).
pub fn record(p: BiasProcess, rate_hz: f64, n: usize, seed: u64, run: u64) -> Vec<f64> {
    let dt = 1.0 / rate_hz;
    let steps = Steps::new(&p, dt);
    let mut qz = Quantiser::new(p.quantum);
    let mut r = Realisation::new(p, seed, run);
    (0..n)
        .map(|_| qz.sample(r.sample(dt, &steps), dt))
        .collect()
}

/// The number of samples of a dwell of `dwell_s` at `rate_hz`, if whole.
fn whole_samples(dwell_s: f64, rate_hz: f64) -> Option<usize> {
    let n = dwell_s * rate_hz;
    ((n - n.round()).abs() <= 1e-9 * n && n >= 1.0).then(|| n.round() as usize)
}

/// A dwell that is not a whole number of samples: `(dwell_s, rate_hz)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotWhole(pub f64, pub f64);

/// A scan of run `run` sample by sample, as a recording would hold it:
/// for each dwell in visiting order, its scan position index, its start
/// time (s, from the first dwell's start) and its samples (rad/s), each the
/// reading `u[i]` without the bias process plus the bias process, then
/// quantised (the count restarting at each dwell).
pub fn scan_samples(
    p: BiasProcess,
    schedule: &super::Schedule,
    u: &[f64],
    rate_hz: f64,
    seed: u64,
    run: u64,
) -> Result<Vec<(usize, f64, Vec<f64>)>, NotWhole> {
    let dt = 1.0 / rate_hz;
    let steps = Steps::new(&p, dt);
    let mut qz = Quantiser::new(p.quantum);
    let mut r = Realisation::new(p, seed, run);
    let windows = schedule.windows();
    let mut out = Vec::new();
    for (step, &i) in schedule.order().iter().enumerate() {
        if step > 0 {
            r.skip(schedule.transition_s());
        }
        let n = whole_samples(schedule.dwell_s()[i], rate_hz)
            .ok_or(NotWhole(schedule.dwell_s()[i], rate_hz))?;
        qz.restart();
        let samples = (0..n)
            .map(|_| qz.sample(u[i] + r.sample(dt, &steps), dt))
            .collect();
        out.push((i, windows[i].start_s, samples));
    }
    Ok(out)
}

/// The readings of run `run` taken sample by sample: for each scan position
/// (indexed like the scan) the average of its dwell's samples
/// ([`scan_samples`]), then the per-reading white noise `noise_rad_s` (σ of
/// one reading: noise of the read-out, not of the rate, so it is added to
/// the reading, not to each sample).
pub fn scan_readings(
    p: BiasProcess,
    noise_rad_s: f64,
    schedule: &super::Schedule,
    u: &[f64],
    rate_hz: f64,
    seed: u64,
    run: u64,
) -> Result<Vec<f64>, NotWhole> {
    let mut out = vec![0.0; u.len()];
    for (i, _, samples) in scan_samples(p, schedule, u, rate_hz, seed, run)? {
        out[i] = samples.iter().sum::<f64>() / samples.len() as f64;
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
