//! # ezr-rt: the EZR runtime
//!
//! - [`robot`]: the robot model from URDF plus a role file, validated on load.
//! - [`kinematics`]: forward kinematics, whole-body CoM, composite inertia → `RigidBody`.
//! - [`ik`]: leg inverse kinematics from CoM, base orientation and sole poses.
//! - [`control`]: the support-phase control block (ZMP and angular stabilizers, IK).
//!
//! Pinocchio style: an immutable [`robot::RobotModel`], a preallocated
//! [`kinematics::KinematicsData`], algorithms `f(&model, &mut data, input)`.
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// `!(a <= b)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod control;
pub mod ik;
pub mod kinematics;
pub mod robot;
pub mod task;
