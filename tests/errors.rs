//! Realistic sensor and scan errors: the paper's case is unchanged, each
//! error has the first-order effect derived for it (closed forms in
//! `docs/errors.md`), the readings have the model's covariance, the
//! sample-level mode agrees with the per-reading model and its Allan
//! deviation recovers the configured coefficients.

use crate::common;

use std::sync::Arc;

use common::fixtures::{
    K, paper_instrument, sensor, sensor_with_k, spec_paper_cell, white_paper_cell,
};
use gyrolat::engine::{Cell, Control, KernelChoice, Streams, WhiteNoise};
use gyrolat::estimators::EstimatorId::{self, *};
use gyrolat::io::study_file::StudyFile;
use gyrolat::model::earth::{ARCSEC, DEG_PER_H, EARTH_RATE_RAD_S as U, Latitude};
use gyrolat::model::imperfections::{
    DEG_H_PER_H, DEG_PER_RT_H, ErrorModel, ErrorSpec, ScanErrors, Schedule, SensorErrors,
};
use gyrolat::propagation;
use gyrolat::studies::dwell::{DwellRequest, run as dwell};
use gyrolat::studies::samples;

const DWELL: f64 = 60.0;
const TRANSITION: f64 = 10.0;

/// ARW that gives σ_U/(kU) = `ratio` per reading at the default dwell
/// (ARW is input-referred: the reading's σ is k·N/√T).
fn arw_for(ratio: f64) -> f64 {
    ratio * U * DWELL.sqrt() / DEG_PER_RT_H
}

fn cell_with(
    index: u64,
    lat: f64,
    az: f64,
    e: &SensorErrors,
    g: &ScanErrors,
    ids: &[EstimatorId],
) -> Cell {
    let sch = Schedule::uniform(6, DWELL, TRANSITION).unwrap();
    let spec = ErrorSpec {
        noise_rad_s: 0.0,
        sensor: e,
        scan: g,
        schedule: &sch,
    };
    spec_paper_cell(index, sensor(), lat, az, &spec, ids)
}

#[test]
fn white_noise_only_is_the_papers_case_bit_for_bit() {
    let l = Latitude::from_deg(40.0).unwrap();
    let ins = paper_instrument(sensor());
    let ids = [Eq7, Eq9, Eq2, LsqAz];
    let sigma = 1e-3 * K * U;
    let paper = white_paper_cell(3, 40.0, 25.0, 1e-3, &ids);
    // A study with no error keys builds exactly the white-noise cell.
    let text = format!(
        "estimators = [\"eq7\", \"eq9\", \"eq2\", \"lsq_az\"]\n[grid]\nlat_deg = 40\naz_deg = 25\n[sensor]\nbias_deg_h = 50\nscale_factor = 1.3\nnoise_deg_h = {}\n",
        sigma / DEG_PER_H
    );
    let study = StudyFile::parse(&text, "t").unwrap().study(true).unwrap();
    let from_study = gyrolat::studies::sweep::cell(&study, 0).unwrap();
    assert_eq!(from_study.sigma().unwrap(), paper.sigma().unwrap());
    let run = |c: &Cell, e| c.run(7, 20_000, e, &Control::default()).unwrap();
    assert_eq!(
        run(&paper, KernelChoice::Auto).estimators,
        run(&from_study.with_index(3), KernelChoice::Auto).estimators
    );
    // Angle random walk alone is white noise of σ = N/√T, and the full
    // error model with it alone draws the same bits as the white-noise model.
    let arw = SensorErrors {
        arw_deg_rt_h: arw_for(1e-3),
        ..Default::default()
    };
    let c = cell_with(3, 40.0, 25.0, &arw, &ScanErrors::default(), &ids);
    let s = c.sigma().expect("ARW alone is white");
    assert!((s[0] / sigma - 1.0).abs() < 1e-14, "{} {sigma}", s[0]);
    let sch = Schedule::uniform(6, DWELL, TRANSITION).unwrap();
    let full = ErrorModel::new(
        &ins,
        l,
        25.0,
        &ErrorSpec {
            noise_rad_s: 0.0,
            sensor: &arw,
            scan: &ScanErrors::default(),
            schedule: &sch,
        },
    )
    .unwrap();
    let cal = gyrolat::model::sensor::Calibration::perfect(&sensor(), l, 25.0);
    let general = Cell::new(3, &ins, l, 25.0, Arc::new(full), cal, &ids).unwrap();
    let white = WhiteNoise::new(ins.readings(l, 25.0), s.to_vec());
    let white = Cell::new(3, &ins, l, 25.0, Arc::new(white), cal, &ids).unwrap();
    assert_eq!(
        run(&general, KernelChoice::General).estimators,
        run(&white, KernelChoice::General).estimators
    );
}

/// The closed forms of `docs/errors.md` for the paper's order 1, 2, …, 6,
/// equal dwell T and transition τ (P = T + τ), k > 0; radians per unit of
/// the study key. The datasheet errors are input-referred, so k cancels.
fn closed_form(key: &str, id: EstimatorId, lat: f64, az: f64) -> Option<f64> {
    let (sp, cp) = lat.to_radians().sin_cos();
    let (sa, ca) = az.to_radians().sin_cos();
    let p = DWELL + TRANSITION;
    let d = sa.abs() - ca.abs();
    Some(match (key, id) {
        ("sensor.drift_deg_h_per_h", Eq7) => p * (2.0 * ca + sa) / (U * cp) * DEG_H_PER_H,
        ("sensor.drift_deg_h_per_h", Eq9) => {
            p * (3.0 * cp - sp * (2.0 * sa - ca)) / U * DEG_H_PER_H
        }
        ("sensor.g_sensitivity_deg_h_g", Eq7) => 0.0,
        ("sensor.g_sensitivity_deg_h_g", Eq9) => cp / U * DEG_PER_H,
        ("sensor.sf_asymmetry_ppm", Eq7) => 0.5 * ca * d * 1e-6,
        ("sensor.sf_asymmetry_ppm", Eq9) => {
            0.5 * cp * (sp.abs() - cp * ca.abs() - sp * sa * d) * 1e-6
        }
        ("sensor.sf_nonlinearity_ppm", Eq7) => cp * sa * ca * d * 1e-6,
        ("scan.indexing_error_arcsec", Eq9) => {
            -(cp * cp * sa + sp * cp * (2.0 * sa * ca - sa * sa)) * ARCSEC
        }
        ("scan.tilt_north_arcsec", Eq7) => 0.0,
        ("scan.tilt_north_arcsec", Eq9) => ARCSEC,
        ("scan.tilt_east_arcsec", Eq7) => sp / cp * ARCSEC,
        ("scan.tilt_east_arcsec", Eq9) => 0.0,
        ("scan.indexing_error_arcsec", Eq7) => (1.0 + 2.0 * ca * ca - sa * ca) * ARCSEC,
        ("scan.vertical_up_error_arcsec", Eq7) => 0.0,
        ("scan.vertical_up_error_arcsec", Eq9) => -cp * cp * ca * ARCSEC,
        ("scan.vertical_down_error_arcsec", Eq7 | Eq9) => 0.0,
        _ => return None,
    })
}

#[test]
fn each_systematic_error_has_its_first_order_effect() {
    let ids = [Eq5, Eq7, Eq9, SixLat, Eq2, Eq4];
    let trials = 100_000;
    let mut checked_closed = 0;
    for (loc, (lat, az)) in [(50.0, 30.0), (-35.0, 200.0)].into_iter().enumerate() {
        for (p, (key, value)) in [
            ("sensor.drift_deg_h_per_h", 0.02),
            ("sensor.sf_asymmetry_ppm", 500.0),
            ("sensor.sf_nonlinearity_ppm", 500.0),
            ("sensor.g_sensitivity_deg_h_g", 0.1),
            ("scan.indexing_error_arcsec", 20.0),
            ("scan.tilt_north_arcsec", 20.0),
            ("scan.tilt_east_arcsec", 20.0),
            ("scan.vertical_up_error_arcsec", 20.0),
            ("scan.vertical_down_error_arcsec", 20.0),
        ]
        .into_iter()
        .enumerate()
        {
            let mut e = SensorErrors {
                arw_deg_rt_h: arw_for(1e-4),
                ..Default::default()
            };
            let mut g = ScanErrors::default();
            match key {
                "sensor.drift_deg_h_per_h" => e.drift_deg_h_per_h = value,
                "sensor.sf_asymmetry_ppm" => e.sf_asymmetry_ppm = value,
                "sensor.sf_nonlinearity_ppm" => e.sf_nonlinearity_ppm = value,
                "sensor.g_sensitivity_deg_h_g" => e.g_sensitivity_deg_h_g = value,
                "scan.indexing_error_arcsec" => g.indexing_error_arcsec = value,
                "scan.tilt_north_arcsec" => g.tilt_north_arcsec = value,
                "scan.tilt_east_arcsec" => g.tilt_east_arcsec = value,
                "scan.vertical_up_error_arcsec" => g.vertical_up_error_arcsec = value,
                _ => g.vertical_down_error_arcsec = value,
            }
            let c = cell_with((loc * 10 + p) as u64, lat, az, &e, &g, &ids);
            let r = c
                .run(11, trials, KernelChoice::Auto, &Control::default())
                .unwrap();
            let nf = c.noise_free_errors();
            // Without the error (eq2 cannot tell A from −A: its error at 200° is structural).
            let plain = cell_with(
                0,
                lat,
                az,
                &SensorErrors {
                    arw_deg_rt_h: e.arw_deg_rt_h,
                    ..Default::default()
                },
                &ScanErrors::default(),
                &ids,
            );
            let nf0 = plain.noise_free_errors();
            for (j, st) in r.estimators.iter().enumerate() {
                let sens = c.sensitivities(j).unwrap();
                let (k, v, per_unit, lin) = sens.iter().find(|s| s.0 == key).cloned().unwrap();
                assert_eq!((k.as_str(), v), (key, value));
                // Every other sensitivity is multiplied by a zero value.
                assert!(sens.iter().all(|s| s.0 == key || s.3 == 0.0));
                if let Some(cf) = closed_form(key, st.id, lat, az) {
                    let tol = 1e-9 * cf.abs() + 1e-15;
                    assert!(
                        (per_unit - cf).abs() < tol,
                        "{key} {}: {per_unit} vs closed form {cf}",
                        st.id
                    );
                    checked_closed += 1;
                }
                let exact = nf[j].unwrap();
                let change = exact - nf0[j].unwrap();
                let m = st.moments;
                let se = m.mean_se().unwrap();
                let what = format!("{key} = {value} at ({lat}, {az}), {}", st.id);
                // First order holds at these magnitudes (second-order terms of a
                // 20″ angle are ~(1e-4 rad)² = 1e-8 rad, hence the absolute slack) ...
                assert!(
                    (change - lin).abs() <= 2e-2 * lin.abs() + 1e-7,
                    "{what}: exact {change} vs first order {lin}"
                );
                // ... and Monte Carlo shows the effect, and only it.
                assert!(
                    (m.mean - exact).abs() < 5.0 * se,
                    "{what}: MC {} ± {se} vs {exact}",
                    m.mean
                );
                // The documented effects are large enough here for Monte Carlo to resolve.
                if closed_form(key, st.id, lat, az).is_some_and(|cf| cf != 0.0) {
                    assert!(
                        lin.abs() > 10.0 * se,
                        "{what}: effect {lin} not resolved (SE {se})"
                    );
                }
            }
        }
    }
    assert_eq!(checked_closed, 2 * 17);
}

#[test]
fn random_errors_match_first_order_sigma() {
    let ids = [Eq7, Eq9, Eq5, SixLat, Eq2, Eq4];
    let base = SensorErrors {
        arw_deg_rt_h: arw_for(1e-3),
        ..Default::default()
    };
    let q = 1e-3 * U * DWELL / ARCSEC / 3.0; // input angle quantum: k·q/T is a third of σ
    let cases: Vec<(&str, SensorErrors, ScanErrors)> = vec![
        (
            "turn-on bias",
            SensorErrors {
                turn_on_bias_deg_h: 0.05,
                ..base
            },
            ScanErrors::default(),
        ),
        (
            "rate random walk",
            SensorErrors {
                rrw_deg_h_rt_h: 0.05,
                ..base
            },
            ScanErrors::default(),
        ),
        (
            "bias instability",
            SensorErrors {
                bias_instability_deg_h: 0.02,
                correlation_time_s: 120.0,
                ..base
            },
            ScanErrors::default(),
        ),
        (
            "scale factor",
            SensorErrors {
                sf_random_ppm: 1000.0,
                ..base
            },
            ScanErrors::default(),
        ),
        (
            "indexing",
            base,
            ScanErrors {
                indexing_noise_arcsec: 30.0,
                ..Default::default()
            },
        ),
        (
            "quantisation",
            SensorErrors {
                quantization_arcsec: q,
                ..base
            },
            ScanErrors::default(),
        ),
    ];
    for (i, (name, e, g)) in cases.iter().enumerate() {
        let c = cell_with(100 + i as u64, 50.0, 30.0, e, g, &ids);
        assert!(c.sigma().is_none(), "{name}");
        let r = c
            .run(5, 200_000, KernelChoice::Auto, &Control::default())
            .unwrap();
        for (j, st) in r.estimators.iter().enumerate() {
            let lin = c.first_order_std(j).unwrap();
            let m = st.moments;
            let (lo, hi) = m.std_ci95().unwrap();
            let se = (hi - lo) / 3.92;
            let sd = m.std().unwrap();
            assert!(
                (sd - lin).abs() < 5.0 * se,
                "{name}, {}: MC {sd} [{lo}, {hi}] vs first order {lin}",
                st.id
            );
            // The budget splits σ² exactly.
            let b = c.noise_budget(j).unwrap();
            let total: f64 = b.iter().map(|x| x.1 * x.1).sum();
            assert!((total.sqrt() / lin - 1.0).abs() < 1e-9, "{name}");
        }
        // The invariant estimators do not see a turn-on bias or a scale
        // factor: their gradients are orthogonal to a common offset and to
        // the readings' Earth-rate part (to rounding), so σ is ARW's alone.
        if *name == "turn-on bias" || *name == "scale factor" {
            let plain = cell_with(100 + i as u64, 50.0, 30.0, &base, g, &ids);
            let u = c.model().noise_free();
            let u0 = sensor().bias_rad_s();
            for (j, id) in ids.iter().enumerate().take(4) {
                let g = propagation::gradient(&c.estimators()[j], u).unwrap();
                let dir: Vec<f64> = if *name == "turn-on bias" {
                    vec![1.0; 6]
                } else {
                    u.iter().map(|x| x - u0).collect()
                };
                let dot: f64 = g.iter().zip(&dir).map(|(a, b)| a * b).sum();
                let scale: f64 = g.iter().zip(&dir).map(|(a, b)| (a * b).abs()).sum();
                assert!(dot.abs() < 1e-12 * scale, "{name}, {id}: {dot} of {scale}");
                let lin = plain.first_order_std(j).unwrap();
                assert!((c.first_order_std(j).unwrap() / lin - 1.0).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn readings_have_the_model_covariance() {
    let e = SensorErrors {
        arw_deg_rt_h: 0.01,
        turn_on_bias_deg_h: 0.05,
        rrw_deg_h_rt_h: 0.2,
        bias_instability_deg_h: 0.05,
        correlation_time_s: 100.0,
        ..Default::default()
    };
    let c = cell_with(0, 50.0, 30.0, &e, &ScanErrors::default(), &[Eq7]);
    let sigma = c.model().covariance().dense();
    let n = 8192;
    let batches = 25;
    let m = 6;
    let mut sum = vec![0.0; m];
    let mut prod = vec![vec![0.0; m]; m];
    let mut out = vec![vec![0.0; n]; m];
    let mu = c.model().noise_free().to_vec();
    for b in 0..batches {
        c.model().draw(
            &Streams {
                seed: 9,
                cell: 0,
                batch: b,
            },
            &mut out,
        );
        for t in 0..n {
            let d: Vec<f64> = out.iter().zip(&mu).map(|(col, u)| col[t] - u).collect();
            for (i, &di) in d.iter().enumerate() {
                sum[i] += di;
                for (p, &dj) in prod[i].iter_mut().zip(&d) {
                    *p += di * dj;
                }
            }
        }
    }
    let total = (n * batches as usize) as f64;
    for i in 0..m {
        let se = (sigma[(i, i)] / total).sqrt();
        assert!((sum[i] / total).abs() < 5.0 * se, "mean {i}");
        for j in 0..m {
            let cov = prod[i][j] / total;
            let se = ((sigma[(i, i)] * sigma[(j, j)] + sigma[(i, j)].powi(2)) / total).sqrt();
            assert!(
                (cov - sigma[(i, j)]).abs() < 5.0 * se,
                "cov {i} {j}: {cov} vs {}",
                sigma[(i, j)]
            );
        }
    }
    // The correlations are real: the RRW and GM make neighbours correlated.
    assert!(sigma[(0, 1)] > 0.3 * (sigma[(0, 0)] * sigma[(1, 1)]).sqrt());
}

#[test]
fn sample_level_mode_matches_the_per_reading_model_at_any_rate() {
    let preset = gyrolat::model::imperfections::presets::preset("tactical_fog").unwrap();
    let e = samples::bias_terms(&preset.errors());
    let ids = [Eq7, Eq9, Eq2, Eq4];
    let c = cell_with(0, 50.0, 30.0, &e, &ScanErrors::default(), &ids);
    let sch = Schedule::uniform(6, DWELL, TRANSITION).unwrap();
    let l = Latitude::from_deg(50.0).unwrap();
    let nominal = paper_instrument(sensor()).readings(l, 30.0);
    for rate in [1.0, 20.0] {
        let p = samples::BiasProcess::new(&e).scaled(K);
        let cmp = samples::compare_modes(
            &c,
            p.clone(),
            0.0,
            &sch,
            &nominal,
            rate,
            6000,
            3,
            &Default::default(),
        )
        .unwrap();
        for m in &cmp {
            let (a, b) = (m.samples, m.readings);
            let z_mean = (a.mc_mean_deg - b.mc_mean_deg) / a.mc_mean_se_deg.hypot(b.mc_mean_se_deg);
            let z_std = (a.mc_std_deg - b.mc_std_deg) / a.std_se_deg().hypot(b.std_se_deg());
            assert!(
                z_mean.abs() < 5.0 && z_std.abs() < 5.0,
                "{} at {rate} Hz: {m:?}",
                m.estimator
            );
            // First order for the invariant ones only: eq2/eq4 see the 0.5 °/h
            // turn-on bias, a ~6° error where acos is no longer linear.
            if !m.estimator.is_invariant() {
                continue;
            }
            let lin = m.first_order_std_deg.unwrap();
            assert!(
                ((a.mc_std_deg - lin) / a.std_se_deg()).abs() < 5.0,
                "{}: {} vs {lin}",
                m.estimator,
                a.mc_std_deg
            );
        }
    }
    assert!(
        gyrolat::model::imperfections::sampled::scan_readings(
            samples::BiasProcess::new(&e),
            0.0,
            &sch,
            &nominal,
            0.77,
            1,
            0
        )
        .is_err()
    );
}

#[test]
fn allan_deviation_recovers_the_configured_coefficients() {
    // Tactical FOG numbers with a rate random walk large enough to dominate
    // above τ ≈ 1 h and no drift (which would mask it), 1000 h at 1 Hz;
    // three records.
    let e = SensorErrors {
        arw_deg_rt_h: 0.012,
        rrw_deg_h_rt_h: 0.05,
        bias_instability_deg_h: 0.05,
        correlation_time_s: 300.0,
        ..Default::default()
    };
    let p = samples::BiasProcess::new(&e);
    let model = gyrolat::studies::allan::model_of(&e);
    let n = 3_600_000;
    for seed in 1..=3 {
        let rec = gyrolat::model::imperfections::sampled::record(p.clone(), 1.0, n, seed, 0);
        let curve = gyrolat::studies::allan::curve_of(&rec, 1.0);
        // The measured curve follows the exact model: each estimate within
        // 6 of its relative σ, √(2/ν), ν the degrees of freedom for the
        // noise the model says rules that τ.
        for q in curve.iter().filter(|q| q.tau_s <= n as f64 / 10.0) {
            let nu = gyrolat::num::allan::edf(n as u64, q.m, model.ruling(q.tau_s));
            let exact = p.avar(q.tau_s);
            assert!(
                (q.avar / exact - 1.0).abs() < 6.0 * (2.0 / nu).sqrt(),
                "{q:?} vs {exact} (ν = {nu})"
            );
        }
        // The fit recovers each coefficient within 3 of the uncertainty it
        // reports (its bootstrap σ, 12 records).
        let req = gyrolat::studies::allan::AllanRequest::new(
            rec,
            1.0,
            gyrolat::studies::allan::RecordKind::RateRadS,
            12,
            seed,
            gyrolat::num::allan::FitOptions {
                gauss_markov: true,
                ..Default::default()
            },
        )
        .unwrap();
        let r = gyrolat::studies::allan::analyse(&req, &Default::default()).unwrap();
        let f = r.fit.unwrap();
        let (gm0, tc0) = model.gm.unwrap();
        use gyrolat::num::allan::Noise;
        for (name, noise, want) in [
            ("ARW", Noise::AngleRandomWalk, model.coef[1]),
            ("BI", Noise::GaussMarkov, gm0),
            ("RRW", Noise::RateRandomWalk, model.coef[3]),
        ] {
            let c = f.get(noise).unwrap();
            let sd = c.std.unwrap();
            assert!(
                c.determined && (c.value - want).abs() < 3.0 * sd,
                "seed {seed}: {name} {} ± {sd} vs {want}",
                c.value
            );
        }
        let (tc, sd) = (
            f.gm_correlation_time_s.unwrap(),
            f.gm_correlation_time_std_s.unwrap(),
        );
        assert!(
            (tc - tc0).abs() < 3.0 * sd,
            "seed {seed}: tau_c {tc} ± {sd} vs {tc0}"
        );
    }
}

#[test]
fn tactical_fog_at_50_degrees_has_a_dwell_optimum() {
    let text = "trials = 20000\n[sensor]\npreset = \"tactical_fog\"\n";
    let study = StudyFile::parse(text, "t").unwrap().study(false).unwrap();
    let r = dwell(
        &DwellRequest {
            study,
            lat_deg: 50.0,
            az_deg: 30.0,
            target_deg: Some(0.1),
            range_s: (1.0, 1e5),
            points: 61,
            mc_every: 20,
        },
        &Control::default(),
    )
    .unwrap();
    for s in &r.summary {
        let t = s.optimum_dwell_s.expect("an interior optimum");
        let rows: Vec<_> = r
            .rows
            .iter()
            .filter(|x| x.estimator == s.estimator)
            .collect();
        let first = rows.first().unwrap().first_order_std_deg.unwrap();
        let last = rows.last().unwrap().first_order_std_deg.unwrap();
        assert!(
            s.first_order_min_std_deg < 0.9 * first && s.first_order_min_std_deg < 0.9 * last,
            "{s:?}"
        );
        assert!(
            rows.iter()
                .all(|x| x.first_order_std_deg.unwrap() >= s.first_order_min_std_deg * (1.0 - 1e-9))
        );
        assert!((1e3..1e5).contains(&t), "{s:?}");
        let mc = s.mc_at_optimum.unwrap();
        assert!(
            (mc.mc_std_deg - s.first_order_min_std_deg).abs()
                < 5.0 * (mc.mc_std_hi_deg - mc.mc_std_lo_deg) / 3.92,
            "{s:?}"
        );
        if let Some(d) = s.dwell_for_target_s {
            let at = rows
                .iter()
                .filter(|x| x.dwell_s < d)
                .all(|x| x.first_order_std_deg.unwrap() > 0.1);
            assert!(at && d < t, "{s:?}");
        }
    }
    // Latitude reaches 0.1° before the optimum; azimuth never does.
    assert!(r.summary[0].dwell_for_target_s.is_none() && r.summary[1].dwell_for_target_s.is_some());
    // Issue 18: at this small noise first order holds at every checked
    // dwell by the stated rule (Bonferroni over all estimators' checks).
    let test = r.first_order_test.expect("Monte Carlo ran");
    assert_eq!(
        test.family,
        r.summary.iter().map(|s| s.checked as u64).sum::<u64>()
    );
    for s in &r.summary {
        assert!(s.checked >= 4, "{s:?}");
        assert_eq!(s.first_order_holds, Some(true), "{s:?}");
    }
}

/// Issue 18: where first order fails — a consumer MEMS gyro, whose noise
/// per reading is a sizeable fraction of the Earth rate at short dwells —
/// the dwell study says so.
#[test]
fn dwell_flags_where_first_order_fails() {
    let text = "trials = 4000\n[sensor]\npreset = \"consumer_mems\"\n";
    let study = StudyFile::parse(text, "t").unwrap().study(false).unwrap();
    let r = dwell(
        &DwellRequest {
            study,
            lat_deg: 70.0,
            az_deg: 30.0,
            target_deg: None,
            range_s: (5.0, 500.0),
            points: 9,
            mc_every: 2,
        },
        &Control::default(),
    )
    .unwrap();
    assert!(r.first_order_test.is_some());
    for s in &r.summary {
        assert_eq!(s.first_order_holds, Some(false), "{s:?}");
    }
    assert!(gyrolat::io::text::dwell(&r).contains("trust the Monte Carlo points"));
}

#[test]
fn presets_fill_what_the_study_does_not_give() {
    let text = "[sensor]\npreset = \"tactical_mems\"\narw_deg_rt_h = 0.5\n";
    let study = StudyFile::parse(text, "t").unwrap().study(false).unwrap();
    let e = study.sensor_errors(&study.cell(0));
    let p = gyrolat::model::imperfections::presets::preset("tactical_mems")
        .unwrap()
        .errors();
    assert_eq!(
        e,
        SensorErrors {
            arw_deg_rt_h: 0.5,
            ..p
        }
    );
    let bad = |t: &str| {
        StudyFile::parse(t, "t")
            .unwrap()
            .study(false)
            .unwrap_err()
            .to_string()
    };
    assert!(bad("[sensor]\npreset = \"fog\"\n").starts_with("sensor.preset = \"fog\""));
    assert!(
        bad("[sensor]\nbias_instability_deg_h = 0.1\n")
            .starts_with("sensor.correlation_time_s = 0")
    );
    assert!(bad("[sensor]\nrrw_deg_h_rt_h = -1\n").starts_with("sensor.rrw_deg_h_rt_h = -1"));
    assert!(bad("[schedule]\norder = [1, 2, 3, 4, 5, 5]\n").contains("schedule"));
    assert!(bad("[schedule]\norder = [1, 2, 3, 4, 5, 7]\n").starts_with("schedule.order = 7"));
    assert!(bad("[schedule]\ndwell_factors = [1, 2]\n").starts_with("schedule.dwell_factors"));
    assert!(bad("[schedule]\ndwell_s = 0\n").starts_with("schedule.dwell_s = 0"));
}

#[test]
fn the_schedule_order_moves_the_drift_error() {
    // Drift acts through the readings' times: visiting 1, 3, 4 back to back
    // changes eq7's drift sensitivity from P(2cos A + sin A)/(U cos φ)
    // (order 1..6) to that of times 0, P, 2P for U1, U3, U4.
    let text = |order: &str| {
        format!(
            "estimators = [\"eq7\"]\n[grid]\nlat_deg = 50\naz_deg = 30\n[sensor]\nscale_factor = 1.3\ndrift_deg_h_per_h = 0.02\n[schedule]\ndwell_s = 60\ntransition_s = 10\n{order}"
        )
    };
    let sens = |t: String| {
        let s = StudyFile::parse(&t, "t").unwrap().study(true).unwrap();
        let c = gyrolat::studies::sweep::cell(&s, 0).unwrap();
        c.sensitivities(0).unwrap()[0].2
    };
    let (s, c) = 30f64.to_radians().sin_cos();
    let p = 70.0;
    let cp = 50f64.to_radians().cos();
    let default = sens(text(""));
    assert!((default / (p * (2.0 * c + s) / (U * cp) * DEG_H_PER_H) - 1.0).abs() < 1e-9);
    // Times: U1 0, U3 P, U4 2P: δX = d(t1 − t3) = −dP, δY = d(2t4 − t1 − t3) = 3dP.
    let reordered = sens(text("order = [1, 3, 4, 2, 5, 6]\n"));
    let want = p * (3.0 * c + s) / (2.0 * U * cp) * DEG_H_PER_H;
    assert!(
        (reordered / want - 1.0).abs() < 1e-9,
        "{reordered} vs {want}"
    );
}

#[test]
fn every_systematic_error_is_a_study_key() {
    // A study that sets every systematic error reports each of them, in the
    // model's order: none is dropped from the sweep's columns.
    let keys = gyrolat::model::imperfections::systematic_keys();
    let section = |group: &str| -> String {
        keys.iter()
            .filter_map(|k| k.strip_prefix(group))
            .map(|field| format!("{field} = 1\n"))
            .collect()
    };
    let text = format!(
        "estimators = [\"eq7\"]\n[grid]\nlat_deg = 50\naz_deg = 30\n[sensor]\n{}[scan]\n{}",
        section("sensor."),
        section("scan.")
    );
    let study = StudyFile::parse(&text, "t").unwrap().study(true).unwrap();
    assert_eq!(study.systematic_keys(), keys);
}

#[test]
fn sweeps_report_each_systematic_error_next_to_monte_carlo() {
    let text = "trials = 50000\nestimators = [\"eq7\", \"eq9\"]\n[grid]\nlat_deg = [-20, 50]\naz_deg = 30\n\
                [sensor]\nscale_factor = 1.3\narw_deg_rt_h = 0.0003\ndrift_deg_h_per_h = [0.01, 0.05]\n\
                g_sensitivity_deg_h_g = 0.1\n[scan]\ntilt_east_arcsec = 30\n";
    let study = StudyFile::parse(text, "t").unwrap().study(true).unwrap();
    assert_eq!(
        study.systematic_keys(),
        [
            "sensor.drift_deg_h_per_h",
            "sensor.g_sensitivity_deg_h_g",
            "scan.tilt_east_arcsec"
        ]
    );
    use gyrolat::studies::sweep;
    let plan = sweep::Plan::new(&study, study.n_cells(), 1, None);
    let swept = sweep::run(&study, None, &plan, &Control::default()).unwrap();
    // The rows made as cells run are those made again from the results (as merge does).
    let rows = swept.rows;
    assert_eq!(rows, sweep::rows(&study, &swept.results).unwrap());
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let parts: Vec<f64> = r
            .first_order_systematic_by_deg
            .iter()
            .map(|x| x.unwrap())
            .collect();
        let total = r.first_order_systematic_deg.unwrap();
        assert!((parts.iter().sum::<f64>() - total).abs() < 1e-12);
        // Monte Carlo against the exact noise-free error; first order close
        // to it. First order leaves out squares and products of the errors: a
        // 0.28° error has a second-order part of ~0.2 %, and the g-sensitivity
        // acting on the tilted horizontal positions adds S_g·ξ/(kU cos φ) ≈ 5e-5°.
        let (mean, se) = (r.mc_mean_deg.unwrap(), r.mc_mean_se_deg.unwrap());
        let exact = r.noise_free_err_deg.unwrap();
        assert!((mean - exact).abs() < 5.0 * se, "{r:?}");
        let scale: f64 = parts.iter().map(|x| x.abs()).sum();
        assert!((total - exact).abs() < 1e-2 * scale + 1e-4, "{r:?}");
        // The documented closed forms, per error.
        let (sp, cp) = r.lat_deg.to_radians().sin_cos();
        let (sa, ca) = 30f64.to_radians().sin_cos();
        let p = 70.0;
        let d = r.params[0] * DEG_H_PER_H;
        let want = match r.estimator {
            Eq7 => [
                p * d * (2.0 * ca + sa) / (U * cp),
                0.0,
                30.0 * ARCSEC * sp / cp,
            ],
            _ => [
                p * d * (3.0 * cp - sp * (2.0 * sa - ca)) / U,
                0.1 * DEG_PER_H * cp / U,
                0.0,
            ],
        };
        for (got, w) in parts.iter().zip(want) {
            assert!(
                (got - w.to_degrees()).abs() < 1e-9 * w.to_degrees().abs() + 1e-15,
                "{r:?}"
            );
        }
    }
}

#[test]
fn sample_level_scans_have_the_model_covariance() {
    // An independent check of the window-average covariances: readings
    // taken sample by sample (exact per-sample steps) along an uneven
    // schedule, against the closed-form covariance the per-reading model
    // draws from. Strong rate random walk and bias instability so that the
    // off-diagonal terms matter.
    let e = SensorErrors {
        arw_deg_rt_h: 0.02,
        turn_on_bias_deg_h: 0.1,
        rrw_deg_h_rt_h: 3.0,
        bias_instability_deg_h: 0.3,
        correlation_time_s: 15.0,
        ..Default::default()
    };
    let sch = Schedule::new(
        vec![5.0, 12.0, 8.0, 20.0, 4.0, 10.0],
        7.0,
        vec![3, 0, 5, 1, 4, 2],
    )
    .unwrap();
    let l = Latitude::from_deg(50.0).unwrap();
    let ins = paper_instrument(sensor());
    let model = ErrorModel::new(
        &ins,
        l,
        30.0,
        &ErrorSpec {
            noise_rad_s: 0.0,
            sensor: &e,
            scan: &ScanErrors::default(),
            schedule: &sch,
        },
    )
    .unwrap();
    let sigma = gyrolat::engine::ReadingModel::covariance(&model).dense();
    let mu = ins.readings(l, 30.0);
    let p = samples::BiasProcess::new(&e).scaled(K);
    let runs = 40_000u64;
    let m = 6;
    let mut prod = vec![vec![0.0; m]; m];
    let mut sum = vec![0.0; m];
    for run in 0..runs {
        let u = gyrolat::model::imperfections::sampled::scan_readings(
            p.clone(),
            0.0,
            &sch,
            &mu,
            2.0,
            17,
            run,
        )
        .unwrap();
        let d: Vec<f64> = u.iter().zip(&mu).map(|(a, b)| a - b).collect();
        for i in 0..m {
            sum[i] += d[i];
            for j in 0..m {
                prod[i][j] += d[i] * d[j];
            }
        }
    }
    let n = runs as f64;
    let mut worst: f64 = 0.0;
    for i in 0..m {
        for j in 0..m {
            let cov = prod[i][j] / n - sum[i] * sum[j] / (n * n);
            let se = ((sigma[(i, i)] * sigma[(j, j)] + sigma[(i, j)].powi(2)) / n).sqrt();
            worst = worst.max(((cov - sigma[(i, j)]) / se).abs());
        }
    }
    assert!(worst < 5.0, "worst z {worst}");
    // The schedule makes the correlations far from uniform.
    let corr = |i: usize, j: usize| sigma[(i, j)] / (sigma[(i, i)] * sigma[(j, j)]).sqrt();
    assert!(
        (corr(3, 0) - corr(3, 2)).abs() > 0.05,
        "{} {}",
        corr(3, 0),
        corr(3, 2)
    );
}

#[test]
fn datasheet_errors_are_input_referred() {
    // The invariant estimators' errors do not depend on the scale factor
    // when every error is a datasheet (input-referred) one.
    let e = gyrolat::model::imperfections::presets::preset("tactical_fog")
        .unwrap()
        .errors();
    let g = ScanErrors {
        tilt_east_arcsec: 10.0,
        ..Default::default()
    };
    let at = |k: f64| {
        let sch = Schedule::uniform(6, DWELL, TRANSITION).unwrap();
        let spec = ErrorSpec {
            noise_rad_s: 0.0,
            sensor: &e,
            scan: &g,
            schedule: &sch,
        };
        let c = spec_paper_cell(0, sensor_with_k(k), 50.0, 30.0, &spec, &[Eq7, Eq9, SixLat]);
        (0..3)
            .map(|j| {
                let sys: f64 = c.sensitivities(j).unwrap().iter().map(|x| x.3).sum();
                (c.first_order_std(j).unwrap(), sys)
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (at(1.0), at(2.5));
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 / y.0 - 1.0).abs() < 1e-6, "{x:?} {y:?}");
        assert!(
            (x.1 - y.1).abs() < 1e-6 * x.1.abs().max(1e-9),
            "{x:?} {y:?}"
        );
    }
}
