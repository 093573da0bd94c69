//! The Monte Carlo engine: reproducibility, agreement of its two paths,
//! calibration of its confidence intervals, undefined trials.

use crate::common;

use common::closed_forms as cf;
use common::fixtures::white_paper_cell;
use gyrolat::engine::{self, Cell, CellResult, Control, KernelChoice};
use gyrolat::estimators::EstimatorId;

/// σ_U/(kU) of every cell here: the first-order regime.
const RATIO: f64 = 1e-3;

fn cell(index: u64, lat: f64, az: f64, ids: &[EstimatorId]) -> Cell {
    white_paper_cell(index, lat, az, RATIO, ids)
}

fn grid(ids: &[EstimatorId]) -> Vec<Cell> {
    let mut v = Vec::new();
    for (i, lat) in [-60.0, -5.0, 0.0, 33.0, 80.0].into_iter().enumerate() {
        for (j, az) in [0.0, 100.0, -170.0].into_iter().enumerate() {
            v.push(cell((i * 3 + j) as u64, lat, az, ids));
        }
    }
    v
}

fn run_on(threads: usize, cells: &[Cell], trials: u64, engine: KernelChoice) -> Vec<CellResult> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| engine::run(cells, 7, trials, engine, &Control::default()).unwrap())
}

#[test]
fn same_results_to_the_last_bit_on_any_thread_count() {
    // The fast kernel alone (what fig2 runs), and a mix with the general path.
    let fast = [EstimatorId::Eq7, EstimatorId::Eq9];
    assert!(gyrolat::engine::fast::FastKernel::for_cell(&grid(&fast)[0]).is_some());
    let mixed = [
        EstimatorId::Eq7,
        EstimatorId::Eq9,
        EstimatorId::Eq2,
        EstimatorId::LsqLat,
    ];
    assert!(gyrolat::engine::fast::FastKernel::for_cell(&grid(&mixed)[0]).is_none());
    for ids in [&fast[..], &mixed[..]] {
        bit_identical(&grid(ids));
    }
}

/// Listing more estimators does not change an estimator's numbers: all draw
/// the same readings, whichever path computes them.
#[test]
fn an_estimator_does_not_depend_on_its_neighbours() {
    let a = cell(5, 30.0, 40.0, &[EstimatorId::Eq7, EstimatorId::Eq9]);
    let b = cell(
        5,
        30.0,
        40.0,
        &[
            EstimatorId::Eq2,
            EstimatorId::Eq9,
            EstimatorId::LsqAz,
            EstimatorId::Eq7,
        ],
    );
    let ra = a
        .run(1, 20_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    let rb = b
        .run(1, 20_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    assert_eq!(ra.estimators[0], rb.estimators[3]);
    assert_eq!(ra.estimators[1], rb.estimators[1]);
}

/// Golden values: a change here changes published numbers (the stream, the
/// generator, the kernel or the accumulation), and must be deliberate.
#[test]
fn golden_moments() {
    let c = cell(
        3,
        52.0,
        70.0,
        &[EstimatorId::Eq7, EstimatorId::Eq9, EstimatorId::Eq2],
    );
    let r = c
        .run(2024, 20_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    let bits: Vec<(u64, u64)> = r
        .estimators
        .iter()
        .map(|e| (e.moments.mean.to_bits(), e.moments.m2.to_bits()))
        .collect();
    assert_eq!(bits, GOLDEN, "{bits:#x?}");
}

fn bit_identical(cells: &[Cell]) {
    // 3.5 batches per cell, so partial batches and several chunks are exercised.
    let trials = 3 * 8192 + 4000;
    let one = run_on(1, cells, trials, KernelChoice::Auto);
    for threads in [2, 3, 8] {
        assert_eq!(
            one,
            run_on(threads, cells, trials, KernelChoice::Auto),
            "{threads} threads"
        );
    }
    // A shard of the cells gives the same numbers as the whole run.
    let shard: Vec<Cell> = cells.iter().skip(1).step_by(3).cloned().collect();
    let part = run_on(2, &shard, trials, KernelChoice::Auto);
    for r in part {
        assert_eq!(Some(&r), one.iter().find(|o| o.index == r.index));
    }
}

#[test]
fn seeds_change_the_numbers() {
    let c = cell(0, 45.0, 30.0, &[EstimatorId::Eq7]);
    let a = c
        .run(1, 10_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    let b = c
        .run(2, 10_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    assert_ne!(a.estimators[0].moments, b.estimators[0].moments);
}

/// The fast kernel and the general path draw the same readings, so they
/// agree to rounding: their `atan2`s differ by a few ulp and they add in a
/// different order. So their σ agree to 1e-9 relative and their means to
/// 1e-9 σ, far inside the Monte Carlo's own error (σ/√n ≈ 2e-3 σ here):
/// a kernel that drew other readings, or mishandled one, would be off by
/// that much.
#[test]
fn fast_kernel_agrees_with_the_general_path() {
    let ids = [
        EstimatorId::Eq5,
        EstimatorId::Eq7,
        EstimatorId::Eq9,
        EstimatorId::Eq8Eq7,
        EstimatorId::SixLat,
    ];
    let mut cells = grid(&ids);
    cells.truncate(8);
    let trials = 200_000;
    let fast = run_on(2, &cells, trials, KernelChoice::Auto);
    let general = run_on(2, &cells, trials, KernelChoice::General);
    for (f, g) in fast.iter().zip(&general) {
        for (a, b) in f.estimators.iter().zip(&g.estimators) {
            let (sa, sb) = (a.moments.std().unwrap(), b.moments.std().unwrap());
            assert!(
                (sa - sb).abs() <= 1e-9 * sb,
                "cell {} {:?}: σ {sa} vs {sb}",
                f.index,
                a.id
            );
            let (ma, mb) = (a.moments.mean, b.moments.mean);
            assert!(
                (ma - mb).abs() <= 1e-9 * sb,
                "cell {} {:?}: mean {ma} vs {mb} (σ {sb})",
                f.index,
                a.id
            );
            assert_eq!((a.undefined, b.undefined), (0, 0));
            assert_eq!(a.moments.n, b.moments.n);
        }
    }
}

/// Coverage of the 95 % interval for σ, against the closed form of (5),
/// σ_A = σ_U/(√2·kU·cos φ), over 400 independent seeded cells. If the
/// interval is right, the number covered is Binomial(400, 0.95): mean 380,
/// sd 4.36. The accepted band 360..=396 (90–99 %) is −4.6 to +3.7 sd, so the
/// test fails by chance with probability < 1e-4; the seed is fixed, so it
/// does not flake at all.
#[test]
fn confidence_intervals_cover_the_true_sigma_95_percent_of_the_time() {
    let cells: Vec<Cell> = (0..400)
        .map(|i| {
            let lat = -70.0 + 140.0 * (i as f64 + 0.5) / 400.0;
            let az = (i as f64 * 37.0) % 360.0 - 180.0;
            cell(i, lat, az, &[EstimatorId::Eq5])
        })
        .collect();
    let res = run_on(2, &cells, 20_000, KernelChoice::Auto);
    let covered = cells
        .iter()
        .zip(&res)
        .filter(|(c, r)| {
            let truth = RATIO / (2f64.sqrt() * c.lat().rad().cos());
            let (lo, hi) = r.estimators[0].moments.std_ci95().unwrap();
            lo <= truth && truth <= hi
        })
        .count();
    assert!((360..=396).contains(&covered), "covered {covered} of 400");
}

#[test]
fn pole_trials_are_undefined_for_azimuth_and_counted() {
    for lat in [90.0, -90.0] {
        let c = cell(
            0,
            lat,
            20.0,
            &[EstimatorId::Eq7, EstimatorId::Eq2, EstimatorId::Eq9],
        );
        for engine in [KernelChoice::Auto, KernelChoice::General] {
            let r = c.run(3, 10_000, engine, &Control::default()).unwrap();
            let [az, az2, la] = &r.estimators[..] else {
                panic!()
            };
            assert_eq!((az.undefined, az.moments.n), (10_000, 0));
            assert_eq!(az2.undefined, 10_000);
            assert_eq!(la.undefined, 0);
            // At the pole √((2U4−U1−U3)² + (U1−U3)²) is noise alone (Rayleigh),
            // so first order does not hold: φ̂ = atan2(z, r ≥ 0) never passes the
            // pole and the error is one-sided, mean ≈ −E[r]/(2kU) with
            // r = |(N(0, 2σ²), N(0, 6σ²))|.
            let m = la.moments;
            assert!(m.std().unwrap().is_finite() && m.std().unwrap() > 0.0);
            let sign = if lat > 0.0 { -1.0 } else { 1.0 };
            assert!(
                sign * m.mean > 3.0 * m.mean_se().unwrap(),
                "{lat}: mean {}",
                m.mean
            );
        }
    }
}

#[test]
fn point_45_30_matches_first_order_within_half_a_percent() {
    // Issue 3, done-when: 10⁶ trials at σ_U/(kU) = 1e-3.
    let c = cell(0, 45.0, 30.0, &[EstimatorId::Eq7, EstimatorId::Eq9]);
    let r = c
        .run(42, 1_000_000, KernelChoice::Auto, &Control::default())
        .unwrap();
    let (phi, a) = (45f64.to_radians(), 30f64.to_radians());
    let expect = [cf::sigma_eq7(phi, a) * RATIO, cf::sigma_eq9(phi, a) * RATIO];
    for (st, e) in r.estimators.iter().zip(expect) {
        let s = st.moments.std().unwrap();
        assert!((s / e - 1.0).abs() < 0.005, "{:?}: {s} vs {e}", st.id);
    }
}

const GOLDEN: [(u64, u64); 3] = [
    (0x3ee2_2e83_5707_ddcc, 0x3fa0_d387_3b68_b0c6),
    (0x3ed1_d0a5_dc3b_661e, 0x3f93_e3cf_7eb4_f3c5),
    (0x3ef5_2841_0e22_e4c3, 0x3faf_3599_c2d5_8c7f),
];
