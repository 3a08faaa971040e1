//! Jumps and hops on command: from standing, the CoM shifts over the jumping foot (a
//! balance, in double support), the other foot lifts (a one-leg balance), then the
//! paper's one-legged vertical jumps (crouch, push, flight, landing) or hops (one bouncing
//! support between flights) with the commanded flight time, and back: the last landing
//! rises to standing height, the free foot is set down where it stood, the CoM shifts back
//! between the feet.
//!
//! Each support is designed like the run's phases: its ZMP ramp steers its end onto rest
//! (horizontally) above the sole centre, from the first-order map of its height schedule
//! at the shape's nominal flight time, found once in [`Sequencer::new`]; its orbit target
//! lets the planner correct the ramp at entry from the actual start state (a measured
//! touchdown). A commanded flight time other than the nominal one changes the push's
//! and the landing's height schedule, not their timing: the map of the nominal one is then
//! first order about the motion (the test of this module measures what that leaves).

use super::{
    Designed, KNOTS, Linear, Sequencer, SequencerError, SequencerParams, Tail, fits2, inside,
    piece, rest_at, shift_knots,
};
use crate::body::RigidBody;
use crate::flight::FootZ;
use crate::gait::{
    InvalidParameter, SupportProfile, VerticalJumpParams, check, check_time, z_schedule,
};
use crate::plan::{Foot, FootMotion, Phase, PhaseKind};
use crate::quintic::{Boundary, Quintic};
use crate::stand::StandError;
use crate::support::{SupportPhase, ZSchedule, ZmpKnots};
use crate::zmp_reference::SupportPolygon;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

use super::{GaitCommand, Limit};

/// Which vertical gait a takeoff belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Vertical {
    /// The paper's jump ([`SequencerParams::jump`]).
    Jump,
    /// Hopping ([`SequencerParams::hop`]).
    Hop,
}

impl Vertical {
    fn index(self) -> usize {
        match self {
            Vertical::Jump => 0,
            Vertical::Hop => 1,
        }
    }
}

/// The shape of commanded jumps or hops on one leg (SI units; heights relative to the
/// standing height [`SequencerParams::stand_height`], which is also the CoM height at
/// lift-off and touchdown).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JumpShape {
    /// Support profile between flights: crouch and rest (the paper's jump) or one bounce
    /// (hopping).
    pub profile: SupportProfile,
    /// Nominal flight time, s (> 0): the supports' first-order maps are found about it.
    pub flight_time: f64,
    /// Longest flight time a command gets, s (≥ `flight_time`): a longer one flies this
    /// long, reported as [`Limit::FlightTimeClamped`]. The default, 0.2 s, is chosen, not
    /// derived (its push and landing are checked feasible at construction).
    pub max_flight_time: f64,
    /// Support time between two flights, s (> 0; with crouch and rest, >
    /// `rest_time + push_time`).
    pub support_time: f64,
    /// Depth of the crouch below standing height, m (in (0, stand_height)).
    pub crouch_depth: f64,
    /// Crouch from standing at rest before the first push, s (> 0).
    pub crouch_time: f64,
    /// Rest at the bottom of each crouch, s (≥ 0).
    pub rest_time: f64,
    /// Push from the bottom to lift-off, s (> 0).
    pub push_time: f64,
    /// Rise back to standing after the last landing, s (> 0).
    pub rise_time: f64,
    /// Highest lift of the jumping foot's sole in flight, m (≥ 0).
    pub foot_clearance: f64,
    /// Downward speed of the jumping foot's sole at touchdown, m/s (≥ 0).
    pub touchdown_speed: f64,
    /// Share of the weight the ground carries at each touchdown, 0 to 1 (as
    /// [`VerticalJumpParams::landing_load`]).
    pub landing_load: f64,
}

impl JumpShape {
    /// The shape of `p` (its timing, crouch, foot clearance, touchdown speed and landing
    /// load), flights up to 0.2 s.
    pub fn of(p: &VerticalJumpParams) -> Self {
        JumpShape {
            profile: p.profile,
            flight_time: p.flight_time,
            max_flight_time: p.flight_time.max(0.2),
            support_time: p.support_time,
            crouch_depth: p.crouch_depth,
            crouch_time: p.crouch_time,
            rest_time: p.rest_time,
            push_time: p.push_time,
            rise_time: p.rise_time,
            foot_clearance: p.foot_clearance,
            touchdown_speed: p.touchdown_speed,
            landing_load: p.landing_load,
        }
    }

    /// The paper's jump ([`VerticalJumpParams::paper`]).
    pub fn jump() -> Self {
        Self::of(&VerticalJumpParams::paper())
    }

    /// Hopping ([`VerticalJumpParams::hopping`]).
    pub fn hop() -> Self {
        Self::of(&VerticalJumpParams::hopping())
    }

    /// Check every field's range, names from `names` (the field's path in
    /// [`SequencerParams`]).
    pub(super) fn check(
        &self,
        stand_height: f64,
        names: &[&'static str; 12],
    ) -> Result<(), InvalidParameter> {
        let s = self;
        check_time(names[0], s.flight_time, false)?;
        check(
            names[1],
            s.max_flight_time,
            s.max_flight_time >= s.flight_time && s.max_flight_time <= 1.0,
            ">= flight_time, <= 1 s",
        )?;
        check_time(names[2], s.support_time, false)?;
        check(
            names[3],
            s.crouch_depth,
            s.crouch_depth > 0.0 && s.crouch_depth < stand_height,
            "in (0, stand_height) m",
        )?;
        check_time(names[4], s.crouch_time, false)?;
        check_time(names[5], s.rest_time, true)?;
        check_time(names[6], s.push_time, false)?;
        check_time(names[7], s.rise_time, false)?;
        check(
            names[8],
            s.foot_clearance,
            s.foot_clearance >= 0.0,
            ">= 0 m",
        )?;
        check(
            names[9],
            s.touchdown_speed,
            s.touchdown_speed >= 0.0,
            ">= 0 m/s",
        )?;
        check(
            names[10],
            s.landing_load,
            (0.0..=1.0).contains(&s.landing_load),
            "in [0, 1]",
        )?;
        if s.profile == SupportProfile::CrouchAndRest {
            check(
                names[11],
                s.support_time,
                s.support_time - s.rest_time - s.push_time > 0.0,
                "> rest_time + push_time",
            )?;
        }
        Ok(())
    }

    /// The height schedule of a support on one leg (relative to the foothold, m), from
    /// rest at `zs` (`landed` `None`) or from a touchdown after a flight of `landed`
    /// seconds, to a lift-off into a flight of `takeoff` seconds (`None`: to rest at `zs`).
    fn schedule(
        &self,
        zs: f64,
        g: f64,
        landed: Option<f64>,
        takeoff: Option<f64>,
    ) -> Result<ZSchedule, SequencerError> {
        let s = self;
        let bottom = Boundary::rest(zs - s.crouch_depth);
        let end = match takeoff {
            Some(tf) => Boundary::new(zs, 0.5 * g * tf, -g),
            None => Boundary::rest(zs),
        };
        let z = match landed {
            None => z_schedule(
                Boundary::rest(zs),
                &[
                    (s.crouch_time, bottom),
                    (s.rest_time, bottom),
                    (s.push_time, end),
                ],
            ),
            Some(tl) => {
                let land = Boundary::new(zs, -0.5 * g * tl, -g * (1.0 - s.landing_load));
                match (s.profile, takeoff) {
                    (SupportProfile::CrouchAndRest, _) => {
                        let last = if takeoff.is_some() {
                            s.push_time
                        } else {
                            s.rise_time
                        };
                        z_schedule(
                            land,
                            &[
                                (s.support_time - s.rest_time - s.push_time, bottom),
                                (s.rest_time, bottom),
                                (last, end),
                            ],
                        )
                    }
                    (SupportProfile::Bounce, Some(_)) => z_schedule(land, &[(s.support_time, end)]),
                    (SupportProfile::Bounce, None) => {
                        z_schedule(land, &[(s.support_time, bottom), (s.rise_time, end)])
                    }
                }
            }
        };
        z.map_err(SequencerError::Schedule)
    }
}

/// The first-order maps of one shape's supports (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct JumpMaps {
    /// From rest at standing height to lift-off.
    first: Linear,
    /// From a touchdown to the next lift-off.
    between: Linear,
    /// From a touchdown to rest at standing height.
    last: Linear,
}

impl JumpMaps {
    /// The maps of `shape` for `body`, and a check that its longest flight's push and
    /// landing can be planned (the height schedule never pulls on the ground).
    pub(super) fn new(
        body: &RigidBody,
        p: &SequencerParams,
        shape: &JumpShape,
        name: &'static str,
    ) -> Result<Self, SequencerError> {
        let (zs, g, m) = (p.stand_height, body.gravity(), p.model);
        let tf = shape.flight_time;
        let map = |landed, takeoff| -> Result<Linear, SequencerError> {
            Linear::new(body, m, shape.schedule(zs, g, landed, takeoff)?, p.dt, name)
        };
        let maps = JumpMaps {
            first: map(None, Some(tf))?,
            between: map(Some(tf), Some(tf))?,
            last: map(Some(tf), None)?,
        };
        // The longest flight's supports: built as a takeoff or a landing would be.
        let tmax = shape.max_flight_time;
        for (landed, takeoff) in [
            (None, Some(tmax)),
            (Some(tmax), Some(tmax)),
            (Some(tmax), None),
        ] {
            let z = shape.schedule(zs, g, landed, takeoff)?;
            let zmp = ZmpKnots::constant(0.0, 0.0, &p.sole)
                .map_err(|_| SequencerError::Uncontrollable { phase: name })?;
            SupportPhase::new(z.duration(), z, zmp, p.sole, g).map_err(|error| {
                SequencerError::FlightTime {
                    field: name,
                    flight_time: tmax,
                    error,
                }
            })?;
        }
        Ok(maps)
    }
}

impl SequencerParams {
    /// An upper bound of how long `command` takes from standing back to standing at rest
    /// when it is a jump or a hop, s: the balance there and back (at most the longest of
    /// the balance durations tried, 3 × `shift_time`, each), the lift and the set-down
    /// (`shift_time` each), the first crouch, rest and push, `count` × (support time +
    /// longest flight), the rise, and a stand; 0 for a stand or a run (a front end planning a
    /// timeline adds it after the last command).
    pub fn jumps_duration(&self, command: &GaitCommand) -> f64 {
        let (shape, count) = match *command {
            GaitCommand::Jump { count, .. } => (self.jump, count),
            GaitCommand::Hop { count, .. } => (self.hop, count),
            _ => return 0.0,
        };
        let longest = BALANCE_FACTORS[BALANCE_FACTORS.len() - 1];
        (2.0 * longest + 2.0) * self.shift_time
            + shape.crouch_time
            + shape.rest_time
            + shape.push_time
            + count as f64 * (shape.support_time + shape.max_flight_time)
            + shape.rise_time
            + self.hold_time
    }
}

/// Multiples of [`SequencerParams::shift_time`] tried for the balance over one foot,
/// shortest first (see [`balance_time`]).
const BALANCE_FACTORS: [f64; 9] = [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0];

/// The duration of the shift from between the feet to rest above one sole's centre (and
/// back): the shortest of [`BALANCE_FACTORS`] × `shift_time` (whole ticks) whose ZMP (the
/// linear inverted pendulum's of the quintic shift) keeps inside both soles' hull with the
/// margin, and runs past the foot's centre by at most the margin's share of the sole's
/// half width; the longest when none does (the planner then holds the ZMP at the sole's
/// edge). A shift onto a point must overshoot it (the ZMP runs `z/g · ẍ` past the CoM
/// while it decelerates), and the overshoot comes out of the room the margin keeps for
/// the stabilizers: on the shipped robot's sole (±3 cm across after the control's own
/// margin), 1.225 s overshot by 1.6 cm and the robot, whose ZMP the stabilizers hold to
/// about 2 cm, tipped over the sole's outer edge and fell shifting back after its jumps;
/// 1.4 s (1 cm) stood, tipping 14 % of its support samples; the margin's 7.5 mm takes
/// 1.75 s.
pub(super) fn balance_time(p: &SequencerParams, g: f64) -> Result<f64, SequencerError> {
    let w = p.stance_width;
    let box_ = SupportPolygon::double_support([0.0, 0.5 * w], [0.0, -0.5 * w], &p.sole, [0.0, 0.0])
        .map_err(|e| SequencerError::Stand(StandError::Zmp(e)))?;
    let mut b = inside(&box_, p.zmp_margin);
    // The right foot's centre about the midpoint, less the margin's share of its sole.
    let half = 0.5 * (p.sole.y_max - p.sole.y_min);
    b[1][0] = -0.5 * w + p.sole.y_min + half - p.zmp_margin * half;
    let mut t = p.shift_time;
    for k in BALANCE_FACTORS {
        t = ((p.shift_time * k / p.dt).round() * p.dt).max(p.dt);
        let n = shift_knots([0.0; 4], [0.0, -0.5 * w, 0.0, 0.0], t, p.stand_height, g)?;
        if n.iter().all(|kn| fits2(kn, &b)) {
            break;
        }
    }
    Ok(t)
}

impl Sequencer {
    /// Whether the newest command asks for jumps or hops not yet designed.
    pub(super) fn jumping(&self) -> bool {
        matches!(
            self.requested,
            GaitCommand::Jump { .. } | GaitCommand::Hop { .. }
        ) && self.jumps_left > 0
    }

    /// The free foot's sole height above the ground while the robot balances on one leg,
    /// m: the deeper crouch plus the swing's lift, so that the free foot (held off the CoM)
    /// stays that high above the ground at the bottom of a crouch.
    fn lift_height(&self) -> f64 {
        let p = &self.params;
        p.jump.crouch_depth.max(p.hop.crouch_depth) + p.foot_height
    }

    /// Shift the CoM from between the feet to rest above the centre of `f`'s sole, both
    /// feet planted.
    pub(super) fn design_balance(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let o = self.midpoint();
        let start = self.rel(self.tail_end, o);
        let foot = self.footholds[f.index()];
        let end = self.rel([foot[0], foot[1], 0.0, 0.0], o);
        let phase = self.stand_here(&self.balance, start, end)?;
        self.swing = None;
        Ok((phase, Tail::Balance(f), self.world(end, o), 0.0, None))
    }

    /// A support on `f` with the map `lin` and height schedule `z` that ends with the CoM
    /// horizontally at rest above the sole's centre, the other foot moving as `other`; and
    /// its designed world end state.
    fn rest_on(
        &self,
        f: Foot,
        lin: &Linear,
        z: ZSchedule,
        other: FootMotion,
    ) -> Result<(Phase, [f64; 4]), SequencerError> {
        let fh = self.footholds[f.index()];
        let start = self.rel(self.tail_end, fh);
        let (kn, orbit) = lin.design(start, [0.0; 4], &[[0.0; 2]; KNOTS]);
        let phase = self.support_phase(lin, z, f, &kn, orbit, (self.heading, 0.0), other)?;
        Ok((phase, self.world([0.0; 4], fh)))
    }

    /// The shape of the vertical gait `kind`.
    fn shape(&self, kind: Vertical) -> JumpShape {
        match kind {
            Vertical::Jump => self.params.jump,
            Vertical::Hop => self.params.hop,
        }
    }

    /// Lift the other foot straight up, the CoM at rest above `f`.
    pub(super) fn design_lift(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let fh = self.footholds[f.index()];
        let down = self.footholds[f.other().index()];
        let up = [down[0], down[1], down[2] + self.lift_height()];
        let d = self.shift.duration;
        let (phase, end) = self.rest_on(
            f,
            &self.shift,
            self.shift.z,
            piece(d, &rest_at(down), &rest_at(up))?,
        )?;
        self.tuck = [
            up[0] - fh[0],
            up[1] - fh[1],
            up[2] - (fh[2] + self.params.stand_height),
        ];
        Ok((phase, Tail::Lift(f), end, 0.0, None))
    }

    /// Set the free foot down where it stood, the CoM at rest above `f`.
    pub(super) fn design_set_down(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let fh = self.footholds[f.index()];
        let down = self.footholds[f.other().index()];
        let t = self.tuck;
        let up = [
            fh[0] + t[0],
            fh[1] + t[1],
            fh[2] + self.params.stand_height + t[2],
        ];
        let d = self.shift.duration;
        let (phase, end) = self.rest_on(
            f,
            &self.shift,
            self.shift.z,
            piece(d, &rest_at(up), &rest_at(down))?,
        )?;
        Ok((phase, Tail::SetDown(f), end, 0.0, None))
    }

    /// The requested vertical gait, its shape and its flight time (clamped to the shape's
    /// longest, with the limit met; whole ticks, the nearest).
    fn vertical(&self) -> (Vertical, JumpShape, f64, Option<Limit>) {
        let (kind, tf) = match self.requested {
            GaitCommand::Hop { flight_time, .. } => (Vertical::Hop, flight_time),
            GaitCommand::Jump { flight_time, .. } => (Vertical::Jump, flight_time),
            _ => (self.vertical, self.jump_tf),
        };
        let shape = self.shape(kind);
        // Flights last whole ticks: the nearest to the command (at least one).
        let dt = self.params.dt;
        let ticks = |t: f64| ((t / dt).round()).max(1.0) * dt;
        if tf > shape.max_flight_time {
            let t = ticks(shape.max_flight_time);
            (
                kind,
                shape,
                t,
                Some(Limit::FlightTimeClamped { flight_time: t }),
            )
        } else {
            (kind, shape, ticks(tf), None)
        }
    }

    /// A support on `f` ending in a lift-off into the commanded flight: from rest on one
    /// leg (`landed` `None`: crouch, rest, push), or from the touchdown of a flight of
    /// `landed` seconds (the shape's support between flights).
    pub(super) fn design_takeoff(
        &mut self,
        f: Foot,
        landed: Option<f64>,
    ) -> Result<Designed, SequencerError> {
        let (kind, shape, tf, limit) = self.vertical();
        let maps = &self.jump_maps[kind.index()];
        let lin = if landed.is_some() {
            maps.between
        } else {
            maps.first
        };
        let z = shape.schedule(self.params.stand_height, self.gravity, landed, Some(tf))?;
        let (phase, end) = self.rest_on(f, &lin, z, FootMotion::Tucked(self.tuck))?;
        self.jumps_left = self.jumps_left.saturating_sub(1);
        self.jump_tf = tf;
        self.vertical = kind;
        Ok((phase, Tail::Takeoff(f), end, 0.0, limit))
    }

    /// The flight after a takeoff on `f`: the jumping foot lifts and lands back on its
    /// foothold (placed by eq. (23) from the lift-off), the free foot held off the CoM.
    pub(super) fn design_jump_flight(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let shape = self.shape(self.vertical);
        let tf = self.jump_tf;
        let fh = self.footholds[f.index()];
        let half = 0.5 * tf;
        let mut z = FootZ::new();
        let bad = |_| SequencerError::Uncontrollable { phase: "flight" };
        z.push(Quintic::new(
            half,
            Boundary::rest(fh[2]),
            Boundary::rest(fh[2] + shape.foot_clearance),
        )?)
        .map_err(bad)?;
        z.push_to(half, Boundary::new(fh[2], -shape.touchdown_speed, 0.0))
            .map_err(bad)?;
        let mut feet = [FootMotion::Tucked(self.tuck); 2];
        feet[f.index()] = FootMotion::Landing { target: fh, z };
        let phase = Phase {
            kind: PhaseKind::Flight { duration: tf },
            feet,
        };
        let lo = self.tail_end;
        let end = [lo[0] + lo[2] * tf, lo[1] + lo[3] * tf, lo[2], lo[3]];
        Ok((phase, Tail::JumpFlight(f), end, 0.0, self.status.limit))
    }

    /// After the last flight, landing on `f` and rising to rest at standing height.
    pub(super) fn design_rise(&mut self, f: Foot) -> Result<Designed, SequencerError> {
        let kind = self.vertical;
        let shape = self.shape(kind);
        let lin = self.jump_maps[kind.index()].last;
        let z = shape.schedule(
            self.params.stand_height,
            self.gravity,
            Some(self.jump_tf),
            None,
        )?;
        let (phase, end) = self.rest_on(f, &lin, z, FootMotion::Tucked(self.tuck))?;
        Ok((phase, Tail::Perched(f), end, 0.0, None))
    }

    /// What a takeoff or a flight of the vertical gait applies.
    pub(super) fn applied_vertical(&self) -> GaitCommand {
        match self.vertical {
            Vertical::Jump => GaitCommand::Jump {
                flight_time: self.jump_tf,
                count: 1,
            },
            Vertical::Hop => GaitCommand::Hop {
                flight_time: self.jump_tf,
                count: 1,
            },
        }
    }
}
