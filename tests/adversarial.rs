//! Reliability, third round (issue 26): what an adversarial run of
//! `schemes`, `allan`, sensor files, the new scan kinds and the output lock
//! found. One or more tests per case, numbered as in the issue; each drives
//! the command line (`gyrolat` in a subprocess, files in temporary
//! folders), and the library only to play another run (the output lock) or
//! to name what the library names (its temporary files).
//!
//! A full disk is played by a limit on the size of a file the child may
//! write (RLIMIT_FSIZE, with SIGXFSZ ignored: a write past it fails with
//! EFBIG as on a full disk), memory by a limit on its address space; every
//! child has a deadline and is killed when it passes it. The cases of
//! `estimate` (its signals, its memory plan, its record parser) and of
//! unphysical scales (case 7) are the real-data rewrite's.

use crate::common;

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use common::cli::*;
use common::study::Study;
use serde_json::Value;

/// A static record of `n` values (°/h), white noise from a fixed
/// generator: what `allan --input` reads.
fn record(dir: &Path, name: &str, n: usize) -> PathBuf {
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut s = String::from("# a test record\n");
    for _ in 0..n {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        s.push_str(&format!(
            "{:.6}\n",
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        ));
    }
    write(dir, name, &s)
}

/// Runs `cmd` with its files limited to `bytes` each (a full disk beyond).
fn on_full_disk(mut cmd: std::process::Command, bytes: u64) -> Output {
    limit_file_size(&mut cmd, bytes);
    Command::from_std(cmd).timeout(DEADLINE).output().unwrap()
}

/// Every temporary file of gyrolat's under `dir` (its subfolders too).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if e.file_name().to_string_lossy().contains(".tmp") {
                v.push(p);
            }
        }
    }
    v
}

/// Makes a FIFO at `path`.
fn fifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

/// A sparse file of `bytes` NUL bytes (no disk space taken).
fn zeros(path: &Path, bytes: u64) {
    std::fs::File::create(path).unwrap().set_len(bytes).unwrap();
}

/// A short `samples` run (360 samples, no scans) into `out`, and `extra` flags.
fn samples(out: &Path, extra: &[&std::ffi::OsStr]) -> std::process::Command {
    let mut c = std_gyrolat();
    c.args([
        "samples",
        "--hours",
        "0.1",
        "--rate-hz",
        "1",
        "--scans",
        "0",
        "--out",
    ])
    .arg(out)
    .args(extra)
    .stdout(Stdio::null());
    c
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

// ---------------------------------------------------------------------------
// Case 1: partial outputs.

/// Case 1: `samples --write-record` and `--write-scan` are staged with the
/// `--out` files as one set: on a full disk (files capped at 4 KiB: the
/// record fits, `allan.svg` does not) the run exits 1 and leaves neither
/// the record nor the folder nor a temporary file; today the record is
/// left behind.
#[test]
fn case1_samples_files_are_one_set_on_a_full_disk() {
    let d = tempfile::tempdir().unwrap();
    let (out, rec) = (d.path().join("out"), d.path().join("rec.txt"));
    let o = on_full_disk(
        samples(&out, &[os("--write-record"), rec.as_os_str()]),
        4096,
    );
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert!(!rec.exists(), "the record was written apart from the set");
    assert!(!out.exists(), "the output folder was left behind");
    assert_eq!(temporaries(d.path()), Vec::<PathBuf>::new());
    // Control: with room, all of them are written.
    let o = samples(&out, &[os("--write-record"), rec.as_os_str()])
        .output()
        .unwrap();
    assert_success(&o, &"samples with room");
    assert!(rec.exists() && out.join("allan.csv").exists());
}

/// Case 1: the files of a `samples` run that collide — with a file the run
/// writes into `--out` (`allan.csv`), with the folder's lock file, with each
/// other — or whose folder is a file are refused up front (exit 2) naming
/// both, before anything is computed or written: the previous `allan.csv`
/// stays, no folder, scan or record appears. Today each of these runs
/// exits 0 with one file overwritten or lost, or writes the scan and then
/// fails.
#[test]
fn case1_colliding_outputs_are_refused_naming_both() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let afile = write(d.path(), "afile", "a file, not a folder\n");
    let scan = d.path().join("scan.csv");
    let x = d.path().join("x.txt");
    let (allan_csv, lock) = (out.join("allan.csv"), out.join(".gyrolat.lock"));
    let in_afile = afile.join("rec.txt");
    let cases: [(&str, Vec<&std::ffi::OsStr>, &str); 4] = [
        (
            "allan.csv",
            vec![os("--write-record"), allan_csv.as_os_str()],
            "allan.csv",
        ),
        (
            "the lock",
            vec![os("--write-record"), lock.as_os_str()],
            ".gyrolat.lock",
        ),
        (
            "each other",
            vec![
                os("--write-record"),
                x.as_os_str(),
                os("--write-scan"),
                x.as_os_str(),
            ],
            "--write-record",
        ),
        (
            "a file as folder",
            vec![
                os("--write-scan"),
                scan.as_os_str(),
                os("--write-record"),
                in_afile.as_os_str(),
            ],
            "afile",
        ),
    ];
    for (what, args, other) in cases {
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir(&out).unwrap();
        let old = write(&out, "allan.csv", "a previous run's\n");
        let o = samples(&out, &args).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {:?}: {err}", o.status);
        let line = first_line(&err);
        assert!(
            line.contains("--write-") && line.contains(other),
            "{what}: the first line does not name both: {err}"
        );
        assert_eq!(std::fs::read_to_string(&old).unwrap(), "a previous run's\n");
        assert_eq!(names_in(&out), ["allan.csv"], "{what}: wrote into --out");
        assert!(!x.exists() && !scan.exists(), "{what}: wrote a file");
    }
}

// ---------------------------------------------------------------------------
// Case 2: the cleaner of temporary files.

/// Case 2: the cleaner removes only gyrolat's own temporary files: a user's
/// `.thesis.tex.tmp-PID` (PID dead) beside `--write-scan home/scan.csv` or
/// in `allan --out home` stays, byte for byte; gyrolat's own leftover of a
/// dead run (`.scan.csv.gyrolat-tmp-PID`) is removed. Today the user's file
/// is deleted.
#[test]
fn case2_the_cleaner_spares_users_files() {
    let d = tempfile::tempdir().unwrap();
    let home = d.path().join("home");
    std::fs::create_dir(&home).unwrap();
    let dead = dead_pid();
    let users = [
        format!(".thesis.tex.tmp-{dead}"),
        format!(".notes.tmp-{dead}"),
        format!(".draft.gyrolat-tmp-{dead}.bak"),
    ];
    let ours = format!(".scan.csv{}{dead}", gyrolat::io::TEMP_TAG);
    let rec = record(d.path(), "rec.txt", 2000);
    let runs: [(&str, std::process::Command); 2] = [
        ("samples --write-scan home/scan.csv", {
            let scan = home.join("scan.csv");
            samples(&d.path().join("s"), &[os("--write-scan"), scan.as_os_str()])
        }),
        ("allan --out home", {
            let mut c = std_gyrolat();
            c.args(["allan", "--rate-hz", "1", "--bootstrap", "0", "--input"])
                .arg(&rec)
                .arg("--out")
                .arg(&home)
                .stdout(Stdio::null());
            c
        }),
    ];
    for (what, mut c) in runs {
        for u in &users {
            write(&home, u, "the user's own\n");
        }
        write(&home, &ours, "left by a killed gyrolat\n");
        assert_success(&c.output().unwrap(), &what);
        for u in &users {
            assert_eq!(
                std::fs::read_to_string(home.join(u)).ok().as_deref(),
                Some("the user's own\n"),
                "{what}: the user's {u} was removed or changed"
            );
        }
        assert!(!home.join(&ours).exists(), "{what}: {ours} was not removed");
    }
}

// ---------------------------------------------------------------------------
// Case 3: allan and the output lock.

/// Case 3: every command that writes an output folder refuses one another
/// run holds (here this test, holding the lock in-process): exit 1, the
/// first line naming the folder, nothing written into it. Today `allan`
/// runs and drops its files among the other run's.
#[test]
fn case3_every_command_refuses_a_locked_folder() {
    let d = tempfile::tempdir().unwrap();
    let shared = d.path().join("shared");
    let held = gyrolat::io::OutputLock::acquire(&shared).unwrap();
    let rec = record(d.path(), "rec.txt", 2000);
    let cfg = Study::new()
        .set("trials", 100)
        .set("grid.lat_deg", 45)
        .set("grid.az_deg", 30)
        .set("sensor.noise_deg_h", 0.02)
        .write(d.path(), "s.toml");
    let s = shared.to_str().unwrap();
    let (r, c) = (rec.to_str().unwrap(), cfg.to_str().unwrap());
    let runs: [Vec<&str>; 9] = [
        vec!["allan", "--rate-hz", "1", "--input", r, "--out", s],
        vec!["sweep", "--config", c, "--out", s],
        vec!["point", "--lat", "45", "--trials", "10", "--out", s],
        vec![
            "dwell",
            "--lat",
            "45",
            "--preset",
            "tactical_fog",
            "--out",
            s,
        ],
        vec!["samples", "--hours", "0.1", "--rate-hz", "1", "--out", s],
        vec!["schemes", "--lat", "45", "--budget-s", "600", "--out", s],
        vec!["fig2", "--trials", "100", "--out", s],
        vec!["reproduce", "--trials", "100", "--out", s],
        vec!["merge", "--out", s, d.path().to_str().unwrap()],
    ];
    for args in runs {
        let o = run(&args);
        let err = stderr(&o);
        if args[0] == "merge" {
            // Refused for its input (not a shard) or the lock: never written.
            assert!(!o.status.success(), "{args:?}: {err}");
        } else {
            assert_eq!(o.status.code(), Some(1), "{args:?}: {:?}: {err}", o.status);
            assert!(first_line(&err).contains(s), "{args:?}: {err}");
        }
        assert_eq!(
            names_in(&shared),
            [gyrolat::io::LOCK_FILE],
            "{args:?} wrote into a folder another run holds"
        );
    }
    drop(held);
}

/// Case 3: `allan --out new` on a full disk (files capped at 1 KiB) exits 1
/// and leaves no folder behind; today it leaves the new folder, empty.
#[test]
fn case3_allan_on_a_full_disk_leaves_no_folder() {
    let d = tempfile::tempdir().unwrap();
    let rec = record(d.path(), "rec.txt", 2000);
    let out = d.path().join("new").join("allan");
    let mut c = std_gyrolat();
    c.args(["allan", "--rate-hz", "1", "--bootstrap", "0", "--input"])
        .arg(&rec)
        .arg("--out")
        .arg(&out);
    let o = on_full_disk(c, 1024);
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert!(
        !d.path().join("new").exists(),
        "a new folder was left behind"
    );
}

// ---------------------------------------------------------------------------
// Case 4: signals.

/// Case 4: `point` on a ring of 50 000 positions with up and down, the
/// tactical FOG and generalised least squares spends seconds building its
/// one cell (the weights' conjugate-gradient solves, about 10 s here: a
/// ring of 1200, dense until issue 37, now takes well under one), which
/// polls no stop flag; SIGINT or SIGTERM sent 1 s after the
/// start must end it within 5 s with 130 or 143 and nothing on stdout.
/// Today it runs on to the end of the set-up.
#[test]
fn case4_point_stops_at_once_while_it_builds_its_cell() {
    let d = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("trials", 1000)
        .set("estimators", vec!["gls_az", "gls_lat"])
        .set("sensor.preset", "tactical_fog")
        .set("scan.kind", "ring")
        .set("scan.ring_positions", 50_000)
        .set("scan.vertical", true)
        .write(d.path(), "ring.toml");
    for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let out = d.path().join(format!("out{sig}"));
        let mut p = Spawned::start(
            std_gyrolat()
                .args(["point", "--lat", "45", "--config"])
                .arg(&cfg)
                .stdout(std::fs::File::create(&out).unwrap())
                .stderr(Stdio::null()),
        );
        std::thread::sleep(Duration::from_secs(1));
        assert!(
            p.0.try_wait().unwrap().is_none(),
            "the set-up ended within 1 s: the test no longer tests it"
        );
        let t0 = Instant::now();
        send(p.pid(), sig);
        let s = p.wait_for(Duration::from_secs(5));
        let Some(s) = s else {
            panic!("signal {sig}: point still running 5 s later");
        };
        assert_eq!(s.code(), Some(code), "signal {sig}: {s:?}");
        assert!(t0.elapsed() < Duration::from_secs(5));
        assert_eq!(std::fs::read(&out).unwrap(), b"", "printed after a signal");
    }
}

/// Case 4: a FIFO given as a sensor file, a study file, a study's
/// `[sensor] file` or a record is refused at once (exit 2, the first line
/// naming the path) instead of blocking in `open()` for a writer that never
/// comes (and swallowing SIGTERM meanwhile).
#[test]
fn case4_a_fifo_is_refused_without_blocking() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("pipe");
    fifo(&f);
    let study = write(d.path(), "s.toml", "[sensor]\nfile = \"pipe\"\n");
    let p = f.to_str().unwrap();
    let runs: [Vec<&str>; 4] = [
        vec!["point", "--lat", "45", "--trials", "10", "--sensor", p],
        vec!["point", "--lat", "45", "--trials", "10", "--config", p],
        vec![
            "point",
            "--lat",
            "45",
            "--trials",
            "10",
            "--config",
            study.to_str().unwrap(),
        ],
        vec!["allan", "--rate-hz", "1", "--input", p, "--out", "unused"],
    ];
    for args in runs {
        let o = gyrolat()
            .args(&args)
            .current_dir(d.path())
            .timeout(Duration::from_secs(10))
            .output()
            .unwrap();
        assert_refused(&o, &args, p, Some(&d.path().join("unused")));
        assert!(first_line(&stderr(&o)).contains("FIFO"), "{}", stderr(&o));
    }
}

// ---------------------------------------------------------------------------
// Case 5: memory.

/// Case 5: files of NUL bytes and `/dev/zero` as `--sensor`, `--config`
/// or `allan --input`, under a 1 GiB address space, are refused (exit 2)
/// within 20 s from their size or kind, before they are read: the first
/// line names the file, and not "out of memory". Today a 256 MB file makes
/// the TOML parser ask for gigabytes and abort, and a 2 GB record or
/// `/dev/zero` is read until the memory runs out.
#[test]
fn case5_huge_and_endless_inputs_are_refused_up_front() {
    let d = tempfile::tempdir().unwrap();
    let (study, rec) = (d.path().join("zeros.toml"), d.path().join("zeros.txt"));
    zeros(&study, 256 << 20);
    zeros(&rec, 2 << 30);
    let (s, r) = (study.to_str().unwrap(), rec.to_str().unwrap());
    let runs: [(Vec<&str>, &str); 6] = [
        (
            vec!["point", "--lat", "45", "--trials", "10", "--sensor", s],
            s,
        ),
        (
            vec!["point", "--lat", "45", "--trials", "10", "--config", s],
            s,
        ),
        (
            vec!["allan", "--rate-hz", "1", "--input", r, "--out", "unused"],
            r,
        ),
        (
            vec!["point", "--lat", "45", "--sensor", "/dev/zero"],
            "/dev/zero",
        ),
        (
            vec!["point", "--lat", "45", "--config", "/dev/zero"],
            "/dev/zero",
        ),
        (
            vec![
                "allan",
                "--rate-hz",
                "1",
                "--input",
                "/dev/zero",
                "--out",
                "unused",
            ],
            "/dev/zero",
        ),
    ];
    for (args, file) in runs {
        let mut c = std_gyrolat();
        c.args(&args).current_dir(d.path());
        limit_memory(&mut c, 1 << 30);
        let o = Command::from_std(c)
            .timeout(Duration::from_secs(20))
            .output()
            .unwrap();
        assert_ne!(o.status.signal(), Some(libc::SIGABRT), "{args:?}: aborted");
        assert_refused(&o, &args, file, Some(&d.path().join("unused")));
        let line = first_line(&stderr(&o)).to_string();
        assert!(
            line.len() < 300 && !line.contains("out of memory"),
            "{args:?}: {line}"
        );
    }
}

/// Case 5: `allan` plans its memory: a record of 10⁶ values under address
/// spaces from 140 MB to 400 MB either runs (exit 0) or is refused up front
/// with a first line about memory (exit 2); it never aborts mid-way, as it
/// does today at some of them (exit 134, "memory allocation failed").
#[test]
fn case5_allan_never_aborts_under_a_memory_limit() {
    let d = tempfile::tempdir().unwrap();
    let rec = record(d.path(), "rec.txt", 1_000_000);
    for mb in (140..=400).step_by(20) {
        let out = d.path().join(format!("a{mb}"));
        let mut c = std_gyrolat();
        c.args(["allan", "--threads", "2", "--rate-hz", "10", "--input"])
            .arg(&rec)
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::null());
        limit_memory(&mut c, mb << 20);
        let o = Command::from_std(c).timeout(DEADLINE).output().unwrap();
        let err = stderr(&o);
        match o.status.code() {
            Some(0) => assert!(out.join("allan.csv").exists()),
            Some(2) => {
                assert!(first_line(&err).contains("memory"), "{mb} MB: {err}");
                assert!(!out.exists(), "{mb} MB: refused but wrote");
            }
            _ => panic!("{mb} MB: {:?}: {err}", o.status),
        }
    }
}

/// Case 5: a study file of one 1 MB line (an unterminated string) is
/// refused with a first line of at most 300 characters: messages quote a
/// short excerpt of the input, never all of it. (This held before issue
/// 26; it guards the excerpt.)
#[test]
fn case5_messages_quote_a_short_excerpt() {
    let d = tempfile::tempdir().unwrap();
    let cfg = write(
        d.path(),
        "long.toml",
        &format!("[sensor]\npreset = \"{}\n", "x".repeat(1 << 20)),
    );
    let o = run(["point", "--lat", "45", "--config", cfg.to_str().unwrap()]);
    assert_refused(&o, &"a 1 MB line", "long.toml", None);
    assert!(first_line(&stderr(&o)).len() <= 300, "{}", stderr(&o));
}

// ---------------------------------------------------------------------------
// Case 6: standard output.

/// A small recorded scan for `estimate`, written by `samples --write-scan`.
fn scan(dir: &Path) -> PathBuf {
    let p = dir.join("scan.csv");
    let o = samples(&dir.join("s"), &[os("--write-scan"), p.as_os_str()])
        .output()
        .unwrap();
    assert_success(&o, &"samples --write-scan");
    p
}

/// The commands that print: each to a full stdout and to a closed pipe.
fn printers(scan: &Path) -> Vec<Vec<String>> {
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        v(&["presets"]),
        v(&["presets", "--toml", "tactical_fog"]),
        v(&["example-config"]),
        v(&["completions", "bash"]),
        v(&["man"]),
        v(&[
            "point",
            "--lat",
            "45",
            "--noise-deg-h",
            "0.02",
            "--trials",
            "100",
        ]),
        v(&[
            "point",
            "--json",
            "--lat",
            "45",
            "--noise-deg-h",
            "0.02",
            "--trials",
            "100",
        ]),
        v(&["estimate", "--json", "--readings", scan.to_str().unwrap()]),
        v(&["estimate", "--readings", scan.to_str().unwrap()]),
    ]
}

/// Runs `gyrolat ARGS` with its stdout `out` (not captured): the exit
/// status and stderr.
fn run_into(args: &[String], out: impl Into<Stdio>) -> (ExitStatus, String) {
    let err = tempfile::NamedTempFile::new().unwrap();
    let mut p = Spawned::start(
        std_gyrolat()
            .args(args)
            .stdout(out)
            .stderr(err.reopen().unwrap()),
    );
    let s = p
        .wait_for(DEADLINE)
        .unwrap_or_else(|| panic!("{args:?}: hung"));
    (s, std::fs::read_to_string(err.path()).unwrap())
}

/// Case 6: every command that prints, its stdout `/dev/full`, exits 1 with
/// "writing to standard output: No space left on device" on the first line
/// and no panic (before issue 29's print, exit 101 and a backtrace; this
/// passes on main since then and guards it).
#[test]
fn case6_a_full_stdout_is_an_error_not_a_panic() {
    let d = tempfile::tempdir().unwrap();
    let scan = scan(d.path());
    for args in printers(&scan) {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let (status, err) = run_into(&args, full);
        assert_eq!(status.code(), Some(1), "{args:?}: {status:?}: {err}");
        assert!(
            first_line(&err).contains("writing to standard output: No space left on device"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Case 6: every command that prints into a pipe whose reader is gone (as
/// `| head -1` leaves it) ends quietly: exit 0 (or 141, killed by SIGPIPE),
/// nothing on stderr.
#[test]
fn case6_a_closed_pipe_ends_quietly() {
    let d = tempfile::tempdir().unwrap();
    let scan = scan(d.path());
    for args in printers(&scan) {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let (status, err) = run_into(&args, writer);
        let quiet = status.code() == Some(0) || status.signal() == Some(libc::SIGPIPE);
        assert!(quiet, "{args:?}: {status:?}: {err}");
        assert_eq!(err, "", "{args:?}");
    }
}

// ---------------------------------------------------------------------------
// Case 8: degenerate results.

/// Case 8: `two_pos_az` at A = 0° and 180° exactly, where its arccos is at
/// ±1 and its σ unbounded, reports its first order and second-order mean
/// as undefined (`null`), with the reason (`first_order_undefined`), not as
/// numbers of 10⁷° and 10²⁰°; a degree away they are finite.
#[test]
fn case8_two_position_azimuth_at_its_singularity_is_undefined() {
    let d = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .set("trials", 1000)
        .set("sensor.arw_deg_rt_h", 0.01)
        .set("scan.kind", "two_position")
        .write(d.path(), "two.toml");
    let c = cfg.to_str().unwrap();
    for az in ["0", "180"] {
        let v = point_json(&["--lat", "45", "--az", az, "--config", c]);
        let e = estimator(&v, "two_pos_az");
        for k in [
            "first_order_std_deg",
            "second_order_mean_deg",
            "expected_mean_deg",
        ] {
            assert!(e[k].is_null(), "A = {az}: {k} = {}", e[k]);
        }
        assert!(
            e["first_order_undefined"]
                .as_str()
                .is_some_and(|s| !s.is_empty()),
            "A = {az}: no reason: {e}"
        );
        let text = run(["point", "--lat", "45", "--az", az, "--config", c]);
        let text = String::from_utf8_lossy(&text.stdout);
        assert!(text.contains("two_pos_az: no first order here"), "{text}");
    }
    let v = point_json(&["--lat", "45", "--az", "1", "--config", c]);
    let e = estimator(&v, "two_pos_az");
    let s = e["first_order_std_deg"].as_f64().unwrap();
    assert!(s.is_finite() && s < 100.0, "A = 1°: {s}");
    assert!(e.get("first_order_undefined").is_none(), "{e}");
}

// ---------------------------------------------------------------------------
// Case 9: misleading messages.

/// Case 9: `schemes --lat 90` blames the latitude (`--lat`), not the
/// budget: every scheme is chosen by an azimuth, undefined at a pole.
#[test]
fn case9_schemes_at_a_pole_blames_the_latitude() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    let o = run([
        "schemes",
        "--lat",
        "90",
        "--budget-s",
        "600",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refused(&o, &"schemes --lat 90", "--lat", Some(&out));
    assert!(
        !first_line(&stderr(&o)).contains("--budget-s"),
        "{}",
        stderr(&o)
    );
}

/// Case 9: `point --lat 90` with angle random walk on a carousel, a
/// horizontal ring or a two-position scan (every estimator an azimuth,
/// undefined at the pole) does not warn that "no random error is set";
/// without any random error it still does.
#[test]
fn case9_point_at_a_pole_does_not_claim_no_noise() {
    let d = tempfile::tempdir().unwrap();
    let scans = [
        Study::new()
            .set("scan.kind", "carousel")
            .set("scan.rate_deg_s", 1.0)
            .set("schedule.sample_rate_hz", 0.5)
            .set("schedule.duration_s", 360.0),
        Study::new()
            .set("scan.kind", "ring")
            .set("scan.ring_positions", 8)
            .set("scan.vertical", false),
        Study::new().set("scan.kind", "two_position"),
    ];
    for (i, s) in scans.into_iter().enumerate() {
        let cfg = s.set("trials", 200).write(d.path(), &format!("s{i}.toml"));
        let c = cfg.to_str().unwrap();
        let o = run([
            "point",
            "--lat",
            "90",
            "--arw-deg-rt-h",
            "0.01",
            "--config",
            c,
        ]);
        assert_success(&o, &i);
        assert!(
            !stderr(&o).contains("no random error"),
            "{i}: {}",
            stderr(&o)
        );
    }
    let o = run(["point", "--lat", "45", "--trials", "200"]);
    assert!(stderr(&o).contains("no random error"), "{}", stderr(&o));
}

/// Case 9: `samples --config` with one `[[sensors]]` is refused naming
/// `sensors` (samples simulates one sensor), not with "sensor = : scan: the
/// schedule has 6 dwells for 12 readings".
#[test]
fn case9_samples_refuses_other_sensors_by_name() {
    let d = tempfile::tempdir().unwrap();
    let cfg = Study::new()
        .other_sensor(&[("az_deg", 90.0), ("elev_deg", 0.0), ("noise_deg_h", 0.01)])
        .write(d.path(), "two.toml");
    let out = d.path().join("s");
    for scans in ["10", "0"] {
        let o = run([
            "samples",
            "--hours",
            "0.1",
            "--rate-hz",
            "1",
            "--scans",
            scans,
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_refused(&o, &scans, "sensors", Some(&out));
        assert!(!stderr(&o).contains("dwells for"), "{}", stderr(&o));
    }
}

/// Case 9: a file that is not TOML (`/etc/passwd`) given as a sensor file
/// is refused without echoing its contents.
#[test]
fn case9_a_non_toml_sensor_file_is_not_echoed() {
    let d = tempfile::tempdir().unwrap();
    let secret = "root:x:0:0:root:/root:/bin/bash";
    let f = write(
        d.path(),
        "passwd",
        &format!("{secret}\ndaemon:x:1:1::/:/bin/sh\n"),
    );
    for flag in ["--sensor", "--config"] {
        let o = run(["point", "--lat", "45", flag, f.to_str().unwrap()]);
        assert_refused(&o, &flag, "passwd", None);
        assert!(
            !stderr(&o).contains("root:x"),
            "{flag}: echoed: {}",
            stderr(&o)
        );
    }
}

/// Case 9: an input file name with a newline stays on one line in the
/// `sensor.toml` that `allan` writes (a comment), which therefore loads as
/// a sensor file.
#[test]
fn case9_a_file_name_with_a_newline_keeps_sensor_toml_loadable() {
    let d = tempfile::tempdir().unwrap();
    let rec = d.path().join("my\nrecord.txt");
    std::fs::rename(record(d.path(), "r.txt", 20_000), &rec).unwrap();
    let out = d.path().join("a");
    let o = gyrolat()
        .args(["allan", "--rate-hz", "10", "--bootstrap", "0", "--input"])
        .arg(&rec)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, &"allan");
    let toml = out.join("sensor.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("my\\nrecord.txt"), "{text}");
    let o = run([
        "point",
        "--lat",
        "45",
        "--trials",
        "10",
        "--sensor",
        toml.to_str().unwrap(),
    ]);
    assert_success(&o, &"point --sensor sensor.toml");
}

// ---------------------------------------------------------------------------
// Case 10: schemes left out.

/// Case 10: `schemes` lists a scheme it leaves out, with the reason: for
/// the consumer MEMS at 45° and 80° the two-position scheme, whose
/// two_pos_az is undefined at some azimuths (its systematic errors put the
/// arccos's argument outside [−1, 1]), in `schemes.txt`, on stdout and in
/// `schemes.json`. Today it is silently missing.
#[test]
fn case10_schemes_lists_what_it_leaves_out() {
    let d = tempfile::tempdir().unwrap();
    for lat in ["45", "80"] {
        let out = d.path().join(format!("s{lat}"));
        let o = run([
            "schemes",
            "--lat",
            lat,
            "--budget-s",
            "600",
            "--preset",
            "consumer_mems",
            "--sample-rate-hz",
            "0.5",
            "--trials",
            "0",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_success(&o, &lat);
        let v: Value = read_json(&out.join("schemes.json"));
        let has_rows = |s: &str| {
            v["rows"]
                .as_array()
                .unwrap()
                .iter()
                .any(|r| r["scheme"] == s)
        };
        assert!(!has_rows("two_position"), "{lat}: two_position has rows");
        let left = v["left_out"]
            .as_array()
            .expect("no left_out in schemes.json");
        let two = left
            .iter()
            .find(|l| l["scheme"] == "two_position")
            .unwrap_or_else(|| panic!("{lat}: two_position not listed: {left:?}"));
        assert!(
            two["reason"].as_str().unwrap().contains("two_pos_az"),
            "{two}"
        );
        let text = std::fs::read_to_string(out.join("schemes.txt")).unwrap();
        assert!(text.contains("left out:\n  two_position: "), "{text}");
        assert!(String::from_utf8_lossy(&o.stdout).contains("two_position: "));
    }
}
