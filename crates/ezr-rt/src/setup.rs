//! Set-up from the robot's model: how the robot stands and how large its gaits are, derived
//! from its kinematics, joint limits and mass (not from constants of one robot).
//!
//! [`setup`] computes, once per model:
//! - the **leg length** `L`: hip (the first joint of the leg chain) to sole, legs at the
//!   URDF's zero posture, and the **hip width** (distance between the two hips);
//! - the **foot spacing**: the soles under the hips, but at least [`SOLE_GAP`] apart;
//! - the **reachable CoM heights** in double support (soles flat at that spacing, CoM
//!   centred, torso upright): the highest CoM height at which every leg joint keeps
//!   [`JOINT_MARGIN`] from its limits (`z_top`), and the lowest (`z_bottom`), found by
//!   bisection on the IK;
//! - the **standing CoM height**: `z_top` less [`STAND_CROUCH`]` × L`;
//! - the **start posture**: solved by the IK from a bent-knee guess built from the leg's
//!   own joint axes and limits (which joint is the knee, which way it bends), whatever the
//!   order of the hip joints;
//! - the **dynamic-similarity scale** against the shipped default robot ([`Similarity`]):
//!   gaits and gains scale from it (see [`crate::task::Config::for_robot`]).
//!
//! Where the numbers come from. [`STAND_CROUCH`] and [`FOOT_LIFT`] are the shipped default
//! robot's stance before this module existed (0.765 m, 0.15 m), written as shares of its
//! leg length: a calibration on one robot, applied to every robot by similarity, not tuned
//! on the others (Talos, Romeo and the second shipped robot were measured after they were
//! fixed). [`JOINT_MARGIN`], [`SOLE_GAP`] and [`MIN_FOOT_LIFT`] are design choices (room
//! for the stabilizers, soles that do not touch, a foot that clears the ground), not
//! values adjusted until a check passed. The exponents of [`Similarity`] follow from
//! keeping the Froude number.

use crate::ik::{IkBudget, IkError, IkTarget, solve_within};
use crate::kinematics::{KinematicsData, centroidal_inertia, com, forward, sole_pose};
use crate::robot::RobotModel;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::fmt;

/// Distance every leg joint keeps from both of its limits in the standing postures that
/// bound the reachable CoM heights, rad (about 6°). It leaves room for the stabilizers'
/// corrections and keeps a knee with a zero lower limit out of its straight-leg
/// singularity.
pub const JOINT_MARGIN: f64 = 0.1;

/// Smallest gap between the two soles when standing, m.
pub const SOLE_GAP: f64 = 0.02;

/// How far below its highest reachable CoM height a robot stands, as a share of its leg
/// length: 0.042 L. Dimensionless, the same for every robot (dynamic similarity): the
/// shipped default robot (`L` = 0.80 m, `z_top` = 0.799 m) so stands at 0.765 m, as it
/// did before this set-up existed.
pub const STAND_CROUCH: f64 = 0.042;

/// The swing foot's lift when standing on one leg, as a share of the leg length: 0.15 m on
/// the shipped default robot (`L` = 0.80 m). Lower where the free leg's joints would come
/// nearer than [`JOINT_MARGIN`] to their limits with the torso upright.
pub const FOOT_LIFT: f64 = 0.1875;

/// The least swing-foot lift, as a share of the leg length (4 cm on the default robot): the
/// free foot must clear the ground through the jump's crouch.
pub const MIN_FOOT_LIFT: f64 = 0.05;

/// Leg length of the shipped default robot (`robots/ezr_biped.toml`), m: the reference of
/// [`Similarity`] (a test checks it against the model).
pub const DEFAULT_LEG_LENGTH: f64 = 0.80;

/// Mass of the shipped default robot, kg (a test checks it against the model).
pub const DEFAULT_MASS: f64 = 55.6;

/// Pendulum inertia of the shipped default robot, kg·m²: its composite inertia about the
/// pitch axis through the sole centres, standing ([`Setup::pendulum_inertia`]); the
/// reference of [`Similarity::inertia`] (a test checks it against the model).
pub const DEFAULT_PENDULUM_INERTIA: f64 = 40.178441;

/// Dynamic similarity with the shipped default robot (same Froude number `v² / (g L)`):
/// lengths scale by `length = L / L₀`, times by `time = √length`, speeds by `√length`,
/// masses by `mass = m / m₀`, static torques (gravity loads, torque limits) by
/// `mass × length`.
///
/// Servo gains scale with the load they move, the robot's own [`Setup::pendulum_inertia`]
/// `J` (by `inertia = J / J₀`), so that every robot's servos keep the default robot's
/// closed-loop frequency in units of its own time (`ω = √(kp / J) ∝ 1 / time`) and its
/// damping ratio (`ζ = kd / (2 √(kp J))`): stiffness by `inertia / time²`
/// ([`Similarity::stiffness`]), damping by `inertia / time` ([`Similarity::damping`]).
/// A robot whose inertia scales as `m L²` (a scaled copy) gets `mass × length` and
/// `mass × length × time`; one with more of its mass far from its CoM gets stiffer servos.
/// A gait of the default robot scaled so moves the scaled robot the same way in units of
/// its own size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// `L / L₀`.
    pub length: f64,
    /// `√(L / L₀)`.
    pub time: f64,
    /// `m / m₀`.
    pub mass: f64,
    /// `J / J₀`: the robot's pendulum inertia against the default robot's
    /// ([`DEFAULT_PENDULUM_INERTIA`]).
    pub inertia: f64,
}

impl Similarity {
    /// The identity (the default robot itself).
    pub const ONE: Similarity = Similarity {
        length: 1.0,
        time: 1.0,
        mass: 1.0,
        inertia: 1.0,
    };

    /// The scale of a robot of leg length `leg_length` (m), mass `mass` (kg) and pendulum
    /// inertia `pendulum_inertia` (kg·m², see [`Setup::pendulum_inertia`]).
    pub fn of(leg_length: f64, mass: f64, pendulum_inertia: f64) -> Self {
        let length = leg_length / DEFAULT_LEG_LENGTH;
        Similarity {
            length,
            time: length.sqrt(),
            mass: mass / DEFAULT_MASS,
            inertia: pendulum_inertia / DEFAULT_PENDULUM_INERTIA,
        }
    }

    /// Static torques (torque limits): `mass × length` (torque ∝ m g L).
    pub fn torque(&self) -> f64 {
        self.mass * self.length
    }

    /// Servo stiffness `kp`: `inertia / time²` (the same `ω = √(kp / J)` in units of the
    /// robot's time).
    pub fn stiffness(&self) -> f64 {
        self.inertia / (self.time * self.time)
    }

    /// Servo damping `kd`: `inertia / time` (with [`Similarity::stiffness`], the same
    /// damping ratio `kd / (2 √(kp J))`).
    pub fn damping(&self) -> f64 {
        self.inertia / self.time
    }

    /// A duration `t` (s) of the default robot, scaled and rounded to whole ticks of `dt`
    /// (at least one).
    pub fn duration(&self, t: f64, dt: f64) -> f64 {
        ((t * self.time / dt).round().max(1.0)) * dt
    }
}

/// A leg's joint margin to its limits in a posture.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMargin {
    /// The joint's name.
    pub name: String,
    /// Its angle, rad.
    pub angle: f64,
    /// Its limits, rad.
    pub limits: (f64, f64),
    /// Distance to the nearer limit, rad (negative: beyond it).
    pub margin: f64,
}

/// The set-up of a robot (see the module documentation). Lengths in m, world frame at the
/// start: x forward, y left, z up, the ground at z = 0, the soles centred at
/// `(0, ±foot_y, 0)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Hip to sole with the legs at the zero posture, m (mean of the two legs).
    pub leg_length: f64,
    /// Lateral distance between the hips (the legs' first joints), m.
    pub hip_width: f64,
    /// Half the distance between the sole centres, m.
    pub foot_y: f64,
    /// Highest CoM height standing with every leg joint [`JOINT_MARGIN`] from its limits, m.
    pub z_top: f64,
    /// Lowest such CoM height, m.
    pub z_bottom: f64,
    /// Standing CoM height, m.
    pub z_stand: f64,
    /// The swing foot's lift when standing on one leg, m: [`FOOT_LIFT`]` × leg_length`,
    /// or less where the free leg would not keep [`JOINT_MARGIN`].
    pub foot_lift: f64,
    /// The free-leg joint (`q` index) whose limits keep the lift below [`FOOT_LIFT`]`× L`.
    pub foot_lift_joint: Option<usize>,
    /// Composite inertia of the whole robot standing in [`Setup::posture`] about the
    /// pitch axis (world y) through the sole centres' midpoint, kg·m²: `I_yy + m (x_c² +
    /// z_c²)` with `I_yy` about the CoM and `(x_c, z_c)` the CoM from that point. The
    /// load the leg servos move when the body pitches or crouches over its feet (an
    /// inverted pendulum); the servo gains scale with it ([`Similarity`]).
    pub pendulum_inertia: f64,
    /// Scale against the default robot.
    pub similarity: Similarity,
    /// Standing posture at `z_stand` (double support), rad, `q` order.
    pub posture: Vec<f64>,
    /// Its base position, world, m (body frame upright).
    pub base: Vector3<f64>,
    /// Each leg joint's margin to its limits in that posture, `[left..., right...]`.
    pub margins: Vec<JointMargin>,
}

/// Why a robot cannot be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum SetupError {
    /// The robot cannot stand at any CoM height with its leg joints [`JOINT_MARGIN`] from
    /// their limits (the IK's error at the height tried, with the joint named).
    CannotStand {
        /// The CoM height tried, m.
        z: f64,
        /// The IK's error.
        error: IkError,
        /// The error with the joint named.
        message: String,
    },
    /// The legs' geometry is degenerate: the sole is not below the hip at the zero posture.
    NoLegLength {
        /// The hip-to-sole height found, m.
        leg_length: f64,
    },
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::CannotStand { z, message, .. } => write!(
                f,
                "cannot stand with every leg joint {JOINT_MARGIN} rad from its limits (CoM height {z:.3} m tried): {message}"
            ),
            SetupError::NoLegLength { leg_length } => write!(
                f,
                "the sole is {leg_length:.3} m below the hip at the zero posture: the legs must hang below the hips"
            ),
        }
    }
}
impl std::error::Error for SetupError {}

/// The leg's pitch joints (axis along the body's y at the zero posture) as `(hip, knee,
/// ankle)` `q` indices with the sign of their axis along +y, or `None` when the leg has
/// fewer than three.
fn pitch_joints(
    model: &RobotModel,
    data: &KinematicsData,
    leg: usize,
) -> Option<[(usize, f64); 3]> {
    let hip = hip_position(model, data, leg);
    let sole = sole_pose(model, data, leg).translation.vector;
    let mut pitch = vec![];
    for &qi in &model.legs[leg].q {
        let j = &model.joints[model.q_joints[qi]];
        let Some(axis) = j.axis else { continue };
        let frame = data.link_poses[j.parent] * j.origin;
        let a = frame.rotation * axis.into_inner();
        if a.y.abs() > 0.9 {
            let p = frame.translation.vector;
            pitch.push((qi, a.y.signum(), (p - hip).norm(), (p - sole).norm()));
        }
    }
    if pitch.len() < 3 {
        return None;
    }
    // The knee lies far from both the hip and the sole; the hip pitch is the pitch joint
    // nearest the hip, the ankle pitch the one nearest the sole.
    let knee = pitch
        .iter()
        .max_by(|a, b| a.2.min(a.3).total_cmp(&b.2.min(b.3)))?;
    let hip_p = pitch
        .iter()
        .filter(|p| p.0 != knee.0)
        .min_by(|a, b| a.2.total_cmp(&b.2))?;
    let ankle = pitch
        .iter()
        .filter(|p| p.0 != knee.0 && p.0 != hip_p.0)
        .min_by(|a, b| a.3.total_cmp(&b.3))?;
    Some([(hip_p.0, hip_p.1), (knee.0, knee.1), (ankle.0, ankle.1)])
}

/// World position of a leg's hip: its first joint's frame origin.
fn hip_position(model: &RobotModel, data: &KinematicsData, leg: usize) -> Vector3<f64> {
    let j = &model.joints[model.q_joints[model.legs[leg].q[0]]];
    (data.link_poses[j.parent] * j.origin).translation.vector
}

/// A bent-knee posture (rad, `q` order) from the legs' own axes and limits: each knee bent
/// by `bend` rad in the direction its limits allow most room for (a human knee: the shank
/// turning backwards about +y), hip and ankle pitch by half of it the other way (the sole
/// stays parallel to the pelvis), every other joint at zero; all clamped into the joint
/// limits. Falls back on [`RobotModel::flexed_knees`] for a leg without three pitch joints.
pub fn bent_knees(model: &RobotModel, bend: f64) -> Vec<f64> {
    let mut data = KinematicsData::new(model);
    forward(
        model,
        &mut data,
        &Isometry3::identity(),
        &vec![0.0; model.nq],
    );
    let mut q = vec![0.0; model.nq];
    let fallback = model.flexed_knees(bend);
    let limits = |qi: usize| model.joints[model.q_joints[qi]].limits;
    for leg in 0..2 {
        let Some([(h, sh), (k, sk), (a, sa)]) = pitch_joints(model, &data, leg) else {
            for &qi in &model.legs[leg].q {
                q[qi] = fallback[qi];
            }
            continue;
        };
        // Room for a bend about +y (shank backwards) and about −y, from the knee's limits.
        let (lo, hi) = limits(k);
        let (room_pos, room_neg) = if sk > 0.0 { (hi, -lo) } else { (-lo, hi) };
        let dir = if room_pos >= room_neg { 1.0 } else { -1.0 };
        let theta = dir * bend;
        q[k] = sk * theta;
        q[h] = -sh * theta / 2.0;
        q[a] = -sa * theta / 2.0;
    }
    for (qi, v) in q.iter_mut().enumerate() {
        let (lo, hi) = limits(qi);
        *v = v.clamp(lo, hi);
    }
    q
}

/// The smallest distance of a leg joint to its limits in `q` (rad), and which joint.
fn worst_margin(model: &RobotModel, q: &[f64]) -> (f64, usize) {
    let mut worst = (f64::INFINITY, 0);
    for leg in &model.legs {
        for &qi in &leg.q {
            let (lo, hi) = model.joints[model.q_joints[qi]].limits;
            let m = (q[qi] - lo).min(hi - q[qi]);
            if m < worst.0 {
                worst = (m, qi);
            }
        }
    }
    worst
}

/// The margins of every leg joint in `q`.
pub fn margins(model: &RobotModel, q: &[f64]) -> Vec<JointMargin> {
    let names = model.joint_names();
    model
        .legs
        .iter()
        .flat_map(|l| l.q.iter())
        .map(|&qi| {
            let limits = model.joints[model.q_joints[qi]].limits;
            JointMargin {
                name: names[qi].clone(),
                angle: q[qi],
                limits,
                margin: (q[qi] - limits.0).min(limits.1 - q[qi]),
            }
        })
        .collect()
}

/// The double-support standing target at CoM height `z` with the soles at `±foot_y`.
pub fn standing_target(foot_y: f64, z: f64) -> IkTarget {
    IkTarget {
        com: Vector3::new(0.0, 0.0, z),
        base_rotation: UnitQuaternion::identity(),
        soles: [
            Isometry3::translation(0.0, foot_y, 0.0),
            Isometry3::translation(0.0, -foot_y, 0.0),
        ],
    }
}

/// Solve the standing posture at height `z` from `q` (in/out) and `base` (in/out):
/// `Ok(worst margin)` when the IK converges, with the leg joint nearest its limit.
fn stand_at(
    model: &RobotModel,
    data: &mut KinematicsData,
    foot_y: f64,
    z: f64,
    base: &mut Vector3<f64>,
    q: &mut [f64],
) -> Result<(f64, usize), IkError> {
    let mut budget = IkBudget::OFFLINE;
    solve_within(
        model,
        data,
        &standing_target(foot_y, z),
        base,
        q,
        &mut budget,
    )?;
    Ok(worst_margin(model, q))
}

/// The highest lift of the left foot, from [`MIN_FOOT_LIFT`] to [`FOOT_LIFT`] (shares of
/// `leg_length`), at which the robot stands on its right foot (CoM above it at `z_stand`,
/// torso upright) with every joint of the free leg [`JOINT_MARGIN`] from its limits
/// (bisection to 1 mm; the least lift when none keeps them: the plan's feasibility check
/// then names the joint). With the lift, the `q` index of the free-leg joint that keeps it
/// below [`FOOT_LIFT`] (`None` when it is not limited).
fn lift(
    model: &RobotModel,
    data: &mut KinematicsData,
    foot_y: f64,
    z_stand: f64,
    leg_length: f64,
    posture: &[f64],
    base: Vector3<f64>,
) -> (f64, Option<usize>) {
    // The free leg's joint nearest its limit at lift `h`, or `None` when the margins hold.
    let mut limiting = |h: f64, q: &mut Vec<f64>, b: &mut Vector3<f64>| -> Option<usize> {
        let mut t = standing_target(foot_y, z_stand);
        t.com.y = -foot_y;
        t.soles[0].translation.vector.z = h;
        let mut budget = IkBudget::OFFLINE;
        let solved = solve_within(model, data, &t, b, q, &mut budget);
        if let Err(IkError::JointLimit { joint, .. }) = solved {
            return model.joints[joint].q_index;
        }
        // The free (left) leg's joints come first in `margins`, in its `q` order.
        let free = margins(model, q);
        let (k, worst) = free[..6]
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.margin.total_cmp(&b.1.margin))?;
        (solved.is_err() || worst.margin < JOINT_MARGIN).then_some(model.legs[0].q[k])
    };
    let mut keeps = |h: f64, q: &mut Vec<f64>, b: &mut Vector3<f64>| limiting(h, q, b).is_none();
    let top = FOOT_LIFT * leg_length;
    let (mut q, mut b) = (posture.to_vec(), base);
    if keeps(top, &mut q, &mut b) {
        return (top, None);
    }
    let (mut ok, mut bad) = (MIN_FOOT_LIFT * leg_length, top);
    while bad - ok > 1e-3 {
        let h = 0.5 * (ok + bad);
        let (mut q, mut b) = (posture.to_vec(), base);
        if keeps(h, &mut q, &mut b) {
            ok = h;
        } else {
            bad = h;
        }
    }
    let (mut q, mut b) = (posture.to_vec(), base);
    (ok, limiting(bad, &mut q, &mut b))
}

/// The robot's set-up (see the module documentation).
pub fn setup(model: &RobotModel) -> Result<Setup, SetupError> {
    let mut data = KinematicsData::new(model);
    let zero = vec![0.0; model.nq];
    forward(model, &mut data, &Isometry3::identity(), &zero);
    let hips = [0, 1].map(|l| hip_position(model, &data, l));
    let soles = [0, 1].map(|l| sole_pose(model, &data, l).translation.vector);
    let leg_length = 0.5 * ((hips[0].z - soles[0].z) + (hips[1].z - soles[1].z));
    if !(leg_length > 0.0) {
        return Err(SetupError::NoLegLength { leg_length });
    }
    let hip_width = (hips[0].y - hips[1].y).abs();
    let widths = [0, 1].map(|l| model.legs[l].sole_size[1]);
    let foot_y = (0.5 * hip_width).max(0.25 * (widths[0] + widths[1]) + 0.5 * SOLE_GAP);
    // The CoM height at the zero posture bounds the reach from above (a straight leg).
    let z_zero = com(model, &data).z - 0.5 * (soles[0].z + soles[1].z);
    let guess = bent_knees(model, 0.6);
    let named = |z: f64, error: IkError| SetupError::CannotStand {
        z,
        message: error.named(model).to_string(),
        error,
    };
    // A first height the robot can stand at: the CoM at 90 %, 80 %, 95 % or 70 % of its
    // straight-leg height (the error of the last one tried is reported).
    let mut first = Err(named(0.7 * z_zero, IkError::NonFinite { field: "com" }));
    for share in [0.9, 0.8, 0.95, 0.7] {
        let z = share * z_zero;
        let (mut qz, mut bz) = (guess.clone(), Vector3::new(0.0, 0.0, z_zero));
        match stand_at(model, &mut data, foot_y, z, &mut bz, &mut qz) {
            Ok((m, _)) if m >= JOINT_MARGIN => {
                first = Ok((z, qz, bz));
                break;
            }
            Ok((_, qi)) => {
                let j = model.q_joints[qi];
                let (lower, upper) = model.joints[j].limits;
                let e = IkError::JointLimit {
                    joint: j,
                    residual: 0.0,
                    iterations: 0,
                    value: qz[qi],
                    lower,
                    upper,
                };
                first = Err(named(z, e));
            }
            Err(e) => first = Err(named(z, e)),
        }
    }
    let (z_mid, q, base) = first?;
    let (q_mid, base_mid) = (q.clone(), base);
    // Bisection for the highest and the lowest height with the margins kept, each trial
    // warm-started from the last posture that kept them.
    let mut bound = |towards: f64| {
        let (mut ok, mut bad) = (z_mid, towards);
        let (mut q_ok, mut b_ok) = (q_mid.clone(), base_mid);
        for _ in 0..30 {
            let z = 0.5 * (ok + bad);
            let (mut qz, mut bz) = (q_ok.clone(), b_ok);
            match stand_at(model, &mut data, foot_y, z, &mut bz, &mut qz) {
                Ok((m, _)) if m >= JOINT_MARGIN => {
                    ok = z;
                    q_ok = qz;
                    b_ok = bz;
                }
                _ => bad = z,
            }
        }
        ok
    };
    let z_top = bound(z_zero);
    let z_bottom = bound(0.0);
    let z_stand = (z_top - STAND_CROUCH * leg_length).max(z_bottom);
    let mut posture = q_mid;
    let mut base = base_mid;
    stand_at(model, &mut data, foot_y, z_stand, &mut base, &mut posture)
        .map_err(|e| named(z_stand, e))?;
    let margins = margins(model, &posture);
    let (foot_lift, foot_lift_joint) = lift(
        model, &mut data, foot_y, z_stand, leg_length, &posture, base,
    );
    forward(
        model,
        &mut data,
        &Isometry3::translation(base.x, base.y, base.z),
        &posture,
    );
    let c = com(model, &data);
    let i_yy = centroidal_inertia(model, &data)[(1, 1)];
    let pendulum_inertia = i_yy + model.mass * (c.x * c.x + c.z * c.z);
    let similarity = Similarity::of(leg_length, model.mass, pendulum_inertia);
    Ok(Setup {
        leg_length,
        hip_width,
        foot_y,
        z_top,
        z_bottom,
        z_stand,
        foot_lift,
        foot_lift_joint,
        pendulum_inertia,
        similarity,
        posture,
        base,
        margins,
    })
}
