//! Numerics below the model: dual-number helpers, streaming statistics and
//! one-dimensional optimisation. Nothing here knows about gyrocompasses.

pub mod allan;
pub mod dual;
pub mod show;
pub mod stats;
