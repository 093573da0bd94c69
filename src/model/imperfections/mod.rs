//! Realistic sensor and scan errors, in datasheet units, along a
//! time-ordered scan schedule.
//!
//! The paper's invariance holds for a constant zero offset and scale
//! factor with white noise. A real instrument dwells `T_i` seconds at each
//! position in some order, turning between them for `τ` seconds, while its
//! bias wanders and its turns are imperfect. A reading is the average of
//! the sensor's output over its dwell:
//!
//! ```text
//! U_i = U0 + k(1 + ε_k)·ω_i·(1 + ½a·sgn ω_i + n·|ω_i|/U)
//!       + k·(b_on + d·t_i + R_i + G_i + w_i + S_g·g_i) + v_i,    then quantised
//! ```
//!
//! The datasheet errors are input-referred (rates at the sensor's input, so
//! the scale factor multiplies them); `v_i`, the per-reading white noise of
//! the paper (`sensor.noise_deg_h`, its σ_U), is output-referred.
//!
//! - `ω_i = Ω·n_i` the Earth rate along the *actual* sensing direction
//!   `n_i` (indexing, levelling and verticality errors applied); the
//!   estimators assume the nominal directions;
//! - `b_on` turn-on bias, random per run; `d` linear drift (°/h per hour)
//!   with `t_i` the window's mid-time from the start of the first dwell;
//! - `R_i`, `G_i` the window averages of the rate random walk and of the
//!   Gauss–Markov bias instability, `w_i` the averaged angle random walk
//!   (variance `N²/T_i`) plus any per-reading white noise: all jointly
//!   Gaussian with the exact covariances of [`process`], drawn as
//!   `μ + L·z` with `L` the Cholesky factor — nothing depends on an
//!   internal sample rate;
//! - scale factor: `ε_k` random per run, asymmetry `a` (k is `k(1 ± a/2)`
//!   for positive/negative rates: it cancels in the differences `U1 − U3`),
//!   non-linearity `n` (the scale factor grows by `n` at one Earth rate of
//!   input: odd in ω, so it survives the differences);
//! - `S_g·g_i` the g-sensitivity times the specific force along the axis
//!   (`+1 g` pointing up, the reaction to gravity);
//! - a carousel sample (the table turning while the reading is taken)
//!   averages the Earth rate over its sweep `s`: the horizontal part of the
//!   direction is shortened by `sinc(s/2)` (exact); the scale-factor
//!   asymmetry and non-linearity act on the sample's mean rate, which is
//!   exact for the asymmetry while the rate keeps its sign within the
//!   sample, and leaves an error of order `s²` times those ppm terms
//!   otherwise;
//! - quantisation: the output counts quanta of `q` of input angle, so a
//!   reading averaged over `T` is a multiple of `k·q/T`, rounded to the
//!   nearest (the count restarts at each position).
//!
//! First order: the estimators' σ from the readings' covariance (the
//! Gaussian part exactly, random scale factor and indexing through their
//! Jacobians, quantisation as `(q/T)²/12`), and the systematic error as
//! the sum of each systematic parameter's sensitivity times its value, all
//! by dual numbers through this module's reading function
//! ([`ErrorModel::sensitivities`]).

pub mod presets;
pub mod process;
pub mod sampled;
pub mod terms;

use std::ops::{Index, IndexMut};
use std::sync::Arc;

use nalgebra::DMatrix;
use num_dual::Dual64;
use serde::Serialize;

use crate::model::covariance::{Covariance, Kernel, NoisePart, TimeLine};
use crate::model::earth::{
    ARCSEC, DEG_PER_H, EARTH_RATE_RAD_S, Latitude, ModelError, earth_rate_neu, sin_cos_deg,
};
use crate::model::instrument::{Instrument, MountedSensor};
use crate::model::reading::{Blocks, ReadingModel, Sensitivity, Streams, WhiteNoise};
pub use crate::model::schedule::Schedule;
use crate::num::dual::{Scalar, cos, sin};
use crate::random::isa::{InstructionSet, Isa};
use crate::random::normal::{BLOCK, Stream};
use process::Window;

pub use terms::{
    Admits, DEG_H_PER_H, DEG_H_PER_RT_H, DEG_PER_RT_H, Group, PPM, Role, ScanErrors, SensorErrors,
    Term,
};

/// First random stream beyond the readings' (`1..=n`): the per-run scale
/// factor draws from it, position `i`'s random indexing from `+ 1 + i`.
pub const EXTRA_STREAM: u64 = 1 << 40;

/// The streams of sensor `j` of several ([`Sensors`]) begin at `j ·`
/// this: each sensor's noise is its own, while the gimbal's random
/// indexing (streams `EXTRA_STREAM + 1 + i`) is the same for all of them.
pub const SENSOR_STREAMS: u64 = 1 << 48;

/// The name of the random-indexing part of the readings' covariance.
const INDEXING_PART: &str = "indexing (random part)";

impl Term {
    /// Whether the error grows or averages with time, so that the dwell
    /// per position changes it.
    pub fn depends_on_time(self) -> bool {
        use Term::*;
        match self {
            Arw | BiasInstability | Flicker | Rrw | Drift => true,
            TurnOnBias | CorrelationTime | FlickerTauMin | FlickerTauMax | SfAsymmetry
            | SfNonlinearity | SfRandom | GSensitivity | Quantization | IndexingError
            | IndexingNoise | TiltNorth | TiltEast | VerticalUpError | VerticalDownError => false,
        }
    }

    /// Whether the term adds independent white noise to each reading
    /// (or is a shape parameter that only matters beside another term):
    /// a cell with no other term is the paper's white-noise case.
    pub fn is_white(self) -> bool {
        use Term::*;
        match self {
            Arw | CorrelationTime | FlickerTauMin | FlickerTauMax => true,
            TurnOnBias | Drift | Rrw | BiasInstability | Flicker | SfAsymmetry | SfNonlinearity
            | SfRandom | GSensitivity | Quantization | IndexingError | IndexingNoise
            | TiltNorth | TiltEast | VerticalUpError | VerticalDownError => false,
        }
    }

    /// Whether the term makes the readings other than Gaussian and affine
    /// in the per-run scale factor (it rounds them, or moves them through
    /// the geometry's sines): a linear combination of the readings then has
    /// no closed-form law, and every reading is drawn.
    pub fn needs_every_reading(self) -> bool {
        use Term::*;
        match self {
            Quantization | IndexingNoise => true,
            Arw | CorrelationTime | FlickerTauMin | FlickerTauMax | TurnOnBias | Drift | Rrw
            | BiasInstability | Flicker | SfAsymmetry | SfNonlinearity | SfRandom
            | GSensitivity | IndexingError | TiltNorth | TiltEast | VerticalUpError
            | VerticalDownError => false,
        }
    }
}

impl SensorErrors {
    /// Whether any error grows or averages with time (angle random walk,
    /// bias instability, rate random walk, drift), so that the dwell per
    /// position changes the error: without one, every dwell gives the same σ.
    pub fn depends_on_dwell(&self) -> bool {
        Term::sensor_terms()
            .any(|t| t.depends_on_time() && t.value(self, &ScanErrors::default()) != 0.0)
    }
}

/// The stochastic bias of one sensor in rad/s and seconds: the datasheet
/// terms of [`SensorErrors`] converted once, for the per-reading model and
/// the sample-level mode alike.
#[derive(Debug, Clone, PartialEq)]
pub struct BiasProcess {
    /// Angle random walk, rad/√s.
    pub(crate) arw: f64,
    /// σ of the turn-on bias, rad/s.
    pub(crate) turn_on: f64,
    /// Linear drift, rad/s².
    pub(crate) drift: f64,
    /// Rate random walk, rad/s/√s.
    pub(crate) rrw: f64,
    /// The bias instability's Gauss–Markov term `(σ rad/s, τc s)`, if any.
    pub(crate) gm: Option<(f64, f64)>,
    /// The flicker term's Gauss–Markov terms `(σ rad/s, τc s)`.
    pub(crate) flicker: Vec<(f64, f64)>,
    /// σ of white angle noise, rad: the IEEE model's quantisation noise `Q`
    /// as the Allan fit's bootstrap simulates it (no [`SensorErrors`] term:
    /// a sensor's quantiser is `quantum`).
    pub(crate) angle_noise: f64,
    /// The output's angle quantum, rad (0: none): the sample-level mode
    /// counts whole quanta of the accumulated angle.
    pub(crate) quantum: f64,
}

impl BiasProcess {
    /// The bias terms of `e`, input-referred (scale-factor and g terms are
    /// per reading and not part of it).
    pub fn new(e: &SensorErrors) -> Self {
        let gm_sigma = e.bias_instability_deg_h * DEG_PER_H / process::gm_adev_peak().1;
        Self {
            arw: e.arw_deg_rt_h * DEG_PER_RT_H,
            turn_on: e.turn_on_bias_deg_h * DEG_PER_H,
            drift: e.drift_deg_h_per_h * DEG_H_PER_H,
            rrw: e.rrw_deg_h_rt_h * DEG_H_PER_RT_H,
            gm: (gm_sigma != 0.0).then_some((gm_sigma, e.correlation_time_s)),
            flicker: crate::num::allan::flicker_terms(
                e.flicker_deg_h * DEG_PER_H,
                e.flicker_tau_min_s,
                e.flicker_tau_max_s,
            ),
            angle_noise: 0.0,
            quantum: e.quantization_arcsec * ARCSEC,
        }
    }

    /// Every Gauss–Markov term: the bias instability's, then the flicker's.
    pub fn gm_terms(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.gm.into_iter().chain(self.flicker.iter().copied())
    }

    /// The same process at the output of a sensor of scale factor `k`.
    pub fn scaled(self, k: f64) -> Self {
        let k = k.abs();
        Self {
            arw: self.arw * k,
            turn_on: self.turn_on * k,
            drift: self.drift * k,
            rrw: self.rrw * k,
            gm: self.gm.map(|(s, t)| (s * k, t)),
            flicker: self.flicker.iter().map(|&(s, t)| (s * k, t)).collect(),
            angle_noise: self.angle_noise * k,
            quantum: self.quantum * k,
        }
    }

    /// Its Allan variance at `tau` (turn-on bias does not appear; a linear
    /// drift adds `d²τ²/2`, white angle noise `3σ²/τ²`, a quantiser of
    /// quantum `q` — whose rounding is white angle noise of σ = q/√12 —
    /// `q²/(4τ²)`).
    pub fn avar(&self, tau: f64) -> f64 {
        let q2 = self.angle_noise * self.angle_noise + self.quantum * self.quantum / 12.0;
        3.0 * q2 / (tau * tau)
            + self.arw * self.arw / tau
            + self.rrw * self.rrw * tau / 3.0
            + 0.5 * self.drift * self.drift * tau * tau
            + self
                .gm_terms()
                .map(|(s, tc)| s * s * process::gm_avar(tau, tc))
                .sum::<f64>()
    }
}

/// The study keys of the systematic sensor and scan errors.
pub fn systematic_keys() -> [&'static str; Term::SYSTEMATIC.len()] {
    Term::SYSTEMATIC.map(Term::key)
}

/// Systematic parameters in SI units (rad/s², relative, rad/s per g,
/// rad), indexed by [`Term`]; the other terms' entries are zero.
#[derive(Debug, Clone, Copy)]
struct Sys<S>([S; Term::COUNT]);

impl<S> Sys<S> {
    fn from_fn(f: impl FnMut(Term) -> S) -> Self {
        Self(Term::ALL.map(f))
    }

    fn map<T>(self, f: impl FnMut(S) -> T) -> Sys<T> {
        Sys(self.0.map(f))
    }
}

impl<S> Index<Term> for Sys<S> {
    type Output = S;

    fn index(&self, p: Term) -> &S {
        &self.0[p.index()]
    }
}

impl<S> IndexMut<Term> for Sys<S> {
    fn index_mut(&mut self, p: Term) -> &mut S {
        &mut self.0[p.index()]
    }
}

/// What one sensor's readings are a function of.
#[derive(Debug, Clone)]
struct Geometry {
    /// The sensor's mounting direction in the table frame (`[1, 0, 0]`:
    /// along the table's x axis, the scan's reference).
    mount: [f64; 3],
    /// Per position: azimuth offset (deg), its sine and cosine.
    theta: Vec<(f64, f64, f64)>,
    /// Per position: elevation (deg), its sine and cosine.
    elev: Vec<(f64, f64, f64)>,
    /// Per position: half the angle swept during the reading, rad (a
    /// carousel sample; 0 for a stop-and-go position).
    half_sweep: Vec<f64>,
    /// Per position: window mid-time, s.
    mid_s: Vec<f64>,
    /// sin, cos of the initial azimuth.
    az: (f64, f64),
    /// Earth-rate vector, NEU, rad/s.
    omega: [f64; 3],
    /// True zero offset, rad/s, and scale factor.
    u0: f64,
    k: f64,
}

impl Geometry {
    /// The scan's geometry: each position's turn and elevation, its sweep,
    /// its window's mid-time, the azimuth, the Earth rate, the sensor and
    /// its mounting.
    fn of(
        positions: &[crate::model::scan::Position],
        windows: &[Window],
        lat: Latitude,
        az_deg: f64,
        sensor: &MountedSensor,
    ) -> Self {
        let (mount, sensor) = (sensor.mount(), sensor.sensor);
        Geometry {
            mount,
            theta: positions
                .iter()
                .map(|p| {
                    let (s, c) = sin_cos_deg(p.az_offset_deg());
                    (p.az_offset_deg(), s, c)
                })
                .collect(),
            elev: positions
                .iter()
                .map(|p| {
                    let (s, c) = sin_cos_deg(p.elev_deg());
                    (p.elev_deg(), s, c)
                })
                .collect(),
            half_sweep: positions
                .iter()
                .map(|p| 0.5 * p.sweep_deg().to_radians())
                .collect(),
            mid_s: windows.iter().map(Window::mid_s).collect(),
            az: sin_cos_deg(az_deg),
            omega: earth_rate_neu(lat),
            u0: sensor.bias_rad_s(),
            k: sensor.scale_factor(),
        }
    }

    /// Readings for systematic parameters `s`, relative scale-factor
    /// deviation `k_rel` and random indexing `eta[i]` (rad).
    fn readings<S: Scalar>(&self, s: &Sys<S>, k_rel: S, eta: &[S], out: &mut [S]) {
        let (sa, ca) = self.az;
        let (ct_n, st_n) = (cos(s[Term::TiltNorth]), sin(s[Term::TiltNorth]));
        let (ct_e, st_e) = (cos(s[Term::TiltEast]), sin(s[Term::TiltEast]));
        let kk = (k_rel + 1.0) * self.k;
        for (i, y) in out.iter_mut().enumerate() {
            let (th, sth, cth) = self.theta[i];
            let dth = s[Term::IndexingError] * (th / 90.0) + eta[i];
            let (cd, sd) = (cos(dth), sin(dth));
            let ct = cd * cth - sd * sth;
            let st = cd * sth + sd * cth;
            let (e, se0, ce0) = self.elev[i];
            let de = if e > 0.0 {
                s[Term::VerticalUpError]
            } else if e < 0.0 {
                s[Term::VerticalDownError]
            } else {
                S::from(0.0)
            };
            let (cde, sde) = (cos(de), sin(de));
            let ce = cde * ce0 - sde * se0;
            let se = cde * se0 + sde * ce0;
            // The mounting direction m on the table elevated by e: Ry(−e)·m
            // (for m = x: (cos e, 0, sin e), bit for bit).
            let [mx, my, mz] = self.mount;
            let x1 = ce * mx - se * mz;
            let z1 = se * mx + ce * mz;
            // A carousel sample averages the horizontal part over its sweep,
            // which the gear-ratio error stretches like every table angle:
            // θ·(1 + e/(90°)) turns dθ into dθ·(1 + 2e/π) for e in radians.
            let hs = self.half_sweep[i];
            let (ch, cy) = if hs == 0.0 {
                (x1, S::from(my))
            } else {
                let x = (s[Term::IndexingError] * (2.0 / std::f64::consts::PI) + 1.0) * hs;
                (x1 * sin(x) / x, sin(x) / x * my)
            };
            // Instrument frame (turned by θ), then (North, East, Up), then
            // the levelling error.
            let (dx, dy, dz) = (ch * ct - cy * st, ch * st + cy * ct, z1);
            let (n0, e0, u0) = (dx * ca - dy * sa, dx * sa + dy * ca, dz);
            let (n1, u1) = (n0 * ct_n + u0 * st_n, u0 * ct_n - n0 * st_n);
            let (e2, u2) = (e0 * ct_e + u1 * st_e, u1 * ct_e - e0 * st_e);
            let rate = n1 * self.omega[0] + e2 * self.omega[1] + u2 * self.omega[2];
            let (sgn, abs) = if rate.re() < 0.0 {
                (-1.0, -rate)
            } else if rate.re() > 0.0 {
                (1.0, rate)
            } else {
                (0.0, rate)
            };
            let sf = rate
                * (s[Term::SfAsymmetry] * (0.5 * sgn)
                    + s[Term::SfNonlinearity] * abs / EARTH_RATE_RAD_S
                    + 1.0);
            // Datasheet errors are input-referred: the scale factor multiplies them too.
            let bias = (s[Term::Drift] * self.mid_s[i] + s[Term::GSensitivity] * u2) * self.k;
            *y = bias + self.u0 + kk * sf;
        }
    }

    fn readings_f64(&self, s: &Sys<f64>, k_rel: f64, eta: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.theta.len()];
        self.readings(s, k_rel, eta, &mut out);
        out
    }

    /// `∂readings/∂x` for `x` seeded as the dual part by `seed`.
    fn jacobian(
        &self,
        s: &Sys<f64>,
        seed: impl Fn(&mut Sys<Dual64>, &mut Dual64, &mut [Dual64]),
    ) -> Vec<f64> {
        let n = self.theta.len();
        let mut sd: Sys<Dual64> = s.map(Dual64::from);
        let mut k = Dual64::from(0.0);
        let mut eta = vec![Dual64::from(0.0); n];
        seed(&mut sd, &mut k, &mut eta);
        let mut out = vec![Dual64::from(0.0); n];
        self.readings(&sd, k, &eta, &mut out);
        out.iter().map(|d| d.eps).collect()
    }
}

/// Whether `sensor` and `scan` add independent white noise only: no
/// sensor error but the angle random walk (and its unused correlation
/// time), no gimbal error.
pub fn errors_are_white(sensor: &SensorErrors, scan: &ScanErrors) -> bool {
    Term::ALL
        .into_iter()
        .all(|t| t.is_white() || t.value(sensor, scan) == 0.0)
}

/// Everything a cell's readings are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorSpec<'a> {
    /// White noise on each reading, rad/s.
    pub noise_rad_s: f64,
    /// The sensor's errors.
    pub sensor: &'a SensorErrors,
    /// The gimbal's errors.
    pub scan: &'a ScanErrors,
    /// The time line.
    pub schedule: &'a Schedule,
}

impl ErrorSpec<'_> {
    /// Whether the readings carry independent white noise only (the
    /// paper's case, and what angle random walk alone adds).
    pub fn is_white(&self) -> bool {
        errors_are_white(self.sensor, self.scan)
    }

    /// σ of each reading's white noise for scale factor `k`: the per-reading
    /// noise (output-referred, the paper's σ_U) and the ARW (input-referred,
    /// times `k`) averaged over the dwell.
    pub fn white_sigma(&self, k: f64) -> Vec<f64> {
        let n = self.sensor.arw_deg_rt_h * DEG_PER_RT_H * k;
        self.schedule
            .dwell_s()
            .iter()
            .map(|t| {
                if n == 0.0 {
                    self.noise_rad_s
                } else {
                    (self.noise_rad_s * self.noise_rad_s + n * n / t).sqrt()
                }
            })
            .collect()
    }
}

/// Most readings whose covariance a cell holds as a dense matrix: its
/// Cholesky factor draws every reading one by one (the per-reading path,
/// `O(n³)` to set up and `n²` doubles), and generalised least squares over
/// correlated readings weighs by its inverse. Above it a cell's readings
/// are drawn only through linear combinations of them (the reduced path).
pub const MAX_DENSE_READINGS: usize = 4096;

/// Readings of a single-sensor instrument with every error of [`ErrorSpec`].
#[derive(Debug, Clone)]
pub struct ErrorModel {
    geo: Geometry,
    sys: Sys<f64>,
    nominal: Vec<f64>,
    mean: Vec<f64>,
    /// The Gaussian part of the covariance (what the factor factors).
    gaussian: Covariance,
    /// Lower Cholesky factor of the Gaussian part, row-major, up to
    /// [`MAX_DENSE_READINGS`] readings: made when readings are first drawn
    /// one by one (`O(n³)`, which first order and the reduced path never
    /// need).
    chol: std::sync::OnceLock<Vec<Vec<f64>>>,
    sf_random: f64,
    /// `∂U_i/∂ε_k` at the mean: the readings are affine in the random
    /// scale factor, `U_i = mean_i + ε_k·dk_i` without random indexing.
    dk: Vec<f64>,
    index_noise: f64,
    quantum: Vec<f64>,
    cov: Covariance,
    /// How the mean readings move with each systematic term: made when
    /// first asked for ([`Self::sens`]; a vector-dual pass over every
    /// reading, which a scheme search's merit never needs).
    sens: std::sync::OnceLock<Vec<Sensitivity>>,
    /// Each systematic term's value, in [`Term::SYSTEMATIC`] order.
    sens_values: [f64; Term::SYSTEMATIC.len()],
    /// `∂U_i/∂η_i`, each reading's move with its position's random
    /// indexing (empty without it).
    d_index: Vec<f64>,
    /// Its streams' offset ([`SENSOR_STREAMS`] times the sensor's index; 0
    /// for one sensor).
    streams: u64,
}

/// The Gaussian part of the readings' noise, source by source: white noise
/// per reading, angle random walk, turn-on bias, rate random walk,
/// Gauss–Markov and flicker bias instability over the schedule's windows,
/// input-referred rates scaled by `k = |scale factor|`.
fn gaussian_parts(
    e: &SensorErrors,
    spec: &ErrorSpec,
    k: f64,
    line: &Arc<TimeLine>,
) -> Result<Vec<NoisePart>, ModelError> {
    let windows = line.windows();
    let n = windows.len();
    let w2 = spec.noise_rad_s * spec.noise_rad_s;
    // Input-referred rates below: the output carries them times k.
    let bias = BiasProcess::new(e).scaled(k);
    if e.flicker_deg_h != 0.0
        && !(e.flicker_tau_min_s > 0.0 && e.flicker_tau_max_s >= e.flicker_tau_min_s)
    {
        return Err(ModelError::Sigma {
            name: "sensor.flicker_tau_min_s (> 0 and <= flicker_tau_max_s with a flicker term)",
            value: e.flicker_tau_min_s,
        });
    }
    let arw = bias.arw;
    let part = |name: &'static str, cov| NoisePart {
        name: name.into(),
        cov,
    };
    let mut parts = vec![
        part("white noise per reading", Kernel::Diagonal(vec![w2; n])),
        part(
            "angle random walk",
            Kernel::Diagonal(windows.iter().map(|w| arw * arw / w.dwell_s).collect()),
        ),
        part(
            "turn-on bias",
            Kernel::Constant(bias.turn_on * bias.turn_on),
        ),
        part(
            "rate random walk",
            Kernel::Brownian(line.clone(), bias.rrw * bias.rrw),
        ),
    ];
    if let Some(gm) = bias.gm {
        parts.push(part(
            "bias instability",
            Kernel::GaussMarkov(line.clone(), vec![gm]),
        ));
    }
    if !bias.flicker.is_empty() {
        parts.push(part(
            "flicker bias instability",
            Kernel::GaussMarkov(line.clone(), bias.flicker.clone()),
        ));
    }
    Ok(parts)
}

/// The random multiplicative and geometric parts, to first order (the
/// scale factor's random part, random indexing) and quantisation, added to
/// `parts`: `(sf_random, dk, index_noise, d_index, quantum)`.
fn random_parts(
    geo: &Geometry,
    sys: &Sys<f64>,
    e: &SensorErrors,
    spec: &ErrorSpec,
    windows: &[Window],
    k: f64,
    parts: &mut Vec<NoisePart>,
) -> (f64, Vec<f64>, f64, Vec<f64>, Vec<f64>) {
    let sf_random = e.sf_random_ppm * 1e-6;
    let index_noise = spec.scan.indexing_noise_arcsec * ARCSEC;
    let dk = geo.jacobian(sys, |_, k, _| k.eps = 1.0);
    parts.push(NoisePart {
        name: "scale factor (random part)".into(),
        cov: Kernel::Outer(dk.clone(), sf_random * sf_random),
    });
    // A position's indexing error moves its own reading only: one pass
    // with every position seeded gives each reading's derivative.
    let var = index_noise * index_noise;
    let d_index = if var == 0.0 {
        Vec::new()
    } else {
        geo.jacobian(sys, |_, _, eta| eta.iter_mut().for_each(|x| x.eps = 1.0))
    };
    parts.push(NoisePart {
        name: INDEXING_PART.into(),
        cov: Kernel::Diagonal(if var == 0.0 {
            vec![0.0; windows.len()]
        } else {
            d_index.iter().map(|j| j * j * var).collect()
        }),
    });
    let quantum: Vec<f64> = windows
        .iter()
        .map(|w| e.quantization_arcsec * ARCSEC * k / w.dwell_s)
        .collect();
    if e.quantization_arcsec != 0.0 {
        parts.push(NoisePart {
            name: "quantisation".into(),
            cov: Kernel::Diagonal(quantum.iter().map(|q| q * q / 12.0).collect()),
        });
    }
    (sf_random, dk, index_noise, d_index, quantum)
}

/// How the mean readings move with each systematic term, per unit of its
/// key (`values`: each term's value, in [`Term::SYSTEMATIC`] order): every
/// term's derivative in one pass of the reading function (a vector dual
/// number, one component per term: each component the bits of that term's
/// own pass).
fn sensitivities(geo: &Geometry, values: &[f64; Term::SYSTEMATIC.len()]) -> Vec<Sensitivity> {
    use nalgebra::{Const, U1};
    use num_dual::DualSVec64;
    const N: usize = Term::SYSTEMATIC.len();
    let n = geo.theta.len();
    let mut sd: Sys<DualSVec64<N>> = Sys::from_fn(|_| DualSVec64::from_re(0.0));
    for (i, p) in Term::SYSTEMATIC.into_iter().enumerate() {
        sd[p] = sd[p].derivative(i);
    }
    let eta = vec![DualSVec64::from_re(0.0); n];
    let mut out = vec![DualSVec64::from_re(0.0); n];
    geo.readings(&sd, DualSVec64::from_re(0.0), &eta, &mut out);
    let d: Vec<_> = out
        .iter()
        .map(|y| y.eps.unwrap_generic(Const::<N>, U1))
        .collect();
    Term::SYSTEMATIC
        .into_iter()
        .enumerate()
        .map(|(i, p)| Sensitivity {
            key: p.key().to_string(),
            value: values[i],
            d_readings: d.iter().map(|d| d[i] * p.si()).collect(),
        })
        .collect()
}

impl ErrorModel {
    /// The model of `instrument` (one sensor) at latitude `lat`, initial azimuth `az_deg`.
    pub fn new(
        instrument: &Instrument,
        lat: Latitude,
        az_deg: f64,
        spec: &ErrorSpec,
    ) -> Result<Self, ModelError> {
        if instrument.sensors().len() != 1 {
            return Err(ModelError::Scan(
                "an error model of one sensor's readings: several sensors are a Sensors model"
                    .into(),
            ));
        }
        Self::of_sensor(instrument, 0, lat, az_deg, spec)
    }

    /// The model of sensor `j`'s readings of `instrument` with the errors
    /// of `spec`, on streams of its own (the gimbal's random indexing
    /// excepted: one table, one indexing error per position).
    fn of_sensor(
        instrument: &Instrument,
        j: usize,
        lat: Latitude,
        az_deg: f64,
        spec: &ErrorSpec,
    ) -> Result<Self, ModelError> {
        let positions = instrument.scan().positions();
        let n = positions.len();
        if spec.schedule.dwell_s().len() != n {
            return Err(ModelError::Scan(format!(
                "the schedule has {} dwells for {n} positions",
                spec.schedule.dwell_s().len()
            )));
        }
        let e = spec.sensor;
        if e.bias_instability_deg_h != 0.0
            && e.correlation_time_s.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(ModelError::Sigma {
                name: "sensor.correlation_time_s (> 0 with a bias instability)",
                value: e.correlation_time_s,
            });
        }
        let windows = spec.schedule.windows();
        let line = Arc::new(TimeLine::new(windows.clone()).map_err(ModelError::Scan)?);
        let mounted = instrument.sensors()[j];
        let sensor = mounted.sensor;
        let geo = Geometry::of(positions, &windows, lat, az_deg, &mounted);
        let sys = Sys::from_fn(|p| match p.role() {
            Role::Systematic => p.value(e, spec.scan) * p.si(),
            Role::Random | Role::Shape => 0.0,
        });
        let zero = Sys::from_fn(|_| 0.0);
        let eta0 = vec![0.0; n];
        let nominal = geo.readings_f64(&zero, 0.0, &eta0);
        let mean = geo.readings_f64(&sys, 0.0, &eta0);

        let k = sensor.scale_factor().abs();
        let mut parts = gaussian_parts(e, spec, k, &line)?;
        let gaussian = Covariance::new(n, parts.clone());
        let (sf_random, dk, index_noise, d_index, quantum) =
            random_parts(&geo, &sys, e, spec, &windows, k, &mut parts);
        let sens_values = std::array::from_fn(|i| Term::SYSTEMATIC[i].value(e, spec.scan));
        Ok(Self {
            geo,
            sys,
            nominal,
            mean,
            gaussian,
            chol: std::sync::OnceLock::new(),
            sf_random,
            dk,
            index_noise,
            quantum,
            cov: Covariance::new(n, parts),
            sens: std::sync::OnceLock::new(),
            sens_values,
            d_index,
            streams: j as u64 * SENSOR_STREAMS,
        })
    }

    /// The readings with no error at all (what the estimators' gradients
    /// and the sensitivities are taken at).
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    /// A run's readings without the bias process (every systematic error
    /// but the drift, which is the bias process's), for the scale factor's
    /// random part `k_rel` and each position's random indexing `eta` (rad):
    /// what a sample-level scan adds its bias samples to.
    pub fn process_free_readings(&self, k_rel: f64, eta: &[f64]) -> Vec<f64> {
        let mut sys = self.sys;
        sys[Term::Drift] = 0.0;
        self.geo.readings_f64(&sys, k_rel, eta)
    }

    /// How the mean readings move with each systematic term
    /// ([`sensitivities`]), made on first use.
    fn sens(&self) -> &[Sensitivity] {
        self.sens
            .get_or_init(|| sensitivities(&self.geo, &self.sens_values))
    }

    /// σ of the scale factor's random part (relative) and of each
    /// position's random indexing (rad).
    pub fn per_run_sigmas(&self) -> (f64, f64) {
        (self.sf_random, self.index_noise)
    }

    /// Why the readings are not jointly Gaussian (random indexing moves
    /// them through the geometry's sines, quantisation rounds them), if
    /// they are not.
    fn not_gaussian(&self) -> Option<&'static str> {
        if self.index_noise != 0.0 {
            Some("random indexing noise moves the readings non-linearly")
        } else if self.quantum.iter().any(|&q| q > 0.0) {
            Some("quantisation rounds each reading")
        } else {
            None
        }
    }
}

/// The model of a cell's readings: [`WhiteNoise`]
/// when the errors add independent white noise only (the paper's case,
/// bit for bit; angle random walk alone is such noise), else [`ErrorModel`].
pub fn reading_model(
    instrument: &Instrument,
    lat: Latitude,
    az_deg: f64,
    spec: &ErrorSpec,
) -> Result<std::sync::Arc<dyn ReadingModel>, ModelError> {
    if spec.is_white() {
        if spec.schedule.dwell_s().len() != instrument.n_readings() {
            return Err(ModelError::Scan(format!(
                "the schedule has {} dwells for {} readings",
                spec.schedule.dwell_s().len(),
                instrument.n_readings()
            )));
        }
        Ok(std::sync::Arc::new(WhiteNoise::new(
            instrument.readings(lat, az_deg),
            spec.white_sigma(instrument.sensors()[0].sensor.scale_factor()),
        )))
    } else {
        Ok(std::sync::Arc::new(ErrorModel::new(
            instrument, lat, az_deg, spec,
        )?))
    }
}

/// The errors of a sensor beside the primary (the primary's are the
/// [`ErrorSpec`]'s): its per-reading noise (output-referred) and its own
/// sensor errors, every `[sensor]` term (the gimbal's are the primary's).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct OtherErrors {
    /// σ of each reading, rad/s.
    pub noise_rad_s: f64,
    /// Its sensor errors.
    pub errors: SensorErrors,
}

/// [`reading_model`] for an instrument of one or more sensors: sensor 0
/// has the errors of `spec`, sensor `j ≥ 1` those of `others[j − 1]` with
/// the gimbal errors and schedule of `spec`. White errors on every sensor
/// give [`WhiteNoise`] (each reading independent, of σ² = noise² + (k·N)²/T
/// at a dwell T); any other term the sensors' [`ErrorModel`]s side by side
/// ([`Sensors`]).
pub fn reading_model_of_sensors(
    instrument: &Instrument,
    lat: Latitude,
    az_deg: f64,
    spec: &ErrorSpec,
    others: &[OtherErrors],
) -> Result<std::sync::Arc<dyn ReadingModel>, ModelError> {
    let sensors = instrument.sensors();
    if sensors.len() == 1 {
        return reading_model(instrument, lat, az_deg, spec);
    }
    errors_for_every_sensor(instrument, others)?;
    let dwell = spec.schedule.dwell_s();
    if dwell.len() != instrument.scan().len() {
        return Err(ModelError::Scan(format!(
            "the schedule has {} dwells for {} positions",
            dwell.len(),
            instrument.scan().len()
        )));
    }
    if !(spec.is_white()
        && others
            .iter()
            .all(|o| errors_are_white(&o.errors, spec.scan)))
    {
        return Ok(std::sync::Arc::new(Sensors::new(
            instrument, lat, az_deg, spec, others,
        )?));
    }
    let primary = spec.white_sigma(sensors[0].sensor.scale_factor());
    let sigma = (0..instrument.n_readings())
        .map(|r| {
            let (i, j) = (r / sensors.len(), r % sensors.len());
            if j == 0 {
                return primary[i];
            }
            let w = &others[j - 1];
            let n = w.errors.arw_deg_rt_h * DEG_PER_RT_H * sensors[j].sensor.scale_factor();
            (w.noise_rad_s * w.noise_rad_s + n * n / dwell[i]).sqrt()
        })
        .collect();
    Ok(std::sync::Arc::new(WhiteNoise::new(
        instrument.readings(lat, az_deg),
        sigma,
    )))
}

/// The readings of several sensors on one gimbal, each with its own
/// errors: one [`ErrorModel`] per sensor on streams of its own
/// ([`SENSOR_STREAMS`]), readings position-major (`i·S + j` is sensor `j`
/// at position `i`). The sensors' noises are independent of one another;
/// the gimbal's errors are shared: its systematic terms move every
/// sensor's direction alike, and its random indexing is one draw per
/// position that turns every sensor (the same streams in every model, and
/// one [`Kernel::Grouped`] part of the covariance).
#[derive(Debug, Clone)]
pub struct Sensors {
    models: Vec<ErrorModel>,
    mean: Vec<f64>,
    nominal: Vec<f64>,
    cov: Covariance,
    sens: Vec<Sensitivity>,
}

/// That `others` gives errors for every sensor of `instrument` beside the
/// primary.
fn errors_for_every_sensor(
    instrument: &Instrument,
    others: &[OtherErrors],
) -> Result<(), ModelError> {
    let s = instrument.sensors().len();
    if others.len() + 1 != s {
        return Err(ModelError::Scan(format!(
            "errors for {} sensors beside the primary, {} given",
            s - 1,
            others.len()
        )));
    }
    Ok(())
}

/// The study table of sensor `j` of several: `sensor` for the primary,
/// `sensors[j − 1]` for the `[[sensors]]` (the name every key, source and
/// message of a sensor's gives).
pub fn sensor_table(j: usize) -> String {
    if j == 0 {
        "sensor".into()
    } else {
        format!("sensors[{}]", j - 1)
    }
}

impl Sensors {
    /// The model of every sensor of `instrument`: the primary with the
    /// errors of `spec`, sensor `j ≥ 1` with those of `others[j − 1]`.
    pub fn new(
        instrument: &Instrument,
        lat: Latitude,
        az_deg: f64,
        spec: &ErrorSpec,
        others: &[OtherErrors],
    ) -> Result<Self, ModelError> {
        let s = instrument.sensors().len();
        errors_for_every_sensor(instrument, others)?;
        let models = (0..s)
            .map(|j| {
                let spec = match j {
                    0 => *spec,
                    _ => ErrorSpec {
                        noise_rad_s: others[j - 1].noise_rad_s,
                        sensor: &others[j - 1].errors,
                        ..*spec
                    },
                };
                ErrorModel::of_sensor(instrument, j, lat, az_deg, &spec)
                    .map_err(|e| ModelError::Scan(format!("{}: {e}", sensor_table(j))))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let n = instrument.n_readings();
        let weave = |f: &dyn Fn(&ErrorModel) -> &[f64]| -> Vec<f64> {
            (0..n).map(|r| f(&models[r % s])[r / s]).collect()
        };
        let (mean, nominal) = (weave(&|m| &m.mean), weave(&|m| &m.nominal));
        let mut parts = Vec::new();
        for (j, m) in models.iter().enumerate() {
            for p in m.cov.parts() {
                if p.name != INDEXING_PART {
                    parts.push(NoisePart {
                        name: format!("{}: {}", sensor_table(j), p.name).into(),
                        cov: Kernel::Interleaved {
                            of: s,
                            at: j,
                            kernel: Box::new(p.cov.clone()),
                        },
                    });
                }
            }
        }
        let index_noise = spec.scan.indexing_noise_arcsec * ARCSEC;
        if index_noise != 0.0 {
            parts.push(NoisePart {
                name: INDEXING_PART.into(),
                cov: Kernel::Grouped(s, weave(&|m| &m.d_index), index_noise * index_noise),
            });
        }
        // A gimbal term moves every sensor's readings; a sensor term its own.
        let mut sens = Vec::new();
        for (at, p) in Term::SYSTEMATIC.into_iter().enumerate() {
            let d = |j: usize| &models[j].sens()[at];
            match p.group() {
                Group::Scan => sens.push(Sensitivity {
                    key: d(0).key.clone(),
                    value: d(0).value,
                    d_readings: weave(&|m| &m.sens()[at].d_readings),
                }),
                Group::Sensor => {
                    for j in 0..s {
                        sens.push(Sensitivity {
                            key: format!("{}.{}", sensor_table(j), p.field()),
                            value: d(j).value,
                            d_readings: (0..n)
                                .map(|r| {
                                    if r % s == j {
                                        d(j).d_readings[r / s]
                                    } else {
                                        0.0
                                    }
                                })
                                .collect(),
                        });
                    }
                }
            }
        }
        Ok(Self {
            cov: Covariance::new(n, parts),
            models,
            mean,
            nominal,
            sens,
        })
    }
}

impl ReadingModel for Sensors {
    fn noise_free(&self) -> &[f64] {
        &self.mean
    }

    fn draw(&self, streams: &Streams, out: &mut [Vec<f64>]) {
        draw_by_blocks(self, streams, out);
    }

    fn blocks<'a>(
        &'a self,
        streams: &Streams,
        isa: Isa,
        n: usize,
        need: &[bool],
    ) -> Box<dyn Blocks + Send + 'a> {
        let s = self.models.len();
        let parts = self
            .models
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let own: Vec<bool> = need.iter().skip(j).step_by(s).copied().collect();
                // A sensor none of whose readings is needed draws nothing.
                own.iter().any(|&x| x).then(|| {
                    let buf = vec![[0.0; BLOCK]; own.len()];
                    (m.blocks(streams, isa, n, &own), buf)
                })
            })
            .collect();
        Box::new(SensorsBlocks {
            parts,
            need: need.to_vec(),
        })
    }

    fn covariance(&self) -> Covariance {
        self.cov.clone()
    }

    fn per_reading_refused(&self) -> Option<String> {
        self.models
            .iter()
            .find_map(ReadingModel::per_reading_refused)
    }

    fn gaussian_combinations(
        &self,
        rows: &[Vec<f64>],
    ) -> Result<crate::model::reading::Gaussian, &'static str> {
        if let Some(why) = self.models.iter().find_map(ErrorModel::not_gaussian) {
            return Err(why);
        }
        Ok(crate::model::reading::Gaussian::of(
            rows, &self.mean, &self.cov,
        ))
    }

    fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    fn sensitivities(&self) -> Vec<Sensitivity> {
        self.sens.clone()
    }
}

/// [`ReadingModel::draw`] from the model's own blocks (every reading, on
/// the instruction set this CPU runs: the same bits on any).
fn draw_by_blocks(m: &dyn ReadingModel, streams: &Streams, out: &mut [Vec<f64>]) {
    let n = out.first().map_or(0, Vec::len);
    let r = m.noise_free().len();
    let mut b = m.blocks(streams, crate::random::normal::detect(), n, &vec![true; r]);
    let mut buf = vec![[0.0; BLOCK]; r];
    for start in (0..n).step_by(BLOCK) {
        let len = BLOCK.min(n - start);
        b.next(&mut buf, len);
        for (col, o) in out.iter_mut().zip(&buf) {
            col[start..start + len].copy_from_slice(&o[..len]);
        }
    }
}

/// One sensor's blocks and the buffer they fill.
type SensorBlocks<'a> = (Box<dyn Blocks + Send + 'a>, Vec<[f64; BLOCK]>);

/// [`Sensors`]' readings block by block: each sensor's model's blocks,
/// woven position-major.
struct SensorsBlocks<'a> {
    /// Per sensor, its model's blocks and a block of its readings (none
    /// for a sensor whose readings are not needed).
    parts: Vec<Option<SensorBlocks<'a>>>,
    need: Vec<bool>,
}

impl Blocks for SensorsBlocks<'_> {
    fn next(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        let s = self.parts.len();
        for (j, part) in self.parts.iter_mut().enumerate() {
            let Some((blocks, buf)) = part else {
                continue;
            };
            blocks.next(buf, len);
            for (i, b) in buf.iter().enumerate() {
                let r = i * s + j;
                if self.need[r] {
                    out[r][..len].copy_from_slice(&b[..len]);
                }
            }
        }
    }
}

/// [`ErrorModel`]'s readings block by block: the per-run scale factor and
/// random indexing (exact, per trial), then the Gaussian part as the
/// Cholesky factor times normals, each reading's terms added in column
/// order, then quantisation; eight trials at a time in registers, compiled
/// for the instruction set the normals are drawn on (the same bits).
struct ErrorBlocks<'a> {
    model: &'a ErrorModel,
    isa: Isa,
    need: Vec<bool>,
    /// Per needed reading, its factor's non-zero entries `(column, value)`
    /// in column order.
    terms: Vec<Vec<(usize, f64)>>,
    /// The per-run scale factor's normals (stream [`EXTRA_STREAM`]).
    scale: Option<Stream>,
    /// Each position's random indexing normals (`EXTRA_STREAM + 1 + i`).
    indexing: Vec<Stream>,
    /// The factor's columns that are drawn (stream `j + 1`).
    columns: Vec<Option<Stream>>,
    kz: [f64; BLOCK],
    ez: Vec<[f64; BLOCK]>,
    z: Vec<[f64; BLOCK]>,
}

impl Blocks for ErrorBlocks<'_> {
    fn next(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        #[cfg(target_arch = "x86_64")]
        match self.isa.set() {
            // SAFETY: the token `isa` proves that the CPU runs the instruction set.
            InstructionSet::Avx512 => return unsafe { self.next_avx512(out, len) },
            // SAFETY: as above.
            InstructionSet::Avx2 => return unsafe { self.next_avx2(out, len) },
            InstructionSet::Baseline => {}
        }
        self.body(out, len)
    }
}

impl ErrorBlocks<'_> {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn next_avx2(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        self.body(out, len)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn next_avx512(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        self.body(out, len)
    }

    #[inline(always)]
    fn body(&mut self, out: &mut [[f64; BLOCK]], len: usize) {
        let me = self.model;
        let m = me.mean.len();
        if let Some(g) = &mut self.scale {
            g.fill(&mut self.kz[..len]);
        }
        for (g, e) in self.indexing.iter_mut().zip(&mut self.ez) {
            g.fill(&mut e[..len]);
        }
        for (g, z) in self.columns.iter_mut().zip(&mut self.z) {
            if let Some(g) = g {
                g.fill(&mut z[..len]);
            }
        }
        let indexing = me.index_noise != 0.0;
        if indexing {
            // The reading function per trial: its geometry is not linear in
            // the turns.
            let (mut eta, mut y) = (vec![0.0; m], vec![0.0; m]);
            for t in 0..len {
                for (e, z) in eta.iter_mut().zip(&self.ez) {
                    *e = me.index_noise * z[t];
                }
                let k_rel = if self.scale.is_some() {
                    me.sf_random * self.kz[t]
                } else {
                    0.0
                };
                me.geo.readings(&me.sys, k_rel, &eta, &mut y);
                for ((o, &v), &need) in out.iter_mut().zip(&y).zip(&self.need) {
                    if need {
                        o[t] = v;
                    }
                }
            }
        }
        const L: usize = 8;
        let scale = self.scale.is_some();
        for (r, o) in out.iter_mut().enumerate() {
            if !self.need[r] {
                continue;
            }
            let (mu, dk, q, sf) = (me.mean[r], me.dk[r], me.quantum[r], me.sf_random);
            let terms = &self.terms[r];
            // Eight trials at a time (the last ones past `len` are
            // discarded): the mean (or the reading function's value), the
            // per-run scale factor, the factor's columns in order,
            // quantisation.
            for b in (0..len.div_ceil(L) * L).step_by(L) {
                let o: &mut [f64; L] = (&mut o[b..b + L]).try_into().expect("eight");
                let mut a = [mu; L];
                if indexing {
                    a = *o;
                } else if scale {
                    let kz: &[f64; L] = self.kz[b..b + L].try_into().expect("eight");
                    for i in 0..L {
                        a[i] = mu + sf * kz[i] * dk;
                    }
                }
                for &(j, l) in terms {
                    let z: &[f64; L] = self.z[j][b..b + L].try_into().expect("eight");
                    for i in 0..L {
                        a[i] += l * z[i];
                    }
                }
                if q > 0.0 {
                    for x in &mut a {
                        *x = q * (*x / q).round();
                    }
                }
                *o = a;
            }
        }
    }
}

/// Lower Cholesky factor of a positive semi-definite matrix; a pivot that
/// is zero to rounding (a direction the noise does not reach, e.g. a
/// turn-on bias alone) gets a zero column. (Hand-written rather than
/// nalgebra's because of that semi-definite case, and because its sums,
/// each in index order, fix the factor's bits, which every reading drawn
/// from it inherits.)
///
/// # Formula
/// `l_jj = √(a_jj − Σ_{k<j} l_jk²)`, `l_ij = (a_ij − Σ_{k<j} l_ik·l_jk) / l_jj`
/// for `i > j`, each sum from `k = 0` up. The rows below a pivot are
/// reduced eight at a time, each with its own sum in that order: the same
/// bits as one row after another, without waiting on one chain of
/// additions (a ring of 1500 positions, 5.6·10⁸ of them per source, took
/// seconds).
pub fn cholesky_psd(a: &DMatrix<f64>) -> Vec<Vec<f64>> {
    /// Rows reduced together.
    const ROWS: usize = 8;
    let n = a.nrows();
    let mut l = vec![vec![0.0; n]; n];
    let scale = (0..n).map(|i| a[(i, i)]).fold(0.0, f64::max);
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).fold(0.0, |s, (p, q)| s + p * q);
    for j in 0..n {
        let d = a[(j, j)] - dot(&l[j][..j], &l[j][..j]);
        // A zero (or rounding-negative) pivot: the noise does not reach this direction.
        if d.is_nan() || d <= 1e-13 * scale {
            continue;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        let (done, below) = l.split_at_mut(j + 1);
        let lj = &done[j][..j];
        let mut i = j + 1;
        for rows in below.chunks_mut(ROWS) {
            if rows.len() == ROWS {
                let mut s = [0.0; ROWS];
                for (k, &y) in lj.iter().enumerate() {
                    for (sr, row) in s.iter_mut().zip(rows.iter()) {
                        *sr += row[k] * y;
                    }
                }
                for (r, (row, sr)) in rows.iter_mut().zip(s).enumerate() {
                    row[j] = (a[(i + r, j)] - sr) / ljj;
                }
            } else {
                for (r, row) in rows.iter_mut().enumerate() {
                    row[j] = (a[(i + r, j)] - dot(&row[..j], lj)) / ljj;
                }
            }
            i += rows.len();
        }
    }
    l
}

impl ReadingModel for ErrorModel {
    fn noise_free(&self) -> &[f64] {
        &self.mean
    }

    fn draw(&self, streams: &Streams, out: &mut [Vec<f64>]) {
        draw_by_blocks(self, streams, out);
    }

    fn blocks<'a>(
        &'a self,
        streams: &Streams,
        isa: Isa,
        _n: usize,
        need: &[bool],
    ) -> Box<dyn Blocks + Send + 'a> {
        let m = self.mean.len();
        // The engine asks for readings only where `per_reading_refused` is
        // `None` (checked before a cell runs).
        assert!(
            m <= MAX_DENSE_READINGS,
            "readings drawn one by one only up to MAX_DENSE_READINGS"
        );
        let chol = self
            .chol
            .get_or_init(|| cholesky_psd(&self.gaussian.dense()));
        // Column `j` of the factor is drawn (stream `j + 1`) if a needed
        // reading has a non-zero weight on it.
        let columns = (0..m)
            .map(|j| {
                (j..m)
                    .any(|r| need[r] && chol[r][j] != 0.0)
                    .then(|| streams.stream(isa, self.streams + j as u64 + 1))
            })
            .collect();
        let indexing = if self.index_noise != 0.0 {
            (0..m)
                .map(|i| streams.stream(isa, EXTRA_STREAM + 1 + i as u64))
                .collect()
        } else {
            Vec::new()
        };
        Box::new(ErrorBlocks {
            model: self,
            isa,
            need: need.to_vec(),
            terms: (0..m)
                .map(|r| {
                    (0..=r)
                        .filter(|&j| need[r] && chol[r][j] != 0.0)
                        .map(|j| (j, chol[r][j]))
                        .collect()
                })
                .collect(),
            scale: (self.sf_random != 0.0)
                .then(|| streams.stream(isa, self.streams + EXTRA_STREAM)),
            indexing,
            columns,
            kz: [0.0; BLOCK],
            ez: vec![[0.0; BLOCK]; if self.index_noise != 0.0 { m } else { 0 }],
            z: vec![[0.0; BLOCK]; m],
        })
    }

    fn covariance(&self) -> Covariance {
        self.cov.clone()
    }

    fn per_reading_refused(&self) -> Option<String> {
        (self.mean.len() > MAX_DENSE_READINGS).then(|| {
            format!(
                "{} readings: every reading is drawn from a dense factor of their covariance only up to {MAX_DENSE_READINGS}",
                self.mean.len()
            )
        })
    }

    /// Without quantisation and random indexing the readings are exactly
    /// Gaussian: the mean (every systematic term, the scale factor's
    /// asymmetry and non-linearity included, is in it), the Gaussian
    /// sources and the per-run scale factor, which enters affinely
    /// (`ε·dk`) as the model's blocks draw it; their covariance is the total.
    fn gaussian_combinations(
        &self,
        rows: &[Vec<f64>],
    ) -> Result<crate::model::reading::Gaussian, &'static str> {
        if let Some(why) = self.not_gaussian() {
            return Err(why);
        }
        Ok(crate::model::reading::Gaussian::of(
            rows, &self.mean, &self.cov,
        ))
    }

    fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    fn sensitivities(&self) -> Vec<Sensitivity> {
        self.sens().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::scan::Scan;
    use crate::model::sensor::Sensor;

    fn model(e: SensorErrors, g: ScanErrors, dwell: f64) -> ErrorModel {
        let ins = Instrument::single(Sensor::new(20.0, 1.3).unwrap(), Scan::paper());
        let sch = Schedule::uniform(6, dwell, 10.0).unwrap();
        ErrorModel::new(
            &ins,
            Latitude::from_deg(50.0).unwrap(),
            30.0,
            &ErrorSpec {
                noise_rad_s: 0.0,
                sensor: &e,
                scan: &g,
                schedule: &sch,
            },
        )
        .unwrap()
    }

    #[test]
    fn no_errors_give_the_instruments_readings_bit_for_bit() {
        let ins = Instrument::single(Sensor::new(20.0, 1.3).unwrap(), Scan::paper());
        let m = model(SensorErrors::default(), ScanErrors::default(), 60.0);
        assert_eq!(
            m.nominal(),
            ins.readings(Latitude::from_deg(50.0).unwrap(), 30.0)
        );
        assert_eq!(m.noise_free(), m.nominal());
    }

    /// The sensor errors of [`everything`].
    fn every_sensor_error() -> SensorErrors {
        SensorErrors {
            arw_deg_rt_h: 0.01,
            turn_on_bias_deg_h: 0.5,
            rrw_deg_h_rt_h: 0.01,
            bias_instability_deg_h: 0.05,
            correlation_time_s: 300.0,
            sf_asymmetry_ppm: 50.0,
            sf_random_ppm: 100.0,
            quantization_arcsec: 0.2,
            ..Default::default()
        }
    }

    /// [`everything`]'s instrument with its errors `e` and a second gyro
    /// beside it (along `y`, or along `x` too with `same_axis`), with
    /// errors `other`.
    fn two_gyros(
        index_noise: f64,
        e: SensorErrors,
        other: SensorErrors,
        same_axis: bool,
    ) -> Sensors {
        use crate::model::instrument::MountedSensor;
        let primary = Sensor::new(20.0, 1.3).unwrap();
        let second = MountedSensor::mounted(
            Sensor::new(-5.0, 0.8).unwrap(),
            if same_axis { 0.0 } else { 90.0 },
            0.0,
        )
        .unwrap();
        let ins =
            Instrument::new(vec![MountedSensor::primary(primary), second], Scan::paper()).unwrap();
        let sch = Schedule::uniform(6, 60.0, 10.0).unwrap();
        let g = ScanErrors {
            indexing_noise_arcsec: index_noise,
            ..Default::default()
        };
        let spec = ErrorSpec {
            noise_rad_s: 0.0,
            sensor: &e,
            scan: &g,
            schedule: &sch,
        };
        Sensors::new(
            &ins,
            Latitude::from_deg(50.0).unwrap(),
            30.0,
            &spec,
            &[OtherErrors {
                noise_rad_s: 0.0,
                errors: other,
            }],
        )
        .unwrap()
    }

    /// Several sensors: the primary's readings are the one-sensor model's
    /// bit for bit (its streams), the other's come from streams of its
    /// own, and the gimbal's random indexing turns both alike.
    #[test]
    fn several_sensors_share_the_gimbal_and_not_the_noise() {
        let streams = Streams {
            seed: 9,
            cell: 1,
            batch: 0,
        };
        let n = BLOCK + 17;
        for index_noise in [0.0, 3.0] {
            let one = everything(index_noise);
            let mut want = vec![vec![0.0; n]; 6];
            one.draw(&streams, &mut want);
            let m = two_gyros(
                index_noise,
                every_sensor_error(),
                every_sensor_error(),
                false,
            );
            let mut got = vec![vec![0.0; n]; 12];
            m.draw(&streams, &mut got);
            for i in 0..6 {
                assert_eq!(got[2 * i], want[i], "U{} of the primary", i + 1);
                assert_ne!(got[2 * i + 1], got[2 * i]);
            }
        }
        // Two identical gyros along one axis with angle random walk alone:
        // their own streams, so their noises are independent (the sample
        // correlation of n trials within 5/√n of zero).
        let arw = SensorErrors {
            arw_deg_rt_h: 0.05,
            ..Default::default()
        };
        let m = two_gyros(0.0, arw, arw, true);
        let mut got = vec![vec![0.0; n]; 12];
        m.draw(&streams, &mut got);
        for i in 0..6 {
            let (a, b) = (&got[2 * i], &got[2 * i + 1]);
            let (ma, mb) = (m.mean[2 * i], m.mean[2 * i + 1]);
            let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
            for (x, y) in a.iter().zip(b) {
                let (dx, dy) = ((x - ma) / 1.3, (y - mb) / 0.8);
                (sab, saa, sbb) = (sab + dx * dy, saa + dx * dx, sbb + dy * dy);
            }
            let rho = sab / (saa * sbb).sqrt();
            assert!(rho.abs() < 5.0 / (n as f64).sqrt(), "U{}: ρ = {rho}", i + 1);
        }
        // Indexing alone on two gyros along one axis with the same sensor:
        // identical readings, and a covariance between them equal to each
        // one's variance (the gimbal's one draw per position).
        let m = two_gyros(3.0, SensorErrors::default(), SensorErrors::default(), true);
        let mut got = vec![vec![0.0; n]; 12];
        m.draw(&streams, &mut got);
        let c = m.covariance();
        for i in 0..6 {
            let (a, b) = (2 * i, 2 * i + 1);
            let (ma, mb) = (m.mean[a], m.mean[b]);
            for (ua, ub) in got[a].iter().zip(&got[b]) {
                // The other gyro's own scale factor and offset: equal after
                // removing each one's mean and scaling by k.
                let da = (ua - ma) / 1.3;
                let db = (ub - mb) / 0.8;
                assert!((da - db).abs() <= 1e-6 * da.abs(), "U{}: {da} {db}", i + 1);
            }
            let dense = c.sub(&[a, b]);
            let k = 0.8 / 1.3;
            // Positions 5 and 6 point up and down: no turn moves them.
            assert_eq!(dense[(0, 1)] > 0.0, i < 4, "U{}", i + 1);
            assert!((dense[(0, 1)] * k - dense[(1, 1)]).abs() <= 1e-9 * dense[(1, 1)]);
            assert!((dense[(0, 0)] * k * k - dense[(1, 1)]).abs() <= 1e-9 * dense[(1, 1)]);
        }
    }

    /// The composite covariance is the sensors' own parts side by side, and
    /// every structured product equals the dense matrix's.
    #[test]
    fn several_sensors_covariance_is_block_by_sensor() {
        let m = two_gyros(3.0, every_sensor_error(), every_sensor_error(), false);
        let c = m.covariance();
        let dense = c.dense();
        let own = m.models[0].covariance().dense();
        for i in 0..6 {
            for j in 0..6 {
                let (a, b) = (2 * i, 2 * j);
                let want = own[(i, j)];
                assert!(
                    (dense[(a, b)] - want).abs() <= 1e-15 * want.abs(),
                    "{i} {j}"
                );
            }
        }
        let a: Vec<f64> = (0..12).map(|i| (i as f64 * 0.7).sin()).collect();
        let want = &dense * nalgebra::DVector::from_column_slice(&a);
        for (g, w) in c.apply(&a).iter().zip(want.iter()) {
            assert!((g - w).abs() < 1e-12 * want.amax());
        }
        // The gimbal's indexing correlates the sensors at one position only.
        let part = |name: &str| {
            c.parts()
                .iter()
                .find(|p| p.name == name)
                .unwrap_or_else(|| panic!("{name}"))
                .cov
                .clone()
        };
        let index = part(INDEXING_PART);
        assert!(index.entry(0, 1) != 0.0 && index.entry(0, 3) == 0.0);
        assert_eq!(part("sensors[0]: angle random walk").entry(0, 0), 0.0);
        assert!(part("sensors[0]: angle random walk").entry(1, 1) > 0.0);
        assert!(c.diagonal().is_none());
        // A systematic sensor term is per sensor, a gimbal term shared.
        let sens = m.sensitivities();
        let keys: Vec<&str> = sens.iter().map(|s| s.key.as_str()).collect();
        assert!(keys.contains(&"sensor.drift_deg_h_per_h"), "{keys:?}");
        assert!(keys.contains(&"sensors[0].drift_deg_h_per_h"), "{keys:?}");
        assert_eq!(keys.iter().filter(|k| k.contains("tilt_north")).count(), 1);
    }

    /// Every term at once: correlated Gaussian part, random scale factor,
    /// random indexing, quantisation.
    fn everything(index_noise: f64) -> ErrorModel {
        let e = every_sensor_error();
        let g = ScanErrors {
            indexing_noise_arcsec: index_noise,
            ..Default::default()
        };
        model(e, g, 60.0)
    }

    /// The one-pass sensitivities are each term's own dual-number pass
    /// bit for bit (up to the sign of a zero), with every gimbal error set.
    #[test]
    fn sensitivities_in_one_pass_are_each_terms_own() {
        let g = ScanErrors {
            indexing_error_arcsec: 20.0,
            tilt_north_arcsec: 10.0,
            tilt_east_arcsec: -5.0,
            vertical_up_error_arcsec: 7.0,
            vertical_down_error_arcsec: -3.0,
            ..Default::default()
        };
        let m = model(every_sensor_error(), g, 60.0);
        let zero = Sys::from_fn(|_| 0.0);
        for (i, p) in Term::SYSTEMATIC.into_iter().enumerate() {
            let want: Vec<f64> = m
                .geo
                .jacobian(&zero, |s, _, _| s[p].eps = 1.0)
                .into_iter()
                .map(|d| d * p.si())
                .collect();
            for (r, (a, b)) in m.sens()[i].d_readings.iter().zip(&want).enumerate() {
                assert!(a == b, "{p:?} U{}: {a} vs {b}", r + 1);
            }
        }
    }

    /// Blocks give the bits of the whole batch, for any set of needed
    /// readings and instruction set, with and without random indexing.
    #[test]
    fn blocks_give_the_bits_of_draw() {
        let streams = Streams {
            seed: 5,
            cell: 2,
            batch: 1,
        };
        let n = 3 * BLOCK + 40;
        for index_noise in [0.0, 3.0] {
            let m = everything(index_noise);
            let mut whole = vec![vec![0.0; n]; 6];
            m.draw(&streams, &mut whole);
            for need in [[true; 6], [true, false, true, true, true, false]] {
                for &isa in Isa::available() {
                    let mut b = m.blocks(&streams, isa, n, &need);
                    let mut buf = vec![[f64::NAN; BLOCK]; 6];
                    for start in (0..n).step_by(BLOCK) {
                        let len = BLOCK.min(n - start);
                        b.next(&mut buf, len);
                        for r in (0..6).filter(|&r| need[r]) {
                            let want = &whole[r][start..start + len];
                            assert!(
                                buf[r][..len]
                                    .iter()
                                    .zip(want)
                                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                                "{isa:?} reading {r}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The readings are affine in the random scale factor: the mean plus
    /// `ε_k` times the dual-number derivative is the reading function at
    /// `ε_k` to rounding.
    #[test]
    fn readings_are_affine_in_the_random_scale_factor() {
        let m = everything(0.0);
        let eta = [0.0; 6];
        for k_rel in [-3e-4, -1e-4, 2.5e-5, 4e-4] {
            let want = m.geo.readings_f64(&m.sys, k_rel, &eta);
            for (i, &want) in want.iter().enumerate() {
                let got = m.mean[i] + k_rel * m.dk[i];
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                    "{k_rel} U{}: {got} {want}",
                    i + 1,
                );
            }
        }
    }

    #[test]
    fn schedule_windows_follow_the_order() {
        let s = Schedule::new(vec![10.0, 20.0, 30.0], 5.0, vec![2, 0, 1]).unwrap();
        let w = s.windows();
        assert_eq!(
            (w[2].start_s, w[0].start_s, w[1].start_s),
            (0.0, 35.0, 50.0)
        );
        assert_eq!(s.duration_s(), 70.0);
        assert!(Schedule::new(vec![1.0, 1.0], 0.0, vec![0, 0]).is_err());
        assert!(Schedule::new(vec![1.0, 0.0], 0.0, vec![0, 1]).is_err());
    }

    /// The factor as it was first written, one row after another: the
    /// reference [`cholesky_psd`] must equal to the bit.
    fn cholesky_one_row_at_a_time(a: &DMatrix<f64>) -> Vec<Vec<f64>> {
        let n = a.nrows();
        let mut l = vec![vec![0.0; n]; n];
        let scale = (0..n).map(|i| a[(i, i)]).fold(0.0, f64::max);
        for j in 0..n {
            let d = a[(j, j)] - l[j][..j].iter().map(|x| x * x).fold(0.0, |s, x| s + x);
            if d.is_nan() || d <= 1e-13 * scale {
                continue;
            }
            let ljj = d.sqrt();
            l[j][j] = ljj;
            let lj = l[j].clone();
            for i in j + 1..n {
                let dot = l[i][..j]
                    .iter()
                    .zip(&lj[..j])
                    .map(|(x, y)| x * y)
                    .fold(0.0, |s, x| s + x);
                l[i][j] = (a[(i, j)] - dot) / ljj;
            }
        }
        l
    }

    #[test]
    fn cholesky_is_bit_for_bit_the_row_by_row_factor() {
        // Covariances of the kinds the models build: random walks,
        // Gauss–Markov, white noise and a rank-one turn-on bias, summed, at
        // sizes around the eight rows reduced together, and semi-definite.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in [1, 2, 7, 8, 9, 15, 16, 17, 40, 101] {
            let w: Vec<f64> = (0..n).map(|_| 1.0 + next()).collect();
            let t: Vec<f64> = w
                .iter()
                .scan(0.0, |acc, d| {
                    *acc += d;
                    Some(*acc)
                })
                .collect();
            let tau = 5.0 + 20.0 * next();
            let rw = DMatrix::from_fn(n, n, |i, j| t[i].min(t[j]));
            let gm = DMatrix::from_fn(n, n, |i, j| (-(t[i] - t[j]).abs() / tau).exp());
            let white = DMatrix::from_fn(n, n, |i, j| if i == j { w[i] } else { 0.0 });
            let bias = DMatrix::from_element(n, n, 0.3);
            for a in [
                &rw + &gm + &white + &bias,
                rw.clone(),
                bias.clone(),
                &gm * 1e-3,
            ] {
                let (fast, slow) = (cholesky_psd(&a), cholesky_one_row_at_a_time(&a));
                for (p, q) in fast.iter().flatten().zip(slow.iter().flatten()) {
                    assert_eq!(p.to_bits(), q.to_bits(), "n = {n}");
                }
            }
        }
    }

    #[test]
    fn cholesky_handles_rank_one() {
        let a = DMatrix::from_element(3, 3, 4.0);
        let l = cholesky_psd(&a);
        assert_eq!(l[0], vec![2.0, 0.0, 0.0]);
        assert_eq!((l[1][0], l[1][1], l[2][0], l[2][2]), (2.0, 0.0, 2.0, 0.0));
    }

    /// A carousel of 40 samples of 4 s sweeping 27° each (three turns), for
    /// the sweep's terms.
    fn carousel_model() -> (ErrorModel, Instrument) {
        let ins = Instrument::single(
            Sensor::new(20.0, 1.3).unwrap(),
            Scan::carousel(40, 27.0).unwrap(),
        );
        let sch = Schedule::uniform(40, 4.0, 0.0).unwrap();
        let m = ErrorModel::new(
            &ins,
            Latitude::from_deg(50.0).unwrap(),
            30.0,
            &ErrorSpec {
                noise_rad_s: 0.0,
                sensor: &SensorErrors::default(),
                scan: &ScanErrors::default(),
                schedule: &sch,
            },
        )
        .unwrap();
        (m, ins)
    }

    #[test]
    fn carousel_readings_are_the_instruments() {
        // The error model's sinc attenuation is the instrument's (the two
        // multiply in another order: equal to rounding, not bit for bit),
        // and both are the mean of the rate over each sample's sweep, here
        // by a 2001-point Simpson rule.
        let (m, ins) = carousel_model();
        let lat = Latitude::from_deg(50.0).unwrap();
        let u = ins.readings(lat, 30.0);
        let omega = earth_rate_neu(lat);
        for (j, (&a, &b)) in m.nominal().iter().zip(&u).enumerate() {
            assert!(
                (a - b).abs() <= 1e-15 * EARTH_RATE_RAD_S,
                "sample {j}: {a} vs {b}"
            );
            let (lo, n) = (27.0 * j as f64, 2000);
            let rate = |th: f64| {
                let (s, c) = sin_cos_deg(30.0 + th);
                omega[0] * c + omega[1] * s
            };
            let h = 27.0 / n as f64;
            let simpson: f64 = (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * rate(lo + i as f64 * h)
                })
                .sum::<f64>()
                * h
                / 3.0
                / 27.0;
            let want = 20.0 * DEG_PER_H + 1.3 * simpson;
            assert!(
                (a - want).abs() <= 1e-12 * EARTH_RATE_RAD_S,
                "sample {j}: {a} vs {want}"
            );
        }
    }

    #[test]
    fn sensitivities_are_the_exact_derivatives() {
        // Central differences of the f64 readings against the dual numbers,
        // on the paper's scan and on a carousel (the gear-ratio error then
        // also stretches each sample's sweep).
        let m = model(SensorErrors::default(), ScanErrors::default(), 60.0);
        check_sensitivities(&m, 6);
        check_sensitivities(&carousel_model().0, 40);
    }

    fn check_sensitivities(m: &ErrorModel, n: usize) {
        let sens = m.sensitivities();
        assert_eq!(sens.len(), Term::SYSTEMATIC.len());
        for (p, s) in Term::SYSTEMATIC.into_iter().zip(&sens) {
            assert_eq!(s.key, p.key());
            let h = 10.0; // user units: the readings move by ~1e-10 relative, far above rounding
            let at = |x: f64| {
                let sys = Sys::from_fn(|q| if q == p { x * p.si() } else { 0.0 });
                m.geo.readings_f64(&sys, 0.0, &vec![0.0; n])
            };
            let (p, q) = (at(h), at(-h));
            for i in 0..n {
                let fd = (p[i] - q[i]) / (2.0 * h);
                let tol = 1e-6 * s.d_readings[i].abs() + 1e-20;
                assert!(
                    (fd - s.d_readings[i]).abs() < tol,
                    "{} U{}: {fd} {}",
                    s.key,
                    i + 1,
                    s.d_readings[i]
                );
            }
        }
    }
}
