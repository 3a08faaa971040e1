//! Building and stepping the rapier world.

use ezr_rt::contact::SOLVER_FORCE_EPS;
use ezr_rt::kinematics::{KinematicsData, forward};
use ezr_rt::robot::RobotModel;
pub use ezr_rt::task::ServoGains;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rapier3d_f64::prelude::*;
use std::fmt;

/// Why the simulation could not be built or stepped.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// `dt` must be finite and > 0 s.
    StepNotPositive {
        /// The value given, s.
        dt: f64,
    },
    /// A configuration vector has the wrong length.
    WrongLength {
        /// Expected length (the model's `nq`).
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A joint target, rate or feedforward torque is NaN or infinite.
    NonFinite {
        /// `"q_ref"`, `"qd_ref"` or `"tau_ff"`.
        field: &'static str,
        /// Index in `q` order.
        index: usize,
    },
    /// The physics engine refused a joint (a kinematic loop).
    Joint {
        /// The joint.
        name: String,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::StepNotPositive { dt } => write!(f, "dt = {dt} s: must be finite and > 0 s"),
            SimError::WrongLength { expected, got } => write!(
                f,
                "joint vector has {got} entries, the model needs {expected}"
            ),
            SimError::NonFinite { field, index } => write!(f, "{field}[{index}] must be finite"),
            SimError::Joint { name } => {
                write!(f, "joint {name:?} could not be added to the multibody")
            }
        }
    }
}
impl std::error::Error for SimError {}

/// Contact of one foot with the ground this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootContact {
    /// Vertical ground reaction force, N (0 when the foot is in the air).
    pub force_z: f64,
    /// Total contact force, world, N.
    pub force: [f64; 3],
    /// Centre of pressure (the foot's ZMP) on the ground, world, m; `None` without contact.
    pub zmp: Option<[f64; 2]>,
}

/// What the simulation measured after a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measurement {
    /// Simulated time, s.
    pub t: f64,
    /// `[left, right]` foot contacts.
    pub feet: [FootContact; 2],
    /// ZMP of both feet together (force-weighted centre of pressure), world, m.
    pub zmp: Option<[f64; 2]>,
    /// Base pose (position m, orientation as roll, pitch, yaw rad).
    pub base_position: [f64; 3],
    /// Base orientation, roll-pitch-yaw, rad.
    pub base_rpy: [f64; 3],
    /// Whole-body CoM, world, m.
    pub com: [f64; 3],
    /// Joint angles, rad (URDF order of revolute joints).
    pub q: Vec<f64>,
    /// Whole-body angular momentum about the CoM, world axes, kg·m²/s
    /// ([`SimRobot::angular_momentum`]).
    pub angular_momentum: [f64; 3],
}

struct LinkBody {
    body: RigidBodyHandle,
    /// Pose of the link frame in its body's frame (non-identity for merged fixed links).
    in_body: Isometry3<f64>,
}

/// The robot in a rapier world on flat ground.
pub struct SimRobot {
    world: PhysicsWorld,
    links: Vec<LinkBody>,
    /// Multibody joint of each `q` index.
    joints: Vec<MultibodyJointHandle>,
    feet: [ColliderHandle; 2],
    ground: ColliderHandle,
    /// Servo gains of each `q` index.
    gains: Vec<ServoGains>,
    nq: usize,
    t: f64,
    masses: Vec<(f64, Vector3<f64>)>,
    /// Every simulated body once (a link merged into its parent shares the parent's).
    bodies: Vec<RigidBodyHandle>,
    /// The base link in the body frame ([`RobotModel::base_frame`]).
    base_frame: nalgebra::UnitQuaternion<f64>,
}

fn principal(m: &Matrix3<f64>) -> (Vector3<f64>, nalgebra::UnitQuaternion<f64>) {
    let e = m.symmetric_eigen();
    let mut v = e.eigenvectors;
    if v.determinant() < 0.0 {
        v.column_mut(2).neg_mut();
    }
    let r = nalgebra::Rotation3::from_matrix_unchecked(v);
    (
        e.eigenvalues.map(|x| x.max(1e-9)),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn to_pose(i: &Isometry3<f64>) -> Pose {
    (*i).into()
}

impl SimRobot {
    /// Build the world with the robot's base at `base` (world) and joints at `q` (rad).
    pub fn new(
        model: &RobotModel,
        base: &Isometry3<f64>,
        q: &[f64],
        gains: ServoGains,
        dt: f64,
    ) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepNotPositive { dt });
        }
        if q.len() != model.nq {
            return Err(SimError::WrongLength {
                expected: model.nq,
                got: q.len(),
            });
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -ezr_core::body::STANDARD_GRAVITY);
        world.integration_parameters.dt = dt;
        // One substep with four PGS iterations: the multibody's mass matrix (most of the
        // cost) is built once per substep, the iterations only re-solve the constraints.
        // Measured on the jump and the hop, both robots: all checks pass with this, with
        // 2 substeps x 1 iteration and with 8 x 1 (flight-time errors within 1-6 ms of each
        // other, ZMP inside 99.4-99.8 % here against 96-99.8 %); this is 1.5x faster than 2.
        world.integration_parameters.num_solver_iterations = 1;
        world.integration_parameters.num_internal_pgs_iterations = 4;
        let mut kin = KinematicsData::new(model);
        forward(model, &mut kin, base, q);
        // Bodies: one per link whose parent joint moves (and the base); fixed links merge.
        let mut links: Vec<LinkBody> = Vec::with_capacity(model.links.len());
        let mut mprops: Vec<MassProperties> = Vec::new();
        let mut body_of_link_body: Vec<RigidBodyHandle> = Vec::new();
        let mut joints = vec![None; model.nq];
        for (i, l) in model.links.iter().enumerate() {
            let merged = l
                .parent_joint
                .map(|j| model.joints[j].axis.is_none())
                .unwrap_or(false);
            let lb = if merged {
                let j = &model.joints[l.parent_joint.unwrap_or(0)];
                let parent = &links[j.parent];
                LinkBody {
                    body: parent.body,
                    in_body: parent.in_body * j.origin,
                }
            } else {
                let rb = RigidBodyBuilder::dynamic()
                    .pose(to_pose(&kin.link_poses[i]))
                    .can_sleep(false)
                    .build();
                let h = world.insert_body(rb);
                body_of_link_body.push(h);
                mprops.push(MassProperties::default());
                LinkBody {
                    body: h,
                    in_body: Isometry3::identity(),
                }
            };
            // Mass properties of the link in its body's frame.
            let k = body_of_link_body
                .iter()
                .position(|b| *b == lb.body)
                .unwrap_or(0);
            if l.mass > 0.0 {
                let r = lb.in_body.rotation.to_rotation_matrix();
                let com = lb.in_body * Point3::from(l.com);
                let (p, frame) = principal(&(r.matrix() * l.inertia * r.matrix().transpose()));
                mprops[k] += MassProperties::with_principal_inertia_frame(
                    Vector::new(com.x, com.y, com.z),
                    l.mass,
                    Vector::new(p.x, p.y, p.z),
                    frame.into(),
                );
            }
            links.push(lb);
        }
        // Each body's frame at its centre of mass (the links' frames offset in it): with
        // the centre of mass off the body frame, rapier's multibody moved the whole robot's
        // CoM with the legs' motion in the air (0.3 m/s of horizontal CoM speed from a
        // swinging hip, no force acting; see the test `the_simulated_robot_conserves_its_
        // linear_momentum_in_the_air`). About its own frame, it conserves it.
        for (h, mp) in body_of_link_body.iter().zip(mprops.iter_mut()) {
            let c = mp.local_com;
            let shift = Isometry3::translation(c.x, c.y, c.z);
            if let Some(b) = world.bodies.get_mut(*h) {
                let pose: Isometry3<f64> = (*b.position()).into();
                b.set_position(to_pose(&(pose * shift)), true);
            }
            for lb in links.iter_mut().filter(|lb| lb.body == *h) {
                lb.in_body = shift.inverse() * lb.in_body;
            }
            mp.local_com = Vector::ZERO;
        }
        for (h, mp) in body_of_link_body.iter().zip(&mprops) {
            if let Some(b) = world.bodies.get_mut(*h) {
                b.set_additional_mass_properties(*mp, true);
            }
        }
        // Multibody joints for the revolute joints.
        for j in &model.joints {
            let (Some(axis), Some(qi)) = (&j.axis, j.q_index) else {
                continue;
            };
            let parent = &links[j.parent];
            let child = &links[j.child];
            let frame1 = parent.in_body * j.origin;
            let mut rj = RevoluteJointBuilder::new(Vector::new(axis.x, axis.y, axis.z))
                .local_anchor1(Vector::new(
                    frame1.translation.x,
                    frame1.translation.y,
                    frame1.translation.z,
                ))
                .local_anchor2(Vector::ZERO)
                .motor_model(MotorModel::ForceBased)
                .motor_position(q[qi], gains.kp, gains.kd)
                .motor_max_force(gains.max_torque)
                .build();
            // The full joint frames, not only the axes: rapier completes a frame from an
            // axis alone with the minimal rotation from +X, which loses any twist of the
            // URDF joint's origin about the axis (a base link turned half a turn about z
            // gave hips turned back). `to_x` takes the joint's +X (rapier's axis) onto the
            // URDF axis; at zero angle the child frame is then the parent's `frame1`.
            let a = axis.into_inner();
            let to_x = nalgebra::UnitQuaternion::rotation_between(&Vector3::x(), &a)
                .unwrap_or_else(|| {
                    nalgebra::UnitQuaternion::from_axis_angle(
                        &Vector3::z_axis(),
                        std::f64::consts::PI,
                    )
                });
            rj.data
                .set_local_frame1(to_pose(&(frame1 * to_x)))
                .set_local_frame2(to_pose(&(child.in_body * to_x)));
            let h = world
                .insert_multibody_joint(parent.body, child.body, rj)
                .ok_or_else(|| SimError::Joint {
                    name: j.name.clone(),
                })?;
            joints[qi] = Some(h);
        }
        let joints: Vec<MultibodyJointHandle> = joints.into_iter().flatten().collect();
        if joints.len() != model.nq {
            return Err(SimError::WrongLength {
                expected: model.nq,
                got: joints.len(),
            });
        }
        // Start the multibody at q: joint coordinates, then poses from the root.
        for (qi, h) in joints.iter().enumerate() {
            if let Some((mb, id)) = world.multibody_joints.get_mut(*h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint.apply_displacement(&[q[qi]]);
                }
            }
        }
        if let Some(h) = joints.first() {
            if let Some((mb, _)) = world.multibody_joints.get_mut(*h) {
                mb.forward_kinematics(&world.bodies, true);
                mb.update_rigid_bodies(&mut world.bodies, true);
            }
        }
        // Ground and feet: feet collide with the ground only.
        let ground_g =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let foot_g =
            InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        let ground = world.insert_collider(
            ColliderBuilder::cuboid(50.0, 50.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(1.0)
                .collision_groups(ground_g),
            None,
        );
        let mut feet = [ground; 2];
        for (k, leg) in model.legs.iter().enumerate() {
            let lb = &links[leg.foot_link];
            let h = 0.02;
            // The sole box: its bottom face on the sole frame's x-y plane.
            let sole =
                lb.in_body * leg.sole_in_foot() * nalgebra::Translation3::new(0.0, 0.0, h / 2.0);
            let col =
                ColliderBuilder::cuboid(leg.sole_size[0] / 2.0, leg.sole_size[1] / 2.0, h / 2.0)
                    .position(to_pose(&sole))
                    .density(0.0)
                    .friction(1.0)
                    .collision_groups(foot_g);
            feet[k] = world.insert_collider(col, Some(lb.body));
        }
        let masses = model.links.iter().map(|l| (l.mass, l.com)).collect();
        Ok(SimRobot {
            world,
            links,
            joints,
            feet,
            ground,
            gains: vec![gains; model.nq],
            nq: model.nq,
            t: 0.0,
            masses,
            bodies: body_of_link_body,
            base_frame: model.base_frame,
        })
    }

    /// Set the joint position targets (rad), at rest, and advance one step.
    pub fn step(&mut self, q_ref: &[f64]) -> Result<(), SimError> {
        self.step_with(q_ref, None, None)
    }

    /// Set the joint position targets (rad), their rates (rad/s; `None`: at rest) and
    /// feedforward torques (N·m; `None`: zero) and advance one step. The servo damps
    /// towards the reference's rate and adds the feedforward torque (as an offset of
    /// `τ / kp` on the position target, within the torque limit).
    pub fn step_with(
        &mut self,
        q_ref: &[f64],
        qd_ref: Option<&[f64]>,
        tau_ff: Option<&[f64]>,
    ) -> Result<(), SimError> {
        for (field, v) in [
            ("q_ref", Some(q_ref)),
            ("qd_ref", qd_ref),
            ("tau_ff", tau_ff),
        ] {
            let Some(v) = v else { continue };
            if v.len() != self.nq {
                return Err(SimError::WrongLength {
                    expected: self.nq,
                    got: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|v| !v.is_finite()) {
                return Err(SimError::NonFinite { field, index });
            }
        }
        for (i, ((h, q), g)) in self.joints.iter().zip(q_ref).zip(&self.gains).enumerate() {
            let rate = g.rate_feedforward * qd_ref.map_or(0.0, |r| r[i]);
            let tau = tau_ff
                .map_or(0.0, |t| t[i])
                .clamp(-g.max_torque, g.max_torque);
            let target = *q + if g.kp > 0.0 { tau / g.kp } else { 0.0 };
            if let Some((mb, id)) = self.world.multibody_joints.get_mut(*h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint
                        .data
                        .set_motor(JointAxis::AngX, target, rate, g.kp, g.kd);
                }
            }
        }
        self.world.step();
        self.t += self.world.integration_parameters.dt;
        Ok(())
    }

    /// Give the whole robot the base's linear velocity `v` (of the body frame's origin,
    /// [`SimRobot::base_pose`], world, m/s) and angular velocity `w` (world, rad/s): the
    /// root joint's generalized velocity (its linear part at the root body's origin, `v +
    /// w × (root − base)`). Used to start a scenario in motion (a run on its orbit).
    pub fn set_base_velocity(&mut self, v: [f64; 3], w: [f64; 3]) {
        let base = self.base_pose().translation.vector;
        let (v, w) = (Vector3::from(v), Vector3::from(w));
        let at = |p: Vector3<f64>| v + w.cross(&(p - base));
        if let Some(h) = self.joints.first() {
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(*h) {
                let root = mb
                    .link(0)
                    .and_then(|l| self.world.bodies.get(l.rigid_body_handle()))
                    .map(|b| {
                        let p = b.position().translation;
                        Vector3::new(p.x, p.y, p.z)
                    })
                    .unwrap_or(base);
                let vr = at(root);
                let mut gv = mb.generalized_velocity_mut();
                for i in 0..3 {
                    gv[i] = vr[i];
                    gv[3 + i] = w[i];
                }
            }
        }
        for lb in &self.links {
            if let Some(b) = self.world.bodies.get_mut(lb.body) {
                let c = b.center_of_mass();
                let vc = at(Vector3::new(c.x, c.y, c.z));
                b.set_linvel(Vector::new(vc.x, vc.y, vc.z), true);
                b.set_angvel(Vector::new(w.x, w.y, w.z), true);
            }
        }
    }

    /// Give the joints the rates `qd` (rad/s, `q` order; extra entries ignored): with
    /// [`SimRobot::set_base_velocity`], starts the robot in motion.
    pub fn set_joint_velocities(&mut self, qd: &[f64]) {
        for (h, v) in self.joints.iter().zip(qd) {
            if let Some((mb, id)) = self.world.multibody_joints.get_mut(*h) {
                let Some(aid) = mb.link(id).map(|l| l.assembly_id()) else {
                    continue;
                };
                let mut gv = mb.generalized_velocity_mut();
                if aid < gv.len() {
                    gv[aid] = *v;
                }
            }
        }
    }

    /// Servo gains of every joint from the next step on (a joint command carries its gains).
    pub fn set_gains(&mut self, gains: ServoGains) {
        for i in 0..self.nq {
            self.set_joint_gains(i, gains);
        }
    }

    /// Servo gains of joint `q[index]` from the next step on; an index past the model's
    /// `nq` is ignored.
    pub fn set_joint_gains(&mut self, index: usize, gains: ServoGains) {
        let (Some(g), Some(h)) = (self.gains.get_mut(index), self.joints.get(index)) else {
            return;
        };
        if g.max_torque != gains.max_torque {
            if let Some((mb, id)) = self.world.multibody_joints.get_mut(*h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint
                        .data
                        .set_motor_max_force(JointAxis::AngX, gains.max_torque);
                }
            }
        }
        *g = gains;
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Joint velocities, rad/s (`q` order).
    pub fn joint_velocities(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|h| {
                self.world
                    .multibody_joints
                    .get(*h)
                    .and_then(|(mb, id)| {
                        let aid = mb.link(id)?.assembly_id();
                        mb.generalized_velocity().get(aid).copied()
                    })
                    .unwrap_or(0.0)
            })
            .collect()
    }

    /// The base link frame's linear velocity (world, m/s) and angular velocity (world,
    /// rad/s).
    pub fn base_velocity(&self) -> ([f64; 3], [f64; 3]) {
        let origin = self.link_pose(0).translation.vector;
        self.links
            .first()
            .and_then(|lb| self.world.bodies.get(lb.body))
            .map_or(([0.0; 3], [0.0; 3]), |b| {
                let v = b.velocity_at_point(Vector::new(origin.x, origin.y, origin.z));
                let w = b.angvel();
                ([v.x, v.y, v.z], [w.x, w.y, w.z])
            })
    }

    /// Joint angles, rad.
    pub fn joint_angles(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|h| {
                self.world
                    .multibody_joints
                    .get(*h)
                    .and_then(|(mb, id)| mb.link(id))
                    .map_or(0.0, |l| l.joint.coords()[3])
            })
            .collect()
    }

    /// World pose of leg `leg`'s sole frame (sole centre on its bottom face), from the
    /// simulated foot link.
    pub fn sole_pose(&self, model: &RobotModel, leg: usize) -> Isometry3<f64> {
        let l = &model.legs[leg.min(1)];
        self.link_pose(l.foot_link) * l.sole_in_foot()
    }

    /// World pose of the body frame (x forward, z up; the base link's pose turned back by
    /// [`RobotModel::base_frame`]): what an IMU aligned with the body reports.
    pub fn base_pose(&self) -> Isometry3<f64> {
        self.link_pose(0) * self.base_frame.inverse()
    }

    /// World pose of link `i`'s frame.
    pub fn link_pose(&self, i: usize) -> Isometry3<f64> {
        let lb = &self.links[i];
        let p: Isometry3<f64> = self
            .world
            .bodies
            .get(lb.body)
            .map_or(Isometry3::identity(), |b| (*b.position()).into());
        p * lb.in_body
    }

    /// The whole body's angular momentum about its CoM, world axes, kg·m²/s, from the
    /// simulated bodies' masses, inertias and velocities: `Σ R Iᵢ Rᵀ ωᵢ + mᵢ (cᵢ − c) ×
    /// (vᵢ − v_c)`, with `cᵢ`, `vᵢ` each body's centre of mass and its velocity.
    pub fn angular_momentum(&self) -> [f64; 3] {
        let v3 = |v: Vector| Vector3::new(v.x, v.y, v.z);
        let bodies = || self.bodies.iter().filter_map(|h| self.world.bodies.get(*h));
        // The whole body's mass, CoM and CoM velocity, then each body's share of L.
        let (mut m, mut c, mut vc) = (0.0, Vector3::zeros(), Vector3::zeros());
        for b in bodies() {
            m += b.mass();
            c += b.mass() * v3(b.center_of_mass());
            vc += b.mass() * v3(b.linvel());
        }
        if !(m > 0.0) {
            return [0.0; 3];
        }
        let (c, vc) = (c / m, vc / m);
        let mut l = Vector3::zeros();
        for b in bodies() {
            let i = b
                .mass_properties()
                .local_mprops
                .reconstruct_inertia_matrix();
            let cols = [i.x_axis, i.y_axis, i.z_axis];
            let local = Matrix3::from_fn(|r, k| cols[k][r]);
            let pose: Isometry3<f64> = (*b.position()).into();
            let r = pose.rotation.to_rotation_matrix();
            let world = r.matrix() * local * r.matrix().transpose();
            l += world * v3(b.angvel())
                + b.mass() * (v3(b.center_of_mass()) - c).cross(&(v3(b.linvel()) - vc));
        }
        [l.x, l.y, l.z]
    }

    /// Measure contacts, ZMP, base and CoM.
    pub fn measure(&self) -> Measurement {
        let dt = self.world.integration_parameters.dt;
        let mut feet = [FootContact::default(); 2];
        for (k, foot) in self.feet.iter().enumerate() {
            let Some(pair) = self.world.narrow_phase.contact_pair(*foot, self.ground) else {
                continue;
            };
            let c1 = pair.collider1;
            let sign = if c1 == *foot { -1.0 } else { 1.0 }; // normal points from collider1 to collider2
            let pose1: Isometry3<f64> = self
                .world
                .colliders
                .get(c1)
                .map_or(Isometry3::identity(), |c| (*c.position()).into());
            let (mut f, mut fx, mut fy, mut fv) = (0.0, 0.0, 0.0, Vector3::zeros());
            for m in pair.solver_manifolds() {
                let n = Vector3::new(m.data.normal.x, m.data.normal.y, m.data.normal.z) * sign;
                for pt in &m.points {
                    let fi = pt.data.impulse / dt;
                    if fi <= 0.0 {
                        continue;
                    }
                    let lp = Point3::new(pt.local_p1.x, pt.local_p1.y, pt.local_p1.z);
                    let w = pose1 * lp;
                    let fz = fi * n.z;
                    f += fz;
                    fx += fz * w.x;
                    fy += fz * w.y;
                    fv += fi * n;
                }
            }
            if f > SOLVER_FORCE_EPS {
                feet[k] = FootContact {
                    force_z: f,
                    force: [fv.x, fv.y, fv.z],
                    zmp: Some([fx / f, fy / f]),
                };
            }
        }
        let total: f64 = feet.iter().map(|c| c.force_z).sum();
        let zmp = (total > SOLVER_FORCE_EPS).then(|| {
            let mut z = [0.0; 2];
            for c in &feet {
                if let Some(p) = c.zmp {
                    z[0] += c.force_z * p[0] / total;
                    z[1] += c.force_z * p[1] / total;
                }
            }
            z
        });
        // The body frame (x forward, z up), as an IMU mounted on it reports.
        let base = self.base_pose();
        let (r, p, y) = base.rotation.euler_angles();
        let mut com = Vector3::zeros();
        let mut m = 0.0;
        for (i, (mass, c)) in self.masses.iter().enumerate() {
            com += *mass * (self.link_pose(i) * Point3::from(*c)).coords;
            m += mass;
        }
        com /= m;
        Measurement {
            t: self.t,
            feet,
            zmp,
            base_position: [base.translation.x, base.translation.y, base.translation.z],
            base_rpy: [r, p, y],
            com: [com.x, com.y, com.z],
            q: self.joint_angles(),
            angular_momentum: self.angular_momentum(),
        }
    }
}
