//! The job the servo loop runs: which gait, planned for which robot, from which posture,
//! with which control and servo gains. Shared by the in-process simulation (`ezr-sim`) and
//! the real-time loop ([`crate::servo`]): both start from the same [`Start`].
//!
//! World frame: x forward, y left, z up, the ground at z = 0; the stance foot of the first
//! support is the right foot at y = −[`Stance::foot_y`] (the robot's set-up:
//! [`crate::setup`]).

use crate::control::{ControlGains, Controller};
use crate::ik::{IkBudget, IkError, IkVelocity, rates, solve, solve_ignoring_limits};
use crate::kinematics::{KinematicsData, forward, rigid_body};
use crate::momentum::{Attitude, Feedforward};
use crate::robot::RobotModel;
use crate::setup::{Setup, SetupError, Similarity, bent_knees, setup};
use ezr_core::angular::AngularVelocityModel;
use ezr_core::gait::{RunError, RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr_core::plan::{Foot, PhaseLabel, Plan};
use ezr_core::sequencer::{
    CommandTimeline, GaitCommand, JumpShape, MAX_COMMANDS, SequencerParams, plan_timeline,
};
use ezr_core::zmp_reference::SupportPolygon;
use ezr_core::{Planner, RigidBody, Sample};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::fmt;

/// Phases a scenario's plan may hold: [`ezr_core::gait::GAIT_PHASES`] (the capacity of
/// every front end's fixed gaits: a run has 1 to
/// [`MAX_STRIDES`](ezr_core::gait::MAX_STRIDES) strides here as in Python) and 64 more
/// for [`Scenario::Commands`]: the example timeline plans 66 phases on the shipped robot
/// (three stands, a shift and a push-off, 27 strides, a landing and two stands), and with
/// two jumps after it more than 96 on the second robot (its strides are shorter).
pub const PLAN_PHASES: usize = ezr_core::gait::GAIT_PHASES + 32;

/// Joint position servo: `τ = kp (q_ref − q) + kd (f q̇_ref − q̇) + τ_ff`, clamped to
/// ±`max_torque`, with `f` the [`ServoGains::rate_feedforward`] share.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoGains {
    /// Stiffness, N·m/rad.
    pub kp: f64,
    /// Damping, N·m·s/rad.
    pub kd: f64,
    /// Torque limit, N·m.
    pub max_torque: f64,
    /// Share (0 to 1) of the reference's rate that the damping tracks: 1 damps towards the
    /// reference's motion (no lag behind a moving reference), 0 towards rest (a damper that
    /// also absorbs impacts, but lags by `kd / kp` seconds).
    pub rate_feedforward: f64,
}

impl ServoGains {
    /// The gains `share` (0 to 1, clamped) of the way from `self` to `other`: each of
    /// `kp`, `kd`, `max_torque` and `rate_feedforward` interpolated linearly.
    pub fn towards(&self, other: &ServoGains, share: f64) -> ServoGains {
        let w = if share.is_finite() {
            share.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mix = |a: f64, b: f64| a + w * (b - a);
        ServoGains {
            kp: mix(self.kp, other.kp),
            kd: mix(self.kd, other.kd),
            max_torque: mix(self.max_torque, other.max_torque),
            rate_feedforward: mix(self.rate_feedforward, other.rate_feedforward),
        }
    }
}

impl Default for ServoGains {
    /// Stiff servos of a human-scale robot: 20000 N·m/rad, 200 N·m·s/rad, 400 N·m, damping
    /// towards the reference's rate.
    fn default() -> Self {
        ServoGains {
            kp: 20000.0,
            kd: 200.0,
            max_torque: 400.0,
            rate_feedforward: 1.0,
        }
    }
}

/// How the robot stands and the scale of its gaits: from [`crate::setup::setup`] in
/// [`Config::for_robot`], the default robot's in [`Config::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stance {
    /// Half the distance between the sole centres, m.
    pub foot_y: f64,
    /// Standing CoM height above the soles, m (also the run's nominal height and the
    /// jumps' lift-off height).
    pub z_stand: f64,
    /// The free foot's lift when standing on one leg, m.
    pub foot_lift: f64,
    /// The free-leg joint (`q` index) whose limits keep the lift lower than the scaled
    /// default, if one does ([`Setup::foot_lift_joint`]).
    pub foot_lift_joint: Option<usize>,
    /// Sole length and width, m (the plans' support polygon).
    pub sole: [f64; 2],
    /// Scale of the gaits against the default robot's.
    pub similarity: Similarity,
}

impl Stance {
    /// The shipped default robot's (what [`crate::setup::setup`] computes for it).
    pub const DEFAULT: Stance = Stance {
        foot_y: 0.09,
        z_stand: 0.765,
        foot_lift: 0.15,
        foot_lift_joint: None,
        sole: [0.22, 0.12],
        similarity: Similarity::ONE,
    };

    /// From a robot's set-up.
    pub fn of(model: &RobotModel, s: &Setup) -> Stance {
        let legs = &model.legs;
        Stance {
            foot_y: s.foot_y,
            z_stand: s.z_stand,
            foot_lift: s.foot_lift,
            foot_lift_joint: s.foot_lift_joint,
            sole: [
                legs[0].sole_size[0].min(legs[1].sole_size[0]),
                legs[0].sole_size[1].min(legs[1].sole_size[1]),
            ],
            similarity: s.similarity,
        }
    }

    /// The polygon the plans keep their ZMP in (support frame: centred on the sole): the
    /// sole less `margin` (m) on every side, so that a correction of up to `margin` on
    /// each axis (the ZMP stabilizer's limit, [`crate::control::ZmpStabilizer::limit`])
    /// still commands a ZMP on the sole. The margin is cut to a quarter of each side (at
    /// least the middle half of the sole is planned on) and a negative or NaN one is 0.
    ///
    /// Planned on the whole sole, a run's deadbeat stride correction ramped its ZMP to
    /// within 5-10 mm of the sole's outer edge before every lift-off (the robot lifts off
    /// with 20-35 mm/s more sideways speed than planned, and the next touchdown's
    /// correction takes it out in one stride): the foot rolled onto that edge in 5.5 % of
    /// the shipped robot's stance (3.4 % the second robot's) with the run's default control.
    /// With the margin the ramp stops at it, the rest of the correction is left to the next
    /// strides' foot placement, and the run tips in 0.5 % and 0.7 % of its stance (Talos
    /// 1.7 %; 0.4, 0.6 and 1.1 % since its landing servos release over `kd / kp`,
    /// [`Config::landing_release`]; 0.8, 0.9 and 0.2 % since its start in the air has the
    /// plan's angular momentum, [`prepare`]), its ZMP and CoM errors within 0.1 mm. (Measured first with the run's
    /// re-shoot still on: 6.7, 4.7 and 3.7 % → 0.7, 0.7 and 1.8 %.) The jumps and hops,
    /// whose ZMP stays near the sole's centre, do not change.
    pub fn plan_polygon(&self, margin: f64) -> SupportPolygon {
        let m = |side: f64| {
            if margin > 0.0 {
                margin.min(0.25 * side)
            } else {
                0.0
            }
        };
        let (mx, my) = (m(self.sole[0]), m(self.sole[1]));
        let p = self.polygon();
        SupportPolygon {
            x_min: p.x_min + mx,
            x_max: p.x_max - mx,
            y_min: p.y_min + my,
            y_max: p.y_max - my,
        }
    }

    /// The sole as a support polygon (support frame: centred on the sole).
    pub fn polygon(&self) -> SupportPolygon {
        SupportPolygon {
            x_min: -0.5 * self.sole[0],
            x_max: 0.5 * self.sole[0],
            y_min: -0.5 * self.sole[1],
            y_max: 0.5 * self.sole[1],
        }
    }
}

/// Which gait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// The paper's one-legged vertical jump: T_f = 0.12 s, T_s = 0.75 s, 5 cycles.
    Jump,
    /// Hopping in place: repeated one-legged hops with a short support.
    Hop,
    /// A 10-stride run.
    Run,
    /// Commanded gaits from standing on both feet: [`Config::commands`] (stand, run at a
    /// speed, stop), planned whole by the gait sequencer
    /// ([`plan_timeline`]) with the run's stride.
    Commands,
}

impl Scenario {
    /// Whether the scenario runs strides whose supports restart from the measured
    /// touchdown (a run, commanded gaits): the run's control settings ([`Config::new`]).
    pub fn is_running(self) -> bool {
        matches!(self, Scenario::Run | Scenario::Commands)
    }
}

/// The shipped example timeline (the commanded-gaits issue's): stand 1 s, run at 1.0 m/s,
/// at 4 s at 1.5 m/s turning left at 0.3 rad/s, at 8 s stop and stand, at 11.5 s jump
/// twice on one leg (0.12 s flights, the paper's) and stand again. (The jump waits for the stop to settle: 3.4 s on the shipped robot; each 0.2 s
/// of standing after that is a phase of the plan.)
pub const EXAMPLE_COMMANDS: [(f64, GaitCommand); 5] = [
    (0.0, GaitCommand::Stand),
    (
        1.0,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        },
    ),
    (
        4.0,
        GaitCommand::Run {
            speed: 1.5,
            yaw_rate: 0.3,
            lateral_speed: 0.0,
        },
    ),
    (8.0, GaitCommand::Stand),
    (
        11.5,
        GaitCommand::Jump {
            flight_time: 0.12,
            count: 2,
        },
    ),
];

/// `timeline` with its run speeds (forward and lateral) and its flight times times
/// `factor` (its times kept):
/// [`Config::scaled`] gives a robot the example at the shipped robot's Froude number
/// (speeds and durations × `√λ`).
pub fn scaled_timeline(timeline: &CommandTimeline, factor: f64) -> CommandTimeline {
    let mut t = CommandTimeline::new();
    for &(at, c) in timeline.commands() {
        let c = match c {
            // Times × factor: rates ÷ factor.
            GaitCommand::Run {
                speed,
                yaw_rate,
                lateral_speed,
            } => GaitCommand::Run {
                speed: speed * factor,
                yaw_rate: yaw_rate / factor,
                lateral_speed: lateral_speed * factor,
            },
            GaitCommand::Jump { flight_time, count } => GaitCommand::Jump {
                flight_time: flight_time * factor,
                count,
            },
            GaitCommand::Hop { flight_time, count } => GaitCommand::Hop {
                flight_time: flight_time * factor,
                count,
            },
            c => c,
        };
        // The same number of commands, in the same order.
        let _ = t.push(at, c);
    }
    t
}

/// [`EXAMPLE_COMMANDS`] as a timeline.
pub fn example_timeline() -> CommandTimeline {
    let mut t = CommandTimeline::new();
    for (at, c) in EXAMPLE_COMMANDS {
        // Five commands in order: within the capacity and the ordering.
        let _ = t.push(at, c);
    }
    t
}

/// Which planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    /// EZR with the robot's composite inertia (angular-momentum rate included), the body's
    /// angular velocity from the twist-free tilt (bounded at the vertical: see
    /// [`AngularVelocityModel::TwistFree`]).
    Ezr,
    /// EZR with the paper's angular velocity, eq. (7) ([`AngularVelocityModel::Paper`]:
    /// the body yaws with the azimuth).
    EzrPaper,
    /// The baseline: the same planner with a point mass (L̇ = 0).
    PointMass,
    /// ZMP resolution with the whole-body angular momentum of the planned motion: the
    /// point mass's CoM and feet, and as the plan's ZMP the one that whole-body motion has
    /// (the legs' and swing foot's `L̇` from the IK of the plan, [`crate::momentum`]); the
    /// ZMP stabilizer corrects deviations from that ZMP.
    WholeBody,
}

impl PlannerKind {
    /// The body's angular-velocity model of the plan (the point mass has no rotation: the
    /// default, which its zero inertia makes irrelevant).
    pub fn angular_velocity(self) -> AngularVelocityModel {
        match self {
            PlannerKind::EzrPaper => AngularVelocityModel::Paper,
            PlannerKind::Ezr | PlannerKind::PointMass | PlannerKind::WholeBody => {
                AngularVelocityModel::TwistFree
            }
        }
    }
}

/// The run's shape (the rest of [`RunParams`] follows the robot: CoM height, lateral
/// distance between the feet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunShape {
    /// Number of strides (1 to [`MAX_STRIDES`](ezr_core::gait::MAX_STRIDES)).
    pub strides: usize,
    /// Distance between consecutive footholds, m (≥ 0).
    pub stride_length: f64,
    /// Support time per stride, s (> 0, a whole number of ticks).
    pub support_time: f64,
    /// Flight time per stride, s (> 0, a whole number of ticks). `strides × (support_time
    /// + flight_time)` is at most [`MAX_DURATION`](ezr_core::plan::MAX_DURATION).
    pub flight_time: f64,
}

impl Default for RunShape {
    /// [`RunParams::default`]'s: 10 strides of 0.30 m, 0.20 s support, 0.08 s flight
    /// (1.07 m/s). Measured on both robots: strides of 0.20-0.35 m, supports of
    /// 0.18-0.24 s and flights of 0.06 s pass every check too; 0.10 s flights land 21-23 ms
    /// early.
    fn default() -> Self {
        let d = RunParams::default();
        RunShape {
            strides: d.strides,
            stride_length: d.stride_length,
            support_time: d.support_time,
            flight_time: d.flight_time,
        }
    }
}

impl RunShape {
    /// [`RunShape::default`] scaled to a robot by dynamic similarity: strides by
    /// `length`, times by `time` (rounded to ticks of `dt`).
    pub fn scaled(sim: &Similarity, dt: f64) -> RunShape {
        let d = RunShape::default();
        RunShape {
            strides: d.strides,
            stride_length: d.stride_length * sim.length,
            support_time: sim.duration(d.support_time, dt),
            flight_time: sim.duration(d.flight_time, dt),
        }
    }

    /// This shape with the values given replacing its own, for `scenario`. Any value given
    /// for a scenario other than [`Scenario::Run`] is refused: `Err` holds its field name
    /// (`"strides"`, `"stride_length"`, `"support_time"` or `"flight_time"`). The values
    /// themselves are checked by the gait builder when the run is planned.
    pub fn with(
        self,
        scenario: Scenario,
        strides: Option<usize>,
        stride_length: Option<f64>,
        support_time: Option<f64>,
        flight_time: Option<f64>,
    ) -> Result<RunShape, &'static str> {
        let given = [
            ("strides", strides.is_some()),
            ("stride_length", stride_length.is_some()),
            ("support_time", support_time.is_some()),
            ("flight_time", flight_time.is_some()),
        ];
        if scenario != Scenario::Run {
            if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
                return Err(name);
            }
        }
        Ok(RunShape {
            strides: strides.unwrap_or(self.strides),
            stride_length: stride_length.unwrap_or(self.stride_length),
            support_time: support_time.unwrap_or(self.support_time),
            flight_time: flight_time.unwrap_or(self.flight_time),
        })
    }

    /// The run's parameters at control period `dt` for a robot standing as `stance`: the
    /// feet `2 foot_y` apart, the CoM at `z_stand`, the swing foot's lift and the
    /// touchdown speed of [`RunParams::default`] scaled by dynamic similarity, the ZMP kept
    /// `margin` (m) inside the sole ([`Stance::plan_polygon`]).
    fn params(&self, dt: f64, stance: &Stance, margin: f64) -> RunParams {
        let d = RunParams::default();
        let sim = &stance.similarity;
        RunParams {
            dt,
            lateral_offset: 2.0 * stance.foot_y,
            z_nominal: stance.z_stand,
            strides: self.strides,
            stride_length: self.stride_length,
            support_time: self.support_time,
            flight_time: self.flight_time,
            foot_height: d.foot_height * sim.length,
            touchdown_speed: d.touchdown_speed * sim.time,
            sole: stance.plan_polygon(margin),
            ..d
        }
    }

    /// Check the shape and the control period `dt` (s) without a robot, before anything
    /// is planned or simulated: `strides` 1 to
    /// [`MAX_STRIDES`](ezr_core::gait::MAX_STRIDES), each time within its cap, the run's
    /// duration within [`MAX_DURATION`](ezr_core::plan::MAX_DURATION) and its
    /// samples within [`MAX_SAMPLES`](ezr_core::plan::MAX_SAMPLES). The error names the
    /// parameter and its allowed range. Whether the robot can run it is found when the
    /// run is planned ([`prepare`]).
    // RunError is large for its `Plan(PlanError::Full { rejected })` variant (the phase
    // handed back), which this check never returns; the others are small.
    #[allow(clippy::result_large_err)]
    pub fn check(&self, dt: f64) -> Result<(), RunError> {
        // The margin does not enter the counts and times checked here.
        // The fixed gaits' capacity (1 to MAX_STRIDES strides, as in Python), not the
        // larger PLAN_PHASES that command timelines need.
        self.params(dt, &Stance::DEFAULT, 0.0)
            .check(ezr_core::gait::GAIT_PHASES)
    }
}

/// A scenario run's settings. (The measured figures in their docs: see the note on
/// [`ControlGains`].)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The gait.
    pub scenario: Scenario,
    /// The run's shape ([`Scenario::Run`]; [`Scenario::Commands`] takes its support and
    /// flight times).
    pub run: RunShape,
    /// The commands of [`Scenario::Commands`] (default [`EXAMPLE_COMMANDS`], its speeds
    /// scaled by `√λ` in [`Config::scaled`]: the same Froude number on every robot).
    pub commands: CommandTimeline,
    /// How long [`Scenario::Commands`] plans past its last command, s (default 4 s,
    /// scaled by `√λ`: a stop from 1.5 m/s decelerates, lands and settles between the feet
    /// in about 2.5 s).
    pub commands_settle: f64,
    /// The planner.
    pub planner: PlannerKind,
    /// Stabilizer gains.
    pub control: ControlGains,
    /// Joint servos.
    pub servo: ServoGains,
    /// Softer servos of the stance leg for the first [`Config::landing_time`] seconds after
    /// each planned touchdown (absorbs the impact instead of bouncing), and of any other leg
    /// whose foot is on the ground (a foot still loaded after its planned lift-off, or one
    /// that touches down early).
    pub landing_servo: ServoGains,
    /// Duration of the landing servo gains, s.
    pub landing_time: f64,
    /// Time over which the stance leg's servos return from the landing gains to the
    /// normal ones after [`Config::landing_time`], s (≥ 0; 0 switches at once): the share
    /// of the landing gains falls along a smoothstep. Switched at once, the stiffness
    /// rose fivefold in one tick on a leg with the landing's position error, a torque step
    /// that threw the centre of pressure across the sole 0.1-0.2 s after each touchdown.
    /// Measured (`ablation` example, default control, ZMP error RMS mm and tipping, at 0
    /// → equal to `landing_time`): the hop 15.9 → 11.2 mm and 0.5 → 0.1 % (shipped robot),
    /// 14.0 → 8.2 and 0.7 → 0.1 % (second robot), 14.8 → 10.8 and 0.6 → 0.2 % (Talos); the
    /// jump 12.9 → 11.5, 10.4 → 9.5, 9.9 → 9.0. The price: the hop's CoM error rises by
    /// 1.4, 1.6 and −0.2 mm (a softer push-off) and its touchdowns come up to 4 ms earlier.
    ///
    /// The run's is the normal servos' own time constant `kd / kp` (10 ms on the default
    /// robot, scaled like every time): the time in which a servo takes up a position error,
    /// so the gains change no faster than the servo acts. Switched at once, as it was, a
    /// single tick at the switch threw the centre of pressure to the heel in most of
    /// Talos's stances. Measured (ZMP error RMS mm, tipping; at once → `kd / kp`): shipped
    /// 13.6, 0.5 % → 13.1, 0.4 %; second 11.0, 0.7 % → 10.2, 0.6 %; Talos 17.6, 1.7 % →
    /// 16.0, 1.1 % (the CoM errors within 0.1 mm; before the run's start had the plan's
    /// angular momentum, [`prepare`]). A release as long as the landing time
    /// leaves the run's 0.2 s stance soft throughout: 17.7 mm, 6.4 % (shipped). The jumps
    /// and the hops keep the longer one: at `kd / kp` their ZMP errors rise (the shipped
    /// robot's jump 4.7 → 6.9 mm, hop 5.2 → 8.9).
    pub landing_release: f64,
    /// How far inside the sole the plans keep their ZMP, m ([`Stance::plan_polygon`]):
    /// the ZMP stabilizer's limit ([`crate::control::ZmpStabilizer::limit`]), so that its
    /// largest correction still commands a ZMP on the sole.
    pub sole_margin: f64,
    /// Control and physics period, s.
    pub dt: f64,
    /// How the robot stands and the scale of its gaits.
    pub stance: Stance,
    /// The torso's roll and pitch in support (see [`Torso`]).
    pub torso: Torso,
    /// [`Scenario::Commands`] only: the gait is designed while it runs, from commands that
    /// arrive at any tick ([`crate::control::Controller::command`], the loop's gait command
    /// service), instead of planned from [`Config::commands`] before the first tick (see
    /// [`crate::commanded`]). The torso is then balanced tick by tick
    /// ([`Torso::Causal`], also for [`Torso::Balanced`], which needs the whole plan), or
    /// upright; the joint ranges are not checked ahead (no plan to check).
    pub live: bool,
}

impl Config {
    /// Defaults for a scenario on `model`: EZR, 1 kHz, the robot's set-up
    /// ([`crate::setup::setup`]: stance, foot spacing, CoM height), and the default robot's
    /// gait and gains scaled by dynamic similarity ([`Similarity`], `λ = L / L₀`,
    /// `μ = m / m₀`):
    ///
    /// | setting | scales by |
    /// |---|---|
    /// | run stride length, swing-foot height, jump crouch depth and foot clearance, ZMP and force-control limits | `λ` |
    /// | run support and flight times, jump and hop phase times, landing time and release, force-control rate and time constant | `√λ` (whole ticks) |
    /// | run touchdown speed | `√λ` |
    /// | servo torque limit | `μ λ` (torque ∝ m g L) |
    /// | servo stiffness `kp` (normal and landing) | `ι / λ`, `ι = J / J₀` |
    /// | servo damping `kd` (normal and landing) | `ι / √λ` |
    ///
    /// `J` is the robot's pendulum inertia ([`Setup::pendulum_inertia`]: the standing
    /// body's composite inertia about the pitch axis through its soles): the servos keep
    /// the default robot's closed-loop frequency `√(kp / J)` in units of the robot's own
    /// time, and its damping ratio `kd / (2 √(kp J))` (see [`Similarity`]). For a scaled
    /// copy (`J ∝ m L²`) these are `μ λ` and `μ λ √λ`. Dimensionless gains (ZMP, angular,
    /// compliance, swing feedback) are the same for every robot. Two settings are derived
    /// from the robot's standing height instead of scaled: the foot torque control's leak
    /// and the angular stabilizer's integral time, both the standing pendulum's time
    /// constant `√(z_stand / g)`. Explicit settings made on the returned value override
    /// all this.
    pub fn for_robot(scenario: Scenario, model: &RobotModel) -> Result<Self, SetupError> {
        Self::for_robot_at(scenario, model, Self::new(scenario).dt)
    }

    /// [`Config::for_robot`] at control period `dt` (s): the scaled times are whole ticks
    /// of `dt`.
    pub fn for_robot_at(
        scenario: Scenario,
        model: &RobotModel,
        dt: f64,
    ) -> Result<Self, SetupError> {
        let s = setup(model)?;
        Ok(Self::scaled(scenario, Stance::of(model, &s), dt))
    }

    /// How long [`Scenario::Commands`] plans at most, s: to the last command, then
    /// [`commands_settle`](Self::commands_settle), and after a last command to jump or hop
    /// the bound of its jumps ([`SequencerParams::jumps_duration`]). The plan ends sooner
    /// once the robot stands settled.
    pub fn commands_duration(&self) -> f64 {
        let extra = self
            .commands
            .commands()
            .last()
            .map_or(0.0, |(_, c)| sequencer_params(self).jumps_duration(c));
        (self.commands.last_time() + self.commands_settle + extra).min(ezr_core::plan::MAX_DURATION)
    }

    /// The defaults scaled to a robot standing as `stance`, at control period `dt` (s)
    /// (see [`Config::for_robot`]).
    pub fn scaled(scenario: Scenario, stance: Stance, dt: f64) -> Self {
        let mut c = Self::new(scenario);
        c.dt = dt;
        let sim = stance.similarity;
        c.stance = stance;
        c.run = RunShape::scaled(&sim, c.dt);
        for g in [&mut c.servo, &mut c.landing_servo] {
            g.kp *= sim.stiffness();
            g.kd *= sim.damping();
            g.max_torque *= sim.torque();
        }
        c.landing_time = sim.duration(c.landing_time, c.dt);
        if c.landing_release > 0.0 {
            c.landing_release = sim.duration(c.landing_release, c.dt);
        }
        // The foot torque control from the robot (see `FootTorqueControl`); a periodic
        // gait's is deadbeat from touchdown (see `Config::new`).
        c.commands_settle = sim.duration(c.commands_settle, c.dt);
        c.commands = scaled_timeline(&c.commands, sim.time);
        // A support entered from a stand keeps the jump's (see `ControlGains::rest_foot`).
        for (foot, periodic) in [
            (&mut c.control.foot, scenario.is_running()),
            (&mut c.control.rest_foot, false),
        ] {
            if periodic {
                deadbeat_from_touchdown(foot, c.dt);
            } else {
                if foot.rate > 0.0 && c.servo.kd > 0.0 {
                    foot.rate = c.servo.kp / c.servo.kd;
                }
                foot.after_touchdown = c.landing_time;
            }
        }
        let pendulum = (c.stance.z_stand / ezr_core::body::STANDARD_GRAVITY).sqrt();
        c.control.foot.time_constant = pendulum;
        c.control.rest_foot.time_constant = pendulum;
        c.control.angular.integral_time = pendulum;
        c.control.rest_angular.integral_time = pendulum;
        c.control.foot.limit = c.servo.max_torque;
        c.control.rest_foot.limit = c.servo.max_torque;
        c.control.zmp.limit *= sim.length;
        c.sole_margin = c.control.zmp.limit;
        c.control.force.limit *= sim.length;
        c.control.force.rate *= sim.time;
        c.control.force.time_constant *= sim.time;
        // The stand's load split: the servos' stiffness and own time constant `kd / kp`
        // (see `StandSplit`), its leak and limit scaled.
        let split = &mut c.control.stand_split;
        split.servo_kp = c.servo.kp;
        if split.time_constant > 0.0 && c.servo.kp > 0.0 {
            split.time_constant = c.servo.kd / c.servo.kp;
        }
        split.leak *= sim.time;
        split.limit *= sim.length;
        c
    }

    /// Defaults for a scenario on the default robot: EZR, default gains, 1 kHz.
    ///
    /// The run (a periodic gait: each support phase restarts from the measured CoM,
    /// [`ControlGains::touchdown_reset`], and each flight from the measured lift-off,
    /// [`ControlGains::liftoff_placement`]) differs in four settings. Three follow from
    /// that (none from a sweep); the fourth, the landing servos' release, is the servos'
    /// own time constant:
    /// - Its foot torque control acts from touchdown and is deadbeat: `rate = 1 / dt`, so
    ///   each tick's ankle torque adds the whole `F_z` × CoP error (the integration step is
    ///   capped at one). The CoM error a stance can build is undone at the next touchdown,
    ///   so the centre of pressure can follow the plan's ZMP as tightly as the servos let
    ///   it; in a jump or a hop nothing restarts the plan and the same setting lets the CoM
    ///   drift (the shipped robot's jump 4.7 / 3.7 → 27.1 / 13.7 mm ZMP / CoM error RMS,
    ///   measured before the angular stabilizer's integral).
    /// - Its angular-trajectory stabilizer is off: the restart at each touchdown puts the
    ///   plan back on the robot's angle, and within a stance the stabilizer's CoM push
    ///   competes with the centre of pressure the foot drives to the plan's ZMP.
    /// - Its support phases do not re-plan their height at touchdown
    ///   ([`ControlGains::touchdown_reshoot`] off): the touchdown restart already starts each
    ///   one from the measured CoM. With the run's other settings and the sole's margin
    ///   (ZMP error RMS mm, tipping, CoM error RMS mm; re-shoot on → off): shipped 15.1,
    ///   0.7 %, 8.9 → 13.6, 0.5 %, 6.9; second 13.1, 0.7 %, 6.7 → 11.0, 0.7 %, 5.2; Talos
    ///   19.2, 1.8 %, 6.8 → 17.6, 1.7 %, 5.6 (the landing servos then switched in one
    ///   tick).
    /// - It releases its landing servos over the normal servos' time constant `kd / kp`
    ///   instead of the landing time ([`Config::landing_release`]): its stance is too short
    ///   for the longer release.
    ///
    /// With its balanced torso ([`Torso::default_for`]) the plan's ZMP is one the motion can
    /// have. Measured on the shipped, the second robot and Talos (ZMP error RMS mm, tipping,
    /// CoM error RMS mm, speed m/s), the control before these changes (commit 8e91e6c:
    /// upright torso, no foot torque control, angular stabilizer 0.5) → balanced torso with
    /// it → and the foot control from touchdown, deadbeat → and the angular stabilizer off
    /// (all with the re-shoot on and without the sole's margin,
    /// [`Config::sole_margin`]):
    /// - shipped: 75.0, 21.4 %, 7.1, 0.90 → 87.3, 20.9 %, 7.2, 1.01 → 21.8, 8.4 %, 8.6, 1.07
    ///   → 15.3, 6.7 %, 8.9, 1.08 (designed 1.07);
    /// - second: 54.1, 18.6 %, 5.1, 0.79 → 66.2, 18.6 %, 5.3, 0.88 → 18.2, 7.1 %, 6.5, 0.92
    ///   → 13.7, 4.7 %, 6.7, 0.93 (0.93);
    /// - Talos: 66.8, 28.8 %, 7.2, 0.92 → 67.8, 21.2 %, 6.9, 1.01 → 18.5, 2.7 %, 6.8, 1.07
    ///   → 18.5, 3.7 %, 6.8, 1.07 (1.09).
    ///
    /// At those steps the foot control at the servos' `kp / kd` (the jump's derivation)
    /// from touchdown left the shipped run at 42.3 mm; acting after the landing servos'
    /// time, 98.8 mm: the first tenth of a second is where the centre of pressure has to be
    /// held. Upright, the commanded motion's momentum is not the plan's and the foot cannot
    /// put the centre of pressure on its ZMP: the shipped robot's run upright with today's
    /// control, 57.9 mm, 7.7 %, 7.9 mm, 0.93 m/s, against 13.1 mm, 0.4 %, 6.8 mm, 1.07 m/s
    /// balanced.
    pub fn new(scenario: Scenario) -> Self {
        let mut control = ControlGains::default();
        let dt = 0.001;
        // The run releases its landing servos over the servos' time constant (see
        // `Config::landing_release`).
        let servo = ServoGains::default();
        let landing_release = if scenario.is_running() {
            servo.kd / servo.kp
        } else {
            0.1
        };
        if scenario.is_running() {
            deadbeat_from_touchdown(&mut control.foot, dt);
            control.angular.gain = 0.0;
            control.touchdown_reshoot = false;
        }
        Config {
            scenario,
            run: RunShape::default(),
            commands: example_timeline(),
            commands_settle: 4.0,
            planner: PlannerKind::Ezr,
            control,
            servo,
            landing_servo: ServoGains {
                kp: 6000.0,
                kd: 300.0,
                max_torque: 400.0,
                // Half the reference's rate: the other half damps the impact.
                rate_feedforward: 0.5,
            },
            landing_time: 0.1,
            landing_release,
            sole_margin: control.zmp.limit,
            dt,
            stance: Stance::DEFAULT,
            torso: Torso::default_for(scenario),
            live: false,
        }
    }
}

/// A periodic gait's foot torque control ([`Config::new`]): from touchdown, each tick at
/// control period `dt` (s) adding the whole `F_z` × CoP error.
fn deadbeat_from_touchdown(foot: &mut crate::control::FootTorqueControl, dt: f64) {
    foot.rate = 1.0 / dt;
    foot.after_touchdown = 0.0;
}

/// The torso's roll and pitch the support control commands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Torso {
    /// Upright (world roll and pitch zero): the limbs' angular momentum is in no plan.
    Upright,
    /// Turned so that the planned whole-body motion has no roll or pitch angular momentum
    /// about its CoM (a run's: none about the legs' mean over a gait cycle;
    /// [`crate::momentum::balanced_attitude`]): the model's ZMP is the motion's, and a jump
    /// or a hop takes off without angular momentum.
    Balanced,
    /// Balanced tick by tick from the motion so far ([`crate::momentum::TorsoBalance`]):
    /// what a plan designed while it runs allows (live commands), where
    /// [`Torso::Balanced`] needs the whole plan first.
    Causal,
}

impl Torso {
    /// The default of every scenario: balanced. Measured on the shipped robots (ZMP / CoM
    /// error RMS, mm, default control): balanced, the jump goes from 26.4 / 22.2 to 20.5 /
    /// 15.9 and the hop from 31.2 / 15.9 to 25.7 / 9.1, and the flights keep no pitch rate.
    ///
    /// The run's torso is balanced about the legs' mean momentum over a gait cycle (see
    /// [`crate::momentum::balanced_attitude`]). Upright, the commanded motion's pitch
    /// momentum (the legs' swing, recomputed from the joint references) ran from −7 to +9
    /// kg·m²/s within each stance of the shipped robot while its plan's ZMP assumes next
    /// to none: no control could put the centre of pressure on that ZMP, and the run had
    /// its foot torque control off. Balanced, the plan's ZMP is one the motion can have,
    /// and the run drives its centre of pressure there (see [`Config::new`]). Measured
    /// with the run's control of that day (ZMP error RMS mm, tipping, CoM error RMS mm,
    /// speed m/s; upright → balanced, both without the foot torque control): 75.0, 21.4 %,
    /// 7.1, 0.90 → 87.3, 20.9 %, 7.2, 1.01 (shipped, designed 1.07); 54.1, 18.6 %, 5.1,
    /// 0.79 → 66.2, 18.6 %, 5.3, 0.88 (second, 0.93); Talos 66.8, 28.8 %, 7.2, 0.92 →
    /// 67.8, 21.2 %, 6.9, 1.01 (1.09). With the run's control of today, upright against
    /// balanced: see [`Config::new`].
    pub fn default_for(scenario: Scenario) -> Self {
        match scenario {
            Scenario::Jump | Scenario::Hop | Scenario::Run | Scenario::Commands => Torso::Balanced,
        }
    }
}

/// The scenario's gait for `body`, standing as `cfg.stance` with the right foot the stance
/// foot at `(0, −foot_y, 0)` (see [`prepare`]), the body's angular velocity from
/// `cfg.planner`, its ZMP kept `cfg.sole_margin` (m) inside the sole
/// ([`Stance::plan_polygon`]).
///
/// Each scenario's plan is built in a function of its own: inlined into one match, every
/// arm's plan (about 110 kB each) got its own stack slot, 546 kB in all.
fn plan<const N: usize>(cfg: &Config, body: &RigidBody) -> Result<Plan<N>, TaskError> {
    match cfg.scenario {
        Scenario::Jump | Scenario::Hop => plan_jump(cfg, body),
        Scenario::Run => plan_run(cfg, body),
        Scenario::Commands => plan_commands(cfg, body),
    }
}

/// [`plan`] of a jump or a hop.
#[inline(never)]
fn plan_jump<const N: usize>(cfg: &Config, body: &RigidBody) -> Result<Plan<N>, TaskError> {
    let (dt, stance, margin) = (cfg.dt, &cfg.stance, cfg.sole_margin);
    let p = VerticalJumpParams {
        model: cfg.planner.angular_velocity(),
        sole: stance.plan_polygon(margin),
        ..jump_params(cfg.scenario, dt, stance)
    };
    vertical_jumps::<N>(body, &p).map_err(|e| TaskError::Plan(e.to_string()))
}

/// [`plan`] of the run.
#[inline(never)]
fn plan_run<const N: usize>(cfg: &Config, body: &RigidBody) -> Result<Plan<N>, TaskError> {
    let (dt, stance, margin) = (cfg.dt, &cfg.stance, cfg.sole_margin);
    let shape = &cfg.run;
    // The builder checks the strides against the plan's capacity (two phases per stride)
    // and the caps on duration and samples before planning.
    let p = RunParams {
        model: cfg.planner.angular_velocity(),
        ..shape.params(dt, stance, margin)
    };
    // As many strides as every front end's fixed gaits hold (see PLAN_PHASES).
    p.check(ezr_core::gait::GAIT_PHASES)
        .map_err(|e| TaskError::Plan(explain_run::<N>(body, dt, stance, margin, shape, e)))?;
    run::<N>(body, &p)
        .map(|(p, _)| p)
        .map_err(|e| TaskError::Plan(explain_run::<N>(body, dt, stance, margin, shape, e)))
}

/// [`plan`] of a command timeline.
#[inline(never)]
fn plan_commands<const N: usize>(cfg: &Config, body: &RigidBody) -> Result<Plan<N>, TaskError> {
    let duration = cfg.commands_duration();
    plan_timeline::<N, MAX_COMMANDS>(*body, sequencer_params(cfg), &cfg.commands, duration)
        .map_err(|e| TaskError::Plan(e.to_string()))
}

/// The gait cycle (ticks) [`crate::momentum::TorsoBalance`] balances a gait's torso about:
/// a run's or a command timeline's two strides (support and flight, one per foot), none
/// for jumps and hops.
pub fn balance_cycle(cfg: &Config) -> Option<usize> {
    let (support, flight) = match cfg.scenario {
        Scenario::Jump | Scenario::Hop => return None,
        Scenario::Run => {
            let p = cfg.run.params(cfg.dt, &cfg.stance, cfg.sole_margin);
            (p.support_time, p.flight_time)
        }
        Scenario::Commands => {
            let p = sequencer_params(cfg);
            (p.support_time, p.flight_time)
        }
    };
    let ticks = (2.0 * (support + flight) / cfg.dt).round();
    (ticks.is_finite() && (2.0..1e7).contains(&ticks)).then_some(ticks as usize)
}

/// The gait sequencer's settings for a robot standing as `cfg.stance`: the run's stride
/// (the run shape's parameters: support and flight times, height, foot spacing, swing, sole less
/// the margin), standing 2 cm · `λ` lower than it runs, the sequencer's default stand,
/// shift, push-off and landing times scaled by `√λ`, the jump's and the hop's shapes those
/// of [`jump_params`] (flights up to the sequencer's default longest · `√λ`), speeds up to
/// the run shape's own (`stride_length / (support_time + flight_time)`: 1.07 m/s · `√λ` by
/// default) and turns up to 0.45 m/s² of centripetal acceleration (the yaw rate at most
/// 0.45 m/s² over the speed; an acceleration is the same at every scale).
///
/// The speed bound is the speed whose tracking the run's tests pin at the tracking
/// targets on every robot (`crates/ezr-sim/tests/targets.rs`, the downloaded robots'
/// tests): the commanded run goes no faster than a run the robot was shown to follow.
/// Faster, it runs but does not follow: the example timeline's turn at the earlier bound,
/// 1.4 m/s (the fastest the shipped robot ran and stopped without falling with either
/// torso), read 24.2 mm ZMP error RMS and 2.9 % tipping over its span on the shipped
/// robot; at 1.2 m/s 14.5 mm, 1.5 %; at the run shape's 1.07 m/s 12.4 mm, 0.8 % (the
/// whole timeline 16.6 mm / 1.5 % → 13.9 mm / 1.1 %). The fixed run alone
/// (`ezr-sim run --stride-length`) meets the targets up to 1.3 m/s on the shipped robot
/// (13.9, 14.6, 16.4 mm and 0.8 % at 1.07, 1.2, 1.3 m/s; 23.3 mm, 1.4 % at 1.45): a turn
/// and the speed changes need the room the straight run does not. The turning bound is
/// measured, not derived: in closed loop on the shipped robot at 1.5 m/s, 0.33 rad/s
/// (0.50 m/s²) ran and stopped, 0.375 rad/s (0.56 m/s²) fell; 1.0 m/s at 0.6 rad/s
/// (0.6 m/s²) ran and stopped.
pub fn sequencer_params(cfg: &Config) -> SequencerParams {
    let (dt, stance) = (cfg.dt, &cfg.stance);
    let rp = cfg.run.params(dt, stance, cfg.sole_margin);
    let sim = &stance.similarity;
    let t = |x: f64| sim.duration(x, dt);
    let d = SequencerParams::default();
    let p = SequencerParams {
        dt,
        model: cfg.planner.angular_velocity(),
        sole: rp.sole,
        stance_width: rp.lateral_offset,
        stand_height: rp.z_nominal - 0.02 * sim.length,
        hold_time: t(d.hold_time),
        shift_time: t(d.shift_time),
        push_time: t(d.push_time),
        land_time: t(d.land_time),
        support_time: rp.support_time,
        flight_time: rp.flight_time,
        z_nominal: rp.z_nominal,
        foot_height: rp.foot_height,
        touchdown_speed: rp.touchdown_speed,
        first_foot: Foot::Right,
        max_speed: rp.stride_length / (rp.support_time + rp.flight_time),
        max_turn_acceleration: 0.45,
        jump: JumpShape {
            max_flight_time: t(d.jump.max_flight_time),
            ..JumpShape::of(&jump_params(Scenario::Jump, dt, stance))
        },
        hop: JumpShape {
            max_flight_time: t(d.hop.max_flight_time),
            ..JumpShape::of(&jump_params(Scenario::Hop, dt, stance))
        },
        ..d
    };
    // The lateral speed's bound from the real soles (the sequencer's `sole` is shrunk by
    // the stabilizer's margin): `SequencerParams::lateral_speed_bound` with them.
    SequencerParams {
        max_lateral_speed: SequencerParams {
            sole: stance.polygon(),
            ..p
        }
        .lateral_speed_bound(),
        ..p
    }
}

/// The jump's or the hop's parameters for a robot standing as `stance`: the paper's
/// ([`VerticalJumpParams::paper`], [`VerticalJumpParams::hopping`]) with every time scaled
/// by `√λ` (whole ticks) and the crouch and foot clearance by `λ`.
pub fn jump_params(scenario: Scenario, dt: f64, stance: &Stance) -> VerticalJumpParams {
    let base = if scenario == Scenario::Jump {
        VerticalJumpParams::paper()
    } else {
        VerticalJumpParams::hopping()
    };
    let sim = &stance.similarity;
    let t = |x: f64| sim.duration(x, dt);
    VerticalJumpParams {
        foothold: [0.0, -stance.foot_y, 0.0],
        free_foot_offset: [
            0.0,
            2.0 * stance.foot_y,
            -(stance.z_stand - stance.foot_lift),
        ],
        dt,
        z_stand: stance.z_stand,
        flight_time: t(base.flight_time),
        support_time: t(base.support_time),
        crouch_time: t(base.crouch_time),
        rest_time: if base.rest_time > 0.0 {
            t(base.rest_time)
        } else {
            0.0
        },
        push_time: t(base.push_time),
        rise_time: t(base.rise_time),
        crouch_depth: base.crouch_depth * sim.length,
        foot_clearance: base.foot_clearance * sim.length,
        touchdown_speed: base.touchdown_speed * sim.time,
        sole: stance.polygon(),
        ..base
    }
}

/// A run that cannot be planned, explained in the user's terms: for each shape parameter
/// set away from its default (stride length, support and flight time), if the run plans
/// with that one at its default and the others as given, the limit of what plans is
/// found by bisection (to 1 mm, or to a tick) and named with the parameter, before the
/// planner's own message (which speaks of zenith angles and CoM heights).
fn explain_run<const N: usize>(
    body: &RigidBody,
    dt: f64,
    stance: &Stance,
    margin: f64,
    shape: &RunShape,
    error: RunError,
) -> String {
    type Get = fn(&RunShape) -> f64;
    type Set = fn(&mut RunShape, f64);
    let plans = |s: &RunShape| run::<N>(body, &s.params(dt, stance, margin)).is_ok();
    let tick = |x: f64| (x / dt).round() * dt;
    let mm = |x: f64| (x * 1e3).round() * 1e-3;
    let params: [(&str, &str, Get, Set, &dyn Fn(f64) -> f64); 3] = [
        (
            "stride_length",
            "m",
            |s| s.stride_length,
            |s, v| s.stride_length = v,
            &mm,
        ),
        (
            "support_time",
            "s",
            |s| s.support_time,
            |s, v| s.support_time = v,
            &tick,
        ),
        (
            "flight_time",
            "s",
            |s| s.flight_time,
            |s, v| s.flight_time = v,
            &tick,
        ),
    ];
    let default = RunShape::scaled(&stance.similarity, dt);
    let mut notes = vec![];
    for (name, unit, get, set, round) in params {
        let (from, to) = (get(&default), get(shape));
        let mut s = *shape;
        set(&mut s, from);
        if from == to || !plans(&s) {
            continue;
        }
        // `lo` plans, `hi` does not.
        let (mut lo, mut hi) = (from, to);
        for _ in 0..40 {
            let mid = round(0.5 * (lo + hi));
            if mid == lo || mid == hi {
                break;
            }
            set(&mut s, mid);
            if plans(&s) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let way = if to > from { "up to" } else { "down to" };
        notes.push(format!(
            "{name} = {to} {unit}: this robot's run plans {way} {lo} {unit} (the other settings as given)"
        ));
    }
    if notes.is_empty() {
        error.to_string()
    } else {
        format!("{} (planner: {error})", notes.join("; "))
    }
}

/// Why a task could not be prepared.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskError {
    /// The initial posture is out of the robot's reach.
    InitialPose {
        /// The IK's error.
        error: IkError,
        /// The error with the joint named from the model (see [`IkError::named`]).
        message: String,
    },
    /// The gait could not be planned for this robot (the planner's message, which names
    /// the parameter and its allowed range).
    Plan(String),
    /// The plan needs a leg joint beyond its limits (found by [`feasibility`] before any
    /// physics or servo runs).
    Infeasible(JointRange),
    /// The plan puts a free (swing) foot's sole below the ground.
    FootBelowGround {
        /// `"left"` or `"right"`.
        foot: &'static str,
        /// Plan time, s.
        t: f64,
        /// The sole's height there, m (< 0).
        z: f64,
        /// The robot's swing-foot lift (see [`Stance::foot_lift`]), m.
        lift: f64,
        /// The free-leg joint whose limits keep the lift that low, if one does.
        limited_by: Option<String>,
    },
    /// The plan moves the CoM or a foot out of the legs' reach at time `t`.
    OutOfReach {
        /// Plan time, s.
        t: f64,
        /// The IK's error there.
        error: IkError,
    },
}

impl TaskError {
    fn initial_pose(model: &RobotModel) -> impl Fn(IkError) -> TaskError + '_ {
        move |error| TaskError::InitialPose {
            message: error.named(model).to_string(),
            error,
        }
    }
}

impl fmt::Display for TaskError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TaskError::InitialPose { message, .. } => write!(f, "initial posture: {message}"),
            TaskError::Plan(e) => write!(f, "planning: {e}"),
            TaskError::Infeasible(r) => write!(
                f,
                "infeasible: joint {:?} would need {:.3} to {:.3} rad (at t = {:.3} s and {:.3} s), its limits are {:.3} to {:.3} rad (the torso held upright)",
                r.name, r.min, r.max, r.t_min, r.t_max, r.limits.0, r.limits.1
            ),
            TaskError::FootBelowGround {
                foot,
                t,
                z,
                lift,
                limited_by,
            } => {
                write!(
                    f,
                    "infeasible: at t = {t:.3} s the free {foot} foot would be {:.1} mm below the ground: the plan lowers it by more than its lift ({:.1} mm)",
                    -z * 1e3,
                    lift * 1e3,
                )?;
                if let Some(j) = limited_by {
                    write!(
                        f,
                        ", the most joint {j:?} allows with {} rad to its limits (the torso upright)",
                        crate::setup::JOINT_MARGIN
                    )?;
                }
                Ok(())
            }
            TaskError::OutOfReach { t, error } => write!(
                f,
                "infeasible: at t = {t:.3} s the plan is out of the legs' reach ({error})"
            ),
        }
    }
}
impl std::error::Error for TaskError {}

/// Where a task starts: the planner at its first control tick and the robot's state there.
#[derive(Clone, Debug)]
pub struct Start {
    /// The planner, advanced to the first tick the robot runs (a run starts in the middle
    /// of its first flight; jumps and hops at tick 0).
    pub planner: Planner<PLAN_PHASES>,
    /// The planner's current sample (the start's targets).
    pub sample: Sample,
    /// Joint angles of the start posture (IK of the first sample), rad, `q` order.
    pub q: Vec<f64>,
    /// Joint rates of the start, rad/s (zero for jumps and hops).
    pub qd: Vec<f64>,
    /// Base position of the start posture, world, m (base orientation: identity).
    pub base: Vector3<f64>,
    /// Base linear velocity of the start, world, m/s.
    pub base_velocity: Vector3<f64>,
    /// Base angular velocity of the start, world, rad/s: zero, but for a run (it starts in
    /// the air) with a balanced torso the torso's planned rate (see [`prepare`]), so that
    /// the whole robot has the plan's angular momentum, which a flight keeps.
    pub base_angular_velocity: Vector3<f64>,
    /// Flights in the whole plan.
    pub flights_planned: usize,
    /// Every leg joint's range over the whole plan (see [`feasibility`]).
    pub joint_ranges: Vec<JointRange>,
    /// The ZMP shift of the plan's whole-body motion ([`PlannerKind::WholeBody`]).
    pub feedforward: Option<Feedforward>,
    /// The balanced torso's orientation per tick ([`Torso::Balanced`]).
    pub attitude: Option<Attitude>,
    /// The sequencer designing the plan while it runs ([`Config::live`]), primed: its
    /// phases so far are in `planner`.
    pub gait: Option<crate::commanded::CommandedGait>,
}

impl Start {
    /// The start's base pose (orientation identity), world.
    pub fn base_pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(self.base.into(), UnitQuaternion::identity())
    }

    /// A controller for this start.
    pub fn controller(&self, model: &RobotModel, gains: ControlGains) -> Controller<PLAN_PHASES> {
        let c = Controller::new(model, self.planner, gains, self.base)
            .with_feedforward(self.feedforward.clone())
            .with_attitude(self.attitude.clone());
        match &self.gait {
            Some(g) => c.with_commanded(g.clone()),
            None => c,
        }
    }
}

/// The sample the robot starts from in `cfg`'s scenario planned for `body`, and its tick:
/// a run is planned on its periodic orbit, which a robot cannot stand still on, so it
/// starts in the middle of the first flight, where the whole robot moves as one body with
/// the CoM's velocity; jumps, hops and command timelines start at rest, at tick 0. A
/// function of its own so that its planner is off the stack when [`prepare`] plans again.
#[inline(never)]
fn start_sample(cfg: &Config, body: &RigidBody) -> Result<(Sample, usize), TaskError> {
    let plan_err = |e: &dyn fmt::Display| TaskError::Plan(e.to_string());
    let mut first =
        Planner::new(*body, plan::<PLAN_PHASES>(cfg, body)?).map_err(|e| plan_err(&e))?;
    let start_ticks = match cfg.scenario {
        Scenario::Run => {
            let p = first.plan();
            // Both at most MAX_SAMPLES (the plan's cap): the sum cannot overflow.
            let t = p.phase_ticks(0) + p.phase_ticks(1) / 2;
            usize::try_from(t)
                .map_err(|_| TaskError::Plan(format!("{t} ticks to the run's start")))?
        }
        _ => 0,
    };
    for _ in 0..start_ticks {
        first.advance([0.0; 2]).map_err(|e| plan_err(&e))?;
    }
    Ok((*first.current(), start_ticks))
}

/// Plan `cfg`'s scenario for `model` and solve its start posture. With
/// [`PlannerKind::Ezr`] the plan uses the robot's composite inertia at that posture.
///
/// Stack: this holds several whole plans (about 110 kB each) in its frames: with
/// [`crate::servo::Servo::new`] above it, 1.7 MB deep measured for the jump (prepare's
/// own frame 660 kB, the jump's plan 376 kB); call it on a thread of at least 8 MiB (a
/// process's main thread; `std::thread::Builder::stack_size` for others: the default
/// 2 MiB overflows with a test harness's frames above it).
pub fn prepare(model: &RobotModel, cfg: &Config) -> Result<Start, TaskError> {
    if cfg.live {
        return prepare_live(model, cfg);
    }
    let stance = &cfg.stance;
    let mut data = KinematicsData::new(model);
    let mut q = bent_knees(model, 0.6);
    let plan_err = |e: &dyn fmt::Display| TaskError::Plan(e.to_string());
    // Plan once with a provisional body to get the first sample, solve its posture, then
    // plan with the body's composite inertia at that posture.
    let provisional = RigidBody::point_mass(model.mass, ezr_core::body::STANDARD_GRAVITY)
        .map_err(|e| plan_err(&e))?;
    let (s0, start_ticks) = start_sample(cfg, &provisional)?;
    let mut base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
    let target = Controller::<PLAN_PHASES>::target(&s0, [0.0; 2]);
    if let Err(e) = solve(model, &mut data, &target, &mut base, &mut q) {
        // Say which joint the whole plan would need beyond its limits, if one does.
        let walk = Planner::new(provisional, plan::<PLAN_PHASES>(cfg, &provisional)?)
            .map_err(|e| plan_err(&e))?;
        feasibility(model, walk, &bent_knees(model, 0.6), stance)?;
        return Err(TaskError::initial_pose(model)(e));
    }
    let body = planned_body(model, cfg, &mut data, &base, &q, provisional)?;
    let mut planner =
        Planner::new(body, plan::<PLAN_PHASES>(cfg, &body)?).map_err(|e| plan_err(&e))?;
    // The torso's orientation over the plan, before anything moves.
    let attitude = match cfg.torso {
        Torso::Upright => None,
        Torso::Balanced => Some(
            crate::momentum::balanced_attitude(model, &planner, &q)
                .map_err(|e| TaskError::Plan(e.to_string()))?,
        ),
        Torso::Causal => Some(
            crate::momentum::causal_attitude(model, &planner, &q, balance_cycle(cfg))
                .map_err(|e| TaskError::Plan(e.to_string()))?,
        ),
    };
    // The whole plan within the joint limits.
    let joint_ranges = feasibility_with(model, planner, &q, stance, attitude.as_ref())?;
    let feedforward = match cfg.planner {
        PlannerKind::WholeBody => Some(
            crate::momentum::feedforward(model, &planner, &q, &stance.polygon(), attitude.as_ref())
                .map_err(|e| TaskError::Plan(e.to_string()))?,
        ),
        _ => None,
    };
    let flights_planned = (0..planner.plan().len())
        .filter(|&i| planner.plan().phase(i).map(|p| p.label()) == Some(PhaseLabel::Flight))
        .count();
    for _ in 0..start_ticks {
        planner.advance([0.0; 2]).map_err(|e| plan_err(&e))?;
    }
    // A run starts in the air on its orbit, its legs moving (a jump or a hop starts at
    // rest, and all this is zero): the joints at their planned rates and the base at the
    // velocity that gives the planned CoM velocity. With a balanced torso the base turns
    // at the table's rate one gait cycle later, where the run is periodic (the table's
    // first cycle still settles from upright): a flight keeps the whole robot's angular
    // momentum, and with the torso still the swing legs' momentum is uncancelled (on
    // Talos 2 kg·m²/s of roll and pitch more than in every later flight: its first
    // landing on the toe). The torso starts upright: started at the table's tilt as well,
    // the tipping was the same and the torso's pitch excursion 2 degrees larger.
    let base_angular = match (attitude.as_ref(), start_ticks > 0) {
        (Some(a), true) => {
            let tick = s0.tick + balance_cycle(cfg).map_or(0, |c| c as u64);
            let (r0, r1) = (a.at(tick), a.at(tick + 1));
            (r1 * r0.inverse()).scaled_axis() / cfg.dt
        }
        _ => Vector3::zeros(),
    };
    let mut qd = vec![0.0; model.nq];
    let v3 = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
    let v0 = IkVelocity {
        com: v3(s0.com.v),
        soles: [v3(s0.feet_velocity[0]), v3(s0.feet_velocity[1])],
        base_angular,
    };
    let base_velocity = rates(model, &mut data, &target, &v0, &base, &q, &mut qd)
        .map_err(TaskError::initial_pose(model))?;
    Ok(Start {
        sample: *planner.current(),
        planner,
        q,
        qd,
        base,
        base_velocity,
        base_angular_velocity: base_angular,
        flights_planned,
        joint_ranges,
        feedforward,
        attitude,
        gait: None,
    })
}

/// The body `cfg.planner` plans with for a robot standing in the posture `(base, q)`
/// (base upright, m, rad): EZR's the robot's composite inertia there (the forward
/// kinematics left in `data`), the point mass's (and the whole-body model's) `provisional`.
fn planned_body(
    model: &RobotModel,
    cfg: &Config,
    data: &mut KinematicsData,
    base: &Vector3<f64>,
    q: &[f64],
    provisional: RigidBody,
) -> Result<RigidBody, TaskError> {
    match cfg.planner {
        PlannerKind::Ezr | PlannerKind::EzrPaper => {
            let b = Isometry3::from_parts((*base).into(), UnitQuaternion::identity());
            forward(model, data, &b, q);
            rigid_body(model, data, ezr_core::body::STANDARD_GRAVITY)
                .map_err(|e| TaskError::Plan(e.to_string()))
        }
        PlannerKind::PointMass | PlannerKind::WholeBody => Ok(provisional),
    }
}

/// [`prepare`] of a [`Config::live`] task: the sequencer at rest standing, its first
/// sample's posture, the body's composite inertia there, the gait primed.
#[inline(never)]
fn prepare_live(model: &RobotModel, cfg: &Config) -> Result<Start, TaskError> {
    use crate::commanded::CommandedGait;
    use ezr_core::sequencer::Sequencer;
    let plan_err = |e: &dyn fmt::Display| TaskError::Plan(e.to_string());
    if cfg.scenario != Scenario::Commands {
        return Err(TaskError::Plan(format!(
            "live: the gait of {:?} is planned ahead; only commands run live",
            cfg.scenario
        )));
    }
    let provisional = RigidBody::point_mass(model.mass, ezr_core::body::STANDARD_GRAVITY)
        .map_err(|e| plan_err(&e))?;
    let params = sequencer_params(cfg);
    let s0 = *Sequencer::new(provisional, params)
        .map_err(|e| plan_err(&e))?
        .current();
    let mut data = KinematicsData::new(model);
    let mut q = bent_knees(model, 0.6);
    let mut base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
    let target = Controller::<PLAN_PHASES>::target(&s0, [0.0; 2]);
    solve(model, &mut data, &target, &mut base, &mut q).map_err(TaskError::initial_pose(model))?;
    if cfg.planner == PlannerKind::WholeBody {
        return Err(TaskError::Plan(
            "live: the whole-body feed-forward is a table over the whole plan; use ezr, paper or point-mass".into(),
        ));
    }
    let body = planned_body(model, cfg, &mut data, &base, &q, provisional)?;
    let sequencer = Sequencer::new(body, params).map_err(|e| plan_err(&e))?;
    // The controller's rolling plan starts with the sequencer's phases.
    let mut planner =
        crate::commanded::planner_of::<PLAN_PHASES>(&sequencer).map_err(|e| plan_err(&e))?;
    let inertia = match cfg.torso {
        Torso::Upright => None,
        Torso::Balanced | Torso::Causal => Some(
            crate::momentum::torso_inertia(model, &target, &base, &q)
                .map_err(TaskError::initial_pose(model))?,
        ),
    };
    let mut gait = CommandedGait::new(model, sequencer, base, &q, inertia, balance_cycle(cfg));
    let mut nominal = planner;
    gait.prime(model, &mut planner, &mut nominal)
        .map_err(|e| plan_err(&e))?;
    Ok(Start {
        sample: *planner.current(),
        planner,
        qd: vec![0.0; model.nq],
        q,
        base,
        base_velocity: Vector3::zeros(),
        base_angular_velocity: Vector3::zeros(),
        flights_planned: 0,
        joint_ranges: Vec::new(),
        feedforward: None,
        attitude: None,
        gait: Some(gait),
    })
}

/// The range a leg joint goes through over a plan (see [`feasibility`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointRange {
    /// The joint's name.
    pub name: String,
    /// Its index in `q`.
    pub q_index: usize,
    /// Lowest angle the plan needs, rad, and when (plan time, s).
    pub min: f64,
    /// When the lowest angle is needed, s.
    pub t_min: f64,
    /// Highest angle the plan needs, rad.
    pub max: f64,
    /// When the highest angle is needed, s.
    pub t_max: f64,
    /// The joint's limits, rad.
    pub limits: (f64, f64),
}

impl JointRange {
    /// Distance of the range to the nearer limit, rad: negative when the range leaves the
    /// limits by that much.
    pub fn margin(&self) -> f64 {
        (self.min - self.limits.0).min(self.limits.1 - self.max)
    }
}

/// Why [`walk_plan`] stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum WalkError {
    /// No posture reaches the plan's targets at plan time `t` (s).
    OutOfReach {
        /// Plan time, s.
        t: f64,
        /// The IK's error.
        error: IkError,
    },
    /// The planner refused a tick (its message).
    Plan(String),
}

/// Walk `planner` (open loop: no feedback, from its current tick) through the rest of its
/// plan, solving each tick's posture (torso upright, the planned CoM and soles, the joint
/// limits ignored, warm-started from `q`, rad) and calling `visit` with the tick's sample,
/// the posture's forward kinematics and its joint angles (rad). The one walk of a whole
/// plan that the feasibility check and the whole-body ZMP table ([`crate::momentum`])
/// share, before the robot moves.
pub fn walk_plan(
    model: &RobotModel,
    planner: &mut Planner<PLAN_PHASES>,
    q: &[f64],
    visit: &mut dyn FnMut(&Sample, &KinematicsData, &[f64]),
) -> Result<(), WalkError> {
    walk_plan_with(model, planner, q, &|_| UnitQuaternion::identity(), visit)
}

/// [`walk_plan`] with each tick's torso (base) orientation given by `torso` (world, from
/// the tick's sample) instead of upright.
pub fn walk_plan_with(
    model: &RobotModel,
    planner: &mut Planner<PLAN_PHASES>,
    q: &[f64],
    torso: &dyn Fn(&Sample) -> UnitQuaternion<f64>,
    visit: &mut dyn FnMut(&Sample, &KinematicsData, &[f64]),
) -> Result<(), WalkError> {
    let mut data = KinematicsData::new(model);
    let mut q = q.to_vec();
    let s0 = *planner.current();
    let mut base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
    loop {
        let s = *planner.current();
        let mut target = Controller::<PLAN_PHASES>::target(&s, [0.0; 2]);
        // The torso's tilt (world axes) on the plan's heading.
        target.base_rotation = torso(&s) * target.base_rotation;
        let mut budget = IkBudget::OFFLINE;
        solve_ignoring_limits(model, &mut data, &target, &mut base, &mut q, &mut budget)
            .map_err(|error| WalkError::OutOfReach { t: s.t, error })?;
        visit(&s, &data, &q);
        if planner.is_finished() {
            return Ok(());
        }
        planner
            .advance([0.0; 2])
            .map_err(|e| WalkError::Plan(e.to_string()))?;
    }
}

/// Walk `planner` (open loop: no feedback) through its whole plan, tick by tick, solving
/// each tick's posture (torso upright, the planned CoM and soles) with the joint limits
/// ignored, warm-started from `q` (rad): every leg joint's range over the plan, `[left...,
/// right...]`. `Err(TaskError::Infeasible)` names the joint whose range leaves its
/// limits by the most, `Err(TaskError::OutOfReach)` the first tick no posture reaches,
/// `Err(TaskError::FootBelowGround)` the tick a free foot is planned lowest below the
/// ground (`stance`: the robot's, for the message).
pub fn feasibility(
    model: &RobotModel,
    planner: Planner<PLAN_PHASES>,
    q: &[f64],
    stance: &Stance,
) -> Result<Vec<JointRange>, TaskError> {
    feasibility_with(model, planner, q, stance, None)
}

/// [`feasibility`] with the torso of `attitude` ([`Torso::Balanced`]; upright for `None`).
pub fn feasibility_with(
    model: &RobotModel,
    mut planner: Planner<PLAN_PHASES>,
    q: &[f64],
    stance: &Stance,
    attitude: Option<&Attitude>,
) -> Result<Vec<JointRange>, TaskError> {
    let names = model.joint_names();
    let mut ranges: Vec<JointRange> = model
        .legs
        .iter()
        .flat_map(|l| l.q.iter())
        .map(|&qi| JointRange {
            name: names[qi].clone(),
            q_index: qi,
            min: f64::INFINITY,
            t_min: 0.0,
            max: f64::NEG_INFINITY,
            t_max: 0.0,
            limits: model.joints[model.q_joints[qi]].limits,
        })
        .collect();
    // The lowest a free foot goes below the ground: (foot, t, z).
    let mut lowest = None;
    let torso = |s: &Sample| attitude.map_or(UnitQuaternion::identity(), |a| a.at(s.tick));
    walk_plan_with(model, &mut planner, q, &torso, &mut |s, _, q| {
        for (leg, foot) in [(0, "left"), (1, "right")] {
            let free = s.support_foot.map(|f| f.index()) != Some(leg);
            if free && s.feet[leg][2] < lowest.map_or(-1e-6, |l: (&str, f64, f64)| l.2) {
                lowest = Some((foot, s.t, s.feet[leg][2]));
            }
        }
        for r in &mut ranges {
            let v = q[r.q_index];
            if v < r.min {
                r.min = v;
                r.t_min = s.t;
            }
            if v > r.max {
                r.max = v;
                r.t_max = s.t;
            }
        }
    })
    .map_err(|e| match e {
        WalkError::OutOfReach { t, error } => TaskError::OutOfReach { t, error },
        WalkError::Plan(e) => TaskError::Plan(e),
    })?;
    if let Some((foot, t, z)) = lowest {
        return Err(TaskError::FootBelowGround {
            foot,
            t,
            z,
            lift: stance.foot_lift,
            limited_by: stance.foot_lift_joint.and_then(|i| names.get(i).cloned()),
        });
    }
    if let Some(worst) = ranges
        .iter()
        .filter(|r| r.margin() < 0.0)
        .min_by(|a, b| a.margin().total_cmp(&b.margin()))
    {
        return Err(TaskError::Infeasible(worst.clone()));
    }
    Ok(ranges)
}

/// How much of [`Config::landing_servo`] each leg gets this tick, `[left, right]`, as a
/// share from 0 (the normal [`Config::servo`]) to 1 (the landing gains; see
/// [`ServoGains::towards`]): the stance leg 1 for the first [`Config::landing_time`]
/// seconds after a planned touchdown (`since_touchdown`, s), then falling to 0 along a
/// smoothstep over [`Config::landing_release`]; any other leg whose foot carries at least
/// [`FOOT_LOADED_FORCE`](crate::contact::FOOT_LOADED_FORCE) (`foot_force`, vertical, N) 1:
/// a foot still on the ground after its planned lift-off keeps the soft servo until it
/// leaves (stiffening a loaded leg kicks the robot up). The others 0: a soft swing leg
/// sags under its own weight and drags its foot. In a stand phase (both feet planned on
/// the ground) both legs 0.
pub fn landing_share(
    cfg: &Config,
    sample: &Sample,
    since_touchdown: f64,
    foot_force: [f64; 2],
) -> [f64; 2] {
    // Standing on both feet (a stand phase) is no landing: both legs hold the normal gains
    // (on the landing gains a standing robot sagged 8 cm in a second and toppled).
    if sample.phase == Some(PhaseLabel::Stand) {
        return [0.0; 2];
    }
    [0, 1].map(|leg| {
        let stance = sample.support_foot.map(|f| f.index()) == Some(leg);
        if stance {
            let after = since_touchdown - cfg.landing_time;
            if !(after > 0.0) {
                1.0
            } else if after >= cfg.landing_release {
                0.0
            } else {
                let x = after / cfg.landing_release;
                1.0 - x * x * (3.0 - 2.0 * x)
            }
        } else if foot_force[leg] >= crate::contact::FOOT_LOADED_FORCE {
            1.0
        } else {
            0.0
        }
    })
}

/// What [`check_robot`] found for one scenario.
#[derive(Clone, Debug)]
pub struct ScenarioCheck {
    /// The scenario.
    pub scenario: Scenario,
    /// Its settings on this robot (scaled gait and gains).
    pub config: Config,
    /// The leg joints' ranges over the plan when it is feasible, or why not (refused
    /// before any physics: a joint beyond its limits, a foot below the ground, out of
    /// reach, a gait that does not plan).
    pub result: Result<Vec<JointRange>, TaskError>,
}

/// A robot checked for EZR's scenarios: its set-up, its whole-body CoM and composite
/// inertia standing, and each scenario's feasibility (`ezr-sim check`, `ezr.check_robot`).
#[derive(Clone, Debug)]
pub struct RobotCheck {
    /// The set-up ([`setup`]).
    pub setup: Setup,
    /// Whole-body CoM in the standing posture, world (soles at z = 0), m.
    pub com: [f64; 3],
    /// Composite inertia about the CoM in the standing posture, world axes, kg·m².
    pub inertia: [[f64; 3]; 3],
    /// Jump, hop and run, in that order.
    pub scenarios: Vec<ScenarioCheck>,
}

/// Set up `model` and try each scenario's plan on it with the default, scaled settings
/// at control period `dt` (s) (see [`RobotCheck`]). Fails only when the robot cannot be
/// set up (it cannot stand).
pub fn check_robot(model: &RobotModel, dt: f64) -> Result<RobotCheck, SetupError> {
    let s = setup(model)?;
    let mut data = KinematicsData::new(model);
    let base = Isometry3::from_parts(s.base.into(), UnitQuaternion::identity());
    forward(model, &mut data, &base, &s.posture);
    let c = crate::kinematics::com(model, &data);
    let i = crate::kinematics::centroidal_inertia(model, &data);
    let stance = Stance::of(model, &s);
    let scenarios = [Scenario::Jump, Scenario::Hop, Scenario::Run]
        .into_iter()
        .map(|scenario| {
            let config = Config::scaled(scenario, stance, dt);
            let result = prepare(model, &config).map(|start| start.joint_ranges);
            ScenarioCheck {
                scenario,
                config,
                result,
            }
        })
        .collect();
    Ok(RobotCheck {
        com: [c.x, c.y, c.z],
        inertia: [0, 1, 2].map(|r| [0, 1, 2].map(|k| i[(r, k)])),
        setup: s,
        scenarios,
    })
}
