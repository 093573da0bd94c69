//! An instrument: one or more sensors on a common gimbal, and its scan.
//!
//! Sensor `j` is mounted along a unit vector `m_j` of the gimbal's table
//! frame; the first sensor's axis is the table's `x` axis, the axis the scan
//! positions refer to. At a position `(θ, e)` the table is elevated by `e`
//! (about its `y` axis) and turned by `θ` (about the vertical), so sensor
//! `j` points along `Rz(θ)·Ry(−e)·m_j` in the instrument frame.
//!
//! Readings are laid out position-major: reading `i·S + j` is sensor `j`
//! at position `i` for `S` sensors.

use crate::model::earth::{Latitude, ModelError, earth_rate_neu, sin_cos_deg};
use crate::model::scan::{PaperPosition, Position, Scan, instrument_to_neu};
use crate::model::sensor::Sensor;

/// A sensor and its mounting on the gimbal table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountedSensor {
    /// The sensor's true zero offset and scale factor.
    pub sensor: Sensor,
    mount: [f64; 3],
}

impl MountedSensor {
    /// A sensor along the table's `x` axis (the scan's reference axis).
    pub fn primary(sensor: Sensor) -> Self {
        Self {
            sensor,
            mount: [1.0, 0.0, 0.0],
        }
    }

    /// A sensor mounted at azimuth `az_deg` and elevation `elev_deg` in the table frame.
    pub fn mounted(sensor: Sensor, az_deg: f64, elev_deg: f64) -> Result<Self, ModelError> {
        let p = Position::new(az_deg, elev_deg)?;
        Ok(Self {
            sensor,
            mount: p.direction(),
        })
    }

    /// The mounting direction in the table frame.
    pub fn mount(&self) -> [f64; 3] {
        self.mount
    }
}

/// The direction of a table-frame vector `m` at gimbal position `p`, in the
/// instrument frame (for a carousel sample its mean over the sample's
/// sweep: the horizontal part shortened by [`Position::sweep_attenuation`]).
pub fn gimbal_direction(p: &Position, m: [f64; 3]) -> [f64; 3] {
    let (se, ce) = sin_cos_deg(p.elev_deg());
    let (st, ct) = sin_cos_deg(p.az_offset_deg());
    // Ry(−e): x towards z.
    let x1 = m[0] * ce - m[2] * se;
    let z1 = m[0] * se + m[2] * ce;
    let y1 = m[1];
    let h = p.sweep_attenuation();
    [(x1 * ct - y1 * st) * h, (x1 * st + y1 * ct) * h, z1]
}

/// Sensors on a gimbal and the positions it is turned through.
#[derive(Debug, Clone, PartialEq)]
pub struct Instrument {
    sensors: Vec<MountedSensor>,
    scan: Scan,
}

impl Instrument {
    /// One sensor along the reference axis: the paper's instrument.
    pub fn single(sensor: Sensor, scan: Scan) -> Self {
        Self {
            sensors: vec![MountedSensor::primary(sensor)],
            scan,
        }
    }

    /// Several sensors; the first must be the primary (along `x`).
    pub fn new(sensors: Vec<MountedSensor>, scan: Scan) -> Result<Self, ModelError> {
        if sensors.is_empty() {
            return Err(ModelError::Scan(
                "an instrument needs at least one sensor".into(),
            ));
        }
        Ok(Self { sensors, scan })
    }

    /// The sensors.
    pub fn sensors(&self) -> &[MountedSensor] {
        &self.sensors
    }

    /// The scan.
    pub fn scan(&self) -> &Scan {
        &self.scan
    }

    /// Number of readings per scan: positions × sensors.
    pub fn n_readings(&self) -> usize {
        self.scan.len() * self.sensors.len()
    }

    /// Which sensor takes reading `r`.
    pub fn sensor_of(&self, r: usize) -> usize {
        r % self.sensors.len()
    }

    /// Index of the primary sensor's reading at a paper position, if scanned.
    pub fn paper_index(&self, p: PaperPosition) -> Option<usize> {
        self.scan.index_of(p).map(|i| i * self.sensors.len())
    }

    /// Nominal sensing directions of all readings in the instrument frame.
    pub fn directions(&self) -> Vec<[f64; 3]> {
        self.scan
            .positions()
            .iter()
            .flat_map(|p| self.sensors.iter().map(|s| gimbal_direction(p, s.mount)))
            .collect()
    }

    /// Noise-free readings (rad/s) at latitude `lat` with initial azimuth `az_deg`, eq. (1).
    ///
    /// ```
    /// use gyrolat::model::{earth::*, instrument::Instrument, scan::Scan, sensor::Sensor};
    /// let lat = Latitude::from_deg(0.0).unwrap();
    /// let ins = Instrument::single(Sensor::ideal(), Scan::paper());
    /// let u = ins.readings(lat, 0.0);
    /// assert_eq!(u[0], EARTH_RATE_RAD_S); // position 1 points north on the equator
    /// assert_eq!(u[2], -EARTH_RATE_RAD_S);
    /// ```
    pub fn readings(&self, lat: Latitude, az_deg: f64) -> Vec<f64> {
        let omega = earth_rate_neu(lat);
        self.directions()
            .into_iter()
            .enumerate()
            .map(|(r, d)| {
                let n = instrument_to_neu(d, az_deg);
                let rate = omega[0] * n[0] + omega[1] * n[1] + omega[2] * n[2];
                self.sensors[self.sensor_of(r)].sensor.output(rate)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_obey_the_linear_dependences() {
        // Eq. (6): U1 + U3 = U2 + U4 = U5 + U6 = 2·U0.
        let lat = Latitude::from_deg(37.0).unwrap();
        let s = Sensor::new(500.0, 2.5).unwrap();
        let u = Instrument::single(s, Scan::paper()).readings(lat, 123.0);
        let two_u0 = 2.0 * s.bias_rad_s();
        for (a, b) in [(0, 2), (1, 3), (4, 5)] {
            assert!((u[a] + u[b] - two_u0).abs() < 1e-18, "{a} {b}");
        }
    }

    #[test]
    fn second_sensor_follows_the_gimbal() {
        // A sensor mounted at table azimuth 90° reads what the primary reads at position 2.
        let s = Sensor::ideal();
        let ins = Instrument::new(
            vec![
                MountedSensor::primary(s),
                MountedSensor::mounted(s, 90.0, 0.0).unwrap(),
            ],
            Scan::paper_subset(&[PaperPosition::P1, PaperPosition::P2]),
        )
        .unwrap();
        let u = ins.readings(Latitude::from_deg(20.0).unwrap(), 10.0);
        assert!((u[1] - u[2]).abs() < 1e-20);
    }
}
