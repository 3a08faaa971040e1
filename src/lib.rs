#![doc = include_str!("../README.md")]
//!
//! This facade re-exports the workspace's crates so that the cross-crate tests in
//! `tests/`, the criterion benchmarks in `benches/` and the examples reach all of them
//! through one dependency (and the README's example above is compiled and run as a test).
#![forbid(unsafe_code)]

/// The no_std planner core.
pub use ezr_core as core;

/// The runtime: robot model from URDF, kinematics, inverse kinematics.
pub use ezr_rt as rt;

/// The rapier physics simulation and its scenarios.
pub use ezr_sim as sim;
