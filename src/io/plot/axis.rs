//! Axes: tick labels without rounding noise, log axes and their ticks,
//! linear axes with ticks where the data are, room for a legend.

use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::prelude::*;

/// A tick label without floating-point noise: the value rounded to 12
/// significant digits, in its shortest decimal form, and powers of ten
/// from 10³ and below 10⁻³ (and twice or five times them) as `10³`,
/// `2·10⁻⁴`.
///
/// ```
/// use gyrolat::io::plot::tick_label;
/// assert_eq!(tick_label(0.7000000000000001), "0.7");
/// assert_eq!(tick_label(0.30000000000000004), "0.3");
/// assert_eq!(tick_label(1.0), "1");
/// assert_eq!(tick_label(100000.0), "10⁵");
/// assert_eq!(tick_label(2e-5), "2·10⁻⁵");
/// assert_eq!(tick_label(20000.0), "2·10⁴");
/// assert_eq!(tick_label(1500.0), "1500");
/// assert_eq!(tick_label(1000.0), "10³");
/// assert_eq!(tick_label(100.0), "100");
/// assert_eq!(tick_label(0.005), "0.005");
/// assert_eq!(tick_label(-0.0), "0");
/// ```
pub fn tick_label(v: f64) -> String {
    match decompose(v) {
        None => format!("{v}"),
        Some((r, m, e)) => {
            let mantissa_short = m.abs() == 1.0 || m.abs() == 2.0 || m.abs() == 5.0;
            if mantissa_short && !(-3..3).contains(&e) {
                power_form(r < 0.0, m.abs(), e)
            } else {
                format!("{r}")
            }
        }
    }
}

/// A finite non-zero `v` rounded to 12 significant digits, with its
/// mantissa and exponent of ten: `(r, m, e)`, `r = m·10^e`, `1 ≤ |m| < 10`;
/// `Some((0, 0, 0))` for zero, `None` if not finite.
fn decompose(v: f64) -> Option<(f64, f64, i32)> {
    if !v.is_finite() {
        return None;
    }
    if v == 0.0 {
        return Some((0.0, 0.0, 0));
    }
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    let e = r.abs().log10().floor() as i32;
    let m: f64 = format!("{:.11e}", r / 10f64.powi(e)).parse().unwrap_or(1.0);
    Some((r, m, e))
}

/// `m·10^e` written as `10ᵉ` (m = 1) or `m·10ᵉ`, with a leading `-` if `neg`.
fn power_form(neg: bool, m: f64, e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let exp: String = e
        .unsigned_abs()
        .to_string()
        .chars()
        .map(|c| SUP[c as usize - '0' as usize])
        .collect();
    let sign = if e < 0 { "⁻" } else { "" };
    let neg = if neg { "-" } else { "" };
    if m == 1.0 {
        format!("{neg}10{sign}{exp}")
    } else {
        format!("{neg}{m}·10{sign}{exp}")
    }
}

/// Ticks of a log axis over `[lo, hi]`: every decade inside it; 2 and 5
/// times each decade when the range spans fewer than three decades, 3
/// times too below two, and every integer multiple up to 1.2 decades (so
/// that several labels show even on a short range); then the light lines,
/// the other integer multiples of a decade. Values are parsed from their
/// decimal form, so a label never carries rounding noise.
///
/// ```
/// use gyrolat::io::plot::log_ticks;
/// assert_eq!(log_ticks(1.0, 1e4).0, [1.0, 10.0, 100.0, 1000.0, 1e4]);
/// assert_eq!(log_ticks(0.06, 9.0).0, [0.1, 0.2, 0.5, 1.0, 2.0, 5.0]);
/// assert_eq!(log_ticks(1.3, 25.0).0, [2.0, 3.0, 5.0, 10.0, 20.0]);
/// assert_eq!(log_ticks(0.17, 0.78).0, [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
/// ```
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(lo > 0.0 && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let every = hi / lo <= 10f64.powf(1.2);
    let dense = hi / lo < 1e3;
    let threes = hi / lo < 1e2;
    let at = |m: u32, e: i32| format!("{m}e{e}").parse::<f64>().unwrap_or(f64::NAN);
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12);
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for e in e0..=e1 {
        for m in 1..10 {
            let v = at(m, e);
            if !inside(&v) {
                continue;
            }
            if m == 1 || every || (dense && (m == 2 || m == 5)) || (threes && m == 3) {
                major.push(v);
            } else {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

/// The labels of a log axis over `[lo, hi]`, in one style for the whole
/// axis: powers of ten (`10⁰`, `10¹`, `2·10³`) when [`tick_label`] would
/// write any of its ticks so, else decimals, never `1, 10, 100, 10³` mixed.
///
/// ```
/// use gyrolat::io::plot::log_labels;
/// let l = log_labels(1.0, 1e5);
/// assert_eq!(l(&1.0), "10⁰");
/// assert_eq!(l(&100.0), "10²");
/// assert_eq!(l(&1e5), "10⁵");
/// let l = log_labels(0.06, 9.0);
/// assert_eq!((l(&0.1), l(&1.0), l(&5.0)), ("0.1".into(), "1".into(), "5".into()));
/// ```
pub fn log_labels(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let powers = log_ticks(lo, hi)
        .0
        .iter()
        .any(|&v| tick_label(v).chars().any(|c| "⁰¹²³⁴⁵⁶⁷⁸⁹⁻".contains(c)));
    move |&v: &f64| match decompose(v) {
        Some((r, m, e)) if powers && r != 0.0 => power_form(r < 0.0, m.abs(), e),
        _ => tick_label(v),
    }
}

/// A log axis over `[lo, hi]` with the [`log_ticks`] as its labelled and
/// light lines.
pub(super) fn log_axis(lo: f64, hi: f64) -> WithKeyPoints<LogCoord<f64>> {
    let (major, minor) = log_ticks(lo, hi);
    (lo..hi)
        .log_scale()
        .with_key_points(major)
        .with_light_points(minor)
}

/// A linear axis over `range` with labels exactly at `ticks` (plotters'
/// own key points of a linear axis fall where it likes, not at cell
/// centres).
pub(super) struct LinearTicks {
    pub(super) range: std::ops::Range<f64>,
    pub(super) ticks: Vec<f64>,
}

impl Ranged for LinearTicks {
    type ValueType = f64;
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;

    fn range(&self) -> std::ops::Range<f64> {
        self.range.clone()
    }

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.range.start) / (self.range.end - self.range.start);
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }
}

/// The top of a log axis whose data end at `hi`, raised so that a legend
/// of `entries` lines in the upper corner covers no data: the legend takes
/// about 21 px a line plus 16 of a plot `height` px high.
pub(super) fn headroom(lo: f64, hi: f64, entries: usize, height: f64) -> f64 {
    let f = ((entries as f64 * 21.0 + 16.0) / height).min(0.6);
    hi * (hi / lo).powf(f / (1.0 - f))
}
