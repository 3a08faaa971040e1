//! Scenarios: plan a gait for the robot, run it in physics with the control block in the
//! loop, and measure what the paper measures (flights, ZMP in the sole, torso angles,
//! drift per jump, falls).

use crate::driver::{CommandDigest, DriverError, SimDriver};
use crate::tracking::{Tracking, tracking};
use crate::world::{Measurement, SimError};
use ezr_core::plan::{Foot, PhaseLabel};
use ezr_rt::contact::{AIRBORNE_FORCE, CONTACT_SKIN, FLIGHT_MIN_DURATION, LOADED_SUPPORT_SHARE};
use ezr_rt::control::ControlError;
use ezr_rt::ik::IkError;
use ezr_rt::msg::{LoopState, SafeReason};
use ezr_rt::robot::RobotModel;
use ezr_rt::runlog::LogSink;
use ezr_rt::servo::{Servo, ServoConfig, ServoError};
use ezr_rt::task::TaskError;
use std::fmt;
use std::path::PathBuf;

// The task (gait, robot start, gains) is shared with the real-time loop; its types are
// re-exported here, where the simulation's users have always found them.
pub use ezr_rt::task::{Config, PlannerKind, RunShape, Scenario, Torso};

/// Why a scenario could not run (a fall is not an error: see [`Metrics::fell`]).
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The initial posture is out of the robot's reach.
    InitialPose {
        /// The IK's error.
        error: IkError,
        /// The error with the joint named from the model.
        message: String,
    },
    /// The gait could not be planned for this robot.
    Plan(String),
    /// The plan needs a leg joint beyond its limits or out of the legs' reach: refused
    /// before the physics starts (a [`TaskError::Infeasible`] or
    /// [`TaskError::OutOfReach`]).
    Infeasible(TaskError),
    /// The simulation refused a command.
    Sim(SimError),
    /// The control block refused its buffers (a model inconsistent with itself).
    Control(ControlError),
    /// The MCAP log could not be created or written (the message names the file).
    Log(String),
    /// The servo never started the plan: for [`START_WAIT_TICKS`] ticks the simulated
    /// robot's frames were refused or not at the start posture (within
    /// `ServoConfig::start_tolerance`).
    NotStarted {
        /// The last frame fault, if frames were refused.
        fault: Option<String>,
    },
}

/// Ticks the in-process run waits for the servo to accept the simulated robot's start
/// posture before it gives up ([`ScenarioError::NotStarted`]): the robot is put at the
/// start posture, so the first frame should start the plan.
pub const START_WAIT_TICKS: usize = 100;

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::InitialPose { message, .. } => write!(f, "initial posture: {message}"),
            ScenarioError::Plan(e) => write!(f, "planning: {e}"),
            ScenarioError::Infeasible(e) => write!(f, "{e}"),
            ScenarioError::Sim(e) => write!(f, "simulation: {e}"),
            ScenarioError::Control(e) => write!(f, "control: {e}"),
            ScenarioError::Log(e) => write!(f, "{e}"),
            ScenarioError::NotStarted { fault } => write!(
                f,
                "the servo did not start the plan within {START_WAIT_TICKS} ticks: the \
                 simulated robot was not at the start posture ({})",
                fault.as_deref().unwrap_or("its frames were accepted")
            ),
        }
    }
}
impl std::error::Error for ScenarioError {}

impl From<TaskError> for ScenarioError {
    fn from(e: TaskError) -> Self {
        match e {
            TaskError::InitialPose { error, message } => {
                ScenarioError::InitialPose { error, message }
            }
            TaskError::Plan(e) => ScenarioError::Plan(e),
            e @ (TaskError::Infeasible(_)
            | TaskError::OutOfReach { .. }
            | TaskError::FootBelowGround { .. }) => ScenarioError::Infeasible(e),
        }
    }
}

/// One tick's planned and measured signals (world frame, SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The plan's time, s ([`ezr_core::Sample::t`]): it runs with the simulation's clock
    /// (`measured.t`, offset by the plan's start) but jumps forward over the ticks of a
    /// flight ended early by a touchdown on contact (`ControlGains::touchdown_on_contact`).
    pub t: f64,
    /// Planned phase (support or flight).
    pub phase: Option<PhaseLabel>,
    /// Planned stance foot.
    pub support_foot: Option<Foot>,
    /// Planned stance sole centre (the foothold), m.
    pub stance_sole: Option<[f64; 3]>,
    /// Measured sole centres `[left, right]` (from the simulated foot links, when the
    /// physics was measured), m.
    pub soles: [[f64; 3]; 2],
    /// Measured sole headings `[left, right]` (yaw about world z), rad.
    pub sole_yaw: [f64; 2],
    /// Planned CoM, m: the plan before any feedback moved it (see
    /// [`ezr_rt::msg::PlanTelemetry::com_ref`]).
    pub com_ref: [f64; 3],
    /// Planned ZMP (world), m, before any feedback moved it; `None` in flight.
    pub zmp_ref: Option<[f64; 2]>,
    /// The planned ZMP plus the ZMP stabilizer's correction (what the planner was driven
    /// with, and the whole-body model's shift), world, m; `None` in flight.
    pub zmp_cmd: Option<[f64; 2]>,
    /// The CoM target given to the inverse kinematics, world, m.
    pub com_cmd: [f64; 3],
    /// The planner's CoM as the ZMP stabilizer drove it, world, m (see
    /// [`ezr_rt::msg::PlanTelemetry::com_driven`]).
    pub com_driven: [f64; 3],
    /// Planned sole centres `[left, right]` (before feedback), world, m.
    pub feet_ref: [[f64; 3]; 2],
    /// Planned vertical GRF, N.
    pub grf_ref: f64,
    /// The body's planned heading (yaw about world z), rad.
    pub heading: f64,
    /// Joint references, rad.
    pub q_ref: Vec<f64>,
    /// What the simulation measured.
    pub measured: Measurement,
}

/// The paper's evidence, measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics {
    /// The robot fell (base below half its start height, or torso tilted beyond 35°).
    pub fell: bool,
    /// Flights detected (total vertical GRF below
    /// [`AIRBORNE_FORCE`] for at least [`FLIGHT_MIN_DURATION`]).
    pub flights: usize,
    /// Flights in the whole plan.
    pub flights_planned: usize,
    /// Measured flight durations, s.
    pub flight_durations: Vec<f64>,
    /// Largest |measured − planned| flight duration, s, pairing the detected flights in order
    /// with the planned flights of the simulated span (a run starts in the middle of its
    /// first flight: that one is planned shorter); `None` when their numbers differ (the
    /// flights cannot be paired).
    pub flight_time_error_max_s: Option<f64>,
    /// Fraction of loaded support samples with the measured ZMP inside the stance sole.
    /// Information only: a centre of pressure of contact forces is always inside the hull
    /// of the contact points. It is below 1 only where the ZMP lies in that hull but not
    /// in this check's sole (the stance sole's rectangle at its measured position and
    /// heading, a contact skin wider: both feet loaded, a foot tilted onto its edge); see
    /// [`Metrics::tracking`] for what can fail.
    pub zmp_inside_fraction: f64,
    /// How closely the robot followed the plan (ZMP, CoM, touchdowns).
    pub tracking: Tracking,
    /// Peak |torso roll| relative to the start, degrees.
    pub torso_roll_peak_deg: f64,
    /// Peak |torso pitch| relative to the start, degrees.
    pub torso_pitch_peak_deg: f64,
    /// Largest backward CoM displacement over one jump (from a lift-off to the next), m,
    /// positive backwards, less the planned CoM's over the same jump (the plan as the ZMP
    /// stabilizer drove it, [`Record::com_driven`], as the paper measures it; the
    /// tracking metrics measure against the plan before feedback). For jumps and hops in
    /// place the plan does not move: this is the paper's backward drift. For a run it is how
    /// much further the robot fell behind its plan in that stride (the plan restarts at
    /// each touchdown from the robot's CoM relative to its real sole, placed on the planned
    /// foothold, so its lead is the robot's lag behind the planned footholds).
    pub backward_drift_per_jump_m: f64,
    /// Largest lateral CoM displacement over one jump less the planned CoM's, m.
    pub lateral_drift_per_jump_m: f64,
    /// The measured CoM's mean horizontal speed (m/s, its distance over the time) from the
    /// first measured lift-off to the last; `None` with fewer than two flights. Against a
    /// run's designed speed (`stride_length / (support_time + flight_time)`): a run whose
    /// plan follows the robot (the touchdown restart, the lift-off placement) keeps its
    /// CoM near its plan at whatever speed the robot really runs, and this says which.
    pub speed_mps: Option<f64>,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
    /// The commands the simulated robot applied (count and fingerprint): equal between
    /// the in-process run and the same run over iceoryx2.
    pub commands: CommandDigest,
    /// Ticks whose IK ran out of its per-tick budget and commanded its best posture
    /// (the servo's `Status::ik_budget_exhausted`).
    pub ik_budget_exhausted: u64,
    /// The robot ended standing: not fallen, both feet loaded (each at least
    /// [`LOADED_SUPPORT_SHARE`] of the weight) with their soles within 5 mm of the ground,
    /// and the measured CoM's horizontal speed over the last 50 ms below 0.05 m/s.
    pub ended_standing: bool,
    /// Per command of [`Scenario::Commands`], what the robot did (empty otherwise).
    pub command_results: Vec<CommandResult>,
}

/// What the simulated robot did about one command of a timeline.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CommandResult {
    /// The command's time (plan time), s.
    pub t: f64,
    /// `"stand"`, `"run"`, `"jump"` or `"hop"`.
    pub gait: &'static str,
    /// The commanded forward speed, m/s (0 for a stand).
    pub speed: f64,
    /// A run's commanded yaw rate, rad/s (0 otherwise).
    pub yaw_rate: f64,
    /// A run's speed and yaw rate as the robot's bounds clamp them (m/s, rad/s: the
    /// sequencer's `max_speed`, `max_yaw_rate` and `max_turn_acceleration` of
    /// [`ezr_rt::task::sequencer_params`]): what the steady strides and the heading change
    /// are measured against ((0, 0) otherwise).
    pub target: (f64, f64),
    /// A run's commanded lateral speed, m/s, positive to the left (0 otherwise).
    pub lateral_speed: f64,
    /// A run's lateral speed as the robot's bounds clamp it
    /// (`SequencerParams::lateral_speed_bound`), m/s (0 otherwise).
    pub target_lateral_speed: f64,
    /// A run's measured mean lateral CoM speed over its steady strides (the window of
    /// [`measured_speed_mps`](Self::measured_speed_mps)), m/s, positive to the left of the
    /// planned heading: each gait cycle's displacement across the plan's mean heading over
    /// the cycle, summed over their time; `None` where that is.
    pub measured_lateral_speed_mps: Option<f64>,
    /// A run's heading change over its steady strides as commanded (the target yaw rate times
    /// the time between the middles of the window's first and last gait cycles, two
    /// strides each, measured lift-off to lift-off), rad; `None` with fewer than two gait
    /// cycles in the window, and for the other gaits.
    pub heading_change_rad: Option<f64>,
    /// The same heading change measured: the direction of the measured CoM's displacement
    /// over the window's last gait cycle less its direction over the first (the sideways
    /// sway of each stride cancels over a cycle), unwrapped cycle by cycle, rad.
    pub measured_heading_change_rad: Option<f64>,
    /// A run's measured mean horizontal CoM speed along its path over its steady strides,
    /// m/s (the displacements over whole gait cycles summed over their time): from the
    /// start of the first stride (measured lift-off to lift-off) within 10 % of the
    /// target speed to the last lift-off before the next command; `None` when no stride got
    /// within 10 %, and for a stand.
    pub measured_speed_mps: Option<f64>,
    /// How long the transition took, s: for a run, from the command to the lift-off ending
    /// the first stride whose measured speed is within 10 % of the target speed (drifting
    /// sideways, whose gait cycle, two strides from its start, drifts within 10 % of the
    /// target lateral speed too); for a stand,
    /// a jump or a hop, to the first tick from which the measured CoM's horizontal speed
    /// stays below 0.05 m/s until the next command (0 when it already stands; a jump's
    /// counts from the command to standing again on both feet); `None` when it never got
    /// there.
    pub transition_s: Option<f64>,
    /// A jump's or a hop's commanded flight time, s (0 otherwise).
    pub flight_time: f64,
    /// A jump's or a hop's commanded count (0 otherwise).
    pub count: u32,
    /// Measured flights between this command and the next (contact forces below the
    /// airborne threshold for at least the shortest flight; every command, a run's strides
    /// included).
    pub flights: usize,
    /// A jump's or a hop's measured mean flight time, s (`None` without a flight, and for
    /// a stand or a run).
    pub measured_flight_time_s: Option<f64>,
    /// The tracking metrics ([`crate::tracking::tracking`]) over the records from this
    /// command's time to the next command's (to the end for the last).
    pub tracking: Tracking,
}

impl Metrics {
    /// Topic of the metrics' message at the end of a simulation's MCAP log.
    pub const LOG_TOPIC: &'static str = "/ezr/metrics";

    /// The metrics as a JSON object (the keys of `ezr.simulate`'s `metrics` dict; SI
    /// units; `null` where nothing was measured).
    pub fn to_json(&self) -> String {
        let t = &self.tracking;
        let touchdowns: Vec<_> = t
            .touchdowns
            .iter()
            .map(|d| {
                serde_json::json!({
                    "planned_t": d.planned_t, "foot": d.foot, "measured_t": d.measured_t,
                    "placement_error_m": d.placement_error_m,
                    "peak_force_bw": d.peak_force_bw,
                    "planned_peak_force_bw": d.planned_peak_force_bw,
                })
            })
            .collect();
        serde_json::json!({
            "fell": self.fell, "flights": self.flights, "flights_planned": self.flights_planned,
            "flight_durations_s": self.flight_durations,
            "flight_time_error_max_s": self.flight_time_error_max_s,
            "zmp_inside_fraction": self.zmp_inside_fraction,
            "torso_roll_peak_deg": self.torso_roll_peak_deg,
            "torso_pitch_peak_deg": self.torso_pitch_peak_deg,
            "backward_drift_per_jump_m": self.backward_drift_per_jump_m,
            "lateral_drift_per_jump_m": self.lateral_drift_per_jump_m,
            "speed_mps": self.speed_mps,
            "duration_s": self.duration_s, "stop_reason": self.stop_reason,
            "ik_budget_exhausted": self.ik_budget_exhausted,
            "support_samples": t.support_samples,
            "zmp_error_rms_m": t.zmp_error_rms_m, "zmp_error_max_m": t.zmp_error_max_m,
            "tipping_fraction": t.tipping_fraction,
            "com_error_rms_m": t.com_error_rms_m, "com_error_max_m": t.com_error_max_m,
            "touchdowns": touchdowns, "touchdowns_missed": t.touchdowns_missed,
            "touchdown_placement_error_max_m": t.touchdown_placement_error_max_m,
            "touchdown_time_error_max_s": t.touchdown_time_error_max_s,
            "touchdown_peak_force_max_bw": t.touchdown_peak_force_max_bw,
            "ended_standing": self.ended_standing,
            "commands": self.command_results.iter().map(|c| serde_json::json!({
                "t": c.t, "gait": c.gait, "speed": c.speed,
                "measured_speed_mps": c.measured_speed_mps, "transition_s": c.transition_s,
                "yaw_rate": c.yaw_rate, "target_speed": c.target.0, "target_yaw_rate": c.target.1,
                "heading_change_rad": c.heading_change_rad,
                "measured_heading_change_rad": c.measured_heading_change_rad,
                "lateral_speed": c.lateral_speed, "target_lateral_speed": c.target_lateral_speed,
                "measured_lateral_speed_mps": c.measured_lateral_speed_mps,
                "flight_time": c.flight_time, "count": c.count, "flights": c.flights,
                "measured_flight_time_s": c.measured_flight_time_s,
                "zmp_error_rms_m": c.tracking.zmp_error_rms_m,
                "tipping_fraction": c.tracking.tipping_fraction,
                "com_error_rms_m": c.tracking.com_error_rms_m,
            })).collect::<Vec<_>>(),
        })
        .to_string()
    }
}

/// How an in-process run is set up beyond its [`Config`].
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Write the MCAP log of every tick here (the loop's topics plus `/ezr/truth`, see
    /// `ezr_rt::runlog`). The file is created before the run starts, so a bad path fails
    /// at once.
    pub log: Option<PathBuf>,
    /// The servo's safety settings (default: the real-time loop's).
    pub servo: ServoConfig,
    /// Serve every tick to this live view ([`ezr_rt::live`]).
    pub live: Option<ezr_rt::live::LiveSink>,
    /// Pace the simulation to the wall clock (one simulated second per second), for a
    /// live view; by default it runs as fast as it computes.
    pub real_time: bool,
}

/// Run a scenario on `model`: returns the metrics and the per-tick records.
pub fn simulate(model: &RobotModel, cfg: &Config) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    simulate_with(model, cfg, &RunOptions::default(), &mut |_| {})
}

/// [`simulate`], calling `progress` with the fraction done (0 to 1) every 100 ticks.
pub fn simulate_with_progress(
    model: &RobotModel,
    cfg: &Config,
    progress: &mut dyn FnMut(f64),
) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    simulate_with(model, cfg, &RunOptions::default(), progress)
}

/// Run a scenario in process: the servo tick that `ezr-rt loop` runs
/// ([`Servo::cycle`]) drives the simulated robot ([`SimDriver`]) in lockstep, one physics
/// step per tick, until the plan ends, the robot falls or the servo goes safe. A control
/// failure (the IK or the planner refusing the robot's state) counts as a fall. A servo
/// that does not start within [`START_WAIT_TICKS`] is an error. `progress` gets the fraction
/// done (0 to 1) every 100 ticks.
pub fn simulate_with(
    model: &RobotModel,
    cfg: &Config,
    opts: &RunOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    let sink = match &opts.log {
        Some(path) => {
            Some(LogSink::create_for(path, model).map_err(|e| ScenarioError::Log(e.to_string()))?)
        }
        None => None,
    };
    let mut servo = Servo::new(model.clone(), *cfg, opts.servo).map_err(|e| match e {
        ServoError::Task(t) => ScenarioError::from(t),
        other => ScenarioError::Plan(other.to_string()),
    })?;
    // Not a copy of the start: it holds a whole plan (about 110 kB), and this frame's copies
    // of it overflowed a 2 MB thread stack.
    let start = servo.start();
    let (total_ticks, flights_planned) = (
        if cfg.live {
            (cfg.commands_duration() / cfg.dt).max(1.0)
        } else {
            start.planner.sample_count().max(1) as f64
        },
        start.flights_planned,
    );
    let mut drv = SimDriver::new(model, cfg, start).map_err(|e| match e {
        DriverError::Scenario(s) => s,
        other => ScenarioError::Plan(other.to_string()),
    })?;
    if let Some(sink) = sink {
        drv.log_to(sink);
    }
    if let Some(live) = &opts.live {
        drv.live_to(live.clone());
    }
    let wall = std::time::Instant::now();
    let mut stop = None;
    let mut fell = false;
    let mut ticks = 0usize;
    // A live task: the timeline's commands reach the servo at their times, and the run
    // lasts the timeline's duration.
    let mut live = cfg.live.then_some((cfg.commands, cfg.commands_duration()));
    loop {
        let now_ns = (drv.time() * 1e9).round() as u64;
        if let Some((timeline, duration)) = live.as_mut() {
            let t = drv.time();
            if t >= *duration {
                break;
            }
            if let Some(c) = timeline.due(t + 0.5 * cfg.dt) {
                servo
                    .gait_command(c)
                    .map_err(|e| ScenarioError::Plan(format!("command at {t:.3} s: {e}")))?;
            }
        }
        if opts.real_time {
            let ahead = std::time::Duration::from_nanos(now_ns).saturating_sub(wall.elapsed());
            if !ahead.is_zero() {
                std::thread::sleep(ahead);
            }
        }
        servo.cycle(&mut drv, now_ns);
        ticks += 1;
        let failed = match drv.take_error() {
            Some(DriverError::Scenario(s)) => Some(s),
            Some(other) => Some(ScenarioError::Plan(other.to_string())),
            None if servo.state() == LoopState::Waiting && ticks >= START_WAIT_TICKS => {
                Some(ScenarioError::NotStarted {
                    fault: servo.last_fault().map(|f| format!("frames refused: {f:?}")),
                })
            }
            None => None,
        };
        if let Some(e) = failed {
            // Finish the log so far (what was produced is kept).
            if let Some(sink) = drv.take_log() {
                let _ = sink.finish();
            }
            return Err(e);
        }
        if ticks % 100 == 0 {
            progress(drv.records().len() as f64 / total_ticks);
        }
        if let Some(why) = drv.fell() {
            fell = true;
            stop = Some(why.to_string());
            break;
        }
        match servo.state() {
            LoopState::Running | LoopState::Waiting => {}
            LoopState::Finished => break,
            LoopState::Safe => {
                let detail = servo.control_error().map(|e| e.named(model).to_string());
                let (f, why) = safe_stop(servo.plan_telemetry().t, servo.reason(), detail);
                fell |= f;
                stop = Some(why);
                break;
            }
        }
    }
    finish(
        model,
        cfg,
        &mut drv,
        flights_planned,
        (fell, stop),
        servo.status().ik_budget_exhausted,
    )
}

/// The end of a simulated run, in process or over iceoryx2: the metrics of `drv`'s
/// records (with the run's `fell` and stop reason and the loop's count of ticks out of IK
/// budget), written to the end of its log if it has one.
pub(crate) fn finish(
    model: &RobotModel,
    cfg: &Config,
    drv: &mut SimDriver<'_>,
    flights_planned: usize,
    (fell, stop): (bool, Option<String>),
    ik_budget_exhausted: u64,
) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    let records = drv.take_records();
    // Live, nothing was planned ahead: the flights planned are those of the plan the robot
    // ran, as it was designed.
    let flights_planned = if cfg.live {
        let flight = |r: &Record| r.phase == Some(PhaseLabel::Flight);
        records
            .windows(2)
            .filter(|w| flight(&w[1]) && !flight(&w[0]))
            .count()
    } else {
        flights_planned
    };
    let mut m = metrics(model, &records, fell, flights_planned, drv.start_rpy());
    m.ended_standing = !fell && ended_standing(model, &records);
    if cfg.scenario == Scenario::Commands {
        m.command_results = command_results(model, cfg, &records);
    }
    m.stop_reason = stop;
    m.commands = drv.digest();
    m.ik_budget_exhausted = ik_budget_exhausted;
    if let Some(sink) = drv.take_log() {
        sink.finish_with_summary(Metrics::LOG_TOPIC, "ezr.Metrics", m.to_json())
            .map_err(|e| ScenarioError::Log(e.to_string()))?;
    }
    Ok((m, records))
}

/// The measured CoM's horizontal speed over the 50 ms before record `k` (fewer at the
/// start), m/s.
fn com_speed(r: &[Record], k: usize) -> f64 {
    let Some(b) = r.get(k) else { return 0.0 };
    let a = r[..=k]
        .iter()
        .rposition(|x| b.measured.t - x.measured.t >= 0.05)
        .unwrap_or(0);
    let dt = b.measured.t - r[a].measured.t;
    if dt.is_nan() || dt <= 0.0 {
        return 0.0;
    }
    let (p, q) = (r[a].measured.com, b.measured.com);
    (q[0] - p[0]).hypot(q[1] - p[1]) / dt
}

/// See [`Metrics::ended_standing`] (the fall is checked by the caller).
fn ended_standing(model: &RobotModel, r: &[Record]) -> bool {
    let Some(last) = r.last() else { return false };
    let weight = model.mass * ezr_core::body::STANDARD_GRAVITY;
    let feet_down = (0..2).all(|f| {
        last.measured.feet[f].force_z >= LOADED_SUPPORT_SHARE * weight
            && last.soles[f][2].abs() < 0.005
    });
    feet_down && com_speed(r, r.len() - 1) < 0.05
}

/// The measured CoM's mean speed along its path over the strides between the lift-offs
/// `liftoffs` (record indices, in order), m/s: the displacements over whole gait cycles
/// (two strides: each stride's sideways sway cancels) summed over their time, so that a
/// turning run's path is not cut short by the chord of its arc (1.0 m/s at 0.45 rad/s read
/// 0.84 m/s as one displacement over 3 s); a single stride's displacement with fewer than
/// three lift-offs.
fn path_speed(r: &[Record], liftoffs: &[usize]) -> f64 {
    let d = |a: usize, b: usize| {
        let (p, q) = (r[a].measured.com, r[b].measured.com);
        (q[0] - p[0]).hypot(q[1] - p[1])
    };
    let (first, last) = match liftoffs {
        [a, .., b] => (*a, *b),
        _ => return 0.0,
    };
    let cycles = gait_cycles(liftoffs);
    let (length, end) = match cycles.last() {
        Some(&(_, end)) => (cycles.iter().map(|&(a, b)| d(a, b)).sum::<f64>(), end),
        None => (d(first, last), last),
    };
    let time = r[end].measured.t - r[first].measured.t;
    if time > 0.0 { length / time } else { 0.0 }
}

/// The whole gait cycles (two strides: every other lift-off to the one two on) of the
/// lift-offs `liftoffs` (record indices, in order).
fn gait_cycles(liftoffs: &[usize]) -> Vec<(usize, usize)> {
    liftoffs
        .iter()
        .step_by(2)
        .zip(liftoffs.iter().skip(2).step_by(2))
        .map(|(&a, &b)| (a, b))
        .collect()
}

/// The mean lateral CoM speed over whole gait cycles between the lift-offs `liftoffs`
/// (record indices, in order; see [`CommandResult::measured_lateral_speed_mps`]), m/s; 0
/// with fewer than three lift-offs (no whole cycle).
fn lateral_speed_of(r: &[Record], liftoffs: &[usize]) -> f64 {
    let cycles = gait_cycles(liftoffs);
    let (Some(&(first, _)), Some(&(_, end))) = (cycles.first(), cycles.last()) else {
        return 0.0;
    };
    let across: f64 = cycles
        .iter()
        .map(|&(a, b)| {
            let (p, q) = (r[a].measured.com, r[b].measured.com);
            // The plan's mean heading over the cycle (the commanded frame).
            let (sn, cs) = r[a..b].iter().fold((0.0, 0.0), |(sn, cs), x| {
                (sn + x.heading.sin(), cs + x.heading.cos())
            });
            let h = sn.atan2(cs);
            -h.sin() * (q[0] - p[0]) + h.cos() * (q[1] - p[1])
        })
        .sum();
    let time = r[end].measured.t - r[first].measured.t;
    if time > 0.0 { across / time } else { 0.0 }
}

/// Over the strides between the lift-offs `liftoffs` (record indices, in order), the
/// heading change commanded at `yaw_rate` and the one measured (see
/// [`CommandResult::heading_change_rad`]): `None` with fewer than two gait cycles.
fn heading_change(r: &[Record], liftoffs: &[usize], yaw_rate: f64) -> Option<(f64, f64)> {
    if liftoffs.len() < 5 {
        return None;
    }
    let cycle = |i: usize| {
        let (a, b) = (&r[liftoffs[i]], &r[liftoffs[i + 2]]);
        let (p, q) = (a.measured.com, b.measured.com);
        ((q[1] - p[1]).atan2(q[0] - p[0]), 0.5 * (a.t + b.t))
    };
    let n = liftoffs.len() - 2;
    let (h0, t0) = cycle(0);
    let (mut h, mut turned) = (h0, 0.0);
    for i in 1..n {
        let (hi, _) = cycle(i);
        turned += ezr_core::heading::wrap(hi - h);
        h = hi;
    }
    let (_, t1) = cycle(n - 1);
    Some((yaw_rate * (t1 - t0), turned))
}

/// See [`Metrics::command_results`].
fn command_results(model: &RobotModel, cfg: &Config, r: &[Record]) -> Vec<CommandResult> {
    use ezr_core::sequencer::GaitCommand;
    let air: Vec<bool> = r
        .iter()
        .map(|x| x.measured.feet[0].force_z + x.measured.feet[1].force_z < AIRBORNE_FORCE)
        .collect();
    let sim_t: Vec<f64> = r.iter().map(|x| x.measured.t).collect();
    // Measured flights: the first record of each and the one after its last.
    let measured = runs(&sim_t, &air, FLIGHT_MIN_DURATION);
    let liftoffs: Vec<usize> = measured.iter().map(|s| s.0).collect();
    let cmds = cfg.commands.commands();
    let bounds = ezr_rt::task::sequencer_params(cfg);
    let end_t = r.last().map_or(0.0, |x| x.t);
    cmds.iter()
        .enumerate()
        .map(|(i, &(t, c))| {
            let until = cmds.get(i + 1).map_or(f64::INFINITY, |n| n.0);
            let span: Vec<usize> = liftoffs
                .iter()
                .copied()
                .filter(|&k| r[k].t >= t && r[k].t < until)
                .collect();
            let in_span: Vec<&(usize, usize)> = measured
                .iter()
                .filter(|s| r[s.0].t >= t && r[s.0].t < until)
                .collect();
            let flights = in_span.len();
            let (a, b) = (
                r.partition_point(|x| x.t < t),
                r.partition_point(|x| x.t < until),
            );
            let tracking = crate::tracking::tracking(model, &r[a..b.max(a)]);
            let settled_after = || {
                // The last record of the span from which the CoM stays slow.
                let ks: Vec<usize> = (0..r.len())
                    .filter(|&k| r[k].t >= t && r[k].t < until.min(end_t + 1.0))
                    .collect();
                let settled = ks
                    .iter()
                    .rposition(|&k| com_speed(r, k) >= 0.05)
                    .map_or(ks.first().copied(), |p| ks.get(p + 1).copied());
                settled.map(|k| (r[k].t - t).max(0.0))
            };
            let stride_speed = |a: usize, b: usize| {
                let (p, q) = (r[a].measured.com, r[b].measured.com);
                (q[0] - p[0]).hypot(q[1] - p[1]) / (r[b].measured.t - r[a].measured.t)
            };
            match c {
                GaitCommand::Run {
                    speed,
                    yaw_rate,
                    lateral_speed,
                } => {
                    let u_max = bounds.lateral_speed_bound();
                    let u = lateral_speed.clamp(-u_max, u_max);
                    // The command as the robot's bounds clamp it.
                    let v = speed.clamp(0.0, bounds.max_speed);
                    let mut w_max = bounds.max_yaw_rate;
                    if v > 0.0 {
                        w_max = w_max.min(bounds.max_turn_acceleration / v);
                    }
                    let w = yaw_rate.clamp(-w_max, w_max);
                    // The first stride within 10 % of it ends the transition (drifting
                    // sideways, the first whose gait cycle, two strides, drifts within 10 %
                    // of the target lateral speed too); the steady strides run from its
                    // start to the span's last lift-off.
                    let first = (0..span.len().saturating_sub(1)).position(|i| {
                        (stride_speed(span[i], span[i + 1]) - v).abs() <= 0.1 * v
                            && (u == 0.0
                                || span.get(i..i + 3).is_some_and(|c| {
                                    (lateral_speed_of(r, c) - u).abs() <= 0.1 * u.abs()
                                }))
                    });
                    let (heading_change_rad, measured_heading_change_rad) =
                        first.and_then(|i| heading_change(r, &span[i..], w)).unzip();
                    CommandResult {
                        t,
                        gait: "run",
                        speed,
                        yaw_rate,
                        target: (v, w),
                        heading_change_rad,
                        measured_heading_change_rad,
                        measured_speed_mps: first.map(|i| path_speed(r, &span[i..])),
                        lateral_speed,
                        target_lateral_speed: u,
                        measured_lateral_speed_mps: first.map(|i| lateral_speed_of(r, &span[i..])),
                        transition_s: first.map(|i| r[span[i + 1]].t - t),
                        flights,
                        tracking,
                        ..CommandResult::default()
                    }
                }
                GaitCommand::Stand => CommandResult {
                    t,
                    gait: "stand",
                    transition_s: settled_after(),
                    flights,
                    tracking,
                    ..CommandResult::default()
                },
                GaitCommand::Jump { flight_time, count }
                | GaitCommand::Hop { flight_time, count } => {
                    let durations: Vec<f64> = in_span
                        .iter()
                        .map(|s| sim_t[s.1.min(sim_t.len() - 1)] - sim_t[s.0])
                        .collect();
                    CommandResult {
                        t,
                        gait: if matches!(c, GaitCommand::Jump { .. }) {
                            "jump"
                        } else {
                            "hop"
                        },
                        transition_s: settled_after(),
                        flight_time,
                        count,
                        flights,
                        measured_flight_time_s: (!durations.is_empty())
                            .then(|| durations.iter().sum::<f64>() / durations.len() as f64),
                        tracking,
                        ..CommandResult::default()
                    }
                }
            }
        })
        .collect()
}

/// How a run that the servo ended in its safe state at plan time `t` (s) for `reason` is
/// reported, the same in process and over iceoryx2: whether it counts as a fall (a control
/// failure does: the robot could not follow its plan) and the stop reason, with the
/// control error's text where it is known (in process; over iceoryx2 the loop prints it).
pub(crate) fn safe_stop(t: f64, reason: SafeReason, detail: Option<String>) -> (bool, String) {
    let why = format!("t = {t:.3} s: the servo went safe ({reason:?})");
    let why = match detail {
        Some(d) => format!("{why}: {d}"),
        None => why,
    };
    (reason == SafeReason::ControlFailed, why)
}

/// Why the robot counts as fallen in `meas` (see [`Metrics::fell`]): the base below half
/// its start height `start_z` (m), or the torso's roll or pitch more than 35° from the
/// start's `start_rpy` (rad); `None` while it stands.
pub(crate) fn fall(meas: &Measurement, start_rpy: [f64; 3], start_z: f64) -> Option<String> {
    let tilted = (meas.base_rpy[0] - start_rpy[0])
        .abs()
        .max((meas.base_rpy[1] - start_rpy[1]).abs())
        > 35f64.to_radians();
    (meas.base_position[2] < 0.5 * start_z || tilted).then(|| {
        format!(
            "t = {:.3} s: fell (base height {:.3} m, roll/pitch {:.1?} deg)",
            meas.t,
            meas.base_position[2],
            [meas.base_rpy[0].to_degrees(), meas.base_rpy[1].to_degrees()]
        )
    })
}

/// The spans `(first, end)` of consecutive records where `on` holds that last at least
/// `min` seconds on the clock `t` (`end` is the first record after the span, or the last
/// record).
fn runs(t: &[f64], on: &[bool], min: f64) -> Vec<(usize, usize)> {
    let mut spans = vec![];
    let mut i = 0;
    while i < on.len() {
        if on[i] {
            let j = i + on[i..].iter().position(|a| !a).unwrap_or(on.len() - i);
            let end = j.min(t.len() - 1);
            if t[end] - t[i] >= min && end > i {
                spans.push((i, end));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

pub(crate) fn metrics(
    model: &RobotModel,
    r: &[Record],
    fell: bool,
    flights_planned: usize,
    start_rpy: [f64; 3],
) -> Metrics {
    let mut m = Metrics {
        fell,
        flights_planned,
        duration_s: r.last().map_or(0.0, |x| x.measured.t),
        ..Metrics::default()
    };
    // Flights: total vertical GRF below AIRBORNE_FORCE for at least FLIGHT_MIN_DURATION.
    let air: Vec<bool> = r
        .iter()
        .map(|x| x.measured.feet[0].force_z + x.measured.feet[1].force_z < AIRBORNE_FORCE)
        .collect();
    // Measured spans on the simulation's clock; planned ones on the plan's, which jumps
    // over the ticks of a flight ended early by a touchdown on contact
    // (`ControlGains::touchdown_on_contact`): a planned flight lasts what it was planned.
    let sim_t: Vec<f64> = r.iter().map(|x| x.measured.t).collect();
    let plan_t: Vec<f64> = r.iter().map(|x| x.t).collect();
    let spans = runs(&sim_t, &air, FLIGHT_MIN_DURATION);
    m.flights = spans.len();
    m.flight_durations = spans.iter().map(|&(a, b)| sim_t[b] - sim_t[a]).collect();
    // The planned flights of the simulated span, measured the same way.
    let planned: Vec<bool> = r
        .iter()
        .map(|x| x.phase == Some(PhaseLabel::Flight))
        .collect();
    let planned = runs(&plan_t, &planned, 0.0);
    m.flight_time_error_max_s = (m.flights == planned.len()).then(|| {
        spans
            .iter()
            .zip(&planned)
            .map(|(&(a, b), &(c, d))| ((sim_t[b] - sim_t[a]) - (plan_t[d] - plan_t[c])).abs())
            .fold(0.0, f64::max)
    });
    // ZMP inside the stance sole (loaded support samples).
    let weight = model.mass * ezr_core::body::STANDARD_GRAVITY;
    let (mut inside, mut total) = (0usize, 0usize);
    for x in r {
        let (Some(f), Some(z)) = (x.support_foot, x.measured.zmp) else {
            continue;
        };
        let fz = x.measured.feet[0].force_z + x.measured.feet[1].force_z;
        if fz < LOADED_SUPPORT_SHARE * weight {
            continue;
        }
        total += 1;
        let leg = &model.legs[f.index()];
        // The stance sole where it really is and as it is turned (a foot may slide and
        // twist a little: in the run up to 15° about the vertical, and a centre of
        // pressure in a corner of the turned sole lay outside the world-axis rectangle).
        let c = x.soles[f.index()];
        let (sn, cs) = x.sole_yaw[f.index()].sin_cos();
        let (dx, dy) = (z[0] - c[0], z[1] - c[1]);
        let (u, v) = (cs * dx + sn * dy, -sn * dx + cs * dy);
        if u.abs() <= leg.sole_size[0] / 2.0 + CONTACT_SKIN
            && v.abs() <= leg.sole_size[1] / 2.0 + CONTACT_SKIN
        {
            inside += 1;
        }
    }
    m.zmp_inside_fraction = if total > 0 {
        inside as f64 / total as f64
    } else {
        0.0
    };
    m.tracking = tracking(model, r);
    for x in r {
        m.torso_roll_peak_deg = m
            .torso_roll_peak_deg
            .max((x.measured.base_rpy[0] - start_rpy[0]).abs().to_degrees());
        m.torso_pitch_peak_deg = m
            .torso_pitch_peak_deg
            .max((x.measured.base_rpy[1] - start_rpy[1]).abs().to_degrees());
    }
    // Drift per jump: the CoM's move from one lift-off to the next (or to the end) less the
    // planned CoM's (none in place; a stride in a run).
    let starts: Vec<usize> = spans.iter().map(|s| s.0).collect();
    for (k, &a) in starts.iter().enumerate() {
        let b = starts.get(k + 1).copied().unwrap_or(r.len() - 1);
        let d = [0, 1].map(|i| {
            (r[b].measured.com[i] - r[a].measured.com[i])
                - (r[b].com_driven[i] - r[a].com_driven[i])
        });
        m.backward_drift_per_jump_m = m.backward_drift_per_jump_m.max(-d[0]);
        m.lateral_drift_per_jump_m = m.lateral_drift_per_jump_m.max(d[1].abs());
    }
    // A run starts in the middle of its first flight: that one has no lift-off.
    let liftoffs: Vec<usize> = starts.iter().copied().filter(|&a| a > 0).collect();
    if let (Some(&a), Some(&b)) = (liftoffs.first(), liftoffs.last()) {
        let dt = r[b].measured.t - r[a].measured.t;
        let (p, q) = (r[a].measured.com, r[b].measured.com);
        m.speed_mps = (b > a && dt > 0.0).then(|| (q[0] - p[0]).hypot(q[1] - p[1]) / dt);
    }
    m
}
