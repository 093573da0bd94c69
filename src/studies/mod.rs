//! The studies users run, built from a validated specification: Fig. 2,
//! trade-study sweeps and their shards, one location (`point`), the dwell
//! trade-off and the sample-level mode.

pub mod dwell;
pub mod fig2;
pub mod point;
pub mod samples;
pub mod spec;
pub mod sweep;
