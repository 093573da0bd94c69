//! Log–log plots: lines, Monte Carlo marks, reference lines and notes.

use plotters::element::ErrorBar;
use plotters::prelude::*;

use super::axis::{headroom, log_axis, log_labels};
use super::colour::{colour, distinct};
use super::curves::Palette;
use super::legend::{self, Mark};
use super::{Point, failed};
use crate::io::ExportError;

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
    /// Outlined markers drawn over everything else (optima, where a target
    /// is met), one legend label per set.
    pub markers: Vec<LogMarkers>,
    /// Legend label of the marks.
    pub mark_label: &'a str,
    /// Thin reference lines under the data (slopes, a model's terms), each
    /// with its label at its last point, no legend entry.
    pub guides: Vec<LogGuide>,
    /// Text at data coordinates with a dot: `(x, y, text)`.
    pub notes: Vec<(f64, f64, String)>,
    /// How the colour indices are coloured.
    pub palette: Palette,
    /// The legend beside the plot, the y range fitted to the data (else
    /// inside, upper right, the y axis raised to make room for it).
    pub legend_beside: bool,
}

/// A set of outlined markers of one shape and legend label.
#[derive(Debug, Clone)]
pub struct LogMarkers {
    /// Its shape.
    pub shape: Shape,
    /// Legend label.
    pub label: String,
    /// `(x, y, colour index)`.
    pub points: Vec<(f64, f64, (usize, usize))>,
}

/// The shape of a [`LogMarkers`] set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A diamond.
    Diamond,
    /// A downward triangle.
    Down,
    /// A square.
    Square,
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
    let labels = p
        .lines
        .iter()
        .map(|l| l.label.chars().count())
        .chain(p.hlines.iter().map(|h| h.1.chars().count()))
        .chain(p.markers.iter().map(|m| m.label.chars().count()))
        .chain([p.mark_label.chars().count()])
        .max()
        .unwrap_or(0);
    let legend_px = if p.legend_beside {
        (labels as u32 * 8 + 64).clamp(200, 480)
    } else {
        0
    };
    let width = 960 + legend_px;
    let root = SVGBackend::with_string(svg, (width, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot, _) = root.split_horizontally(960);
    let colour_of = |(i, n): (usize, usize)| match p.palette {
        Palette::Ordered => colour(i, n),
        Palette::Distinct => distinct(i),
    };
    let mut entries: Vec<(Mark, String)> = Vec::new();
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
    let n_entries = p.lines.iter().filter(|l| !l.label.is_empty()).count()
        + usize::from(p.marks.iter().any(|m| !m.points.is_empty()))
        + p.hlines.len()
        + p.markers.iter().filter(|m| !m.points.is_empty()).count();
    let (y0, y1) = (y0 / 1.3, y1 * 1.3);
    let y1 = if p.legend_beside {
        y1
    } else {
        headroom(y0, y1, n_entries, 520.0)
    };
    let mut chart = ChartBuilder::on(&plot)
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
        .x_label_formatter(&log_labels(x0, x1))
        .y_label_formatter(&log_labels(y0, y1))
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for g in &p.guides {
        let c = g.colour.map_or(RGBColor(170, 170, 170), colour_of);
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
        let c = colour_of(l.colour);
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
            entries.push((Mark::Line(c, l.dashed), l.label.clone()));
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
        let c = colour_of(m.colour);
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
        entries.push((Mark::Mc, p.mark_label.to_string()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(p.mark_label)
            .legend(|(x, y)| mc_symbol!(x, y, BLACK));
    }
    for (y, label) in &p.hlines {
        entries.push((Mark::Dotted(RGBColor(200, 30, 30)), label.clone()));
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
    for (x, y, text) in &p.notes {
        chart.draw_series(std::iter::once(
            EmptyElement::at((*x, *y))
                + Circle::new((0, 0), 4, BLACK.filled())
                + Text::new(text.clone(), (8, 4), ("sans-serif", 14).into_font()),
        ))?;
    }
    // The markers last, over the Monte Carlo circles, outlined in black.
    for m in p.markers.iter().filter(|m| !m.points.is_empty()) {
        for &(x, y, ci) in &m.points {
            let at = chart.backend_coord(&(x, y));
            legend::symbol(&root, mark(m.shape, colour_of(ci)), (at.0 - 11, at.1))?;
        }
        entries.push((mark(m.shape, BLACK), m.label.clone()));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(m.label.clone())
            .legend(move |(x, y)| {
                let c = BLACK.filled();
                match m.shape {
                    Shape::Diamond => {
                        EmptyElement::at((x + 10, y)) + Polygon::new(legend::diamond((0, 0), 6), c)
                    }
                    Shape::Down => {
                        EmptyElement::at((x + 10, y)) + Polygon::new(legend::down((0, 0), 6), c)
                    }
                    Shape::Square => {
                        EmptyElement::at((x + 10, y))
                            + Polygon::new(vec![(-5, -5), (5, -5), (5, 5), (-5, 5)], c)
                    }
                }
            });
    }
    if p.legend_beside {
        let (_, top) = chart.backend_coord(&(x1, y1));
        legend::draw(&root, (960, top), legend_px as i32 - 16, &entries, 15)?;
    } else {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// The legend mark of a marker shape in colour `c`.
fn mark(shape: Shape, c: RGBColor) -> Mark {
    match shape {
        Shape::Diamond => Mark::Diamond(c),
        Shape::Down => Mark::Down(c),
        Shape::Square => Mark::Square(c),
    }
}
