//! The files of an Allan analysis ([`crate::studies::allan`]), as bytes or
//! values: `allan.csv`, `allan.json` and the sensor file, for the command
//! line's `allan` and the Python module's `gyrolat.allan` alike.

use crate::io::{ExportError, num};
use crate::model::imperfections::Term;
use crate::studies::allan::{
    AllanReport, LEVEL, RecordKind, Units, adev_unit, ieee_unit, name, sensor_value,
};

/// `allan.csv`: one row per τ, the Allan deviation with its interval and
/// the fitted model's, in °/h for a rate record (columns `…_deg_h`) and
/// in the record's units otherwise (`…_record`). An empty field is an
/// undefined value.
pub fn csv(r: &AllanReport) -> Result<Vec<u8>, ExportError> {
    let (_, suffix, scale) = adev_unit(r.kind);
    let mut w = ::csv::Writer::from_writer(Vec::new());
    w.write_record([
        "tau_s".to_string(),
        "terms".into(),
        "edf".into(),
        "noise".into(),
        "in_fit".into(),
        format!("adev_{suffix}"),
        format!("adev_lo_{suffix}"),
        format!("adev_hi_{suffix}"),
        format!("fit_adev_{suffix}"),
    ])?;
    for q in &r.curve {
        w.write_record([
            num(Some(q.tau_s)),
            q.terms.to_string(),
            num(Some(q.edf)),
            q.noise.symbol().to_string(),
            q.in_fit.to_string(),
            num(Some(q.adev * scale)),
            num(Some(q.adev_lo * scale).filter(|x| x.is_finite())),
            num(Some(q.adev_hi * scale).filter(|x| x.is_finite())),
            num(q.fit_adev.map(|f| f * scale)),
        ])?;
    }
    w.into_inner()
        .map_err(|e| ExportError::Csv(e.into_error().into()))
}

/// `allan.json`: the record (`input`, shown on one line; its rate, units,
/// whether increments, its `gaps`), the methods, each fitted coefficient in
/// its IEEE unit with its 1σ, whether the record determines it and its
/// upper bound if not, the sensor terms the simulator takes, and the
/// warnings.
pub fn json(
    r: &AllanReport,
    input: &str,
    rate_hz: f64,
    units: Units,
    increments: bool,
    gaps: usize,
) -> serde_json::Value {
    let (unit, _, _) = adev_unit(r.kind);
    let rate_record = r.kind == RecordKind::RateRadS;
    let coefficients: Vec<serde_json::Value> = r
        .fit
        .iter()
        .flat_map(|f| f.coefficients.iter())
        .map(|c| {
            let (u, k) = if rate_record {
                ieee_unit(c.noise)
            } else {
                ("record units", 1.0)
            };
            serde_json::json!({
                "symbol": c.noise.symbol(),
                "name": name(c.noise),
                "unit": u,
                "value": c.value * k,
                "std": c.std.map(|s| s * k),
                "determined": c.determined,
                "dominates": c.dominates,
                "upper_bound": c.upper_bound.map(|b| b * k),
                "slope": c.noise.slope(),
            })
        })
        .collect();
    let simulator: serde_json::Map<String, serde_json::Value> = r
        .sensor_terms()
        .iter()
        .map(|&(t, v)| (t.key().to_string(), serde_json::json!(v)))
        .collect();
    serde_json::json!({
        "input": input,
        "rate_hz": rate_hz,
        "units": units,
        "increments": increments,
        "samples": r.samples,
        "gaps": gaps,
        "adev_unit": unit,
        "confidence": LEVEL,
        "interval_method": "chi-square with the equivalent degrees of freedom of the noise ruling each tau (NIST SP 1065, Table 5)",
        "fit_method": "IEEE Std 952 model Q, N, B, K, R (and a Gauss-Markov term with --gauss-markov), least squares on relative residuals weighted by 1/(2/edf + model_error^2), non-negative",
        "uncertainty_method": r.fit.as_ref().map(|f| if f.uncertainty == "bootstrap" {
            format!("parametric bootstrap: {} records simulated from the fit, 1 sigma", f.bootstrap)
        } else {
            "the weighted least squares' covariance, taking the overlapping estimates as independent (optimistic): 1 sigma".to_string()
        }),
        "tau_range_s": r.fit.as_ref().map(|f| [f.tau_range_s.0, f.tau_range_s.1]),
        "model_error": r.fit.as_ref().map(|f| f.model_error),
        "coefficients": coefficients,
        "gm_correlation_time_s": r.fit.as_ref().and_then(|f| f.gm_correlation_time_s),
        "simulator": simulator,
        "warnings": r.warnings,
    })
}

/// The sensor file of a rate record's fit (`None` for a record in its own
/// units, or without a fit): the terms the record determines as a
/// `[sensor]` table, and as comments where they come from (`input`, shown
/// on one line), each undetermined term's bound and the warnings.
pub fn sensor_toml(r: &AllanReport, input: &str, rate_hz: f64) -> Option<String> {
    let f = r.fit.as_ref().filter(|_| r.kind == RecordKind::RateRadS)?;
    let terms = r.sensor_terms();
    let mut comments = vec![
        format!(
            "gyrolat allan: the noise terms {input} determines ({} samples at {rate_hz} Hz, τ = {} s to {} s)",
            r.samples, f.tau_range_s.0, f.tau_range_s.1
        ),
        "use it as [sensor] file = \"sensor.toml\" in a study, or --sensor sensor.toml".into(),
    ];
    if terms.iter().any(|t| t.0 == Term::Flicker) {
        comments.push(
            "flicker_deg_h is IEEE's B (floor 0.664 B), simulated as Gauss-Markov terms over ten times its τ range each way"
                .into(),
        );
    }
    for c in f.coefficients.iter().filter(|c| !c.determined) {
        if let Some(b) = c.upper_bound {
            let (t, v) = sensor_value(c.noise, b);
            comments.push(format!(
                "not determined by the record, left out: {} <= {v:.3e} ({}: its term alone stays under the curve's 95 % upper limit)",
                t.field(),
                name(c.noise)
            ));
        }
    }
    comments.extend(
        r.warnings
            .iter()
            .filter(|w| !w.contains("is not determined by this record"))
            .map(|w| format!("warning: {w}")),
    );
    Some(crate::io::study_file::sensor_toml(
        &terms,
        Some(rate_hz),
        &comments,
    ))
}
