//! Leg inverse kinematics: from a CoM target, the base (torso) orientation and both sole
//! poses to the base position and the twelve leg joint angles.
//!
//! Newton iterations on the 15 unknowns (base position, 6 + 6 leg joints) against 15
//! residuals (each sole's position and orientation, the CoM position), with the analytic
//! Jacobian (joint axes crossed with lever arms, the SO(3) logarithm's differential for the
//! orientations) and light damping. Joints off the legs keep their values.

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
    /// The target needs a joint beyond its URDF limits: the iterations stopped with the
    /// joint held at its limit (at the end of the budget, or earlier once the residual
    /// stopped falling with the joint held).
    JointLimit {
        /// The joint: an index into the model's `joints` (its name: [`IkError::named`]; an
        /// index, so that building the error allocates nothing inside a control tick).
        joint: usize,
        /// Largest residual left (m or rad).
        residual: f64,
        /// Iterations used.
        iterations: usize,
        /// The angle the last iteration asked for, rad.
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
                ..
            } => write!(
                f,
                "IK target needs joint #{joint} at {value} rad, outside its limits [{lower}, {upper}] rad"
            ),
        }
    }
}
impl std::error::Error for IkError {}

impl IkError {
    /// This error with its joint named from `model` (the model it was solved for).
    pub fn named<'a>(&'a self, model: &'a RobotModel) -> NamedIkError<'a> {
        NamedIkError { error: self, model }
    }

    /// Iterations the failed solve used.
    pub fn iterations(&self) -> usize {
        match self {
            IkError::NonFinite { .. } => 0,
            IkError::NotConverged { iterations, .. } | IkError::JointLimit { iterations, .. } => {
                *iterations
            }
        }
    }
}

/// An [`IkError`] displayed with the joint's name (see [`IkError::named`]).
#[derive(Clone, Copy, Debug)]
pub struct NamedIkError<'a> {
    error: &'a IkError,
    model: &'a RobotModel,
}

impl fmt::Display for NamedIkError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.error {
            IkError::JointLimit {
                joint,
                value,
                lower,
                upper,
                ..
            } => match self.model.joints.get(*joint) {
                Some(j) => write!(
                    f,
                    "IK target needs joint {:?} at {value} rad, outside its limits [{lower}, {upper}] rad",
                    j.name
                ),
                None => write!(f, "{}", self.error),
            },
            e => write!(f, "{e}"),
        }
    }
}

/// How much work one solve may do: Newton iterations (each one forward kinematics and a
/// residual) and factorizations (a new 15 × 15 Jacobian and its LU, or the damped
/// least-squares system where the Jacobian is singular; the other iterations reuse the last
/// LU, the chord method). The solve stops when the iterations run out or when an iteration
/// would need a factorization and none is left, and reports [`IkError::NotConverged`] with
/// the residual it reached: a control tick with a fixed budget has a fixed worst case. A
/// budget of zero iterations leaves the initial guess (its residual reported).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IkBudget {
    /// Newton iterations.
    pub iterations: usize,
    /// Jacobian factorizations.
    pub factorizations: usize,
}

impl IkBudget {
    /// The budget of an off-line solve ([`solve`]: a start posture, a test): 40 iterations,
    /// as many factorizations.
    pub const OFFLINE: IkBudget = IkBudget {
        iterations: 40,
        factorizations: 40,
    };
}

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
    residual_of(model, data, target)
}

/// The residual of the posture whose forward kinematics `data` holds.
fn residual_of(model: &RobotModel, data: &KinematicsData, target: &IkTarget) -> V15 {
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

/// Inverse of the SO(3) left Jacobian at the rotation vector `phi`: the differential of
/// `log(exp(ε) R)` in `ε` at `ε = 0`, where `log R = phi`.
fn log_differential(phi: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    let t = phi.norm();
    let k = phi.cross_matrix();
    // (1/θ² − (1 + cos θ) / (2 θ sin θ)), with its series near θ = 0.
    let c = if t < 1e-4 {
        1.0 / 12.0 + t * t / 720.0
    } else {
        1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    nalgebra::Matrix3::identity() - 0.5 * k + c * k * k
}

/// How sole `leg`'s rotation residual (rows `6 leg + 3 ..`) changes with the sole's angular
/// velocity (world): the log map's differential at the residual `r`, in the target sole's
/// frame.
fn sole_rotation_rows(target: &IkTarget, r: &V15, leg: usize) -> nalgebra::Matrix3<f64> {
    let dr = Vector3::new(r[6 * leg + 3], r[6 * leg + 4], r[6 * leg + 5]);
    log_differential(&dr)
        * target.soles[leg]
            .rotation
            .inverse()
            .to_rotation_matrix()
            .matrix()
}

/// The Jacobian of [`residual`] in (base position, `vars`), at the configuration whose link
/// poses `data` holds (the last `residual` call), with `r` that call's value.
fn jacobian(
    model: &RobotModel,
    data: &KinematicsData,
    target: &IkTarget,
    vars: &[usize; 12],
    r: &V15,
) -> SMatrix<f64, 15, 15> {
    let mut j = SMatrix::<f64, 15, 15>::zeros();
    let soles = [0, 1].map(|leg| sole_pose(model, data, leg).translation.vector);
    let logd = [0, 1].map(|leg| sole_rotation_rows(target, r, leg));
    // The base translates the whole robot: soles and CoM move with it, no rotation.
    for k in 0..3 {
        j[(k, k)] = 1.0;
        j[(6 + k, k)] = 1.0;
        j[(12 + k, k)] = 1.0;
    }
    for (c, &qi) in vars.iter().enumerate() {
        let ji = model.q_joints[qi];
        let jt = &model.joints[ji];
        let subtree = &model.subtrees[ji];
        let Some(axis) = jt.axis else { continue };
        let frame = data.link_poses[jt.parent] * jt.origin;
        let a = frame.rotation * axis.into_inner();
        let p = frame.translation.vector;
        for leg in 0..2 {
            if subtree.binary_search(&model.legs[leg].foot_link).is_ok() {
                let dp = a.cross(&(soles[leg] - p));
                let dr = logd[leg] * a;
                for k in 0..3 {
                    j[(6 * leg + k, 3 + c)] = dp[k];
                    j[(6 * leg + 3 + k, 3 + c)] = dr[k];
                }
            }
        }
        // Σ mᵢ a × (cᵢ − p) over the links the joint moves = a × (Σ mᵢ cᵢ − (Σ mᵢ) p).
        let (mut moment, mut mass) = (Vector3::zeros(), 0.0);
        for &li in subtree {
            moment += data.link_moments[li];
            mass += model.links[li].mass;
        }
        let dc = a.cross(&(moment - mass * p)) / model.mass;
        for k in 0..3 {
            j[(12 + k, 3 + c)] = dc[k];
        }
    }
    j
}

/// Residual (m, rad) below which a solve has converged.
pub const IK_TOLERANCE: f64 = 1e-10;

/// Solve for the base position (in/out, m) and the leg joints of `q` (in/out, rad; the
/// inputs are the initial guess). Converges to a residual below [`IK_TOLERANCE`] (m,
/// rad), within [`IkBudget::OFFLINE`].
pub fn solve(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_position: &mut Vector3<f64>,
    q: &mut [f64],
) -> Result<IkSolution, IkError> {
    let mut budget = IkBudget::OFFLINE;
    solve_within(model, data, target, base_position, q, &mut budget)
}

/// [`solve`] within what is left of `budget`, which it decrements by the iterations and
/// factorizations it uses (so several solves in one control tick share one budget). On any
/// outcome but a non-finite target ([`IkError::NonFinite`], refused before any work) `q`
/// and `base_position` hold the last iterate, which respects the joint limits, and `data`
/// its forward kinematics. A joint
/// held at the same limit by two steps in a row while the residual stops falling (less
/// than halved by the last step) ends the solve at once with
/// [`IkError::JointLimit`]: the target is out of reach, and the rest of the budget is left
/// to the caller.
pub fn solve_within(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_position: &mut Vector3<f64>,
    q: &mut [f64],
    budget: &mut IkBudget,
) -> Result<IkSolution, IkError> {
    solve_impl(model, data, target, base_position, q, budget, true)
}

/// [`solve_within`] with the joint limits ignored: the posture the target needs, limits or
/// not (never [`IkError::JointLimit`]). For feasibility checks that report how far beyond
/// its limits a joint would have to go ([`crate::task::feasibility`]).
pub fn solve_ignoring_limits(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_position: &mut Vector3<f64>,
    q: &mut [f64],
    budget: &mut IkBudget,
) -> Result<IkSolution, IkError> {
    solve_impl(model, data, target, base_position, q, budget, false)
}

fn solve_impl(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    base_position: &mut Vector3<f64>,
    q: &mut [f64],
    budget: &mut IkBudget,
    respect_limits: bool,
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
    let mut vars = [0usize; 12];
    vars[..6].copy_from_slice(&model.legs[0].q);
    vars[6..].copy_from_slice(&model.legs[1].q);
    // Iterates stay within the joint limits: a step that would cross one stops at it (a
    // nearly straight knee pushed through zero would otherwise converge on the mirror,
    // backward-bent solution). `pinned` keeps the last joint held at a limit and the value
    // the step wanted for it.
    let limits = vars.map(|i| {
        model
            .joints
            .iter()
            .find(|j| j.q_index == Some(i))
            .filter(|_| respect_limits)
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |j| j.limits)
    });
    let mut pinned: Option<(usize, f64)> = None;
    let mut pinned_before: Option<usize> = None;
    let mut r = residual(model, data, target, base_position, q);
    let mut it = 0;
    let mut factor: Option<(
        SMatrix<f64, 15, 15>,
        nalgebra::LU<f64, nalgebra::U15, nalgebra::U15>,
    )> = None;
    let mut last = f64::INFINITY;
    let joint_limit =
        |c: usize, value: f64, residual: f64, iterations: usize| IkError::JointLimit {
            joint: model.q_joints[vars[c]],
            residual,
            iterations,
            value,
            lower: limits[c].0,
            upper: limits[c].1,
        };
    while r.amax() > IK_TOLERANCE {
        let rn = r.amax();
        // Held at the same limit by two steps in a row and no longer converging (the
        // residual not halved by the last step): the solution lies beyond the limit.
        if let Some((c, value)) = pinned {
            if rn > 0.5 * last && pinned_before == Some(c) {
                return Err(joint_limit(c, value, rn, it));
            }
        }
        let refactor = !(factor.is_some() && rn < 0.1 * last);
        if budget.iterations == 0 || (refactor && budget.factorizations == 0) || !rn.is_finite() {
            if let Some((c, value)) = pinned {
                return Err(joint_limit(c, value, rn, it));
            }
            return Err(IkError::NotConverged {
                residual: rn,
                iterations: it,
            });
        }
        it += 1;
        budget.iterations -= 1;
        // The system is square (15 residuals, 15 unknowns): a Newton step from the LU of J
        // itself. While the steps converge fast (the residual fell tenfold), the last
        // factorization is reused (the chord method: the Jacobian hardly changes over a
        // sub-millimetre step). Where J is (nearly) singular, damped least squares keeps
        // the step bounded.
        if refactor {
            let j = jacobian(model, data, target, &vars, &r);
            factor = Some((j, j.lu()));
            budget.factorizations -= 1;
        }
        last = rn;
        let newton = factor
            .as_ref()
            .and_then(|(_, lu)| lu.solve(&r))
            .filter(|dx| dx.amax() < 1.0);
        let dx = match (newton, &factor) {
            (Some(dx), _) => dx,
            (None, None) => {
                return Err(IkError::NotConverged {
                    residual: rn,
                    iterations: it,
                });
            }
            (None, Some((j, _))) => {
                // One more factorization (of JᵀJ): only within the budget.
                if budget.factorizations == 0 {
                    return Err(IkError::NotConverged {
                        residual: rn,
                        iterations: it,
                    });
                }
                let j = *j;
                factor = None;
                budget.factorizations -= 1;
                let a = j.transpose() * j + SMatrix::<f64, 15, 15>::identity() * 1e-12;
                let Some(dx) = a.lu().solve(&(j.transpose() * r)) else {
                    return Err(IkError::NotConverged {
                        residual: r.amax(),
                        iterations: it,
                    });
                };
                dx
            }
        };
        // Limit the step: at most 0.3 rad per joint, 0.1 m for the base.
        let scale = (dx.amax() / 0.3).max(1.0);
        for k in 0..3 {
            base_position[k] -= dx[k] / scale;
        }
        pinned_before = pinned.map(|(c, _)| c);
        pinned = None;
        for (c, &i) in vars.iter().enumerate() {
            let wanted = q[i] - dx[3 + c] / scale;
            let (lo, hi) = limits[c];
            q[i] = wanted.clamp(lo, hi);
            if q[i] != wanted {
                pinned = Some((c, wanted));
            }
        }
        r = residual(model, data, target, base_position, q);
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

/// Rates of an IK target (world frame): how fast its CoM and soles move and how fast the
/// base turns. The soles keep their orientation (zero angular velocity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkVelocity {
    /// CoM velocity, m/s.
    pub com: Vector3<f64>,
    /// Sole-centre velocities `[left, right]`, m/s.
    pub soles: [Vector3<f64>; 2],
    /// The base's angular velocity, world, rad/s (the base turns about its position, the
    /// IK's base point; zero keeps its orientation).
    pub base_angular: Vector3<f64>,
}

/// Joint rates (rad/s) that move the solved posture `(base_position, q)` of `target` along
/// `velocity`: the differential IK `J [ḃ; q̇] = [ṡ_L; 0; ṡ_R; 0; ċ] − (what the base's
/// turn ω alone moves: `ω × (x − b)` for the soles and the CoM, `ω` for the soles'
/// orientation)` with the Jacobian of
/// [`solve`], damped by `1e-6` so that a stretched leg gets bounded rates. Writes the leg
/// joints of `qd` (rad/s; other entries untouched) and returns the base velocity (m/s).
pub fn rates(
    model: &RobotModel,
    data: &mut KinematicsData,
    target: &IkTarget,
    velocity: &IkVelocity,
    base_position: &Vector3<f64>,
    q: &[f64],
    qd: &mut [f64],
) -> Result<Vector3<f64>, IkError> {
    check_velocity(velocity)?;
    let r = residual(model, data, target, base_position, q);
    rates_from(model, data, target, velocity, &r, qd)
}

/// [`rates`] of the posture [`solve`] left in `data` (whatever its outcome but a non-finite
/// target: `data` holds the forward kinematics of its last iterate, the `base_position` and
/// `q` it wrote): the
/// same result without recomputing the forward kinematics.
pub fn rates_after_solve(
    model: &RobotModel,
    data: &KinematicsData,
    target: &IkTarget,
    velocity: &IkVelocity,
    qd: &mut [f64],
) -> Result<Vector3<f64>, IkError> {
    check_velocity(velocity)?;
    let r = residual_of(model, data, target);
    rates_from(model, data, target, velocity, &r, qd)
}

/// `velocity` finite, or [`IkError::NonFinite`].
fn check_velocity(velocity: &IkVelocity) -> Result<(), IkError> {
    let finite = (velocity.com.iter())
        .chain(velocity.soles.iter().flatten())
        .chain(velocity.base_angular.iter())
        .all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(IkError::NonFinite { field: "velocity" })
    }
}

fn rates_from(
    model: &RobotModel,
    data: &KinematicsData,
    target: &IkTarget,
    velocity: &IkVelocity,
    r: &V15,
    qd: &mut [f64],
) -> Result<Vector3<f64>, IkError> {
    let mut vars = [0usize; 12];
    vars[..6].copy_from_slice(&model.legs[0].q);
    vars[6..].copy_from_slice(&model.legs[1].q);
    let j = jacobian(model, data, target, &vars, r);
    let mut rhs = V15::zeros();
    for k in 0..3 {
        rhs[k] = velocity.soles[0][k];
        rhs[6 + k] = velocity.soles[1][k];
        rhs[12 + k] = velocity.com[k];
    }
    // The base's turn moves every point about the base position and turns the soles:
    // what is left for the base's translation and the joints.
    let w = velocity.base_angular;
    if w != Vector3::zeros() {
        let b = (data.link_poses[0] * model.base_frame.inverse())
            .translation
            .vector;
        let c = com(model, data);
        for leg in 0..2 {
            let s = sole_pose(model, data, leg).translation.vector;
            let turn = sole_rotation_rows(target, r, leg) * w;
            let dp = w.cross(&(s - b));
            for k in 0..3 {
                rhs[6 * leg + k] -= dp[k];
                rhs[6 * leg + 3 + k] -= turn[k];
            }
        }
        let dc = w.cross(&(c - b));
        for k in 0..3 {
            rhs[12 + k] -= dc[k];
        }
    }
    let a = j.transpose() * j + SMatrix::<f64, 15, 15>::identity() * 1e-6;
    let Some(x) = a.lu().solve(&(j.transpose() * rhs)) else {
        return Err(IkError::NotConverged {
            residual: r.amax(),
            iterations: 0,
        });
    };
    if !x.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite { field: "rates" });
    }
    for (c, &i) in vars.iter().enumerate() {
        if let Some(v) = qd.get_mut(i) {
            *v = x[3 + c];
        }
    }
    Ok(Vector3::new(x[0], x[1], x[2]))
}

#[cfg(test)]
mod tests;
