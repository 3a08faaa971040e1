//! Plans: fixed-capacity sequences of support and flight phases, with both feet's motion.
//!
//! A [`Plan`] is built once (by hand or by a [`gait`](crate::gait) builder) and validated
//! as it grows: each phase lasts a whole number of control ticks, and the CoM height and
//! vertical velocity are continuous across every boundary (horizontal position and
//! velocity are continuous by construction: each phase starts from the state the previous
//! one ended in).
//!
//! # Caps
//! Every plan stays within [`MIN_DT`] ≤ `dt` ≤ [`MAX_DT`], lasts at most [`MAX_DURATION`]
//! and yields at most [`MAX_SAMPLES`] samples, checked as it grows ([`PlanError`]). A plan
//! that passes therefore has a tick count that fits any `usize` (32-bit targets included)
//! and a sample buffer of bounded size; the gait builders ([`gait`](crate::gait)) check the
//! same caps from their parameters before planning anything.

use crate::angular::AngularVelocityModel;
use crate::flight::FootZ;
use crate::quintic::Quintic;
use crate::support::{SupportPhase, SupportState};
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// A foot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Foot {
    /// Left foot (index 0 in foot arrays).
    Left,
    /// Right foot (index 1 in foot arrays).
    Right,
}

impl Foot {
    /// Index in `[left, right]` arrays.
    pub const fn index(self) -> usize {
        match self {
            Foot::Left => 0,
            Foot::Right => 1,
        }
    }
    /// The other foot.
    pub const fn other(self) -> Foot {
        match self {
            Foot::Left => Foot::Right,
            Foot::Right => Foot::Left,
        }
    }
}

/// How a foot moves during a phase (world frame, m; local phase time, s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FootMotion {
    /// On the ground at this sole-centre position.
    Planted([f64; 3]),
    /// Swinging along quintics in x, y, z over the phase.
    Swing {
        /// x(t), m.
        x: Quintic,
        /// y(t), m.
        y: Quintic,
        /// z(t), m.
        z: Quintic,
    },
    /// Flight phases only: landing on `target` at the end of the flight, placed by eq. (23)
    /// with ψ planned at lift-off from the actual CoM state; height by `z`.
    Landing {
        /// Touchdown sole-centre position, m.
        target: [f64; 3],
        /// Height schedule over the flight, m.
        z: FootZ,
    },
    /// Held at this offset from the CoM (world axes), m: the free leg of one-legged jumps.
    Tucked([f64; 3]),
}

/// What a phase is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseKind {
    /// Single support on `foot`, whose sole centre is at `foothold` (world, m); the support
    /// frame is the world frame translated to the foothold.
    Support {
        /// The stance foot.
        foot: Foot,
        /// Sole-centre position, world, m.
        foothold: [f64; 3],
        /// The support phase itself (z(t) relative to the foothold, ZMP reference).
        phase: SupportPhase,
    },
    /// Flight lasting `duration` seconds.
    Flight {
        /// Duration, s.
        duration: f64,
    },
    /// Double support: both feet planted ([`FootMotion::Planted`]); the support frame is the
    /// world frame translated to `origin`, a point on the ground between the soles. The
    /// CoM moves as in single support (the ZMP equations hold about any point of the
    /// ground), its ZMP reference and polygon relative to `origin` (the polygon within both
    /// soles' hull: [`SupportPolygon::double_support`](crate::zmp_reference::SupportPolygon::double_support)).
    Stand {
        /// The support frame's origin, world, m (its height the ground's).
        origin: [f64; 3],
        /// The phase itself (z(t) relative to `origin`, ZMP reference).
        phase: SupportPhase,
    },
}

impl PhaseKind {
    /// A support or stand phase's own data and its support frame's origin (the foothold or
    /// the stand's origin, world, m); `None` for a flight.
    pub fn support(&self) -> Option<(&SupportPhase, [f64; 3])> {
        match self {
            PhaseKind::Support {
                foothold, phase, ..
            } => Some((phase, *foothold)),
            PhaseKind::Stand { origin, phase } => Some((phase, *origin)),
            PhaseKind::Flight { .. } => None,
        }
    }
}

/// One phase: its kind and both feet's motion (`[left, right]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// Support or flight.
    pub kind: PhaseKind,
    /// Foot motion, `[left, right]`.
    pub feet: [FootMotion; 2],
}

impl Phase {
    /// This phase moved by `d` (world x-y, m) as a whole: its foothold or stand origin,
    /// planted feet, landing targets and swings (a foot held off the CoM,
    /// [`FootMotion::Tucked`], moves with the CoM anyway). For a phase designed after the
    /// plan it joins was translated ([`Plan::translate_from`]): a rolling plan's phases
    /// designed in the frame from before its footholds moved. Heights and durations are
    /// unchanged. O(1).
    pub fn translated(mut self, d: [f64; 2]) -> Phase {
        if let PhaseKind::Support { foothold, .. }
        | PhaseKind::Stand {
            origin: foothold, ..
        } = &mut self.kind
        {
            foothold[0] += d[0];
            foothold[1] += d[1];
        }
        for motion in &mut self.feet {
            match motion {
                FootMotion::Planted(p) | FootMotion::Landing { target: p, .. } => {
                    p[0] += d[0];
                    p[1] += d[1];
                }
                FootMotion::Swing { x, y, .. } => {
                    *x = x.shifted(d[0]);
                    *y = y.shifted(d[1]);
                }
                FootMotion::Tucked(_) => {}
            }
        }
        self
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        match &self.kind {
            PhaseKind::Support { phase, .. } | PhaseKind::Stand { phase, .. } => phase.duration(),
            PhaseKind::Flight { duration } => *duration,
        }
    }
    /// Support, flight or stand.
    pub fn label(&self) -> PhaseLabel {
        match self.kind {
            PhaseKind::Support { .. } => PhaseLabel::Support,
            PhaseKind::Flight { .. } => PhaseLabel::Flight,
            PhaseKind::Stand { .. } => PhaseLabel::Stand,
        }
    }
}

/// Kind of phase, without its data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PhaseLabel {
    /// Single support.
    Support,
    /// Flight.
    Flight,
    /// Double support.
    Stand,
}

/// Shortest control tick a plan accepts, s (100 kHz). Finer ticks only multiply the
/// samples: at 1e-5 s a plan of [`MAX_DURATION`] would already need 6·10⁷ of them, more
/// than [`MAX_SAMPLES`].
pub const MIN_DT: f64 = 1e-5;

/// Longest control tick a plan accepts, s (10 Hz). A coarser tick resolves a support phase
/// of a few tenths of a second in a handful of integration steps: it is no control period.
pub const MAX_DT: f64 = 0.1;

/// Longest plan, s (10 minutes): the sum of its phases' durations. Also the longest single
/// phase and the longest simulation (a simulation runs its plan to the end).
pub const MAX_DURATION: f64 = 600.0;

/// Most samples a plan yields (its ticks + 1, the initial sample included): 10⁷, 600 s at
/// about 16 kHz. Collected into arrays (the Python module's ~37 columns of `f64`) that is
/// about 3 GB; as [`Sample`](crate::Sample)s, `10⁷ × size_of::<Sample>()` bytes.
pub const MAX_SAMPLES: u64 = 10_000_000;

/// [`MIN_DT`] to [`MAX_DT`] in words, for error messages that hold a static string.
pub const DT_RANGE: &str = "1e-5 to 0.1 s";

/// `(0, MAX_DURATION]` in words, for error messages that hold a static string.
pub const DURATION_RANGE: &str = "> 0 s and <= 600 s";

/// Why a plan could not be created or a phase not appended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// `dt` must be finite and > 0 s (and within [`MIN_DT`] to [`MAX_DT`], see
    /// [`PlanError::StepOutOfRange`]).
    StepNotPositive {
        /// The value given, s.
        dt: f64,
    },
    /// `dt` is positive but outside [`MIN_DT`] to [`MAX_DT`].
    StepOutOfRange {
        /// The value given, s.
        dt: f64,
    },
    /// With phase `index` the plan would last `duration` seconds (not finite, or more than
    /// [`MAX_DURATION`]); the plan is unchanged.
    TooLong {
        /// Index of the rejected phase.
        index: usize,
        /// The plan's duration with it (or that phase's own, when not finite), s.
        duration: f64,
    },
    /// With phase `index` the plan would yield `samples` samples at its `dt`, more than
    /// [`MAX_SAMPLES`]; the plan is unchanged.
    TooManySamples {
        /// Index of the rejected phase.
        index: usize,
        /// Samples the plan would yield with it (ticks + 1).
        samples: u64,
        /// The tick, s.
        dt: f64,
    },
    /// The initial state is not finite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// The plan holds its capacity `N` of phases; the rejected phase is handed back.
    Full {
        /// The phase not appended.
        rejected: Phase,
    },
    /// Every phase must last a whole number of ticks `k·dt`, k ≥ 1 (within 1e-9 s).
    DurationNotMultipleOfDt {
        /// Phase index.
        index: usize,
        /// Its duration, s.
        duration: f64,
        /// The tick, s.
        dt: f64,
    },
    /// The first phase must be a support or stand phase (a plan starts on the ground).
    FirstPhaseNotSupport,
    /// A stand phase must have both feet planted ([`FootMotion::Planted`]) at the height of
    /// its origin (within 1e-9 m).
    StandFeetNotPlanted {
        /// Phase index.
        index: usize,
    },
    /// Two flights in a row: merge them into one.
    ConsecutiveFlights {
        /// Index of the second flight.
        index: usize,
    },
    /// A flight must follow a support phase whose z(t) ends rising (ż > 0 m/s).
    NoUpwardSpeed {
        /// Index of the flight.
        index: usize,
        /// Vertical speed at the end of the previous support, m/s.
        vz: f64,
    },
    /// The CoM height or vertical speed jumps at the start of phase `index` (world,
    /// tolerance 1e-9 m and m/s).
    Discontinuous {
        /// Phase index.
        index: usize,
        /// `"height"` or `"vertical velocity"`.
        quantity: &'static str,
        /// End value of the previous phase.
        previous_end: f64,
        /// Start value of this phase.
        start: f64,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::StepNotPositive { dt } | PlanError::StepOutOfRange { dt } => {
                write!(f, "dt = {dt} s: allowed {MIN_DT} to {MAX_DT} s")
            }
            PlanError::TooLong { index, duration } => write!(
                f,
                "phase {index}: the plan would last {duration} s: at most {MAX_DURATION} s"
            ),
            PlanError::TooManySamples { index, samples, dt } => write!(
                f,
                "phase {index}: the plan would yield {samples} samples at dt = {dt} s: at most {MAX_SAMPLES} (a larger dt or a shorter plan)"
            ),
            PlanError::NonFinite { field } => write!(f, "initial state {field} must be finite"),
            PlanError::Full { .. } => write!(f, "plan is full: no room for another phase"),
            PlanError::DurationNotMultipleOfDt {
                index,
                duration,
                dt,
            } => write!(
                f,
                "phase {index}: duration {duration} s must be a whole number (>= 1) of ticks dt = {dt} s"
            ),
            PlanError::FirstPhaseNotSupport => {
                write!(
                    f,
                    "the first phase of a plan must be a support or stand phase"
                )
            }
            PlanError::StandFeetNotPlanted { index } => write!(
                f,
                "phase {index}: a stand needs both feet planted at its origin's height"
            ),
            PlanError::ConsecutiveFlights { index } => {
                write!(
                    f,
                    "phase {index}: a flight cannot follow a flight (merge them)"
                )
            }
            PlanError::NoUpwardSpeed { index, vz } => write!(
                f,
                "phase {index}: flight after a support ending with vertical speed {vz} m/s; needs > 0 m/s"
            ),
            PlanError::Discontinuous {
                index,
                quantity,
                previous_end,
                start,
            } => write!(
                f,
                "phase {index}: CoM {quantity} starts at {start} but the previous phase ends at {previous_end} (tolerance 1e-9)"
            ),
        }
    }
}
impl core::error::Error for PlanError {}

/// Tolerance of the plan's continuity checks (m, m/s).
pub const PLAN_TOL: f64 = 1e-9;

/// A validated sequence of phases, ticked every `dt` seconds, starting from `initial` (tilt
/// state relative to the first foothold) with azimuth hint `phi0` (rad, used while the CoM
/// is exactly above the foot).
///
/// Phases have global indices `0, 1, 2, …` in the order they were pushed. The plan holds at
/// most `N` of them at once: a plan built before its first tick holds all of its phases;
/// a rolling plan (the [`sequencer`](crate::sequencer)'s) appends phases while it runs and
/// retires those already run ([`retire_before`](Self::retire_before)), so it can run for
/// ever in fixed memory. The caps ([`MAX_DURATION`], [`MAX_SAMPLES`]) apply to the phases
/// held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan<const N: usize> {
    /// Phase `i` (global index) in slot `i % N`, for `first <= i < len`.
    phases: [Option<Phase>; N],
    ticks: [u64; N],
    /// World CoM height (m) and vertical speed (m/s) at the end of each held phase.
    ends: [(f64, f64); N],
    /// Ticks of every phase pushed so far, retired ones included.
    total: u64,
    /// Ticks of the retired phases (global indices below `first`).
    retired: u64,
    /// Global index of the oldest phase held.
    first: usize,
    /// Phases pushed so far (the next phase's global index).
    len: usize,
    dt: f64,
    model: AngularVelocityModel,
    initial: SupportState,
    phi0: f64,
    gravity: f64,
}

impl<const N: usize> Plan<N> {
    /// An empty plan. `gravity` (m/s²) must match the body the plan is run with.
    pub fn new(
        dt: f64,
        model: AngularVelocityModel,
        initial: SupportState,
        phi0: f64,
        gravity: f64,
    ) -> Result<Self, PlanError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlanError::StepNotPositive { dt });
        }
        if !(MIN_DT..=MAX_DT).contains(&dt) {
            return Err(PlanError::StepOutOfRange { dt });
        }
        for (v, n) in [
            (initial.s[0], "s.x"),
            (initial.s[1], "s.y"),
            (initial.sd[0], "s_dot.x"),
            (initial.sd[1], "s_dot.y"),
            (phi0, "phi0"),
            (gravity, "gravity"),
        ] {
            if !v.is_finite() {
                return Err(PlanError::NonFinite { field: n });
            }
        }
        Ok(Plan {
            phases: [None; N],
            ticks: [0; N],
            ends: [(0.0, 0.0); N],
            total: 0,
            retired: 0,
            first: 0,
            len: 0,
            dt,
            model,
            initial,
            phi0,
            gravity,
        })
    }

    /// Append a phase after checking it (see [`PlanError`]): it gets global index
    /// [`len`](Self::len). On error the plan is unchanged.
    pub fn push(&mut self, phase: Phase) -> Result<(), PlanError> {
        let index = self.len;
        if index - self.first >= N {
            return Err(PlanError::Full { rejected: phase });
        }
        let d = phase.duration();
        // Also rejects NaN and infinities; after it `d / dt` <= 600 / 1e-5 = 6e7, so the
        // cast below is exact.
        if !(d <= MAX_DURATION) {
            return Err(PlanError::TooLong { index, duration: d });
        }
        let k = (d / self.dt).round();
        if !(k >= 1.0 && (k * self.dt - d).abs() <= 1e-9) {
            return Err(PlanError::DurationNotMultipleOfDt {
                index,
                duration: d,
                dt: self.dt,
            });
        }
        let ticks = k as u64;
        let total = self.checked_total(index, ticks)?;
        if let PhaseKind::Stand { origin, .. } = &phase.kind {
            let planted = phase.feet.iter().all(
                |m| matches!(m, FootMotion::Planted(p) if (p[2] - origin[2]).abs() <= PLAN_TOL),
            );
            if !planted {
                return Err(PlanError::StandFeetNotPlanted { index });
            }
        }
        let prev = index
            .checked_sub(1)
            .and_then(|i| self.phase(i).map(|p| (*p, self.ends[i % N])));
        let start = match (&prev, &phase.kind) {
            (None, PhaseKind::Flight { .. }) => return Err(PlanError::FirstPhaseNotSupport),
            (None, PhaseKind::Support { .. } | PhaseKind::Stand { .. }) => (0.0, 0.0),
            (Some((prev, (h, vz))), kind) => {
                let (h, vz) = (*h, *vz);
                match kind {
                    PhaseKind::Flight { .. } => {
                        if matches!(prev.kind, PhaseKind::Flight { .. }) {
                            return Err(PlanError::ConsecutiveFlights { index });
                        }
                        if !(vz > 0.0) {
                            return Err(PlanError::NoUpwardSpeed { index, vz });
                        }
                    }
                    PhaseKind::Support {
                        foothold,
                        phase: sp,
                        ..
                    }
                    | PhaseKind::Stand {
                        origin: foothold,
                        phase: sp,
                    } => {
                        let b = sp.z().eval(0.0);
                        for (quantity, a, s) in [
                            ("height", h, foothold[2] + b.p),
                            ("vertical velocity", vz, b.v),
                        ] {
                            if (a - s).abs() > PLAN_TOL {
                                return Err(PlanError::Discontinuous {
                                    index,
                                    quantity,
                                    previous_end: a,
                                    start: s,
                                });
                            }
                        }
                    }
                }
                (h, vz)
            }
        };
        let end = self.end_height(&phase, start);
        self.phases[index % N] = Some(phase);
        self.ticks[index % N] = ticks;
        self.ends[index % N] = end;
        self.total = total;
        self.len += 1;
        Ok(())
    }

    /// The plan's total ticks with `ticks` more for phase `index`, the held phases within
    /// the caps.
    fn checked_total(&self, index: usize, ticks: u64) -> Result<u64, PlanError> {
        let too_many = |samples| PlanError::TooManySamples {
            index,
            samples,
            dt: self.dt,
        };
        let total = self.total.checked_add(ticks).ok_or(too_many(u64::MAX))?;
        let held = total - self.retired;
        let samples = held.checked_add(1).ok_or(too_many(u64::MAX))?;
        let duration = held as f64 * self.dt;
        if !(duration <= MAX_DURATION + PLAN_TOL) {
            return Err(PlanError::TooLong { index, duration });
        }
        // Both: the cap, and a count every target's `usize` holds.
        if samples > MAX_SAMPLES || usize::try_from(samples).is_err() {
            return Err(too_many(samples));
        }
        Ok(total)
    }

    /// World CoM height (m) and vertical speed (m/s) at the end of phase `p`, which starts
    /// at `start` (height, vertical speed: the previous phase's end).
    fn end_height(&self, p: &Phase, start: (f64, f64)) -> (f64, f64) {
        match &p.kind {
            PhaseKind::Support {
                foothold, phase, ..
            }
            | PhaseKind::Stand {
                origin: foothold,
                phase,
            } => {
                let b = phase.z().eval(phase.duration());
                (foothold[2] + b.p, b.v)
            }
            PhaseKind::Flight { duration } => {
                // A flight always follows a support (checked in `push`).
                let (h0, v0) = start;
                (
                    h0 + v0 * duration - 0.5 * self.gravity * duration * duration,
                    v0 - self.gravity * duration,
                )
            }
        }
    }

    /// Forget the phases before global index `index` (at most up to the newest phase, which
    /// is always kept), making room for as many new ones. Their indices stay used: phase
    /// `i` keeps its index. O(N).
    pub fn retire_before(&mut self, index: usize) {
        let stop = index.min(self.len.saturating_sub(1));
        while self.first < stop {
            let slot = self.first % N;
            self.retired += self.ticks[slot];
            self.phases[slot] = None;
            self.ticks[slot] = 0;
            self.first += 1;
        }
    }

    /// Take back the newest phase (to push another in its place); `None` when no phase is
    /// held. O(1).
    pub fn pop(&mut self) -> Option<Phase> {
        if self.len == self.first {
            return None;
        }
        let slot = (self.len - 1) % N;
        let phase = self.phases[slot].take()?;
        self.total -= self.ticks[slot];
        self.ticks[slot] = 0;
        self.len -= 1;
        Some(phase)
    }

    /// Global index of the oldest phase held (0 unless phases were retired).
    pub fn first(&self) -> usize {
        self.first
    }

    /// Number of phases pushed so far, retired ones included: the global indices are
    /// `0..len()`, those from [`first`](Self::first) on held.
    pub fn len(&self) -> usize {
        self.len
    }
    /// `true` when there are no phases.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Phase `i` (global index); `None` when retired or not pushed yet.
    pub fn phase(&self, i: usize) -> Option<&Phase> {
        if i >= self.first && i < self.len {
            self.phases[i % N].as_ref()
        } else {
            None
        }
    }

    /// Move where the feet go from flight phase `flight` on by `d` (world x-y, m), for a
    /// foothold chosen in the air ([`crate::planner::Planner::restart_flight`]). Each foot
    /// keeps the motion it is in until it lands: phase `flight`'s landing targets move;
    /// after it every foothold and planted foot moves, and a swing motion moves once its
    /// foot has landed or stood on a moved position (a swing that began from where the
    /// foot was before stays as it was, so no reference jumps). A foot held off the CoM
    /// ([`FootMotion::Tucked`]) moves with the CoM anyway, and so does a swing that starts
    /// from there (a free foot set down after one-legged jumps). Heights and durations are
    /// unchanged, so the plan stays valid. O(N).
    pub fn translate_from(&mut self, flight: usize, d: [f64; 2]) {
        let mut anchored = [false; 2];
        for k in flight.max(self.first)..self.len {
            let Some(phase) = self.phases[k % N].as_mut() else {
                continue;
            };
            if let PhaseKind::Support { foothold, .. }
            | PhaseKind::Stand {
                origin: foothold, ..
            } = &mut phase.kind
            {
                if k > flight {
                    foothold[0] += d[0];
                    foothold[1] += d[1];
                }
            }
            for (f, motion) in phase.feet.iter_mut().enumerate() {
                match motion {
                    FootMotion::Planted(p) if k > flight => {
                        p[0] += d[0];
                        p[1] += d[1];
                        anchored[f] = true;
                    }
                    FootMotion::Landing { target, .. } => {
                        target[0] += d[0];
                        target[1] += d[1];
                        anchored[f] = true;
                    }
                    FootMotion::Swing { x, y, .. } if anchored[f] => {
                        *x = x.shifted(d[0]);
                        *y = y.shifted(d[1]);
                    }
                    // Held off the CoM, it moves with it: a swing from there (setting a
                    // free foot down after one-legged jumps) starts where it now is.
                    FootMotion::Tucked(_) => anchored[f] = true,
                    _ => {}
                }
            }
        }
    }
    /// Phase `i`, to change in place (the planner's re-planning keeps durations).
    pub(crate) fn phase_mut(&mut self, i: usize) -> Option<&mut Phase> {
        if i >= self.first && i < self.len {
            self.phases[i % N].as_mut()
        } else {
            None
        }
    }
    /// Ticks of phase `i` (global index; 0 when retired or not pushed).
    pub fn phase_ticks(&self, i: usize) -> u64 {
        if i >= self.first && i < self.len {
            self.ticks[i % N]
        } else {
            0
        }
    }
    /// Total ticks of the plan's phases pushed so far, retired ones included (samples =
    /// ticks + 1, the initial one included); at most [`MAX_SAMPLES`]` - 1` for a plan that
    /// retired nothing.
    pub fn total_ticks(&self) -> u64 {
        self.total
    }
    /// Samples the plan yields, the initial one included: `total_ticks() + 1`, at most
    /// [`MAX_SAMPLES`] (checked to fit `usize` as each phase was appended) for a plan that
    /// retired nothing; saturating at `usize::MAX` for a rolling one.
    pub fn sample_count(&self) -> usize {
        // Without retirement `push` checked that `total + 1` fits `usize`.
        usize::try_from(self.total)
            .ok()
            .and_then(|t| t.checked_add(1))
            .unwrap_or(usize::MAX)
    }
    /// Duration of the plan, s (`total_ticks() · dt`), at most [`MAX_DURATION`] for a plan
    /// that retired nothing.
    pub fn duration(&self) -> f64 {
        self.total as f64 * self.dt
    }
    /// Tick, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Angular velocity model.
    pub fn model(&self) -> AngularVelocityModel {
        self.model
    }
    /// Initial tilt state relative to the first foothold.
    pub fn initial(&self) -> SupportState {
        self.initial
    }
    /// Initial azimuth hint, rad.
    pub fn phi0(&self) -> f64 {
        self.phi0
    }
    /// Gravity the plan was validated with, m/s².
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
}

#[cfg(test)]
mod tests;
