use super::*;
use crate::estimators::EstimatorId;

/// The same batch on every instruction set this CPU has: equal bits,
/// for all forms at once and for the Fig. 2 pair (its own AVX-512 loop)
/// in either order.
#[test]
fn every_instruction_set_gives_the_same_bits() {
    use EstimatorId::*;
    for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9], &[Eq9, Eq7]] {
        for k in [1.3, -1.3] {
            same_bits_on_every_isa(ids, k, Readings::Physical);
        }
    }
}

/// Trials with `x = y = 0` (undefined) and without, mixed within vectors:
/// equal readings whose noise is below half an ulp in most draws.
#[test]
fn every_instruction_set_counts_undefined_trials_alike() {
    use EstimatorId::*;
    for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9]] {
        for k in [1.3, -1.3] {
            let (undefined, n) = same_bits_on_every_isa(ids, k, Readings::Flat);
            assert!(
                undefined[0] > n / 10 && undefined[0] < n - n / 10,
                "{undefined:?}"
            );
        }
    }
}

/// Operands no study can make (the configuration rejects non-finite
/// values), still the same bits: noise of σ = f64::MAX (infinite
/// readings, `∞ − ∞ = NaN` operands, huge finite ones), and a NaN `y`
/// with `x = 0` (U1 = U3, U4 and U5 NaN).
#[test]
fn every_instruction_set_agrees_on_non_finite_operands() {
    use EstimatorId::*;
    let nan = f64::NAN;
    for ids in [&[Eq5, Eq7, Eq9, SixLat][..], &[Eq7, Eq9]] {
        same_bits_on_every_isa(ids, 1.3, Readings::Noise(f64::MAX));
        let u = vec![1.0, 2.0, 1.0, nan, nan, 3.0];
        same_bits_on_every_isa(ids, 1.3, Readings::Exact(u));
    }
}

/// The noise-free readings and σ of a test batch.
enum Readings {
    /// The instrument's readings at 61°, A = 140°, σ = 0.01 U.
    Physical,
    /// Every reading 1, σ = 2⁻⁵⁴ (a quarter of an ulp of 1).
    Flat,
    /// The instrument's readings with this σ.
    Noise(f64),
    /// These readings, no noise.
    Exact(Vec<f64>),
}

/// The moments' bits, every NaN as one (the sign and payload a NaN
/// result carries depend on operand order, which compilers may swap).
fn bits(m: &[crate::num::stats::Moments]) -> Vec<[u64; 6]> {
    let b = |x: f64| if x.is_nan() { f64::NAN } else { x }.to_bits();
    m.iter()
        .map(|m| {
            let f = [m.mean, m.m2, m.m3, m.m4, m.max_abs].map(b);
            [m.n, f[0], f[1], f[2], f[3], f[4]]
        })
        .collect()
}

/// The batch on every instruction set against the baseline, bit for
/// bit; its undefined counts and size.
fn same_bits_on_every_isa(ids: &[EstimatorId], k: f64, r: Readings) -> (Vec<u64>, u64) {
    use crate::engine::WhiteNoise;
    use crate::estimators::Estimator;
    use crate::model::earth::{EARTH_RATE_RAD_S, Latitude};
    use crate::model::instrument::Instrument;
    use crate::model::scan::Scan;
    use crate::model::sensor::{Calibration, Sensor};
    use std::sync::Arc;
    let s = Sensor::new(50.0, k).unwrap();
    let l = Latitude::from_deg(61.0).unwrap();
    let ins = Instrument::single(s, Scan::paper());
    let u = ins.readings(l, 140.0);
    let cal = Calibration::perfect(&s, l, 140.0);
    let (u, sigma) = match r {
        Readings::Physical => (u, 1e-2 * EARTH_RATE_RAD_S),
        Readings::Flat => (vec![1.0; u.len()], 2f64.powi(-54)),
        Readings::Noise(sigma) => (u, sigma),
        Readings::Exact(u) => (u, 0.0),
    };
    let cell = Cell {
        index: 3,
        lat: l,
        az_deg: 140.0,
        model: Arc::new(WhiteNoise::new(u.clone(), vec![sigma; u.len()])),
        estimators: ids
            .iter()
            .map(|&id| Estimator::new(id, &ins, cal).unwrap())
            .collect(),
    };
    let k = FastKernel::for_cell(&cell).unwrap();
    let shifts = vec![0.0; ids.len()];
    let truths = cell.truths();
    let job = Job {
        seed: 9,
        cell: 3,
        batch: 1,
        n: 8191,
        shifts: &shifts,
        truths: &truths,
    };
    let base = k.batch_on(Isa::BASELINE, &job);
    for &isa in Isa::available() {
        let b = k.batch_on(isa, &job);
        assert_eq!(bits(&b.moments), bits(&base.moments), "{isa:?}");
        assert_eq!(b.undefined, base.undefined, "{isa:?}");
    }
    (base.undefined, job.n)
}

/// Least squares (white noise and an error model) and the closed forms
/// on an error model: the same bits on every instruction set.
#[test]
fn every_instruction_set_gives_the_same_bits_on_error_models_and_least_squares() {
    use crate::estimators::Estimator;
    use crate::model::earth::{DEG_PER_H, Latitude};
    use crate::model::imperfections::{
        ErrorSpec, ScanErrors, Schedule, SensorErrors, reading_model,
    };
    use crate::model::instrument::Instrument;
    use crate::model::scan::Scan;
    use crate::model::sensor::{Calibration, Sensor};
    use EstimatorId::*;
    let e = SensorErrors {
        arw_deg_rt_h: 0.012,
        turn_on_bias_deg_h: 0.5,
        rrw_deg_h_rt_h: 0.01,
        bias_instability_deg_h: 0.05,
        correlation_time_s: 300.0,
        sf_random_ppm: 100.0,
        quantization_arcsec: 0.1,
        ..Default::default()
    };
    let l = Latitude::from_deg(61.0).unwrap();
    for (scan, ids, errors) in [
        (
            Scan::ring(8, true).unwrap(),
            &[LsqAz, LsqLat, GlsLat][..],
            e,
        ),
        (
            Scan::ring(8, true).unwrap(),
            &[LsqAz, LsqLat],
            SensorErrors::default(),
        ),
        (Scan::paper(), &[Eq7, Eq9, SixLat, LsqLat], e),
        (Scan::paper(), &[Eq7, Eq9], e),
    ] {
        let s = Sensor::new(50.0, -1.3).unwrap();
        let ins = Instrument::single(s, scan);
        let sch = Schedule::uniform(ins.n_readings(), 30.0, 5.0).unwrap();
        let spec = ErrorSpec {
            noise_rad_s: 0.01 * DEG_PER_H,
            sensor: &errors,
            scan: &ScanErrors::default(),
            schedule: &sch,
        };
        let model = reading_model(&ins, l, 140.0, &spec).unwrap();
        let cov = model.covariance().dense();
        let cal = Calibration::perfect(&s, l, 140.0);
        let cell = Cell {
            index: 3,
            lat: l,
            az_deg: 140.0,
            model,
            estimators: ids
                .iter()
                .map(|&id| Estimator::with_covariance(id, &ins, cal, &cov).unwrap())
                .collect(),
        };
        let k = FastKernel::for_cell(&cell).unwrap();
        let shifts = vec![1e-4; ids.len()];
        let truths = cell.truths();
        let job = Job {
            seed: 9,
            cell: 3,
            batch: 1,
            n: 8191,
            shifts: &shifts,
            truths: &truths,
        };
        let base = k.batch_on(Isa::BASELINE, &job);
        assert!(base.moments.iter().all(|m| m.n == 8191 && m.m2 > 0.0));
        for &isa in Isa::available() {
            let b = k.batch_on(isa, &job);
            assert_eq!(bits(&b.moments), bits(&base.moments), "{isa:?} {ids:?}");
            assert_eq!(b.undefined, base.undefined, "{isa:?}");
        }
    }
}

/// Against libm over all quadrants and many magnitudes: within a few ulp
/// (libm itself is within 1 ulp of the truth).
#[test]
fn atan2_matches_libm() {
    let mut x = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut worst: f64 = 0.0;
    for _ in 0..2_000_000 {
        let a = next();
        let b = next();
        let mag =
            |w: u64| 10f64.powi((w % 40) as i32 - 20) * ((w >> 8) as f64 / (1u64 << 56) as f64);
        let yv = if a & (1 << 63) != 0 { -mag(a) } else { mag(a) };
        let xv = if b & (1 << 63) != 0 { -mag(b) } else { mag(b) };
        let want = yv.atan2(xv);
        let got = atan2(yv, xv);
        let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
        worst = worst.max((got - want).abs() / ulp);
    }
    assert!(worst <= 4.0, "worst {worst} ulp");
    for (y, x) in [
        (0.0, 1.0),
        (1.0, 0.0),
        (-1.0, 0.0),
        (0.0, -1.0),
        (-0.0, -1.0),
        (1.0, 1.0),
        (-3.0, -3.0),
    ] {
        assert!(
            (atan2(y, x) - f64::atan2(y, x)).abs() <= 2.0 * f64::EPSILON,
            "{y} {x}"
        );
    }
}
