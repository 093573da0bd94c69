//! The dwell trade-off.

use super::axis::tick_label;
use super::curves::Palette;
use super::loglog::{LogLine, LogMarkers, LogMarks, LogPlot, Shape, loglog};
use crate::io::ExportError;

/// The dwell trade-off: σ (solid) and RMS with the drift (dashed) against
/// the dwell per position, Monte Carlo checks, the least σ and least RMS
/// and where the target is met, drawn over the Monte Carlo circles; the
/// legend beside the plot, the y range the data's.
pub fn dwell(r: &crate::studies::dwell::DwellReport) -> Result<String, ExportError> {
    let ids: Vec<_> = r.summary.iter().map(|s| s.estimator).collect();
    let n = ids.len();
    let mut lines = Vec::new();
    let mut marks = Vec::new();
    let mut least_std = Vec::new();
    let mut least_rms = Vec::new();
    let mut met = Vec::new();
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
            least_std.push((t, s.first_order_min_std_deg, (i, n)));
        }
        if let Some(t) = s.rms_optimum_dwell_s {
            least_rms.push((t, s.first_order_min_rms_deg, (i, n)));
        }
        if let (Some(d), Some(t)) = (s.dwell_for_target_s, s.target_deg) {
            met.push((d, t, (i, n)));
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
        "σ and RMS error against dwell per position, φ = {}°, A = {}°{}",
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
        markers: vec![
            LogMarkers {
                shape: Shape::Diamond,
                label: "least σ".into(),
                points: least_std,
            },
            LogMarkers {
                shape: Shape::Down,
                label: "least RMS".into(),
                points: least_rms,
            },
            LogMarkers {
                shape: Shape::Square,
                label: "shortest dwell meeting the target".into(),
                points: met,
            },
        ],
        mark_label: "Monte Carlo σ, 95 % interval",
        guides: Vec::new(),
        notes: Vec::new(),
        palette: Palette::Distinct,
        legend_beside: true,
    })
}
