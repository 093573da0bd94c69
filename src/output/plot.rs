//! SVG figures, rendered by plotters into strings (no font files needed:
//! the SVG backend writes text as `<text>` elements).

use plotters::element::ErrorBar;
use plotters::prelude::*;

use crate::fig2::{Fig2, Panel, Row};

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

/// Rows of one panel and azimuth, by latitude.
fn curve(f: &Fig2, panel: Panel, az: f64) -> Vec<&Row> {
    f.rows
        .iter()
        .filter(|r| r.figure == panel && r.az_deg == az)
        .collect()
}

/// The y-range of a panel: everything Monte Carlo and first order show, with
/// room above; published values beyond it are drawn to the edge and marked.
pub fn y_max(f: &Fig2, panel: Panel) -> f64 {
    let m = f
        .rows
        .iter()
        .filter(|r| r.figure == panel)
        .flat_map(|r| [r.mc_std_hi, r.linear_std])
        .flatten()
        .fold(0.0, f64::max);
    (m * 1.15).max(1e-3)
}

fn render<E: std::fmt::Debug>(r: Result<(), E>) -> String {
    match r {
        Ok(()) => String::new(),
        Err(e) => format!("plot error: {e:?}"),
    }
}

/// Fig. 2a or 2b as an SVG document.
pub fn fig2_panel(f: &Fig2, panel: Panel) -> String {
    let mut svg = String::new();
    let err = render(draw_panel(f, panel, &mut svg));
    if err.is_empty() { svg } else { err }
}

fn draw_panel<'a>(
    f: &Fig2,
    panel: Panel,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let root = SVGBackend::with_string(svg, (960, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let lat_min = f
        .config
        .lat_deg
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let lat_max = f
        .config
        .lat_deg
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let ymax = y_max(f, panel);
    let title = match panel {
        Panel::A => "Fig. 2a — azimuth by eq. (7): σ_A·U/σ_U",
        Panel::B => "Fig. 2b — latitude by eq. (9): σ_φ·U/σ_U",
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(lat_min..lat_max, 0.0..ymax)?;
    chart
        .configure_mesh()
        .x_desc("latitude φ (°)")
        .y_desc(format!("{} (k = 1)", panel.y_label()))
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let n = f.config.az_deg.len();
    for (i, &az) in f.config.az_deg.iter().enumerate() {
        let c = colour(i, n);
        let rows = curve(f, panel, az);
        // Published: dashed, clipped at the top edge, where a triangle marks
        // each point at which it leaves (or re-enters) the plot.
        let (segments, exits) = clip_at(
            &rows
                .iter()
                .map(|r| (r.lat_deg, r.paper_std))
                .collect::<Vec<_>>(),
            ymax,
        );
        for s in segments {
            chart.draw_series(DashedLineSeries::new(s, 7, 5, c.stroke_width(2)))?;
        }
        chart.draw_series(
            exits
                .into_iter()
                .map(|p| TriangleMarker::new(p, 6, c.filled())),
        )?;
        // First order: solid.
        let lin: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| Some((r.lat_deg, r.linear_std?)))
            .collect();
        chart
            .draw_series(LineSeries::new(lin, c.stroke_width(2)))?
            .label(format!("A = {az}°"))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.filled()));
        // Monte Carlo: open circles with 95 % interval bars.
        let mc: Vec<&Row> = rows
            .iter()
            .copied()
            .filter(|r| r.mc_std.is_some())
            .collect();
        chart.draw_series(mc.iter().filter_map(|r| {
            Some(ErrorBar::new_vertical(
                r.lat_deg,
                r.mc_std_lo?,
                r.mc_std?,
                r.mc_std_hi?,
                BLACK.stroke_width(1),
                4,
            ))
        }))?;
        chart.draw_series(
            mc.iter()
                .filter(|r| (r.lat_deg as i64) % 5 == 0)
                .map(|r| Circle::new((r.lat_deg, r.mc_std.unwrap_or(0.0)), 4, c.stroke_width(2))),
        )?;
    }
    // Style keys, in black.
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(format!("published {}", panel.published_eq()))
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (7, 0)], BLACK.stroke_width(2))
                + PathElement::new(vec![(12, 0), (19, 0)], BLACK.stroke_width(2))
        });
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("first order")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("Monte Carlo ±95% CI (○ every 5°)")
        .legend(|(x, y)| {
            EmptyElement::at((x + 10, y))
                + Circle::new((0, 0), 4, BLACK.stroke_width(2))
                + PathElement::new(vec![(0, -7), (0, 7)], BLACK.stroke_width(1))
        });
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("▲ published leaves the plot")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    chart
        .configure_series_labels()
        .position(match panel {
            Panel::A => SeriesLabelPosition::UpperLeft,
            Panel::B => SeriesLabelPosition::LowerLeft,
        })
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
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
pub fn ratio_heatmaps(f: &Fig2, panel: Panel) -> String {
    let mut svg = String::new();
    let err = render(draw_heatmaps(f, panel, &mut svg));
    if err.is_empty() { svg } else { err }
}

type Ratio = fn(&Row) -> Option<f64>;

fn draw_heatmaps<'a>(
    f: &Fig2,
    panel: Panel,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let root = SVGBackend::with_string(svg, (1200, 460)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "Fig. {} — Monte Carlo σ / theory over (φ, A); log colour scale, saturating at ×2; grey: theory diverges",
        panel.name()
    );
    let root = root.titled(&title, ("sans-serif", 20))?;
    let halves = root.split_evenly((1, 2));
    let by: [(&str, Ratio); 2] = [
        ("MC / published", |r| {
            let p = r.paper_std;
            Some(r.mc_std? / p).filter(|_| p.is_finite())
        }),
        ("MC / first order", |r| Some(r.mc_std? / r.linear_std?)),
    ];
    let lats = &f.config.lat_deg;
    let azs = &f.config.az_deg;
    let step = |v: &[f64]| {
        if v.len() > 1 {
            (v[1] - v[0]).abs()
        } else {
            1.0
        }
    };
    let (dl, da) = (step(lats), step(azs));
    for (area, (name, ratio)) in halves.iter().zip(by) {
        let rows: Vec<&Row> = f.rows.iter().filter(|r| r.figure == panel).collect();
        // Symmetric log scale; ratios beyond ×2 saturate.
        let span = rows
            .iter()
            .filter_map(|r| ratio(r))
            .map(|x| x.ln().abs())
            .fold(0.0, f64::max)
            .clamp(1e-4, std::f64::consts::LN_2);
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - 110);
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut chart = ChartBuilder::on(&main)
            .caption(name, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(52)
            .build_cartesian_2d(
                lo(lats) - dl / 2.0..hi(lats) + dl / 2.0,
                lo(azs) - da / 2.0..hi(azs) + da / 2.0,
            )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("latitude φ (°)")
            .y_desc("initial azimuth A (°)")
            .label_style(("sans-serif", 13))
            .draw()?;
        chart.draw_series(rows.iter().map(|r| {
            let c = match ratio(r) {
                Some(x) => diverging(x.ln() / span).filled(),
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
        // Colour bar: ratio on a log scale, symmetric about 1.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(36)
            .margin_bottom(48)
            .margin_right(8)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..1.0, -span..span)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(5)
            .y_label_formatter(&|v| format!("{:.3}", v.exp()))
            .label_style(("sans-serif", 12))
            .draw()?;
        let n = 60;
        cb.draw_series((0..n).map(|i| {
            let a = -span + 2.0 * span * i as f64 / n as f64;
            let b = -span + 2.0 * span * (i + 1) as f64 / n as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                diverging((a + b) / 2.0 / span).filled(),
            )
        }))?;
    }
    root.present()?;
    Ok(())
}
