//! The test harness itself can fail: the checks of `tests/common` refuse
//! what they should refuse, the study builder writes what gyrolat reads,
//! and the full disk and memory limits the tests impose take effect. A
//! helper that could not fail would make every test that uses it pass.

use crate::common;

use common::cli::*;
use common::study::Study;

#[test]
#[should_panic(expected = "expected exit 2")]
fn assert_refused_fails_on_a_success() {
    assert_refused(&run(["presets"]), &"presets", "presets", None);
}

#[test]
#[should_panic(expected = "on the first line of stderr")]
fn assert_refused_fails_when_the_key_is_not_named() {
    let o = run(["point", "--lat", "95"]);
    assert_refused(&o, &"--lat 95", "--no-such-flag", None);
}

#[test]
#[should_panic(expected = "expected exit 0")]
fn assert_success_fails_on_a_refusal() {
    assert_success(&run(["point", "--lat", "95"]), &"--lat 95");
}

/// The builder's TOML is the study the test means: gyrolat reads it back
/// (`point --json` reports the values set), and nested tables, arrays and
/// `[[sensors]]` come out as the format has them.
#[test]
fn the_study_builder_writes_what_gyrolat_reads() {
    let s = Study::new()
        .set("trials", 10)
        .set("seed", 7)
        .set("sensor.bias_deg_h", 12.5)
        .set("scan.kind", "ring")
        .set("scan.ring_positions", 8)
        .set("scan.vertical", false)
        .set("schedule.dwell_factors", vec![1, 1, 1, 1, 1, 1, 1, 1])
        .other_sensor(&[("az_deg", 90.0), ("elev_deg", 0.0)]);
    let text = s.text();
    assert!(text.contains("[sensor]\nbias_deg_h = 12.5\n"), "{text}");
    assert!(text.contains("[[sensors]]\naz_deg = 90.0\n"), "{text}");
    let d = tempfile::tempdir().unwrap();
    let cfg = s.write(d.path(), "s.toml");
    let v = point_json(&["--lat", "45", "--config", cfg.to_str().unwrap()]);
    assert_eq!(v["seed"], 7);
    assert_eq!(v["trials"], 10);
    assert_eq!(v["bias_deg_h"], 12.5);
    // 8 positions, each read by the two sensors.
    assert_eq!(v["readings"].as_array().unwrap().len(), 16);
}

/// The full disk the tests play: under a 1 KiB file-size limit a run that
/// writes more fails (exit 1, "File too large"), and with room it does not.
#[test]
fn the_file_size_limit_takes_effect() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("f");
    let mut c = std_gyrolat();
    c.args([
        "samples",
        "--hours",
        "0.1",
        "--rate-hz",
        "1",
        "--scans",
        "0",
    ])
    .arg("--out")
    .arg(&out);
    limit_file_size(&mut c, 1024);
    let o = assert_cmd::Command::from_std(c)
        .timeout(DEADLINE)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
}

/// The memory limit the tests impose: a sweep that needs more than the
/// child may map is refused for its memory.
#[test]
fn the_memory_limit_takes_effect() {
    let d = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("trials", 10)
        .set("estimators", vec!["eq7", "eq9"])
        .set(
            "grid.lat_deg",
            toml::Value::try_from(std::collections::BTreeMap::from([
                ("from", -80),
                ("to", 80),
                ("count", 1000),
            ]))
            .unwrap(),
        )
        .set(
            "grid.az_deg",
            toml::Value::try_from(std::collections::BTreeMap::from([
                ("from", 0),
                ("to", 359),
                ("count", 1000),
            ]))
            .unwrap(),
        )
        .write(d.path(), "big.toml");
    let mut c = std_gyrolat();
    c.args(["sweep", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(d.path().join("o"));
    limit_memory(&mut c, 1 << 30);
    let o = assert_cmd::Command::from_std(c)
        .timeout(DEADLINE)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(first_line(&stderr(&o)).contains("memory"), "{}", stderr(&o));
}
