//! The integration tests, as one test binary: each file of `tests/` is a
//! module of it (`cargo test --profile ci --test suite cli::` runs one
//! file's), so the library and the test helpers are compiled and linked
//! once instead of once per file (`autotests = false` in Cargo.toml).

mod common;

mod adversarial;
mod allan_fit;
mod analytic;
mod architecture;
mod cli;
mod design;
mod engine;
mod errors;
mod estimators;
mod fig2;
mod harness;
mod kernel;
mod normal;
mod plots;
mod readme;
mod real_data;
mod reliability;
mod robustness;
mod schemes;
mod sweep;
mod vocabulary;
