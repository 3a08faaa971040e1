//! The simulated robot as a driver of the servo tick, in process or over iceoryx2.
//!
//! [`SimDriver`] is the rapier world behind the driver interface of `ezr_rt::msg`: it
//! produces a [`SensorFrame`] (joint encoders, foot wrenches in the sole frames, the base's
//! orientation and angular velocity as an IMU, and the base pose and velocity as a perfect
//! state estimate) and applies a [`JointCommand`] with the servo law a robot's joint
//! controllers run, one physics step per loop tick. It records each tick (plan telemetry,
//! command, measurement) for the metrics and, optionally, the MCAP log.
//!
//! It serves the servo tick two ways, with the same code:
//! - **in process** ([`crate::scenario::simulate`]): it implements
//!   [`DriverLink`], so [`Servo::cycle`](ezr_rt::servo::Servo::cycle) runs against it in
//!   lockstep;
//! - **over iceoryx2** (`run_driver`, feature `ipc`): the servo loop (`ezr-rt loop`) runs
//!   in its own process, exactly as against hardware. The driver waits for the loop's next
//!   command and that tick's plan telemetry and status, applies it and publishes the next
//!   frame: simulated time follows the loop's ticks whatever the machine's speed. When the
//!   driver falls behind (the loop ran k ticks since the command it took last), it runs k
//!   steps under the newest command, as a real robot would have moved meanwhile.
//!
//! When no tick is lost (the loop finds every frame; the driver takes every command with
//! its own tick's telemetry), both ways apply the same commands to the same physics: the
//! metrics and [`CommandDigest`] agree to the bit (tested end to end on a completed jump;
//! a run that ends in the safe state says so in the same words, with the control error's
//! text only in process).

use crate::scenario::{Record, ScenarioError, fall};
use crate::world::{ServoGains, SimRobot};
use ezr_core::plan::{Foot, PhaseLabel};
use ezr_rt::link::DriverLink;
use ezr_rt::msg::{CommandMode, JointCommand, MAX_JOINTS, PlanTelemetry, SensorFrame, Status};
use ezr_rt::os;
use ezr_rt::robot::RobotModel;
use ezr_rt::runlog::{LogEntry, LogSink, Truth};
use ezr_rt::task::{Config, Start};
use nalgebra::{Point3, Vector3};
use std::fmt;

/// Why the simulated driver stopped with an error (a fall is not one: see
/// [`crate::scenario::Metrics::fell`]).
#[derive(Debug, Clone, PartialEq)]
pub enum DriverError {
    /// The task could not be set up, or the simulation refused a command.
    Scenario(ScenarioError),
    /// The iceoryx2 ports could not connect.
    #[cfg(feature = "ipc")]
    Connect(ezr_rt::ipc::ConnectError),
    /// No new command (or its telemetry) for [`DriverOptions::timeout_s`] seconds of wall
    /// time.
    LoopSilent {
        /// Simulated time when it happened, s.
        t: f64,
    },
    /// The model has more joints than the messages carry.
    TooManyJoints {
        /// The model's `nq`.
        nq: usize,
    },
    /// A command's `joint_count` is not the model's `nq`, its mode is unknown, or a gain
    /// or torque limit is not finite and ≥ 0.
    BadCommand {
        /// What is wrong.
        what: &'static str,
    },
}

impl fmt::Display for DriverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriverError::Scenario(e) => write!(f, "{e}"),
            #[cfg(feature = "ipc")]
            DriverError::Connect(e) => write!(f, "{e}"),
            DriverError::LoopSilent { t } => {
                write!(f, "no command from the loop (simulated time {t:.3} s)")
            }
            DriverError::TooManyJoints { nq } => write!(
                f,
                "the model has {nq} joints, the messages carry at most {MAX_JOINTS}"
            ),
            DriverError::BadCommand { what } => write!(f, "command refused: {what}"),
        }
    }
}
impl std::error::Error for DriverError {}

/// A fingerprint of the commands a driver applied: their count and a 64-bit FNV-1a hash
/// of every applied command's mode and, per joint, the bits of `q_ref`, `qd_ref`,
/// `tau_ff`, `kp`, `kd` and `max_torque` (commands in [`CommandMode::Off`] are not
/// applied and not counted). Two runs with equal digests applied the same commands, to
/// the bit, with overwhelming probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandDigest {
    /// Commands applied.
    pub count: u64,
    /// The FNV-1a hash.
    pub hash: u64,
}

impl Default for CommandDigest {
    fn default() -> Self {
        CommandDigest {
            count: 0,
            hash: 0xcbf2_9ce4_8422_2325,
        }
    }
}

impl CommandDigest {
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.hash ^= u64::from(b);
            self.hash = self.hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Add one applied command (its first `n` joints).
    pub fn add(&mut self, cmd: &JointCommand, n: usize) {
        self.count += 1;
        self.word(u64::from(cmd.mode));
        let n = n.min(MAX_JOINTS);
        for v in [
            &cmd.q_ref,
            &cmd.qd_ref,
            &cmd.tau_ff,
            &cmd.kp,
            &cmd.kd,
            &cmd.max_torque,
        ] {
            for x in &v[..n] {
                self.word(x.to_bits());
            }
        }
    }
}

impl fmt::Display for CommandDigest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} commands, digest {:016x}", self.count, self.hash)
    }
}

/// The simulated robot as a driver: the rapier world, the frame it publishes next, and
/// what it recorded.
pub struct SimDriver<'m> {
    model: &'m RobotModel,
    sim: SimRobot,
    /// Sequence number of the last frame produced.
    seq: u64,
    /// A frame the servo has not received yet.
    fresh: bool,
    start_rpy: [f64; 3],
    start_z: f64,
    records: Vec<Record>,
    q_ref: Vec<f64>,
    qd_ref: Vec<f64>,
    tau: Vec<f64>,
    fell: Option<String>,
    error: Option<DriverError>,
    digest: CommandDigest,
    log: Option<LogSink>,
    /// The live view, if any.
    live: Option<ezr_rt::live::LiveSink>,
    /// The frame the servo received last (logged with the tick it fed).
    last_frame: SensorFrame,
}

impl<'m> SimDriver<'m> {
    /// The robot standing (or, for a run, flying) at `start`'s posture and velocity, with
    /// `cfg`'s servo gains and control period.
    pub fn new(model: &'m RobotModel, cfg: &Config, start: &Start) -> Result<Self, DriverError> {
        if model.nq > MAX_JOINTS {
            return Err(DriverError::TooManyJoints { nq: model.nq });
        }
        let mut sim = SimRobot::new(model, &start.base_pose(), &start.q, cfg.servo, cfg.dt)
            .map_err(|e| DriverError::Scenario(ScenarioError::Sim(e)))?;
        let (v, w) = (start.base_velocity, start.base_angular_velocity);
        sim.set_base_velocity([v.x, v.y, v.z], [w.x, w.y, w.z]);
        sim.set_joint_velocities(&start.qd);
        let meas = sim.measure();
        let n = model.nq;
        Ok(SimDriver {
            model,
            start_rpy: meas.base_rpy,
            start_z: meas.base_position[2],
            sim,
            seq: 0,
            fresh: true,
            records: Vec::with_capacity(start.planner.sample_count()),
            q_ref: vec![0.0; n],
            qd_ref: vec![0.0; n],
            tau: vec![0.0; n],
            fell: None,
            error: None,
            digest: CommandDigest::default(),
            log: None,
            live: None,
            last_frame: SensorFrame::default(),
        })
    }

    /// Log every applied tick to `sink`, with the simulation's [`Truth`] (waits for the
    /// writer: nothing is dropped).
    pub fn log_to(&mut self, sink: LogSink) {
        self.log = Some(sink);
    }

    /// Serve every applied tick to the live view `sink` (ticks it is not ready for are
    /// dropped).
    pub fn live_to(&mut self, sink: ezr_rt::live::LiveSink) {
        self.live = Some(sink);
    }

    /// Stop logging and hand the sink back (to [`LogSink::finish`] it).
    pub fn take_log(&mut self) -> Option<LogSink> {
        self.log.take()
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The ticks recorded so far (one per applied tracking command).
    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// Take the records.
    pub fn take_records(&mut self) -> Vec<Record> {
        std::mem::take(&mut self.records)
    }

    /// Why the robot counts as fallen, once it did.
    pub fn fell(&self) -> Option<&str> {
        self.fell.as_deref()
    }

    /// The error that stopped the driver, if any (taken).
    pub fn take_error(&mut self) -> Option<DriverError> {
        self.error.take()
    }

    /// The fingerprint of the commands applied so far.
    pub fn digest(&self) -> CommandDigest {
        self.digest
    }

    /// The base orientation (roll, pitch, yaw, rad) at the start.
    pub fn start_rpy(&self) -> [f64; 3] {
        self.start_rpy
    }

    /// The sensor frame of the simulation's present state (next sequence number).
    pub fn frame(&mut self) -> SensorFrame {
        self.seq += 1;
        let model = self.model;
        let sim = &self.sim;
        let n = model.nq;
        let meas = sim.measure();
        let mut f = SensorFrame {
            joint_count: n as u32,
            sequence: self.seq,
            stamp_ns: (sim.time() * 1e9).round() as u64,
            driver_pid: os::pid(),
            base_valid: 1,
            ..SensorFrame::default()
        };
        f.q[..n].copy_from_slice(&meas.q[..n]);
        f.qd[..n].copy_from_slice(&sim.joint_velocities()[..n]);
        let r = sim.base_pose().rotation;
        f.imu_orientation = [r.w, r.i, r.j, r.k];
        let (v, w) = sim.base_velocity();
        let w_base = r.inverse() * Vector3::from(w);
        f.imu_angular_velocity = [w_base.x, w_base.y, w_base.z];
        let g = r.inverse() * Vector3::new(0.0, 0.0, ezr_core::body::STANDARD_GRAVITY);
        f.imu_linear_acceleration = [g.x, g.y, g.z];
        f.base_position = meas.base_position;
        f.base_velocity = v;
        for leg in 0..2 {
            let c = meas.feet[leg];
            let Some(cop) = c.zmp else { continue };
            let sole = sim.sole_pose(model, leg);
            let force = Vector3::from(c.force);
            // The contact forces act at the centre of pressure on the ground (z = 0).
            let arm = Point3::new(cop[0], cop[1], 0.0) - Point3::from(sole.translation.vector);
            let moment = arm.cross(&force);
            let fs = sole.rotation.inverse() * force;
            let ms = sole.rotation.inverse() * moment;
            f.foot_wrench[leg] = [fs.x, fs.y, fs.z, ms.x, ms.y, ms.z];
        }
        f
    }

    /// Apply one tick's command for `ticks` physics steps (more than one when an iceoryx2
    /// driver fell behind the loop), and record it with the tick's plan telemetry and
    /// status. A command in [`CommandMode::Off`] moves nothing (the loop waits for the
    /// start posture). Afterwards the next frame is ready.
    pub fn apply(
        &mut self,
        cmd: &JointCommand,
        plan: &PlanTelemetry,
        status: &Status,
        ticks: u64,
    ) -> Result<(), DriverError> {
        let n = self.model.nq;
        self.fresh = true;
        if cmd.joint_count as usize != n {
            return Err(DriverError::BadCommand {
                what: "joint_count is not the model's",
            });
        }
        let Some(mode) = CommandMode::from_u32(cmd.mode) else {
            return Err(DriverError::BadCommand {
                what: "unknown mode",
            });
        };
        if mode == CommandMode::Off {
            return Ok(());
        }
        let gains_ok = [&cmd.kp, &cmd.kd, &cmd.max_torque]
            .iter()
            .all(|g| g[..n].iter().all(|v| v.is_finite() && *v >= 0.0));
        if !gains_ok {
            return Err(DriverError::BadCommand {
                what: "kp, kd and max_torque must be finite and >= 0",
            });
        }
        self.digest.add(cmd, n);
        for i in 0..n {
            self.sim.set_joint_gains(
                i,
                ServoGains {
                    kp: cmd.kp[i],
                    kd: cmd.kd[i],
                    max_torque: cmd.max_torque[i],
                    rate_feedforward: 1.0,
                },
            );
            self.q_ref[i] = cmd.q_ref[i];
            self.qd_ref[i] = cmd.qd_ref[i];
            self.tau[i] = cmd.tau_ff[i];
        }
        for _ in 0..ticks.max(1) {
            self.sim
                .step_with(&self.q_ref, Some(&self.qd_ref), Some(&self.tau))
                .map_err(|e| DriverError::Scenario(ScenarioError::Sim(e)))?;
        }
        let meas = self.sim.measure();
        // The soles where they are when the forces and the ZMP are measured.
        let poses = [0, 1].map(|leg| self.sim.sole_pose(self.model, leg));
        let soles = poses.map(|p| [p.translation.x, p.translation.y, p.translation.z]);
        let sole_yaw = poses.map(|p| p.rotation.euler_angles().2);
        if self.log.is_some() || self.live.is_some() {
            let entry = LogEntry {
                frame: self.last_frame,
                command: *cmd,
                plan: *plan,
                status: *status,
                truth: Some(Truth {
                    t: meas.t,
                    com: meas.com,
                    zmp: meas.zmp,
                    grf_z: [meas.feet[0].force_z, meas.feet[1].force_z],
                    foot_zmp: [meas.feet[0].zmp, meas.feet[1].zmp],
                    base_position: meas.base_position,
                    base_rpy: meas.base_rpy,
                    soles,
                }),
            };
            if let Some(log) = &mut self.log {
                log.push_wait(&entry);
            }
            if let Some(live) = &self.live {
                live.push(&entry);
            }
        }
        if mode == CommandMode::Track {
            self.records.push(Record {
                t: plan.t,
                phase: match plan.phase {
                    1 => Some(PhaseLabel::Support),
                    2 => Some(PhaseLabel::Flight),
                    3 => Some(PhaseLabel::Stand),
                    _ => None,
                },
                support_foot: match plan.support_foot {
                    0 => Some(Foot::Left),
                    1 => Some(Foot::Right),
                    _ => None,
                },
                stance_sole: (plan.zmp_valid != 0).then_some(plan.stance_sole),
                soles,
                sole_yaw,
                com_ref: plan.com_ref,
                zmp_ref: (plan.zmp_valid != 0).then_some(plan.zmp_ref),
                zmp_cmd: (plan.zmp_valid != 0).then_some(plan.zmp_cmd),
                com_cmd: plan.com_cmd,
                com_driven: plan.com_driven,
                feet_ref: plan.feet_ref,
                grf_ref: plan.grf_ref,
                heading: plan.heading,
                q_ref: self.q_ref.clone(),
                measured: meas.clone(),
            });
        }
        if self.fell.is_none() {
            self.fell = fall(&meas, self.start_rpy, self.start_z);
        }
        Ok(())
    }
}

/// Lockstep, in process: the frame received is the present state; the tick's messages are
/// applied at once, one physics step. An error is kept for [`SimDriver::take_error`].
impl DriverLink for SimDriver<'_> {
    fn receive(&mut self, _now_ns: u64, frame: &mut SensorFrame) -> bool {
        if !self.fresh {
            return false;
        }
        self.fresh = false;
        *frame = self.frame();
        self.last_frame = *frame;
        true
    }

    fn send(&mut self, command: &JointCommand, plan: &PlanTelemetry, status: &Status) -> bool {
        if self.error.is_some() {
            return false;
        }
        match self.apply(command, plan, status, 1) {
            Ok(()) => true,
            Err(e) => {
                self.error = Some(e);
                false
            }
        }
    }
}

/// How the simulated driver runs over iceoryx2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverOptions {
    /// Wall time without a new command after which the driver gives up, s (default 10;
    /// the first command may take as long as the loop's start).
    pub timeout_s: f64,
}

impl Default for DriverOptions {
    fn default() -> Self {
        DriverOptions { timeout_s: 10.0 }
    }
}

#[cfg(feature = "ipc")]
pub use ipc_driver::run_driver;

#[cfg(feature = "ipc")]
mod ipc_driver {
    use super::{DriverError, DriverOptions, SimDriver};
    use crate::scenario::{Metrics, Record, finish, safe_stop};
    use ezr_rt::ipc::{DriverPorts, receive_newest, send};
    use ezr_rt::msg::{
        CommandMode, JointCommand, LoopState, PlanTelemetry, SafeReason, Services, Status,
    };
    use ezr_rt::os;
    use ezr_rt::robot::RobotModel;
    use ezr_rt::runlog::LogSink;
    use ezr_rt::task::{Config, prepare};

    /// Most physics steps run for one command (when the driver fell this many ticks behind
    /// the loop, the rest are dropped).
    const MAX_CATCH_UP: u64 = 1000;

    /// Run `cfg`'s scenario in physics as the driver of a loop on `services`: returns the
    /// metrics (as [`crate::scenario::simulate`] measures them) and the per-tick records.
    /// With `log`, every applied tick is logged as the in-process simulation logs it.
    pub fn run_driver(
        model: &RobotModel,
        cfg: &Config,
        services: &Services,
        opts: &DriverOptions,
        log: Option<LogSink>,
    ) -> Result<(Metrics, Vec<Record>), DriverError> {
        let start = prepare(model, cfg).map_err(|e| DriverError::Scenario(e.into()))?;
        let mut drv = SimDriver::new(model, cfg, &start)?;
        if let Some(sink) = log {
            drv.log_to(sink);
        }
        let ports =
            DriverPorts::connect(services, "ezr_sim_driver").map_err(DriverError::Connect)?;
        let first = drv.frame();
        drv.last_frame = first;
        send(&ports.sensors, &first);
        let mut cmd = JointCommand::default();
        let mut last_cmd = 0;
        // The last command taken moved the robot (not Off): only then do the ticks since
        // it count as time the robot lived through.
        let mut moving = false;
        let mut plan = PlanTelemetry::default();
        let mut status = Status::default();
        let mut stop = None;
        let mut safe = None;
        let timeout_ns = (opts.timeout_s.max(0.001) * 1e9) as u64;
        let mut answer = ezr_rt::timing::Histogram::default();
        let silent = |since: u64, t: f64| {
            (os::now_ns().saturating_sub(since) > timeout_ns)
                .then_some(DriverError::LoopSilent { t })
        };
        loop {
            let waiting_since = os::now_ns();
            while !receive_newest(&ports.commands, &mut cmd) || cmd.sequence <= last_cmd {
                if let Some(e) = silent(waiting_since, drv.time()) {
                    return Err(e);
                }
                // Poll without sleeping: a sleep of a few µs can take milliseconds on a busy
                // machine, and a late frame is stale feedback for the loop.
                std::thread::yield_now();
            }
            let got_at = os::now_ns();
            // The loop publishes the command, then the plan telemetry and the status of the
            // same tick (the status counts the ticks as the command does): pair the command
            // with exactly those. When a later tick's arrive first (this driver fell
            // behind), take the newest command and pair again.
            loop {
                receive_newest(&ports.plan, &mut plan);
                receive_newest(&ports.status, &mut status);
                if plan.command_sequence == cmd.sequence && status.tick == cmd.sequence {
                    break;
                }
                if plan.command_sequence > cmd.sequence || status.tick > cmd.sequence {
                    receive_newest(&ports.commands, &mut cmd);
                }
                if let Some(e) = silent(got_at, drv.time()) {
                    return Err(e);
                }
                std::thread::yield_now();
            }
            // Ticks the loop ran since the last command taken (more than one when this
            // driver fell behind): the physics runs them all, as a real robot's would,
            // under the newest command. Ticks of Off commands (the loop waiting for the
            // start posture) moved nothing: the first command after them runs one step.
            let ticks = if moving {
                (cmd.sequence - last_cmd).min(MAX_CATCH_UP)
            } else {
                1
            };
            last_cmd = cmd.sequence;
            let mode = CommandMode::from_u32(cmd.mode);
            moving = mode.is_some_and(|m| m != CommandMode::Off);
            drv.apply(&cmd, &plan, &status, ticks)?;
            let next = drv.frame();
            drv.last_frame = next;
            send(&ports.sensors, &next);
            answer.record(os::now_ns().saturating_sub(got_at));
            if let Some(why) = drv.fell() {
                stop = Some(why.to_string());
                break;
            }
            if LoopState::from_u32(status.state) == Some(LoopState::Finished) {
                break;
            }
            if mode == Some(CommandMode::Hold) {
                let reason = SafeReason::from_u32(status.reason).unwrap_or(SafeReason::None);
                // As the in-process run says it (a control failure counts as a fall).
                safe = Some((plan.t, reason));
                break;
            }
        }
        let mut fell = drv.fell().is_some();
        if let Some((t, reason)) = safe {
            let (f, why) = safe_stop(t, reason, None);
            fell |= f;
            stop = Some(why);
        }
        let out = finish(
            model,
            cfg,
            &mut drv,
            start.flights_planned,
            (fell, stop),
            status.ik_budget_exhausted,
        )
        .map_err(DriverError::Scenario)?;
        eprintln!("driver: command to next frame {}", answer.summary());
        Ok(out)
    }
}
