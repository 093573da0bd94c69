//! The schemes ranked.

use plotters::element::ErrorBar;
use plotters::prelude::*;

use super::axis::{LinearTicks, log_axis, log_labels};
use super::failed;
use crate::io::ExportError;

/// The schemes ranked: per quantity (azimuth above, latitude below), one
/// row per scheme and estimator, best first; a dot at the median over
/// azimuth of the expected RMS (what ranks them), a cross at the expected
/// RMS at the Monte Carlo azimuth, and the Monte Carlo RMS there with its
/// 95 % interval, on a log axis labelled at every integer multiple of a
/// decade when it spans about one.
pub fn schemes(r: &crate::studies::schemes::SchemesReport) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_schemes(r, &mut svg).map_err(failed("schemes ranking"))?;
    Ok(svg)
}

/// The label of the row drawn at `v` of a chart of `labels.len()` rows,
/// the first at the top: row `i` is drawn at `m − 1 − i`.
fn row_label(labels: &[String], v: f64) -> String {
    let m = labels.len();
    let i = (m as f64 - 1.0 - v).round();
    if i >= 0.0 && (i as usize) < m {
        labels[i as usize].clone()
    } else {
        String::new()
    }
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
    let (lo, hi) = (lo / 1.25, hi * 1.25);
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
            .x_label_formatter(&log_labels(lo, hi))
            .y_label_formatter(&|v| row_label(&labels, *v))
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
        "expected RMS, median over azimuth (the ranking)".to_string(),
        format!("expected RMS at A = {}°", r.az_deg),
        format!("Monte Carlo RMS at A = {}°, 95 % interval", r.az_deg),
    ];
    root.draw(&Text::new(items[0].clone(), (x + 30, y - 8), font.clone()))?;
    x += 420;
    root.draw(&Cross::new((x + 10, y), 6, BLACK.stroke_width(2)))?;
    root.draw(&Text::new(items[1].clone(), (x + 26, y - 8), font.clone()))?;
    x += 230;
    root.draw(&ErrorBar::new_horizontal(
        y,
        x + 2,
        x + 10,
        x + 18,
        red.stroke_width(1),
        6,
    ))?;
    root.draw(&Circle::new((x + 10, y), 4, red.stroke_width(2)))?;
    root.draw(&Text::new(items[2].clone(), (x + 26, y - 8), font))?;
    root.present()?;
    Ok(())
}

/// A target search's time to accuracy for quantity `q`: each scheme's
/// least expected RMS (median over azimuth, or worst) against the total
/// time it was searched at, on log–log axes; the Monte Carlo RMS at each
/// answer with its 95 % interval (the scheme's choosing estimator); the
/// answers as squares; the target as a dotted line. `None` without a
/// target search or rows of `q`.
pub fn time_to_accuracy(
    r: &crate::studies::schemes::SchemesReport,
    q: crate::estimators::Quantity,
) -> Option<Result<String, ExportError>> {
    use super::curves::Palette;
    use super::loglog::{LogLine, LogMarkers, LogMarks, LogPlot, Shape, loglog};
    let target = r.target_deg?;
    let mut schemes: Vec<(&str, crate::estimators::EstimatorId)> = Vec::new();
    for p in r.time_curve.iter().filter(|p| p.quantity == q) {
        if !schemes.contains(&(p.scheme, p.estimator)) {
            schemes.push((p.scheme, p.estimator));
        }
    }
    if schemes.is_empty() {
        return None;
    }
    let n = schemes.len();
    let merit = |med: f64, worst: f64| if r.worst_azimuth { worst } else { med };
    let mut lines = Vec::new();
    let mut marks = Vec::new();
    let mut answers = Vec::new();
    for (i, &(name, id)) in schemes.iter().enumerate() {
        let mut points: Vec<(f64, f64)> = r
            .time_curve
            .iter()
            .filter(|p| p.scheme == name && p.estimator == id)
            .map(|p| {
                (
                    p.scan_s,
                    merit(p.expected_median_rms_deg, p.expected_worst_rms_deg),
                )
            })
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        lines.push(LogLine {
            label: format!("{name} ({id})"),
            colour: (i, n),
            dashed: false,
            points,
        });
        let row = r
            .rows
            .iter()
            .find(|x| x.scheme == name && x.estimator == id);
        if let Some(x) = row {
            marks.push(LogMarks {
                colour: (i, n),
                points: x
                    .mc_rms_deg
                    .zip(x.mc_rms_lo_deg.zip(x.mc_rms_hi_deg))
                    .map(|(m, (lo, hi))| (x.scan_s, m, lo, hi))
                    .into_iter()
                    .collect(),
            });
            let e = if r.worst_azimuth {
                x.expected_worst_rms_deg
            } else {
                x.expected_median_rms_deg
            };
            if let Some(e) = e {
                answers.push((x.scan_s, e, (i, n)));
            }
        }
    }
    let over = if r.worst_azimuth { "worst" } else { "median" };
    let title = format!(
        "time to a {target}° RMS {q} error, φ = {}°{}",
        r.lat_deg,
        r.preset
            .as_ref()
            .map_or(String::new(), |p| format!(", {p}"))
    );
    let y_label = format!("expected RMS error, {over} over azimuth (°)");
    let mark_label = format!("Monte Carlo RMS at A = {}°, 95 % interval", r.az_deg);
    Some(loglog(&LogPlot {
        title: &title,
        x_label: "total time (s)",
        y_label: &y_label,
        lines,
        marks,
        hlines: vec![(target, format!("target {target}°"))],
        markers: vec![LogMarkers {
            shape: Shape::Square,
            label: "shortest time meeting the target".into(),
            points: answers,
        }],
        mark_label: &mark_label,
        guides: Vec::new(),
        notes: Vec::new(),
        palette: Palette::Distinct,
        legend_beside: true,
    }))
}

/// The error budget of the best design of each quantity, source by
/// source at the Monte Carlo azimuth: a bar per random source (its σ
/// alone, blue) and per systematic term (|its first-order error|, orange,
/// signed in its label), largest first, on a linear axis; `None` where
/// the report has no budget.
pub fn budget(r: &crate::studies::schemes::SchemesReport) -> Option<Result<String, ExportError>> {
    if r.budget.is_empty() {
        return None;
    }
    let mut svg = String::new();
    Some(
        draw_budget(r, &mut svg)
            .map_err(failed("schemes error budget"))
            .map(|()| svg),
    )
}

fn draw_budget<'a>(
    r: &crate::studies::schemes::SchemesReport,
    svg: &'a mut String,
) -> Result<(), Box<dyn std::error::Error + 'a>> {
    use crate::estimators::Quantity;
    use crate::studies::schemes::{BudgetBar, setup_label};
    let panels: Vec<(Quantity, Vec<&BudgetBar>)> = [Quantity::Azimuth, Quantity::Latitude]
        .into_iter()
        .map(|q| {
            let mut bars: Vec<&BudgetBar> = r.budget.iter().filter(|b| b.quantity == q).collect();
            let size = |b: &BudgetBar| {
                b.first_order_std_deg
                    .or(b.first_order_systematic_deg)
                    .map_or(0.0, f64::abs)
            };
            bars.sort_by(|a, b| size(b).total_cmp(&size(a)));
            // Sources under 10⁻⁴ of the largest are too small to see.
            let largest = bars.first().map_or(0.0, |b| size(b));
            bars.retain(|b| size(b) >= 1e-4 * largest && size(b) > 0.0);
            (q, bars)
        })
        .filter(|(_, bars)| !bars.is_empty())
        .collect();
    let row_px = 30u32;
    let heights: Vec<u32> = panels
        .iter()
        .map(|(_, bars)| 120 + row_px * bars.len() as u32)
        .collect();
    let root = SVGBackend::with_string(svg, (1100, heights.iter().sum::<u32>().max(200)))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let blue = RGBColor(40, 90, 170);
    let orange = RGBColor(220, 120, 20);
    let mut area = root.clone();
    for (k, (q, bars)) in panels.iter().enumerate() {
        let (top, rest) = area.split_vertically(heights[k]);
        area = rest;
        let first = bars[0];
        let row = r
            .rows
            .iter()
            .find(|x| x.scheme == first.scheme && x.estimator == first.estimator);
        let m = bars.len();
        let value = |b: &BudgetBar| {
            b.first_order_std_deg
                .or(b.first_order_systematic_deg)
                .unwrap_or(0.0)
        };
        let hi = bars
            .iter()
            .map(|b| value(b).abs())
            .fold(0.0, f64::max)
            .max(1e-12)
            * 1.3;
        let random: f64 = bars
            .iter()
            .filter_map(|b| b.first_order_std_deg)
            .map(|s| s * s)
            .sum::<f64>()
            .sqrt();
        let systematic: f64 = bars
            .iter()
            .filter_map(|b| b.first_order_systematic_deg)
            .sum();
        let title = format!(
            "{q}: first-order error budget of {} · {} ({}) at A = {}°; σ of all {random:.3}°, systematic {systematic:+.3}°",
            first.scheme,
            first.estimator,
            row.map_or(String::new(), setup_label),
            r.az_deg
        );
        let y = LinearTicks {
            range: -0.5..m as f64 - 0.5,
            ticks: (0..m).map(|i| i as f64).collect(),
        };
        let labels: Vec<String> = bars.iter().map(|b| b.source.clone()).collect();
        let mut chart = ChartBuilder::on(&top)
            .caption(title, ("sans-serif", 17))
            .margin(12)
            .margin_right(40)
            .x_label_area_size(44)
            .y_label_area_size(300)
            .build_cartesian_2d(0.0..hi, y)?;
        chart
            .configure_mesh()
            .x_desc(format!(
                "{q} error of each source alone (°): σ (blue), |systematic| (orange); under 10⁻⁴ of the largest left out"
            ))
            .y_label_formatter(&|v| row_label(&labels, *v))
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .disable_y_mesh()
            .draw()?;
        let at = |i: usize| (m - 1 - i) as f64;
        chart.draw_series(bars.iter().enumerate().map(|(i, b)| {
            let c = if b.first_order_std_deg.is_some() {
                blue
            } else {
                orange
            };
            Rectangle::new(
                [(0.0, at(i) - 0.3), (value(b).abs(), at(i) + 0.3)],
                c.filled(),
            )
        }))?;
        let style = ("sans-serif", 12).into_font().color(&RGBColor(40, 40, 40));
        chart.draw_series(bars.iter().enumerate().map(|(i, b)| {
            // Three significant digits however small the share.
            let show = |x: f64| {
                if x.abs() >= 0.001 {
                    format!("{x:.3}")
                } else {
                    format!("{x:.2e}")
                }
            };
            let text = match (b.first_order_std_deg, b.first_order_systematic_deg) {
                (Some(s), _) => format!("σ {}°", show(s)),
                (None, Some(e)) => format!("{}{}°", if e >= 0.0 { "+" } else { "" }, show(e)),
                _ => String::new(),
            };
            Text::new(text, (value(b).abs(), at(i) + 0.15), style.clone())
        }))?;
    }
    root.present()?;
    Ok(())
}
