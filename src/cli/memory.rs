//! How much memory this process may still use ([`crate::io::memory`]).

pub use crate::io::memory::{available, show_bytes};
