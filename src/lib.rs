//! Facade of the EZR workspace: re-exports the crates so that the cross-crate tests in
//! `tests/`, the criterion benchmarks in `benches/` and the examples in `examples/` reach
//! all of them through one dependency.
#![forbid(unsafe_code)]

pub use ezr_core as core;
