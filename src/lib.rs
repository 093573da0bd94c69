//! # gyrolat
//!
//! Monte Carlo error analysis of scanning one-component analytical
//! gyrocompasses: one angular-rate sensor turned through several
//! orientations finds the true azimuth of its initial axis and the latitude
//! of its location.
//!
//! The model ([`earth`], [`sensor`], [`scan`], [`instrument`]) produces
//! readings; [`estimators`] turns readings into azimuth and latitude.
#![warn(missing_docs)]

pub mod analytic;
pub mod cli;
pub mod config;
pub mod dwell;
pub mod earth;
pub mod errors;
pub mod estimators;
pub mod fig2;
pub mod instrument;
pub mod mc;
pub mod normal;
pub mod output;
pub mod point;
pub mod rng;
pub mod samples;
pub mod scan;
pub mod sensor;
pub mod stats;
pub mod sweep;
