//! Analytic propagation against independent closed forms, finite
//! differences and seeded Monte Carlo.

use crate::common;

use std::sync::Arc;

use common::closed_forms as cf;
use gyrolat::engine::{Cell, Control, KernelChoice, WhiteNoise};
use gyrolat::estimators::{Estimator, EstimatorId};
use gyrolat::model::covariance::Covariance;
use gyrolat::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S as U, Latitude};
use gyrolat::model::instrument::{Instrument, MountedSensor};
use gyrolat::model::scan::Scan;
use gyrolat::model::sensor::{Calibration, CalibrationErrors, Sensor};
use gyrolat::propagation::{self, published};
use proptest::prelude::*;

const K: f64 = 1.3;
const RATIO: f64 = 1e-3;

fn setup(scan: Scan, lat: f64, az: f64) -> (Instrument, Calibration, Vec<f64>, Latitude) {
    let s = Sensor::new(50.0, K).unwrap();
    let l = Latitude::from_deg(lat).unwrap();
    let ins = Instrument::single(s, scan);
    let u = ins.readings(l, az);
    (ins, Calibration::perfect(&s, l, az), u, l)
}

/// Binds `id` to `ins`; generalised least squares to a fixed covariance
/// with unequal variances and, for one sensor, correlations (several
/// sensors take a diagonal one), so that its weighting is not ordinary
/// least squares'; every other estimator as `Estimator::new`.
fn bind(id: EstimatorId, ins: &Instrument, cal: Calibration) -> Estimator {
    let m = ins.n_readings();
    let corr = if ins.sensors().len() == 1 { 0.2 } else { 0.0 };
    let cov = nalgebra::DMatrix::from_fn(m, m, |i, j| {
        (RATIO * K * U).powi(2) * (corr + if i == j { 1.0 + i as f64 } else { 0.0 })
    });
    Estimator::with_covariance(id, ins, cal, &cov).unwrap()
}

proptest! {
    #![proptest_config(common::proptest_config(300))]

    /// Dual-number gradients equal central differences for every estimator.
    /// Fourth-order differences, step h = 1e-5·kU: truncation ~h⁴·f⁽⁵⁾/30 and
    /// rounding ~ε·|f|/h are both far below 1e-6 of the gradient. (A plain
    /// central difference, truncation ~h²·f'''/6, exceeded 1e-6 for eq2 at
    /// φ = −72.6°, A = 171.2°, where acos is steep: a flaw of the difference,
    /// not of the gradient.)
    #[test]
    fn dual_gradients_equal_central_differences(
        lat in prop_oneof![-75.0f64..-5.0, 5.0f64..75.0],
        az in -180.0f64..180.0,
    ) {
        let a = az.to_radians();
        prop_assume!(a.cos().abs() > 0.15 && a.sin().abs() > 0.15);
        let (ins, cal, u, _) = setup(Scan::paper(), lat, az);
        let h = 1e-5 * K * U;
        for id in common::on_paper_scan() {
            let e = bind(id, &ins, cal);
            let g = propagation::gradient(&e, &u).unwrap();
            let scale = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for r in 0..u.len() {
                let at = |d: f64| {
                    let mut v = u.clone();
                    v[r] += d;
                    e.evaluate(&v).unwrap()
                };
                let fd = (8.0 * (at(h) - at(-h)) - (at(2.0 * h) - at(-2.0 * h))) / (12.0 * h);
                prop_assert!((fd - g[r]).abs() <= 1e-6 * scale, "{id} r{r}: dual {} fd {fd}", g[r]);
            }
        }
    }
}

/// First order by dual numbers equals the independent closed forms
/// (tests/common/closed_forms.rs) to rounding, at held-out points in both
/// hemispheres and all quadrants.
#[test]
fn first_order_equals_independent_closed_forms() {
    type F = fn(f64, f64) -> f64;
    let cases: [(EstimatorId, F); 8] = [
        (EstimatorId::Eq5, cf::sigma_eq5),
        (EstimatorId::Eq7, cf::sigma_eq7),
        (EstimatorId::Eq8, cf::sigma_eq8_supplied),
        (EstimatorId::Eq8Eq7, cf::sigma_eq8_eq7),
        (EstimatorId::Eq9, cf::sigma_eq9),
        (EstimatorId::SixLat, cf::sigma_six_lat),
        (EstimatorId::LsqAz, cf::sigma_lsq6_az),
        (EstimatorId::LsqLat, cf::sigma_lsq6_lat),
    ];
    for (lat, az) in [
        (37.3, 123.4),
        (-52.1, -33.3),
        (12.7, 211.0),
        (-71.9, 301.5),
        (3.3, -95.0),
    ] {
        let (ins, cal, u, _) = setup(Scan::paper(), lat, az);
        let sigma = vec![RATIO * K * U; u.len()];
        for (id, f) in cases {
            let e = Estimator::new(id, &ins, cal).unwrap();
            let lin = propagation::first_order_std(&e, &u, &sigma).unwrap() / RATIO;
            let want = f(lat.to_radians(), az.to_radians());
            assert!(
                (lin / want - 1.0).abs() < 1e-9,
                "{id} at ({lat}, {az}): {lin} vs {want}"
            );
        }
    }
}

/// Issue 16: first order of `two_pos_az` (on the paper's scan and on the
/// two-position scan 0°, 180°) and of `lsq_az` over horizontal rings of 3,
/// 5, 8 and 12 positions (no up, no down: the azimuth-only fit) equals the
/// closed forms of tests/common/closed_forms.rs to 1e-9 relative, at
/// held-out points in both hemispheres and all four azimuth quadrants.
#[test]
fn two_position_and_horizontal_ring_first_order_equals_closed_forms() {
    use gyrolat::model::scan::PaperPosition::*;
    let mut n = 0;
    for (lat, az) in [
        (37.3, 123.4),
        (-52.1, -33.3),
        (12.7, 211.0),
        (-71.9, 301.5),
        (3.3, -95.0),
        (64.0, 47.0),
    ] {
        let (p, a) = (f64::to_radians(lat), f64::to_radians(az));
        let mut cases: Vec<(Scan, EstimatorId, f64)> =
            [Scan::paper(), Scan::paper_subset(&[P1, P3])]
                .into_iter()
                .map(|s| (s, EstimatorId::TwoPosAz, cf::sigma_two_pos_az(p, a)))
                .collect();
        for m in [3, 5, 8, 12] {
            cases.push((
                Scan::ring(m, false).unwrap(),
                EstimatorId::LsqAz,
                cf::sigma_lsq_ring_az(m, p, a),
            ));
        }
        for (scan, id, want) in cases {
            let len = scan.len();
            let (ins, cal, u, _) = setup(scan, lat, az);
            let sigma = vec![RATIO * K * U; u.len()];
            let e = Estimator::new(id, &ins, cal).unwrap();
            let lin = propagation::first_order_std(&e, &u, &sigma).unwrap() / RATIO;
            assert!(
                (lin / want - 1.0).abs() < 1e-9,
                "{id} on {len} positions at ({lat}, {az}): {lin} vs {want}"
            );
            n += 1;
        }
    }
    assert_eq!(n, 6 * 6);
}

/// Issue 16: Monte Carlo σ against first order at σ_U/(kU) = 1e-3 for
/// `two_pos_az` over the two-position scan and `lsq_az` over a horizontal
/// ring of 8, at latitudes in both hemispheres and azimuths in all four
/// quadrants (kept 30° or more from 0° and 180°, where `two_pos_az`'s σ is
/// unbounded and first order fails first). 40 000 trials per cell, fixed
/// seed; each comparison fails by chance at |z| > 5 with p ≈ 6e-7, so over
/// the 64 the family-wise rate is below 4e-5. Also at least 85 % of the
/// plain 95 % intervals must cover first order: if first order is right the
/// count is Binomial(64, 0.95), below 55 with probability 0.12 %.
#[test]
fn two_position_and_horizontal_ring_match_monte_carlo() {
    use gyrolat::model::scan::PaperPosition::*;
    let s0 = Sensor::new(50.0, K).unwrap();
    let cases = [
        (
            "two-position",
            Instrument::single(s0, Scan::paper_subset(&[P1, P3])),
            EstimatorId::TwoPosAz,
        ),
        (
            "ring 8",
            Instrument::single(s0, Scan::ring(8, false).unwrap()),
            EstimatorId::LsqAz,
        ),
    ];
    let (mut n, mut covered, mut worst) = (0, 0, 0.0f64);
    let mut index = 0;
    for (name, ins, id) in &cases {
        for lat in [-63.0, -21.0, 8.0, 47.0] {
            for az in [-150.0, -120.0, -60.0, -30.0, 40.0, 75.0, 100.0, 145.0] {
                let l = Latitude::from_deg(lat).unwrap();
                let u = ins.readings(l, az);
                let sigma = vec![RATIO * K * U; u.len()];
                let cal = Calibration::perfect(&s0, l, az);
                let e = Estimator::new(*id, ins, cal).unwrap();
                let model = Arc::new(WhiteNoise::new(u.clone(), sigma.clone()));
                let cell = Cell::new(index, ins, l, az, model, cal, &[*id]).unwrap();
                index += 1;
                let r = cell
                    .run(16, 40_000, KernelChoice::General, &Control::default())
                    .unwrap();
                let st = &r.estimators[0];
                assert_eq!(st.undefined, 0, "{name} at ({lat}, {az})");
                let lin = propagation::first_order_std(&e, &u, &sigma).unwrap();
                let (lo, hi) = st.moments.std_ci95().unwrap();
                let se = (hi - lo) / (2.0 * 1.96);
                let z = (st.moments.std().unwrap() - lin) / se;
                assert!(z.abs() < 5.0, "{name} {id} at ({lat}, {az}): z = {z}");
                worst = worst.max(z.abs());
                n += 1;
                covered += usize::from(lo <= lin && lin <= hi);
            }
        }
    }
    eprintln!(
        "two-position and ring 8: {covered} of {n} intervals cover first order, largest |z| {worst:.2}"
    );
    assert_eq!(n, 2 * 4 * 8);
    assert!(
        covered as f64 >= 0.85 * n as f64,
        "covered {covered} of {n}"
    );
}

/// Least squares and (7)/(9) over positions 1, 3, 4, 5; correlation of (7) and (9).
#[test]
fn least_squares_first_order_and_correlation() {
    use gyrolat::model::scan::PaperPosition::*;
    for (lat, az) in [(41.0, -160.0), (-18.0, 75.0), (66.0, 200.0)] {
        let (ins, cal, u, _) = setup(Scan::paper_subset(&[P1, P3, P4, P5]), lat, az);
        let sigma = vec![RATIO * K * U; u.len()];
        let (p, a) = (lat.to_radians(), az.to_radians());
        for (id, want) in [
            (EstimatorId::LsqAz, cf::sigma_lsq4_az(p, a)),
            (EstimatorId::LsqLat, cf::sigma_lsq4_lat(p, a)),
            (EstimatorId::Eq7, cf::sigma_eq7(p, a)),
            (EstimatorId::Eq9, cf::sigma_eq9(p, a)),
        ] {
            let e = Estimator::new(id, &ins, cal).unwrap();
            let lin = propagation::first_order_std(&e, &u, &sigma).unwrap() / RATIO;
            assert!(
                (lin / want - 1.0).abs() < 1e-9,
                "{id} at ({lat}, {az}): {lin} vs {want}"
            );
        }
        let e7 = Estimator::new(EstimatorId::Eq7, &ins, cal).unwrap();
        let e9 = Estimator::new(EstimatorId::Eq9, &ins, cal).unwrap();
        let cov = Covariance::independent("white", &sigma);
        let c = propagation::first_order_cov(&e7, &e9, &u, &cov).unwrap();
        let corr = c
            / (propagation::first_order_cov(&e7, &e7, &u, &cov).unwrap()
                * propagation::first_order_cov(&e9, &e9, &u, &cov).unwrap())
            .sqrt();
        assert!(
            (corr - cf::corr_eq7_eq9(p, a)).abs() < 1e-9,
            "corr at ({lat}, {az}): {corr}"
        );
        assert!(
            corr.abs() > 0.05,
            "a point where the correlation is not trivially zero"
        );
    }
}

/// First order against seeded Monte Carlo at σ_U/(kU) = 1e-3 over latitudes
/// in both hemispheres and azimuths in all quadrants, for (5), (7), (8) with
/// a supplied and with an estimated A, (9), the six-position latitude and
/// least squares over the six positions, an 8+2 ring and two sensors.
///
/// Each comparison: is first order inside the 95 % interval? If first order
/// is right, the count is Binomial(n, 0.95); we require ≥ 90 %, which is
/// more than 4.9 sd below the mean for n = 448 — and no comparison may be
/// off by more than 5 standard errors (p ≈ 6e-7 each). Seeds are fixed.
#[test]
fn first_order_matches_monte_carlo_everywhere() {
    let ids = [
        EstimatorId::Eq5,
        EstimatorId::Eq7,
        EstimatorId::Eq8,
        EstimatorId::Eq8Eq7,
        EstimatorId::Eq9,
        EstimatorId::SixLat,
        EstimatorId::LsqAz,
        EstimatorId::LsqLat,
    ];
    let s0 = Sensor::new(50.0, K).unwrap();
    let scans: Vec<(&str, Instrument)> = vec![
        ("paper", Instrument::single(s0, Scan::paper())),
        (
            "ring8+2",
            Instrument::single(s0, Scan::ring(8, true).unwrap()),
        ),
        (
            "two sensors",
            Instrument::new(
                vec![
                    MountedSensor::primary(s0),
                    MountedSensor::mounted(Sensor::new(-20.0, 0.7).unwrap(), 90.0, 0.0).unwrap(),
                ],
                Scan::paper(),
            )
            .unwrap(),
        ),
    ];
    let (mut n, mut covered) = (0, 0);
    let mut index = 0;
    for (name, ins) in &scans {
        for lat in [-63.0, -21.0, 8.0, 47.0] {
            for az in [-160.0, -120.0, -45.0, -10.0, 20.0, 60.0, 110.0, 170.0] {
                let l = Latitude::from_deg(lat).unwrap();
                let u = ins.readings(l, az);
                let sigma = vec![RATIO * K * U; u.len()];
                let cal = Calibration::perfect(&s0, l, az);
                let list: Vec<EstimatorId> = if *name == "paper" {
                    ids.to_vec()
                } else {
                    vec![EstimatorId::LsqAz, EstimatorId::LsqLat]
                };
                let est: Vec<Estimator> = list
                    .iter()
                    .map(|&id| Estimator::new(id, ins, cal).unwrap())
                    .collect();
                let model = Arc::new(WhiteNoise::new(u.clone(), sigma.clone()));
                let cell = Cell::new(index, ins, l, az, model, cal, &list).unwrap();
                index += 1;
                let r = cell
                    .run(11, 40_000, KernelChoice::General, &Control::default())
                    .unwrap();
                for (e, st) in est.iter().zip(&r.estimators) {
                    let lin = propagation::first_order_std(e, &u, &sigma).unwrap();
                    let (lo, hi) = st.moments.std_ci95().unwrap();
                    let se = (hi - lo) / (2.0 * 1.96);
                    let z = (st.moments.std().unwrap() - lin) / se;
                    assert!(
                        z.abs() < 5.0,
                        "{name} {:?} at ({lat}, {az}): z = {z}",
                        e.id()
                    );
                    n += 1;
                    covered += usize::from(lo <= lin && lin <= hi);
                }
            }
        }
    }
    assert_eq!(n, 4 * 8 * (8 + 2 + 2));
    assert!(
        covered as f64 >= 0.90 * n as f64,
        "covered {covered} of {n}"
    );
}

/// Where the published (10) and (12) agree with first-order theory for the
/// estimators they describe, pinned with numbers:
/// - (10) for (7) equals first order everywhere (to 1e-12 here);
/// - (12) for (9) equals first order only where sin A = 0; elsewhere it is
///   too large near the equator (diverging at φ = 0, A = ±90°, where first
///   order is √2/2·√3 = 1.2247) and too small at high latitude for large A;
///   it ignores the sign of A, which first order does not.
#[test]
fn published_against_first_order_documented() {
    let c = published::C_PUBLISHED;
    let lin = |id: EstimatorId, lat: f64, az: f64| {
        let (ins, cal, u, _) = setup(Scan::paper(), lat, az);
        let sigma = vec![RATIO * K * U; u.len()];
        propagation::first_order_std(&Estimator::new(id, &ins, cal).unwrap(), &u, &sigma).unwrap()
            / RATIO
    };
    for lat in [0.0, 10.0, 33.0, 60.0, 84.0, -45.0] {
        for az in [0.0, 15.0, 90.0, -130.0, 200.0] {
            let (p, l) = (published::eq11(lat, az, c), lin(EstimatorId::Eq7, lat, az));
            assert!(
                (p / l - 1.0).abs() < 1e-12,
                "(10) vs first order at ({lat}, {az})"
            );
        }
        for az in [0.0, 180.0] {
            let (p, l) = (published::eq13(lat, az, c), lin(EstimatorId::Eq9, lat, az));
            assert!(
                (p / l - 1.0).abs() < 1e-12,
                "(12) agrees where sin A = 0: ({lat}, {az})"
            );
        }
    }
    // (φ, A): published (13) and first order, to 1e-8 relative.
    for (lat, az, p, l) in [
        (45.0, 30.0, 1.069044968, 0.935414347),
        (0.0, 60.0, 2.449489743, 1.224744871),
        (0.0, 89.0, 70.176274876, 1.224744871),
        (80.0, 90.0, 0.739348907, 1.152818255),
        (45.0, 90.0, std::f64::consts::SQRT_2, 1.0),
        (
            45.0,
            -90.0,
            std::f64::consts::SQRT_2,
            std::f64::consts::SQRT_2,
        ),
    ] {
        let (pp, ll) = (published::eq13(lat, az, c), lin(EstimatorId::Eq9, lat, az));
        assert!((pp / p - 1.0).abs() < 1e-8, "(13) at ({lat}, {az}) = {pp}");
        assert!(
            (ll / l - 1.0).abs() < 1e-8,
            "first order at ({lat}, {az}) = {ll}"
        );
    }
    assert_eq!(published::eq13(0.0, 90.0, c), f64::INFINITY);
    assert!((lin(EstimatorId::Eq9, 0.0, 90.0) - 1.5f64.sqrt()).abs() < 1e-12);
}

/// First-order systematic errors of the calibrated estimators against
/// Monte Carlo means (5 standard errors), and zero for the invariant ones.
#[test]
fn systematic_errors_from_calibration() {
    let s = Sensor::new(50.0, K).unwrap();
    let ins = Instrument::single(s, Scan::paper());
    for (lat, az) in [(35.0, 70.0), (-50.0, -140.0)] {
        let l = Latitude::from_deg(lat).unwrap();
        let truth = Calibration::perfect(&s, l, az);
        let errs = CalibrationErrors {
            bias_deg_h: 0.004 * U / DEG_PER_H,
            scale_factor_ppm: 3000.0,
            lat_deg: 0.2,
            az_deg: 0.3,
        };
        let believed = Calibration::with_errors(&s, l, az, &errs).unwrap();
        let u = ins.readings(l, az);
        let sigma = vec![RATIO * K * U; u.len()];
        let ids = [
            EstimatorId::Eq2,
            EstimatorId::Eq4,
            EstimatorId::Eq8,
            EstimatorId::Eq7,
            EstimatorId::Eq9,
            EstimatorId::Eq5,
        ];
        let est: Vec<Estimator> = ids
            .iter()
            .map(|&id| Estimator::new(id, &ins, believed).unwrap())
            .collect();
        let model = Arc::new(WhiteNoise::new(u.clone(), sigma));
        let cell = Cell::new(0, &ins, l, az, model, believed, &ids).unwrap();
        let r = cell
            .run(5, 400_000, KernelChoice::General, &Control::default())
            .unwrap();
        for (e, st) in est.iter().zip(&r.estimators) {
            let lin = propagation::systematic(e, &u, &truth, &believed).unwrap();
            // The estimator's own error with a perfect calibration: zero, but
            // for (2), which returns |A|, −2A at negative azimuths.
            let own = Estimator::new(e.id(), &ins, truth)
                .unwrap()
                .error_at(&u, l, az)
                .unwrap();
            if e.id().is_invariant() {
                assert_eq!(lin, 0.0, "{:?}", e.id());
            } else {
                assert!(
                    lin.abs() > 1e-3,
                    "{:?}: a visible systematic error, {lin}",
                    e.id()
                );
            }
            let m = st.moments;
            // The exact noise-free error differs from first order at second order (~1e-5 rad here).
            let tol = 5.0 * m.mean_se().unwrap() + 5e-5;
            assert!(
                (m.mean - own - lin).abs() < tol,
                "{:?} at ({lat}, {az}): MC mean {} vs {own} + first order {lin}",
                e.id(),
                m.mean
            );
        }
    }
}

/// A two-sensor instrument on the paper's scan (least squares by
/// Gauss–Newton: [`gyrolat::estimators::lsq::MultiLsq`]).
fn two_sensors() -> Instrument {
    Instrument::new(
        vec![
            MountedSensor::primary(Sensor::new(50.0, K).unwrap()),
            MountedSensor::mounted(Sensor::new(-20.0, 0.7).unwrap(), 90.0, 0.0).unwrap(),
        ],
        Scan::paper(),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(common::proptest_config(200))]

    /// Second-order dual numbers give the directional second derivative
    /// `d²/dt² f(u + t·l)` of every estimator equal to a central difference,
    /// along a random direction `l` (so both the diagonal and the cross terms
    /// of the Hessian enter); the hyper-dual Hessian gives the same `lᵀHl`;
    /// least squares also on two sensors (Gauss–Newton). Fourth-order
    /// differences at steps t = 1e-3 and t/2 (readings in units of kU),
    /// Richardson-extrapolated to sixth order: rounding, ~23ε·|f|/t² ≈ 2e-8
    /// rad for |f| ≤ π (and a few times that where the zero offset cancels
    /// in U1 − U3), is below the absolute part of the tolerance, 1e-7 rad;
    /// its relative part, 1e-6 of Σ|H_rs l_r l_s|, is far above truncation
    /// except where eq2's arccos is steep, which is left out (below; at the
    /// first-order test's regression point φ = −72.6°, A = 171.2°, a plain
    /// fourth-order difference at t = 1e-3 is 1.4e-5 off).
    #[test]
    fn second_derivatives_equal_central_differences(
        lat in prop_oneof![-75.0f64..-5.0, 5.0f64..75.0],
        az in -180.0f64..180.0,
        dir in proptest::collection::vec(-1.0f64..1.0, 12),
    ) {
        use gyrolat::propagation::second_order::{directional_second, hessian};
        let a = az.to_radians();
        // eq2's arccos is steep as |sin A| → 0: at |sin A| = 0.157 (φ = −64.1°,
        // A = 171.0°) the extrapolated difference is 4.4e-6 off, the
        // difference's flaw again; 0.3 keeps the reference valid.
        prop_assume!(a.cos().abs() > 0.15 && a.sin().abs() > 0.3);
        let (ins, cal, u, l) = setup(Scan::paper(), lat, az);
        let two = two_sensors();
        let u2 = two.readings(l, az);
        let cases = common::on_paper_scan()
            .map(|id| (bind(id, &ins, cal), &u))
            .chain([EstimatorId::LsqAz, EstimatorId::LsqLat, EstimatorId::GlsAz, EstimatorId::GlsLat].map(|id| {
                (bind(id, &two, Calibration::perfect(&Sensor::new(50.0, K).unwrap(), l, az)), &u2)
            }));
        let ku = K * U;
        let t = 1e-3;
        for (e, u) in cases {
            // Within 0.05 of ±1 of its arccos argument (|cos A| > 0.95) eq2's
            // derivatives grow like 1/(1 − |cos A|)ᵏ and the difference's
            // truncation, ~(t/(cos φ·(1 − |cos A|)))⁶, reaches the tolerance:
            // a flaw of the difference (seen at φ = −57.3°, A = 8.8°, 1.5e-6
            // off), not of the dual numbers.
            // `two_pos_az` is the same arccos of (U1 − U3)/(2kU cos φ).
            let arccos = [EstimatorId::Eq2, EstimatorId::TwoPosAz].contains(&e.id());
            if arccos && a.cos().abs() > 0.95 {
                continue;
            }
            let dl: Vec<f64> = dir[..u.len()].iter().map(|c| c * ku).collect();
            let d2 = directional_second(&e, u, &dl).unwrap();
            let along = |s: f64| {
                let v: Vec<f64> = u.iter().zip(&dl).map(|(x, d)| x + s * d).collect();
                e.evaluate(&v).unwrap()
            };
            let diff = |t: f64| {
                (-along(2.0 * t) + 16.0 * along(t) - 30.0 * along(0.0) + 16.0 * along(-t)
                    - along(-2.0 * t))
                    / (12.0 * t * t)
            };
            let fd = (16.0 * diff(t / 2.0) - diff(t)) / 15.0;
            let h = hessian(&e, u).unwrap();
            let mut quad = 0.0;
            let mut scale = 0.0;
            for r in 0..u.len() {
                for s in 0..u.len() {
                    let x = h[(r, s)] * dl[r] * dl[s];
                    quad += x;
                    scale += x.abs();
                }
            }
            let id = e.id();
            prop_assert!((fd - d2).abs() <= 1e-6 * scale + 1e-7, "{id}: dual {d2} fd {fd} (scale {scale})");
            prop_assert!((quad - d2).abs() <= 1e-9 * scale.max(1e-3), "{id}: hyper-dual {quad} dual {d2}");
        }
    }
}

/// The second-order mean error by dual numbers equals the independent
/// closed forms of tests/common/second_order.rs to 1e-9 relative, at
/// held-out points in both hemispheres and all quadrants, on the paper's
/// six positions and on the Fig. 2 instrument (positions 1, 3, 4, 5), and
/// with a negative scale factor (the closed forms take |k|).
#[test]
fn second_order_mean_equals_independent_closed_forms() {
    use common::second_order as so;
    use gyrolat::model::scan::PaperPosition::*;
    use gyrolat::propagation::second_order::{mean_cov, mean_white};
    let mut n = 0;
    for k in [K, -1.7] {
        for scan in [Scan::paper(), Scan::paper_subset(&[P1, P3, P4, P5])] {
            for (lat, az) in [
                (37.3, 123.4),
                (-52.1, -33.3),
                (12.7, 211.0),
                (-71.9, 301.5),
                (3.3, -95.0),
                (81.0, 20.0),
            ] {
                let s = Sensor::new(50.0, k).unwrap();
                let l = Latitude::from_deg(lat).unwrap();
                let ins = Instrument::single(s, scan.clone());
                let cal = Calibration::perfect(&s, l, az);
                let u = ins.readings(l, az);
                let sigma = vec![RATIO * k.abs() * U; u.len()];
                for (id, g) in [
                    (EstimatorId::Eq7, so::eq7_bias_normalised(lat, az)),
                    (EstimatorId::Eq9, so::eq9_bias_normalised(lat, az)),
                ] {
                    let e = Estimator::new(id, &ins, cal).unwrap();
                    let b = mean_white(&e, &u, &sigma).unwrap() / (RATIO * RATIO);
                    assert!(
                        (b / g - 1.0).abs() < 1e-9,
                        "{id} at ({lat}, {az}), k = {k}: {b} vs {g}"
                    );
                    // The same through the covariance's Cholesky factor.
                    let c = mean_cov(&e, &u, &Covariance::independent("white", &sigma)).unwrap()
                        / (RATIO * RATIO);
                    assert!((c / g - 1.0).abs() < 1e-9, "{id} by covariance: {c} vs {g}");
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 2 * 2 * 6 * 2);
}

/// For a dense reading covariance, `½ tr(HΣ)` through the Cholesky factor
/// equals the contraction with the hyper-dual Hessian, for every estimator
/// (generalised least squares weighted by that covariance).
#[test]
fn second_order_mean_for_any_covariance() {
    use gyrolat::propagation::second_order::{hessian, mean_cov};
    let (ins, cal, u, _) = setup(Scan::paper(), 48.0, -35.0);
    let m = u.len();
    // Σ = B Bᵀ with a fixed dense B (rad/s), so correlated and unequal.
    let b = nalgebra::DMatrix::from_fn(m, m, |i, j| {
        RATIO
            * K
            * U
            * (0.3 + ((7 * i + 3 * j) % 5) as f64 / 4.0)
            * if (i + j) % 3 == 0 { -1.0 } else { 1.0 }
    });
    let cov = &b * b.transpose();
    for id in common::on_paper_scan() {
        let e = Estimator::with_covariance(id, &ins, cal, &cov).unwrap();
        let got = mean_cov(&e, &u, &Covariance::from(cov.clone())).unwrap();
        let h = hessian(&e, &u).unwrap();
        let want = 0.5 * h.component_mul(&cov).sum();
        let scale = 0.5 * h.abs().component_mul(&cov.abs()).sum();
        assert!((got - want).abs() <= 1e-10 * scale, "{id}: {got} vs {want}");
        assert!(scale > 0.0, "{id}: curvature is seen");
    }
}

/// The second-order mean error against seeded Monte Carlo means, at cells
/// where it is at least 10 standard errors from zero (high latitude,
/// σ_U/(kU) = 1e-2, 10⁶ trials): within 5 standard errors each. White
/// noise for every estimator of the paper's scan, and a correlated error
/// model (angle and rate random walk) through its covariance.
///
/// Significance: each comparison fails by chance with probability 5.7e-7
/// (|z| > 5, normal means at 10⁶ trials); over the at most 56 comparisons
/// the family-wise false-failure rate is below 3.2e-5. The neglected
/// higher-order terms are of relative size (σ/(kU cos φ))², about 1 % of
/// the bias for the white cells at 84° (1.4 standard errors where the bias
/// is 137 of them): a real but small share of the 5-SE band. Seeds are
/// fixed.
#[test]
fn second_order_mean_matches_monte_carlo() {
    use common::fixtures::{spec_paper_cell, white_paper_cell};
    use gyrolat::model::imperfections::{
        DEG_H_PER_RT_H, DEG_PER_RT_H, ErrorSpec, ScanErrors, Schedule, SensorErrors,
    };
    let trials = 1_000_000;
    let ratio = 1e-2;
    let ids = [
        EstimatorId::Eq5,
        EstimatorId::Eq7,
        EstimatorId::Eq8Eq7,
        EstimatorId::Eq9,
        EstimatorId::SixLat,
        EstimatorId::LsqAz,
        EstimatorId::LsqLat,
    ];
    let sch = Schedule::uniform(6, 60.0, 10.0).unwrap();
    let errors = SensorErrors {
        arw_deg_rt_h: ratio * U * 60f64.sqrt() / DEG_PER_RT_H,
        rrw_deg_h_rt_h: ratio * U / DEG_H_PER_RT_H / 8.0,
        ..Default::default()
    };
    let spec = ErrorSpec {
        noise_rad_s: 0.0,
        sensor: &errors,
        scan: &ScanErrors::default(),
        schedule: &sch,
    };
    let mut cells = Vec::new();
    for (i, (lat, az)) in [(80.0, 30.0), (-75.0, 125.0), (70.0, -60.0), (84.0, 210.0)]
        .into_iter()
        .enumerate()
    {
        cells.push(("white", white_paper_cell(i as u64, lat, az, ratio, &ids)));
        let c = spec_paper_cell(
            10 + i as u64,
            common::fixtures::sensor(),
            lat,
            az,
            &spec,
            &ids,
        );
        assert!(
            c.sigma().is_none(),
            "rate random walk correlates the readings"
        );
        cells.push(("arw+rrw", c));
    }
    let mut checked = 0;
    for (name, c) in &cells {
        let r = c
            .run(2024, trials, KernelChoice::Auto, &Control::default())
            .unwrap();
        let nf = c.noise_free_errors();
        for (j, st) in r.estimators.iter().enumerate() {
            let Some(so) = c.second_order_mean(j) else {
                panic!("{name} {}: no second-order mean", st.id)
            };
            let m = st.moments;
            let se = m.mean_se().unwrap();
            let want = nf[j].unwrap() + so;
            if want.abs() < 10.0 * se {
                continue;
            }
            let z = (m.mean - want) / se;
            assert!(
                z.abs() < 5.0,
                "{name} {} at ({}, {}): MC {} ± {se}, second order {want}: z = {z}",
                st.id,
                c.lat().deg(),
                c.az_deg(),
                m.mean
            );
            checked += 1;
        }
    }
    // The premise: most comparisons are of a bias well above the noise.
    assert!(
        checked >= 30,
        "only {checked} cells with a bias of 10 standard errors"
    );
}

/// Issue 16 item 4: generalised least squares over an 8 + 2 ring with
/// unequal dwells (60–300 s), its first order against seeded Monte Carlo
/// (40 000 trials a point, general path) for three error models: angle
/// random walk alone (σ_r = N/√T_r, unequal variances), angle plus rate
/// random walk (correlated readings) and angle random walk plus a
/// Gauss–Markov bias instability (correlated). Small noise (σ/kU ≈ 1e-3), at
/// eight points (both hemispheres, all four azimuth quadrants), `gls_az`
/// and `gls_lat`: 3 × 8 × 2 = 48 comparisons. Each must be within 5
/// standard errors of first order (two-sided p ≈ 5.7e-7 each, ≈ 3e-5 for
/// the 48 under independence); and the 95 % intervals must cover first
/// order in at least 85 % of them (41 of 48: fewer happen with probability
/// 0.24 % if first order is exact). The same cells' `lsq_*` first order is
/// printed beside, for the record of what GLS gains.
#[test]
fn generalised_least_squares_matches_monte_carlo() {
    use gyrolat::model::imperfections::{ErrorSpec, ScanErrors, SensorErrors, reading_model};
    use gyrolat::model::schedule::Schedule;
    let s0 = Sensor::new(50.0, K).unwrap();
    let ins = Instrument::single(s0, Scan::ring(8, true).unwrap());
    let dwell = vec![
        60.0, 240.0, 60.0, 120.0, 30.0, 240.0, 90.0, 60.0, 300.0, 45.0,
    ];
    let schedule = Schedule::new(dwell, 10.0, (0..10).collect()).unwrap();
    let arw = 0.002;
    let models = [
        (
            "ARW, unequal dwells",
            SensorErrors {
                arw_deg_rt_h: arw,
                ..SensorErrors::default()
            },
        ),
        (
            "ARW + RRW",
            SensorErrors {
                arw_deg_rt_h: arw,
                rrw_deg_h_rt_h: 0.05,
                ..SensorErrors::default()
            },
        ),
        (
            "ARW + Gauss-Markov",
            SensorErrors {
                arw_deg_rt_h: arw,
                bias_instability_deg_h: 0.01,
                correlation_time_s: 300.0,
                ..SensorErrors::default()
            },
        ),
    ];
    let points = [
        (47.0, 30.0),
        (47.0, 120.0),
        (-33.0, -150.0),
        (-33.0, -60.0),
        (8.0, 200.0),
        (-61.0, 300.0),
        (21.0, 95.0),
        (-12.0, 175.0),
    ];
    let ids = [
        EstimatorId::GlsAz,
        EstimatorId::GlsLat,
        EstimatorId::LsqAz,
        EstimatorId::LsqLat,
    ];
    let (mut n, mut covered, mut worst) = (0, 0, 0.0f64);
    let mut index = 0;
    for (name, errors) in &models {
        for (lat, az) in points {
            let l = Latitude::from_deg(lat).unwrap();
            let spec = ErrorSpec {
                noise_rad_s: 0.0,
                sensor: errors,
                scan: &ScanErrors::default(),
                schedule: &schedule,
            };
            let model = reading_model(&ins, l, az, &spec).unwrap();
            let cov = model.covariance();
            let cal = Calibration::perfect(&s0, l, az);
            let cell = Cell::new(index, &ins, l, az, model, cal, &ids).unwrap();
            index += 1;
            let u = cell.model().noise_free().to_vec();
            let r = cell
                .run(16, 40_000, KernelChoice::General, &Control::default())
                .unwrap();
            for j in 0..2 {
                let e = &cell.estimators()[j];
                let st = &r.estimators[j];
                assert_eq!(st.undefined, 0, "{name} at ({lat}, {az})");
                let lin = propagation::first_order_cov(e, e, &u, &cov).unwrap().sqrt();
                let ols = &cell.estimators()[j + 2];
                let lin_ols = propagation::first_order_cov(ols, ols, &u, &cov)
                    .unwrap()
                    .sqrt();
                let (lo, hi) = st.moments.std_ci95().unwrap();
                let se = (hi - lo) / (2.0 * 1.96);
                let mc = st.moments.std().unwrap();
                let z = (mc - lin) / se;
                eprintln!(
                    "{name} ({lat}, {az}) {}: first order {:.6}°, MC {:.6}°, z = {z:.2}; {} first order {:.6}°",
                    e.id(),
                    lin.to_degrees(),
                    mc.to_degrees(),
                    ols.id(),
                    lin_ols.to_degrees()
                );
                assert!(z.abs() < 5.0, "{name} {} at ({lat}, {az}): z = {z}", e.id());
                assert!(lin < lin_ols, "{name} {} at ({lat}, {az})", e.id());
                worst = worst.max(z.abs());
                n += 1;
                covered += usize::from(lo <= lin && lin <= hi);
            }
        }
    }
    eprintln!("gls: {covered} of {n} intervals cover first order, largest |z| {worst:.2}");
    assert_eq!(n, 48);
    assert!(covered >= 41, "covered {covered} of {n}");
}
