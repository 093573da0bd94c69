//! `gyrolat._gyrolat`, the native half of the Python module: each function
//! converts its arguments the way the command line converts its flags,
//! calls the same study the command calls, and returns what the command
//! would write — `sweep.csv`, `fig2.csv`, `allan.csv`, `point --json`, … —
//! as the library's own bytes, which `gyrolat/__init__.py` turns into
//! DataFrames. The numbers are therefore the command line's, bit for bit,
//! and so are the column names.
//!
//! Every run is on a thread of its own while the calling thread, with the
//! GIL released, waits for it: it looks for Ctrl-C (`Python::check_signals`)
//! and reports progress every [`POLL`], and on a KeyboardInterrupt raises
//! the run's stop flag, which the library's workers poll between batches.
//! A panic is caught on the run's thread and raised as a `RuntimeError`:
//! nothing unwinds into the interpreter.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use gyrolat::engine::{Control, Progress};
use gyrolat::error::{Error, ErrorKind};
use gyrolat::io::memory;
use gyrolat::io::record::{self, RecordError, StaticOptions};
use gyrolat::io::study_file::{self, SensorOverrides, StudyFile};
use gyrolat::model::earth::DEG_PER_H;
use gyrolat::num::allan::FitOptions;
use gyrolat::studies::allan::{self as allan_study, AllanRequest, Units};
use gyrolat::studies::estimate::{self as estimate_study, EstimateRequest, NoiseSource};
use gyrolat::studies::fig2::{self as fig2_study, Fig2Config, Fig2Parts};
use gyrolat::studies::point::{self as point_study, PointRequest};
use gyrolat::studies::schemes::{self as schemes_study, SchemesRequest};
use gyrolat::studies::spec::{self, Invalid, Study};
use gyrolat::studies::sweep::{self as sweep_study, Plan};

/// How often the waiting thread looks for Ctrl-C and updates the progress.
const POLL: Duration = Duration::from_millis(50);

/// How long an interrupted run is given to stop before KeyboardInterrupt
/// is raised without it (its workers stop at their next batch; a thread
/// still building a large cell ends when it is done, its result unused).
const STOP_GRACE: Duration = Duration::from_millis(500);

/// The command line's limit on a record's values (`allan`, `estimate`).
const MAX_VALUES: usize = 100_000_000;

/// Most worker threads a call may ask for (the command line's `--threads` limit).
const MAX_THREADS: i64 = 1024;

/// The library's request keys and the keyword argument that gives each
/// (what `cli::FLAGS` is to the command line).
const KEYWORDS: &[(&str, &str)] = &[
    ("lat_deg", "lat"),
    ("az_deg", "az"),
    ("input", "x"),
    ("readings", "df"),
];

/// Trials done and planned, counted by the library's workers and read by
/// the waiting thread.
#[derive(Debug, Default)]
struct Counter {
    done: AtomicU64,
    total: AtomicU64,
}

impl Progress for Counter {
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn planned(&self, n: u64) {
        self.total.fetch_add(n, Ordering::Relaxed);
    }
}

/// What a run gets: the library's control (progress and stop flag), and
/// the counter behind it, to plan the trials once the request is known.
struct Job {
    ctl: Control,
    counter: Arc<Counter>,
}

/// `e` as a Python exception: bad input a `ValueError` whose message is
/// the command line's (the library's message, the refused key named by its
/// keyword argument: [`KEYWORDS`], and `given`, the study keys that
/// keyword arguments set), an interruption a `KeyboardInterrupt`, any
/// other failure a `RuntimeError`.
fn to_py(mut e: Error, given: &[(&str, &str)]) -> PyErr {
    if let Some(i) = e.invalid_mut() {
        if let Some((_, kw)) = KEYWORDS.iter().chain(given).find(|(k, _)| *k == i.key) {
            i.key = (*kw).to_string();
        }
        for (key, kw) in given {
            i.allowed = i.allowed.replace(key, kw);
        }
    }
    let text = e.to_string();
    match e.kind() {
        ErrorKind::Invalid => PyValueError::new_err(text),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(text),
        ErrorKind::Failed => PyRuntimeError::new_err(text),
    }
}

/// A worker pool of `threads` threads, or `None` for rayon's global one
/// (as many threads as CPUs this process may use, or `RAYON_NUM_THREADS`).
fn pool(threads: Option<i64>) -> Result<Option<rayon::ThreadPool>, Error> {
    let Some(n) = threads else { return Ok(None) };
    if !(1..=MAX_THREADS).contains(&n) {
        return Err(Invalid::new(
            "threads",
            n,
            format!("must be an integer in 1..={MAX_THREADS} (None: every CPU)"),
        )
        .into());
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n as usize)
        .build()
        .map(Some)
        .map_err(|e| Error::Failed(format!("cannot start {n} worker threads: {e}")))
}

/// What a panic said.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// Runs `work` on a thread of its own (in a pool of `threads` threads) and
/// waits for it with the GIL released: Ctrl-C raises the run's stop flag
/// and KeyboardInterrupt within [`POLL`] + [`STOP_GRACE`]; `progress`, if
/// given, is called with (trials done, trials planned) at every poll and
/// once at the end. `given` names study keys by keyword argument in errors.
fn run<T, F>(
    py: Python<'_>,
    threads: Option<i64>,
    progress: Option<Bound<'_, PyAny>>,
    given: &[(&str, &str)],
    work: F,
) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce(&Job) -> Result<T, Error> + Send + 'static,
{
    let pool = pool(threads).map_err(|e| to_py(e, given))?;
    let stop = Arc::new(AtomicBool::new(false));
    let counter = Arc::new(Counter::default());
    let job = Job {
        ctl: Control {
            progress: Some(Arc::clone(&counter) as Arc<dyn Progress>),
            stop: Some(Arc::clone(&stop)),
        },
        counter: Arc::clone(&counter),
    };
    let (tx, rx) = mpsc::channel();
    // Waited on with the GIL released, from the calling thread only.
    let rx = Mutex::new(rx);
    let recv = || match rx.lock() {
        Ok(r) => r.recv_timeout(POLL),
        Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
    };
    std::thread::Builder::new()
        .name("gyrolat-run".into())
        .stack_size(8 << 20)
        .spawn(move || {
            let result = catch_unwind(AssertUnwindSafe(|| match &pool {
                Some(p) => p.install(|| work(&job)),
                None => work(&job),
            }));
            let _ = tx.send(result);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the run's thread: {e}")))?;
    let report = |p: &Option<Bound<'_, PyAny>>| -> PyResult<()> {
        if let Some(p) = p {
            let done = counter.done.load(Ordering::Relaxed);
            let total = counter.total.load(Ordering::Relaxed);
            p.call1((done, total))?;
        }
        Ok(())
    };
    loop {
        let got = py.detach(recv);
        match got {
            Ok(Ok(result)) => {
                report(&progress)?;
                return result.map_err(|e| to_py(e, given));
            }
            Ok(Err(panic)) => {
                return Err(PyRuntimeError::new_err(format!(
                    "gyrolat: internal error (please report it): {}",
                    panic_text(panic.as_ref())
                )));
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals().and_then(|()| report(&progress)) {
                    stop.store(true, Ordering::Relaxed);
                    let until = Instant::now() + STOP_GRACE;
                    py.detach(|| {
                        while Instant::now() < until {
                            if !matches!(recv(), Err(mpsc::RecvTimeoutError::Timeout)) {
                                break;
                            }
                        }
                    });
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the run ended without a result"));
            }
        }
    }
}

/// A study file as the Python module is given it: `("path", PATH)`,
/// `("toml", TEXT)` or `("json", TABLES)` (a dict's tables as JSON); text
/// and tables refer to a sensor file relative to the working folder.
/// `what` names it in messages (the keyword argument).
fn load(config: Option<(String, String)>, what: &str) -> Result<StudyFile, Error> {
    let Some((kind, v)) = config else {
        return Ok(StudyFile::default());
    };
    let here = Path::new(".");
    Ok(match kind.as_str() {
        "path" => StudyFile::load(Path::new(&v))?,
        "toml" => StudyFile::parse_in(&v, &format!("{what} (TOML text)"), here)?,
        _ => {
            let value: serde_json::Value = serde_json::from_str(&v)?;
            let text = toml::to_string(&value).map_err(|e| {
                Invalid::new(what, "a dict", format!("not a study file's tables: {e}"))
            })?;
            StudyFile::parse_in(&text, &format!("{what} (dict)"), here)?
        }
    })
}

/// The study a command line's `--trials`/`--seed` over the file would
/// give: one value per parameter, or a sweep's grid (`sweep`); `trials =
/// 0` is first order only.
fn study_of(
    file: &mut StudyFile,
    trials: Option<i64>,
    seed: Option<u64>,
    default_trials: Option<i64>,
    sweep: bool,
) -> Result<Study, Error> {
    file.set_run(trials, seed, default_trials)?;
    let study = if sweep {
        file.study(true)?
    } else {
        file.one_valued()?
    };
    Ok(if trials == Some(0) {
        study.with_trials(0)
    } else {
        study
    })
}

/// The sensor keyword arguments, as the command line's sensor flags.
#[derive(Debug, Clone, Default, FromPyObject)]
#[pyo3(from_item_all)]
struct SensorKw {
    bias_deg_h: Option<f64>,
    scale_factor: Option<f64>,
    noise_deg_h: Option<f64>,
    arw_deg_rt_h: Option<f64>,
    preset: Option<String>,
    sensor: Option<PathBuf>,
}

impl SensorKw {
    fn overrides(&self) -> SensorOverrides {
        SensorOverrides {
            bias_deg_h: self.bias_deg_h,
            scale_factor: self.scale_factor,
            noise_deg_h: self.noise_deg_h,
            arw_deg_rt_h: self.arw_deg_rt_h,
            preset: self.preset.clone(),
            sensor_file: self.sensor.clone(),
        }
    }

    /// The study keys these set, with the keyword argument (`SensorArgs::given`).
    fn given(&self) -> Vec<(&'static str, &'static str)> {
        [
            (self.bias_deg_h.is_some(), "sensor.bias_deg_h", "bias_deg_h"),
            (
                self.scale_factor.is_some(),
                "sensor.scale_factor",
                "scale_factor",
            ),
            (
                self.noise_deg_h.is_some(),
                "sensor.noise_deg_h",
                "noise_deg_h",
            ),
            (
                self.arw_deg_rt_h.is_some(),
                "sensor.arw_deg_rt_h",
                "arw_deg_rt_h",
            ),
            (self.preset.is_some(), "sensor.preset", "preset"),
        ]
        .into_iter()
        .filter(|g| g.0)
        .map(|(_, k, kw)| (k, kw))
        .collect()
    }
}

/// `gyrolat point`: the report `point --json` prints, as JSON.
#[pyfunction]
#[pyo3(signature = (lat, az, config, sensor, estimators, trials, seed, threads, progress))]
#[allow(clippy::too_many_arguments)]
fn point(
    py: Python<'_>,
    lat: f64,
    az: f64,
    config: Option<(String, String)>,
    sensor: SensorKw,
    estimators: Option<Vec<String>>,
    trials: Option<i64>,
    seed: Option<u64>,
    threads: Option<i64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<String> {
    let given = sensor.given();
    run(py, threads, progress, &given, move |job| {
        let mut file = load(config, "config")?;
        file.apply_sensor(&sensor.overrides())?;
        if estimators.is_some() {
            file.estimators = estimators;
        }
        let chosen = file.estimators.is_some();
        let study = study_of(&mut file, trials, seed, None, false)?;
        let req = PointRequest::from_study(&study, lat, az, chosen)?;
        job.counter.planned(req.trials);
        let report = point_study::run(&req, &job.ctl)?;
        Ok(serde_json::to_string(&report)?)
    })
}

/// `gyrolat sweep`: the bytes of `sweep.csv` (the whole study, never a
/// shard), refused as the command refuses a study whose memory exceeds
/// what the process may use.
#[pyfunction]
#[pyo3(signature = (study, trials, seed, threads, progress))]
fn sweep(
    py: Python<'_>,
    study: (String, String),
    trials: Option<i64>,
    seed: Option<u64>,
    threads: Option<i64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Py<PyBytes>> {
    let csv = run(py, threads, progress, &[], move |job| {
        let mut file = load(Some(study), "study")?;
        let study = study_of(&mut file, trials, seed, None, true)?;
        let cells = study.n_cells();
        let threads = rayon::current_num_threads();
        let available = memory::available(threads);
        let plan = Plan::new(&study, cells, threads, available);
        if let Some(a) = available.filter(|&a| plan.bytes() > a) {
            return Err(Invalid::new(
                "study",
                format!("a study of about {} of memory", memory::show_bytes(plan.bytes())),
                format!(
                    "more than the {} this process may use: {cells} cells x {} estimators of results ({}), {} cell(s) of {} built at a time; run it with fewer cells or estimators, or in shards with the command line (gyrolat sweep --shard K/N)",
                    memory::show_bytes(a),
                    study.estimators().len(),
                    memory::show_bytes(plan.output_bytes),
                    plan.chunk,
                    memory::show_bytes(plan.cell_bytes),
                ),
            )
            .into());
        }
        job.counter.planned(cells * study.trials());
        let swept = sweep_study::run(&study, None, &plan, &job.ctl)?;
        Ok(gyrolat::io::csv::sweep(&study, &swept.rows)?)
    })?;
    Ok(PyBytes::new(py, &csv).unbind())
}

/// `gyrolat fig2`: the bytes of `fig2.csv`.
#[pyfunction]
#[pyo3(signature = (trials, seed, threads, progress))]
fn fig2(
    py: Python<'_>,
    trials: Option<i64>,
    seed: u64,
    threads: Option<i64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<Py<PyBytes>> {
    let csv = run(py, threads, progress, &[], move |job| {
        let mut parts = Fig2Parts {
            seed,
            ..Fig2Parts::default()
        };
        if let Some(n) = trials {
            parts.trials = spec::trials("trials", n)?;
        }
        let cfg = Fig2Config::new(parts)?;
        let cells = (cfg.lat_deg().len() * cfg.az_deg().len()) as u64;
        job.counter.planned(cells * cfg.trials());
        let f = fig2_study::compute(&cfg, &job.ctl)?;
        Ok(gyrolat::io::csv::fig2(&f)?)
    })?;
    Ok(PyBytes::new(py, &csv).unbind())
}

/// The values of a float64 array as a static record's lines, made as they
/// are read: the shortest decimal that reads back as each value, as a
/// file written one value a line holds it, so that the record is read
/// (exactly, from its decimals) as `allan --input` reads that file.
struct ValueLines {
    values: Vec<f64>,
    next: usize,
    line: Vec<u8>,
    at: usize,
}

impl std::io::Read for ValueLines {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut n = 0;
        while n < buf.len() {
            if self.at == self.line.len() {
                let Some(v) = self.values.get(self.next) else {
                    break;
                };
                self.next += 1;
                self.line = format!("{v:e}\n").into_bytes();
                self.at = 0;
            }
            let k = (self.line.len() - self.at).min(buf.len() - n);
            buf[n..n + k].copy_from_slice(&self.line[self.at..self.at + k]);
            (self.at, n) = (self.at + k, n + k);
        }
        Ok(n)
    }
}

/// A record error on line `line` as the element or row it came from.
fn at_element(e: RecordError, shown: impl Fn(usize) -> String) -> RecordError {
    match e {
        RecordError::Line { line, what, .. } => RecordError::Record {
            path: shown(line),
            what,
        },
        e => e,
    }
}

/// `gyrolat allan` on a float64 array (its bytes, native order): the
/// bytes of `allan.csv`, `allan.json` and the sensor file, if the record
/// gives one.
#[pyfunction]
#[pyo3(signature = (data, rate_hz, units, increments, tau_min_s, tau_max_s, gauss_markov, bootstrap, seed, threads, progress))]
#[allow(clippy::too_many_arguments)]
fn allan(
    py: Python<'_>,
    data: &[u8],
    rate_hz: f64,
    units: Option<String>,
    increments: bool,
    tau_min_s: Option<f64>,
    tau_max_s: Option<f64>,
    gauss_markov: bool,
    bootstrap: i64,
    seed: u64,
    threads: Option<i64>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<(Py<PyBytes>, String, Option<String>)> {
    let values: Vec<f64> = data
        .chunks_exact(8)
        .map(|b| f64::from_ne_bytes(b.try_into().unwrap_or([0; 8])))
        .collect();
    let (csv, json, toml) = run(py, threads, progress, &[], move |job| {
        let units = units.map(|u| Units::parse("units", &u)).transpose()?;
        let units = Units::resolve(units, increments)?;
        let bootstrap = usize::try_from(bootstrap)
            .map_err(|_| Invalid::new("bootstrap", bootstrap, "must be in 0..=1000"))?;
        if values.len() > MAX_VALUES {
            return Err(Invalid::new(
                "x",
                format!("{} values", values.len()),
                format!("more than {MAX_VALUES} (the most one record may have)"),
            )
            .into());
        }
        let lines = ValueLines {
            values,
            next: 0,
            line: Vec::new(),
            at: 0,
        };
        let opts = StaticOptions {
            max: MAX_VALUES,
            ..StaticOptions::default()
        };
        let rec = record::parse_static_from(std::io::BufReader::new(lines), "x", &opts, || false)
            .map_err(|e| at_element(e, |line| format!("x[{}]", line - 1)))?;
        let req = AllanRequest::of_record(
            rec.deltas,
            units,
            increments,
            rate_hz,
            bootstrap,
            seed,
            FitOptions {
                tau_min_s,
                tau_max_s,
                gauss_markov,
                ..FitOptions::default()
            },
        )?;
        job.counter.planned(bootstrap as u64);
        let r = allan_study::analyse(&req, &job.ctl)?;
        let json = gyrolat::io::allan::json(&r, "x", rate_hz, units, increments, 0);
        Ok((
            gyrolat::io::allan::csv(&r)?,
            serde_json::to_string(&json)?,
            gyrolat::io::allan::sensor_toml(&r, "x", rate_hz),
        ))
    })?;
    Ok((PyBytes::new(py, &csv).unbind(), json, toml))
}

/// `gyrolat estimate` on a recorded scan given as CSV text (a DataFrame's
/// `to_csv`): the report `estimate --json` prints, as JSON.
#[pyfunction]
#[pyo3(signature = (readings, sensor, config, noise, units, polarity, angle_tol_deg, settle_s, lat, scale_factor, threads))]
#[allow(clippy::too_many_arguments)]
fn estimate(
    py: Python<'_>,
    readings: String,
    sensor: Option<PathBuf>,
    config: Option<(String, String)>,
    noise: String,
    units: Option<String>,
    polarity: f64,
    angle_tol_deg: Option<f64>,
    settle_s: f64,
    lat: Option<f64>,
    scale_factor: Option<f64>,
    threads: Option<i64>,
) -> PyResult<String> {
    run(py, threads, None, &[], move |job| {
        let noise = match (sensor, config) {
            (Some(p), None) => NoiseSource::Sensor(
                study_file::load_sensor_file(&p)?.errors()?,
                p.display().to_string(),
            ),
            (None, Some(c)) => {
                let shown = match c.0.as_str() {
                    "path" => c.1.clone(),
                    "toml" => "config (TOML text)".into(),
                    _ => "config (dict)".into(),
                };
                let study = load(Some(c), "config")?.one_valued()?;
                NoiseSource::Sensor(
                    study.sensor_errors(&study.cell(0)),
                    format!("[sensor] of {shown}"),
                )
            }
            (Some(_), Some(_)) => {
                return Err(Invalid::new(
                    "sensor",
                    "given",
                    "give the noise model once: sensor or config",
                )
                .into());
            }
            (None, None) => match noise.as_str() {
                "fit" => NoiseSource::Fitted,
                "white" => NoiseSource::White,
                other => {
                    return Err(Invalid::new("noise", other, "must be fit or white").into());
                }
            },
        };
        let scan = record::parse_scan(&readings, "df", MAX_VALUES).map_err(|e| {
            // The header is the DataFrame's columns; row i is line i + 2.
            at_element(e, |line| match line {
                0 | 1 => "df columns".into(),
                _ => format!("df row {}", line - 2),
            })
        })?;
        let per_unit = match units.as_deref().unwrap_or(match scan.rate_column.as_str() {
            "rate_deg_s" => "deg-s",
            "rate_rad_s" => "rad-s",
            _ => "deg-h",
        }) {
            "deg-h" => DEG_PER_H,
            "deg-s" => std::f64::consts::PI / 180.0,
            "rad-s" => 1.0,
            other => {
                return Err(Invalid::new("units", other, "must be deg-h, deg-s or rad-s").into());
            }
        };
        let samples = scan.estimate_samples(per_unit);
        let req = EstimateRequest::new(
            samples,
            polarity,
            angle_tol_deg,
            settle_s,
            noise,
            lat,
            scale_factor,
        )?;
        let report = estimate_study::estimate(&req, &job.ctl)?;
        Ok(serde_json::to_string(&report)?)
    })
}

/// `schemes`' rows, search and time curve (CSV bytes) and report (JSON).
type SchemesFiles = (Py<PyBytes>, Py<PyBytes>, Py<PyBytes>, String);

/// `gyrolat schemes`: the bytes of `schemes.csv`, `schemes_search.csv`
/// and (a target search's) `schemes_time.csv`, and `schemes.json`. With
/// `target_deg` the shortest time to it (`budget_s` unused); `table` is
/// `(max_rate_deg_s, max_accel_deg_s2, settle_s, max_angle_deg)` over the
/// config's `[table]`.
#[pyfunction]
#[pyo3(signature = (lat, budget_s, az, config, sensor, sample_rate_hz, trials, seed, threads, target_deg, quantity, max_budget_s, worst_azimuth, table))]
#[allow(clippy::too_many_arguments)]
fn schemes(
    py: Python<'_>,
    lat: f64,
    budget_s: Option<f64>,
    az: f64,
    config: Option<(String, String)>,
    sensor: SensorKw,
    sample_rate_hz: Option<f64>,
    trials: Option<i64>,
    seed: Option<u64>,
    threads: Option<i64>,
    target_deg: Option<f64>,
    quantity: Option<String>,
    max_budget_s: Option<f64>,
    worst_azimuth: bool,
    table: (Option<f64>, Option<f64>, Option<f64>, Option<f64>),
) -> PyResult<SchemesFiles> {
    // A refused table limit is named by the keyword that set it.
    let mut given = sensor.given();
    let (rate, accel, settle, angle) = table;
    for (set, key, kw) in [
        (rate.is_some(), "table.max_rate_deg_s", "max_rate_deg_s"),
        (
            accel.is_some(),
            "table.max_accel_deg_s2",
            "max_accel_deg_s2",
        ),
        (settle.is_some(), "table.settle_s", "settle_s"),
        (angle.is_some(), "table.max_angle_deg", "max_angle_deg"),
    ] {
        if set {
            given.push((key, kw));
        }
    }
    let (rows, search, time, json) = run(py, threads, None, &given, move |job| {
        let mut file = load(config, "config")?;
        file.apply_sensor(&sensor.overrides())?;
        let (rate, accel, settle, angle) = table;
        let t = file.take_table()?.with_limits(rate, accel, settle, angle);
        let study = study_of(&mut file, trials, seed, Some(20_000), false)?;
        let quantity = match quantity.as_deref() {
            None => None,
            Some("azimuth") => Some(gyrolat::estimators::Quantity::Azimuth),
            Some("latitude") => Some(gyrolat::estimators::Quantity::Latitude),
            Some(q) => {
                return Err(
                    spec::Invalid::new("quantity", q, "must be azimuth or latitude").into(),
                );
            }
        };
        if target_deg.is_none() && budget_s.is_none() {
            return Err(
                spec::Invalid::new("budget_s", "None", "give budget_s or target_deg").into(),
            );
        }
        if target_deg.is_none() {
            for (key, given) in [
                ("quantity", quantity.is_some()),
                ("max_budget_s", max_budget_s.is_some()),
            ] {
                if given {
                    return Err(
                        spec::Invalid::new(key, "given", "applies only with target_deg").into(),
                    );
                }
            }
        }
        if let (Some(_), Some(b)) = (target_deg, budget_s) {
            return Err(
                spec::Invalid::new("budget_s", b, "give budget_s or target_deg, not both").into(),
            );
        }
        let req = SchemesRequest {
            sample_rate_hz: sample_rate_hz
                .unwrap_or_else(|| schemes_study::default_sample_rate_hz(&study)),
            study,
            lat_deg: lat,
            az_deg: spec::azimuth("az_deg", az)?,
            budget_s: budget_s.unwrap_or(f64::NAN),
            table: t,
            target: target_deg.map(|deg| schemes_study::Target {
                deg,
                quantity,
                max_budget_s: max_budget_s.unwrap_or(schemes_study::DEFAULT_MAX_BUDGET_S),
            }),
            worst_azimuth,
            memory_bytes: None,
        };
        // As the command line: no progress, only the stop flag.
        let ctl = Control {
            progress: None,
            stop: job.ctl.stop.clone(),
        };
        let report = schemes_study::run(&req, &ctl)?;
        Ok((
            gyrolat::io::csv::records(&report.rows)?,
            gyrolat::io::csv::records(&report.search)?,
            gyrolat::io::csv::records(&report.time_curve)?,
            serde_json::to_string(&report)?,
        ))
    })?;
    Ok((
        PyBytes::new(py, &rows).unbind(),
        PyBytes::new(py, &search).unbind(),
        PyBytes::new(py, &time).unbind(),
        json,
    ))
}

/// The sensor presets (`gyrolat presets`), as JSON: each preset's
/// description and, per sensor key, its value, unit and source.
#[pyfunction]
fn presets() -> PyResult<String> {
    use gyrolat::model::imperfections::presets::PRESETS;
    let all: serde_json::Map<String, serde_json::Value> = PRESETS
        .iter()
        .map(|p| {
            let (rate, rate_source) = p.sample_rate_hz;
            // The error terms, then the output rate: the keys of its
            // `presets --toml` table.
            let values: serde_json::Map<String, serde_json::Value> = p
                .values
                .iter()
                .map(|&(t, v, source)| {
                    (
                        t.field().to_string(),
                        serde_json::json!({"value": v, "unit": t.unit(), "source": source}),
                    )
                })
                .chain(std::iter::once((
                    "sample_rate_hz".to_string(),
                    serde_json::json!({"value": rate, "unit": "Hz", "source": rate_source}),
                )))
                .collect();
            (
                p.name.to_string(),
                serde_json::json!({"description": p.description, "values": values}),
            )
        })
        .collect();
    serde_json::to_string(&all).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The native module.
#[pymodule]
fn _gyrolat(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", gyrolat::io::manifest::VERSION)?;
    m.add_function(wrap_pyfunction!(point, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(fig2, m)?)?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    m.add_function(wrap_pyfunction!(estimate, m)?)?;
    m.add_function(wrap_pyfunction!(schemes, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    Ok(())
}
