//! Scenarios: plan a gait for the robot, run it in physics with the control block in the
//! loop, and measure what the paper measures (flights, ZMP in the sole, torso angles,
//! drift per jump, falls).

use crate::world::{Measurement, SimError, SimRobot};
use ezr_core::plan::{Foot, PhaseLabel};
use ezr_rt::control::{ControlError, Feedback};
use ezr_rt::ik::IkError;
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{TaskError, prepare, soft_legs};
use std::fmt;

// The task (gait, robot start, gains) is shared with the real-time loop; its types are
// re-exported here, where the simulation's users have always found them.
pub use ezr_rt::task::{Config, PlannerKind, RunShape, Scenario, leg_length};

/// Contact points of the physics engine may lie this far (m) outside a box's faces (its
/// contact skin and prediction distance); a ZMP within it of the sole's edge counts as on
/// the edge, i.e. inside the (closed) support polygon.
pub const CONTACT_SKIN: f64 = 0.002;

/// Why a scenario could not run (a fall is not an error: see [`Metrics::fell`]).
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// The initial posture is out of the robot's reach.
    InitialPose(IkError),
    /// The gait could not be planned for this robot.
    Plan(String),
    /// The simulation refused a command.
    Sim(SimError),
    /// The control block refused its buffers (a model inconsistent with itself).
    Control(ControlError),
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::InitialPose(e) => write!(f, "initial posture: {e}"),
            ScenarioError::Plan(e) => write!(f, "planning: {e}"),
            ScenarioError::Sim(e) => write!(f, "simulation: {e}"),
            ScenarioError::Control(e) => write!(f, "control: {e}"),
        }
    }
}
impl std::error::Error for ScenarioError {}

impl From<TaskError> for ScenarioError {
    fn from(e: TaskError) -> Self {
        match e {
            TaskError::InitialPose(e) => ScenarioError::InitialPose(e),
            TaskError::Plan(e) => ScenarioError::Plan(e),
        }
    }
}

/// One tick's planned and measured signals (world frame, SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// Time, s.
    pub t: f64,
    /// Planned phase (support or flight).
    pub phase: Option<PhaseLabel>,
    /// Planned stance foot.
    pub support_foot: Option<Foot>,
    /// Planned stance sole centre, m.
    pub stance_sole: Option<[f64; 3]>,
    /// Measured sole centres `[left, right]` (from the simulated foot links), m.
    pub soles: [[f64; 3]; 2],
    /// Planned CoM, m.
    pub com_ref: [f64; 3],
    /// Planned ZMP (world), m; `None` in flight.
    pub zmp_ref: Option<[f64; 2]>,
    /// Planned vertical GRF, N.
    pub grf_ref: f64,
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
    /// Flights detected (total vertical GRF below 5 N for at least 10 ms).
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
    pub zmp_inside_fraction: f64,
    /// Peak |torso roll| relative to the start, degrees.
    pub torso_roll_peak_deg: f64,
    /// Peak |torso pitch| relative to the start, degrees.
    pub torso_pitch_peak_deg: f64,
    /// Largest backward CoM displacement over one jump (from a lift-off to the next), m,
    /// positive backwards, less the planned CoM's over the same jump. For jumps and hops in
    /// place the plan does not move: this is the paper's backward drift. For a run it is how
    /// much further the robot fell behind its plan in that stride (the plan restarts at
    /// each touchdown from the robot's CoM relative to its real sole, placed on the planned
    /// foothold, so its lead is the robot's lag behind the planned footholds).
    pub backward_drift_per_jump_m: f64,
    /// Largest lateral CoM displacement over one jump less the planned CoM's, m.
    pub lateral_drift_per_jump_m: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Why the run stopped early, if it did.
    pub stop_reason: Option<String>,
}

/// Run a scenario on `model`: returns the metrics and the per-tick records.
pub fn simulate(model: &RobotModel, cfg: &Config) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    simulate_with_progress(model, cfg, &mut |_| {})
}

/// [`simulate`], calling `progress` with the fraction done (0 to 1) every 100 ticks.
pub fn simulate_with_progress(
    model: &RobotModel,
    cfg: &Config,
    progress: &mut dyn FnMut(f64),
) -> Result<(Metrics, Vec<Record>), ScenarioError> {
    let start = prepare(model, cfg).map_err(ScenarioError::from)?;
    let flights_planned = start.flights_planned;
    let s0 = start.sample;
    let mut q = start.q.clone();
    let mut sim = SimRobot::new(model, &start.base_pose(), &q, cfg.servo, cfg.dt)
        .map_err(ScenarioError::Sim)?;
    let v = start.base_velocity;
    sim.set_base_velocity([v.x, v.y, v.z]);
    sim.set_joint_velocities(&start.qd);
    let mut ctl = start.controller(model, cfg.control);
    let mut qd = vec![0.0; model.nq];
    let mut tau = vec![0.0; model.nq];
    let mut records = Vec::with_capacity(ctl.planner.sample_count());
    let total_ticks = ctl.planner.sample_count().max(1) as f64;
    let mut meas = sim.measure();
    let start_rpy = meas.base_rpy;
    let mut prev_com = [
        meas.com[0] - s0.com.v[0] * cfg.dt,
        meas.com[1] - s0.com.v[1] * cfg.dt,
        meas.com[2] - s0.com.v[2] * cfg.dt,
    ];
    let start_z = meas.base_position[2];
    let mut fell = false;
    let mut stop = None;
    let mut last_phase = ctl.planner.current().phase;
    let mut since_touchdown = f64::INFINITY;
    while !ctl.planner.is_finished() {
        let [r0, p0, y0] = meas.base_rpy;
        let soles = [0, 1].map(|leg| sim.sole_pose(model, leg));
        let fb = Feedback {
            zmp: meas.zmp,
            com: meas.com,
            com_velocity: [0, 1, 2].map(|i| (meas.com[i] - prev_com[i]) / cfg.dt),
            base_rotation: nalgebra::UnitQuaternion::from_euler_angles(r0, p0, y0),
            soles,
            foot_force: [meas.feet[0].force_z, meas.feet[1].force_z],
        };
        let cmd = match ctl.tick(model, &fb, &mut q, &mut qd, &mut tau) {
            Ok(c) => c,
            Err(e @ (ControlError::Ik(_) | ControlError::NonFinite { .. })) => {
                fell = true;
                stop = Some(format!("t = {:.3} s: {e}", meas.t));
                break;
            }
            Err(ControlError::Plan(e)) => return Err(ScenarioError::Plan(e.to_string())),
            Err(e @ ControlError::WrongLength { .. }) => return Err(ScenarioError::Control(e)),
        };
        if last_phase == Some(PhaseLabel::Flight) && cmd.sample.phase == Some(PhaseLabel::Support) {
            since_touchdown = 0.0;
        }
        last_phase = cmd.sample.phase;
        since_touchdown += cfg.dt;
        // Soft servos absorb the impact in the stance leg only.
        sim.set_gains(cfg.servo);
        let soft = soft_legs(
            cfg,
            &cmd.sample,
            since_touchdown,
            [meas.feet[0].force_z, meas.feet[1].force_z],
        );
        for (l, _) in model.legs.iter().zip(soft).filter(|(_, s)| *s) {
            for &j in &l.q {
                sim.set_joint_gains(j, cfg.landing_servo);
            }
        }
        sim.step_with(&q, Some(&qd), Some(&tau))
            .map_err(ScenarioError::Sim)?;
        prev_com = meas.com;
        meas = sim.measure();
        let s = cmd.sample;
        let zmp_ref = match (s.support_foot, s.zmp) {
            (Some(f), Some(z)) => Some([s.feet[f.index()][0] + z[0], s.feet[f.index()][1] + z[1]]),
            _ => None,
        };
        records.push(Record {
            t: s.t,
            phase: s.phase,
            support_foot: s.support_foot,
            stance_sole: s.support_foot.map(|f| s.feet[f.index()]),
            soles: soles.map(|p| [p.translation.x, p.translation.y, p.translation.z]),
            com_ref: s.com.p,
            zmp_ref,
            grf_ref: s.grf_z,
            q_ref: q.clone(),
            measured: meas.clone(),
        });
        if records.len() % 100 == 0 {
            progress(records.len() as f64 / total_ticks);
        }
        if let Some(why) = fall(&meas, start_rpy, start_z) {
            fell = true;
            stop = Some(why);
            break;
        }
    }
    let mut m = metrics(model, &records, fell, flights_planned, start_rpy);
    m.stop_reason = stop;
    Ok((m, records))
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
/// `min` seconds (`end` is the first record after the span, or the last record).
fn runs(r: &[Record], on: &[bool], min: f64) -> Vec<(usize, usize)> {
    let mut spans = vec![];
    let mut i = 0;
    while i < on.len() {
        if on[i] {
            let j = i + on[i..].iter().position(|a| !a).unwrap_or(on.len() - i);
            let end = j.min(r.len() - 1);
            if r[end].t - r[i].t >= min && end > i {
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
    // Flights: total vertical GRF below 5 N for at least 10 ms.
    let air: Vec<bool> = r
        .iter()
        .map(|x| x.measured.feet[0].force_z + x.measured.feet[1].force_z < 5.0)
        .collect();
    let spans = runs(r, &air, 0.010);
    m.flights = spans.len();
    m.flight_durations = spans.iter().map(|&(a, b)| r[b].t - r[a].t).collect();
    // The planned flights of the simulated span, measured the same way.
    let planned: Vec<bool> = r
        .iter()
        .map(|x| x.phase == Some(PhaseLabel::Flight))
        .collect();
    let planned = runs(r, &planned, 0.0);
    m.flight_time_error_max_s = (m.flights == planned.len()).then(|| {
        spans
            .iter()
            .zip(&planned)
            .map(|(&(a, b), &(c, d))| ((r[b].t - r[a].t) - (r[d].t - r[c].t)).abs())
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
        if fz < 0.1 * weight {
            continue;
        }
        total += 1;
        let leg = &model.legs[f.index()];
        // The stance sole where it really is (a foot may slide a little).
        let c = x.soles[f.index()];
        if (z[0] - c[0]).abs() <= leg.sole_size[0] / 2.0 + CONTACT_SKIN
            && (z[1] - c[1]).abs() <= leg.sole_size[1] / 2.0 + CONTACT_SKIN
        {
            inside += 1;
        }
    }
    m.zmp_inside_fraction = if total > 0 {
        inside as f64 / total as f64
    } else {
        0.0
    };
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
            (r[b].measured.com[i] - r[a].measured.com[i]) - (r[b].com_ref[i] - r[a].com_ref[i])
        });
        m.backward_drift_per_jump_m = m.backward_drift_per_jump_m.max(-d[0]);
        m.lateral_drift_per_jump_m = m.lateral_drift_per_jump_m.max(d[1].abs());
    }
    m
}
