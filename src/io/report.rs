//! `report.md`: what the Fig. 2 run found, every number computed from it.

use std::fmt::Write;

use crate::studies::fig2::{
    Fig2, Panel, Row, bias_reaches, first_order_at, mean_check, validity_lats,
};

fn pct(x: f64) -> String {
    format!("{:+.2} %", 100.0 * x)
}

fn rows(f: &Fig2, p: Panel) -> Vec<&Row> {
    f.rows.iter().filter(|r| r.figure == p).collect()
}

fn at(f: &Fig2, p: Panel, lat: f64, az: f64) -> Option<&Row> {
    f.rows
        .iter()
        .find(|r| r.figure == p && r.lat_deg == lat && r.az_deg == az)
}

/// A deviation of the Monte Carlo σ from a reference, with its interval and
/// its size in standard errors.
struct Deviation<'a> {
    row: &'a Row,
    reference: f64,
    z: f64,
}

fn largest<'a>(rs: &[&'a Row], reference: impl Fn(&Row) -> Option<f64>) -> Option<Deviation<'a>> {
    rs.iter()
        .filter_map(|r| {
            let refv = reference(r).filter(|v| v.is_finite() && *v > 0.0)?;
            let z = (r.mc_std_norm? - refv) / r.std_se()?;
            Some(Deviation {
                row: r,
                reference: refv,
                z,
            })
        })
        .max_by(|a, b| {
            let ra = (a.row.mc_std_norm.unwrap_or(0.0) / a.reference - 1.0).abs();
            let rb = (b.row.mc_std_norm.unwrap_or(0.0) / b.reference - 1.0).abs();
            ra.total_cmp(&rb)
        })
}

fn describe(d: &Deviation, what: &str) -> String {
    let r = d.row;
    let (mc, lo, hi) = (
        r.mc_std_norm.unwrap_or(f64::NAN),
        r.mc_std_lo_norm.unwrap_or(f64::NAN),
        r.mc_std_hi_norm.unwrap_or(f64::NAN),
    );
    format!(
        "at φ = {}°, A = {}°: Monte Carlo {:.5} (95 % CI {:.5}–{:.5}) against {what} {:.5}, {} ({:+.1} standard errors)",
        r.lat_deg,
        r.az_deg,
        mc,
        lo,
        hi,
        d.reference,
        pct(mc / d.reference - 1.0),
        d.z
    )
}

fn outside(r: &Row, v: Option<f64>) -> Option<bool> {
    let v = v?;
    Some(v < r.mc_std_lo_norm? || v > r.mc_std_hi_norm?)
}

/// Latitude runs `a–b°` of a sorted list, for summaries.
fn runs(lats: &[f64]) -> String {
    if lats.is_empty() {
        return "none".into();
    }
    let mut out = Vec::new();
    let mut start = lats[0];
    let mut prev = lats[0];
    for &l in &lats[1..] {
        if l - prev > 1.0 + 1e-9 {
            out.push(if start == prev {
                format!("{start}°")
            } else {
                format!("{start}–{prev}°")
            });
            start = l;
        }
        prev = l;
    }
    out.push(if start == prev {
        format!("{start}°")
    } else {
        format!("{start}–{prev}°")
    });
    out.join(", ")
}

fn verdict(ok: bool) -> &'static str {
    if ok { "**holds**" } else { "**does not hold**" }
}

fn panel_section(s: &mut String, f: &Fig2, p: Panel) {
    let rs = rows(f, p);
    let est = p.estimator();
    let _ = writeln!(
        s,
        "\n## Fig. {} — {} by eq. ({})\n",
        p.name(),
        if p == Panel::A { "azimuth" } else { "latitude" },
        &est.name()[2..]
    );
    let _ = writeln!(s, "![Fig. {}](fig{}.svg)\n", p.name(), p.name());
    let _ = writeln!(
        s,
        "![Fig. {} ratios](fig{}_ratios.svg)\n",
        p.name(),
        p.name()
    );
    let undefined: u64 = rs.iter().map(|r| r.undefined).sum();
    let trials: u64 = rs.iter().map(|r| r.trials).sum();
    let half = rs
        .iter()
        .filter_map(|r| Some((r.mc_std_hi_norm? - r.mc_std_lo_norm?) / (2.0 * r.mc_std_norm?)))
        .fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "- {} cells, {} trials, {} undefined. Widest 95 % interval of σ: ±{:.2} % of σ.",
        rs.len(),
        trials,
        undefined,
        100.0 * half
    );
    if let Some(d) = largest(&rs, |r| Some(r.published_std_norm)) {
        let _ = writeln!(
            s,
            "- Largest deviation from the published {}: {}.",
            p.published_eq(),
            describe(&d, "published")
        );
    }
    if let Some(d) = largest(&rs, |r| r.first_order_std_norm) {
        let _ = writeln!(
            s,
            "- Largest deviation from first order: {}.",
            describe(&d, "first order")
        );
    }
    let diverge: Vec<&&Row> = rs
        .iter()
        .filter(|r| !r.published_std_norm.is_finite())
        .collect();
    if !diverge.is_empty() {
        let cells: Vec<String> = diverge
            .iter()
            .map(|r| format!("(φ = {}°, A = {}°)", r.lat_deg, r.az_deg))
            .collect();
        let _ = writeln!(
            s,
            "- The published formula diverges at {} (`published_std_norm = inf` in `fig2.csv`); the Monte Carlo σ there is finite: {}.",
            cells.join(", "),
            diverge
                .iter()
                .map(|r| format!("{:.4}", r.mc_std_norm.unwrap_or(f64::NAN)))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let n_pub = rs
        .iter()
        .filter(|r| outside(r, Some(r.published_std_norm)) == Some(true))
        .count();
    let n_lin_def = rs
        .iter()
        .filter(|r| outside(r, r.first_order_std_norm).is_some())
        .count();
    let n_lin = rs
        .iter()
        .filter(|r| outside(r, r.first_order_std_norm) == Some(true))
        .count();
    let _ = writeln!(
        s,
        "- The published value lies outside the Monte Carlo 95 % interval in **{} of {} cells** ({:.1} %); first order in {} of {} ({:.1} %; about 5 % is expected by chance when first order is right).",
        n_pub,
        rs.len(),
        100.0 * n_pub as f64 / rs.len() as f64,
        n_lin,
        n_lin_def,
        100.0 * n_lin as f64 / n_lin_def.max(1) as f64
    );
    let _ = writeln!(
        s,
        "\n| A | cells where published is outside the MC interval | latitudes | largest \\|MC/published − 1\\| |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for &az in f.config.az_deg() {
        let c: Vec<&&Row> = rs.iter().filter(|r| r.az_deg == az).collect();
        let out: Vec<f64> = c
            .iter()
            .filter(|r| outside(r, Some(r.published_std_norm)) == Some(true))
            .map(|r| r.lat_deg)
            .collect();
        let worst = c
            .iter()
            .filter(|r| r.published_std_norm.is_finite())
            .filter_map(|r| Some((r.mc_std_norm? / r.published_std_norm - 1.0).abs()))
            .fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "| {az}° | {} of {} | {} | {:.2} % |",
            out.len(),
            c.len(),
            runs(&out),
            100.0 * worst
        );
    }
}

fn claims(s: &mut String, f: &Fig2) {
    let cfg = &f.config;
    let _ = writeln!(s, "\n## The paper's claims, checked\n");
    let _ = writeln!(
        s,
        "Each verdict is computed from the Monte Carlo σ of this run (first order where the grid does not reach).\n"
    );
    // Azimuth (7).
    let a = rows(f, Panel::A);
    let min = a.iter().filter(|r| r.mc_std_norm.is_some()).min_by(|x, y| {
        x.mc_std_norm
            .unwrap_or(0.0)
            .total_cmp(&y.mc_std_norm.unwrap_or(0.0))
    });
    let lat0 = cfg.lat_deg().iter().copied().fold(f64::INFINITY, f64::min);
    let az_max = cfg
        .az_deg()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let az_min = cfg.az_deg().iter().copied().fold(f64::INFINITY, f64::min);
    let lat_top = cfg
        .lat_deg()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(s, "### Azimuth by (7)\n");
    if let (Some(m), Some(e)) = (min, at(f, Panel::A, lat0, az_max)) {
        // The minimum over a flat-bottomed surface moves with Monte Carlo
        // noise: the claim holds if it is at A = 90° and the equator cell is
        // within 3 standard errors of it.
        let gap = e.mc_std_norm.unwrap_or(f64::NAN) - m.mc_std_norm.unwrap_or(f64::NAN);
        let se = e
            .std_se()
            .unwrap_or(f64::NAN)
            .hypot(m.std_se().unwrap_or(f64::NAN));
        let ok = m.az_deg == az_max && gap <= 3.0 * se;
        let _ = writeln!(
            s,
            "1. *Smallest near the equator with A ≈ ±90°.* The smallest σ on the grid is {:.4} at φ = {}°, A = {}°; at φ = {}°, A = {}° it is {:.4}, {:.1} standard errors above: {}. (First order: {:.4} at the equator with A = 90°, where sec φ·√(1 + 2cos²A) is smallest.)",
            m.mc_std_norm.unwrap_or(f64::NAN),
            m.lat_deg,
            m.az_deg,
            lat0,
            az_max,
            e.mc_std_norm.unwrap_or(f64::NAN),
            gap / se,
            verdict(ok),
            e.first_order_std_norm.unwrap_or(f64::NAN)
        );
    }
    let mut not_max = Vec::new();
    for &lat in cfg.lat_deg() {
        let best = a
            .iter()
            .filter(|r| r.lat_deg == lat && r.mc_std_norm.is_some())
            .max_by(|x, y| {
                x.mc_std_norm
                    .unwrap_or(0.0)
                    .total_cmp(&y.mc_std_norm.unwrap_or(0.0))
            });
        if let Some(b) = best
            && b.az_deg != az_min
        {
            not_max.push(lat);
        }
    }
    let _ = writeln!(
        s,
        "2. *At a given latitude, largest with A = 0.* The largest σ over A is at A = {}° at {} of {} latitudes (elsewhere: {}): {}.",
        az_min,
        cfg.lat_deg().len() - not_max.len(),
        cfg.lat_deg().len(),
        runs(&not_max),
        verdict(not_max.is_empty())
    );
    if let (Some(lo), Some(hi)) = (
        at(f, Panel::A, lat0, az_min),
        at(f, Panel::A, lat_top, az_min),
    ) {
        let growth = hi.mc_std_norm.unwrap_or(f64::NAN) / lo.mc_std_norm.unwrap_or(f64::NAN);
        let monotone = cfg.az_deg().iter().all(|&az| {
            let c: Vec<f64> = a
                .iter()
                .filter(|r| r.az_deg == az)
                .filter_map(|r| r.mc_std_norm)
                .collect();
            c.windows(2).all(|w| w[1] > w[0] * 0.99)
        });
        let _ = writeln!(
            s,
            "3. *Grows without bound towards the pole.* At A = {}° σ grows from {:.4} at φ = {}° to {:.4} at φ = {}° (×{:.2}; first order grows as sec φ, ×{:.2}), rising with latitude on every curve: {}; at the pole itself azimuth is undefined and every trial is counted as such.",
            az_min,
            lo.mc_std_norm.unwrap_or(f64::NAN),
            lat0,
            hi.mc_std_norm.unwrap_or(f64::NAN),
            lat_top,
            growth,
            lat0.to_radians().cos() / lat_top.to_radians().cos(),
            verdict(monotone && growth > 5.0)
        );
    }
    // Latitude (9).
    let b = rows(f, Panel::B);
    let _ = writeln!(s, "\n### Latitude by (9)\n");
    if let Some(m) = b.iter().filter(|r| r.mc_std_norm.is_some()).min_by(|x, y| {
        x.mc_std_norm
            .unwrap_or(0.0)
            .total_cmp(&y.mc_std_norm.unwrap_or(0.0))
    }) {
        // A finer first-order search over A at the polar edge of the grid.
        let fine: Vec<(f64, f64)> = (0..=900)
            .map(|i| f64::from(i) / 10.0)
            .filter_map(|az| Some((az, first_order_at(cfg, Panel::B, m.lat_deg, az)?)))
            .collect();
        let best = fine.iter().copied().min_by(|x, y| x.1.total_cmp(&y.1));
        let ok = m.az_deg == az_min && m.lat_deg == lat_top;
        let _ = writeln!(
            s,
            "1. *Smallest with A = 0 at polar latitudes.* The smallest σ on the grid is {:.4} at φ = {}°, A = {}°: {}{}.",
            m.mc_std_norm.unwrap_or(f64::NAN),
            m.lat_deg,
            m.az_deg,
            verdict(ok),
            best.map_or(String::new(), |(az, v)| format!(
                " on the grid; first order, searched in 0.1° steps at φ = {}°, has its minimum {:.5} at A = {:.1}°, slightly off A = 0 ({:.5})",
                m.lat_deg,
                v,
                az,
                first_order_at(cfg, Panel::B, m.lat_deg, 0.0).unwrap_or(f64::NAN)
            ))
        );
    }
    if let (Some(lo), Some(hi)) = (
        at(f, Panel::B, lat0, az_min),
        at(f, Panel::B, lat_top, az_min),
    ) {
        let g = lo.mc_std_norm.unwrap_or(f64::NAN) / hi.mc_std_norm.unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "2. *With A = 0, grows only moderately towards the equator.* σ goes from {:.4} at φ = {}° to {:.4} at φ = {}° (×{:.2}): {}.",
            hi.mc_std_norm.unwrap_or(f64::NAN),
            lat_top,
            lo.mc_std_norm.unwrap_or(f64::NAN),
            lat0,
            g,
            verdict(g > 1.0 && g < 3.0)
        );
    }
    let eq: Vec<&&Row> = b.iter().filter(|r| r.lat_deg == lat0).collect();
    let (mn, mx) = eq
        .iter()
        .filter_map(|r| r.mc_std_norm)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let pub_eq: Vec<String> = eq
        .iter()
        .map(|r| format!("{}° → {:.3}", r.az_deg, r.published_std_norm))
        .collect();
    let critical = mx / mn > 2.0;
    let _ = writeln!(
        s,
        "3. *Critical near the equator as A → ±90°.* At φ = {}° the Monte Carlo σ stays between {:.4} and {:.4} for every A on the grid (first order: √2/2·√3 = {:.4} for all A), while the published (13) gives {}: {}. The paper's formula, not the estimator, diverges there.",
        lat0,
        mn,
        mx,
        (1.5f64).sqrt(),
        pub_eq.join(", "),
        verdict(critical)
    );
    let plus = first_order_at(cfg, Panel::B, 45.0, 90.0);
    let minus = first_order_at(cfg, Panel::B, 45.0, -90.0);
    if let (Some(p), Some(m)) = (plus, minus) {
        let _ = writeln!(
            s,
            "\nThe paper treats ±A alike; (9) does not. First order at φ = 45° gives {:.4} for A = +90° and {:.4} for A = −90° (the term −2 sin φ cos φ sin A in σ² changes sign), and (13) gives the same {:.4} for both.",
            p,
            m,
            Panel::B.published(45.0, 90.0, cfg.c_published())
        );
    }
}

/// The 95 % band of `χ²/dof` for `dof` degrees of freedom, normal approximation.
fn chi2_band(dof: usize) -> f64 {
    crate::num::stats::Z_975 * (2.0 / dof as f64).sqrt()
}

fn means(s: &mut String, f: &Fig2) {
    let _ = writeln!(s, "\n## Mean error: Monte Carlo against second order\n");
    let _ = writeln!(
        s,
        "First order predicts no mean error for (7) and (9); the noise causes one at second order, E[f(U)] − f(μ) ≈ ½ tr(HΣ), `second_order_mean_norm` in `fig2.csv` (normalised like `mc_mean_norm`; by second-order dual numbers through the estimators' code, closed forms in `docs/second_order.md`: −sin 2A/(2cos²φ)·σ_U/(kU) for (7)). χ² = Σ((mc_mean_norm − second_order_mean_norm)/mc_mean_se_norm)² over the cells, one degree of freedom per cell; if the prediction is right χ²/dof is 1 within ±{:.3} (95 %, for {} cells).\n",
        chi2_band(f.rows.len()),
        f.rows.len()
    );
    let all = mean_check(f.rows.iter().enumerate(), 0);
    let _ = writeln!(
        s,
        "| cells | χ²/dof against second order | χ²/dof against zero (first order) | worst cells, (mc_mean_norm − second order)/SE |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    let describe = |c: &crate::studies::fig2::MeanCheck| {
        c.worst
            .iter()
            .map(|&(i, z)| {
                let r = &f.rows[i];
                format!(
                    "{} φ = {}°, A = {}°: {:.4} ± {:.4} vs {:.4} ({z:+.2})",
                    r.figure.name(),
                    r.lat_deg,
                    r.az_deg,
                    r.mc_mean_norm.unwrap_or(f64::NAN),
                    r.mc_mean_se_norm.unwrap_or(f64::NAN),
                    r.second_order_mean_norm.unwrap_or(f64::NAN)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    for p in Panel::BOTH {
        let c = mean_check(f.rows.iter().enumerate().filter(|(_, r)| r.figure == p), 3);
        let _ = writeln!(
            s,
            "| Fig. {}: {} | **{:.3}** | {:.3} | {} |",
            p.name(),
            c.cells,
            c.chi2_per_dof(),
            c.chi2_zero / c.cells as f64,
            describe(&c)
        );
    }
    let band = chi2_band(all.cells);
    let ok = (all.chi2_per_dof() - 1.0).abs() <= band;
    let _ = writeln!(
        s,
        "| both: {} | **{:.3}** | {:.3} | |\n\nOver both panels χ²/dof = {:.3} ({}), against {:.3} for a zero mean.",
        all.cells,
        all.chi2_per_dof(),
        all.chi2_zero / all.cells as f64,
        all.chi2_per_dof(),
        if ok {
            format!(
                "within the 95 % band 1 ± {band:.3}: the Monte Carlo means agree with second order"
            )
        } else {
            format!(
                "outside the 95 % band 1 ± {band:.3}: the Monte Carlo means depart from second order"
            )
        },
        all.chi2_zero / all.cells as f64
    );
    // Bias against σ.
    let r0 = f.config.noise_ratio();
    let frac = |r: &Row| {
        Some(r.second_order_mean_norm?.abs() / r.first_order_std_norm.filter(|&x| x > 0.0)?)
    };
    let worst = f
        .rows
        .iter()
        .filter_map(|r| Some((r, frac(r)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let count = |t: f64| {
        f.rows
            .iter()
            .filter(|r| frac(r).is_some_and(|x| x >= t))
            .count()
    };
    if let Some((w, x)) = worst {
        let _ = writeln!(
            s,
            "\nAt this run's noise (σ_U/(kU) = {r0:e}) the bias exceeds 1 % of σ in {} and 10 % in {} of {} cells; the largest is {:.2} % of σ (Fig. {}, φ = {}°, A = {}°). The bias grows as (σ_U/(kU))² and σ as σ_U/(kU), so their ratio is linear in the noise; it reaches 1 % and 10 % of σ at these noise levels (smallest over the azimuths of the grid, which one in brackets; second-order theory, so an extrapolation beyond where [first order holds](#where-first-order-holds)):\n",
            count(0.01),
            count(0.1),
            f.rows.len(),
            100.0 * x,
            w.figure.name(),
            w.lat_deg,
            w.az_deg
        );
    }
    let _ = writeln!(
        s,
        "| φ | Fig. 2a: bias = 1 % of σ | 10 % | Fig. 2b: bias = 1 % of σ | 10 % |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    let top = f
        .config
        .lat_deg()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let lats: Vec<f64> = f
        .config
        .lat_deg()
        .iter()
        .copied()
        .filter(|&l| l % 15.0 == 0.0 || l == top || (l >= 75.0 && l % 5.0 == 0.0))
        .collect();
    for lat in lats {
        let mut cells = Vec::new();
        for p in Panel::BOTH {
            for t in [0.01, 0.1] {
                let best = f
                    .rows
                    .iter()
                    .filter(|r| r.figure == p && r.lat_deg == lat)
                    .filter_map(|r| Some((r.az_deg, bias_reaches(r, r0, t)?)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                cells.push(best.map_or("no bias".into(), |(az, v)| format!("{v:.3} ({az}°)")));
            }
        }
        let _ = writeln!(s, "| {lat}° | {} |", cells.join(" | "));
    }
}

fn validity(s: &mut String, f: &Fig2) {
    let t = &f.validity_test;
    let lats = validity_lats(&f.config);
    let first = f.validity_ratios.first().copied().unwrap_or(f64::NAN);
    let last = f.validity_ratios.last().copied().unwrap_or(f64::NAN);
    let _ = writeln!(s, "\n## Where first order holds\n");
    let _ = writeln!(s, "![validity map](fig2_validity.svg)\n");
    let _ = writeln!(
        s,
        "At each of {} latitudes ({}) and each azimuth of the figure, the noise was raised by factors of 2 from σ_U/(kU) = {first:.0e} to {last:.3}, {} trials per level. Listed is the first level at which the Monte Carlo σ departs from first order: first order outside the σ's confidence interval at |z| > {:.2}, the Bonferroni level for the {} comparisons the search could make (panels × places × levels) at {} % family-wise — if first order held everywhere, a spurious threshold would appear anywhere in the map with at most {} % probability. At {} trials that is a departure of about {:.1} % of σ; the levels are a factor of 2 apart, so a threshold is known to a factor of 2. The search stops at a place once both panels have departed.\n",
        lats.len(),
        runs_step(&lats),
        f.validity_trials,
        t.z,
        t.family,
        100.0 * t.alpha,
        100.0 * t.alpha,
        f.validity_trials,
        100.0 * t.z / (2.0 * f.validity_trials as f64).sqrt()
    );
    for p in Panel::BOTH {
        let vs: Vec<_> = f.validity.iter().filter(|v| v.figure == p).collect();
        let lowest = vs
            .iter()
            .filter_map(|v| Some((v, v.departs_at?)))
            .min_by(|a, b| {
                a.1.total_cmp(&b.1)
                    .then(b.0.lat_deg.total_cmp(&a.0.lat_deg))
            });
        let never = vs.iter().filter(|v| v.departs_at.is_none()).count();
        let _ = writeln!(
            s,
            "**Fig. {}** — {}{}\n",
            p.name(),
            lowest.map_or("first order holds at every place up to the largest level".into(), |(v, x)| format!(
                "first order departs first at σ_U/(kU) = {x:.3} (φ = {}°, A = {}°, Monte Carlo/first order {})",
                v.lat_deg,
                v.az_deg,
                v.ratio_there.map_or("–".into(), |r| format!("{r:.3}"))
            )),
            if never > 0 {
                format!("; at {never} places it holds up to {last:.3}")
            } else {
                String::new()
            }
        );
        let _ = writeln!(
            s,
            "| φ | {} |",
            f.config
                .az_deg()
                .iter()
                .map(|a| format!("A = {a}°"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(s, "|---|{}", "---|".repeat(f.config.az_deg().len()));
        for &lat in &lats {
            let cells: Vec<String> = f
                .config
                .az_deg()
                .iter()
                .map(|&az| {
                    vs.iter()
                        .find(|v| v.lat_deg == lat && v.az_deg == az)
                        .map_or("".into(), |v| {
                            v.departs_at
                                .map_or(format!("> {last:.3}"), |x| format!("{x:.3}"))
                        })
                })
                .collect();
            let _ = writeln!(s, "| {lat}° | {} |", cells.join(" | "));
        }
        let _ = writeln!(s);
    }
}

/// Values `a, a + d, …, b` as `a–b° every d°`, for the validity map.
fn runs_step(v: &[f64]) -> String {
    match v {
        [] => "none".into(),
        [a] => format!("{a}°"),
        [a, b, ..] => format!("{a}–{}° every {}°", v[v.len() - 1], b - a),
    }
}

/// The whole report.
pub fn fig2(f: &Fig2) -> String {
    let c = &f.config;
    let mut s = String::new();
    let _ = writeln!(s, "# Fig. 2 of the paper, recomputed\n");
    let _ = writeln!(
        s,
        "Written by `gyrolat fig2` {} — do not edit; rerun `cargo run --release -- fig2`. Numbers: `fig2.csv`; run details: `manifest.json`.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(s, "## Configuration\n");
    let _ = writeln!(
        s,
        "| seed | trials per cell | latitudes | azimuths | true U0 | true k | σ_U/(kU) | C of (11), (13) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let span = |v: &[f64]| {
        format!(
            "{}…{}° ({} values)",
            v.first().copied().unwrap_or(f64::NAN),
            v.last().copied().unwrap_or(f64::NAN),
            v.len()
        )
    };
    let _ = writeln!(
        s,
        "| {} | {} | {} | {} | {} °/h | {} | {:e} | {:.6} |",
        c.seed(),
        c.trials(),
        span(c.lat_deg()),
        span(c.az_deg()),
        c.bias_deg_h(),
        c.scale_factor(),
        c.noise_ratio(),
        c.c_published()
    );
    let _ = writeln!(
        s,
        "\nOne sensor with independent Gaussian noise on each reading, read at positions 1, 3, 4 and 5; (7) and (9) use the same trials. The true zero offset exceeds the Earth rate and k ≠ 1, which the estimators must not notice. Every σ is normalised by σ_U/(kU), so the curves are the paper's σ·U/σ_U at k = 1. Lines: published (dashed), first order (solid, exact delta method by dual numbers); markers: Monte Carlo with 95 % intervals for σ that allow for non-normal errors (from the sample kurtosis)."
    );
    for p in Panel::BOTH {
        panel_section(&mut s, f, p);
    }
    claims(&mut s, f);
    means(&mut s, f);
    validity(&mut s, f);
    s
}

/// The report's section on the scheme comparisons: per folder, its
/// ranking figure and text table.
pub fn schemes(budget_s: f64, lat_deg: f64, az_deg: f64, studies: &[(String, String)]) -> String {
    let mut s = format!(
        "\n## Which scheme to build: {budget_s} s at φ = {lat_deg}°\n\n\
         Every scan scheme at its best split of the budget (`gyrolat schemes`): first order ranked by the \
         median over twelve initial azimuths, Monte Carlo at A = {az_deg}°. Where first order and Monte Carlo \
         part (a large systematic error, or σ of degrees), Monte Carlo is the truth: first order linearises \
         the estimator at the noise-free readings.\n"
    );
    for (folder, text) in studies {
        s.push_str(&format!(
            "\n### `{folder}`\n\n![schemes]({folder}/schemes.svg)\n\n```text\n{text}```\n"
        ));
    }
    s
}

/// The report's section on the main job's sensor studies, from their
/// terminal summaries; `folders` are the studies' output folders (dwell,
/// then samples) relative to the report.
pub fn sensor_studies(folders: [&str; 2], dwell_text: &str, samples_text: &str) -> String {
    format!(
        "\n## Beyond the paper: a tactical fibre-optic gyro\n\n\
         Written by the same run (`gyrolat fig2` alone skips it); the model is described in `docs/errors.md`.\n\n\
         ### Dwell trade-off, preset `tactical_fog`, φ = 50°, A = 30°, paper scan, 10 s transitions\n\n\
         ![dwell]({}/dwell.svg)\n\n```text\n{dwell_text}```\n\n\
         ### Sample-level mode: tactical FOG with RRW 0.05 °/h/√h and no drift, 1000 h at 1 Hz\n\n\
         ![allan]({}/allan.svg)\n\n```text\n{samples_text}```\n",
        folders[0], folders[1]
    )
}
