//! Throughput of the Monte Carlo kernels, in trials per second.
//!
//! `fig2_kernel`: one cell of Fig. 2 (white noise, estimators (7) and (9)
//! with their statistics) on one thread. `fig2_grid`: the whole default
//! Fig. 2 grid (86 × 7 cells) on all threads. `general_path`: the same cell
//! through the per-trial path (any reading model, any estimator, what
//! `Engine::General` runs). `tactical_fog_eq7_eq9`: (7) and (9) on the
//! paper's six positions with the `tactical_fog` error budget (correlated
//! readings, random scale factor), and `lsq_8_plus_2`: `lsq_az` and
//! `lsq_lat` on an 8 + 2 ring with white noise, both as studies run them
//! (`Engine::Auto`: the fast kernel) and per trial.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyrolat::engine::{self, Cell, Control, Engine};
use gyrolat::estimators::EstimatorId;
use gyrolat::model::earth::{EARTH_RATE_RAD_S as U, Latitude};
use gyrolat::model::imperfections::{ErrorSpec, ScanErrors, Schedule, presets, reading_model};
use gyrolat::model::instrument::Instrument;
use gyrolat::model::scan::{PaperPosition::*, Scan};
use gyrolat::model::sensor::{Calibration, Sensor};

fn cell(index: u64, lat: f64, az: f64, ids: &[EstimatorId], scan: Scan) -> Cell {
    let s = Sensor::new(50.0, 1.3).unwrap();
    let l = Latitude::from_deg(lat).unwrap();
    let ins = Instrument::single(s, scan);
    Cell::white_noise(
        index,
        &ins,
        l,
        az,
        1e-3 * 1.3 * U,
        Calibration::perfect(&s, l, az),
        ids,
    )
    .unwrap()
}

/// (7) and (9) on the paper's scan with the `tactical_fog` budget, σ_U =
/// 0.01 °/h, 60 s dwells and 10 s turns (`/work`-style study defaults).
fn fog_cell() -> Cell {
    let s = Sensor::new(20.0, 1.3).unwrap();
    let l = Latitude::from_deg(45.0).unwrap();
    let ins = Instrument::single(s, Scan::paper());
    let errors = presets::preset("tactical_fog").unwrap().errors();
    let schedule = Schedule::uniform(6, 60.0, 10.0).unwrap();
    let spec = ErrorSpec {
        noise_rad_s: 0.01 * gyrolat::model::earth::DEG_PER_H,
        sensor: &errors,
        scan: &ScanErrors::default(),
        schedule: &schedule,
    };
    let model = reading_model(&ins, l, 30.0, &spec).unwrap();
    assert!(model.white_noise().is_none());
    Cell::new(
        0,
        &ins,
        l,
        30.0,
        model,
        Calibration::perfect(&s, l, 30.0),
        &[EstimatorId::Eq7, EstimatorId::Eq9],
    )
    .unwrap()
}

fn benches(c: &mut Criterion) {
    let fig2 = [EstimatorId::Eq7, EstimatorId::Eq9];
    let p1345 = || Scan::paper_subset(&[P1, P3, P4, P5]);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let trials = 64 * 8192;

    let mut g = c.benchmark_group("kernel");
    g.throughput(Throughput::Elements(trials));
    g.sample_size(20);
    let k = cell(0, 45.0, 30.0, &fig2, p1345());
    g.bench_function("fig2_kernel_1thread", |b| {
        b.iter(|| one.install(|| k.run(1, trials, Engine::Auto, &Control::default()).unwrap()))
    });
    g.bench_function("general_path_1thread", |b| {
        b.iter(|| {
            one.install(|| {
                k.run(1, trials, Engine::General, &Control::default())
                    .unwrap()
            })
        })
    });
    let ring = cell(
        0,
        45.0,
        30.0,
        &[EstimatorId::LsqAz, EstimatorId::LsqLat],
        Scan::ring(8, true).unwrap(),
    );
    let fog = fog_cell();
    for (name, cell) in [("tactical_fog_eq7_eq9", &fog), ("lsq_8_plus_2", &ring)] {
        g.bench_function(format!("{name}_1thread"), |b| {
            b.iter(|| {
                one.install(|| {
                    cell.run(1, trials, Engine::Auto, &Control::default())
                        .unwrap()
                })
            })
        });
        g.bench_function(format!("{name}_per_trial_1thread"), |b| {
            b.iter(|| {
                one.install(|| {
                    cell.run(1, trials, Engine::General, &Control::default())
                        .unwrap()
                })
            })
        });
    }
    g.finish();

    let cells: Vec<Cell> = (0..86)
        .flat_map(|i| (0..7).map(move |j| (i, j)))
        .map(|(i, j)| {
            cell(
                (i * 7 + j) as u64,
                i as f64,
                15.0 * j as f64,
                &fig2,
                p1345(),
            )
        })
        .collect();
    let per_cell = 8192;
    let mut g = c.benchmark_group("grid");
    g.throughput(Throughput::Elements(per_cell * cells.len() as u64));
    g.sample_size(10);
    g.bench_function("fig2_grid_all_threads", |b| {
        b.iter(|| engine::run(&cells, 1, per_cell, Engine::Auto, &Control::default()).unwrap())
    });
    // The same grid on one thread: the scaling from 1 to all threads.
    g.bench_function("fig2_grid_1thread", |b| {
        b.iter(|| {
            one.install(|| {
                engine::run(&cells, 1, per_cell, Engine::Auto, &Control::default()).unwrap()
            })
        })
    });
    g.finish();
}

criterion_group!(kernel, benches);

fn components(c: &mut Criterion) {
    use rand::{RngExt, SeedableRng};
    use rand_distr::StandardNormal;
    let n = 8192usize;
    let mut g = c.benchmark_group("components");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("rand_distr_normals", |b| {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
        let mut buf = vec![0.0f64; n];
        b.iter(|| {
            for x in buf.iter_mut() {
                *x = rng.sample(StandardNormal);
            }
            std::hint::black_box(&buf);
        })
    });
    g.bench_function("ziggurat_fill", |b| {
        let mut buf = vec![0.0f64; n];
        let mut k = 0;
        b.iter(|| {
            k += 1;
            gyrolat::random::normal::fill(k, &mut buf);
            std::hint::black_box(&buf);
        })
    });
    g.bench_function("atan2_poly", |b| {
        let ys: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let xs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut out = vec![0.0f64; n];
        b.iter(|| {
            for ((o, &y), &x) in out.iter_mut().zip(&ys).zip(&xs) {
                *o = gyrolat::engine::fast::atan2(y, x);
            }
            std::hint::black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(parts, components);
criterion_main!(kernel, parts);
