//! The fast kernel on error models and least squares (issue 20): the same
//! readings as the per-trial path, so the same numbers to rounding, and
//! the same bits on any thread count and shard.

use crate::common;

use common::fixtures::{sensor, spec_paper_cell};
use gyrolat::engine::{self, Cell, CellResult, Control, KernelChoice, fast::FastKernel};
use gyrolat::estimators::EstimatorId::{self, *};
use gyrolat::model::earth::{DEG_PER_H, Latitude};
use gyrolat::model::imperfections::{
    ErrorSpec, ScanErrors, Schedule, SensorErrors, presets, reading_model,
};
use gyrolat::model::instrument::Instrument;
use gyrolat::model::scan::Scan;
use gyrolat::model::sensor::Calibration;

/// Every estimator the kernel runs on a scan with the paper's positions.
const PAPER: [EstimatorId; 9] = [Eq5, Eq7, Eq9, Eq8Eq7, SixLat, LsqAz, LsqLat, GlsAz, GlsLat];

fn fog() -> SensorErrors {
    presets::preset("tactical_fog").unwrap().errors()
}

/// Every non-Gaussian term at once: random scale factor, random and
/// systematic indexing, quantisation, asymmetry, non-linearity, with the
/// correlated Gaussian part of the tactical FOG.
fn everything() -> (SensorErrors, ScanErrors) {
    let e = SensorErrors {
        quantization_arcsec: 0.5,
        ..fog()
    };
    let g = ScanErrors {
        indexing_error_arcsec: 3.0,
        indexing_noise_arcsec: 2.0,
        tilt_north_arcsec: 5.0,
        vertical_up_error_arcsec: 4.0,
        ..ScanErrors::default()
    };
    (e, g)
}

fn paper_cells(e: &SensorErrors, g: &ScanErrors, ids: &[EstimatorId]) -> Vec<Cell> {
    let sch = Schedule::uniform(6, 60.0, 10.0).unwrap();
    let spec = ErrorSpec {
        noise_rad_s: 0.003 * DEG_PER_H,
        sensor: e,
        scan: g,
        schedule: &sch,
    };
    [(-40.0, 10.0), (5.0, 200.0), (61.0, 140.0)]
        .into_iter()
        .enumerate()
        .map(|(i, (lat, az))| spec_paper_cell(i as u64, sensor(), lat, az, &spec, ids))
        .collect()
}

/// Least squares on an 8 + 2 ring (white noise, or the tactical FOG), and
/// the azimuth alone on a horizontal ring.
fn ring_cells(e: &SensorErrors) -> Vec<Cell> {
    let mut v = Vec::new();
    for (i, (lat, az, vertical)) in [
        (30.0, 20.0, true),
        (-70.0, 300.0, true),
        (45.0, 75.0, false),
    ]
    .into_iter()
    .enumerate()
    {
        let s = sensor();
        let l = Latitude::from_deg(lat).unwrap();
        let ins = Instrument::single(s, Scan::ring(8, vertical).unwrap());
        let sch = Schedule::uniform(ins.n_readings(), 30.0, 5.0).unwrap();
        let spec = ErrorSpec {
            noise_rad_s: 0.01 * DEG_PER_H,
            sensor: e,
            scan: &ScanErrors::default(),
            schedule: &sch,
        };
        let ids: &[EstimatorId] = if vertical {
            &[LsqAz, LsqLat, GlsAz, GlsLat]
        } else {
            &[LsqAz, GlsAz]
        };
        let model = reading_model(&ins, l, az, &spec).unwrap();
        let cal = Calibration::perfect(&s, l, az);
        v.push(Cell::new(10 + i as u64, &ins, l, az, model, cal, ids).unwrap());
    }
    v
}

fn all_cells() -> Vec<Cell> {
    let (e, g) = everything();
    let mut v = paper_cells(&fog(), &ScanErrors::default(), &PAPER);
    v.extend(paper_cells(&e, &g, &PAPER));
    v.extend(ring_cells(&SensorErrors::default()));
    v.extend(ring_cells(&fog()));
    // Distinct cell indices: distinct streams.
    v.into_iter()
        .enumerate()
        .map(|(i, c)| c.with_index(i as u64))
        .collect()
}

fn run_on(threads: usize, cells: &[Cell], trials: u64, engine: KernelChoice) -> Vec<CellResult> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| engine::run(cells, 7, trials, engine, &Control::default()).unwrap())
}

#[test]
fn the_kernel_runs_error_models_and_least_squares() {
    for c in all_cells() {
        assert!(
            FastKernel::for_cell(&c).is_some(),
            "cell {}: {:?}",
            c.index(),
            c.model()
        );
    }
}

/// Without its reduced path the kernel draws the readings of the per-trial
/// path (bit for bit) and least squares forms
/// the same `w`, so each trial's estimate differs by the few ulp of the
/// two `atan2`s, and the moments by rounding: a relative difference of
/// 1e-9 of σ would already be a bug (statistical agreement alone, within
/// 5 SE, would pass far larger ones). Undefined counts are equal.
#[test]
fn the_kernel_agrees_with_the_per_trial_path_to_rounding() {
    let cells = all_cells();
    let trials = 2 * 8192 + 1000;
    let fast = run_on(2, &cells, trials, KernelChoice::PerReading);
    let slow = run_on(2, &cells, trials, KernelChoice::General);
    for (f, s) in fast.iter().zip(&slow) {
        for (a, b) in f.estimators.iter().zip(&s.estimators) {
            let what = format!("cell {} {}", f.index, a.id);
            assert_eq!(
                (a.undefined, a.moments.n),
                (b.undefined, b.moments.n),
                "{what}"
            );
            let sd = b.moments.std().unwrap();
            assert!(sd > 0.0, "{what}");
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * sd;
            assert!(close(a.moments.mean, b.moments.mean), "{what}: {a:?} {b:?}");
            assert!(close(a.moments.std().unwrap(), sd), "{what}: {a:?} {b:?}");
            assert!(close(a.moments.max_abs, b.moments.max_abs), "{what}");
            let m3 = |m: &gyrolat::num::stats::Moments| m.m3 / m.n as f64 / sd.powi(3);
            assert!((m3(&a.moments) - m3(&b.moments)).abs() < 1e-6, "{what}");
        }
    }
}

/// 1, 2, 3 and 8 threads, and a shard of the cells: the same bits.
#[test]
fn the_kernel_gives_the_same_bits_on_any_thread_count_and_shard() {
    let cells = all_cells();
    let trials = 3 * 8192 + 4000;
    let one = run_on(1, &cells, trials, KernelChoice::Auto);
    for threads in [2, 3, 8] {
        assert_eq!(
            one,
            run_on(threads, &cells, trials, KernelChoice::Auto),
            "{threads}"
        );
    }
    let shard: Vec<Cell> = cells.iter().skip(1).step_by(3).cloned().collect();
    for r in run_on(2, &shard, trials, KernelChoice::Auto) {
        assert_eq!(Some(&r), one.iter().find(|o| o.index == r.index));
    }
}

/// An estimator's numbers do not depend on the others listed beside it,
/// whichever path each takes.
#[test]
fn an_estimator_does_not_depend_on_its_neighbours() {
    let alone = paper_cells(&fog(), &ScanErrors::default(), &[LsqLat]);
    let mixed = paper_cells(&fog(), &ScanErrors::default(), &[Eq2, LsqLat, Eq7, GlsAz]);
    let a = run_on(2, &alone, 20_000, KernelChoice::Auto);
    let b = run_on(2, &mixed, 20_000, KernelChoice::Auto);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.estimators[0], y.estimators[1]);
    }
}

/// A carousel of `n` samples over `turns` turns, `dt` s each, with errors
/// `e`, estimators `ids`.
fn carousel_cell(
    index: u64,
    n: usize,
    turns: usize,
    dt: f64,
    e: &SensorErrors,
    ids: &[EstimatorId],
) -> Cell {
    let s = sensor();
    let (lat, az) = (41.0, 63.0);
    let l = Latitude::from_deg(lat).unwrap();
    let ins = Instrument::single(
        s,
        Scan::carousel(n, 360.0 * turns as f64 / n as f64).unwrap(),
    );
    let sch = Schedule::uniform(n, dt, 0.0).unwrap();
    let spec = ErrorSpec {
        noise_rad_s: 0.004 * DEG_PER_H,
        sensor: e,
        scan: &ScanErrors::default(),
        schedule: &sch,
    };
    let model = reading_model(&ins, l, az, &spec).unwrap();
    let cal = Calibration::perfect(&s, l, az);
    Cell::new(index, &ins, l, az, model, cal, ids).unwrap()
}

/// The cells of the reduced path: least squares on the paper's scan, the
/// rings and a carousel, with white noise, the tactical FOG (correlated,
/// per-run and systematic terms), and the FOG with the scale factor's
/// random part, asymmetry and non-linearity (which enter affinely or in
/// the mean, so the readings stay Gaussian).
fn reduced_cells() -> Vec<Cell> {
    let sf = SensorErrors {
        sf_random_ppm: 3000.0,
        sf_asymmetry_ppm: 2000.0,
        sf_nonlinearity_ppm: 1000.0,
        ..fog()
    };
    let mut v = paper_cells(
        &fog(),
        &ScanErrors::default(),
        &[LsqAz, LsqLat, GlsAz, GlsLat, Eq7],
    );
    v.extend(paper_cells(&sf, &ScanErrors::default(), &[LsqAz, LsqLat]));
    v.extend(ring_cells(&SensorErrors::default()));
    v.extend(ring_cells(&fog()));
    v.extend(ring_cells(&sf));
    for (i, e) in [SensorErrors::default(), fog(), sf].iter().enumerate() {
        v.push(carousel_cell(
            90 + i as u64,
            240,
            4,
            2.5,
            e,
            &[CarouselAz, GlsAz],
        ));
    }
    v.into_iter()
        .enumerate()
        .map(|(i, c)| c.with_index(i as u64))
        .collect()
}

/// Issue 27 item 1: the reduced path (least squares' `w` drawn from its
/// exact Gaussian law, two or three normals a trial whatever the number
/// of readings) is statistically the per-reading path: on every cell its
/// mean, σ, skewness and kurtosis are within 5 standard errors of the
/// per-trial path's (independent draws: 5·√(se₁² + se₂²)); the paths say
/// which they took.
#[test]
fn the_reduced_path_is_the_per_reading_path_in_law() {
    let cells = reduced_cells();
    for c in &cells {
        let paths = c.kernel_paths(KernelChoice::Auto);
        for (e, p) in c.estimators().iter().zip(&paths) {
            let reduced = matches!(p, engine::fast::KernelPath::Reduced { .. });
            let is_lsq = e.id().kernel_form() == gyrolat::estimators::KernelForm::RateMap;
            assert_eq!(reduced, is_lsq, "cell {} {}: {p}", c.index(), e.id().name());
        }
    }
    let trials = 40_000;
    let fast = run_on(2, &cells, trials, KernelChoice::Auto);
    let slow = run_on(2, &cells, trials, KernelChoice::General);
    for (f, s) in fast.iter().zip(&slow) {
        for (a, b) in f.estimators.iter().zip(&s.estimators) {
            let what = format!("cell {} {}", f.index, a.id);
            let (ma, mb) = (&a.moments, &b.moments);
            let n = ma.n as f64;
            let (sa, sb) = (ma.std().unwrap(), mb.std().unwrap());
            let z = |d: f64, se: f64| d.abs() / se;
            let mean_se = (sa * sa / n + sb * sb / n).sqrt();
            assert!(
                z(ma.mean - mb.mean, mean_se) < 5.0,
                "{what} mean: {ma:?} {mb:?}"
            );
            let k = mb.kurtosis().unwrap();
            let std_se = sb * ((k - 1.0) / (4.0 * n)).sqrt() * 2f64.sqrt();
            assert!(z(sa - sb, std_se) < 5.0, "{what} σ: {sa} {sb}");
            let skew =
                |m: &gyrolat::num::stats::Moments| m.m3 / m.n as f64 / m.std().unwrap().powi(3);
            assert!(
                z(skew(ma) - skew(mb), (12.0 / n).sqrt()) < 5.0,
                "{what} skewness"
            );
            assert!(
                z(ma.kurtosis().unwrap() - k, (48.0 / n).sqrt() * k / 3.0) < 5.0,
                "{what} kurtosis: {} {k}",
                ma.kurtosis().unwrap()
            );
        }
    }
    // Reproducible: the same bits on any thread count.
    assert_eq!(fast, run_on(1, &cells, trials, KernelChoice::Auto));
}

/// Quantisation and random indexing are not Gaussian: those cells keep
/// every reading, and say why.
#[test]
fn non_gaussian_cells_keep_every_reading() {
    let (e, g) = everything();
    for c in paper_cells(&e, &g, &[LsqAz, LsqLat]) {
        for p in c.kernel_paths(KernelChoice::Auto) {
            let text = p.to_string();
            assert!(
                text.starts_with("per reading: ")
                    && (text.contains("indexing") || text.contains("quantisation")),
                "{text}"
            );
        }
    }
}

/// `point` on a study file's carousel: the report of its one estimator.
fn carousel_point(
    keys: &[(&str, toml::Value)],
    lat: f64,
    trials: u64,
) -> gyrolat::studies::point::EstimatorReport {
    use gyrolat::io::study_file::StudyFile;
    use gyrolat::studies::point::{PointRequest, run};
    let mut t = toml::Table::new();
    for (k, v) in keys {
        let (table, key) = k.split_once('.').map_or((None, *k), |(a, b)| (Some(a), b));
        let dest = match table {
            Some(a) => t
                .entry(a)
                .or_insert_with(|| toml::Value::Table(Default::default()))
                .as_table_mut()
                .unwrap(),
            None => &mut t,
        };
        dest.insert(key.into(), v.clone());
    }
    t.insert("trials".into(), (trials as i64).into());
    let mut grid = toml::Table::new();
    grid.insert("lat_deg".into(), lat.into());
    grid.insert("az_deg".into(), 30.0.into());
    t.insert("grid".into(), grid.into());
    t.insert("estimators".into(), vec!["carousel_az"].into());
    let study = StudyFile::parse(&toml::to_string(&t).unwrap(), "carousel.toml")
        .unwrap()
        .study(true)
        .unwrap();
    let req = PointRequest::from_study(&study, lat, 30.0, true).unwrap();
    let mut r = run(&req, &Control::default()).unwrap();
    r.estimators.remove(0)
}

/// Issue 27, done when: a carousel at 100 Hz for 600 s (6·10⁴ samples,
/// twelve turns) with angle random walk alone has the first-order σ of
/// its closed form `N·√(2/T)/(U cos φ · sinc(s/2))` (`s` the angle one
/// sample sweeps) to 1e-6, and Monte Carlo within 5 SE of it; with the
/// tactical FOG's every term it runs on the reduced path, its Monte Carlo
/// within 5 SE of first order.
#[test]
fn a_long_carousel_at_a_real_sample_rate() {
    use gyrolat::model::earth::EARTH_RATE_RAD_S;
    fn base(rest: &[(&'static str, toml::Value)]) -> Vec<(&'static str, toml::Value)> {
        let mut v: Vec<(&'static str, toml::Value)> = vec![
            ("scan.kind", "carousel".into()),
            ("scan.rate_deg_s", 7.2.into()),
            ("schedule.sample_rate_hz", 100.0.into()),
            ("schedule.duration_s", 600.0.into()),
        ];
        v.extend_from_slice(rest);
        v
    }
    let (lat, n_arw) = (50.0_f64, 0.05_f64);
    let r = carousel_point(&base(&[("sensor.arw_deg_rt_h", n_arw.into())]), lat, 20_000);
    let n = n_arw.to_radians() / 60.0; // rad/√s
    let half = 0.5 * (7.2_f64 / 100.0).to_radians();
    let want = (n * (2.0_f64 / 600.0).sqrt()
        / (EARTH_RATE_RAD_S * lat.to_radians().cos() * (half.sin() / half)))
        .to_degrees();
    let fo = r.first_order_std_deg.unwrap();
    assert!((fo / want - 1.0).abs() < 1e-6, "{fo} vs {want}");
    assert!(r.path.starts_with("reduced"), "{}", r.path);
    let check = |r: &gyrolat::studies::point::EstimatorReport| {
        let fo = r.first_order_std_deg.unwrap();
        let (lo, hi) = (r.mc_std_lo_deg.unwrap(), r.mc_std_hi_deg.unwrap());
        let se = (hi - lo) / (2.0 * 1.96);
        let mc = r.mc_std_deg.unwrap();
        assert!(
            (mc - fo).abs() < 5.0 * se,
            "{}: MC {mc} ± {se} vs {fo}",
            r.path
        );
    };
    check(&r);
    let fog = carousel_point(
        &base(&[("sensor.preset", "tactical_fog".into())]),
        lat,
        20_000,
    );
    assert!(
        fog.path == "reduced: 2 normals a trial for its 60000 readings",
        "{}",
        fog.path
    );
    check(&fog);
}

/// Above the dense cap a cell draws linear combinations only: a term that
/// needs every reading drawn, or an estimator that does, is refused when
/// the study is read, naming its key.
#[test]
fn long_scans_refuse_what_needs_every_reading() {
    use gyrolat::io::study_file::StudyFile;
    let study = |extra: &str| {
        StudyFile::parse(
            &format!(
                "estimators = [\"carousel_az\"]\n{extra}[grid]\nlat_deg = 50\naz_deg = 30\n[sensor]\npreset = \"tactical_fog\"\n\
                 [scan]\nkind = \"carousel\"\nrate_deg_s = 7.2\n\
                 [schedule]\nsample_rate_hz = 10\nduration_s = 600\n"
            ),
            "t.toml",
        )
        .unwrap()
        .study(true)
    };
    assert!(study("").is_ok());
    let q = StudyFile::parse(
        "estimators = [\"carousel_az\"]\n[grid]\nlat_deg = 50\naz_deg = 30\n[sensor]\npreset = \"tactical_fog\"\nquantization_arcsec = 0.1\n\
         [scan]\nkind = \"carousel\"\nrate_deg_s = 7.2\n[schedule]\nsample_rate_hz = 10\nduration_s = 600\n",
        "t.toml",
    )
    .unwrap()
    .study(true)
    .unwrap_err()
    .to_string();
    assert!(
        q.starts_with("sensor.quantization_arcsec = 0.1: needs every reading drawn")
            && q.contains("6000 correlated readings"),
        "{q}"
    );
    // Generalised least squares weighs by Σ⁻¹ through conjugate gradients
    // there: accepted (`long_carousel_gls_weighs_by_its_covariance`).
    let g = StudyFile::parse(
        "estimators = [\"gls_az\"]\n[grid]\nlat_deg = 50\naz_deg = 30\n[sensor]\npreset = \"tactical_fog\"\n\
         [scan]\nkind = \"carousel\"\nrate_deg_s = 7.2\n[schedule]\nsample_rate_hz = 10\nduration_s = 600\n",
        "t.toml",
    )
    .unwrap()
    .study(true);
    assert!(g.is_ok(), "{g:?}");
}

/// Issue 27 item 2: generalised least squares over a long carousel with
/// the tactical FOG's correlated errors (ARW, Gauss–Markov, rate random
/// walk, turn-on bias, random scale factor) weighs by `Σ⁻¹` from
/// conjugate gradients on the structured covariance, with no `n × n`
/// matrix. Where the dense path runs too (1500 samples), the two maps
/// agree to 1e-8 of the map's size; at 100 Hz for 600 s (6·10⁴ samples)
/// the weights beat the unweighted fit and Monte Carlo is within 5 SE of
/// first order.
#[test]
fn long_carousel_gls_weighs_by_its_covariance() {
    use gyrolat::estimators::lsq::LinearLsq;
    let study = |fs: f64| {
        gyrolat::io::study_file::StudyFile::parse(
            &format!(
                "trials = 20000\nestimators = [\"gls_az\", \"carousel_az\"]\n[grid]\nlat_deg = 45\naz_deg = 30\n\
                 [sensor]\npreset = \"tactical_fog\"\n\
                 [scan]\nkind = \"carousel\"\nrate_deg_s = 7.2\n\
                 [schedule]\nsample_rate_hz = {fs}\nduration_s = 600\n"
            ),
            "t.toml",
        )
        .unwrap()
        .study(true)
        .unwrap()
    };
    let s = study(2.5);
    let c = s.cell(0);
    let (spec, ins, _, lat) = s.model(&c).unwrap();
    let cov = s.reading_model(&c, &ins, &spec, lat).unwrap().covariance();
    let dirs = ins.directions();
    assert_eq!(dirs.len(), 1500);
    let dense = LinearLsq::generalised(&dirs, &cov.dense(), true).unwrap();
    let fast = LinearLsq::generalised_structured(&dirs, &cov, true).unwrap();
    let (a, b) = (dense.matrix(), fast.matrix());
    let scale = a.amax();
    let worst = (a - b).amax();
    eprintln!(
        "GLS maps: dense and structured differ by {:e} of the largest weight",
        worst / scale
    );
    assert!(worst <= 1e-8 * scale, "maps differ by {worst} of {scale}");

    let s = study(100.0);
    let cell = gyrolat::studies::sweep::cell(&s, 0).unwrap();
    assert_eq!(cell.model().noise_free().len(), 60_000);
    let (gls, lsq) = (
        cell.first_order_std(0).unwrap(),
        cell.first_order_std(1).unwrap(),
    );
    assert!(gls < lsq, "gls {gls} against carousel_az {lsq}");
    let r = cell
        .run(
            s.seed(),
            s.trials(),
            KernelChoice::Auto,
            &Control::default(),
        )
        .unwrap();
    let m = r.estimators[0].moments;
    let (lo, hi) = m.std_ci95().unwrap();
    let sd = m.std().unwrap();
    let z = (sd - gls) / ((hi - lo) / (2.0 * 1.96));
    assert!(z.abs() < 5.0, "z = {z}: MC {sd} against first order {gls}");
}
