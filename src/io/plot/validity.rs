//! The validity map: where first order stops holding.

use plotters::prelude::*;

use super::axis::{LinearTicks, tick_label};
use super::colour::distinct;
use super::legend::{self, Mark};
use super::{failed, text};
use crate::io::ExportError;
use crate::studies::fig2::{Departure, Fig2, Panel};

/// The validity map: for each panel, the noise level `σ_U/(kU)` at which
/// the Monte Carlo σ or mean departs from first order, against latitude,
/// one curve per initial azimuth in colours each unlike its neighbours.
///
/// The levels tried are a factor of 2 apart, so the y axis has one row per
/// level, and a row above the largest (labelled, a dashed line under it)
/// for places where nothing departed up to it. Within a row the azimuths
/// sit side by side, lowest azimuth lowest, so that equal thresholds stay
/// apart; the offset is a fraction of a level, never a level. A circle
/// marks a σ departure (the mean may depart too), a diamond a departure of
/// the mean alone, a triangle no departure.
pub fn validity_map(f: &Fig2) -> Result<String, ExportError> {
    let mut svg = String::new();
    draw_validity(f, &mut svg).map_err(failed("validity map"))?;
    Ok(text::subscripts(svg))
}

/// Height of the legend strip below the panels, px.
const LEGEND_PX: u32 = 64;

fn draw_validity<'a>(f: &Fig2, svg: &'a mut String) -> Result<(), Box<dyn std::error::Error + 'a>> {
    let (width, height) = (1280, 660);
    let root = SVGBackend::with_string(svg, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plots, strip) = root.split_vertically(height - LEGEND_PX);
    let plots = plots.titled(
        &format!(
            "Where first order stops holding: σ_{{U}}/(kU) at which the Monte Carlo σ or mean departs (5 % family-wise, {} trials per level)",
            f.validity_trials
        ),
        ("sans-serif", 19),
    )?;
    let levels = &f.validity_ratios;
    let nl = levels.len();
    let ceiling = levels.last().copied().unwrap_or(f64::NAN);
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
    let azs = f.config.az_deg();
    let n = azs.len();
    // Row of a level; row `nl` is "no departure up to the ceiling".
    let row = |x: Option<f64>| {
        x.and_then(|x| levels.iter().position(|&l| l == x))
            .unwrap_or(nl) as f64
    };
    let level_label = move |y: &f64| {
        let i = y.round();
        if i >= 0.0 && (i as usize) < nl {
            tick_label(levels[i as usize])
        } else if i as usize == nl {
            "none".into()
        } else {
            String::new()
        }
    };
    for (area, panel) in plots.split_evenly((1, 2)).iter().zip(Panel::BOTH) {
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
            .y_label_area_size(78)
            .build_cartesian_2d(
                x0..x1,
                LinearTicks {
                    range: -0.6..nl as f64 + 0.6,
                    ticks: (0..=nl).map(|i| i as f64).collect(),
                },
            )?;
        chart
            .configure_mesh()
            .x_desc("latitude φ (°)")
            .y_desc("σ_{U}/(kU) where first order departs")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&level_label)
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()?;
        // The ceiling: the largest level tried, between its row and "none".
        let grey = RGBColor(110, 110, 110);
        let top = nl as f64 - 0.5;
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, top), (x1, top)],
            5,
            4,
            grey.stroke_width(1),
        ))?;
        chart.draw_series(std::iter::once(Text::new(
            format!(
                "largest level tried: σ_{{U}}/(kU) = {}",
                tick_label(ceiling)
            ),
            (x0 + 1.0, top - 0.08),
            ("sans-serif", 13).into_font().color(&grey),
        )))?;
        for (i, &az) in azs.iter().enumerate() {
            let c = distinct(i);
            let dy = if n > 1 {
                0.7 * (i as f64 / (n - 1) as f64 - 0.5)
            } else {
                0.0
            };
            let pts: Vec<(f64, f64, Option<Departure>)> = f
                .validity
                .iter()
                .filter(|v| v.figure == panel && v.az_deg == az)
                .map(|v| (v.lat_deg, row(v.departs_at) + dy, v.departed))
                .collect();
            chart.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                c.stroke_width(2),
            ))?;
            for &(x, y, what) in &pts {
                let at = chart.backend_coord(&(x, y));
                match what {
                    Some(Departure::Mean) => {
                        let d = legend::diamond(at, 5);
                        root.draw(&Polygon::new(d.clone(), c.filled()))?;
                        root.draw(&PathElement::new(legend::closed(d), BLACK.stroke_width(1)))?;
                    }
                    Some(_) => {
                        root.draw(&Circle::new(at, 4, c.filled()))?;
                        root.draw(&Circle::new(at, 4, BLACK.stroke_width(1)))?;
                    }
                    None => root.draw(&TriangleMarker::new(at, 5, c.stroke_width(2)))?,
                }
            }
        }
    }
    // The legend below the panels: the azimuths, then the symbols.
    let font = ("sans-serif", 14).into_font();
    let mut x = 70;
    for (i, &az) in azs.iter().enumerate() {
        legend::symbol(&strip, Mark::Swatch(distinct(i)), (x, 18))?;
        strip.draw(&Text::new(format!("A = {az}°"), (x + 28, 10), font.clone()))?;
        x += 100;
    }
    let mut x = 70;
    for (mark, label) in [
        (None, "σ departs (the mean may too)".to_string()),
        (
            Some(Mark::Diamond(BLACK)),
            "only the mean departs".to_string(),
        ),
        (
            Some(Mark::Triangle(BLACK)),
            format!("none departs up to {}", tick_label(ceiling)),
        ),
    ] {
        match mark {
            None => strip.draw(&Circle::new((x + 11, 44), 4, BLACK.filled()))?,
            Some(Mark::Triangle(_)) => {
                strip.draw(&TriangleMarker::new((x + 11, 44), 5, BLACK.stroke_width(2)))?
            }
            Some(m) => legend::symbol(&strip, m, (x, 44))?,
        }
        strip.draw(&Text::new(label.clone(), (x + 28, 36), font.clone()))?;
        x += 40 + 8 * label.chars().count() as i32;
    }
    root.present()?;
    Ok(())
}
