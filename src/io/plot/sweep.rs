//! A sweep's plots: σ against each swept parameter, every cell of the
//! study on one of them.

use super::axis::tick_label;
use super::colour::MAX_DISTINCT;
use super::curves::{Curve, Layout, Legend, Palette, curves};
use crate::estimators::EstimatorId;
use crate::io::ExportError;
use crate::studies::spec::{Param, Study};
use crate::studies::sweep::Row;

/// The most files one plot (an estimator against one parameter) is sliced
/// into; a plot that would need more is refused.
pub const MAX_SLICES: usize = 32;

/// A sweep's plots: the files, and why each plot that was not drawn was
/// refused.
#[derive(Debug, Clone, Default)]
pub struct SweepPlots {
    /// File name and SVG.
    pub files: Vec<(String, String)>,
    /// One line per refused plot, saying why.
    pub refused: Vec<String>,
}

/// A dimension of the study's cells: latitude, azimuth or the `k`-th swept
/// parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Dim {
    Lat,
    Az,
    Swept(usize),
}

impl Dim {
    /// Its value in a row.
    fn of(self, r: &Row) -> f64 {
        match self {
            Dim::Lat => r.lat_deg,
            Dim::Az => r.az_deg,
            Dim::Swept(k) => r.params[k],
        }
    }

    /// Its part of a file name.
    fn key(self, swept: &[(Param, &[f64])]) -> String {
        match self {
            Dim::Lat => "lat_deg".into(),
            Dim::Az => "az_deg".into(),
            Dim::Swept(k) => swept[k].0.key().replace('.', "_"),
        }
    }

    /// Its axis label.
    fn label(self, swept: &[(Param, &[f64])]) -> String {
        match self {
            Dim::Lat => "latitude φ (°)".into(),
            Dim::Az => "initial azimuth A (°)".into(),
            Dim::Swept(k) => swept[k].0.label().into(),
        }
    }

    /// Its name, for a sentence.
    fn name(self, swept: &[(Param, &[f64])]) -> String {
        match self {
            Dim::Lat => "latitude".into(),
            Dim::Az => "azimuth".into(),
            Dim::Swept(k) => swept[k].0.key().into(),
        }
    }

    /// `φ = 30°`, `A = 80°`, `scale factor k = 1.2`, `noise σ per reading = 0.01 °/h`.
    fn value_label(self, swept: &[(Param, &[f64])], v: f64) -> String {
        match self {
            Dim::Lat => format!("φ = {}°", tick_label(v)),
            Dim::Az => format!("A = {}°", tick_label(v)),
            Dim::Swept(k) => param_value(swept[k].0.label(), v),
        }
    }
}

/// A parameter's label `name (unit)` with a value: `name = v unit`.
fn param_value(label: &str, v: f64) -> String {
    let v = tick_label(v);
    match label.strip_suffix(')').and_then(|l| l.rsplit_once(" (")) {
        Some((name, "°")) => format!("{name} = {v}°"),
        Some((name, unit)) => format!("{name} = {v} {unit}"),
        None => format!("{label} = {v}"),
    }
}

/// A value in a file name: its shortest decimal form (`-10`, `0.02`), zero
/// without a sign.
fn file_value(v: f64) -> String {
    format!("{}", v + 0.0)
}

/// The sweep's plots: for each estimator and each swept parameter, σ
/// against the parameter (with nothing swept, against latitude). One
/// further dimension of the study — latitude, else azimuth, else another
/// swept parameter, the first with 2 to 10 values — gives the curves, in
/// colours each unlike its neighbours; every other dimension with more than
/// one value slices the plot into one file per combination of its values,
/// named by them (`sweep_eq7_sensor_scale_factor__az_deg_80.svg`; a plot of
/// one slice is `sweep_eq7_sensor_scale_factor.svg`), so that every cell is
/// on a plot. A plot that would need more than [`MAX_SLICES`] files is
/// refused, with the reason. The legend is beside the plot, where it covers
/// no data.
pub fn sweep_plots(study: &Study, rows: &[Row]) -> Result<SweepPlots, ExportError> {
    let swept: Vec<(Param, &[f64])> = study.swept().collect();
    let values = |d: Dim| -> Vec<f64> {
        let mut v = match d {
            Dim::Lat => study.lat_deg().to_vec(),
            Dim::Az => study.az_deg().to_vec(),
            Dim::Swept(k) => swept[k].1.to_vec(),
        };
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let mut dims = vec![Dim::Lat, Dim::Az];
    dims.extend((0..swept.len()).map(Dim::Swept));
    let varying: Vec<Dim> = dims
        .iter()
        .copied()
        .filter(|&d| values(d).len() > 1)
        .collect();
    let xs: Vec<Dim> = if swept.is_empty() {
        vec![
            if values(Dim::Lat).len() == 1 && values(Dim::Az).len() > 1 {
                Dim::Az
            } else {
                Dim::Lat
            },
        ]
    } else {
        (0..swept.len()).map(Dim::Swept).collect()
    };
    // The location where it is one value, said in every title.
    let held: Vec<String> = [Dim::Lat, Dim::Az]
        .into_iter()
        .filter(|&d| values(d).len() == 1)
        .map(|d| d.value_label(&swept, values(d)[0]))
        .collect();
    let mut out = SweepPlots::default();
    for &id in study.estimators() {
        let quantity = id.quantity();
        let y_label = format!("σ of the {quantity} error (°)");
        for &x in &xs {
            let others: Vec<Dim> = varying.iter().copied().filter(|&d| d != x).collect();
            let by = others
                .iter()
                .copied()
                .find(|&d| values(d).len() <= MAX_DISTINCT);
            let slices: Vec<Dim> = others.into_iter().filter(|&d| Some(d) != by).collect();
            let n_slices: usize = slices.iter().map(|&d| values(d).len()).product();
            let x_label = x.label(&swept);
            if n_slices > MAX_SLICES {
                out.refused.push(format!(
                    "no plot of {id} against {x_label}: one file per {} would be {n_slices} files, more than {MAX_SLICES}; sweep.csv has every cell",
                    slices
                        .iter()
                        .map(|&d| d.name(&swept))
                        .collect::<Vec<_>>()
                        .join(" × ")
                ));
                continue;
            }
            for s in 0..n_slices {
                // Mixed radix over the slicing dimensions, the first slowest.
                let mut rest = s;
                let mut at: Vec<(Dim, f64)> = Vec::new();
                for &d in slices.iter().rev() {
                    let v = values(d);
                    at.push((d, v[rest % v.len()]));
                    rest /= v.len();
                }
                at.reverse();
                let mine: Vec<&Row> = rows
                    .iter()
                    .filter(|r| r.estimator == id && at.iter().all(|&(d, v)| d.of(r) == v))
                    .collect();
                let keys = by.map_or(vec![f64::NAN], values);
                let cs: Vec<Curve> = keys
                    .iter()
                    .map(|&kv| {
                        let mut pts: Vec<&&Row> = mine
                            .iter()
                            .filter(|r| by.is_none_or(|d| d.of(r) == kv))
                            .collect();
                        pts.sort_by(|a, b| x.of(a).total_cmp(&x.of(b)));
                        Curve {
                            label: by.map_or(String::new(), |d| d.value_label(&swept, kv)),
                            mc: pts
                                .iter()
                                .filter_map(|r| {
                                    Some((
                                        x.of(r),
                                        r.mc_std_deg?,
                                        r.mc_std_lo_deg?,
                                        r.mc_std_hi_deg?,
                                    ))
                                })
                                .collect(),
                            first_order: pts
                                .iter()
                                .filter_map(|r| Some((x.of(r), r.first_order_std_deg?)))
                                .collect(),
                            published: pts
                                .iter()
                                .filter_map(|r| Some((x.of(r), r.published_std_deg?)))
                                .collect(),
                        }
                    })
                    .collect();
                let what: Vec<String> = at
                    .iter()
                    .map(|&(d, v)| d.value_label(&swept, v))
                    .chain(held.iter().cloned())
                    .collect();
                let title = if what.is_empty() {
                    format!("{id}: σ of the {quantity} error against {x_label}")
                } else {
                    format!(
                        "{id}: σ of the {quantity} error against {x_label}; {}",
                        what.join(", ")
                    )
                };
                let svg = curves(
                    &Layout {
                        title: &title,
                        x_label: &x_label,
                        y_label: &y_label,
                        published_label: published_eq(id),
                        marker_every: 1,
                        legend: Legend::Right,
                        palette: Palette::Distinct,
                        log_panel: false,
                    },
                    &cs,
                )?;
                let slice: String = at
                    .iter()
                    .map(|&(d, v)| format!("__{}_{}", d.key(&swept), file_value(v)))
                    .collect();
                out.files.push((
                    format!("sweep_{}_{}{slice}.svg", id.name(), x.key(&swept)),
                    svg,
                ));
            }
        }
    }
    Ok(out)
}

/// The legend label of an estimator's published curve.
fn published_eq(id: EstimatorId) -> &'static str {
    match id {
        EstimatorId::Eq7 => "published (10)",
        EstimatorId::Eq9 => "published (12)",
        _ => "published",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_in_labels_and_names() {
        assert_eq!(param_value("scale factor k", 1.2), "scale factor k = 1.2");
        assert_eq!(
            param_value("noise σ per reading (°/h)", 0.01),
            "noise σ per reading = 0.01 °/h"
        );
        assert_eq!(param_value("tilt (°)", 0.5), "tilt = 0.5°");
        assert_eq!(file_value(-0.0), "0");
        assert_eq!(file_value(-10.0), "-10");
        assert_eq!(file_value(0.02), "0.02");
    }
}
