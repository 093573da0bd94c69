//! The command line: outputs, JSON shape, exit statuses.

use assert_cmd::Command;

fn gyrolat() -> Command {
    Command::cargo_bin("gyrolat").unwrap()
}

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
    ] {
        assert!(all.path().join(f).metadata().unwrap().len() > 100, "{f}");
    }
    let report = std::fs::read_to_string(all.path().join("report.md")).unwrap();
    let fig_report = std::fs::read_to_string(fig.path().join("report.md")).unwrap();
    assert!(report.starts_with(&fig_report));
    assert!(report.contains("![dwell](dwell_tactical_fog/dwell.svg)"));
    assert!(!fig_report.contains("tactical"));
}

/// Issue 2 and 3, done-when: noise 0, bias 500 °/h, k = 2.5 gives |mean
/// error| ≤ 1e-9° for (5), (7), (9) in both hemispheres and all quadrants;
/// with noise, the same seed gives the same numbers and another seed others.
#[test]
fn point_json() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "[sensor]\nbias_deg_h = 500.0\nscale_factor = 2.5\nnoise_deg_h = 0.0\n",
    )
    .unwrap();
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
                "name",
                "quantity",
                "mean_err_deg",
                "std_deg",
                "linear_std_deg",
            ] {
                assert!(e.get(k).is_some(), "{k}");
            }
            if ["eq5", "eq7", "eq9"].contains(&e["name"].as_str().unwrap()) {
                assert!(
                    e["mean_err_deg"].as_f64().unwrap().abs() <= 1e-9,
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
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["estimators"][3]["std_deg"].as_f64().unwrap()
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
            "noise_deg_h",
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

mod common;

/// Issue 4, done-when: at held-out locations in both hemispheres and all
/// quadrants, `point --json` gives `linear_std_deg` for (5), (7), (9) equal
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
                .find(|e| e["name"] == name)
                .unwrap();
            let so = e["second_order_mean_deg"].as_f64().unwrap();
            let want = (1e-6 * g).to_degrees();
            assert!(
                (so / want - 1.0).abs() < 1e-6,
                "{name} at ({lat}, {az}): {so} vs {want}"
            );
            let nf = e["noise_free_err_deg"].as_f64().unwrap();
            assert_eq!(e["expected_err_deg"].as_f64().unwrap(), nf + so);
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
                .find(|e| e["name"] == name)
                .unwrap();
            let lin = e["linear_std_deg"].as_f64().unwrap();
            let want = (want * 1e-3).to_degrees();
            assert!(
                (lin / want - 1.0).abs() < 1e-4,
                "{name} at ({lat}, {az}): {lin} vs {want}"
            );
            let sd = e["std_deg"].as_f64().unwrap();
            let ci = e["std_ci95_deg"].as_array().unwrap();
            let se = (ci[1].as_f64().unwrap() - ci[0].as_f64().unwrap()) / (2.0 * 1.96);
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
    let e = first(&["point", "--lat", "45"]);
    let line = e.lines().next().unwrap();
    assert!(line.contains("--az"), "{e}");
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
        .find(|e| e["name"] == "eq7")
        .unwrap();
    let close = |s: &str, v: f64| (s.parse::<f64>().unwrap() / v - 1.0).abs() < 1e-3;
    assert!(close(f[rms], e["rms_deg"].as_f64().unwrap()), "{eq7}");
    assert!(
        close(f[publ], e["paper_std_deg"].as_f64().unwrap()),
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
    let at = &d["summary"][0]["mc_std_at_optimum_deg"];
    assert!(
        at["std_deg"].as_f64().unwrap() > 0.0 && at["lo_deg"].as_f64() < at["hi_deg"].as_f64(),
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
        "mean_deg",
        "mean_se_deg",
        "std_deg",
        "std_lo_deg",
        "std_hi_deg",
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
    let cfg = dir.path().join("s.toml");
    std::fs::write(&cfg, "seed = 1\ntrials = 100000\n[grid]\nlat_deg = [10, 50]\naz_deg = [30]\n[sensor]\nnoise_deg_h = 0.02\n").unwrap();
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
        text.contains("2 cells x 100000 trials = 200000 trials") && text.contains("trials/s"),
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
    let out = gyrolat()
        .args(["sweep", "--trials", "0", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .starts_with("gyrolat: --trials = 0")
    );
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
    let out = gyrolat().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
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
