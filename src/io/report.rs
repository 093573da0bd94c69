//! `report.md`: the supplement to the paper that `reproduce` writes, in
//! prose and tables with units. Every number comes from the run: those on
//! Fig. 2 from [`Findings`] (computed in `studies`), those on the sensor
//! studies from their reports; this module only formats. The body stays
//! short (a test holds it under 1500 words); the long tables are
//! appendices, and every number has its CSV file beside the report.

use std::fmt::Write;

use crate::estimators::Quantity;
use crate::studies::dwell::DwellReport;
use crate::studies::fig2::{Fig2, Panel};
use crate::studies::findings::{Claim, Deviation, Evidence, Findings, PanelFindings};
use crate::studies::samples::SamplesReport;
use crate::studies::schemes::{SchemeRow, SchemesReport, setup_label};

/// The paper's title, as it is printed (Ukrainian).
pub const PAPER_TITLE_UK: &str = "Про автономне визначення широти місцеположення об’єкта однокомпонентним аналітичним гіроскопічним компасом";
/// The paper's title in English, in the words of its English abstract.
pub const PAPER_TITLE_EN: &str = "On the autonomous determination of object location latitude by a one-component analytical gyroscopic compass";

/// The heading that starts the appendices; the body is what comes before.
pub const APPENDICES: &str = "## Appendices";

/// The sensor studies and scheme comparisons of the main job, with the
/// folders (relative to the report) their files are in.
pub struct Beyond<'a> {
    /// The dwell trade-off and its folder.
    pub dwell: (&'a str, &'a DwellReport),
    /// The sample-level mode, its folder, and what it changed in the
    /// preset (`no drift, rate random walk 0.05 °/h/√h`).
    pub samples: (&'a str, &'a SamplesReport, &'a str),
    /// The scheme comparisons, each with its folder.
    pub schemes: Vec<(String, &'a SchemesReport)>,
}

/// Who wrote the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Writer {
    /// `gyrolat reproduce`: the whole supplement.
    Reproduce,
    /// `gyrolat fig2`: the Fig. 2 sections alone.
    Fig2,
}

/// `n` with its thousands apart: `602 000 000`.
fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// A dwell in whole seconds with its thousands apart.
fn seconds(s: f64) -> String {
    thousands(s.round() as u64)
}

fn pct(x: f64) -> String {
    format!("{:+.2} %", 100.0 * x)
}

fn verdict(ok: bool) -> &'static str {
    if ok { "holds" } else { "**does not hold**" }
}

/// Latitude runs `a–b°` of a sorted list, for summaries.
fn runs(lats: &[f64]) -> String {
    if lats.is_empty() {
        return "none".into();
    }
    let show = |a: f64, b: f64| {
        if a == b {
            format!("{a}°")
        } else {
            format!("{a}–{b}°")
        }
    };
    let mut out = Vec::new();
    let (mut start, mut prev) = (lats[0], lats[0]);
    for &l in &lats[1..] {
        if l - prev > 1.0 + 1e-9 {
            out.push(show(start, prev));
            start = l;
        }
        prev = l;
    }
    out.push(show(start, prev));
    out.join(", ")
}

/// Values `a, a + d, …, b` as `a–b° every d°`, for the validity map.
fn runs_step(v: &[f64]) -> String {
    match v {
        [] => "none".into(),
        [a] => format!("{a}°"),
        [a, b, ..] => format!("{a}–{}° every {}°", v[v.len() - 1], b - a),
    }
}

fn deviation(d: &Deviation, what: &str) -> String {
    format!(
        "{} ({:+.1} standard errors) at φ = {}°, A = {}°: Monte Carlo {:.5} [{:.5}, {:.5}] against {what} {:.5}",
        pct(d.relative),
        d.z,
        d.lat_deg,
        d.az_deg,
        d.mc_std_norm,
        d.mc_std_lo_norm,
        d.mc_std_hi_norm,
        d.reference
    )
}

fn header(s: &mut String, f: &Fig2, by: Writer) {
    let _ = writeln!(
        s,
        "# Fig. 2 and beyond: a Monte Carlo supplement\n\n\
         Supplement to the paper «{PAPER_TITLE_UK}» (“{PAPER_TITLE_EN}”), whose estimators (eqs. 2–9) find azimuth \
         and latitude from one angular-rate sensor turned through several positions. It recomputes Fig. 2 (eqs. \
         10–13) by Monte Carlo and checks the paper's claims{}.\n",
        if by == Writer::Reproduce {
            "; then asks, for a realistic sensor, how long to dwell and which scan to build"
        } else {
            ""
        }
    );
    let version = env!("CARGO_PKG_VERSION");
    let _ = writeln!(
        s,
        "{}\n",
        match by {
            Writer::Reproduce => format!(
                "Written by `gyrolat reproduce` {version}, seed {}; do not edit: `cargo run --release -- reproduce` \
                 regenerates it and every file it links, to the bit. Each folder's `manifest.json` has its run.",
                f.config.seed()
            ),
            Writer::Fig2 => format!(
                "Written by `gyrolat fig2` {version} from seed {}: the Fig. 2 sections alone — do not edit: \
                 `cargo run --release -- reproduce` writes the whole supplement, the sensor studies included. \
                 Numbers: `fig2.csv`; run details: `manifest.json`.",
                f.config.seed()
            ),
        }
    );
}

fn method(s: &mut String, f: &Fig2) {
    let c = &f.config;
    let span = |v: &[f64]| {
        format!(
            "{}–{}° ({} values)",
            v.first().copied().unwrap_or(f64::NAN),
            v.last().copied().unwrap_or(f64::NAN),
            v.len()
        )
    };
    let _ = writeln!(s, "## 1. Method\n");
    let _ = writeln!(
        s,
        "| seed | trials per cell | latitude φ | initial azimuth A | true zero offset U0 | true scale factor k | noise σ_U/(kU) | C of (11), (13) |\n\
         |---|---|---|---|---|---|---|---|\n\
         | {} | {} | {} | {} | {} °/h | {} | {} | {:.6} |\n",
        c.seed(),
        thousands(c.trials()),
        span(c.lat_deg()),
        span(c.az_deg()),
        c.bias_deg_h(),
        c.scale_factor(),
        c.noise_ratio(),
        c.c_published()
    );
    let _ = writeln!(
        s,
        "One sensor with independent Gaussian noise on each reading at the paper's positions 1, 3, 4 and 5; (7) and \
         (9) share the trials. U0 exceeds the Earth rate and k ≠ 1, which the estimators must not notice. σ is \
         normalised by σ_U/(kU), as the paper's σ·U/σ_U. Figures: published formula dashed, first order (the exact \
         delta method) solid, Monte Carlo markers with 95 % intervals valid for non-normal errors.\n"
    );
}

fn panel(s: &mut String, n: usize, p: Panel, x: &PanelFindings) {
    let (what, eq) = match p {
        Panel::A => ("azimuth", "(7)"),
        Panel::B => ("latitude", "(9)"),
    };
    let _ = writeln!(s, "## {n}. Fig. {} — {what} by {eq}\n", p.name());
    let _ = writeln!(
        s,
        "![Fig. {0}](fig{0}.svg)\n\n![Fig. {0}: Monte Carlo σ over the published and first-order σ](fig{0}_ratios.svg)\n",
        p.name()
    );
    let published = p.published_eq();
    let share = |k: usize, of: usize| 100.0 * k as f64 / of.max(1) as f64;
    let _ = write!(
        s,
        "{} cells, {} trials, {} undefined; each σ known to ±{:.2} % (95 %). ",
        x.cells,
        thousands(x.trials),
        if x.undefined == 0 {
            "none".to_string()
        } else {
            thousands(x.undefined)
        },
        100.0 * x.widest_half_ci
    );
    let same = x.published_vs_first_order < 1e-9;
    if same {
        // (11) is first order: one comparison serves both.
        let _ = write!(
            s,
            "The published {published} is first order here (to {:.0e}). ",
            x.published_vs_first_order
        );
    }
    if let Some(d) = &x.largest_from_first_order {
        let _ = write!(
            s,
            "The largest deviation from {} is {}. ",
            if same {
                "it".to_string()
            } else {
                "first order".to_string()
            },
            deviation(d, if same { published } else { "first order" })
        );
    }
    let _ = write!(
        s,
        "{} lies outside the Monte Carlo interval in {} of {} cells ({:.1} %; 5 % by chance)",
        if same { published } else { "First order" },
        x.first_order_outside,
        x.first_order_defined,
        share(x.first_order_outside, x.first_order_defined)
    );
    if same {
        let _ = writeln!(s, ".\n");
        let _ = writeln!(
            s,
            "Per azimuth: [Appendix A](#a-the-published-formulas-per-azimuth).\n"
        );
        return;
    }
    let _ = writeln!(s, ".\n");
    let _ = write!(
        s,
        "The published {published} lies outside the interval in **{} of {} cells** ({:.1} %)",
        x.published_outside,
        x.cells,
        share(x.published_outside, x.cells)
    );
    if let Some(d) = &x.largest_from_published {
        let _ = write!(
            s,
            "; furthest off at φ = {}°, A = {}°: {:.5} against Monte Carlo {:.5}, {:.1} times as much",
            d.lat_deg,
            d.az_deg,
            d.reference,
            d.mc_std_norm,
            d.reference / d.mc_std_norm
        );
    }
    for &(lat, az, mc) in &x.published_diverges {
        let _ = write!(
            s,
            "; at φ = {lat}°, A = {az}° it diverges (`inf` in `fig2.csv`), Monte Carlo {mc:.4}"
        );
    }
    let _ = writeln!(
        s,
        ". Per azimuth (latitudes: [Appendix A](#a-the-published-formulas-per-azimuth)):\n"
    );
    let _ = writeln!(
        s,
        "| A | {published} outside the interval | largest {published}/Monte Carlo |\n|---|---|---|"
    );
    for c in &x.curves {
        let _ = writeln!(
            s,
            "| {}° | {} of {} | {:.3} |",
            c.az_deg,
            c.outside_lats.len(),
            c.cells,
            c.worst_published_over_mc
        );
    }
    let _ = writeln!(s);
}

fn claim_row(s: &mut String, c: &Claim) {
    let (claim, evidence) = match &c.evidence {
        Evidence::SmallestNearEquator {
            min,
            equator,
            gap_se,
            first_order,
        } => (
            "(7): smallest near the equator with A ≈ ±90°",
            format!(
                "least σ {:.4} at φ = {}°, A = {}°{}",
                min.2,
                min.0,
                min.1,
                if (min.0, min.1) == (equator.0, equator.1) {
                    format!(" (first order {first_order:.4})")
                } else {
                    format!(
                        "; at φ = {}°, A = {}°, {:.4} (first order {first_order:.4}), {gap_se:.1} standard errors above",
                        equator.0, equator.1, equator.2
                    )
                }
            ),
        ),
        Evidence::LargestAtZero {
            az_deg,
            lats,
            elsewhere,
        } => (
            "(7): at a given latitude, largest with A = 0",
            format!(
                "largest at A = {az_deg}° at {} of {lats} latitudes{}",
                lats - elsewhere.len(),
                if elsewhere.is_empty() {
                    String::new()
                } else {
                    format!(" (not at {})", runs(elsewhere))
                }
            ),
        ),
        Evidence::GrowsTowardsPole {
            az_deg,
            low,
            high,
            sec_growth,
            monotone,
        } => (
            "(7): grows without bound towards the pole",
            format!(
                "at A = {az_deg}°, {:.4} at φ = {}° to {:.4} at {}° (×{:.2}; sec φ: ×{sec_growth:.2}){}",
                low.1,
                low.0,
                high.1,
                high.0,
                high.1 / low.1,
                if *monotone {
                    ", rising on every curve"
                } else {
                    ", not rising on every curve"
                }
            ),
        ),
        Evidence::SmallestPolarAtZero {
            min,
            fine_min,
            first_order_at_zero,
        } => (
            "(9): smallest with A = 0 at polar latitudes",
            format!(
                "least σ {:.4} at φ = {}°, A = {}°{}",
                min.2,
                min.0,
                min.1,
                fine_min.map_or(String::new(), |(az, v)| format!(
                    "; first order's least, in 0.1° steps, {v:.5} at A = {az:.1}° ({:.5} at 0°)",
                    first_order_at_zero.unwrap_or(f64::NAN)
                ))
            ),
        ),
        Evidence::ModerateGrowth { high, low } => (
            "(9): with A = 0, grows only moderately towards the equator",
            format!(
                "{:.4} at φ = {}° to {:.4} at {}° (×{:.2})",
                high.1,
                high.0,
                low.1,
                low.0,
                low.1 / high.1
            ),
        ),
        Evidence::CriticalAtEquator {
            lat_deg,
            mc_range,
            first_order,
            published,
        } => (
            "(9): critical near the equator as A → ±90°",
            format!(
                "at φ = {lat_deg}°, {:.4}–{:.4} for every A (first order {first_order:.4}); the published (13) grows from {} to {}: the formula diverges, not the estimator",
                mc_range.0,
                mc_range.1,
                published.first().map_or("–".into(), |p| shown_at(*p)),
                published.last().map_or("–".into(), |p| shown_at(*p)),
            ),
        ),
    };
    let _ = writeln!(s, "| {claim} | {} | {evidence} |", verdict(c.holds));
}

/// A published value at an azimuth: `1.225 at A = 0°`, `∞ at A = 90°`.
fn shown_at((az, v): (f64, f64)) -> String {
    if v.is_finite() {
        format!("{v:.3} at A = {az}°")
    } else {
        format!("∞ at A = {az}°")
    }
}

fn claims(s: &mut String, n: usize, x: &Findings) {
    let _ = writeln!(s, "## {n}. The paper's claims, checked\n");
    let _ = writeln!(
        s,
        "From this run's Monte Carlo σ (first order off the grid):\n"
    );
    let _ = writeln!(s, "| the paper says | verdict | evidence |\n|---|---|---|");
    for c in x.claims.azimuth.iter().chain(&x.claims.latitude) {
        claim_row(s, c);
    }
    if let Some((plus, minus, published)) = x.claims.sign_of_azimuth {
        let _ = writeln!(
            s,
            "\nThe paper treats ±A alike; (9) does not: at φ = 45° first order gives {plus:.4} for A = +90° and {minus:.4} for −90°, (13) {published:.4} for both."
        );
    }
    let _ = writeln!(s);
}

fn means(s: &mut String, n: usize, x: &Findings) {
    let m = &x.means;
    let _ = writeln!(s, "## {n}. The mean error: second order\n");
    let per: Vec<String> = m
        .panels
        .iter()
        .map(|(p, c)| format!("{:.3} in Fig. {}", c.chi2_per_dof(), p.name()))
        .collect();
    let zero: Vec<String> = m
        .panels
        .iter()
        .map(|(_, c)| format!("{:.3}", c.chi2_zero / c.cells as f64))
        .collect();
    let ok = (m.all.chi2_per_dof() - 1.0).abs() <= m.band;
    let _ = write!(
        s,
        "First order predicts no mean error; the noise causes one at second order, ½ tr(HΣ) \
         (`second_order_mean_norm` in `fig2.csv`; closed forms in `docs/second_order.md`). The Monte Carlo means \
         against it give χ²/dof {} and {:.3} over both panels' {} cells, {} the 95 % band 1 ± {:.3}; against a zero \
         mean, {} and {:.3}: the means agree with {}. ",
        per.join(", "),
        m.all.chi2_per_dof(),
        m.all.cells,
        if ok { "inside" } else { "outside" },
        m.band,
        zero.join(", "),
        m.all.chi2_zero / m.all.cells as f64,
        if ok {
            "second order, not with first"
        } else {
            "neither closely"
        }
    );
    if let Some((share, p, lat, az)) = m.largest {
        let _ = write!(
            s,
            "The bias is at least 1 % of σ in {} cells and 10 % in {}; at most {:.2} % (Fig. {}, φ = {lat}°, A = {az}°). ",
            m.over_1_and_10_percent.0,
            m.over_1_and_10_percent.1,
            100.0 * share,
            p.name()
        );
    }
    let _ = writeln!(
        s,
        "Its share of σ grows linearly with the noise; where it reaches 1 % and 10 %, and the worst cells: [Appendix B](#b-the-mean-error).\n"
    );
}

fn validity(s: &mut String, n: usize, f: &Fig2, x: &Findings) {
    let t = &f.validity_test;
    let lats = crate::studies::fig2::validity_lats(&f.config);
    let first = f.validity_ratios.first().copied().unwrap_or(f64::NAN);
    let last = f.validity_ratios.last().copied().unwrap_or(f64::NAN);
    let _ = writeln!(s, "## {n}. Where first order holds\n");
    let _ = writeln!(s, "![validity map](fig2_validity.svg)\n");
    let _ = write!(
        s,
        "At {} latitudes ({}) and {} azimuths the noise was doubled from σ_U/(kU) = {first} to {last}, {} trials \
         a level, until the Monte Carlo σ departed from first order (|z| > {:.2}: Bonferroni over {} comparisons, {} % \
         family-wise; about {:.1} % of σ). ",
        lats.len(),
        runs_step(&lats),
        f.config.az_deg().len(),
        thousands(f.validity_trials),
        t.z,
        thousands(t.family),
        100.0 * t.alpha,
        100.0 * t.z / (2.0 * f.validity_trials as f64).sqrt()
    );
    for v in &x.validity {
        match v.first_departure {
            Some((level, lat, az, ratio)) => {
                let _ = write!(
                    s,
                    "Fig. {}: first at {level} (φ = {lat}°, A = {az}°{}){}. ",
                    v.panel.name(),
                    ratio.map_or(String::new(), |r| format!(", ratio {r:.3}")),
                    if v.never > 0 {
                        format!("; at {} places it holds up to {last}", v.never)
                    } else {
                        String::new()
                    }
                );
            }
            None => {
                let _ = write!(
                    s,
                    "In Fig. {} first order holds everywhere up to {last}. ",
                    v.panel.name()
                );
            }
        }
    }
    let _ = writeln!(s, "The maps: [Appendix C](#c-the-validity-maps).\n");
}

fn dwell(s: &mut String, n: &str, folder: &str, r: &DwellReport) {
    let _ = writeln!(s, "### {n} How long to dwell\n");
    let _ = writeln!(
        s,
        "First-order σ and RMS (with the systematic errors) against the dwell per position, 1 s to 10⁵ s, at \
         φ = {}°, A = {}°, six positions, {} s transitions; Monte Carlo ({} trials) at every tenth dwell and each \
         optimum (`{folder}/dwell.csv`).\n",
        r.lat_deg,
        r.az_deg,
        r.transition_s,
        thousands(r.trials)
    );
    let _ = writeln!(s, "![dwell]({folder}/dwell.svg)\n");
    let target = r.summary.iter().find_map(|m| m.target_deg);
    let _ = writeln!(
        s,
        "| estimator | least σ (°) | at a dwell of (s) | Monte Carlo σ there (°) | least RMS (°) | at a dwell of (s) |{}\n|---|---|---|---|---|---|{}",
        target.map_or(String::new(), |t| format!(
            " σ = {t}° from a dwell of (s) |"
        )),
        if target.is_some() { "---|" } else { "" }
    );
    let dwell = |x: Option<f64>| x.map_or("beyond the range".to_string(), seconds);
    for m in &r.summary {
        let _ = writeln!(
            s,
            "| {} ({}) | {:.3} | {} | {} | {:.3} | {} |{}",
            m.estimator.name(),
            m.quantity,
            m.first_order_min_std_deg,
            dwell(m.optimum_dwell_s),
            m.mc_at_optimum.map_or("–".into(), |x| format!(
                "{:.3} [{:.3}, {:.3}]",
                x.mc_std_deg, x.mc_std_lo_deg, x.mc_std_hi_deg
            )),
            m.first_order_min_rms_deg,
            dwell(m.rms_optimum_dwell_s),
            m.target_deg.map_or(String::new(), |_| format!(
                " {} |",
                m.dwell_for_target_s.map_or("never".to_string(), seconds)
            ))
        );
    }
    let _ = writeln!(s);
    let earlier = r.summary.iter().all(|m| {
        m.rms_optimum_dwell_s
            .zip(m.optimum_dwell_s)
            .is_some_and(|(a, b)| a < b)
    });
    if earlier {
        let _ = write!(
            s,
            "The RMS is least at shorter dwells than σ: there the systematic errors rule. "
        );
    }
    if let Some(t) = r.first_order_test {
        let departs: Vec<&str> = r
            .summary
            .iter()
            .filter(|m| m.first_order_holds == Some(false))
            .map(|m| m.estimator.name())
            .collect();
        let _ = write!(
            s,
            "{} (|z| ≤ {:.2}, {} % family-wise over {} checks).",
            if departs.is_empty() {
                "First order holds at every checked dwell".to_string()
            } else {
                format!(
                    "First order departs from Monte Carlo for {}: trust the Monte Carlo points",
                    departs.join(", ")
                )
            },
            t.z,
            100.0 * t.alpha,
            t.family
        );
    }
    let _ = writeln!(s, "\n");
}

fn samples(s: &mut String, n: &str, folder: &str, r: &SamplesReport, change: &str) {
    let _ = writeln!(s, "### {n} Its noise, sample by sample\n");
    let _ = writeln!(
        s,
        "The preset with {change}, so that each Allan term rules some τ: a static record of {:.0} h at {} Hz, its \
         Allan deviation and IEEE Std 952 fit (`{folder}/allan.csv`), and {} scans taken sample by sample against \
         the per-reading model of the other studies.\n",
        r.samples as f64 / r.rate_hz / 3600.0,
        r.rate_hz,
        thousands(r.modes.first().map_or(0, |m| m.trials))
    );
    let _ = writeln!(s, "![allan]({folder}/allan.svg)\n");
    let _ = writeln!(
        s,
        "| coefficient | unit | configured | recovered | error |\n|---|---|---|---|---|"
    );
    let mut gm_seen = false;
    let mut absent = Vec::new();
    for c in &r.coefficients {
        if c.configured == 0.0 && !c.determined {
            absent.push(c.symbol);
            continue;
        }
        let name = if c.noise == crate::num::allan::Noise::GaussMarkov && gm_seen {
            "Gauss–Markov correlation time τc".to_string()
        } else {
            gm_seen |= c.noise == crate::num::allan::Noise::GaussMarkov;
            format!(
                "{} {}",
                crate::studies::allan::name(c.noise),
                c.noise.symbol()
            )
        };
        let d = super::table::decimals(&[Some(c.configured), c.recovered], 3);
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} |",
            c.unit,
            super::table::fixed(Some(c.configured), d),
            if c.determined {
                super::table::fixed(c.recovered, d)
            } else {
                "not determined".into()
            },
            match c.relative_error.filter(|x| x.is_finite() && c.determined) {
                Some(e) => format!("{:+.1} %", 100.0 * e),
                None => "–".into(),
            }
        );
    }
    if !absent.is_empty() {
        let _ = writeln!(
            s,
            "\n{}: none configured, none determined.",
            absent.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\n| estimator | σ sample by sample (°) | σ per reading (°) | first order (°) |\n|---|---|---|---|"
    );
    let mut worst: f64 = 0.0;
    for m in &r.modes {
        let (zm, zs) = m.z();
        worst = worst.max(zm.abs()).max(zs.abs());
        let (a, b) = (m.samples, m.readings);
        let _ = writeln!(
            s,
            "| {} | {:.3} [{:.3}, {:.3}] | {:.3} [{:.3}, {:.3}] | {} |",
            m.estimator.name(),
            a.mc_std_deg,
            a.mc_std_lo_deg,
            a.mc_std_hi_deg,
            b.mc_std_deg,
            b.mc_std_lo_deg,
            b.mc_std_hi_deg,
            m.first_order_std_deg
                .map_or("–".into(), |x| format!("{x:.3}")),
        );
    }
    let _ = writeln!(
        s,
        "\nThe modes differ by at most {worst:.1} standard errors in mean and σ{}.\n",
        if worst < 3.0 {
            ": the per-reading model holds sample by sample"
        } else {
            ", more than chance allows"
        }
    );
}

/// The best row of each scheme for quantity `q`, in rank order.
fn best_per_scheme(r: &SchemesReport, q: Quantity) -> Vec<&SchemeRow> {
    let mut seen: Vec<&str> = Vec::new();
    super::text::ranked(r, q)
        .into_iter()
        .filter(|x| {
            let new = !seen.contains(&x.scheme);
            seen.push(x.scheme);
            new
        })
        .collect()
}

fn schemes(s: &mut String, n: &str, list: &[(String, &SchemesReport)]) {
    let Some((_, first)) = list.first() else {
        return;
    };
    let _ = writeln!(s, "## {n} Which scheme to build\n");
    let _ = writeln!(
        s,
        "Every scan scheme at its best split of {} s (dwells and {} s transitions, or a carousel's turning) at \
         φ = {}°, ranked by its median over twelve azimuths of the expected RMS √(noise-free error² + first-order σ²), \
         in degrees; the set-ups and the Monte Carlo check at A = {}°: [Appendix D](#d-the-schemes-against-monte-carlo).\n",
        first.budget_s, first.transition_s, first.lat_deg, first.az_deg
    );
    let _ = writeln!(
        s,
        "| sensor | azimuth: best | second | third | latitude: best | second |\n|---|---|---|---|---|---|"
    );
    let budgets = || list.iter().filter(|(_, r)| r.target_deg.is_none());
    for (_, r) in budgets() {
        let cells = |q: Quantity, k: usize| {
            let rows = best_per_scheme(r, q);
            let d = super::table::decimals(
                &rows
                    .iter()
                    .map(|x| x.expected_median_rms_deg)
                    .collect::<Vec<_>>(),
                3,
            );
            (0..k)
                .map(|i| {
                    rows.get(i).map_or("–".to_string(), |x| {
                        format!(
                            "{} {}",
                            x.scheme,
                            super::table::fixed(x.expected_median_rms_deg, d)
                        )
                    })
                })
                .collect::<Vec<_>>()
        };
        let (az, lat) = (cells(Quantity::Azimuth, 3), cells(Quantity::Latitude, 2));
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            r.preset.as_deref().unwrap_or("the sensor"),
            az.join(" | "),
            lat.join(" | ")
        );
    }
    let _ = writeln!(s);
    for (folder, r) in budgets() {
        let _ = writeln!(
            s,
            "![schemes for {}]({folder}/schemes.svg)\n",
            r.preset.as_deref().unwrap_or("the sensor")
        );
    }
    for (folder, r) in budgets().filter(|(_, r)| !r.budget.is_empty()) {
        let _ = writeln!(
            s,
            "![error budget of the best designs for {}]({folder}/schemes_budget.svg)\n",
            r.preset.as_deref().unwrap_or("the sensor")
        );
    }
    for (folder, r) in list {
        target(s, folder, r);
    }
    let _ = writeln!(
        s,
        "`two_pos_az` (two_position, maytag) cannot tell A from −A: a coarse azimuth must resolve it.\n"
    );
}

/// A target search's answer in the body: the fastest scheme of each
/// quantity and the time-to-accuracy plots; every scheme's time in
/// Appendix E ([`appendix_e`]).
fn target(s: &mut String, folder: &str, r: &SchemesReport) {
    let Some(t) = r.target_deg else {
        return;
    };
    let fastest = |q: Quantity| {
        best_per_scheme(r, q)
            .first()
            .map_or("none".to_string(), |x| {
                format!("{q}: {} in {:.0} s", x.scheme, x.scan_s)
            })
    };
    let _ = writeln!(
        s,
        "To a target: the shortest time in which each scheme's {} expected RMS meets {t}° for {} at φ = {}° on a table of {} — fastest for {}, for {} (every scheme: [Appendix E](#e-the-schemes-to-a-target)).\n",
        if r.worst_azimuth { "worst" } else { "median" },
        r.preset.as_deref().unwrap_or("the sensor"),
        r.lat_deg,
        table_words(&r.table),
        fastest(Quantity::Azimuth),
        fastest(Quantity::Latitude),
    );
    for q in [Quantity::Azimuth, Quantity::Latitude] {
        if r.time_curve.iter().any(|p| p.quantity == q) {
            let _ = writeln!(s, "![time to {t}° in {q}]({folder}/schemes_time_{q}.svg)\n");
        }
    }
}

/// Every scheme's shortest time to the target of each target search in
/// `list`, ranked, and those that do not reach it.
fn appendix_e(s: &mut String, list: &[(String, &SchemesReport)]) {
    for (folder, r) in list {
        let Some(t) = r.target_deg else {
            continue;
        };
        let _ = writeln!(
            s,
            "### E. The schemes to a target\n\n`{folder}`: each scheme's shortest total time to a {} expected RMS of {t}°, searched up to {} s (halvings, then bisection to 0.54 %); carousels turn no faster than the table, each stop-and-go transition is the mean of its turns at the table's limits plus the settling; Monte Carlo at A = {}° ({} trials).\n",
            if r.worst_azimuth { "worst" } else { "median" },
            r.budget_s,
            r.az_deg,
            thousands(r.trials)
        );
        let _ = writeln!(
            s,
            "| quantity | scheme | estimator | time (s) | set-up | median expected RMS | Monte Carlo RMS at A = {} |\n|---|---|---|---|---|---|---|",
            r.az_deg
        );
        for q in [Quantity::Azimuth, Quantity::Latitude] {
            for x in best_per_scheme(r, q) {
                let _ = writeln!(
                    s,
                    "| {q} | {} | {} | {:.0} | {} | {} | {} |",
                    x.scheme,
                    x.estimator,
                    x.scan_s,
                    setup_label(x),
                    super::table::fixed(x.expected_median_rms_deg, 3),
                    match (x.mc_rms_deg, x.mc_rms_lo_deg, x.mc_rms_hi_deg) {
                        (Some(m), Some(lo), Some(hi)) => format!("{m:.3} [{lo:.3}, {hi:.3}]"),
                        _ => "–".into(),
                    }
                );
            }
        }
        for u in &r.unreached {
            let _ = writeln!(
                s,
                "| {} | {} | {} | > {} | – | {} at best | – |",
                u.quantity,
                u.scheme,
                u.estimator,
                r.budget_s,
                super::table::fixed(u.best_rms_deg, 3)
            );
        }
        let _ = writeln!(s);
    }
}

/// A table's limits in words.
fn table_words(t: &crate::studies::schemes::Table) -> String {
    let w = super::text::table_limits(t, true);
    if w.is_empty() {
        "no limits".into()
    } else {
        w.join(", ")
    }
}

fn appendix_d(s: &mut String, list: &[(String, &SchemesReport)]) {
    let Some((_, first)) = list.first() else {
        return;
    };
    let _ = writeln!(
        s,
        "### D. The schemes against Monte Carlo\n\nThe best estimator of each scheme, its median expected RMS and the Monte Carlo RMS at A = {}° ({} trials) with its 95 % interval, in degrees; * marks an expected RMS at A = {}° outside that interval, where Monte Carlo is the truth. Every estimator: `schemes.txt` and `schemes.csv`.\n",
        first.az_deg,
        thousands(first.trials),
        first.az_deg
    );
    for (folder, r) in list.iter().filter(|(_, r)| r.target_deg.is_none()) {
        let _ = writeln!(
            s,
            "`{folder}`\n\n| quantity | scheme | estimator | set-up | median expected RMS | expected RMS at A = {} | Monte Carlo RMS at A = {} |\n|---|---|---|---|---|---|---|",
            r.az_deg, r.az_deg
        );
        for q in [Quantity::Azimuth, Quantity::Latitude] {
            let rows = best_per_scheme(r, q);
            let d = super::table::decimals(
                &rows
                    .iter()
                    .map(|x| x.expected_median_rms_deg)
                    .collect::<Vec<_>>(),
                3,
            );
            for x in rows {
                let _ = writeln!(
                    s,
                    "| {q} | {} | {} | {} | {} | {} | {} [{}, {}]{} |",
                    x.scheme,
                    x.estimator.name(),
                    setup_label(x),
                    super::table::fixed(x.expected_median_rms_deg, d),
                    super::table::fixed(x.expected_rms_deg, d),
                    super::table::fixed(x.mc_rms_deg, d),
                    super::table::fixed(x.mc_rms_lo_deg, d),
                    super::table::fixed(x.mc_rms_hi_deg, d),
                    if x.expected_rms_in_ci == Some(false) {
                        " *"
                    } else {
                        ""
                    }
                );
            }
        }
        let _ = writeln!(s);
    }
}

fn appendix_a(s: &mut String, f: &Fig2, x: &Findings) {
    let _ = writeln!(s, "### A. The published formulas per azimuth\n");
    for p in Panel::BOTH {
        let pf = x.panel(p);
        let e = p.published_eq();
        let _ = writeln!(
            s,
            "Fig. {}: cells where {e} lies outside the Monte Carlo 95 % interval.\n\n| A | cells | latitudes | largest \\|Monte Carlo/{e} − 1\\| |\n|---|---|---|---|",
            p.name()
        );
        for c in &pf.curves {
            let _ = writeln!(
                s,
                "| {}° | {} of {} | {} | {:.2} % |",
                c.az_deg,
                c.outside_lats.len(),
                c.cells,
                runs(&c.outside_lats),
                100.0 * c.worst_relative
            );
        }
        let _ = writeln!(s);
    }
    let _ = f;
}

fn appendix_b(s: &mut String, f: &Fig2, x: &Findings) {
    let m = &x.means;
    let _ = writeln!(s, "### B. The mean error\n");
    let _ = writeln!(
        s,
        "The cells whose Monte Carlo mean departs most from second order, (mc_mean_norm − second_order_mean_norm)/mc_mean_se_norm; with {} cells, |z| near 3 is what chance gives.\n\n| panel | φ | A | Monte Carlo mean | second order | z |\n|---|---|---|---|---|---|",
        m.all.cells
    );
    for (_, c) in &m.panels {
        for &(i, z) in &c.worst {
            let r = &f.rows[i];
            let _ = writeln!(
                s,
                "| {} | {}° | {}° | {:.4} ± {:.4} | {:.4} | {z:+.2} |",
                r.figure.name(),
                r.lat_deg,
                r.az_deg,
                r.mc_mean_norm.unwrap_or(f64::NAN),
                r.mc_mean_se_norm.unwrap_or(f64::NAN),
                r.second_order_mean_norm.unwrap_or(f64::NAN)
            );
        }
    }
    let _ = writeln!(
        s,
        "\nThe noise σ_U/(kU) at which the second-order bias reaches 1 % and 10 % of σ, the smallest over the grid's azimuths (which one in brackets); second-order theory, so an extrapolation beyond where first order holds:\n\n\
         | φ | Fig. 2a: 1 % of σ | 10 % | Fig. 2b: 1 % of σ | 10 % |\n|---|---|---|---|---|"
    );
    for t in &m.thresholds {
        let cells: Vec<String> = t
            .levels
            .iter()
            .map(|l| l.map_or("no bias".into(), |(v, az)| format!("{v:.3} ({az}°)")))
            .collect();
        let _ = writeln!(s, "| {}° | {} |", t.lat_deg, cells.join(" | "));
    }
    let _ = writeln!(s);
}

fn appendix_c(s: &mut String, f: &Fig2) {
    let lats = crate::studies::fig2::validity_lats(&f.config);
    let last = f.validity_ratios.last().copied().unwrap_or(f64::NAN);
    let _ = writeln!(
        s,
        "### C. The validity maps\n\nThe first noise σ_U/(kU) at which the Monte Carlo σ or mean departs from first order (Section 6's test, on both); `> {last}`: it holds at every level tried.\n"
    );
    for p in Panel::BOTH {
        let _ = writeln!(
            s,
            "Fig. {}\n\n| φ | {} |\n|---|{}",
            p.name(),
            f.config
                .az_deg()
                .iter()
                .map(|a| format!("A = {a}°"))
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(f.config.az_deg().len())
        );
        for &lat in &lats {
            let cells: Vec<String> = f
                .config
                .az_deg()
                .iter()
                .map(|&az| {
                    f.validity
                        .iter()
                        .find(|v| v.figure == p && v.lat_deg == lat && v.az_deg == az)
                        .map_or(String::new(), |v| {
                            v.departs_at.map_or(format!("> {last}"), |x| format!("{x}"))
                        })
                })
                .collect();
            let _ = writeln!(s, "| {lat}° | {} |", cells.join(" | "));
        }
        let _ = writeln!(s);
    }
}

/// The report of a Fig. 2 run `f` with its findings `x`, and (by
/// `reproduce`) the sensor studies beyond the paper.
pub fn report(f: &Fig2, x: &Findings, beyond: Option<&Beyond>) -> String {
    let by = if beyond.is_some() {
        Writer::Reproduce
    } else {
        Writer::Fig2
    };
    let mut s = String::new();
    header(&mut s, f, by);
    method(&mut s, f);
    panel(&mut s, 2, Panel::A, x.panel(Panel::A));
    panel(&mut s, 3, Panel::B, x.panel(Panel::B));
    claims(&mut s, 4, x);
    means(&mut s, 5, x);
    validity(&mut s, 6, f, x);
    if let Some(b) = beyond {
        let _ = writeln!(
            s,
            "## 7. Beyond the paper: a tactical fibre-optic gyro\n\n\
             A sensor of the preset `{}`, with every error of its class (values and sources: `gyrolat presets`; model: `docs/errors.md`).\n",
            b.dwell.1.preset.as_deref().unwrap_or("tactical_fog")
        );
        dwell(&mut s, "7.1", b.dwell.0, b.dwell.1);
        samples(&mut s, "7.2", b.samples.0, b.samples.1, b.samples.2);
        schemes(&mut s, "8.", &b.schemes);
    }
    let _ = writeln!(s, "{APPENDICES}\n");
    appendix_a(&mut s, f, x);
    appendix_b(&mut s, f, x);
    appendix_c(&mut s, f);
    if let Some(b) = beyond {
        appendix_d(&mut s, &b.schemes);
        appendix_e(&mut s, &b.schemes);
    }
    s
}

/// The report `gyrolat fig2` writes: the Fig. 2 sections of [`report`].
pub fn fig2(f: &Fig2) -> String {
    report(f, &Findings::of(f), None)
}

/// Words in `text` as `wc -w` counts them, less table rules and cell
/// bars (`|---|`, `|`), which are no words.
pub fn words(text: &str) -> usize {
    text.split_whitespace()
        .filter(|w| !w.chars().all(|c| c == '|' || c == '-'))
        .count()
}

/// The words of the report's body: everything before [`APPENDICES`].
pub fn body_words(report: &str) -> usize {
    words(report.split(APPENDICES).next().unwrap_or(report))
}
