//! Heatmaps of Monte Carlo σ over theory across (φ, A).

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::{LinearTicks, tick_label};
use super::colour::diverging;
use super::failed;
use crate::io::ExportError;
use crate::studies::fig2::{Fig2, Panel, Row};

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
    let base = SVGBackend::with_string(svg, (1260, 480)).into_drawing_area();
    base.fill(&WHITE)?;
    let title = format!(
        "Fig. {} — Monte Carlo σ / theory over (φ, A); grey: theory diverges",
        panel.name()
    );
    let root = base.titled(&title, ("sans-serif", 22))?;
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
        let (main, bar) = area.split_horizontally(area.dim_in_pixel().0 - 150);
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
        // Colour bar: the same scale in every heatmap, on a log axis of the
        // ratio (log₂ from −1 to 1) with ticks a third of a factor 2 apart.
        let ticks: Vec<f64> = (-3..=3).map(|k| f64::from(k) / 3.0).collect();
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(56)
            .margin_right(40)
            .y_label_area_size(60)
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
            .y_label_formatter(&|t| ratio_label(2f64.powf(*t)))
            .label_style(("sans-serif", 15))
            .draw()?;
        // The bar's own label on its right, apart from the heatmap.
        let (bx, by) = cb.backend_coord(&(1.0, 0.0));
        // Backend coordinates are the whole figure's: draw on the untitled root.
        base.draw(&Text::new(
            "Monte Carlo σ / theory, log scale",
            (bx + 10, by),
            TextStyle::from(("sans-serif", 15).into_font())
                .transform(FontTransform::Rotate90)
                .pos(Pos::new(HPos::Center, VPos::Bottom)),
        ))?;
        let n = 120;
        cb.draw_series((0..n).map(|i| {
            let a = -1.0 + 2.0 * i as f64 / n as f64;
            let b = -1.0 + 2.0 * (i + 1) as f64 / n as f64;
            let c = diverging(ratio_scale(2f64.powf((a + b) / 2.0)));
            Rectangle::new([(0.0, a), (1.0, b)], c.filled())
        }))?;
    }
    root.present()?;
    Ok(())
}

/// The heatmaps' one colour scale: a ratio `x` to [−1, 1] by
/// sign(ln x)·√(|ln x|/ln 2), symmetric in log (×r and ×1/r get the same
/// depth of red and blue), saturating at ×2 and ×½; the square root keeps
/// a 1 % departure visible (0.12) beside a factor of 2 (1).
fn ratio_scale(x: f64) -> f64 {
    let l = x.ln() / std::f64::consts::LN_2;
    (l.signum() * l.abs().sqrt()).clamp(-1.0, 1.0)
}

/// A colour-bar ratio to three significant digits (`0.794`, `1.26`).
fn ratio_label(r: f64) -> String {
    tick_label(format!("{r:.2e}").parse().unwrap_or(r))
}
