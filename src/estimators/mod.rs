//! Every estimator of the paper, and the generalised least-squares estimator.
//!
//! [`closed_form`] has the paper's equations as pure functions; [`lsq`] the
//! least-squares solution over any scan. [`Estimator`] binds one of them to
//! an instrument (which reading is which position) and a calibration, so
//! that callers evaluate any estimator the same way, on `f64` readings or on
//! dual numbers.

pub mod closed_form;
pub mod lsq;

use std::fmt;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::model::earth::{Latitude, wrap_pi};
use crate::model::instrument::Instrument;
use crate::model::scan::PaperPosition;
use crate::model::sensor::Calibration;
pub use crate::num::dual::Scalar;
use closed_form::*;
use lsq::{LinearLsq, MultiLsq};

/// Why an estimator has no value for given readings.
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Undefined {
    /// A ratio whose numerator and denominator are both zero (or a zero denominator).
    #[error("zero denominator")]
    ZeroDenominator,
    /// An `arccos`/`arcsin` argument outside [−1, 1].
    #[error("argument outside [-1, 1]")]
    OutOfDomain,
    /// A direction set that does not determine the unknowns.
    #[error("degenerate direction set")]
    Degenerate,
    /// Azimuth at a geographic pole, where it has no meaning.
    #[error("azimuth is undefined at a pole")]
    Pole,
    /// Defined, but with no first derivative here.
    #[error("not differentiable here")]
    Singular,
}

/// What an estimator estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// True azimuth `A` of the initial axis direction.
    Azimuth,
    /// Latitude `φ`.
    Latitude,
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quantity::Azimuth => "azimuth",
            Quantity::Latitude => "latitude",
        })
    }
}

/// The estimators, by the paper's equation numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EstimatorId {
    /// (2): azimuth from U1 and the calibration.
    Eq2,
    /// (4): latitude from U5 and the calibration.
    Eq4,
    /// (5): azimuth from U1..U4.
    Eq5,
    /// (7): azimuth from U1, U3, U4.
    Eq7,
    /// (7) with a literal one-argument `arctg`.
    Eq7Arctg,
    /// (8) with the supplied (believed) azimuth.
    Eq8,
    /// (8) with `A` from (7) on the same readings.
    Eq8Eq7,
    /// (8) with `A` from the literal-`arctg` (7).
    Eq8Arctg,
    /// (9): latitude from U1, U3, U4, U5.
    Eq9,
    /// Six-position latitude from U1..U6.
    SixLat,
    /// Least-squares azimuth over the whole scan.
    LsqAz,
    /// Least-squares latitude over the whole scan.
    LsqLat,
}

impl EstimatorId {
    /// All estimators, in report order.
    pub const ALL: [EstimatorId; 12] = [
        Self::Eq2,
        Self::Eq4,
        Self::Eq5,
        Self::Eq7,
        Self::Eq7Arctg,
        Self::Eq8,
        Self::Eq8Eq7,
        Self::Eq8Arctg,
        Self::Eq9,
        Self::SixLat,
        Self::LsqAz,
        Self::LsqLat,
    ];

    /// The name used in configurations and outputs, e.g. `eq7`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Eq2 => "eq2",
            Self::Eq4 => "eq4",
            Self::Eq5 => "eq5",
            Self::Eq7 => "eq7",
            Self::Eq7Arctg => "eq7_arctg",
            Self::Eq8 => "eq8",
            Self::Eq8Eq7 => "eq8_eq7",
            Self::Eq8Arctg => "eq8_arctg",
            Self::Eq9 => "eq9",
            Self::SixLat => "six_lat",
            Self::LsqAz => "lsq_az",
            Self::LsqLat => "lsq_lat",
        }
    }

    /// The estimator with this name.
    ///
    /// ```
    /// use gyrolat::estimators::EstimatorId;
    /// assert_eq!(EstimatorId::from_name("eq9"), Some(EstimatorId::Eq9));
    /// assert_eq!(EstimatorId::from_name("eq10"), None);
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// A one-line description.
    pub fn description(self) -> &'static str {
        match self {
            Self::Eq2 => "azimuth arccos((U1-U0)/(kU cos phi)), calibrated U0, k, phi",
            Self::Eq4 => "latitude arcsin((U5-U0)/(kU)), calibrated U0, k",
            Self::Eq5 => "azimuth atan2(U4-U2, U1-U3)",
            Self::Eq7 => "azimuth atan2(2U4-U1-U3, U1-U3)",
            Self::Eq7Arctg => "azimuth arctg((2U4-U1-U3)/(U1-U3)), literal",
            Self::Eq8 => "latitude from U1, U3, U5 and the supplied azimuth",
            Self::Eq8Eq7 => "latitude (8) with A from (7)",
            Self::Eq8Arctg => "latitude (8) with A from the literal arctg (7)",
            Self::Eq9 => "latitude atan2(2U5-U1-U3, sqrt((2U4-U1-U3)^2+(U1-U3)^2))",
            Self::SixLat => "latitude atan2(U5-U6, sqrt((U4-U2)^2+(U1-U3)^2))",
            Self::LsqAz => "azimuth by least squares over the scan",
            Self::LsqLat => "latitude by least squares over the scan",
        }
    }

    /// What it estimates.
    pub fn quantity(self) -> Quantity {
        match self {
            Self::Eq2 | Self::Eq5 | Self::Eq7 | Self::Eq7Arctg | Self::LsqAz => Quantity::Azimuth,
            _ => Quantity::Latitude,
        }
    }

    /// The paper positions whose readings it needs (none for least squares).
    pub fn positions(self) -> &'static [PaperPosition] {
        use PaperPosition::*;
        match self {
            Self::Eq2 => &[P1],
            Self::Eq4 => &[P5],
            Self::Eq5 => &[P1, P2, P3, P4],
            Self::Eq7 | Self::Eq7Arctg => &[P1, P3, P4],
            Self::Eq8 => &[P1, P3, P5],
            Self::Eq8Eq7 | Self::Eq8Arctg | Self::Eq9 => &[P1, P3, P4, P5],
            Self::SixLat => &[P1, P2, P3, P4, P5, P6],
            Self::LsqAz | Self::LsqLat => &[],
        }
    }

    /// True for the estimators that the paper shows invariant to `U0` and `k`
    /// (and, for the latitude ones, to `A`).
    pub fn is_invariant(self) -> bool {
        matches!(
            self,
            Self::Eq5
                | Self::Eq7
                | Self::Eq8Eq7
                | Self::Eq9
                | Self::SixLat
                | Self::LsqAz
                | Self::LsqLat
        )
    }
}

impl fmt::Display for EstimatorId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why an estimator cannot be set up for an instrument.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SetupError {
    /// The scan lacks a position the estimator reads.
    #[error("estimator {estimator} needs position {position}, which the scan does not visit")]
    MissingPosition {
        /// The estimator.
        estimator: EstimatorId,
        /// The paper position it needs.
        position: u8,
    },
    /// Least squares over directions that do not determine the unknowns.
    #[error(
        "estimator {0} needs at least four directions per sensor, not all on one plane, for the reference sensor"
    )]
    Degenerate(EstimatorId),
}

#[derive(Debug, Clone, PartialEq)]
enum Solver {
    Linear(LinearLsq),
    Multi(MultiLsq),
}

/// An estimator bound to an instrument and a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    id: EstimatorId,
    /// Reading index of each paper position it needs, in [`EstimatorId::positions`] order.
    inputs: [usize; 6],
    cal: Calibration,
    solver: Option<Arc<Solver>>,
}

impl Estimator {
    /// Binds `id` to `instrument`, with ordinary (equal-weight) least squares.
    pub fn new(
        id: EstimatorId,
        instrument: &Instrument,
        cal: Calibration,
    ) -> Result<Self, SetupError> {
        let w = vec![1.0; instrument.n_readings()];
        Self::weighted(id, instrument, cal, &w)
    }

    /// Binds `id` to `instrument`; least squares weighs reading `r` by `weights[r]`
    /// (use `1/σ_r²`).
    pub fn weighted(
        id: EstimatorId,
        instrument: &Instrument,
        cal: Calibration,
        weights: &[f64],
    ) -> Result<Self, SetupError> {
        let mut inputs = [0; 6];
        for (slot, &p) in inputs.iter_mut().zip(id.positions()) {
            *slot = instrument
                .paper_index(p)
                .ok_or(SetupError::MissingPosition {
                    estimator: id,
                    position: p.number(),
                })?;
        }
        let solver = match id {
            EstimatorId::LsqAz | EstimatorId::LsqLat => {
                Some(Arc::new(Self::solver(id, instrument, weights)?))
            }
            _ => None,
        };
        Ok(Self {
            id,
            inputs,
            cal,
            solver,
        })
    }

    fn solver(id: EstimatorId, ins: &Instrument, weights: &[f64]) -> Result<Solver, SetupError> {
        let dirs = ins.directions();
        let n = ins.sensors().len();
        let r = if n == 1 {
            LinearLsq::new(&dirs, weights).map(Solver::Linear)
        } else {
            let of: Vec<usize> = (0..dirs.len()).map(|r| ins.sensor_of(r)).collect();
            MultiLsq::new(&dirs, weights, &of, n).map(Solver::Multi)
        };
        r.map_err(|_| SetupError::Degenerate(id))
    }

    /// Which estimator.
    pub fn id(&self) -> EstimatorId {
        self.id
    }

    /// The calibration it uses.
    pub fn calibration(&self) -> &Calibration {
        &self.cal
    }

    /// Reading indices of the paper positions it reads, in [`EstimatorId::positions`] order.
    pub fn inputs(&self) -> &[usize] {
        &self.inputs[..self.id.positions().len()]
    }

    /// The estimate (radians) from readings `u` (rad/s, the instrument's layout).
    pub fn evaluate<D: Scalar>(&self, u: &[D]) -> Result<D, Undefined> {
        self.evaluate_believing(u, &Believed::of(&self.cal))
    }

    /// The estimate with the believed values `cal` in place of the
    /// calibration's (its polarity stays the calibration's).
    pub fn evaluate_believing<D: Scalar>(
        &self,
        u: &[D],
        cal: &Believed<D>,
    ) -> Result<D, Undefined> {
        let s = self.cal.polarity();
        let at = |i: usize| u[self.inputs[i]];
        match self.id {
            EstimatorId::Eq2 => eq2(at(0), cal),
            EstimatorId::Eq4 => eq4(at(0), cal),
            EstimatorId::Eq5 => eq5(at(0), at(1), at(2), at(3), s),
            EstimatorId::Eq7 => eq7(at(0), at(1), at(2), s),
            EstimatorId::Eq7Arctg => eq7_arctg(at(0), at(1), at(2)),
            EstimatorId::Eq8 => eq8(at(0), at(1), at(2), cal.az_rad),
            EstimatorId::Eq8Eq7 => eq8(at(0), at(1), at(3), eq7(at(0), at(1), at(2), s)?),
            EstimatorId::Eq8Arctg => eq8(at(0), at(1), at(3), eq7_arctg(at(0), at(1), at(2))?),
            EstimatorId::Eq9 => eq9(at(0), at(1), at(2), at(3), s),
            EstimatorId::SixLat => {
                six_position_latitude([at(0), at(1), at(2), at(3), at(4), at(5)], s)
            }
            EstimatorId::LsqAz | EstimatorId::LsqLat => {
                let w = match self.solver.as_deref() {
                    Some(Solver::Linear(l)) => {
                        let x = l.solve(u);
                        [x[1], x[2], x[3]]
                    }
                    Some(Solver::Multi(m)) => m.solve(u)?,
                    None => return Err(Undefined::Degenerate),
                };
                if self.id == EstimatorId::LsqAz {
                    lsq::azimuth(w, s)
                } else {
                    lsq::latitude(w, s)
                }
            }
        }
    }

    /// The true value it estimates, radians; `None` where it has none
    /// (azimuth at a pole).
    pub fn truth(&self, lat: Latitude, az_deg: f64) -> Option<f64> {
        match self.id.quantity() {
            Quantity::Azimuth if lat.is_pole() => None,
            Quantity::Azimuth => Some(az_deg.to_radians()),
            Quantity::Latitude => Some(lat.rad()),
        }
    }

    /// Estimation error `estimate − truth`, radians; azimuth errors wrapped to (−π, π].
    pub fn error<D: Scalar>(&self, estimate: D, truth: f64) -> D {
        let e = estimate - truth;
        match self.id.quantity() {
            Quantity::Azimuth => e + (wrap_pi(e.re()) - e.re()),
            Quantity::Latitude => e,
        }
    }

    /// Error of the estimate from readings `u` against the truth at `(lat, az_deg)`.
    pub fn error_at<D: Scalar>(&self, u: &[D], lat: Latitude, az_deg: f64) -> Result<D, Undefined> {
        let truth = self.truth(lat, az_deg).ok_or(Undefined::Pole)?;
        Ok(self.error(self.evaluate(u)?, truth))
    }
}
