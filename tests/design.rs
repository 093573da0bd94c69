//! Design to a target (issue 36): the shortest time each scheme needs to
//! an accuracy, and the table's limits on every scheme's search. The
//! carousel's time against its white-noise closed form, the bisection's
//! answer against its own candidates, the table's turn times against the
//! trapezoidal profile, and bad input.

use crate::common;

use common::cli::{assert_refused, gyrolat, write};
use gyrolat::engine::Control;
use gyrolat::estimators::{EstimatorId, Quantity};
use gyrolat::io::study_file::StudyFile;
use gyrolat::model::earth::EARTH_RATE_RAD_S as U;
use gyrolat::studies::schemes::{SchemeRow, SchemesReport, SchemesRequest, Table, Target, run};

fn request(sensor: &str, trials: i64, lat: f64, rate_hz: f64) -> SchemesRequest {
    let mut file = StudyFile::parse(&format!("[sensor]\n{sensor}\n"), "test").unwrap();
    file.set_run(Some(trials), Some(7), None).unwrap();
    let study = file.one_valued().unwrap().with_trials(trials as u64);
    SchemesRequest::at_budget(study, lat, 30.0, 600.0, rate_hz)
}

fn row<'a>(r: &'a SchemesReport, scheme: &str, id: EstimatorId) -> &'a SchemeRow {
    r.rows
        .iter()
        .find(|x| x.scheme == scheme && x.estimator == id)
        .unwrap_or_else(|| panic!("no {scheme} {id} row: {:?}", r.left_out))
}

/// With angle random walk alone a carousel's σ_A is √(2/T)·N/(Ω cos φ)
/// (the sum of cos² over whole turns is half the samples), so the time to
/// σ is T = 2N²/(σ Ω cos φ)²; the search's answer is no shorter and
/// within its bisection's 0.6 % of it (the sweep's sinc at 1 Hz costs
/// under 10⁻⁵).
#[test]
fn a_white_noise_carousel_needs_its_closed_form_time() {
    let (lat, target_deg, arw) = (52.0_f64, 1.0_f64, 0.2_f64);
    let mut req = request(&format!("arw_deg_rt_h = {arw}"), 0, lat, 1.0);
    req.target = Some(Target {
        deg: target_deg,
        quantity: Some(Quantity::Azimuth),
        max_budget_s: 86_400.0,
    });
    let r = run(&req, &Control::default()).unwrap();
    let n = (arw / 60.0).to_radians(); // rad/√s
    let t_cf = 2.0 * (n / (target_deg.to_radians() * U * lat.to_radians().cos())).powi(2);
    let t = row(&r, "carousel", EstimatorId::CarouselAz).scan_s;
    assert!(
        t >= t_cf * (1.0 - 1e-9) && t <= t_cf * 1.01,
        "carousel needs {t} s, closed form {t_cf} s"
    );
    assert!((10_000.0..12_000.0).contains(&t_cf), "{t_cf}");
}

/// A target search's rows are ranked by the time each needs, each
/// chooser's merit at the answer meets the target, the candidate just
/// below the answer (the bisection's last lower end) does not and lies
/// within 0.6 % of it, and the Monte Carlo at the answer agrees with the
/// expected RMS there (10 %: about six standard errors at 2000 trials).
#[test]
fn a_target_search_gives_the_shortest_time_that_meets_it() {
    let mut req = request("preset = \"tactical_fog\"", 2000, 45.0, 1.0);
    let target = 0.3;
    req.target = Some(Target {
        deg: target,
        quantity: Some(Quantity::Azimuth),
        max_budget_s: 86_400.0,
    });
    req.table.max_rate_deg_s = Some(30.0);
    let r = run(&req, &Control::default()).unwrap();
    assert!(
        r.rows.windows(2).all(|w| w[0].scan_s <= w[1].scan_s),
        "ranked by time"
    );
    let choosers: Vec<_> = r
        .time_curve
        .iter()
        .map(|p| (p.scheme, p.estimator))
        .collect();
    let mut checked = 0;
    for x in &r.rows {
        if !choosers.contains(&(x.scheme, x.estimator)) {
            continue;
        }
        checked += 1;
        assert_eq!(x.meets_target, Some(true), "{} {}", x.scheme, x.estimator);
        assert!(x.expected_median_rms_deg.unwrap() <= target);
        let below = r
            .time_curve
            .iter()
            .filter(|p| p.scheme == x.scheme && p.scan_s < x.scan_s * (1.0 - 1e-12))
            .max_by(|a, b| a.scan_s.total_cmp(&b.scan_s))
            .unwrap_or_else(|| panic!("{}: no candidate below", x.scheme));
        assert!(
            below.expected_median_rms_deg > target,
            "{}: {below:?}",
            x.scheme
        );
        assert!(
            x.scan_s / below.scan_s < 1.006,
            "{}: {} vs {}",
            x.scheme,
            x.scan_s,
            below.scan_s
        );
        if let (Some(mc), Some(e)) = (x.mc_rms_deg, x.expected_rms_deg) {
            assert!(
                (mc / e - 1.0).abs() < 0.1,
                "{} {}: MC {mc} vs {e}",
                x.scheme,
                x.estimator
            );
        }
        if let Some(w) = x.rate_deg_s {
            assert!(w <= 30.0 * (1.0 + 1e-12), "{}: {w} °/s", x.scheme);
        }
    }
    assert_eq!(checked, 7, "every scheme reaches 0.3° in a day");
}

/// The table's limits: no carousel faster than the rate limit (5 °/s,
/// below the 11 °/s the search takes without it), its spin-up at the
/// acceleration limit inside the budget, and each stop-and-go transition
/// the mean of its turns at the trapezoidal profile (θ/ω + ω/α above
/// ω²/α = 1.25°, 2√(θ/α) below) plus the settling; a flat transition
/// shorter than the turns does not cut them short.
#[test]
fn every_scheme_keeps_to_the_table() {
    let free = run(
        &request("preset = \"tactical_fog\"", 0, 45.0, 1.0),
        &Control::default(),
    )
    .unwrap();
    let unlimited = row(&free, "carousel", EstimatorId::CarouselAz)
        .rate_deg_s
        .unwrap();
    assert!(unlimited > 5.0, "the limit must bind: {unlimited}");
    let mut req = request("preset = \"tactical_fog\"", 0, 45.0, 1.0);
    req.table = Table {
        max_rate_deg_s: Some(5.0),
        max_accel_deg_s2: Some(20.0),
        settle_s: 2.0,
        ..Table::default()
    };
    let r = run(&req, &Control::default()).unwrap();
    let c = row(&r, "carousel", EstimatorId::CarouselAz);
    let w = c.rate_deg_s.unwrap();
    assert!(w <= 5.0 * (1.0 + 1e-12), "{w}");
    assert!((c.spin_up_s.unwrap() - w / 20.0).abs() < 1e-9);
    assert!((c.scan_s - 600.0).abs() < 1e-9);
    let trapezoid = |deg: f64| {
        if deg >= 1.25 {
            deg / 5.0 + 0.25
        } else {
            2.0 * (deg / 20.0_f64).sqrt()
        }
    };
    let m = row(&r, "maytag", EstimatorId::TwoPosAz);
    assert!((m.transition_s.unwrap() - (trapezoid(180.0) + 2.0)).abs() < 1e-9);
    let ring = row(&r, "ring", EstimatorId::LsqAz);
    let n = ring.ring_positions.unwrap() as f64;
    assert!(
        (ring.transition_s.unwrap() - (trapezoid(360.0 / n) + 2.0)).abs() < 1e-9,
        "{n} positions: {:?}",
        ring.transition_s
    );
    for x in &r.rows {
        assert!(
            (x.scan_s - 600.0).abs() < 1e-6,
            "{}: {}",
            x.scheme,
            x.scan_s
        );
    }
    // [schedule] transition_s = 1 on a 5 °/s table: a flip still takes 36.25 s.
    req.table.transition_s = Some(1.0);
    let r = run(&req, &Control::default()).unwrap();
    let m = row(&r, "maytag", EstimatorId::TwoPosAz);
    assert!((m.transition_s.unwrap() - (trapezoid(180.0) + 2.0)).abs() < 1e-9);
}

#[test]
fn design_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let table = write(dir.path(), "table.toml", "[table]\nmax_rate_deg_s = 30\n");
    let base = [
        "schemes",
        "--lat",
        "45",
        "--preset",
        "tactical_fog",
        "--sample-rate-hz",
        "1",
    ];
    for (args, key) in [
        (vec!["--target-deg", "0"], "--target-deg"),
        (vec!["--target-deg", "-1"], "--target-deg"),
        (vec!["--target-deg", "NaN"], "--target-deg"),
        (
            vec!["--target-deg", "1", "--max-budget-s", "0"],
            "--max-budget-s",
        ),
        (
            vec!["--budget-s", "600", "--max-rate-deg-s", "0"],
            "--max-rate-deg-s",
        ),
        (
            vec!["--budget-s", "600", "--max-accel-deg-s2", "-1"],
            "--max-accel-deg-s2",
        ),
        (vec!["--budget-s", "600", "--settle-s", "-1"], "--settle-s"),
        (
            vec!["--budget-s", "600", "--max-angle-deg", "0"],
            "--max-angle-deg",
        ),
        // No scheme reaches it: each one's best is said.
        (
            vec![
                "--target-deg",
                "0.001",
                "--max-budget-s",
                "100",
                "--quantity",
                "azimuth",
            ],
            "--target-deg",
        ),
        // No slip rings and a settling longer than the budget: nothing fits.
        (
            vec![
                "--budget-s",
                "100",
                "--settle-s",
                "200",
                "--max-angle-deg",
                "190",
            ],
            "--settle-s",
        ),
        // A turn limit that leaves nothing, named as it was given.
        (
            vec![
                "--budget-s",
                "600",
                "--max-rate-deg-s",
                "0.01",
                "--settle-s",
                "0.1",
            ],
            "--max-rate-deg-s",
        ),
        // Nothing fits in the longest time: that time is named.
        (
            vec!["--target-deg", "0.3", "--max-budget-s", "0.5"],
            "--max-budget-s",
        ),
        (
            vec!["--budget-s", "600", "--quantity", "azimuth"],
            "--quantity",
        ),
        (
            vec!["--budget-s", "600", "--max-budget-s", "100"],
            "--max-budget-s",
        ),
        (vec!["--budget-s", "600", "--target-deg", "1"], "--budget-s"),
    ] {
        let out_dir = dir.path().join("o");
        let o = gyrolat()
            .args(base)
            .args(&args)
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap();
        assert_refused(&o, &args, key, Some(&out_dir));
        if args.contains(&"0.001") {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains("carousel") && err.contains("maytag"), "{err}");
        }
    }
    // [table] belongs to schemes; point refuses it.
    let out = gyrolat()
        .args(["point", "--lat", "45", "--az", "30", "--config"])
        .arg(&table)
        .output()
        .unwrap();
    assert_refused(&out, &"point with [table]", "table", None);
    // schemes reads it.
    let out = gyrolat()
        .args([
            "schemes",
            "--lat",
            "45",
            "--budget-s",
            "600",
            "--trials",
            "0",
            "--config",
        ])
        .arg(&table)
        .arg("--out")
        .arg(dir.path().join("t"))
        .output()
        .unwrap();
    common::cli::assert_success(&out, &"schemes with [table]");
    let csv = std::fs::read_to_string(dir.path().join("t").join("schemes.csv")).unwrap();
    assert!(csv.lines().count() > 5);
}

/// The error budget of the chosen design adds up: its random sources'
/// σ in quadrature are the row's first-order σ (the sources are
/// independent), its systematic terms' errors sum to the row's
/// first-order systematic error (the calibration is perfect here), and
/// it is the budget of the best-ranked row of each quantity.
#[test]
fn the_chosen_designs_budget_adds_up() {
    let r = run(
        &request("preset = \"tactical_mems\"", 0, 45.0, 1.0),
        &Control::default(),
    )
    .unwrap();
    for q in [Quantity::Azimuth, Quantity::Latitude] {
        let best = gyrolat::studies::schemes::ranked(&r.rows, q, false, false)[0];
        let bars: Vec<_> = r.budget.iter().filter(|b| b.quantity == q).collect();
        assert!(
            bars.iter()
                .all(|b| b.scheme == best.scheme && b.estimator == best.estimator),
            "{q}: {bars:?}"
        );
        let sd = bars
            .iter()
            .filter_map(|b| b.first_order_std_deg)
            .map(|s| s * s)
            .sum::<f64>()
            .sqrt();
        let sys: f64 = bars
            .iter()
            .filter_map(|b| b.first_order_systematic_deg)
            .sum();
        let want_sd = best.first_order_std_deg.unwrap();
        let want_sys = best.first_order_systematic_deg.unwrap();
        assert!((sd / want_sd - 1.0).abs() < 1e-9, "{q}: {sd} vs {want_sd}");
        assert!(
            (sys - want_sys).abs() < 1e-9 * want_sys.abs().max(1e-6),
            "{q}: {sys} vs {want_sys}"
        );
        assert!(bars.len() >= 3, "{q}: {bars:?}");
    }
}
