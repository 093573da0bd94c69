//! Fig. 2a and 2b, the paper's figure recomputed.

use super::curves::{Curve, Layout, Legend, Palette, curves};
use crate::io::ExportError;
use crate::studies::fig2::{Fig2, Panel, Row};

/// Rows of one panel and azimuth, by latitude.
pub(super) fn curve(f: &Fig2, panel: Panel, az: f64) -> Vec<&Row> {
    f.rows
        .iter()
        .filter(|r| r.figure == panel && r.az_deg == az)
        .collect()
}

/// The normalised σ of a panel with its subscripts marked (`σ_{A}·U/σ_{U}`,
/// see [`super::text`]): [`Panel::y_label`] as a plot writes it.
pub(super) fn y_label(panel: Panel) -> &'static str {
    match panel {
        Panel::A => "σ_{A}·U/σ_{U}",
        Panel::B => "σ_{φ}·U/σ_{U}",
    }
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
        Panel::A => "Fig. 2a — azimuth by eq. (7): σ_{A}·U/σ_{U}",
        Panel::B => "Fig. 2b — latitude by eq. (9): σ_{φ}·U/σ_{U}",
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
            y_label: &format!("{} (k = 1)", y_label(panel)),
            published_label: &published_label,
            marker_every: ((5.0 / step).round() as usize).max(1),
            legend: if panel == Panel::A {
                Legend::UpperLeft
            } else {
                Legend::LowerLeft
            },
            palette: Palette::Ordered,
            log_panel: true,
        },
        &cs,
    )
}
