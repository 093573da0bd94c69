//! The schemes beyond the paper's (issue 16): carousel and maytagging.
//! First order against closed forms derived independently of the code
//! (`src/estimators/lsq.rs` for the carousel, below for maytagging), Monte
//! Carlo against first order, invariance, and the drift and rate-random-walk
//! behaviour the literature claims for many flips.

use crate::common;

use gyrolat::engine::{Cell, Control, KernelChoice};
use gyrolat::estimators::{Estimator, EstimatorId, SetupError};
use gyrolat::model::earth::{DEG_PER_H, EARTH_RATE_RAD_S as U, Latitude};
use gyrolat::model::imperfections::{
    DEG_H_PER_H, DEG_PER_RT_H, ErrorSpec, ScanErrors, Schedule, SensorErrors, presets,
    reading_model,
};
use gyrolat::model::instrument::Instrument;
use gyrolat::model::scan::Scan;
use gyrolat::model::sensor::{Calibration, Sensor};
use proptest::prelude::*;

const K: f64 = 1.3;

/// Held-out points: both hemispheres, every azimuth quadrant, kept 25° or
/// more from 0° and 180° (where `two_pos_az`'s σ is unbounded).
const POINTS: [(f64, f64); 6] = [
    (37.3, 123.4),
    (-52.1, -33.3),
    (12.7, 211.0),
    (-71.9, 301.5),
    (3.3, -95.0),
    (64.0, 47.0),
];

fn sensor() -> Sensor {
    Sensor::new(50.0, K).unwrap()
}

/// A cell of `scan` along `schedule` with errors `e`, estimators `ids`.
fn cell(
    index: u64,
    scan: Scan,
    schedule: &Schedule,
    e: &SensorErrors,
    (lat, az): (f64, f64),
    ids: &[EstimatorId],
) -> Cell {
    let l = Latitude::from_deg(lat).unwrap();
    let ins = Instrument::single(sensor(), scan);
    let spec = ErrorSpec {
        noise_rad_s: 0.0,
        sensor: e,
        scan: &ScanErrors::default(),
        schedule,
    };
    let model = reading_model(&ins, l, az, &spec).unwrap();
    let cal = Calibration::perfect(&sensor(), l, az);
    Cell::new(index, &ins, l, az, model, cal, ids).unwrap()
}

/// A carousel of `n` samples of `dt` s, `step` degrees each.
fn carousel(n: usize, step: f64, dt: f64) -> (Scan, Schedule) {
    (
        Scan::carousel(n, step).unwrap(),
        Schedule::uniform(n, dt, 0.0).unwrap(),
    )
}

/// The carousel's closed form (src/estimators/lsq.rs):
/// `σ_A = N·√(2/T)/(U cos φ · sinc(s/2))`, `N` in rad/√s, whole turns.
fn sigma_carousel(arw_rad_rt_s: f64, duration_s: f64, lat_deg: f64, step_deg: f64) -> f64 {
    let x = 0.5 * step_deg.to_radians();
    arw_rad_rt_s * (2.0 / duration_s).sqrt() / (U * lat_deg.to_radians().cos() * (x.sin() / x))
}

/// `(samples, step °, sample interval s)`: 1, 4, −2 and 10 whole turns; the
/// last sweeps 100° per sample (attenuation sinc(50°) = 0.88).
const CAROUSELS: [(usize, f64, f64); 4] = [
    (60, 6.0, 10.0),
    (120, 12.0, 5.0),
    (90, -8.0, 2.0),
    (36, 100.0, 1.0),
];

/// The carousel's first-order σ (angle random walk alone) equals the
/// closed form to 1e-9 relative at every held-out point: the sample
/// attenuation included, and independent of the azimuth.
#[test]
fn carousel_first_order_equals_the_closed_form() {
    let e = SensorErrors {
        arw_deg_rt_h: 0.01,
        ..Default::default()
    };
    let mut n = 0;
    for (samples, step, dt) in CAROUSELS {
        for p in POINTS {
            let (scan, sch) = carousel(samples, step, dt);
            let c = cell(0, scan, &sch, &e, p, &[EstimatorId::CarouselAz]);
            let lin = c.first_order_std(0).unwrap();
            let want = sigma_carousel(0.01 * DEG_PER_RT_H, samples as f64 * dt, p.0, step);
            assert!(
                (lin / want - 1.0).abs() < 1e-9,
                "carousel {samples}×{step}° at {p:?}: {lin} vs {want}"
            );
            n += 1;
        }
    }
    assert_eq!(n, 24);
}

/// Monte Carlo σ of `carousel_az` with white angle random walk against its
/// closed form, at σ(A) ≈ 1e-3 rad: 16 cells of 20 000 trials, fixed seed;
/// each fails by chance at |z| > 5 with p ≈ 6e-7 (family-wise < 1e-5).
/// `lsq_az` on the same readings gives the same numbers bit for bit.
#[test]
fn carousel_matches_monte_carlo() {
    let mut index = 0;
    let mut worst = 0.0f64;
    for (samples, step, dt) in CAROUSELS {
        for p in [(-63.0, 40.0), (8.0, 145.0), (47.0, -120.0), (21.0, 260.0)] {
            let t = samples as f64 * dt;
            // ARW (°/√h) that gives σ(A) = 1e-3 rad.
            let arw = 1e-3 / sigma_carousel(DEG_PER_RT_H, t, p.0, step);
            let e = SensorErrors {
                arw_deg_rt_h: arw,
                ..Default::default()
            };
            let (scan, sch) = carousel(samples, step, dt);
            let ids = [EstimatorId::CarouselAz, EstimatorId::LsqAz];
            let c = cell(index, scan, &sch, &e, p, &ids);
            index += 1;
            let r = c
                .run(7, 20_000, KernelChoice::Auto, &Control::default())
                .unwrap();
            let (car, lsq) = (&r.estimators[0], &r.estimators[1]);
            assert_eq!(
                car.moments, lsq.moments,
                "carousel_az is lsq_az on a carousel"
            );
            assert_eq!(car.undefined, 0);
            let want = sigma_carousel(arw * DEG_PER_RT_H, t, p.0, step);
            let (lo, hi) = car.moments.std_ci95().unwrap();
            let z = (car.moments.std().unwrap() - want) / ((hi - lo) / (2.0 * 1.96));
            assert!(
                z.abs() < 5.0,
                "carousel {samples}×{step}° at {p:?}: z = {z}"
            );
            worst = worst.max(z.abs());
        }
    }
    eprintln!("carousel against its closed form: largest |z| {worst:.2} of 16");
}

/// Every error of a tactical FOG (ARW, turn-on bias, drift, rate random
/// walk, Gauss–Markov bias instability) on a carousel: Monte Carlo σ and
/// mean within 5 SE of first order (σ from the exact covariance, mean the
/// noise-free error: the errors are Gaussian and the drift's effect is
/// linear). 120 samples of 5 s, two turns, at two points, 20 000 trials.
#[test]
fn carousel_with_correlated_errors_matches_first_order() {
    let e = presets::preset("tactical_fog").unwrap().errors();
    for (i, p) in [(45.0, 30.0), (-30.0, 200.0)].into_iter().enumerate() {
        let (scan, sch) = carousel(120, 6.0, 5.0);
        let c = cell(i as u64, scan, &sch, &e, p, &[EstimatorId::CarouselAz]);
        let lin = c.first_order_std(0).unwrap();
        let nf = c.noise_free_errors()[0].unwrap();
        let r = c
            .run(11, 20_000, KernelChoice::Auto, &Control::default())
            .unwrap();
        let m = r.estimators[0].moments;
        let (lo, hi) = m.std_ci95().unwrap();
        let z = (m.std().unwrap() - lin) / ((hi - lo) / (2.0 * 1.96));
        let zm = (m.mean - nf) / m.mean_se().unwrap();
        assert!(
            z.abs() < 5.0 && zm.abs() < 5.0,
            "{p:?}: σ z = {z}, mean z = {zm}"
        );
    }
}

proptest! {
    #![proptest_config(common::proptest_config(200))]

    /// `carousel_az` returns the true azimuth from noise-free samples for
    /// any zero offset, scale factor, latitude away from the poles, table
    /// rate and number of samples (whole turns or not).
    #[test]
    fn carousel_azimuth_is_exact(
        u0 in -1e4f64..1e4,
        k in prop_oneof![-5.0f64..-0.1, 0.1f64..5.0],
        lat in -80.0f64..80.0,
        az in -180.0f64..180.0,
        step in prop_oneof![-179.0f64..-0.5, 0.5f64..179.0],
        n in 3usize..200,
    ) {
        // A sliver of a turn (under 10° in all) leaves the fit ill-conditioned.
        prop_assume!((step * n as f64).abs() >= 10.0);
        let s = Sensor::new(u0, k).unwrap();
        let l = Latitude::from_deg(lat).unwrap();
        let scan = Scan::carousel(n, step).unwrap();
        let ins = Instrument::single(s, scan);
        let u = ins.readings(l, az);
        let e = match Estimator::new(EstimatorId::CarouselAz, &ins, Calibration::perfect(&s, l, az)) {
            Ok(e) => e,
            // Three or more samples at fewer than three distinct angles.
            Err(SetupError::Degenerate(_)) => return Ok(()),
            Err(e) => panic!("{e}"),
        };
        let err = e.error_at(&u, l, az).unwrap();
        // Rounding of readings of size |U0| against a signal kU cos φ.
        let bound = 1e-9 * (1.0 + u0.abs() * DEG_PER_H / (k.abs() * U * lat.to_radians().cos()));
        prop_assert!(err.abs() < bound, "{err} vs {bound}");
    }
}

proptest! {
    #![proptest_config(common::proptest_config(200))]

    /// `two_pos_az` over any maytag sequence returns |A| from noise-free
    /// readings for any zero offset and scale factor (believed k and φ
    /// exact): the zero offset cancels in the difference of the means.
    #[test]
    fn maytag_azimuth_is_exact(
        u0 in -1e4f64..1e4,
        k in prop_oneof![-5.0f64..-0.1, 0.1f64..5.0],
        lat in -80.0f64..80.0,
        az in 5.0f64..175.0,
        flips in 1usize..40,
    ) {
        let s = Sensor::new(u0, k).unwrap();
        let l = Latitude::from_deg(lat).unwrap();
        let ins = Instrument::single(s, Scan::maytag(flips).unwrap());
        let u = ins.readings(l, az);
        let e = Estimator::new(EstimatorId::TwoPosAz, &ins, Calibration::perfect(&s, l, az)).unwrap();
        let err = e.error_at(&u, l, az).unwrap();
        // arccos near 0° and 180° amplifies the rounding of the means by 1/sin A.
        let bound = 1e-12 * (1.0 + u0.abs() * DEG_PER_H / (k.abs() * U * lat.to_radians().cos()))
            / az.to_radians().sin();
        prop_assert!(err.abs() < bound, "{err} vs {bound}");
    }
}

/// `carousel_az` reads carousels only; the latitude estimators and the
/// paper's need positions a carousel does not have.
#[test]
fn carousel_estimators_and_scans_pair_up() {
    let ins = Instrument::single(sensor(), Scan::ring(8, false).unwrap());
    let l = Latitude::from_deg(30.0).unwrap();
    let cal = Calibration::perfect(&sensor(), l, 10.0);
    let e = Estimator::new(EstimatorId::CarouselAz, &ins, cal).unwrap_err();
    assert_eq!(e, SetupError::NeedsCarousel(EstimatorId::CarouselAz));
    assert!(e.to_string().contains("lsq_az"), "{e}");
    let car = Instrument::single(sensor(), Scan::carousel(60, 6.0).unwrap());
    for id in [EstimatorId::LsqLat, EstimatorId::TwoPosAz, EstimatorId::Eq7] {
        assert!(Estimator::new(id, &car, cal).is_err(), "{id}");
    }
}

/// Maytagging's closed form, derived here: over `f` flips the scan visits
/// `A` at `n₁ = ⌈(f+1)/2⌉` positions and `A + 180°` at `n₃ = ⌊(f+1)/2⌋`;
/// `x = mean U₁ − mean U₃ = 2c cos A` (`c = kU cos φ`) has `var x =
/// σ²(1/n₁ + 1/n₃)` for independent readings of σ, and `dA = −dx/(2c sin A)`:
/// `σ_A = σ·√(1/n₁ + 1/n₃)/(2|k|U cos φ |sin A|)` (one flip: σ/(√2 kU cos φ |sin A|)).
fn sigma_maytag(flips: usize, sigma: f64, lat_deg: f64, az_deg: f64) -> f64 {
    let n1 = (flips + 2) / 2;
    let n3 = flips.div_ceil(2); // ⌊(f + 1)/2⌋
    sigma * (1.0 / n1 as f64 + 1.0 / n3 as f64).sqrt()
        / (2.0 * K * U * lat_deg.to_radians().cos() * az_deg.to_radians().sin().abs())
}

/// `two_pos_az` over a maytag sequence takes the mean of every visit: its
/// first order equals the closed form above (1, 2, 3 and 8 flips, white
/// ARW, unequal counts of the two positions included), and one flip is
/// the two-position scan bit for bit.
#[test]
fn maytag_first_order_equals_the_closed_form() {
    let arw = 0.003;
    let dwell: f64 = 40.0;
    let e = SensorErrors {
        arw_deg_rt_h: arw,
        ..Default::default()
    };
    let sigma = K * arw * DEG_PER_RT_H / dwell.sqrt();
    for flips in [1, 2, 3, 8] {
        for p in POINTS {
            let sch = Schedule::uniform(flips + 1, dwell, 7.0).unwrap();
            let c = cell(
                0,
                Scan::maytag(flips).unwrap(),
                &sch,
                &e,
                p,
                &[EstimatorId::TwoPosAz],
            );
            let lin = c.first_order_std(0).unwrap();
            let want = sigma_maytag(flips, sigma, p.0, p.1);
            assert!(
                (lin / want - 1.0).abs() < 1e-9,
                "{flips} flips at {p:?}: {lin} vs {want}"
            );
        }
    }
    use gyrolat::model::scan::PaperPosition::{P1, P3};
    assert_eq!(Scan::maytag(1).unwrap(), Scan::paper_subset(&[P1, P3]));
    // A custom scan that repeats positions 1 and 3 is the maytag sequence.
    let custom = Scan::new(
        [0.0, 180.0, 360.0, -180.0]
            .map(|a| gyrolat::model::scan::Position::new(a, 0.0).unwrap())
            .to_vec(),
    )
    .unwrap();
    let sch = Schedule::uniform(4, dwell, 7.0).unwrap();
    let at = |scan: Scan| {
        cell(0, scan, &sch, &e, POINTS[0], &[EstimatorId::TwoPosAz])
            .first_order_std(0)
            .unwrap()
    };
    assert_eq!(at(custom).to_bits(), at(Scan::maytag(3).unwrap()).to_bits());
}

/// Monte Carlo of `two_pos_az` over 5 flips with white noise against the
/// closed form (σ(A) ≈ 1e-3 rad, 40 000 trials, six points, |z| < 5).
#[test]
fn maytag_matches_monte_carlo() {
    for (i, p) in POINTS.into_iter().enumerate() {
        let sigma_ref = sigma_maytag(5, 1.0, p.0, p.1);
        let dwell: f64 = 30.0;
        // ARW giving σ(A) = 1e-3 rad: σ per reading = k·N/√T.
        let arw = 1e-3 / sigma_ref * dwell.sqrt() / (K * DEG_PER_RT_H);
        let e = SensorErrors {
            arw_deg_rt_h: arw,
            ..Default::default()
        };
        let sch = Schedule::uniform(6, dwell, 5.0).unwrap();
        let c = cell(
            i as u64,
            Scan::maytag(5).unwrap(),
            &sch,
            &e,
            p,
            &[EstimatorId::TwoPosAz],
        );
        let r = c
            .run(3, 40_000, KernelChoice::Auto, &Control::default())
            .unwrap();
        let m = r.estimators[0].moments;
        let (lo, hi) = m.std_ci95().unwrap();
        let z = (m.std().unwrap() - 1e-3) / ((hi - lo) / (2.0 * 1.96));
        assert!(z.abs() < 5.0, "{p:?}: z = {z}");
    }
}

/// A linear drift `d` at a fixed total time `T`: over an odd number of
/// flips `f` (an even number of positions) the means of the two positions
/// are `D + τ` apart in time (dwell `D`, transition `τ`), an azimuth error
/// `d(D + τ)/(2U cos φ sin A)` that falls as `1/(f + 1)` because `D + τ =
/// (T + τ)/(f + 1)`; over an even number of flips (A, A+180°, A, …, A) the
/// two means are taken at the same mean time and a linear drift cancels
/// exactly. The first-order systematic error equals that to 1e-9 relative,
/// and the noise-free error (exact) agrees to first order.
#[test]
fn maytag_drift_error_falls_with_the_number_of_flips() {
    let d = 0.02;
    let e = SensorErrors {
        drift_deg_h_per_h: d,
        ..Default::default()
    };
    let (total, tau) = (600.0, 10.0);
    let (lat, az) = (45.0, 60.0);
    let mut previous = f64::INFINITY;
    for flips in [1usize, 2, 3, 4, 7, 15] {
        let n = flips + 1;
        let dwell = (total - tau * flips as f64) / n as f64;
        let sch = Schedule::uniform(n, dwell, tau).unwrap();
        let c = cell(
            0,
            Scan::maytag(flips).unwrap(),
            &sch,
            &e,
            (lat, az),
            &[EstimatorId::TwoPosAz],
        );
        let truth = Calibration::perfect(&sensor(), Latitude::from_deg(lat).unwrap(), az);
        let sys = c.first_order_systematic(0, &truth, &truth).unwrap();
        let want = if flips % 2 == 1 {
            d * DEG_H_PER_H * (dwell + tau)
                / (2.0 * U * lat.to_radians().cos() * az.to_radians().sin())
        } else {
            0.0
        };
        assert!(
            (sys - want).abs() <= 1e-9 * want.abs() + 1e-15,
            "{flips} flips: {sys} vs {want}"
        );
        let nf = c.noise_free_errors()[0].unwrap();
        assert!(
            (nf - sys).abs() <= 1e-3 * sys.abs() + 1e-15,
            "{flips}: {nf} vs {sys}"
        );
        if flips % 2 == 1 {
            assert!(sys < previous, "{flips} flips: {sys} not below {previous}");
            previous = sys;
        }
    }
}

/// A rate random walk at a fixed total time: the σ of `two_pos_az` falls
/// as 1/(f + 1) with the number of flips (1, 3, 7, 15, 31), while a single
/// pair's does not improve by dwelling longer: its σ grows with the time
/// the pair takes. Derivation (point readings b(tᵢ) of a random walk of
/// K, n = f + 1 readings Δ apart): mean(even) − mean(odd) is −(2/n) times
/// a sum of n/2 independent increments over Δ, of variance (4/n²)(n/2)K²Δ
/// = 2K²T/n² with T = nΔ: σ ∝ 1/n. The readings are window averages, not
/// points, which shifts it by under 2 % here (checked).
#[test]
fn maytag_rate_random_walk_error_falls_with_the_number_of_flips() {
    let e = SensorErrors {
        rrw_deg_h_rt_h: 0.05,
        ..Default::default()
    };
    let (lat, az) = (45.0, 60.0);
    let sigma = |flips: usize, total: f64| {
        let tau = 1.0;
        let n = flips + 1;
        let dwell = (total - tau * flips as f64) / n as f64;
        let sch = Schedule::uniform(n, dwell, tau).unwrap();
        cell(
            0,
            Scan::maytag(flips).unwrap(),
            &sch,
            &e,
            (lat, az),
            &[EstimatorId::TwoPosAz],
        )
        .first_order_std(0)
        .unwrap()
    };
    let s: Vec<f64> = [1, 3, 7, 15, 31].map(|f| sigma(f, 600.0)).to_vec();
    eprintln!("σ(two_pos_az) with RRW over 600 s, 1/3/7/15/31 flips: {s:?}");
    assert!(s.windows(2).all(|w| w[1] < w[0]), "{s:?}");
    for (f, x) in [1usize, 3, 7, 15, 31].into_iter().zip(&s) {
        let r = x * (f + 1) as f64 / (2.0 * s[0]);
        assert!(
            (r - 1.0).abs() < 0.02,
            "{f} flips: σ·(f+1) {r} of one flip's"
        );
    }
    assert!(sigma(1, 1200.0) > sigma(1, 600.0));
}

/// Issue 24 item 6: `schemes` ranks by the expected RMS, `√(noise-free
/// error² + first-order σ²)`, which stays right where the systematic errors
/// are large: for the tactical MEMS at φ = 45° the linearised systematic
/// error made the latitude schemes' first-order RMS about 24.5° where the
/// Monte Carlo RMS is about 15.8°. Every row's expected RMS is within 10 %
/// of its Monte Carlo RMS (4000 trials: the RMS's own 95 % interval is about
/// ±2 %), and where it is outside the Monte Carlo interval the row says so.
#[test]
fn tactical_mems_expected_rms_is_the_monte_carlo_rms() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = common::cli::run([
        "schemes",
        "--preset",
        "tactical_mems",
        "--lat",
        "45",
        "--az",
        "30",
        "--budget-s",
        "600",
        "--sample-rate-hz",
        "0.5",
        "--trials",
        "4000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let mut rd = csv::Reader::from_path(out.join("schemes.csv")).unwrap();
    let head = rd.headers().unwrap().clone();
    let col = |k: &str| head.iter().position(|h| h == k).unwrap();
    let mut latitude_first_order_off = false;
    let mut rows = 0;
    for r in rd.records() {
        let r = r.unwrap();
        let v = |k: &str| r[col(k)].parse::<f64>().unwrap();
        let (exp, mc) = (v("expected_rms_deg"), v("mc_rms_deg"));
        assert!(
            (exp / mc - 1.0).abs() < 0.10,
            "{} {}: expected {exp}° against Monte Carlo {mc}°",
            &r[col("scheme")],
            &r[col("estimator")]
        );
        let inside = v("mc_rms_lo_deg") <= exp && exp <= v("mc_rms_hi_deg");
        assert_eq!(&r[col("expected_rms_in_ci")], inside.to_string());
        if &r[col("quantity")] == "latitude" {
            latitude_first_order_off |= v("first_order_rms_deg") > 1.3 * mc;
        }
        rows += 1;
    }
    assert!(rows >= 10, "{rows} rows");
    // The case the ranking was changed for: first order is far off there.
    assert!(latitude_first_order_off);
}

/// Issue 27 item 4: `schemes` samples a carousel at the sensor's own rate
/// unless `--sample-rate-hz` says otherwise — a preset's (100 Hz), a
/// sensor file's `sample_rate_hz` (over the preset's), else 0.5 Hz — and
/// its turn search tries every whole number up to 64 for a carousel of
/// up to 4096 samples, and up to 64·4096/samples (at least 8) for a
/// longer one (issue 37: 6000 samples, 43 numbers), past them where the
/// best is the last (`turn_search_finds_the_best_whole_number`); a bad
/// rate is refused naming its key.
#[test]
fn schemes_sample_at_the_sensors_own_rate() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fog.toml");
    let toml = common::cli::run(["presets", "--toml", "tactical_fog"]);
    let text = String::from_utf8(toml.stdout).unwrap();
    assert!(text.contains("sample_rate_hz = 100.0"), "{text}");
    std::fs::write(
        &file,
        text.replace("sample_rate_hz = 100.0", "sample_rate_hz = 20.0"),
    )
    .unwrap();
    let rate = |args: &[&str], name: &str| {
        let out = dir.path().join(name);
        let mut all = vec![
            "schemes",
            "--lat",
            "45",
            "--budget-s",
            "60",
            "--trials",
            "0",
        ];
        all.extend_from_slice(args);
        all.extend(["--out", out.to_str().unwrap()]);
        let o = common::cli::run(all);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {o:?}");
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
        let search = std::fs::read_to_string(out.join("schemes_search.csv")).unwrap();
        let turns = search
            .lines()
            .filter(|l| l.starts_with("carousel,"))
            .count();
        (m["arguments"]["sample_rate_hz"].as_f64().unwrap(), turns)
    };
    let (fs, turns) = rate(&["--preset", "tactical_fog"], "preset");
    assert_eq!(fs, 100.0);
    assert!(turns >= 64 * 4096 / 6000, "{turns} turn counts tried");
    let sensor = file.to_str().unwrap();
    assert_eq!(rate(&["--sensor", sensor], "file").0, 20.0);
    assert_eq!(
        rate(
            &["--preset", "tactical_fog", "--sample-rate-hz", "2"],
            "flag"
        )
        .0,
        2.0
    );
    assert_eq!(rate(&["--noise-deg-h", "0.01"], "white").0, 0.5);
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[sensor]\nsample_rate_hz = -3\n").unwrap();
    let out = dir.path().join("bad");
    let o = common::cli::run([
        "schemes",
        "--lat",
        "45",
        "--budget-s",
        "60",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    common::cli::assert_refused(
        &o,
        &"sample_rate_hz = -3",
        "sensor.sample_rate_hz",
        Some(&out),
    );
}

/// A scheme comparison whose carousel cells would not fit in what the
/// process may use is refused up front, naming the rate and the sizes,
/// and writes nothing (here under a 4 GB address-space limit: 10⁷ samples
/// at the preset's 100 Hz over 10⁵ s).
#[test]
fn schemes_check_their_memory_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 4000000 && exec \"{}\" schemes --lat 45 --preset tactical_fog --budget-s 1e5 --out \"{}\"",
            common::cli::bin().display(),
            out.display()
        ))
        .output()
        .unwrap();
    common::cli::assert_refused(&o, &"--budget-s 1e5", "--sample-rate-hz = 100", Some(&out));
    assert!(
        common::cli::stderr(&o).contains("10000000 samples"),
        "{o:?}"
    );
}
