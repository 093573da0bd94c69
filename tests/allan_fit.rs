//! The IEEE noise fit on records made the way a real sensor makes them
//! (tests/common/records.rs: filtered white noise, flicker by spectral
//! synthesis, rate random walk, a quantised output — not the simulator's
//! own model), and the round trip record → fit → sensor terms → the
//! simulator's sample-level record.

use crate::common;

use common::records::{Sensor, record};
use gyrolat::engine::Control;
use gyrolat::model::earth::DEG_PER_H;
use gyrolat::model::imperfections::sampled;
use gyrolat::model::imperfections::{BiasProcess, DEG_H_PER_RT_H, DEG_PER_RT_H, Term};
use gyrolat::num::allan::{FitOptions, Noise};
use gyrolat::studies::allan::{AllanReport, AllanRequest, RecordKind, analyse, curve_of};

/// An industrial MEMS gyro (ADIS16405 class) at 100 Hz: ARW 2 °/√h with a
/// 10 Hz bandwidth, flicker B = 20 °/h, RRW 40 °/h/√h, an output counting
/// 0.01° quanta.
fn mems() -> Sensor {
    Sensor {
        rate_hz: 100.0,
        arw: 2.0 * DEG_PER_RT_H,
        cutoff_hz: 10.0,
        flicker: 20.0 * DEG_PER_H,
        rrw: 40.0 * DEG_H_PER_RT_H,
        quantum: 0.01f64.to_radians(),
    }
}

fn analysed(y: Vec<f64>, rate_hz: f64, bootstrap: usize, opts: FitOptions) -> AllanReport {
    let req = AllanRequest::new(y, rate_hz, RecordKind::RateRadS, bootstrap, 7, opts).unwrap();
    analyse(&req, &Control::default()).unwrap()
}

/// The largest |ratio − 1| of two Allan deviations over `[lo, hi]`.
fn worst(tau: &[f64], a: &[f64], b: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    tau.iter()
        .zip(a.iter().zip(b))
        .filter(|(t, _)| **t >= lo && **t <= hi)
        .map(|(t, (x, y))| ((x / y - 1.0).abs(), *t))
        .fold((0.0, 0.0), |m, v| if v.0 > m.0 { v } else { m })
}

/// Done-when of the honest-sensor issue: on a 2²¹-sample (5.8 h) record
/// the fitted curve is within 25 % of the measured Allan deviation from
/// τ = 0.1 s to T/10 (the sensor's filter rules below), and the sensor
/// terms the fit determines, simulated sample by sample by the crate, give
/// back the record's Allan deviation within 25 % there too.
#[test]
fn an_industrial_mems_record_is_fitted_and_round_trips_within_25_percent() {
    let s = mems();
    let n = 1 << 21;
    let t = n as f64 / s.rate_hz;
    let y = record(&s, n, 11);
    let r = analysed(y.clone(), s.rate_hz, 8, FitOptions::default());
    let fit = r.fit.as_ref().expect("a fit");
    let tau: Vec<f64> = r.curve.iter().map(|q| q.tau_s).collect();
    let meas: Vec<f64> = r.curve.iter().map(|q| q.adev).collect();
    let fitted: Vec<f64> = r.curve.iter().map(|q| q.fit_adev.unwrap()).collect();
    let (w, at) = worst(&tau, &fitted, &meas, 0.1, t / 10.0);
    assert!(
        w < 0.25,
        "fit {w:.3} off at τ = {at} s; {:?}",
        fit.coefficients
    );
    // What the record determines: ARW, the flicker floor, the rate random walk.
    let terms = r.sensor_terms();
    let keys: Vec<Term> = terms.iter().map(|t| t.0).collect();
    for want in [Term::Arw, Term::Flicker, Term::Rrw] {
        assert!(keys.contains(&want), "{want:?} not determined: {terms:?}");
    }
    for c in &fit.coefficients {
        eprintln!(
            "{:?} {:.4e} ± {:?} det {} dom {}",
            c.noise, c.value, c.std, c.determined, c.dominates
        );
    }
    // The round trip: the simulator's own Allan deviation for these terms
    // (exact) is the record's within 25 %, and a record it simulates sample
    // by sample lies within that curve's 99.9 % interval at every τ
    // (two records' estimates at T/10 scatter by ~25 % each: comparing
    // two realisations point by point would test the scatter, not the model).
    let p = BiasProcess::new(&r.sensor_errors());
    let exact: Vec<f64> = tau.iter().map(|&x| p.avar(x).sqrt()).collect();
    let (w, at) = worst(&tau, &exact, &meas, 0.1, t / 10.0);
    assert!(w < 0.25, "round trip {w:.3} off at τ = {at} s");
    let sim = sampled::record(p.clone(), s.rate_hz, n, 5, 0);
    for q in curve_of(&sim, s.rate_hz)
        .iter()
        .filter(|q| q.tau_s <= t / 10.0)
    {
        let model = r.sensor_errors();
        let noise = gyrolat::studies::allan::model_of(&model).ruling(q.tau_s);
        let nu = gyrolat::num::allan::edf(n as u64, q.m, noise);
        let (lo, hi) = gyrolat::num::allan::interval(q.avar.sqrt(), nu, 0.999);
        let e = p.avar(q.tau_s).sqrt();
        assert!(
            lo <= e && e <= hi,
            "τ = {}: simulated {} [{lo}, {hi}] vs its model {e}",
            q.tau_s,
            q.avar.sqrt()
        );
    }
    // Above the sensor's bandwidth (--tau-min 0.1) the model describes the
    // record: each coefficient within 3σ of its truth.
    let r = analysed(
        y,
        s.rate_hz,
        8,
        FitOptions {
            tau_min_s: Some(0.1),
            ..FitOptions::default()
        },
    );
    let fit = r.fit.as_ref().unwrap();
    for (noise, truth) in [
        (Noise::AngleRandomWalk, s.arw),
        (Noise::BiasInstability, s.flicker),
        (Noise::RateRandomWalk, s.rrw),
    ] {
        let c = fit.get(noise).unwrap();
        let sd = c.std.unwrap();
        assert!(c.determined, "{noise:?}");
        assert!(
            (c.value - truth).abs() < 3.0 * sd,
            "{noise:?}: {} ± {sd} vs {truth}",
            c.value
        );
    }
}

/// The reported σ is honest: over 40 records (65 536 samples each, 11
/// minutes at 100 Hz, fitted above the sensor's bandwidth, 20 bootstrap
/// records each) the 95 % interval `value ± 1.96σ` holds the truth of the
/// angle random walk and of the flicker coefficient in at least 32 of 40
/// (at a true coverage of 95 % fewer than 32 has probability 0.05 %), and
/// misses it at least once in the 80 (a σ far too wide would never miss;
/// at a true 95 % all 80 hold with probability 1.7 %).
#[test]
fn the_reported_sigma_covers_the_truth() {
    let s = Sensor { rrw: 0.0, ..mems() };
    let n = 1 << 16;
    let mut covered = [0usize; 2];
    let mut z = [Vec::new(), Vec::new()];
    for seed in 0..40 {
        let r = analysed(
            record(&s, n, 1000 + seed),
            s.rate_hz,
            20,
            FitOptions {
                tau_min_s: Some(0.1),
                ..FitOptions::default()
            },
        );
        let fit = r.fit.as_ref().unwrap();
        for (k, (noise, truth)) in [
            (Noise::AngleRandomWalk, s.arw),
            (Noise::BiasInstability, s.flicker),
        ]
        .into_iter()
        .enumerate()
        {
            let c = fit.get(noise).unwrap();
            let sd = c.std.unwrap();
            z[k].push((c.value - truth) / sd);
            if (c.value - truth).abs() <= 1.96 * sd {
                covered[k] += 1;
            }
        }
    }
    eprintln!("covered {covered:?}; z {z:?}");
    assert!(covered.iter().all(|&c| c >= 32), "{covered:?}");
    assert!(covered.iter().sum::<usize>() < 80, "{covered:?}");
}

/// A 200 s record cannot see a rate random walk or a drift: the sensor
/// terms it determines have neither, whatever the fit puts there.
#[test]
fn a_short_record_writes_no_drift_or_rate_random_walk() {
    let s = mems();
    let n = 20_000;
    // Add a drift of 0.02 °/h per hour to the record.
    let y: Vec<f64> = record(&s, 1 << 15, 3)[..n]
        .iter()
        .enumerate()
        .map(|(k, v)| v + 0.02 * DEG_PER_H / 3600.0 * k as f64 / s.rate_hz)
        .collect();
    let r = analysed(y, s.rate_hz, 20, FitOptions::default());
    let keys: Vec<Term> = r.sensor_terms().iter().map(|t| t.0).collect();
    assert!(
        !keys.contains(&Term::Drift) && !keys.contains(&Term::Rrw),
        "{keys:?}"
    );
    assert!(keys.contains(&Term::Arw), "{keys:?}");
}
