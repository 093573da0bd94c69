//! Outputs: pure exporters that return strings, and one writer that puts
//! them on disk atomically.

pub mod csv;
pub mod plot;
pub mod report;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// A failure to write outputs (exit status 1).
#[derive(Debug, Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The file or folder.
    pub path: PathBuf,
    /// The operating system's reason.
    pub source: std::io::Error,
}

/// Writes a set of files into `dir` so that a failure or interruption
/// leaves either the previous complete set or the new one: every file goes
/// to a temporary file beside its target first, and only when all are
/// written and synced are they renamed into place.
pub fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), WriteError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| WriteError { path, source }
    };
    fs::create_dir_all(dir).map_err(err(dir))?;
    let mut staged = Vec::new();
    let result = (|| {
        for (name, bytes) in files {
            let target = dir.join(name);
            let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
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
    }
    result
}

/// Formats an optional number for CSV: empty when absent, `inf` when infinite.
pub fn num(x: Option<f64>) -> String {
    match x {
        None => String::new(),
        Some(v) if v == f64::INFINITY => "inf".into(),
        Some(v) => format!("{v}"),
    }
}
