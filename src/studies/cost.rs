//! What a run will take, measured on this machine before it runs: what
//! `--dry-run` prints. A run's time is its cells' set-up (building the
//! model, first-order theory) plus its trials at the kernel's rate; both
//! are timed on one representative cell after a warm-up, so that the
//! pool's start, the first touch of the kernel's tables and the first
//! cell's lazy set-up are not taken for the rate (they made the estimate
//! 2–19 times too high when a short probe included them).

use std::time::Instant;

use crate::engine::{Cell, Control, KernelChoice, RunError};
use crate::random::BATCH;

/// The shortest a timed probe runs, s: long enough that the clock and a
/// batch's imbalance across the threads are small beside it.
pub const PROBE_S: f64 = 0.2;
/// The most trials a probe runs.
pub const PROBE_MAX_TRIALS: u64 = 1 << 24;

/// A cell's cost on this machine's pool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// Trials per second, all threads on this cell.
    pub rate: f64,
    /// Seconds a run of the cell takes besides its trials (its kernel's
    /// set-up, the batches' merge).
    pub overhead_s: f64,
    /// Trials the rate was measured on.
    pub trials: u64,
}

impl Probe {
    /// Seconds for `runs` runs of `trials` trials each.
    pub fn seconds(&self, runs: u64, trials: u64) -> f64 {
        runs as f64 * self.overhead_s + (runs * trials) as f64 / self.rate
    }
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t0 = Instant::now();
    let out = f();
    (out, t0.elapsed().as_secs_f64())
}

/// Times `cell`: two one-trial runs (a warm-up, then the overhead), then
/// runs of growing size until one takes [`PROBE_S`], or has `budget`
/// trials (what the run itself will do on cells like this one: a probe
/// longer than the run would be no estimate), or [`PROBE_MAX_TRIALS`];
/// the rate is that size's trials over the median time of three runs of
/// it, less the overhead.
pub fn probe(cell: &Cell, seed: u64, budget: u64, ctl: &Control) -> Result<Probe, RunError> {
    let threads = rayon::current_num_threads().max(1) as u64;
    let run = |n: u64| cell.run(seed, n, KernelChoice::Auto, ctl).map(|_| ());
    run(1)?;
    let (r, overhead_s) = timed(|| run(1));
    r?;
    let cap = budget.clamp(1, PROBE_MAX_TRIALS);
    let mut n = (2 * BATCH * threads).min(cap);
    loop {
        let (r, dt) = timed(|| run(n));
        r?;
        if dt >= PROBE_S || n >= cap {
            // Two more runs of that size, and their median: a moment of
            // load from elsewhere does not make the estimate.
            let mut dts = vec![dt];
            for _ in 0..2 {
                let (r, dt) = timed(|| run(n));
                r?;
                dts.push(dt);
            }
            dts.sort_by(f64::total_cmp);
            let dt = dts[1];
            let work = (dt - overhead_s).max(dt / 2.0).max(1e-9);
            return Ok(Probe {
                rate: n as f64 / work,
                overhead_s,
                trials: n,
            });
        }
        let grow = (1.5 * PROBE_S / dt.max(1e-6)).clamp(2.0, 64.0);
        n = ((n as f64 * grow) as u64)
            .div_ceil(BATCH)
            .saturating_mul(BATCH)
            .min(cap);
    }
}

/// The median of the times of `n` calls of `f` (after one untimed call),
/// s: what one call costs once its lazy set-up is done.
pub fn median_time<E>(n: usize, mut f: impl FnMut() -> Result<(), E>) -> Result<f64, E> {
    f()?;
    let mut t = Vec::with_capacity(n);
    for _ in 0..n.max(1) {
        let (r, dt) = timed(&mut f);
        r?;
        t.push(dt);
    }
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2])
}

/// What a part of a run will take: its seconds and what they are for.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The part, e.g. `Fig. 2 602 cells x 1000000 trials`.
    pub what: String,
    /// Seconds.
    pub seconds: f64,
}

/// The sum of `parts`, s.
pub fn total(parts: &[Estimate]) -> f64 {
    parts.iter().map(|p| p.seconds).sum()
}
