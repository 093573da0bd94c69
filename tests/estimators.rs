//! Properties of the estimators: exact invariances, identities between the
//! closed forms and least squares, the literal-arctg failure and the
//! first-order systematic errors of the calibrated estimators.

use crate::common;

use gyrolat::estimators::{Estimator, EstimatorId, SetupError, Undefined};
use gyrolat::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S as U, Latitude, wrap_pi};
use gyrolat::model::instrument::{Instrument, MountedSensor};
use gyrolat::model::scan::{PaperPosition::*, Position, Scan};
use gyrolat::model::sensor::{Calibration, CalibrationErrors, Sensor};
use proptest::prelude::*;

const INVARIANT: [EstimatorId; 6] = [
    EstimatorId::Eq5,
    EstimatorId::Eq7,
    EstimatorId::Eq9,
    EstimatorId::SixLat,
    EstimatorId::LsqAz,
    EstimatorId::LsqLat,
];

fn setup(bias_deg_h: f64, k: f64, scan: Scan) -> (Sensor, Instrument) {
    let s = Sensor::new(bias_deg_h, k).unwrap();
    (s, Instrument::single(s, scan))
}

/// Errors of every estimator in `ids` on noise-free readings.
fn errors(ids: &[EstimatorId], ins: &Instrument, cal: Calibration, lat: f64, az: f64) -> Vec<f64> {
    let lat = Latitude::from_deg(lat).unwrap();
    let u = ins.readings(lat, az);
    ids.iter()
        .map(|&id| {
            Estimator::new(id, ins, cal)
                .unwrap()
                .error_at(&u, lat, az)
                .unwrap()
        })
        .collect()
}

fn scale_factor() -> impl Strategy<Value = f64> {
    prop_oneof![0.01f64..100.0, -100.0f64..-0.01]
}

proptest! {
    #![proptest_config(common::proptest_config(2000))]

    /// (5), (7), (9), the six-position latitude and least squares return the
    /// truth for any U0 and k ≠ 0 (of known polarity).
    ///
    /// The bound is 1e-12 rad plus the rounding of the readings themselves:
    /// a reading `U0 + kU(n·ω)` carries an absolute rounding error of about
    /// `ε·|U0|`, which the differences `U1 − U3` etc. cannot remove, and an
    /// azimuth divides it by `|k|U cos φ`. That is a limit of f64 readings,
    /// not of the estimators; for |U0| ≲ 10³·|k|U cos φ the 1e-12 term dominates.
    #[test]
    fn invariant_estimators_are_exact(
        u0_over_u in -1e4f64..1e4,
        k in scale_factor(),
        lat in -89.9f64..89.9,
        az in -720.0f64..720.0,
    ) {
        let (s, ins) = setup(u0_over_u * U / DEG_PER_H, k, Scan::paper());
        let l = Latitude::from_deg(lat).unwrap();
        let cal = Calibration::perfect(&s, l, az);
        let errs = errors(&INVARIANT, &ins, cal, lat, az);
        let rounding = 8.0 * f64::EPSILON * (u0_over_u.abs() + k.abs()) / k.abs();
        for (id, e) in INVARIANT.iter().zip(errs) {
            let cond = match id.quantity() {
                gyrolat::estimators::Quantity::Azimuth => 1.0 / lat.to_radians().cos(),
                gyrolat::estimators::Quantity::Latitude => 1.0,
            };
            let bound = 1e-12 + rounding * cond;
            prop_assert!(e.abs() <= bound, "{id}: error {e:e} > {bound:e}");
        }
    }

    /// Issue 16: `two_pos_az` returns |A| for any U0 and k ≠ 0 (believed k
    /// and φ exact), and `lsq_az` the truth over a horizontal ring of any
    /// size from 3 and over a cone, for any U0 and k. The bound is that of
    /// `invariant_estimators_are_exact`; for `two_pos_az` divided by
    /// |sin A|, the arccos's condition (A within 3° of 0° or 180° left out).
    #[test]
    fn two_position_and_level_least_squares_are_exact(
        u0_over_u in -1e4f64..1e4,
        k in scale_factor(),
        lat in -89.0f64..89.0,
        az in -720.0f64..720.0,
        n in 3usize..13,
        elev in -60.0f64..60.0,
    ) {
        let a = az.to_radians();
        prop_assume!(a.sin().abs() > 0.05);
        let rounding = 8.0 * f64::EPSILON * (u0_over_u.abs() + k.abs()) / k.abs();
        let cond = 1.0 / lat.to_radians().cos();
        let l = Latitude::from_deg(lat).unwrap();
        let (s, ins) = setup(u0_over_u * U / DEG_PER_H, k, Scan::paper_subset(&[P1, P3]));
        let cal = Calibration::perfect(&s, l, az);
        let est = Estimator::new(EstimatorId::TwoPosAz, &ins, cal)
            .unwrap()
            .evaluate(&ins.readings(l, az))
            .unwrap();
        let want = wrap_pi(a).abs();
        let bound = 1e-12 + rounding * cond / a.sin().abs();
        prop_assert!((est - want).abs() <= bound, "two_pos_az: {est} vs {want}");
        for scan in [Scan::ring(n, false).unwrap(), Scan::cone(n, elev).unwrap()] {
            let (s, ins) = setup(u0_over_u * U / DEG_PER_H, k, scan);
            let cal = Calibration::perfect(&s, l, az);
            let e = errors(&[EstimatorId::LsqAz], &ins, cal, lat, az)[0];
            let bound = 1e-12 + rounding * cond / elev.to_radians().cos();
            prop_assert!(e.abs() <= bound, "lsq_az on {n} at {elev}°: {e:e} > {bound:e}");
        }
    }

    /// No estimator panics or returns a NaN, whatever the readings
    /// (generalised least squares bound with unequal variances).
    #[test]
    fn estimators_are_total(u in proptest::collection::vec(prop_oneof![
        Just(0.0), Just(1.0), Just(-1.0), -1e3f64..1e3, Just(f64::MIN_POSITIVE)], 6)) {
        let (s, ins) = setup(0.0, 1.0, Scan::paper());
        let l = Latitude::from_deg(10.0).unwrap();
        let cov = nalgebra::DMatrix::from_fn(6, 6, |i, j| if i == j { 1.0 + i as f64 } else { 0.1 });
        for id in common::on_paper_scan() {
            let e = Estimator::with_covariance(id, &ins, Calibration::perfect(&s, l, 0.0), &cov).unwrap();
            if let Ok(v) = e.evaluate(&u) {
                prop_assert!(v.is_finite(), "{id} gave {v}");
            }
        }
    }

    /// Least squares over the six positions is (5) and the six-position
    /// latitude; over 1, 3, 4, 5 it is (7) and (9) — on any readings.
    #[test]
    fn least_squares_reproduces_the_closed_forms(
        noise in proptest::collection::vec(-1.0f64..1.0, 6),
        lat in -80.0f64..80.0,
        az in -180.0f64..180.0,
    ) {
        let l = Latitude::from_deg(lat).unwrap();
        for (scan, pairs) in [
            (Scan::paper(), [(EstimatorId::LsqAz, EstimatorId::Eq5), (EstimatorId::LsqLat, EstimatorId::SixLat)]),
            (Scan::paper_subset(&[P1, P3, P4, P5]), [(EstimatorId::LsqAz, EstimatorId::Eq7), (EstimatorId::LsqLat, EstimatorId::Eq9)]),
        ] {
            let (s, ins) = setup(30.0, 1.7, scan);
            let cal = Calibration::perfect(&s, l, az);
            let mut u = ins.readings(l, az);
            for (x, n) in u.iter_mut().zip(&noise) {
                *x += 0.05 * U * n;
            }
            for (a, b) in pairs {
                let ea = Estimator::new(a, &ins, cal).unwrap().evaluate(&u).unwrap();
                let eb = Estimator::new(b, &ins, cal).unwrap().evaluate(&u).unwrap();
                prop_assert!(wrap_pi(ea - eb).abs() < 1e-12, "{a} {ea} vs {b} {eb}");
            }
        }
    }
}

#[test]
fn done_when_point_37_123_is_exact_in_every_quadrant_and_hemisphere() {
    // Issue 2: noise 0, bias 500 °/h, k = 2.5: |error| ≤ 1e-9° for (5), (7), (9).
    let ids = [EstimatorId::Eq5, EstimatorId::Eq7, EstimatorId::Eq9];
    for lat in [37.0, -37.0] {
        for az in [123.0, 33.0, -57.0, -147.0, 213.0] {
            let (s, ins) = setup(500.0, 2.5, Scan::paper());
            let cal = Calibration::perfect(&s, Latitude::from_deg(lat).unwrap(), az);
            for (id, e) in ids.iter().zip(errors(&ids, &ins, cal, lat, az)) {
                assert!(e.to_degrees().abs() <= 1e-9, "{id} at {lat} {az}: {e:e}");
            }
        }
    }
}

#[test]
fn literal_arctg_is_180_degrees_off_and_turns_latitude_over() {
    let (s, ins) = setup(20.0, 1.3, Scan::paper());
    for (az, wrong) in [
        (30.0, false),
        (-60.0, false),
        (100.0, true),
        (-135.0, true),
        (250.0, true),
    ] {
        let lat = 40.0;
        let l = Latitude::from_deg(lat).unwrap();
        let cal = Calibration::perfect(&s, l, az);
        let e = errors(
            &[
                EstimatorId::Eq7Arctg,
                EstimatorId::Eq8Arctg,
                EstimatorId::Eq8Eq7,
            ],
            &ins,
            cal,
            lat,
            az,
        );
        if wrong {
            assert!(
                (e[0].abs() - std::f64::consts::PI).abs() < 1e-12,
                "A={az}: {}",
                e[0]
            );
            // φ̂ = −φ, so the error is −2φ.
            assert!((e[1] + 2.0 * l.rad()).abs() < 1e-12, "A={az}: {}", e[1]);
        } else {
            assert!(e[0].abs() < 1e-12 && e[1].abs() < 1e-12);
        }
        assert!(e[2].abs() < 1e-12, "(8) with atan2 (7) is right everywhere");
    }
}

#[test]
fn eq8_with_eq7_is_eq9() {
    let (s, ins) = setup(20.0, 1.3, Scan::paper());
    let l = Latitude::from_deg(-25.0).unwrap();
    let cal = Calibration::perfect(&s, l, 160.0);
    let mut u = ins.readings(l, 160.0);
    u[0] += 0.01 * U;
    u[3] -= 0.02 * U;
    let a = Estimator::new(EstimatorId::Eq8Eq7, &ins, cal)
        .unwrap()
        .evaluate(&u)
        .unwrap();
    let b = Estimator::new(EstimatorId::Eq9, &ins, cal)
        .unwrap()
        .evaluate(&u)
        .unwrap();
    assert!((a - b).abs() < 1e-14);
}

/// Eq. (2) and (4) with a wrong calibration: the exact error against the
/// first-order formulas in their doc comments. The residual must shrink
/// quadratically with the calibration error, which pins the linear term.
#[test]
fn calibrated_estimators_have_the_first_order_systematic_error() {
    let (s, ins) = setup(20.0, 1.3, Scan::paper());
    let (lat, az) = (35.0f64, 70.0f64);
    let l = Latitude::from_deg(lat).unwrap();
    let (phi, a) = (lat.to_radians(), az.to_radians());
    let ku = s.scale_factor() * U;
    for scale in [1e-3, 1e-4] {
        let d = CalibrationErrors {
            bias_deg_h: 0.3 * scale * U / DEG_PER_H,
            scale_factor_ppm: 0.7 * scale * 1e6,
            lat_deg: (0.2 * scale).to_degrees(),
            az_deg: 0.0,
        };
        let (db, eps, dphi) = (0.3 * scale * U, 0.7 * scale, 0.2 * scale);
        let cal = Calibration::with_errors(&s, l, az, &d).unwrap();
        let e = errors(&[EstimatorId::Eq2, EstimatorId::Eq4], &ins, cal, lat, az);
        let lin2 = (db / (ku * phi.cos()) + a.cos() * (eps - phi.tan() * dphi)) / a.sin();
        let lin4 = -(db / ku + phi.sin() * eps) / phi.cos();
        // Second-order remainder: O(scale²) with an O(1) constant.
        assert!(
            (e[0] - lin2).abs() < 5.0 * scale * scale,
            "eq2 {scale}: {} vs {lin2}",
            e[0]
        );
        assert!(
            (e[1] - lin4).abs() < 5.0 * scale * scale,
            "eq4 {scale}: {} vs {lin4}",
            e[1]
        );
        assert!(lin2.abs() > 100.0 * scale * scale && lin4.abs() > 100.0 * scale * scale);
    }
}

/// `two_pos_az`: the same first-order systematic error test as (2)'s,
/// `δA = cos A·(Δk/k − tan φ·Δφ)/sin A`, and no effect of a zero-offset
/// error (it cancels in U1 − U3); in all four quadrants of A ∈ (0°, 180°)
/// and its mirror, both hemispheres.
#[test]
fn two_position_azimuth_has_the_first_order_systematic_error() {
    let (s, ins) = setup(20.0, 1.3, Scan::paper_subset(&[P1, P3]));
    for (lat, az) in [
        (35.0f64, 70.0f64),
        (-48.0, 130.0),
        (12.0, -110.0),
        (-60.0, -35.0),
    ] {
        let l = Latitude::from_deg(lat).unwrap();
        let (phi, a) = (lat.to_radians(), az.to_radians());
        for scale in [1e-3, 1e-4] {
            let d = CalibrationErrors {
                bias_deg_h: 0.3 * scale * U / DEG_PER_H,
                scale_factor_ppm: 0.7 * scale * 1e6,
                lat_deg: (0.2 * scale).to_degrees(),
                az_deg: 0.0,
            };
            let (eps, dphi) = (0.7 * scale, 0.2 * scale);
            let cal = Calibration::with_errors(&s, l, az, &d).unwrap();
            let truth = Calibration::perfect(&s, l, az);
            let e = errors(&[EstimatorId::TwoPosAz], &ins, cal, lat, az)[0];
            let own = errors(&[EstimatorId::TwoPosAz], &ins, truth, lat, az)[0];
            // The estimate is |A|: for A < 0 it is −A, and its change is −δA.
            let lin = a.signum() * (a.cos() * (eps - phi.tan() * dphi)) / a.sin();
            assert!(
                (e - own - lin).abs() < 5.0 * scale * scale,
                "({lat}, {az}) {scale}: {} vs {lin}",
                e - own
            );
            assert!(lin.abs() > 100.0 * scale * scale);
        }
    }
}

/// `two_pos_az` returns |A| (in [0°, 180°]) like (2), and sees no zero
/// offset.
#[test]
fn two_position_azimuth_cannot_tell_a_from_minus_a() {
    let (s, ins) = setup(-3000.0, 1.3, Scan::paper_subset(&[P1, P3]));
    let l = Latitude::from_deg(-25.0).unwrap();
    for (az, want) in [(-40.0, 40.0), (220.0, 140.0), (130.0, 130.0)] {
        let u = ins.readings(l, az);
        let e =
            Estimator::new(EstimatorId::TwoPosAz, &ins, Calibration::perfect(&s, l, az)).unwrap();
        let got = e.evaluate(&u).unwrap().to_degrees();
        assert!((got - want).abs() < 1e-9, "A = {az}: {got}");
    }
}

#[test]
fn eq2_cannot_tell_a_from_minus_a() {
    let (s, ins) = setup(20.0, 1.3, Scan::paper());
    let l = Latitude::from_deg(10.0).unwrap();
    let u = ins.readings(l, -40.0);
    let e = Estimator::new(EstimatorId::Eq2, &ins, Calibration::perfect(&s, l, -40.0)).unwrap();
    assert!((e.evaluate(&u).unwrap().to_degrees() - 40.0).abs() < 1e-9);
}

#[test]
fn general_scans_and_degenerate_ones() {
    let lat = 52.0;
    let l = Latitude::from_deg(lat).unwrap();
    let (s, ins) = setup(-300.0, 0.8, Scan::ring(8, true).unwrap());
    let cal = Calibration::perfect(&s, l, 200.0);
    for e in errors(
        &[EstimatorId::LsqAz, EstimatorId::LsqLat],
        &ins,
        cal,
        lat,
        200.0,
    ) {
        assert!(e.abs() < 1e-12);
    }
    // A cone plus up: not coplanar, determined.
    let mut p = Scan::cone(6, 30.0).unwrap().positions().to_vec();
    p.push(Position::new(0.0, 90.0).unwrap());
    let (s, ins) = setup(10.0, 1.0, Scan::new(p).unwrap());
    let cal = Calibration::perfect(&s, l, 10.0);
    for e in errors(
        &[EstimatorId::LsqAz, EstimatorId::LsqLat],
        &ins,
        cal,
        lat,
        10.0,
    ) {
        assert!(e.abs() < 1e-12);
    }
    // A cone alone, or horizontal positions alone, lie on one plane: the
    // azimuth alone (issue 16), and a latitude refused with why.
    for scan in [Scan::cone(6, 30.0).unwrap(), Scan::ring(8, false).unwrap()] {
        let (s, ins) = setup(10.0, 1.0, scan);
        let cal = Calibration::perfect(&s, l, 10.0);
        let e = Estimator::new(EstimatorId::LsqLat, &ins, cal);
        assert_eq!(e, Err(SetupError::NeedsElevations(EstimatorId::LsqLat)));
        let m = e.unwrap_err().to_string();
        assert!(
            m.contains("lsq_lat") && m.contains("tilted, up or down"),
            "{m}"
        );
        let u = ins.readings(l, 10.0);
        let az = Estimator::new(EstimatorId::LsqAz, &ins, cal).unwrap();
        assert!(az.error_at(&u, l, 10.0).unwrap().abs() < 1e-12);
    }
    // Two azimuths at one elevation do not determine the horizontal rate.
    let (s, ins) = setup(10.0, 1.0, Scan::paper_subset(&[P1, P3]));
    let cal = Calibration::perfect(&s, l, 10.0);
    assert_eq!(
        Estimator::new(EstimatorId::LsqAz, &ins, cal),
        Err(SetupError::Degenerate(EstimatorId::LsqAz))
    );
    // The closed forms need their positions.
    let (s, ins) = setup(10.0, 1.0, Scan::paper_subset(&[P1, P3, P4, P5]));
    let cal = Calibration::perfect(&s, l, 10.0);
    assert!(matches!(
        Estimator::new(EstimatorId::Eq5, &ins, cal),
        Err(SetupError::MissingPosition { position: 2, .. })
    ));
}

#[test]
fn azimuth_is_undefined_at_the_poles() {
    let (s, ins) = setup(10.0, 1.0, Scan::paper());
    for lat in [90.0, -90.0] {
        let l = Latitude::from_deg(lat).unwrap();
        let u = ins.readings(l, 0.0);
        let cal = Calibration::perfect(&s, l, 0.0);
        let az = Estimator::new(EstimatorId::Eq7, &ins, cal).unwrap();
        assert_eq!(az.error_at(&u, l, 0.0), Err(Undefined::Pole));
        let la = Estimator::new(EstimatorId::Eq9, &ins, cal).unwrap();
        assert!(la.error_at(&u, l, 0.0).unwrap().abs() < 1e-12);
    }
}

#[test]
fn several_sensors_each_with_its_own_bias_and_scale_factor() {
    let s0 = Sensor::new(120.0, 1.3).unwrap();
    let s1 = Sensor::new(-45.0, 0.6).unwrap();
    let s2 = Sensor::new(7.0, 2.1).unwrap();
    let ins = Instrument::new(
        vec![
            MountedSensor::primary(s0),
            MountedSensor::mounted(s1, 90.0, 0.0).unwrap(),
            MountedSensor::mounted(s2, 0.0, 90.0).unwrap(),
        ],
        Scan::paper(),
    )
    .unwrap();
    for (lat, az) in [(48.0, 15.0), (-33.0, -120.0), (5.0, 179.0)] {
        let cal = Calibration::perfect(&s0, Latitude::from_deg(lat).unwrap(), az);
        for e in errors(
            &[EstimatorId::LsqAz, EstimatorId::LsqLat, EstimatorId::Eq9],
            &ins,
            cal,
            lat,
            az,
        ) {
            assert!(e.abs() < 1e-11, "{lat} {az}: {e:e}");
        }
    }
}

/// Regression: readings off the model (noise) for which Gauss–Newton's
/// steps hover at the rounding floor, 1.4e-15–2.7e-15 of |p|, and never
/// reach the 1e-15 stopping rule. Least squares converged there and must
/// give an estimate, not `Degenerate` (found by the second-derivative
/// proptest in tests/analytic.rs at φ = 73.85°, A = 137.04°).
#[test]
fn gauss_newton_at_the_rounding_floor_converges() {
    let s0 = Sensor::new(50.0, 1.3).unwrap();
    let ins = Instrument::new(
        vec![
            MountedSensor::primary(s0),
            MountedSensor::mounted(Sensor::new(-20.0, 0.7).unwrap(), 90.0, 0.0).unwrap(),
        ],
        Scan::paper(),
    )
    .unwrap();
    let (lat, az) = (73.8529775124112, 137.04019875956382);
    let dir = [
        0.5813519000062801,
        -0.17851086936156257,
        -0.9028589164222394,
        0.6419940082968695,
        0.37923905150697457,
        0.15110841142932194,
        -0.49850624188506226,
        -0.6378431964583378,
        -0.8598807704193002,
        -0.6370770144974063,
        -0.5753505797713775,
        -0.6133447140213317,
    ];
    let l = Latitude::from_deg(lat).unwrap();
    let u: Vec<f64> = ins
        .readings(l, az)
        .iter()
        .zip(dir)
        .map(|(x, d)| x + 2e-3 * d * 1.3 * U)
        .collect();
    let e = Estimator::new(EstimatorId::LsqAz, &ins, Calibration::perfect(&s0, l, az)).unwrap();
    let a = e.evaluate(&u).expect("converged at the rounding floor");
    // Within the perturbation's effect of the truth (2e-3 kU on readings
    // of size kU cos φ ≈ 0.28 kU).
    assert!((wrap_pi(a - az.to_radians())).abs() < 0.05, "{a}");
}

/// Generalised least squares (issue 16 item 4): `gls_*` weigh by the
/// inverse of the readings' covariance that the cell's error model implies.
mod gls {
    use super::*;
    use gyrolat::model::imperfections::{ErrorSpec, ScanErrors, SensorErrors, reading_model};
    use gyrolat::model::schedule::Schedule;
    use gyrolat::propagation;
    use nalgebra::DMatrix;

    /// Both hemispheres, all four azimuth quadrants.
    pub const POINTS: [(f64, f64); 8] = [
        (47.0, 30.0),
        (47.0, 120.0),
        (-33.0, -150.0),
        (-33.0, -60.0),
        (8.0, 200.0),
        (-61.0, 300.0),
        (21.0, 95.0),
        (-12.0, 175.0),
    ];

    /// The covariance a cell's error model implies for `ins` with dwells
    /// `dwell_s` (one per position) and sensor errors `errors`.
    pub fn model_cov(
        ins: &Instrument,
        l: Latitude,
        az: f64,
        errors: &SensorErrors,
        dwell_s: &[f64],
    ) -> DMatrix<f64> {
        let n = dwell_s.len();
        let schedule = Schedule::new(dwell_s.to_vec(), 10.0, (0..n).collect()).unwrap();
        reading_model(
            ins,
            l,
            az,
            &ErrorSpec {
                noise_rad_s: 0.0,
                sensor: errors,
                scan: &ScanErrors::default(),
                schedule: &schedule,
            },
        )
        .unwrap()
        .covariance()
        .dense()
    }

    fn arw(n: f64) -> SensorErrors {
        SensorErrors {
            arw_deg_rt_h: n,
            ..SensorErrors::default()
        }
    }

    /// The two fits of `quantity`, ordinary and generalised.
    fn pair(q: gyrolat::estimators::Quantity) -> (EstimatorId, EstimatorId) {
        match q {
            gyrolat::estimators::Quantity::Azimuth => (EstimatorId::LsqAz, EstimatorId::GlsAz),
            gyrolat::estimators::Quantity::Latitude => (EstimatorId::LsqLat, EstimatorId::GlsLat),
        }
    }

    /// Equal dwells and white noise only (angle random walk, and a plain
    /// per-reading σ): Σ = σ²I, so GLS is OLS. Both the estimate on noisy
    /// readings and the first-order σ agree to rounding: 1e-12 rad and a
    /// relative 1e-10 (the two matrices are computed by different routes,
    /// normal equations against Cholesky whitening, each good to ~1e-15
    /// relative at these condition numbers). Deterministic: no confidence level.
    #[test]
    fn with_equal_dwells_and_white_noise_gls_is_lsq() {
        let scans = [
            ("paper", Scan::paper()),
            ("8+2 ring", Scan::ring(8, true).unwrap()),
            ("horizontal ring 8", Scan::ring(8, false).unwrap()),
        ];
        let mut checked = 0;
        for (name, scan) in scans {
            let (s, ins) = setup(40.0, 1.3, scan);
            let m = ins.n_readings();
            for (lat, az) in POINTS {
                let l = Latitude::from_deg(lat).unwrap();
                let cal = Calibration::perfect(&s, l, az);
                let covs = [
                    model_cov(&ins, l, az, &arw(0.01), &vec![120.0; m]),
                    DMatrix::identity(m, m) * (1e-3 * 1.3 * U).powi(2),
                ];
                let u0 = ins.readings(l, az);
                // A fixed, reading-sized perturbation ("noise").
                let u: Vec<f64> = u0
                    .iter()
                    .enumerate()
                    .map(|(r, x)| x + 2e-3 * 1.3 * U * ((r as f64 * 1.7).sin()))
                    .collect();
                for q in [
                    gyrolat::estimators::Quantity::Azimuth,
                    gyrolat::estimators::Quantity::Latitude,
                ] {
                    let (o, g) = pair(q);
                    let Ok(ols) = Estimator::new(o, &ins, cal) else {
                        // The latitude of a horizontal ring: refused by both.
                        assert_eq!(
                            Estimator::with_covariance(g, &ins, cal, &covs[0]),
                            Err(SetupError::NeedsElevations(g))
                        );
                        continue;
                    };
                    for cov in &covs {
                        let gls = Estimator::with_covariance(g, &ins, cal, cov).unwrap();
                        let (a, b) = (ols.evaluate(&u).unwrap(), gls.evaluate(&u).unwrap());
                        assert!(
                            (a - b).abs() < 1e-12,
                            "{name} {g} ({lat}, {az}): {a} vs {b}"
                        );
                        let so = propagation::first_order_cov(&ols, &ols, &u0, &cov.clone().into())
                            .unwrap()
                            .sqrt();
                        let sg = propagation::first_order_cov(&gls, &gls, &u0, &cov.clone().into())
                            .unwrap()
                            .sqrt();
                        assert!(
                            ((so - sg) / so).abs() < 1e-10,
                            "{name} {g} ({lat}, {az}): σ {so:e} vs {sg:e}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 8 * 2 * (2 + 2 + 1));
    }

    /// Unequal dwells on an 8 + 2 ring (angle random walk: σ_r = N/√T_r):
    /// GLS's first-order σ is strictly below OLS's, for the azimuth and the
    /// latitude, and equals the Gauss–Markov bound `√(gᵀ(AᵀΣ⁻¹A)⁻¹g)`
    /// computed independently here (Σ inverted directly, `g` the gradient of
    /// `A = atan2(−w_y, w_x)` or `φ = atan2(w_z, |w_h|)` in `(U0, w)`), to a
    /// relative 1e-9. With a rate random walk on top (correlated readings)
    /// GLS is still below OLS. Deterministic: no confidence level.
    #[test]
    fn with_unequal_dwells_gls_has_the_smaller_sigma() {
        let (s, ins) = setup(40.0, 1.3, Scan::ring(8, true).unwrap());
        let dwell = [
            60.0, 240.0, 60.0, 120.0, 30.0, 240.0, 90.0, 60.0, 300.0, 45.0,
        ];
        let dirs = ins.directions();
        let a = DMatrix::from_fn(10, 4, |r, c| if c == 0 { 1.0 } else { dirs[r][c - 1] });
        let rrw = SensorErrors {
            arw_deg_rt_h: 0.01,
            rrw_deg_h_rt_h: 0.5,
            ..SensorErrors::default()
        };
        let mut ratios = Vec::new();
        for (lat, az) in POINTS {
            let l = Latitude::from_deg(lat).unwrap();
            let cal = Calibration::perfect(&s, l, az);
            let u0 = ins.readings(l, az);
            for (errors, check_bound) in [(arw(0.01), true), (rrw, false)] {
                let cov = model_cov(&ins, l, az, &errors, &dwell);
                // Independent: x̂ = (U0, w) has covariance (AᵀΣ⁻¹A)⁻¹.
                let p = (a.transpose() * cov.clone().try_inverse().unwrap() * &a)
                    .try_inverse()
                    .unwrap();
                let w = [
                    1.3 * U * l.rad().cos() * az.to_radians().cos(),
                    -1.3 * U * l.rad().cos() * az.to_radians().sin(),
                    1.3 * U * l.rad().sin(),
                ];
                let h2 = w[0] * w[0] + w[1] * w[1];
                let n2 = h2 + w[2] * w[2];
                let g_az = [0.0, w[1] / h2, -w[0] / h2, 0.0];
                let g_lat = [
                    0.0,
                    -w[0] * w[2] / (h2.sqrt() * n2),
                    -w[1] * w[2] / (h2.sqrt() * n2),
                    h2.sqrt() / n2,
                ];
                for (q, g) in [
                    (gyrolat::estimators::Quantity::Azimuth, g_az),
                    (gyrolat::estimators::Quantity::Latitude, g_lat),
                ] {
                    let (o, gid) = pair(q);
                    let ols = Estimator::new(o, &ins, cal).unwrap();
                    let gls = Estimator::with_covariance(gid, &ins, cal, &cov).unwrap();
                    let so = propagation::first_order_cov(&ols, &ols, &u0, &cov.clone().into())
                        .unwrap()
                        .sqrt();
                    let sg = propagation::first_order_cov(&gls, &gls, &u0, &cov.clone().into())
                        .unwrap()
                        .sqrt();
                    assert!(
                        sg < so * (1.0 - 1e-6),
                        "{gid} ({lat}, {az}): {sg:e} !< {so:e}"
                    );
                    if check_bound {
                        let gv = nalgebra::DVector::from_row_slice(&g);
                        let bound = (gv.transpose() * &p * &gv)[(0, 0)].sqrt();
                        assert!(
                            ((sg - bound) / bound).abs() < 1e-9,
                            "{gid} ({lat}, {az}): {sg:e} vs bound {bound:e}"
                        );
                    }
                    ratios.push((gid, check_bound, sg / so));
                }
            }
        }
        for (id, white, r) in ratios.iter().take(4) {
            eprintln!(
                "{id} (white {white}) at {:?}: gls/ols σ = {r:.4}",
                POINTS[0]
            );
        }
    }

    proptest! {
        #![proptest_config(common::proptest_config(1000))]

        /// `gls_*` return the truth on noise-free readings for any U0, any
        /// k ≠ 0 and any positive-definite covariance (here unequal
        /// variances plus a random rank-one correlation, as a common bias
        /// gives), on the paper scan, an 8 + 2 ring and (azimuth) a
        /// horizontal ring: a fixed linear map that reproduces `(U0, w)`
        /// exactly from exact readings. Bound as for the invariant
        /// estimators, 1e-12 rad plus the readings' rounding, which the
        /// weighted map amplifies by its rows' 1-norm ‖c‖₁ (computed here
        /// independently from `(AᵀΣ⁻¹A)⁻¹AᵀΣ⁻¹`), and the rounding of the map
        /// itself, whose rows for `w` sum to zero only to `ε·κ·‖c‖₁` (κ the
        /// condition number of `AᵀΣ⁻¹A`) and so leak `U0`:
        /// `8ε(|U0| + |k|U)(1 + κ)‖c‖₁/(|k|U)`, over cos φ for the azimuth.
        /// (Without κ: 4.0e-12 rad against 3.5e-12 at U0 = −6973 U, k = 19.8.)
        /// Deterministic per case: no confidence level.
        #[test]
        fn gls_is_exact_for_any_bias_scale_factor_and_covariance(
            u0_over_u in -1e4f64..1e4,
            k in scale_factor(),
            lat in -80.0f64..80.0,
            az in -180.0f64..180.0,
            var in proptest::collection::vec(0.1f64..10.0, 10),
            corr in proptest::collection::vec(-1.0f64..1.0, 10),
            scan in 0usize..3,
        ) {
            let scan = [Scan::paper(), Scan::ring(8, true).unwrap(), Scan::ring(8, false).unwrap()][scan].clone();
            let (s, ins) = setup(u0_over_u * U / DEG_PER_H, k, scan);
            let m = ins.n_readings();
            let cov = DMatrix::from_fn(m, m, |i, j| {
                corr[i] * corr[j] + if i == j { var[i] } else { 0.0 }
            }) * (1e-3 * k * U).powi(2);
            let l = Latitude::from_deg(lat).unwrap();
            let cal = Calibration::perfect(&s, l, az);
            let u = ins.readings(l, az);
            let dirs = ins.directions();
            let cols = if dirs.iter().all(|d| d[2] == 0.0) { 3 } else { 4 };
            let a = DMatrix::from_fn(m, cols, |r, c| if c == 0 { 1.0 } else { dirs[r][c - 1] });
            let wi = cov.clone().try_inverse().unwrap();
            let normal = a.transpose() * &wi * &a;
            let sv = normal.clone().svd(false, false).singular_values;
            let kappa = sv.max() / sv.min();
            let c = normal.try_inverse().unwrap() * a.transpose() * &wi;
            let l1 = (1..cols)
                .map(|row| (0..m).map(|r| c[(row, r)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let rounding = 8.0 * f64::EPSILON * (u0_over_u.abs() + k.abs()) * (1.0 + kappa) * l1 / k.abs();
            for id in [EstimatorId::GlsAz, EstimatorId::GlsLat] {
                let cond = match id.quantity() {
                    gyrolat::estimators::Quantity::Azimuth => 1.0 / lat.to_radians().cos(),
                    gyrolat::estimators::Quantity::Latitude => 1.0,
                };
                let tol = 1e-12 + rounding * cond;
                match Estimator::with_covariance(id, &ins, cal, &cov) {
                    Ok(e) => {
                        let err = e.error_at(&u, l, az).unwrap();
                        prop_assert!(err.abs() < tol, "{id}: {err:e} (tol {tol:e})");
                    }
                    Err(e) => prop_assert_eq!(e, SetupError::NeedsElevations(id)),
                }
            }
        }
    }

    /// How GLS is bound: it needs the covariance; a zero one (no random
    /// error) weighs equally; one not positive definite is refused.
    #[test]
    fn binding_needs_a_usable_covariance() {
        let (s, ins) = setup(40.0, 1.3, Scan::paper());
        let l = Latitude::from_deg(45.0).unwrap();
        let cal = Calibration::perfect(&s, l, 30.0);
        assert_eq!(
            Estimator::new(EstimatorId::GlsAz, &ins, cal),
            Err(SetupError::NeedsCovariance(EstimatorId::GlsAz))
        );
        let zero = DMatrix::zeros(6, 6);
        let u: Vec<f64> = ins
            .readings(l, 30.0)
            .iter()
            .enumerate()
            .map(|(r, x)| x + 1e-3 * U * (r as f64).cos())
            .collect();
        let g = Estimator::with_covariance(EstimatorId::GlsLat, &ins, cal, &zero).unwrap();
        let o = Estimator::new(EstimatorId::LsqLat, &ins, cal).unwrap();
        assert_eq!(g.evaluate(&u), o.evaluate(&u));
        let mut singular = DMatrix::zeros(6, 6);
        singular[(0, 0)] = 1.0;
        assert_eq!(
            Estimator::with_covariance(EstimatorId::GlsAz, &ins, cal, &singular),
            Err(SetupError::Covariance(EstimatorId::GlsAz))
        );
    }
}
