//! The servo loop's tick, without transport or clock: sensor frame in, joint command out.
//!
//! [`Servo::tick`] checks the frame (version, joint count, finite values, a unit
//! quaternion, not frozen), builds the control block's [`Feedback`] from it (forward
//! kinematics from the joint encoders, the IMU's orientation and the base estimate; the ZMP
//! from the foot wrenches), runs one [`Controller`] tick (ZMP stabilizer → EZR tick →
//! angular stabilizer → IK) and writes a [`JointCommand`] with the task's servo gains
//! (softer on a leg that lands). It also runs the safety state machine:
//!
//! - **stale data**: no new frame for [`ServoConfig::stale_periods`] ticks → safe;
//! - **driver gone**: a tick without a frame whose driver process is dead → safe at once;
//! - **bad frames**: rejected and counted; [`ServoConfig::reject_limit`] in a row → safe.
//!   A frame whose every value equals the last good one's counts as frozen once
//!   [`ServoConfig::frozen_frames`] such frames came in a row;
//! - **overruns**: [`ServoConfig::miss_limit`] consecutive ticks that missed their deadline
//!   (see [`Servo::note_misses`]) → safe;
//! - **control failure** (target out of reach) → safe.
//!
//! The safe state holds the posture measured when it was entered, at rest, with the task's
//! landing (soft) servo gains: a damped hold. It is latched: the loop must be restarted to
//! run again (a restarted driver is still served, with hold commands).
//!
//! Every buffer is allocated in [`Servo::new`]; a tick does not allocate (tested with a
//! counting allocator over 10⁵ ticks in `crates/ezr-rt/tests/alloc.rs`).

use crate::contact::COP_MIN_FORCE;
use crate::control::{ControlError, Controller, Feedback};
use crate::kinematics::{KinematicsData, com, forward, sole_pose};
use crate::link::DriverLink;
use crate::msg::{
    CommandMode, INTERFACE_VERSION, JointCommand, LoopState, MAX_JOINTS, PlanTelemetry, SafeReason,
    SensorFrame, Status,
};
use crate::robot::RobotModel;
use crate::task::{Config, PLAN_PHASES, Start, TaskError, landing_share, prepare};
use ezr_core::plan::PhaseLabel;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::fmt;

/// The safety settings of the loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoConfig {
    /// Ticks without a new sensor frame before the safe state (≥ 1; default 3).
    pub stale_periods: u32,
    /// Consecutive rejected frames before the safe state (≥ 1; default 3).
    pub reject_limit: u32,
    /// Consecutive frames identical to the last good one before they count as frozen and
    /// are rejected (≥ 1; default 20: at 1 kHz, 20 ms without a change in any encoder,
    /// force sensor or IMU value).
    pub frozen_frames: u32,
    /// Consecutive ticks that missed their deadline before the safe state (≥ 1; default
    /// 10).
    pub miss_limit: u32,
    /// Largest joint-angle difference (rad) between the first frame and the task's start
    /// posture for the plan to start (default 0.1); the loop waits otherwise.
    pub start_tolerance: f64,
}

impl Default for ServoConfig {
    fn default() -> Self {
        ServoConfig {
            stale_periods: 3,
            reject_limit: 3,
            frozen_frames: 20,
            miss_limit: 10,
            start_tolerance: 0.1,
        }
    }
}

/// Why a [`Servo`] could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum ServoError {
    /// The task could not be planned or its start posture solved.
    Task(TaskError),
    /// The model has more joints than the messages carry.
    TooManyJoints {
        /// The model's `nq`.
        nq: usize,
        /// [`MAX_JOINTS`].
        max: usize,
    },
    /// A [`ServoConfig`] field is out of range.
    Config {
        /// The field's name.
        field: &'static str,
        /// The allowed range.
        allowed: &'static str,
    },
}

impl fmt::Display for ServoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ServoError::Task(e) => write!(f, "task: {e}"),
            ServoError::TooManyJoints { nq, max } => {
                write!(
                    f,
                    "the model has {nq} joints, the messages carry at most {max}"
                )
            }
            ServoError::Config { field, allowed } => write!(f, "{field}: allowed {allowed}"),
        }
    }
}
impl std::error::Error for ServoError {}

/// Why a frame was rejected (counted in [`Status::frames_rejected`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFault {
    /// `version` is not [`INTERFACE_VERSION`].
    Version,
    /// `joint_count` is not the model's `nq`.
    JointCount,
    /// A value is NaN or infinite.
    NonFinite,
    /// The IMU quaternion is not of unit norm (within 10⁻³).
    Orientation,
    /// Every value equals the last good frame's, [`ServoConfig::frozen_frames`] times in a
    /// row.
    Frozen,
}

fn frame_values_equal(a: &SensorFrame, b: &SensorFrame, n: usize) -> bool {
    let bits = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    bits(&a.q[..n], &b.q[..n])
        && bits(&a.qd[..n], &b.qd[..n])
        && bits(a.foot_wrench.as_flattened(), b.foot_wrench.as_flattened())
        && bits(&a.imu_orientation, &b.imu_orientation)
        && bits(&a.imu_angular_velocity, &b.imu_angular_velocity)
        && bits(&a.imu_linear_acceleration, &b.imu_linear_acceleration)
}

fn frame_finite(f: &SensorFrame, n: usize) -> bool {
    let fin = |x: &[f64]| x.iter().all(|v| v.is_finite());
    fin(&f.q[..n])
        && fin(&f.qd[..n])
        && fin(f.foot_wrench.as_flattened())
        && fin(&f.imu_orientation)
        && fin(&f.imu_angular_velocity)
        && fin(&f.imu_linear_acceleration)
        && fin(&f.base_position)
        && fin(&f.base_velocity)
}

/// The servo loop's state and buffers: one [`Servo::tick`] per period.
#[derive(Clone, Debug)]
pub struct Servo {
    model: RobotModel,
    task: Config,
    cfg: ServoConfig,
    start: Start,
    ctl: Controller<PLAN_PHASES>,
    data: KinematicsData,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    /// The last good frame.
    frame: SensorFrame,
    /// The last frame received from a [`DriverLink`] (checked or not).
    rx: SensorFrame,
    have_frame: bool,
    /// The last good frame's CoM (world, m) and stamp (ns).
    prev_com: Option<([f64; 3], u64)>,
    com_velocity: [f64; 3],
    base_position: [f64; 3],
    state: LoopState,
    reason: SafeReason,
    status: Status,
    consecutive_rejects: u32,
    consecutive_misses: u32,
    stale_ticks: u32,
    frozen_run: u32,
    since_touchdown: f64,
    last_phase: Option<PhaseLabel>,
    command: JointCommand,
    plan: PlanTelemetry,
    last_fault: Option<FrameFault>,
    control_error: Option<ControlError>,
    completed: bool,
    /// A live task's end was asked for ([`Servo::request_end`]).
    end_requested: bool,
}

impl Servo {
    /// Plan `task` for `model` and preallocate everything a tick needs. Needs a deep
    /// stack (see [`crate::task::prepare`]: at least 8 MiB).
    pub fn new(model: RobotModel, task: Config, cfg: ServoConfig) -> Result<Self, ServoError> {
        if model.nq > MAX_JOINTS {
            return Err(ServoError::TooManyJoints {
                nq: model.nq,
                max: MAX_JOINTS,
            });
        }
        for (field, v) in [
            ("stale_periods", cfg.stale_periods),
            ("reject_limit", cfg.reject_limit),
            ("frozen_frames", cfg.frozen_frames),
            ("miss_limit", cfg.miss_limit),
        ] {
            if v == 0 {
                return Err(ServoError::Config {
                    field,
                    allowed: "1 or more",
                });
            }
        }
        if !(cfg.start_tolerance.is_finite() && cfg.start_tolerance > 0.0) {
            return Err(ServoError::Config {
                field: "start_tolerance",
                allowed: "finite and > 0 rad",
            });
        }
        let start = prepare(&model, &task).map_err(ServoError::Task)?;
        let ctl = start.controller(&model, task.control);
        let nq = model.nq;
        let base = start.base;
        let mut command = JointCommand {
            joint_count: nq as u32,
            ..JointCommand::default()
        };
        command.q_ref[..nq].copy_from_slice(&start.q);
        Ok(Servo {
            data: KinematicsData::new(&model),
            q: start.q.clone(),
            qd: vec![0.0; nq],
            tau: vec![0.0; nq],
            ctl,
            start,
            model,
            task,
            cfg,
            frame: SensorFrame::default(),
            rx: SensorFrame::default(),
            have_frame: false,
            prev_com: None,
            com_velocity: [0.0; 3],
            base_position: [base.x, base.y, base.z],
            state: LoopState::Waiting,
            reason: SafeReason::None,
            status: Status {
                version: INTERFACE_VERSION,
                ..Status::default()
            },
            consecutive_rejects: 0,
            consecutive_misses: 0,
            stale_ticks: 0,
            frozen_run: 0,
            since_touchdown: f64::INFINITY,
            last_phase: None,
            command,
            plan: PlanTelemetry {
                version: INTERFACE_VERSION,
                support_foot: -1,
                ..PlanTelemetry::default()
            },
            last_fault: None,
            control_error: None,
            completed: false,
            end_requested: false,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The task.
    pub fn task(&self) -> &Config {
        &self.task
    }

    /// Where the task starts (the posture a driver must present before the plan runs).
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// Ask the live gait for `command` ([`crate::task::Config::live`]; see
    /// [`crate::commanded`]): it applies at the sequencer's next feasible phase boundary,
    /// [`crate::commanded::CommandedGait::lead`] ticks ahead of the robot.
    pub fn gait_command(
        &mut self,
        command: ezr_core::sequencer::GaitCommand,
    ) -> Result<(), crate::commanded::GaitCommandError> {
        self.ctl.command(command)
    }

    /// The live gait, when the task's plan is designed while it runs.
    pub fn commanded(&self) -> Option<&crate::commanded::CommandedGait> {
        self.ctl.commanded()
    }

    /// End a live task ([`crate::task::Config::live`]) once the robot stands at rest on
    /// the stand command (the loop then holds that posture, as at a plan's end,
    /// [`LoopState::Finished`]); until then it runs on. A task planned ahead ends with its
    /// plan anyway.
    pub fn request_end(&mut self) {
        self.end_requested = true;
    }

    /// Whether the plan ran to its end (the loop may have gone safe afterwards, when the
    /// driver left).
    pub fn completed(&self) -> bool {
        self.completed
    }

    /// The loop's state.
    pub fn state(&self) -> LoopState {
        self.state
    }

    /// Why the loop is safe ([`SafeReason::None`] when it is not).
    pub fn reason(&self) -> SafeReason {
        self.reason
    }

    /// The last frame fault, if any frame was rejected.
    pub fn last_fault(&self) -> Option<FrameFault> {
        self.last_fault
    }

    /// The control block's error that made the loop safe ([`SafeReason::ControlFailed`]).
    pub fn control_error(&self) -> Option<&ControlError> {
        self.control_error.as_ref()
    }

    /// The status after the last tick (`stamp_ns` as given to it).
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// The command of the last tick.
    pub fn command(&self) -> &JointCommand {
        &self.command
    }

    /// The last frame the checks accepted (the one the feedback is built from).
    pub fn last_good_frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// The plan telemetry of the last tick.
    pub fn plan_telemetry(&self) -> &PlanTelemetry {
        &self.plan
    }

    /// The loop's last tick missed `missed` deadlines (0: it ended in time). Counted in
    /// every state; only a running or finished loop goes safe on them (a waiting one has
    /// nothing to hold).
    pub fn note_misses(&mut self, missed: u64) {
        self.status.deadline_misses = self.status.deadline_misses.saturating_add(missed);
        if self.state == LoopState::Waiting {
            self.consecutive_misses = 0;
        } else if missed > 0 {
            self.consecutive_misses = self.consecutive_misses.saturating_add(1);
            if self.consecutive_misses >= self.cfg.miss_limit {
                self.go_safe(SafeReason::Overruns);
            }
        } else {
            self.consecutive_misses = 0;
        }
    }

    fn go_safe(&mut self, reason: SafeReason) {
        if self.state == LoopState::Safe {
            return;
        }
        self.state = LoopState::Safe;
        self.reason = reason;
    }

    fn check(&mut self, f: &SensorFrame) -> Result<(), FrameFault> {
        let n = self.model.nq;
        if f.version != INTERFACE_VERSION {
            return Err(FrameFault::Version);
        }
        if f.joint_count as usize != n {
            return Err(FrameFault::JointCount);
        }
        if !frame_finite(f, n) {
            return Err(FrameFault::NonFinite);
        }
        let norm = f.imu_orientation.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(FrameFault::Orientation);
        }
        if self.have_frame && frame_values_equal(f, &self.frame, n) {
            self.frozen_run = self.frozen_run.saturating_add(1);
            if self.frozen_run >= self.cfg.frozen_frames {
                return Err(FrameFault::Frozen);
            }
        } else {
            self.frozen_run = 0;
        }
        Ok(())
    }

    /// One whole loop tick against `link` at `now_ns` (the loop's monotonic clock): take
    /// the newest frame, ask whether the driver lives when none came, [`Servo::tick`], and
    /// hand the command, the plan telemetry and the status to the link. Returns whether the
    /// link delivered them. Allocates nothing of its own.
    pub fn cycle<L: DriverLink + ?Sized>(&mut self, link: &mut L, now_ns: u64) -> bool {
        let fresh = link.receive(now_ns, &mut self.rx);
        let alive = fresh || link.driver_alive(&self.rx);
        let rx = self.rx;
        self.tick(fresh.then_some(&rx), alive, now_ns);
        link.send(&self.command, &self.plan, &self.status)
    }

    /// One tick at `now_ns` (the loop's monotonic clock). `frame`: the newest sensor frame
    /// received since the last tick (`None`: none came); `driver_alive`: whether the
    /// driver's process still exists (asked only when no frame came). The command and the
    /// plan telemetry to publish are then in [`Servo::command`] and
    /// [`Servo::plan_telemetry`], the health in [`Servo::status`].
    pub fn tick(&mut self, frame: Option<&SensorFrame>, driver_alive: bool, now_ns: u64) {
        self.status.tick = self.status.tick.saturating_add(1);
        self.status.stamp_ns = now_ns;
        let mut fresh = false;
        match frame {
            Some(f) => match self.check(f) {
                Ok(()) => {
                    self.frame = *f;
                    self.have_frame = true;
                    self.status.frames_received = self.status.frames_received.saturating_add(1);
                    self.consecutive_rejects = 0;
                    self.stale_ticks = 0;
                    fresh = true;
                }
                Err(fault) => {
                    self.last_fault = Some(fault);
                    self.status.frames_rejected = self.status.frames_rejected.saturating_add(1);
                    self.consecutive_rejects = self.consecutive_rejects.saturating_add(1);
                    if self.consecutive_rejects >= self.cfg.reject_limit
                        && self.state != LoopState::Waiting
                    {
                        self.go_safe(SafeReason::Rejected);
                    }
                }
            },
            None => {
                self.status.ticks_without_frame = self.status.ticks_without_frame.saturating_add(1);
                if self.state != LoopState::Waiting {
                    self.stale_ticks = self.stale_ticks.saturating_add(1);
                    if !driver_alive {
                        self.go_safe(SafeReason::DriverDead);
                    } else if self.stale_ticks >= self.cfg.stale_periods {
                        self.go_safe(SafeReason::Stale);
                    }
                }
            }
        }
        if self.state == LoopState::Waiting && fresh {
            let n = self.model.nq;
            let off = self.frame.q[..n]
                .iter()
                .zip(&self.start.q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if off <= self.cfg.start_tolerance {
                self.state = LoopState::Running;
                let c = self.start.sample.com;
                // The first CoM velocity is the plan's (a run starts in motion).
                self.com_velocity = c.v;
            }
        }
        match self.state {
            LoopState::Waiting => self.command_off(),
            LoopState::Running => self.control(fresh),
            LoopState::Finished => {}
            LoopState::Safe => self.command_hold(),
        }
        self.command.sequence += 1;
        self.command.stamp_ns = now_ns;
        self.command.sensor_sequence = self.frame.sequence;
        self.plan.command_sequence = self.command.sequence;
        self.status.state = self.state as u32;
        self.status.reason = self.reason as u32;
        self.status.plan_time = self.ctl.planner.current().t;
    }

    fn command_off(&mut self) {
        let c = &mut self.command;
        c.mode = CommandMode::Off as u32;
        c.kp = [0.0; MAX_JOINTS];
        c.kd = [0.0; MAX_JOINTS];
        c.tau_ff = [0.0; MAX_JOINTS];
        c.qd_ref = [0.0; MAX_JOINTS];
    }

    fn command_hold(&mut self) {
        if self.command.mode == CommandMode::Hold as u32 {
            return;
        }
        let n = self.model.nq;
        let g = self.task.landing_servo;
        let c = &mut self.command;
        c.mode = CommandMode::Hold as u32;
        if self.have_frame {
            c.q_ref[..n].copy_from_slice(&self.frame.q[..n]);
        }
        c.qd_ref = [0.0; MAX_JOINTS];
        c.tau_ff = [0.0; MAX_JOINTS];
        c.kp[..n].fill(g.kp);
        c.kd[..n].fill(g.kd);
        c.max_torque[..n].fill(g.max_torque);
    }

    /// Forward kinematics of the last good frame at the estimated base pose (into
    /// `self.data`): the base position from the frame's estimate or, without one, from
    /// leg odometry (in support the stance sole stays where the plan put it; in flight the
    /// base keeps the planned CoM). A new frame also updates the CoM velocity (difference
    /// of the CoM over the frames' stamps).
    fn kinematics(&mut self, fresh: bool) -> UnitQuaternion<f64> {
        let n = self.model.nq;
        let f = &self.frame;
        // The frame checks refused a zero or non-finite orientation.
        let rot = f.orientation().unwrap_or_else(UnitQuaternion::identity);
        if fresh {
            if f.base_valid != 0 {
                self.base_position = f.base_position;
            } else {
                let s = self.ctl.planner.current();
                let probe = Isometry3::from_parts(Translation3::identity(), rot);
                forward(&self.model, &mut self.data, &probe, &f.q[..n]);
                let shift = match s.support_foot {
                    Some(foot) => {
                        let sole = sole_pose(&self.model, &self.data, foot.index())
                            .translation
                            .vector;
                        Vector3::from(s.feet[foot.index()]) - sole
                    }
                    None => Vector3::from(s.com.p) - com(&self.model, &self.data),
                };
                self.base_position = [shift.x, shift.y, shift.z];
            }
        }
        let b = self.base_position;
        let pose = Isometry3::from_parts(Translation3::new(b[0], b[1], b[2]), rot);
        forward(&self.model, &mut self.data, &pose, &f.q[..n]);
        if fresh {
            let c = com(&self.model, &self.data);
            let c = [c.x, c.y, c.z];
            if let Some((p, stamp)) = self.prev_com {
                let dt = if f.stamp_ns > stamp {
                    (f.stamp_ns - stamp) as f64 * 1e-9
                } else {
                    self.task.dt
                };
                self.com_velocity = [0, 1, 2].map(|i| (c[i] - p[i]) / dt);
            }
            self.prev_com = Some((c, f.stamp_ns));
        }
        rot
    }

    /// The control block's input from the last good frame (forward kinematics at the
    /// estimated base pose, ZMP from the foot wrenches).
    fn feedback(&mut self, fresh: bool) -> Feedback {
        let rot = self.kinematics(fresh);
        let f = &self.frame;
        let soles = [0, 1].map(|leg| sole_pose(&self.model, &self.data, leg));
        let c = com(&self.model, &self.data);
        let mut foot_force = [0.0; 2];
        let mut foot_cop = [None; 2];
        let (mut zx, mut zy, mut total) = (0.0, 0.0, 0.0);
        for leg in 0..2 {
            let [fx, fy, fz, tx, ty, _] = f.foot_wrench[leg];
            let world = soles[leg].rotation * Vector3::new(fx, fy, fz);
            foot_force[leg] = world.z;
            if fz > COP_MIN_FORCE && world.z > COP_MIN_FORCE {
                // Centre of pressure in the sole frame, on its bottom face.
                foot_cop[leg] = Some([-ty / fz, tx / fz]);
                let cop = soles[leg] * Point3::new(-ty / fz, tx / fz, 0.0);
                zx += world.z * cop.x;
                zy += world.z * cop.y;
                total += world.z;
            }
        }
        Feedback {
            zmp: (total > 0.0).then(|| [zx / total, zy / total]),
            com: [c.x, c.y, c.z],
            com_velocity: self.com_velocity,
            base_rotation: rot,
            soles,
            foot_force,
            foot_cop,
        }
    }

    fn control(&mut self, fresh: bool) {
        let fb = self.feedback(fresh);
        let out = self
            .ctl
            .tick(&self.model, &fb, &mut self.q, &mut self.qd, &mut self.tau);
        let cmd = match out {
            Ok(c) => c,
            Err(e) => {
                self.control_error = Some(e);
                self.go_safe(SafeReason::ControlFailed);
                self.command_hold();
                return;
            }
        };
        if cmd.ik_budget_exhausted {
            self.status.ik_budget_exhausted = self.status.ik_budget_exhausted.saturating_add(1);
        }
        let s = cmd.sample;
        if self.last_phase == Some(PhaseLabel::Flight) && s.phase == Some(PhaseLabel::Support) {
            self.since_touchdown = 0.0;
        }
        self.last_phase = s.phase;
        self.since_touchdown += self.task.dt;
        let soft = landing_share(&self.task, &s, self.since_touchdown, fb.foot_force);
        let (normal, landing) = (self.task.servo, self.task.landing_servo);
        let leg_gains = soft.map(|w| {
            if w > 0.0 {
                normal.towards(&landing, w)
            } else {
                normal
            }
        });
        let n = self.model.nq;
        let c = &mut self.command;
        c.mode = CommandMode::Track as u32;
        for i in 0..n {
            let mut g = normal;
            for (leg, l) in self.model.legs.iter().enumerate() {
                if l.q.contains(&i) {
                    g = leg_gains[leg];
                }
            }
            c.q_ref[i] = self.q[i];
            c.qd_ref[i] = g.rate_feedforward * self.qd[i];
            c.tau_ff[i] = self.tau[i].clamp(-g.max_torque, g.max_torque);
            c.kp[i] = g.kp;
            c.kd[i] = g.kd;
            c.max_torque[i] = g.max_torque;
        }
        let p = &mut self.plan;
        p.t = s.t;
        p.phase = match s.phase {
            None => 0,
            Some(PhaseLabel::Support) => 1,
            Some(PhaseLabel::Flight) => 2,
            Some(PhaseLabel::Stand) => 3,
        };
        p.support_foot = s.support_foot.map_or(-1, |f| f.index() as i32);
        let plan = cmd.plan;
        p.com_ref = plan.com.p;
        p.com_cmd = cmd.com_target;
        p.com_driven = s.com.p;
        p.feet_ref = plan.feet;
        p.heading = plan.heading;
        p.grf_ref = plan.grf_z;
        // A stand's ZMP is about its frame's origin (the CoM less its stand-frame position).
        let origin = match (plan.support_foot, plan.com_support) {
            (Some(f), _) => Some(plan.feet[f.index()]),
            (None, Some(rel)) if plan.phase == Some(PhaseLabel::Stand) => Some([
                plan.com.p[0] - rel.p[0],
                plan.com.p[1] - rel.p[1],
                plan.com.p[2] - rel.p[2],
            ]),
            _ => None,
        };
        match (origin, plan.zmp, s.zmp) {
            (Some(sole), Some(z), Some(zc)) => {
                let d = cmd.zmp_shift;
                p.zmp_valid = 1;
                p.zmp_ref = [sole[0] + z[0] + d[0], sole[1] + z[1] + d[1]];
                p.zmp_cmd = [sole[0] + zc[0] + d[0], sole[1] + zc[1] + d[1]];
                p.stance_sole = sole;
            }
            _ => {
                p.zmp_valid = 0;
                p.zmp_ref = [0.0; 2];
                p.zmp_cmd = [0.0; 2];
                p.stance_sole = [0.0; 3];
            }
        }
        let live_done = self.end_requested
            && self.ctl.current_phase() == Some(PhaseLabel::Stand)
            && self.ctl.commanded().is_some_and(|g| g.at_rest());
        if self.ctl.planner.is_finished() || live_done {
            // Hold the last posture with the servo, at rest.
            self.state = LoopState::Finished;
            self.completed = true;
            self.command.qd_ref = [0.0; MAX_JOINTS];
            p.phase = 0;
        }
    }
}
