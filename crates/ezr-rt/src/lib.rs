//! # ezr-rt: the EZR runtime
//!
//! - [`robot`]: the robot model from URDF plus a role file, validated on load.
//! - [`urdf_text`]: the URDF elements the model does not use, removed before parsing.
//! - [`kinematics`]: forward kinematics, whole-body CoM, composite inertia → `RigidBody`.
//! - [`ik`]: leg inverse kinematics from CoM, base orientation and sole poses.
//! - [`control`]: the support-phase control block (ZMP and angular stabilizers, IK).
//! - [`momentum`]: the planned motion's whole-body angular momentum and its ZMP feed-forward.
//! - [`task`]: the job a loop runs (gait, start posture, gains), shared with the simulation.
//! - [`msg`]: the driver interface's messages (`#[repr(C)]`, zero-copy, versioned).
//! - [`link`]: the trait through which the servo tick talks to any driver.
//! - [`contact`]: the force thresholds that decide contact, each named once.
//! - [`servo`]: one servo tick (frame checks, feedback, control, command, safe state).
//! - [`timing`]: the absolute-deadline schedule and the latency histogram.
//! - `ipc` (feature `ipc`, on by default): the iceoryx2 ports and the real-time loop
//!   around [`servo::Servo`].
//! - [`runlog`]: the loop's MCAP log, written by a thread of its own.
//! - [`driver`]: a minimal mock driver (kinematic echo), for tests and bring-up.
//! - [`os`]: the loop's OS calls (clock, sleep, mlock, real-time priority).
//!
//! Pinocchio style: an immutable [`robot::RobotModel`], a preallocated
//! [`kinematics::KinematicsData`], algorithms `f(&model, &mut data, input)`.
// `unsafe` only in `os` (libc calls of the real-time loop).
#![deny(unsafe_code)]
#![deny(missing_docs)]
// `!(a <= b)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod commanded;
pub mod commands;
pub mod contact;
pub mod control;
pub mod driver;
pub mod foxglove;
pub mod geometry;
pub mod ik;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod kinematics;
pub mod link;
pub mod live;
pub mod momentum;
pub mod msg;
pub mod os;
pub mod robot;
pub mod runlog;
pub mod servo;
pub mod setup;
pub mod task;
pub mod timing;
pub mod urdf_text;
