//! Files in and out: study files, pure exporters that return bytes (CSV,
//! SVG, Markdown, JSON manifests), and one writer that puts them on disk
//! atomically. Nothing here computes physics.

pub mod csv;
pub mod manifest;
pub mod plot;
pub mod record;
pub mod report;
pub mod study_file;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// An output that could not be produced. The messages include their
/// cause, which is therefore not also given as a `source` (that would print
/// it twice in an error chain).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExportError {
    /// A CSV writer failed.
    #[error("cannot write CSV: {0}")]
    Csv(::csv::Error),
    /// A plot could not be drawn.
    #[error("cannot draw the {what}: {reason}")]
    Plot {
        /// Which plot.
        what: String,
        /// The drawing library's reason.
        reason: String,
    },
    /// A value could not be serialised to JSON.
    #[error("cannot serialise JSON: {0}")]
    Json(serde_json::Error),
}

impl From<::csv::Error> for ExportError {
    fn from(e: ::csv::Error) -> Self {
        Self::Csv(e)
    }
}

impl From<serde_json::Error> for ExportError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

/// A failure to write outputs (exit status 1). The message includes the
/// operating system's reason (not also a `source`, which would print it twice).
#[derive(Debug, Error)]
#[error("cannot write {path}: {reason}")]
pub struct WriteError {
    /// The file or folder.
    pub path: PathBuf,
    /// The operating system's reason.
    pub reason: std::io::Error,
}

/// The lock file a run holds in its output folder while it runs.
pub const LOCK_FILE: &str = ".gyrolat.lock";

/// An output folder held for one run: an exclusive lock on its
/// [`LOCK_FILE`], taken before the run computes and released (the file
/// removed, and the folder too if the run created it and left it empty)
/// when this is dropped. A second run into the folder meanwhile is refused.
#[derive(Debug)]
pub struct OutputLock {
    dir: PathBuf,
    file: Option<fs::File>,
    created_dir: bool,
}

impl OutputLock {
    /// Locks `dir`, creating it if needed; fails at once if another
    /// process holds it.
    pub fn acquire(dir: &Path) -> Result<Self, WriteError> {
        use std::os::unix::fs::MetadataExt;
        let err = |path: &Path| {
            let path = path.to_path_buf();
            move |reason| WriteError { path, reason }
        };
        let created_dir = !dir.exists();
        fs::create_dir_all(dir).map_err(err(dir))?;
        let mut lock = Self {
            dir: dir.to_path_buf(),
            file: None,
            created_dir,
        };
        let path = dir.join(LOCK_FILE);
        // A holder removes the file as it finishes: a lock taken on a file
        // that is no longer the one at `path` is no lock; take it again.
        for _ in 0..100 {
            let f = fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(err(&path))?;
            match f.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    return Err(WriteError {
                        path: dir.to_path_buf(),
                        reason: std::io::Error::new(
                            std::io::ErrorKind::WouldBlock,
                            format!(
                                "another gyrolat run is writing into it (it holds {LOCK_FILE}); wait for it to end or use another folder"
                            ),
                        ),
                    });
                }
                Err(fs::TryLockError::Error(e)) => return Err(err(&path)(e)),
            }
            let held = f.metadata().map_err(err(&path))?;
            if fs::metadata(&path).is_ok_and(|m| m.ino() == held.ino() && m.dev() == held.dev()) {
                let _ = writeln!(&f, "{}", std::process::id());
                lock.file = Some(f);
                return Ok(lock);
            }
        }
        Err(err(&path)(std::io::Error::other(
            "the lock file keeps being replaced",
        )))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            // Removed while still held (the file closes after this), so no
            // other run can lock the path's file before it is gone.
            let _ = fs::remove_file(self.dir.join(LOCK_FILE));
        }
        if self.created_dir {
            let _ = fs::remove_dir(&self.dir); // only if the run left it empty
        }
    }
}

/// Removes the temporary files `.NAME.tmp-PID` in `dir` that processes no
/// longer running left (a run killed while writing); a live process's are
/// left alone. Only where `/proc` shows which processes run.
fn remove_stale_temporaries(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        let Some((stem, pid)) = name.rsplit_once(".tmp-") else {
            continue;
        };
        let dead = stem.starts_with('.')
            && !pid.is_empty()
            && pid.bytes().all(|b| b.is_ascii_digit())
            && !Path::new("/proc").join(pid).exists();
        if dead && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// Writes a set of files into `dir`; a name may have folders in it
/// (`sub/file.csv`). Every file goes to a temporary file beside its target
/// first; only when all are written and synced are they renamed into
/// place, one after another. So a run that fails or is interrupted before
/// that point leaves the previous files untouched, and no file is ever
/// partial; only an I/O error during the renames themselves (reported)
/// could leave old and new files side by side. Files directly in `dir`
/// that `stale` claims (a previous run's outputs) and that the new set does
/// not contain are removed after the renames, and so are, before anything
/// is staged, the temporary files of processes that no longer run (a run
/// killed while writing) in every folder written to.
pub fn write_all(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    stale: impl Fn(&str) -> bool,
) -> Result<(), WriteError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |reason| WriteError { path, reason }
    };
    fs::create_dir_all(dir).map_err(err(dir))?;
    remove_stale_temporaries(dir);
    let mut staged = Vec::new();
    let result = (|| {
        for (name, bytes) in files {
            let target = dir.join(name);
            let parent = target.parent().unwrap_or(dir).to_path_buf();
            fs::create_dir_all(&parent).map_err(err(&parent))?;
            if parent != dir
                && !staged
                    .iter()
                    .any(|(t, _): &(PathBuf, PathBuf)| t.parent() == Some(parent.as_path()))
            {
                remove_stale_temporaries(&parent);
            }
            let file_name = target
                .file_name()
                .map_or_else(|| name.clone(), |n| n.to_string_lossy().into_owned());
            let tmp = parent.join(format!(".{file_name}.tmp-{}", std::process::id()));
            staged.push((tmp.clone(), target));
            let mut f = fs::File::create(&tmp).map_err(err(&tmp))?;
            f.write_all(bytes).map_err(err(&tmp))?;
            f.sync_all().map_err(err(&tmp))?;
        }
        for (tmp, target) in &staged {
            fs::rename(tmp, target).map_err(err(target))?;
        }
        let keep: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        for entry in fs::read_dir(dir).map_err(err(dir))?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if stale(&name) && !keep.contains(&name.as_str()) {
                fs::remove_file(entry.path()).map_err(err(&entry.path()))?;
            }
        }
        Ok(())
    })();
    if result.is_err() {
        for (tmp, _) in &staged {
            let _ = fs::remove_file(tmp);
        }
    }
    result
}

/// Formats an optional number for CSV: empty when absent or undefined
/// (NaN), `inf`/`-inf` when infinite, otherwise the shortest digits that
/// read back to the same `f64`, in exponent form below 10⁻⁴ and from 10¹⁵
/// (never a run of zeros such as `-0.0000000000000063611093629270335`).
///
/// ```
/// use gyrolat::io::num;
/// assert_eq!(num(Some(f64::NAN)), "");
/// assert_eq!(num(Some(f64::NEG_INFINITY)), "-inf");
/// assert_eq!(num(Some(0.25)), "0.25");
/// assert_eq!(num(Some(0.0)), "0");
/// assert_eq!(num(Some(-6.3611093629270335e-15)), "-6.3611093629270335e-15");
/// assert_eq!(num(Some(1.5e20)), "1.5e20");
/// ```
pub fn num(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(v) if v.is_nan() => String::new(),
        Some(v) if v == f64::INFINITY => "inf".into(),
        Some(v) if v == f64::NEG_INFINITY => "-inf".into(),
        Some(v) if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e15) => format!("{v:e}"),
        Some(v) => format!("{v}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_lock_per_folder_and_none_left_behind() {
        let d = std::env::temp_dir().join(format!("gyrolat-lock-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        let a = OutputLock::acquire(&d).unwrap();
        let e = OutputLock::acquire(&d).unwrap_err().to_string();
        assert!(
            e.contains(&d.display().to_string()) && e.contains("another gyrolat run"),
            "{e}"
        );
        drop(a);
        assert!(!d.exists(), "the folder the lock created is removed, empty");
        fs::create_dir(&d).unwrap();
        drop(OutputLock::acquire(&d).unwrap());
        assert!(d.exists() && !d.join(LOCK_FILE).exists());
        let b = OutputLock::acquire(&d).unwrap();
        drop(b);
        fs::remove_dir_all(&d).unwrap();
    }
}
