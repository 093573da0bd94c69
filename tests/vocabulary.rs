//! Issue 25 item 1: one vocabulary. Every writer's columns (every CSV
//! header, the estimator rows of `point --json` and `estimate --json`) are
//! words of `gyrolat::io::vocabulary`, and README's table of columns lists
//! exactly those words with their meanings.

use crate::common;

use std::path::Path;

use common::cli::{run, write};
use gyrolat::io::vocabulary::{WORDS, is_word};

/// The header of every CSV file under `dir`.
fn csv_headers(dir: &Path) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "csv") {
                let mut r = csv::ReaderBuilder::new()
                    .comment(Some(b'#'))
                    .from_path(&p)
                    .unwrap();
                let head = r.headers().unwrap().iter().map(String::from).collect();
                out.push((p.display().to_string(), head));
            }
        }
    }
    out
}

fn ok(args: &[&str]) -> std::process::Output {
    let o = run(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {o:?}");
    o
}

fn row_keys(v: &serde_json::Value) -> Vec<String> {
    v["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|e| e.as_object().unwrap().keys().cloned().collect::<Vec<_>>())
        .collect()
}

#[test]
fn every_writer_uses_only_the_vocabulary() {
    let d = tempfile::tempdir().unwrap();
    let dir = |name: &str| d.path().join(name).display().to_string();
    let cfg = write(
        d.path(),
        "sweep.toml",
        "trials = 200\n[grid]\nlat_deg = [20, 50]\naz_deg = 30\n[sensor]\nbias_deg_h = 0.5\narw_deg_rt_h = [0.01, 0.02]\n[sensor.scale_factor]\nfrom = 1\nto = 1.1\ncount = 2\n",
    );
    ok(&[
        "sweep",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        &dir("sweep"),
    ]);
    ok(&[
        "dwell",
        "--preset",
        "tactical_fog",
        "--lat",
        "45",
        "--trials",
        "200",
        "--out",
        &dir("dwell"),
    ]);
    ok(&[
        "schemes",
        "--preset",
        "tactical_fog",
        "--lat",
        "45",
        "--budget-s",
        "600",
        "--sample-rate-hz",
        "0.5",
        "--trials",
        "200",
        "--out",
        &dir("schemes"),
    ]);
    ok(&[
        "schemes",
        "--preset",
        "tactical_fog",
        "--lat",
        "45",
        "--target-deg",
        "0.5",
        "--quantity",
        "azimuth",
        "--max-budget-s",
        "2000",
        "--sample-rate-hz",
        "0.5",
        "--max-rate-deg-s",
        "10",
        "--max-accel-deg-s2",
        "5",
        "--trials",
        "200",
        "--out",
        &dir("schemes_target"),
    ]);
    ok(&[
        "samples",
        "--preset",
        "tactical_fog",
        "--hours",
        "0.2",
        "--rate-hz",
        "1",
        "--scans",
        "50",
        "--out",
        &dir("samples"),
        "--write-scan",
        &dir("scan.csv"),
    ]);
    // A rate record in °/h and one in its own units.
    let mut rec = String::from("# white noise\n");
    let mut s: u64 = 5;
    for _ in 0..4000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        rec.push_str(&format!("{}\n", (s >> 40) as f64 / 1e6));
    }
    let r = write(d.path(), "rec.txt", &rec);
    ok(&[
        "allan",
        "--rate-hz",
        "10",
        "--bootstrap",
        "0",
        "--input",
        r.to_str().unwrap(),
        "--out",
        &dir("allan"),
    ]);
    ok(&[
        "allan",
        "--rate-hz",
        "10",
        "--bootstrap",
        "0",
        "--units",
        "none",
        "--input",
        r.to_str().unwrap(),
        "--out",
        &dir("allan_raw"),
    ]);
    let mut columns: Vec<(String, Vec<String>)> = csv_headers(d.path());
    columns.push((
        "fig2.csv".into(),
        gyrolat::io::csv::FIG2_COLUMNS
            .iter()
            .map(|c| c.to_string())
            .collect(),
    ));
    let point = ok(&[
        "point",
        "--lat",
        "45",
        "--preset",
        "tactical_fog",
        "--trials",
        "200",
        "--json",
    ]);
    columns.push((
        "point --json".into(),
        row_keys(&serde_json::from_slice(&point.stdout).unwrap()),
    ));
    let est = ok(&["estimate", "--readings", &dir("scan.csv"), "--json"]);
    columns.push((
        "estimate --json".into(),
        row_keys(&serde_json::from_slice(&est.stdout).unwrap()),
    ));
    for name in [
        "allan_raw/allan.csv",
        "allan/allan.csv",
        "sweep/sweep.csv",
        "dwell/dwell.csv",
        "schemes/schemes.csv",
        "schemes_target/schemes_time.csv",
        "schemes/schemes_budget.csv",
    ] {
        assert!(
            columns.iter().any(|(f, _)| f.ends_with(name)),
            "{name} not written"
        );
    }
    let swept = ["sensor.arw_deg_rt_h", "sensor.scale_factor"];
    for (file, head) in &columns {
        for c in head {
            assert!(
                is_word(c, &swept),
                "{file}: column {c} is no word of the vocabulary"
            );
        }
    }
}

/// README's table of columns: one row per word, in the vocabulary's order,
/// `| `name` | meaning |`.
#[test]
fn readme_documents_the_vocabulary() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let rows: Vec<&str> = readme
        .lines()
        .filter(|l| l.starts_with("| `") && l.contains("` | "))
        .collect();
    let want: Vec<String> = WORDS
        .iter()
        .map(|w| format!("| `{}` | {} |", w.name, w.meaning))
        .collect();
    let found: Vec<&str> = rows
        .iter()
        .copied()
        .filter(|l| {
            WORDS
                .iter()
                .any(|w| l.starts_with(&format!("| `{}` |", w.name)))
        })
        .collect();
    assert_eq!(
        found,
        want.iter().map(String::as_str).collect::<Vec<_>>(),
        "README's table of columns should be:\n{}",
        want.join("\n")
    );
}
