//! Support-phase resolution: given z(t) and a ZMP reference, the zenith and azimuth
//! accelerations from the 2×2 linear system of eq. (11), integrated with fixed-step RK4.
//!
//! The unknown accelerations enter (11) linearly. EZR writes the system in the pole-free
//! tilt chart `s = (x/z, y/z) = tanθ (cosφ, sinφ)` (see [`spherical`](crate::spherical)):
//! with `G = z̈ + g`, `ẍ = z̈ s_x + 2 ż ṡ_x + z s̈_x` and `ω̇ = W s̈ + ω̇₀`
//! ([`angular`](crate::angular)),
//!
//! ```text
//! | m z² + (I W)_y1      (I W)_y2     | |s̈_x|   | m (x − X) G − m z (z̈ s_x + 2 ż ṡ_x) − h_y |
//! | −(I W)_x1        m z² − (I W)_x2  | |s̈_y| = | m (y − Y) G − m z (z̈ s_y + 2 ż ṡ_y) + h_x |
//! ```
//!
//! with `h = I ω̇₀ + ω × (I ω)`. This is the same ODE as the paper's (θ̈, φ̈) system wherever
//! that chart is regular, but it stays regular for symmetric bodies (no division by
//! `J_m`) and at θ = 0 (vertical jumps). θ̈ and φ̈ are recovered from `s̈`. The paper's own
//! closed form (14)-(19), corrected, is in [`closed_form`](crate::closed_form).

use crate::angular::{AngularVelocityModel, angular_terms};
use crate::body::RigidBody;
use crate::quintic::Boundary;
use crate::schedule::Schedule;
use crate::zmp_reference::{SupportPolygon, ZmpReference};
use core::fmt;
#[allow(unused_imports)]
use nalgebra::{ComplexField, RealField};

/// Largest zenith angle the planner accepts: 60° (π/3 rad). `tan θ ≤ √3`. Practical gaits
/// stay below 20°; beyond 60° the leg geometry and the chart's `sec θ` make no sense.
pub const MAX_ZENITH: f64 = core::f64::consts::FRAC_PI_3;
const MAX_TAN2: f64 = 3.0;

/// Capacity of a support phase's z(t) schedule (quintic segments).
pub const Z_SEGMENTS: usize = 4;
/// Capacity of a support phase's ZMP reference (knots).
pub const ZMP_KNOTS: usize = 8;

/// CoM-height schedule of a support phase (m, local time s).
pub type ZSchedule = Schedule<Z_SEGMENTS>;
/// ZMP reference of a support phase (support frame, m; local time s).
pub type ZmpKnots = ZmpReference<ZMP_KNOTS>;

/// Tolerance on `z̈ + g` below zero (m/s²): the boundaries of a support phase may reach
/// exactly zero vertical force (lift-off, touchdown), rounding may go a hair below.
pub const PULL_TOL: f64 = 1e-9;

/// Why a support phase was refused or its resolution stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SupportError {
    /// An input is NaN or infinite; `field` names it.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// `duration` must be finite and > 0 s.
    DurationNotPositive {
        /// The value given, s.
        duration: f64,
    },
    /// The z(t) schedule must cover the phase exactly (within 1e-9 s).
    ScheduleDurationMismatch {
        /// Schedule duration, s.
        schedule: f64,
        /// Phase duration, s.
        phase: f64,
    },
    /// The CoM height z must stay > 0 m.
    HeightNotPositive {
        /// Smallest height found, m.
        z: f64,
    },
    /// `z̈ + g` must stay ≥ 0 m/s² during support: a negative value asks the ground to pull.
    PullingForce {
        /// Smallest `z̈ + g` found, m/s².
        zdd_plus_g: f64,
    },
    /// A ZMP knot lies outside the support polygon (support frame, m).
    ZmpOutsidePolygon {
        /// Knot index.
        knot: usize,
        /// The knot's ZMP, m.
        zmp: [f64; 2],
    },
    /// The zenith angle left the allowed range `0 ≤ θ ≤` [`MAX_ZENITH`].
    ZenithLimit {
        /// Local time in the phase, s.
        t: f64,
        /// The zenith angle reached, rad.
        theta: f64,
    },
    /// The 2×2 system is singular (|det| below 1e-12 of its scale) at this state.
    Singular {
        /// Local time in the phase, s.
        t: f64,
    },
    /// The integration produced a non-finite value (the model diverged) at local time `t`.
    Diverged {
        /// Local time in the phase, s.
        t: f64,
    },
    /// A blending gain must lie in [0, 1].
    GainOutOfRange {
        /// The value given.
        gain: f64,
    },
    /// `dt` must be finite and > 0 s.
    StepNotPositive {
        /// The value given, s.
        dt: f64,
    },
}

impl fmt::Display for SupportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SupportError::NonFinite { field } => write!(f, "{field} must be finite"),
            SupportError::DurationNotPositive { duration } => {
                write!(
                    f,
                    "support duration = {duration} s: must be finite and > 0 s"
                )
            }
            SupportError::ScheduleDurationMismatch { schedule, phase } => write!(
                f,
                "z schedule lasts {schedule} s but the support phase lasts {phase} s: they must match within 1e-9 s"
            ),
            SupportError::HeightNotPositive { z } => {
                write!(f, "CoM height z reaches {z} m: must stay > 0 m")
            }
            SupportError::PullingForce { zdd_plus_g } => write!(
                f,
                "z'' + g reaches {zdd_plus_g} m/s^2 during support: must stay >= 0 (the ground cannot pull)"
            ),
            SupportError::ZmpOutsidePolygon { knot, zmp } => {
                write!(
                    f,
                    "zmp knot {knot} at ({}, {}) m is outside the support polygon",
                    zmp[0], zmp[1]
                )
            }
            SupportError::ZenithLimit { t, theta } => write!(
                f,
                "zenith angle theta = {theta} rad at t = {t} s: must stay within [0, {MAX_ZENITH}] rad"
            ),
            SupportError::Singular { t } => write!(f, "support equations singular at t = {t} s"),
            SupportError::Diverged { t } => {
                write!(f, "support integration diverged (non-finite) at t = {t} s")
            }
            SupportError::GainOutOfRange { gain } => write!(f, "gain = {gain}: allowed [0, 1]"),
            SupportError::StepNotPositive { dt } => {
                write!(f, "dt = {dt} s: must be finite and > 0 s")
            }
        }
    }
}
impl core::error::Error for SupportError {}

/// Support-phase state in the tilt chart: `s = (x/z, y/z)` and `ṡ` (1/s), CoM relative to
/// the support point in the support frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SupportState {
    /// s = (x/z, y/z).
    pub s: [f64; 2],
    /// ṡ, 1/s.
    pub sd: [f64; 2],
}

/// One validated support phase: duration (s), CoM height schedule z(t) (m), ZMP reference
/// (support frame, m) and support polygon, all on local time from 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportPhase {
    duration: f64,
    z: ZSchedule,
    zmp: ZmpKnots,
    polygon: SupportPolygon,
    orbit: Option<OrbitTarget>,
    heading: f64,
    yaw_rate: f64,
}

/// A periodic gait's target for one support phase, with the stride-level correction that
/// keeps the gait on it (support frame, m and m/s; states are `[x, y, ẋ, ẏ]` of the CoM
/// relative to the support point).
///
/// At touchdown the planner measures the deviation `δ` of the actual state from
/// `touchdown` and offsets the phase's ZMP reference by the ramp `−gain · δ`, whose four
/// entries are the offsets `[X₀, Y₀, X₁, Y₁]` at the start and end of the phase (m), linear
/// in between. `gain = J⁻¹ Φ` is the deadbeat gain of the linearised stride map: `J` is the
/// lift-off state's sensitivity to the ZMP ramp, `Φ` its sensitivity to the touchdown state.
/// To first order the lift-off state then matches `liftoff` whatever the touchdown error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitTarget {
    /// Designed touchdown state `[x, y, ẋ, ẏ]`, m and m/s.
    pub touchdown: [f64; 4],
    /// Designed lift-off state `[x, y, ẋ, ẏ]`, m and m/s.
    pub liftoff: [f64; 4],
    /// Deadbeat gain, ZMP offsets (m) per unit of touchdown deviation (m, m/s).
    pub gain: [[f64; 4]; 4],
}

impl OrbitTarget {
    /// Where a touchdown at horizontal CoM velocity `v` (m/s, support frame axes) should
    /// put the CoM relative to the foothold (m): the position `p` whose deviation from the
    /// design, with the velocity's, asks the smallest deadbeat ZMP ramp, `|gain · δ|` least
    /// in the sense of least squares over the ramp's four offsets. At the designed velocity
    /// it is the designed position. Choosing the foothold in the air so that the CoM lands
    /// there turns a velocity error into a foothold shift instead of a ZMP ramp (Raibert's
    /// foot placement, made deadbeat on this orbit's own linearisation). A gain whose
    /// position columns are degenerate (no ramp depends on the position) gives the design.
    pub fn placement(&self, v: [f64; 2]) -> [f64; 2] {
        let g = &self.gain;
        let dv = [v[0] - self.touchdown[2], v[1] - self.touchdown[3]];
        // Normal equations A δp = −b of min |G_p δp + G_v δv|: A = G_pᵀ G_p, b = G_pᵀ G_v δv.
        let mut a = [[0.0; 2]; 2];
        let mut b = [0.0; 2];
        for row in g {
            let gv = row[2] * dv[0] + row[3] * dv[1];
            for i in 0..2 {
                b[i] += row[i] * gv;
                for j in 0..2 {
                    a[i][j] += row[i] * row[j];
                }
            }
        }
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let scale = a[0][0].abs() + a[1][1].abs();
        let design = [self.touchdown[0], self.touchdown[1]];
        if !(det.abs() > 1e-12 * scale * scale) {
            return design;
        }
        let dp = [
            -(a[1][1] * b[0] - a[0][1] * b[1]) / det,
            -(a[0][0] * b[1] - a[1][0] * b[0]) / det,
        ];
        let p = [design[0] + dp[0], design[1] + dp[1]];
        if p.iter().all(|x| x.is_finite()) {
            p
        } else {
            design
        }
    }
}

impl SupportPhase {
    /// Validate: the schedule covers `duration`, z > 0 m, `z̈ + g ≥ 0` (with `gravity` in
    /// m/s²), ZMP knots inside `polygon`.
    pub fn new(
        duration: f64,
        z: ZSchedule,
        zmp: ZmpKnots,
        polygon: SupportPolygon,
        gravity: f64,
    ) -> Result<Self, SupportError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(SupportError::DurationNotPositive { duration });
        }
        if !gravity.is_finite() {
            return Err(SupportError::NonFinite { field: "gravity" });
        }
        if (z.duration() - duration).abs() > 1e-9 {
            return Err(SupportError::ScheduleDurationMismatch {
                schedule: z.duration(),
                phase: duration,
            });
        }
        let zmin = z.min_value();
        if !(zmin > 0.0) {
            return Err(SupportError::HeightNotPositive { z: zmin });
        }
        let amin = z.min_acceleration() + gravity;
        if !(amin >= -PULL_TOL) {
            return Err(SupportError::PullingForce { zdd_plus_g: amin });
        }
        for (k, kn) in zmp.knots().iter().enumerate() {
            if !polygon.contains([kn[1], kn[2]]) {
                return Err(SupportError::ZmpOutsidePolygon {
                    knot: k,
                    zmp: [kn[1], kn[2]],
                });
            }
        }
        Ok(SupportPhase {
            orbit: None,
            heading: 0.0,
            yaw_rate: 0.0,
            duration,
            z,
            zmp,
            polygon,
        })
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// CoM height schedule, m.
    pub fn z(&self) -> &ZSchedule {
        &self.z
    }
    /// ZMP reference, support frame, m.
    pub fn zmp(&self) -> &ZmpKnots {
        &self.zmp
    }
    /// Support polygon, support frame, m.
    pub fn polygon(&self) -> &SupportPolygon {
        &self.polygon
    }
    /// The periodic-gait target, if any.
    pub fn orbit(&self) -> Option<&OrbitTarget> {
        self.orbit.as_ref()
    }
    /// Attach a periodic-gait target (see [`OrbitTarget`]).
    pub fn with_orbit(mut self, orbit: OrbitTarget) -> Self {
        self.orbit = Some(orbit);
        self
    }

    /// The heading of the phase's frame, rad about world z ([`crate::heading`]): its ZMP
    /// reference, polygon, orbit target and chart are in the support frame turned by it
    /// (0, the default: the world-aligned support frame).
    pub fn heading(&self) -> f64 {
        self.heading
    }
    /// The body's yaw rate over the phase, rad/s: the planned body heading passes
    /// [`heading`](Self::heading) at the phase's middle, turning at this rate (0 by
    /// default: the frame's heading throughout).
    pub fn yaw_rate(&self) -> f64 {
        self.yaw_rate
    }
    /// This phase in the heading frame `heading` (rad), the body turning at `yaw_rate`
    /// (rad/s) over it; both must be finite.
    pub fn with_heading(mut self, heading: f64, yaw_rate: f64) -> Result<Self, SupportError> {
        if !heading.is_finite() {
            return Err(SupportError::NonFinite { field: "heading" });
        }
        if !yaw_rate.is_finite() {
            return Err(SupportError::NonFinite { field: "yaw_rate" });
        }
        self.heading = heading;
        self.yaw_rate = yaw_rate;
        Ok(self)
    }

    /// This phase with its height schedule's first segment started from `start` (height
    /// above the support point m, rate m/s, acceleration m/s²) instead, to the segment's
    /// planned end ([`ZSchedule::with_start`]); the new segment is validated as
    /// [`SupportPhase::new`] validates the schedule (z > 0, `z̈ + g ≥ 0` with `gravity` in
    /// m/s²), the others were. O(1) for a segment well above the ground (its
    /// [`Quintic::lower_bound`](crate::quintic::Quintic::lower_bound) positive), a
    /// bounded search otherwise.
    pub fn with_z_start(self, start: Boundary, gravity: f64) -> Result<Self, SupportError> {
        for (v, field) in [
            (start.p, "start.p"),
            (start.v, "start.v"),
            (start.a, "start.a"),
        ] {
            if !v.is_finite() {
                return Err(SupportError::NonFinite { field });
            }
        }
        if !gravity.is_finite() {
            return Err(SupportError::NonFinite { field: "gravity" });
        }
        let z = self
            .z
            .with_start(start)
            .map_err(|_| SupportError::NonFinite { field: "start" })?;
        if let Some(q) = z.segments().first() {
            let low = q.lower_bound();
            let zmin = if low > 0.0 { low } else { q.min_value() };
            if !(zmin > 0.0) {
                return Err(SupportError::HeightNotPositive { z: zmin });
            }
            let amin = q.min_acceleration() + gravity;
            if !(amin >= -PULL_TOL) {
                return Err(SupportError::PullingForce { zdd_plus_g: amin });
            }
        }
        Ok(SupportPhase { z, ..self })
    }

    /// Replace the ZMP reference (validated against the polygon).
    pub fn with_zmp(mut self, zmp: ZmpKnots) -> Result<Self, SupportError> {
        for (k, kn) in zmp.knots().iter().enumerate() {
            if !self.polygon.contains([kn[1], kn[2]]) {
                return Err(SupportError::ZmpOutsidePolygon {
                    knot: k,
                    zmp: [kn[1], kn[2]],
                });
            }
        }
        self.zmp = zmp;
        Ok(self)
    }
}

/// Solve the 2×2 system for `s̈` (1/s²) at state (`s`, `ṡ`), height `z = [z, ż, z̈]`
/// (m, m/s, m/s²) and ZMP `zmp` (support frame, m). `t` is only used in error reports.
#[inline]
pub fn resolve(
    body: &RigidBody,
    model: AngularVelocityModel,
    z: [f64; 3],
    zmp: [f64; 2],
    state: &SupportState,
    t: f64,
) -> Result<[f64; 2], SupportError> {
    let [s, sd] = [state.s, state.sd];
    if s[0] * s[0] + s[1] * s[1] > MAX_TAN2 {
        let q = (s[0] * s[0] + s[1] * s[1]).sqrt();
        return Err(SupportError::ZenithLimit { t, theta: q.atan() });
    }
    let m = body.mass();
    let gz = z[2] + body.gravity();
    if gz < -PULL_TOL {
        return Err(SupportError::PullingForce { zdd_plus_g: gz });
    }
    if !(z[0] > 0.0) {
        return Err(SupportError::HeightNotPositive { z: z[0] });
    }
    let at = angular_terms(model, s, sd);
    let inertia = body.inertia();
    let iw = inertia.mul(at.omega);
    let w = at.omega;
    // Only the x and y rows of I ω̇ enter the ZMP equations.
    let iwd0 = inertia.mul_xy(at.omega_dot0);
    let hx = iwd0[0] + w[1] * iw[2] - w[2] * iw[1];
    let hy = iwd0[1] + w[2] * iw[0] - w[0] * iw[2];
    let i1 = inertia.mul_xy(at.w_sx);
    let i2 = inertia.mul_xy(at.w_sy);
    let mz = m * z[0];
    let mz2 = mz * z[0];
    let b1 = m * (z[0] * s[0] - zmp[0]) * gz - mz * (z[2] * s[0] + 2.0 * z[1] * sd[0]) - hy;
    let b2 = m * (z[0] * s[1] - zmp[1]) * gz - mz * (z[2] * s[1] + 2.0 * z[1] * sd[1]) + hx;
    let a11 = mz2 + i1[1];
    let a12 = i2[1];
    let a21 = -i1[0];
    let a22 = mz2 - i2[0];
    let det = a11 * a22 - a12 * a21;
    let scale = a11.abs().max(a22.abs()).max(a12.abs()).max(a21.abs());
    if !(det.abs() > 1e-12 * scale * scale) {
        return Err(SupportError::Singular { t });
    }
    let inv = 1.0 / det;
    let x = (b1 * a22 - a12 * b2) * inv;
    let y = (a11 * b2 - a21 * b1) * inv;
    if !(x.is_finite() && y.is_finite()) {
        return Err(SupportError::Diverged { t });
    }
    Ok([x, y])
}

/// Fixed-step RK4 integrator of one support phase, one control tick at a time, O(1) and
/// allocation-free. Local time is `tick · dt` (no accumulated rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportIntegrator {
    tick: u64,
    dt: f64,
    state: SupportState,
    /// s̈ at the current state with `last_zmp`.
    sdd: [f64; 2],
    last_zmp: [f64; 2],
    /// ZMP offset ramp `[X₀, Y₀, X₁, Y₁]` over the phase, m.
    offset: [f64; 4],
}

/// The ZMP actually used at local time `t` (s): reference plus the offset ramp `offset`
/// (`[X₀, Y₀, X₁, Y₁]`, m) plus `correction` (m), clamped to the polygon; and whether the
/// clamp acted.
#[inline]
pub fn corrected_zmp(
    phase: &SupportPhase,
    t: f64,
    offset: &[f64; 4],
    correction: [f64; 2],
) -> ([f64; 2], bool) {
    let r = phase.zmp.eval(t);
    let w = (t / phase.duration).clamp(0.0, 1.0);
    let want = [
        r[0] + offset[0] + w * (offset[2] - offset[0]) + correction[0],
        r[1] + offset[1] + w * (offset[3] - offset[1]) + correction[1],
    ];
    let got = phase.polygon.clamp(want);
    (got, got != want)
}

impl SupportIntegrator {
    /// Start at local time 0 in `init`, ticking every `dt` seconds.
    pub fn new(
        body: &RigidBody,
        model: AngularVelocityModel,
        phase: &SupportPhase,
        init: SupportState,
        dt: f64,
    ) -> Result<Self, SupportError> {
        Self::start(body, model, phase, init, dt, [0.0; 4], phase.zmp.eval(0.0))
    }

    /// Validate, then resolve the first accelerations once, at the ZMP `zmp` (m) that the
    /// offset ramp `offset` gives at local time 0.
    fn start(
        body: &RigidBody,
        model: AngularVelocityModel,
        phase: &SupportPhase,
        init: SupportState,
        dt: f64,
        offset: [f64; 4],
        zmp: [f64; 2],
    ) -> Result<Self, SupportError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SupportError::StepNotPositive { dt });
        }
        for (v, n) in [
            (init.s[0], "s.x"),
            (init.s[1], "s.y"),
            (init.sd[0], "s_dot.x"),
            (init.sd[1], "s_dot.y"),
        ] {
            if !v.is_finite() {
                return Err(SupportError::NonFinite { field: n });
            }
        }
        let sdd = resolve(body, model, phase.z.eval(0.0).to_array(), zmp, &init, 0.0)?;
        Ok(SupportIntegrator {
            tick: 0,
            dt,
            state: init,
            sdd,
            last_zmp: zmp,
            offset,
        })
    }

    /// Start like [`new`](Self::new) with the ZMP offset ramp `offset` (`[X₀, Y₀, X₁, Y₁]`,
    /// m) applied over the phase (the planner's stride-level correction).
    pub fn with_offset(
        body: &RigidBody,
        model: AngularVelocityModel,
        phase: &SupportPhase,
        init: SupportState,
        dt: f64,
        offset: [f64; 4],
    ) -> Result<Self, SupportError> {
        if let Some(i) = offset.iter().position(|v| !v.is_finite()) {
            return Err(SupportError::NonFinite {
                field: ["offset.x0", "offset.y0", "offset.x1", "offset.y1"][i],
            });
        }
        // The first accelerations are resolved once, at the corrected ZMP.
        let (zmp, _) = corrected_zmp(phase, 0.0, &offset, [0.0; 2]);
        Self::start(body, model, phase, init, dt, offset, zmp)
    }

    /// Local time, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }
    /// Ticks taken.
    pub fn ticks(&self) -> u64 {
        self.tick
    }
    /// Move the state a fraction `gain` (0 to 1) of the way towards `measured` and re-solve
    /// the accelerations there: the planner's state observer. `gain` outside [0, 1] or a
    /// non-finite state is refused and nothing changes.
    pub fn blend_state(
        &mut self,
        body: &RigidBody,
        model: AngularVelocityModel,
        phase: &SupportPhase,
        measured: &SupportState,
        gain: f64,
    ) -> Result<(), SupportError> {
        if !(0.0..=1.0).contains(&gain) {
            return Err(SupportError::GainOutOfRange { gain });
        }
        for (v, n) in [
            (measured.s[0], "s.x"),
            (measured.s[1], "s.y"),
            (measured.sd[0], "s_dot.x"),
            (measured.sd[1], "s_dot.y"),
        ] {
            if !v.is_finite() {
                return Err(SupportError::NonFinite { field: n });
            }
        }
        let mut n = self.state;
        for i in 0..2 {
            n.s[i] += gain * (measured.s[i] - n.s[i]);
            n.sd[i] += gain * (measured.sd[i] - n.sd[i]);
        }
        let t = self.time();
        let sdd = resolve(
            body,
            model,
            phase.z.eval(t).to_array(),
            self.last_zmp,
            &n,
            t,
        )?;
        self.state = n;
        self.sdd = sdd;
        Ok(())
    }

    /// Current state.
    pub fn state(&self) -> &SupportState {
        &self.state
    }
    /// s̈ at the current state (1/s²), with the ZMP of the last tick.
    pub fn sdd(&self) -> [f64; 2] {
        self.sdd
    }
    /// The ZMP used at the current state (support frame, m).
    pub fn zmp(&self) -> [f64; 2] {
        self.last_zmp
    }

    /// Advance one tick with the ZMP `reference + correction` (m, support frame; held over
    /// the tick, clamped to the polygon). Returns whether the clamp acted. On error the
    /// integrator is unchanged.
    #[inline]
    pub fn step(
        &mut self,
        body: &RigidBody,
        model: AngularVelocityModel,
        phase: &SupportPhase,
        correction: [f64; 2],
    ) -> Result<bool, SupportError> {
        let h = self.dt;
        let t0 = self.time();
        let t1 = (self.tick + 1) as f64 * h;
        let tm = 0.5 * (t0 + t1);
        let (zmp0, c0) = corrected_zmp(phase, t0, &self.offset, correction);
        let (zmpm, cm) = corrected_zmp(phase, tm, &self.offset, correction);
        let (zmp1, c1) = corrected_zmp(phase, t1, &self.offset, correction);
        let zm = phase.z.eval(tm).to_array();
        let z1 = phase.z.eval(t1).to_array();
        let y = self.state;
        let k1a = if zmp0 == self.last_zmp {
            self.sdd
        } else {
            resolve(body, model, phase.z.eval(t0).to_array(), zmp0, &y, t0)?
        };
        let k1v = y.sd;
        let y2 = advance(&y, k1v, k1a, 0.5 * h);
        let k2a = resolve(body, model, zm, zmpm, &y2, tm)?;
        let k2v = y2.sd;
        let y3 = advance(&y, k2v, k2a, 0.5 * h);
        let k3a = resolve(body, model, zm, zmpm, &y3, tm)?;
        let k3v = y3.sd;
        let y4 = advance(&y, k3v, k3a, h);
        let k4a = resolve(body, model, z1, zmp1, &y4, t1)?;
        let k4v = y4.sd;
        let mut n = y;
        for i in 0..2 {
            n.s[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            n.sd[i] += h / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
        }
        if !(n.s.iter().chain(n.sd.iter()).all(|v| v.is_finite())) {
            return Err(SupportError::Diverged { t: t1 });
        }
        let sdd = resolve(body, model, z1, zmp1, &n, t1)?;
        self.state = n;
        self.sdd = sdd;
        self.last_zmp = zmp1;
        self.tick += 1;
        Ok(c0 || cm || c1)
    }
}

#[inline]
fn advance(y: &SupportState, v: [f64; 2], a: [f64; 2], h: f64) -> SupportState {
    SupportState {
        s: [y.s[0] + h * v[0], y.s[1] + h * v[1]],
        sd: [y.sd[0] + h * a[0], y.sd[1] + h * a[1]],
    }
}
