//! SVG figures, rendered by plotters into strings (no font files needed:
//! the SVG backend writes text as `<text>` elements).

use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::element::ErrorBar;
use plotters::prelude::*;

use crate::io::ExportError;
use crate::studies::fig2::{Fig2, Panel, Row};

/// Seven steps of viridis: ordered, and ordered in lightness, so the
/// azimuths stay in order in greyscale too.
const VIRIDIS: [RGBColor; 7] = [
    RGBColor(68, 1, 84),
    RGBColor(68, 57, 131),
    RGBColor(49, 104, 142),
    RGBColor(33, 145, 140),
    RGBColor(53, 183, 121),
    RGBColor(144, 215, 67),
    RGBColor(220, 210, 30),
];

/// Colour of curve `i` of `n`.
fn colour(i: usize, n: usize) -> RGBColor {
    if n <= 1 {
        return VIRIDIS[0];
    }
    VIRIDIS[(i * (VIRIDIS.len() - 1) + (n - 1) / 2) / (n - 1)]
}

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
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    let e = r.abs().log10().floor() as i32;
    let m: f64 = format!("{:.11e}", r / 10f64.powi(e)).parse().unwrap_or(1.0);
    let mantissa_short = m.abs() == 1.0 || m.abs() == 2.0 || m.abs() == 5.0;
    if mantissa_short && !(-3..3).contains(&e) {
        const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
        let exp: String = e
            .unsigned_abs()
            .to_string()
            .chars()
            .map(|c| SUP[c as usize - '0' as usize])
            .collect();
        let sign = if e < 0 { "⁻" } else { "" };
        let neg = if r < 0.0 { "-" } else { "" };
        return if m.abs() == 1.0 {
            format!("{neg}10{sign}{exp}")
        } else {
            format!("{neg}{}·10{sign}{exp}", m.abs())
        };
    }
    format!("{r}")
}

/// Ticks of a log axis over `[lo, hi]`: every decade inside it, and 2 and
/// 5 times each decade when the range spans fewer than three decades (so
/// that at least two labels show even on a short range); then the light
/// lines, every integer multiple of a decade. Values are parsed from their
/// decimal form, so a label never carries rounding noise.
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    if !(lo > 0.0 && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let dense = hi / lo < 1e3;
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
            if m == 1 || (dense && (m == 2 || m == 5)) {
                major.push(v);
            } else {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

/// A log axis over `[lo, hi]` with the [`log_ticks`] as its labelled and
/// light lines.
fn log_axis(lo: f64, hi: f64) -> WithKeyPoints<LogCoord<f64>> {
    let (major, minor) = log_ticks(lo, hi);
    (lo..hi)
        .log_scale()
        .with_key_points(major)
        .with_light_points(minor)
}

/// A linear axis over `range` with labels exactly at `ticks` (plotters'
/// own key points of a linear axis fall where it likes, not at cell
/// centres).
struct LinearTicks {
    range: std::ops::Range<f64>,
    ticks: Vec<f64>,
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
fn headroom(lo: f64, hi: f64, entries: usize, height: f64) -> f64 {
    let f = ((entries as f64 * 21.0 + 16.0) / height).min(0.6);
    hi * (hi / lo).powf(f / (1.0 - f))
}

/// The legend symbol of Monte Carlo σ with its interval at `(x, y)` in
/// colour `c`: a bar with caps and an open circle that hides the bar inside
/// it (a bar through an empty circle reads as φ).
macro_rules! mc_symbol {
    ($x:expr, $y:expr, $c:expr) => {
        EmptyElement::at(($x + 10, $y))
            + PathElement::new(vec![(0, -8), (0, 8)], BLACK.stroke_width(1))
            + PathElement::new(vec![(-3, -8), (3, -8)], BLACK.stroke_width(1))
            + PathElement::new(vec![(-3, 8), (3, 8)], BLACK.stroke_width(1))
            + Circle::new((0, 0), 4, WHITE.filled())
            + Circle::new((0, 0), 4, $c.stroke_width(2))
    };
}

/// Rows of one panel and azimuth, by latitude.
fn curve(f: &Fig2, panel: Panel, az: f64) -> Vec<&Row> {
    f.rows
        .iter()
        .filter(|r| r.figure == panel && r.az_deg == az)
        .collect()
}

/// A drawing error as an export error, for the plot `what`.
fn failed(what: &str) -> impl FnOnce(Box<dyn std::error::Error + '_>) -> ExportError + '_ {
    move |e| ExportError::Plot {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// One curve of a line plot: Monte Carlo points `(x, σ, lo, hi)`, and the
/// first-order and published theory as lines (either may be empty).
#[derive(Debug, Clone, Default)]
pub struct Curve {
    /// Legend label, e.g. `A = 30°`.
    pub label: String,
    /// Monte Carlo σ with its 95 % interval.
    pub mc: Vec<(f64, f64, f64, f64)>,
    /// First-order σ.
    pub first_order: Vec<Point>,
    /// Published σ (`+∞` allowed: clipped and marked).
    pub published: Vec<Point>,
}

/// How a line plot looks.
#[derive(Debug, Clone)]
pub struct Layout<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Legend label of the published curves, e.g. `published (11)`.
    pub published_label: &'a str,
    /// A Monte Carlo marker on every this many points (interval bars on all).
    pub marker_every: usize,
    /// Legend in the upper left (else lower left).
    pub legend_upper: bool,
    /// Beside the plot, a panel with a log y-axis that shows the published
    /// curves whole (with first order), where they leave the main plot.
    pub log_panel: bool,
}

/// The y-range of a plot: everything Monte Carlo and first order show, with
/// room above; published values beyond it are drawn to the edge and marked.
pub fn y_max(curves: &[Curve]) -> f64 {
    let m = curves
        .iter()
        .flat_map(|c| {
            c.mc.iter()
                .map(|p| p.3)
                .chain(c.first_order.iter().map(|p| p.1))
        })
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if m > 0.0 { m * 1.15 } else { 1.0 }
}

/// A line plot of σ curves: published dashed, first order solid, Monte Carlo
/// as open circles with interval bars; colours in viridis order.
pub fn curves(layout: &Layout, curves: &[Curve]) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_curves(layout, curves, &mut svg).map_err(failed("line plot"))?;
    Ok(svg)
}

fn draw_curves<'a>(
    l: &Layout,
    curves: &[Curve],
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let xs = curves.iter().flat_map(|c| {
        c.mc.iter()
            .map(|p| p.0)
            .chain(c.first_order.iter().map(|p| p.0))
    });
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = if x0.is_finite() {
            (x0 - 1.0, x0 + 1.0)
        } else {
            (0.0, 1.0)
        };
    }
    // A margin of 2 % each side, so that the first and last markers are
    // whole and the last tick is drawn.
    let pad = 0.02 * (x1 - x0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let ymax = y_max(curves);
    let clipped = curves
        .iter()
        .any(|c| !clip_at(&c.published, ymax).1.is_empty());
    let log_panel = l.log_panel && clipped;
    let root =
        SVGBackend::with_string(svg, (if log_panel { 1400 } else { 960 }, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (main, side) = root.split_horizontally(960);
    // The exits' triangles sit at `ymax`, below the top of the axis.
    // A long title (a sweep's, with what it holds) gets a smaller font
    // rather than running off the figure.
    let title_px = (1700.0 / l.title.chars().count().max(1) as f64).clamp(13.0, 22.0);
    let mut chart = ChartBuilder::on(&main)
        .caption(l.title, ("sans-serif", title_px))
        .margin(16)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, 0.0..ymax * 1.06)?;
    chart
        .configure_mesh()
        .x_desc(l.x_label)
        .y_desc(l.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let n = curves.len();
    let every = l.marker_every.max(1);
    let mut any_published = false;
    for (i, cv) in curves.iter().enumerate() {
        let c = colour(i, n);
        let (segments, exits) = clip_at(&cv.published, ymax);
        any_published |= !cv.published.is_empty();
        for seg in segments {
            chart.draw_series(DashedLineSeries::new(seg, 7, 5, c.stroke_width(2)))?;
        }
        chart.draw_series(
            exits
                .into_iter()
                .map(|p| TriangleMarker::new(p, 6, c.filled())),
        )?;
        chart
            .draw_series(LineSeries::new(
                cv.first_order.iter().copied(),
                c.stroke_width(2),
            ))?
            .label(cv.label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.filled()));
        let marks: Vec<_> = cv.mc.iter().step_by(every).collect();
        chart.draw_series(marks.iter().map(|&&(x, y, lo, hi)| {
            ErrorBar::new_vertical(x, lo, y, hi, BLACK.stroke_width(1), 4)
        }))?;
        chart.draw_series(
            marks
                .iter()
                .map(|&&(x, y, _, _)| Circle::new((x, y), 4, WHITE.filled())),
        )?;
        chart.draw_series(
            marks
                .iter()
                .map(|&&(x, y, _, _)| Circle::new((x, y), 4, c.stroke_width(2))),
        )?;
    }
    if any_published {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(l.published_label)
            .legend(|(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (7, 0)], BLACK.stroke_width(2))
                    + PathElement::new(vec![(12, 0), (19, 0)], BLACK.stroke_width(2))
            });
    }
    if curves.iter().any(|c| !c.first_order.is_empty()) {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("first order")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    if curves.iter().any(|c| !c.mc.is_empty()) {
        let mc_label = if every > 1 {
            format!("Monte Carlo σ, 95 % interval (every {every}th point)")
        } else {
            "Monte Carlo σ, 95 % interval".to_string()
        };
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(mc_label)
            .legend(|(x, y)| mc_symbol!(x, y, BLACK));
    }
    if clipped {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(if log_panel {
                "published leaves the plot (whole: right)"
            } else {
                "published leaves the plot"
            })
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    }
    chart
        .configure_series_labels()
        .position(if l.legend_upper {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::LowerLeft
        })
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    if log_panel {
        let finite = curves
            .iter()
            .flat_map(|c| c.published.iter().chain(&c.first_order))
            .map(|p| p.1)
            .filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = finite.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let mut side_chart = ChartBuilder::on(&side)
            .caption("the same, log scale: published whole", ("sans-serif", 17))
            .margin(16)
            .margin_top(40)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, log_axis(lo / 1.2, hi * 1.2))?;
        side_chart
            .configure_mesh()
            .x_desc(l.x_label)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (i, cv) in curves.iter().enumerate() {
            let c = colour(i, n);
            // A published value that diverges (+∞) ends its dashed run.
            let mut run = Vec::new();
            for &p in cv
                .published
                .iter()
                .chain(std::iter::once(&(f64::NAN, f64::NAN)))
            {
                if p.1.is_finite() && p.1 > 0.0 {
                    run.push(p);
                } else if !run.is_empty() {
                    side_chart.draw_series(DashedLineSeries::new(
                        std::mem::take(&mut run),
                        7,
                        5,
                        c.stroke_width(2),
                    ))?;
                }
            }
            side_chart.draw_series(LineSeries::new(
                cv.first_order.iter().copied().filter(|p| p.1 > 0.0),
                c.stroke_width(2),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Fig. 2a or 2b as an SVG document.
pub fn fig2_panel(f: &Fig2, panel: Panel) -> Result<String, ExportError> {
    let cs: Vec<Curve> = f
        .config
        .az_deg()
        .iter()
        .map(|&az| {
            let rows = curve(f, panel, az);
            Curve {
                label: format!("A = {az}°"),
                mc: rows
                    .iter()
                    .filter_map(|r| {
                        Some((
                            r.lat_deg,
                            r.mc_std_norm?,
                            r.mc_std_lo_norm?,
                            r.mc_std_hi_norm?,
                        ))
                    })
                    .collect(),
                first_order: rows
                    .iter()
                    .filter_map(|r| Some((r.lat_deg, r.first_order_std_norm?)))
                    .collect(),
                published: rows
                    .iter()
                    .map(|r| (r.lat_deg, r.published_std_norm))
                    .collect(),
            }
        })
        .collect();
    let title = match panel {
        Panel::A => "Fig. 2a — azimuth by eq. (7): σ_A·U/σ_U",
        Panel::B => "Fig. 2b — latitude by eq. (9): σ_φ·U/σ_U",
    };
    // Where the published formula equals first order in every cell (eq.
    // 11), the legend says so: its dashes lie on the solid lines.
    let coincides = f.rows.iter().filter(|r| r.figure == panel).all(|r| {
        r.first_order_std_norm
            .is_some_and(|l| (r.published_std_norm / l - 1.0).abs() < 1e-6)
    });
    let published_label = if coincides {
        format!("published {}, equal to first order", panel.published_eq())
    } else {
        format!("published {}", panel.published_eq())
    };
    let step = f
        .config
        .lat_deg()
        .get(1)
        .zip(f.config.lat_deg().first())
        .map_or(1.0, |(b, a)| b - a);
    curves(
        &Layout {
            title,
            x_label: "latitude φ (°)",
            y_label: &format!("{} (k = 1)", panel.y_label()),
            published_label: &published_label,
            marker_every: ((5.0 / step).round() as usize).max(1),
            legend_upper: panel == Panel::A,
            log_panel: true,
        },
        &cs,
    )
}

/// The validity map: for each panel, the noise `σ_U/(kU)` at which the
/// Monte Carlo σ departs from first order, against latitude, one curve per
/// initial azimuth; open triangles at the top where it did not depart up to
/// the largest level tried. Markers are offset by azimuth (±0.9° of
/// latitude) so that equal thresholds stay visible.
pub fn validity_map(f: &Fig2) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_validity(f, &mut svg).map_err(failed("validity map"))?;
    Ok(svg)
}

fn draw_validity<'a>(f: &Fig2, svg: &'a mut String) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let root = SVGBackend::with_string(svg, (1280, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(
        &format!(
            "Where first order stops holding: σ_U/(kU) at which the Monte Carlo σ departs (5 % family-wise, {} trials per level)",
            f.validity_trials
        ),
        ("sans-serif", 20),
    )?;
    let (lo, hi) = (
        f.validity_ratios.first().copied().unwrap_or(1e-3),
        f.validity_ratios.last().copied().unwrap_or(1.0),
    );
    let top = hi * 1.6;
    let lats: Vec<f64> = f.validity.iter().map(|v| v.lat_deg).collect();
    let (x0, x1) = lats
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let (x0, x1) = if x0 < x1 {
        (x0 - 3.0, x1 + 3.0)
    } else {
        (-5.0, 90.0)
    };
    let azs = &f.config.az_deg();
    let n = azs.len();
    for (area, panel) in root.split_evenly((1, 2)).iter().zip(Panel::BOTH) {
        let mut chart = ChartBuilder::on(area)
            .caption(
                match panel {
                    Panel::A => "Fig. 2a — azimuth by (7)",
                    Panel::B => "Fig. 2b — latitude by (9)",
                },
                ("sans-serif", 18),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, log_axis(lo / 1.6, top * 1.3))?;
        chart
            .configure_mesh()
            .x_desc("latitude φ (°)")
            .y_desc("σ_U/(kU) where first order departs")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .y_label_formatter(&|y| tick_label(*y))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, hi), (x1, hi)],
            3,
            4,
            RGBColor(150, 150, 150).stroke_width(1),
        ))?;
        let mut none_reached = false;
        for (i, &az) in azs.iter().enumerate() {
            let c = colour(i, n);
            let dx = if n > 1 {
                1.8 * (i as f64 / (n - 1) as f64 - 0.5)
            } else {
                0.0
            };
            let pts: Vec<(f64, Option<f64>)> = f
                .validity
                .iter()
                .filter(|v| v.figure == panel && v.az_deg == az)
                .map(|v| (v.lat_deg + dx, v.departs_at))
                .collect();
            let found: Vec<Point> = pts.iter().filter_map(|&(x, y)| Some((x, y?))).collect();
            chart
                .draw_series(LineSeries::new(found.iter().copied(), c.stroke_width(2)))?
                .label(format!("A = {az}°"))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.filled()));
            chart.draw_series(found.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
            let missing: Vec<Point> = pts
                .iter()
                .filter(|p| p.1.is_none())
                .map(|p| (p.0, top))
                .collect();
            none_reached |= !missing.is_empty();
            chart.draw_series(
                missing
                    .into_iter()
                    .map(|p| TriangleMarker::new(p, 6, c.stroke_width(2))),
            )?;
        }
        if none_reached {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(format!("△ holds up to {hi:.3}"))
                .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// A point of a curve.
pub type Point = (f64, f64);

/// Splits a curve into the pieces below `ymax`, ending each at the
/// interpolated crossing; returns the pieces and the crossing points.
pub fn clip_at(points: &[Point], ymax: f64) -> (Vec<Vec<Point>>, Vec<Point>) {
    let inside = |y: f64| y.is_finite() && y <= ymax;
    let mut segments = Vec::new();
    let mut exits = Vec::new();
    let mut seg: Vec<Point> = Vec::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        let prev = i.checked_sub(1).map(|j| points[j]);
        match (prev, inside(y)) {
            (Some((px, py)), true) if !inside(py) => {
                let cx = if py.is_finite() {
                    px + (x - px) * (py - ymax) / (py - y)
                } else {
                    px
                };
                seg.push((cx, ymax));
                exits.push((cx, ymax));
            }
            (Some((px, py)), false) if inside(py) => {
                let cx = if y.is_finite() {
                    px + (x - px) * (ymax - py) / (y - py)
                } else {
                    x
                };
                seg.push((cx, ymax));
                exits.push((cx, ymax));
                segments.push(std::mem::take(&mut seg));
            }
            _ => {}
        }
        if inside(y) {
            seg.push((x, y));
        }
    }
    if !seg.is_empty() {
        segments.push(seg);
    }
    (segments, exits)
}

/// A diverging colour for `v` in [−1, 1]: blue, white, red.
fn diverging(v: f64) -> RGBColor {
    let v = v.clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if v < 0.0 {
        let t = -v;
        RGBColor(
            mix(255.0, 33.0, t),
            mix(255.0, 102.0, t),
            mix(255.0, 172.0, t),
        )
    } else {
        RGBColor(
            mix(255.0, 178.0, v),
            mix(255.0, 24.0, v),
            mix(255.0, 43.0, v),
        )
    }
}

/// Heatmaps over (φ, A) of Monte Carlo σ over the published σ (left) and over
/// first order (right) for one panel.
pub fn ratio_heatmaps(f: &Fig2, panel: Panel) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_heatmaps(f, panel, &mut svg).map_err(failed("heatmap"))?;
    Ok(svg)
}

type Ratio = fn(&Row) -> Option<f64>;

fn draw_heatmaps<'a>(
    f: &Fig2,
    panel: Panel,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let root = SVGBackend::with_string(svg, (1200, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "Fig. {} — Monte Carlo σ / theory over (φ, A); grey: theory diverges",
        panel.name()
    );
    let root = root.titled(&title, ("sans-serif", 22))?;
    let halves = root.split_evenly((1, 2));
    let by: [(&str, Ratio); 2] = [
        ("MC / published", |r| {
            let p = r.published_std_norm;
            Some(r.mc_std_norm? / p).filter(|_| p.is_finite())
        }),
        ("MC / first order", |r| {
            Some(r.mc_std_norm? / r.first_order_std_norm?)
        }),
    ];
    let lats = &f.config.lat_deg();
    let azs = &f.config.az_deg();
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[1] - v[0]).abs()
        } else {
            1.0
        }
    };
    let (dl, da) = (step(lats), step(azs));
    // Ticks at the cells' centres: every azimuth row, and the latitude
    // columns at multiples of 10° (all of them when there are few).
    let lat_ticks: Vec<f64> = if lats.len() <= 12 {
        lats.to_vec()
    } else {
        lats.iter().copied().filter(|l| l % 10.0 == 0.0).collect()
    };
    for (area, (name, ratio)) in halves.iter().zip(by) {
        let rows: Vec<&Row> = f.rows.iter().filter(|r| r.figure == panel).collect();
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - 120);
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut chart = ChartBuilder::on(&main)
            .caption(name, ("sans-serif", 20))
            .margin(8)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(
                LinearTicks {
                    range: lo(lats) - dl / 2.0..hi(lats) + dl / 2.0,
                    ticks: lat_ticks.clone(),
                },
                LinearTicks {
                    range: lo(azs) - da / 2.0..hi(azs) + da / 2.0,
                    ticks: azs.to_vec(),
                },
            )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("latitude φ (°)")
            .y_desc("initial azimuth A (°)")
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 16))
            .draw()?;
        chart.draw_series(rows.iter().map(|r| {
            let c = match ratio(r) {
                Some(x) => diverging(ratio_scale(x)).filled(),
                None => RGBColor(150, 150, 150).filled(),
            };
            Rectangle::new(
                [
                    (r.lat_deg - dl / 2.0, r.az_deg - da / 2.0),
                    (r.lat_deg + dl / 2.0, r.az_deg + da / 2.0),
                ],
                c,
            )
        }))?;
        // Colour bar: the same scale in every heatmap, labelled in ratios.
        let ticks: Vec<f64> = RATIO_TICKS.iter().map(|&r| ratio_scale(r)).collect();
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(56)
            .margin_right(8)
            .y_label_area_size(70)
            .build_cartesian_2d(
                0.0..1.0,
                LinearTicks {
                    range: -1.0..1.0,
                    ticks,
                },
            )?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&|t| tick_label(ratio_of_scale(*t)))
            .label_style(("sans-serif", 15))
            .draw()?;
        let n = 100;
        cb.draw_series((0..n).map(|i| {
            let a = -1.0 + 2.0 * i as f64 / n as f64;
            let b = -1.0 + 2.0 * (i + 1) as f64 / n as f64;
            Rectangle::new([(0.0, a), (1.0, b)], diverging((a + b) / 2.0).filled())
        }))?;
    }
    root.present()?;
    Ok(())
}

/// The labelled ratios of the heatmaps' colour bar (symmetric in log).
const RATIO_TICKS: [f64; 7] = [0.5, 0.8, 0.95, 1.0, 1.0 / 0.95, 1.25, 2.0];

/// The heatmaps' one colour scale: a ratio `x` to [−1, 1] by
/// sign(ln x)·√(|ln x|/ln 2), symmetric in log (×r and ×1/r get the same
/// depth of red and blue), saturating at ×2 and ×½; the square root keeps
/// a 1 % departure visible (0.12) beside a factor of 2 (1).
fn ratio_scale(x: f64) -> f64 {
    let l = x.ln() / std::f64::consts::LN_2;
    (l.signum() * l.abs().sqrt()).clamp(-1.0, 1.0)
}

/// The ratio at colour-scale position `t` (the inverse of [`ratio_scale`]),
/// rounded to three significant digits for a label.
fn ratio_of_scale(t: f64) -> f64 {
    let r = (t.signum() * t * t * std::f64::consts::LN_2).exp();
    format!("{r:.2e}").parse().unwrap_or(r)
}

/// The sweep's plots: for each estimator and each swept parameter, σ
/// against the parameter with one curve per latitude (or per azimuth when
/// there is one latitude), the other parameters at their first values; with
/// nothing swept, σ against latitude with one curve per azimuth. File name and SVG.
pub fn sweep_plots(
    study: &crate::studies::spec::Study,
    rows: &[crate::studies::sweep::Row],
) -> Result<Vec<(String, String)>, ExportError> {
    use crate::estimators::EstimatorId;
    let swept: Vec<(crate::studies::spec::Param, &[f64])> = study.swept().collect();
    let mut out = Vec::new();
    let published_eq = |id: EstimatorId| match id {
        EstimatorId::Eq7 => "published (10)",
        EstimatorId::Eq9 => "published (12)",
        _ => "published",
    };
    for &id in study.estimators() {
        let mine: Vec<&crate::studies::sweep::Row> =
            rows.iter().filter(|r| r.estimator == id).collect();
        let quantity = id.quantity();
        let y_label = format!("σ of the {quantity} error (°)");
        // (file name part, x axis label, what is held, x of a row, curve key
        // of a row, label of a key, whether a row is in the slice)
        type Sel<'a> = (
            String,
            String,
            String,
            Box<dyn Fn(&crate::studies::sweep::Row) -> f64 + 'a>,
            Box<dyn Fn(&crate::studies::sweep::Row) -> f64 + 'a>,
            &'static str,
            Box<dyn Fn(&crate::studies::sweep::Row) -> bool + 'a>,
        );
        let mut plots: Vec<Sel> = Vec::new();
        if swept.is_empty() {
            plots.push((
                "lat_deg".into(),
                "latitude φ (°)".into(),
                String::new(),
                Box::new(|r| r.lat_deg),
                Box::new(|r| r.az_deg),
                "A",
                Box::new(|_| true),
            ));
        }
        for (k, p) in swept.iter().enumerate() {
            let firsts: Vec<f64> = swept.iter().map(|q| q.1[0]).collect();
            let by_lat = study.lat_deg().len() > 1;
            let (az0, lat0) = (study.az_deg()[0], study.lat_deg()[0]);
            // The title says at what value everything not on the axes or
            // in the legend is held.
            let mut held: Vec<String> = swept
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, q)| format!("{} = {}", q.0.label(), tick_label(q.1[0])))
                .collect();
            held.insert(
                0,
                if by_lat {
                    format!("A = {}°", tick_label(az0))
                } else {
                    format!("φ = {}°", tick_label(lat0))
                },
            );
            plots.push((
                p.0.key().to_string(),
                p.0.label().to_string(),
                held.join(", "),
                Box::new(move |r| r.params[k]),
                Box::new(move |r| if by_lat { r.lat_deg } else { r.az_deg }),
                if by_lat { "φ" } else { "A" },
                Box::new(move |r| {
                    r.params
                        .iter()
                        .enumerate()
                        .all(|(j, &v)| j == k || v == firsts[j])
                        && if by_lat {
                            r.az_deg == az0
                        } else {
                            r.lat_deg == lat0
                        }
                }),
            ));
        }
        for (xname, x_label, held, x, key, sym, keep) in plots {
            let sel: Vec<&&crate::studies::sweep::Row> = mine.iter().filter(|r| keep(r)).collect();
            let mut keys: Vec<f64> = sel.iter().map(|r| key(r)).collect();
            keys.sort_by(f64::total_cmp);
            keys.dedup();
            let cs: Vec<Curve> = keys
                .iter()
                .map(|&kv| {
                    let mut pts: Vec<&&&crate::studies::sweep::Row> =
                        sel.iter().filter(|r| key(r) == kv).collect();
                    pts.sort_by(|a, b| x(a).total_cmp(&x(b)));
                    Curve {
                        label: format!("{sym} = {kv}°"),
                        mc: pts
                            .iter()
                            .filter_map(|r| {
                                Some((x(r), r.mc_std_deg?, r.mc_std_lo_deg?, r.mc_std_hi_deg?))
                            })
                            .collect(),
                        first_order: pts
                            .iter()
                            .filter_map(|r| Some((x(r), r.first_order_std_deg?)))
                            .collect(),
                        published: pts
                            .iter()
                            .filter_map(|r| Some((x(r), r.published_std_deg?)))
                            .collect(),
                    }
                })
                .collect();
            let title = if held.is_empty() {
                format!("{id}: σ of the {quantity} error against {x_label}")
            } else {
                format!("{id}: σ of the {quantity} error against {x_label}; {held}")
            };
            let svg = curves(
                &Layout {
                    title: &title,
                    x_label: &x_label,
                    y_label: &y_label,
                    published_label: published_eq(id),
                    marker_every: 1,
                    legend_upper: true,
                    log_panel: false,
                },
                &cs,
            )?;
            out.push((
                format!("sweep_{}_{}.svg", id.name(), xname.replace('.', "_")),
                svg,
            ));
        }
    }
    Ok(out)
}

/// A line of a log–log plot.
#[derive(Debug, Clone)]
pub struct LogLine {
    /// Legend label (empty: none).
    pub label: String,
    /// Colour index into `of` colours.
    pub colour: (usize, usize),
    /// Dashed rather than solid.
    pub dashed: bool,
    /// The points (positive coordinates).
    pub points: Vec<Point>,
}

/// Monte Carlo points `(x, σ, lo, hi)` of a log–log plot.
#[derive(Debug, Clone)]
pub struct LogMarks {
    /// Colour index into `of` colours.
    pub colour: (usize, usize),
    /// The points.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// A log–log plot: lines, Monte Carlo circles with interval bars, and
/// optional horizontal reference lines (e.g. a target).
#[derive(Debug, Clone)]
pub struct LogPlot<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Lines.
    pub lines: Vec<LogLine>,
    /// Monte Carlo marks.
    pub marks: Vec<LogMarks>,
    /// Horizontal dotted lines with labels.
    pub hlines: Vec<(f64, String)>,
    /// Filled diamonds at `(x, y)` (e.g. optima), with one legend label.
    pub stars: Vec<(f64, f64, (usize, usize))>,
    /// Legend label of the stars.
    pub star_label: &'a str,
    /// Filled squares at `(x, y)` (e.g. where a target is first met), with
    /// one legend label.
    pub squares: Vec<(f64, f64, (usize, usize))>,
    /// Legend label of the squares.
    pub square_label: &'a str,
    /// Legend label of the marks.
    pub mark_label: &'a str,
    /// Thin reference lines under the data (slopes, a model's terms), each
    /// with its label at its last point, no legend entry.
    pub guides: Vec<LogGuide>,
    /// Text at data coordinates with a dot: `(x, y, text)`.
    pub notes: Vec<(f64, f64, String)>,
}

/// A thin reference line of a log–log plot.
#[derive(Debug, Clone)]
pub struct LogGuide {
    /// The points (positive coordinates).
    pub points: Vec<Point>,
    /// Grey (a slope guide) or a colour index into `of` colours.
    pub colour: Option<(usize, usize)>,
    /// Its label, placed after its last point.
    pub label: String,
}

/// Renders a [`LogPlot`] as SVG.
pub fn loglog(p: &LogPlot) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_loglog(p, &mut svg).map_err(failed("log-log plot"))?;
    Ok(svg)
}

fn draw_loglog<'a>(
    p: &LogPlot,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let root = SVGBackend::with_string(svg, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let pts = p
        .lines
        .iter()
        .flat_map(|l| l.points.iter().copied())
        .chain(
            p.marks
                .iter()
                .flat_map(|m| m.points.iter().map(|q| (q.0, q.1))),
        )
        .chain(p.hlines.iter().map(|h| (f64::NAN, h.0)))
        .filter(|q| q.1.is_finite() && q.1 > 0.0);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for (x, y) in pts {
        if x.is_finite() && x > 0.0 {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = (1.0, 10.0);
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        (y0, y1) = (
            if y0.is_finite() { y0 / 10.0 } else { 0.1 },
            if y1 > 0.0 { y1 * 10.0 } else { 1.0 },
        );
    }
    // Room above the data for the legend, and a margin at the right for
    // the last tick label.
    let entries = p.lines.iter().filter(|l| !l.label.is_empty()).count()
        + usize::from(p.marks.iter().any(|m| !m.points.is_empty()))
        + p.hlines.len()
        + usize::from(!p.stars.is_empty())
        + usize::from(!p.squares.is_empty());
    let (y0, y1) = (y0 / 1.3, y1 * 1.3);
    let y1 = headroom(y0, y1, entries, 520.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(p.title, ("sans-serif", 22))
        .margin(16)
        .margin_right(40)
        .x_label_area_size(52)
        .y_label_area_size(84)
        .build_cartesian_2d(log_axis(x0, x1), log_axis(y0, y1))?;
    chart
        .configure_mesh()
        .x_desc(p.x_label)
        .y_desc(p.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for g in &p.guides {
        let c = g
            .colour
            .map_or(RGBColor(170, 170, 170), |(i, n)| colour(i, n));
        let pts: Vec<Point> = g
            .points
            .iter()
            .copied()
            .filter(|q| q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1)
            .collect();
        // The label three quarters along the visible part, clear of the edge.
        if let Some(&at) = pts.get(pts.len() * 3 / 4) {
            chart.draw_series(DashedLineSeries::new(pts, 3, 4, c.stroke_width(1)))?;
            if !g.label.is_empty() {
                chart.draw_series(std::iter::once(Text::new(
                    g.label.clone(),
                    at,
                    ("sans-serif", 13).into_font().color(&c),
                )))?;
            }
        }
    }
    for l in &p.lines {
        let c = colour(l.colour.0, l.colour.1);
        let pts: Vec<Point> = l
            .points
            .iter()
            .copied()
            .filter(|q| q.1.is_finite() && q.1 > 0.0)
            .collect();
        let series = if l.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 7, 5, c.stroke_width(2)))?
        } else {
            chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?
        };
        if !l.label.is_empty() {
            let dashed = l.dashed;
            series.label(l.label.clone()).legend(move |(x, y)| {
                let gap = if dashed { (8, 13) } else { (11, 11) };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (gap.0, 0)], c.stroke_width(2))
                    + PathElement::new(vec![(gap.1, 0), (21, 0)], c.stroke_width(2))
            });
        }
    }
    let mut any_mc = false;
    for m in &p.marks {
        let c = colour(m.colour.0, m.colour.1);
        any_mc |= !m.points.is_empty();
        chart.draw_series(
            m.points
                .iter()
                .filter(|q| q.2 > 0.0)
                .map(|&(x, y, lo, hi)| {
                    ErrorBar::new_vertical(x, lo, y, hi, BLACK.stroke_width(1), 4)
                }),
        )?;
        chart.draw_series(
            m.points
                .iter()
                .map(|&(x, y, _, _)| Circle::new((x, y), 4, WHITE.filled())),
        )?;
        chart.draw_series(
            m.points
                .iter()
                .map(|&(x, y, _, _)| Circle::new((x, y), 4, c.stroke_width(2))),
        )?;
    }
    if any_mc {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(p.mark_label)
            .legend(|(x, y)| mc_symbol!(x, y, BLACK));
    }
    for (y, label) in &p.hlines {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, *y), (x1, *y)],
                2,
                4,
                RGBColor(200, 30, 30).stroke_width(2),
            ))?
            .label(label.clone())
            .legend(|(x, y)| {
                let red = RGBColor(200, 30, 30).stroke_width(2);
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (2, 0)], red)
                    + PathElement::new(vec![(6, 0), (8, 0)], red)
                    + PathElement::new(vec![(12, 0), (14, 0)], red)
                    + PathElement::new(vec![(18, 0), (20, 0)], red)
            });
    }
    if !p.stars.is_empty() {
        chart.draw_series(p.stars.iter().map(|&(x, y, ci)| {
            let c = colour(ci.0, ci.1);
            EmptyElement::at((x, y))
                + Polygon::new(vec![(0, -8), (7, 0), (0, 8), (-7, 0)], c.filled())
        }))?;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(p.star_label)
            .legend(|(x, y)| {
                EmptyElement::at((x + 10, y))
                    + Polygon::new(vec![(0, -6), (5, 0), (0, 6), (-5, 0)], BLACK.filled())
            });
    }
    if !p.squares.is_empty() {
        chart.draw_series(p.squares.iter().map(|&(x, y, ci)| {
            let c = colour(ci.0, ci.1);
            EmptyElement::at((x, y))
                + Rectangle::new([(-6, -6), (6, 6)], c.filled())
                + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(1))
        }))?;
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(p.square_label)
            .legend(|(x, y)| {
                EmptyElement::at((x + 10, y)) + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())
            });
    }
    for (x, y, text) in &p.notes {
        chart.draw_series(std::iter::once(
            EmptyElement::at((*x, *y))
                + Circle::new((0, 0), 4, BLACK.filled())
                + Text::new(text.clone(), (8, 4), ("sans-serif", 14).into_font()),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    root.present()?;
    Ok(())
}

/// The dwell trade-off: σ (solid) and RMS with the drift (dashed) against
/// the dwell per position, Monte Carlo checks, optima and the target.
pub fn dwell(r: &crate::studies::dwell::DwellReport) -> Result<String, ExportError> {
    let ids: Vec<_> = r.summary.iter().map(|s| s.estimator).collect();
    let n = ids.len();
    let mut lines = Vec::new();
    let mut marks = Vec::new();
    let mut stars = Vec::new();
    let mut squares = Vec::new();
    for (i, &id) in ids.iter().enumerate() {
        let rows: Vec<_> = r.rows.iter().filter(|x| x.estimator == id).collect();
        lines.push(LogLine {
            label: format!("{id} ({}): σ, first order", id.quantity()),
            colour: (i, n),
            dashed: false,
            points: rows
                .iter()
                .filter_map(|x| Some((x.dwell_s, x.first_order_std_deg?)))
                .collect(),
        });
        lines.push(LogLine {
            label: format!("{id}: RMS with systematic errors"),
            colour: (i, n),
            dashed: true,
            points: rows
                .iter()
                .filter_map(|x| Some((x.dwell_s, x.first_order_rms_deg?)))
                .collect(),
        });
        marks.push(LogMarks {
            colour: (i, n),
            points: rows
                .iter()
                .filter_map(|x| {
                    Some((x.dwell_s, x.mc_std_deg?, x.mc_std_lo_deg?, x.mc_std_hi_deg?))
                })
                .collect(),
        });
        let s = &r.summary[i];
        if let Some(t) = s.optimum_dwell_s {
            stars.push((t, s.first_order_min_std_deg, (i, n)));
        }
        if let (Some(d), Some(t)) = (s.dwell_for_target_s, s.target_deg) {
            squares.push((d, t, (i, n)));
        }
    }
    // The whole scan is linear in the dwell: n·dwell + turns.
    let x_label = match (
        r.rows.first(),
        r.rows.iter().find(|x| x.dwell_s != r.rows[0].dwell_s),
    ) {
        (Some(a), Some(b)) => {
            let per = (b.scan_s - a.scan_s) / (b.dwell_s - a.dwell_s);
            let fixed = a.scan_s - per * a.dwell_s;
            format!(
                "dwell per position (s); whole scan = {} × dwell + {} s of turns",
                tick_label((per * 1e6).round() / 1e6),
                tick_label((fixed * 1e3).round() / 1e3)
            )
        }
        _ => "dwell per position (s)".into(),
    };
    let title = format!(
        "σ against dwell per position, φ = {}°, A = {}°{}",
        r.lat_deg,
        r.az_deg,
        r.preset
            .as_ref()
            .map_or(String::new(), |p| format!(", {p}"))
    );
    let hlines = r
        .summary
        .first()
        .and_then(|s| s.target_deg)
        .map(|t| vec![(t, format!("target σ = {t}°"))])
        .unwrap_or_default();
    loglog(&LogPlot {
        title: &title,
        x_label: &x_label,
        y_label: "error (°)",
        lines,
        marks,
        hlines,
        stars,
        star_label: "least σ",
        squares,
        square_label: "shortest dwell meeting the target",
        mark_label: "Monte Carlo ±95% CI",
        guides: Vec::new(),
        notes: Vec::new(),
    })
}

/// The Allan deviation of a static sample-level record: measured, the
/// configured process, and the fitted coefficients.
pub fn allan(r: &crate::studies::samples::SamplesReport) -> Result<String, ExportError> {
    let pts = |f: &dyn Fn(&crate::studies::samples::AllanRow) -> Option<f64>| -> Vec<Point> {
        r.curve
            .iter()
            .filter_map(|q| Some((q.tau_s, f(q)?)))
            .collect()
    };
    let title = format!(
        "Allan deviation of {:.0} h sampled at {} Hz",
        r.samples as f64 / r.rate_hz / 3600.0,
        r.rate_hz
    );
    loglog(&LogPlot {
        title: &title,
        x_label: "averaging time τ (s)",
        y_label: "Allan deviation (°/h)",
        lines: vec![
            LogLine {
                label: "configured process".into(),
                colour: (0, 3),
                dashed: false,
                points: pts(&|q| Some(q.model_adev_deg_h)),
            },
            LogLine {
                label: "fitted coefficients".into(),
                colour: (2, 3),
                dashed: true,
                points: pts(&|q| q.fit_adev_deg_h),
            },
        ],
        marks: vec![LogMarks {
            colour: (1, 3),
            // Interval: the χ² 95 % band for ≈ N/m degrees of freedom (overlapping estimate).
            points: r
                .curve
                .iter()
                .map(|q| {
                    let dof = (q.terms as f64 * r.curve[0].tau_s / q.tau_s).max(1.0);
                    let k = 1.96 / (2.0 * dof).sqrt();
                    (
                        q.tau_s,
                        q.adev_deg_h,
                        q.adev_deg_h * (1.0 - k).max(0.05),
                        q.adev_deg_h * (1.0 + k),
                    )
                })
                .collect(),
        }],
        hlines: Vec::new(),
        stars: Vec::new(),
        star_label: "",
        squares: Vec::new(),
        square_label: "",
        mark_label: "simulated record, 95 % interval",
        guides: Vec::new(),
        notes: Vec::new(),
    })
}

/// A user's record's Allan deviation (`allan.svg`): the measured curve
/// with its 95 % intervals, the fitted model, slope guides (−1, −½, 0, +½,
/// +1) through the curve's middle, each determined coefficient's own term
/// as a line with its value where IEEE Std 952 reads it (`Q` at τ = √3 s,
/// `N` at 1 s, `K` at 3 s, `R` at √2 s, `B` on its floor 0.664·B, a
/// Gauss–Markov term at its peak), and an undetermined one's upper bound
/// as a grey line marked `≤`.
pub fn record_allan(
    r: &crate::studies::allan::AllanReport,
    unit: &str,
    scale: f64,
    title: &str,
) -> Result<String, ExportError> {
    use crate::num::allan::Noise;
    use crate::studies::allan::{RecordKind, ieee_unit};
    let y_label = format!("Allan deviation ({unit})");
    let mut lines = Vec::new();
    let mut guides = Vec::new();
    let mut notes = Vec::new();
    let taus: Vec<f64> = r.curve.iter().map(|q| q.tau_s).collect();
    let (t0, t1) = (
        taus.first().copied().unwrap_or(1.0),
        taus.last().copied().unwrap_or(10.0),
    );
    let span: Vec<f64> = (0..=40)
        .map(|k| t0 * libm::pow(t1 / t0, f64::from(k) / 40.0))
        .collect();
    if let Some(mid) = r.curve.get(r.curve.len() / 2) {
        for (slope, label) in [
            (-1.0, "−1"),
            (-0.5, "−½"),
            (0.0, "0"),
            (0.5, "+½"),
            (1.0, "+1"),
        ] {
            let y = |t: f64| mid.adev * scale * libm::pow(t / mid.tau_s, slope);
            let pts = [mid.tau_s / 10.0, mid.tau_s, mid.tau_s * 10.0]
                .map(|t| (t, y(t)))
                .to_vec();
            guides.push(LogGuide {
                points: pts,
                colour: None,
                label: format!("slope {label}"),
            });
        }
    }
    if let Some(f) = &r.fit {
        lines.push(LogLine {
            label: "fitted model".into(),
            colour: (2, 3),
            dashed: true,
            points: r
                .curve
                .iter()
                .filter_map(|q| q.fit_adev.map(|a| (q.tau_s, a * scale)))
                .collect(),
        });
        let tc = f.gm_correlation_time_s.unwrap_or(1.0);
        for (i, c) in f.coefficients.iter().enumerate() {
            let shown = if c.determined {
                Some(c.value)
            } else {
                c.upper_bound
            };
            let Some(v) = shown.filter(|v| *v > 0.0) else {
                continue;
            };
            let term = |t: f64| v * (c.noise.basis(t, tc)).sqrt() * scale;
            let (u, k) = match r.kind {
                RecordKind::RateRadS => ieee_unit(c.noise),
                RecordKind::Raw => ("", 1.0),
            };
            let value = format!(
                "{} {} {:.3} {u}",
                c.noise.symbol(),
                if c.determined { "=" } else { "≤" },
                v * k
            );
            guides.push(LogGuide {
                points: span.iter().map(|&t| (t, term(t))).collect(),
                colour: c.determined.then_some((i, f.coefficients.len())),
                label: if c.determined {
                    String::new()
                } else {
                    value.clone()
                },
            });
            if c.determined {
                // IEEE Std 952 reads each coefficient off its line at one τ;
                // the label sits there if the term rules there, else in the
                // middle of the τ where it rules.
                let read = match c.noise {
                    Noise::Quantization => 3f64.sqrt(),
                    Noise::AngleRandomWalk => 1.0,
                    Noise::RateRandomWalk => 3.0,
                    Noise::RateRamp => 2f64.sqrt(),
                    Noise::BiasInstability | Noise::GaussMarkov => f64::NAN,
                };
                let ruled: Vec<f64> = r
                    .curve
                    .iter()
                    .filter(|q| q.noise == c.noise)
                    .map(|q| q.tau_s)
                    .collect();
                let (a, b) = (
                    ruled.first().copied().unwrap_or(t0),
                    ruled.last().copied().unwrap_or(t1),
                );
                let at = if read >= a && read <= b {
                    read
                } else {
                    libm::sqrt(a * b)
                };
                notes.push((at, term(at), value));
            }
        }
    }
    loglog(&LogPlot {
        title,
        x_label: "averaging time τ (s)",
        y_label: &y_label,
        lines,
        marks: vec![LogMarks {
            colour: (1, 3),
            points: r
                .curve
                .iter()
                .map(|q| {
                    (
                        q.tau_s,
                        q.adev * scale,
                        q.adev_lo * scale,
                        q.adev_hi * scale,
                    )
                })
                .collect(),
        }],
        hlines: Vec::new(),
        stars: Vec::new(),
        star_label: "",
        squares: Vec::new(),
        square_label: "",
        mark_label: "measured, 95 % interval",
        guides,
        notes,
    })
}

/// The schemes ranked: per quantity (azimuth above, latitude below), one
/// row per scheme and estimator, best first; a bar to the median over
/// azimuth of the first-order RMS (what ranks them), a cross at the
/// first-order RMS at the Monte Carlo azimuth and the Monte Carlo RMS
/// there with its σ's 95 % interval scaled alike.
pub fn schemes(r: &crate::studies::schemes::SchemesReport) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_schemes(r, &mut svg).map_err(failed("schemes ranking"))?;
    Ok(svg)
}

fn draw_schemes<'a>(
    r: &crate::studies::schemes::SchemesReport,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    use crate::estimators::Quantity;
    use crate::studies::schemes::{SchemeRow, setup_label};
    let panels: Vec<(Quantity, Vec<&SchemeRow>)> = [Quantity::Azimuth, Quantity::Latitude]
        .into_iter()
        .map(|q| {
            let mut rows: Vec<&SchemeRow> = r
                .rows
                .iter()
                .filter(|x| x.quantity == q && x.expected_median_rms_deg.is_some_and(|v| v > 0.0))
                .collect();
            rows.sort_by(|a, b| {
                let key = |x: &SchemeRow| x.expected_median_rms_deg.unwrap_or(f64::INFINITY);
                key(a).total_cmp(&key(b))
            });
            (q, rows)
        })
        .filter(|(_, rows)| !rows.is_empty())
        .collect();
    let row_px = 34u32;
    let heights: Vec<u32> = panels
        .iter()
        .map(|(_, rows)| 110 + row_px * rows.len() as u32)
        .collect();
    let legend_px = 44;
    let total: u32 = heights.iter().sum::<u32>() + legend_px;
    let root = SVGBackend::with_string(svg, (1100, total)).into_drawing_area();
    root.fill(&WHITE)?;
    // One x range for both panels, so that their errors compare by eye.
    let vals = panels.iter().flat_map(|(_, rows)| {
        rows.iter().flat_map(|x| {
            [
                x.expected_median_rms_deg,
                x.expected_rms_deg,
                x.mc_rms_lo_deg,
                x.mc_rms_hi_deg,
            ]
            .into_iter()
            .flatten()
        })
    });
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        (lo, hi) = (1e-3, 1.0);
    }
    let (lo, hi) = (lo / 2.0, hi * 2.0);
    let mut area = root.clone();
    for (k, (q, rows)) in panels.iter().enumerate() {
        let (top, rest) = area.split_vertically(heights[k]);
        area = rest;
        let m = rows.len();
        let labels: Vec<String> = rows
            .iter()
            .map(|x| format!("{} · {}", x.scheme, x.estimator.name()))
            .collect();
        let y = LinearTicks {
            range: -0.5..m as f64 - 0.5,
            ticks: (0..m).map(|i| i as f64).collect(),
        };
        let title = if k == 0 {
            format!(
                "schemes for {} s at φ = {}°{}: {} error, best first",
                r.budget_s,
                r.lat_deg,
                r.preset
                    .as_ref()
                    .map_or(String::new(), |p| format!(", {p}")),
                q
            )
        } else {
            format!("{q} error, best first")
        };
        let mut chart = ChartBuilder::on(&top)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .margin_right(330)
            .x_label_area_size(44)
            .y_label_area_size(230)
            .build_cartesian_2d(log_axis(lo, hi), y)?;
        chart
            .configure_mesh()
            .x_desc(format!("{q} error (°)"))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| {
                // Best first, at the top: row i is drawn at m − 1 − i.
                let i = (m as f64 - 1.0 - v).round();
                if i >= 0.0 && (i as usize) < m {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .disable_y_mesh()
            .draw()?;
        let at = |i: usize| (m - 1 - i) as f64;
        let blue = RGBColor(40, 90, 170);
        chart.draw_series(rows.iter().enumerate().filter_map(|(i, x)| {
            let v = x.expected_median_rms_deg?;
            Some(Circle::new((v, at(i)), 5, blue.filled()))
        }))?;
        chart.draw_series(rows.iter().enumerate().filter_map(|(i, x)| {
            let v = x.expected_rms_deg?;
            Some(Cross::new((v, at(i)), 6, BLACK.stroke_width(2)))
        }))?;
        // The Monte Carlo RMS with its own 95 % interval, a little below
        // the row so that it never hides the expectation.
        let mc: Vec<(f64, f64, f64, f64)> = rows
            .iter()
            .enumerate()
            .filter_map(|(i, x)| {
                Some((
                    at(i) - 0.2,
                    x.mc_rms_deg?,
                    x.mc_rms_lo_deg?,
                    x.mc_rms_hi_deg?,
                ))
            })
            .collect();
        let red = RGBColor(200, 30, 30);
        chart.draw_series(
            mc.iter()
                .filter(|q| q.2 > 0.0)
                .map(|&(y, v, a, b)| ErrorBar::new_horizontal(y, a, v, b, red.stroke_width(1), 6)),
        )?;
        chart.draw_series(
            mc.iter()
                .map(|&(y, v, _, _)| Circle::new((v, y), 4, red.stroke_width(2))),
        )?;
        // The set-up beside each row, right of the plot.
        let style = ("sans-serif", 13).into_font().color(&RGBColor(60, 60, 60));
        for (i, x) in rows.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(hi, at(i)));
            // Backend coordinates are the whole figure's: draw on the root.
            root.draw(&Text::new(setup_label(x), (px + 10, py - 7), style.clone()))?;
        }
    }
    // The legend below the panels, where it covers nothing.
    let font = ("sans-serif", 14).into_font();
    let y = (total - legend_px / 2) as i32;
    let blue = RGBColor(40, 90, 170);
    let red = RGBColor(200, 30, 30);
    let mut x = 40;
    root.draw(&Circle::new((x + 10, y), 5, blue.filled()))?;
    let items = [
        "expected RMS, median over azimuth (ranks them)".to_string(),
        format!("expected RMS at A = {}°", r.az_deg),
        format!("Monte Carlo RMS at A = {}° with its 95% CI", r.az_deg),
    ];
    root.draw(&Text::new(items[0].clone(), (x + 30, y - 8), font.clone()))?;
    x += 420;
    root.draw(&Cross::new((x + 10, y), 6, BLACK.stroke_width(2)))?;
    root.draw(&Text::new(items[1].clone(), (x + 26, y - 8), font.clone()))?;
    x += 230;
    root.draw(&Circle::new((x + 10, y), 4, red.stroke_width(2)))?;
    root.draw(&Text::new(items[2].clone(), (x + 26, y - 8), font))?;
    root.present()?;
    Ok(())
}
