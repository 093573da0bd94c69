//! Line plots of σ curves: Monte Carlo with intervals, first order and
//! the published formulas, clipped where they leave the plot.

use plotters::element::ErrorBar;
use plotters::prelude::*;

use super::axis::{log_axis, log_labels, tick_label};
use super::colour::{colour, distinct};
use super::legend::{self, Mark};
use super::{Point, failed, text};
use crate::io::ExportError;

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
    /// Where the legend goes.
    pub legend: Legend,
    /// How the curves are coloured.
    pub palette: Palette,
    /// Beside the plot, a panel with a log y-axis that shows the published
    /// curves whole (with first order), where they leave the main plot.
    pub log_panel: bool,
}

/// Where a line plot's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// Inside the plot, upper left (where the caller knows the data leave room).
    UpperLeft,
    /// Inside the plot, lower left.
    LowerLeft,
    /// Beside the plot on the right, where it covers nothing.
    Right,
}

/// How a line plot's curves are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// Viridis, in the curves' order (light to dark keeps their order).
    Ordered,
    /// Ten colours each unlike its neighbours, for curves that cross or crowd.
    Distinct,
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
/// as open circles with interval bars. Labels may mark subscripts `_{…}`.
pub fn curves(layout: &Layout, curves: &[Curve]) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_curves(layout, curves, &mut svg).map_err(failed("line plot"))?;
    Ok(text::subscripts(svg))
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
    let right = l.legend == Legend::Right;
    // A legend beside the plot as wide as its longest label (15 px
    // sans-serif: about 8 px a character) and its symbol.
    let legend_px = curves
        .iter()
        .map(|c| c.label.chars().count())
        .chain([
            l.published_label.chars().count(),
            28 + 18 * usize::from(l.marker_every > 1),
        ])
        .max()
        .map_or(0, |n| (n as u32 * 8 + 64).clamp(200, 480));
    let width = 960 + if log_panel { 440 } else { 0 } + if right { legend_px } else { 0 };
    let root = SVGBackend::with_string(svg, (width, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (main, side) = root.split_horizontally(960);
    let side = if right {
        side.split_horizontally(width - 960 - legend_px).0
    } else {
        side
    };
    let colour_of = |i: usize| match l.palette {
        Palette::Ordered => colour(i, curves.len()),
        Palette::Distinct => distinct(i),
    };
    let mut entries: Vec<(Mark, String)> = Vec::new();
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
    let every = l.marker_every.max(1);
    let mut any_published = false;
    for (i, cv) in curves.iter().enumerate() {
        let c = colour_of(i);
        if !cv.label.is_empty() {
            entries.push((Mark::Swatch(c), cv.label.clone()));
        }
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
        entries.push((Mark::Line(BLACK, true), l.published_label.to_string()));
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
        entries.push((Mark::Line(BLACK, false), "first order".into()));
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
        entries.push((Mark::Mc, mc_label.clone()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(mc_label)
            .legend(|(x, y)| mc_symbol!(x, y, BLACK));
    }
    if clipped {
        let label = if log_panel {
            "published leaves the plot (whole: right)"
        } else {
            "published leaves the plot"
        };
        entries.push((Mark::Triangle(BLACK), label.into()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(label)
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
    }
    match l.legend {
        Legend::Right => {
            let (_, top) = chart.backend_coord(&(x1, ymax * 1.06));
            let x = (width - legend_px) as i32;
            legend::draw(&root, (x, top), legend_px as i32 - 16, &entries, 15)?;
        }
        Legend::UpperLeft | Legend::LowerLeft => {
            chart
                .configure_series_labels()
                .position(if l.legend == Legend::UpperLeft {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::LowerLeft
                })
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()?;
        }
    }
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
            .y_label_area_size(84)
            .build_cartesian_2d(x0..x1, log_axis(lo / 1.2, hi * 1.2))?;
        side_chart
            .configure_mesh()
            .x_desc(l.x_label)
            .y_desc(l.y_label)
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&log_labels(lo / 1.2, hi * 1.2))
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (i, cv) in curves.iter().enumerate() {
            let c = colour_of(i);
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
