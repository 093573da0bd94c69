//! Allan deviations: a simulated record's and a user's.

use super::Point;
use super::curves::Palette;
use super::loglog::{LogGuide, LogLine, LogMarks, LogPlot, loglog};
use crate::io::ExportError;

/// The Allan deviation of a static sample-level record: measured, the
/// configured process, and the fitted coefficients.
pub fn allan(r: &crate::studies::samples::SamplesReport) -> Result<String, ExportError> {
    let pts = |f: &dyn Fn(&crate::studies::samples::AllanRow) -> Option<f64>| -> Vec<Point> {
        r.curve
            .iter()
            .filter_map(|q| Some((q.tau_s, f(q)?)))
            .collect()
    };
    let title = format!(
        "Allan deviation of {:.0} h sampled at {} Hz",
        r.samples as f64 / r.rate_hz / 3600.0,
        r.rate_hz
    );
    loglog(&LogPlot {
        title: &title,
        x_label: "averaging time τ (s)",
        y_label: "Allan deviation (°/h)",
        lines: vec![
            LogLine {
                label: "configured process".into(),
                colour: (0, 3),
                dashed: false,
                points: pts(&|q| Some(q.model_adev_deg_h)),
            },
            LogLine {
                label: "fitted coefficients".into(),
                colour: (2, 3),
                dashed: true,
                points: pts(&|q| q.fit_adev_deg_h),
            },
        ],
        marks: vec![LogMarks {
            colour: (1, 3),
            // Interval: the χ² 95 % band for ≈ N/m degrees of freedom (overlapping estimate).
            points: r
                .curve
                .iter()
                .map(|q| {
                    let dof = (q.terms as f64 * r.curve[0].tau_s / q.tau_s).max(1.0);
                    let k = 1.96 / (2.0 * dof).sqrt();
                    (
                        q.tau_s,
                        q.adev_deg_h,
                        q.adev_deg_h * (1.0 - k).max(0.05),
                        q.adev_deg_h * (1.0 + k),
                    )
                })
                .collect(),
        }],
        hlines: Vec::new(),
        markers: Vec::new(),
        mark_label: "simulated record, 95 % interval",
        guides: Vec::new(),
        notes: Vec::new(),
        palette: Palette::Ordered,
        legend_beside: false,
    })
}

/// A user's record's Allan deviation (`allan.svg`): the measured curve
/// with its 95 % intervals, the fitted model, slope guides (−1, −½, 0, +½,
/// +1) through the curve's middle, each determined coefficient's own term
/// as a line with its value where IEEE Std 952 reads it (`Q` at τ = √3 s,
/// `N` at 1 s, `K` at 3 s, `R` at √2 s, `B` on its floor 0.664·B, a
/// Gauss–Markov term at its peak), and an undetermined one's upper bound
/// as a grey line marked `≤`.
pub fn record_allan(
    r: &crate::studies::allan::AllanReport,
    unit: &str,
    scale: f64,
    title: &str,
) -> Result<String, ExportError> {
    use crate::num::allan::Noise;
    use crate::studies::allan::{RecordKind, ieee_unit};
    let y_label = format!("Allan deviation ({unit})");
    let mut lines = Vec::new();
    let mut guides = Vec::new();
    let mut notes = Vec::new();
    let taus: Vec<f64> = r.curve.iter().map(|q| q.tau_s).collect();
    let (t0, t1) = (
        taus.first().copied().unwrap_or(1.0),
        taus.last().copied().unwrap_or(10.0),
    );
    let span: Vec<f64> = (0..=40)
        .map(|k| t0 * libm::pow(t1 / t0, f64::from(k) / 40.0))
        .collect();
    if let Some(mid) = r.curve.get(r.curve.len() / 2) {
        for (slope, label) in [
            (-1.0, "−1"),
            (-0.5, "−½"),
            (0.0, "0"),
            (0.5, "+½"),
            (1.0, "+1"),
        ] {
            let y = |t: f64| mid.adev * scale * libm::pow(t / mid.tau_s, slope);
            let pts = [mid.tau_s / 10.0, mid.tau_s, mid.tau_s * 10.0]
                .map(|t| (t, y(t)))
                .to_vec();
            guides.push(LogGuide {
                points: pts,
                colour: None,
                label: format!("slope {label}"),
            });
        }
    }
    if let Some(f) = &r.fit {
        lines.push(LogLine {
            label: "fitted model".into(),
            colour: (2, 3),
            dashed: true,
            points: r
                .curve
                .iter()
                .filter_map(|q| q.fit_adev.map(|a| (q.tau_s, a * scale)))
                .collect(),
        });
        let tc = f.gm_correlation_time_s.unwrap_or(1.0);
        for (i, c) in f.coefficients.iter().enumerate() {
            let shown = if c.determined {
                Some(c.value)
            } else {
                c.upper_bound
            };
            let Some(v) = shown.filter(|v| *v > 0.0) else {
                continue;
            };
            let term = |t: f64| v * (c.noise.basis(t, tc)).sqrt() * scale;
            let (u, k) = match r.kind {
                RecordKind::RateRadS => ieee_unit(c.noise),
                RecordKind::Raw => ("", 1.0),
            };
            let value = format!(
                "{} {} {:.3} {u}",
                c.noise.symbol(),
                if c.determined { "=" } else { "≤" },
                v * k
            );
            guides.push(LogGuide {
                points: span.iter().map(|&t| (t, term(t))).collect(),
                colour: c.determined.then_some((i, f.coefficients.len())),
                label: if c.determined {
                    String::new()
                } else {
                    value.clone()
                },
            });
            if c.determined {
                // IEEE Std 952 reads each coefficient off its line at one τ;
                // the label sits there if the term rules there, else in the
                // middle of the τ where it rules.
                let read = match c.noise {
                    Noise::Quantization => 3f64.sqrt(),
                    Noise::AngleRandomWalk => 1.0,
                    Noise::RateRandomWalk => 3.0,
                    Noise::RateRamp => 2f64.sqrt(),
                    Noise::BiasInstability | Noise::GaussMarkov => f64::NAN,
                };
                let ruled: Vec<f64> = r
                    .curve
                    .iter()
                    .filter(|q| q.noise == c.noise)
                    .map(|q| q.tau_s)
                    .collect();
                let (a, b) = (
                    ruled.first().copied().unwrap_or(t0),
                    ruled.last().copied().unwrap_or(t1),
                );
                let at = if read >= a && read <= b {
                    read
                } else {
                    libm::sqrt(a * b)
                };
                notes.push((at, term(at), value));
            }
        }
    }
    loglog(&LogPlot {
        title,
        x_label: "averaging time τ (s)",
        y_label: &y_label,
        lines,
        marks: vec![LogMarks {
            colour: (1, 3),
            points: r
                .curve
                .iter()
                .map(|q| {
                    (
                        q.tau_s,
                        q.adev * scale,
                        q.adev_lo * scale,
                        q.adev_hi * scale,
                    )
                })
                .collect(),
        }],
        hlines: Vec::new(),
        markers: Vec::new(),
        mark_label: "measured, 95 % interval",
        guides,
        notes,
        palette: Palette::Ordered,
        legend_beside: false,
    })
}
