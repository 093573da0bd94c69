//! The studies users run, built from a validated [`spec::Study`]: Fig. 2,
//! trade-study sweeps and their shards, one location (`point`), the dwell
//! trade-off, the sample-level mode, and the main job that reproduces
//! everything in `results/`.

pub mod allan;
pub mod cost;
pub mod dwell;
pub mod estimate;
pub mod fig2;
pub mod findings;
pub mod point;
pub mod reproduce;
pub mod samples;
pub mod schemes;
pub mod spec;
pub mod sweep;

use thiserror::Error;

use crate::engine::RunError;
use spec::Invalid;

/// Why a study gave no result.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum StudyError {
    /// Input the model or the study rejects (exit status 2).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The run was stopped.
    #[error(transparent)]
    Run(#[from] RunError),
}
