//! Test helpers shared by the integration tests.
#![allow(dead_code)]

pub mod cli;
pub mod closed_forms;
pub mod fixtures;
pub mod records;
pub mod second_order;
pub mod study;

/// The configuration of every property test: `cases` cases drawn from one
/// fixed seed, so that every run (CI's included) tries the same inputs and a
/// red run can be repeated. The cases in the `*.proptest-regressions` files
/// run first, as before; to explore beyond the fixed cases, change the seed
/// locally and keep what it finds as a regression.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6779_726f_6c61_7431),
        ..proptest::test_runner::Config::default()
    }
}

/// Every estimator the paper's scan serves: all but `carousel_az`, which
/// reads carousels only (tests/schemes.rs has its tests).
pub fn on_paper_scan() -> impl Iterator<Item = gyrolat::estimators::EstimatorId> {
    use gyrolat::estimators::EstimatorId;
    EstimatorId::ALL
        .into_iter()
        .filter(|&id| id != EstimatorId::CarouselAz)
}
