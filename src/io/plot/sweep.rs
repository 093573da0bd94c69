//! A sweep's plots: σ against each swept parameter.

use super::axis::tick_label;
use super::curves::{Curve, Layout, curves};
use crate::io::ExportError;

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
