//! # gyrolat
//!
//! Monte Carlo error analysis of scanning one-component analytical
//! gyrocompasses: one angular-rate sensor turned through several
//! orientations finds the true azimuth of its initial axis and the latitude
//! of its location.
//!
//! The layers, each a folder, each depending only on those before it
//! (`ARCHITECTURE.md` has the whole picture):
//!
//! 1. [`num`] and [`random`]: dual numbers, statistics, random streams;
//! 2. [`model`]: the Earth, sensor, scan, instrument and how readings are drawn;
//! 3. [`estimators`]: readings to azimuth and latitude, the paper's equations;
//! 4. [`propagation`]: first-order theory and the published formulas;
//! 5. [`engine`]: cells of trials run in parallel, bit-reproducibly;
//! 6. [`studies`]: Fig. 2, sweeps, point, dwell and sample-level studies;
//! 7. [`io`]: study files, exporters, manifests and atomic writes;
//! 8. [`error`]: the one error type over every area's, and its kind;
//! 9. `cli`: the command line (the `cli` feature, on by default).
#![warn(missing_docs)]
#![deny(clippy::undocumented_unsafe_blocks)]

pub mod num;
pub mod random;

pub mod model;

pub mod estimators;

pub mod propagation;

pub mod engine;

pub mod studies;

pub mod io;

pub mod error;
pub use error::{Error, ErrorKind};

#[cfg(feature = "cli")]
pub mod cli;
