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
///
/// A stop-and-go scan holds the table still at each position; a carousel's
/// reading is a sample taken while the table turns, and its position is the
/// sample's mid-angle with the angle swept during the sample
/// ([`Position::sweeping`]): the reading is the average over the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    az_offset_deg: f64,
    elev_deg: f64,
    sweep_deg: f64,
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
            sweep_deg: 0.0,
            paper,
        })
    }

    /// A carousel sample: the table turns through `sweep_deg` (either sign,
    /// |sweep| < 180°: at 180° the samples' mid-angles are two opposite
    /// directions, which cannot give an azimuth) about the vertical while the reading is taken, and
    /// `az_offset_deg` is the azimuth offset at the middle of the sample.
    /// It is none of the paper's positions, even at offset 0°.
    pub fn sweeping(az_offset_deg: f64, elev_deg: f64, sweep_deg: f64) -> Result<Self, ModelError> {
        finite_angle("sweep_deg", sweep_deg)?;
        if sweep_deg.abs() >= 180.0 {
            return Err(ModelError::Scan(format!(
                "a sample sweeps {sweep_deg}°: less than 180° per sample"
            )));
        }
        Ok(Self {
            sweep_deg,
            paper: None,
            ..Self::new(az_offset_deg, elev_deg)?
        })
    }

    /// One of the paper's positions.
    pub fn paper(p: PaperPosition) -> Self {
        let (a, e) = p.angles_deg();
        Self {
            az_offset_deg: a,
            elev_deg: e,
            sweep_deg: 0.0,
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

    /// The angle the table turns through during the reading, degrees (0
    /// for a stop-and-go position).
    pub fn sweep_deg(&self) -> f64 {
        self.sweep_deg
    }

    /// The factor by which averaging over the sweep shortens the horizontal
    /// part of the sensing direction: the mean of `(cos θ, sin θ)` over
    /// `θ_mid ± s/2` is `sinc(s/2)·(cos θ_mid, sin θ_mid)`, `sinc x = sin x / x`.
    /// Exactly 1 for a stop-and-go position.
    pub fn sweep_attenuation(&self) -> f64 {
        sinc_half(self.sweep_deg.to_radians())
    }

    /// The mean sensing direction over the reading in the instrument frame:
    /// the unit direction for a stop-and-go position, its horizontal part
    /// shortened by [`Self::sweep_attenuation`] for a carousel sample.
    pub fn direction(&self) -> [f64; 3] {
        let (st, ct) = sin_cos_deg(self.az_offset_deg);
        let (se, ce) = sin_cos_deg(self.elev_deg);
        let h = ce * self.sweep_attenuation();
        [h * ct, h * st, se]
    }
}

/// `sin(s/2)/(s/2)`, exactly 1 at `s = 0`.
pub fn sinc_half(s_rad: f64) -> f64 {
    let x = 0.5 * s_rad;
    if x == 0.0 { 1.0 } else { libm::sin(x) / x }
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

    /// A carousel: `samples` readings taken back to back while the table
    /// turns at a constant rate, `step_deg` per sample (negative: turning
    /// towards West); sample `j`'s position is its mid-angle `(j + ½)·step`,
    /// horizontal, sweeping `step_deg`. The table starts at the initial
    /// azimuth `A` at the start of the first sample; the angles are the
    /// table's, accumulated over the turns (not taken mod 360°), so that a
    /// gear-ratio indexing error grows with them.
    pub fn carousel(samples: usize, step_deg: f64) -> Result<Self, ModelError> {
        if samples == 0 {
            return Err(ModelError::Scan(
                "a carousel needs at least one sample".into(),
            ));
        }
        Self::new(
            (0..samples)
                .map(|j| Position::sweeping((j as f64 + 0.5) * step_deg, 0.0, step_deg))
                .collect::<Result<_, _>>()?,
        )
    }

    /// Maytagging: the table flipped by 180° `flips` times, `flips + 1`
    /// positions alternating between `A` and `A + 180°` (the paper's
    /// positions 1 and 3); one flip is the two-position scan.
    pub fn maytag(flips: usize) -> Result<Self, ModelError> {
        if flips == 0 {
            return Err(ModelError::Scan(
                "maytagging needs at least one flip".into(),
            ));
        }
        Ok(Self::paper_subset(
            &(0..=flips)
                .map(|i| {
                    if i % 2 == 0 {
                        PaperPosition::P1
                    } else {
                        PaperPosition::P3
                    }
                })
                .collect::<Vec<_>>(),
        ))
    }

    /// Whether its readings are carousel samples (taken while turning).
    pub fn is_carousel(&self) -> bool {
        self.positions.iter().any(|p| p.sweep_deg != 0.0)
    }

    /// Indices of every occurrence of a paper position, in scan order.
    pub fn indices_of(&self, p: PaperPosition) -> Vec<usize> {
        (0..self.positions.len())
            .filter(|&i| self.positions[i].paper_position() == Some(p))
            .collect()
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
