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
    let mc = &az["mc_at_optimum"];
    let r = readme();
    assert_quoted(
        &r,
        &format!(
            "azimuth (7) reaches its least σ = {:.3}° at {} s per position (Monte Carlo {:.3}° [{:.3}, {:.3}]) and never 0.1°",
            f(az, "first_order_min_std_deg"),
            dwell(f(az, "optimum_dwell_s")),
            f(mc, "mc_std_deg"),
            f(mc, "mc_std_lo_deg"),
            f(mc, "mc_std_hi_deg"),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "latitude (9) reaches 0.1° at {} s and its least σ = {:.3}° at {} s",
            dwell(f(lat, "dwell_for_target_s")),
            f(lat, "first_order_min_std_deg"),
            dwell(f(lat, "optimum_dwell_s")),
        ),
    );
    assert_quoted(
        &r,
        &format!(
            "({:.2}° at {} s and {:.2}° at {} s)",
            f(az, "first_order_min_rms_deg"),
            dwell(f(az, "rms_optimum_dwell_s")),
            f(lat, "first_order_min_rms_deg"),
            dwell(f(lat, "rms_optimum_dwell_s")),
        ),
    );
}

#[test]
fn sample_level_numbers_are_the_results() {
    let s = json("samples_tactical_fog/samples.json");
    let c = s["coefficients"].as_array().unwrap();
    let pct = |symbol: &str| {
        let e = c.iter().find(|x| x["symbol"] == symbol).unwrap();
        assert_eq!(e["determined"], true, "{e}");
        format!("{:+.2} %", 100.0 * f(e, "relative_error"))
    };
    assert_quoted(
        &readme(),
        &format!(
            "recovers ARW to {}, the Gauss–Markov bias instability's σ to {}, its correlation time to {} and rate random walk to {}",
            pct("N"),
            pct("GM"),
            pct("τc"),
            pct("K"),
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

/// Issue 16 item 8: the README's section on choosing a scheme quotes the
/// committed scheme comparisons, and the order it states (the carousel
/// best for the azimuth, maytagging second) is the order in them.
#[test]
fn scheme_numbers_are_the_results() {
    let r = readme();
    let mut sentences = Vec::new();
    for preset in ["fog", "mems"] {
        let d = json(&format!("schemes_tactical_{preset}/schemes.json"));
        let rows = d["rows"].as_array().unwrap();
        let row = |s: &str, e: &str| {
            rows.iter()
                .find(|x| x["scheme"] == s && x["estimator"] == e)
                .unwrap_or_else(|| panic!("{s} {e}"))
        };
        let med = |s: &str, e: &str| f(row(s, e), "expected_median_rms_deg");
        // Best azimuth row of each scheme, ranked.
        let mut best: Vec<(f64, &str)> = Vec::new();
        for x in rows.iter().filter(|x| x["quantity"] == "azimuth") {
            let s = x["scheme"].as_str().unwrap();
            let v = f(x, "expected_median_rms_deg");
            match best.iter_mut().find(|b| b.1 == s) {
                Some(b) => b.0 = b.0.min(v),
                None => best.push((v, s)),
            }
        }
        best.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!((best[0].1, best[1].1), ("carousel", "maytag"), "{best:?}");
        let car = row("carousel", "carousel_az");
        let may = row("maytag", "two_pos_az");
        let turns = car["turns"].as_u64().unwrap();
        let flips = may["flips"].as_u64().unwrap();
        if preset == "fog" {
            let ring = row("ring", "lsq_az");
            sentences.push(format!(
                "Tactical FOG, azimuth: the carousel is best, `carousel_az` over {turns} turns at {} °/s with {:.3}° (median expected RMS; Monte Carlo RMS {:.3}° at A = 30°), then maytagging with {flips} flips at {:.3}°, the horizontal ring of {} positions (`lsq_az`) at {:.3}°, the two-position pair at {:.3}° and the paper's (7) at {:.3}°; latitude: the paper's six positions (`six_lat`) at {:.3}°, (9) at {:.3}°.",
                f(car, "rate_deg_s"),
                f(car, "expected_median_rms_deg"),
                f(car, "mc_rms_deg"),
                f(may, "expected_median_rms_deg"),
                ring["ring_positions"].as_u64().unwrap(),
                f(ring, "expected_median_rms_deg"),
                med("two_position", "two_pos_az"),
                med("paper4", "eq7"),
                med("paper6", "six_lat"),
                med("paper4", "eq9"),
            ));
        } else {
            let six = row("paper6", "six_lat");
            sentences.push(format!(
                "Tactical MEMS, azimuth: again the carousel first, {:.2}° ({turns} turns), and maytagging second, {:.2}° ({flips} flips); the two-position pair {:.2}°. Every latitude scheme expects about {:.1}° ({:.1}° in Monte Carlo at A = 30°, `six_lat`, mean error {:.1}°; first order, which linearises the systematic error, says {:.1}°): the assumed g-sensitivity of 10 °/h/g.",
                f(car, "expected_median_rms_deg"),
                f(may, "expected_median_rms_deg"),
                med("two_position", "two_pos_az"),
                f(six, "expected_median_rms_deg"),
                f(six, "mc_rms_deg"),
                f(six, "mc_mean_deg"),
                f(six, "first_order_rms_deg"),
            ));
        }
    }
    for s in &sentences {
        eprintln!("{s}");
    }
    for s in &sentences {
        assert_quoted(&r, s);
    }
}
