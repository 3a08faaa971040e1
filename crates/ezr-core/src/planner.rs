//! The tick API: a [`Planner`] advances a [`Plan`] one control period per [`Planner::step`]
//! in O(1) with no allocation, and accepts a ZMP correction each tick (the ZMP stabilizer's
//! output). [`Planner::fill`] writes many samples into a caller's slice.

use crate::angular::AngularVelocityModel;
use crate::body::RigidBody;
use crate::flight::{FlightError, Landing, projectile};
use crate::heading;
use crate::plan::{Foot, FootMotion, Phase, PhaseKind, PhaseLabel, Plan, PlanError};
use crate::quintic::Boundary;
use crate::spherical::{Angles, Cartesian, Tilt, angles_from_tilt, cartesian_from_tilt};
use crate::support::{SupportError, SupportIntegrator, SupportState};
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// One control tick's output. World frame: x forward, y left, z up. Support frame: world
/// axes, origin at the stance sole centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time since the start of the plan, s (`tick · dt`).
    pub t: f64,
    /// Tick index since the start of the plan.
    pub tick: u64,
    /// Index of the phase this sample belongs to (a boundary sample belongs to the phase
    /// that starts there, except the plan's last sample).
    pub phase_index: usize,
    /// Support, flight or stand (`None` only in `Sample::default()`).
    pub phase: Option<PhaseLabel>,
    /// Stance foot, `None` in flight and in a stand (both feet down).
    pub support_foot: Option<Foot>,
    /// CoM position (m), velocity (m/s), acceleration (m/s²), world frame.
    pub com: Cartesian,
    /// CoM relative to the support point (a stand's origin), support frame (world axes,
    /// whatever the phase's heading); `None` in flight.
    pub com_support: Option<Cartesian>,
    /// θ, φ and their rates (rad, rad/s, rad/s²) about the support point, in the phase's
    /// heading frame ([`crate::heading`]); `None` in flight.
    pub angles: Option<Angles>,
    /// The ZMP reference used this tick (reference + correction, clamped to the polygon),
    /// support frame (world axes), m; `None` in flight.
    pub zmp: Option<[f64; 2]>,
    /// `true` when the correction had to be clamped to the support polygon this tick.
    pub zmp_clamped: bool,
    /// Sole-centre positions `[left, right]`, world, m.
    pub feet: [[f64; 3]; 2],
    /// Sole-centre velocities `[left, right]`, world, m/s.
    pub feet_velocity: [[f64; 3]; 2],
    /// Expected vertical ground reaction force `m (z̈ + g)`, N (0 in flight).
    pub grf_z: f64,
    /// The body's planned heading (yaw about world z, rad; [`crate::heading`]): in a
    /// support or stand phase its frame's heading at the phase's middle, turning at the
    /// phase's yaw rate; in flight turning evenly to where the next support starts.
    pub heading: f64,
    /// The soles' planned headings `[left, right]` (yaw about world z, rad): a planted
    /// foot keeps the heading it was set down with; a moving foot turns evenly over each
    /// phase towards the body's heading at the phase's end (in flight: the frame heading
    /// of the support after it), so it lands turned to that support's heading frame.
    pub feet_yaw: [f64; 2],
}

impl Sample {
    /// The swing foot's position (world, m) during support; `None` in flight (both feet
    /// swing: see [`feet`](Self::feet)).
    pub fn swing_foot(&self) -> Option<[f64; 3]> {
        self.support_foot.map(|f| self.feet[f.other().index()])
    }
}

/// Why a tick could not be taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepError {
    /// The plan has been run to its end.
    Finished,
    /// The ZMP correction must be finite; `field` names the component.
    NonFinite {
        /// `"zmp_correction.x"` or `"zmp_correction.y"` ([`Planner::step`]), or `"com.p.x"`
        /// to `"com.v.z"` ([`Planner::touchdown_from`]).
        field: &'static str,
    },
    /// The support phase `phase` failed.
    Support {
        /// Phase index.
        phase: usize,
        /// What failed.
        error: SupportError,
    },
    /// The flight phase `phase` could not start.
    Flight {
        /// Phase index.
        phase: usize,
        /// What failed.
        error: FlightError,
    },
    /// The plan is empty or its gravity differs from the body's.
    BadPlan,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Finished => write!(f, "the plan has been run to its end"),
            StepError::NonFinite { field } => write!(f, "{field} must be finite"),
            StepError::Support { phase, error } => write!(f, "support phase {phase}: {error}"),
            StepError::Flight { phase, error } => write!(f, "flight phase {phase}: {error}"),
            StepError::BadPlan => write!(
                f,
                "the plan is empty or was built for another gravity than the body's"
            ),
        }
    }
}
impl core::error::Error for StepError {}

/// Samples written before an error, and the error (nothing produced is lost).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillError {
    /// Samples written into the slice before the error.
    pub written: usize,
    /// What stopped the run.
    pub error: StepError,
}

impl fmt::Display for FillError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "after {} samples: {}", self.written, self.error)
    }
}
impl core::error::Error for FillError {}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// Single support on `Some(foot)`, or a stand (`None`, both feet down), about
    /// `foothold` (the stand's origin).
    Support {
        integ: SupportIntegrator,
        foothold: [f64; 3],
        foot: Option<Foot>,
    },
    Flight {
        lo: Cartesian,
        landing: [Option<Landing>; 2],
    },
}

/// How far a periodic gait's strides strayed from their designed orbit
/// ([`OrbitTarget`](crate::support::OrbitTarget)), measured while ticking: largest
/// deviation of the touchdown and lift-off states (CoM relative to the support point,
/// support frame) from the designed ones.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OrbitStats {
    /// Support phases with a target entered so far.
    pub strides: usize,
    /// Largest touchdown position deviation, m.
    pub touchdown_position: f64,
    /// Largest touchdown velocity deviation, m/s.
    pub touchdown_velocity: f64,
    /// Lift-offs measured so far.
    pub liftoffs: usize,
    /// Largest lift-off position deviation, m.
    pub liftoff_position: f64,
    /// Largest lift-off velocity deviation, m/s.
    pub liftoff_velocity: f64,
}

/// `[x, y, ẋ, ẏ]` of a tilt state at height `z = [z, ż, ·]`.
fn rel4(st: &SupportState, z: [f64; 3]) -> [f64; 4] {
    [
        z[0] * st.s[0],
        z[0] * st.s[1],
        z[1] * st.s[0] + z[0] * st.sd[0],
        z[1] * st.s[1] + z[0] * st.sd[1],
    ]
}

fn deviation(a: &[f64; 4], b: &[f64; 4]) -> (f64, f64) {
    (
        (a[0] - b[0]).abs().max((a[1] - b[1]).abs()),
        (a[2] - b[2]).abs().max((a[3] - b[3]).abs()),
    )
}

/// The support integrator for `sp` from `st`, with the stride-level ZMP correction of its
/// orbit target if it has one; and the touchdown deviation measured.
fn start_support(
    body: &RigidBody,
    model: AngularVelocityModel,
    sp: &crate::support::SupportPhase,
    st: SupportState,
    dt: f64,
) -> Result<(SupportIntegrator, Option<(f64, f64)>), SupportError> {
    match sp.orbit() {
        None => Ok((SupportIntegrator::new(body, model, sp, st, dt)?, None)),
        Some(o) => {
            let td = rel4(&st, sp.z().eval(0.0).to_array());
            let d = [
                td[0] - o.touchdown[0],
                td[1] - o.touchdown[1],
                td[2] - o.touchdown[2],
                td[3] - o.touchdown[3],
            ];
            let mut off = [0.0; 4];
            for (r, row) in off.iter_mut().zip(&o.gain) {
                *r = -(row[0] * d[0] + row[1] * d[1] + row[2] * d[2] + row[3] * d[3]);
            }
            let it = SupportIntegrator::with_offset(body, model, sp, st, dt, off)?;
            Ok((it, Some(deviation(&td, &o.touchdown))))
        }
    }
}

/// Why [`Planner::push_phase`] refused a phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PushPhaseError {
    /// The planner already took the plan's last tick: a finished planner does not resume.
    /// The phase is handed back.
    Finished {
        /// The phase not appended.
        rejected: Phase,
    },
    /// The plan refused it (see [`PlanError`]; [`PlanError::Full`] hands it back).
    Plan(PlanError),
}

impl fmt::Display for PushPhaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PushPhaseError::Finished { .. } => {
                write!(
                    f,
                    "the planner has finished its plan: it takes no more phases"
                )
            }
            PushPhaseError::Plan(e) => write!(f, "{e}"),
        }
    }
}
impl core::error::Error for PushPhaseError {}

/// Runs a [`Plan`] tick by tick for a [`RigidBody`]. Holds all its state inline (no
/// allocation); `step` is O(1).
#[derive(Clone, Copy, Debug)]
pub struct Planner<const N: usize> {
    plan: Plan<N>,
    body: RigidBody,
    phase: usize,
    tick_in_phase: u64,
    tick: u64,
    mode: Mode,
    phi_hint: f64,
    finished: bool,
    delivered: bool,
    current: Sample,
    orbit: OrbitStats,
    /// The soles' headings at the current phase's start, rad.
    yaw0: [f64; 2],
    /// The body's heading at the current phase's start (a flight keeps it), rad.
    heading0: f64,
    /// The body's and the soles' headings over the current phase, each `[at its start,
    /// rate]` (rad, rad/s: all are linear in the time in the phase): found when the phase
    /// is entered or the one after it appended, so that a tick only evaluates them.
    yaw_lines: [[f64; 2]; 3],
}

/// The body's and the soles' headings over `phase` as lines `[at its start, rate]` (rad,
/// rad/s): body, left, right; entered with the body at `heading0` and the soles at `yaw0`,
/// `next` the phase after it if planned (see [`Sample::heading`], [`Sample::feet_yaw`]).
///
/// The body: in a support or stand phase, its frame's heading at its middle, turning at its
/// yaw rate; in flight, turning evenly from `heading0` to where the support after it starts
/// (the body keeps the yaw rate its support gave it: angular momentum is conserved in the
/// air), or `heading0` with none planned. A planted sole keeps its heading. In a support or
/// stand phase a moving sole turns evenly to the body's heading at the phase's end plus the
/// phase's lead (half its turn: where a support it lands for stands to the body). In
/// flight the landing sole turns evenly to the next support's frame heading, and a sole not
/// landing turns with the body: a trailing foot turned to the next support's heading within
/// the flight yawed the leg fast enough to spin the torso back.
fn yaw_lines(phase: &Phase, next: Option<&Phase>, heading0: f64, yaw0: [f64; 2]) -> [[f64; 2]; 3] {
    let next = next.and_then(|n| n.kind.support()).map(|(sp, _)| sp);
    // Body at the start and the end; where a moving sole turns to; whether a sole moving
    // but not landing turns with the body (flight) instead.
    let (b0, b1, moving_to, with_body) = match phase.kind.support() {
        Some((sp, _)) => {
            let half = 0.5 * sp.yaw_rate() * sp.duration();
            let end = sp.heading() + half;
            (sp.heading() - half, end, end + half, false)
        }
        None => match next {
            Some(sp) => {
                let start = sp.heading() - 0.5 * sp.yaw_rate() * sp.duration();
                (heading0, start, sp.heading(), true)
            }
            None => (heading0, heading0, heading0, true),
        },
    };
    let d = phase.duration();
    let line = |a: f64, b: f64| [a, if d > 0.0 && a != b { (b - a) / d } else { 0.0 }];
    let foot = |f: usize| {
        let end = match phase.feet[f] {
            FootMotion::Planted(_) => yaw0[f],
            FootMotion::Landing { .. } => moving_to,
            _ if with_body => yaw0[f] + (b1 - b0),
            _ => moving_to,
        };
        line(yaw0[f], end)
    };
    [line(b0, b1), foot(0), foot(1)]
}

/// A line `[at 0, rate]` at `tau`.
fn at(line: [f64; 2], tau: f64) -> f64 {
    if line[1] == 0.0 {
        line[0]
    } else {
        line[0] + line[1] * tau
    }
}

/// The tilt state about `foothold` (heading frame `psi`) of the world CoM state `com` at
/// height `zb` above it.
fn tilt_from_world(com: &Cartesian, foothold: &[f64; 3], zb: Boundary, psi: f64) -> SupportState {
    let d = heading::rotate(-psi, [com.p[0] - foothold[0], com.p[1] - foothold[1]]);
    let v = heading::rotate(-psi, [com.v[0], com.v[1]]);
    let mut st = SupportState::default();
    for i in 0..2 {
        st.s[i] = d[i] / zb.p;
        st.sd[i] = (v[i] - zb.v * st.s[i]) / zb.p;
    }
    st
}

/// A support or stand phase's data, its support frame's origin (world, m) and its stance
/// foot (`None` for a stand).
fn support_of(
    phase: &Phase,
) -> Result<(&crate::support::SupportPhase, [f64; 3], Option<Foot>), StepError> {
    let foot = match &phase.kind {
        PhaseKind::Support { foot, .. } => Some(*foot),
        _ => None,
    };
    let (sp, origin) = phase.kind.support().ok_or(StepError::BadPlan)?;
    Ok((sp, origin, foot))
}

/// Foot position and velocity (world) of `motion` at local time `tau` with CoM `com`.
fn foot_state(
    motion: &FootMotion,
    landing: Option<&Landing>,
    com: &Cartesian,
    tau: f64,
) -> ([f64; 3], [f64; 3]) {
    match motion {
        FootMotion::Planted(p) => (*p, [0.0; 3]),
        FootMotion::Swing { x, y, z } => {
            let (bx, by, bz) = (
                x.eval(tau.min(x.duration())),
                y.eval(tau.min(y.duration())),
                z.eval(tau.min(z.duration())),
            );
            ([bx.p, by.p, bz.p], [bx.v, by.v, bz.v])
        }
        FootMotion::Landing { target, .. } => match landing {
            Some(l) => l.foot(com, tau),
            None => (*target, [0.0; 3]),
        },
        FootMotion::Tucked(o) => ([com.p[0] + o[0], com.p[1] + o[1], com.p[2] + o[2]], com.v),
    }
}

impl<const N: usize> Planner<N> {
    /// A planner at the plan's first sample (t = 0).
    pub fn new(body: RigidBody, plan: Plan<N>) -> Result<Self, StepError> {
        if plan.is_empty() || plan.gravity() != body.gravity() {
            return Err(StepError::BadPlan);
        }
        let first = plan.phase(0).ok_or(StepError::BadPlan)?;
        let (sp, foothold, foot) = support_of(first)?;
        let (integ, dev) = start_support(&body, plan.model(), sp, plan.initial(), plan.dt())
            .map_err(|error| StepError::Support { phase: 0, error })?;
        let mut orbit = OrbitStats::default();
        if let Some(d) = dev {
            orbit.strides = 1;
            (orbit.touchdown_position, orbit.touchdown_velocity) = d;
        }
        let mut p = Planner {
            plan,
            body,
            phase: 0,
            tick_in_phase: 0,
            tick: 0,
            mode: Mode::Support {
                integ,
                foothold,
                foot,
            },
            phi_hint: plan.phi0(),
            finished: false,
            delivered: false,
            current: Sample::default(),
            orbit,
            yaw0: [yaw_lines(first, None, 0.0, [0.0; 2])[0][0]; 2],
            heading0: yaw_lines(first, None, 0.0, [0.0; 2])[0][0],
            yaw_lines: [[0.0; 2]; 3],
        };
        p.update_yaw_lines();
        p.update_sample(false);
        Ok(p)
    }

    /// The plan.
    pub fn plan(&self) -> &Plan<N> {
        &self.plan
    }
    /// Append `phase` to the plan while it runs (a rolling plan: the
    /// [`sequencer`](crate::sequencer)'s), checked like [`Plan::push`]. A phase appended
    /// before the current one's last tick is entered from it as if it had been there from
    /// the start. On error nothing changes; [`PlanError::Full`] hands the phase back
    /// (retire the phases already run to make room).
    pub fn push_phase(&mut self, phase: Phase) -> Result<(), PushPhaseError> {
        if self.finished {
            return Err(PushPhaseError::Finished { rejected: phase });
        }
        self.plan.push(phase).map_err(PushPhaseError::Plan)?;
        // The phase after the current one may be this one: a flight turns towards it.
        self.update_yaw_lines();
        Ok(())
    }

    /// Take back the newest phase of the plan when the planner has not entered it (a
    /// rolling plan's design replaced before it runs); `None` (nothing changed) otherwise.
    /// O(1).
    pub fn pop_phase(&mut self) -> Option<Phase> {
        if self.finished || self.plan.len() <= self.phase + 1 {
            return None;
        }
        let phase = self.plan.pop()?;
        self.update_yaw_lines();
        Some(phase)
    }

    /// Find the current phase's heading lines ([`yaw_lines`]). O(1).
    fn update_yaw_lines(&mut self) {
        if let Some(phase) = self.plan.phase(self.phase) {
            let next = self.plan.phase(self.phase + 1);
            self.yaw_lines = yaw_lines(phase, next, self.heading0, self.yaw0);
        }
    }

    /// Forget the phases before the current one ([`Plan::retire_before`]), making room for
    /// [`push_phase`](Self::push_phase). O(N).
    pub fn retire_done(&mut self) {
        self.plan.retire_before(self.phase);
    }

    /// Global index of the current phase.
    pub fn phase_index(&self) -> usize {
        self.phase
    }

    /// The body.
    pub fn body(&self) -> &RigidBody {
        &self.body
    }
    /// The sample at the current tick.
    pub fn current(&self) -> &Sample {
        &self.current
    }
    /// `true` once the last tick of the plan has been taken.
    pub fn is_finished(&self) -> bool {
        self.finished
    }
    /// Samples the whole plan yields, the initial one included (at most
    /// [`MAX_SAMPLES`](crate::plan::MAX_SAMPLES)).
    pub fn sample_count(&self) -> usize {
        self.plan.sample_count()
    }

    fn com_world(&self, mode: &Mode, tick_in_phase: u64) -> Result<Cartesian, StepError> {
        match mode {
            Mode::Support {
                integ, foothold, ..
            } => {
                let phase = self.plan.phase(self.phase).ok_or(StepError::BadPlan)?;
                let (sp, _, _) = support_of(phase)?;
                let z = sp.z().eval(integ.time()).to_array();
                let st = integ.state();
                let rel = cartesian_from_tilt(
                    &Tilt {
                        s: st.s,
                        sd: st.sd,
                        sdd: integ.sdd(),
                    },
                    z,
                );
                Ok(offset(
                    &heading::rotate_cartesian(sp.heading(), &rel),
                    foothold,
                ))
            }
            Mode::Flight { lo, .. } => Ok(projectile(
                lo,
                self.body.gravity(),
                tick_in_phase as f64 * self.plan.dt(),
            )),
        }
    }

    /// The feet of the current sample, `[left, right]` (position m, velocity m/s, world):
    /// where a phase re-entered on this tick starts them.
    fn current_feet(&self) -> [([f64; 3], [f64; 3]); 2] {
        [0, 1].map(|f| (self.current.feet[f], self.current.feet_velocity[f]))
    }

    /// Write the sample of the current tick into `self.current`, in place.
    fn update_sample(&mut self, zmp_clamped: bool) {
        let Planner {
            plan,
            body,
            phase: index,
            tick_in_phase,
            tick,
            mode,
            phi_hint,
            current: s,
            yaw_lines,
            ..
        } = self;
        let dt = plan.dt();
        let Some(phase) = plan.phase(*index) else {
            *s = Sample::default();
            return;
        };
        let tau = *tick_in_phase as f64 * dt;
        s.t = *tick as f64 * dt;
        s.tick = *tick;
        s.phase_index = *index;
        s.phase = Some(phase.label());
        s.zmp_clamped = zmp_clamped;
        s.heading = at(yaw_lines[0], tau);
        s.feet_yaw = [at(yaw_lines[1], tau), at(yaw_lines[2], tau)];
        let landing: Option<&[Option<Landing>; 2]> = match &*mode {
            Mode::Support {
                integ,
                foothold,
                foot,
            } => {
                let Some((sp, _)) = phase.kind.support() else {
                    *s = Sample::default();
                    return;
                };
                let zb = sp.z().eval(integ.time());
                let st = integ.state();
                let tilt = Tilt {
                    s: st.s,
                    sd: st.sd,
                    sdd: integ.sdd(),
                };
                let local = cartesian_from_tilt(&tilt, zb.to_array());
                let angles = angles_from_tilt(&tilt, *phi_hint);
                *phi_hint = angles.phi;
                let rel = heading::rotate_cartesian(sp.heading(), &local);
                s.support_foot = *foot;
                s.com = offset(&rel, foothold);
                s.com_support = Some(rel);
                s.angles = Some(angles);
                s.zmp = Some(heading::rotate(sp.heading(), integ.zmp()));
                s.grf_z = body.mass() * (zb.a + body.gravity());
                None
            }
            Mode::Flight { lo, landing } => {
                s.support_foot = None;
                s.com = projectile(lo, body.gravity(), tau);
                s.com_support = None;
                s.angles = None;
                s.zmp = None;
                s.grf_z = 0.0;
                Some(landing)
            }
        };
        for f in 0..2 {
            let l = landing.and_then(|l| l[f].as_ref());
            let (p, v) = foot_state(&phase.feet[f], l, &s.com, tau);
            s.feet[f] = p;
            s.feet_velocity[f] = v;
        }
    }

    /// Enter phase `index` from world CoM state `com`, with the feet in `feet` (p, v).
    fn enter(
        &self,
        index: usize,
        com: &Cartesian,
        feet: [([f64; 3], [f64; 3]); 2],
    ) -> Result<(Mode, Option<(f64, f64)>), StepError> {
        let phase = self.plan.phase(index).ok_or(StepError::BadPlan)?;
        self.enter_phase(index, phase, com, feet)
    }

    /// [`enter`](Self::enter) with the phase given (phase `index` as it will be).
    fn enter_phase(
        &self,
        index: usize,
        phase: &Phase,
        com: &Cartesian,
        feet: [([f64; 3], [f64; 3]); 2],
    ) -> Result<(Mode, Option<(f64, f64)>), StepError> {
        match &phase.kind {
            PhaseKind::Support { .. } | PhaseKind::Stand { .. } => {
                let (sp, foothold, foot) = support_of(phase)?;
                let st = tilt_from_world(com, &foothold, sp.z().eval(0.0), sp.heading());
                let (integ, dev) =
                    start_support(&self.body, self.plan.model(), sp, st, self.plan.dt()).map_err(
                        |error| StepError::Support {
                            phase: index,
                            error,
                        },
                    )?;
                Ok((
                    Mode::Support {
                        integ,
                        foothold,
                        foot,
                    },
                    dev,
                ))
            }
            PhaseKind::Flight { duration } => {
                if !(com.v[2] > 0.0) {
                    return Err(StepError::Flight {
                        phase: index,
                        error: FlightError::NoUpwardSpeed { vz: com.v[2] },
                    });
                }
                let mut landing = [None; 2];
                for f in 0..2 {
                    if let FootMotion::Landing { target, z } = &phase.feet[f] {
                        let l = Landing::plan(
                            com,
                            self.body.gravity(),
                            *duration,
                            feet[f].0,
                            feet[f].1,
                            *target,
                            *z,
                        )
                        .map_err(|error| StepError::Flight {
                            phase: index,
                            error,
                        })?;
                        landing[f] = Some(l);
                    }
                }
                Ok((Mode::Flight { lo: *com, landing }, None))
            }
        }
    }

    /// Advance one control period with a ZMP correction (support frame, world axes, m; ignored in
    /// flight) and return the new sample. On error the planner is unchanged.
    #[inline]
    pub fn step(&mut self, zmp_correction: [f64; 2]) -> Result<Sample, StepError> {
        self.advance(zmp_correction).copied()
    }

    /// [`step`](Self::step) without copying the sample out: the new sample by reference.
    pub fn advance(&mut self, zmp_correction: [f64; 2]) -> Result<&Sample, StepError> {
        self.advance_with(zmp_correction, &mut |_: &Touchdown| None)
    }

    /// [`advance`](Self::advance), with a say in how a support phase starts: when this
    /// tick ends a phase and enters a support phase, `touchdown` is called once with the
    /// planned touchdown ([`Touchdown`]); a CoM state it returns (world position m,
    /// velocity m/s) replaces the planned one as the phase's start, as
    /// [`touchdown_from`](Self::touchdown_from) would, but with the phase entered once
    /// (the boundary's work done once). A phase with an orbit target then takes its
    /// deadbeat correction from that state. On error the planner is unchanged.
    pub fn advance_with(
        &mut self,
        zmp_correction: [f64; 2],
        touchdown: &mut dyn FnMut(&Touchdown) -> Option<Cartesian>,
    ) -> Result<&Sample, StepError> {
        if self.finished {
            return Err(StepError::Finished);
        }
        if !zmp_correction[0].is_finite() {
            return Err(StepError::NonFinite {
                field: "zmp_correction.x",
            });
        }
        if !zmp_correction[1].is_finite() {
            return Err(StepError::NonFinite {
                field: "zmp_correction.y",
            });
        }
        let index = self.phase;
        let phase = self.plan.phase(index).ok_or(StepError::BadPlan)?;
        let tip = self.tick_in_phase + 1;
        let end = tip == self.plan.phase_ticks(index);
        // Only a phase change can fail after the integrator has advanced: keep a copy then,
        // so that the planner is unchanged on error.
        let backup = if end { Some(self.mode) } else { None };
        let mut clamped = false;
        if let Mode::Support { integ, .. } = &mut self.mode {
            let (sp, _, _) = support_of(phase)?;
            let correction = heading::rotate(-sp.heading(), zmp_correction);
            clamped = integ
                .step(&self.body, self.plan.model(), sp, correction)
                .map_err(|error| StepError::Support {
                    phase: index,
                    error,
                })?;
        }
        // Lift-off of a support phase with an orbit target: measure its deviation.
        let liftoff_dev = match (&self.mode, &phase.kind) {
            (Mode::Support { integ, .. }, PhaseKind::Support { phase: sp, .. }) if end => {
                sp.orbit().map(|o| {
                    let lo = rel4(integ.state(), sp.z().eval(sp.duration()).to_array());
                    deviation(&lo, &o.liftoff)
                })
            }
            _ => None,
        };
        if end && index + 1 < self.plan.len() {
            let entered = self.com_world(&self.mode, tip).and_then(|com| {
                let tau = tip as f64 * self.plan.dt();
                let landing = match &self.mode {
                    Mode::Flight { landing, .. } => *landing,
                    Mode::Support { .. } => [None; 2],
                };
                let feet =
                    [0, 1].map(|f| foot_state(&phase.feet[f], landing[f].as_ref(), &com, tau));
                let com = match self.plan.phase(index + 1).map(|p| &p.kind) {
                    Some(PhaseKind::Support {
                        foot,
                        foothold,
                        phase: sp,
                    }) => {
                        let td = Touchdown {
                            phase_index: index + 1,
                            foot: *foot,
                            foothold: *foothold,
                            periodic: sp.orbit().is_some(),
                            after_flight: matches!(self.mode, Mode::Flight { .. }),
                            com,
                        };
                        match touchdown(&td) {
                            Some(c) => {
                                check_finite(&c)?;
                                c
                            }
                            None => com,
                        }
                    }
                    _ => com,
                };
                self.enter(index + 1, &com, feet)
            });
            match entered {
                Ok((mode, dev)) => {
                    if let Some((p, v)) = dev {
                        self.orbit.strides += 1;
                        self.orbit.touchdown_position = self.orbit.touchdown_position.max(p);
                        self.orbit.touchdown_velocity = self.orbit.touchdown_velocity.max(v);
                    }
                    let tau = tip as f64 * self.plan.dt();
                    let l = self.yaw_lines;
                    self.yaw0 = [at(l[1], tau), at(l[2], tau)];
                    self.heading0 = at(l[0], tau);
                    self.mode = mode;
                    self.phase = index + 1;
                    self.tick_in_phase = 0;
                    self.update_yaw_lines();
                }
                Err(e) => {
                    if let Some(b) = backup {
                        self.mode = b;
                    }
                    return Err(e);
                }
            }
        } else {
            self.tick_in_phase = tip;
            self.finished = end;
        }
        if let Some((p, v)) = liftoff_dev {
            self.orbit.liftoffs += 1;
            self.orbit.liftoff_position = self.orbit.liftoff_position.max(p);
            self.orbit.liftoff_velocity = self.orbit.liftoff_velocity.max(v);
        }
        self.tick += 1;
        self.update_sample(clamped);
        self.delivered = true;
        Ok(&self.current)
    }

    /// Write samples not yet delivered into `out`, starting with the initial sample, with no
    /// ZMP correction, until `out` is full or the plan ends. Returns how many were written;
    /// on error, how many were written before it.
    pub fn fill(&mut self, out: &mut [Sample]) -> Result<usize, FillError> {
        let mut n = 0;
        if !self.delivered {
            if let Some(slot) = out.first_mut() {
                *slot = self.current;
                self.delivered = true;
                n = 1;
            }
        }
        while n < out.len() && !self.finished {
            match self.advance([0.0; 2]) {
                Ok(s) => {
                    out[n] = *s;
                    n += 1;
                }
                Err(error) => return Err(FillError { written: n, error }),
            }
        }
        Ok(n)
    }

    /// State observer for the support phase: move the planner's CoM state a fraction `gain`
    /// (0 to 1) of the way towards the measured CoM `com` (world position m, velocity m/s),
    /// so that the plan cannot wander away from the robot. No effect in flight. On error the
    /// planner is unchanged.
    pub fn blend_com(&mut self, com: &Cartesian, gain: f64) -> Result<(), StepError> {
        let index = self.phase;
        let Mode::Support {
            integ, foothold, ..
        } = &mut self.mode
        else {
            return Ok(());
        };
        let Some(PhaseKind::Support { phase: sp, .. }) = self.plan.phase(index).map(|p| &p.kind)
        else {
            return Err(StepError::BadPlan);
        };
        let st = tilt_from_world(com, foothold, sp.z().eval(integ.time()), sp.heading());
        integ
            .blend_state(&self.body, self.plan.model(), sp, &st, gain)
            .map_err(|error| StepError::Support {
                phase: index,
                error,
            })?;
        self.update_sample(false);
        Ok(())
    }

    /// Touchdown from a measured state: at the first tick of a support phase, restart the
    /// phase from the CoM state `com` (world position m, velocity m/s; the caller maps the
    /// robot's CoM relative to its real stance sole onto the planned foothold) instead of
    /// the end of the planned flight. A phase with an orbit target then takes its deadbeat
    /// correction (see [`OrbitTarget`](crate::support::OrbitTarget)) from the measured
    /// deviation, so the stride-to-stride stabilisation acts on the robot, not only on the
    /// plan; the deviation also enters [`Planner::orbit_stats`]. Returns `Ok(false)` and
    /// changes nothing elsewhere (later ticks, flight). On error the planner is unchanged.
    pub fn touchdown_from(&mut self, com: &Cartesian) -> Result<bool, StepError> {
        if self.tick_in_phase != 0 || !matches!(self.mode, Mode::Support { .. }) {
            return Ok(false);
        }
        check_finite(com)?;
        let feet = self.current_feet();
        let (mode, dev) = self.enter(self.phase, com, feet)?;
        if let Some((p, v)) = dev {
            self.orbit.touchdown_position = self.orbit.touchdown_position.max(p);
            self.orbit.touchdown_velocity = self.orbit.touchdown_velocity.max(v);
        }
        self.mode = mode;
        self.update_sample(false);
        Ok(true)
    }

    /// A foot met the ground before the planned end of the current flight: make the next
    /// [`advance`](Self::advance) end the flight and enter the support phase that follows,
    /// as if the flight's planned end were now. The ticks left of the flight are skipped:
    /// the support phase starts from the flight's planned end state (or the state the
    /// caller gives [`advance_with`](Self::advance_with)), and every later phase comes that
    /// much earlier; [`Sample::tick`] and [`Sample::t`] jump by the ticks skipped, so they
    /// keep indexing the plan's own time. Only `foot` ending the flight on its own
    /// foothold does it: the next phase must be a support phase on `foot`, and at most
    /// `max_ticks` ticks of the flight may be left (a contact earlier than that is no
    /// touchdown). Returns the ticks skipped, 0 when nothing changed (not in a flight,
    /// the next phase not `foot`'s support, too early, or the flight ends next tick
    /// anyway). O(1).
    pub fn end_flight_early(&mut self, foot: Foot, max_ticks: u64) -> u64 {
        if self.finished || !matches!(self.mode, Mode::Flight { .. }) {
            return 0;
        }
        let next_is_foot = matches!(
            self.plan.phase(self.phase + 1).map(|p| &p.kind),
            Some(PhaseKind::Support { foot: f, .. }) if *f == foot
        );
        let ticks = self.plan.phase_ticks(self.phase);
        // The next advance takes tick `tick_in_phase + 1`; it ends the phase at `ticks`.
        let left = ticks.saturating_sub(self.tick_in_phase + 1);
        if !next_is_foot || left == 0 || left > max_ticks {
            return 0;
        }
        self.tick_in_phase = ticks - 1;
        self.tick += left;
        left
    }

    /// Start the current flight again, on its first tick, from the measured lift-off
    /// state `com` (world: m, m/s; the acceleration is gravity's in flight anyway), with
    /// every later foothold moved by `shift` (world x-y, m; see [`Plan::translate_from`]):
    /// the CoM then flies the projectile the robot really flies, and the landing foot is
    /// placed by eq. (23) onto its moved foothold from it. With a shift from
    /// [`crate::support::OrbitTarget::placement`], a periodic gait steers by where its
    /// feet land. Returns `false` (nothing changed) when not on a flight's first tick;
    /// on error (a state not finite, no upward speed, a landing that cannot be planned)
    /// the planner is unchanged. O(N) in the plan's capacity, once per flight.
    pub fn restart_flight(&mut self, com: &Cartesian, shift: [f64; 2]) -> Result<bool, StepError> {
        if self.tick_in_phase != 0 || !matches!(self.mode, Mode::Flight { .. }) {
            return Ok(false);
        }
        check_finite(com)?;
        if !shift[0].is_finite() {
            return Err(StepError::NonFinite { field: "shift.x" });
        }
        if !shift[1].is_finite() {
            return Err(StepError::NonFinite { field: "shift.y" });
        }
        let index = self.phase;
        let mut phase = *self.plan.phase(index).ok_or(StepError::BadPlan)?;
        for motion in &mut phase.feet {
            if let FootMotion::Landing { target, .. } = motion {
                target[0] += shift[0];
                target[1] += shift[1];
            }
        }
        let feet = self.current_feet();
        let (mode, _) = self.enter_phase(index, &phase, com, feet)?;
        self.plan.translate_from(index, shift);
        self.mode = mode;
        self.update_sample(false);
        Ok(true)
    }

    /// Re-plan the current support phase's height on its first tick from `start` (the
    /// CoM's height above the foothold, m, its rate, m/s, and acceleration, m/s²: a
    /// measured touchdown): the phase's first height segment runs from there to its
    /// planned end, the rest of the phase as planned, and the ZMP equations resolve the
    /// phase with that height from this tick on. The horizontal CoM state is kept.
    /// Returns `false` (nothing changed) when not on a support phase's first tick; on
    /// error (a value not finite, a height the phase cannot take: not above the foothold,
    /// or asking the ground to pull) the planner is unchanged. O(1).
    pub fn reshoot_touchdown(&mut self, start: Boundary) -> Result<bool, StepError> {
        if self.tick_in_phase != 0 || !matches!(self.mode, Mode::Support { .. }) {
            return Ok(false);
        }
        let index = self.phase;
        let mut phase = *self.plan.phase(index).ok_or(StepError::BadPlan)?;
        let PhaseKind::Support {
            foothold,
            phase: sp,
            ..
        } = &mut phase.kind
        else {
            return Ok(false);
        };
        *sp = sp
            .with_z_start(start, self.body.gravity())
            .map_err(|error| match error {
                SupportError::NonFinite { field } => StepError::NonFinite { field },
                error => StepError::Support {
                    phase: index,
                    error,
                },
            })?;
        let mut com = self.current.com;
        com.p[2] = foothold[2] + start.p;
        com.v[2] = start.v;
        let feet = self.current_feet();
        let (mode, _) = self.enter_phase(index, &phase, &com, feet)?;
        *self.plan.phase_mut(index).ok_or(StepError::BadPlan)? = phase;
        self.mode = mode;
        self.update_sample(false);
        Ok(true)
    }

    /// Deviations from the designed orbit of a periodic gait, measured so far.
    pub fn orbit_stats(&self) -> &OrbitStats {
        &self.orbit
    }

    /// The angular velocity model in use.
    pub fn model(&self) -> AngularVelocityModel {
        self.plan.model()
    }
}

/// A touchdown that [`Planner::advance_with`] is about to make: the support phase entered
/// and the planned CoM state it would start from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touchdown {
    /// Index of the support phase entered.
    pub phase_index: usize,
    /// Its stance foot.
    pub foot: Foot,
    /// Its foothold (the stance sole's centre), world, m.
    pub foothold: [f64; 3],
    /// Whether it has an orbit target (a periodic gait's support).
    pub periodic: bool,
    /// Whether it follows a flight (a touchdown proper), not a stand or another support.
    pub after_flight: bool,
    /// The planned CoM state at touchdown (the end of the flight), world (m, m/s, m/s²).
    pub com: Cartesian,
}

/// A measured CoM state must be finite (the field named: `com.p.x`, ...).
fn check_finite(com: &Cartesian) -> Result<(), StepError> {
    for (v, field) in [
        (com.p[0], "com.p.x"),
        (com.p[1], "com.p.y"),
        (com.p[2], "com.p.z"),
        (com.v[0], "com.v.x"),
        (com.v[1], "com.v.y"),
        (com.v[2], "com.v.z"),
    ] {
        if !v.is_finite() {
            return Err(StepError::NonFinite { field });
        }
    }
    Ok(())
}

fn offset(rel: &Cartesian, o: &[f64; 3]) -> Cartesian {
    Cartesian {
        p: [rel.p[0] + o[0], rel.p[1] + o[1], rel.p[2] + o[2]],
        v: rel.v,
        a: rel.a,
    }
}
