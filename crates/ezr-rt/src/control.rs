//! The support-phase control block of the paper's Fig. 4, as library code: ZMP stabilizer →
//! EZR tick → angular-trajectory stabilizer → spherical to Cartesian → inverse kinematics →
//! joint position references, their rates, and the feedforward torques with which the
//! stance leg carries the planned ground reaction force. Open loop in flight.

use crate::ik::{IkError, IkTarget, IkVelocity, rates, solve};
use crate::kinematics::KinematicsData;
use crate::robot::RobotModel;
use ezr_core::planner::{Planner, Sample, StepError};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::fmt;

/// ZMP stabilizer: corrects the EZR ZMP reference by `gain · (reference − measured) +
/// (1 + dcm_gain) · Δξ` (support frame, m), each component clamped to ±`limit` m. The
/// second term holds the corrected plan near the uncorrected one (see `dcm_gain`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpStabilizer {
    /// Dimensionless gain (0 disables).
    pub gain: f64,
    /// Largest correction, m.
    pub limit: f64,
    /// Divergent-component feedback gain `k` (dimensionless, ≥ 0): the correction also
    /// carries `(1 + k) Δξ`, where `Δξ = Δx + Δẋ/ω` is the corrected plan's CoM divergent
    /// component minus the uncorrected plan's. Without it the support dynamics integrate
    /// every correction and the plan runs away; with it the deviation decays at `k ω`.
    pub dcm_gain: f64,
}

/// Angular-trajectory stabilizer: commands the CoM at `reference + gain · (reference −
/// measured)` in the zenith/azimuth tilt (`tan θ (cos φ, sin φ)`, support frame), so that a
/// CoM lagging behind its planned angle is pushed back onto it. Clamped to ±`limit` in tilt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularStabilizer {
    /// Dimensionless gain (0 disables).
    pub gain: f64,
    /// Largest tilt correction (tan θ units).
    pub limit: f64,
}

/// Stabilizer gains of the support phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlGains {
    /// ZMP stabilizer.
    pub zmp: ZmpStabilizer,
    /// State observer: each support tick the planner's CoM state moves this fraction, from
    /// 0 to 1, of the way towards the measured one; 0 runs the planner open loop. Measured
    /// on the paper's jump and the hop, both robots: 0.02 already lets the plan follow the
    /// robot's drift and the robot falls after one to four jumps (with or without the ZMP
    /// stabilizer), so it is off by default.
    pub observer: f64,
    /// Angular-trajectory stabilizer.
    pub angular: AngularStabilizer,
    /// Share (0 to 1) of the torso's measured roll and pitch that the stance IK keeps
    /// instead of commanding the torso upright. At 0 the hip servos right a tilted torso at
    /// once, and their reaction tips the stance foot onto its edge (the references put the
    /// sole at the torso's tilt); at 1 nothing rights the torso. Measured on the jump and
    /// the hop, both robots: 0.2 to 0.7 all pass, with 99.0-99.9 % of the ZMP inside the
    /// sole against 98.8-99.3 % at 0; 1 falls.
    pub torso_compliance: f64,
}

impl Default for ControlGains {
    /// Angular-trajectory stabilizer gain 0.5; torso compliance 0.5; ZMP stabilizer gain 0.2
    /// with divergent-component gain 1. Measured on the jump and the hop, both robots: ZMP gains 0.1 to
    /// 0.3 keep every scenario passing, 0.5 loses the hop, 1.0 the jump. Without the
    /// divergent-component term any gain from 0.05 lost the jump: the support dynamics
    /// integrated the corrections and the plan ran away.
    fn default() -> Self {
        ControlGains {
            zmp: ZmpStabilizer {
                gain: 0.2,
                limit: 0.03,
                dcm_gain: 1.0,
            },
            angular: AngularStabilizer {
                gain: 0.5,
                limit: 0.05,
            },
            observer: 0.0,
            torso_compliance: 0.5,
        }
    }
}

/// What the robot measured this tick (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feedback {
    /// Measured ZMP of the stance foot, world, m (`None` without contact).
    pub zmp: Option<[f64; 2]>,
    /// Measured whole-body CoM, world, m.
    pub com: [f64; 3],
    /// Measured whole-body CoM velocity, world, m/s.
    pub com_velocity: [f64; 3],
    /// Measured base orientation (IMU), world.
    pub base_rotation: UnitQuaternion<f64>,
    /// Measured sole poses `[left, right]`, world (from the joint encoders and the base
    /// pose); the IK places the stance foot where it really is.
    pub soles: [Isometry3<f64>; 2],
    /// Vertical ground reaction force of each foot `[left, right]`, N.
    pub foot_force: [f64; 2],
}

/// Joint torques (N·m, into the leg's entries of `tau`) with which leg `leg` carries the
/// ground reaction force `force` (world, N) applied at `point` (world, m), quasi-statically
/// (the leg's own inertia neglected): `τ_j = −a_j · ((point − p_j) × force)` for each joint
/// of axis `a_j` through `p_j`, at the posture whose link poses `data` holds.
pub fn stance_torques(
    model: &RobotModel,
    data: &KinematicsData,
    leg: usize,
    point: &Vector3<f64>,
    force: &Vector3<f64>,
    tau: &mut [f64],
) {
    let Some(l) = model.legs.get(leg) else { return };
    for &qi in &l.q {
        let jt = &model.joints[model.q_joints[qi]];
        let Some(axis) = jt.axis else { continue };
        let frame = data.link_poses[jt.parent] * jt.origin;
        let a = frame.rotation * axis.into_inner();
        if let Some(t) = tau.get_mut(qi) {
            *t = -a.dot(&(point - frame.translation.vector).cross(force));
        }
    }
}

/// Vertical force (N) above which a foot counts as on the ground.
pub const CONTACT_FORCE: f64 = 20.0;

/// Why a control tick failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The planner failed.
    Plan(StepError),
    /// The inverse kinematics failed.
    Ik(IkError),
    /// A measurement is NaN or infinite.
    NonFinite {
        /// `"zmp"` or `"com"`.
        field: &'static str,
    },
    /// An output buffer does not have the model's `nq` entries.
    WrongLength {
        /// `"q"`, `"qd"` or `"tau"`.
        field: &'static str,
        /// The model's `nq`.
        expected: usize,
        /// The buffer's length.
        got: usize,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Plan(e) => write!(f, "planner: {e}"),
            ControlError::Ik(e) => write!(f, "{e}"),
            ControlError::NonFinite { field } => write!(f, "measured {field} must be finite"),
            ControlError::WrongLength {
                field,
                expected,
                got,
            } => write!(f, "{field} has {got} entries, the model needs {expected}"),
        }
    }
}
impl std::error::Error for ControlError {}

/// One control tick's output.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// The planner's sample this tick.
    pub sample: Sample,
    /// The CoM target given to the IK, world, m.
    pub com_target: [f64; 3],
    /// The ZMP correction fed to the planner, support frame, m.
    pub zmp_correction: [f64; 2],
    /// The IK target was slightly out of reach (residual below [`IK_SATURATION_TOL`]); the
    /// closest posture was commanded.
    pub ik_saturated: bool,
}

/// Largest IK residual (m, rad) the controller accepts as "closest reachable posture".
pub const IK_SATURATION_TOL: f64 = 0.01;

/// The control block: owns the planner and the IK workspace; `tick` writes joint
/// references into a caller's buffer.
pub struct Controller<const N: usize> {
    /// The planner.
    pub planner: Planner<N>,
    gains: ControlGains,
    data: KinematicsData,
    base: Vector3<f64>,
    correction: [f64; 2],
    /// The same plan run without corrections: the reference the ZMP stabilizer returns to.
    nominal: Planner<N>,
    /// The stance sole's yaw (rad) when it was first loaded in the current support phase.
    stance_yaw: Option<f64>,
}

impl<const N: usize> Controller<N> {
    /// A controller starting from the IK solution `base` (base position, m) of the plan's
    /// first sample.
    pub fn new(
        model: &RobotModel,
        planner: Planner<N>,
        gains: ControlGains,
        base: Vector3<f64>,
    ) -> Self {
        Controller {
            planner,
            gains,
            data: KinematicsData::new(model),
            base,
            correction: [0.0; 2],
            nominal: planner,
            stance_yaw: None,
        }
    }

    /// The IK target of a planner sample plus a CoM offset (world, m).
    pub fn target(sample: &Sample, com_offset: [f64; 2]) -> IkTarget {
        IkTarget {
            com: Vector3::new(
                sample.com.p[0] + com_offset[0],
                sample.com.p[1] + com_offset[1],
                sample.com.p[2],
            ),
            base_rotation: UnitQuaternion::identity(),
            soles: [0, 1].map(|f| {
                let p = sample.feet[f];
                Isometry3::translation(p[0], p[1], p[2])
            }),
        }
    }

    /// One control period: stabilizers from `feedback`, one planner tick, IK into `q`
    /// (rad, in: last references as the initial guess; out: new references) and the
    /// references' rates into `qd` (rad/s: the planned CoM and foot velocities through the
    /// differential IK, for a servo that damps towards the reference's rate), and the
    /// feedforward joint torques into `tau` (N·m; zero but for the loaded stance leg, which
    /// carries the planned ground reaction force: see [`stance_torques`]).
    pub fn tick(
        &mut self,
        model: &RobotModel,
        feedback: &Feedback,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &mut [f64],
    ) -> Result<Command, ControlError> {
        for (field, got) in [("q", q.len()), ("qd", qd.len()), ("tau", tau.len())] {
            if got != model.nq {
                return Err(ControlError::WrongLength {
                    field,
                    expected: model.nq,
                    got,
                });
            }
        }
        if !feedback.com.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite { field: "com" });
        }
        if self.gains.observer > 0.0 && self.planner.current().support_foot.is_some() {
            let c = ezr_core::spherical::Cartesian {
                p: feedback.com,
                v: feedback.com_velocity,
                a: [0.0; 3],
            };
            self.planner
                .blend_com(&c, self.gains.observer)
                .map_err(ControlError::Plan)?;
        }
        let cur = *self.planner.current();
        // ZMP stabilizer (support only): reference − measured, in the support frame.
        let mut corr = [0.0; 2];
        if let (Some(f), Some(zref), Some(zm)) = (cur.support_foot, cur.zmp, feedback.zmp) {
            if !zm.iter().all(|v| v.is_finite()) {
                return Err(ControlError::NonFinite { field: "zmp" });
            }
            let o = cur.feet[f.index()];
            let g = self.gains.zmp;
            let nominal = self.nominal.current();
            let height = (cur.com.p[2] - o[2]).max(0.1);
            let omega = (self.planner.body().gravity() / height).sqrt();
            for i in 0..2 {
                let dxi =
                    (cur.com.p[i] - nominal.com.p[i]) + (cur.com.v[i] - nominal.com.v[i]) / omega;
                corr[i] = (g.gain * (zref[i] - (zm[i] - o[i])) + (1.0 + g.dcm_gain) * dxi)
                    .clamp(-g.limit, g.limit);
            }
        }
        self.correction = corr;
        let s = *self.planner.advance(corr).map_err(ControlError::Plan)?;
        self.nominal.advance([0.0; 2]).map_err(ControlError::Plan)?;
        // Angular-trajectory stabilizer (support only): in tilt coordinates about the foot.
        let mut off = [0.0; 2];
        if let Some(f) = s.support_foot {
            let o = s.feet[f.index()];
            let z_ref = s.com.p[2] - o[2];
            let z_meas = feedback.com[2] - o[2];
            if z_ref > 0.0 && z_meas > 0.0 {
                let g = self.gains.angular;
                for i in 0..2 {
                    let t_ref = (s.com.p[i] - o[i]) / z_ref;
                    let t_meas = (feedback.com[i] - o[i]) / z_meas;
                    off[i] = z_ref * (g.gain * (t_ref - t_meas)).clamp(-g.limit, g.limit);
                }
            }
        }
        let mut target = Self::target(&s, off);
        if cur.phase != s.phase {
            self.stance_yaw = None;
        }
        if let Some(f) = s.support_foot {
            // Stance: keep the planned CoM relative to the planned foothold, but about the
            // stance sole where it really is (a foot that slipped stays put).
            let planned = s.feet[f.index()];
            let real = feedback.soles[f.index()];
            let measured_yaw = real.rotation.euler_angles().2;
            // The sole's heading is taken once, when it is first loaded: following the live
            // measurement let a foot that twisted on the ground drag the hip-yaw reference
            // with it, a positive feedback that wound the joint up to its limit in running.
            if self.stance_yaw.is_none() && feedback.foot_force[f.index()] >= CONTACT_FORCE {
                self.stance_yaw = Some(measured_yaw);
            }
            let yaw = self.stance_yaw.unwrap_or(measured_yaw);
            let shift = real.translation.vector - Vector3::new(planned[0], planned[1], planned[2]);
            target.com += Vector3::new(shift.x, shift.y, 0.0);
            target.soles[f.index()] = Isometry3::from_parts(
                real.translation,
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            );
            let o = f.other().index();
            target.soles[o].translation.vector += Vector3::new(shift.x, shift.y, 0.0);
            target.soles[o].rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            // Stance: bring the torso back to the world heading (the hip yaw joint absorbs
            // the foot's yaw).
            // The torso towards upright and the world heading, keeping a share of its
            // measured roll and pitch (see `ControlGains::torso_compliance`).
            let keep = self.gains.torso_compliance.clamp(0.0, 1.0);
            let (roll, pitch, _) = feedback.base_rotation.euler_angles();
            target.base_rotation =
                UnitQuaternion::from_euler_angles(keep * roll, keep * pitch, 0.0);
            // Planned support but the foot has not touched down yet (the robot flew higher
            // or longer than planned): reach for the ground under the real CoM instead of
            // pulling the foot up into the planned absorption.
            if feedback.foot_force[f.index()] < CONTACT_FORCE {
                target.com.z = target.com.z.max(feedback.com[2]);
            }
        } else {
            // Flight: the base attitude is free. Solve with the measured one so that the
            // feet are commanded level, and let the feet follow the base's yaw: commanding a
            // world yaw would spin the body the other way (angular momentum is conserved).
            let (_, _, yaw) = feedback.base_rotation.euler_angles();
            target.base_rotation = feedback.base_rotation;
            for sole in &mut target.soles {
                sole.rotation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            }
        }
        // A target a hair out of reach (a leg at full stretch at lift-off) keeps the closest
        // posture the damped Newton reached; anything worse is an error.
        let ik_saturated = match solve(model, &mut self.data, &target, &mut self.base, q) {
            Ok(_) => false,
            Err(IkError::NotConverged { residual, .. }) if residual < IK_SATURATION_TOL => true,
            Err(e) => return Err(ControlError::Ik(e)),
        };
        let v = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
        let mut velocity = IkVelocity {
            com: v(s.com.v),
            soles: [v(s.feet_velocity[0]), v(s.feet_velocity[1])],
        };
        if let Some(f) = s.support_foot {
            velocity.soles[f.index()] = Vector3::zeros();
        }
        rates(model, &mut self.data, &target, &velocity, &self.base, q, qd)
            .map_err(ControlError::Ik)?;
        tau.iter_mut().for_each(|t| *t = 0.0);
        if let (Some(f), Some(z)) = (s.support_foot, s.zmp) {
            if feedback.foot_force[f.index()] >= CONTACT_FORCE {
                // The planned ground reaction force m (a + g), at the planned ZMP.
                let body = self.planner.body();
                let m = body.mass();
                let force = Vector3::new(
                    m * s.com.a[0],
                    m * s.com.a[1],
                    m * (s.com.a[2] + body.gravity()),
                );
                let sole = target.soles[f.index()].translation.vector;
                let point = sole + Vector3::new(z[0], z[1], 0.0);
                stance_torques(model, &self.data, f.index(), &point, &force, tau);
            }
        }
        Ok(Command {
            sample: s,
            com_target: [target.com.x, target.com.y, target.com.z],
            zmp_correction: corr,
            ik_saturated,
        })
    }
}
