//! Cells that several integration tests build the same way: the paper's
//! six-position scan on one sensor of zero offset 50 °/h, with its
//! estimators bound to the perfect calibration.

use gyrolat::engine::Cell;
use gyrolat::estimators::EstimatorId;
use gyrolat::model::earth::{EARTH_RATE_RAD_S as U, Latitude};
use gyrolat::model::imperfections::{ErrorSpec, reading_model};
use gyrolat::model::instrument::Instrument;
use gyrolat::model::scan::Scan;
use gyrolat::model::sensor::{Calibration, Sensor};

/// Zero offset of the test sensor, °/h.
pub const BIAS_DEG_H: f64 = 50.0;
/// Scale factor of the test sensor unless a test varies it.
pub const K: f64 = 1.3;

/// The test sensor with scale factor `k`.
pub fn sensor_with_k(k: f64) -> Sensor {
    Sensor::new(BIAS_DEG_H, k).unwrap()
}

/// The test sensor.
pub fn sensor() -> Sensor {
    sensor_with_k(K)
}

/// `sensor` on the paper's scan.
pub fn paper_instrument(sensor: Sensor) -> Instrument {
    Instrument::single(sensor, Scan::paper())
}

/// The paper's case at (`lat_deg`, `az_deg`): [`sensor`] on the paper's
/// scan, every reading with independent white noise of σ_U = `ratio`·k·U.
pub fn white_paper_cell(
    index: u64,
    lat_deg: f64,
    az_deg: f64,
    ratio: f64,
    ids: &[EstimatorId],
) -> Cell {
    let s = sensor();
    let l = Latitude::from_deg(lat_deg).unwrap();
    Cell::white_noise(
        index,
        &paper_instrument(s),
        l,
        az_deg,
        ratio * K * U,
        Calibration::perfect(&s, l, az_deg),
        ids,
    )
    .unwrap()
}

/// `sensor` on the paper's scan at (`lat_deg`, `az_deg`), its readings
/// drawn by the model of `spec` ([`reading_model`]: white noise where the
/// errors are white).
pub fn spec_paper_cell(
    index: u64,
    sensor: Sensor,
    lat_deg: f64,
    az_deg: f64,
    spec: &ErrorSpec,
    ids: &[EstimatorId],
) -> Cell {
    let l = Latitude::from_deg(lat_deg).unwrap();
    let ins = paper_instrument(sensor);
    let model = reading_model(&ins, l, az_deg, spec).unwrap();
    Cell::new(
        index,
        &ins,
        l,
        az_deg,
        model,
        Calibration::perfect(&sensor, l, az_deg),
        ids,
    )
    .unwrap()
}
