//! `gyrolat fig2`: the paper's Fig. 2 alone.

use std::path::PathBuf;

use super::Result;

use super::{Files, ThreadsArg, lock_output, progress, signals};
use crate::engine::Control;
use crate::io::{self, manifest};
use crate::studies::fig2::{Fig2, Fig2Config, Fig2Parts, Panel, compute};
use crate::studies::spec;

/// Arguments of `fig2`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Trials per cell (default 1000000: σ known to ±0.14 % at 95 %).
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<i64>,
    /// Master seed.
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Print what the run would take (trials, and time from the throughput
    /// measured on one cell) and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Worker threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// What `--dry-run` prints for Fig. 2: its trials, and the time each part
/// will take, timed on this machine ([`crate::studies::fig2::estimate`]);
/// and the total, s.
pub fn dry_run(cfg: &Fig2Config) -> Result<(String, f64)> {
    let (figure, validity) = crate::studies::fig2::planned_trials(cfg);
    let (ctl, _) = progress::control(0);
    let (probe, parts) = crate::studies::fig2::estimate(cfg, &ctl)?;
    let total = crate::studies::cost::total(&parts);
    Ok((
        format!(
            "Fig. 2 {} cells x {} trials = {} trials, and its validity search at most {} trials, at {:.3e} trials/s \
             on {} threads (measured on one cell after a warm-up): about {:.1} s ({} {:.1} s, {} {:.1} s)",
            cfg.lat_deg().len() * cfg.az_deg().len(),
            cfg.trials(),
            figure,
            validity,
            probe.rate,
            rayon::current_num_threads(),
            total,
            parts[0].what,
            parts[0].seconds,
            parts[1].what,
            parts[1].seconds,
        ),
        total,
    ))
}

/// The trials Fig. 2's progress starts from: the figure's (the validity
/// search adds its own as it goes).
pub fn planned(cfg: &Fig2Config) -> u64 {
    (cfg.lat_deg().len() * cfg.az_deg().len()) as u64 * cfg.trials()
}

/// Fig. 2's configuration for these arguments.
pub fn config(trials: Option<i64>, seed: u64) -> Result<Fig2Config> {
    let mut parts = Fig2Parts {
        seed,
        ..Fig2Parts::default()
    };
    if let Some(n) = trials {
        parts.trials = spec::trials("--trials", n)?;
    }
    Ok(Fig2Config::new(parts)?)
}

/// Computes Fig. 2 under `ctl`: its files (the report last but one, the
/// manifest last), the figure, and a one-line summary for stderr.
pub fn files(cfg: &Fig2Config, ctl: &Control) -> Result<(Files, Fig2, String)> {
    let cells = (cfg.lat_deg().len() * cfg.az_deg().len()) as u64;
    let t0 = std::time::Instant::now();
    let f = compute(cfg, ctl)?;
    let wall = t0.elapsed().as_secs_f64();
    let m = manifest::Manifest {
        program: manifest::PROGRAM,
        version: manifest::VERSION,
        command: "fig2",
        config: cfg,
        seed: cfg.seed(),
        trials_per_cell: cfg.trials(),
        cells,
        total_trials: cells * cfg.trials(),
        threads: rayon::current_num_threads(),
        wall_s: wall,
        trials_per_s: (cells * cfg.trials()) as f64 / wall,
    };
    let mut files = vec![("fig2.csv".to_string(), io::csv::fig2(&f)?)];
    for p in Panel::BOTH {
        files.push((
            format!("fig{}.svg", p.name()),
            io::plot::fig2_panel(&f, p)?.into_bytes(),
        ));
        files.push((
            format!("fig{}_ratios.svg", p.name()),
            io::plot::ratio_heatmaps(&f, p)?.into_bytes(),
        ));
    }
    files.push((
        "fig2_validity.svg".into(),
        io::plot::validity_map(&f)?.into_bytes(),
    ));
    let findings = crate::studies::findings::Findings::of(&f);
    files.push((
        "report.md".into(),
        io::report::report(&f, &findings, None).into_bytes(),
    ));
    files.push(("manifest.json".into(), manifest::to_json(&m)?));
    let summary = format!(
        "{} cells x {} trials in {:.2} s ({:.3e} trials/s on {} threads)",
        cells,
        cfg.trials(),
        wall,
        m.trials_per_s,
        m.threads
    );
    Ok((files, f, summary))
}

/// Runs `fig2`.
pub fn run(a: Args) -> Result<()> {
    let cfg = config(a.trials, a.seed)?;
    if a.dry_run {
        super::print(&format!(
            "fig2 --dry-run: {}; nothing written\n",
            dry_run(&cfg)?.0
        ))?;
        return Ok(());
    }
    let _lock = lock_output(&a.out)?;
    let (files, _, summary) = signals::interruptible(move || {
        let (ctl, bar) = progress::control(planned(&cfg));
        let out = files(&cfg, &ctl);
        progress::finish(bar);
        out
    })?;
    signals::stop_check()?;
    io::write_all(&a.out, &files, |_| false)?;
    eprintln!("fig2: {summary} -> {}", a.out.display());
    Ok(())
}
