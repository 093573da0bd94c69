//! Users' own data: the Allan path against published reference values,
//! records read from files the way they are written, the fitted
//! coefficients' uncertainty, sensor files, and estimates from a recorded
//! scan.

use crate::common;

use common::cli::{gyrolat, write};
use gyrolat::engine::Control;
use gyrolat::io::study_file::StudyFile;
use gyrolat::model::imperfections::SensorErrors;
use gyrolat::model::imperfections::sampled;
use gyrolat::num::allan::{FitOptions, Noise};
use gyrolat::studies::allan::{AllanRequest, RecordKind, analyse, model_of};
use gyrolat::studies::estimate::{EstimateReport, EstimateRequest, NoiseSource, Sample, estimate};
use gyrolat::studies::samples::{self, BiasProcess, ScanRow};
use gyrolat::studies::spec;
use rayon::prelude::*;

/// The estimate of a recorded scan's rows with σ from `noise`.
fn estimate_rows(rows: &[ScanRow], noise: NoiseSource) -> EstimateReport {
    let samples = rows
        .iter()
        .map(|&(t, az, el, pos, rate)| Sample {
            time_s: t,
            az_deg: az,
            elev_deg: el,
            position: Some(pos as i64),
            rate,
        })
        .collect();
    let req = EstimateRequest::new(samples, 1.0, None, 0.0, noise, None, None).unwrap();
    estimate(&req, &Control::default()).unwrap()
}

/// NIST SP 1065 (Riley, 2008), §12.2 and Table 31: the 1000-point test
/// set, frequency data `n_{i+1} = 16807·n_i mod 2147483647`,
/// `n_0 = 1234567890`, `y_i = n_i / 2147483647`, has overlapping Allan
/// deviations 2.922319e-1, 9.159953e-2 and 3.241343e-2 at τ = 1, 10, 100
/// (published to 7 significant digits). The data are generated here, not shipped.
#[test]
fn the_nbs14_1000_point_set_gives_the_published_overlapping_adev() {
    let mut n: u64 = 1_234_567_890;
    let mut y = Vec::with_capacity(1000);
    for _ in 0..1000 {
        y.push(n as f64 / 2_147_483_647.0);
        n = 16807 * n % 2_147_483_647;
    }
    let curve = gyrolat::num::allan::overlapping(&y, 1.0, &[1, 10, 100]);
    for (tau, published) in [
        (1.0, 2.922319e-1),
        (10.0, 9.159953e-2),
        (100.0, 3.241343e-2),
    ] {
        let p = curve
            .iter()
            .find(|p| p.tau_s == tau)
            .expect("τ on the grid");
        let adev = p.avar.sqrt();
        assert!(
            (adev / published - 1.0).abs() < 5e-7,
            "τ = {tau}: {adev} against {published}"
        );
    }
}

/// The `adev…` column of an `allan.csv`.
fn adev_column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// A 10 MHz frequency record in Hz and the same record as fractional
/// frequency give the same Allan deviation, scaled by 10⁷, to 1e-9: the
/// values are differenced as decimals before they become `f64`.
#[test]
fn a_10_mhz_record_in_hz_is_its_fractional_record_scaled() {
    let d = tempfile::tempdir().unwrap();
    // Fluctuations of about 1e-11 of the carrier: integers a_i, y_i = a_i·1e-17.
    let mut s: u64 = 12345;
    let (mut hz, mut frac) = (String::from("# frequency, Hz\n"), String::from("# y\n"));
    for _ in 0..5000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let a = (s >> 40) as i64 - (1 << 23);
        // 1e7 + a·1e-10 Hz, written exactly with ten decimals.
        let units = 10_000_000i128 * 10_000_000_000 + i128::from(a);
        let text = units.to_string();
        let (int, dec) = text.split_at(text.len() - 10);
        hz.push_str(&format!("{int}.{dec}\n"));
        frac.push_str(&format!("{a}e-17\n"));
    }
    let mut curves = Vec::new();
    for (name, text) in [("hz.txt", &hz), ("frac.txt", &frac)] {
        let path = write(d.path(), name, text);
        let out = d.path().join(format!("out_{name}"));
        gyrolat()
            .args([
                "allan",
                "--rate-hz",
                "1",
                "--units",
                "none",
                "--bootstrap",
                "0",
                "--input",
            ])
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        let csv = std::fs::read_to_string(out.join("allan.csv")).unwrap();
        curves.push(adev_column(&csv, "adev_record"));
    }
    assert_eq!(curves[0].len(), curves[1].len());
    for (h, f) in curves[0].iter().zip(&curves[1]) {
        assert!((h / 1e7 / f - 1.0).abs() < 1e-9, "{h} {f}");
    }
}

/// `samples --write-record` then `allan --input` reproduce `samples`' own
/// Allan deviation to 1e-9, and `allan` writes a sensor file that `point
/// --sensor` and a study's `[sensor] file` both load.
#[test]
fn a_simulated_record_round_trips_and_its_sensor_file_loads() {
    let d = tempfile::tempdir().unwrap();
    let rec = d.path().join("r.txt");
    gyrolat()
        .args([
            "samples",
            "--preset",
            "tactical_fog",
            "--rate-hz",
            "10",
            "--hours",
            "2",
            "--scans",
            "0",
            "--out",
        ])
        .arg(d.path().join("s"))
        .arg("--write-record")
        .arg(&rec)
        .assert()
        .success();
    gyrolat()
        .args(["allan", "--rate-hz", "10", "--bootstrap", "4", "--input"])
        .arg(&rec)
        .arg("--out")
        .arg(d.path().join("a"))
        .assert()
        .success();
    let own = std::fs::read_to_string(d.path().join("s/allan.csv")).unwrap();
    let read = std::fs::read_to_string(d.path().join("a/allan.csv")).unwrap();
    let (a, b) = (
        adev_column(&own, "adev_deg_h"),
        adev_column(&read, "adev_deg_h"),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x / y - 1.0).abs() < 1e-9, "{x} {y}");
    }
    let sensor = d.path().join("a/sensor.toml");
    let study = common::study::Study::new()
        .set("sensor.file", "a/sensor.toml")
        .write(d.path(), "study.toml");
    let run = |args: &[&str]| {
        let out = gyrolat().args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["estimators"].clone()
    };
    let common = [
        "point", "--lat", "45", "--az", "30", "--trials", "500", "--json",
    ];
    let by_flag = run(&[&common[..], &["--sensor", sensor.to_str().unwrap()]].concat());
    let by_study = run(&[&common[..], &["--config", study.to_str().unwrap()]].concat());
    assert_eq!(by_flag, by_study);
    // `presets --toml` is a sensor file too: the same numbers as --preset.
    let fog = d.path().join("fog.toml");
    let out = gyrolat()
        .args(["presets", "--toml", "tactical_fog"])
        .output()
        .unwrap();
    std::fs::write(&fog, out.stdout).unwrap();
    let by_file = run(&[&common[..], &["--sensor", fog.to_str().unwrap()]].concat());
    let by_preset = run(&[&common[..], &["--preset", "tactical_fog"]].concat());
    assert_eq!(by_file, by_preset);
}

/// The fitted coefficients' bootstrap uncertainty covers the configured
/// values: 100 seeded records of a sensor whose terms each rule a range of
/// τ (ARW below 1 s, the Gauss–Markov bias instability around its 40 s
/// peak, rate random walk beyond 400 s of a 10⁴ s record), fitted with a
/// Gauss–Markov term; each coefficient within 1.96 of its reported σ in
/// ≥ 90 of them (95 % nominal; with 100 records, fewer than 90 would have
/// probability < 2 % if the intervals were right). In ≥ 90 of them the
/// record determines exactly those terms. And a record with drift but
/// little rate random walk does not determine the rate random walk.
#[test]
fn the_fit_uncertainty_covers_the_configured_coefficients() {
    let truth = SensorErrors {
        arw_deg_rt_h: 0.02,
        bias_instability_deg_h: 0.5,
        correlation_time_s: 20.0,
        rrw_deg_h_rt_h: 2.6,
        ..SensorErrors::default()
    };
    let p = BiasProcess::new(&truth);
    let m = model_of(&truth);
    let (gm, tc) = m.gm.unwrap();
    let opts = FitOptions {
        gauss_markov: true,
        ..FitOptions::default()
    };
    let results: Vec<([bool; 4], bool)> = (0..100u64)
        .into_par_iter()
        .map(|s| {
            let rec = sampled::record(p.clone(), 10.0, 100_000, 1000 + s, 0);
            let req = AllanRequest::new(rec, 10.0, RecordKind::RateRadS, 20, s, opts).unwrap();
            let r = analyse(&req, &Control::default()).unwrap();
            let f = r.fit.as_ref().unwrap();
            let within = |n: Noise, truth: f64| {
                let c = f.get(n).unwrap();
                (c.value - truth).abs() <= 1.96 * c.std.unwrap()
            };
            let tc_ok = (f.gm_correlation_time_s.unwrap() - tc).abs()
                <= 1.96 * f.gm_correlation_time_std_s.unwrap();
            let determined: Vec<Noise> = f
                .coefficients
                .iter()
                .filter(|c| c.determined)
                .map(|c| c.noise)
                .collect();
            (
                [
                    within(Noise::AngleRandomWalk, m.coef[1]),
                    within(Noise::GaussMarkov, gm),
                    tc_ok,
                    within(Noise::RateRandomWalk, m.coef[3]),
                ],
                determined
                    == [
                        Noise::AngleRandomWalk,
                        Noise::RateRandomWalk,
                        Noise::GaussMarkov,
                    ],
            )
        })
        .collect();
    for (i, name) in ["ARW", "bias instability", "correlation time", "RRW"]
        .iter()
        .enumerate()
    {
        let covered = results.iter().filter(|r| r.0[i]).count();
        assert!(covered >= 90, "{name}: {covered} of 100 within 1.96 σ");
    }
    let exact = results.iter().filter(|r| r.1).count();
    assert!(
        exact >= 90,
        "{exact} of 100 records determine exactly their three terms"
    );
    // Drift masks a small rate random walk: the record does not determine it.
    let masked = SensorErrors {
        arw_deg_rt_h: 0.05,
        rrw_deg_h_rt_h: 0.01,
        drift_deg_h_per_h: 200.0,
        ..SensorErrors::default()
    };
    let rec = sampled::record(BiasProcess::new(&masked), 10.0, 100_000, 7, 0);
    let req = AllanRequest::new(
        rec,
        10.0,
        RecordKind::RateRadS,
        20,
        0,
        FitOptions::default(),
    )
    .unwrap();
    let r = analyse(&req, &Control::default()).unwrap();
    let terms: Vec<_> = r.sensor_terms().into_iter().map(|t| t.0).collect();
    assert!(
        !terms.contains(&gyrolat::model::imperfections::Term::Rrw)
            && terms.contains(&gyrolat::model::imperfections::Term::Drift),
        "{terms:?}"
    );
}

/// Estimates from recorded scans: at four places (both hemispheres, every
/// azimuth quadrant), 200 simulated recordings each. Every estimate is
/// within 5 of its own σ of the truth (5σ: a miss has probability 6e-7
/// per estimate under the model), and the mean reported σ is within 15 %
/// of the scatter of the estimates (the scatter of 200 has a standard
/// error of 5 %).
#[test]
fn recorded_scans_give_estimates_within_their_own_sigma() {
    let study = StudyFile::parse(
        "[sensor]\nbias_deg_h = 7\nscale_factor = 1.2\narw_deg_rt_h = 0.012\nturn_on_bias_deg_h = 0.5\n[schedule]\ndwell_s = 60\n",
        "t",
    )
    .unwrap()
    .study(false)
    .unwrap();
    for (lat, az) in [(-35.0, 30.0), (50.0, 120.0), (-60.0, 200.0), (20.0, 300.0)] {
        let l = spec::latitude("lat", lat).unwrap();
        let runs: Vec<Vec<(f64, f64, f64)>> = (0..200u64)
            .into_par_iter()
            .map(|run| {
                let rows = samples::recorded_scan(&study, l, az, 10.0, 42, run).unwrap();
                let r = estimate_rows(&rows, NoiseSource::Fitted);
                r.estimators
                    .iter()
                    .map(|e| {
                        let truth = match e.quantity {
                            gyrolat::estimators::Quantity::Azimuth => az,
                            gyrolat::estimators::Quantity::Latitude => lat,
                        };
                        let err =
                            (e.estimate_deg.unwrap() - truth + 180.0).rem_euclid(360.0) - 180.0;
                        (err, e.first_order_std_deg.unwrap(), 0.0)
                    })
                    .collect()
            })
            .collect();
        for j in 0..runs[0].len() {
            let errs: Vec<f64> = runs.iter().map(|r| r[j].0).collect();
            let sig: Vec<f64> = runs.iter().map(|r| r[j].1).collect();
            for (e, s) in errs.iter().zip(&sig) {
                assert!(
                    e.abs() < 5.0 * s,
                    "({lat}, {az}) estimator {j}: {e} against σ {s}"
                );
            }
            let m = errs.iter().sum::<f64>() / errs.len() as f64;
            let scatter = (errs.iter().map(|e| (e - m).powi(2)).sum::<f64>() / 199.0).sqrt();
            let mean_sigma = sig.iter().sum::<f64>() / sig.len() as f64;
            assert!(
                (mean_sigma / scatter - 1.0).abs() < 0.15,
                "({lat}, {az}) estimator {j}: σ {mean_sigma} against scatter {scatter}"
            );
        }
    }
}

/// `samples --write-scan` then `estimate --readings --json` on the command line.
#[test]
fn estimate_reads_a_recorded_scan() {
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("c.toml");
    std::fs::write(
        &cfg,
        "[sensor]\narw_deg_rt_h = 0.012\n[schedule]\ndwell_s = 30\n",
    )
    .unwrap();
    let scan = d.path().join("scan.csv");
    gyrolat()
        .args([
            "samples",
            "--rate-hz",
            "10",
            "--hours",
            "0.1",
            "--scans",
            "0",
            "--lat",
            "40",
            "--az",
            "75",
            "--config",
        ])
        .arg(&cfg)
        .arg("--out")
        .arg(d.path().join("s"))
        .arg("--write-scan")
        .arg(&scan)
        .assert()
        .success();
    let out = gyrolat()
        .args(["estimate", "--json", "--readings"])
        .arg(&scan)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = v["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["estimator"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "eq5", "eq7", "eq9", "six_lat", "eq8_eq7", "lsq_az", "lsq_lat", "gls_az", "gls_lat"
        ]
    );
    for e in v["estimators"].as_array().unwrap() {
        let truth = if e["quantity"] == "azimuth" {
            75.0
        } else {
            40.0
        };
        let (est, s) = (
            e["estimate_deg"].as_f64().unwrap(),
            e["first_order_std_deg"].as_f64().unwrap(),
        );
        assert!((est - truth).abs() < 5.0 * s, "{e}");
    }
    // A bad file: exit 2, the file and line named.
    let bad = write(
        d.path(),
        "bad.csv",
        "time_s,az_offset_deg,elev_deg,rate_deg_h\n0,0,0,x\n",
    );
    let out = gyrolat()
        .args(["estimate", "--readings"])
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.csv:2:"), "{err}");
}

/// Issue 16, item 3, on a recorded scan: a horizontal ring of 8 (no up, no
/// down) recorded sample by sample gives `lsq_az` (within 5 of its own σ
/// of the truth) and no latitude, and the consistency χ² fits the three
/// unknowns such a scan determines (bias and the horizontal components):
/// 8 − 3 = 5 degrees of freedom, and with white noise alone a p-value that
/// is not small (a fixed recording: this cannot flake; p < 1e-3 would mean
/// the fit leaves a term out).
#[test]
fn a_recorded_horizontal_ring_gives_the_azimuth_and_its_chi2() {
    let study = StudyFile::parse(
        "[sensor]\nbias_deg_h = 7\narw_deg_rt_h = 0.012\n[scan]\nkind = \"ring\"\nring_positions = 8\nvertical = false\n[schedule]\ndwell_s = 60\n",
        "t",
    )
    .unwrap()
    .study(false)
    .unwrap();
    let (lat, az) = (47.0, 250.0);
    let l = spec::latitude("lat", lat).unwrap();
    let rows = samples::recorded_scan(&study, l, az, 10.0, 42, 3).unwrap();
    let r = estimate_rows(&rows, NoiseSource::Fitted);
    assert_eq!(r.dwells.len(), 8);
    let names: Vec<&str> = r.estimators.iter().map(|e| e.estimator.name()).collect();
    assert!(!names.contains(&"lsq_lat"), "{names:?}");
    let e = r
        .estimators
        .iter()
        .find(|e| e.estimator.name() == "lsq_az")
        .unwrap_or_else(|| panic!("no lsq_az in {names:?}"));
    let err = (e.estimate_deg.unwrap() - az + 180.0).rem_euclid(360.0) - 180.0;
    assert!(
        err.abs() < 5.0 * e.first_order_std_deg.unwrap(),
        "{err} against {:?}",
        e.first_order_std_deg
    );
    let c = r.consistency.expect("8 readings, 3 unknowns");
    assert_eq!(c.dof, 5);
    assert!(c.p_value > 1e-3, "{c:?}");
}

/// RMS over 200 recorded six-position scans at φ = 45°, A = 30° (10 Hz,
/// 60 s dwells) of each estimator's error over its reported σ, the worst
/// estimator's distance from 1 given.
fn rms_z(
    config: &str,
    noise: impl Fn(&gyrolat::studies::spec::Study) -> NoiseSource + Sync,
) -> Vec<(String, f64)> {
    let study = StudyFile::parse(config, "t").unwrap().study(false).unwrap();
    let (lat, az) = (45.0, 30.0);
    let l = spec::latitude("lat", lat).unwrap();
    let runs: Vec<Vec<(String, f64)>> = (0..200u64)
        .into_par_iter()
        .map(|run| {
            let rows = samples::recorded_scan(&study, l, az, 10.0, 7, run).unwrap();
            let r = estimate_rows(&rows, noise(&study));
            r.estimators
                .iter()
                .map(|e| {
                    let truth = match e.quantity {
                        gyrolat::estimators::Quantity::Azimuth => az,
                        gyrolat::estimators::Quantity::Latitude => lat,
                    };
                    let err = (e.estimate_deg.unwrap() - truth + 180.0).rem_euclid(360.0) - 180.0;
                    (
                        e.estimator.name().to_string(),
                        err / e.first_order_std_deg.unwrap(),
                    )
                })
                .collect()
        })
        .collect();
    (0..runs[0].len())
        .map(|j| {
            let z2 = runs.iter().map(|r| r[j].1 * r[j].1).sum::<f64>() / runs.len() as f64;
            (runs[0][j].0.clone(), z2.sqrt())
        })
        .collect()
}

/// Issue 24's done-when for `estimate`: a Gauss–Markov bias whose
/// correlation time is the dwell (60 s) correlates the readings *between*
/// dwells, which only the sensor's model can know; with it (`--sensor`,
/// the true model) RMS(error/σ) is within 0.8–1.25 for every estimator (200
/// runs: its standard error is about 5 %). For noise correlated only
/// within the dwell (a Gauss–Markov term of 2 s), the model fitted to the
/// record itself gives the same, and so does the white model's within-dwell
/// correction. (Without the model, the 60 s case gives RMS(error/σ) of 2.8
/// to 5.5: what a record's dwells cannot show, only a sensor file can
/// give.)
#[test]
fn estimate_sigma_is_honest_under_correlated_noise() {
    let between = "[sensor]\narw_deg_rt_h = 0.005\nbias_instability_deg_h = 0.3\ncorrelation_time_s = 60\n[schedule]\ndwell_s = 60\n";
    let with_model = rms_z(between, |s| {
        NoiseSource::Sensor(s.sensor_errors(&s.cell(0)), "the truth".into())
    });
    // The check can fail: without the model the σ is far too small here.
    for (name, z) in rms_z(between, |_| NoiseSource::White) {
        assert!(z > 2.0, "white, τc = dwell: {name} RMS(err/σ) = {z}");
    }
    for (name, z) in &with_model {
        assert!(
            (0.8..=1.25).contains(z),
            "--sensor, τc = dwell: {name} RMS(err/σ) = {z}"
        );
    }
    let within = "[sensor]\narw_deg_rt_h = 0.005\nbias_instability_deg_h = 0.3\ncorrelation_time_s = 2\n[schedule]\ndwell_s = 60\n";
    for (what, source) in [
        ("fitted", NoiseSource::Fitted),
        ("white", NoiseSource::White),
    ] {
        let z = rms_z(within, |_| source.clone());
        for (name, z) in &z {
            assert!(
                (0.8..=1.25).contains(z),
                "{what}, τc = 2 s: {name} RMS(err/σ) = {z}"
            );
        }
    }
}

/// Issue 24 item 3: angle increments (`--increments`, in deg, rad or
/// arcsec) give the Allan deviation of the equivalent rate record (°/h),
/// and a rate unit with `--increments` is refused with the reason.
#[test]
fn increments_give_the_rate_records_allan_deviation() {
    let d = tempfile::tempdir().unwrap();
    let mut s: u64 = 99;
    let (mut rates, mut degs, mut arcsecs) = (String::new(), String::new(), String::new());
    for _ in 0..20_000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        // A rate in °/h, whole hundredths: its increment over 0.1 s in
        // degrees is r/36000 and in arcsec r/10, all written exactly.
        let r = ((s >> 44) as i64 - (1 << 19)) as f64 / 100.0;
        rates.push_str(&format!("{r}\n"));
        degs.push_str(&format!("{:e}\n", r / 36000.0));
        arcsecs.push_str(&format!("{}\n", r / 10.0));
    }
    let mut curves = Vec::new();
    for (name, text, extra) in [
        ("rate.txt", &rates, vec![]),
        ("deg.txt", &degs, vec!["--increments"]),
        (
            "arcsec.txt",
            &arcsecs,
            vec!["--increments", "--units", "arcsec"],
        ),
    ] {
        let path = write(d.path(), name, text);
        let out = d.path().join(format!("out_{name}"));
        gyrolat()
            .args(["allan", "--rate-hz", "10", "--bootstrap", "0", "--input"])
            .arg(&path)
            .args(&extra)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        let csv = std::fs::read_to_string(out.join("allan.csv")).unwrap();
        curves.push(adev_column(&csv, "adev_deg_h"));
    }
    for c in &curves[1..] {
        assert_eq!(c.len(), curves[0].len());
        for (a, b) in c.iter().zip(&curves[0]) {
            assert!((a / b - 1.0).abs() < 1e-9, "{a} against {b}");
        }
    }
    let path = d.path().join("deg.txt");
    let o = gyrolat()
        .args([
            "allan",
            "--rate-hz",
            "10",
            "--increments",
            "--units",
            "deg-h",
            "--input",
        ])
        .arg(&path)
        .arg("--out")
        .arg(d.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let first = String::from_utf8_lossy(&o.stderr)
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(
        first.contains("--units") && first.contains("increments"),
        "{first}"
    );
}

/// Issue 24 item 2: `point --sensor` says which terms came from the file;
/// a term a flag sets is the flag's, not the file's.
#[test]
fn point_says_which_terms_the_sensor_file_gave() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "s.toml",
        "[sensor]\narw_deg_rt_h = 0.02\nbias_instability_deg_h = 0.1\ncorrelation_time_s = 30\n",
    );
    let json = |extra: &[&str]| -> serde_json::Value {
        let o = gyrolat()
            .args([
                "point", "--lat", "45", "--trials", "0", "--json", "--sensor",
            ])
            .arg(&f)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{o:?}");
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let keys = |v: &serde_json::Value| -> Vec<String> {
        v["sensor_file"]["keys"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        keys(&json(&[])),
        [
            "sensor.arw_deg_rt_h",
            "sensor.bias_instability_deg_h",
            "sensor.correlation_time_s"
        ]
    );
    let v = json(&["--arw-deg-rt-h", "0.01"]);
    assert_eq!(
        keys(&v),
        ["sensor.bias_instability_deg_h", "sensor.correlation_time_s"]
    );
    assert_eq!(v["sensor_errors"]["arw_deg_rt_h"].as_f64(), Some(0.01));
    let text = gyrolat()
        .args(["point", "--lat", "45", "--trials", "0", "--sensor"])
        .arg(&f)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains(
            "gave sensor.arw_deg_rt_h, sensor.bias_instability_deg_h, sensor.correlation_time_s"
        ),
        "{text}"
    );
}
