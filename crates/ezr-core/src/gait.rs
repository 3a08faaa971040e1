//! Gait builders: one-legged vertical jumping (the paper's experiment), hopping in place,
//! and running with alternating feet. Each builds a validated [`Plan`].
//!
//! World frame: x forward, y left, z up, ground at z = 0. CoM heights are given above the
//! sole (the foothold).

use crate::angular::AngularVelocityModel;
use crate::body::RigidBody;
use crate::flight::FootZ;
use crate::plan::{
    DT_RANGE, DURATION_RANGE, Foot, FootMotion, MAX_DT, MAX_DURATION, MAX_SAMPLES, MIN_DT, Phase,
    PhaseKind, Plan, PlanError,
};
use crate::quintic::{Boundary, Quintic, QuinticError};
use crate::schedule::ScheduleError;
use crate::spherical::{Tilt, cartesian_from_tilt};
use crate::support::{
    OrbitTarget, SupportError, SupportIntegrator, SupportPhase, SupportState, ZSchedule, ZmpKnots,
};
use crate::zmp_reference::SupportPolygon;
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// A parameter outside its allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvalidParameter {
    /// Parameter name.
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for InvalidParameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

pub(crate) fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), InvalidParameter> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(InvalidParameter {
            field,
            value,
            allowed,
        })
    }
}

/// Phases of the plans that every front end builds (`Plan<GAIT_PHASES>`: the `ezr-sim`
/// and `ezr-rt` command lines, the Python module and the runtime's task): one capacity,
/// hence one set of limits, [`MAX_STRIDES`] and [`MAX_CYCLES`]. A Rust caller choosing
/// another capacity `N` gets [`max_strides`]`(N)` and [`max_cycles`]`(N)`.
pub const GAIT_PHASES: usize = 64;

/// Most strides of a run in a plan of [`GAIT_PHASES`] phases: 32.
pub const MAX_STRIDES: usize = max_strides(GAIT_PHASES);

/// Most jumps (or hops) in a plan of [`GAIT_PHASES`] phases: 31.
pub const MAX_CYCLES: usize = max_cycles(GAIT_PHASES);

/// Most strides a plan of `phases` phases holds (a support and a flight per stride).
pub const fn max_strides(phases: usize) -> usize {
    phases / 2
}

/// Most jumps a plan of `phases` phases holds (a first support, then a flight and a
/// support per jump).
pub const fn max_cycles(phases: usize) -> usize {
    phases.saturating_sub(1) / 2
}

/// A gait whose plan would exceed one of the caps: the plan's capacity, [`MAX_DURATION`]
/// or [`MAX_SAMPLES`]. Found from the parameters, before anything is planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitLimit {
    /// A count (`"strides"`, `"cycles"`) below 1 or above what the plan holds.
    Count {
        /// Parameter name.
        field: &'static str,
        /// The value given.
        value: usize,
        /// The largest allowed ([`MAX_STRIDES`], [`MAX_CYCLES`] for the front ends).
        max: usize,
    },
    /// The plan would last `duration` seconds, not finite or more than [`MAX_DURATION`].
    TooLong {
        /// The plan's duration, s.
        duration: f64,
        /// The parameters it is made of, in words (e.g. `"strides × (support_time +
        /// flight_time)"`).
        set_by: &'static str,
    },
    /// At `dt` the plan would yield `samples` samples, more than [`MAX_SAMPLES`].
    TooManySamples {
        /// The tick given, s.
        dt: f64,
        /// The plan's duration, s.
        duration: f64,
        /// Samples it would yield (ticks + 1).
        samples: f64,
    },
}

impl fmt::Display for GaitLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GaitLimit::Count { field, value, max } => {
                write!(f, "{field} = {value}: allowed 1 to {max}")
            }
            GaitLimit::TooLong { duration, set_by } => write!(
                f,
                "the plan would last {duration} s ({set_by}): at most {MAX_DURATION} s"
            ),
            GaitLimit::TooManySamples {
                dt,
                duration,
                samples,
            } => write!(
                f,
                "dt = {dt} s: the plan's {duration} s would take {samples} samples, at most {MAX_SAMPLES}; allowed dt >= {} s for this plan",
                (duration / (MAX_SAMPLES - 1) as f64).max(MIN_DT)
            ),
        }
    }
}
impl core::error::Error for GaitLimit {}

fn check_count(field: &'static str, value: usize, max: usize) -> Result<(), GaitLimit> {
    if (1..=max).contains(&value) {
        Ok(())
    } else {
        Err(GaitLimit::Count { field, value, max })
    }
}

/// The caps on a plan of `duration` seconds ticked every `dt` (already within [`MIN_DT`]
/// to [`MAX_DT`]).
fn check_size(duration: f64, set_by: &'static str, dt: f64) -> Result<(), GaitLimit> {
    if !(duration <= MAX_DURATION) {
        return Err(GaitLimit::TooLong { duration, set_by });
    }
    let samples = (duration / dt).round() + 1.0;
    if !(samples <= MAX_SAMPLES as f64) {
        return Err(GaitLimit::TooManySamples {
            dt,
            duration,
            samples,
        });
    }
    Ok(())
}

pub(crate) fn check_dt(dt: f64) -> Result<(), InvalidParameter> {
    check("dt", dt, (MIN_DT..=MAX_DT).contains(&dt), DT_RANGE)
}

/// A duration parameter: `> 0 s` (`>= 0 s` when `zero_ok`) and at most [`MAX_DURATION`].
pub(crate) fn check_time(
    field: &'static str,
    value: f64,
    zero_ok: bool,
) -> Result<(), InvalidParameter> {
    let low = if zero_ok { value >= 0.0 } else { value > 0.0 };
    let allowed = if zero_ok {
        ">= 0 s and <= 600 s"
    } else {
        DURATION_RANGE
    };
    check(field, value, low && value <= MAX_DURATION, allowed)
}

/// How the support phase between two flights moves the CoM height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SupportProfile {
    /// Absorb the landing down to `z_stand − crouch_depth`, rest there for `rest_time`,
    /// push for `push_time` to lift-off (the paper's jumping experiment).
    CrouchAndRest,
    /// One quintic from touchdown to lift-off, no rest (hopping).
    Bounce,
}

/// Parameters of repeated one-legged vertical jumps (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerticalJumpParams {
    /// Flight time `T_f`, s (> 0).
    pub flight_time: f64,
    /// Support time between two flights `T_s`, s (> 0).
    pub support_time: f64,
    /// Number of jumps (≥ 1).
    pub cycles: usize,
    /// CoM height above the sole when standing, at lift-off and at touchdown, m (> 0).
    pub z_stand: f64,
    /// Depth of the crouch below `z_stand`, m (0 < depth < z_stand).
    pub crouch_depth: f64,
    /// Time of the first crouch from standing, s (> 0).
    pub crouch_time: f64,
    /// Rest at the bottom of each crouch, s (≥ 0; ignored by `Bounce` between flights).
    pub rest_time: f64,
    /// Push from the bottom to lift-off, s (> 0).
    pub push_time: f64,
    /// Rise back to standing after the last landing, s (> 0).
    pub rise_time: f64,
    /// Support-phase profile between flights.
    pub profile: SupportProfile,
    /// The jumping foot.
    pub foot: Foot,
    /// Where the jumping foot stands, world, m.
    pub foothold: [f64; 3],
    /// Highest lift of the jumping foot's sole in flight, m (≥ 0).
    pub foot_clearance: f64,
    /// Downward speed of the jumping foot's sole when it meets the ground at the planned
    /// touchdown, m/s (≥ 0), as [`RunParams::touchdown_speed`]; 0 (the default) lands it
    /// at rest. A sole planned to land at rest hovers within a millimetre of the ground for
    /// the last 10 ms of the flight, and a real foot (or a physics engine's contact margin)
    /// touches that much early: the body is then braked by a leg the plan still has in the
    /// air. Measured in the simulation (shipped robot, default control), 0 / 0.05 / 0.1 /
    /// 0.3 m/s: touchdown 10 / 8 / 7 / 3 ms early, CoM error RMS 22 / 20 / 18 / 15 mm, but
    /// ZMP error RMS 26 / 28 / 29 / 32 mm (the harder impact): no setting improves both.
    pub touchdown_speed: f64,
    /// Share of the body's weight (0 to 1) that the ground carries at each planned
    /// touchdown after a flight: the support's height profile starts with the vertical
    /// acceleration `−g (1 − landing_load)`. 0 (the paper's, the default) plans a landing
    /// at free fall, the ground force rising from zero, which a real leg that meets the
    /// ground cannot do: its stiffness loads the ground at once. 1 plans the weight carried
    /// from the first tick. The lift-off keeps free fall (the ground force falls to zero
    /// there, as it does for a leg that leaves the ground).
    pub landing_load: f64,
    /// The free foot's offset from the CoM (world axes), m.
    pub free_foot_offset: [f64; 3],
    /// Sole of the jumping foot (support frame), m.
    pub sole: SupportPolygon,
    /// Control period, s (> 0; every duration must be a whole number of ticks).
    pub dt: f64,
    /// Angular velocity model.
    pub model: AngularVelocityModel,
}

/// Sole of the default human-scale robot: 0.22 m × 0.12 m, centred.
pub const DEFAULT_SOLE: SupportPolygon = SupportPolygon {
    x_min: -0.11,
    x_max: 0.11,
    y_min: -0.06,
    y_max: 0.06,
};

impl VerticalJumpParams {
    /// The paper's one-legged jumping experiment: `T_f = 0.12 s`, `T_s = 0.75 s`, 5 jumps
    /// on the right foot, 6 cm crouch (0.20 s absorb, 0.35 s rest, 0.20 s push), 1 kHz.
    pub fn paper() -> Self {
        VerticalJumpParams {
            flight_time: 0.12,
            support_time: 0.75,
            cycles: 5,
            z_stand: 0.80,
            crouch_depth: 0.06,
            crouch_time: 0.60,
            rest_time: 0.35,
            push_time: 0.20,
            rise_time: 0.50,
            profile: SupportProfile::CrouchAndRest,
            foot: Foot::Right,
            foothold: [0.0, 0.0, 0.0],
            foot_clearance: 0.02,
            touchdown_speed: 0.0,
            landing_load: 0.0,
            free_foot_offset: [0.0, 0.20, -0.65],
            sole: DEFAULT_SOLE,
            dt: 0.001,
            model: AngularVelocityModel::TwistFree,
        }
    }

    /// Hopping in place: repeated one-legged hops with a short bouncing support
    /// (`T_s = 0.25 s`, `T_f = 0.12 s`, 8 hops), one crouch at the start only, each landing
    /// planned with the weight carried at touchdown (`landing_load` 1).
    ///
    /// The landing load is 1 here and 0 (the paper's) in the jump, by measurement in the
    /// physics simulation with the default control (`ablation` example, ZMP / CoM tracking
    /// error RMS, mm, 0 → 1): the hop on the shipped robot 18.2 / 8.3 → 15.9 / 7.8, on the
    /// second robot 17.0 / 5.6 → 14.0 / 4.8, on Talos 17.3 / 9.1 → 14.8 / 8.2; the jump, whose
    /// landing is absorbed by a 0.2 s crouch, within 0.3 mm either way on all three.
    pub fn hopping() -> Self {
        VerticalJumpParams {
            support_time: 0.25,
            cycles: 8,
            crouch_depth: 0.04,
            crouch_time: 0.40,
            rest_time: 0.0,
            push_time: 0.25,
            rise_time: 0.40,
            profile: SupportProfile::Bounce,
            landing_load: 1.0,
            ..Self::paper()
        }
    }

    /// Check the parameters for a plan of `phases` phases, without planning: each in its
    /// range (durations at most [`MAX_DURATION`], `dt` within [`MIN_DT`] to [`MAX_DT`]),
    /// `cycles` from 1 to [`max_cycles`]`(phases)`, and the whole plan
    /// ([`duration`](Self::duration)) within [`MAX_DURATION`] and [`MAX_SAMPLES`].
    pub fn check(&self, phases: usize) -> Result<(), JumpError> {
        let p = self;
        check_time("flight_time", p.flight_time, false)?;
        check_time("support_time", p.support_time, false)?;
        check_count("cycles", p.cycles, max_cycles(phases))?;
        check_dt(p.dt)?;
        check("z_stand", p.z_stand, p.z_stand > 0.0, "> 0 m")?;
        check(
            "crouch_depth",
            p.crouch_depth,
            p.crouch_depth > 0.0 && p.crouch_depth < p.z_stand,
            "in (0, z_stand) m",
        )?;
        check_time("crouch_time", p.crouch_time, false)?;
        check_time("rest_time", p.rest_time, true)?;
        check_time("push_time", p.push_time, false)?;
        check_time("rise_time", p.rise_time, false)?;
        check(
            "foot_clearance",
            p.foot_clearance,
            p.foot_clearance >= 0.0,
            ">= 0 m",
        )?;
        check(
            "touchdown_speed",
            p.touchdown_speed,
            p.touchdown_speed >= 0.0,
            ">= 0 m/s",
        )?;
        check(
            "landing_load",
            p.landing_load,
            (0.0..=1.0).contains(&p.landing_load),
            "in [0, 1]",
        )?;
        for (v, n) in p
            .foothold
            .iter()
            .zip(["foothold.x", "foothold.y", "foothold.z"])
        {
            check(n, *v, true, "finite")?;
        }
        for (v, n) in p.free_foot_offset.iter().zip([
            "free_foot_offset.x",
            "free_foot_offset.y",
            "free_foot_offset.z",
        ]) {
            check(n, *v, true, "finite")?;
        }
        let absorb = p.support_time - p.rest_time - p.push_time;
        if p.profile == SupportProfile::CrouchAndRest {
            check(
                "support_time",
                p.support_time,
                absorb > 0.0,
                "> rest_time + push_time",
            )?;
        }
        check_size(
            p.duration(),
            "crouch_time + rest_time + push_time + cycles × (flight_time + support_time) + rise_time",
            p.dt,
        )?;
        Ok(())
    }

    /// Duration of the plan these parameters make, s: the first crouch and push, `cycles`
    /// flights and supports, and the rise at the end (which replaces the last push).
    pub fn duration(&self) -> f64 {
        let last = match self.profile {
            SupportProfile::CrouchAndRest => self.rise_time - self.push_time,
            SupportProfile::Bounce => self.rise_time,
        };
        self.crouch_time
            + self.rest_time
            + self.push_time
            + self.cycles as f64 * (self.flight_time + self.support_time)
            + last
    }
}

/// Why a vertical-jump (or hopping) plan could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JumpError {
    /// A parameter is out of range.
    Invalid(InvalidParameter),
    /// A z(t) or foot segment could not be built.
    Segment(ScheduleError),
    /// A support phase is infeasible (e.g. the profile asks the ground to pull).
    Support {
        /// Phase index.
        phase: usize,
        /// Why.
        error: SupportError,
    },
    /// The plan refused a phase (e.g. capacity).
    Plan(PlanError),
    /// The plan would exceed a cap (capacity, duration, samples).
    Limit(GaitLimit),
}

impl fmt::Display for JumpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JumpError::Invalid(p) => write!(f, "{p}"),
            JumpError::Segment(e) => write!(f, "{e}"),
            JumpError::Support { phase, error } => write!(f, "support phase {phase}: {error}"),
            JumpError::Plan(e) => write!(f, "{e}"),
            JumpError::Limit(e) => write!(f, "{e}"),
        }
    }
}
impl core::error::Error for JumpError {}
impl From<InvalidParameter> for JumpError {
    fn from(e: InvalidParameter) -> Self {
        JumpError::Invalid(e)
    }
}
impl From<ScheduleError> for JumpError {
    fn from(e: ScheduleError) -> Self {
        JumpError::Segment(e)
    }
}
impl From<QuinticError> for JumpError {
    fn from(e: QuinticError) -> Self {
        JumpError::Segment(ScheduleError::Segment(e))
    }
}
impl From<PlanError> for JumpError {
    fn from(e: PlanError) -> Self {
        JumpError::Plan(e)
    }
}
impl From<GaitLimit> for JumpError {
    fn from(e: GaitLimit) -> Self {
        JumpError::Limit(e)
    }
}

pub(crate) fn z_schedule(
    start: Boundary,
    pieces: &[(f64, Boundary)],
) -> Result<ZSchedule, ScheduleError> {
    let mut z = ZSchedule::new();
    let mut from = start;
    for &(d, to) in pieces {
        if d > 0.0 {
            if z.is_empty() {
                z.push(Quintic::new(d, from, to)?)?;
            } else {
                z.push_to(d, to)?;
            }
            from = to;
        }
    }
    Ok(z)
}

/// Build repeated one-legged vertical jumps: crouch, push, then `cycles` × (flight,
/// support), the last support rising back to standing. ZMP reference (0, 0) under the
/// sole centre, as in the paper's experiment.
///
/// The parameters are checked first ([`VerticalJumpParams::check`] with capacity `N`),
/// before anything is planned.
pub fn vertical_jumps<const N: usize>(
    body: &RigidBody,
    p: &VerticalJumpParams,
) -> Result<Plan<N>, JumpError> {
    let g = body.gravity();
    p.check(N)?;
    let absorb = p.support_time - p.rest_time - p.push_time;
    let vz = 0.5 * g * p.flight_time;
    let (zs, zl) = (p.z_stand, p.z_stand - p.crouch_depth);
    let lift = Boundary::new(zs, vz, -g);
    let land = Boundary::new(zs, -vz, -g * (1.0 - p.landing_load));
    let bottom = Boundary::rest(zl);
    let zmp = ZmpKnots::constant(0.0, 0.0, &p.sole).map_err(|_| {
        JumpError::Invalid(InvalidParameter {
            field: "sole",
            value: 0.0,
            allowed: "a polygon containing (0, 0)",
        })
    })?;
    let mut plan = Plan::<N>::new(p.dt, p.model, SupportState::default(), 0.0, g)?;
    let jf = p.foot.index();
    let mut feet = [FootMotion::Tucked(p.free_foot_offset); 2];
    feet[jf] = FootMotion::Planted(p.foothold);
    let support = |plan: &mut Plan<N>, z: ZSchedule| -> Result<(), JumpError> {
        let index = plan.len();
        let sp = SupportPhase::new(z.duration(), z, zmp, p.sole, g).map_err(|error| {
            JumpError::Support {
                phase: index,
                error,
            }
        })?;
        plan.push(Phase {
            kind: PhaseKind::Support {
                foot: p.foot,
                foothold: p.foothold,
                phase: sp,
            },
            feet,
        })?;
        Ok(())
    };
    support(
        &mut plan,
        z_schedule(
            Boundary::rest(zs),
            &[
                (p.crouch_time, bottom),
                (p.rest_time, bottom),
                (p.push_time, lift),
            ],
        )?,
    )?;
    let mut fz = FootZ::new();
    let (fh, half) = (p.foothold[2], 0.5 * p.flight_time);
    fz.push(Quintic::new(
        half,
        Boundary::rest(fh),
        Boundary::rest(fh + p.foot_clearance),
    )?)?;
    fz.push_to(half, Boundary::new(fh, -p.touchdown_speed, 0.0))?;
    let mut flight_feet = feet;
    flight_feet[jf] = FootMotion::Landing {
        target: p.foothold,
        z: fz,
    };
    for c in 0..p.cycles {
        plan.push(Phase {
            kind: PhaseKind::Flight {
                duration: p.flight_time,
            },
            feet: flight_feet,
        })?;
        let last = c + 1 == p.cycles;
        let z = match (p.profile, last) {
            (SupportProfile::CrouchAndRest, false) => z_schedule(
                land,
                &[(absorb, bottom), (p.rest_time, bottom), (p.push_time, lift)],
            )?,
            (SupportProfile::CrouchAndRest, true) => z_schedule(
                land,
                &[
                    (absorb, bottom),
                    (p.rest_time, bottom),
                    (p.rise_time, Boundary::rest(zs)),
                ],
            )?,
            (SupportProfile::Bounce, false) => z_schedule(land, &[(p.support_time, lift)])?,
            (SupportProfile::Bounce, true) => z_schedule(
                land,
                &[(p.support_time, bottom), (p.rise_time, Boundary::rest(zs))],
            )?,
        };
        support(&mut plan, z)?;
    }
    Ok(plan)
}

/// Parameters of a periodic run with alternating feet (SI units). A *stride* here is one
/// support phase plus one flight, from one touchdown to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunParams {
    /// Number of strides (≥ 1).
    pub strides: usize,
    /// Forward distance between consecutive footholds, m (≥ 0).
    pub stride_length: f64,
    /// Support time per stride, s (> 0).
    pub support_time: f64,
    /// Flight time per stride, s (> 0). Cadence = 1/(support_time + flight_time) strides/s.
    pub flight_time: f64,
    /// Lift of the swing foot's sole, m (> 0): the apex of the height profile without the
    /// touchdown speed's share, which adds at most `0.15 × touchdown_speed × (support_time
    /// + 2 flight_time)`.
    pub foot_height: f64,
    /// Downward speed of the landing sole when it meets the ground at the planned
    /// touchdown, m/s (≥ 0). A sole planned to arrive at rest hovers millimetres above the
    /// ground for tens of ms, so any height error of the real foot turns into that much
    /// timing error; at 0.3 m/s a 3 mm error is 10 ms.
    pub touchdown_speed: f64,
    /// Lateral distance between the left and right footholds' centre lines, m (≥ 0).
    pub lateral_offset: f64,
    /// CoM height above the sole at touchdown and lift-off, m (> 0).
    pub z_nominal: f64,
    /// The foot of the first stride.
    pub first_foot: Foot,
    /// Sole of each foot in its support frame, m (the left sole is its mirror image).
    pub sole: SupportPolygon,
    /// Control period, s.
    pub dt: f64,
    /// Angular velocity model.
    pub model: AngularVelocityModel,
}

impl Default for RunParams {
    /// 10 strides of 0.30 m at 3.6 strides/s (support 0.20 s, flight 0.08 s): 1.07 m/s.
    fn default() -> Self {
        RunParams {
            strides: 10,
            stride_length: 0.30,
            support_time: 0.20,
            flight_time: 0.08,
            foot_height: 0.06,
            touchdown_speed: 0.3,
            lateral_offset: 0.16,
            z_nominal: 0.78,
            first_foot: Foot::Right,
            sole: DEFAULT_SOLE,
            dt: 0.001,
            model: AngularVelocityModel::TwistFree,
        }
    }
}

impl RunParams {
    /// Check the parameters for a plan of `phases` phases, without planning: each in its
    /// range (times at most [`MAX_DURATION`], `dt` within [`MIN_DT`] to [`MAX_DT`]),
    /// `strides` from 1 to [`max_strides`]`(phases)`, and the whole plan
    /// ([`duration`](Self::duration)) within [`MAX_DURATION`] and [`MAX_SAMPLES`].
    /// Whether a periodic run exists is found only by [`run`].
    pub fn check(&self, phases: usize) -> Result<(), RunError> {
        let p = self;
        check_count("strides", p.strides, max_strides(phases))?;
        check(
            "stride_length",
            p.stride_length,
            p.stride_length >= 0.0,
            ">= 0 m",
        )?;
        check_time("support_time", p.support_time, false)?;
        check_time("flight_time", p.flight_time, false)?;
        check("foot_height", p.foot_height, p.foot_height > 0.0, "> 0 m")?;
        check(
            "touchdown_speed",
            p.touchdown_speed,
            p.touchdown_speed >= 0.0,
            ">= 0 m/s",
        )?;
        check(
            "lateral_offset",
            p.lateral_offset,
            p.lateral_offset >= 0.0,
            ">= 0 m",
        )?;
        check("z_nominal", p.z_nominal, p.z_nominal > 0.0, "> 0 m")?;
        check_dt(p.dt)?;
        check_size(p.duration(), "strides × (support_time + flight_time)", p.dt)?;
        Ok(())
    }

    /// Duration of the plan these parameters make, s: `strides × (support_time +
    /// flight_time)`.
    pub fn duration(&self) -> f64 {
        self.strides as f64 * (self.support_time + self.flight_time)
    }
}

/// Why a running plan could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunError {
    /// A parameter is out of range.
    Invalid(InvalidParameter),
    /// A z(t) or foot segment could not be built.
    Segment(ScheduleError),
    /// The support phase is infeasible (e.g. the ground would pull).
    Support {
        /// Stride index.
        stride: usize,
        /// Why.
        error: SupportError,
    },
    /// No periodic design exists for these parameters (the design equations are singular).
    NoPeriodicDesign,
    /// Shooting on the ZMP reference did not reach the designed lift-off state.
    ShootingFailed {
        /// Stride index.
        stride: usize,
        /// Remaining lift-off error (m and m/s, largest component).
        residual: f64,
    },
    /// The ZMP reference that makes the stride periodic leaves the support polygon: the
    /// stride is infeasible for this foot (shorter strides or longer support help).
    ZmpOutsidePolygon {
        /// Stride index.
        stride: usize,
        /// The offending ZMP, support frame, m.
        zmp: [f64; 2],
    },
    /// The plan refused a phase (e.g. capacity: a run needs 2 phases per stride).
    Plan(PlanError),
    /// The plan would exceed a cap (capacity, duration, samples).
    Limit(GaitLimit),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Invalid(p) => write!(f, "{p}"),
            RunError::Segment(e) => write!(f, "{e}"),
            RunError::Support { stride, error } => write!(f, "stride {stride}: {error}"),
            RunError::NoPeriodicDesign => {
                write!(f, "no periodic running design exists for these parameters")
            }
            RunError::ShootingFailed { stride, residual } => {
                write!(
                    f,
                    "stride {stride}: shooting left a lift-off error of {residual} (m, m/s)"
                )
            }
            RunError::ZmpOutsidePolygon { stride, zmp } => write!(
                f,
                "stride {stride}: the periodic ZMP ({}, {}) m leaves the support polygon; shorten the stride or lengthen the support",
                zmp[0], zmp[1]
            ),
            RunError::Plan(e) => write!(f, "{e}"),
            RunError::Limit(e) => write!(f, "{e}"),
        }
    }
}
impl core::error::Error for RunError {}
impl From<InvalidParameter> for RunError {
    fn from(e: InvalidParameter) -> Self {
        RunError::Invalid(e)
    }
}
impl From<ScheduleError> for RunError {
    fn from(e: ScheduleError) -> Self {
        RunError::Segment(e)
    }
}
impl From<QuinticError> for RunError {
    fn from(e: QuinticError) -> Self {
        RunError::Segment(ScheduleError::Segment(e))
    }
}
impl From<PlanError> for RunError {
    fn from(e: PlanError) -> Self {
        RunError::Plan(e)
    }
}
impl From<GaitLimit> for RunError {
    fn from(e: GaitLimit) -> Self {
        RunError::Limit(e)
    }
}

/// What the running builder designed and how well its shooting converged. How closely the
/// run then follows the design is measured while ticking:
/// [`Planner::orbit_stats`](crate::planner::Planner::orbit_stats).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Largest lift-off error left by the shooting (m and m/s, on the shooting grid of
    /// [`SHOOTING_STEPS`] RK4 steps per support phase).
    pub shooting_residual: f64,
    /// Support-phase integrations the shooting used (on the shooting grid).
    pub integrations: usize,
    /// Designed touchdown CoM relative to the right foothold: `[x, y, ẋ, ẏ]`, m and m/s.
    pub touchdown: [f64; 4],
    /// Designed lift-off CoM relative to the right foothold: `[x, y, ẋ, ẏ]`, m and m/s.
    pub liftoff: [f64; 4],
    /// ZMP ramp of a right-foot stride on the designed orbit, `[X0, Y0, X1, Y1]`, m.
    pub zmp_right: [f64; 4],
    /// Same for the left foot, m.
    pub zmp_left: [f64; 4],
    /// Average forward speed, m/s.
    pub speed: f64,
}

/// RK4 steps per support phase used by the running builder's shooting. The shooting only
/// has to find the ZMP ramp and the stride sensitivities; the planner's deadbeat
/// correction ([`OrbitTarget`]) removes the small difference to the control-rate
/// integration at every touchdown.
pub const SHOOTING_STEPS: u64 = 20;

/// Lift-off tilt state after integrating `phase` from `init` in `steps` RK4 steps.
pub(crate) fn integrate_support(
    body: &RigidBody,
    model: AngularVelocityModel,
    phase: &SupportPhase,
    init: SupportState,
    steps: u64,
) -> Result<SupportState, SupportError> {
    let mut it = SupportIntegrator::new(body, model, phase, init, phase.duration() / steps as f64)?;
    for _ in 0..steps {
        it.step(body, model, phase, [0.0; 2])?;
    }
    Ok(*it.state())
}

/// Support-frame CoM state `[x, y, ẋ, ẏ]` of a tilt state at height `zb`.
pub(crate) fn rel_state(st: &SupportState, zb: Boundary) -> [f64; 4] {
    let c = cartesian_from_tilt(
        &Tilt {
            s: st.s,
            sd: st.sd,
            sdd: [0.0; 2],
        },
        zb.to_array(),
    );
    [c.p[0], c.p[1], c.v[0], c.v[1]]
}

/// Tilt state of a support-frame CoM state `[x, y, ẋ, ẏ]` at height `zb`.
pub(crate) fn tilt_state(r: [f64; 4], zb: Boundary) -> SupportState {
    let s = [r[0] / zb.p, r[1] / zb.p];
    SupportState {
        s,
        sd: [(r[2] - zb.v * s[0]) / zb.p, (r[3] - zb.v * s[1]) / zb.p],
    }
}

fn sub4(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

fn norm4(r: &[f64; 4]) -> f64 {
    r.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Shooting of one foot's support phase on the coarse grid: the lift-off state error as a
/// function of the ZMP ramp `q = [X0, Y0, X1, Y1]` (m) and of the touchdown state.
struct Shooter<'a> {
    body: &'a RigidBody,
    model: AngularVelocityModel,
    base: &'a SupportPhase,
    z0: Boundary,
    z1: Boundary,
    liftoff: [f64; 4],
    integrations: usize,
}

/// One foot's designed stride: its ZMP ramp, deadbeat gain and shooting residual.
struct DesignedStride {
    q: [f64; 4],
    gain: [[f64; 4]; 4],
    residual: f64,
}

impl Shooter<'_> {
    /// Lift-off state minus the designed one, m and m/s.
    fn residual(&mut self, q: &[f64; 4], td: &[f64; 4]) -> Result<[f64; 4], RunError> {
        self.integrations += 1;
        let ts = self.base.duration();
        let zmp = ZmpKnots::new(&[[0.0, q[0], q[1]], [ts, q[2], q[3]]], self.base.polygon())
            .map_err(|_| RunError::NoPeriodicDesign)?;
        let ph = self
            .base
            .with_zmp(zmp)
            .map_err(|error| RunError::Support { stride: 0, error })?;
        let end = integrate_support(
            self.body,
            self.model,
            &ph,
            tilt_state(*td, self.z0),
            SHOOTING_STEPS,
        )
        .map_err(|error| RunError::Support { stride: 0, error })?;
        Ok(sub4(&rel_state(&end, self.z1), &self.liftoff))
    }

    /// Forward-difference Jacobian of the residual with respect to `q` or to `td`.
    fn jacobian(
        &mut self,
        q: &[f64; 4],
        td: &[f64; 4],
        r0: &[f64; 4],
        wrt_q: bool,
    ) -> Result<nalgebra::Matrix4<f64>, RunError> {
        let mut j = nalgebra::Matrix4::<f64>::zeros();
        let h = 1e-6;
        for c in 0..4 {
            let (mut qc, mut tc) = (*q, *td);
            if wrt_q {
                qc[c] += h
            } else {
                tc[c] += h
            }
            let rc = self.residual(&qc, &tc)?;
            for r in 0..4 {
                j[(r, c)] = (rc[r] - r0[r]) / h;
            }
        }
        Ok(j)
    }

    /// Newton on `q` from the designed touchdown `td`, then the deadbeat gain `J⁻¹ Φ`.
    fn design(&mut self, td: [f64; 4]) -> Result<DesignedStride, RunError> {
        let mut q = [0.0; 4];
        let mut res = self.residual(&q, &td)?;
        let mut jq = self.jacobian(&q, &td, &res, true)?;
        let mut iter = 0;
        while norm4(&res) > 1e-13 {
            iter += 1;
            if iter > 12 || !norm4(&res).is_finite() {
                return Err(RunError::ShootingFailed {
                    stride: 0,
                    residual: norm4(&res),
                });
            }
            let Some(dq) = jq
                .lu()
                .solve(&nalgebra::Vector4::new(res[0], res[1], res[2], res[3]))
            else {
                return Err(RunError::NoPeriodicDesign);
            };
            for i in 0..4 {
                q[i] -= dq[i];
            }
            res = self.residual(&q, &td)?;
            if iter == 4 {
                jq = self.jacobian(&q, &td, &res, true)?;
            }
        }
        let phi = self.jacobian(&q, &td, &res, false)?;
        let Some(jinv) = jq.try_inverse() else {
            return Err(RunError::NoPeriodicDesign);
        };
        let k = jinv * phi;
        let mut gain = [[0.0; 4]; 4];
        for (r, row) in gain.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = k[(r, c)];
            }
        }
        Ok(DesignedStride {
            q,
            gain,
            residual: norm4(&res),
        })
    }
}

/// A polygon that holds any ZMP a design tries (±1 km): the shooting's, whose ZMP ramp is
/// only checked against the sole once found.
pub(crate) fn wide_polygon() -> SupportPolygon {
    SupportPolygon {
        x_min: -1e3,
        x_max: 1e3,
        y_min: -1e3,
        y_max: 1e3,
    }
}

/// The periodic touchdown and lift-off states `[x, y, ẋ, ẏ]` (relative to a right
/// foothold, m and m/s) of a run with support height `zq` (a time-symmetric quintic from
/// `(z, −v, −g)` to `(z, v, −g)`), flight time `tf` (s), stride length `len` and lateral
/// offset `w` (m), on the point-mass support dynamics with the ZMP at the sole centre: odd
/// sagittal and even lateral motion about mid-stance. Linear in `(len, w)`.
pub(crate) fn periodic_states(
    body: &RigidBody,
    model: AngularVelocityModel,
    zq: &Quintic,
    tf: f64,
    len: f64,
    w: f64,
) -> Result<([f64; 4], [f64; 4]), RunError> {
    let g = body.gravity();
    let ts = zq.duration();
    let z0 = zq.eval(0.0);
    let z1 = zq.eval(ts);
    let (zn, zd) = (z0.p, z0.v);
    let wide = wide_polygon();
    let zero = ZmpKnots::constant(0.0, 0.0, &wide).map_err(|_| RunError::NoPeriodicDesign)?;
    let shoot_phase = SupportPhase::new(ts, ZSchedule::single(*zq), zero, wide, g)
        .map_err(|error| RunError::Support { stride: 0, error })?;
    // Point-mass transition matrix of s'' = (g s − 2 ż ṡ)/z over the support (x axis).
    let pm = RigidBody::point_mass(body.mass(), g).map_err(|_| RunError::NoPeriodicDesign)?;
    let mut phi = [[0.0; 2]; 2];
    for (col, init) in [[1.0, 0.0], [0.0, 1.0]].iter().enumerate() {
        let st = SupportState {
            s: [init[0], 0.0],
            sd: [init[1], 0.0],
        };
        let end = integrate_support(&pm, model, &shoot_phase, st, SHOOTING_STEPS)
            .map_err(|error| RunError::Support { stride: 0, error })?;
        phi[0][col] = end.s[0];
        phi[1][col] = end.sd[0];
    }
    // Sagittal (odd): (Φ11 + 1) a + Φ12 b = 0 ; 2 z a − (ż a + z b) T_f = −L.
    // Lateral (even): (Φ11 − 1) a + Φ12 b = 0 ; 2 z a − (ż a + z b) T_f = w.
    let solve2 =
        |a11: f64, a12: f64, a21: f64, a22: f64, b1: f64, b2: f64| -> Result<[f64; 2], RunError> {
            let det = a11 * a22 - a12 * a21;
            if !(det.abs() > 1e-12) {
                return Err(RunError::NoPeriodicDesign);
            }
            Ok([(b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det])
        };
    let fr = [2.0 * zn - zd * tf, -zn * tf];
    let [ax, bx] = solve2(phi[0][0] + 1.0, phi[0][1], fr[0], fr[1], 0.0, -len)?;
    let [ay, by] = solve2(phi[0][0] - 1.0, phi[0][1], fr[0], fr[1], 0.0, w)?;
    let td = rel_state(
        &SupportState {
            s: [ax, ay],
            sd: [bx, by],
        },
        z0,
    );
    let lo = rel_state(
        &SupportState {
            s: [-ax, ay],
            sd: [bx, -by],
        },
        z1,
    );
    Ok((td, lo))
}

/// Height of a swing foot's sole above its start at time `t` of a swing lasting `t_swing`
/// (s): `h s²(1 − s)³ / max + v T s²(1 − s)` (s = t/T, h = `foot_height` m, v =
/// `touchdown_speed` m/s), with its first two time derivatives. It leaves the ground
/// quickly (a trailing foot that hugs the ground is pushed into it as the body rises faster
/// than planned), peaks near h at s ≈ 0.4 and lands at v. A polynomial of degree 5 in t: a
/// quintic between any two of its points is the curve itself.
pub(crate) fn swing_height(
    t: f64,
    t_swing: f64,
    foot_height: f64,
    touchdown_speed: f64,
) -> Boundary {
    let s = (t / t_swing).clamp(0.0, 1.0);
    let r = 1.0 - s;
    // h · s²(1 − s)³ / max + v_td T s²(1 − s), with its first two derivatives in s.
    let c = foot_height * 3125.0 / 108.0;
    let d = touchdown_speed * t_swing;
    let f = c * s * s * r * r * r + d * s * s * r;
    let f1 = c * (2.0 * s * r * r * r - 3.0 * s * s * r * r) + d * (2.0 * s - 3.0 * s * s);
    let f2 = c * (2.0 * r * r * r - 12.0 * s * r * r + 6.0 * s * s * r) + d * (2.0 - 6.0 * s);
    Boundary::new(f, f1 / t_swing, f2 / (t_swing * t_swing))
}

/// Build a periodic run. The support z(t) is one time-symmetric quintic from touchdown
/// `(z_nominal, −v, −g)` to lift-off `(z_nominal, v, −g)` with `v = g T_f / 2`. The periodic
/// touchdown and lift-off states are designed on the point-mass support dynamics with the
/// ZMP at the sole centre (odd sagittal, even lateral motion about mid-stance). Then, for
/// each foot, the linear ZMP ramp (4 numbers) that takes the full body (with its inertia)
/// from the designed touchdown to the designed lift-off is found by Newton shooting, with
/// the stride's sensitivities. Each support phase carries an [`OrbitTarget`]: at every
/// touchdown the planner corrects the ramp by the deadbeat gain, so the strides stay on the
/// designed orbit (measured by [`Planner::orbit_stats`](crate::planner::Planner::orbit_stats)).
pub fn run<const N: usize>(
    body: &RigidBody,
    p: &RunParams,
) -> Result<(Plan<N>, RunReport), RunError> {
    let g = body.gravity();
    p.check(N)?;
    let (ts, tf, zn, len, w) = (
        p.support_time,
        p.flight_time,
        p.z_nominal,
        p.stride_length,
        p.lateral_offset,
    );
    let vz = 0.5 * g * tf;
    let zq = Quintic::new(ts, Boundary::new(zn, -vz, -g), Boundary::new(zn, vz, -g))?;
    let zs = ZSchedule::single(zq);
    let wide = wide_polygon();
    let zero = ZmpKnots::constant(0.0, 0.0, &wide).map_err(|_| RunError::NoPeriodicDesign)?;
    let shoot_phase = SupportPhase::new(ts, zs, zero, wide, g)
        .map_err(|error| RunError::Support { stride: 0, error })?;
    let (td_right, lo_right) = periodic_states(body, p.model, &zq, tf, len, w)?;
    let z0 = zq.eval(0.0);
    let z1 = zq.eval(ts);
    let mirror = |r: [f64; 4]| [r[0], -r[1], r[2], -r[3]];
    let side = |f: Foot| if f == Foot::Right { -0.5 * w } else { 0.5 * w };
    let foothold = |k: usize, f: Foot| [k as f64 * len, side(f), 0.0];
    let foot_of = |k: usize| {
        if k % 2 == 0 {
            p.first_foot
        } else {
            p.first_foot.other()
        }
    };
    let design = |f: Foot, r: [f64; 4]| if f == Foot::Right { r } else { mirror(r) };

    let mut report = RunReport {
        touchdown: td_right,
        liftoff: lo_right,
        speed: len / (tf + ts),
        ..RunReport::default()
    };
    // The designed stride of each foot, with its deadbeat correction.
    let mut phases = [None; 2];
    for f in [p.first_foot, p.first_foot.other()] {
        if p.strides == 1 && f != p.first_foot {
            continue;
        }
        let (td, lo) = (design(f, td_right), design(f, lo_right));
        let mut shooter = Shooter {
            body,
            model: p.model,
            base: &shoot_phase,
            z0,
            z1,
            liftoff: lo,
            integrations: 0,
        };
        let DesignedStride { q, gain, residual } = shooter.design(td)?;
        report.integrations += shooter.integrations;
        report.shooting_residual = report.shooting_residual.max(residual);
        if f == Foot::Right {
            report.zmp_right = q
        } else {
            report.zmp_left = q
        }
        let sole = if f == Foot::Right {
            p.sole
        } else {
            p.sole.mirrored()
        };
        for zmp in [[q[0], q[1]], [q[2], q[3]]] {
            if !sole.contains(zmp) {
                let stride = if f == p.first_foot { 0 } else { 1 };
                return Err(RunError::ZmpOutsidePolygon { stride, zmp });
            }
        }
        let zmp = ZmpKnots::new(&[[0.0, q[0], q[1]], [ts, q[2], q[3]]], &sole)
            .map_err(|_| RunError::NoPeriodicDesign)?;
        let sp = SupportPhase::new(ts, zs, zmp, sole, g)
            .map_err(|error| RunError::Support { stride: 0, error })?
            .with_orbit(OrbitTarget {
                touchdown: td,
                liftoff: lo,
                gain,
            });
        phases[f.index()] = Some(sp);
    }

    // Swing foot, from lift-off to touchdown (T = T_f + T_s + T_f):
    // - horizontal progress 2L along one quintic, at rest at both ends. The trailing flight
    //   and the support are pieces of it, and the landing flight takes the foot from where
    //   the support left it (moving forward) to the foothold with no horizontal speed
    //   (eq. (23)). So in every flight one foot speeds up and the other slows down: their
    //   reactions on the body cancel, where a foot already at rest over its foothold before
    //   the flight left the trailing leg's reaction to pitch the body forward in the air.
    // - height [`swing_height`].
    let tw = tf + ts;
    let t_swing = tw + tf;
    let prog = Quintic::new(t_swing, Boundary::rest(0.0), Boundary::rest(2.0 * len))?;
    let height = |t: f64| swing_height(t, t_swing, p.foot_height, p.touchdown_speed);
    let piece = |q: &Quintic, a: f64, b: f64, off: f64| -> Result<Quintic, QuinticError> {
        let (s, e) = (q.eval(a), q.eval(b));
        Quintic::new(
            b - a,
            Boundary::new(s.p + off, s.v, s.a),
            Boundary::new(e.p + off, e.v, e.a),
        )
    };
    let swing = |from: [f64; 3], a: f64, b: f64| -> Result<FootMotion, QuinticError> {
        let (za, zb) = (height(a), height(b));
        Ok(FootMotion::Swing {
            x: piece(&prog, a, b, from[0])?,
            y: Quintic::constant(b - a, from[1])?,
            z: Quintic::new(
                b - a,
                Boundary::new(za.p + from[2], za.v, za.a),
                Boundary::new(zb.p + from[2], zb.v, zb.a),
            )?,
        })
    };
    let mut land_z = FootZ::new();
    land_z.push(Quintic::new(tf, height(tw), height(t_swing))?)?;

    let init = tilt_state(design(p.first_foot, td_right), z0);
    let mut plan = Plan::<N>::new(p.dt, p.model, init, 0.0, g)?;
    for k in 0..p.strides {
        let f = foot_of(k);
        let Some(sp) = phases[f.index()] else {
            return Err(RunError::NoPeriodicDesign);
        };
        // Feet: the stance foot is planted; the other one swings from mid-swing (it lifted
        // off at the foothold two strides back) to above its next foothold.
        let fh = foothold(k, f);
        let next = foothold(k + 1, f.other());
        let mut feet = [FootMotion::Planted(fh); 2];
        feet[f.other().index()] = swing([next[0] - 2.0 * len, next[1], 0.0], tf, tw)?;
        plan.push(Phase {
            kind: PhaseKind::Support {
                foot: f,
                foothold: fh,
                phase: sp,
            },
            feet,
        })?;
        // Flight: the stance foot trails from its foothold; the other lands on its foothold.
        let mut ffeet = [FootMotion::Planted(fh); 2];
        ffeet[f.index()] = swing(fh, 0.0, tf)?;
        ffeet[f.other().index()] = FootMotion::Landing {
            target: next,
            z: land_z,
        };
        plan.push(Phase {
            kind: PhaseKind::Flight { duration: tf },
            feet: ffeet,
        })?;
    }
    Ok((plan, report))
}

#[cfg(test)]
mod tests;
