//! Scenarios: plan a gait for the robot, run it in physics with the control block in the
//! loop, and measure what the paper measures (flights, ZMP in the sole, torso angles,
//! drift per jump, falls).

use crate::world::{Measurement, ServoGains, SimError, SimRobot};
use ezr_core::gait::{RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr_core::plan::{Foot, PhaseLabel, Plan};
use ezr_core::{Planner, RigidBody};
use ezr_rt::control::{ControlError, ControlGains, Controller, Feedback};
use ezr_rt::ik::{IkError, solve};
use ezr_rt::kinematics::{KinematicsData, forward, rigid_body};
use ezr_rt::robot::RobotModel;
use nalgebra::Vector3;
use std::fmt;

/// Contact points of the physics engine may lie this far (m) outside a box's faces (its
/// contact skin and prediction distance); a ZMP within it of the sole's edge counts as on
/// the edge, i.e. inside the (closed) support polygon.
pub const CONTACT_SKIN: f64 = 0.002;

/// `mass × leg length` of the default robot (kg·m), the reference of [`Config::for_robot`].
const DEFAULT_MASS_LEG: f64 = 55.6 * 0.85;

/// Hip-to-sole length of the straight leg, m.
pub fn leg_length(model: &RobotModel) -> f64 {
    let mut data = KinematicsData::new(model);
    forward(
        model,
        &mut data,
        &nalgebra::Isometry3::identity(),
        &vec![0.0; model.nq],
    );
    -ezr_rt::kinematics::sole_pose(model, &data, 1).translation.z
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
}

/// Which planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    /// EZR with the robot's composite inertia (angular-momentum rate included).
    Ezr,
    /// The baseline: the same planner with a point mass (L̇ = 0).
    PointMass,
}

/// The run's shape (the rest of [`RunParams`] follows the robot: CoM height, lateral
/// distance between the feet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunShape {
    /// Number of strides (≥ 1).
    pub strides: usize,
    /// Distance between consecutive footholds, m (≥ 0).
    pub stride_length: f64,
    /// Support time per stride, s (> 0, a whole number of ticks).
    pub support_time: f64,
    /// Flight time per stride, s (> 0, a whole number of ticks).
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
}

/// A scenario run's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The gait.
    pub scenario: Scenario,
    /// The run's shape ([`Scenario::Run`] only).
    pub run: RunShape,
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
    /// Control and physics period, s.
    pub dt: f64,
}

impl Config {
    /// Defaults for a scenario on `model`: EZR, 1 kHz, servo gains scaled from the default
    /// robot's by the ratio of `mass × leg length` (a lighter, shorter robot gets softer
    /// servos).
    pub fn for_robot(scenario: Scenario, model: &RobotModel) -> Self {
        let mut c = Self::new(scenario);
        let k = (model.mass * leg_length(model)) / DEFAULT_MASS_LEG;
        for g in [&mut c.servo, &mut c.landing_servo] {
            g.kp *= k;
            g.kd *= k;
            g.max_torque *= k;
        }
        c
    }

    /// Defaults for a scenario on the default robot: EZR, default gains, 1 kHz.
    pub fn new(scenario: Scenario) -> Self {
        Config {
            scenario,
            run: RunShape::default(),
            planner: PlannerKind::Ezr,
            control: ControlGains::default(),
            servo: ServoGains::default(),
            landing_servo: ServoGains {
                kp: 6000.0,
                kd: 300.0,
                max_torque: 400.0,
                // Half the reference's rate: the other half damps the impact.
                rate_feedforward: 0.5,
            },
            landing_time: 0.1,
            dt: 0.001,
        }
    }
}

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

fn plan<const N: usize>(
    scenario: Scenario,
    shape: &RunShape,
    body: &RigidBody,
    dt: f64,
    stance_y: f64,
    free: [f64; 3],
    z_stand: f64,
) -> Result<Plan<N>, ScenarioError> {
    match scenario {
        Scenario::Jump | Scenario::Hop => {
            let base = if scenario == Scenario::Jump {
                VerticalJumpParams::paper()
            } else {
                VerticalJumpParams::hopping()
            };
            let p = VerticalJumpParams {
                foothold: [0.0, stance_y, 0.0],
                free_foot_offset: free,
                dt,
                z_stand,
                ..base
            };
            vertical_jumps::<N>(body, &p).map_err(|e| ScenarioError::Plan(e.to_string()))
        }
        Scenario::Run => {
            // Two phases per stride in a plan of N phases.
            if shape.strides > N / 2 {
                return Err(ScenarioError::Plan(format!(
                    "strides {}: allowed 1 to {}",
                    shape.strides,
                    N / 2
                )));
            }
            let p = RunParams {
                dt,
                lateral_offset: -2.0 * stance_y,
                z_nominal: z_stand,
                strides: shape.strides,
                stride_length: shape.stride_length,
                support_time: shape.support_time,
                flight_time: shape.flight_time,
                ..RunParams::default()
            };
            run::<N>(body, &p)
                .map(|(p, _)| p)
                .map_err(|e| ScenarioError::Plan(e.to_string()))
        }
    }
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
    let half = (model.legs[0].sole_size[1] / 2.0 + 0.03).max(0.08);
    let stance_y = -half;
    // The robot's composite inertia in a standing posture over its right foot.
    let mut data = KinematicsData::new(model);
    let mut q = model.flexed_knees(0.6);
    let leg_len = leg_length(model);
    let z_stand = 0.90 * leg_len;
    let free = [0.0, 2.0 * half, -(z_stand - 0.15)];
    // Plan once with a provisional body to get the first sample, solve its posture, then
    // plan with the body's composite inertia at that posture.
    let provisional = RigidBody::point_mass(model.mass, ezr_core::body::STANDARD_GRAVITY)
        .map_err(|e| ScenarioError::Plan(e.to_string()))?;
    let mut first = Planner::new(
        provisional,
        plan::<64>(
            cfg.scenario,
            &cfg.run,
            &provisional,
            cfg.dt,
            stance_y,
            free,
            z_stand,
        )?,
    )
    .map_err(|e| ScenarioError::Plan(e.to_string()))?;
    // A run is planned on its periodic orbit; a robot cannot stand still on it. Start the
    // physics in the middle of the first flight, where the whole robot moves as one body
    // with the CoM's velocity (jumps and hops start at rest, at tick 0).
    let start_ticks = match cfg.scenario {
        Scenario::Run => {
            let p = first.plan();
            (p.phase_ticks(0) + p.phase_ticks(1) / 2) as usize
        }
        _ => 0,
    };
    for _ in 0..start_ticks {
        first
            .advance([0.0; 2])
            .map_err(|e| ScenarioError::Plan(e.to_string()))?;
    }
    let s0 = *first.current();
    let mut base = Vector3::new(s0.com.p[0], s0.com.p[1], s0.com.p[2] + 0.02);
    let target = Controller::<64>::target(&s0, [0.0; 2]);
    solve(model, &mut data, &target, &mut base, &mut q).map_err(ScenarioError::InitialPose)?;
    let body = match cfg.planner {
        PlannerKind::Ezr => {
            let b =
                nalgebra::Isometry3::from_parts(base.into(), nalgebra::UnitQuaternion::identity());
            forward(model, &mut data, &b, &q);
            rigid_body(model, &data, ezr_core::body::STANDARD_GRAVITY)
                .map_err(|e| ScenarioError::Plan(e.to_string()))?
        }
        PlannerKind::PointMass => provisional,
    };
    let mut planner = Planner::new(
        body,
        plan::<64>(
            cfg.scenario,
            &cfg.run,
            &body,
            cfg.dt,
            stance_y,
            free,
            z_stand,
        )?,
    )
    .map_err(|e| ScenarioError::Plan(e.to_string()))?;
    let flights_planned = (0..planner.plan().len())
        .filter(|&i| planner.plan().phase(i).map(|p| p.label()) == Some(PhaseLabel::Flight))
        .count();
    for _ in 0..start_ticks {
        planner
            .advance([0.0; 2])
            .map_err(|e| ScenarioError::Plan(e.to_string()))?;
    }
    let base_pose =
        nalgebra::Isometry3::from_parts(base.into(), nalgebra::UnitQuaternion::identity());
    let mut sim =
        SimRobot::new(model, &base_pose, &q, cfg.servo, cfg.dt).map_err(ScenarioError::Sim)?;
    // A run starts in the air on its orbit, its legs moving (a jump or a hop starts at
    // rest, and all this is zero): the joints start at their planned rates and the base at
    // the velocity that gives the planned CoM velocity.
    let mut qd0 = vec![0.0; model.nq];
    let v3 = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
    let v0 = ezr_rt::ik::IkVelocity {
        com: v3(s0.com.v),
        soles: [v3(s0.feet_velocity[0]), v3(s0.feet_velocity[1])],
    };
    let base_v = ezr_rt::ik::rates(model, &mut data, &target, &v0, &base, &q, &mut qd0)
        .map_err(ScenarioError::InitialPose)?;
    sim.set_base_velocity([base_v.x, base_v.y, base_v.z]);
    sim.set_joint_velocities(&qd0);
    let mut ctl = Controller::new(model, planner, cfg.control, base);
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
        let soles = [0, 1].map(|leg| {
            let l = &model.legs[leg];
            sim.link_pose(l.foot_link) * nalgebra::Translation3::from(l.sole_offset)
        });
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
        // Soft servos absorb the impact in the stance leg only: a soft swing leg sags
        // under its own weight and drags its foot (the running stance is short).
        sim.set_gains(cfg.servo);
        for (leg, l) in model.legs.iter().enumerate() {
            let stance = cmd.sample.support_foot.map(|f| f.index()) == Some(leg);
            // A foot still on the ground after its planned lift-off keeps the soft servo
            // until it leaves: stiffening a loaded leg kicks the robot up.
            let soft = (stance && since_touchdown <= cfg.landing_time)
                || (!stance && meas.feet[leg].force_z >= ezr_rt::control::CONTACT_FORCE);
            if soft {
                for &j in &l.q {
                    sim.set_joint_gains(j, cfg.landing_servo);
                }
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
        let tilted = (meas.base_rpy[0] - start_rpy[0])
            .abs()
            .max((meas.base_rpy[1] - start_rpy[1]).abs())
            > 35f64.to_radians();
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
        if meas.base_position[2] < 0.5 * start_z || tilted {
            fell = true;
            stop = Some(format!(
                "t = {:.3} s: fell (base height {:.3} m, roll/pitch {:.1?} deg)",
                meas.t,
                meas.base_position[2],
                [meas.base_rpy[0].to_degrees(), meas.base_rpy[1].to_degrees()]
            ));
            break;
        }
    }
    let mut m = metrics(model, &records, fell, flights_planned, start_rpy);
    m.stop_reason = stop;
    Ok((m, records))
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

fn metrics(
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
