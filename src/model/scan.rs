//! Scan schedules: the orientations the sensing axis is turned through.
//!
//! A position is a gimbal setting: an azimuth offset `θ` from the initial
//! axis direction (positive from North towards East, like azimuth) and an
//! elevation `e` above the horizon. The *instrument frame* has `x` along
//! the initial axis (azimuth `A`), `y` horizontal at azimuth `A + 90°` and
//! `z` up; in it a position's direction is `(cos e cos θ, cos e sin θ, sin e)`.

use crate::model::earth::{ModelError, finite_angle, sin_cos_deg};

/// One of the paper's six positions (its Fig. 1 and eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PaperPosition {
    /// Horizontal, azimuth `A`.
    P1 = 1,
    /// Horizontal, azimuth `A + 90°`.
    P2 = 2,
    /// Horizontal, azimuth `A + 180°`.
    P3 = 3,
    /// Horizontal, azimuth `A + 270°`.
    P4 = 4,
    /// Vertical, up.
    P5 = 5,
    /// Vertical, down.
    P6 = 6,
}

impl PaperPosition {
    /// All six, in the paper's order.
    pub const ALL: [PaperPosition; 6] =
        [Self::P1, Self::P2, Self::P3, Self::P4, Self::P5, Self::P6];

    /// The position with the paper's number `1..=6`.
    pub fn from_number(n: u8) -> Option<Self> {
        Self::ALL.get(usize::from(n).checked_sub(1)?).copied()
    }

    /// The paper's number of this position.
    pub fn number(self) -> u8 {
        self as u8
    }

    /// `(azimuth offset, elevation)` in degrees.
    pub fn angles_deg(self) -> (f64, f64) {
        match self {
            Self::P1 => (0.0, 0.0),
            Self::P2 => (90.0, 0.0),
            Self::P3 => (180.0, 0.0),
            Self::P4 => (270.0, 0.0),
            Self::P5 => (0.0, 90.0),
            Self::P6 => (0.0, -90.0),
        }
    }
}

/// A gimbal setting of the sensing axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    az_offset_deg: f64,
    elev_deg: f64,
    paper: Option<PaperPosition>,
}

impl Position {
    /// A position from its azimuth offset and elevation in degrees.
    pub fn new(az_offset_deg: f64, elev_deg: f64) -> Result<Self, ModelError> {
        finite_angle("az_offset_deg", az_offset_deg)?;
        finite_angle("elev_deg", elev_deg)?;
        if elev_deg.abs() > 90.0 {
            return Err(ModelError::Scan(format!(
                "elevation {elev_deg}° is outside [-90, 90]"
            )));
        }
        let paper = PaperPosition::ALL.into_iter().find(|p| {
            let (a, e) = p.angles_deg();
            e == elev_deg && (e.abs() == 90.0 || (az_offset_deg - a).rem_euclid(360.0) == 0.0)
        });
        Ok(Self {
            az_offset_deg,
            elev_deg,
            paper,
        })
    }

    /// One of the paper's positions.
    pub fn paper(p: PaperPosition) -> Self {
        let (a, e) = p.angles_deg();
        Self {
            az_offset_deg: a,
            elev_deg: e,
            paper: Some(p),
        }
    }

    /// Azimuth offset from the initial axis, degrees.
    pub fn az_offset_deg(&self) -> f64 {
        self.az_offset_deg
    }

    /// Elevation, degrees.
    pub fn elev_deg(&self) -> f64 {
        self.elev_deg
    }

    /// Which of the paper's positions this is, if any.
    pub fn paper_position(&self) -> Option<PaperPosition> {
        self.paper
    }

    /// The unit sensing direction in the instrument frame.
    pub fn direction(&self) -> [f64; 3] {
        let (st, ct) = sin_cos_deg(self.az_offset_deg);
        let (se, ce) = sin_cos_deg(self.elev_deg);
        [ce * ct, ce * st, se]
    }
}

/// An ordered list of positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    positions: Vec<Position>,
}

impl Scan {
    /// A scan from positions; at least one.
    pub fn new(positions: Vec<Position>) -> Result<Self, ModelError> {
        if positions.is_empty() {
            return Err(ModelError::Scan(
                "a scan needs at least one position".into(),
            ));
        }
        Ok(Self { positions })
    }

    /// The paper's six positions 1..6, in order.
    pub fn paper() -> Self {
        Self::paper_subset(&PaperPosition::ALL)
    }

    /// A subset of the paper's positions in the given order, e.g. 1, 3, 4, 5
    /// for eqs. (7) and (9).
    pub fn paper_subset(positions: &[PaperPosition]) -> Self {
        Self {
            positions: positions.iter().map(|&p| Position::paper(p)).collect(),
        }
    }

    /// `n` horizontal positions evenly spaced in azimuth, optionally followed by
    /// up and down.
    pub fn ring(n: usize, with_up_down: bool) -> Result<Self, ModelError> {
        if n == 0 {
            return Err(ModelError::Scan(
                "a ring needs at least one position".into(),
            ));
        }
        let mut v: Vec<Position> = (0..n)
            .map(|i| Position::new(360.0 * i as f64 / n as f64, 0.0))
            .collect::<Result<_, _>>()?;
        if with_up_down {
            v.push(Position::paper(PaperPosition::P5));
            v.push(Position::paper(PaperPosition::P6));
        }
        Self::new(v)
    }

    /// `n` positions on a cone of constant elevation `elev_deg`.
    ///
    /// All its directions lie on one plane, so least squares cannot separate
    /// the zero offset from the rate along the cone axis: alone it gives the
    /// azimuth (`lsq_az`), not the latitude; combine it with other positions
    /// for that.
    pub fn cone(n: usize, elev_deg: f64) -> Result<Self, ModelError> {
        if n == 0 {
            return Err(ModelError::Scan(
                "a cone needs at least one position".into(),
            ));
        }
        Self::new(
            (0..n)
                .map(|i| Position::new(360.0 * i as f64 / n as f64, elev_deg))
                .collect::<Result<_, _>>()?,
        )
    }

    /// The positions, in scan order.
    pub fn positions(&self) -> &[Position] {
        &self.positions
    }

    /// Number of positions.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Always false: a scan has at least one position.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Index in this scan of a paper position (its first occurrence).
    pub fn index_of(&self, p: PaperPosition) -> Option<usize> {
        self.positions
            .iter()
            .position(|q| q.paper_position() == Some(p))
    }

    /// The sensing directions in the instrument frame.
    pub fn directions(&self) -> Vec<[f64; 3]> {
        self.positions.iter().map(Position::direction).collect()
    }
}

/// A direction from the instrument frame into (North, East, Up) for initial
/// azimuth `az_deg`.
pub fn instrument_to_neu(d: [f64; 3], az_deg: f64) -> [f64; 3] {
    let (sa, ca) = sin_cos_deg(az_deg);
    [d[0] * ca - d[1] * sa, d[0] * sa + d[1] * ca, d[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_directions_match_the_table() {
        // SPEC §1: position 2 is azimuth A + 90°, position 4 is A + 270°.
        let az = 30.0;
        let d: Vec<_> = Scan::paper()
            .directions()
            .into_iter()
            .map(|d| instrument_to_neu(d, az))
            .collect();
        let (s, c) = crate::model::earth::sin_cos_deg(az);
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-15);
        assert!(close(d[0], [c, s, 0.0]));
        assert!(close(d[1], [-s, c, 0.0]));
        assert!(close(d[2], [-c, -s, 0.0]));
        assert!(close(d[3], [s, -c, 0.0]));
        assert_eq!(d[4], [0.0, 0.0, 1.0]);
        assert_eq!(d[5], [0.0, 0.0, -1.0]);
    }

    #[test]
    fn positions_are_recognised() {
        assert_eq!(
            Position::new(-90.0, 0.0).unwrap().paper_position(),
            Some(PaperPosition::P4)
        );
        assert_eq!(
            Position::new(123.0, 90.0).unwrap().paper_position(),
            Some(PaperPosition::P5)
        );
        assert_eq!(Position::new(45.0, 0.0).unwrap().paper_position(), None);
        assert!(Position::new(0.0, 91.0).is_err());
        assert!(Scan::new(vec![]).is_err());
        assert_eq!(Scan::ring(8, true).unwrap().len(), 10);
    }
}
