//! Study files built key by key, so that a test states only the keys it
//! is about:
//!
//! ```ignore
//! let cfg = Study::new()
//!     .set("trials", 200)
//!     .set("grid.lat_deg", vec![30, 50])
//!     .set("sensor.noise_deg_h", 0.02)
//!     .set("scan.kind", "ring")
//!     .write(dir, "ring.toml");
//! ```
//!
//! The text is TOML written by the `toml` crate, so that a value is quoted
//! and formatted as the format wants whatever the test gives.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

/// A study file under construction.
#[derive(Debug, Clone, Default)]
pub struct Study(Table);

impl Study {
    /// The empty study (every key at gyrolat's default).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets `key` (a top-level key such as `trials`, or `table.key` such as
    /// `sensor.noise_deg_h`) to `value`.
    pub fn set(mut self, key: &str, value: impl Into<Value>) -> Self {
        let mut t = &mut self.0;
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().unwrap();
        for p in parts {
            t = t
                .entry(p)
                .or_insert_with(|| Value::Table(Table::new()))
                .as_table_mut()
                .unwrap_or_else(|| panic!("{p} in {key} is not a table"));
        }
        t.insert(last.to_string(), value.into());
        self
    }

    /// Appends a `[[sensors]]` table (another sensor on the gimbal) of `keys`.
    pub fn other_sensor(mut self, keys: &[(&str, f64)]) -> Self {
        let table: Table = keys
            .iter()
            .map(|(k, v)| (k.to_string(), Value::from(*v)))
            .collect();
        match self
            .0
            .entry("sensors")
            .or_insert_with(|| Value::Array(Vec::new()))
        {
            Value::Array(a) => a.push(Value::Table(table)),
            _ => panic!("sensors is not an array of tables"),
        }
        self
    }

    /// The study as TOML.
    pub fn text(&self) -> String {
        toml::to_string(&self.0).unwrap()
    }

    /// Writes the study to `dir/name`; its path.
    pub fn write(&self, dir: &Path, name: &str) -> PathBuf {
        super::cli::write(dir, name, &self.text())
    }
}
