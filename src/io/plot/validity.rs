//! The validity map: where first order stops holding.

use plotters::prelude::*;

use super::axis::{log_axis, tick_label};
use super::colour::colour;
use super::{Point, failed};
use crate::io::ExportError;
use crate::studies::fig2::{Fig2, Panel};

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
