//! # ezr-rt: the EZR runtime
//!
//! - [`robot`]: the robot model from URDF plus a role file, validated on load.
//! - [`kinematics`]: forward kinematics, whole-body CoM, composite inertia → `RigidBody`.
//! - [`ik`]: leg inverse kinematics from CoM, base orientation and sole poses.
//!
//! Pinocchio style: an immutable [`robot::RobotModel`], a preallocated
//! [`kinematics::KinematicsData`], algorithms `f(&model, &mut data, input)`.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod ik;
pub mod kinematics;
pub mod robot;
