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
    /// A recorded time line's start of each window, s (in scan order).
    #[serde(skip_serializing_if = "Option::is_none")]
    starts_s: Option<Vec<f64>>,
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
            starts_s: None,
        })
    }

    /// A recorded time line: window `i` (scan position `i`) from
    /// `starts_s[i]` for `dwell_s[i]`, in time order and not overlapping.
    /// Its transition is the mean gap between windows.
    pub fn recorded(starts_s: Vec<f64>, dwell_s: Vec<f64>) -> Result<Self, ModelError> {
        let n = dwell_s.len();
        if starts_s.len() != n || n == 0 {
            return Err(ModelError::Scan(format!(
                "{} window starts for {n} dwells",
                starts_s.len()
            )));
        }
        for i in 1..n {
            if starts_s[i].is_nan() || starts_s[i] < starts_s[i - 1] + dwell_s[i - 1] {
                return Err(ModelError::Scan(format!(
                    "window {} starts at {} s, before window {} ends",
                    i + 1,
                    starts_s[i],
                    i
                )));
            }
        }
        let span = starts_s[n - 1] + dwell_s[n - 1] - starts_s[0];
        let gaps = span - dwell_s.iter().sum::<f64>();
        let mut s = Self::new(
            dwell_s,
            if n > 1 {
                (gaps / (n - 1) as f64).max(0.0)
            } else {
                0.0
            },
            (0..n).collect(),
        )?;
        let t0 = starts_s[0];
        s.starts_s = Some(starts_s.iter().map(|t| t - t0).collect());
        Ok(s)
    }

    /// The same dwell at each of `n` positions, visited in scan order.
    pub fn uniform(n: usize, dwell_s: f64, transition_s: f64) -> Result<Self, ModelError> {
        Self::new(vec![dwell_s; n], transition_s, (0..n).collect())
    }

    /// Measurement window of each scan position, indexed like the scan.
    pub fn windows(&self) -> Vec<Window> {
        if let Some(starts) = &self.starts_s {
            return starts
                .iter()
                .zip(&self.dwell_s)
                .map(|(&start_s, &dwell_s)| Window { start_s, dwell_s })
                .collect();
        }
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
        if let Some(starts) = &self.starts_s {
            let last = starts.len() - 1;
            return starts[last] + self.dwell_s[last];
        }
        self.dwell_s.iter().sum::<f64>()
            + self.transition_s * self.order.len().saturating_sub(1) as f64
    }
}
