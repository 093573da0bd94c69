//! Reliability: every bad input rejected in one line with exit status 2 and
//! no output, interrupted runs leave no partial file, parsing never panics,
//! and the numerics stay finite at the edges.

use crate::common;

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use assert_cmd::Command;
use gyrolat::io::study_file::StudyFile;
use proptest::prelude::*;

fn gyrolat() -> Command {
    Command::cargo_bin("gyrolat").unwrap()
}

const GRID: &str = "[grid]\nlat_deg = [0, 45]\naz_deg = [0, 90]\n";

/// A rejected input: exit status 2, one line on stderr containing `key`,
/// no output folder.
fn assert_rejected(
    out: &std::process::Output,
    what: &impl std::fmt::Debug,
    key: &str,
    out_dir: &Path,
) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what:?}: {err}");
    assert!(err.contains(key), "{what:?}: expected {key:?} in {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!out_dir.exists(), "{what:?} wrote output");
}

/// Each bad study: exit 2, one line naming the key or value, no output folder.
#[test]
fn every_bad_study_is_rejected_in_one_line() {
    let d = tempfile::tempdir().unwrap();
    let cases: Vec<(String, &str)> = vec![
        (format!("{GRID}[sensor]\nbias = 1\n"), "unknown field `bias`"),
        ("seed = 1\n[grid\n".into(), "line 2"),
        (format!("trials = \"many\"\n{GRID}"), "trials"),
        (format!("trials = 0\n{GRID}"), "trials = 0"),
        (format!("trials = -5\n{GRID}"), "trials = -5"),
        ("[grid]\nlat_deg = [0, 95]\naz_deg = 0\n".into(), "grid.lat_deg = 95"),
        ("[grid]\nlat_deg = nan\naz_deg = 0\n".into(), "grid.lat_deg = NaN"),
        ("[grid]\nlat_deg = 0\naz_deg = inf\n".into(), "grid.az_deg = inf"),
        ("[grid]\nlat_deg = []\naz_deg = 0\n".into(), "grid.lat_deg"),
        (format!("{GRID}[sensor]\nnoise_deg_h = -0.1\n"), "sensor.noise_deg_h = -0.1"),
        (format!("{GRID}[sensor]\nscale_factor = 0\n"), "sensor.scale_factor = 0"),
        (format!("{GRID}[sensor]\nscale_factor = inf\n"), "sensor.scale_factor = inf"),
        (format!("estimators = [\"eq11\"]\n{GRID}"), "eq11"),
        (format!("estimators = []\n{GRID}"), "estimators"),
        ("[grid]\nlat_deg = { from = -90, to = 90, step = 0.001 }\naz_deg = { from = 0, to = 350, step = 10 }\n".into(), "at most 1000000 cells"),
        ("seed = 1\n".into(), "grid"),
        (format!("{GRID}[scan]\nkind = \"spiral\"\n"), "spiral"),
        (format!("{GRID}[sensor]\npreset = \"hrg\"\n"), "sensor.preset = \"hrg\""),
        (format!("{GRID}[sensor]\narw_deg_rt_h = -0.1\n"), "sensor.arw_deg_rt_h = -0.1"),
        (format!("{GRID}[sensor]\nbias_instability_deg_h = 0.1\ncorrelation_time_s = 0\n"), "sensor.correlation_time_s = 0"),
        (format!("{GRID}[scan]\nindexing_noise_arcsec = -3\n"), "scan.indexing_noise_arcsec = -3"),
        (format!("{GRID}[schedule]\ndwell_s = [60, 0]\n"), "schedule.dwell_s = 0"),
        (format!("{GRID}[schedule]\ntransition_s = -1\n"), "schedule.transition_s = -1"),
        (format!("{GRID}[schedule]\norder = [6, 5, 4, 3, 2, 0]\n"), "schedule.order = 0"),
        (format!("{GRID}[schedule]\ndwell_factors = [1, 1, 1]\n"), "schedule.dwell_factors"),
        (format!("{GRID}[schedule]\nwait_s = 3\n"), "unknown field `wait_s`"),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let cfg = d.path().join(format!("c{i}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let out_dir = d.path().join(format!("out{i}"));
        let out = gyrolat()
            .args(["sweep", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out_dir)
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap();
        assert_rejected(&out, text, key, &out_dir);
    }
    let out = gyrolat()
        .args(["sweep", "--config", "/no/such/study.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/study.toml"));
}

#[test]
fn an_unwritable_output_folder_is_status_1_with_a_clear_message() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("plain-file");
    std::fs::write(&file, "x").unwrap();
    let out = gyrolat()
        .args(["fig2", "--trials", "10", "--out"])
        .arg(file.join("sub"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot write") && err.contains("plain-file"),
        "{err}"
    );
}

/// A run stopped by a signal exits 130 (SIGINT) or 143 (SIGTERM) within a
/// few seconds, leaves the previous outputs as they were and no temporary files.
#[test]
fn interrupted_runs_leave_the_previous_outputs() {
    let bin = assert_cmd::cargo::cargo_bin("gyrolat");
    for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("fig2.csv"), "previous\n").unwrap();
        let mut child = std::process::Command::new(&bin)
            .args(["fig2", "--trials", "200000000", "--out"])
            .arg(d.path())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(400));
        let t0 = Instant::now();
        signal(&child, sig);
        let status = child.wait().unwrap();
        assert!(t0.elapsed() < Duration::from_secs(5), "stopped promptly");
        assert_eq!(status.code(), Some(code), "signal {sig}");
        let names: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["fig2.csv"], "signal {sig}: {names:?}");
        assert_eq!(
            std::fs::read_to_string(d.path().join("fig2.csv")).unwrap(),
            "previous\n"
        );
    }
}

fn signal(child: &std::process::Child, sig: i32) {
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: sending a signal to our own child process.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0);
}

fn point_json(args: &[&str]) -> serde_json::Value {
    let out = gyrolat()
        .args(["point", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn finite_stats(v: &serde_json::Value) {
    for e in v["estimators"].as_array().unwrap() {
        for k in ["mc_std_deg", "mc_rms_deg", "mc_mean_deg"] {
            if let Some(x) = e[k].as_f64() {
                assert!(x.is_finite(), "{} {k}", e["estimator"]);
            }
        }
    }
}

#[test]
fn numerics_at_the_edges() {
    // Noise far above the Earth rate: meaningless estimates, finite statistics.
    let v = point_json(&[
        "--lat",
        "30",
        "--az",
        "10",
        "--noise-deg-h",
        "1000",
        "--trials",
        "20000",
    ]);
    finite_stats(&v);
    // Noise 0: σ = 0 with the degenerate interval [0, 0].
    let v = point_json(&[
        "--lat",
        "30",
        "--az",
        "10",
        "--noise-deg-h",
        "0",
        "--trials",
        "1000",
    ]);
    let e7 = &v["estimators"][3];
    assert_eq!(e7["mc_std_deg"].as_f64(), Some(0.0));
    assert_eq!(e7["mc_std_lo_deg"].as_f64(), Some(0.0));
    assert_eq!(e7["mc_std_hi_deg"].as_f64(), Some(0.0));
    // Poles: azimuth undefined and counted, latitude finite.
    for lat in ["90", "-90"] {
        let v = point_json(&[
            "--lat",
            lat,
            "--az",
            "10",
            "--noise-deg-h",
            "0.01",
            "--trials",
            "1000",
        ]);
        finite_stats(&v);
        let e7 = &v["estimators"][3];
        assert_eq!(
            (e7["estimator"].as_str(), e7["undefined"].as_u64()),
            (Some("eq7"), Some(1000))
        );
        assert!(
            v["estimators"][8]["mc_std_deg"]
                .as_f64()
                .unwrap()
                .is_finite()
        );
    }
    // A zero offset of 10⁶ °/h: readings of magnitude 1e6 °/h carry an
    // absolute rounding of ε·U0 ≈ 2e-10 °/h, against a signal 2kU cos φ ≈
    // 21 °/h here, so the invariant estimators stay within ~1e-11 rad.
    let v = point_json(&[
        "--lat",
        "45",
        "--az",
        "123",
        "--bias-deg-h",
        "1e6",
        "--trials",
        "0",
    ]);
    for e in v["estimators"].as_array().unwrap() {
        if ["eq5", "eq7", "eq9", "six_lat", "lsq_az", "lsq_lat"]
            .contains(&e["estimator"].as_str().unwrap())
        {
            let err = e["noise_free_err_deg"].as_f64().unwrap().to_radians();
            assert!(err.abs() < 1e-10, "{}: {err:e}", e["estimator"]);
        }
    }
}

fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e308".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("\"eq7\"".to_string()),
        Just("[]".to_string()),
        Just("true".to_string()),
        Just("9223372036854775807".to_string()),
        (-1e3f64..1e3).prop_map(|x| format!("{x}")),
        proptest::collection::vec(-100.0f64..100.0, 0..4).prop_map(|v| format!("{v:?}")),
        (-10.0f64..10.0, -10.0f64..10.0, -2.0f64..2.0)
            .prop_map(|(a, b, s)| format!("{{ from = {a}, to = {b}, step = {s} }}")),
        (-10.0f64..10.0, -10.0f64..10.0, -3i64..5)
            .prop_map(|(a, b, c)| format!("{{ from = {a}, to = {b}, count = {c} }}")),
        "[a-z\"\\[\\]{}=., ]{0,12}",
    ]
}

fn toml_doc() -> impl Strategy<Value = String> {
    let top = prop_oneof![
        Just("seed"),
        Just("trials"),
        Just("estimators"),
        Just("bogus")
    ];
    let grid = prop_oneof![Just("lat_deg"), Just("az_deg"), Just("step")];
    let sensor = prop_oneof![
        Just("bias_deg_h"),
        Just("scale_factor"),
        Just("noise_deg_h"),
        Just("arw"),
        Just("arw_deg_rt_h"),
        Just("rrw_deg_h_rt_h"),
        Just("bias_instability_deg_h"),
        Just("correlation_time_s"),
        Just("sf_random_ppm"),
        Just("quantization_arcsec"),
        Just("preset")
    ];
    let cal = prop_oneof![
        Just("bias_error_deg_h"),
        Just("scale_factor_error_ppm"),
        Just("lat_error_deg"),
        Just("az_error_deg")
    ];
    let scan = prop_oneof![
        Just("kind"),
        Just("ring_positions"),
        Just("vertical"),
        Just("positions"),
        Just("indexing_noise_arcsec"),
        Just("tilt_east_arcsec")
    ];
    let schedule = prop_oneof![
        Just("dwell_s"),
        Just("transition_s"),
        Just("order"),
        Just("dwell_factors")
    ];
    (
        proptest::collection::vec((top, toml_value()), 0..3),
        proptest::collection::vec((grid, toml_value()), 0..3),
        proptest::collection::vec((sensor, toml_value()), 0..3),
        proptest::collection::vec((cal, toml_value()), 0..2),
        proptest::collection::vec(
            (
                scan,
                prop_oneof![
                    toml_value(),
                    Just("\"ring\"".into()),
                    Just("\"custom\"".into()),
                    Just("[[0, 0], [90, 91]]".into())
                ],
            ),
            0..3,
        ),
        proptest::collection::vec((schedule, toml_value()), 0..2),
    )
        .prop_map(|(t, g, s, c, sc, sch)| {
            let mut out = String::new();
            let mut table = |name: &str, kv: Vec<(&str, String)>| {
                if !name.is_empty() {
                    out.push_str(&format!("[{name}]\n"));
                }
                for (k, v) in kv {
                    out.push_str(&format!("{k} = {v}\n"));
                }
            };
            table("", t);
            table("grid", g);
            table("sensor", s);
            table("calibration", c);
            table("scan", sc);
            if !sch.is_empty() {
                table("schedule", sch);
            }
            out
        })
}

proptest! {
    #![proptest_config(common::proptest_config(3000))]

    /// Arbitrary study text never panics the parser, the validation or the
    /// construction of a cell; whatever is accepted has a cell 0 that runs.
    #[test]
    fn parsing_and_validation_never_panic(doc in toml_doc()) {
        if let Ok(file) = StudyFile::parse(&doc, "fuzz.toml")
            && let Ok(study) = file.study(true)
        {
            prop_assert!(study.n_cells() >= 1);
            let cell = gyrolat::studies::sweep::cell(&study, 0);
            if let Ok(c) = cell {
                let r = c.run(1, 50, gyrolat::engine::KernelChoice::Auto, &Default::default()).unwrap();
                for e in &r.estimators {
                    prop_assert!(e.moments.mean.is_finite() || e.moments.n == 0);
                }
            }
        }
    }

    /// Arbitrary arguments never panic the argument parser.
    #[test]
    fn argument_parsing_never_panics(args in proptest::collection::vec(prop_oneof![
        Just("point".to_string()), Just("fig2".to_string()), Just("sweep".to_string()), Just("merge".to_string()),
        Just("--lat".to_string()), Just("--az".to_string()), Just("--shard".to_string()), Just("--trials".to_string()),
        Just("--json".to_string()), Just("-1".to_string()), Just("nan".to_string()), Just("1/0".to_string()),
        "[-a-z0-9./]{0,8}",
    ], 0..8)) {
        let _ = <gyrolat::cli::Cli as clap::Parser>::try_parse_from(std::iter::once("gyrolat".to_string()).chain(args));
    }
}

/// The one-location commands reject bad arguments the same way.
#[test]
fn dwell_and_samples_reject_bad_arguments_in_one_line() {
    let d = tempfile::tempdir().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["dwell", "--lat", "95"], "--lat = 95"),
        (
            vec!["dwell", "--lat", "50", "--target-deg", "-1"],
            "--target-deg = -1",
        ),
        (
            vec!["dwell", "--lat", "50", "--min-dwell-s", "0"],
            "--min-dwell-s = 0",
        ),
        (
            vec!["dwell", "--lat", "50", "--max-dwell-s", "0.5"],
            "--max-dwell-s = 0.5",
        ),
        (
            vec!["dwell", "--lat", "50", "--points", "1"],
            "--points = 1",
        ),
        (
            vec!["dwell", "--lat", "50", "--preset", "gold"],
            "--preset = \"gold\"",
        ),
        (
            vec!["dwell", "--lat", "50", "--estimators", "eq7,eq99"],
            "eq99",
        ),
        (vec!["samples", "--rate-hz", "0"], "--rate-hz = 0"),
        (vec!["samples", "--hours", "-1"], "--hours = -1"),
        (vec!["samples", "--scans", "-2"], "--scans = -2"),
        (
            vec!["samples", "--preset", "tactical_fog", "--rate-hz", "0.77"],
            "schedule.dwell_s = 60: must be a whole number of samples",
        ),
        (
            vec!["point", "--lat", "10", "--az", "0", "--preset", "x"],
            "--preset = \"x\"",
        ),
    ];
    for (i, (args, key)) in cases.iter().enumerate() {
        let out_dir = d.path().join(format!("out{i}"));
        let mut cmd = gyrolat();
        cmd.args(args);
        if args[0] != "point" {
            cmd.arg("--out").arg(&out_dir);
        }
        let out = cmd.timeout(Duration::from_secs(60)).output().unwrap();
        assert_rejected(&out, args, key, &out_dir);
    }
}

#[test]
fn sweep_interrupted_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let cfg = d.path().join("s.toml");
    std::fs::write(&cfg, "trials = 100000000\n[grid]\nlat_deg = [10, 20]\naz_deg = [0, 90]\n[sensor]\nnoise_deg_h = 0.01\n").unwrap();
    let out: &Path = &d.path().join("out");
    let bin = assert_cmd::cargo::cargo_bin("gyrolat");
    let mut child = std::process::Command::new(bin)
        .args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, libc::SIGINT);
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(!out.exists());
}
