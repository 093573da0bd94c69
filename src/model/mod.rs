//! The instrument and what it reads: the Earth and its frame, the sensor,
//! the scan and its schedule, the instrument, the reading-model trait, and
//! the sensor's and gimbal's imperfections with their presets.
//!
//! Everything here is physics: no estimator, no statistics, no file.

pub mod covariance;
pub mod earth;
pub mod imperfections;
pub mod instrument;
pub mod reading;
pub mod scan;
pub mod schedule;
pub mod sensor;
