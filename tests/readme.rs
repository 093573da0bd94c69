//! Issue 19: every number README.md quotes from the committed `results/`
//! is the number there. Each quoted sentence is formatted here from the
//! results' JSON, with the README's rounding, and must appear in the README
//! verbatim (line breaks and spaces aside); a rerun that changes a number
//! fails this test until the README says the new one.

use std::fs;
use std::path::Path;

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md with every run of white space one space, as it reads.
fn readme() -> String {
    let text = fs::read_to_string(root().join("README.md")).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn json(path: &str) -> Value {
    serde_json::from_str(&fs::read_to_string(root().join("results").join(path)).unwrap()).unwrap()
}

/// A dwell as the README writes it: to 100 s from 1000 s (with a thin
/// space of thousands, `11 400`), to 10 s below.
fn dwell(s: f64) -> String {
    if s >= 1000.0 {
        let h = (s / 100.0).round() as u64 * 100;
        format!("{} {:03}", h / 1000, h % 1000)
    } else {
        format!("{}", (s / 10.0).round() as u64 * 10)
    }
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn assert_quoted(readme: &str, sentence: &str) {
    assert!(
        readme.contains(sentence),
        "README.md should say, from results/: \"{sentence}\""
    );
}

#[test]
fn dwell_numbers_are_the_results() {
    let d = json("dwell_tactical_fog/dwell.json");
    let s = d["summary"].as_array().unwrap();
    let by = |name: &str| s.iter().find(|e| e["estimator"] == name).unwrap();
    let (az, lat) = (by("eq7"), by("eq9"));
    assert!(
        az["dwell_for_target_s"].is_null(),
        "the README says (7) never reaches 0.1°"
    );
    let mc = &az["mc_std_at_optimum_deg"];
    let r = readme();
    assert_quoted(
        &r,
        &format!(
            "azimuth (7) reaches its least σ = {:.3}° at {} s per position (Monte Carlo {:.3}° [{:.3}, {:.3}]) and never 0.1°",
            f(az, "min_std_deg"),
            dwell(f(az, "optimum_dwell_s")),
            f(mc, "std_deg"),
            f(mc, "lo_deg"),
            f(mc, "hi_deg"),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "latitude (9) reaches 0.1° at {} s and its least σ = {:.3}° at {} s",
            dwell(f(lat, "dwell_for_target_s")),
            f(lat, "min_std_deg"),
            dwell(f(lat, "optimum_dwell_s")),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "({:.2}° at {} s and {:.2}° at {} s)",
            f(az, "min_rms_deg"),
            dwell(f(az, "rms_optimum_dwell_s")),
            f(lat, "min_rms_deg"),
            dwell(f(lat, "rms_optimum_dwell_s")),
        ),
    );
}

#[test]
fn sample_level_numbers_are_the_results() {
    let s = json("samples_tactical_fog/samples.json");
    let e = &s["relative_error"];
    let pct = |key: &str| format!("{:+.2} %", 100.0 * f(e, key));
    assert_quoted(
        &readme(),
        &format!(
            "recovers ARW to {}, bias instability to {}, its correlation time to {} and rate random walk to {}",
            pct("arw_deg_rt_h"),
            pct("bias_instability_deg_h"),
            pct("correlation_time_s"),
            pct("rrw_deg_h_rt_h"),
        ),
    );
}

/// The formatting itself, so that a wrong rounding cannot pass unseen.
#[test]
fn dwell_rounding() {
    assert_eq!(dwell(11406.18), "11 400");
    assert_eq!(dwell(5783.19), "5 800");
    assert_eq!(dwell(13756.2), "13 800");
    assert_eq!(dwell(2338.5), "2 300");
    assert_eq!(dwell(815.9), "820");
    assert_eq!(dwell(1049.0), "1 000");
}
