//! Every estimator of the paper, the two-position azimuth, and ordinary and
//! generalised least squares over any scan.
//!
//! [`closed_form`] has the paper's equations as pure functions; [`lsq`] the
//! least-squares solution over any scan (ordinary for `lsq_*`, weighted by
//! the readings' full covariance for `gls_*`, [`Estimator::with_covariance`]). [`Estimator`] binds one of them to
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
use nalgebra::DMatrix;

use crate::model::covariance::Covariance;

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

/// How the fast kernel ([`crate::engine::fast`]) computes an estimator: an
/// `atan2` of linear combinations of the paper's positions, least squares'
/// fixed map of the readings then an `atan2`, or not at all (the per-trial
/// path alone). A column of the `estimators!` table, so that every
/// estimator says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KernelForm {
    /// (5): `atan2(s(U4 − U2), s(U1 − U3))`.
    Eq5,
    /// (7): `atan2(s(2U4 − U1 − U3), s(U1 − U3))`.
    Eq7,
    /// (9), and (8) with (7), which is the same function of the readings:
    /// `atan2(s(2U5 − U1 − U3), √((2U4 − U1 − U3)² + (U1 − U3)²))`.
    Eq9,
    /// Six-position latitude: `atan2(s(U5 − U6), √((U4 − U2)² + (U1 − U3)²))`.
    SixLat,
    /// `atan2` of least squares' `w`, a fixed linear map of the readings
    /// ([`Estimator::rate_map`]; where the bound estimator has none, e.g.
    /// over several sensors, the per-trial path).
    RateMap,
    /// The per-trial path only (`arccos`/`arcsin` of calibrated readings,
    /// a literal `arctg`, a believed azimuth).
    PerTrial,
}

/// Declares [`EstimatorId`] and all its metadata from one row per
/// estimator, so that a new estimator is one row (and one arm of
/// [`Estimator::evaluate_believing`], which the compiler asks for) and no
/// accessor can fall back to a default for it — the fast kernel's form
/// included.
macro_rules! estimators {
    ($(
        $(#[doc = $doc:literal])+
        $id:ident {
            name: $name:literal,
            quantity: $quantity:ident,
            positions: [$($position:ident),*],
            invariant: $invariant:literal,
            kernel: $kernel:ident,
            description: $description:literal $(,)?
        }
    )+) => {
        /// The estimators, by the paper's equation numbers.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        pub enum EstimatorId {
            $(
                $(#[doc = $doc])+
                #[serde(rename = $name)]
                $id,
            )+
        }

        impl EstimatorId {
            /// All estimators, in report order.
            pub const ALL: [EstimatorId; [$(stringify!($id)),+].len()] = [$(Self::$id),+];

            /// The name used in configurations and outputs, e.g. `eq7`.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$id => $name,)+
                }
            }

            /// A one-line description.
            pub fn description(self) -> &'static str {
                match self {
                    $(Self::$id => $description,)+
                }
            }

            /// What it estimates.
            pub fn quantity(self) -> Quantity {
                match self {
                    $(Self::$id => Quantity::$quantity,)+
                }
            }

            /// The paper positions whose readings it needs (none for least squares).
            pub fn positions(self) -> &'static [PaperPosition] {
                match self {
                    $(Self::$id => &[$(PaperPosition::$position),*],)+
                }
            }

            /// True for the estimators that the paper shows invariant to `U0`
            /// and `k` (and, for the latitude ones, to `A`).
            pub fn is_invariant(self) -> bool {
                match self {
                    $(Self::$id => $invariant,)+
                }
            }

            /// How the fast kernel ([`crate::engine::fast`]) computes it.
            pub fn kernel_form(self) -> KernelForm {
                match self {
                    $(Self::$id => KernelForm::$kernel,)+
                }
            }
        }
    };
}

estimators! {
    /// (2): azimuth from U1 and the calibration.
    Eq2 {
        name: "eq2",
        quantity: Azimuth,
        positions: [P1],
        invariant: false,
        kernel: PerTrial,
        description: "azimuth arccos((U1-U0)/(kU cos phi)), calibrated U0, k, phi",
    }
    /// (4): latitude from U5 and the calibration.
    Eq4 {
        name: "eq4",
        quantity: Latitude,
        positions: [P5],
        invariant: false,
        kernel: PerTrial,
        description: "latitude arcsin((U5-U0)/(kU)), calibrated U0, k",
    }
    /// (5): azimuth from U1..U4.
    Eq5 {
        name: "eq5",
        quantity: Azimuth,
        positions: [P1, P2, P3, P4],
        invariant: true,
        kernel: Eq5,
        description: "azimuth atan2(U4-U2, U1-U3)",
    }
    /// (7): azimuth from U1, U3, U4.
    Eq7 {
        name: "eq7",
        quantity: Azimuth,
        positions: [P1, P3, P4],
        invariant: true,
        kernel: Eq7,
        description: "azimuth atan2(2U4-U1-U3, U1-U3)",
    }
    /// (7) with a literal one-argument `arctg`.
    Eq7Arctg {
        name: "eq7_arctg",
        quantity: Azimuth,
        positions: [P1, P3, P4],
        invariant: false,
        kernel: PerTrial,
        description: "azimuth arctg((2U4-U1-U3)/(U1-U3)), literal",
    }
    /// (8) with the supplied (believed) azimuth.
    Eq8 {
        name: "eq8",
        quantity: Latitude,
        positions: [P1, P3, P5],
        invariant: false,
        kernel: PerTrial,
        description: "latitude from U1, U3, U5 and the supplied azimuth",
    }
    /// (8) with `A` from (7) on the same readings.
    Eq8Eq7 {
        name: "eq8_eq7",
        quantity: Latitude,
        positions: [P1, P3, P4, P5],
        invariant: true,
        kernel: Eq9,
        description: "latitude (8) with A from (7)",
    }
    /// (8) with `A` from the literal-`arctg` (7).
    Eq8Arctg {
        name: "eq8_arctg",
        quantity: Latitude,
        positions: [P1, P3, P4, P5],
        invariant: false,
        kernel: PerTrial,
        description: "latitude (8) with A from the literal arctg (7)",
    }
    /// (9): latitude from U1, U3, U4, U5.
    Eq9 {
        name: "eq9",
        quantity: Latitude,
        positions: [P1, P3, P4, P5],
        invariant: true,
        kernel: Eq9,
        description: "latitude atan2(2U5-U1-U3, sqrt((2U4-U1-U3)^2+(U1-U3)^2))",
    }
    /// Six-position latitude from U1..U6.
    SixLat {
        name: "six_lat",
        quantity: Latitude,
        positions: [P1, P2, P3, P4, P5, P6],
        invariant: true,
        kernel: SixLat,
        description: "latitude atan2(U5-U6, sqrt((U4-U2)^2+(U1-U3)^2))",
    }
    /// Least-squares azimuth over the whole scan.
    LsqAz {
        name: "lsq_az",
        quantity: Azimuth,
        positions: [],
        invariant: true,
        kernel: RateMap,
        description: "azimuth by least squares over the scan",
    }
    /// Least-squares latitude over the whole scan.
    LsqLat {
        name: "lsq_lat",
        quantity: Latitude,
        positions: [],
        invariant: true,
        kernel: RateMap,
        description: "latitude by least squares over the scan",
    }
    /// Two-position azimuth from positions `A`, `A + 180°` and the
    /// calibration (last, so that the others keep their report order);
    /// over a scan that visits them several times (maytagging, or a custom
    /// scan that repeats them) it takes the mean of the readings at each,
    /// which is the least-squares fit of `U0 + c·cos θ` over the whole
    /// sequence (the other closed forms read the first visit).
    TwoPosAz {
        name: "two_pos_az",
        quantity: Azimuth,
        positions: [P1, P3],
        invariant: false,
        kernel: PerTrial,
        description: "azimuth arccos((U1-U3)/(2kU cos phi)), positions A, A+180 (means over every visit), calibrated k, phi",
    }
    /// Generalised least-squares azimuth over the whole scan, weighted by
    /// the inverse of the readings' covariance (appended, so that the
    /// others keep their order and random streams).
    GlsAz {
        name: "gls_az",
        quantity: Azimuth,
        positions: [],
        invariant: true,
        kernel: RateMap,
        description: "azimuth by generalised least squares over the scan (weighted by the readings' covariance)",
    }
    /// Generalised least-squares latitude over the whole scan.
    GlsLat {
        name: "gls_lat",
        quantity: Latitude,
        positions: [],
        invariant: true,
        kernel: RateMap,
        description: "latitude by generalised least squares over the scan (weighted by the readings' covariance)",
    }
    /// Carousel azimuth: the least-squares fit of `U0 + a cos θ + b sin θ`
    /// to a carousel's samples at their mid-angles `θ`, `A` from `a` and `b`
    /// (the azimuth-only least squares of `lsq_az`, named for the scheme;
    /// bound to carousel scans only).
    CarouselAz {
        name: "carousel_az",
        quantity: Azimuth,
        positions: [],
        invariant: true,
        kernel: RateMap,
        description: "azimuth atan2(-b, a) from the fit U0 + a cos(theta) + b sin(theta) to a carousel's samples",
    }
}

impl EstimatorId {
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

    /// Whether it is generalised least squares, which needs the readings'
    /// covariance to be bound ([`Estimator::with_covariance`]).
    pub fn is_generalised(self) -> bool {
        matches!(self, Self::GlsAz | Self::GlsLat)
    }

    /// Whether it reads the azimuth's cosine alone and so cannot tell `A`
    /// from `−A` (eq. 2 and `two_pos_az` return `A ∈ [0°, 180°]`): its
    /// users resolve the sign by a coarse azimuth.
    pub fn sign_ambiguous(self) -> bool {
        matches!(self, Self::Eq2 | Self::TwoPosAz)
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
        "estimator {0} needs at least four directions per sensor, not all on one plane, for the reference sensor (or, for lsq_az on one sensor, three azimuths at one elevation)"
    )]
    Degenerate(EstimatorId),
    /// Least-squares latitude from directions all at one elevation (a
    /// horizontal ring, a cone): they give the azimuth alone.
    #[error(
        "estimator {0} needs positions out of the plane of the others (tilted, up or down): every direction of this scan is at one elevation, which gives the azimuth alone (lsq_az)"
    )]
    NeedsElevations(EstimatorId),
    /// The carousel estimator on a stop-and-go scan.
    #[error(
        "estimator {0} reads a carousel's samples (scan.kind = \"carousel\"); this scan holds still at each position (lsq_az fits it)"
    )]
    NeedsCarousel(EstimatorId),
    /// Generalised least squares bound without the readings' covariance.
    #[error(
        "estimator {0} weighs the readings by their covariance, which only a cell's error model gives (Estimator::with_covariance)"
    )]
    NeedsCovariance(EstimatorId),
    /// Generalised least squares with a covariance it cannot weigh by: not
    /// positive definite though not zero.
    #[error(
        "estimator {0} needs a positive-definite covariance of the readings; this error model's is not"
    )]
    Covariance(EstimatorId),
    /// Generalised least squares over several sensors whose readings are
    /// correlated (it weighs each reading by `1/σ²` only).
    #[error(
        "estimator {0} over several sensors weighs independent readings only (each by 1/σ²), and these sensors' errors correlate their readings (every term but white noise and angle random walk does): lsq_* fit them unweighted"
    )]
    CorrelatedSensors(EstimatorId),
    /// Generalised least squares over more correlated readings than a
    /// dense covariance is held for, whose weights the iterative solve
    /// could not find.
    #[error(
        "estimator {id} weighs {n} correlated readings by the inverse of their covariance: {why}"
    )]
    Weights {
        /// The estimator.
        id: EstimatorId,
        /// Its readings.
        n: usize,
        /// Why not.
        why: String,
    },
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
    /// For `two_pos_az` on a scan that visits positions 1 and 3 more than
    /// once: the reading indices of every visit of each.
    visits: Option<Arc<[Vec<usize>; 2]>>,
}

impl Estimator {
    /// Binds `id` to `instrument`, with ordinary (equal-weight) least
    /// squares; generalised least squares is refused
    /// ([`SetupError::NeedsCovariance`]: use [`Self::with_covariance`]).
    pub fn new(
        id: EstimatorId,
        instrument: &Instrument,
        cal: Calibration,
    ) -> Result<Self, SetupError> {
        let w = vec![1.0; instrument.n_readings()];
        Self::weighted(id, instrument, cal, &w)
    }

    /// Binds `id` to `instrument` for readings of covariance `cov`
    /// ((rad/s)², the instrument's reading layout): the generalised
    /// least-squares estimators weigh by `cov⁻¹`, fixed from then on; every
    /// other estimator is bound as by [`Self::new`] (`lsq_*` stay ordinary).
    ///
    /// A zero `cov` (no random error) leaves every weighting with σ = 0, and
    /// `gls_*` then weigh equally (they coincide with `lsq_*`). Several
    /// sensors: a diagonal `cov` weighs reading `r` by `1/cov[r][r]` (that is
    /// generalised least squares there); a correlated one is refused.
    pub fn with_covariance(
        id: EstimatorId,
        instrument: &Instrument,
        cal: Calibration,
        cov: &DMatrix<f64>,
    ) -> Result<Self, SetupError> {
        if !id.is_generalised() {
            return Self::new(id, instrument, cal);
        }
        let m = instrument.n_readings();
        let bad = SetupError::Covariance(id);
        if cov.nrows() != m || cov.ncols() != m {
            return Err(bad);
        }
        let solver = if cov.iter().all(|&x| x == 0.0) {
            Self::solver(id, instrument, &vec![1.0; m])?
        } else if instrument.sensors().len() == 1 {
            if cov.clone().cholesky().is_none() {
                return Err(bad);
            }
            let dirs = instrument.directions();
            let degenerate = |_| SetupError::Degenerate(id);
            match LinearLsq::generalised(&dirs, cov, false) {
                Ok(l) => Solver::Linear(l),
                // One elevation: the azimuth alone, as for lsq_az.
                Err(_) if lsq::is_level(&dirs) => match id.quantity() {
                    Quantity::Azimuth => Solver::Linear(
                        LinearLsq::generalised(&dirs, cov, true).map_err(degenerate)?,
                    ),
                    Quantity::Latitude => return Err(SetupError::NeedsElevations(id)),
                },
                Err(e) => return Err(degenerate(e)),
            }
        } else {
            let diagonal = (0..m).all(|i| (0..m).all(|j| i == j || cov[(i, j)] == 0.0));
            if !diagonal {
                return Err(SetupError::CorrelatedSensors(id));
            }
            let w: Vec<f64> = (0..m).map(|r| 1.0 / cov[(r, r)]).collect();
            if w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(bad);
            }
            Self::solver(id, instrument, &w)?
        };
        Ok(Self::generalised(id, cal, solver))
    }

    /// A generalised least-squares estimator of `solver`: no paper
    /// positions, every reading goes to the solver.
    fn generalised(id: EstimatorId, cal: Calibration, solver: Solver) -> Self {
        Self {
            id,
            inputs: [0; 6],
            cal,
            solver: Some(Arc::new(solver)),
            visits: None,
        }
    }

    /// [`Self::with_covariance`] for a cell's structured covariance:
    /// independent readings weigh by `1/σ²` at any number of readings
    /// (that is generalised least squares there); correlated readings of
    /// one sensor through `Σ⁻¹` applied by conjugate gradients on the
    /// structured covariance at any number of readings
    /// ([`LinearLsq::generalised_structured`]: `O(n)` memory and time a
    /// product, where the dense factor is `O(n³)`), and through the dense
    /// matrix ([`Self::with_covariance`]) only where those do not converge
    /// (little white noise) or the readings are of several sensors, up to
    /// [`MAX_DENSE_READINGS`](crate::model::imperfections::MAX_DENSE_READINGS).
    pub fn for_readings(
        id: EstimatorId,
        instrument: &Instrument,
        cal: Calibration,
        cov: &Covariance,
    ) -> Result<Self, SetupError> {
        use crate::model::imperfections::MAX_DENSE_READINGS;
        if !id.is_generalised() {
            return Self::new(id, instrument, cal);
        }
        let m = instrument.n_readings();
        if cov.len() != m {
            return Err(SetupError::Covariance(id));
        }
        match cov.diagonal() {
            Some(d) => {
                let w: Vec<f64> = if d.iter().all(|&x| x == 0.0) {
                    vec![1.0; m]
                } else {
                    d.iter().map(|x| 1.0 / x).collect()
                };
                if w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                    return Err(SetupError::Covariance(id));
                }
                Ok(Self::generalised(
                    id,
                    cal,
                    Self::solver(id, instrument, &w)?,
                ))
            }
            None if instrument.sensors().len() == 1 => {
                let dirs = instrument.directions();
                let level = lsq::is_level(&dirs);
                if level && id.quantity() == Quantity::Latitude {
                    return Err(SetupError::NeedsElevations(id));
                }
                match LinearLsq::generalised_structured(&dirs, cov, level) {
                    Ok(l) => Ok(Self::generalised(id, cal, Solver::Linear(l))),
                    Err(why) if why == Undefined::Degenerate.to_string() => {
                        Err(SetupError::Degenerate(id))
                    }
                    // Conjugate gradients that do not converge (little
                    // white noise): the dense factor, where it is small.
                    Err(_) if m <= MAX_DENSE_READINGS => {
                        Self::with_covariance(id, instrument, cal, &cov.dense())
                    }
                    Err(why) => Err(SetupError::Weights { id, n: m, why }),
                }
            }
            None if m <= MAX_DENSE_READINGS => {
                Self::with_covariance(id, instrument, cal, &cov.dense())
            }
            None => Err(SetupError::CorrelatedSensors(id)),
        }
    }

    /// Binds `id` to `instrument`; least squares weighs reading `r` by `weights[r]`
    /// (use `1/σ_r²`). Generalised least squares is refused
    /// ([`SetupError::NeedsCovariance`]: use [`Self::with_covariance`]).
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
        use EstimatorId::*;
        let solver = match id {
            LsqAz | LsqLat => Some(Arc::new(Self::solver(id, instrument, weights)?)),
            CarouselAz if instrument.scan().is_carousel() => {
                Some(Arc::new(Self::solver(id, instrument, weights)?))
            }
            CarouselAz => return Err(SetupError::NeedsCarousel(id)),
            GlsAz | GlsLat => return Err(SetupError::NeedsCovariance(id)),
            Eq2 | Eq4 | Eq5 | Eq7 | Eq7Arctg | Eq8 | Eq8Eq7 | Eq8Arctg | Eq9 | SixLat
            | TwoPosAz => None,
        };
        let visits = match id {
            TwoPosAz => {
                let at = |p| -> Vec<usize> {
                    let s = instrument.sensors().len();
                    instrument
                        .scan()
                        .indices_of(p)
                        .into_iter()
                        .map(|i| i * s)
                        .collect()
                };
                let v = [at(PaperPosition::P1), at(PaperPosition::P3)];
                (v[0].len() > 1 || v[1].len() > 1).then(|| Arc::new(v))
            }
            _ => None,
        };
        Ok(Self {
            id,
            inputs,
            cal,
            solver,
            visits,
        })
    }

    fn solver(id: EstimatorId, ins: &Instrument, weights: &[f64]) -> Result<Solver, SetupError> {
        let dirs = ins.directions();
        let n = ins.sensors().len();
        let r = if n == 1 {
            match LinearLsq::new(&dirs, weights) {
                Ok(l) => Ok(Solver::Linear(l)),
                // One elevation: the azimuth alone, from the horizontal components.
                Err(_) if lsq::is_level(&dirs) => match id.quantity() {
                    Quantity::Azimuth => LinearLsq::level(&dirs, weights).map(Solver::Linear),
                    Quantity::Latitude => return Err(SetupError::NeedsElevations(id)),
                },
                Err(e) => Err(e),
            }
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

    /// The same estimator with calibration `cal`: its least-squares map and
    /// the readings it takes, which depend on the instrument alone, are
    /// shared, not made again. `None` for generalised least squares
    /// (`gls_*`), whose map weighs by a covariance that can differ between
    /// the cells it might serve.
    pub fn with_calibration(&self, cal: Calibration) -> Option<Self> {
        (!self.id.is_generalised()).then(|| Self {
            cal,
            ..self.clone()
        })
    }

    /// The fixed linear map a single-sensor least-squares estimator applies
    /// to the readings before its `atan2`: rows `w_x`, `w_y` and, but for
    /// the azimuth-only fit, `w_z` of the Earth-rate vector, each with one
    /// coefficient per reading (`None` for every other estimator). Its
    /// estimate is [`lsq::azimuth`] or [`lsq::latitude`] of `w`, `w_r` the
    /// sum over readings `c` of `u_c·map[r][c]` in reading order.
    pub fn rate_map(&self) -> Option<Vec<Vec<f64>>> {
        match self.solver.as_deref() {
            Some(Solver::Linear(l)) => {
                let p = l.matrix();
                Some(
                    (1..p.nrows())
                        .map(|r| p.row(r).iter().copied().collect())
                        .collect(),
                )
            }
            _ => None,
        }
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
            EstimatorId::TwoPosAz => match self.visits.as_deref() {
                None => two_position_az(at(0), at(1), cal),
                Some([p1, p3]) => two_position_az(mean_of(u, p1), mean_of(u, p3), cal),
            },
            EstimatorId::SixLat => {
                six_position_latitude([at(0), at(1), at(2), at(3), at(4), at(5)], s)
            }
            EstimatorId::LsqAz
            | EstimatorId::LsqLat
            | EstimatorId::GlsAz
            | EstimatorId::GlsLat
            | EstimatorId::CarouselAz => {
                let w = match self.solver.as_deref() {
                    Some(Solver::Linear(l)) => {
                        let x = l.solve(u);
                        [x[1], x[2], x[3]]
                    }
                    Some(Solver::Multi(m)) => m.solve(u)?,
                    None => return Err(Undefined::Degenerate),
                };
                self.evaluate_rates(w)
            }
        }
    }

    /// A least-squares estimate from its fitted Earth-rate components `w`
    /// (rad/s; for a single sensor `w` is [`Self::rate_map`] of the
    /// readings): [`lsq::azimuth`] or [`lsq::latitude`].
    pub fn evaluate_rates<D: Scalar>(&self, w: [D; 3]) -> Result<D, Undefined> {
        let s = self.cal.polarity();
        match self.id.quantity() {
            Quantity::Azimuth => lsq::azimuth(w, s),
            Quantity::Latitude => lsq::latitude(w, s),
        }
    }

    /// The readings its estimate depends on, in increasing order (`None`:
    /// every reading, as least squares reads them).
    pub fn reads(&self) -> Option<Vec<usize>> {
        if self.solver.is_some() {
            return None;
        }
        let mut r: Vec<usize> = match self.visits.as_deref() {
            Some(v) => v.iter().flatten().copied().collect(),
            None => self.inputs().to_vec(),
        };
        r.sort_unstable();
        r.dedup();
        Some(r)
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

/// The mean of the readings `u[i]` for `i` in `ix` (non-empty); one reading
/// is returned as it is, bit for bit.
fn mean_of<D: Scalar>(u: &[D], ix: &[usize]) -> D {
    let mut s = u[ix[0]];
    for &i in &ix[1..] {
        s += u[i];
    }
    s * (1.0 / ix.len() as f64)
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;

    #[test]
    fn names_round_trip_and_all_lists_each_estimator_once() {
        let n = EstimatorId::ALL.len();
        assert_eq!(
            EstimatorId::ALL.into_iter().collect::<HashSet<_>>().len(),
            n
        );
        let names: HashSet<_> = EstimatorId::ALL.iter().map(|e| e.name()).collect();
        assert_eq!(names.len(), n);
        // Report order is the declaration order, which the derived `Ord` follows.
        assert!(EstimatorId::ALL.windows(2).all(|w| w[0] < w[1]));
        for id in EstimatorId::ALL {
            assert_eq!(EstimatorId::from_name(id.name()), Some(id));
            assert_eq!(id.to_string(), id.name());
            let json = serde_json::to_string(&id).unwrap();
            assert_eq!(json, format!("\"{}\"", id.name()));
            assert_eq!(serde_json::from_str::<EstimatorId>(&json).unwrap(), id);
        }
    }
}
