//! Trade studies: shards and merge, Slurm job arrays, the example study.

use std::path::Path;

use assert_cmd::Command;

fn gyrolat() -> Command {
    Command::cargo_bin("gyrolat").unwrap()
}

/// Issue 6, done-when: 8 latitudes × 5 azimuths, with a swept parameter.
const STUDY: &str = r#"
seed = 7
trials = 3000
estimators = ["eq7", "eq9", "eq2"]
[grid]
lat_deg = [-70, -40, -10, 0, 15, 35, 55, 80]
az_deg = { from = 0, to = 320, step = 80 }
[sensor]
bias_deg_h = 30
scale_factor = [1.2, 0.8]
noise_deg_h = 0.02
[calibration]
bias_error_deg_h = 0.01
"#;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(cfg: &Path, out: &Path, shard: Option<&str>) {
    let mut c = gyrolat();
    c.args(["sweep", "--config"]).arg(cfg).arg("--out").arg(out);
    if let Some(s) = shard {
        c.args(["--shard", s]);
    }
    c.env_remove("SLURM_ARRAY_TASK_ID").assert().success();
}

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap()
}

/// Every file of two outputs is identical, the manifest up to its `run` block.
fn same_outputs(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b));
    for n in names(a) {
        if n == "manifest.json" {
            let (mut ma, mut mb) = (manifest(a), manifest(b));
            ma.as_object_mut().unwrap().remove("run");
            mb.as_object_mut().unwrap().remove("run");
            assert_eq!(ma, mb, "manifest outside its run block");
        } else {
            assert!(
                std::fs::read(a.join(&n)).unwrap() == std::fs::read(b.join(&n)).unwrap(),
                "{n} differs"
            );
        }
    }
}

#[test]
fn merged_shards_equal_the_unsharded_run_byte_for_byte() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(d.path(), "study.toml", STUDY);
    let whole = d.path().join("whole");
    sweep(&cfg, &whole, None);
    let csv = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 8 * 5 * 2 * 3,
        "rows: cells × estimators"
    );
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains(",sensor.scale_factor,"),
        "a column for the swept parameter"
    );
    let shards: Vec<_> = (1..=3).map(|k| d.path().join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        sweep(&cfg, s, Some(&format!("{}/3", k + 1)));
    }
    let merged = d.path().join("merged");
    gyrolat()
        .args(["merge", "--out"])
        .arg(&merged)
        .args(&shards)
        .assert()
        .success();
    same_outputs(&whole, &merged);
    // One plot per estimator and azimuth (tests/plots.rs checks them).
    assert!(
        whole
            .join("sweep_eq7_sensor_scale_factor__az_deg_80.svg")
            .exists()
    );

    // Missing, duplicated, foreign: exit 2, one line, nothing written.
    let other = write(
        d.path(),
        "other.toml",
        &STUDY.replace("seed = 7", "seed = 8"),
    );
    let foreign = d.path().join("foreign");
    sweep(&other, &foreign, Some("2/3"));
    let bad = d.path().join("bad");
    for (dirs, msg) in [
        (vec![&shards[0], &shards[1]], "shard 3/3: missing"),
        (
            vec![&shards[0], &shards[1], &shards[1], &shards[2]],
            "given twice",
        ),
        (vec![&shards[0], &foreign, &shards[2]], "another study"),
        (vec![&shards[0], &whole], "is not a shard"),
    ] {
        let out = gyrolat()
            .args(["merge", "--out"])
            .arg(&bad)
            .args(dirs)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(msg) && err.trim_end().lines().count() == 1,
            "{err}"
        );
        assert!(!bad.exists());
    }
}

#[test]
fn slurm_variables_select_the_same_shard_as_the_flag() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(d.path(), "study.toml", STUDY);
    let (flag, env) = (d.path().join("flag"), d.path().join("env"));
    sweep(&cfg, &flag, Some("2/4"));
    // An array --array=10-13: task 11 is the second of four.
    gyrolat()
        .args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&env)
        .env("SLURM_ARRAY_TASK_ID", "11")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .assert()
        .success();
    same_outputs(&flag, &env);
    assert_eq!(manifest(&env)["shard"], serde_json::json!({"k": 2, "n": 4}));
    let out = gyrolat()
        .args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(d.path().join("x"))
        .env("SLURM_ARRAY_TASK_ID", "3")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .env("SLURM_ARRAY_TASK_MIN", "10")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        let out = gyrolat()
            .args(["sweep", "--config"])
            .arg(&cfg)
            .args(["--shard", bad, "--out"])
            .arg(d.path().join("y"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--shard"), "{err}");
    }
}

#[test]
fn example_config_parses_and_runs() {
    let d = tempfile::tempdir().unwrap();
    let out = gyrolat().arg("example-config").output().unwrap();
    assert!(out.status.success());
    let cfg = write(
        d.path(),
        "study.toml",
        &String::from_utf8(out.stdout).unwrap(),
    );
    let res = d.path().join("res");
    sweep(&cfg, &res, None);
    let csv = std::fs::read_to_string(res.join("sweep.csv")).unwrap();
    let head = csv.lines().next().unwrap();
    assert!(head.contains("sensor.noise_deg_h"), "{head}");
    let col = head
        .split(',')
        .position(|c| c == "sensor.noise_deg_h")
        .unwrap();
    let values: std::collections::BTreeSet<String> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().to_string())
        .collect();
    assert_eq!(values.len(), 5, "the swept parameter varies");
    let m = manifest(&res);
    assert!(m["config_hash"].as_str().unwrap().len() == 16 && m["version"].is_string());
    let svgs = std::fs::read_dir(&res)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert_eq!(svgs, 4, "one plot per estimator");
}

/// A shard manifest edited by hand (K > N, N = 0) is bad input, not a panic.
#[test]
fn merge_rejects_malformed_shards() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(d.path(), "study.toml", STUDY);
    let s1 = d.path().join("s1");
    sweep(&cfg, &s1, Some("1/2"));
    let m = std::fs::read_to_string(s1.join("manifest.json")).unwrap();
    for bad in [r#""k": 3,"#, r#""k": 0,"#] {
        std::fs::write(s1.join("manifest.json"), m.replace(r#""k": 1,"#, bad)).unwrap();
        let out = gyrolat()
            .args(["merge", "--out"])
            .arg(d.path().join("m"))
            .arg(&s1)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("invalid shard"), "{err}");
    }
    std::fs::write(
        s1.join("manifest.json"),
        m.replace(r#""n": 2"#, r#""n": 0"#),
    )
    .unwrap();
    let out = gyrolat()
        .args(["merge", "--out"])
        .arg(d.path().join("m"))
        .arg(&s1)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn slurm_step_arrays() {
    use gyrolat::studies::sweep::Shard;
    let env = |id: &'static str| {
        move |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some(id.to_string()),
            "SLURM_ARRAY_TASK_COUNT" => Some("4".into()),
            "SLURM_ARRAY_TASK_MIN" => Some("1".into()),
            "SLURM_ARRAY_TASK_STEP" => Some("2".into()),
            _ => None,
        }
    };
    // --array=1-7:2 runs tasks 1, 3, 5, 7.
    assert_eq!(
        Shard::from_slurm(env("5")).unwrap(),
        Some(Shard { k: 3, n: 4 })
    );
    assert!(Shard::from_slurm(env("4")).is_err());
}

/// Rerunning into the same folder with other estimators leaves no stale plot.
#[test]
fn rerun_removes_stale_plots() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let a = write(d.path(), "a.toml", STUDY);
    sweep(&a, &out, None);
    assert!(
        out.join("sweep_eq2_sensor_scale_factor__az_deg_0.svg")
            .exists()
    );
    let b = write(
        d.path(),
        "b.toml",
        &STUDY.replace(
            r#"estimators = ["eq7", "eq9", "eq2"]"#,
            r#"estimators = ["eq9"]"#,
        ),
    );
    sweep(&b, &out, None);
    let mut svgs: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    svgs.sort();
    let want: Vec<String> = [0, 160, 240, 320, 80]
        .iter()
        .map(|az| format!("sweep_eq9_sensor_scale_factor__az_deg_{az}.svg"))
        .collect();
    assert_eq!(svgs, want);
}

/// The rows of a study given as TOML, computed in-process.
fn study_rows(
    text: &str,
) -> (
    gyrolat::studies::spec::Study,
    Vec<gyrolat::studies::sweep::Row>,
) {
    use gyrolat::io::study_file::StudyFile;
    use gyrolat::studies::sweep;
    let study = StudyFile::parse(text, "t").unwrap().study(true).unwrap();
    let plan = sweep::Plan::new(&study, study.n_cells(), 1, None);
    let swept = sweep::run(&study, None, &plan, &gyrolat::engine::Control::default()).unwrap();
    (study, swept.rows)
}

/// Issue 18: `first_order_in_ci` has a stated false-alarm rate. At small noise
/// (σ_U/(kU) = 1e-3, where first order's σ is right to ~1e-6 relative),
/// 200 cells × 2 estimators flag no row: the test is Bonferroni-corrected
/// to 5 % family-wise, so a run like this one flags anything with at most
/// 5 % probability. The plain 95 % interval (the old rule) misses first
/// order in about 20 of these 400 rows; P(none) = 0.95⁴⁰⁰ ≈ 1e-9, so this
/// test fails for the old rule. Seed fixed.
#[test]
fn first_order_flags_raise_no_false_alarm_at_small_noise() {
    let text = "seed = 3\ntrials = 4000\nestimators = [\"eq7\", \"eq9\"]\n[grid]\nlat_deg = { from = -76, to = 76, step = 8 }\naz_deg = { from = 0, to = 324, step = 36 }\n[sensor]\nscale_factor = 1.3\nnoise_deg_h = 0.019552\n";
    let (study, rows) = study_rows(text);
    assert_eq!(study.n_cells(), 200);
    assert_eq!(rows.len(), 400);
    let flagged: Vec<_> = rows
        .iter()
        .filter(|r| r.first_order_in_ci == Some(false))
        .map(|r| (r.estimator, r.lat_deg, r.az_deg))
        .collect();
    assert!(flagged.is_empty(), "false alarms: {flagged:?}");
    assert!(rows.iter().all(|r| r.first_order_in_ci.is_some()));
    let plain_misses = rows
        .iter()
        .filter(|r| {
            let l = r.first_order_std_deg.unwrap();
            l < r.mc_std_lo_deg.unwrap() || l > r.mc_std_hi_deg.unwrap()
        })
        .count();
    assert!(
        (5..=40).contains(&plain_misses),
        "the plain 95 % interval misses {plain_misses} of 400"
    );
    // Each row at 1.25e-4 two-sided: |z| > 3.836.
    assert!((gyrolat::studies::sweep::flag_test(&study).z - 3.8361).abs() < 1e-3);
}

/// At large noise (σ_U/(kU) = 0.05) the flags mark where first order
/// fails: every row whose Monte Carlo σ is more than 10 % from first order
/// (over 10 standard errors at 2·10⁴ trials) is flagged, and no row within
/// 2 standard errors of it is.
#[test]
fn first_order_flags_mark_where_it_fails_at_large_noise() {
    let text = "seed = 5\ntrials = 20000\nestimators = [\"eq7\", \"eq9\"]\n[grid]\nlat_deg = [0, 30, 60, 75, 80, 85]\naz_deg = [0, 45, 90]\n[sensor]\nscale_factor = 1.3\nnoise_deg_h = 0.9776\n";
    let (study, rows) = study_rows(text);
    let (mut fails, mut holds) = (0, 0);
    // The expected error (noise-free + second order) against the Monte Carlo
    // mean where second order is valid (σ/(kU cos φ) ≤ 0.06): within 5
    // standard errors (p ≈ 6e-7 each), where the bias is up to ~7 of them.
    let mut biased = 0;
    for r in rows.iter().filter(|r| r.lat_deg <= 30.0) {
        let (m, se, e) = (
            r.mc_mean_deg.unwrap(),
            r.mc_mean_se_deg.unwrap(),
            r.expected_mean_deg.unwrap(),
        );
        assert!(
            (m - e).abs() < 5.0 * se,
            "{} at ({}, {}): mean {m} ± {se} vs {e}",
            r.estimator,
            r.lat_deg,
            r.az_deg
        );
        assert_eq!(
            e,
            r.noise_free_err_deg.unwrap() + r.second_order_mean_deg.unwrap()
        );
        biased += usize::from(e.abs() > 3.0 * se);
    }
    assert!(biased >= 3, "{biased} rows with a visible bias");
    let csv = String::from_utf8(gyrolat::io::csv::sweep(&study, &rows).unwrap()).unwrap();
    assert!(
        csv.lines().next().unwrap().ends_with(
            ",published_std_deg,first_order_in_ci,second_order_mean_deg,expected_mean_deg"
        )
    );
    for r in &rows {
        let (s, l) = (r.mc_std_deg.unwrap(), r.first_order_std_deg.unwrap());
        let se = (r.mc_std_hi_deg.unwrap() - r.mc_std_lo_deg.unwrap()) / (2.0 * 1.96);
        let flag = r.first_order_in_ci.unwrap();
        if (s / l - 1.0).abs() > 0.10 {
            fails += 1;
            assert!(
                !flag,
                "{} at ({}, {}): σ {s} vs {l}, not flagged",
                r.estimator, r.lat_deg, r.az_deg
            );
        }
        if (s - l).abs() < 2.0 * se {
            holds += 1;
            assert!(
                flag,
                "{} at ({}, {}): σ {s} vs {l} flagged",
                r.estimator, r.lat_deg, r.az_deg
            );
        }
    }
    assert!(
        fails >= 4 && holds >= 4,
        "{fails} failing and {holds} holding rows"
    );
}
