//! Files in and out: users' input files read within bounds ([`input`]),
//! study files, pure exporters that return bytes (CSV, SVG, Markdown, JSON
//! manifests), and one writer that puts a run's files on disk atomically
//! ([`write_files`]). Nothing here computes physics.

pub mod allan;
pub mod csv;
pub mod input;
pub mod manifest;
pub mod memory;
pub mod plot;
pub mod record;
pub mod report;
pub mod study_file;
pub use crate::num::table;
pub mod text;
pub mod vocabulary;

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
/// removed, and the folders too that the run created and left empty) when
/// this is dropped. A second run into the folder meanwhile is refused.
#[derive(Debug)]
pub struct OutputLock {
    dir: PathBuf,
    file: Option<fs::File>,
    created: Vec<PathBuf>,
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
        let mut created = Vec::new();
        create_dirs(dir, &mut created).map_err(err(dir))?;
        let mut lock = Self {
            dir: dir.to_path_buf(),
            file: None,
            created,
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
        for d in self.created.iter().rev() {
            let _ = fs::remove_dir(d); // only if the run left it empty
        }
    }
}

/// What the name of every temporary file gyrolat stages ends with, before
/// the writing process's PID: `.NAME.gyrolat-tmp-PID`. A name of that
/// form is one of gyrolat's; no other file is ever taken for one.
pub const TEMP_TAG: &str = ".gyrolat-tmp-";

/// The temporary file `target` is staged in: `.NAME.gyrolat-tmp-PID` beside it.
fn temporary(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    target.with_file_name(format!(".{name}{TEMP_TAG}{}", std::process::id()))
}

/// The PID in `name` if it names one of gyrolat's temporary files
/// (`.NAME.gyrolat-tmp-PID`, `NAME` not empty).
fn temporary_pid(name: &str) -> Option<u32> {
    let (stem, pid) = name.rsplit_once(TEMP_TAG)?;
    if stem.len() < 2 || !stem.starts_with('.') || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes the temporary files in `dir` that gyrolat runs no longer
/// running left (a run killed while writing): only names of the form
/// `.NAME.gyrolat-tmp-PID` ([`TEMP_TAG`]) that are regular files of this
/// user and whose PID runs no process. A live process's are left alone,
/// and so is every other file (a user's `.thesis.tex.tmp-3999999` is not
/// gyrolat's). Only where `/proc` shows which processes run.
fn remove_stale_temporaries(dir: &Path) {
    use std::os::unix::fs::MetadataExt;
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    // SAFETY: geteuid has no preconditions and cannot fail.
    let me = unsafe { libc::geteuid() };
    for e in entries.flatten() {
        let Some(pid) = temporary_pid(&e.file_name().to_string_lossy()) else {
            continue;
        };
        let ours = e
            .metadata()
            .is_ok_and(|m| m.file_type().is_file() && m.uid() == me);
        if ours && !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// `path` made absolute and resolved as far as it exists: each component
/// that exists taken canonically (links followed), the rest as written,
/// `.` dropped and `..` taken as the parent. Two paths of one run that
/// resolve alike are the same file ([`write_files`] refuses them).
pub fn resolved(path: &Path) -> PathBuf {
    use std::path::Component;
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    let mut exists = true;
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => {
                out.push(other);
                if exists {
                    match fs::canonicalize(&out) {
                        Ok(real) => out = real,
                        Err(_) => exists = false,
                    }
                }
            }
        }
    }
    out
}

/// Creates `dir` and its missing ancestors, recording in `created` each
/// folder it made (to be removed again if the run fails).
fn create_dirs(dir: &Path, created: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if dir.as_os_str().is_empty() || dir.is_dir() {
        return Ok(());
    }
    if let Some(p) = dir.parent() {
        create_dirs(p, created)?;
    }
    match fs::create_dir(dir) {
        Ok(()) => {
            created.push(dir.to_path_buf());
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => Ok(()),
        Err(e) => Err(e),
    }
}

/// Writes one run's files, each at its own path, all or nothing: every
/// file goes to a temporary file beside its target first
/// (`.NAME.gyrolat-tmp-PID`), and only when all are written and synced
/// are they renamed into place, one after another. A run that fails or is
/// interrupted before that point leaves every previous file untouched, no
/// file partial, and no folder it created; only an I/O error during the
/// renames themselves (reported) could leave old and new files side by
/// side. Two files that resolve to one path ([`resolved`]) are refused
/// before anything is written. Before staging into a folder, the
/// temporary files that killed gyrolat runs left in it are removed.
pub fn write_files(files: &[(PathBuf, Vec<u8>)]) -> Result<(), WriteError> {
    let refs: Vec<(PathBuf, &[u8])> = files
        .iter()
        .map(|(p, b)| (p.clone(), b.as_slice()))
        .collect();
    write_staged(&refs, &mut Vec::new())
}

fn write_staged(files: &[(PathBuf, &[u8])], created: &mut Vec<PathBuf>) -> Result<(), WriteError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |reason| WriteError { path, reason }
    };
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for (target, _) in files {
        let r = resolved(target);
        if let Some((_, first)) = seen.iter().find(|(s, _)| *s == r) {
            return Err(WriteError {
                path: target.clone(),
                reason: std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("the run writes it twice (also as {})", first.display()),
                ),
            });
        }
        seen.push((r, target));
    }
    let mut cleaned: Vec<PathBuf> = Vec::new();
    let mut staged: Vec<(PathBuf, &Path)> = Vec::new();
    let result = (|| {
        for (target, bytes) in files {
            let parent = target
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."))
                .to_path_buf();
            create_dirs(&parent, created).map_err(err(&parent))?;
            if !cleaned.contains(&parent) {
                remove_stale_temporaries(&parent);
                cleaned.push(parent);
            }
            let tmp = temporary(target);
            staged.push((tmp.clone(), target));
            let mut f = fs::File::create(&tmp).map_err(err(&tmp))?;
            f.write_all(bytes).map_err(err(&tmp))?;
            f.sync_all().map_err(err(&tmp))?;
        }
        for (tmp, target) in &staged {
            fs::rename(tmp, target).map_err(err(target))?;
        }
        Ok(())
    })();
    if result.is_err() {
        for (tmp, _) in &staged {
            let _ = fs::remove_file(tmp);
        }
        for d in created.iter().rev() {
            let _ = fs::remove_dir(d); // only if the run left it empty
        }
    }
    result
}

/// Writes a set of files into `dir` ([`write_files`]); a name may have
/// folders in it (`sub/file.csv`). Files directly in `dir` that `stale`
/// claims (a previous run's outputs) and that the new set does not
/// contain are removed after the renames.
pub fn write_all(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    stale: impl Fn(&str) -> bool,
) -> Result<(), WriteError> {
    write_all_with(dir, files, &[], stale)
}

/// [`write_all`] with `extra` files outside `dir` (each at its own path) in
/// the same staged set: all of them are written, or none.
pub fn write_all_with(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    extra: &[(PathBuf, Vec<u8>)],
    stale: impl Fn(&str) -> bool,
) -> Result<(), WriteError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |reason| WriteError { path, reason }
    };
    let mut created = Vec::new();
    create_dirs(dir, &mut created).map_err(err(dir))?;
    let set: Vec<(PathBuf, &[u8])> = files
        .iter()
        .map(|(n, b)| (dir.join(n), b.as_slice()))
        .chain(extra.iter().map(|(p, b)| (p.clone(), b.as_slice())))
        .collect();
    write_staged(&set, &mut created)?;
    let keep: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    for entry in fs::read_dir(dir).map_err(err(dir))?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if stale(&name) && !keep.contains(&name.as_str()) {
            fs::remove_file(entry.path()).map_err(err(&entry.path()))?;
        }
    }
    Ok(())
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
        // Folders the lock made, parents too, go with it.
        let deep = d.join("a").join("b");
        drop(OutputLock::acquire(&deep).unwrap());
        assert!(!d.exists());
    }

    #[test]
    fn temporaries_are_recognised_by_their_tag_alone() {
        assert_eq!(temporary_pid(".sweep.csv.gyrolat-tmp-123"), Some(123));
        for other in [
            ".thesis.tex.tmp-123",
            "sweep.csv.gyrolat-tmp-123",
            ".gyrolat-tmp-123",
            ".a.gyrolat-tmp-12x",
            ".a.gyrolat-tmp-",
        ] {
            assert_eq!(temporary_pid(other), None, "{other}");
        }
        let t = temporary(Path::new("out/sweep.csv"));
        assert_eq!(t.parent(), Some(Path::new("out")));
        assert_eq!(
            temporary_pid(&t.file_name().unwrap().to_string_lossy()),
            Some(std::process::id())
        );
    }

    #[test]
    fn a_set_is_written_whole_or_not_at_all() {
        let d = std::env::temp_dir().join(format!("gyrolat-set-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("file"), "a file\n").unwrap();
        // The second file's folder is a file: the first is not written,
        // and the folder made for it is removed.
        let e = write_files(&[
            (d.join("new/a.txt"), b"1".to_vec()),
            (d.join("file/b.txt"), b"2".to_vec()),
        ])
        .unwrap_err();
        assert!(e.path.starts_with(d.join("file")), "{e}");
        assert!(!d.join("new").exists());
        // One file twice (the same path spelled two ways) is refused.
        let e = write_files(&[
            (d.join("x.txt"), b"1".to_vec()),
            (d.join("sub/../x.txt"), b"2".to_vec()),
        ])
        .unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        assert!(!d.join("x.txt").exists());
        // A folder's files and one beside it, in one set.
        write_all_with(
            &d.join("out"),
            &[("m.json".into(), b"{}".to_vec())],
            &[(d.join("rec.txt"), b"1\n".to_vec())],
            |_| false,
        )
        .unwrap();
        assert!(d.join("out/m.json").exists() && d.join("rec.txt").exists());
        let mut names: Vec<String> = fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["file", "out", "rec.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }
}
