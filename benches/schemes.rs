//! The scheme comparison (`gyrolat schemes`) for the tactical FOG preset at
//! 45°, the whole search and the Monte Carlo at the chosen set-ups, as the
//! command runs it on all threads: at the preset's 100 Hz for budgets of
//! 25 s (2500 carousel samples), 45 s and 600 s (6·10⁴ samples), and at
//! 1 Hz for 600 s, the reference issue 37 measures the 100 Hz search
//! against. `search/…` is the first-order search alone (no Monte Carlo),
//! `with_mc/…` adds 2000 trials a scheme. Run with `cargo bench --bench
//! schemes`; docs/performance.md has the numbers.

use criterion::{Criterion, criterion_group, criterion_main};
use gyrolat::engine::Control;
use gyrolat::io::study_file::StudyFile;
use gyrolat::studies::schemes::{SchemesRequest, run};

/// The comparison of `budget_s` at `rate_hz` with `trials` a scheme.
fn request(budget_s: f64, rate_hz: f64, trials: i64) -> SchemesRequest {
    let mut file = StudyFile::parse("[sensor]\npreset = \"tactical_fog\"\n", "bench").unwrap();
    file.set_run(Some(trials), Some(42), None).unwrap();
    let study = file.one_valued().unwrap().with_trials(trials as u64);
    SchemesRequest::at_budget(study, 45.0, 30.0, budget_s, rate_hz)
}

fn schemes(c: &mut Criterion) {
    let mut g = c.benchmark_group("schemes");
    g.sample_size(10);
    let ctl = Control::default();
    for (name, budget, rate) in [
        ("100hz_25s", 25.0, 100.0),
        ("100hz_45s", 45.0, 100.0),
        ("100hz_600s", 600.0, 100.0),
        ("1hz_600s", 600.0, 1.0),
    ] {
        let req = request(budget, rate, 0);
        g.bench_function(format!("search/{name}"), |b| {
            b.iter(|| run(&req, &ctl).unwrap())
        });
    }
    let req = request(600.0, 100.0, 2000);
    g.bench_function("with_mc/100hz_600s", |b| {
        b.iter(|| run(&req, &ctl).unwrap())
    });
    g.finish();
}

criterion_group!(benches, schemes);
criterion_main!(benches);
