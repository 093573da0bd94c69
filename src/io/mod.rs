//! Files in and out: study files, pure exporters that return bytes (CSV,
//! SVG, Markdown, JSON manifests), and one writer that puts them on disk
//! atomically. Nothing here computes physics.

pub mod csv;
pub mod manifest;
pub mod plot;
pub mod report;
pub mod study_file;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// An output that could not be produced.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExportError {
    /// A CSV writer failed.
    #[error("cannot write CSV: {0}")]
    Csv(#[from] ::csv::Error),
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
    Json(#[from] serde_json::Error),
}

/// A failure to write outputs (exit status 1).
#[derive(Debug, Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The file or folder.
    pub path: PathBuf,
    /// The operating system's reason.
    pub source: std::io::Error,
}

/// Writes a set of files into `dir`; a name may have folders in it
/// (`sub/file.csv`). Every file goes to a temporary file beside its target
/// first; only when all are written and synced are they renamed into
/// place, one after another. So a run that fails or is interrupted before
/// that point leaves the previous files untouched, and no file is ever
/// partial; only an I/O error during the renames themselves (reported)
/// could leave old and new files side by side. Files directly in `dir`
/// that `stale` claims (a previous run's outputs) and that the new set does
/// not contain are removed after the renames.
pub fn write_all(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    stale: impl Fn(&str) -> bool,
) -> Result<(), WriteError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| WriteError { path, source }
    };
    fs::create_dir_all(dir).map_err(err(dir))?;
    let mut staged = Vec::new();
    let result = (|| {
        for (name, bytes) in files {
            let target = dir.join(name);
            let parent = target.parent().unwrap_or(dir).to_path_buf();
            fs::create_dir_all(&parent).map_err(err(&parent))?;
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
/// (NaN), `inf`/`-inf` when infinite.
///
/// ```
/// use gyrolat::io::num;
/// assert_eq!(num(Some(f64::NAN)), "");
/// assert_eq!(num(Some(f64::NEG_INFINITY)), "-inf");
/// assert_eq!(num(Some(0.25)), "0.25");
/// ```
pub fn num(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(v) if v.is_nan() => String::new(),
        Some(v) if v == f64::INFINITY => "inf".into(),
        Some(v) if v == f64::NEG_INFINITY => "-inf".into(),
        Some(v) => format!("{v}"),
    }
}
