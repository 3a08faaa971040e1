//! Forward kinematics, whole-body CoM and the composite (centroidal) inertia tensor.
//!
//! `forward(&model, &mut data, base, q)` fills `data` with every link's world pose; the
//! other functions read `data`. World frame: x forward, y left, z up.

use crate::robot::RobotModel;
use ezr_core::{BodyError, Inertia, RigidBody};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Preallocated workspace: link poses in the world frame.
#[derive(Clone, Debug)]
pub struct KinematicsData {
    /// World pose of each link frame (same order as `RobotModel::links`).
    pub link_poses: Vec<Isometry3<f64>>,
    /// Each link's mass times the world position of its CoM, kg·m (same order).
    pub link_moments: Vec<Vector3<f64>>,
}

impl KinematicsData {
    /// A workspace sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        KinematicsData {
            link_poses: vec![Isometry3::identity(); model.links.len()],
            link_moments: vec![Vector3::zeros(); model.links.len()],
        }
    }
}

/// Link poses (and link CoM moments) for base pose `base` (the body frame's world pose:
/// the base link's turned by [`RobotModel::base_frame`]) and joint angles `q` (rad, length
/// `model.nq`).
pub fn forward(model: &RobotModel, data: &mut KinematicsData, base: &Isometry3<f64>, q: &[f64]) {
    data.link_poses[0] = *base * model.base_frame;
    for j in &model.joints {
        let mut t = data.link_poses[j.parent] * j.origin;
        if let (Some(axis), Some(i)) = (&j.axis, j.q_index) {
            t *= RobotModel::joint_motion(axis, q.get(i).copied().unwrap_or(0.0));
        }
        data.link_poses[j.child] = t;
    }
    for ((m, l), p) in data
        .link_moments
        .iter_mut()
        .zip(&model.links)
        .zip(&data.link_poses)
    {
        *m = l.mass * (p * nalgebra::Point3::from(l.com)).coords;
    }
}

/// Whole-body CoM, world, m (after [`forward`]).
pub fn com(model: &RobotModel, data: &KinematicsData) -> Vector3<f64> {
    let mut c = Vector3::zeros();
    for m in &data.link_moments {
        c += m;
    }
    c / model.mass
}

/// Composite inertia about the whole-body CoM, world axes, kg·m² (after [`forward`]):
/// `Σ R Iᵢ Rᵀ + mᵢ (|d|² E − d dᵀ)` with `d` the link CoM relative to the body CoM.
pub fn centroidal_inertia(model: &RobotModel, data: &KinematicsData) -> Matrix3<f64> {
    let c = com(model, data);
    let mut i = Matrix3::zeros();
    for (l, p) in model.links.iter().zip(&data.link_poses) {
        let r = p.rotation.to_rotation_matrix();
        let d = (p * nalgebra::Point3::from(l.com)).coords - c;
        i += r.matrix() * l.inertia * r.matrix().transpose();
        i += l.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
    }
    i
}

/// The robot at its current configuration as the planner's rigid body.
pub fn rigid_body(
    model: &RobotModel,
    data: &KinematicsData,
    gravity: f64,
) -> Result<RigidBody, BodyError> {
    let i = centroidal_inertia(model, data);
    let m = [
        [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
        [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
        [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
    ];
    RigidBody::new(model.mass, Inertia::from_matrix(m), gravity)
}

/// World pose of a leg's sole frame (sole centre, sole axes: see [`crate::robot`]'s
/// "Frames"), `leg` 0 = left, 1 = right.
pub fn sole_pose(model: &RobotModel, data: &KinematicsData, leg: usize) -> Isometry3<f64> {
    let l = &model.legs[leg];
    data.link_poses[l.foot_link] * l.sole_in_foot()
}
