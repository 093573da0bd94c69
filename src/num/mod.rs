//! Numerics below the model: dual-number helpers, streaming statistics and
//! one-dimensional optimisation. Nothing here knows about gyrocompasses.

pub mod allan;
pub mod dual;
pub mod gauss_markov;
pub mod show;
pub mod solve;
pub mod stats;
pub mod table;
