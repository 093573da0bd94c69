//! Users' own records: a sensor's static output (one value a line, as
//! allantools and Stable32 read it, or a column of a CSV file with a
//! header), and a recorded multi-position scan (CSV with a header).
//!
//! Numbers are read as decimals and differenced from the first value
//! exactly, before they become `f64`: a record whose mean is many orders
//! above its fluctuations (a 10 MHz frequency given in Hz) keeps every
//! digit it was written with, and its Allan deviation equals that of the
//! same record written as fractional frequency.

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
}

/// A decimal number `m·10^e`, exact for up to 38 significant digits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Decimal {
    mantissa: i128,
    exponent: i32,
}

impl Decimal {
    /// Parses a plain or scientific decimal (`-12.5`, `1.0000000001e7`,
    /// `.5`, `+3E-2`); `None` for anything else (including `nan`, `inf`
    /// and numbers with more than 38 significant digits).
    fn parse(s: &str) -> Option<Self> {
        let s = s.trim();
        let (num, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (neg, digits) = match num.as_bytes().first()? {
            b'-' => (true, &num[1..]),
            b'+' => (false, &num[1..]),
            _ => (false, num),
        };
        let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        let mut mantissa: i128 = 0;
        let mut significant = 0;
        for c in int.bytes().chain(frac.bytes()) {
            if !c.is_ascii_digit() {
                return None;
            }
            if mantissa != 0 || c != b'0' {
                significant += 1;
            }
            if significant > 38 {
                return None;
            }
            mantissa = mantissa * 10 + i128::from(c - b'0');
        }
        let exponent = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        Some(Self {
            mantissa: if neg { -mantissa } else { mantissa },
            exponent,
        })
    }

    /// `self − other` as `f64`: computed exactly and rounded once when
    /// both fit 38 digits on a common exponent (values of similar size, the
    /// case that needs it), else by `f64` subtraction.
    fn minus(self, other: Self) -> f64 {
        let e = self.exponent.min(other.exponent);
        let scale = |d: Self| -> Option<i128> {
            let shift = u32::try_from(d.exponent - e).ok()?;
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

/// A field as a number: its exact decimal where it has one of at most 38
/// digits, and its `f64`; `None` unless it is a finite number.
fn number(field: &str) -> Option<(Option<Decimal>, f64)> {
    match Decimal::parse(field) {
        Some(d) => Some((Some(d), d.to_f64())).filter(|(_, x)| x.is_finite()),
        None => field
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(|x| (None, x)),
    }
}

/// `m·10^e` correctly rounded, through Rust's decimal parser.
fn to_f64(m: i128, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// Which column of a CSV file holds the values.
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

/// A static record: the values relative to the first one (exactly), and
/// that first value.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// `x_i − x_0`, in the file's units.
    pub deltas: Vec<f64>,
    /// `x_0`, in the file's units (rounded to `f64`).
    pub first: f64,
}

impl Record {
    /// The values themselves, `x_0 + (x_i − x_0)` (rounded).
    pub fn values(&self) -> Vec<f64> {
        self.deltas.iter().map(|d| self.first + d).collect()
    }
}

fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Reads a static record from `text`: one value a line, or the `column`
/// of a CSV file (comma- or whitespace-separated; a first non-numeric line
/// is its header). Blank lines and `#` comments are skipped. `origin`
/// names the file in messages; `max` bounds the number of values.
pub fn parse_static(
    text: &str,
    origin: &str,
    column: Option<&Column>,
    max: usize,
) -> Result<Record, RecordError> {
    let line_err = |line: usize, what: String| RecordError::Line {
        path: origin.to_string(),
        line,
        what,
    };
    let mut index: Option<usize> = match column {
        Some(Column::Number(0)) => {
            return Err(RecordError::Record {
                path: origin.into(),
                what: "column 0: columns are numbered from 1".into(),
            });
        }
        Some(Column::Number(n)) => Some(n - 1),
        _ => None,
    };
    let mut first: Option<(Option<Decimal>, f64)> = None;
    let mut deltas = Vec::new();
    let mut seen_data = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields = split_fields(line);
        if !seen_data && fields.iter().any(|f| number(f).is_none()) {
            // A header line: the only non-numeric line allowed, before the data.
            if let Some(Column::Name(name)) = column {
                index = Some(fields.iter().position(|f| f == name).ok_or_else(|| {
                    line_err(
                        i + 1,
                        format!(
                            "column {name:?} is not in the header ({})",
                            fields.join(", ")
                        ),
                    )
                })?);
            }
            seen_data = true;
            continue;
        }
        seen_data = true;
        let k = match (index, column) {
            (Some(k), _) => k,
            (None, Some(Column::Name(name))) => {
                return Err(line_err(
                    i + 1,
                    format!("column {name:?} needs a header line naming the columns"),
                ));
            }
            (None, _) if fields.len() == 1 => 0,
            (None, _) => {
                return Err(line_err(
                    i + 1,
                    format!(
                        "{} values on the line: say which is the rate with --column NAME|N",
                        fields.len()
                    ),
                ));
            }
        };
        let field = fields.get(k).ok_or_else(|| {
            line_err(
                i + 1,
                format!("no column {} (the line has {})", k + 1, fields.len()),
            )
        })?;
        let (d, x) = number(field)
            .ok_or_else(|| line_err(i + 1, format!("{field:?} is not a finite number")))?;
        let (x0_dec, x0) = *first.get_or_insert((d, x));
        let delta = match (d, x0_dec) {
            (Some(d), Some(d0)) => d.minus(d0),
            _ => x - x0,
        };
        if !delta.is_finite() {
            return Err(line_err(i + 1, format!("{field:?} is out of range")));
        }
        if deltas.len() == max {
            return Err(RecordError::Record {
                path: origin.into(),
                what: format!("more than {max} values (the most one record may have)"),
            });
        }
        deltas.push(delta);
    }
    let first = first.ok_or_else(|| RecordError::Record {
        path: origin.into(),
        what: "no values".into(),
    })?;
    Ok(Record {
        deltas,
        first: first.1,
    })
}

/// Reads a static record from a file (see [`parse_static`]).
pub fn read_static(
    path: &std::path::Path,
    column: Option<&Column>,
    max: usize,
) -> Result<Record, RecordError> {
    let origin = crate::io::input::shown_path(path);
    let text = crate::io::input::read_text(path, u64::MAX).map_err(|e| RecordError::Read {
        path: e.path,
        reason: e.reason,
    })?;
    parse_static(&text, &origin, column, max)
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
    /// The sensor's rate, in the record's units.
    pub rate: f64,
}

/// The columns of a recorded scan, in order.
pub const SCAN_COLUMNS: [&str; 4] = ["time_s", "az_offset_deg", "elev_deg", "rate_deg_h"];

/// Reads a recorded scan: CSV with the header [`SCAN_COLUMNS`] (the rate
/// column may be named `rate_deg_s` or `rate_rad_s` instead), one row per
/// sample; `#` comments and blank lines skipped.
pub fn parse_scan(
    text: &str,
    origin: &str,
    max: usize,
) -> Result<(Vec<ScanSample>, String), RecordError> {
    let line_err = |line: usize, what: String| RecordError::Line {
        path: origin.to_string(),
        line,
        what,
    };
    let mut rows = Vec::new();
    let mut header: Option<Vec<String>> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(h) = &header else {
            let ok = fields.len() == 4
                && fields[..3] == SCAN_COLUMNS[..3]
                && ["rate_deg_h", "rate_deg_s", "rate_rad_s"].contains(&fields[3]);
            if !ok {
                return Err(line_err(
                    i + 1,
                    format!(
                        "the header must be {} (or rate_deg_s / rate_rad_s), not {line:?}",
                        SCAN_COLUMNS.join(",")
                    ),
                ));
            }
            header = Some(fields.iter().map(|s| s.to_string()).collect());
            continue;
        };
        if fields.len() != h.len() {
            return Err(line_err(
                i + 1,
                format!("{} fields, the header has {}", fields.len(), h.len()),
            ));
        }
        let mut v = [0.0; 4];
        for (slot, f) in v.iter_mut().zip(&fields) {
            *slot = f
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| line_err(i + 1, format!("{f:?} is not a finite number")))?;
        }
        if rows.len() == max {
            return Err(RecordError::Record {
                path: origin.into(),
                what: format!("more than {max} samples (the most one record may have)"),
            });
        }
        rows.push(ScanSample {
            time_s: v[0],
            az_offset_deg: v[1],
            elev_deg: v[2],
            rate: v[3],
        });
    }
    let h = header.ok_or_else(|| RecordError::Record {
        path: origin.into(),
        what: format!("no header ({})", SCAN_COLUMNS.join(",")),
    })?;
    if rows.is_empty() {
        return Err(RecordError::Record {
            path: origin.into(),
            what: "no samples".into(),
        });
    }
    Ok((rows, h[3].clone()))
}

/// Writes a static record in the form [`parse_static`] reads: `#`
/// comment lines, then one value a line, shortest round-trip decimals.
pub fn write_static(comments: &[String], values: &[f64]) -> Vec<u8> {
    let mut s = String::with_capacity(values.len() * 24);
    for c in comments {
        s.push_str("# ");
        s.push_str(c);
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

    #[test]
    fn decimals_subtract_exactly() {
        let a = Decimal::parse("10000000.000000000123").unwrap();
        let b = Decimal::parse("1e7").unwrap();
        assert_eq!(a.minus(b), 1.23e-10);
        assert_eq!(Decimal::parse("-.5").unwrap().to_f64(), -0.5);
        assert_eq!(Decimal::parse("+3E-2").unwrap().to_f64(), 0.03);
        for bad in ["", ".", "nan", "inf", "1e", "1.2.3", "--1", "0x10"] {
            assert!(Decimal::parse(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn records_read_values_columns_and_comments() {
        let r = parse_static("# a record\n1.5\n\n2.5 # two\n", "r", None, 10).unwrap();
        assert_eq!((r.first, r.deltas.clone()), (1.5, vec![0.0, 1.0]));
        let csv = "t,rate\n0,10\n1,12\n";
        let by_name = parse_static(csv, "r", Some(&Column::parse("rate")), 10).unwrap();
        let by_number = parse_static(csv, "r", Some(&Column::parse("2")), 10).unwrap();
        assert_eq!(by_name, by_number);
        assert_eq!(by_name.values(), vec![10.0, 12.0]);
        let e = parse_static(csv, "r", None, 10).unwrap_err().to_string();
        assert!(e.starts_with("r:2: 2 values on the line"), "{e}");
        let e = parse_static("1\nx\n", "r", None, 10)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r:2: \"x\""), "{e}");
        let e = parse_static("1\n2\n3\n", "r", None, 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than 2 values"), "{e}");
        assert!(parse_static("# nothing\n", "r", None, 2).is_err());
    }

    #[test]
    fn written_records_read_back_to_the_bit() {
        let v = [1.0e7 + 0.1, -3.0e-300, 0.1 + 0.2, 123456.789];
        let text = String::from_utf8(write_static(&["x".into()], &v)).unwrap();
        let r = parse_static(&text, "r", None, 10).unwrap();
        assert_eq!(r.first, v[0]);
        assert_eq!(r.deltas[1], -v[0]);
        // values() adds each exact difference back to the first value:
        // exact up to one rounding at the first value's scale.
        for (x, y) in r.values().iter().zip(v) {
            assert!(
                (x - y).abs() <= 2.0 * f64::EPSILON * (v[0].abs() + y.abs()),
                "{x} {y}"
            );
        }
    }
}
