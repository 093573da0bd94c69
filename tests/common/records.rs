//! Static records the way a real gyro makes them, generated without the
//! crate's own noise model: white rate noise through a first-order
//! low-pass filter (the sensor's bandwidth), flicker rate noise by spectral
//! synthesis (an FFT of 1/f-shaped Gaussian noise — not the simulator's
//! sum of Gauss–Markov terms), a rate random walk, and an output that
//! counts whole quanta of the accumulated angle. Random numbers from
//! `rand`'s Xoshiro256++ and `rand_distr`'s normal sampler, not the crate's.

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

/// What a generated record holds, in rad and s.
#[derive(Debug, Clone, Copy)]
pub struct Sensor {
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Angle random walk, rad/√s.
    pub arw: f64,
    /// Low-pass cut-off of the rate, Hz (0: none).
    pub cutoff_hz: f64,
    /// IEEE flicker coefficient `B`, rad/s.
    pub flicker: f64,
    /// Rate random walk, rad/s/√s.
    pub rrw: f64,
    /// Angle quantum of the output, rad (0: none).
    pub quantum: f64,
}

/// In-place radix-2 FFT of `(re, im)`, length a power of two; `inverse`
/// without the 1/N.
fn fft(re: &mut [f64], im: &mut [f64], inverse: bool) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = 2.0 * std::f64::consts::PI / len as f64 * if inverse { 1.0 } else { -1.0 };
        let (wr, wi) = (ang.cos(), ang.sin());
        for start in (0..n).step_by(len) {
            let (mut cr, mut ci) = (1.0, 0.0);
            for k in 0..len / 2 {
                let (a, b) = (start + k, start + k + len / 2);
                let (tr, ti) = (re[b] * cr - im[b] * ci, re[b] * ci + im[b] * cr);
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
                let nr = cr * wr - ci * wi;
                ci = cr * wi + ci * wr;
                cr = nr;
            }
        }
        len <<= 1;
    }
}

/// Flicker rate noise of coefficient `b` (two-sided PSD `b²/(2π|f|)`), `n`
/// samples (a power of two) at `dt`.
pub fn flicker(b: f64, n: usize, dt: f64, rng: &mut impl RngExt) -> Vec<f64> {
    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
    let df = 1.0 / (n as f64 * dt);
    for j in 1..=n / 2 {
        let f = j as f64 * df;
        let amp = (b * b / (2.0 * std::f64::consts::PI * f) * n as f64 / dt).sqrt();
        let (x, y): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
        if j == n / 2 {
            re[j] = amp * x;
        } else {
            re[j] = amp * x / 2f64.sqrt();
            im[j] = amp * y / 2f64.sqrt();
            re[n - j] = re[j];
            im[n - j] = -im[j];
        }
    }
    fft(&mut re, &mut im, true);
    re.iter().map(|x| x / n as f64).collect()
}

/// A static record of `n` samples (a power of two) of `s`, rad/s.
pub fn record(s: &Sensor, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let dt = 1.0 / s.rate_hz;
    let fl = if s.flicker > 0.0 {
        flicker(s.flicker, n, dt, &mut rng)
    } else {
        vec![0.0; n]
    };
    let a = if s.cutoff_hz > 0.0 {
        (-2.0 * std::f64::consts::PI * s.cutoff_hz * dt).exp()
    } else {
        0.0
    };
    let (mut filtered, mut walk, mut angle, mut count) = (0.0, 0.0, 0.0, 0.0);
    (0..n)
        .map(|k| {
            let white: f64 = rng.sample(StandardNormal);
            let step: f64 = rng.sample(StandardNormal);
            // The white noise filtered, as the sensor's bandwidth shapes it.
            filtered = a * filtered + (1.0 - a) * s.arw / dt.sqrt() * white;
            walk += s.rrw * dt.sqrt() * step;
            let rate = filtered + walk + fl[k];
            if s.quantum == 0.0 {
                return rate;
            }
            angle += rate * dt;
            let c = (angle / s.quantum).round();
            let out = (c - count) * s.quantum / dt;
            count = c;
            out
        })
        .collect()
}
