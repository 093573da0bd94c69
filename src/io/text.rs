//! The terminal summaries of `point`, `dwell`, `samples` and `schemes`
//! (also `point.txt` and `schemes.txt`): aligned tables in fixed decimals
//! chosen per column ([`super::table`]), units written as in the plots
//! (`°/√h`, `°/h/√h`), the error terms by their names, never their file
//! keys. Pure: each returns the text.

use std::fmt::Write;

use super::table::{decimals, fixed};
use crate::estimators::{EstimatorId, Quantity, Undefined};
use crate::model::imperfections::{ScanErrors, SensorErrors, Term};
use crate::num::show::Short;
use crate::studies::dwell::DwellReport;
use crate::studies::point::{PointReport, ScheduleReport};
use crate::studies::samples::SamplesReport;
use crate::studies::schemes::{SchemeRow, SchemesReport, setup_label};

/// A term's name without its unit, e.g. `angle random walk`.
pub fn term_name(t: Term) -> &'static str {
    let label = t.label();
    label
        .strip_suffix(')')
        .and_then(|l| l.rsplit_once(" ("))
        .map_or(label, |(name, _)| name)
}

/// The terms of `sensor` and `scan` that are set, as `name value unit`
/// (`angle random walk 0.012 °/√h, drift 0.02 °/h per h`), or `none`.
pub fn terms_line(sensor: &SensorErrors, scan: &ScanErrors, group_sensor: bool) -> String {
    use crate::model::imperfections::Group;
    let set: Vec<String> = Term::ALL
        .into_iter()
        .filter(|t| (t.group() == Group::Sensor) == group_sensor)
        .map(|t| (t, t.value(sensor, scan)))
        .filter(|(_, v)| *v != 0.0)
        .map(|(t, v)| format!("{} {} {}", term_name(t), shown(v), t.unit()))
        .collect();
    if set.is_empty() {
        "none".into()
    } else {
        set.join(", ")
    }
}

/// A configured value as given: at most 6 significant digits, no
/// exponent between 10⁻⁶ and 10⁹, trailing zeros dropped.
fn shown(v: f64) -> String {
    let d = decimals(&[Some(v)], 6);
    let s = fixed(Some(v), d);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The decimals of each column of `rows`, `sig` significant digits of its
/// smallest magnitude.
fn column_decimals<R>(rows: &[R], cols: &[fn(&R) -> Option<f64>], sig: i32) -> Vec<usize> {
    cols.iter()
        .map(|c| decimals(&rows.iter().map(c).collect::<Vec<_>>(), sig))
        .collect()
}

/// [`column_decimals`] over rows held by reference.
fn ref_decimals<R>(rows: &[&R], cols: &[fn(&R) -> Option<f64>], sig: i32) -> Vec<usize> {
    cols.iter()
        .map(|c| decimals(&rows.iter().map(|r| c(r)).collect::<Vec<_>>(), sig))
        .collect()
}

/// `[lo, hi]` in `d` decimals, `-` if either is missing.
fn interval(lo: Option<f64>, hi: Option<f64>, d: usize) -> String {
    match (lo, hi) {
        (Some(lo), Some(hi)) => format!("[{}, {}]", fixed(Some(lo), d), fixed(Some(hi), d)),
        _ => "-".into(),
    }
}

/// The point report as aligned text for a terminal.
pub fn point(r: &PointReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "latitude {}°, initial azimuth {}°; U0 = {} °/h, k = {}, noise {} °/h per reading; {} trials, seed {}",
        r.lat_deg,
        r.az_deg,
        shown(r.bias_deg_h),
        shown(r.scale_factor),
        shown(r.noise_deg_h),
        r.trials,
        r.seed
    );
    if let Some(f) = &r.sensor_file {
        let _ = writeln!(s, "{}", f.line());
    }
    let any_errors = r.sensor_errors != SensorErrors::default()
        || r.scan_errors != ScanErrors::default()
        || r.sensors
            .iter()
            .any(|o| o.errors != SensorErrors::default());
    if any_errors {
        let _ = writeln!(
            s,
            "sensor errors: {}\nscan errors: {}",
            terms_line(&r.sensor_errors, &r.scan_errors, true),
            terms_line(&r.sensor_errors, &r.scan_errors, false),
        );
    }
    for (i, o) in r.sensors.iter().enumerate() {
        let _ = writeln!(
            s,
            "{}: mounted at az {}°, elev {}°; U0 = {} °/h, k = {}, noise {} °/h per reading; errors: {}",
            crate::model::imperfections::sensor_table(i + 1),
            Short(o.az_deg),
            Short(o.elev_deg),
            Short(o.bias_deg_h),
            Short(o.scale_factor),
            Short(o.noise_deg_h),
            terms_line(&o.errors, &ScanErrors::default(), true),
        );
    }
    if any_errors {
        let _ = writeln!(s, "{}", schedule_line(&r.schedule));
    }
    let _ = writeln!(s, "\nnoise-free readings (°/h):");
    // To the microdegree: a carousel's mid-angles are sums of rounded steps.
    let angle = |v: f64| {
        let t = format!("{v:.6}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    let sensors = r.readings.iter().map(|x| x.sensor).max().unwrap_or(0) + 1;
    // A carousel's hundreds of samples: the first and the last few.
    let n = r.readings.len();
    let listed = |i: usize| n <= 12 || !(8..n - 2).contains(&i);
    for (i, x) in r.readings.iter().enumerate() {
        if !listed(i) {
            if i == 8 {
                let _ = writeln!(s, "  … {} more (point.json lists every one)", n - 10);
            }
            continue;
        }
        // The paper's positions by their numbers (U1…U6); others by their
        // place in the scan (#1…), never "U0", the zero offset's name.
        let mut name = if x.position == 0 {
            format!("#{}", i / sensors + 1)
        } else {
            format!("U{}", x.position)
        };
        if sensors > 1 {
            name = format!("{name}/s{}", x.sensor);
        }
        let _ = writeln!(
            s,
            "  {name:<3} (az +{:>5}°, elev {:>4}°): {:>14.9}",
            angle(x.az_offset_deg),
            angle(x.elev_deg),
            x.value_deg_h
        );
    }
    let _ = writeln!(
        s,
        "\n{:<11} {:<9} {:>12} {:>12} {:>12} {:>12} {:>23} {:>12} {:>12} {:>12} {:>9}",
        "estimator",
        "quantity",
        "estimate°",
        "nf error°",
        "mean err°",
        "std°",
        "std 95% CI°",
        "rms°",
        "1st-order°",
        "published°",
        "undefined"
    );
    if !r.unavailable.is_empty() {
        let names: Vec<&str> = r.unavailable.iter().map(|u| u.estimator.name()).collect();
        let _ = writeln!(s, "(not on this scan: {})", names.join(", "));
    }
    type E = crate::studies::point::EstimatorReport;
    // Four significant digits of each column's smallest value; a value
    // below 10⁻⁹ of the column's largest is rounding (an exact zero's
    // -6e-15) and shown as 0.
    let cols: [fn(&E) -> Option<f64>; 7] = [
        |e| e.noise_free_err_deg,
        |e| e.mc_mean_deg,
        |e| e.mc_std_deg,
        |e| e.mc_std_lo_deg,
        |e| e.mc_rms_deg,
        |e| e.first_order_std_deg,
        |e| e.published_std_deg,
    ];
    let d = column_decimals(&r.estimators, &cols, 4);
    for e in &r.estimators {
        let _ = writeln!(
            s,
            "{:<11} {:<9} {:>12} {:>12} {:>12} {:>12} {:>23} {:>12} {:>12} {:>12} {:>9}",
            e.estimator.name(),
            e.quantity.to_string(),
            fixed(e.estimate_deg, 6),
            fixed(e.noise_free_err_deg, d[0]),
            fixed(e.mc_mean_deg, d[1]),
            fixed(e.mc_std_deg, d[2]),
            interval(e.mc_std_lo_deg, e.mc_std_hi_deg, d[3]),
            fixed(e.mc_rms_deg, d[4]),
            fixed(e.first_order_std_deg, d[5]),
            fixed(e.published_std_deg, d[6]),
            e.undefined
        );
    }
    for e in &r.estimators {
        if let Some(Undefined::Singular) = e.first_order_undefined {
            let _ = writeln!(
                s,
                "\n{}: no first order here: the estimator has no derivative at these readings (an arccos or arcsin at ±1), so its σ is unbounded to first order",
                e.estimator.name()
            );
        }
    }
    if r.lat_deg.abs() == 90.0 && r.estimators.iter().any(|e| e.estimator == EstimatorId::Eq8) {
        let _ = writeln!(
            s,
            "\nat the pole the horizontal readings carry no Earth rate: every azimuth is undefined (its trials count as such); \
             U1 − U3 is noise alone, so eq8's arctangent of (2U5 − U1 − U3)·cos A/(U1 − U3) is ±90° with the sign of that noise, \
             half its trials err by 180° (mean ≈ −90°, σ ≈ 90°), and its first order, a derivative at U1 − U3 = 0, does not describe them"
        );
    }
    let detailed = r
        .estimators
        .iter()
        .any(|e| e.noise_budget.len() > 1 || e.sensitivities.iter().any(|x| x.value != 0.0));
    if detailed {
        budget(&mut s, r);
    }
    s
}

/// The first-order budget of every estimator: σ by source, systematic
/// error by term, in decimals shared by all of it.
fn budget(s: &mut String, r: &PointReport) {
    // Three significant digits of the smallest σ or systematic error; a
    // share that rounds to 0 in those decimals is left out.
    let values: Vec<Option<f64>> = r
        .estimators
        .iter()
        .flat_map(|e| [e.first_order_std_deg, e.first_order_systematic_deg])
        .collect();
    let d = decimals(&values, 3);
    let _ = writeln!(
        s,
        "\nfirst-order budget (°): σ by source (root-sum-square), systematic by error (sum); shares that round to 0 left out"
    );
    fn name(key: &str) -> String {
        if let Some((table, field)) = key.split_once("].")
            && let Some(t) = Term::sensor_field(field)
        {
            return format!("{table}] {}", term_name(t));
        }
        Term::from_key(key).map_or(key.to_string(), |t| term_name(t).to_string())
    }
    for e in &r.estimators {
        let sources: Vec<String> = e
            .noise_budget
            .iter()
            .map(|b| (&b.source, fixed(Some(b.first_order_std_deg), d)))
            .filter(|(_, v)| v != "0")
            .map(|(src, v)| format!("{src} {v}"))
            .collect();
        let sys: Vec<String> = e
            .sensitivities
            .iter()
            .map(|x| (name(&x.key), x.contribution_deg))
            .filter(|(_, c)| fixed(Some(*c), d) != "0")
            .map(|(k, c)| {
                format!(
                    "{k} {}{}",
                    if c > 0.0 { "+" } else { "" },
                    fixed(Some(c), d)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "  {:<10} σ {}: {}\n  {:<10} systematic {}: {}",
            e.estimator.name(),
            fixed(e.first_order_std_deg, d),
            if sources.is_empty() {
                "-".into()
            } else {
                sources.join(", ")
            },
            "",
            fixed(e.first_order_systematic_deg, d),
            if sys.is_empty() {
                "-".into()
            } else {
                sys.join(", ")
            }
        );
    }
}

/// A scan's time line on one line: a dwell shared by every position once
/// (`dwell 60 s at each of 6 positions`; a carousel's 300 samples the
/// same), else the dwells listed (up to 12) or their range; the visiting
/// order by position number (1-based), or `in scan order`.
pub fn schedule_line(r: &ScheduleReport) -> String {
    let g = |x: f64| format!("{}", (x * 1e3).round() / 1e3);
    let n = r.dwell_s.len();
    let (lo, hi) = r
        .dwell_s
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
        });
    let dwell = if lo == hi {
        format!("dwell {} s at each of {n} positions", g(lo))
    } else if n <= 12 {
        let d: Vec<String> = r.dwell_s.iter().map(|&d| g(d)).collect();
        format!("dwells {} s", d.join(", "))
    } else {
        format!("dwells {}–{} s over {n} positions", g(lo), g(hi))
    };
    let in_order = r.order.iter().enumerate().all(|(i, &o)| o == i + 1);
    let order = if in_order {
        "in scan order".to_string()
    } else if r.order.len() <= 12 {
        let o: Vec<String> = r.order.iter().map(usize::to_string).collect();
        format!("order {}", o.join(", "))
    } else {
        let o: Vec<String> = r.order.iter().take(8).map(usize::to_string).collect();
        format!("order {}, … ({} positions)", o.join(", "), r.order.len())
    };
    format!(
        "schedule: {dwell}, transition {} s, {order}",
        g(r.transition_s)
    )
}

/// The dwell trade-off as a table: per estimator its least σ and where,
/// the Monte Carlo σ there, its least RMS and where, and the dwell that
/// meets the target.
pub fn dwell(r: &DwellReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "dwell trade-off at latitude {}°, azimuth {}°{}; transition {} s; Monte Carlo {} trials per checked dwell",
        r.lat_deg,
        r.az_deg,
        r.preset
            .as_ref()
            .map_or(String::new(), |p| format!(", preset {p}")),
        r.transition_s,
        r.trials
    );
    if let Some(f) = &r.sensor_file {
        let _ = writeln!(s, "{}", f.line());
    }
    type M = crate::studies::dwell::DwellSummary;
    let cols: [fn(&M) -> Option<f64>; 3] = [
        |m| Some(m.first_order_min_std_deg),
        |m| m.mc_at_optimum.map(|x| x.mc_std_lo_deg),
        |m| Some(m.first_order_min_rms_deg),
    ];
    let d = column_decimals(&r.summary, &cols, 3);
    let dwell = |x: Option<f64>| x.map_or("none in range".to_string(), |v| format!("{v:.0}"));
    let target = r.summary.iter().find_map(|m| m.target_deg);
    let _ = writeln!(
        s,
        "\n{:<9} {:<9} {:>8} {:>13} {:>8} {:>18} {:>10} {:>13}{}",
        "estimator",
        "quantity",
        "least σ°",
        "at dwell s",
        "MC σ°",
        "MC σ 95% CI°",
        "least rms°",
        "at dwell s",
        target.map_or(String::new(), |t| format!(
            " {:>16} {:>16}",
            format!("σ {t}° at s"),
            format!("rms {t}° at s")
        ))
    );
    let reach = |x: Option<f64>| x.map_or("not reachable".to_string(), |v| format!("{v:.0}"));
    for m in &r.summary {
        let mc = m.mc_at_optimum;
        let _ = writeln!(
            s,
            "{:<9} {:<9} {:>8} {:>13} {:>8} {:>18} {:>10} {:>13}{}",
            m.estimator.name(),
            m.quantity.to_string(),
            fixed(Some(m.first_order_min_std_deg), d[0]),
            dwell(m.optimum_dwell_s),
            fixed(mc.map(|x| x.mc_std_deg), d[1]),
            interval(
                mc.map(|x| x.mc_std_lo_deg),
                mc.map(|x| x.mc_std_hi_deg),
                d[1]
            ),
            fixed(Some(m.first_order_min_rms_deg), d[2]),
            dwell(m.rms_optimum_dwell_s),
            m.target_deg.map_or(String::new(), |_| format!(
                " {:>16} {:>16}",
                reach(m.dwell_for_target_s),
                reach(m.dwell_for_target_rms_s)
            ))
        );
    }
    if let Some(t) = r.first_order_test {
        for m in &r.summary {
            match m.first_order_holds {
                Some(false) => {
                    let _ = writeln!(
                        s,
                        "{}: first order departs from the Monte Carlo σ (|z| > {:.2}, {} % family-wise over {} checks): trust the Monte Carlo points",
                        m.estimator.name(),
                        t.z,
                        100.0 * t.alpha,
                        t.family
                    );
                }
                Some(true) if m.outside_95 > 0 => {
                    let _ = writeln!(
                        s,
                        "{}: first order holds (|z| ≤ {:.2}, {} % family-wise over {} checks), outside the plain 95 % interval at {} of {} checked dwells, as chance allows",
                        m.estimator.name(),
                        t.z,
                        100.0 * t.alpha,
                        t.family,
                        m.outside_95,
                        m.checked
                    );
                }
                _ => {}
            }
        }
    }
    s
}

/// The sample-level mode: each coefficient configured and recovered (in
/// decimals of its own row: the rows have different units), then the
/// scans taken sample by sample against the per-reading model.
pub fn samples(r: &SamplesReport) -> String {
    use crate::num::allan::Noise;
    use crate::studies::allan::{ieee_unit, name};
    let mut s = String::new();
    let _ = writeln!(
        s,
        "static record: {} samples at {} Hz ({:.1} h)\n",
        r.samples,
        r.rate_hz,
        r.samples as f64 / r.rate_hz / 3600.0
    );
    let _ = writeln!(
        s,
        "  {:<36} {:<7} {:>12} {:>12} {:>8}  determined",
        "coefficient", "unit", "configured", "recovered", "error"
    );
    let mut gm_seen = false;
    for c in &r.coefficients {
        let (unit, label) = if c.noise == Noise::GaussMarkov && gm_seen {
            ("s", "τc Gauss–Markov correlation time".to_string())
        } else {
            gm_seen |= c.noise == Noise::GaussMarkov;
            (
                ieee_unit(c.noise).0,
                format!("{} {}", c.noise.symbol(), name(c.noise)),
            )
        };
        let d = decimals(&[Some(c.configured), c.recovered], 3);
        let _ = writeln!(
            s,
            "  {label:<36} {unit:<7} {:>12} {:>12} {:>8}  {}",
            fixed(Some(c.configured), d),
            fixed(c.recovered, d),
            c.relative_error
                .filter(|r| r.is_finite())
                .map_or("-".into(), |r| format!("{:+.1} %", 100.0 * r)),
            match (c.determined, c.configured == 0.0) {
                (true, _) => "yes",
                (false, false) => "no: not determined by the record",
                (false, true) => "no",
            }
        );
    }
    if !r.modes.is_empty() {
        let _ = writeln!(
            s,
            "\nscans taken sample by sample vs the per-reading model ({} each):\n",
            r.modes[0].trials
        );
        type S = crate::studies::samples::Spread;
        let spreads: Vec<&S> = r
            .modes
            .iter()
            .flat_map(|m| [&m.samples, &m.readings])
            .collect();
        let cols: [fn(&S) -> Option<f64>; 3] = [
            |x| Some(x.mc_mean_deg),
            |x| Some(x.mc_mean_se_deg),
            |x| Some(x.mc_std_lo_deg),
        ];
        let d = ref_decimals(&spreads, &cols, 3);
        let _ = writeln!(
            s,
            "  {:<9} {:<10} {:>10} {:>10} {:>8} {:>18} {:>14}",
            "estimator", "mode", "MC mean°", "± SE°", "MC σ°", "MC σ 95% CI°", "first-order σ°"
        );
        let fo: Vec<Option<f64>> = r.modes.iter().map(|m| m.first_order_std_deg).collect();
        let dfo = decimals(&fo, 3);
        for m in &r.modes {
            for (mode, x, first) in [
                ("samples", &m.samples, None),
                ("readings", &m.readings, m.first_order_std_deg),
            ] {
                let _ = writeln!(
                    s,
                    "  {:<9} {:<10} {:>10} {:>10} {:>8} {:>18} {:>14}",
                    m.estimator.name(),
                    mode,
                    fixed(Some(x.mc_mean_deg), d[0]),
                    fixed(Some(x.mc_mean_se_deg), d[1]),
                    fixed(Some(x.mc_std_deg), d[2]),
                    interval(Some(x.mc_std_lo_deg), Some(x.mc_std_hi_deg), d[2]),
                    first.map_or(String::new(), |v| fixed(Some(v), dfo)),
                );
            }
        }
    }
    s
}

/// The comparison of schemes as aligned text, ranked per quantity by the
/// median expected RMS.
pub fn schemes(r: &SchemesReport) -> String {
    let mut s = String::new();
    let over = if r.worst_azimuth {
        "the worst"
    } else {
        "the median"
    };
    let what = match r.target_deg {
        None => format!(
            "schemes for a budget of {} s at φ = {}°{}; {}; ranked by {over} over A = 15°, 45°, …, 345° of the expected RMS √(noise-free error² + first-order σ²)",
            r.budget_s,
            r.lat_deg,
            r.preset
                .as_ref()
                .map_or(String::new(), |p| format!(", sensor {p}")),
            transitions(r)
        ),
        Some(t) => format!(
            "schemes to an RMS error of {t}° at φ = {}°{}, searched up to {} s; {}; each scheme's shortest total time whose expected RMS √(noise-free error² + first-order σ²), {over} over A = 15°, 45°, …, 345°, meets the target, ranked by that time",
            r.lat_deg,
            r.preset
                .as_ref()
                .map_or(String::new(), |p| format!(", sensor {p}")),
            r.budget_s,
            transitions(r)
        ),
    };
    let _ = writeln!(
        s,
        "{what}; Monte Carlo at A = {}°, {} trials, seed {}",
        r.az_deg, r.trials, r.seed
    );
    if let Some(f) = &r.sensor_file {
        let _ = writeln!(s, "{}", f.line());
    }
    for q in [Quantity::Azimuth, Quantity::Latitude] {
        let rows = ranked(r, q);
        if rows.is_empty() {
            continue;
        }
        // One number of decimals per column, from its values.
        let cols: [fn(&SchemeRow) -> Option<f64>; 7] = [
            |x| x.expected_median_rms_deg,
            |x| x.expected_rms_deg,
            |x| x.mc_rms_deg,
            |x| x.mc_mean_deg,
            |x| x.first_order_std_deg,
            |x| x.first_order_rms_deg,
            |x| x.mc_std_deg,
        ];
        let d = ref_decimals(&rows, &cols, 3);
        let _ = writeln!(
            s,
            "\n{q}\n{:<4} {:<13} {:<12} {:>10} {:>12} {:>10} {:>10} {:>23} {:>10} {:>10} {:>10} {:>10}  set-up",
            "rank",
            "scheme",
            "estimator",
            "time s",
            if r.worst_azimuth {
                "worst exp°"
            } else {
                "median exp°"
            },
            "exp rms°",
            "MC rms°",
            "MC rms 95% CI°",
            "MC mean°",
            "1st σ°",
            "1st rms°",
            "MC σ°",
        );
        let mut flagged = 0;
        for (i, x) in rows.iter().enumerate() {
            let flag = if x.expected_rms_in_ci == Some(false) {
                flagged += 1;
                " *"
            } else {
                ""
            };
            // In a target search, a row whose own merit at the answer
            // (the sensor's rate) does not meet it: an estimator beside
            // the one that chose, or coarse candidates that missed.
            let miss = if x.meets_target == Some(false) {
                " (above the target)"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "{:<4} {:<13} {:<12} {:>10} {:>12} {:>10} {:>10} {:>23} {:>10} {:>10} {:>10} {:>10}  {}{flag}{miss}",
                i + 1,
                x.scheme,
                x.estimator.name(),
                format!("{:.0}", x.scan_s),
                fixed(
                    if r.worst_azimuth {
                        x.expected_worst_rms_deg
                    } else {
                        x.expected_median_rms_deg
                    },
                    d[0]
                ),
                fixed(x.expected_rms_deg, d[1]),
                fixed(x.mc_rms_deg, d[2]),
                interval(x.mc_rms_lo_deg, x.mc_rms_hi_deg, d[2]),
                fixed(x.mc_mean_deg, d[3]),
                fixed(x.first_order_std_deg, d[4]),
                fixed(x.first_order_rms_deg, d[5]),
                fixed(x.mc_std_deg, d[6]),
                setup_label(x)
            );
        }
        if flagged > 0 {
            let _ = writeln!(
                s,
                "* the expected RMS lies outside the Monte Carlo RMS's 95 % interval ({flagged} of {} rows): there the expectation misses more than chance allows (a second-order effect; 1 row in 20 by chance alone)",
                rows.len()
            );
        }
    }
    if let (Some(t), false) = (r.target_deg, r.unreached.is_empty()) {
        let _ = writeln!(s, "\nnot reaching {t}° within {} s:", r.budget_s);
        for u in &r.unreached {
            let _ = match (u.best_rms_deg, u.at_s) {
                (Some(e), Some(at)) => writeln!(
                    s,
                    "  {} ({}, {}): at best {}° at {at} s (the least on the search's grid)",
                    u.scheme,
                    u.quantity,
                    u.estimator,
                    fixed(Some(e), 3)
                ),
                _ => writeln!(
                    s,
                    "  {} ({}, {}): no set-up fits, or none has a defined error",
                    u.scheme, u.quantity, u.estimator
                ),
            };
        }
    }
    if !r.left_out.is_empty() {
        let _ = writeln!(s, "\nleft out:");
        for l in &r.left_out {
            let _ = writeln!(s, "  {}: {}", l.scheme, l.reason);
        }
    }
    let _ = writeln!(
        s,
        "\ntwo_pos_az (two_position, maytag) cannot tell A from −A: those rows assume a coarse azimuth resolves it."
    );
    s
}

/// A table's limits in words, in the order rate, acceleration, settling
/// (with `settle`, where there is any), slip rings.
pub fn table_limits(t: &crate::studies::schemes::Table, settle: bool) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(r) = t.max_rate_deg_s {
        w.push(format!("{r} °/s"));
    }
    if let Some(a) = t.max_accel_deg_s2 {
        w.push(format!("{a} °/s²"));
    }
    if settle && t.settle_s > 0.0 {
        w.push(format!("{} s settling", t.settle_s));
    }
    if let Some(m) = t.max_angle_deg.filter(|_| !t.continuous) {
        w.push(format!("no slip rings, ±{m}°"));
    }
    w
}

/// The transitions of a comparison in words: the study's flat one, or
/// the table's limits that derive each scheme's.
fn transitions(r: &SchemesReport) -> String {
    let t = &r.table;
    let limits = table_limits(t, false);
    let settle = if t.settle_s > 0.0 {
        format!(" + {} s settling", t.settle_s)
    } else {
        String::new()
    };
    let flat = t.transition_s.unwrap_or(r.transition_s);
    match (limits.is_empty(), t.limits_motion(), t.transition_s) {
        (true, _, _) => format!("transitions {flat} s{settle}"),
        (false, false, _) => format!("table {}; transitions {flat} s{settle}", limits.join(", ")),
        (false, true, Some(given)) => format!(
            "table {}; each scheme's transition the longer of {given} s and the mean of its turns at those limits{settle}",
            limits.join(", ")
        ),
        (false, true, None) => format!(
            "table {}; each scheme's transition the mean of its turns at those limits{settle}",
            limits.join(", ")
        ),
    }
}

/// The rows of quantity `q`, best first ([`crate::studies::schemes::ranked`]).
pub fn ranked(r: &SchemesReport, q: Quantity) -> Vec<&SchemeRow> {
    crate::studies::schemes::ranked(&r.rows, q, r.worst_azimuth, r.target_deg.is_some())
}
