//! # ezr-core: Eulerian ZMP Resolution
//!
//! Real-time running and jumping pattern generation for bipedal robots after Ugurlu &
//! Kawamura (2009): the CoM moves in spherical coordinates about the support foot, its
//! ZMP follows a reference, and the angular-momentum rate about the CoM comes from Euler's
//! equations for an unsymmetrical body. Flight phases are projectile motion.
//!
//! `#![no_std]`, no `alloc`, `f64`, deterministic: the same inputs give bit-identical outputs.
//!
//! Where things are:
//! - [`body`]: the rigid-body model (mass, inertia tensor, gravity) and its sign convention.
//! - [`spherical`]: CoM kinematics about the support point (spherical ↔ Cartesian, tilt chart).
//! - [`angular`]: angular velocity models (paper eq. 7, twist-free) and Euler's equations (6).
//! - [`zmp`]: the ZMP equations (1)-(2) in torque form (11).
//! - [`support`]: support-phase resolution (the 2×2 system) and its RK4 integrator.
//! - [`closed_form`]: the paper's closed form (14)-(19), corrected, as a second method.
//! - [`quintic`], [`schedule`]: quintic segments and piecewise schedules.
//! - [`zmp_reference`]: support polygon and piecewise-linear ZMP references.
//! - [`heading`]: turning frames (rotations about world z).
//! - [`flight`]: the flight phase (projectile CoM, foot placement eq. 23).
//! - [`stand`]: double support (both feet down, the ZMP in both soles' box).
//! - [`plan`]: phases and plans (sequences of phases); [`gait`]: jump, hop and run builders.
//! - [`planner`]: the tick API (`step()` one control period, bulk `fill`).
//! - [`sequencer`]: commanded gaits (stand, run at a speed, stop) on a rolling plan.
//!
//! Frames: *world* (x forward, y left, z up, origin on the ground) and *support* (origin at
//! the stance sole centre, axes parallel to world). Units: SI throughout.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// `PlanError::Full` hands the rejected phase back (heapless style), which makes it large.
#![allow(clippy::result_large_err, clippy::large_enum_variant)]
#![allow(clippy::needless_range_loop)]

pub mod angular;
pub mod body;
pub mod closed_form;
pub mod flight;
pub mod gait;
pub mod heading;
pub mod plan;
pub mod planner;
pub mod quintic;
pub mod schedule;
pub mod sequencer;
pub mod spherical;
pub mod stand;
pub mod support;
pub mod zmp;
pub mod zmp_reference;

pub use angular::AngularVelocityModel;
pub use body::{BodyError, Inertia, RigidBody};
pub use planner::{Planner, Sample};
