//! Users' input files, read within bounds: study files, sensor files,
//! records and shards all come through [`read_bytes`] or [`read_text`].
//!
//! A path that is not a regular file (a FIFO, `/dev/zero`, a folder) is
//! refused from its metadata and opened without blocking, so a FIFO with
//! no writer cannot hang a run in `open()`; a file larger than its cap is
//! refused from its size before a byte of it is read; text with a NUL
//! byte or invalid UTF-8 is refused before any parser sees it. Messages
//! show the path with its control characters escaped ([`shown_path`]) and
//! never quote the file's contents.

use std::fmt::Write as _;
use std::io::Read;
use std::path::Path;

use thiserror::Error;

/// Most bytes a study file or a sensor file may have: far beyond any
/// hand-written study (a 3600-position custom scan is about 60 kB), and
/// small enough that parsing it takes a bounded amount of memory.
pub const MAX_STUDY_BYTES: u64 = 16 << 20;

/// An input file that cannot be used (exit status 2): its path as
/// [`shown_path`] shows it, and why.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("cannot read {path}: {reason}")]
pub struct InputError {
    /// The path, control characters escaped.
    pub path: String,
    /// What is wrong with it.
    pub reason: String,
}

/// `path` as messages and comments show it: as given, with control
/// characters (a newline in a file name) escaped, so that it stays on one
/// line.
///
/// ```
/// use gyrolat::io::input::shown_path;
/// assert_eq!(shown_path("a\nb.csv".as_ref()), "a\\nb.csv");
/// assert_eq!(shown_path("data/rec.txt".as_ref()), "data/rec.txt");
/// ```
pub fn shown_path(path: &Path) -> String {
    one_line(&path.display().to_string())
}

/// `text` with its control characters escaped (`\n`, `\t`, `\u{0}`).
pub fn one_line(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            let _ = write!(s, "{}", c.escape_default());
        } else {
            s.push(c);
        }
    }
    s
}

/// What kind of file `t` is, for a message.
fn kind_of(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Bytes as `16 MiB` or `2147483648 bytes`.
fn show_size(b: u64) -> String {
    if b >= 1 << 20 && b.is_multiple_of(1 << 20) {
        format!("{} MiB", b >> 20)
    } else {
        format!("{b} bytes")
    }
}

/// The size of the regular file at `path`, from its metadata (which does
/// not open it); anything but a regular file is refused.
pub fn size_of(path: &Path) -> Result<u64, InputError> {
    let fail = |reason: String| InputError {
        path: shown_path(path),
        reason,
    };
    let m = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
    if !m.is_file() {
        return Err(fail(format!(
            "it is {}, not a regular file",
            kind_of(m.file_type())
        )));
    }
    Ok(m.len())
}

/// The regular file at `path`, opened for reading without blocking
/// (`O_NONBLOCK`, which a regular file ignores): anything else is refused,
/// from its metadata before it is opened and from what was opened after.
pub fn open_regular(path: &Path) -> Result<std::fs::File, InputError> {
    use std::os::unix::fs::OpenOptionsExt;
    let fail = |reason: String| InputError {
        path: shown_path(path),
        reason,
    };
    size_of(path)?;
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| fail(e.to_string()))?;
    // What was opened, which may not be what was looked at.
    let m = f.metadata().map_err(|e| fail(e.to_string()))?;
    if !m.is_file() {
        return Err(fail(format!(
            "it is {}, not a regular file",
            kind_of(m.file_type())
        )));
    }
    Ok(f)
}

/// The bytes of the regular file at `path`, at most `cap` of them: a
/// larger file is refused from its size before it is read, and so is
/// anything that is not a regular file (without blocking: it is opened
/// with `O_NONBLOCK`, which a regular file ignores).
pub fn read_bytes(path: &Path, cap: u64) -> Result<Vec<u8>, InputError> {
    let fail = |reason: String| InputError {
        path: shown_path(path),
        reason,
    };
    let too_large = |len: u64| {
        fail(format!(
            "{} bytes, more than the {} such a file may have",
            len,
            show_size(cap)
        ))
    };
    let len = size_of(path)?;
    if len > cap {
        return Err(too_large(len));
    }
    let f = open_regular(path)?;
    let m = f.metadata().map_err(|e| fail(e.to_string()))?;
    let mut buf = Vec::with_capacity(usize::try_from(m.len().min(cap)).unwrap_or(0));
    f.take(cap.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|e| fail(e.to_string()))?;
    if buf.len() as u64 > cap {
        return Err(too_large(buf.len() as u64));
    }
    Ok(buf)
}

/// The text of the regular file at `path` ([`read_bytes`]): UTF-8 without
/// NUL bytes, which no text format of gyrolat's has (a file of zeros is
/// refused here, before a parser tries to quote it).
pub fn read_text(path: &Path, cap: u64) -> Result<String, InputError> {
    let bytes = read_bytes(path, cap)?;
    let fail = |reason: String| InputError {
        path: shown_path(path),
        reason,
    };
    if let Some(i) = bytes.iter().position(|&b| b == 0) {
        return Err(fail(format!("not a text file (a NUL byte at byte {i})")));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(format!(
            "not UTF-8 text (an invalid byte at byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_small_regular_text_file() {
        let d = std::env::temp_dir().join(format!("gyrolat-input-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let ok = d.join("ok.toml");
        std::fs::write(&ok, "trials = 10\n").unwrap();
        assert_eq!(read_text(&ok, 100).unwrap(), "trials = 10\n");
        let e = read_text(&ok, 5).unwrap_err();
        assert!(e.reason.contains("12 bytes, more than the 5 bytes"), "{e}");
        let e = read_text(&d, 100).unwrap_err();
        assert!(e.reason.contains("a folder"), "{e}");
        let e = read_text(Path::new("/dev/zero"), 100).unwrap_err();
        assert!(e.reason.contains("a character device"), "{e}");
        let nul = d.join("nul");
        std::fs::write(&nul, b"a = 1\n\0\0").unwrap();
        let e = read_text(&nul, 100).unwrap_err();
        assert!(e.reason.contains("NUL byte at byte 6"), "{e}");
        let latin = d.join("latin");
        std::fs::write(&latin, b"a = \xe9\n").unwrap();
        assert!(read_text(&latin, 100).unwrap_err().reason.contains("UTF-8"));
        let odd = d.join("a\nb");
        let e = read_text(&odd, 100).unwrap_err().to_string();
        assert!(!e.contains('\n') && e.contains("a\\nb"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
