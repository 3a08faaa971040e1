//! The support-phase control block of the paper's Fig. 4, as library code: ZMP stabilizer →
//! EZR tick → angular-trajectory stabilizer → spherical to Cartesian → inverse kinematics →
//! joint position references, their rates, and the feedforward torques with which the
//! stance leg carries the planned ground reaction force. Open loop in flight.

use crate::commanded::{CommandedGait, FeedError, GaitCommandError};
use crate::contact::FOOT_LOADED_FORCE;
use crate::ik::{IkBudget, IkError, IkTarget, IkVelocity, rates_after_solve, solve_within};
use crate::kinematics::KinematicsData;
use crate::kinematics::forward;
use crate::momentum::{Attitude, Feedforward};
use crate::robot::RobotModel;
use ezr_core::heading::{rotate, wrap};
use ezr_core::plan::PhaseLabel;
use ezr_core::planner::{Planner, Sample, StepError};
use ezr_core::quintic::{Boundary, Quintic};
use ezr_core::sequencer::GaitCommand;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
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

/// Angular-trajectory stabilizer: commands the CoM at `reference + gain · (e + ∫ e dt /
/// integral_time)`, `e = reference − measured` in the zenith/azimuth tilt
/// (`tan θ (cos φ, sin φ)`, support frame, about the planned foothold), so that a CoM
/// lagging behind its planned angle is pushed back onto it. Clamped to ±`limit` in tilt;
/// the integral is held within `limit / gain`, only runs in support, and is kept from one
/// support phase to the next (a steady tilt is the same in every stance; reset at each
/// touchdown it tracked worse in every jump and hop: Talos's hop 4.4 → 4.9 mm CoM error).
///
/// The integral removes what a proportional push only shares out: a steady tilt. Measured on
/// Talos's hop: its stance sole rolls 0.2° on the ground under the single-leg load (the
/// contact's give), which puts the whole robot 3 mm outwards; with the push alone the CoM
/// error kept a −2.7 mm sideways mean. Its time is derived, not swept: the standing
/// pendulum's time constant `√(z_stand / g)` ([`crate::task::Config::scaled`]), the time in
/// which the robot's own dynamics act on a tilt. Off (gain 0) in the run, whose plan
/// restarts from the measured CoM at every touchdown (see [`crate::task::Config::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularStabilizer {
    /// Dimensionless gain (0 disables, the integral too).
    pub gain: f64,
    /// Largest tilt correction (tan θ units).
    pub limit: f64,
    /// Time constant of the integral term, s (0, negative or not finite disables it).
    pub integral_time: f64,
}

/// Ground-force control of the stance leg: the commanded CoM height moves by `Δz` (m),
/// `Δż = −rate · (F_measured − F_planned) / m − Δz / time_constant`, where the forces (N)
/// are the vertical ground reaction force measured under both feet and the plan's
/// `m (z̈ + g)`, and `m` the body's mass (kg): the error is an acceleration, so one setting
/// suits robots of any mass. A stiff position-servoed leg turns any mismatch between the
/// real and the planned vertical motion (a touchdown a few ms early) into a force spike and
/// a bounce; with this the leg yields to a force above the plan and pushes where the force
/// falls short, so the stance delivers the planned impulse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceControl {
    /// Height rate per unit of acceleration error, s (m/s per m/s²; 0 disables).
    pub rate: f64,
    /// Time constant of the return to the planned height, s (> 0).
    pub time_constant: f64,
    /// Largest height offset, m.
    pub limit: f64,
}

/// Foot torque control of the stance foot: the measured centre of pressure is driven to
/// the commanded ZMP through the ankle joints' feedforward torques. The torque that would
/// move it there (`F_z` times the CoP error, about each ankle axis) is integrated at
/// `rate` and leaks away with `time_constant`; it acts once the foot is loaded and
/// `after_touchdown` seconds after a touchdown (not during the impact), within `limit`.
///
/// In the jump and the hop [`crate::task::Config::scaled`] derives it from the robot:
/// `rate = kp / kd` of its servos (the integral as fast as the servo's own damping time,
/// not faster), the leak the standing pendulum's time constant `√(z_stand / g)`,
/// `after_touchdown` the landing servos' time, `limit` the servos' torque limit. A run's is
/// deadbeat from touchdown (`rate = 1 / dt`, `after_touchdown` 0: see
/// [`crate::task::Config::new`]). Measured (ZMP error RMS, default
/// control): the shipped robot's jump 20.5 → 12.9 mm, hop 25.7 → 18.2; the second robot's
/// 15.3 → 10.4 and 21.1 → 17.0; Talos's 11.0 → 9.9 and 16.7 → 17.3. Acting from touchdown,
/// Talos's jump was worse (12.1 mm): the impact's centre of pressure is no target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootTorqueControl {
    /// Integration rate, 1/s (0 disables).
    pub rate: f64,
    /// Leak time constant, s (> 0).
    pub time_constant: f64,
    /// Time after a touchdown before it acts, s.
    pub after_touchdown: f64,
    /// Largest correction per ankle joint, N·m (the servos' torque limit).
    pub limit: f64,
}

/// Load split control of a stand (Kajita et al., "Biped walking stabilization based on
/// linear inverted pendulum tracking", IROS 2010, foot force difference control): both
/// feet on the ground carry the weight in a split the servos' postures set, not the
/// plan's, and a foot the plan lifts next may still carry a fifth of it (the shipped
/// robot's left foot 126 N of 545 at the end of the commanded jump's shift, the stance
/// sole's edge loaded for 70 ms after it lifted). The split that puts the two feet's ZMP
/// at the stand's target (the point's place between the real soles) is held by the
/// difference `Δz` of the feet's heights (left up by `Δz / 2`, right down), changed at
/// the force-difference error over the legs' stiffness times `time_constant` (the legs'
/// vertical stiffness at each tick's posture, from `servo_kp` and the leg Jacobians), so
/// the error decays over `time_constant`. Outside stands `Δz` leaks away over `leak` on
/// the feet not in support.
///
/// [`crate::task::Config::scaled`] sets `time_constant` to the servos' own `kd / kp` (as
/// the run's landing release: the loop no faster than the servo acts). Measured on the
/// example command timeline (ZMP error RMS mm, tipping, CoM error RMS mm over its jumps'
/// span; shipped, second robot, Talos): off 20.8, 1.0 %, 7.5 (shipped); 0.05 s 11.7,
/// 0.1 %, 4.3; 8.8, 0.1 %, 3.2; 10.9, 0.1 %, 3.7; `kd / kp` (0.01 s on the shipped robot)
/// 9.5, 0.1 %, 3.6; 7.5, 0.2 %, 2.9; 9.1, 0.1 %, 3.3. Faster still (0.005 s) read 0.2-0.5
/// mm lower, slower (0.1, 0.2 s) higher. `leak` (1 s) and `limit` (2 cm) are chosen, not
/// measured against others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandSplit {
    /// Time constant of the split's error, s (0 disables).
    pub time_constant: f64,
    /// The servos' stiffness `kp`, N·m/rad (each leg joint's; set with
    /// [`crate::task::Config::servo`]).
    pub servo_kp: f64,
    /// Time constant of `Δz`'s return to 0, s (> 0).
    pub leak: f64,
    /// Largest `|Δz|`, m.
    pub limit: f64,
}

/// Stabilizer gains of the support phase.
///
/// The "measured" figures in these settings' docs were each taken when the setting was
/// made, against the control of that day. Those from before the simulator conserved the
/// robot's momentum in the air (commit f961387) came from a simulation whose CoM drifted
/// with the legs' motion in flight: they say which way a setting moved the errors then,
/// not what it does now. The README's tables are measured on the current simulator.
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
    /// Angular-trajectory stabilizer (off in the run: see [`crate::task::Config::new`]).
    pub angular: AngularStabilizer,
    /// Angular-trajectory stabilizer of stands (about the stand's origin) and of supports
    /// designed to start and end with the CoM horizontally at rest (a commanded gait's
    /// one-leg balance, its jumps' and hops' supports); `angular` acts in the others (a
    /// running stance, a push-off, a landing for a stop, every support of a fixed gait).
    /// The same gains as `angular` by default; the run's control turns `angular` off and
    /// keeps this. Without it the commanded jump's balance over one foot fell on the
    /// shipped robot: the loaded leg's servos sagged, the base rolled 6.6° outward and the
    /// measured CoM ran 4 cm past the planned one over the foot's outer edge before the
    /// other foot lifted.
    pub rest_angular: AngularStabilizer,
    /// Share (0 to 1) of the torso's measured deviation from its planned roll and pitch
    /// (upright, or balanced: [`crate::task::Torso`]) that the stance IK keeps instead of
    /// commanding the planned attitude. At 0 the hip servos right a tilted torso at
    /// once, and their reaction tips the stance foot onto its edge (the references put the
    /// sole at the torso's tilt); at 1 nothing rights the torso. Measured on the jump and
    /// the hop, both robots: 0.2 to 0.7 all pass, with 99.0-99.9 % of the ZMP inside the
    /// sole against 98.8-99.3 % at 0; 1 falls. With the run (upright then): 0.2 to 0.5 pass
    /// everything, 0.7 loses the second robot's run (92.9 % ZMP inside). With today's run
    /// control (shipped robot, ZMP error RMS mm, tipping): 0 → 24.4, 5.6 %; 0.25 → 22.4,
    /// 2.3 %; 0.5 → 15.1, 0.7 %; 1 falls (measured with the re-shoot still on).
    pub torso_compliance: f64,
    /// Vertical ground-force control of the stance leg.
    pub force: ForceControl,
    /// Foot torque control of the stance foot.
    pub foot: FootTorqueControl,
    /// Foot torque control of a support designed to start and end with the CoM
    /// horizontally at rest (as [`rest_angular`](Self::rest_angular)), and of a stand (both
    /// loaded feet shift their centres of pressure by the stand's ZMP error, its target
    /// moved by [`rest_dcm_gain`](Self::rest_dcm_gain) as in a support at rest: without it
    /// the shipped robot rocked onto its heels after the commanded stop; the example
    /// timeline's ZMP error RMS / tipping, support and stand samples, went 26.4 mm / 3.3 %
    /// → 22.0 / 1.4 on the shipped robot, 23.0 / 7.6 → 18.1 / 3.3 on the second, 26.3 /
    /// 2.9 → 20.7 / 2.0 on Talos); `foot` acts in the others. Measured again with the DCM
    /// feedback and the stand's control in place: the run's deadbeat control instead of
    /// this in the supports at rest reads within 0.5 mm and 0.5 % on the three robots
    /// (shipped 22.0 / 1.4 % → 21.6 / 1.9 %, hops 20.8 / 2.2 % → 18.0 / 0.5 %), so there it
    /// is no longer what holds the jump up; in the stands the deadbeat is worse (second
    /// robot 18.1 mm / 3.3 % → 21.8 / 8.3 %), so this stays, one setting for both. The jump's
    /// (integrating at the servos' `kp / kd`) by default; the run's control makes `foot`
    /// deadbeat from touchdown and keeps this. With the deadbeat control in those
    /// supports the shipped robot's commanded two jumps (stand, jump twice, stand) ended in
    /// a fall, the CoM drifting 10.7 cm sideways over the jumps and the stance sole's edge
    /// loaded for 34 % of the support samples; with this one it stands: no fall, 0.03 cm
    /// drift, 18.9 % at the edge, ZMP error RMS 39.2 → 28.3 mm, CoM 29.2 → 12.3 mm
    /// (measured with the 1.225 s balance of that day; with today's 1.75 s: 25.2 mm,
    /// 12.7 %, 10.3 mm).
    pub rest_foot: FootTorqueControl,
    /// DCM feedback of a support at rest (as [`rest_angular`](Self::rest_angular)): the
    /// foot torque control drives the centre of pressure to the plan's ZMP plus this gain
    /// times the measured divergent component of motion's error `ξ − ξ_plan` (`ξ = c +
    /// ċ / ω`). With the linear pendulum's `ξ̇ = ω (ξ − p)`, the error then decays at
    /// `ω (k − 1)`: the default 2 decays it with the pendulum's own time `1 / ω`, derived,
    /// not swept; 0 disables it.
    pub rest_dcm_gain: f64,
    /// Load split control of stands.
    pub stand_split: StandSplit,
    /// Start each support phase of a periodic gait (one with an orbit target: running)
    /// from the measured CoM state, so that the planner's deadbeat stride correction acts
    /// on the robot (see `Planner::advance_with`).
    pub touchdown_reset: bool,
    /// Share (≥ 0) of a swing sole's height error, measured last tick, added to its target.
    /// Measured: 1 to 3 pass everything; at 0 the runs land 22 ms early.
    pub swing_feedback: f64,
    /// End a flight when the landing foot, read unloaded earlier in the flight, is loaded
    /// again before the flight's planned end (in its last quarter), and start the support phase there: the plan's later phases come that
    /// much earlier and its clock ([`Sample::t`]) jumps by the ticks skipped. Planned to
    /// the tick, a foot that met the ground early was braked by a leg the plan still had
    /// in the air, and the landing's crouch began late. Measured (default control, CoM /
    /// ZMP error RMS mm, off → on): the jump 13.3 / 11.5 → 8.1 / 12.3 (shipped robot),
    /// 6.7 / 9.5 → 6.0 / 9.5 (second robot); the hop 9.2 / 11.2 → 7.9 / 12.7 and 6.4 /
    /// 8.2 → 5.7 / 9.6; Talos's jump and hop land on time and do not change. The run 46.2
    /// / 91.5 → 42.1 / 95.5 (its share at the sole's edge 26.7 → 23.6 %), Talos's run 57.0 /
    /// 119.3 → 50.4 / 92.9. The ZMP error counts the impact's ticks once the support phase
    /// starts there. Off by default since the simulator conserves the robot's momentum in
    /// the air and the touchdown re-shoot is the plan's: measured then (on → off, ZMP / CoM
    /// error RMS mm), the jump 6.8 / 4.7 → 5.8 / 4.5 (shipped), 5.7 / 3.7 → 4.8 / 3.6
    /// (second), 7.5 / 5.7 → 6.7 / 5.7 (Talos); the hop 7.7 / 5.8 → 6.4 / 5.5, 6.5 / 4.5 →
    /// 5.2 / 4.4, 9.8 / 7.3 → 8.6 / 7.1; the run 84.7 / 7.4 → 75.1 / 7.1, 63.2 / 5.5 → 54.2 /
    /// 5.1, 72.5 / 7.4 → 66.8 / 7.2 (Talos's run tips more: 24.9 → 28.8 %); the largest
    /// jump ZMP error 108.7 → 32.0 mm, the impact's ticks.
    pub touchdown_on_contact: bool,
    /// In flight, solve the legs from the measured horizontal CoM (one tick ahead, as the
    /// height), not the planned one, so that the landing foot goes to its planned world
    /// foothold. Off, the IK puts the feet where planned relative to a body that is where
    /// the plan says: a CoM a few mm behind its plan at lift-off landed its foot that much
    /// behind the foothold, the support phase then followed the real sole, and the drift
    /// added up from jump to jump (the shipped robot's jumping foot 4 mm behind and 2.6 mm
    /// right of its foothold after five jumps, the CoM with it). No gain of its own. It needs
    /// the driver's base-position estimate (`SensorFrame::base_valid`): without one the
    /// servo's leg odometry puts the CoM where the plan has it in flight (but for the
    /// velocity step of the lift-off tick, when the odometry switches from the stance sole
    /// to the planned CoM), and this does next to nothing. A periodic gait's flight restarts
    /// from the measured CoM anyway ([`ControlGains::liftoff_placement`]), so the runs'
    /// tracking errors move by 0.1 mm at most (the shipped run's largest flight-time error
    /// 13 → 6 ms, its drift per stride 1.6 → 1.9 cm). Measured (off → on, default control,
    /// ZMP / CoM error RMS mm, largest placement error cm): the jump 5.8 / 4.5, 0.48 → 4.7 /
    /// 3.7, 0.16 (shipped robot), 4.8 / 3.6, 0.39 → 3.9 / 2.8, 0.12 (second), 6.7 / 5.7, 0.57
    /// → 5.9 / 4.2, 0.18 (Talos); the hop 6.4 / 5.5, 0.42 → 5.7 / 4.7, 0.16, 5.2 / 4.4, 0.34
    /// → 4.4 / 3.6, 0.12, 8.6 / 7.1, 0.62 → 7.5 / 5.3, 0.17. With the angular stabilizer's
    /// integral, which holds the CoM on its plan by itself, it does less: the shipped
    /// robot's jump 0.20 → 0.16 cm, its hop 0.3 → 0.2, the CoM errors the same to 0.1 mm
    /// (`crates/ezr-sim/tests/targets.rs`).
    pub land_on_foothold: bool,
    /// Steer a periodic gait by its footholds: on the first tick of each flight that
    /// follows a support phase with an orbit target, the plan's flight restarts from the
    /// measured CoM state and every later foothold moves so that the CoM lands where the
    /// next support's deadbeat correction asks the smallest ZMP ramp for the velocity the
    /// robot really flies with ([`ezr_core::support::OrbitTarget::placement`],
    /// [`Planner::restart_flight`]). No gain of its own: the placement is the orbit's own
    /// least-squares minimum. A lift-off the plan cannot restart from (no upward speed)
    /// keeps the planned flight. Measured in the run (off → on, default control): CoM
    /// error RMS 51.9 → 7.2 mm, largest placement error 7.3 → 0.8 cm, ZMP error RMS 95.6 →
    /// 85.3 mm (shipped robot); 37.5 → 5.1, 5.2 → 0.6, 73.9 → 62.3 (second robot); 46.3 →
    /// 7.1, 6.4 → 0.9, 85.8 → 72.4 (Talos). The plan gives way: the footholds move back
    /// 4-5 cm per stride and the robot ran at 0.91 m/s for the designed 1.07 (0.79 for
    /// 0.93; Talos 0.94 for 1.09), where it ran at the designed speed 5-7 cm behind the
    /// plan's footholds (`ezr_sim::scenario::Metrics::speed_mps`). These with the touchdown
    /// on contact on and the run's torso upright, as it was; with the touchdown on contact
    /// off (the default since), the run fell without the placement, after 6-7 of its 10
    /// flights, and with the run's control of today (balanced, the foot holding its centre
    /// of pressure) it runs at its designed speed (1.07 for 1.07; 0.93 for 0.93; Talos 1.06
    /// for 1.09) and still falls without the placement.
    pub liftoff_placement: bool,
    /// Start each support phase's CoM height from the robot's real height above its sole
    /// and vertical speed at touchdown: the plan's height is re-planned from there
    /// ([`Planner::reshoot_touchdown`], back on the plan at the end of the phase's first
    /// height segment, the landing's crouch) and the ZMP is resolved with it. Where the
    /// phase cannot take it (a pull), the commanded height is offset instead, back to the
    /// plan by lift-off. Measured against that offset (the plan's ZMP resolved without it),
    /// default control, ZMP / CoM error RMS mm: the jump 6.3 / 7.4 → 6.8 / 4.7 (shipped
    /// robot), 5.3 / 5.3 → 5.7 / 3.7 (second), 7.2 / 7.8 → 7.5 / 5.7 (Talos); the hop 7.4 /
    /// 5.9 → 7.7 / 5.8, 6.3 / 4.5 → 6.5 / 4.5, 9.6 / 7.3 → 9.8 / 7.3; the run 85.3 / 7.2 →
    /// 84.7 / 7.4, 62.3 / 5.1 → 63.2 / 5.5, 72.4 / 7.1 → 72.5 / 7.4. The CoM error is taken
    /// against the re-planned height: the flight's last ticks, before it, carry the
    /// touchdown's own height error. On in the jump and the hop; off in the run
    /// ([`crate::task::Config::new`]), whose touchdown restart already starts each support
    /// phase from the measured CoM (re-shoot on → off, ZMP / CoM error RMS mm: shipped 15.1 /
    /// 8.9 → 13.6 / 6.9, second 13.1 / 6.7 → 11.0 / 5.2, Talos 19.2 / 6.8 → 17.6 / 5.6; the
    /// landing servos then switched in one tick).
    pub touchdown_reshoot: bool,
    /// The inverse kinematics' work per tick, shared by every solve of the tick (the
    /// reach retries included): see [`IK_TICK_BUDGET`].
    pub ik_budget: IkBudget,
}

impl ControlGains {
    /// No feedback at all: the state observer, the ZMP, divergent-component and angular
    /// stabilizers, the ground-force and foot torque control, the touchdown restart,
    /// re-shoot and touchdown on contact, the landing on the foothold, the torso compliance
    /// and the swing feedback off. The servos track the plan's IK alone (the honest comparison
    /// of the planners' models; the robot bounces and falls).
    pub fn open_loop() -> Self {
        let mut g = Self::default();
        g.observer = 0.0;
        g.zmp.gain = 0.0;
        g.zmp.dcm_gain = 0.0;
        g.angular.gain = 0.0;
        g.rest_angular.gain = 0.0;
        g.force.rate = 0.0;
        g.foot.rate = 0.0;
        g.rest_foot.rate = 0.0;
        g.rest_dcm_gain = 0.0;
        g.touchdown_reshoot = false;
        g.touchdown_reset = false;
        g.touchdown_on_contact = false;
        g.liftoff_placement = false;
        g.land_on_foothold = false;
        g.torso_compliance = 0.0;
        g.swing_feedback = 0.0;
        g
    }
}

/// The default per-tick IK budget: 6 Newton iterations, 3 of them with a new Jacobian
/// factorization. Warm-started from the last tick's posture, a tick's target moves by
/// at most millimetres and Newton converges in 2-3 iterations with 1-2 factorizations
/// (measured over the jump, hop and run on both shipped robots: `scripts/tick-cost`), so
/// the budget is about twice a typical tick's work and caps the worst tick near twice
/// the median. A tick that runs out commands the best posture found
/// ([`Command::ik_budget_exhausted`]); the next tick continues from it.
pub const IK_TICK_BUDGET: IkBudget = IkBudget {
    iterations: 6,
    factorizations: 3,
};

/// The default robot's standing pendulum time constant `√(z_stand / g)`, s (z_stand 0.765 m):
/// the foot torque control's leak and the angular stabilizer's integral time in
/// [`ControlGains::default`] ([`crate::task::Config::scaled`] derives each robot's).
pub const DEFAULT_PENDULUM_TIME: f64 = 0.2793;

impl Default for ControlGains {
    /// Angular-trajectory stabilizer gain 0.5 with its integral over the default robot's
    /// pendulum time constant (0.2793 s; [`crate::task::Config::scaled`] derives each
    /// robot's); torso compliance 0.5; ZMP stabilizer gain 0.2
    /// with divergent-component gain 1; ground-force control 0.07 s, 25 ms, ±3 cm; swing
    /// feedback 2; touchdown restart and re-shoot on. The run overrides three of them
    /// ([`crate::task::Config::new`]): angular gain 0, the foot torque control deadbeat from
    /// touchdown, the re-shoot off.
    ///
    /// Measured on the six scenarios (jump, hop, run, on both shipped robots), one setting
    /// moved at a time, everything else default (before the angular stabilizer's
    /// integral). Every check passes with: ZMP gain 0.1 to
    /// 0.3 (0 loses the run; before the run passed, 0.5 lost the hop and 1.0 the jump);
    /// angular gain 0.3 to 0.7; force rate 0.05 to 0.1 s and time constant 20 to 30 ms
    /// (0.04 s or 15 ms bring back bounces in the hop); landing servo time 0.08 to 0.12 s.
    /// Without the touchdown restart the runs fall. Without the re-shoot everything still
    /// passes at the defaults, but the force-control range shrinks: a rate of 0.05 s or a
    /// time constant of 20 ms brings back bounces in the jump and the hop.
    /// Without the divergent-component term any ZMP gain from 0.05 lost the jump: the
    /// support dynamics integrated the corrections and the plan ran away.
    ///
    /// Measured again with the landing foot sent to its foothold (`land_on_foothold`), ZMP /
    /// CoM error RMS mm, tipping, gain 0.2 → 0: nothing falls. The jumps and hops track a
    /// little closer without the ZMP stabilizer (shipped robot 4.7 / 3.7 → 4.7 / 3.4 and
    /// 5.7 / 4.7 → 5.6 / 4.4; second 3.9 / 2.8 → 3.9 / 2.6 and 4.4 / 3.6 → 4.3 / 3.4; Talos
    /// 5.9 / 4.2 → 5.6 / 3.8 and 7.5 / 5.3 → 7.1 / 4.9), the runs worse (75.0 / 7.1, 21.4 %
    /// → 81.5 / 7.7, 22.3 %; 54.1 / 5.1, 18.6 % → 58.4 / 5.5, 19.6 %; Talos 66.8 / 7.2, 28.8
    /// % → 72.2 / 7.6, 29.8 %). It stays on everywhere: the jumps' gains are a few tenths of
    /// a mm, and it is the one feedback that moves the plan's CoM against a ZMP error (with
    /// it off the CoM stays on the jump's pole, where EZR, the paper's model and the point
    /// mass plan the same motion).
    fn default() -> Self {
        ControlGains {
            zmp: ZmpStabilizer {
                gain: 0.2,
                limit: 0.03,
                dcm_gain: 1.0,
            },
            // The integral's time: the default robot's pendulum time (see
            // `AngularStabilizer`).
            angular: AngularStabilizer {
                gain: 0.5,
                limit: 0.05,
                integral_time: DEFAULT_PENDULUM_TIME,
            },
            rest_angular: AngularStabilizer {
                gain: 0.5,
                limit: 0.05,
                integral_time: DEFAULT_PENDULUM_TIME,
            },
            observer: 0.0,
            torso_compliance: 0.5,
            touchdown_reset: true,
            touchdown_reshoot: true,
            touchdown_on_contact: false,
            liftoff_placement: true,
            land_on_foothold: true,
            swing_feedback: 2.0,
            ik_budget: IK_TICK_BUDGET,
            force: ForceControl {
                rate: 0.07,
                time_constant: 0.025,
                limit: 0.03,
            },
            // The default robot's (see `FootTorqueControl`): its servos' kp / kd = 20000 /
            // 200, its pendulum time, its landing time.
            rest_dcm_gain: 2.0,
            // The default robot's servos' kp and kd / kp (see `StandSplit`).
            stand_split: StandSplit {
                time_constant: 0.01,
                servo_kp: 20000.0,
                leak: 1.0,
                limit: 0.02,
            },
            rest_foot: FootTorqueControl {
                rate: 100.0,
                time_constant: DEFAULT_PENDULUM_TIME,
                after_touchdown: 0.1,
                limit: 400.0,
            },
            foot: FootTorqueControl {
                rate: 100.0,
                time_constant: DEFAULT_PENDULUM_TIME,
                after_touchdown: 0.1,
                limit: 400.0,
            },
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
    /// Each foot's centre of pressure `[left, right]` in its sole frame (x forward, y
    /// left, m; `None` unloaded), from the foot wrenches.
    pub foot_cop: [Option<[f64; 2]>; 2],
}

/// Vertical stiffness (N/m) of leg `leg`'s sole against the base at the posture whose
/// forward kinematics `data` holds, each of its joints servoed at `kp` (N·m/rad): the
/// joints' compliances in series, `1 / Σ_j (a_j × (s − p_j))_z² / kp`; 0 for `kp` ≤ 0.
pub fn leg_vertical_stiffness(
    model: &RobotModel,
    data: &KinematicsData,
    leg: usize,
    kp: f64,
) -> f64 {
    let Some(l) = model.legs.get(leg) else {
        return 0.0;
    };
    if !(kp > 0.0) {
        return 0.0;
    }
    let sole = (data.link_poses[l.foot_link] * l.sole_in_foot())
        .translation
        .vector;
    let mut compliance = 0.0;
    for &qi in &l.q {
        let jt = &model.joints[model.q_joints[qi]];
        let Some(axis) = jt.axis else { continue };
        let frame = data.link_poses[jt.parent] * jt.origin;
        let a = frame.rotation * axis.into_inner();
        let dz = a.cross(&(sole - frame.translation.vector)).z;
        compliance += dz * dz / kp;
    }
    if compliance > 0.0 {
        1.0 / compliance
    } else {
        0.0
    }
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

/// Why a control tick failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The planner failed.
    Plan(StepError),
    /// The inverse kinematics failed.
    Ik(IkError),
    /// The live gait could not extend the plan ([`crate::commanded`]).
    Gait(Box<FeedError>),
    /// A measurement is NaN or infinite.
    NonFinite {
        /// `"zmp"`, `"com"`, `"com_velocity"` or `"foot_force"`.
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
            ControlError::Gait(e) => write!(f, "{e}"),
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

impl ControlError {
    /// This error with any joint named from `model` (see [`IkError::named`]).
    pub fn named<'a>(&'a self, model: &'a RobotModel) -> NamedControlError<'a> {
        NamedControlError { error: self, model }
    }
}

/// A [`ControlError`] displayed with its joint's name (see [`ControlError::named`]).
#[derive(Clone, Copy, Debug)]
pub struct NamedControlError<'a> {
    error: &'a ControlError,
    model: &'a RobotModel,
}

impl fmt::Display for NamedControlError<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.error {
            ControlError::Ik(e) => write!(f, "{}", e.named(self.model)),
            e => write!(f, "{e}"),
        }
    }
}

/// One control tick's output.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// The planner's sample this tick (the ZMP stabilizer's correction included).
    pub sample: Sample,
    /// The plan's sample this tick before any feedback moved it: the same plan run without
    /// the ZMP stabilizer's corrections (it restarts at a periodic gait's touchdowns from
    /// the same measured state as `sample`, see [`ControlGains::touchdown_reset`]).
    pub plan: Sample,
    /// The ZMP shift of the planned whole-body motion at `plan`'s tick, world axes, m
    /// (zero but with [`crate::task::PlannerKind::WholeBody`]): the plan's ZMP is
    /// `plan.zmp + zmp_shift`. The table is computed once for the plan as planned: after a
    /// touchdown restart (a periodic gait's, [`ControlGains::touchdown_reset`]) it is the
    /// shift of the original plan's motion at that tick, not of the restarted one.
    pub zmp_shift: [f64; 2],
    /// The CoM target given to the IK, world, m.
    pub com_target: [f64; 3],
    /// The ZMP correction fed to the planner, support frame, m.
    pub zmp_correction: [f64; 2],
    /// The IK did not reach its target: the closest posture found was commanded (a hair
    /// out of reach, residual below [`IK_SATURATION_TOL`], or the budget ran out: see
    /// `ik_budget_exhausted`), or the CoM target was lowered (at most [`IK_REACH_MAX`]).
    pub ik_saturated: bool,
    /// The tick's IK budget ([`ControlGains::ik_budget`]) ran out before convergence: the
    /// posture with the smallest residual found in the tick was commanded.
    pub ik_budget_exhausted: bool,
    /// Largest IK residual (m, rad) of the commanded posture.
    pub ik_residual: f64,
    /// Newton iterations the tick's IK used (at most the budget's).
    pub ik_iterations: usize,
    /// Jacobian factorizations the tick's IK used (at most the budget's).
    pub ik_factorizations: usize,
}

/// Largest IK residual (m, rad) the controller accepts as "closest reachable posture".
pub const IK_SATURATION_TOL: f64 = 0.01;

/// Consecutive ticks whose IK ran out of budget more than [`IK_SATURATION_TOL`] from its
/// target before the tick fails (10 ms at 1 kHz of commanding a posture off its target).
pub const IK_FAR_TICKS: u32 = 10;

/// Step (m) by which the controller lowers an unreachable CoM target.
pub const IK_REACH_STEP: f64 = 0.005;

/// Largest lowering (m) of an unreachable CoM target before the tick fails.
pub const IK_REACH_MAX: f64 = 0.03;

/// The control block: owns the planner and the IK workspace; `tick` writes joint
/// references into a caller's buffer. A clone continues from the same state (to try a
/// tick two ways).
#[derive(Clone, Debug)]
pub struct Controller<const N: usize> {
    /// The planner (boxed: a plan of many phases is large, and a controller held inline
    /// on a thread's stack overflowed its default 2 MB).
    pub planner: Box<Planner<N>>,
    gains: ControlGains,
    data: KinematicsData,
    base: Vector3<f64>,
    correction: [f64; 2],
    /// The same plan run without corrections: the reference the ZMP stabilizer returns to.
    nominal: Box<Planner<N>>,
    /// The stance sole's yaw (rad) when it was first loaded in the current support phase.
    stance_yaw: Option<f64>,
    /// Ground-force control's CoM height offset, m.
    force_dz: f64,
    /// The joint references before this tick's IK (each retry's initial guess), rad.
    q_start: Vec<f64>,
    /// The posture with the smallest IK residual found so far in this tick (rad) and its
    /// base position (m).
    q_best: Vec<f64>,
    base_best: Vector3<f64>,
    /// Consecutive ticks commanded out of budget beyond [`IK_SATURATION_TOL`].
    far_ticks: u32,
    /// Each swing sole's planned height last tick, m (`None` on the stance foot).
    swing_ref: [Option<f64>; 2],
    /// The CoM height offset (m) from this support phase's touchdown to its lift-off, and
    /// the time since touchdown (s).
    touchdown_offset: Option<(Quintic, f64)>,
    /// The torso's yaw offset from the plan's heading over a support, rad (from the
    /// measured yaw at touchdown to 0 by lift-off), and the time into it, s.
    yaw_offset: Option<(Quintic, f64)>,
    /// The rate (m/s) of this tick's touchdown blend.
    com_rate_offset: f64,
    /// The plan's whole-body ZMP feed-forward, when it has one.
    feedforward: Option<Feedforward>,
    /// The balanced torso's orientation per tick, when the plan has one (else upright).
    attitude: Option<Attitude>,
    /// The sequencer designing the plan while it runs ([`crate::task::Config::live`]).
    gait: Option<Box<CommandedGait>>,
    /// The foot torque control's integrated ankle torques (the leg's last two joints), N·m.
    ankle_int: [f64; 2],
    /// The stand's foot torque control's integrals, per leg and ankle joint.
    stand_ankle_int: [[f64; 2]; 2],
    /// The stand's load split: left sole's height less the right's offset, m
    /// ([`StandSplit`]).
    split_dz: f64,
    /// The angular-trajectory stabilizer's integral of the tilt error (tan θ · 1, support
    /// axes; see [`AngularStabilizer`]).
    tilt_int: [f64; 2],
    /// Whether the support running is designed to start and end with the CoM horizontally
    /// at rest (its orbit target's touchdown and lift-off velocities zero: a commanded
    /// gait's one-leg balance, a jump's or a hop's support):
    /// [`ControlGains::rest_angular`] and [`ControlGains::rest_foot`] act, not
    /// [`ControlGains::angular`] and [`ControlGains::foot`].
    to_rest: bool,
    /// Time since this support phase's touchdown, s (infinite in the first, which starts
    /// on the ground).
    since_touchdown: f64,
    /// Whether each foot has been read unloaded in the current flight (a touchdown on
    /// contact needs the foot to have left the ground).
    unloaded_in_flight: [bool; 2],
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
            planner: Box::new(planner),
            gains,
            data: KinematicsData::new(model),
            base,
            correction: [0.0; 2],
            nominal: Box::new(planner),
            stance_yaw: None,
            force_dz: 0.0,
            q_start: vec![0.0; model.nq],
            q_best: vec![0.0; model.nq],
            base_best: base,
            far_ticks: 0,
            swing_ref: [None; 2],
            touchdown_offset: None,
            yaw_offset: None,
            com_rate_offset: 0.0,
            feedforward: None,
            attitude: None,
            gait: None,
            ankle_int: [0.0; 2],
            stand_ankle_int: [[0.0; 2]; 2],
            split_dz: 0.0,
            tilt_int: [0.0; 2],
            to_rest: false,
            since_touchdown: f64::INFINITY,
            unloaded_in_flight: [false; 2],
        }
    }

    /// This controller with the balanced torso's orientation per tick (see
    /// [`crate::momentum::balanced_attitude`]): the support control commands its roll and
    /// pitch instead of upright (with the same compliance about it).
    pub fn with_attitude(mut self, attitude: Option<Attitude>) -> Self {
        self.attitude = attitude;
        self
    }

    /// This controller with its plan designed while it runs by `gait` (see
    /// [`crate::commanded`]; primed on this controller's planner with
    /// [`CommandedGait::prime`]), its phases appended each tick, the torso balanced from
    /// it (instead of an attitude table).
    pub fn with_commanded(mut self, gait: CommandedGait) -> Self {
        self.gait = Some(Box::new(gait));
        self
    }

    /// Ask the live gait for `command` (see [`crate::commanded`]).
    pub fn command(&mut self, command: GaitCommand) -> Result<(), GaitCommandError> {
        match self.gait.as_mut() {
            Some(g) => g.command(command).map_err(GaitCommandError::Rejected),
            None => Err(GaitCommandError::NotLive),
        }
    }

    /// The phase of the plan's current sample.
    pub fn current_phase(&self) -> Option<PhaseLabel> {
        self.planner.current().phase
    }

    /// The live gait, if the plan is designed while it runs.
    pub fn commanded(&self) -> Option<&CommandedGait> {
        self.gait.as_deref()
    }

    /// This controller with the ZMP shift of the plan's whole-body motion: the ZMP
    /// stabilizer's reference and [`Command::zmp_shift`] carry it (see
    /// [`crate::momentum`]).
    pub fn with_feedforward(mut self, feedforward: Option<Feedforward>) -> Self {
        self.feedforward = feedforward;
        self
    }

    /// The whole-body ZMP shift of the plan's sample of tick `tick`, m (zero without one).
    fn zmp_shift(&self, tick: u64) -> [f64; 2] {
        self.feedforward.as_ref().map_or([0.0; 2], |f| f.at(tick))
    }

    /// The IK target of a planner sample plus a CoM offset (world, m).
    pub fn target(sample: &Sample, com_offset: [f64; 2]) -> IkTarget {
        IkTarget {
            com: Vector3::new(
                sample.com.p[0] + com_offset[0],
                sample.com.p[1] + com_offset[1],
                sample.com.p[2],
            ),
            base_rotation: about_z(sample.heading),
            soles: [0, 1].map(|f| {
                let p = sample.feet[f];
                Isometry3::from_parts(
                    Translation3::new(p[0], p[1], p[2]),
                    about_z(sample.feet_yaw[f]),
                )
            }),
        }
    }

    /// The torso's target in support and standing: towards the plan's roll and pitch
    /// (upright, or the balanced torso's at plan tick `tick`: [`crate::task::Torso`]) and
    /// the plan's heading `heading` (rad, world z), keeping a share of its measured
    /// deviation ([`ControlGains::torso_compliance`]); roll and pitch about the heading's
    /// axes.
    fn torso_target(&self, feedback: &Feedback, tick: u64, heading: f64) -> UnitQuaternion<f64> {
        let keep = self.gains.torso_compliance.clamp(0.0, 1.0);
        let h = about_z(heading);
        let (roll, pitch, _) = (h.inverse() * feedback.base_rotation).euler_angles();
        let table = self.attitude.as_ref().map(|a| a.at(tick));
        let live = self.gait.as_ref().and_then(|g| g.torso(tick));
        let (roll0, pitch0) = live.or(table).map_or((0.0, 0.0), |a| {
            let (r, p, _) = (h.inverse() * a * h).euler_angles();
            (r, p)
        });
        h * UnitQuaternion::from_euler_angles(
            roll0 + keep * (roll - roll0),
            pitch0 + keep * (pitch - pitch0),
            0.0,
        )
    }

    /// The origin of a sample's ZMP frame (world, m): a support's planned foothold, a
    /// stand's point between the feet (the CoM less its position in that frame); `None`
    /// in flight.
    fn zmp_origin(s: &Sample) -> Option<[f64; 3]> {
        match (s.support_foot, s.com_support) {
            (Some(f), _) => Some(s.feet[f.index()]),
            (None, Some(rel)) if s.zmp.is_some() => Some([0, 1, 2].map(|i| s.com.p[i] - rel.p[i])),
            _ => None,
        }
    }

    /// The foot torque control's ankle torques of stance leg `leg` (see
    /// [`FootTorqueControl`]), added to `tau`: the commanded ZMP `zmp` (about the sole
    /// centre, world axes, m) against the measured centre of pressure. Uses the posture's
    /// forward kinematics in `self.data`.
    fn foot_torque(
        &mut self,
        model: &RobotModel,
        feedback: &Feedback,
        leg: usize,
        zmp: [f64; 2],
        dt: f64,
        tau: &mut [f64],
    ) {
        let g = if self.to_rest {
            self.gains.rest_foot
        } else {
            self.gains.foot
        };
        let Some(l) = model.legs.get(leg) else { return };
        let cop = feedback.foot_cop.get(leg).copied().flatten();
        let fz = feedback.foot_force.get(leg).copied().unwrap_or(0.0);
        let active = g.rate > 0.0 && self.since_touchdown >= g.after_touchdown;
        let (Some(cop), true) = (cop, active && fz > 0.0) else {
            self.ankle_int = [0.0; 2];
            return;
        };
        let sole = self.data.link_poses[l.foot_link] * l.sole_in_foot();
        // The commanded ZMP and the torque on the foot that moves the CoP onto it (sole
        // frame: a torque τ_y on the foot moves the CoP by τ_y / F_z forward, τ_x by
        // −τ_x / F_z to the left).
        let d = sole.rotation.inverse() * Vector3::new(zmp[0], zmp[1], 0.0);
        let (ex, ey) = (d.x - cop[0], d.y - cop[1]);
        let want = sole.rotation * Vector3::new(-fz * ey, fz * ex, 0.0);
        // Within the servo's torque (it clamps the feedforward there anyway). The integral
        // makes up the servo's own position error as well as the CoP's, so it is not
        // bounded by the sole: bounded at F_z times 0.5, 1 or 2 sole lengths, the shipped
        // robot's jump tracked its ZMP to 18.1, 15.8 and 14.1 mm against 12.9 unbounded.
        ankle_integrate(
            model,
            &self.data,
            l,
            &want,
            &g,
            dt,
            &mut self.ankle_int,
            tau,
        );
    }

    /// The foot torque control of a stand: both loaded feet's ankles move their centres of
    /// pressure by `shift` (world x-y, m: the stand's target ZMP less the measured one), so
    /// the two feet's ZMP moves by it, with [`ControlGains::rest_foot`]'s rate, leak and
    /// limit.
    fn stand_foot_torque(
        &mut self,
        model: &RobotModel,
        feedback: &Feedback,
        shift: [f64; 2],
        dt: f64,
        tau: &mut [f64],
    ) {
        let g = self.gains.rest_foot;
        for (leg, l) in model.legs.iter().enumerate().take(2) {
            let fz = feedback.foot_force.get(leg).copied().unwrap_or(0.0);
            let cop = feedback.foot_cop.get(leg).copied().flatten();
            if !(g.rate > 0.0 && fz >= FOOT_LOADED_FORCE && cop.is_some()) {
                self.stand_ankle_int[leg] = [0.0; 2];
                continue;
            }
            let sole = self.data.link_poses[l.foot_link] * l.sole_in_foot();
            let d = sole.rotation.inverse() * Vector3::new(shift[0], shift[1], 0.0);
            let want = sole.rotation * Vector3::new(-fz * d.y, fz * d.x, 0.0);
            let int = &mut self.stand_ankle_int[leg];
            ankle_integrate(model, &self.data, l, &want, &g, dt, int, tau);
        }
    }

    /// The stand's load split ([`StandSplit`]): updates `split_dz` from this tick's feet
    /// forces against the split that puts their ZMP at `target` (world x-y, m) between the
    /// real soles, the legs' stiffness from the posture in `self.data`.
    fn stand_split(&mut self, model: &RobotModel, feedback: &Feedback, target: [f64; 2], dt: f64) {
        let g = self.gains.stand_split;
        let [fl, fr] = feedback.foot_force;
        let (pl, pr) = (
            feedback.soles[0].translation.vector,
            feedback.soles[1].translation.vector,
        );
        let d = [pr.x - pl.x, pr.y - pl.y];
        let len2 = d[0] * d[0] + d[1] * d[1];
        let k = (0..2)
            .map(|leg| leg_vertical_stiffness(model, &self.data, leg, g.servo_kp))
            .sum::<f64>();
        if !(g.time_constant > 0.0 && len2 > 0.0 && k > 0.0 && fl >= 0.0 && fr >= 0.0) {
            return self.leak_split(dt);
        }
        // The right foot's share of the weight that puts the ZMP at the target.
        let right =
            (((target[0] - pl.x) * d[0] + (target[1] - pl.y) * d[1]) / len2).clamp(0.0, 1.0);
        let e = (fl - fr) - (fl + fr) * (1.0 - 2.0 * right);
        // Δz moves (fl − fr) by −(k_l + k_r) Δz / 2.
        let dz = self.split_dz + dt * 2.0 * e / (k * g.time_constant)
            - dt / g.leak.max(dt) * self.split_dz;
        if dz.is_finite() {
            self.split_dz = dz.clamp(-g.limit, g.limit);
        }
    }

    /// A stand's target ZMP (world x-y, m): the plan's, moved by the DCM feedback of a
    /// support at rest ([`Self::dcm_target`]); `None` for a sample without a ZMP or a CoM
    /// relative to its stand.
    fn stand_target(&self, s: &Sample, feedback: &Feedback) -> Option<[f64; 2]> {
        let (z, rel) = (s.zmp?, s.com_support?);
        let o = [s.com.p[0] - rel.p[0], s.com.p[1] - rel.p[1]];
        let ground = s.com.p[2] - rel.p[2];
        Some(self.dcm_target(s, feedback, ground, [o[0] + z[0], o[1] + z[1]]))
    }

    /// `split_dz` leaking away over [`StandSplit::leak`].
    fn leak_split(&mut self, dt: f64) {
        let leak = self.gains.stand_split.leak.max(dt);
        self.split_dz -= (dt / leak).min(1.0) * self.split_dz;
    }

    /// The foot torque control's target in a support at rest ([`ControlGains::rest_dcm_gain`]):
    /// the plan's ZMP `zmp` (about the sole centre, world axes, m) moved by the gain times
    /// the measured divergent component of motion's error, `ξ = c + ċ / ω`, `ω = √(g / z)`
    /// at the planned height above the ground at `ground` (m).
    fn dcm_target(&self, s: &Sample, feedback: &Feedback, ground: f64, zmp: [f64; 2]) -> [f64; 2] {
        let k = self.gains.rest_dcm_gain;
        let z = s.com.p[2] - ground;
        let g = self.planner.body().gravity();
        if !(k > 0.0 && z > 0.0 && g > 0.0) {
            return zmp;
        }
        let w = (g / z).sqrt();
        let mut out = zmp;
        for (i, o) in out.iter_mut().enumerate() {
            let xi = feedback.com[i] + feedback.com_velocity[i] / w;
            let xi_ref = s.com.p[i] + s.com.v[i] / w;
            let v = *o + k * (xi - xi_ref);
            if v.is_finite() {
                *o = v;
            }
        }
        out
    }

    /// The measured CoM state to restart a flight just entered from, and the foothold shift
    /// (world x-y, m) of [`ControlGains::liftoff_placement`]; `None` when it does not apply
    /// (off, not a periodic gait's lift-off this tick).
    fn liftoff_shift(
        &self,
        cur: &Sample,
        s: &Sample,
        feedback: &Feedback,
    ) -> Option<(ezr_core::spherical::Cartesian, [f64; 2])> {
        use ezr_core::plan::{PhaseKind, PhaseLabel};
        if !self.gains.liftoff_placement
            || cur.phase != Some(PhaseLabel::Support)
            || s.phase != Some(PhaseLabel::Flight)
        {
            return None;
        }
        let plan = self.planner.plan();
        let flight = plan.phase(s.phase_index)?.duration();
        let Some(PhaseKind::Support {
            foothold,
            phase: sp,
            ..
        }) = plan.phase(s.phase_index + 1).map(|p| &p.kind)
        else {
            return None;
        };
        let orbit = sp.orbit()?;
        let dt = plan.dt();
        let g = self.planner.body().gravity();
        let v = feedback.com_velocity;
        let com = ezr_core::spherical::Cartesian {
            p: [0, 1, 2].map(|i| feedback.com[i] + v[i] * dt),
            v: [v[0], v[1], v[2] - g * dt],
            a: [0.0, 0.0, -g],
        };
        // The orbit is in the support's heading frame.
        let h = sp.heading();
        let rel = rotate(h, orbit.placement(rotate(-h, [v[0], v[1]])));
        let shift = [0, 1].map(|i| com.p[i] + v[i] * flight - rel[i] - foothold[i]);
        shift.iter().all(|x| x.is_finite()).then_some((com, shift))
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
        for (field, ok) in [
            ("com", feedback.com.iter().all(|v| v.is_finite())),
            (
                "com_velocity",
                feedback.com_velocity.iter().all(|v| v.is_finite()),
            ),
            (
                "foot_force",
                feedback.foot_force.iter().all(|v| v.is_finite()),
            ),
        ] {
            if !ok {
                return Err(ControlError::NonFinite { field });
            }
        }
        if let Some(g) = self.gait.as_mut() {
            g.feed(model, &mut self.planner, &mut self.nominal)
                .map_err(|e| ControlError::Gait(Box::new(e)))?;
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
        // ZMP stabilizer (support and standing): reference − measured, in the ZMP's frame.
        let mut corr = [0.0; 2];
        if let (Some(o), Some(zref), Some(zm)) = (Self::zmp_origin(&cur), cur.zmp, feedback.zmp) {
            if !zm.iter().all(|v| v.is_finite()) {
                return Err(ControlError::NonFinite { field: "zmp" });
            }
            // The ZMP the planned whole-body motion has (see `crate::momentum`).
            let shift = self.zmp_shift(cur.tick);
            let zref = [zref[0] + shift[0], zref[1] + shift[1]];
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
        // Touchdown of a periodic gait: the support phase starts from the measured CoM
        // position (relative to the real stance sole, mapped onto the planned foothold), so
        // that the planner's stride-to-stride correction acts on the robot's deviation.
        // Without it the robot fell behind a plan that stayed on its orbit, 2-3 cm per
        // stride. The velocity stays the plan's: differenced through the touchdown impact,
        // the measured one is no estimate (with it the run fell in four strides). The
        // planner enters the phase once, from that state (`advance_with`); the uncorrected
        // plan restarts from the same state.
        // Touchdown on contact: a landing foot that was seen unloaded in this flight and is
        // loaded again before the flight's planned end ends it now (in its last quarter;
        // earlier a contact is no landing), for the plan and its uncorrected copy alike. A
        // force reading that never fell (a foot that did not leave, a stuck sensor) ends
        // nothing.
        if cur.phase == Some(ezr_core::plan::PhaseLabel::Flight) {
            let quarter = self.planner.plan().phase_ticks(cur.phase_index) / 4;
            for f in [ezr_core::plan::Foot::Left, ezr_core::plan::Foot::Right] {
                let loaded = feedback.foot_force[f.index()] >= FOOT_LOADED_FORCE;
                if !loaded {
                    self.unloaded_in_flight[f.index()] = true;
                } else if self.gains.touchdown_on_contact
                    && self.unloaded_in_flight[f.index()]
                    && self.planner.end_flight_early(f, quarter) > 0
                {
                    self.nominal.end_flight_early(f, quarter);
                }
            }
        } else {
            self.unloaded_in_flight = [false; 2];
        }
        let reset = self.gains.touchdown_reset;
        let dt = self.planner.plan().dt();
        let mut restart: Option<ezr_core::spherical::Cartesian> = None;
        let mut s = *self
            .planner
            .advance_with(corr, &mut |td| {
                // Only a touchdown proper: a support entered from a stand (the shift onto a
                // foot before a push-off or a jump) has no landing to correct, and restarted
                // from the measured CoM the commanded jump's lift phase started 2.4 cm off
                // its design, more than the sole's ZMP could bring back.
                if !(reset && td.periodic && td.after_flight) {
                    return None;
                }
                let real = feedback.soles[td.foot.index()].translation;
                restart = Some(ezr_core::spherical::Cartesian {
                    p: [0, 1, 2].map(|i| {
                        feedback.com[i] + td.com.v[i] * dt - real.vector[i] + td.foothold[i]
                    }),
                    v: td.com.v,
                    a: [0.0; 3],
                });
                restart
            })
            .map_err(ControlError::Plan)?;
        let mut plan = *self
            .nominal
            .advance_with([0.0; 2], &mut |_| restart)
            .map_err(ControlError::Plan)?;
        // Lift-off of a periodic gait: the flight restarts from the measured CoM state and
        // the footholds move so that the CoM lands where the next support wants it for the
        // velocity the robot flies with (see `ControlGains::liftoff_placement`).
        if let Some((com, shift)) = self.liftoff_shift(&cur, &s, feedback) {
            if let Ok(true) = self.planner.restart_flight(&com, shift) {
                if let Some(g) = self.gait.as_mut() {
                    g.note_shift(shift);
                }
                // The uncorrected plan flies the same state; should its landing not plan
                // (its feet differ from the corrected plan's by the stabilizer's offsets),
                // it keeps its planned flight.
                let _ = self.nominal.restart_flight(&com, shift);
                s = *self.planner.current();
                plan = *self.nominal.current();
            }
        }
        // Touchdown re-shoot: the support phase's height re-planned from the robot's real
        // height above its sole and its vertical speed (a foot that met the ground early has
        // already braked the body; vertically the measured speed is what the leg has to take
        // up, impact included), back on the plan by the end of the phase's first height
        // segment (the landing's crouch), for the plan and its uncorrected copy alike. The
        // ZMP is then resolved with the height the robot is commanded. A height the phase
        // cannot take (a pull) keeps the plan, and the command is re-shot instead.
        let mut reshot = false;
        if let (true, true, Some(f)) = (
            self.gains.touchdown_reshoot,
            cur.phase != s.phase,
            s.support_foot,
        ) {
            let sole_z = feedback.soles[f.index()].translation.z;
            let start = Boundary::new(
                feedback.com[2] - sole_z,
                feedback.com_velocity[2],
                s.com.a[2],
            );
            if let Ok(true) = self.planner.reshoot_touchdown(start) {
                let _ = self.nominal.reshoot_touchdown(start);
                s = *self.planner.current();
                plan = *self.nominal.current();
                reshot = true;
            }
        }
        // Angular-trajectory stabilizer (support only): in tilt coordinates about the planned
        // foothold. Measured about the real stance sole instead, the jump drifted back 2.2 cm
        // per jump instead of 0.9 and the run fell: about the foothold the stabilizer also
        // holds the robot near where the plan puts it.
        let mut off = [0.0; 2];
        if cur.phase_index != s.phase_index {
            self.to_rest = match self.planner.plan().phase(s.phase_index).map(|p| &p.kind) {
                Some(ezr_core::plan::PhaseKind::Support { phase, .. }) => {
                    phase.orbit().is_some_and(|o| {
                        [o.touchdown[2], o.touchdown[3], o.liftoff[2], o.liftoff[3]]
                            .iter()
                            .all(|v| v.abs() < 1e-9)
                    })
                }
                _ => false,
            };
        }
        // About the stance foothold, or a stand's origin (the CoM less its support-frame
        // position).
        let origin = match (s.support_foot, s.phase, s.com_support) {
            (Some(f), _, _) => Some(s.feet[f.index()]),
            (None, Some(PhaseLabel::Stand), Some(rel)) => Some([
                s.com.p[0] - rel.p[0],
                s.com.p[1] - rel.p[1],
                s.com.p[2] - rel.p[2],
            ]),
            _ => None,
        };
        if let Some(o) = origin {
            let z_ref = s.com.p[2] - o[2];
            let z_meas = feedback.com[2] - o[2];
            if z_ref > 0.0 && z_meas > 0.0 {
                let g = if s.support_foot.is_none() || self.to_rest {
                    self.gains.rest_angular
                } else {
                    self.gains.angular
                };
                let ti = g.integral_time;
                let ki = if g.gain > 0.0 && ti > 0.0 && ti.is_finite() {
                    dt / ti
                } else {
                    0.0
                };
                for i in 0..2 {
                    let t_ref = (s.com.p[i] - o[i]) / z_ref;
                    let t_meas = (feedback.com[i] - o[i]) / z_meas;
                    let e = t_ref - t_meas;
                    if ki > 0.0 {
                        let cap = g.limit / g.gain;
                        self.tilt_int[i] = (self.tilt_int[i] + ki * e).clamp(-cap, cap);
                    }
                    off[i] = z_ref * (g.gain * (e + self.tilt_int[i])).clamp(-g.limit, g.limit);
                }
            }
        }
        let mut target = Self::target(&s, off);
        if cur.phase != s.phase {
            self.stance_yaw = None;
            self.ankle_int = [0.0; 2];
            if s.support_foot.is_some() {
                self.force_dz = 0.0;
                self.since_touchdown = 0.0;
            }
        } else {
            self.since_touchdown += dt;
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
            if self.stance_yaw.is_none() && feedback.foot_force[f.index()] >= FOOT_LOADED_FORCE {
                self.stance_yaw = Some(measured_yaw);
            }
            let yaw = self.stance_yaw.unwrap_or(measured_yaw);
            let dt = self.planner.plan().dt();
            // Ground-force control: the leg yields to a force above the plan.
            let fc = self.gains.force;
            let f_err = feedback.foot_force[0] + feedback.foot_force[1] - s.grf_z;
            let decay = (dt / fc.time_constant.max(dt)).min(1.0);
            let m = self.planner.body().mass();
            self.force_dz = (self.force_dz - dt * fc.rate * f_err / m - decay * self.force_dz)
                .clamp(-fc.limit, fc.limit);
            // Touchdown: the commanded height starts from the robot's real height and
            // vertical speed (relative to its sole; vertically the measured speed is what
            // the leg has to take up, impact included) and returns to the plan by lift-off along
            // a quintic that ends at rest, so the lift-off state, hence the flight, stays the
            // plan's. A foot that met the ground early has already braked the body, and a
            // plan still falling at free-fall speed pulled the leg up and the foot off the
            // ground for 10-30 ms.
            if cur.phase != s.phase {
                let e0 = (feedback.com[2] - real.translation.z) - (s.com.p[2] - planned[2]);
                let ed0 = feedback.com_velocity[2] - s.com.v[2];
                let ts = self
                    .planner
                    .plan()
                    .phase(s.phase_index)
                    .map_or(0.0, |p| p.duration());
                // A turning support: the torso's heading from where it is at touchdown to
                // the plan's by lift-off (snapping to a heading the flight did not keep
                // twisted the lightly loaded sole on the ground and the run fell in its
                // turn; on the straight gaits it costs: the jump's ZMP error RMS 4.7 →
                // 5.6 mm, so they keep snapping to their constant heading).
                let turning = self
                    .planner
                    .plan()
                    .phase(s.phase_index)
                    .and_then(|p| p.kind.support())
                    .is_some_and(|(sp, _)| sp.yaw_rate() != 0.0);
                let (_, _, measured) = feedback.base_rotation.euler_angles();
                let dy = wrap(measured - s.heading);
                self.yaw_offset = turning
                    .then(|| {
                        Quintic::new(ts, Boundary::new(dy, 0.0, 0.0), Boundary::rest(0.0)).ok()
                    })
                    .flatten()
                    .map(|q| (q, 0.0));
                self.touchdown_offset = match (self.gains.touchdown_reshoot, reshot) {
                    (true, false) => {
                        Quintic::new(ts, Boundary::new(e0, ed0, 0.0), Boundary::rest(0.0))
                            .ok()
                            .map(|q| (q, 0.0))
                    }
                    _ => None,
                };
            }
            let mut blend = (0.0, 0.0);
            if let Some(b) = blend_step(&mut self.touchdown_offset, dt) {
                blend = (b.p, b.v);
            }
            self.com_rate_offset = blend.1;
            let shift = real.translation.vector - Vector3::new(planned[0], planned[1], planned[2]);
            target.com += Vector3::new(shift.x, shift.y, self.force_dz + blend.0);
            target.soles[f.index()] = Isometry3::from_parts(real.translation, about_z(yaw));
            let o = f.other().index();
            target.soles[o].translation.vector += Vector3::new(shift.x, shift.y, 0.0);
            // The free sole at its planned heading relative to the stance sole's.
            let turn = s.feet_yaw[o] - s.feet_yaw[f.index()];
            target.soles[o].rotation = about_z(yaw + turn);
            // Stance: bring the torso back to the world heading (the hip yaw joint absorbs
            // the foot's yaw).
            // The torso towards the plan's roll and pitch (upright, or the balanced torso's:
            // `Torso`) and the world heading, keeping a share of its measured deviation
            // (see `ControlGains::torso_compliance`).
            let mut heading = s.heading;
            if let Some(b) = blend_step(&mut self.yaw_offset, dt) {
                heading += b.p;
            }
            target.base_rotation = self.torso_target(feedback, s.tick, heading);
            // Planned support but the foot has not touched down yet (the robot flew higher
            // or longer than planned): reach for the ground under the real CoM instead of
            // pulling the foot up into the planned absorption. Once down, it counts as down
            // for the rest of the phase: switching on each tick's load made the leg stretch
            // and retract on alternate ticks, a contact chatter at half the control rate.
            if self.stance_yaw.is_none() {
                target.com.z = target.com.z.max(feedback.com[2]);
            }
        } else if s.phase == Some(ezr_core::plan::PhaseLabel::Stand) {
            // Standing on both feet: the CoM and the flat feet where planned (world
            // heading), the torso as in support. (Handled as a flight, as it was before
            // stands existed, the CoM target followed the measured height down: a standing
            // robot sank 25 cm in a second.)
            target.base_rotation = self.torso_target(feedback, s.tick, s.heading);
            match self.stand_target(&s, feedback) {
                Some(t) => self.stand_split(model, feedback, t, dt),
                None => self.leak_split(dt),
            }
        } else {
            // Flight: the base attitude is free. Solve with the measured one so that the
            // feet are commanded level, and let the feet follow the base's yaw: commanding a
            // world yaw would spin the body the other way (angular momentum is conserved).
            // The CoM height is the measured one: the legs cannot move the CoM in the air,
            // and solving for the planned height put the landing foot as far below its
            // planned height as the robot flew below its plan (a few mm after a weak
            // push-off), so it met the ground tens of ms early. Horizontally likewise with
            // `land_on_foothold`: the feet go to their planned world footholds from where
            // the body really is (without it, where planned relative to the body).
            let ahead = |i: usize| feedback.com[i] + feedback.com_velocity[i] * dt;
            target.com.z = ahead(2);
            if self.gains.land_on_foothold {
                target.com.x = ahead(0);
                target.com.y = ahead(1);
            }
            // A turning plan's soles keep their planned heading relative to the body's (a
            // foot landing on a turning support at its planned world heading made the
            // run fall in its turn at 0.3 rad/s).
            let (_, _, yaw) = feedback.base_rotation.euler_angles();
            target.base_rotation = feedback.base_rotation;
            for (f, sole) in target.soles.iter_mut().enumerate() {
                let turn = s.feet_yaw[f] - s.heading;
                sole.rotation = about_z(yaw + turn);
            }
        }
        // The stand's load split (see `StandSplit`), leaking away outside stands; the
        // stance sole stays where it is.
        if s.phase != Some(ezr_core::plan::PhaseLabel::Stand) {
            self.leak_split(dt);
        }
        for (leg, sign) in [(0, 0.5), (1, -0.5)] {
            if s.support_foot.map(|f| f.index()) != Some(leg) {
                target.soles[leg].translation.z += sign * self.split_dz;
            }
        }
        // Swing feet: the servos lag a leg that accelerates (a few mm at the foot, enough to
        // meet the ground 10-20 ms early); the height error measured last tick is added to
        // the target, `swing_feedback` times.
        let k = self.gains.swing_feedback;
        for leg in 0..2 {
            if s.support_foot.map(|f| f.index()) == Some(leg) {
                self.swing_ref[leg] = None;
                continue;
            }
            let planned = target.soles[leg].translation.z;
            if let Some(prev) = self.swing_ref[leg] {
                let e = prev - feedback.soles[leg].translation.z;
                target.soles[leg].translation.z += k * e;
            }
            self.swing_ref[leg] = Some(planned);
        }
        // A target out of reach (a leg at full stretch at lift-off, or a trailing foot still
        // planned on the ground while the body rises faster than planned) is reached with
        // the CoM lowered, in steps of `IK_REACH_STEP` up to `IK_REACH_MAX`: the stretched
        // leg then stays stretched, as a real one would. A target a hair out of reach keeps
        // the closest posture the damped Newton reached. Every solve of the tick, retries
        // included, draws on one budget (`ControlGains::ik_budget`); each retry starts again
        // from the last tick's posture. When the budget runs out, the posture with the
        // smallest residual of the tick is commanded and the tick says so. Only a target still out of reach with the CoM lowered by
        // `IK_REACH_MAX` is an error.
        self.q_start.copy_from_slice(q);
        let start_base = self.base;
        let mut budget = self.gains.ik_budget;
        let mut lowered = 0.0;
        let mut best = f64::INFINITY;
        let mut exhausted = false;
        let residual;
        let mut best_z = target.com.z;
        let ik_saturated = loop {
            let out = solve_within(
                model,
                &mut self.data,
                &target,
                &mut self.base,
                q,
                &mut budget,
            );
            let spent = budget.iterations == 0 || budget.factorizations == 0;
            let (r, e) = match out {
                Ok(sol) => {
                    residual = sol.residual;
                    break lowered > 0.0;
                }
                Err(IkError::NonFinite { .. }) => return Err(ControlError::Ik(out.unwrap_err())),
                Err(e @ IkError::NotConverged { residual: r, .. }) => (r, e),
                Err(e @ IkError::JointLimit { residual: r, .. }) => (r, e),
            };
            // A residual that is not a number is never the best.
            if r < best {
                best = r;
                best_z = target.com.z;
                self.q_best.copy_from_slice(q);
                self.base_best = self.base;
            }
            let close = matches!(e, IkError::NotConverged { .. }) && r < IK_SATURATION_TOL;
            if close || spent {
                // A hair out of reach, or out of budget: command the best posture of the
                // tick (`data` then holds its forward kinematics, for the rates below).
                if !(r <= best) {
                    q.copy_from_slice(&self.q_best);
                    self.base = self.base_best;
                    target.com.z = best_z;
                    let pose = Isometry3::from_parts(self.base.into(), target.base_rotation);
                    forward(model, &mut self.data, &pose, q);
                }
                if !best.is_finite() {
                    return Err(ControlError::Ik(e));
                }
                exhausted = spent;
                residual = best;
                break true;
            }
            if lowered >= IK_REACH_MAX - 1e-12 {
                return Err(ControlError::Ik(e));
            }
            lowered += IK_REACH_STEP;
            target.com.z -= IK_REACH_STEP;
            q.copy_from_slice(&self.q_start);
            self.base = start_base;
        };
        // A posture far from its target (beyond the saturation tolerance) commanded tick
        // after tick because the budget ran out: the target is out of reach, as a failed
        // solve used to say. A few such ticks are bridged; IK_FAR_TICKS in a row fail.
        if exhausted && residual >= IK_SATURATION_TOL {
            self.far_ticks = self.far_ticks.saturating_add(1);
            if self.far_ticks >= IK_FAR_TICKS {
                return Err(ControlError::Ik(IkError::NotConverged {
                    residual,
                    iterations: self.gains.ik_budget.iterations - budget.iterations,
                }));
            }
        } else {
            self.far_ticks = 0;
        }
        let ik_iterations = self.gains.ik_budget.iterations - budget.iterations;
        let ik_factorizations = self.gains.ik_budget.factorizations - budget.factorizations;
        let v = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
        let mut velocity = IkVelocity {
            com: v(s.com.v),
            soles: [v(s.feet_velocity[0]), v(s.feet_velocity[1])],
            base_angular: Vector3::zeros(),
        };
        if let Some(f) = s.support_foot {
            velocity.soles[f.index()] = Vector3::zeros();
            velocity.com.z += self.com_rate_offset;
        }
        // `solve` left the forward kinematics of (self.base, q) in `self.data`.
        rates_after_solve(model, &self.data, &target, &velocity, qd).map_err(ControlError::Ik)?;
        tau.iter_mut().for_each(|t| *t = 0.0);
        if let (Some(f), Some(z)) = (s.support_foot, s.zmp) {
            if self.stance_yaw.is_some() {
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
                let z = if self.to_rest {
                    self.dcm_target(&s, feedback, s.feet[f.index()][2], z)
                } else {
                    z
                };
                self.foot_torque(model, feedback, f.index(), z, dt, tau);
            }
        }
        let stand = (s.phase == Some(PhaseLabel::Stand))
            .then(|| self.stand_target(&s, feedback))
            .flatten();
        match (stand, feedback.zmp) {
            (Some(t), Some(zm)) => {
                self.stand_foot_torque(model, feedback, [t[0] - zm[0], t[1] - zm[1]], dt, tau);
            }
            _ => self.stand_ankle_int = [[0.0; 2]; 2],
        }
        Ok(Command {
            sample: s,
            zmp_shift: self.zmp_shift(plan.tick),
            plan,
            com_target: [target.com.x, target.com.y, target.com.z],
            zmp_correction: corr,
            ik_saturated,
            ik_budget_exhausted: exhausted,
            ik_residual: residual,
            ik_iterations,
            ik_factorizations,
        })
    }
}

/// This tick of a blend over a support (a quintic from a touchdown's measured offset to
/// rest, and the time into it): its value, and the time moved on by `dt`.
fn blend_step(blend: &mut Option<(Quintic, f64)>, dt: f64) -> Option<Boundary> {
    let (q, t) = blend.as_mut()?;
    let b = q.eval(t.min(q.duration()));
    *t += dt;
    Some(b)
}

/// A rotation by `psi` rad about world z (the identity, exactly, at 0).
fn about_z(psi: f64) -> UnitQuaternion<f64> {
    if psi == 0.0 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_euler_angles(0.0, 0.0, psi)
    }
}

/// One tick of a foot torque control's integral on leg `l`'s two ankle joints (the leg's
/// last two): each joint's integral `int` leaks at `g.time_constant`, adds `g.rate · dt`
/// (at most once) of the foot torque `want` (world, N·m) about its axis, stays within
/// ±`g.limit`, and is added to the joint's torque in `tau`. The joint axes from the
/// posture's forward kinematics in `data`.
#[allow(clippy::too_many_arguments)]
fn ankle_integrate(
    model: &RobotModel,
    data: &KinematicsData,
    l: &crate::robot::Leg,
    want: &Vector3<f64>,
    g: &FootTorqueControl,
    dt: f64,
    int: &mut [f64; 2],
    tau: &mut [f64],
) {
    let k = (g.rate * dt).min(1.0);
    let leak = (dt / g.time_constant.max(dt)).min(1.0);
    for (j, &qi) in l.q[4..].iter().enumerate().take(2) {
        let jt = &model.joints[model.q_joints[qi]];
        let Some(axis) = jt.axis else { continue };
        let a = (data.link_poses[jt.parent] * jt.origin).rotation * axis.into_inner();
        int[j] = (int[j] * (1.0 - leak) + k * a.dot(want)).clamp(-g.limit, g.limit);
        if let Some(t) = tau.get_mut(qi) {
            *t += int[j];
        }
    }
}
