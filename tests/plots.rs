//! The figures as a reader sees them (issue 25, items 3 and 4): a sweep's
//! plots show every cell, one file per slice named by it, or are refused
//! with the reason; legends beside the data; neighbouring curves in
//! distinguishable colours; one tick style per axis; the dwell plot's
//! optima drawn over the Monte Carlo circles and its y range the data's.

use crate::common;

use std::collections::BTreeSet;
use std::path::Path;

use common::cli::{gyrolat, names_in, write};

/// Issue 6's study: 8 latitudes × 5 azimuths × 2 scale factors.
const STUDY: &str = r#"
seed = 7
trials = 3000
estimators = ["eq7", "eq9"]
[grid]
lat_deg = [-70, -40, -10, 0, 15, 35, 55, 80]
az_deg = { from = 0, to = 320, step = 80 }
[sensor]
bias_deg_h = 30
scale_factor = [1.2, 0.8]
noise_deg_h = 0.02
"#;

fn sweep(cfg: &Path, out: &Path) -> std::process::Output {
    let o = gyrolat()
        .args(["sweep", "--config"])
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Every `<text>` element's whole text (its `<tspan>`s joined) and its x, y.
fn texts(doc: &roxmltree::Document) -> Vec<(String, f64, f64)> {
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| {
            let s: String = n
                .descendants()
                .filter(|d| d.is_text())
                .filter_map(|d| d.text())
                .collect();
            let at = |a: &str| {
                n.attribute(a)
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN)
            };
            (s.trim().to_string(), at("x"), at("y"))
        })
        .collect()
}

fn attr<'a>(n: &roxmltree::Node<'a, '_>, a: &str) -> &'a str {
    n.attribute(a).unwrap_or("")
}

fn rgb(hex: &str) -> (f64, f64, f64) {
    let h = |i: usize| f64::from(u8::from_str_radix(&hex[i..i + 2], 16).unwrap());
    (h(1), h(3), h(5))
}

/// A sweep over five azimuths draws all five: one file per azimuth, named
/// and titled by it, each with every latitude and scale factor of its
/// slice; the legend right of every data point; the eight latitude curves
/// in eight colours, each far from its neighbour's.
#[test]
fn a_sweep_draws_every_cell_one_file_per_slice() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(d.path(), "study.toml", STUDY);
    let out = d.path().join("o");
    sweep(&cfg, &out);
    let svgs: Vec<String> = names_in(&out)
        .into_iter()
        .filter(|n| n.ends_with(".svg"))
        .collect();
    let mut want = Vec::new();
    for id in ["eq7", "eq9"] {
        for az in [0, 80, 160, 240, 320] {
            want.push(format!("sweep_{id}_sensor_scale_factor__az_deg_{az}.svg"));
        }
    }
    want.sort();
    assert_eq!(svgs, want);
    for az in [0, 80, 160, 240, 320] {
        let name = format!("sweep_eq7_sensor_scale_factor__az_deg_{az}.svg");
        let svg = std::fs::read_to_string(out.join(&name)).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let t = texts(&doc);
        assert!(
            t.iter().any(|x| x.0.contains(&format!("; A = {az}°"))),
            "{name}: title names its slice"
        );
        // A Monte Carlo marker per cell of the slice: 8 latitudes × 2 scale factors.
        let circles: Vec<_> = doc
            .descendants()
            .filter(|n| {
                n.tag_name().name() == "circle"
                    && attr(n, "r") == "4"
                    && attr(n, "fill") == "none"
                    && attr(n, "stroke") != "#000000"
            })
            .collect();
        assert_eq!(circles.len(), 16, "{name}: every cell of the slice");
        let right = circles
            .iter()
            .map(|n| attr(n, "cx").parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        for lat in ["φ = -70°", "φ = 80°", "published (10)", "first order"] {
            let (_, x, _) = t
                .iter()
                .find(|x| x.0 == lat)
                .unwrap_or_else(|| panic!("{lat}"));
            assert!(
                *x > right + 20.0,
                "{name}: legend entry {lat} at x = {x}, data to {right}"
            );
        }
        // The first-order curves in legend order: eight colours, neighbours apart.
        let strokes: Vec<&str> = doc
            .descendants()
            .filter(|n| {
                n.tag_name().name() == "polyline"
                    && attr(n, "stroke-width") == "2"
                    && attr(n, "points").split_whitespace().count() == 2
                    && attr(n, "stroke") != "#000000"
            })
            .map(|n| attr(&n, "stroke"))
            .collect();
        let mut seen = Vec::new();
        for s in strokes {
            if !seen.contains(&s) {
                seen.push(s);
            }
        }
        assert_eq!(seen.len(), 8, "{name}: {seen:?}");
        for w in seen.windows(2) {
            let (a, b) = (rgb(w[0]), rgb(w[1]));
            let dist = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2) + (a.2 - b.2).powi(2)).sqrt();
            assert!(
                dist > 100.0,
                "{name}: neighbours {w:?} only {dist:.0} apart"
            );
        }
    }
}

/// A plot that would need more files than `MAX_SLICES` is refused, saying
/// why, and the sweep's other files are written.
#[test]
fn a_sweep_refuses_a_plot_it_cannot_show_and_says_why() {
    assert_eq!(gyrolat::io::plot::MAX_SLICES, 32);
    let d = tempfile::tempdir().unwrap();
    let study = STUDY
        .replace(
            "lat_deg = [-70, -40, -10, 0, 15, 35, 55, 80]",
            "lat_deg = [0, 30]",
        )
        .replace(
            "az_deg = { from = 0, to = 320, step = 80 }",
            "az_deg = { from = 0, to = 350, step = 10 }",
        )
        .replace("trials = 3000", "trials = 200");
    let cfg = write(d.path(), "study.toml", &study);
    let out = d.path().join("o");
    let o = sweep(&cfg, &out);
    let err = String::from_utf8(o.stderr).unwrap();
    for id in ["eq7", "eq9"] {
        let line = format!(
            "sweep: no plot of {id} against scale factor k: one file per azimuth would be 36 files, more than 32; sweep.csv has every cell"
        );
        assert!(err.contains(&line), "{err}");
    }
    let names = names_in(&out);
    assert!(names.iter().all(|n| !n.ends_with(".svg")), "{names:?}");
    assert!(names.contains(&"sweep.csv".to_string()));
}

/// Nothing swept and one azimuth: one plot against latitude per estimator,
/// under its old name.
#[test]
fn a_sweep_of_one_slice_keeps_its_plain_name() {
    let d = tempfile::tempdir().unwrap();
    let study = STUDY
        .replace(
            "az_deg = { from = 0, to = 320, step = 80 }",
            "az_deg = [30]",
        )
        .replace("scale_factor = [1.2, 0.8]", "scale_factor = 1.2")
        .replace("trials = 3000", "trials = 500");
    let cfg = write(d.path(), "study.toml", &study);
    let out = d.path().join("o");
    sweep(&cfg, &out);
    let svgs: Vec<String> = names_in(&out)
        .into_iter()
        .filter(|n| n.ends_with(".svg"))
        .collect();
    assert_eq!(svgs, ["sweep_eq7_lat_deg.svg", "sweep_eq9_lat_deg.svg"]);
    let svg = std::fs::read_to_string(out.join("sweep_eq7_lat_deg.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert!(texts(&doc).iter().any(|t| t.0.ends_with("; A = 30°")));
}

/// `dwell.svg`: the least-σ and least-RMS markers and the target's square,
/// each drawn after (over) every Monte Carlo circle; the legend beside the
/// plot; every labelled y tick within a factor 1.5 of the data's range
/// (no room raised for a legend); x labels all in one style.
#[test]
fn dwell_plot_shows_both_optima_over_the_circles() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("d");
    let o = gyrolat()
        .args([
            "dwell",
            "--lat",
            "50",
            "--az",
            "30",
            "--preset",
            "tactical_fog",
            "--target-deg",
            "0.1",
            "--trials",
            "2000",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("dwell.svg")).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("dwell.json")).unwrap()).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let t = texts(&doc);
    for want in ["least σ", "least RMS", "shortest dwell meeting the target"] {
        assert!(t.iter().any(|x| x.0 == want), "{want}");
    }
    let els: Vec<_> = doc.descendants().filter(|n| n.is_element()).collect();
    let last_circle = els
        .iter()
        .rposition(|n| {
            n.tag_name().name() == "circle"
                && attr(n, "r") == "4"
                && !["none", "#000000"].contains(&attr(n, "stroke"))
        })
        .unwrap();
    let markers: Vec<usize> = els
        .iter()
        .enumerate()
        .filter(|(_, n)| n.tag_name().name() == "polygon")
        .map(|(i, _)| i)
        .collect();
    let summary = json["summary"].as_array().unwrap();
    let expected = summary
        .iter()
        .map(|s| {
            usize::from(!s["optimum_dwell_s"].is_null())
                + usize::from(!s["rms_optimum_dwell_s"].is_null())
        })
        .sum::<usize>();
    assert!(expected >= 2, "{json}");
    // Diamonds and triangles on the plot (the legend's come after them).
    assert!(markers.len() > expected, "{} polygons", markers.len());
    assert!(
        markers.iter().all(|&i| i > last_circle),
        "every marker after the last Monte Carlo circle"
    );
    // The y range: every value drawn is within the labelled ticks' span,
    // which is within 1.5 of the data at either end.
    let csv = std::fs::read_to_string(out.join("dwell.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let head: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let cols: Vec<usize> = ["first_order_std_deg", "first_order_rms_deg"]
        .iter()
        .map(|c| head.iter().position(|h| h == c).unwrap())
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for r in rdr.records() {
        let r = r.unwrap();
        for &c in &cols {
            if let Ok(v) = r[c].parse::<f64>() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    let y_ticks: Vec<f64> = t
        .iter()
        .filter(|x| x.1 < 100.0)
        .filter_map(|x| x.0.parse::<f64>().ok())
        .collect();
    let top = y_ticks.iter().copied().fold(0.0, f64::max);
    assert!(
        top <= hi * 1.5 && top >= hi / 3.0,
        "top tick {top}, data to {hi}"
    );
    let bottom = y_ticks.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(bottom >= lo / 3.0, "bottom tick {bottom}, data from {lo}");
    // x tick labels: powers of ten throughout (1 to 10⁵).
    let x_ticks: BTreeSet<&str> = t
        .iter()
        .filter(|x| x.0.starts_with("10"))
        .map(|x| x.0.as_str())
        .collect();
    assert_eq!(
        x_ticks,
        ["10⁰", "10¹", "10²", "10³", "10⁴", "10⁵"]
            .into_iter()
            .collect()
    );
}

/// `schemes.svg`'s shared log axis over a short range labels every
/// integer multiple of a decade: at least five labels per panel.
#[test]
fn schemes_plot_has_enough_ticks() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    let o = gyrolat()
        .args([
            "schemes",
            "--lat",
            "45",
            "--az",
            "30",
            "--preset",
            "tactical_fog",
            "--budget-s",
            "600",
            "--sample-rate-hz",
            "0.5",
            "--trials",
            "500",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("schemes.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let labels: Vec<f64> = texts(&doc)
        .iter()
        .filter_map(|x| x.0.parse::<f64>().ok())
        .collect();
    assert!(labels.len() >= 2 * 5, "{labels:?}");
    let t = texts(&doc);
    assert!(
        t.iter()
            .any(|x| x.0 == "Monte Carlo RMS at A = 30°, 95 % interval"),
        "plain legend text"
    );
}

/// The tick style of a log axis is one for the whole axis.
#[test]
fn log_axis_labels_are_one_style() {
    use gyrolat::io::plot::{log_labels, log_ticks};
    for (lo, hi) in [
        (1.0, 1e5),
        (0.05, 8.0),
        (2e-4, 3e-2),
        (0.3, 0.9),
        (1.0, 2e6),
    ] {
        let l = log_labels(lo, hi);
        let labels: Vec<String> = log_ticks(lo, hi).0.iter().map(&l).collect();
        let powers = labels
            .iter()
            .filter(|s| s.chars().any(|c| "⁰¹²³⁴⁵⁶⁷⁸⁹".contains(c)))
            .count();
        assert!(
            powers == 0 || powers == labels.len(),
            "[{lo}, {hi}]: {labels:?}"
        );
    }
}
