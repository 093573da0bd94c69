//! Test helpers shared by the integration tests.
#![allow(dead_code)]

pub mod closed_forms;
pub mod fixtures;
pub mod second_order;
