//! Fig. 2: the computed rows against independent theory, the exported CSV,
//! SVGs and report, and the command line.

use crate::common;

use std::collections::BTreeSet;

use common::closed_forms as cf;
use common::second_order as so;
use gyrolat::engine::Control;
use gyrolat::io;
use gyrolat::studies::fig2::{Departure, Fig2, Fig2Config, Fig2Parts, Panel, compute, mean_check};

fn run(trials: u64) -> Fig2 {
    let cfg = Fig2Config::new(Fig2Parts {
        trials,
        ..Fig2Parts::default()
    })
    .unwrap();
    compute(&cfg, &Control::default()).unwrap()
}

/// Issue 5, done-when, on the default grid with fewer trials: first order
/// equals the independent closed forms (1e-4), the published values their
/// formulas (1e-6), Monte Carlo is within 5 standard errors, the intervals
/// cover first order in about 95 % of cells and no trial is undefined.
///
/// Coverage over 1204 cells is Binomial(1204, 0.95) when first order is
/// right: sd 7.6 cells, so the band 92–98 % is beyond ±4.5 sd.
///
/// Issue 18: `second_order_mean_norm` equals the independent closed forms of
/// tests/common/second_order.rs (times σ_U/(kU), its normalisation) to
/// 1e-9 relative in every cell.
#[test]
fn default_grid_against_theory() {
    let f = run(20_000);
    assert_eq!(f.rows.len(), 2 * 86 * 7);
    let mut covered = 0;
    for r in &f.rows {
        let g = match r.figure {
            Panel::A => so::eq7_bias_normalised(r.lat_deg, r.az_deg),
            Panel::B => so::eq9_bias_normalised(r.lat_deg, r.az_deg),
        };
        let (want, got) = (
            f.config.noise_ratio() * g,
            r.second_order_mean_norm.unwrap(),
        );
        assert!(
            (got - want).abs() <= 1e-9 * want.abs() + 1e-15,
            "{:?} {} {}: second order {got} vs {want}",
            r.figure,
            r.lat_deg,
            r.az_deg
        );
        let (p, a) = (r.lat_deg.to_radians(), r.az_deg.to_radians());
        let (lin_cf, pub_cf) = match r.figure {
            Panel::A => (
                cf::sigma_eq7(p, a),
                std::f64::consts::FRAC_1_SQRT_2 / p.cos() * (1.0 + 2.0 * a.cos().powi(2)).sqrt(),
            ),
            Panel::B => {
                let d = 1.0 - p.cos().powi(2) * a.sin().powi(2);
                (
                    cf::sigma_eq9(p, a),
                    std::f64::consts::FRAC_1_SQRT_2 * ((1.0 + 2.0 * p.cos().powi(2)) / d).sqrt(),
                )
            }
        };
        let lin = r.first_order_std_norm.unwrap();
        assert!(
            (lin / lin_cf - 1.0).abs() < 1e-4,
            "{:?} {} {}",
            r.figure,
            r.lat_deg,
            r.az_deg
        );
        if r.published_std_norm.is_finite() {
            assert!(
                (r.published_std_norm / pub_cf - 1.0).abs() < 1e-6 || pub_cf > 1e6,
                "{:?} {} {}",
                r.figure,
                r.lat_deg,
                r.az_deg
            );
        } else {
            assert_eq!((r.figure, r.lat_deg, r.az_deg), (Panel::B, 0.0, 90.0));
        }
        assert_eq!(r.undefined, 0);
        let z = (r.mc_std_norm.unwrap() - lin) / r.std_se().unwrap();
        assert!(
            z.abs() < 5.0,
            "{:?} {} {}: z = {z}",
            r.figure,
            r.lat_deg,
            r.az_deg
        );
        covered +=
            usize::from(r.mc_std_lo_norm.unwrap() <= lin && lin <= r.mc_std_hi_norm.unwrap());
    }
    let frac = covered as f64 / f.rows.len() as f64;
    assert!((0.92..=0.98).contains(&frac), "coverage {frac}");
}

/// The Monte Carlo means follow the second-order prediction where it is
/// large: σ_U/(kU) = 1e-2, φ = 0…80° in 5° steps, 2·10⁴ trials, where
/// the bias is up to 3 standard errors per cell. χ² over the 238 cells
/// against second order is within 4.5 sd of its mean (sd √(2/238) of
/// χ²/dof; p < 1e-4 with the χ² tail), while against a zero mean — first
/// order's prediction — it is far outside: the check can fail.
#[test]
fn means_follow_second_order_at_larger_noise() {
    let cfg = Fig2Config::new(Fig2Parts {
        trials: 20_000,
        noise_ratio: 1e-2,
        lat_deg: (0..=80).step_by(5).map(f64::from).collect(),
        // Not what this test checks: keep the validity search cheap.
        validity_trials: 2_000,
        ..Fig2Parts::default()
    })
    .unwrap();
    let f = compute(&cfg, &Control::default()).unwrap();
    let c = mean_check(f.rows.iter().enumerate(), 1);
    assert_eq!(c.cells, 2 * 17 * 7);
    let sd = (2.0 / c.cells as f64).sqrt();
    assert!(
        (c.chi2_per_dof() - 1.0).abs() < 4.5 * sd,
        "χ²/dof = {} against second order",
        c.chi2_per_dof()
    );
    let zero = c.chi2_zero / c.cells as f64;
    assert!(zero > 1.0 + 10.0 * sd, "χ²/dof = {zero} against zero");
}

fn small() -> Fig2 {
    let cfg = Fig2Config::new(Fig2Parts {
        trials: 4000,
        lat_deg: (0..=85).step_by(5).map(f64::from).collect(),
        validity_trials: 20_000,
        ..Fig2Parts::default()
    })
    .unwrap();
    compute(&cfg, &Control::default()).unwrap()
}

#[test]
fn csv_schema_and_values() {
    let f = small();
    let text = String::from_utf8(io::csv::fig2(&f).unwrap()).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let head: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let spec = "figure,estimator,lat_deg,az_deg,trials,undefined,mc_mean_norm,mc_std_norm,mc_std_lo_norm,mc_std_hi_norm,first_order_std_norm,published_std_norm";
    assert!(head.join(",").starts_with(spec), "{head:?}");
    let mut n = 0;
    for rec in rdr.records() {
        let rec = rec.unwrap();
        n += 1;
        let fig = &rec[0];
        assert!(fig == "2a" && &rec[1] == "eq7" || fig == "2b" && &rec[1] == "eq9");
        for col in 2..head.len() {
            let v: f64 = rec[col]
                .parse()
                .unwrap_or_else(|_| panic!("{} = {:?}", head[col], &rec[col]));
            if head[col] == "published_std_norm" && v.is_infinite() {
                // The documented divergence of (13).
                assert_eq!((fig, &rec[2], &rec[3]), ("2b", "0", "90"));
            } else {
                assert!(v.is_finite(), "{} = {v}", head[col]);
            }
        }
    }
    assert_eq!(n, 2 * 18 * 7);
}

/// Both figures are well-formed SVG with one first-order curve, one dashed
/// published curve and one Monte Carlo marker set per azimuth, an interval
/// bar per cell, and labelled axes.
#[test]
fn svgs_have_every_series() {
    let f = small();
    for p in Panel::BOTH {
        let svg = io::plot::fig2_panel(&f, p).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
        let els: Vec<_> = doc.descendants().filter(|n| n.is_element()).collect();
        let attr = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap_or("").to_string();
        let thick = |n: &&roxmltree::Node| {
            n.tag_name().name() == "polyline" && attr(n, "stroke-width") == "2"
        };
        let curves: Vec<_> = els
            .iter()
            .filter(thick)
            .filter(|n| attr(n, "points").split_whitespace().count() == 18)
            .collect();
        // Fig. 2b's published (13) leaves the plot, so its SVG has the log
        // panel beside it, which draws the first-order curves again; (11)
        // equals first order and never leaves Fig. 2a.
        let panels = if p == Panel::B { 2 } else { 1 };
        assert_eq!(
            curves.len(),
            7 * panels,
            "first-order curves in {}",
            p.name()
        );
        assert_eq!(svg.contains("log scale: published whole"), p == Panel::B);
        let colours: BTreeSet<String> = curves.iter().map(|n| attr(n, "stroke")).collect();
        assert_eq!(colours.len(), 7);
        let dash_colours: BTreeSet<String> = els
            .iter()
            .filter(thick)
            .filter(|n| attr(n, "points").split_whitespace().count() == 2)
            .map(|n| attr(n, "stroke"))
            .filter(|c| colours.contains(c))
            .collect();
        assert_eq!(
            dash_colours,
            colours,
            "a dashed published curve per azimuth in {}",
            p.name()
        );
        let markers = els
            .iter()
            .filter(|n| {
                n.tag_name().name() == "circle"
                    && attr(n, "r") == "4"
                    && colours.contains(&attr(n, "stroke"))
            })
            .count();
        assert_eq!(markers, 7 * 18, "Monte Carlo markers");
        let bars = els
            .iter()
            .filter(|n| n.tag_name().name() == "circle" && attr(n, "r") == "2")
            .count();
        assert_eq!(bars, 7 * 18, "one interval bar per cell");
        let text: String = doc
            .descendants()
            .filter(|n| n.is_text())
            .map(|n| n.text().unwrap_or(""))
            .collect();
        // Subscripts as subscripts (issue 25 item 4): no underscore is
        // printed; the subscript is a smaller <tspan> lowered by dy, in the
        // title, the y label and (2b) the log panel's y label.
        assert!(!svg.contains("σ_"), "an underscore printed in {}", p.name());
        let sub = if p == Panel::A { "A" } else { "φ" };
        let subs = doc
            .descendants()
            .filter(|n| {
                n.tag_name().name() == "tspan"
                    && n.text().map(str::trim) == Some(sub)
                    && n.attribute("font-size").is_some()
            })
            .count();
        assert_eq!(subs, if p == Panel::A { 2 } else { 3 }, "{}", p.name());
        let label = p.y_label().replace('_', "");
        let y_labels = doc
            .descendants()
            .filter(|n| n.tag_name().name() == "text")
            .filter(|n| {
                let s: String = n
                    .descendants()
                    .filter(|d| d.is_text())
                    .filter_map(|d| d.text())
                    .collect();
                s.trim() == format!("{label} (k = 1)")
            })
            .count();
        assert_eq!(y_labels, if p == Panel::A { 1 } else { 2 }, "y labels");
        for want in [
            "latitude φ (°)",
            "first order",
            "Monte Carlo",
            p.published_eq(),
            "A = 45°",
        ] {
            assert!(text.contains(want), "{want} in {}", p.name());
        }
        let heat = io::plot::ratio_heatmaps(&f, p).unwrap();
        let doc = roxmltree::Document::parse(&heat).expect("well-formed heatmap");
        let rects = doc
            .descendants()
            .filter(|n| n.tag_name().name() == "rect")
            .count();
        assert!(rects >= 2 * 18 * 7, "two heatmaps of 126 cells");
        // Each colour bar: ticks a third of a factor 2 apart, evenly spaced
        // on the bar (a log axis), labelled, with the bar's own label.
        let labels = ["0.5", "0.63", "0.794", "1", "1.26", "1.59", "2"];
        let mut bars: std::collections::BTreeMap<i64, Vec<(f64, usize)>> = Default::default();
        for n in doc.descendants().filter(|n| n.tag_name().name() == "text") {
            let Some(k) = labels
                .iter()
                .position(|l| n.text().map(str::trim) == Some(*l))
            else {
                continue;
            };
            let at = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
            bars.entry(at("x") as i64).or_default().push((at("y"), k));
        }
        assert_eq!(bars.len(), 2, "two colour bars: {bars:?}");
        for ticks in bars.values_mut() {
            ticks.sort_by(|a, b| b.0.total_cmp(&a.0));
            let ks: Vec<usize> = ticks.iter().map(|t| t.1).collect();
            assert_eq!(ks, (0..7).collect::<Vec<_>>(), "low ratios at the bottom");
            let gaps: Vec<f64> = ticks.windows(2).map(|w| w[0].0 - w[1].0).collect();
            let (lo, hi) = gaps
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &g| (a.min(g), b.max(g)));
            assert!(hi - lo <= 1.0 && lo > 20.0, "evenly spaced: {gaps:?}");
        }
        assert_eq!(
            heat.matches("Monte Carlo σ / theory, log scale").count(),
            2,
            "a label per colour bar"
        );
    }
}

/// The report's numbers are the CSV's: counts of cells outside the
/// intervals and the cells of largest deviation, recomputed here.
#[test]
fn report_agrees_with_csv() {
    let f = small();
    let report = io::report::fig2(&f);
    for p in Panel::BOTH {
        let rows: Vec<_> = f.rows.iter().filter(|r| r.figure == p).collect();
        let out_pub = rows
            .iter()
            .filter(|r| {
                r.published_std_norm < r.mc_std_lo_norm.unwrap()
                    || r.published_std_norm > r.mc_std_hi_norm.unwrap()
            })
            .count();
        let lin_out = rows
            .iter()
            .filter(|r| {
                r.first_order_std_norm.unwrap() < r.mc_std_lo_norm.unwrap()
                    || r.first_order_std_norm.unwrap() > r.mc_std_hi_norm.unwrap()
            })
            .count();
        // (11) is first order: one sentence says both; (13) is not.
        let (first_order, published) = match p {
            Panel::A => (
                "(11) lies outside",
                format!("(11) lies outside the Monte Carlo interval in {out_pub} of"),
            ),
            Panel::B => (
                "First order lies outside",
                format!("**{} of {} cells**", out_pub, rows.len()),
            ),
        };
        assert!(report.contains(&published), "{published}");
        let line = format!(
            "{first_order} the Monte Carlo interval in {} of {}",
            lin_out,
            rows.len()
        );
        assert!(report.contains(&line), "{line}");
        let worst = rows
            .iter()
            .max_by(|a, b| {
                let d = |r: &&&gyrolat::studies::fig2::Row| {
                    (r.mc_std_norm.unwrap() / r.first_order_std_norm.unwrap() - 1.0).abs()
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let s = format!(
            "standard errors) at φ = {}°, A = {}°: Monte Carlo",
            worst.lat_deg, worst.az_deg
        );
        assert!(report.contains(&s), "{s}");
        assert!(report.contains(&format!("![Fig. {}](fig{}.svg)", p.name(), p.name())));
    }
    assert!(
        report.contains("**does not hold**"),
        "(13)'s critical equator is refuted"
    );
    // χ² of the means against second order, recomputed from the rows.
    let chi2: f64 = f
        .rows
        .iter()
        .map(|r| {
            ((r.mc_mean_norm.unwrap() - r.second_order_mean_norm.unwrap())
                / r.mc_mean_se_norm.unwrap())
            .powi(2)
        })
        .sum();
    let line = format!(
        "{:.3} over both panels' {} cells",
        chi2 / f.rows.len() as f64,
        f.rows.len()
    );
    assert!(report.contains(&line), "{line}");
}

/// Issue 18: the validity map covers every 5° of latitude and every
/// azimuth of both panels, decided by the 5 % family-wise test; first order
/// holds at the smallest noise everywhere and departs earlier near the pole
/// than at the equator for (7), whose σ grows as sec φ. The SVG is
/// well-formed, with a curve and a marker per azimuth and place.
#[test]
fn validity_map_over_latitude() {
    let f = small();
    let (nl, na) = (18, 7);
    assert_eq!(f.validity.len(), 2 * nl * na);
    let t = f.validity_test;
    // Two comparisons (σ and mean) per panel, place and level.
    assert_eq!(t.family, (2 * 2 * nl * na * f.validity_ratios.len()) as u64);
    assert!((t.z - 4.440).abs() < 1e-3, "{}", t.z);
    for v in &f.validity {
        assert!(
            v.departs_at.is_none_or(|x| x > f.validity_ratios[0]),
            "{v:?}: first order holds at σ_U/(kU) = 1e-3"
        );
    }
    let at = |p: Panel, lat: f64, az: f64| {
        f.validity
            .iter()
            .find(|v| v.figure == p && v.lat_deg == lat && v.az_deg == az)
            .unwrap()
            .departs_at
            .unwrap_or(f64::INFINITY)
    };
    for &az in f.config.az_deg() {
        assert!(at(Panel::A, 85.0, az) < at(Panel::A, 0.0, az), "A = {az}");
    }
    let svg = io::plot::validity_map(&f).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
    let els: Vec<_> = doc.descendants().filter(|n| n.is_element()).collect();
    let attr = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap_or("").to_string();
    let curves = els
        .iter()
        .filter(|n| n.tag_name().name() == "polyline" && attr(n, "stroke-width") == "2")
        .count();
    assert!(curves >= 2 * na, "{curves} curves");
    // A filled circle per σ departure, a diamond per departure of the mean
    // alone (the legend's are black).
    let coloured =
        |n: &&roxmltree::Node| !["none", "#000000", "#FFFFFF"].contains(&attr(n, "fill").as_str());
    let by_std = f
        .validity
        .iter()
        .filter(|v| v.departed.is_some_and(|d| d.std()))
        .count();
    let by_mean = f
        .validity
        .iter()
        .filter(|v| v.departed == Some(Departure::Mean))
        .count();
    assert_eq!(
        by_std + by_mean,
        f.validity.iter().filter(|v| v.departs_at.is_some()).count()
    );
    let dots = els
        .iter()
        .filter(|n| n.tag_name().name() == "circle" && attr(n, "r") == "4")
        .filter(coloured)
        .count();
    assert_eq!(dots, by_std, "a circle per σ departure");
    let diamonds = els
        .iter()
        .filter(|n| {
            n.tag_name().name() == "polygon" && attr(n, "points").split_whitespace().count() == 4
        })
        .filter(coloured)
        .count();
    assert_eq!(
        diamonds, by_mean,
        "a diamond per departure of the mean alone"
    );
    let text: String = doc
        .descendants()
        .filter(|n| n.is_text())
        .map(|n| n.text().unwrap_or(""))
        .collect();
    for want in [
        "Fig. 2a",
        "Fig. 2b",
        "latitude φ (°)",
        "A = 45°",
        "first order departs",
        "largest level tried",
        "only the mean departs",
    ] {
        assert!(text.contains(want), "{want}");
    }
    let report = io::report::fig2(&f);
    assert!(report.contains("![validity map](fig2_validity.svg)"));
}

/// Issue 25 item 4: at A = 30°, φ = 0° the σ of (7) follows first order up
/// to σ_U/(kU) = 1.024 while its mean error does not (−4.4° at 0.512): the
/// validity test flags that place by its mean, well below 0.512, with a
/// negative mean there, and first order still holds at the lowest level
/// everywhere (no false alarm from the mean's reference).
#[test]
fn validity_tests_the_mean_too() {
    let f = small();
    let v = f
        .validity
        .iter()
        .find(|v| v.figure == Panel::A && v.lat_deg == 0.0 && v.az_deg == 30.0)
        .unwrap();
    assert!(v.departs_at.is_some_and(|x| x < 0.512), "{v:?}");
    assert!(v.departed.is_some_and(|d| d.mean()), "{v:?}");
    assert!(v.mean_there_norm.is_some_and(|m| m < 0.0), "{v:?}");
    let t = gyrolat::num::stats::FamilyTest::new(0.05, f.validity_test.family);
    assert_eq!(t, f.validity_test);
    assert!(
        f.validity
            .iter()
            .any(|v| v.departed == Some(Departure::Mean)),
        "some places depart by their mean alone"
    );
}

#[test]
fn outputs_are_deterministic() {
    let (a, b) = (small(), small());
    assert_eq!(io::csv::fig2(&a).unwrap(), io::csv::fig2(&b).unwrap());
    assert_eq!(
        io::plot::fig2_panel(&a, Panel::B).unwrap(),
        io::plot::fig2_panel(&b, Panel::B).unwrap()
    );
    assert_eq!(io::report::fig2(&a), io::report::fig2(&b));
    assert_eq!(
        io::plot::validity_map(&a).unwrap(),
        io::plot::validity_map(&b).unwrap()
    );
}

/// The tables of a Markdown document, checked as a renderer sees them
/// (pulldown-cmark, GitHub tables): every line that starts a table in the
/// source (`|---` delimiter rows) is a table to the parser, and every row
/// has as many cells (unescaped `|` separators) as the header. A bare `|`
/// inside a cell adds cells, and a header row whose count differs from its
/// delimiter row is no table at all, which both checks catch. Returns the
/// number of tables.
fn check_tables(name: &str, md: &str) -> usize {
    use pulldown_cmark::{Event, Options, Parser, Tag};
    let cells = |line: &str| {
        let (mut n, mut escaped) = (0, false);
        for c in line.trim().chars() {
            if c == '|' && !escaped {
                n += 1;
            }
            escaped = c == '\\' && !escaped;
        }
        n - 1
    };
    let mut tables = 0;
    for (event, range) in Parser::new_ext(md, Options::ENABLE_TABLES).into_offset_iter() {
        if let Event::Start(Tag::Table(columns)) = event {
            tables += 1;
            for line in md[range].lines().filter(|l| !l.trim().is_empty()) {
                assert_eq!(
                    cells(line),
                    columns.len(),
                    "{name}: row `{line}` against {} columns",
                    columns.len()
                );
            }
        }
    }
    let delimiters = md
        .lines()
        .filter(|l| l.trim_start().starts_with("|---"))
        .count();
    assert_eq!(
        tables, delimiters,
        "{name}: {delimiters} delimiter rows but {tables} tables parse"
    );
    tables
}

/// Issue 19: every table of the report renders (the per-azimuth tables'
/// header held a bare `|` in `largest |MC/published − 1|`), in a report
/// generated here and in the committed one.
#[test]
fn report_tables_parse() {
    let report = io::report::fig2(&small());
    assert!(check_tables("generated report", &report) >= 6);
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/results/report.md")).unwrap();
    assert!(check_tables("results/report.md", &committed) >= 6);
    // The check can fail: the old header is not a table.
    let bad = "| A | largest |MC/published − 1| |\n|---|---|\n| 0° | 1 % |\n";
    assert!(std::panic::catch_unwind(|| check_tables("bad", bad)).is_err());
}

/// Issue 19, item 5: the progress a Fig. 2 run reports is what it runs:
/// the figure's cells × trials announced up front, and every step of the
/// validity search announced (`planned`) before it runs, so that the
/// trials done equal the trials announced and a bar never passes its end.
#[test]
fn progress_counts_what_is_run() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
    #[derive(Debug, Default)]
    struct Count {
        done: AtomicU64,
        planned: AtomicU64,
    }
    impl gyrolat::engine::Progress for Count {
        fn advance(&self, n: u64) {
            self.done.fetch_add(n, Relaxed);
        }
        fn planned(&self, n: u64) {
            self.planned.fetch_add(n, Relaxed);
        }
    }
    let cfg = Fig2Config::new(Fig2Parts {
        trials: 1000,
        lat_deg: vec![0.0, 40.0, 80.0],
        validity_trials: 5000,
        ..Fig2Parts::default()
    })
    .unwrap();
    let count = Arc::new(Count::default());
    let ctl = Control {
        progress: Some(count.clone()),
        stop: None,
    };
    let f = compute(&cfg, &ctl).unwrap();
    let up_front = f.rows.len() as u64 / 2 * cfg.trials();
    let planned = count.planned.load(Relaxed);
    assert!(planned >= 5000 * 7, "the validity search ran and said so");
    assert_eq!(count.done.load(Relaxed), up_front + planned);
}
