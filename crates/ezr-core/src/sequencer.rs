//! The gait sequencer: commanded gaits, tick by tick. The robot starts standing at rest on
//! both feet; a [`GaitCommand`] given at any tick is applied at the next phase boundary
//! where it is feasible: stand, or run at a forward speed (accelerating and decelerating
//! stride by stride) and yaw rate, and back to a standstill on both feet.
//!
//! # How
//! The sequencer drives a [`Planner`] over a rolling [`Plan`]: whenever the planner enters
//! a phase, the sequencer retires the phases run and appends the one after it, designed
//! from the designed end of the phase just entered. Each appended support or stand phase
//! carries an [`OrbitTarget`]: the planner corrects its ZMP ramp at entry from the actual
//! start state, deadbeat to first order (the error a design leaves, the simulation's
//! measured touchdowns), so designs chain without drifting.
//!
//! A design is O(1): every phase type (standing, shifting onto a foot, pushing off, a
//! running stance, a landing stance) has a fixed height schedule and duration, so its end
//! state `[x, y, ẋ, ẏ]` (relative to its support point) is, to first order,
//! `A · start + B · q + c` with `q = [X₀, Y₀, X₁, Y₁]` the ZMP ramp. `A`, `B`, `c` are found
//! once, in [`Sequencer::new`], by central differences of the full body (its inertia
//! included) integrated at the control tick: about rest for standing, shifting, pushing
//! off and landing; for the running stance about the periodic orbit of each of
//! [`STANCE_SPEEDS`] speeds on each foot (the body's inertia terms grow with the speed:
//! linearized about rest only, strides started 1.8 mm and 1.0 cm/s off their design at
//! 1.5 m/s; about the nearest orbit, 0.14 mm and 1.1 mm/s). A phase's ramp is then
//! `B⁻¹ (target − A · start − c)` and its deadbeat gain `B⁻¹ A`.
//!
//! Running strides follow the point-mass periodic orbit of the commanded speed
//! ([`gait::run`](crate::gait::run)'s design, linear in the stride length): each stride
//! starts from the previous one's lift-off and ends on the lift-off state of a speed `v'`,
//! whose ramp is affine in `v'`. The sequencer takes the `v'` nearest the command whose
//! ramp keeps the ZMP inside the sole, [`SequencerParams::zmp_margin`] from its edges
//! (the room the deadbeat corrections need): so the speed changes over as many strides
//! as the sole allows, and a command beyond it is reported [`Limit::SpeedClamped`]. The
//! next foothold is where the flight carries the CoM, less the new orbit's touchdown
//! offset. A stop decelerates until a landing stance (to rest above the stance foot, the
//! other foot set down beside it) fits the sole, then shifts the CoM between the feet.
//!
//! Jumps and hops ([`GaitCommand::Jump`], [`GaitCommand::Hop`]) start and end standing:
//! the CoM shifts over the jumping foot, the other foot lifts, the one-legged jumps with
//! the commanded flight time, and back (the `jump` submodule's docs).
//!
//! Turning ([`GaitCommand::Run`]'s `yaw_rate`): every phase is designed in the heading
//! frame of the newest one ([`crate::heading`]); a running stance that turns the heading by
//! `τ` (the yaw rate times the stride's time) is designed in the frame of its middle
//! heading, from the orbit's touchdown turned by `−τ/2` to its lift-off turned by `τ/2`
//! (the sway's share of the forward speed then changes equally at both ends), its
//! foothold placed one stride ahead for the lean ([`Sequencer`]'s `lean`: the CoM offset
//! from the straight orbit whose ZMP ramp is the straight run's, a 4×4 solve at design):
//! the CoM's offset from the ZMP turns its velocity, and the sole never limits the turn.
//! Designed with the stance frame at the touchdown heading and a lateral lean only, the
//! forward ramp doubled on the outer foot and the speed collapsed to 0.25 m/s. The body
//! yaws at the commanded rate through stance and flight alike (in the air its angular
//! momentum keeps the rate the stance gave it). A new yaw rate applies from the next
//! foothold on; a stop runs one straight stride first.
//!
//! Lateral speed ([`GaitCommand::Run`]'s `lateral_speed`): the forward orbit's motion of
//! that speed, turned onto the lateral axis, is added to each stance's lift-off target and
//! to the next foothold's touchdown offset (superposed on the sway: in the point mass both
//! keep the ZMP at the sole's centre). A change applies from the next foothold on, by as
//! much as the next stance's ramp keeps inside the sole. Drifting at `u` the lateral
//! steps alternate `stance_width ± u T`: [`Sequencer::max_lateral_speed`] keeps the narrow
//! one from closing the gap between the soles. A stop steers the drift to zero stride by
//! stride, and lands as soon as a landing fits the sole.

use crate::Sample;
use crate::angular::AngularVelocityModel;
use crate::body::RigidBody;
use crate::flight::FootZ;
use crate::gait::{
    DEFAULT_SOLE, InvalidParameter, RunError, check, check_dt, check_time, periodic_states,
    rel_state, swing_height, tilt_state, wide_polygon,
};
use crate::heading::{rotate, rotate4};
use crate::plan::{Foot, FootMotion, Phase, PhaseKind, Plan, PlanError};
use crate::planner::{Planner, PushPhaseError, StepError, Touchdown};
use crate::quintic::{Boundary, Quintic, QuinticError};
use crate::schedule::ScheduleError;
use crate::spherical::Cartesian;
use crate::stand::{StandError, stand_phase};
use crate::support::{
    OrbitTarget, SupportError, SupportIntegrator, SupportPhase, SupportState, ZSchedule, ZmpKnots,
};
use crate::zmp_reference::SupportPolygon;
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix4, Vector4};

/// Phases the sequencer's rolling plan holds: the one running and the one after it (and
/// room to spare).
pub const SEQUENCER_PHASES: usize = 4;

/// Speeds at which the running stance is linearized (module docs), from 0 to
/// [`SequencerParams::max_speed`]: a stride's design uses the one nearest its touchdown
/// speed, so its first-order map is off by at most a twelfth of the largest speed.
pub const STANCE_SPEEDS: usize = 7;

/// What the operator asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitCommand {
    /// Stand on both feet at rest; from running: decelerate, land and come to a standstill.
    Stand,
    /// Run forward (along the body's heading; world +x from the start) at `speed` m/s (the
    /// mean speed over a stride), ≥ 0: above [`SequencerParams::max_speed`] it runs at
    /// that speed, reported as [`Limit::SpeedClamped`]; turning at `yaw_rate` rad/s
    /// (positive to the left, counter-clockwise seen from above; beyond
    /// [`SequencerParams::max_yaw_rate`] it turns at that rate, [`Limit::YawRateClamped`]).
    /// Each running stride turns the heading by `yaw_rate` times the stride's time; the
    /// push-off from standing and the stop's landing go straight. `lateral_speed` (m/s,
    /// positive to the left of the heading) drifts the run sideways: each stride's lateral
    /// motion is the forward orbit's of that speed, so that the ZMP stays where the
    /// straight run has it; beyond what the stance width allows (the soles of the two feet
    /// meet when a stride closes the gap between them, [`Sequencer::max_lateral_speed`]) it
    /// drifts at that, [`Limit::LateralSpeedClamped`]; a change applies from the next
    /// foothold on, by as much per stride as the next stance's sole allows.
    Run {
        /// Forward speed, m/s.
        speed: f64,
        /// Yaw rate, rad/s.
        yaw_rate: f64,
        /// Lateral speed, m/s, positive to the left.
        lateral_speed: f64,
    },
    /// Jump `count` times on [`SequencerParams::first_foot`] (the paper's one-legged
    /// vertical jump, [`SequencerParams::jump`]), each flight `flight_time` s (> 0; above
    /// the shape's `max_flight_time` it flies that long, [`Limit::FlightTimeClamped`]),
    /// then stand again on both feet. From standing: the CoM shifts over the foot, the
    /// other foot lifts, the jumps, the free foot is set down, the CoM shifts back. While
    /// running, the run stops first. Each call starts `count` jumps; a later command ends
    /// them at the next landing.
    Jump {
        /// Flight time of each jump, s.
        flight_time: f64,
        /// Number of jumps (≥ 1).
        count: u32,
    },
    /// Hop `count` times on one leg as [`Jump`](Self::Jump) does, with a short bouncing
    /// support between the flights ([`SequencerParams::hop`]).
    Hop {
        /// Flight time of each hop, s.
        flight_time: f64,
        /// Number of hops (≥ 1).
        count: u32,
    },
}

/// Why a command was refused (the previous command stays in force).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CommandError {
    /// A parameter is outside its range (or not finite).
    Invalid(InvalidParameter),
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandError::Invalid(e) => write!(f, "gait command: {e}"),
        }
    }
}
impl core::error::Error for CommandError {}

/// What keeps the motion from doing what the command asks right now (the caller reads it
/// in [`CommandStatus::limit`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// The commanded speed is more than one stride away within the sole: the stride being
    /// designed runs at `speed` (m/s), the nearest the sole allows, on the way to it.
    SpeedClamped {
        /// The speed of the stride designed, m/s.
        speed: f64,
    },
    /// A stop is deferred: a landing stance from this stride's touchdown would need a ZMP
    /// outside the sole; the run decelerates first.
    StopDeferred,
    /// No speed puts this stride's ZMP ramp inside the sole with the margin: the speed
    /// nearest to it is planned and the planner clamps the ZMP at the sole's edge (the
    /// stride leaves its orbit; the next one corrects). Only after large disturbances.
    NoFeasibleStride {
        /// The speed planned, m/s.
        speed: f64,
    },
    /// The commanded yaw rate is beyond [`SequencerParams::max_yaw_rate`], or beyond
    /// [`SequencerParams::max_turn_acceleration`] at the stride's speed: the strides turn
    /// at `yaw_rate` (rad/s) instead.
    YawRateClamped {
        /// The yaw rate designed, rad/s.
        yaw_rate: f64,
    },
    /// The commanded lateral speed is beyond [`Sequencer::max_lateral_speed`], or more than
    /// the next stance's sole allows the drift to change in one stride: the next foothold
    /// is placed for `lateral_speed` (m/s) instead.
    LateralSpeedClamped {
        /// The lateral speed the next foothold is placed for, m/s.
        lateral_speed: f64,
    },
    /// The commanded flight time is longer than the jump's or the hop's
    /// [`JumpShape::max_flight_time`]: the takeoff designed flies `flight_time` (s).
    FlightTimeClamped {
        /// The flight time designed, s.
        flight_time: f64,
    },
}

/// What the sequencer is doing about the newest command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandStatus {
    /// The newest command accepted.
    pub requested: GaitCommand,
    /// What the newest designed phase does: [`GaitCommand::Stand`] while standing, landing
    /// or shifting (and balancing on one leg); [`GaitCommand::Run`] with the designed
    /// stride's speed while pushing off or running; [`GaitCommand::Jump`] or
    /// [`GaitCommand::Hop`] with the designed flight time and `count` 1 (the jump being
    /// designed) from a takeoff's support through its flight.
    pub applied: GaitCommand,
    /// Why `applied` differs from `requested`, if a limit says so (`None` also while a
    /// command waits for its phase boundary, at most one phase).
    pub limit: Option<Limit>,
    /// Global index of the newest designed phase.
    pub phase_index: usize,
}

/// Parameters of the sequencer (SI units; world frame x forward, y left, z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequencerParams {
    /// Control period, s.
    pub dt: f64,
    /// Angular velocity model.
    pub model: AngularVelocityModel,
    /// Sole of each foot about its centre (the right foot's; the left one is its mirror), m.
    pub sole: SupportPolygon,
    /// Lateral distance between the feet's centre lines, standing and running, m (> 0).
    pub stance_width: f64,
    /// CoM height above the ground while standing, m (> 0).
    pub stand_height: f64,
    /// Length of each standing phase, s: a stand is a sequence of them, and a command to
    /// run waits for the end of the current one (> 0).
    pub hold_time: f64,
    /// Time to shift the CoM from between the feet to above one foot (or back), in double
    /// support, s (> 0). The default, 0.7 s, is chosen, not derived: the sequencer checks
    /// that the shift's ZMP stays in the double-support box, and 0.7 s was picked (from
    /// 1.0) so that the example timeline's first command reaches its speed before the next
    /// one (measured: 0.714 m/s over the last strides before 4 s with 1.0 s, 0.86 with
    /// 0.7 s; 0.6 and 0.5 s gave no more).
    pub shift_time: f64,
    /// Longest push-off stance, from standing height at rest to the run's lift-off, s
    /// (> 0). The sequencer takes the longest of 1, 7/8, ... 3/8 of it (whole ticks) whose
    /// push from rest keeps its ZMP inside the sole with the margin: on a narrow sole the
    /// run's lateral lift-off velocity needs a short push.
    pub push_time: f64,
    /// Longest landing stance, from the run's touchdown to rest at standing height, s
    /// (> 0): the sequencer takes the longest fraction that fits the sole, as for
    /// [`push_time`](Self::push_time).
    pub land_time: f64,
    /// Running stance time, s (> 0).
    pub support_time: f64,
    /// Running flight time, s (> 0).
    pub flight_time: f64,
    /// CoM height at touchdown and lift-off while running, m (> 0).
    pub z_nominal: f64,
    /// Swing foot lift, m (> 0), as [`RunParams::foot_height`](crate::gait::RunParams).
    pub foot_height: f64,
    /// Landing foot's downward speed at touchdown, m/s (≥ 0), as
    /// [`RunParams::touchdown_speed`](crate::gait::RunParams).
    pub touchdown_speed: f64,
    /// Share of a support polygon's half extent (along x and along y) that the designed ZMP
    /// keeps off each edge, 0 to 1 (exclusive): the room left for the planner's deadbeat
    /// corrections and the stabilizers. The default, 0.25, is chosen (not derived): it
    /// keeps the designed ZMP within ±82.5 mm × ±45 mm of the default 0.22 m × 0.12 m
    /// sole's centre, 27.5 mm and 15 mm off its edges.
    pub zmp_margin: f64,
    /// Largest speed the sequencer runs, m/s (≥ 0): a faster command runs at it
    /// ([`Limit::SpeedClamped`]).
    pub max_speed: f64,
    /// Largest yaw rate the sequencer turns at while running, rad/s (≥ 0): a sharper turn
    /// turns at it ([`Limit::YawRateClamped`]). The default, 0.6 rad/s, is chosen, not
    /// derived: a turn leans the CoM into it by the offset whose lateral push turns the
    /// velocity (4.1 cm at 1.5 m/s and 0.3 rad/s on the default robot, 15.6 cm at 3 m/s
    /// and 0.6 rad/s: about proportional to speed × yaw rate) while the ZMP ramp stays the
    /// straight run's, so the sole does not limit it; how far a leg reaches sideways is
    /// the robot's, not the planner's, to say.
    pub max_yaw_rate: f64,
    /// Largest centripetal acceleration of a turn, m/s² (≥ 0, `f64::INFINITY` for none, the
    /// default): the yaw rate at speed `v` is at most this over `v`
    /// ([`Limit::YawRateClamped`]). The robot's control, not the planner, limits it (the
    /// lean grows with `v ×` yaw rate): a front end sets it from what the robot was
    /// measured to follow.
    pub max_turn_acceleration: f64,
    /// Largest lateral speed the run drifts at, m/s (≥ 0, `f64::INFINITY` for none, the
    /// default): the sequencer also keeps it within what the stance width allows
    /// ([`Sequencer::max_lateral_speed`]; [`Limit::LateralSpeedClamped`]). A front end sets
    /// it from the real soles, wider than [`sole`](Self::sole) when that is shrunk by a
    /// margin.
    pub max_lateral_speed: f64,
    /// The foot that pushes off first, and the jumping foot.
    pub first_foot: Foot,
    /// The shape of a commanded jump (default [`JumpShape::jump`], the paper's).
    pub jump: JumpShape,
    /// The shape of a commanded hop (default [`JumpShape::hop`]).
    pub hop: JumpShape,
}

impl SequencerParams {
    /// The largest lateral speed a run drifts at with these parameters, m/s
    /// ([`Sequencer::max_lateral_speed`]): [`max_lateral_speed`](Self::max_lateral_speed)
    /// and `(stance_width − sole width) / (2 T)` (`T = support_time + flight_time`), not
    /// below 0. Drifting at `u` the lateral steps alternate `stance_width ± u T`; at the
    /// bound the narrow one keeps half the room between the soles, and changing the drift
    /// (the foot placed to push the CoM sideways) takes the other half.
    pub fn lateral_speed_bound(&self) -> f64 {
        let room = self.stance_width - (self.sole.y_max - self.sole.y_min);
        (room / (2.0 * (self.support_time + self.flight_time)))
            .max(0.0)
            .min(self.max_lateral_speed)
    }
}

impl Default for SequencerParams {
    /// The default robot's run ([`RunParams::default`](crate::gait::RunParams)'s stride
    /// timing, height and width), standing 2 cm lower than its running height.
    fn default() -> Self {
        SequencerParams {
            dt: 0.001,
            model: AngularVelocityModel::TwistFree,
            sole: DEFAULT_SOLE,
            stance_width: 0.16,
            stand_height: 0.76,
            hold_time: 0.2,
            shift_time: 0.7,
            push_time: 0.4,
            land_time: 0.4,
            support_time: 0.2,
            flight_time: 0.08,
            z_nominal: 0.78,
            foot_height: 0.06,
            touchdown_speed: 0.3,
            zmp_margin: 0.25,
            max_speed: 3.0,
            max_yaw_rate: 0.6,
            max_turn_acceleration: f64::INFINITY,
            max_lateral_speed: f64::INFINITY,
            first_foot: Foot::Right,
            jump: JumpShape::jump(),
            hop: JumpShape::hop(),
        }
    }
}

impl SequencerParams {
    /// Check every parameter's range, naming the first one out of it.
    pub fn check(&self) -> Result<(), InvalidParameter> {
        let p = self;
        check_dt(p.dt)?;
        check(
            "stance_width",
            p.stance_width,
            p.stance_width > 0.0,
            "> 0 m",
        )?;
        check(
            "stand_height",
            p.stand_height,
            p.stand_height > 0.0,
            "> 0 m",
        )?;
        check("z_nominal", p.z_nominal, p.z_nominal > 0.0, "> 0 m")?;
        for (field, v) in [
            ("hold_time", p.hold_time),
            ("shift_time", p.shift_time),
            ("push_time", p.push_time),
            ("land_time", p.land_time),
            ("support_time", p.support_time),
            ("flight_time", p.flight_time),
        ] {
            check_time(field, v, false)?;
        }
        check("foot_height", p.foot_height, p.foot_height > 0.0, "> 0 m")?;
        check(
            "touchdown_speed",
            p.touchdown_speed,
            p.touchdown_speed >= 0.0,
            ">= 0 m/s",
        )?;
        check(
            "zmp_margin",
            p.zmp_margin,
            (0.0..1.0).contains(&p.zmp_margin),
            "0 to 1 (exclusive)",
        )?;
        check("max_speed", p.max_speed, p.max_speed >= 0.0, ">= 0 m/s")?;
        check(
            "max_yaw_rate",
            p.max_yaw_rate,
            p.max_yaw_rate >= 0.0,
            ">= 0 rad/s",
        )?;
        // Infinite is allowed here: no bound.
        if !(p.max_turn_acceleration >= 0.0) {
            return Err(InvalidParameter {
                field: "max_turn_acceleration",
                value: p.max_turn_acceleration,
                allowed: ">= 0 m/s² (infinite for none)",
            });
        }
        if !(p.max_lateral_speed >= 0.0) {
            return Err(InvalidParameter {
                field: "max_lateral_speed",
                value: p.max_lateral_speed,
                allowed: ">= 0 m/s (infinite for none)",
            });
        }
        p.jump.check(p.stand_height, &JUMP_FIELDS)?;
        p.hop.check(p.stand_height, &HOP_FIELDS)?;
        Ok(())
    }
}

/// Field names of [`SequencerParams::jump`] in [`JumpShape::check`]'s order.
const JUMP_FIELDS: [&str; 12] = [
    "jump.flight_time",
    "jump.max_flight_time",
    "jump.support_time",
    "jump.crouch_depth",
    "jump.crouch_time",
    "jump.rest_time",
    "jump.push_time",
    "jump.rise_time",
    "jump.foot_clearance",
    "jump.touchdown_speed",
    "jump.landing_load",
    "jump.support_time",
];
/// Field names of [`SequencerParams::hop`], as [`JUMP_FIELDS`].
const HOP_FIELDS: [&str; 12] = [
    "hop.flight_time",
    "hop.max_flight_time",
    "hop.support_time",
    "hop.crouch_depth",
    "hop.crouch_time",
    "hop.rest_time",
    "hop.push_time",
    "hop.rise_time",
    "hop.foot_clearance",
    "hop.touchdown_speed",
    "hop.landing_load",
    "hop.support_time",
];

/// Why a sequencer could not be built or could not go on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SequencerError {
    /// A parameter is outside its range.
    Invalid(InvalidParameter),
    /// A phase type has no invertible ZMP-to-end-state map (`phase` names it): its ZMP ramp
    /// cannot steer its end state (a degenerate duration or height).
    Uncontrollable {
        /// `"stand"`, `"shift"`, `"push-off"`, `"stance"`, `"landing"`, `"jump"` or `"hop"`.
        phase: &'static str,
    },
    /// No periodic run exists for these stride parameters.
    Run(RunError),
    /// The periodic run at `speed` (a speed the sequencer linearizes its stance about, up
    /// to [`SequencerParams::max_speed`]) cannot be planned: a lower `max_speed` can.
    Orbit {
        /// The speed, m/s.
        speed: f64,
        /// Why its stance cannot be planned.
        error: SupportError,
    },
    /// A height schedule or a foot trajectory could not be built.
    Quintic(QuinticError),
    /// A jump's or a hop's height schedule could not be built (its durations).
    Schedule(ScheduleError),
    /// The jump's (`field` `"jump"`) or the hop's (`"hop"`) longest flight cannot be
    /// planned: its push or its landing would pull on the ground (a shorter
    /// `max_flight_time`, a longer push, can).
    FlightTime {
        /// `"jump"` or `"hop"`.
        field: &'static str,
        /// Its `max_flight_time`, s.
        flight_time: f64,
        /// Why its support cannot be planned.
        error: SupportError,
    },
    /// A stand phase could not be built (the feet, the standing ZMP box).
    Stand(StandError),
    /// A support phase is infeasible (height, a pull on the ground, the ZMP).
    Support(SupportError),
    /// The plan refused a designed phase.
    Plan(PlanError),
    /// The planner refused a designed phase (it had finished).
    Push(PushPhaseError),
    /// The planner failed.
    Step(StepError),
}

impl fmt::Display for SequencerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SequencerError::Invalid(e) => write!(f, "sequencer: {e}"),
            SequencerError::Uncontrollable { phase } => write!(
                f,
                "sequencer: the {phase} phase's ZMP ramp cannot steer its end state"
            ),
            SequencerError::Run(e) => write!(f, "sequencer: {e}"),
            SequencerError::Orbit { speed, error } => write!(
                f,
                "sequencer: max_speed: the periodic run at {speed} m/s cannot be planned \
                 ({error}); allowed a lower max_speed"
            ),
            SequencerError::Quintic(e) => write!(f, "sequencer: {e}"),
            SequencerError::Schedule(e) => write!(f, "sequencer: {e}"),
            SequencerError::FlightTime {
                field,
                flight_time,
                error,
            } => write!(
                f,
                "sequencer: {field}.max_flight_time = {flight_time} s: its push or landing \
                 cannot be planned ({error}); allowed a shorter flight"
            ),
            SequencerError::Stand(e) => write!(f, "sequencer: {e}"),
            SequencerError::Support(e) => write!(f, "sequencer: {e}"),
            SequencerError::Plan(e) => write!(f, "sequencer: {e}"),
            SequencerError::Push(e) => write!(f, "sequencer: {e}"),
            SequencerError::Step(e) => write!(f, "sequencer: {e}"),
        }
    }
}
impl core::error::Error for SequencerError {}

impl From<QuinticError> for SequencerError {
    fn from(e: QuinticError) -> Self {
        SequencerError::Quintic(e)
    }
}

/// ZMP knots of a designed phase, evenly spaced over it (its start and end included).
const KNOTS: usize = 5;

/// ZMP values at the [`KNOTS`] knots, `[x, y]` each (support frame, m).
type Knots = [[f64; 2]; KNOTS];

/// A phase type's first-order map: end = `a · start + Σ k_j · zmp_j + c` (states `[x, y,
/// ẋ, ẏ]` relative to the support point, m and m/s; `zmp_j` the ZMP at knot `j`, m, linear
/// in between). The ZMP ramp `q = [X₀, Y₀, X₁, Y₁]` of a design (and of the planner's
/// deadbeat correction) is a combination of knots: its map `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Linear {
    a: Matrix4<f64>,
    /// End-state change per metre of ZMP at knot `j` along x (`[j][0]`) and y (`[j][1]`).
    k: [[Vector4<f64>; 2]; KNOTS],
    b_inv: Matrix4<f64>,
    c: Vector4<f64>,
    /// `b⁻¹ a`: the deadbeat gain.
    gain: [[f64; 4]; 4],
    z: ZSchedule,
    duration: f64,
}

fn v4(r: [f64; 4]) -> Vector4<f64> {
    Vector4::new(r[0], r[1], r[2], r[3])
}
fn a4(v: &Vector4<f64>) -> [f64; 4] {
    [v[0], v[1], v[2], v[3]]
}

/// Time of knot `j` in a phase of `d` seconds, as a fraction of it.
fn knot_fraction(j: usize) -> f64 {
    j as f64 / (KNOTS - 1) as f64
}

/// The knots of the ramp `q` (`[X₀, Y₀, X₁, Y₁]`, m).
fn ramp_knots(q: &[f64; 4]) -> Knots {
    let mut k = [[0.0; 2]; KNOTS];
    for (j, kj) in k.iter_mut().enumerate() {
        let w = knot_fraction(j);
        *kj = [q[0] + w * (q[2] - q[0]), q[1] + w * (q[3] - q[1])];
    }
    k
}

impl Linear {
    /// The map of a phase with height schedule `z`, by finite differences of `body` at the
    /// control tick `dt` about rest with the ZMP at the support point.
    fn new(
        body: &RigidBody,
        model: AngularVelocityModel,
        z: ZSchedule,
        dt: f64,
        name: &'static str,
    ) -> Result<Self, SequencerError> {
        Self::about(body, model, z, dt, name, [0.0; 4], &[[0.0; 2]; KNOTS])
    }

    /// The map of a phase with height schedule `z`, by finite differences of `body` at the
    /// control tick `dt` about the motion from `s0` (`[x, y, ẋ, ẏ]`, support frame) with
    /// the ZMP knots `n0`: exact at that motion, first order about it.
    fn about(
        body: &RigidBody,
        model: AngularVelocityModel,
        z: ZSchedule,
        dt: f64,
        name: &'static str,
        s0: [f64; 4],
        n0: &Knots,
    ) -> Result<Self, SequencerError> {
        let duration = z.duration();
        let wide = wide_polygon();
        let ticks = (duration / dt).round() as u64;
        let (z0, z1) = (z.eval(0.0), z.eval(duration));
        let g = body.gravity();
        let end = |start: [f64; 4], knots: &Knots| -> Result<Vector4<f64>, SequencerError> {
            let zmp = knots_of(knots, duration);
            let zmp = ZmpKnots::new(&zmp, &wide)
                .map_err(|_| SequencerError::Uncontrollable { phase: name })?;
            let sp =
                SupportPhase::new(duration, z, zmp, wide, g).map_err(SequencerError::Support)?;
            let mut it = SupportIntegrator::new(body, model, &sp, tilt_state(start, z0), dt)
                .map_err(SequencerError::Support)?;
            for _ in 0..ticks {
                it.step(body, model, &sp, [0.0; 2])
                    .map_err(SequencerError::Support)?;
            }
            Ok(v4(rel_state(it.state(), z1)))
        };
        let base = end(s0, n0)?;
        // Central steps of 1 mm and 1 cm/s: the maps are linear for a point mass, and the
        // body's inertia terms are smooth about the motion. Over a long phase a step grows
        // like the pendulum's cosh(t / √(z/g)) (a 2.1 s stand: ×900, out of the chart's
        // range): the steps are divided by that growth.
        let growth = if z0.p > 0.0 && g > 0.0 {
            (duration / (z0.p / g).sqrt()).cosh().clamp(1.0, 1e4)
        } else {
            1.0
        };
        let h = [1e-3, 1e-3, 1e-2, 1e-2].map(|x| x / growth);
        let hk = 1e-3 / growth;
        let mut a = Matrix4::zeros();
        for i in 0..4 {
            let (mut up, mut down) = (s0, s0);
            up[i] += h[i];
            down[i] -= h[i];
            a.set_column(i, &((end(up, n0)? - end(down, n0)?) / (2.0 * h[i])));
        }
        let mut k = [[Vector4::zeros(); 2]; KNOTS];
        for j in 0..KNOTS {
            for axis in 0..2 {
                let (mut up, mut down) = (*n0, *n0);
                up[j][axis] += hk;
                down[j][axis] -= hk;
                k[j][axis] = (end(s0, &up)? - end(s0, &down)?) / (2.0 * hk);
            }
        }
        let mut b = Matrix4::zeros();
        for (j, kj) in k.iter().enumerate() {
            let w = knot_fraction(j);
            for axis in 0..2 {
                let col0 = b.column(axis) + kj[axis] * (1.0 - w);
                let col1 = b.column(2 + axis) + kj[axis] * w;
                b.set_column(axis, &col0);
                b.set_column(2 + axis, &col1);
            }
        }
        let b_inv = b
            .try_inverse()
            .ok_or(SequencerError::Uncontrollable { phase: name })?;
        let mut c = base - a * v4(s0);
        for (kj, nj) in k.iter().zip(n0) {
            c -= kj[0] * nj[0] + kj[1] * nj[1];
        }
        let m = b_inv * a;
        let mut gain = [[0.0; 4]; 4];
        for (r, row) in gain.iter_mut().enumerate() {
            for (col, v) in row.iter_mut().enumerate() {
                *v = m[(r, col)];
            }
        }
        if !gain.iter().flatten().all(|v| v.is_finite()) {
            return Err(SequencerError::Uncontrollable { phase: name });
        }
        Ok(Linear {
            a,
            k,
            b_inv,
            c,
            gain,
            z,
            duration,
        })
    }

    /// The end-state share of the knots `n`.
    fn of_knots(&self, n: &Knots) -> Vector4<f64> {
        let mut e = Vector4::zeros();
        for (kj, nj) in self.k.iter().zip(n) {
            e += kj[0] * nj[0] + kj[1] * nj[1];
        }
        e
    }

    /// The knots from `start` to `target`: the nominal `n` plus the ZMP ramp that steers
    /// the end onto `target`; and the orbit target that holds it.
    fn design(&self, start: [f64; 4], target: [f64; 4], n: &Knots) -> (Knots, OrbitTarget) {
        let q = self.b_inv * (v4(target) - self.a * v4(start) - self.c - self.of_knots(n));
        let r = ramp_knots(&a4(&q));
        let mut kn = *n;
        for (k, rj) in kn.iter_mut().zip(&r) {
            k[0] += rj[0];
            k[1] += rj[1];
        }
        (
            kn,
            OrbitTarget {
                touchdown: start,
                liftoff: target,
                gain: self.gain,
            },
        )
    }

    /// The ZMP ramp (no nominal knots) from `start` to `target`.
    fn ramp(&self, start: [f64; 4], target: [f64; 4]) -> Vector4<f64> {
        self.b_inv * (v4(target) - self.a * v4(start) - self.c)
    }

    /// The ZMP ramp (no nominal knots) from `start` to `t0 + v · t1`, as `q0 + v · q1`.
    fn design_affine(&self, start: [f64; 4], t0: [f64; 4], t1: [f64; 4]) -> ([f64; 4], [f64; 4]) {
        let q0 = self.b_inv * (v4(t0) - self.a * v4(start) - self.c);
        let q1 = self.b_inv * v4(t1);
        (a4(&q0), a4(&q1))
    }
}

/// The world point `x` as the heading frame `h` (rad) about `o` sees it, as a point about
/// `o` again (the soles in a stand's or a double support box's frame): `o` plus `x − o`
/// turned by `−h`.
fn in_frame(h: f64, x: [f64; 3], o: [f64; 3]) -> [f64; 3] {
    let d = rotate(-h, [x[0] - o[0], x[1] - o[1]]);
    [o[0] + d[0], o[1] + d[1], x[2]]
}

/// World state `world` relative to a support point `o` in the heading frame `h` (rad).
fn rel_at(h: f64, world: [f64; 4], o: [f64; 3]) -> [f64; 4] {
    rotate4(-h, [world[0] - o[0], world[1] - o[1], world[2], world[3]])
}
/// [`rel_at`] back to the world.
fn world_at(h: f64, rel: [f64; 4], o: [f64; 3]) -> [f64; 4] {
    let w = rotate4(h, rel);
    [w[0] + o[0], w[1] + o[1], w[2], w[3]]
}

/// An orbit state `lo` (`[x, y, ẋ, ẏ]`, heading frame) moved by `lean` (x-y, m), its
/// velocity turned by `turn` (rad). A stance turning the heading by `τ` is designed in
/// the frame of its middle heading: from the touchdown turned by `−τ/2` to the lift-off
/// turned by `τ/2` (the sideways sway then changes the forward speed equally at both
/// ends and the forward ZMP ramp stays the straight run's); the next foothold is placed
/// from wherever the CoM lifts off.
fn turned(lo: [f64; 4], lean: [f64; 2], turn: f64) -> [f64; 4] {
    let v = rotate(turn, [lo[2], lo[3]]);
    [lo[0] + lean[0], lo[1] + lean[1], v[0], v[1]]
}

/// The state `x0 + v x1` of an orbit affine in the speed `v` (the right foot's), for foot
/// `f` (the left one mirrored in y).
fn orbit_state(x: &[[f64; 4]; 2], f: Foot, v: f64) -> [f64; 4] {
    let mut r = [0.0; 4];
    for (i, ri) in r.iter_mut().enumerate() {
        *ri = x[0][i] + v * x[1][i];
    }
    if f == Foot::Left {
        r[1] = -r[1];
        r[3] = -r[3];
    }
    r
}

/// The push-off durations tried, as fractions of [`SequencerParams::push_time`], longest
/// first (see [`Sequencer::new`]).
const PUSH_FRACTIONS: [f64; 6] = [1.0, 0.875, 0.75, 0.625, 0.5, 0.375];

/// The map `map_of(t)` of the longest `t` among [`PUSH_FRACTIONS`] of `longest` (whole
/// ticks) whose ZMP ramp `ramp(map, foot)` keeps inside the sole of either foot with the
/// margin; the shortest when none does.
fn longest_fitting(
    p: &SequencerParams,
    longest: f64,
    name: &'static str,
    map_of: &dyn Fn(f64) -> Result<Linear, SequencerError>,
    ramp: &dyn Fn(&Linear, Foot) -> [f64; 4],
) -> Result<Linear, SequencerError> {
    let mut chosen = None;
    for fr in PUSH_FRACTIONS {
        let t = ((longest * fr / p.dt).round() * p.dt).max(p.dt);
        let lin = map_of(t)?;
        let fits = [Foot::Right, Foot::Left].iter().all(|&f| {
            let sole = match f {
                Foot::Right => p.sole,
                Foot::Left => p.sole.mirrored(),
            };
            let b = inside(&sole, p.zmp_margin);
            ramp_knots(&ramp(&lin, f)).iter().all(|k| fits2(k, &b))
        });
        chosen = Some(lin);
        if fits {
            break;
        }
    }
    chosen.ok_or(SequencerError::Uncontrollable { phase: name })
}

/// Where a push-off with the map `push` towards the lift-off state `lo` starts, at rest
/// (relative to the foothold, m): the position whose push needs the smallest ZMP ramp
/// (least squares over its four offsets); and that ramp.
fn push_fit(push: &Linear, lo: [f64; 4]) -> ([f64; 2], [f64; 4]) {
    let u = push.b_inv * (v4(lo) - push.c);
    // q = u − G p, G the deadbeat gain's position columns.
    let g = &push.gain;
    let m = [0, 1, 2, 3].map(|i| [g[i][0], g[i][1]]);
    let p = fit_position(&m, &a4(&u));
    let q = [0, 1, 2, 3].map(|i| u[i] - m[i][0] * p[0] - m[i][1] * p[1]);
    (p, q)
}

/// Where a landing with the map `land` from `start` (relative to the foothold) comes to
/// rest (m): the position whose landing needs the smallest ZMP ramp; and that ramp.
fn land_fit(land: &Linear, start: [f64; 4]) -> ([f64; 2], [f64; 4]) {
    let l = land;
    let u = l.b_inv * (-(l.a * v4(start)) - l.c);
    // q = u + H p, H the first two columns of b⁻¹: fit u − (−H) p.
    let m = [0, 1, 2, 3].map(|i| [-l.b_inv[(i, 0)], -l.b_inv[(i, 1)]]);
    let p = fit_position(&m, &a4(&u));
    let q = [0, 1, 2, 3].map(|i| u[i] - m[i][0] * p[0] - m[i][1] * p[1]);
    (p, q)
}

/// The part of `poly` a design may use: `margin` of its half extent off each edge.
fn inside(poly: &SupportPolygon, margin: f64) -> [[f64; 2]; 2] {
    let (hx, hy) = (
        0.5 * (poly.x_max - poly.x_min),
        0.5 * (poly.y_max - poly.y_min),
    );
    [
        [poly.x_min + margin * hx, poly.x_max - margin * hx],
        [poly.y_min + margin * hy, poly.y_max - margin * hy],
    ]
}

/// Speed `i` of [`STANCE_SPEEDS`] from 0 to `max`, m/s.
fn stance_speed(max: f64, i: usize) -> f64 {
    max * i as f64 / (STANCE_SPEEDS - 1) as f64
}

/// Knots `(t, X, Y)` of the values `n` over a phase of `d` seconds.
fn knots_of(n: &Knots, d: f64) -> [[f64; 3]; KNOTS] {
    let mut k = [[0.0; 3]; KNOTS];
    for (j, kj) in k.iter_mut().enumerate() {
        *kj = [d * knot_fraction(j), n[j][0], n[j][1]];
    }
    k
}

/// The nominal knots of a shift of the CoM from `from` to `to` (`[x, y, ẋ, ẏ]`, support
/// frame, m and m/s) over `d` seconds at height `z` (m): the linear inverted pendulum's
/// ZMP `p − (z/g) p̈` of the quintic from one to the other (no acceleration at either end).
fn shift_knots(
    from: [f64; 4],
    to: [f64; 4],
    d: f64,
    z: f64,
    g: f64,
) -> Result<Knots, QuinticError> {
    let mut n = [[0.0; 2]; KNOTS];
    for axis in 0..2 {
        let q = Quintic::new(
            d,
            Boundary::new(from[axis], from[2 + axis], 0.0),
            Boundary::new(to[axis], to[2 + axis], 0.0),
        )?;
        for (j, nj) in n.iter_mut().enumerate() {
            let b = q.eval(d * knot_fraction(j));
            nj[axis] = b.p - z / g * b.a;
        }
    }
    Ok(n)
}

/// `b − a`, knot by knot.
fn knot_diff(a: &Knots, b: &Knots) -> Knots {
    let mut d = *b;
    for (dj, aj) in d.iter_mut().zip(a) {
        dj[0] -= aj[0];
        dj[1] -= aj[1];
    }
    d
}

/// The `p` minimising `|u − M p|` (least squares; `M` 4×2); 0 when `M`'s columns are
/// degenerate.
fn fit_position(m: &[[f64; 2]; 4], u: &[f64; 4]) -> [f64; 2] {
    let (mut a, mut b) = ([[0.0; 2]; 2], [0.0; 2]);
    for (row, ui) in m.iter().zip(u) {
        for i in 0..2 {
            b[i] += row[i] * ui;
            for j in 0..2 {
                a[i][j] += row[i] * row[j];
            }
        }
    }
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let scale = a[0][0].abs() + a[1][1].abs();
    if !(det.abs() > 1e-12 * scale * scale) {
        return [0.0; 2];
    }
    [
        (a[1][1] * b[0] - a[0][1] * b[1]) / det,
        (a[0][0] * b[1] - a[1][0] * b[0]) / det,
    ]
}

/// The interval of `v` where every knot of `n0 + v n1` lies in `box_`, intersected with
/// `[lo, hi]`; `None` if empty.
fn feasible_speeds(
    n0: &Knots,
    n1: &Knots,
    box_: &[[f64; 2]; 2],
    lo: f64,
    hi: f64,
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (lo, hi);
    for (a, b) in n0.iter().zip(n1) {
        for axis in 0..2 {
            let [u, w] = box_[axis];
            if b[axis].abs() < 1e-12 {
                if !(a[axis] >= u && a[axis] <= w) {
                    return None;
                }
                continue;
            }
            let (x, y) = ((u - a[axis]) / b[axis], (w - a[axis]) / b[axis]);
            lo = lo.max(x.min(y));
            hi = hi.min(x.max(y));
        }
    }
    if lo <= hi { Some((lo, hi)) } else { None }
}

/// Whether the point `k` lies in `box_`.
fn fits2(k: &[f64; 2], box_: &[[f64; 2]; 2]) -> bool {
    (0..2).all(|i| k[i] >= box_[i][0] && k[i] <= box_[i][1])
}

/// The largest violation of `box_` by the knots `n0 + v n1`, m.
fn violation(n0: &Knots, n1: &Knots, v: f64, box_: &[[f64; 2]; 2]) -> f64 {
    let mut m = 0.0f64;
    for (a, b) in n0.iter().zip(n1) {
        for axis in 0..2 {
            let x = a[axis] + v * b[axis];
            m = m.max(box_[axis][0] - x).max(x - box_[axis][1]);
        }
    }
    m
}

/// A foot's trajectory boundary in x, y, z (world, m, m/s, m/s²).
type FootBoundary = [Boundary; 3];

fn rest_at(p: [f64; 3]) -> FootBoundary {
    [
        Boundary::rest(p[0]),
        Boundary::rest(p[1]),
        Boundary::rest(p[2]),
    ]
}

/// The nominal swing of a foot from `from` to `to` over `t` seconds starting at local swing
/// time 0: rest to rest along quintics in x and y, height [`swing_height`] above the
/// ground.
#[derive(Clone, Copy, Debug)]
struct SwingCurve {
    from: [f64; 3],
    to: [f64; 3],
    t: f64,
    height: f64,
    land_speed: f64,
}

impl SwingCurve {
    fn at(&self, tau: f64) -> Result<FootBoundary, QuinticError> {
        let x = Quintic::new(
            self.t,
            Boundary::rest(self.from[0]),
            Boundary::rest(self.to[0]),
        )?;
        let y = Quintic::new(
            self.t,
            Boundary::rest(self.from[1]),
            Boundary::rest(self.to[1]),
        )?;
        let h = swing_height(tau, self.t, self.height, self.land_speed);
        Ok([
            x.eval(tau),
            y.eval(tau),
            Boundary::new(self.from[2] + h.p, h.v, h.a),
        ])
    }
}

/// A swing piece from `a` to `b` over `d` seconds.
fn piece(d: f64, a: &FootBoundary, b: &FootBoundary) -> Result<FootMotion, QuinticError> {
    Ok(FootMotion::Swing {
        x: Quintic::new(d, a[0], b[0])?,
        y: Quintic::new(d, a[1], b[1])?,
        z: Quintic::new(d, a[2], b[2])?,
    })
}

/// A design: the phase, the new tail, its designed world end state `[x, y, ẋ, ẏ]` (m,
/// m/s), its stride's speed (m/s, 0 standing) and the limit met.
type Designed = (Phase, Tail, [f64; 4], f64, Option<Limit>);

/// The newest designed phase, from which the next one is designed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Tail {
    /// Standing between the feet, at rest (designed).
    Hold,
    /// Shifting onto `foot` (designed to end at rest above it).
    Shift(Foot),
    /// Pushing off on `foot`.
    PushOff(Foot),
    /// Running stance on `foot`.
    Stance(Foot),
    /// Flight; `lands` lands next.
    Flight { lands: Foot },
    /// Landing stance on `foot`.
    Land(Foot),
    /// Shifting onto `foot` to rest above its sole's centre, for a jump.
    Balance(Foot),
    /// On `foot` at rest, the other one lifting.
    Lift(Foot),
    /// On `foot`, ending in a jump's or a hop's lift-off.
    Takeoff(Foot),
    /// A jump's or a hop's flight, landing back on `foot`.
    JumpFlight(Foot),
    /// On `foot`, landing from the last jump and rising to rest.
    Perched(Foot),
    /// On `foot` at rest, the other one set down.
    SetDown(Foot),
}

/// Runs commanded gaits tick by tick: a [`Planner`] over a rolling plan, and the designs
/// that extend it (module docs). Holds everything inline: no allocation; each tick is a
/// planner tick, plus one O(1) design at each phase boundary.
#[derive(Clone, Copy, Debug)]
pub struct Sequencer {
    planner: Planner<SEQUENCER_PHASES>,
    params: SequencerParams,
    gravity: f64,
    hold: Linear,
    shift: Linear,
    push: Linear,
    /// The running stance's map on each foot ([`Foot::index`]), about the periodic orbit
    /// of each speed of [`STANCE_SPEEDS`] evenly spaced from 0 to the largest.
    stances: [[Linear; STANCE_SPEEDS]; 2],
    land: Linear,
    /// From between the feet to rest above one sole's centre ([`jump::balance_time`]).
    balance: Linear,
    /// The jump's and the hop's supports ([`Vertical::index`]).
    jump_maps: [JumpMaps; 2],
    /// Jumps or hops of the newest command not designed yet.
    jumps_left: u32,
    /// The free foot's offset from the CoM while on one leg (world axes, m).
    tuck: [f64; 3],
    /// Flight time of the newest designed takeoff, s, and its gait.
    jump_tf: f64,
    vertical: Vertical,
    /// The right foot's periodic touchdown and lift-off states: `x0 + v · x1`.
    orbit_td: [[f64; 4]; 2],
    orbit_lo: [[f64; 4]; 2],
    requested: GaitCommand,
    status: CommandStatus,
    tail: Tail,
    /// Designed world CoM `[x, y, ẋ, ẏ]` at the tail's end.
    tail_end: [f64; 4],
    /// Speed of the tail's stride (0 standing), m/s.
    tail_speed: f64,
    /// Yaw rate of the tail's stride (0 standing, pushing off, landing), rad/s.
    tail_yaw_rate: f64,
    /// The body's designed heading at the tail's end (rad, world z): the next phase's
    /// heading frame.
    heading: f64,
    /// The lean and its drift (heading frame x-y, m, [`lean`](Self::lean)) the newest
    /// foothold was placed for: the stance landing on it keeps them.
    placed: ([f64; 2], [f64; 2]),
    /// The heading change (rad) the stance on the newest foothold was placed for: it
    /// turns that much, whatever the command by then (a new yaw rate applies from the
    /// next foothold on).
    turn_next: f64,
    /// The lateral speed (m/s) the newest foothold was placed for: the stance on it lifts
    /// off drifting at it.
    lateral_next: f64,
    /// Lateral speed of the tail's stride (0 standing, pushing off, landing), m/s.
    tail_lateral: f64,
    /// Where each foot is, or lands next (world, m).
    footholds: [[f64; 3]; 2],
    /// The swinging foot's boundary at the tail's end, and its last foothold.
    swing: Option<(Foot, FootBoundary)>,
    /// Phase index the sequencer last extended the plan from.
    entered: usize,
    /// Whether the newest phase is a stand after a stand (at rest between the feet).
    settled: bool,
    /// Designs replaced before they ran ([`Sequencer::replaced`]).
    replaced: u64,
}

impl Sequencer {
    /// A robot of `body` standing at rest with its sole centres at `(0, ±stance_width/2,
    /// 0)` (left foot at +y) and its CoM `stand_height` above their midpoint, the origin.
    /// Finds the phase maps (module docs): about 50 full-body integrations of a phase,
    /// once; no tick does this.
    pub fn new(body: RigidBody, params: SequencerParams) -> Result<Self, SequencerError> {
        params.check().map_err(SequencerError::Invalid)?;
        let p = &params;
        let g = body.gravity();
        let vz = 0.5 * g * p.flight_time;
        let (zs, zn) = (p.stand_height, p.z_nominal);
        let flat = |d: f64| -> Result<ZSchedule, SequencerError> {
            Ok(ZSchedule::single(Quintic::constant(d, zs)?))
        };
        let run_z = Quintic::new(
            p.support_time,
            Boundary::new(zn, -vz, -g),
            Boundary::new(zn, vz, -g),
        )?;
        let m = p.model;
        let hold = Linear::new(&body, m, flat(p.hold_time)?, p.dt, "stand")?;
        let shift = Linear::new(&body, m, flat(p.shift_time)?, p.dt, "shift")?;
        let stance = Linear::new(&body, m, ZSchedule::single(run_z), p.dt, "stance")?;
        let w = p.stance_width;
        let stride_time = p.support_time + p.flight_time;
        let (td0, lo0) = periodic_states(&body, m, &run_z, p.flight_time, 0.0, w)
            .map_err(SequencerError::Run)?;
        let (td1, lo1) = periodic_states(&body, m, &run_z, p.flight_time, stride_time, w)
            .map_err(SequencerError::Run)?;
        let d = |a: [f64; 4], b: [f64; 4]| [b[0] - a[0], b[1] - a[1], b[2] - a[2], b[3] - a[3]];
        let (orbit_td, orbit_lo) = ([td0, d(td0, td1)], [lo0, d(lo0, lo1)]);
        // The push-off: the longest of PUSH_FRACTIONS of push_time whose push from rest
        // into the run's lift-off (at speed 0, either foot) keeps its ZMP ramp in the
        // sole's inner part; on a narrow sole the lateral lift-off velocity needs a short
        // push (the CoM cannot start far enough inboard of a ZMP it must stay on).
        let push = longest_fitting(
            p,
            p.push_time,
            "push-off",
            &|t| {
                let z = Quintic::new(t, Boundary::rest(zs), Boundary::new(zn, vz, -g))?;
                Linear::new(&body, m, ZSchedule::single(z), p.dt, "push-off")
            },
            &|lin, f| push_fit(lin, orbit_state(&orbit_lo, f, 0.0)).1,
        )?;
        // The landing likewise: the longest whose landing from the run's touchdown (at
        // speed 0, either foot) to rest keeps its ZMP ramp in the sole's inner part.
        let land = longest_fitting(
            p,
            p.land_time,
            "landing",
            &|t| {
                let z = Quintic::new(t, Boundary::new(zn, -vz, -g), Boundary::rest(zs))?;
                Linear::new(&body, m, ZSchedule::single(z), p.dt, "landing")
            },
            &|lin, f| land_fit(lin, orbit_state(&orbit_td, f, 0.0)).1,
        )?;
        // The stance about each speed's orbit: its ZMP knots the rest map's design from
        // touchdown to lift-off, then the map about that motion.
        let mut stances = [[stance; STANCE_SPEEDS]; 2];
        for (fi, maps) in stances.iter_mut().enumerate() {
            let f = if fi == Foot::Right.index() {
                Foot::Right
            } else {
                Foot::Left
            };
            for (i, map) in maps.iter_mut().enumerate() {
                let v = stance_speed(p.max_speed, i);
                let (td, lo) = (orbit_state(&orbit_td, f, v), orbit_state(&orbit_lo, f, v));
                let (n, _) = stance.design(td, lo, &[[0.0; 2]; KNOTS]);
                *map =
                    Linear::about(&body, m, stance.z, p.dt, "stance", td, &n).map_err(
                        |e| match e {
                            SequencerError::Support(error) => {
                                SequencerError::Orbit { speed: v, error }
                            }
                            e => e,
                        },
                    )?;
            }
        }
        let balance = Linear::new(&body, m, flat(balance_time(p, g)?)?, p.dt, "shift")?;
        let jump_maps = [
            JumpMaps::new(&body, p, &p.jump, "jump")?,
            JumpMaps::new(&body, p, &p.hop, "hop")?,
        ];
        let feet = [[0.0, 0.5 * w, 0.0], [0.0, -0.5 * w, 0.0]];
        let first = Self::stand_to(&hold, p, g, feet, 0.0, [0.0; 4], [0.0; 4])?;
        let mut plan =
            Plan::<SEQUENCER_PHASES>::new(p.dt, p.model, SupportState::default(), 0.0, g)
                .map_err(SequencerError::Plan)?;
        plan.push(first).map_err(SequencerError::Plan)?;
        let planner = Planner::new(body, plan).map_err(SequencerError::Step)?;
        let status = CommandStatus {
            requested: GaitCommand::Stand,
            applied: GaitCommand::Stand,
            limit: None,
            phase_index: 0,
        };
        let mut s = Sequencer {
            planner,
            params,
            gravity: g,
            hold,
            shift,
            push,
            stances,
            land,
            balance,
            jump_maps,
            jumps_left: 0,
            tuck: [0.0; 3],
            jump_tf: p.jump.flight_time,
            vertical: Vertical::Jump,
            orbit_td,
            orbit_lo,
            requested: GaitCommand::Stand,
            status,
            tail: Tail::Hold,
            tail_end: [0.0; 4],
            tail_speed: 0.0,
            tail_yaw_rate: 0.0,
            heading: 0.0,
            placed: ([0.0; 2], [0.0; 2]),
            turn_next: 0.0,
            lateral_next: 0.0,
            tail_lateral: 0.0,
            footholds: feet,
            swing: None,
            entered: 0,
            settled: false,
            replaced: 0,
        };
        s.extend()?;
        Ok(s)
    }

    /// Ask for `command`; it applies from the next phase boundary where it is feasible. On
    /// error the previous command stays in force.
    pub fn command(&mut self, command: GaitCommand) -> Result<(), CommandError> {
        if let GaitCommand::Run {
            speed,
            yaw_rate,
            lateral_speed,
        } = command
        {
            if !lateral_speed.is_finite() {
                return Err(CommandError::Invalid(InvalidParameter {
                    field: "lateral_speed",
                    value: lateral_speed,
                    allowed: "finite m/s (beyond Sequencer::max_lateral_speed it drifts at that: Limit::LateralSpeedClamped)",
                }));
            }
            if !(speed.is_finite() && speed >= 0.0) {
                return Err(CommandError::Invalid(InvalidParameter {
                    field: "speed",
                    value: speed,
                    allowed: ">= 0 m/s (above SequencerParams::max_speed it runs at max_speed: Limit::SpeedClamped)",
                }));
            }
            if !yaw_rate.is_finite() {
                return Err(CommandError::Invalid(InvalidParameter {
                    field: "yaw_rate",
                    value: yaw_rate,
                    allowed: "finite rad/s (beyond SequencerParams::max_yaw_rate it turns at max_yaw_rate: Limit::YawRateClamped)",
                }));
            }
        }
        if let GaitCommand::Jump { flight_time, count } | GaitCommand::Hop { flight_time, count } =
            command
        {
            if !(flight_time.is_finite() && flight_time > 0.0) {
                return Err(CommandError::Invalid(InvalidParameter {
                    field: "flight_time",
                    value: flight_time,
                    allowed: "> 0 s (above the shape's max_flight_time it flies that long: Limit::FlightTimeClamped)",
                }));
            }
            if count == 0 {
                return Err(CommandError::Invalid(InvalidParameter {
                    field: "count",
                    value: 0.0,
                    allowed: ">= 1",
                }));
            }
            self.jumps_left = count;
        }
        self.requested = command;
        self.status.requested = command;
        self.start_now();
        Ok(())
    }

    /// A command to move arriving while the robot stands settled: the stand designed after
    /// the running one (not entered yet; at rest between the feet, as the running one
    /// ends) is designed again for the command, so that it starts when the running stand
    /// ends instead of one stand later. Nothing changes if the design fails.
    fn start_now(&mut self) {
        let moving = matches!(self.requested, GaitCommand::Run { .. }) || self.jumping();
        let waiting = self.planner.plan().len() > self.planner.phase_index() + 1;
        if !(moving && self.settled && self.tail == Tail::Hold && waiting) {
            return;
        }
        let saved = *self;
        if self.planner.pop_phase().is_some() && self.extend().is_ok() {
            self.replaced += 1;
        } else {
            *self = saved;
        }
    }

    /// How many designs were replaced before they ran (a command to move arriving while
    /// standing settled replaces the next stand): each time, the plan's newest phase is a
    /// new one under the same index. A copy of the plan replaces its newest phase too.
    pub fn replaced(&self) -> u64 {
        self.replaced
    }

    /// Advance one control period (see [`Planner::advance`]) and, on entering a phase,
    /// design the next one.
    pub fn advance(&mut self, zmp_correction: [f64; 2]) -> Result<&Sample, SequencerError> {
        self.advance_with(zmp_correction, &mut |_: &Touchdown| None)
    }

    /// [`advance`](Self::advance) with a say in how support phases start (see
    /// [`Planner::advance_with`]: the simulation's measured touchdowns).
    pub fn advance_with(
        &mut self,
        zmp_correction: [f64; 2],
        touchdown: &mut dyn FnMut(&Touchdown) -> Option<Cartesian>,
    ) -> Result<&Sample, SequencerError> {
        self.planner
            .advance_with(zmp_correction, touchdown)
            .map_err(SequencerError::Step)?;
        if self.planner.phase_index() != self.entered {
            self.entered = self.planner.phase_index();
            self.planner.retire_done();
            self.extend()?;
        }
        Ok(self.planner.current())
    }

    /// The current sample.
    pub fn current(&self) -> &Sample {
        self.planner.current()
    }
    /// The planner (its plan holds the phase running and the next one).
    pub fn planner(&self) -> &Planner<SEQUENCER_PHASES> {
        &self.planner
    }
    /// What the sequencer does about the newest command.
    pub fn status(&self) -> &CommandStatus {
        &self.status
    }
    /// The parameters.
    pub fn params(&self) -> &SequencerParams {
        &self.params
    }
    /// Whether the newest designed phase is a stand that starts and ends at rest between
    /// the feet (a stand after a stand): nothing moves until a command to run.
    pub fn is_settled(&self) -> bool {
        self.settled
    }

    /// Whether the robot is done with every command so far: settled
    /// ([`is_settled`](Self::is_settled)), not asked to run, no jump or hop left to design.
    pub fn is_done(&self) -> bool {
        self.settled && !matches!(self.requested, GaitCommand::Run { .. }) && !self.jumping()
    }

    /// A stand on `feet` with the map `lin` from `start` to `target` (relative to the feet's
    /// midpoint), the ZMP that of a quintic shift between them plus the steering ramp, its
    /// orbit target attached.
    #[allow(clippy::too_many_arguments)]
    fn stand_to(
        lin: &Linear,
        p: &SequencerParams,
        g: f64,
        feet: [[f64; 3]; 2],
        heading: f64,
        start: [f64; 4],
        target: [f64; 4],
    ) -> Result<Phase, SequencerError> {
        let (kn, orbit) = Self::stand_knots(lin, p, g, start, target)?;
        Self::stand_with(lin, p, g, feet, heading, &kn, orbit)
    }

    /// [`stand_to`](Self::stand_to) on the current footholds, in the current heading frame.
    fn stand_here(
        &self,
        lin: &Linear,
        start: [f64; 4],
        target: [f64; 4],
    ) -> Result<Phase, SequencerError> {
        let p = &self.params;
        Self::stand_to(
            lin,
            p,
            self.gravity,
            self.footholds,
            self.heading,
            start,
            target,
        )
    }

    /// The knots and orbit target of [`stand_to`](Self::stand_to).
    fn stand_knots(
        lin: &Linear,
        p: &SequencerParams,
        g: f64,
        start: [f64; 4],
        target: [f64; 4],
    ) -> Result<(Knots, OrbitTarget), SequencerError> {
        let n = shift_knots(start, target, lin.duration, p.stand_height, g)?;
        Ok(lin.design(start, target, &n))
    }

    /// A stand on `feet` (world) in the heading frame `heading` (rad) with the map `lin`,
    /// knots `kn` and `orbit`.
    fn stand_with(
        lin: &Linear,
        p: &SequencerParams,
        g: f64,
        feet: [[f64; 3]; 2],
        heading: f64,
        kn: &Knots,
        orbit: OrbitTarget,
    ) -> Result<Phase, SequencerError> {
        // The soles about the feet's midpoint in the heading frame: the stand's polygon.
        let [l, r] = feet;
        let mid = [0.5 * (l[0] + r[0]), 0.5 * (l[1] + r[1]), l[2]];
        let local = feet.map(|x| in_frame(heading, x, mid));
        let mut phase = stand_phase(local, &p.sole, lin.z, &knots_of(kn, lin.duration), g)
            .map_err(SequencerError::Stand)?;
        if let PhaseKind::Stand { phase: sp, .. } = &mut phase.kind {
            *sp = sp
                .with_orbit(orbit)
                .with_heading(heading, 0.0)
                .map_err(SequencerError::Support)?;
        }
        phase.feet = [
            FootMotion::Planted(l),
            FootMotion::Planted([r[0], r[1], l[2]]),
        ];
        Ok(phase)
    }

    fn sole_of(&self, f: Foot) -> SupportPolygon {
        match f {
            Foot::Right => self.params.sole,
            Foot::Left => self.params.sole.mirrored(),
        }
    }

    /// The periodic orbit's touchdown or lift-off state of foot `f` at speed `v`.
    fn orbit(&self, lo: bool, f: Foot, v: f64) -> [f64; 4] {
        orbit_state(if lo { &self.orbit_lo } else { &self.orbit_td }, f, v)
    }

    /// The running stance's map on `f` nearest the speed `v`.
    fn stance_map(&self, f: Foot, v: f64) -> &Linear {
        let max = self.params.max_speed;
        let i = if max > 0.0 {
            ((v / max) * (STANCE_SPEEDS - 1) as f64).round()
        } else {
            0.0
        };
        let i = if i.is_finite() {
            i.clamp(0.0, (STANCE_SPEEDS - 1) as f64) as usize
        } else {
            0
        };
        &self.stances[f.index()][i]
    }

    /// The orbit's `[x0, x1]` (affine in the speed) for foot `f`.
    fn orbit_affine(&self, lo: bool, f: Foot) -> ([f64; 4], [f64; 4]) {
        let a = self.orbit(lo, f, 0.0);
        let b = self.orbit(lo, f, 1.0);
        (a, [b[0] - a[0], b[1] - a[1], b[2] - a[2], b[3] - a[3]])
    }

    /// The commanded speed (0 for a stand).
    fn requested_speed(&self) -> f64 {
        match self.requested {
            GaitCommand::Run { speed, .. } => speed,
            _ => 0.0,
        }
    }

    /// The heading change of a running stride at speed `v` (m/s) at the commanded yaw rate
    /// (rad), clamped to [`SequencerParams::max_yaw_rate`] and to
    /// [`SequencerParams::max_turn_acceleration`] over `v`, with the limit met.
    fn stride_turn(&self, v: f64) -> (f64, Option<Limit>) {
        let p = &self.params;
        let want = match self.requested {
            GaitCommand::Run { yaw_rate, .. } => yaw_rate,
            _ => 0.0,
        };
        // `a / v` is infinite for an unbounded `a` (or a stride at rest).
        let max = if v > 0.0 {
            p.max_yaw_rate.min(p.max_turn_acceleration / v)
        } else {
            p.max_yaw_rate
        };
        let w = want.clamp(-max, max);
        let limit = if w != want {
            Some(Limit::YawRateClamped { yaw_rate: w })
        } else {
            None
        };
        (w * (p.support_time + p.flight_time), limit)
    }

    /// The largest lateral speed the run drifts at, m/s
    /// ([`SequencerParams::lateral_speed_bound`]): [`SequencerParams::max_lateral_speed`]
    /// and what the stance width allows.
    pub fn max_lateral_speed(&self) -> f64 {
        self.params.lateral_speed_bound()
    }

    /// The sideways drift of the run at lateral speed `u` (m/s) in a stance's state
    /// (`[x, y, ẋ, ẏ]`, heading frame): the forward orbit's motion at that speed (the
    /// point mass's odd motion about mid-stance, ZMP at the sole's centre), turned onto
    /// the lateral axis; the lift-off's with `lo`, the touchdown's without. Linear in `u`.
    fn drift(&self, lo: bool, u: f64) -> [f64; 4] {
        let slope = if lo {
            self.orbit_lo[1]
        } else {
            self.orbit_td[1]
        };
        [0.0, u * slope[0], 0.0, u * slope[2]]
    }

    /// The lateral speed (m/s) the next foothold is placed for after a stance on `f` at
    /// speed `v` lifting off at the world state `end` drifting at `from`, the stance on it
    /// turning by `turn` (rad) in the frame `heading` (rad) of its middle: towards the
    /// commanded one clamped to [`max_lateral_speed`](Self::max_lateral_speed) (0 for
    /// anything but a run), with its lean ([`lean`](Self::lean)) and the foothold. The
    /// change is the foothold's placement ([`lean`](Self::lean)); it is halved (up to 5
    /// times, then none) until this step and the next (narrowed by the changing foothold's
    /// offset from the steady drift's) keep the soles' lateral distance the bound leaves
    /// (`stance_width − 2 max_lateral_speed · T`, `T` the stride's time: the sole's width
    /// at the stance width's own bound). O(1): the lean and the foothold are affine in the
    /// lateral speed.
    #[allow(clippy::type_complexity)]
    fn lateral_step(
        &self,
        f: Foot,
        v: f64,
        end: [f64; 4],
        heading: f64,
        turn: f64,
        from: f64,
    ) -> (f64, ([f64; 2], [f64; 2]), [f64; 3], Option<Limit>) {
        let p = &self.params;
        let o = f.other();
        let max = self.max_lateral_speed();
        let (want, clamped) = match self.requested {
            GaitCommand::Run { lateral_speed, .. } => {
                let w = lateral_speed.clamp(-max, max);
                (w, w != lateral_speed)
            }
            _ => (0.0, false),
        };
        let at = |u: f64| {
            let placed = self.lean(o, v, turn, from, u);
            let next = self.next_foothold(f, v, end, heading, placed.0);
            (placed, next)
        };
        if want == from {
            let (placed, next) = at(want);
            let limit = clamped.then_some(Limit::LateralSpeedClamped {
                lateral_speed: want,
            });
            return (want, placed, next, limit);
        }
        let (a, b) = (at(from), at(want));
        // How far the changing stance's foothold lies off the steady drift's (the lean is
        // affine in both drifts): the step after it narrows by that much.
        let steady = self.lean(o, v, turn, want, want).0;
        let off = rotate(-heading, [b.0.0[0] - steady[0], b.0.0[1] - steady[1]])[1];
        let mix = |x: f64, y: f64, s: f64| x + s * (y - x);
        let stance = self.footholds[f.index()];
        let t = p.support_time + p.flight_time;
        // The soles' lateral distance the steady drift at the bound leaves, with the
        // change's room: the sole's width unless `max_lateral_speed` is lower.
        let gap = p.stance_width - 2.0 * max * t;
        // The shares of the change tried, largest first; with none of them fitting, no
        // change.
        for s in [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125] {
            let u = mix(from, want, s);
            let placed = (
                [mix(a.0.0[0], b.0.0[0], s), mix(a.0.0[1], b.0.0[1], s)],
                [mix(a.0.1[0], b.0.1[0], s), mix(a.0.1[1], b.0.1[1], s)],
            );
            let next = [0, 1, 2].map(|i| mix(a.1[i], b.1[i], s));
            let lateral = rotate(-heading, [next[0] - stance[0], next[1] - stance[1]])[1];
            let after = p.stance_width - u.abs() * t - (s * off).abs();
            if lateral.abs() >= gap - 1e-9 && after >= gap - 1e-9 {
                let limit =
                    (clamped || s < 1.0).then_some(Limit::LateralSpeedClamped { lateral_speed: u });
                return (u, placed, next, limit);
            }
        }
        (
            from,
            a.0,
            a.1,
            Some(Limit::LateralSpeedClamped {
                lateral_speed: from,
            }),
        )
    }

    /// How a stance on `f` at speed `v` turns the heading by `turn` (rad) and changes the
    /// sideways drift from `u0` to `u1` (m/s, [`drift`](Self::drift)): `(lean, drift)`
    /// (heading frame x-y, m). The CoM touches down `lean` off the straight run's orbit
    /// (the foothold placed for it) and lifts off `lean + drift` off the orbit's lift-off,
    /// its velocities turned ([`turned`]) and drifting at `u0` and `u1`; the two are the
    /// ones whose ZMP ramp is the straight orbit's (a 4×4 solve: the ramp is affine in
    /// both). The CoM leans into the turn (its offset from the ZMP pushes the velocity
    /// round, `Δẏ ≈ v · turn`), and the foot is placed where that ZMP is the straight
    /// run's; drifting, the offsets are the drift's own (the forward orbit's positions at
    /// that speed), and a change of drift is the foot's placement, not the ZMP's. Zero for
    /// no turn and no drift (or a singular solve); O(1).
    fn lean(&self, f: Foot, v: f64, turn: f64, u0: f64, u1: f64) -> ([f64; 2], [f64; 2]) {
        let zero = ([0.0; 2], [0.0; 2]);
        if turn == 0.0 && u0 == 0.0 && u1 == 0.0 {
            return zero;
        }
        let lin = self.stance_map(f, v);
        let (td, lo) = (self.orbit(false, f, v), self.orbit(true, f, v));
        // Only the drift's velocities: its positions are what the solve finds.
        let (d0, d1) = (self.drift(false, u0), self.drift(true, u1));
        let td_u = [td[0], td[1], td[2], td[3] + d0[3]];
        let lo_u = [lo[0], lo[1], lo[2], lo[3] + d1[3]];
        // Unknowns u = [lean x, lean y, drift x, drift y].
        let ramp = |u: [f64; 4]| {
            lin.ramp(
                turned(td_u, [u[0], u[1]], -0.5 * turn),
                turned(lo_u, [u[0] + u[2], u[1] + u[3]], 0.5 * turn),
            )
        };
        let q = ramp([0.0; 4]);
        let mut m = Matrix4::zeros();
        for i in 0..4 {
            let mut u = [0.0; 4];
            u[i] = 1.0;
            m.set_column(i, &(ramp(u) - q));
        }
        let Some(inv) = m.try_inverse() else {
            return zero;
        };
        let u = inv * (lin.ramp(td, lo) - q);
        if !u.iter().all(|x| x.is_finite()) {
            return zero;
        }
        ([u[0], u[1]], [u[2], u[3]])
    }

    /// World state relative to a support point `o`, in the heading frame of the newest
    /// designed phase ([`crate::heading`]).
    fn rel(&self, world: [f64; 4], o: [f64; 3]) -> [f64; 4] {
        rel_at(self.heading, world, o)
    }
    /// [`rel`](Self::rel) back to the world.
    fn world(&self, rel: [f64; 4], o: [f64; 3]) -> [f64; 4] {
        world_at(self.heading, rel, o)
    }
    /// A point `d` (heading frame x-y, m) from `o` in the world.
    fn along(&self, o: [f64; 3], d: [f64; 2]) -> [f64; 3] {
        let w = rotate(self.heading, d);
        [o[0] + w[0], o[1] + w[1], o[2]]
    }
    /// The double-support box of `feet` about `o` in the heading frame.
    fn box_of(&self, feet: [[f64; 3]; 2], o: [f64; 3]) -> Result<SupportPolygon, SequencerError> {
        let [l, r] = feet.map(|x| in_frame(self.heading, x, o));
        SupportPolygon::double_support([l[0], l[1]], [r[0], r[1]], &self.params.sole, [o[0], o[1]])
            .map_err(|e| SequencerError::Stand(StandError::Zmp(e)))
    }

    fn midpoint(&self) -> [f64; 3] {
        let [l, r] = self.footholds;
        [0.5 * (l[0] + r[0]), 0.5 * (l[1] + r[1]), l[2]]
    }

    /// Design the phase after the newest one and append it.
    fn extend(&mut self) -> Result<(), SequencerError> {
        let run = matches!(self.requested, GaitCommand::Run { .. });
        let jump = self.jumping();
        let first = self.params.first_foot;
        let (phase, tail, end, speed, limit) = match self.tail {
            Tail::Hold if run => self.design_shift(first)?,
            Tail::Hold if jump => self.design_balance(first)?,
            Tail::Hold => self.design_hold()?,
            Tail::Shift(f) if run => self.design_push(f)?,
            Tail::Shift(_) => self.design_hold()?,
            Tail::PushOff(f) | Tail::Stance(f) => self.design_flight(f)?,
            Tail::Flight { lands } => self.design_touchdown(lands)?,
            Tail::Land(_) => self.design_hold()?,
            Tail::Balance(f) if jump => self.design_lift(f)?,
            Tail::Balance(_) | Tail::SetDown(_) => self.design_hold()?,
            Tail::Lift(f) | Tail::Perched(f) if jump => self.design_takeoff(f, None)?,
            Tail::Lift(f) | Tail::Perched(f) => self.design_set_down(f)?,
            Tail::Takeoff(f) => self.design_jump_flight(f)?,
            Tail::JumpFlight(f) if jump => self.design_takeoff(f, Some(self.jump_tf))?,
            Tail::JumpFlight(f) => self.design_rise(f)?,
        };
        if tail != Tail::Hold {
            self.settled = false;
        }
        self.planner
            .push_phase(phase)
            .map_err(SequencerError::Push)?;
        self.tail = tail;
        self.tail_end = end;
        self.tail_speed = speed;
        self.status.applied = match tail {
            Tail::PushOff(_) | Tail::Stance(_) | Tail::Flight { .. } => GaitCommand::Run {
                speed,
                yaw_rate: self.tail_yaw_rate,
                lateral_speed: self.tail_lateral,
            },
            Tail::Takeoff(_) | Tail::JumpFlight(_) => self.applied_vertical(),
            _ => GaitCommand::Stand,
        };
        self.status.limit = limit;
        self.status.phase_index = self.planner.plan().len() - 1;
        Ok(())
    }

    /// A stand back between the feet, at rest.
    fn design_hold(&mut self) -> Result<Designed, SequencerError> {
        let o = self.midpoint();
        let start = self.rel(self.tail_end, o);
        // From above a foot (a shift, a landing) back between the feet: the shift's map.
        let lin = match self.tail {
            Tail::Shift(_) | Tail::Land(_) => &self.shift,
            Tail::Balance(_) | Tail::SetDown(_) => &self.balance,
            _ => &self.hold,
        };
        let phase = self.stand_here(lin, start, [0.0; 4])?;
        self.swing = None;
        self.settled = self.tail == Tail::Hold;
        Ok((phase, Tail::Hold, self.world([0.0; 4], o), 0.0, None))
    }

    /// Where a push-off on `f` towards the run's lift-off at speed `v` starts, at rest
    /// (relative to the foothold, m): the position whose push-off needs the smallest ZMP
    /// ramp (least squares over its four offsets); and that ramp. Both affine in `v`. The
    /// ZMP moves from under the CoM (the shift before ends in balance) to the ramp's start
    /// as the other foot lifts.
    fn push_start(&self, f: Foot, v: f64) -> ([f64; 2], [f64; 4]) {
        push_fit(&self.push, self.orbit(true, f, v))
    }

    /// Where a landing stance from `start` (relative to the foothold) comes to rest (m): the
    /// position whose landing needs the smallest ZMP ramp; and that ramp.
    fn land_rest(&self, start: [f64; 4]) -> ([f64; 2], [f64; 4]) {
        land_fit(&self.land, start)
    }

    /// Shift onto `f` for a push-off: the shift ends at rest where the push-off towards the
    /// run's lift-off at speed `v` needs the smallest ZMP ramp ([`push_start`](Self::push_start)).
    /// Everything is affine in `v`: `v` is the speed nearest the command whose shift keeps
    /// its ZMP in the double-support box and whose push-off keeps it in the sole, both
    /// inside the margin.
    fn design_shift(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let p = self.params;
        let o = self.midpoint();
        let start = self.rel(self.tail_end, o);
        let foot = self.footholds[f.index()];
        // The push-off's start for lift-off speed v, relative to the midpoint.
        let to_foot = self.rel([foot[0], foot[1], 0.0, 0.0], o);
        let target = |v: f64| {
            let (s, _) = self.push_start(f, v);
            [s[0] + to_foot[0], s[1] + to_foot[1], 0.0, 0.0]
        };
        let (k0, _) = Self::stand_knots(&self.shift, &p, self.gravity, start, target(0.0))?;
        let (k1, _) = Self::stand_knots(&self.shift, &p, self.gravity, start, target(1.0))?;
        let (p0, p1) = (
            ramp_knots(&self.push_start(f, 0.0).1),
            ramp_knots(&self.push_start(f, 1.0).1),
        );
        let box_ = self.box_of(self.footholds, o)?;
        let (v, limit) = self.choose(&[
            (&k0, &knot_diff(&k0, &k1), self.inside(&box_)),
            (&p0, &knot_diff(&p0, &p1), self.inside(&self.sole_of(f))),
        ]);
        let end = target(v);
        let phase = self.stand_here(&self.shift, start, end)?;
        Ok((phase, Tail::Shift(f), self.world(end, o), v, limit))
    }

    /// The part of `poly` a design may use: [`SequencerParams::zmp_margin`] of its half
    /// extent off each edge.
    fn inside(&self, poly: &SupportPolygon) -> [[f64; 2]; 2] {
        inside(poly, self.params.zmp_margin)
    }

    /// The next foothold (world) of the foot landing after a stance on `f` whose designed
    /// world lift-off state is `lo` (`[x, y, ẋ, ẏ]`): where the flight carries the CoM,
    /// less the touchdown offset of the orbit of speed `v` in the heading frame `heading`
    /// (rad) leaning by `lean_next` (x-y, m, [`lean`](Self::lean)).
    fn next_foothold(
        &self,
        f: Foot,
        v: f64,
        lo: [f64; 4],
        heading: f64,
        lean_next: [f64; 2],
    ) -> [f64; 3] {
        let td = self.orbit(false, f.other(), v);
        let tf = self.params.flight_time;
        let o = self.footholds[f.index()];
        let d = rotate(heading, [td[0] + lean_next[0], td[1] + lean_next[1]]);
        [lo[0] + lo[2] * tf - d[0], lo[1] + lo[3] * tf - d[1], o[2]]
    }

    /// A single-support phase on `f` with the map `lin` (its duration), height schedule `z`
    /// (`lin`'s own, or one of the same duration the map is first order about), ZMP knots
    /// `kn` and `orbit`, in the heading frame and at the body's yaw rate of `frame` (rad,
    /// rad/s; [`SupportPhase::with_heading`]); the other foot as `other`.
    #[allow(clippy::too_many_arguments)]
    fn support_phase(
        &self,
        lin: &Linear,
        z: ZSchedule,
        f: Foot,
        kn: &Knots,
        orbit: OrbitTarget,
        frame: (f64, f64),
        other: FootMotion,
    ) -> Result<Phase, SequencerError> {
        let sole = self.sole_of(f);
        let d = lin.duration;
        // The designed ramp may lie outside the sole (an infeasible stride): the planner
        // clamps it there, so the phase's own knots are clamped too.
        let mut k = *kn;
        for kj in k.iter_mut() {
            *kj = sole.clamp(*kj);
        }
        let knots = ZmpKnots::new(&knots_of(&k, d), &sole)
            .map_err(|_| SequencerError::Uncontrollable { phase: "stance" })?;
        let sp = SupportPhase::new(d, z, knots, sole, self.gravity)
            .map_err(SequencerError::Support)?
            .with_orbit(orbit)
            .with_heading(frame.0, frame.1)
            .map_err(SequencerError::Support)?;
        let fh = self.footholds[f.index()];
        let mut feet = [FootMotion::Planted(fh); 2];
        feet[f.other().index()] = other;
        Ok(Phase {
            kind: PhaseKind::Support {
                foot: f,
                foothold: fh,
                phase: sp,
            },
            feet,
        })
    }

    fn design_push(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let fh = self.footholds[f.index()];
        let start = self.rel(self.tail_end, fh);
        let (v, limit) = (self.tail_speed, self.status.limit);
        let target = self.orbit(true, f, v);
        let (kn, orbit) = self.push.design(start, target, &[[0.0; 2]; KNOTS]);
        let o = f.other();
        // The push-off goes straight; the first running stance turns already.
        let (turn, _) = self.stride_turn(v);
        let placed = self.lean(o, v, turn, 0.0, 0.0);
        let end = self.world(target, fh);
        let next = self.next_foothold(f, v, end, self.heading + 0.5 * turn, placed.0);
        let p = &self.params;
        let curve = SwingCurve {
            from: self.footholds[o.index()],
            to: next,
            t: self.push.duration + p.flight_time,
            height: p.foot_height,
            land_speed: p.touchdown_speed,
        };
        let tp = self.push.duration;
        let (b0, b1) = (curve.at(0.0)?, curve.at(tp)?);
        let phase = self.support_phase(
            &self.push,
            self.push.z,
            f,
            &kn,
            orbit,
            (self.heading, 0.0),
            piece(tp, &b0, &b1)?,
        )?;
        self.footholds[o.index()] = next;
        self.swing = Some((o, b1));
        self.placed = placed;
        self.turn_next = turn;
        self.tail_yaw_rate = 0.0;
        // The push-off and the first stance go without drifting; the first stance places
        // the next foothold for the commanded lateral speed.
        self.lateral_next = 0.0;
        self.tail_lateral = 0.0;
        Ok((phase, Tail::PushOff(f), end, v, limit))
    }

    /// The speed nearest the command whose ramp `q0 + v q1` fits the sole of `f` with the
    /// margin, and the limit met.
    fn choose_speed(&self, f: Foot, q0: &[f64; 4], q1: &[f64; 4]) -> (f64, Option<Limit>) {
        let b = self.inside(&self.sole_of(f));
        self.choose(&[(&ramp_knots(q0), &ramp_knots(q1), b)])
    }

    /// The speed nearest the command whose knots `n0 + v n1` lie in their box, for every
    /// `(n0, n1, box)` of `constraints`; and the limit met.
    fn choose(&self, constraints: &[(&Knots, &Knots, [[f64; 2]; 2])]) -> (f64, Option<Limit>) {
        let want = self.requested_speed();
        let mut range = Some((0.0, self.params.max_speed));
        for (n0, n1, b) in constraints {
            range = range.and_then(|(lo, hi)| feasible_speeds(n0, n1, b, lo, hi));
        }
        match range {
            Some((lo, hi)) => {
                let v = want.clamp(lo, hi);
                let limit = if (v - want).abs() > 1e-9 {
                    Some(Limit::SpeedClamped { speed: v })
                } else {
                    None
                };
                (v, limit)
            }
            None => {
                // The speed of least violation, on a grid of the range (O(1)).
                let (mut best, mut worst) = (0.0, f64::INFINITY);
                let n = 64;
                for k in 0..=n {
                    let v = self.params.max_speed * k as f64 / n as f64;
                    let e = constraints
                        .iter()
                        .fold(0.0f64, |m, (n0, n1, b)| m.max(violation(n0, n1, v, b)));
                    if e < worst {
                        (best, worst) = (v, e);
                    }
                }
                (best, Some(Limit::NoFeasibleStride { speed: best }))
            }
        }
    }

    fn design_flight(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let p = self.params;
        let tf = p.flight_time;
        let o = f.other();
        let fh = self.footholds[f.index()];
        // The stance foot trails along a swing towards where it would land two strides on
        // at this speed (the next stance corrects its course once that foothold is known).
        let q = self.footholds[o.index()];
        let stride = self.rel([q[0], q[1], 0.0, 0.0], fh)[0];
        let t_swing = 2.0 * tf + p.support_time;
        let trail = SwingCurve {
            from: fh,
            to: self.along(fh, [2.0 * stride, 0.0]),
            t: t_swing,
            height: p.foot_height,
            land_speed: p.touchdown_speed,
        };
        let (b0, b1) = (trail.at(0.0)?, trail.at(tf)?);
        // The landing foot: from where its swing is to its foothold, by eq. (23), at the
        // height its swing curve has over the flight's span.
        let (_, swing_end) = self
            .swing
            .unwrap_or((o, rest_at(self.footholds[o.index()])));
        let land_t = match self.tail {
            Tail::PushOff(_) => self.push.duration + tf,
            _ => t_swing,
        };
        let hz0 = swing_end[2];
        let hz1 = swing_height(land_t, land_t, p.foot_height, p.touchdown_speed);
        let mut z = FootZ::new();
        z.push(Quintic::new(
            tf,
            hz0,
            Boundary::new(self.footholds[o.index()][2] + hz1.p, hz1.v, hz1.a),
        )?)
        .map_err(|_| SequencerError::Uncontrollable { phase: "flight" })?;
        let mut feet = [FootMotion::Planted(fh); 2];
        feet[f.index()] = piece(tf, &b0, &b1)?;
        feet[o.index()] = FootMotion::Landing {
            target: self.footholds[o.index()],
            z,
        };
        let phase = Phase {
            kind: PhaseKind::Flight { duration: tf },
            feet,
        };
        let lo = self.tail_end;
        let end = [lo[0] + lo[2] * tf, lo[1] + lo[3] * tf, lo[2], lo[3]];
        self.swing = Some((f, b1));
        Ok((
            phase,
            Tail::Flight { lands: o },
            end,
            self.tail_speed,
            self.status.limit,
        ))
    }

    /// After a flight, landing on `f`: a running stance, or a landing stance for a stop
    /// when it fits the sole.
    fn design_touchdown(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let p = self.params;
        let fh = self.footholds[f.index()];
        // The stance turns the heading by what its foothold was placed for, in the frame
        // of its middle heading.
        let turn = self.turn_next;
        let h_mid = self.heading + 0.5 * turn;
        let start = rel_at(h_mid, self.tail_end, fh);
        let o = f.other();
        let (_, swing_start) = self
            .swing
            .unwrap_or((o, rest_at(self.footholds[o.index()])));
        let mut deferred = false;
        // A landing only from a straight stride (a stop's first stride goes straight); a
        // drift is the landing's to stop when it fits (a stop's strides steer it to zero).
        let lat = self.lateral_next;
        if !matches!(self.requested, GaitCommand::Run { .. }) && turn == 0.0 {
            // A landing stance to rest ([`land_rest`]), the other foot set down beside the
            // stance foot by its end; then a stand brings the CoM between the feet. Taken
            // when both keep their ZMP inside the margin.
            let (rest, _) = self.land_rest(start);
            let end = [rest[0], rest[1], 0.0, 0.0];
            let (kn, orbit) = self.land.design(start, end, &[[0.0; 2]; KNOTS]);
            let side = if o == Foot::Left { 1.0 } else { -1.0 };
            let down = self.along(fh, [0.0, side * p.stance_width]);
            let mut feet = self.footholds;
            feet[o.index()] = down;
            let mid = [0.5 * (fh[0] + down[0]), 0.5 * (fh[1] + down[1]), fh[2]];
            let settle_start = self.rel(self.world(end, fh), mid);
            let (sk, _) = Self::stand_knots(&self.shift, &p, self.gravity, settle_start, [0.0; 4])?;
            let box_ = self.box_of(feet, mid)?;
            let (sole_in, box_in) = (self.inside(&self.sole_of(f)), self.inside(&box_));
            if kn.iter().all(|k| fits2(k, &sole_in)) && sk.iter().all(|k| fits2(k, &box_in)) {
                let other = piece(self.land.duration, &swing_start, &rest_at(down))?;
                let frame = (self.heading, 0.0);
                let phase =
                    self.support_phase(&self.land, self.land.z, f, &kn, orbit, frame, other)?;
                self.footholds = feet;
                self.swing = None;
                self.placed = ([0.0; 2], [0.0; 2]);
                self.turn_next = 0.0;
                self.tail_yaw_rate = 0.0;
                self.lateral_next = 0.0;
                self.tail_lateral = 0.0;
                return Ok((phase, Tail::Land(f), self.world(end, fh), 0.0, None));
            }
            deferred = true;
        }
        // A running stance, turning the heading by `turn`: it ends on the orbit's lift-off
        // turned by `turn / 2` in its middle frame ([`turned`]), leaning by the offset its
        // foothold was placed for and drifting by the lean's drift. The commanded yaw rate
        // places the next foothold.
        let (lean, drift) = self.placed;
        let e = [lean[0] + drift[0], lean[1] + drift[1]];
        let lin = *self.stance_map(f, self.tail_speed);
        let (t0, t1) = self.orbit_affine(true, f);
        // Lifting off drifting sideways at the lateral speed its foothold was placed for
        // (its positions are in `e`: the lean solve's).
        let lift_drift = [0.0, 0.0, 0.0, self.drift(true, lat)[3]];
        let t0 = a4(&(v4(t0) + v4(lift_drift)));
        let (t0, t1) = (turned(t0, e, 0.5 * turn), turned(t1, [0.0; 2], 0.5 * turn));
        let (q0, q1) = lin.design_affine(start, t0, t1);
        let (v, limit) = self.choose_speed(f, &q0, &q1);
        let (turn_cmd, turn_limit) = self.stride_turn(v);
        let limit = if deferred && !matches!(limit, Some(Limit::NoFeasibleStride { .. })) {
            Some(Limit::StopDeferred)
        } else {
            limit.or(turn_limit)
        };
        let lo = a4(&(v4(self.orbit(true, f, v)) + v4(lift_drift)));
        let target = turned(lo, e, 0.5 * turn);
        let (kn, orbit) = lin.design(start, target, &[[0.0; 2]; KNOTS]);
        let heading_out = self.heading + turn;
        let end = world_at(h_mid, target, fh);
        let (lat_next, placed, next, lat_limit) =
            self.lateral_step(f, v, end, heading_out + 0.5 * turn_cmd, turn_cmd, lat);
        let limit = limit.or(lat_limit);
        // The swing foot: from where its trailing left it to where its curve towards the
        // new foothold is at the stance's end.
        let t_swing = 2.0 * p.flight_time + p.support_time;
        let from = self.footholds[o.index()];
        let curve = SwingCurve {
            from,
            to: next,
            t: t_swing,
            height: p.foot_height,
            land_speed: p.touchdown_speed,
        };
        let b1 = curve.at(p.flight_time + p.support_time)?;
        let phase = self.support_phase(
            &lin,
            lin.z,
            f,
            &kn,
            orbit,
            (h_mid, turn / (p.support_time + p.flight_time)),
            piece(p.support_time, &swing_start, &b1)?,
        )?;
        self.footholds[o.index()] = next;
        self.swing = Some((o, b1));
        self.heading = heading_out;
        self.placed = placed;
        self.turn_next = turn_cmd;
        self.tail_yaw_rate = turn / (p.support_time + p.flight_time);
        self.lateral_next = lat_next;
        self.tail_lateral = lat;
        Ok((phase, Tail::Stance(f), end, v, limit))
    }
}

/// Commands a front end's timeline holds at most (`ezr.plan_commands`, `ezr-sim commands`).
pub const MAX_COMMANDS: usize = 64;

/// A front end's timeline: [`MAX_COMMANDS`] commands. (Spelt with the literal: a struct
/// field of type `Timeline<MAX_COMMANDS>` in another crate crashes rustc 1.95's MIR
/// check; the assertion below keeps the two equal.)
pub type CommandTimeline = Timeline<64>;
const _: () = assert!(MAX_COMMANDS == 64);

/// Why [`Timeline::push`] refused a command (handed back in `rejected`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimelineError {
    /// The timeline holds its capacity `N` already.
    Full {
        /// The command not added, with its time (s).
        rejected: (f64, GaitCommand),
    },
    /// The time is not finite, negative, or before the previous command's.
    Time {
        /// The command not added, with its time (s).
        rejected: (f64, GaitCommand),
        /// The previous command's time, s (0 for the first).
        previous: f64,
    },
}

impl fmt::Display for TimelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TimelineError::Full { rejected } => write!(
                f,
                "command timeline: full, the command at t = {} s is not added",
                rejected.0
            ),
            TimelineError::Time { rejected, previous } => write!(
                f,
                "command timeline: t = {} s: allowed finite, >= 0 and >= the previous command's {previous} s",
                rejected.0
            ),
        }
    }
}
impl core::error::Error for TimelineError {}

/// Commands at given times (s from the start, non-decreasing), at most `N`: a scripted
/// operator. [`due`](Self::due) hands each out once its time has come.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timeline<const N: usize> {
    items: [(f64, GaitCommand); N],
    len: usize,
    next: usize,
}

impl<const N: usize> Default for Timeline<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Timeline<N> {
    /// An empty timeline.
    pub const fn new() -> Self {
        Timeline {
            items: [(0.0, GaitCommand::Stand); N],
            len: 0,
            next: 0,
        }
    }

    /// Add `command` at time `t` (s); refused, and handed back, when full or out of order.
    pub fn push(&mut self, t: f64, command: GaitCommand) -> Result<(), TimelineError> {
        let previous = if self.len > 0 {
            self.items[self.len - 1].0
        } else {
            0.0
        };
        if !(t.is_finite() && t >= previous) {
            return Err(TimelineError::Time {
                rejected: (t, command),
                previous,
            });
        }
        match self.items.get_mut(self.len) {
            Some(slot) => {
                *slot = (t, command);
                self.len += 1;
                Ok(())
            }
            None => Err(TimelineError::Full {
                rejected: (t, command),
            }),
        }
    }

    /// The commands, in order.
    pub fn commands(&self) -> &[(f64, GaitCommand)] {
        &self.items[..self.len]
    }

    /// Time of the last command, s (0 when empty).
    pub fn last_time(&self) -> f64 {
        self.commands().last().map_or(0.0, |c| c.0)
    }

    /// The newest command whose time is at most `t` (s) and not handed out yet, if any
    /// (of commands due together the last one: the ones before it are skipped). At most `N`
    /// steps per call.
    pub fn due(&mut self, t: f64) -> Option<GaitCommand> {
        let mut out = None;
        while let Some((tc, c)) = self.commands().get(self.next).copied() {
            if tc > t {
                break;
            }
            out = Some(c);
            self.next += 1;
        }
        out
    }
}

/// Why [`plan_timeline`] could not give a whole plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanTimelineError {
    /// The sequencer failed (at construction, or designing a phase).
    Sequencer(SequencerError),
    /// A command was refused (out of range).
    Command(CommandError),
    /// The timeline needs more phases than the plan holds.
    TooManyPhases {
        /// The plan's capacity.
        capacity: usize,
        /// Time (s) at which the plan was full.
        at: f64,
    },
    /// `duration` is not finite and positive, or above
    /// [`MAX_DURATION`](crate::plan::MAX_DURATION).
    Duration {
        /// The duration given, s.
        duration: f64,
    },
    /// The whole plan refused a designed phase.
    Plan(PlanError),
}

impl fmt::Display for PlanTimelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanTimelineError::Sequencer(e) => write!(f, "{e}"),
            PlanTimelineError::Command(e) => write!(f, "{e}"),
            PlanTimelineError::TooManyPhases { capacity, at } => write!(
                f,
                "command timeline: more than {capacity} phases (full at t = {at} s): \
                 allowed a timeline of at most {capacity} phases"
            ),
            PlanTimelineError::Duration { duration } => write!(
                f,
                "command timeline: duration = {duration} s: allowed > 0 to {} s",
                crate::plan::MAX_DURATION
            ),
            PlanTimelineError::Plan(e) => write!(f, "command timeline: {e}"),
        }
    }
}
impl core::error::Error for PlanTimelineError {}

/// The whole plan of a scripted timeline: the sequencer run with each command given at
/// the tick nearest its time, every phase it designed copied, in order, into one plan,
/// until `duration` seconds (the phase running then and the one after it included) or,
/// sooner, once every command is given, the last one a stand, and the robot is
/// [settled](Sequencer::is_settled) (the plan ends with a stand at rest).
/// The designs are the live sequencer's (they chain from the designed ends, not from the
/// motion), so a planner over this plan, with the same touchdown corrections, moves as one
/// over the rolling plan: for hosts that want the whole motion before the first tick (a
/// feasibility check over the plan, a precomputed torso attitude).
pub fn plan_timeline<const N: usize, const M: usize>(
    body: RigidBody,
    params: SequencerParams,
    timeline: &Timeline<M>,
    duration: f64,
) -> Result<Plan<N>, PlanTimelineError> {
    if !(duration > 0.0 && duration <= crate::plan::MAX_DURATION) {
        return Err(PlanTimelineError::Duration { duration });
    }
    let mut s = Sequencer::new(body, params).map_err(PlanTimelineError::Sequencer)?;
    let mut timeline = *timeline;
    let mut whole = Plan::<N>::new(
        params.dt,
        params.model,
        SupportState::default(),
        0.0,
        body.gravity(),
    )
    .map_err(PlanTimelineError::Plan)?;
    let dt = params.dt;
    let ticks = (duration / dt).round() as u64;
    let mut replaced = s.replaced();
    let mut copy = |s: &Sequencer, whole: &mut Plan<N>, t: f64| {
        let plan = s.planner().plan();
        // A design replaced before it ran: the newest phase copied is another now.
        if s.replaced() != replaced {
            replaced = s.replaced();
            whole.pop();
        }
        while whole.len() < plan.len() {
            let Some(phase) = plan.phase(whole.len()) else {
                break;
            };
            whole.push(*phase).map_err(|e| match e {
                PlanError::Full { .. } => PlanTimelineError::TooManyPhases { capacity: N, at: t },
                e => PlanTimelineError::Plan(e),
            })?;
        }
        Ok(())
    };
    copy(&s, &mut whole, 0.0)?;
    for k in 0..ticks {
        let t = k as f64 * dt;
        if let Some(c) = timeline.due(t + 0.5 * dt) {
            s.command(c).map_err(PlanTimelineError::Command)?;
        }
        s.advance([0.0; 2]).map_err(PlanTimelineError::Sequencer)?;
        copy(&s, &mut whole, t + dt)?;
        if timeline.next == timeline.len && s.is_done() {
            break;
        }
    }
    Ok(whole)
}

mod jump;
pub use jump::JumpShape;
use jump::{JumpMaps, Vertical, balance_time};

#[cfg(test)]
mod tests;
