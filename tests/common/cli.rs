//! Running the `gyrolat` binary from a test: a clean environment, a
//! deadline, the checks every command-line test makes (exit status, the
//! first line of stderr, nothing written), and child processes under
//! resource limits or signals.

use std::ffi::OsStr;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus, Output};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Variables of the environment that change what gyrolat does (shards,
/// threads): cleared for every run unless a test sets them.
pub const SCRUBBED_ENV: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_STEP",
    "RAYON_NUM_THREADS",
];

/// How long a run may take before the test calls it hung and kills it.
pub const DEADLINE: Duration = Duration::from_secs(120);

/// The binary under test.
pub fn bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("gyrolat")
}

/// `gyrolat` with a clean environment and the [`DEADLINE`].
pub fn gyrolat() -> assert_cmd::Command {
    let mut c = assert_cmd::Command::cargo_bin("gyrolat").unwrap();
    for v in SCRUBBED_ENV {
        c.env_remove(v);
    }
    c.timeout(DEADLINE);
    c
}

/// `gyrolat` as a std command (for spawning, signals and resource limits),
/// with the same clean environment.
pub fn std_gyrolat() -> std::process::Command {
    let mut c = std::process::Command::new(bin());
    for v in SCRUBBED_ENV {
        c.env_remove(v);
    }
    c
}

/// Runs `gyrolat ARGS`.
pub fn run<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    gyrolat().args(args).output().unwrap()
}

/// A run's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The first line of `s` (empty if none).
pub fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or("")
}

/// Exit status 0.
pub fn assert_success(o: &Output, what: &dyn std::fmt::Debug) {
    assert!(
        o.status.success(),
        "{what:?}: expected exit 0, got {:?}: {}",
        o.status,
        stderr(o)
    );
}

/// A refusal: exit status 2, `key` on the first line of stderr, no panic,
/// and `out_dir` (if any) not created.
pub fn assert_refused(o: &Output, what: &dyn std::fmt::Debug, key: &str, out_dir: Option<&Path>) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what:?}: expected exit 2, got {:?}: {err}",
        o.status
    );
    assert!(
        first_line(&err).contains(key),
        "{what:?}: expected {key:?} on the first line of stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{what:?}: {err}");
    if let Some(d) = out_dir {
        assert!(!d.exists(), "{what:?}: a refused run wrote {}", d.display());
    }
}

/// The JSON a successful run printed.
pub fn json_of(o: &Output, what: &dyn std::fmt::Debug) -> Value {
    assert_success(o, what);
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{what:?}: stdout is not JSON ({e})"))
}

/// `gyrolat point --json ARGS`, parsed.
pub fn point_json(args: &[&str]) -> Value {
    let o = gyrolat()
        .args(["point", "--json"])
        .args(args)
        .output()
        .unwrap();
    json_of(&o, &args)
}

/// The entry of estimator `name` in a `point --json` output.
pub fn estimator<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["estimators"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["estimator"] == name)
        .unwrap_or_else(|| panic!("no {name} in {v}"))
}

/// Writes `text` to `dir/name`; its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A JSON file, parsed.
pub fn read_json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// The names of the entries of `dir` (hidden ones included), sorted.
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Sets the limit of the address space (`file_size` false) or of the
/// size of a file written (`file_size` true) to `value` in the process `c`
/// starts.
fn limit(c: &mut std::process::Command, file_size: bool, value: u64) {
    // SAFETY: setrlimit and signal are async-signal-safe and touch only the child.
    unsafe {
        c.pre_exec(move || {
            let lim = libc::rlimit {
                rlim_cur: value as libc::rlim_t,
                rlim_max: value as libc::rlim_t,
            };
            let r = if file_size {
                // A write past the limit fails with EFBIG instead of killing the process.
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                libc::setrlimit(libc::RLIMIT_FSIZE, &lim)
            } else {
                libc::setrlimit(libc::RLIMIT_AS, &lim)
            };
            if r != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

/// Caps the address space of the process `c` starts, so that a run that
/// tries to take absurd memory fails inside itself instead of squeezing the
/// machine.
pub fn limit_memory(c: &mut std::process::Command, bytes: u64) {
    limit(c, false, bytes);
}

/// Caps the size of every file the process `c` starts may write: a write
/// beyond `bytes` fails (EFBIG), as on a disk that is full, without the
/// test needing a small file system.
pub fn limit_file_size(c: &mut std::process::Command, bytes: u64) {
    limit(c, true, bytes);
}

/// Sends signal `sig` to the process `pid` (a child of this test).
pub fn send(pid: u32, sig: i32) {
    let pid = i32::try_from(pid).unwrap();
    // SAFETY: signalling a child process this test started.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

/// A PID with no process (kill(pid, 0) fails with ESRCH).
pub fn dead_pid() -> i32 {
    (999_999..1_100_000)
        .find(|&p| {
            // SAFETY: signal 0 only checks whether the process exists.
            let r = unsafe { libc::kill(p, 0) };
            r == -1 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
        })
        .unwrap()
}

/// A spawned gyrolat: waited for with a deadline, and killed (even if
/// stopped) when the test ends early.
pub struct Spawned(pub Child);

impl Spawned {
    /// Starts `c`.
    pub fn start(c: &mut std::process::Command) -> Self {
        Self(c.spawn().unwrap())
    }

    /// The exit status if the process ends within `limit`, else `None` (still running).
    pub fn wait_for(&mut self, limit: Duration) -> Option<ExitStatus> {
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.0.try_wait().unwrap() {
                return Some(s);
            }
            if t0.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.0.id()
    }
}

impl Drop for Spawned {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}
