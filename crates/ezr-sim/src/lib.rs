//! # ezr-sim: the biped in rapier physics
//!
//! [`SimRobot`] builds a reduced-coordinate multibody from an `ezr_rt` robot model
//! (free-floating base, one revolute joint per URDF revolute joint, fixed links merged into
//! their parent body), puts box colliders under the feet on flat ground (z = 0), drives the
//! joints with position servos (PD, N·m/rad and N·m·s/rad, torque-limited) and measures each
//! tick the per-foot ground reaction force and ZMP from the contact points.
//!
//! World frame: x forward, y left, z up; the ground's top face is z = 0.
#![recursion_limit = "256"]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod check;
pub mod driver;
pub mod scenario;
pub mod tracking;
mod world;

pub use world::{FootContact, Measurement, ServoGains, SimError, SimRobot};
