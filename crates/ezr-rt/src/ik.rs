//! Leg inverse kinematics: from a CoM target, the base (torso) orientation and both sole
//! poses to the base position and the twelve leg joint angles.
//!
//! Newton iterations on the 15 unknowns (base position, 6 + 6 leg joints) against 15
//! residuals (each sole's position and orientation, the CoM position), with a
//! finite-difference Jacobian and light damping. Joints off the legs keep their values.

use crate::kinematics::{KinematicsData, com, forward, sole_pose};
use crate::robot::RobotModel;
use nalgebra::{Isometry3, SMatrix, SVector, UnitQuaternion, Vector3};
use std::fmt;

/// What the IK must reach (world frame).
#[derive(Clone, Copy, Debug)]
pub struct IkTarget {
    /// Whole-body CoM, m.
    pub com: Vector3<f64>,
    /// Base (pelvis/torso) orientation.
    pub base_rotation: UnitQuaternion<f64>,
    /// Sole poses `[left, right]` (sole centre and orientation).
    pub soles: [Isometry3<f64>; 2],
}

/// Why the IK failed.
#[derive(Clone, Debug, PartialEq)]
pub enum IkError {
    /// A target value is NaN or infinite.
    NonFinite {
        /// `"com"` or `"soles"` or `"base_rotation"`.
        field: &'static str,
    },
    /// No convergence within the iteration budget (e.g. a target out of reach).
    NotConverged {
        /// Largest residual left (m or rad).
        residual: f64,
        /// Iterations used.
        iterations: usize,
    },
    /// The solution puts a joint outside its URDF limits.
    JointLimit {
        /// The joint.
        joint: String,
        /// The angle found, rad.
        value: f64,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkError::NonFinite { field } => write!(f, "IK target {field} must be finite"),
            IkError::NotConverged {
                residual,
                iterations,
            } => write!(
                f,
                "IK did not converge in {iterations} iterations (residual {residual}): target out of reach?"
            ),
            IkError::JointLimit {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "IK puts joint {joint:?} at {value} rad, outside its limits [{lower}, {upper}] rad"
            ),
        }
    }
}
impl std::error::Error for IkError {}

/// Solved IK: the base pose and the residual reached.
#[derive(Clone, Copy, Debug)]
pub struct IkSolution {
    /// Base pose, world.
    pub base: Isometry3<f64>,
    /// Largest residual, m or rad.
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

type V15 = SVector<f64, 15>;

fn residual(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_p: &Vector3<f64>,
    q: &[f64],
) -> V15 {
    let base = Isometry3::from_parts(nalgebra::Translation3::from(*base_p), target.base_rotation);
    forward(model, data, &base, q);
    let mut r = V15::zeros();
    for leg in 0..2 {
        let s = sole_pose(model, data, leg);
        let t = &target.soles[leg];
        let dp = s.translation.vector - t.translation.vector;
        let dr = (t.rotation.inverse() * s.rotation).scaled_axis();
        for k in 0..3 {
            r[6 * leg + k] = dp[k];
            r[6 * leg + 3 + k] = dr[k];
        }
    }
    let c = com(model, data) - target.com;
    for k in 0..3 {
        r[12 + k] = c[k];
    }
    r
}

/// Solve for the base position (in/out, m) and the leg joints of `q` (in/out, rad; the
/// inputs are the initial guess). Converges to a residual below `1e-10` (m, rad).
pub fn solve(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_position: &mut Vector3<f64>,
    q: &mut [f64],
) -> Result<IkSolution, IkError> {
    if !target.com.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite { field: "com" });
    }
    if !target.base_rotation.coords.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite {
            field: "base_rotation",
        });
    }
    if !target.soles.iter().all(|s| {
        s.translation
            .vector
            .iter()
            .chain(s.rotation.coords.iter())
            .all(|v| v.is_finite())
    }) {
        return Err(IkError::NonFinite { field: "soles" });
    }
    let vars: Vec<usize> = model.legs.iter().flat_map(|l| l.q).collect();
    let mut r = residual(model, data, target, base_position, q);
    let mut it = 0;
    while r.amax() > 1e-10 {
        if it == 40 || !r.amax().is_finite() {
            return Err(IkError::NotConverged {
                residual: r.amax(),
                iterations: it,
            });
        }
        it += 1;
        let mut j = SMatrix::<f64, 15, 15>::zeros();
        let h = 1e-7;
        for c in 0..15 {
            let rc = if c < 3 {
                let mut b = *base_position;
                b[c] += h;
                residual(model, data, target, &b, q)
            } else {
                let i = vars[c - 3];
                let old = q[i];
                q[i] = old + h;
                let rc = residual(model, data, target, base_position, q);
                q[i] = old;
                rc
            };
            j.set_column(c, &((rc - r) / h));
        }
        // Damped least squares keeps the step bounded near singular configurations.
        let a = j.transpose() * j + SMatrix::<f64, 15, 15>::identity() * 1e-12;
        let Some(dx) = a.lu().solve(&(j.transpose() * r)) else {
            return Err(IkError::NotConverged {
                residual: r.amax(),
                iterations: it,
            });
        };
        // Limit the step: at most 0.3 rad per joint, 0.1 m for the base.
        let scale = (dx.amax() / 0.3).max(1.0);
        for k in 0..3 {
            base_position[k] -= dx[k] / scale;
        }
        for (c, &i) in vars.iter().enumerate() {
            q[i] -= dx[3 + c] / scale;
        }
        r = residual(model, data, target, base_position, q);
    }
    for &i in &vars {
        if let Some(jt) = model.joints.iter().find(|j| j.q_index == Some(i)) {
            if q[i] < jt.limits.0 || q[i] > jt.limits.1 {
                return Err(IkError::JointLimit {
                    joint: jt.name.clone(),
                    value: q[i],
                    lower: jt.limits.0,
                    upper: jt.limits.1,
                });
            }
        }
    }
    let base = Isometry3::from_parts(
        nalgebra::Translation3::from(*base_position),
        target.base_rotation,
    );
    Ok(IkSolution {
        base,
        residual: r.amax(),
        iterations: it,
    })
}
