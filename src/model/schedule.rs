//! The time line of a scan: the order its positions are visited in, the
//! dwell at each and the transition between consecutive ones.

use serde::Serialize;

use crate::model::earth::ModelError;
use crate::model::imperfections::process::Window;

/// The time line of a scan: the order positions are visited in, the dwell
/// at each and the transition between consecutive ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Schedule {
    dwell_s: Vec<f64>,
    transition_s: f64,
    order: Vec<usize>,
}

impl Schedule {
    /// Dwell `dwell_s[i]` at scan position `i`, positions visited in `order`
    /// (a permutation of `0..n`), `transition_s` between consecutive ones.
    pub fn new(
        dwell_s: Vec<f64>,
        transition_s: f64,
        order: Vec<usize>,
    ) -> Result<Self, ModelError> {
        let n = dwell_s.len();
        if let Some(&d) = dwell_s.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
            return Err(ModelError::Scan(format!(
                "dwell {d} s must be finite and > 0"
            )));
        }
        if !(transition_s.is_finite() && transition_s >= 0.0) {
            return Err(ModelError::Scan(format!(
                "transition {transition_s} s must be finite and >= 0"
            )));
        }
        let mut seen = vec![false; n];
        for &i in &order {
            if i >= n || std::mem::replace(&mut seen[i], true) {
                return Err(ModelError::Scan(format!(
                    "order must list each of the {n} positions once"
                )));
            }
        }
        if order.len() != n {
            return Err(ModelError::Scan(format!(
                "order must list each of the {n} positions once"
            )));
        }
        Ok(Self {
            dwell_s,
            transition_s,
            order,
        })
    }

    /// The same dwell at each of `n` positions, visited in scan order.
    pub fn uniform(n: usize, dwell_s: f64, transition_s: f64) -> Result<Self, ModelError> {
        Self::new(vec![dwell_s; n], transition_s, (0..n).collect())
    }

    /// Measurement window of each scan position, indexed like the scan.
    pub fn windows(&self) -> Vec<Window> {
        let mut w = vec![
            Window {
                start_s: 0.0,
                dwell_s: 0.0
            };
            self.dwell_s.len()
        ];
        let mut t = 0.0;
        for &i in &self.order {
            w[i] = Window {
                start_s: t,
                dwell_s: self.dwell_s[i],
            };
            t += self.dwell_s[i] + self.transition_s;
        }
        w
    }

    /// The dwell at each position, s.
    pub fn dwell_s(&self) -> &[f64] {
        &self.dwell_s
    }

    /// The transition time, s.
    pub fn transition_s(&self) -> f64 {
        self.transition_s
    }

    /// The visiting order (scan indices).
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// From the start of the first dwell to the end of the last, s.
    pub fn duration_s(&self) -> f64 {
        self.dwell_s.iter().sum::<f64>()
            + self.transition_s * self.order.len().saturating_sub(1) as f64
    }
}
