//! Throughput of the Monte Carlo kernels, in trials per second, and the
//! kernel against a roofline of the machine the bench runs on.
//!
//! `fig2_kernel`: one cell of Fig. 2 (white noise, estimators (7) and (9)
//! with their statistics) on one thread. `fig2_grid`: the whole default
//! Fig. 2 grid (86 × 7 cells) on all threads. `general_path`: the same cell
//! through the per-trial path (any reading model, any estimator, what
//! `KernelChoice::General` runs). `tactical_fog_eq7_eq9`: (7) and (9) on the
//! paper's six positions with the `tactical_fog` error budget (correlated
//! readings, random scale factor); `lsq_8_plus_2`: `lsq_az` and `lsq_lat`
//! on an 8 + 2 ring with white noise; `carousel_36`: `carousel_az` on 36
//! carousel samples; `gls_8_plus_2_fog`: `gls_az` and `gls_lat` on the ring
//! with the `tactical_fog` budget; each as studies run them
//! (`KernelChoice::Auto`: the fast kernel) and per trial.
//!
//! `roofline/…` ([`roofline`]): the generator alone (xoshiro words, and
//! normals by either table lookup), `atan2` alone, the fused (7)+(9)
//! kernel on normals from an L1-resident table (all but the generator) and
//! drawing its own. At the end (and alone with the filter `ratio`) the
//! kernel and the whole Fig. 2 grid are timed alternately with the fused
//! roofline and their ratio printed: how far the kernel is from its parts
//! here, whatever the machine's speed at the moment. With the filter
//! `best`, every kernel cell above is timed the same way, in many short
//! rounds, for before/after comparisons on a shared machine, after the
//! tactical-FOG carousels of 600, 6·10⁴ and 10⁶ samples (`carousel_az`
//! alone on the reduced path): per trial (the difference of 2¹⁶ and 2²⁶
//! trials), the cell's build and a run's own set-up.

#![deny(clippy::undocumented_unsafe_blocks)]

use criterion::{Criterion, Throughput, criterion_group};
use gyrolat::engine::{self, Cell, Control, KernelChoice};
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

/// `carousel_az` on a carousel of 36 samples of 10° each (white noise).
fn carousel_cell() -> Cell {
    cell(
        0,
        45.0,
        30.0,
        &[EstimatorId::CarouselAz],
        Scan::carousel(36, 10.0).unwrap(),
    )
}

/// Estimators `ids` at φ = 45°, A = 30° on `scan` along `schedule`, with
/// the `tactical_fog` budget and white noise `noise_deg_h` per reading.
fn fog_scan_cell(scan: Scan, schedule: Schedule, noise_deg_h: f64, ids: &[EstimatorId]) -> Cell {
    let s = Sensor::new(20.0, 1.3).unwrap();
    let l = Latitude::from_deg(45.0).unwrap();
    let ins = Instrument::single(s, scan);
    let errors = presets::preset("tactical_fog").unwrap().errors();
    let spec = ErrorSpec {
        noise_rad_s: noise_deg_h * gyrolat::model::earth::DEG_PER_H,
        sensor: &errors,
        scan: &ScanErrors::default(),
        schedule: &schedule,
    };
    let model = reading_model(&ins, l, 30.0, &spec).unwrap();
    let cal = Calibration::perfect(&s, l, 30.0);
    Cell::new(0, &ins, l, 30.0, model, cal, ids).unwrap()
}

/// Estimators `ids` on a carousel of `samples` samples of `dt` s each,
/// 12 turns, with the `tactical_fog` budget (its least squares on the
/// reduced path draws 2 normals a trial whatever `samples` is).
fn fog_carousel_cell(samples: usize, dt: f64, ids: &[EstimatorId]) -> Cell {
    fog_scan_cell(
        Scan::carousel(samples, 12.0 * 360.0 / samples as f64).unwrap(),
        Schedule::uniform(samples, dt, 0.0).unwrap(),
        0.0,
        ids,
    )
}

/// `carousel_az` and `gls_az` on the 600-sample, 1 Hz FOG carousel.
const CAROUSEL_GLS: [EstimatorId; 2] = [EstimatorId::CarouselAz, EstimatorId::GlsAz];

/// `gls_az` and `gls_lat` on an 8 + 2 ring with the `tactical_fog` budget
/// (correlated readings: the GLS weights differ from least squares').
fn gls_cell() -> Cell {
    fog_scan_cell(
        Scan::ring(8, true).unwrap(),
        Schedule::uniform(10, 30.0, 5.0).unwrap(),
        0.01,
        &[EstimatorId::GlsAz, EstimatorId::GlsLat],
    )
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
        b.iter(|| {
            one.install(|| {
                k.run(1, trials, KernelChoice::Auto, &Control::default())
                    .unwrap()
            })
        })
    });
    g.bench_function("general_path_1thread", |b| {
        b.iter(|| {
            one.install(|| {
                k.run(1, trials, KernelChoice::General, &Control::default())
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
    let (carousel, gls) = (carousel_cell(), gls_cell());
    for (name, cell) in [
        ("tactical_fog_eq7_eq9", &fog),
        ("lsq_8_plus_2", &ring),
        ("carousel_36", &carousel),
        ("gls_8_plus_2_fog", &gls),
    ] {
        g.bench_function(format!("{name}_1thread"), |b| {
            b.iter(|| {
                one.install(|| {
                    cell.run(1, trials, KernelChoice::Auto, &Control::default())
                        .unwrap()
                })
            })
        });
        g.bench_function(format!("{name}_per_trial_1thread"), |b| {
            b.iter(|| {
                one.install(|| {
                    cell.run(1, trials, KernelChoice::General, &Control::default())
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
        b.iter(|| {
            engine::run(&cells, 1, per_cell, KernelChoice::Auto, &Control::default()).unwrap()
        })
    });
    // The same grid on one thread: the scaling from 1 to all threads.
    g.bench_function("fig2_grid_1thread", |b| {
        b.iter(|| {
            one.install(|| {
                engine::run(&cells, 1, per_cell, KernelChoice::Auto, &Control::default()).unwrap()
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

/// Every kernel cell above, timed in many short rounds, the cells in turn
/// within each round, the best of each (ns per trial): before/after
/// comparisons on a shared machine, where criterion's means follow the
/// machine's load. Runs alone with the filter `best`.
fn best() {
    if !std::env::args().skip(1).any(|a| a == "best") {
        return;
    }
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let fig2 = [EstimatorId::Eq7, EstimatorId::Eq9];
    let ring = cell(
        0,
        45.0,
        30.0,
        &[EstimatorId::LsqAz, EstimatorId::LsqLat],
        Scan::ring(8, true).unwrap(),
    );
    let cells: Vec<(&str, Cell, u64, KernelChoice)> = vec![
        (
            "fig2_kernel",
            cell(0, 45.0, 30.0, &fig2, Scan::paper_subset(&[P1, P3, P4, P5])),
            1 << 18,
            KernelChoice::Auto,
        ),
        (
            "tactical_fog_eq7_eq9",
            fog_cell(),
            1 << 17,
            KernelChoice::Auto,
        ),
        ("lsq_8_plus_2", ring.clone(), 1 << 16, KernelChoice::Auto),
        (
            "lsq_8_plus_2_per_reading",
            ring.clone(),
            1 << 16,
            KernelChoice::PerReading,
        ),
        (
            "fog_carousel_600",
            fog_carousel_cell(600, 1.0, &CAROUSEL_GLS),
            1 << 16,
            KernelChoice::Auto,
        ),
        (
            "fog_carousel_600_per_reading",
            fog_carousel_cell(600, 1.0, &CAROUSEL_GLS),
            1 << 12,
            KernelChoice::PerReading,
        ),
        ("carousel_36", carousel_cell(), 1 << 14, KernelChoice::Auto),
        ("gls_8_plus_2_fog", gls_cell(), 1 << 15, KernelChoice::Auto),
        (
            "general_path (fig2 cell)",
            cell(0, 45.0, 30.0, &fig2, Scan::paper_subset(&[P1, P3, P4, P5])),
            1 << 14,
            KernelChoice::General,
        ),
        (
            "lsq_8_plus_2_per_trial",
            ring,
            1 << 13,
            KernelChoice::General,
        ),
    ];
    // Real sample rates (issue 27): `carousel_az` alone on 600 samples at
    // 1 Hz, 6·10⁴ at 100 Hz (600 s) and 10⁶ at 1 kHz (1000 s), each
    // cell's set-up timed once as it is built.
    // A run's own set-up (the kernel's maps and the reduced law, `O(n)`)
    // is apart from its trials: each is timed at 2¹⁶ and 2²⁶ trials, the
    // difference per trial the kernel's cost.
    for (samples, dt) in [(600, 1.0), (60_000, 0.01), (1_000_000, 0.001)] {
        let t0 = std::time::Instant::now();
        let c = fog_carousel_cell(samples, dt, &[EstimatorId::CarouselAz]);
        let build = t0.elapsed().as_secs_f64();
        let (mut short, mut long) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            for (n, t) in [(1u64 << 16, &mut short), (1 << 26, &mut long)] {
                let t0 = std::time::Instant::now();
                one.install(|| {
                    c.run(1, n, KernelChoice::Auto, &Control::default())
                        .unwrap()
                });
                *t = t.min(t0.elapsed().as_secs_f64());
            }
        }
        let per_trial = (long - short) / ((1 << 26) - (1 << 16)) as f64;
        println!(
            "best fog_carousel_az_{samples:<8} {:8.2} ns/trial {:8.2} M trials/s; cell built in {build:.3} s, a run's set-up {:.3} s",
            per_trial * 1e9,
            1e-6 / per_trial,
            short - per_trial * (1 << 16) as f64
        );
    }
    let mut best = vec![f64::INFINITY; cells.len()];
    for _ in 0..30 {
        for ((_, c, n, e), b) in cells.iter().zip(best.iter_mut()) {
            let t0 = std::time::Instant::now();
            one.install(|| c.run(1, *n, *e, &Control::default()).unwrap());
            *b = b.min(t0.elapsed().as_secs_f64() / *n as f64);
        }
    }
    for ((name, ..), b) in cells.iter().zip(&best) {
        println!(
            "best {name:28} {:8.2} ns/trial {:8.2} M trials/s",
            b * 1e9,
            1e-6 / b
        );
    }
}

#[cfg(target_arch = "x86_64")]
mod roofline;

/// The Fig. 2 bench cell's parameters for the roofline: readings and σ of
/// positions 1, 3, 4, 5, and the truths of (7) and (9).
#[cfg(target_arch = "x86_64")]
fn roofline_cell() -> roofline::Fig2 {
    let k = cell(
        0,
        45.0,
        30.0,
        &[EstimatorId::Eq7, EstimatorId::Eq9],
        Scan::paper_subset(&[P1, P3, P4, P5]),
    );
    let u = k.model().noise_free();
    let sigma = k.sigma().expect("white noise")[0];
    roofline::Fig2 {
        u0: [u[0], u[1], u[2], u[3]],
        sigma,
        truth: [30f64.to_radians(), 45f64.to_radians()],
        shift: [0.0, 0.0],
    }
}

/// The roofline's parts and the fused kernel, one thread: the generator
/// alone (xoshiro words, normals by either table lookup), `atan2` alone,
/// the fused (7)+(9) kernel on normals from an L1-resident table (all but
/// the generator), and the fused kernel drawing its own normals.
#[cfg(target_arch = "x86_64")]
fn roofline_benches(c: &mut Criterion) {
    if !roofline::available() {
        eprintln!("roofline: this CPU has no AVX-512; skipped");
        return;
    }
    let n = 2048usize;
    let mut g = c.benchmark_group("roofline");
    g.throughput(Throughput::Elements(8 * n as u64));
    g.bench_function("xoshiro_words", |b| {
        let mut r = roofline::Rng8::new(1);
        // SAFETY: `roofline::available` checked AVX-512.
        b.iter(|| std::hint::black_box(unsafe { roofline::words(&mut r, n) }))
    });
    g.throughput(Throughput::Elements(n as u64));
    let mut buf = vec![0.0; n];
    let mut r = roofline::Rng8::new(2);
    g.bench_function("normals_loads", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fill::<false>(&mut r, std::hint::black_box(&mut buf)) })
    });
    g.bench_function("normals_gather", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fill::<true>(&mut r, std::hint::black_box(&mut buf)) })
    });
    let ys: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let xs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
    g.bench_function("atan2", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe {
            roofline::atan2_slice::<false>(&ys, &xs, std::hint::black_box(&mut buf))
        })
    });
    g.bench_function("atan2_fma", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe {
            roofline::atan2_slice::<true>(&ys, &xs, std::hint::black_box(&mut buf))
        })
    });
    let trials = 64 * 8192;
    g.throughput(Throughput::Elements(trials as u64));
    g.sample_size(20);
    let cell = roofline_cell();
    let mut table = [[0.0; 256]; 4];
    for (p, t) in table.iter_mut().enumerate() {
        let mut r = roofline::Rng8::new(10 + p as u64);
        // SAFETY: as above.
        unsafe { roofline::fill::<false>(&mut r, t) };
    }
    g.bench_function("fused_table", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fused_table::<false>(&cell, &table, trials) })
    });
    g.bench_function("fused_table_fma", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fused_table::<true>(&cell, &table, trials) })
    });
    let mut rngs = [3, 4, 5, 6].map(roofline::Rng8::new);
    g.bench_function("fused_loads", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fused::<false, false>(&cell, &mut rngs, trials) })
    });
    g.bench_function("fused_gather", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fused::<true, false>(&cell, &mut rngs, trials) })
    });
    g.bench_function("fused_loads_fma", |b| {
        // SAFETY: as above.
        b.iter(|| unsafe { roofline::fused::<false, true>(&cell, &mut rngs, trials) })
    });
    g.finish();
}

#[cfg(not(target_arch = "x86_64"))]
fn roofline_benches(_: &mut Criterion) {}

criterion_group!(ceiling, roofline_benches);

fn main() {
    best();
    ceiling();
    kernel();
    parts();
    Criterion::default().configure_from_args().final_summary();
    #[cfg(target_arch = "x86_64")]
    ratio();
}

/// The kernel against the roofline in one process, timed alternately (the
/// best of many short rounds each, which finds the quiet moments of a
/// shared machine whose speed drifts): the Fig. 2 kernel
/// (`fig2_kernel_1thread`'s cell) against the fused roofline kernel with
/// either table lookup and against the sum of the roofline's parts (four
/// normals, and the fused kernel on tabled normals); the library's normals
/// against the roofline's; and the whole Fig. 2 grid as `sweep` runs it
/// (602 cells × 10⁵ trials, (7) + (9), one thread) against the fused
/// roofline on as many trials, alternately. Runs when the bench has no
/// filter or the filter `ratio`.
#[cfg(target_arch = "x86_64")]
fn ratio() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let listing = std::env::args().any(|a| a == "--list");
    if !roofline::available() || listing || filters.iter().any(|f| f != "ratio") {
        return;
    }
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let trials = 16 * 8192;
    let fig2 = [EstimatorId::Eq7, EstimatorId::Eq9];
    let p1345 = || Scan::paper_subset(&[P1, P3, P4, P5]);
    let k = cell(0, 45.0, 30.0, &fig2, p1345());
    let rc = roofline_cell();
    let mut rngs = [3, 4, 5, 6].map(roofline::Rng8::new);
    let mut r = roofline::Rng8::new(2);
    let mut buf = vec![0.0; 4 * roofline::BLOCK];
    let mut table = [[0.0; roofline::BLOCK]; 4];
    for (p, t) in table.iter_mut().enumerate() {
        // SAFETY: `roofline::available` checked AVX-512 (for every call below).
        unsafe { roofline::fill::<false>(&mut roofline::Rng8::new(10 + p as u64), t) };
    }
    let time = |f: &mut dyn FnMut()| {
        let t0 = std::time::Instant::now();
        f();
        t0.elapsed().as_secs_f64()
    };
    let mut stream = gyrolat::random::normal::Stream::new(7);
    let pieces = trials / buf.len() * 4;
    let mut best = [f64::INFINITY; 7];
    for _ in 0..40 {
        let t = [
            time(&mut || {
                one.install(|| k.run(1, trials as u64, KernelChoice::Auto, &Control::default()))
                    .unwrap();
            }),
            // SAFETY: as above.
            time(&mut || unsafe {
                std::hint::black_box(roofline::fused::<false, false>(&rc, &mut rngs, trials));
            }),
            // SAFETY: as above.
            time(&mut || unsafe {
                std::hint::black_box(roofline::fused::<true, false>(&rc, &mut rngs, trials));
            }),
            // SAFETY: as above.
            time(&mut || unsafe {
                std::hint::black_box(roofline::fused_table::<false>(&rc, &table, trials));
            }),
            // Four normals per trial.
            // SAFETY: as above.
            time(&mut || unsafe {
                for _ in 0..pieces {
                    roofline::fill::<false>(&mut r, &mut buf);
                }
                std::hint::black_box(&buf);
            }),
            // The same as readings `u0 + σ·z`, as the kernel draws them.
            // SAFETY: as above.
            time(&mut || unsafe {
                for _ in 0..pieces {
                    roofline::fill_affine(&mut r, &mut buf, 1.0, 0.5);
                }
                std::hint::black_box(&buf);
            }),
            time(&mut || {
                for _ in 0..pieces {
                    stream.fill_affine(&mut buf, 1.0, 0.5);
                }
                std::hint::black_box(&buf);
            }),
        ];
        for (b, t) in best.iter_mut().zip(t) {
            *b = b.min(t);
        }
    }
    let per = |t: f64| t / trials as f64 * 1e9;
    let [kernel, loads, gather, tabled, normals, readings, library] = best.map(per);
    let fused = loads.min(gather);
    let parts = tabled + normals;
    println!(
        "\nroofline, one thread, ns per trial (best of 40 alternated rounds of {trials} trials):"
    );
    println!(
        "  Fig. 2 kernel (fig2_kernel_1thread)            {kernel:6.2}  ({:.1} M trials/s)",
        1e3 / kernel
    );
    println!("  fused roofline, normals by loads / by gather   {loads:6.2} / {gather:.2}");
    println!(
        "  its parts: four normals {normals:.2} + the rest on tabled normals {tabled:.2} = {parts:.2}"
    );
    println!("  four normals as readings: library {library:.2}, roofline {readings:.2}");
    println!(
        "kernel / fused roofline = {:.2}; kernel / sum of parts = {:.2}",
        fused / kernel,
        parts / kernel
    );

    // The Fig. 2 grid as `sweep` runs it (each cell's `Cell::run`, which
    // `engine::run` calls on one thread), against the roofline on as many
    // trials: cell by cell, each cell and a roofline run of its size in
    // turn, the best of three passes of each, so that the machine's load,
    // which drifts over the second a whole grid takes, hits both alike.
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
    let per_cell = 100_000u64;
    let roof_n = per_cell as usize / roofline::BLOCK * roofline::BLOCK;
    let mut best_cell = vec![f64::INFINITY; cells.len()];
    let mut best_roof = vec![f64::INFINITY; cells.len()];
    for _ in 0..3 {
        for ((c, b), r) in cells
            .iter()
            .zip(best_cell.iter_mut())
            .zip(best_roof.iter_mut())
        {
            *b = b.min(time(&mut || {
                one.install(|| c.run(42, per_cell, KernelChoice::Auto, &Control::default()))
                    .unwrap();
            }));
            // SAFETY: as above.
            let t = time(&mut || unsafe {
                std::hint::black_box(roofline::fused::<false, false>(&rc, &mut rngs, roof_n));
            });
            *r = r.min(t / roof_n as f64 * per_cell as f64);
        }
    }
    let total: f64 = best_cell.iter().sum();
    let grid = total / (per_cell as f64 * cells.len() as f64) * 1e9;
    let roof = best_roof.iter().sum::<f64>() / (per_cell as f64 * cells.len() as f64) * 1e9;
    let best = [total];
    println!(
        "Fig. 2 grid, 602 cells x 1e5 trials, one thread (each cell's best of 3): {:.3} s, \
         {:.1} M trials/s; roofline {:.1} M trials/s; grid / fused roofline = {:.2}",
        best[0],
        1e3 / grid,
        1e3 / roof,
        roof / grid
    );
}
