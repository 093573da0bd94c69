//! The command line: outputs, JSON shape, exit statuses.

use crate::common;

use common::cli::{assert_refused, estimator, gyrolat, json_of, write};
use common::study::Study;

#[test]
fn fig2_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    gyrolat()
        .args(["fig2", "--trials", "300", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    for f in [
        "fig2a.svg",
        "fig2b.svg",
        "fig2a_ratios.svg",
        "fig2b_ratios.svg",
        "fig2_validity.svg",
        "fig2.csv",
        "manifest.json",
        "report.md",
    ] {
        assert!(dir.path().join(f).metadata().unwrap().len() > 100, "{f}");
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap()).unwrap();
    for k in [
        "version",
        "config",
        "seed",
        "trials_per_cell",
        "threads",
        "wall_s",
        "trials_per_s",
    ] {
        assert!(!m[k].is_null(), "manifest.{k}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

/// `fig2` writes Fig. 2 alone; `reproduce` (the main job) writes Fig. 2 at
/// the top level, the same bytes, and each sensor study in its folder, with
/// the report's section on them.
#[test]
fn reproduce_writes_fig2_and_the_sensor_studies() {
    let (fig, all) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (cmd, dir) in [("fig2", &fig), ("reproduce", &all)] {
        gyrolat()
            .args([cmd, "--trials", "300", "--out"])
            .arg(dir.path())
            .assert()
            .success();
    }
    assert!(!fig.path().join("dwell_tactical_fog").exists());
    for f in ["fig2.csv", "fig2a.svg", "fig2b_ratios.svg"] {
        assert_eq!(
            std::fs::read(fig.path().join(f)).unwrap(),
            std::fs::read(all.path().join(f)).unwrap(),
            "{f}"
        );
    }
    for f in [
        "dwell_tactical_fog/dwell.csv",
        "dwell_tactical_fog/dwell.svg",
        "dwell_tactical_fog/dwell.json",
        "dwell_tactical_fog/manifest.json",
        "samples_tactical_fog/allan.csv",
        "samples_tactical_fog/allan.svg",
        "samples_tactical_fog/samples.json",
        "samples_tactical_fog/manifest.json",
        "schemes_tactical_fog/schemes.csv",
        "schemes_tactical_fog/schemes.svg",
        "schemes_tactical_mems/schemes.json",
        "schemes_tactical_mems/schemes_search.csv",
    ] {
        assert!(all.path().join(f).metadata().unwrap().len() > 100, "{f}");
    }
    let report = std::fs::read_to_string(all.path().join("report.md")).unwrap();
    let fig_report = std::fs::read_to_string(fig.path().join("report.md")).unwrap();
    // The same Fig. 2 sections; each says which command wrote it, and
    // `fig2`'s that `reproduce` writes the whole.
    let between = |text: &str, from: &str, to: &str| {
        let a = text.find(from).unwrap();
        text[a..a + text[a..].find(to).unwrap()].to_string()
    };
    assert_eq!(
        between(&report, "## 1. Method", "## 7. "),
        between(&fig_report, "## 1. Method", "## Appendices")
    );
    assert!(report.contains("Written by `gyrolat reproduce`"));
    assert!(fig_report.contains("Written by `gyrolat fig2`"));
    assert!(fig_report.contains("`cargo run --release -- reproduce` writes the whole supplement"));
    assert!(report.contains("![dwell](dwell_tactical_fog/dwell.svg)"));
    assert!(report.contains("![schemes for tactical_mems](schemes_tactical_mems/schemes.svg)"));
    assert!(!fig_report.contains("tactical"));
}

/// Issue 2 and 3, done-when: noise 0, bias 500 °/h, k = 2.5 gives |mean
/// error| ≤ 1e-9° for (5), (7), (9) in both hemispheres and all quadrants;
/// with noise, the same seed gives the same numbers and another seed others.
#[test]
fn point_json() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("sensor.bias_deg_h", 500.0)
        .set("sensor.scale_factor", 2.5)
        .set("sensor.noise_deg_h", 0.0)
        .write(dir.path(), "c.toml");
    for (lat, az) in [
        ("37", "123"),
        ("-37", "123"),
        ("37", "-57"),
        ("-12", "200"),
        ("60", "-100"),
    ] {
        let out = gyrolat()
            .args([
                "point", "--lat", lat, "--az", az, "--json", "--trials", "1000", "--config",
            ])
            .arg(&cfg)
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for e in v["estimators"].as_array().unwrap() {
            for k in [
                "estimator",
                "quantity",
                "mc_mean_deg",
                "mc_std_deg",
                "first_order_std_deg",
            ] {
                assert!(e.get(k).is_some(), "{k}");
            }
            if ["eq5", "eq7", "eq9"].contains(&e["estimator"].as_str().unwrap()) {
                assert!(
                    e["mc_mean_deg"].as_f64().unwrap().abs() <= 1e-9,
                    "{lat} {az} {e}"
                );
            }
        }
    }
    let run = |seed: &str| {
        let out = gyrolat()
            .args([
                "point",
                "--lat",
                "45",
                "--az",
                "30",
                "--noise-deg-h",
                "0.02",
                "--trials",
                "20000",
                "--json",
                "--seed",
                seed,
            ])
            .output()
            .unwrap();
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["estimators"][3]["mc_std_deg"].as_f64().unwrap()
    };
    assert_eq!(run("1"), run("1"));
    assert_ne!(run("1"), run("2"));
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[sensor]\nscale_factor = 0.0\n").unwrap();
    let unknown = dir.path().join("unknown.toml");
    std::fs::write(&unknown, "[sensor]\nbias = 1\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "point".into(),
                "--lat".into(),
                "91".into(),
                "--az".into(),
                "0".into(),
            ],
            "--lat",
        ),
        (
            vec![
                "point".into(),
                "--lat".into(),
                "10".into(),
                "--az".into(),
                "inf".into(),
            ],
            "--az",
        ),
        (
            vec![
                "point".into(),
                "--lat".into(),
                "10".into(),
                "--az".into(),
                "0".into(),
                "--config".into(),
                bad.display().to_string(),
            ],
            "sensor.scale_factor",
        ),
        (
            vec![
                "point".into(),
                "--lat".into(),
                "10".into(),
                "--az".into(),
                "0".into(),
                "--config".into(),
                unknown.display().to_string(),
            ],
            "bias",
        ),
        (
            vec![
                "point".into(),
                "--lat".into(),
                "10".into(),
                "--az".into(),
                "0".into(),
                "--config".into(),
                "/nonexistent.toml".into(),
            ],
            "/nonexistent.toml",
        ),
        (
            vec![
                "point".into(),
                "--lat".into(),
                "10".into(),
                "--az".into(),
                "0".into(),
                "--noise-deg-h".into(),
                "-1".into(),
            ],
            "--noise-deg-h = -1",
        ),
        (
            vec![
                "fig2".into(),
                "--trials".into(),
                "0".into(),
                "--out".into(),
                dir.path().join("o").display().to_string(),
            ],
            "--trials",
        ),
    ];
    for (args, key) in cases {
        let out = gyrolat().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    assert!(
        !dir.path().join("o").exists(),
        "no output for a rejected run"
    );
}

/// Issue 4, done-when: at held-out locations in both hemispheres and all
/// quadrants, `point --json` gives `first_order_std_deg` for (5), (7), (9) equal
/// to the independent closed forms (1e-4 relative) and a Monte Carlo
/// `std_deg` within 5 standard errors of it (p ≈ 6e-7 each by chance);
/// and `second_order_mean_deg` for (7), (9) equal to theirs.
#[test]
fn point_json_first_order_against_closed_forms() {
    use common::closed_forms as cf;
    let k = 1.7;
    let u_deg_h = 7.292_115e-5_f64.to_degrees() * 3600.0;
    let noise = 1e-3 * k * u_deg_h;
    for (lat, az) in [(23.5, 47.0), (-41.0, 133.0), (58.0, -112.0), (-7.0, -20.0)] {
        let out = gyrolat()
            .args([
                "point",
                "--json",
                "--trials",
                "200000",
                "--bias-deg-h",
                "80",
                "--scale-factor",
                &k.to_string(),
            ])
            .args([
                "--noise-deg-h",
                &noise.to_string(),
                "--lat",
                &lat.to_string(),
                "--az",
                &az.to_string(),
            ])
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let (p, a) = (f64::to_radians(lat), f64::to_radians(az));
        // Issue 18: the second-order mean error equals the independent
        // closed forms, (σ/(kU))²·g radians, to 1e-6 relative (the noise
        // passes through the command line's decimal digits).
        for (name, g) in [
            ("eq7", common::second_order::eq7_bias_normalised(lat, az)),
            ("eq9", common::second_order::eq9_bias_normalised(lat, az)),
        ] {
            let e = v["estimators"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["estimator"] == name)
                .unwrap();
            let so = e["second_order_mean_deg"].as_f64().unwrap();
            let want = (1e-6 * g).to_degrees();
            assert!(
                (so / want - 1.0).abs() < 1e-6,
                "{name} at ({lat}, {az}): {so} vs {want}"
            );
            let nf = e["noise_free_err_deg"].as_f64().unwrap();
            assert_eq!(e["expected_mean_deg"].as_f64().unwrap(), nf + so);
        }
        for (name, want) in [
            ("eq5", cf::sigma_eq5(p, a)),
            ("eq7", cf::sigma_eq7(p, a)),
            ("eq9", cf::sigma_eq9(p, a)),
        ] {
            let e = v["estimators"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["estimator"] == name)
                .unwrap();
            let lin = e["first_order_std_deg"].as_f64().unwrap();
            let want = (want * 1e-3).to_degrees();
            assert!(
                (lin / want - 1.0).abs() < 1e-4,
                "{name} at ({lat}, {az}): {lin} vs {want}"
            );
            let sd = e["mc_std_deg"].as_f64().unwrap();
            let se = (e["mc_std_hi_deg"].as_f64().unwrap() - e["mc_std_lo_deg"].as_f64().unwrap())
                / (2.0 * 1.96);
            assert!(
                (sd - lin).abs() < 5.0 * se,
                "{name} at ({lat}, {az}): MC {sd} vs {lin}"
            );
        }
    }
}

/// Argument errors: the first line is complete (it names what is missing
/// or wrong); clap's suggestion and the usage follow on the next lines. With
/// no command, the help.
#[test]
fn argument_errors_name_the_flag_on_their_first_line() {
    let first = |args: &[&str]| {
        let out = gyrolat().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = first(&["point", "--az", "45"]);
    let line = e.lines().next().unwrap();
    assert!(line.contains("--lat"), "{e}");
    let e = first(&["fig2", "--trails", "10"]);
    let mut lines = e.lines();
    assert!(lines.next().unwrap().contains("'--trails'"), "{e}");
    let rest: String = lines.collect();
    assert!(rest.contains("--trials") && rest.contains("--help"), "{e}");
    let e = first(&[]);
    assert!(
        e.contains("Usage") && e.contains("reproduce") && e.contains("estimate"),
        "{e}"
    );
}

/// Issue 19, item 2: a run that cannot show anything says why and names
/// the flag to use. `dwell` without a rate noise is refused (exit 2,
/// nothing written), naming per-reading noise where that is what was
/// given; `point` without any random error warns that σ = 0 is no finding.
#[test]
fn degenerate_runs_say_why() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, says) in [
        (vec![], None),
        (
            vec!["--noise-deg-h", "0.02"],
            Some("--noise-deg-h is the σ of one reading"),
        ),
    ] {
        let out = gyrolat()
            .args(["dwell", "--lat", "50", "--target-deg", "0.1", "--out"])
            .arg(dir.path().join("d"))
            .args(&extra)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        let first = err.lines().next().unwrap();
        assert!(
            first.contains("no error of the sensor depends on the dwell"),
            "{first}"
        );
        if let Some(s) = says {
            assert!(first.contains(s), "{first}");
        }
        assert!(err.contains("--preset"), "{err}");
        assert!(!dir.path().join("d").exists(), "nothing written");
    }
    let out = gyrolat()
        .args(["point", "--lat", "45", "--az", "30", "--trials", "500"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("warning: no random error is set") && err.contains("--noise-deg-h"),
        "{err}"
    );
    let out = gyrolat()
        .args([
            "point",
            "--lat",
            "45",
            "--az",
            "30",
            "--trials",
            "500",
            "--noise-deg-h",
            "0.02",
        ])
        .output()
        .unwrap();
    assert!(!String::from_utf8(out.stderr).unwrap().contains("warning"));
}

/// Issue 19, item 13: `point`'s table has the RMS and the published σ the
/// JSON has, and at the pole it says why eq8's numbers are what they are.
#[test]
fn point_table_has_rms_published_and_the_pole() {
    let run = |lat: &str| {
        let out = gyrolat()
            .args([
                "point",
                "--lat",
                lat,
                "--az",
                "30",
                "--trials",
                "2000",
                "--noise-deg-h",
                "0.0195",
            ])
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let text = run("45");
    let head = text.lines().find(|l| l.starts_with("estimator")).unwrap();
    let cols: Vec<&str> = head.split_whitespace().rev().take(4).collect();
    assert_eq!(
        cols,
        ["undefined", "published°", "1st-order°", "rms°"],
        "{head}"
    );
    let json: serde_json::Value = serde_json::from_slice(
        &gyrolat()
            .args([
                "point",
                "--lat",
                "45",
                "--az",
                "30",
                "--trials",
                "2000",
                "--noise-deg-h",
                "0.0195",
                "--json",
            ])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let eq7 = text.lines().find(|l| l.starts_with("eq7 ")).unwrap();
    // Read from the end: undefined, published, first order, RMS.
    let f: Vec<&str> = eq7.split_whitespace().rev().collect();
    let (rms, publ) = (3, 1);
    let e = json["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["estimator"] == "eq7")
        .unwrap();
    let close = |s: &str, v: f64| (s.parse::<f64>().unwrap() / v - 1.0).abs() < 1e-3;
    assert!(close(f[rms], e["mc_rms_deg"].as_f64().unwrap()), "{eq7}");
    assert!(
        close(f[publ], e["published_std_deg"].as_f64().unwrap()),
        "{eq7}"
    );
    assert!(!text.contains("at the pole"));
    assert!(run("90").contains("at the pole") && run("-90").contains("eq8's arctangent"));
}

/// Issue 19, item 12: `dwell` and `samples` manifests record every
/// argument of the run, and their JSON names its fields (no bare arrays).
#[test]
fn small_manifests_record_every_argument() {
    let dir = tempfile::tempdir().unwrap();
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    gyrolat()
        .args([
            "dwell",
            "--lat",
            "50",
            "--az",
            "20",
            "--preset",
            "tactical_fog",
            "--target-deg",
            "0.2",
        ])
        .args([
            "--points",
            "12",
            "--mc-every",
            "5",
            "--trials",
            "300",
            "--out",
        ])
        .arg(dir.path().join("d"))
        .assert()
        .success();
    let m = read(&dir.path().join("d/manifest.json"));
    let a = &m["arguments"];
    assert_eq!(
        (a["lat_deg"].as_f64(), a["az_deg"].as_f64()),
        (Some(50.0), Some(20.0)),
        "{m}"
    );
    assert_eq!(
        (a["target_deg"].as_f64(), a["points"].as_u64()),
        (Some(0.2), Some(12))
    );
    let d = read(&dir.path().join("d/dwell.json"));
    let at = &d["summary"][0]["mc_at_optimum"];
    assert!(
        at["mc_std_deg"].as_f64().unwrap() > 0.0
            && at["mc_std_lo_deg"].as_f64() < at["mc_std_hi_deg"].as_f64(),
        "{at}"
    );
    gyrolat()
        .args([
            "samples",
            "--preset",
            "tactical_fog",
            "--rate-hz",
            "2",
            "--hours",
            "0.5",
            "--scans",
            "20",
        ])
        .args(["--lat", "40", "--out"])
        .arg(dir.path().join("s"))
        .assert()
        .success();
    let m = read(&dir.path().join("s/manifest.json"));
    let a = &m["arguments"];
    assert_eq!(
        (
            a["rate_hz"].as_f64(),
            a["hours"].as_f64(),
            a["lat_deg"].as_f64()
        ),
        (Some(2.0), Some(0.5), Some(40.0)),
        "{m}"
    );
    let s = read(&dir.path().join("s/samples.json"));
    let mode = &s["modes"][0];
    for k in [
        "mc_mean_deg",
        "mc_mean_se_deg",
        "mc_std_deg",
        "mc_std_lo_deg",
        "mc_std_hi_deg",
    ] {
        assert!(
            mode["samples"][k].is_number() && mode["readings"][k].is_number(),
            "{k}: {mode}"
        );
    }
}

/// Issue 19, items 3 and 4: `sweep` takes `--trials` and `--seed` like the
/// other commands (the manifest records the study as run), and `--dry-run`
/// prints the run's size, memory and estimated time and writes nothing.
#[test]
fn sweep_overrides_and_dry_run() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("seed", 1)
        .set("trials", 100_000)
        .set("grid.lat_deg", vec![10, 50])
        .set("grid.az_deg", vec![30])
        .set("sensor.noise_deg_h", 0.02)
        .write(dir.path(), "s.toml");
    let out = gyrolat()
        .args(["sweep", "--dry-run", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("2 cells x 100000 trials = 200000 trials") && text.contains(" s on "),
        "{text}"
    );
    assert!(!dir.path().join("o").exists(), "a dry run writes nothing");
    gyrolat()
        .args(["sweep", "--trials", "500", "--seed", "7", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .success();
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("o/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        (m["trials_per_cell"].as_u64(), m["seed"].as_u64()),
        (Some(500), Some(7)),
        "{m}"
    );
    // Item 12: cells.json describes itself and each cell's coordinates;
    // the noise-free error is a number, not serde's {"Ok": …}.
    let text = std::fs::read_to_string(dir.path().join("o/cells.json")).unwrap();
    assert!(!text.contains("\"Ok\""), "{text}");
    let c: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(c["units"], "rad");
    assert!(
        c["about"]
            .as_str()
            .unwrap()
            .contains("m2 = sum (x - mean)^2")
    );
    let cells = c["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2);
    assert_eq!(
        (cells[1]["lat_deg"].as_f64(), cells[1]["az_deg"].as_f64()),
        (Some(50.0), Some(30.0))
    );
    assert!(cells[1]["estimators"][0]["noise_free_error"].is_number());
    // `--trials 0` is first order only, as in point, dwell and schemes:
    // every row has its first-order σ and no Monte Carlo; a negative count
    // is refused.
    let out = gyrolat()
        .args(["sweep", "--trials", "0", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("fo"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let mut rows = csv::Reader::from_path(dir.path().join("fo/sweep.csv")).unwrap();
    let head = rows.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    for r in rows.records() {
        let r = r.unwrap();
        assert_eq!(&r[col("trials")], "0");
        assert_eq!(&r[col("mc_std_deg")], "");
        assert!(r[col("first_order_std_deg")].parse::<f64>().unwrap() > 0.0);
    }
    let out = gyrolat()
        .args(["sweep", "--trials", "-1", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .starts_with("gyrolat: --trials = -1")
    );
}

/// Issue 27, item 5: a scan's shape keys sweep like every numeric
/// parameter — a carousel over its rate, sample rate and duration, a
/// maytag scan over its flips — each cell's first order the closed form
/// of its own shape; a bad value in a list is refused naming its key, and
/// `point` takes one value per key.
#[test]
fn scan_shape_keys_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let carousel = "estimators = [\"carousel_az\"]\n\
                    [grid]\nlat_deg = 40\naz_deg = 0\n\
                    [sensor]\narw_deg_rt_h = 0.01\n\
                    [scan]\nkind = \"carousel\"\nrate_deg_s = [3, 6]\n\
                    [schedule]\nsample_rate_hz = [1, 2]\nduration_s = { from = 120, to = 360, step = 120 }\n";
    let cfg = write(dir.path(), "c.toml", carousel);
    let out = gyrolat()
        .args(["sweep", "--trials", "0", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("car"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let mut rows = csv::Reader::from_path(dir.path().join("car/sweep.csv")).unwrap();
    let head = rows.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (mut n, u) = (0, 7.292_115e-5_f64);
    for r in rows.records() {
        let r = r.unwrap();
        let num = |k: &str| r[col(k)].parse::<f64>().unwrap();
        let (w, fs, t) = (
            num("scan.rate_deg_s"),
            num("schedule.sample_rate_hz"),
            num("schedule.duration_s"),
        );
        // N·√(2/T) / (U cos φ · sinc(s/2)), s the sweep of one sample.
        let x = (w / fs / 2.0).to_radians();
        let arw = 0.01_f64.to_radians() / 60.0;
        let want = arw * (2.0 / t).sqrt() / (u * 40f64.to_radians().cos() * x.sin() / x);
        let got = num("first_order_std_deg").to_radians();
        assert!(
            (got / want - 1.0).abs() < 1e-4,
            "{w} {fs} {t}: {got} vs {want}"
        );
        n += 1;
    }
    assert_eq!(n, 2 * 2 * 3);
    let maytag = "estimators = [\"two_pos_az\"]\n\
                  [grid]\nlat_deg = 40\naz_deg = 30\n[sensor]\nnoise_deg_h = 0.01\n\
                  [scan]\nkind = \"maytag\"\nflips = [1, 3, 5]\n";
    let cfg = write(dir.path(), "m.toml", maytag);
    let out = gyrolat()
        .args(["sweep", "--trials", "0", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("may"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let mut rows = csv::Reader::from_path(dir.path().join("may/sweep.csv")).unwrap();
    let head = rows.headers().unwrap().clone();
    let (f, sd) = (
        head.iter().position(|h| h == "scan.flips").unwrap(),
        head.iter()
            .position(|h| h == "first_order_std_deg")
            .unwrap(),
    );
    // Flips + 1 readings of equal noise: σ falls as 1/√(flips + 1).
    let sds: Vec<(f64, f64)> = rows
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[f].parse().unwrap(), r[sd].parse().unwrap())
        })
        .collect();
    assert_eq!(sds.len(), 3);
    for &(flips, s) in &sds {
        let ratio = s / sds[0].1 * ((flips + 1.0) / 2.0_f64).sqrt();
        assert!((ratio - 1.0).abs() < 1e-9, "{flips}: {ratio}");
    }
    for (body, key) in [
        (maytag.replace("[1, 3, 5]", "[1, 2.5]"), "scan.flips"),
        (carousel.replace("[3, 6]", "[3, 0]"), "scan.rate_deg_s"),
        (
            carousel.replace("step = 120", "step = 0.25"),
            "schedule.duration_s",
        ),
    ] {
        let cfg = write(dir.path(), "bad.toml", &body);
        let out = gyrolat()
            .args(["sweep", "--dry-run", "--config"])
            .arg(&cfg)
            .output()
            .unwrap();
        assert_refused(&out, &body, key, None);
    }
    let out = gyrolat()
        .args(["point", "--lat", "40", "--trials", "0", "--config"])
        .arg(dir.path().join("c.toml"))
        .output()
        .unwrap();
    assert_refused(&out, &carousel, "scan.rate_deg_s", None);
}

/// Issue 19, item 3: shell completions and a man page from clap's own
/// description, naming every command.
#[test]
fn completions_and_man_page() {
    for shell in ["bash", "zsh", "fish"] {
        let out = gyrolat().args(["completions", shell]).output().unwrap();
        assert!(out.status.success(), "{shell}");
        let text = String::from_utf8(out.stdout).unwrap();
        for cmd in ["reproduce", "sweep", "dwell", "allan", "estimate"] {
            assert!(text.contains(cmd), "{shell}: {cmd}");
        }
    }
    let out = gyrolat().arg("man").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with(".ie") || text.contains(".TH gyrolat"),
        "{}",
        &text[..200.min(text.len())]
    );
    assert!(text.contains("reproduce") && text.contains("sweep"));
    assert!(
        text.contains("gyrolat\\-sweep(1)"),
        "the main page cites the command's page"
    );
    let out = gyrolat().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    // Issue 25 item 8: the page it cites, per command, printed or written.
    let out = gyrolat().args(["man", "sweep"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains(".TH gyrolat-sweep 1") && text.contains("dry\\-run"),
        "{}",
        &text[..300.min(text.len())]
    );
    let d = tempfile::tempdir().unwrap();
    let out = gyrolat()
        .args(["man", "--out"])
        .arg(d.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    for page in [
        "gyrolat.1",
        "gyrolat-sweep.1",
        "gyrolat-reproduce.1",
        "gyrolat-man.1",
    ] {
        assert!(d.path().join(page).is_file(), "{page}");
    }
    let out = gyrolat().args(["man", "nosuch"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.lines()
            .next()
            .unwrap()
            .contains("man COMMAND = nosuch: not a command; one of reproduce"),
        "{err}"
    );
}

/// Issue 19, item 4: the main job and `fig2` take `--dry-run` too: the
/// trials and a time from a measured probe, nothing written.
#[test]
fn reproduce_dry_run_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for cmd in ["reproduce", "fig2"] {
        let out = gyrolat()
            .args([cmd, "--dry-run", "--trials", "1000", "--out"])
            .arg(dir.path().join(cmd))
            .output()
            .unwrap();
        assert!(out.status.success(), "{cmd}");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("602 cells x 1000 trials = 602000 trials") && text.contains("trials/s"),
            "{text}"
        );
        assert_eq!(
            text.contains("sensor studies"),
            cmd == "reproduce",
            "{text}"
        );
        assert!(!dir.path().join(cmd).exists());
    }
}

/// Issue 37 item 3: `schemes --dry-run` prints the set-ups it would try
/// (the carousel's turn search counted as the run goes), its time on this
/// machine and its cells' memory, and writes nothing; the set-ups it counts
/// are those the run tries (`schemes_search.csv`, plus one a scheme
/// without a free parameter).
#[test]
fn schemes_dry_run_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let args = [
        "schemes",
        "--lat",
        "45",
        "--preset",
        "tactical_fog",
        "--budget-s",
        "600",
        "--sample-rate-hz",
        "0.5",
        "--trials",
        "200",
    ];
    let o = gyrolat()
        .args(args)
        .arg("--dry-run")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.starts_with("schemes --dry-run: ")
            && text.contains("s of work")
            && text.contains("nothing written"),
        "{text}"
    );
    assert!(!out.exists());
    let counted: usize = text
        .split(" set-ups")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    let o = gyrolat()
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let searched = std::fs::read_to_string(out.join("schemes_search.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // two_position, paper4 and paper6 have one set-up each and no search rows.
    assert_eq!(counted, searched + 3, "{text}");
}

/// Earth rate in °/h, and the σ of a reading that averages an angle random
/// walk `arw` (°/√h) over `dwell_s` seconds: `ARW/√T`, T in hours (°/h).
const U_DEG_H: f64 = 7.292_115e-5 * 180.0 / std::f64::consts::PI * 3600.0;
fn arw_sigma_deg_h(arw: f64, dwell_s: f64) -> f64 {
    arw / (dwell_s / 3600.0).sqrt()
}

/// Issue 16, item 1: `point --config` runs the study's `[scan]` along its
/// `[schedule]`. An 8 + 2 ring with up and down dwelling twice as long:
/// ten readings, the schedule's dwells, and `lsq_az` with the first-order σ
/// of the ring, σ_U·√(2/8)/(kU cos φ) (the horizontal readings are
/// orthogonal to the vertical ones, so the long vertical dwells leave it
/// alone), σ_U = ARW/√T.
#[test]
fn point_runs_the_study_scan_and_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("trials", 2000)
        .set("sensor.bias_deg_h", 30)
        .set("sensor.arw_deg_rt_h", 0.002)
        .set("scan.kind", "ring")
        .set("scan.ring_positions", 8)
        .set("scan.vertical", true)
        .set("schedule.dwell_s", 150)
        .set("schedule.dwell_factors", vec![1, 1, 1, 1, 1, 1, 1, 1, 2, 2])
        .write(dir.path(), "ring.toml");
    let (lat, az) = (39.9f64, 250.0);
    let out = gyrolat()
        .args([
            "point", "--lat", "39.9", "--az", "250", "--json", "--config",
        ])
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let readings = v["readings"].as_array().unwrap();
    assert_eq!(readings.len(), 10);
    assert_eq!(readings[1]["az_offset_deg"].as_f64(), Some(45.0));
    assert_eq!(
        readings[1]["position"].as_u64(),
        Some(0),
        "45° is none of the paper's"
    );
    let dwell: Vec<f64> = v["schedule"]["dwell_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(dwell, [[150.0; 8].as_slice(), &[300.0, 300.0]].concat());
    let sigma_u = arw_sigma_deg_h(0.002, 150.0);
    let want = (sigma_u * (2.0f64 / 8.0).sqrt() / (U_DEG_H * lat.to_radians().cos())).to_degrees();
    let lin = estimator(&v, "lsq_az")["first_order_std_deg"]
        .as_f64()
        .unwrap();
    assert!(
        (lin / want - 1.0).abs() < 1e-9,
        "lsq_az {lin} vs {want} at A = {az}"
    );
    // The paper's estimators read the ring's positions 0°, 90°, 180°, 270°, up, down.
    assert!(
        estimator(&v, "eq7")["first_order_std_deg"]
            .as_f64()
            .unwrap()
            > lin
    );
    // Every estimator reads the ring but the carousel's.
    let unavailable: Vec<&str> = v["unavailable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u["estimator"].as_str().unwrap())
        .collect();
    assert_eq!(unavailable, ["carousel_az"]);
}

/// Issue 16, item 1: `dwell --config` runs the study's scan: over an 8 + 2
/// ring with white ARW, `lsq_az`'s first-order σ at every dwell T is
/// (ARW/√T)·√(2/8)/(kU cos φ).
#[test]
fn dwell_runs_the_study_scan() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("estimators", vec!["lsq_az"])
        .set("sensor.arw_deg_rt_h", 0.002)
        .set("scan.kind", "ring")
        .set("scan.ring_positions", 8)
        .write(dir.path(), "ring.toml");
    let out = dir.path().join("out");
    let o = gyrolat()
        .args([
            "dwell",
            "--lat",
            "-52",
            "--az",
            "100",
            "--points",
            "5",
            "--mc-every",
            "0",
        ])
        .args(["--min-dwell-s", "10", "--max-dwell-s", "1000", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("dwell.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |k: &str| head.iter().position(|h| *h == k).unwrap();
    let (t, s) = (col("dwell_s"), col("first_order_std_deg"));
    let mut n = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let (t, s): (f64, f64) = (f[t].parse().unwrap(), f[s].parse().unwrap());
        let want = (arw_sigma_deg_h(0.002, t) * 0.5 / (U_DEG_H * (-52f64).to_radians().cos()))
            .to_degrees();
        assert!((s / want - 1.0).abs() < 1e-9, "at {t} s: {s} vs {want}");
        n += 1;
    }
    assert_eq!(n, 5);
}

/// Runs `point --json` with `args` and the study `text`; the parsed output.
fn point_with_study(dir: &std::path::Path, text: &str, args: &[&str]) -> serde_json::Value {
    let cfg = write(dir, "study.toml", text);
    let out = gyrolat()
        .args(["point", "--json", "--config"])
        .arg(&cfg)
        .args(args)
        .output()
        .unwrap();
    json_of(&out, &args)
}

/// Issue 16, done-when of item 2: `point --lat 39.9 --az 90 --config
/// two.toml --json` with ARW 0.002 °/√h and 150 s per position gives
/// `two_pos_az` the first-order σ σ_U/(√2 kU cos φ), σ_U = ARW/√T (T in
/// hours), to 1e-9 relative; the Monte Carlo σ (10⁵ trials, fixed seed)
/// within 5 standard errors of it (p ≈ 6e-7 by chance). The scan as
/// `kind = "two_position"` and as custom positions 0° and 180° gives the
/// same; `eq2` is served too, the estimators that need other positions are
/// listed as unavailable with the reason.
#[test]
fn point_two_position_scan_done_when() {
    let dir = tempfile::tempdir().unwrap();
    let (lat, k) = (39.9f64, 1.0);
    let want = (arw_sigma_deg_h(0.002, 150.0)
        / (2f64.sqrt() * k * U_DEG_H * lat.to_radians().cos()))
    .to_degrees();
    let mut stds = Vec::new();
    for scan in [
        "kind = \"two_position\"",
        "kind = \"custom\"\npositions = [[0, 0], [180, 0]]",
    ] {
        let text = format!(
            "trials = 100000\nseed = 7\n[sensor]\nbias_deg_h = 12\narw_deg_rt_h = 0.002\n\
             [scan]\n{scan}\n[schedule]\ndwell_s = 150\n"
        );
        let v = point_with_study(dir.path(), &text, &["--lat", "39.9", "--az", "90"]);
        assert_eq!(v["readings"].as_array().unwrap().len(), 2);
        let e = estimator(&v, "two_pos_az");
        let lin = e["first_order_std_deg"].as_f64().unwrap();
        assert!((lin / want - 1.0).abs() < 1e-9, "{scan}: {lin} vs {want}");
        let sd = e["mc_std_deg"].as_f64().unwrap();
        let se = (e["mc_std_hi_deg"].as_f64().unwrap() - e["mc_std_lo_deg"].as_f64().unwrap())
            / (2.0 * 1.96);
        assert!(
            (sd - lin).abs() < 5.0 * se,
            "{scan}: MC {sd} vs {lin}, se {se}"
        );
        eprintln!(
            "two_pos_az at 39.9°, 90°: first order {lin}°, closed form {want}°, MC {sd}° (z = {:.2})",
            (sd - lin) / se
        );
        stds.push(sd);
        let _ = estimator(&v, "eq2");
        let unavailable: Vec<&str> = v["unavailable"]
            .as_array()
            .unwrap()
            .iter()
            .map(|u| u["estimator"].as_str().unwrap())
            .collect();
        for name in ["eq7", "eq9", "lsq_az", "lsq_lat"] {
            assert!(unavailable.contains(&name), "{name}: {unavailable:?}");
        }
    }
    assert_eq!(stds[0], stds[1], "the same scan, the same draws");
}

/// Issue 16, item 3: a horizontal ring of 8 (no up, no down) gives `lsq_az`
/// with σ = σ_U·√(2/8)/(kU cos φ) (first order to 1e-9; Monte Carlo within
/// 5 standard errors), and lists `lsq_lat` as unavailable, saying it needs
/// out-of-plane positions; a sweep that asks for it is refused, exit 2,
/// with that reason on one line.
#[test]
fn horizontal_ring_gives_the_azimuth_alone() {
    let dir = tempfile::tempdir().unwrap();
    let k = 1.4;
    let sigma_u = 0.01;
    let text = format!(
        "trials = 100000\n[sensor]\nbias_deg_h = -40\nscale_factor = {k}\nnoise_deg_h = {sigma_u}\n\
         [scan]\nkind = \"ring\"\nring_positions = 8\nvertical = false\n"
    );
    for (lat, az) in [(-33.0f64, 200.0), (61.0, 75.0)] {
        let v = point_with_study(
            dir.path(),
            &text,
            &["--lat", &lat.to_string(), "--az", &az.to_string()],
        );
        let want = (sigma_u * 0.5 / (k * U_DEG_H * lat.to_radians().cos())).to_degrees();
        let e = estimator(&v, "lsq_az");
        let lin = e["first_order_std_deg"].as_f64().unwrap();
        assert!(
            (lin / want - 1.0).abs() < 1e-9,
            "({lat}, {az}): {lin} vs {want}"
        );
        let sd = e["mc_std_deg"].as_f64().unwrap();
        let se = (e["mc_std_hi_deg"].as_f64().unwrap() - e["mc_std_lo_deg"].as_f64().unwrap())
            / (2.0 * 1.96);
        assert!(
            (sd - lin).abs() < 5.0 * se,
            "({lat}, {az}): MC {sd} vs {lin}"
        );
        eprintln!(
            "lsq_az ring 8 at ({lat}, {az}): first order {lin}°, closed form {want}°, MC {sd}° (z = {:.2})",
            (sd - lin) / se
        );
        let lsq_lat = v["unavailable"]
            .as_array()
            .unwrap()
            .iter()
            .find(|u| u["estimator"] == "lsq_lat")
            .unwrap();
        let why = lsq_lat["reason"].as_str().unwrap();
        assert!(why.contains("tilted, up or down"), "{why}");
    }
    let cfg = dir.path().join("sweep.toml");
    std::fs::write(
        &cfg,
        format!(
            "estimators = [\"lsq_az\", \"lsq_lat\"]\n[grid]\nlat_deg = 10\naz_deg = 0\n{}",
            &text[text.find("[sensor]").unwrap()..]
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = gyrolat()
        .args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let line = err.lines().next().unwrap();
    assert!(
        line.contains("estimators = lsq_lat") && line.contains("tilted, up or down"),
        "{err}"
    );
    assert!(!out.join("sweep.csv").exists());
}

/// Issue 16, item 9: the angle random walk as a datasheet's noise density,
/// `sensor.arw_deg_s_rt_hz` (°/s/√Hz = °/√s = 60 °/√h), is the same sensor
/// as `arw_deg_rt_h` 60 times larger, and as the flag `--arw-deg-rt-h`:
/// equal `sensor_errors` and equal numbers. Both keys at once are refused,
/// exit 2, one line naming both; so is a negative density, by its key.
#[test]
fn arw_as_a_noise_density_and_as_a_flag() {
    let dir = tempfile::tempdir().unwrap();
    let tail = "[schedule]\ndwell_s = 100\n";
    let args = ["--lat", "20", "--az", "30", "--trials", "3000"];
    // 1e-3 °/s/√Hz = 0.06 °/√h (a tactical MEMS gyro's order).
    let density = point_with_study(
        dir.path(),
        &format!("[sensor]\narw_deg_s_rt_hz = 0.001\n{tail}"),
        &args,
    );
    let direct = point_with_study(
        dir.path(),
        &format!("[sensor]\narw_deg_rt_h = 0.06\n{tail}"),
        &args,
    );
    let flag = point_with_study(
        dir.path(),
        tail,
        &[&args[..], &["--arw-deg-rt-h", "0.06"]].concat(),
    );
    let arw = density["sensor_errors"]["arw_deg_rt_h"].as_f64().unwrap();
    assert!((arw / 0.06 - 1.0).abs() < 1e-15, "{arw}");
    for v in [&direct, &flag] {
        assert_eq!(v["sensor_errors"]["arw_deg_rt_h"].as_f64().unwrap(), 0.06);
        for name in ["eq7", "eq9"] {
            let (a, b) = (estimator(&density, name), estimator(v, name));
            for key in ["first_order_std_deg", "mc_std_deg"] {
                let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
                assert!((x / y - 1.0).abs() < 1e-12, "{name} {key}: {x} vs {y}");
            }
        }
    }
    for (text, keys) in [
        (
            "[sensor]\narw_deg_s_rt_hz = 0.001\narw_deg_rt_h = 0.06\n",
            &["sensor.arw_deg_s_rt_hz", "sensor.arw_deg_rt_h"][..],
        ),
        (
            "[sensor]\narw_deg_s_rt_hz = -0.001\n",
            &["sensor.arw_deg_s_rt_hz = -0.001"][..],
        ),
    ] {
        let cfg = write(dir.path(), "bad.toml", text);
        for cmd in ["point", "dwell"] {
            let out = dir.path().join("out");
            let o = gyrolat()
                .args([cmd, "--lat", "20", "--config"])
                .arg(&cfg)
                .args(["--az", "30", "--trials", "10"])
                .args(if cmd == "dwell" {
                    vec!["--out".to_string(), out.display().to_string()]
                } else {
                    vec![]
                })
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd} {text}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            for k in keys {
                assert!(err.contains(k), "{cmd}: {k} not in {err}");
            }
            assert!(!out.exists());
        }
    }
}

/// Issue 19, item 3: `point` takes `--estimators` and `--out` like the
/// other commands; the chosen estimators' numbers are those of the full
/// run (one random stream per reading), `--out` writes what `--json`
/// prints, and an estimator the scan cannot serve is refused.
#[test]
fn point_estimators_and_out() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "point",
        "--lat",
        "45",
        "--az",
        "30",
        "--noise-deg-h",
        "0.02",
        "--trials",
        "3000",
    ];
    let json = |extra: &[&str]| -> serde_json::Value {
        let o = gyrolat()
            .args(base)
            .args(extra)
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{extra:?}");
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let all = json(&[]);
    let some = json(&[
        "--estimators",
        "lsq_az,eq7",
        "--out",
        dir.path().join("p").to_str().unwrap(),
    ]);
    let names: Vec<&str> = some["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["estimator"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["lsq_az", "eq7"]);
    for e in some["estimators"].as_array().unwrap() {
        let same = all["estimators"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["estimator"] == e["estimator"])
            .unwrap();
        assert_eq!(e["mc_std_deg"], same["mc_std_deg"], "{}", e["estimator"]);
    }
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("p/point.json")).unwrap()).unwrap();
    assert_eq!(written, some);
    assert!(dir.path().join("p/point.txt").exists() && dir.path().join("p/manifest.json").exists());
    let o = gyrolat()
        .args(base)
        .args(["--estimators", "eq99"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8(o.stderr).unwrap().contains("eq99"));
}

/// `allan` and `estimate` take `--threads` like every command that
/// computes: `--threads 1` runs, `--threads 0` is refused naming the flag.
#[test]
fn allan_and_estimate_take_threads() {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("r.txt");
    let lines: String = (0..2000)
        .map(|i| format!("{}\n", ((i * 7919) % 101) as f64 * 1e-3))
        .collect();
    std::fs::write(&record, lines).unwrap();
    let allan = |threads: &str| {
        gyrolat()
            .args([
                "allan",
                "--rate-hz",
                "10",
                "--bootstrap",
                "2",
                "--threads",
                threads,
                "--input",
            ])
            .arg(&record)
            .arg("--out")
            .arg(dir.path().join(format!("a{threads}")))
            .output()
            .unwrap()
    };
    assert!(allan("1").status.success());
    let o = allan("0");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8(o.stderr)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .contains("--threads")
    );
    let o = gyrolat()
        .args(["estimate", "--threads", "0", "--readings"])
        .arg(&record)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8(o.stderr)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .contains("--threads")
    );
}

/// Issue 16 item 8, done-when: `schemes` writes its CSV (the issue's
/// columns and the scheme's parameters), the ranking SVG, the search, the
/// JSON and a text table, with at least five schemes; the carousel and
/// maytag rows carry their parameters, and the chosen split is the best of
/// the search.
#[test]
fn schemes_writes_the_comparison() {
    let dir = tempfile::tempdir().unwrap();
    let out = gyrolat()
        .args([
            "schemes",
            "--lat",
            "45",
            "--preset",
            "tactical_fog",
            "--budget-s",
            "600",
            "--sample-rate-hz",
            "0.5",
            "--trials",
            "2000",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(dir.path().join("schemes.txt")).unwrap()
    );
    let mut rd = csv::Reader::from_path(dir.path().join("schemes.csv")).unwrap();
    let head: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    for k in [
        "scheme",
        "estimator",
        "quantity",
        "first_order_std_deg",
        "first_order_rms_deg",
        "mc_std_deg",
        "mc_std_lo_deg",
        "mc_std_hi_deg",
        "dwell_s",
        "flips",
        "ring_positions",
        "turns",
        "rate_deg_s",
        "first_order_median_rms_deg",
    ] {
        assert!(head.iter().any(|h| h == k), "column {k} in {head:?}");
    }
    let col = |k: &str| head.iter().position(|h| h == k).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    let schemes: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| &r[col("scheme")]).collect();
    assert!(schemes.len() >= 5, "{schemes:?}");
    let row = |s: &str, e: &str| {
        rows.iter()
            .find(|r| &r[col("scheme")] == s && &r[col("estimator")] == e)
            .unwrap_or_else(|| panic!("{s} {e}"))
    };
    assert!(!row("carousel", "carousel_az")[col("turns")].is_empty());
    let flips: f64 = row("maytag", "two_pos_az")[col("flips")].parse().unwrap();
    // Monte Carlo agrees with first order here (σ ≪ 1 rad): within 5 SE
    // of its own interval for every row.
    for r in &rows {
        let v = |k: &str| r[col(k)].parse::<f64>().unwrap();
        let (lo, hi, mc, lin) = (
            v("mc_std_lo_deg"),
            v("mc_std_hi_deg"),
            v("mc_std_deg"),
            v("first_order_std_deg"),
        );
        let z = (mc - lin) / ((hi - lo) / (2.0 * 1.96));
        assert!(
            z.abs() < 5.0,
            "{} {}: z = {z}",
            &r[col("scheme")],
            &r[col("estimator")]
        );
    }
    // The chosen flips minimise the search's median RMS.
    let mut sr = csv::Reader::from_path(dir.path().join("schemes_search.csv")).unwrap();
    let best = sr
        .records()
        .map(Result::unwrap)
        .filter(|r| &r[0] == "maytag")
        .map(|r| (r[2].parse::<f64>().unwrap(), r[4].parse::<f64>().unwrap()))
        .fold((0.0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    assert_eq!(best.0, flips);
    let svg = std::fs::read_to_string(dir.path().join("schemes.svg")).unwrap();
    assert!(svg.contains("carousel · carousel_az") && svg.contains("latitude error"));
}

/// A budget whose samples are twice a candidate number of turns (128 s at
/// 0.5 Hz: 64 samples, 32 turns would sweep 180° a sample) runs: that
/// carousel is not a candidate.
#[test]
fn schemes_skips_a_degenerate_carousel() {
    let dir = tempfile::tempdir().unwrap();
    gyrolat()
        .args([
            "schemes",
            "--lat",
            "45",
            "--preset",
            "tactical_fog",
            "--budget-s",
            "128",
            "--sample-rate-hz",
            "0.5",
            "--trials",
            "0",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success();
}

/// Bad input to `schemes` is refused with exit 2 and a first line naming
/// the flag, and nothing is written.
#[test]
fn schemes_refuses_bad_input() {
    for (args, needle) in [
        (vec!["--budget-s", "0"], "--budget-s"),
        (
            vec!["--budget-s", "5", "--sample-rate-hz", "0.1"],
            "--budget-s",
        ),
        (vec!["--budget-s", "1e300"], "--budget-s"),
        (vec!["--budget-s", "600", "--az", "200"], "--az"),
        (
            vec!["--budget-s", "600", "--sample-rate-hz", "-1"],
            "--sample-rate-hz",
        ),
        (vec!["--budget-s", "600", "--lat", "91"], "--lat"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = gyrolat()
            .args(["schemes", "--lat", "45", "--preset", "tactical_fog"])
            .args(&args)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.lines().next().unwrap().contains(needle),
            "{args:?}: {err}"
        );
        assert!(!dir.path().join("o").join("schemes.csv").exists());
    }
}

/// Carousel and maytag study files: the keys of each kind are refused on
/// the others and their values checked, naming the key.
#[test]
fn moving_scan_keys_are_checked() {
    for (body, key) in [
        ("[scan]\nkind = \"paper\"\nflips = 3\n", "scan.flips"),
        ("[scan]\nkind = \"maytag\"\n", "scan.flips"),
        ("[scan]\nkind = \"maytag\"\nflips = 0\n", "scan.flips"),
        (
            "[scan]\nkind = \"carousel\"\n[schedule]\nsample_rate_hz = 1\nduration_s = 60\n",
            "scan.rate_deg_s",
        ),
        (
            "[scan]\nkind = \"carousel\"\nrate_deg_s = 6\n[schedule]\nsample_rate_hz = 1\nduration_s = 60.5\n",
            "schedule.duration_s",
        ),
        (
            "[scan]\nkind = \"carousel\"\nrate_deg_s = 6\n[schedule]\nsample_rate_hz = 1e6\nduration_s = 50000\n",
            "schedule.duration_s",
        ),
        (
            "[scan]\nkind = \"carousel\"\nrate_deg_s = 600\n[schedule]\nsample_rate_hz = 1\nduration_s = 60\n",
            "scan.rate_deg_s",
        ),
        (
            "[scan]\nkind = \"carousel\"\nrate_deg_s = 6\n[schedule]\nsample_rate_hz = 1\nduration_s = 60\ndwell_s = 5\n",
            "schedule.dwell_s",
        ),
        (
            "[scan]\nkind = \"ring\"\nrate_deg_s = 6\n",
            "scan.rate_deg_s",
        ),
        // 180° a sample: the mid-angles point two ways only.
        (
            "[scan]\nkind = \"carousel\"\nrate_deg_s = 180\n[schedule]\nsample_rate_hz = 1\nduration_s = 60\n",
            "scan.rate_deg_s",
        ),
    ] {
        point_refuses(&format!("[sensor]\narw_deg_rt_h = 0.01\n{body}"), key);
    }
}

/// `point` on a study file of `body` exits 2 with a first line naming `key`.
fn point_refuses(body: &str, key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "c.toml", body);
    let out = gyrolat()
        .args(["point", "--lat", "45", "--trials", "0", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert_refused(&out, &body, key, None);
}

/// Issue 16 item 5, done-when: a carousel with white ARW, through `point
/// --config`, reports `carousel_az` with the closed form's first-order σ
/// and Monte Carlo within 5 SE of it.
#[test]
fn point_carousel_matches_its_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let v = point_with_study(
        dir.path(),
        "trials = 20000\n[sensor]\narw_deg_rt_h = 0.002\n[scan]\nkind = \"carousel\"\nrate_deg_s = 1.2\n\
         [schedule]\nsample_rate_hz = 0.5\nduration_s = 600\n",
        &["--lat", "39.9", "--az", "90"],
    );
    let e = estimator(&v, "carousel_az");
    // σ_A = N·√(2/T)/(U cos φ · sinc(s/2)) = σ_U·√(2/n)/(U cos φ · sinc(s/2))
    // for n = 300 samples of 2 s, s = 2.4° per sample.
    let x = 0.5 * 2.4_f64.to_radians();
    let want = (arw_sigma_deg_h(0.002, 2.0) * (2.0_f64 / 300.0).sqrt()
        / (U_DEG_H * 39.9_f64.to_radians().cos() * (x.sin() / x)))
        .to_degrees();
    let lin = e["first_order_std_deg"].as_f64().unwrap();
    assert!((lin / want - 1.0).abs() < 1e-6, "{lin} vs {want}");
    let z = mc_std_z(e, want);
    assert!(z.abs() < 5.0, "z = {z}");
}

/// How many standard errors an estimator row's Monte Carlo σ lies from
/// `want` (its 95 % interval's half-width over 1.96 is one).
fn mc_std_z(e: &serde_json::Value, want: f64) -> f64 {
    let [lo, hi] = ["mc_std_lo_deg", "mc_std_hi_deg"].map(|k| e[k].as_f64().unwrap());
    (e["mc_std_deg"].as_f64().unwrap() - want) / ((hi - lo) / (2.0 * 1.96))
}

/// Issue 16 item 7: a two-sensor horizontal instrument (X and Y gyros on
/// one gimbal, `[[sensors]]` at table azimuth 90°, each with its own zero
/// offset, scale factor and white noise) on the paper's scan: `point`
/// reads 12 readings (position-major, sensor 0 then 1); least squares over
/// both sensors has a smaller azimuth σ than the X gyro alone, and the same
/// latitude σ (the Y gyro is horizontal in every position, and its own
/// unknown scale factor leaves it the direction of the horizontal rate, not
/// its size); Monte Carlo agrees with first order within 5 SE.
#[test]
fn two_sensor_instrument_from_a_study_file() {
    let dir = tempfile::tempdir().unwrap();
    let base = "trials = 40000\nestimators = [\"lsq_az\", \"lsq_lat\"]\n\
                [sensor]\nbias_deg_h = 30.0\nscale_factor = 1.2\nnoise_deg_h = 0.02\n";
    let two = format!(
        "{base}[[sensors]]\naz_deg = 90\nbias_deg_h = -12.0\nscale_factor = 0.9\nnoise_deg_h = 0.03\n"
    );
    let at = ["--lat", "-38", "--az", "117"];
    let (v1, v2) = (
        point_with_study(dir.path(), base, &at),
        point_with_study(dir.path(), &two, &at),
    );
    let readings = v2["readings"].as_array().unwrap();
    assert_eq!(readings.len(), 12);
    assert_eq!(readings[1]["sensor"], 1);
    assert_eq!(readings[2]["position"], 2);
    for name in ["lsq_az", "lsq_lat"] {
        let (a, b) = (estimator(&v1, name), estimator(&v2, name));
        let (lin, alone) = (
            b["first_order_std_deg"].as_f64().unwrap(),
            a["first_order_std_deg"].as_f64().unwrap(),
        );
        if name == "lsq_az" {
            assert!(lin < 0.97 * alone, "{name}: {lin} vs {alone}");
        } else {
            assert!((lin / alone - 1.0).abs() < 1e-9, "{name}: {lin} vs {alone}");
        }
        let z = mc_std_z(b, lin);
        assert!(z.abs() < 5.0, "{name}: z = {z}");
    }
}

/// Issue 27, done-when: two gyros, each with the tactical-FOG preset's
/// whole budget (correlated bias, random and non-linear scale factor,
/// g-sensitivity) on its own streams, and the gimbal's random indexing
/// shared: Monte Carlo within 5 SE of first order for both estimators,
/// and the budget and systematic errors per sensor under its table's name.
#[test]
fn two_tactical_fogs_with_their_own_errors() {
    let dir = tempfile::tempdir().unwrap();
    let body = "trials = 40000\nestimators = [\"lsq_az\", \"lsq_lat\"]\n\
                [sensor]\npreset = \"tactical_fog\"\n\
                [scan]\nkind = \"ring\"\nring_positions = 8\nindexing_noise_arcsec = 20\n\
                [[sensors]]\naz_deg = 90\nbias_deg_h = -12.0\nscale_factor = 0.9\n\
                preset = \"tactical_fog\"\ndrift_deg_h_per_h = 0.05\n";
    let v = point_with_study(dir.path(), body, &["--lat", "45", "--az", "30"]);
    assert_eq!(v["sensors"][0]["errors"]["drift_deg_h_per_h"], 0.05);
    assert_eq!(v["sensors"][0]["errors"]["rrw_deg_h_rt_h"], 0.01);
    for name in ["lsq_az", "lsq_lat"] {
        let e = estimator(&v, name);
        let lin = e["first_order_std_deg"].as_f64().unwrap();
        let z = mc_std_z(e, lin);
        assert!(z.abs() < 5.0, "{name}: z = {z} ({lin})");
        let sources: Vec<&str> = e["noise_budget"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["source"].as_str().unwrap())
            .collect();
        for s in [
            "sensor: angle random walk",
            "sensors[0]: bias instability",
            "indexing (random part)",
        ] {
            assert!(sources.contains(&s), "{name}: {sources:?}");
        }
        let keys: Vec<&str> = e["sensitivities"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["key"].as_str().unwrap())
            .collect();
        assert!(keys.contains(&"sensors[0].drift_deg_h_per_h"), "{keys:?}");
    }
}

/// `[[sensors]]` values are checked, naming the table and key: its
/// mounting, its noise, and every `[sensor]` error key it may give.
#[test]
fn other_sensors_are_checked() {
    // 302 positions × 16 sensors: more readings than a dense covariance may hold.
    let many_sensors = format!(
        "[scan]\nkind = \"ring\"\nring_positions = 300\n{}",
        "[[sensors]]\naz_deg = 90\n".repeat(15)
    );
    for (body, key) in [
        (
            "[[sensors]]\naz_deg = 90\nscale_factor = 0\n",
            "sensors[0].scale_factor",
        ),
        (
            "[[sensors]]\naz_deg = 90\nelev_deg = 95\n",
            "sensors[0].elev_deg",
        ),
        (
            "[[sensors]]\naz_deg = 90\nnoise_deg_h = -1\n",
            "sensors[0].noise_deg_h",
        ),
        ("[[sensors]]\naz_deg = 90\nspeed = 1\n", "speed"),
        (
            "[[sensors]]\naz_deg = 90\narw_deg_rt_h = -1\n",
            "sensors[0].arw_deg_rt_h",
        ),
        (
            "[[sensors]]\naz_deg = 90\ndrift_deg_h_per_h = [0.1, 0.2]\n",
            "sensors[0].drift_deg_h_per_h",
        ),
        (
            "[[sensors]]\naz_deg = 90\nbias_instability_deg_h = 0.1\ncorrelation_time_s = 0\n",
            "sensors[0].correlation_time_s",
        ),
        (
            "[[sensors]]\naz_deg = 90\npreset = \"nope\"\n",
            "sensors[0].preset",
        ),
        (
            "[[sensors]]\naz_deg = 90\narw_deg_s_rt_hz = 0.1\narw_deg_rt_h = 1\n",
            "sensors[0].arw_deg_s_rt_hz",
        ),
        (many_sensors.as_str(), "sensors"),
    ] {
        point_refuses(body, key);
    }
}
