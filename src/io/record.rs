//! Users' own records: a sensor's static output (one value a line, as
//! allantools and Stable32 read it, or a column of a CSV or whitespace
//! table with a header), and a recorded multi-position scan (CSV with a
//! header). Either may be gzip-compressed (read transparently).
//!
//! Numbers are read as decimals and differenced from the first value
//! exactly, before they become `f64`: a record whose mean is many orders
//! above its fluctuations (a 10 MHz frequency given in Hz) keeps every
//! digit it was written with. A value is read exactly or refused: at most
//! 38 significant digits (trailing zeros are not significant), and `nan`,
//! `inf` and values beyond `f64`'s range are refused with the file and
//! line, never taken for a header. A UTF-8 byte-order mark is skipped.
//!
//! Files are read as a stream, line by line (no line longer than
//! [`MAX_LINE`]), and only regular files are opened: a FIFO or a device is
//! refused before it could block or never end.

use std::io::{BufRead, Read};
use std::path::Path;

use thiserror::Error;

/// A record that cannot be read (exit status 2): the file, the line and what is wrong.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RecordError {
    /// The file could not be read.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The path given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A line that is not what the record needs.
    #[error("{path}:{line}: {what}")]
    Line {
        /// The path given.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// The record as a whole is unusable.
    #[error("{path}: {what}")]
    Record {
        /// The path given.
        path: String,
        /// What is wrong.
        what: String,
    },
    /// The stop flag was raised while the record was read.
    #[error("interrupted")]
    Interrupted,
}

/// Longest line a record may have, bytes.
pub const MAX_LINE: usize = 1 << 16;

/// A decimal number `m·10^e`, exact, its mantissa without trailing zeros.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Decimal {
    mantissa: i128,
    exponent: i32,
}

/// Why a field is not a usable number.
#[derive(Debug, Clone, PartialEq)]
enum NotNumber {
    /// Not a number at all (a header's name).
    Text,
    /// Number-like but refused: `nan`, `inf`, out of range, too many digits.
    Refused(String),
}

/// Most significant digits a value may have to be read exactly.
pub const MAX_DIGITS: usize = 38;

impl Decimal {
    /// Parses a plain or scientific decimal (`-12.5`, `1.0000000001e7`,
    /// `.5`, `+3E-2`).
    fn parse(s: &str) -> Result<Self, NotNumber> {
        let s = s.trim();
        let lower = s.to_ascii_lowercase();
        let bare = lower.trim_start_matches(['+', '-']);
        if ["nan", "inf", "infinity"].contains(&bare) {
            return Err(NotNumber::Refused(format!("{s:?} is not a finite number")));
        }
        let (num, exp) = match s.find(['e', 'E']) {
            Some(i) => (
                &s[..i],
                Some(s[i + 1..].parse::<i32>().map_err(|_| NotNumber::Text)?),
            ),
            None => (s, None),
        };
        let (neg, digits) = match num.as_bytes().first() {
            Some(b'-') => (true, &num[1..]),
            Some(b'+') => (false, &num[1..]),
            Some(_) => (false, num),
            None => return Err(NotNumber::Text),
        };
        let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
        if (int.is_empty() && frac.is_empty())
            || !int.bytes().chain(frac.bytes()).all(|c| c.is_ascii_digit())
        {
            return Err(NotNumber::Text);
        }
        let all: Vec<u8> = int.bytes().chain(frac.bytes()).map(|c| c - b'0').collect();
        // Significant digits: from the first non-zero one to the last.
        let first = all.iter().position(|&d| d != 0);
        let last = all.iter().rposition(|&d| d != 0);
        let exp = i64::from(exp.unwrap_or(0));
        let (mantissa, exponent) = match (first, last) {
            (Some(a), Some(b)) => {
                if b - a + 1 > MAX_DIGITS {
                    return Err(NotNumber::Refused(format!(
                        "{s:?} has {} significant digits: at most {MAX_DIGITS} are read exactly",
                        b - a + 1
                    )));
                }
                let m = all[a..=b]
                    .iter()
                    .fold(0i128, |m, &d| m * 10 + i128::from(d));
                // The last significant digit's place: digits after it are zeros.
                let e = exp + (int.len() as i64 - 1 - b as i64);
                (m, e)
            }
            _ => (0, 0),
        };
        let exponent = i32::try_from(exponent)
            .map_err(|_| NotNumber::Refused(format!("{s:?} is out of range")))?;
        let d = Self {
            mantissa: if neg { -mantissa } else { mantissa },
            exponent,
        };
        let x = d.to_f64();
        if !x.is_finite() {
            return Err(NotNumber::Refused(format!("{s:?} is out of range")));
        }
        if x == 0.0 && mantissa != 0 {
            return Err(NotNumber::Refused(format!(
                "{s:?} is too small to be a number here (below 1e-308)"
            )));
        }
        Ok(d)
    }

    /// `self − other` as `f64`: computed exactly and rounded once when
    /// both fit 38 digits on a common exponent (values of similar size, the
    /// case that needs it), else by `f64` subtraction, which is then exact
    /// to the last bit of the larger (the two differ by many orders).
    fn minus(self, other: Self) -> f64 {
        let e = self.exponent.min(other.exponent);
        let scale = |d: Self| -> Option<i128> {
            let shift = u32::try_from(d.exponent.checked_sub(e)?).ok()?;
            d.mantissa.checked_mul(10i128.checked_pow(shift)?)
        };
        match (scale(self), scale(other)) {
            (Some(a), Some(b)) => match a.checked_sub(b) {
                Some(d) => to_f64(d, e),
                None => self.to_f64() - other.to_f64(),
            },
            _ => self.to_f64() - other.to_f64(),
        }
    }

    fn to_f64(self) -> f64 {
        to_f64(self.mantissa, self.exponent)
    }
}

/// `m·10^e` correctly rounded, through Rust's decimal parser.
fn to_f64(m: i128, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// Which column of a table holds something.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Column {
    /// The header's name.
    Name(String),
    /// 1-based position.
    Number(usize),
}

impl Column {
    /// `NAME` or a 1-based number `N`.
    pub fn parse(s: &str) -> Self {
        match s.trim().parse::<usize>() {
            Ok(n) => Column::Number(n),
            Err(_) => Column::Name(s.trim().to_string()),
        }
    }
}

/// The times of a record's samples, where a time column gave them.
#[derive(Debug, Clone, PartialEq)]
pub struct Times {
    /// The sampling interval: the median step between samples, s.
    pub step_s: f64,
    /// Steps longer than 1.5 sampling intervals: `(line, time_s, length_s)`
    /// of the sample after each, times from the first sample.
    pub gaps: Vec<(usize, f64, f64)>,
    /// First to last sample, s.
    pub span_s: f64,
}

impl Times {
    /// The time the gaps miss, s (each gap less one sampling interval).
    pub fn missing_s(&self) -> f64 {
        self.gaps.iter().map(|g| g.2 - self.step_s).sum()
    }
}

/// A static record: the values relative to the first one (exactly), and
/// that first value.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// `x_i − x_0`, in the file's units.
    pub deltas: Vec<f64>,
    /// `x_0`, in the file's units (rounded to `f64`).
    pub first: f64,
    /// The samples' times, if a time column was named.
    pub times: Option<Times>,
}

impl Record {
    /// The values themselves, `x_0 + (x_i − x_0)` (rounded).
    pub fn values(&self) -> Vec<f64> {
        self.deltas.iter().map(|d| self.first + d).collect()
    }
}

/// How to read a static record.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StaticOptions {
    /// The column of the values (default: the only one).
    pub column: Option<Column>,
    /// The column of the times, s (default: none).
    pub time_column: Option<Column>,
    /// Most values.
    pub max: usize,
}

/// The fields of a line: comma-separated if it has a comma, else
/// separated by white space.
fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// The lines of a stream, numbered from 1, each without its comment, trimmed,
/// blank ones skipped; a byte-order mark at the start dropped; a line
/// longer than [`MAX_LINE`] or not UTF-8 refused with its number; `stop`
/// polled every 65 536 lines.
struct Lines<R> {
    reader: R,
    buf: Vec<u8>,
    line: usize,
    origin: String,
    stop: fn() -> bool,
}

impl<R: BufRead> Lines<R> {
    fn next_line(&mut self) -> Result<Option<(usize, String)>, RecordError> {
        loop {
            self.buf.clear();
            let n = (&mut self.reader)
                .take(MAX_LINE as u64 + 1)
                .read_until(b'\n', &mut self.buf)
                .map_err(|e| RecordError::Read {
                    path: self.origin.clone(),
                    reason: e.to_string(),
                })?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            if self.line.is_multiple_of(65_536) && (self.stop)() {
                return Err(RecordError::Interrupted);
            }
            if self.buf.len() > MAX_LINE && self.buf.last() != Some(&b'\n') {
                return Err(RecordError::Line {
                    path: self.origin.clone(),
                    line: self.line,
                    what: format!("longer than {MAX_LINE} bytes: not a record's line"),
                });
            }
            let mut text = std::str::from_utf8(&self.buf).map_err(|_| RecordError::Line {
                path: self.origin.clone(),
                line: self.line,
                what: "not UTF-8 text".into(),
            })?;
            if self.line == 1 {
                text = text.strip_prefix('\u{feff}').unwrap_or(text);
            }
            let text = text.split('#').next().unwrap_or("").trim();
            if !text.is_empty() {
                return Ok(Some((self.line, text.to_string())));
            }
        }
    }
}

/// Opens `path` for reading as a stream: a regular file only
/// ([`crate::io::input::open_regular`], so a FIFO cannot block), gunzipped if it starts with
/// gzip's magic bytes.
pub fn open(path: &Path) -> Result<Box<dyn BufRead>, RecordError> {
    let origin = crate::io::input::shown_path(path);
    let err = |reason: String| RecordError::Read {
        path: origin.clone(),
        reason,
    };
    let file = crate::io::input::open_regular(path).map_err(|e| RecordError::Read {
        path: e.path,
        reason: e.reason,
    })?;
    let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
    let head = reader.fill_buf().map_err(|e| err(e.to_string()))?;
    if head.starts_with(&[0x1f, 0x8b]) {
        Ok(Box::new(std::io::BufReader::with_capacity(
            1 << 16,
            flate2::bufread::MultiGzDecoder::new(reader),
        )))
    } else {
        Ok(Box::new(reader))
    }
}

fn never() -> bool {
    false
}

/// Reads a static record (see [`parse_static`]) from a file, stopping at
/// `stop`.
pub fn read_static(
    path: &Path,
    opts: &StaticOptions,
    stop: fn() -> bool,
) -> Result<Record, RecordError> {
    parse_static_from(open(path)?, &path.display().to_string(), opts, stop)
}

/// Reads a static record from `text` (see [`parse_static_from`]).
pub fn parse_static(text: &str, origin: &str, opts: &StaticOptions) -> Result<Record, RecordError> {
    parse_static_from(std::io::Cursor::new(text.as_bytes()), origin, opts, never)
}

/// Reads a static record: one value a line, or the `opts.column` of a
/// table (comma- or white-space-separated) whose first line may name the
/// columns. That line is a header if one of its fields is not a number
/// at all; a line of numbers is data (and then `--column NAME` is refused:
/// no header names the columns). Blank lines and `#` comments are skipped;
/// `origin` names the file in messages.
pub fn parse_static_from(
    reader: impl BufRead,
    origin: &str,
    opts: &StaticOptions,
    stop: fn() -> bool,
) -> Result<Record, RecordError> {
    let mut lines = Lines {
        reader,
        buf: Vec::new(),
        line: 0,
        origin: origin.to_string(),
        stop,
    };
    let line_err = |line: usize, what: String| RecordError::Line {
        path: origin.to_string(),
        line,
        what,
    };
    let index_of = |c: &Column, header: Option<&[String]>, line: usize| match (c, header) {
        (Column::Number(0), _) => Err(line_err(
            line,
            "column 0: columns are numbered from 1".into(),
        )),
        (Column::Number(n), _) => Ok(n - 1),
        (Column::Name(name), Some(h)) => h.iter().position(|f| f == name).ok_or_else(|| {
            line_err(
                line,
                format!("column {name:?} is not in the header ({})", h.join(", ")),
            )
        }),
        (Column::Name(name), None) => Err(line_err(
            line,
            format!(
                "column {name:?} needs a header line naming the columns; the first line holds numbers"
            ),
        )),
    };
    let mut value_at: Option<usize> = None;
    let mut time_at: Option<usize> = None;
    let mut first: Option<Decimal> = None;
    let mut t_first: Option<Decimal> = None;
    let mut t_prev: Option<(Decimal, f64)> = None;
    let mut steps: Vec<(usize, f64, f64)> = Vec::new();
    let mut deltas = Vec::new();
    let mut seen = false;
    while let Some((line, text)) = lines.next_line()? {
        let fields = split_fields(&text);
        if !seen {
            seen = true;
            let parsed: Vec<_> = fields.iter().map(|f| Decimal::parse(f)).collect();
            if let Some(Err(NotNumber::Refused(why))) = parsed
                .iter()
                .find(|p| matches!(p, Err(NotNumber::Refused(_))))
            {
                return Err(line_err(line, why.clone()));
            }
            if parsed.iter().any(|p| p.is_err()) {
                // A header: names for the columns.
                let header: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
                value_at = Some(match &opts.column {
                    Some(c) => index_of(c, Some(&header), line)?,
                    None if header.len() == 1 => 0,
                    None => {
                        return Err(line_err(
                            line,
                            format!(
                                "{} columns ({}): say which holds the values with --column NAME|N",
                                header.len(),
                                header.join(", ")
                            ),
                        ));
                    }
                });
                time_at = opts
                    .time_column
                    .as_ref()
                    .map(|c| index_of(c, Some(&header), line))
                    .transpose()?;
                continue;
            }
            value_at = opts
                .column
                .as_ref()
                .map(|c| index_of(c, None, line))
                .transpose()?;
            time_at = opts
                .time_column
                .as_ref()
                .map(|c| index_of(c, None, line))
                .transpose()?;
        }
        let k = match value_at {
            Some(k) => k,
            None if fields.len() == 1 => 0,
            None => {
                return Err(line_err(
                    line,
                    format!(
                        "{} values on the line: say which is the record with --column NAME|N",
                        fields.len()
                    ),
                ));
            }
        };
        let num = |i: usize| -> Result<Decimal, RecordError> {
            let f = fields.get(i).ok_or_else(|| {
                line_err(
                    line,
                    format!("no column {} (the line has {})", i + 1, fields.len()),
                )
            })?;
            Decimal::parse(f).map_err(|e| {
                line_err(
                    line,
                    match e {
                        NotNumber::Text => format!("{f:?} is not a number"),
                        NotNumber::Refused(why) => why,
                    },
                )
            })
        };
        let d = num(k)?;
        let d0 = *first.get_or_insert(d);
        let delta = d.minus(d0);
        if !delta.is_finite() {
            return Err(line_err(line, format!("{:?} is out of range", fields[k])));
        }
        if let Some(ti) = time_at {
            let t = num(ti)?;
            let t0 = *t_first.get_or_insert(t);
            let ts = t.minus(t0);
            if let Some((_, prev)) = t_prev {
                let step = ts - prev;
                if step.is_nan() || step <= 0.0 {
                    return Err(line_err(
                        line,
                        format!(
                            "time {} s does not follow {} s: times must increase",
                            ts, prev
                        ),
                    ));
                }
                steps.push((line, ts, step));
            }
            t_prev = Some((t, ts));
        }
        if deltas.len() == opts.max {
            return Err(RecordError::Record {
                path: origin.into(),
                what: format!(
                    "more than {} values (the most one record may have)",
                    opts.max
                ),
            });
        }
        deltas.push(delta);
    }
    let first = first.ok_or_else(|| RecordError::Record {
        path: origin.into(),
        what: "no values".into(),
    })?;
    let times = time_at.map(|_| {
        let mut s: Vec<f64> = steps.iter().map(|s| s.2).collect();
        s.sort_by(f64::total_cmp);
        let step_s = s.get(s.len() / 2).copied().unwrap_or(f64::NAN);
        Times {
            step_s,
            gaps: steps
                .iter()
                .filter(|s| s.2 > 1.5 * step_s)
                .map(|&(line, t, len)| (line, t, len))
                .collect(),
            span_s: t_prev.map_or(0.0, |p| p.1),
        }
    });
    Ok(Record {
        deltas,
        first: first.to_f64(),
        times,
    })
}

/// One sample of a recorded scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanSample {
    /// Time, s.
    pub time_s: f64,
    /// Table angle from the first horizontal position, degrees.
    pub az_offset_deg: f64,
    /// Elevation, degrees.
    pub elev_deg: f64,
    /// The position it belongs to (the `position` column), if given.
    pub position: Option<i64>,
    /// The sensor's rate, in the record's units.
    pub rate: f64,
}

/// The columns of a recorded scan: `time_s`, `az_offset_deg`, `elev_deg`
/// and a rate (`rate_deg_h`, `rate_deg_s` or `rate_rad_s`), in any order,
/// and optionally `position`.
pub const SCAN_COLUMNS: [&str; 4] = ["time_s", "az_offset_deg", "elev_deg", "rate_deg_h"];
/// The names a scan's rate column may have.
pub const RATE_COLUMNS: [&str; 3] = ["rate_deg_h", "rate_deg_s", "rate_rad_s"];

/// A recorded scan: its samples and the name of its rate column.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// The samples, in the file's order.
    pub samples: Vec<ScanSample>,
    /// The rate column's name (its unit).
    pub rate_column: String,
    /// Whether a `position` column grouped the samples.
    pub has_position: bool,
}

impl Scan {
    /// The samples as `estimate` takes them, the rate times
    /// `rad_s_per_unit` (the rate column's unit in rad/s).
    pub fn estimate_samples(&self, rad_s_per_unit: f64) -> Vec<crate::studies::estimate::Sample> {
        self.samples
            .iter()
            .map(|r| crate::studies::estimate::Sample {
                time_s: r.time_s,
                az_deg: r.az_offset_deg,
                elev_deg: r.elev_deg,
                position: r.position,
                rate: r.rate * rad_s_per_unit,
            })
            .collect()
    }
}

/// Reads a recorded scan from a file (see [`parse_scan_from`]).
pub fn read_scan(path: &Path, max: usize, stop: fn() -> bool) -> Result<Scan, RecordError> {
    parse_scan_from(open(path)?, &path.display().to_string(), max, stop)
}

/// Reads a recorded scan from `text` (see [`parse_scan_from`]).
pub fn parse_scan(text: &str, origin: &str, max: usize) -> Result<Scan, RecordError> {
    parse_scan_from(std::io::Cursor::new(text.as_bytes()), origin, max, never)
}

/// Reads a recorded scan: CSV with a header naming [`SCAN_COLUMNS`] (the
/// rate column any of [`RATE_COLUMNS`]) in any order, and optionally
/// `position` (an integer per sample: which dwell it belongs to), one row
/// per sample; `#` comments and blank lines skipped.
pub fn parse_scan_from(
    reader: impl BufRead,
    origin: &str,
    max: usize,
    stop: fn() -> bool,
) -> Result<Scan, RecordError> {
    let mut lines = Lines {
        reader,
        buf: Vec::new(),
        line: 0,
        origin: origin.to_string(),
        stop,
    };
    let line_err = |line: usize, what: String| RecordError::Line {
        path: origin.to_string(),
        line,
        what,
    };
    let Some((hline, htext)) = lines.next_line()? else {
        return Err(RecordError::Record {
            path: origin.into(),
            what: format!(
                "no header ({}, optionally position)",
                SCAN_COLUMNS.join(",")
            ),
        });
    };
    let header: Vec<&str> = htext.split(',').map(str::trim).collect();
    let find = |name: &str| header.iter().position(|h| *h == name);
    let rate = RATE_COLUMNS.iter().find_map(|r| find(r).map(|i| (i, *r)));
    let (Some(t), Some(az), Some(el), Some((ri, rname))) = (
        find("time_s"),
        find("az_offset_deg"),
        find("elev_deg"),
        rate,
    ) else {
        return Err(line_err(
            hline,
            format!(
                "the header must name {} (or rate_deg_s / rate_rad_s), and may name position; it is {htext:?}",
                SCAN_COLUMNS.join(",")
            ),
        ));
    };
    let pos = find("position");
    let mut samples = Vec::new();
    while let Some((line, text)) = lines.next_line()? {
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != header.len() {
            return Err(line_err(
                line,
                format!("{} fields, the header has {}", fields.len(), header.len()),
            ));
        }
        let num = |i: usize| -> Result<f64, RecordError> {
            Decimal::parse(fields[i]).map(Decimal::to_f64).map_err(|e| {
                line_err(
                    line,
                    match e {
                        NotNumber::Text => format!("{:?} is not a number", fields[i]),
                        NotNumber::Refused(why) => why,
                    },
                )
            })
        };
        let position = match pos {
            Some(p) => Some(fields[p].parse::<i64>().map_err(|_| {
                line_err(line, format!("position {:?} is not an integer", fields[p]))
            })?),
            None => None,
        };
        if samples.len() == max {
            return Err(RecordError::Record {
                path: origin.into(),
                what: format!("more than {max} samples (the most one record may have)"),
            });
        }
        samples.push(ScanSample {
            time_s: num(t)?,
            az_offset_deg: num(az)?,
            elev_deg: num(el)?,
            position,
            rate: num(ri)?,
        });
    }
    if samples.is_empty() {
        return Err(RecordError::Record {
            path: origin.into(),
            what: "no samples".into(),
        });
    }
    Ok(Scan {
        samples,
        rate_column: rname.to_string(),
        has_position: pos.is_some(),
    })
}

/// Writes a static record in the form [`parse_static`] reads: `#`
/// comment lines, then one value a line, shortest round-trip decimals.
pub fn write_static(comments: &[String], values: &[f64]) -> Vec<u8> {
    let mut s = String::with_capacity(values.len() * 24);
    for c in comments {
        s.push_str("# ");
        s.push_str(&crate::io::input::one_line(c));
        s.push('\n');
    }
    for v in values {
        s.push_str(&format!("{v:e}\n"));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(column: Option<&str>) -> StaticOptions {
        StaticOptions {
            column: column.map(Column::parse),
            time_column: None,
            max: 10,
        }
    }

    #[test]
    fn decimals_subtract_exactly() {
        let a = Decimal::parse("10000000.000000000123").unwrap();
        let b = Decimal::parse("1e7").unwrap();
        assert_eq!(a.minus(b), 1.23e-10);
        assert_eq!(Decimal::parse("-.5").unwrap().to_f64(), -0.5);
        assert_eq!(Decimal::parse("+3E-2").unwrap().to_f64(), 0.03);
        for bad in ["", ".", "1e", "1.2.3", "--1", "0x10", "abc"] {
            assert_eq!(Decimal::parse(bad), Err(NotNumber::Text), "{bad}");
        }
        for refused in ["nan", "NaN", "inf", "-Infinity", "1e400", "1e-400"] {
            assert!(
                matches!(Decimal::parse(refused), Err(NotNumber::Refused(_))),
                "{refused}"
            );
        }
    }

    /// Trailing zeros are not significant; 39 significant digits are refused.
    #[test]
    fn digits_are_read_exactly_or_refused() {
        let wide = "100000000000000000000.1234567890000000000";
        let base = Decimal::parse("100000000000000000000").unwrap();
        assert_eq!(Decimal::parse(wide).unwrap().minus(base), 0.123456789);
        assert_eq!(
            Decimal::parse("12300000000000000000000000000000000000000000000").unwrap(),
            Decimal {
                mantissa: 123,
                exponent: 44
            }
        );
        let e = Decimal::parse("1.00000000000000000000000000000000000001").unwrap_err();
        assert!(
            matches!(e, NotNumber::Refused(ref w) if w.contains("39 significant digits")),
            "{e:?}"
        );
    }

    #[test]
    fn records_read_values_columns_and_comments() {
        let r = parse_static("# a record\n1.5\n\n2.5 # two\n", "r", &opts(None)).unwrap();
        assert_eq!((r.first, r.deltas.clone()), (1.5, vec![0.0, 1.0]));
        let csv = "t,rate\n0,10\n1,12\n";
        let by_name = parse_static(csv, "r", &opts(Some("rate"))).unwrap();
        let by_number = parse_static(csv, "r", &opts(Some("2"))).unwrap();
        assert_eq!(by_name, by_number);
        assert_eq!(by_name.values(), vec![10.0, 12.0]);
        let e = parse_static(csv, "r", &opts(None)).unwrap_err().to_string();
        assert!(e.starts_with("r:1: 2 columns (t, rate)"), "{e}");
        let e = parse_static("1\nx\n", "r", &opts(None))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r:2: \"x\" is not a number"), "{e}");
        let e = parse_static(
            "1\n2\n3\n",
            "r",
            &StaticOptions {
                max: 2,
                ..opts(None)
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("more than 2 values"), "{e}");
        assert!(parse_static("# nothing\n", "r", &opts(None)).is_err());
    }

    /// A byte-order mark is skipped; a first line of `nan`, `inf` or
    /// `1e400` is refused with its line, not taken for a header; a first
    /// line of numbers is data, and a column named is then refused.
    #[test]
    fn the_first_line_is_a_header_only_if_it_names_columns() {
        let r = parse_static("\u{feff}1.5\n2.5\n", "r", &opts(None)).unwrap();
        assert_eq!(r.deltas, vec![0.0, 1.0]);
        for first in ["nan", "inf", "1e400"] {
            let e = parse_static(&format!("{first}\n1\n2\n"), "r", &opts(None))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("r:1: "), "{first}: {e}");
        }
        let numeric = "1,2,3\n4,5,6\n";
        let r = parse_static(numeric, "r", &opts(Some("2"))).unwrap();
        assert_eq!(r.values(), vec![2.0, 5.0]);
        let e = parse_static(numeric, "r", &opts(Some("b")))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r:1: column \"b\" needs a header"), "{e}");
    }

    #[test]
    fn a_time_column_gives_the_step_and_the_gaps() {
        let text = "time,rate\n0,1\n0.1,2\n0.2,3\n0.5,4\n0.6,5\n";
        let o = StaticOptions {
            column: Some(Column::parse("rate")),
            time_column: Some(Column::parse("time")),
            max: 100,
        };
        let t = parse_static(text, "r", &o).unwrap().times.unwrap();
        assert!((t.step_s - 0.1).abs() < 1e-12, "{t:?}");
        assert_eq!(t.gaps.len(), 1);
        assert_eq!(t.gaps[0].0, 5);
        assert!((t.missing_s() - 0.2).abs() < 1e-12);
        let e = parse_static("time,rate\n0,1\n0,2\n", "r", &o)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r:3: time 0 s does not follow 0 s"), "{e}");
    }

    #[test]
    fn written_records_read_back_to_the_bit() {
        let v = [1.0e7 + 0.1, -3.0e-300, 0.1 + 0.2, 123456.789];
        let text = String::from_utf8(write_static(&["x\ny".into()], &v)).unwrap();
        assert!(text.starts_with("# x\\ny\n"), "{text}");
        let r = parse_static(&text, "r", &opts(None)).unwrap();
        assert_eq!(r.first, v[0]);
        assert_eq!(r.deltas[1], -v[0]);
        for (x, y) in r.values().iter().zip(v) {
            assert!(
                (x - y).abs() <= 2.0 * f64::EPSILON * (v[0].abs() + y.abs()),
                "{x} {y}"
            );
        }
    }

    #[test]
    fn gzip_is_read_transparently() {
        use std::io::Write;
        let dir = std::env::temp_dir().join(format!("gyrolat-gz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.txt.gz");
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(b"1\n2\n4\n").unwrap();
        std::fs::write(&p, enc.finish().unwrap()).unwrap();
        let r = read_static(&p, &opts(None), never).unwrap();
        assert_eq!(r.deltas, vec![0.0, 1.0, 3.0]);
        let e = read_static(&dir, &opts(None), never)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn scans_take_their_columns_by_name() {
        let s = parse_scan(
            "elev_deg,time_s,rate_rad_s,az_offset_deg,position\n0,0,1e-5,0,1\n0,1,2e-5,0,1\n",
            "s",
            10,
        )
        .unwrap();
        assert_eq!(s.rate_column, "rate_rad_s");
        assert!(s.has_position);
        assert_eq!(
            (
                s.samples[1].time_s,
                s.samples[1].rate,
                s.samples[1].position
            ),
            (1.0, 2e-5, Some(1))
        );
        let e = parse_scan("time_s,rate_deg_h\n0,1\n", "s", 10)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s:1: the header must name"), "{e}");
    }
}
