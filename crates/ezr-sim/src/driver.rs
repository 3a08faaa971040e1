//! The simulated robot as an iceoryx2 driver: the servo loop (`ezr-rt loop`) runs in its
//! own process against it exactly as against hardware.
//!
//! The driver publishes a [`SensorFrame`] (joint encoders, foot wrenches in the sole
//! frames, the base's orientation and angular velocity as an IMU, and the base pose and
//! velocity as a perfect state estimate), waits for the loop's next [`JointCommand`],
//! applies its servo law, and publishes the next frame: the simulation advances one physics
//! step per loop tick (the command's sequence number counts the ticks), so simulated time
//! follows the loop's ticks whatever the machine's speed. When the driver falls behind
//! (the loop ran k ticks since the command it took last), it runs k steps under the newest
//! command, as a real robot would have moved meanwhile. It records the plan telemetry with
//! each command, measures the same metrics as the in-process simulation, and reports on
//! stderr how long it took from a command to the next frame.

use crate::scenario::{Metrics, Record, ScenarioError, fall, metrics};
use crate::world::{ServoGains, SimRobot};
use ezr_core::plan::{Foot, PhaseLabel};
use ezr_rt::ipc::{ConnectError, DriverPorts, receive_newest, send};
use ezr_rt::msg::{
    CommandMode, JointCommand, LoopState, PlanTelemetry, SafeReason, SensorFrame, Services,
    Status,
};
use ezr_rt::os;
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{Config, prepare};
use nalgebra::{Point3, Vector3};
use std::fmt;

/// Most physics steps run for one command (when the driver fell this many ticks behind
/// the loop, the rest are dropped).
const MAX_CATCH_UP: u64 = 1000;

/// Why the simulated driver stopped with an error (a fall is not one: see
/// [`Metrics::fell`]).
#[derive(Debug, Clone, PartialEq)]
pub enum DriverError {
    /// The task could not be set up, or the simulation refused a command.
    Scenario(ScenarioError),
    /// The iceoryx2 ports could not connect.
    Connect(ConnectError),
    /// No new command for [`DriverOptions::timeout_s`] seconds of wall time.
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
            DriverError::Connect(e) => write!(f, "{e}"),
            DriverError::LoopSilent { t } => {
                write!(f, "no command from the loop (simulated time {t:.3} s)")
            }
            DriverError::TooManyJoints { nq } => write!(
                f,
                "the model has {nq} joints, the messages carry at most {}",
                ezr_rt::msg::MAX_JOINTS
            ),
            DriverError::BadCommand { what } => write!(f, "command refused: {what}"),
        }
    }
}
impl std::error::Error for DriverError {}

/// How the simulated driver runs.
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

/// The sensor frame of the simulation's present state.
fn frame(model: &RobotModel, sim: &SimRobot, seq: u64) -> SensorFrame {
    let n = model.nq;
    let meas = sim.measure();
    let mut f = SensorFrame {
        joint_count: n as u32,
        sequence: seq,
        stamp_ns: (sim.time() * 1e9).round() as u64,
        driver_pid: os::pid(),
        base_valid: 1,
        ..SensorFrame::default()
    };
    f.q[..n].copy_from_slice(&meas.q[..n]);
    f.qd[..n].copy_from_slice(&sim.joint_velocities()[..n]);
    let base = sim.link_pose(0);
    let r = base.rotation;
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

/// Run `cfg`'s scenario in physics as the driver of a loop on `services`: returns the
/// metrics (as [`crate::scenario::simulate`] measures them) and the per-tick records.
pub fn run_driver(
    model: &RobotModel,
    cfg: &Config,
    services: &Services,
    opts: &DriverOptions,
) -> Result<(Metrics, Vec<Record>), DriverError> {
    if model.nq > ezr_rt::msg::MAX_JOINTS {
        return Err(DriverError::TooManyJoints { nq: model.nq });
    }
    let start = prepare(model, cfg).map_err(|e| DriverError::Scenario(e.into()))?;
    let mut sim = SimRobot::new(model, &start.base_pose(), &start.q, cfg.servo, cfg.dt)
        .map_err(|e| DriverError::Scenario(ScenarioError::Sim(e)))?;
    let v = start.base_velocity;
    sim.set_base_velocity([v.x, v.y, v.z]);
    sim.set_joint_velocities(&start.qd);
    let ports = DriverPorts::connect(services, "ezr_sim_driver").map_err(DriverError::Connect)?;
    let n = model.nq;
    let mut seq = 1;
    send(&ports.sensors, &frame(model, &sim, seq));
    let mut meas = sim.measure();
    let start_rpy = meas.base_rpy;
    let start_z = meas.base_position[2];
    let mut records: Vec<Record> = Vec::with_capacity(start.planner.sample_count());
    let mut cmd = JointCommand::default();
    let mut last_cmd = 0;
    let mut plan = PlanTelemetry::default();
    let mut status = Status::default();
    let mut fell = false;
    let mut stop = None;
    let timeout_ns = (opts.timeout_s.max(0.001) * 1e9) as u64;
    let mut waiting_since = os::now_ns();
    let mut answer = ezr_rt::timing::Histogram::default();
    let (mut q_ref, mut qd_ref, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    loop {
        if !receive_newest(&ports.commands, &mut cmd) || cmd.sequence <= last_cmd {
            if os::now_ns() - waiting_since > timeout_ns {
                return Err(DriverError::LoopSilent { t: sim.time() });
            }
            // Poll without sleeping: a sleep of a few µs can take milliseconds on a busy
            // machine, and a late frame is stale feedback for the loop.
            std::thread::yield_now();
            continue;
        }
        waiting_since = os::now_ns();
        let got_at = waiting_since;
        // Ticks the loop ran since the last command taken (more than one when this driver
        // fell behind): the physics runs them all, as a real robot's would, under the
        // newest command.
        let ticks = (cmd.sequence - last_cmd).min(MAX_CATCH_UP);
        last_cmd = cmd.sequence;
        if cmd.joint_count as usize != n {
            return Err(DriverError::BadCommand {
                what: "joint_count is not the model's",
            });
        }
        let Some(mode) = CommandMode::from_u32(cmd.mode) else {
            return Err(DriverError::BadCommand { what: "unknown mode" });
        };
        receive_newest(&ports.status, &mut status);
        if LoopState::from_u32(status.state) == Some(LoopState::Finished) {
            break;
        }
        if mode == CommandMode::Off {
            // The loop waits for a frame at the start posture: show it the present one.
            seq += 1;
            send(&ports.sensors, &frame(model, &sim, seq));
            continue;
        }
        let gains_ok = [&cmd.kp, &cmd.kd, &cmd.max_torque]
            .iter()
            .all(|g| g[..n].iter().all(|v| v.is_finite() && *v >= 0.0));
        if !gains_ok {
            return Err(DriverError::BadCommand {
                what: "kp, kd and max_torque must be finite and >= 0",
            });
        }
        for i in 0..n {
            sim.set_joint_gains(
                i,
                ServoGains {
                    kp: cmd.kp[i],
                    kd: cmd.kd[i],
                    max_torque: cmd.max_torque[i],
                    rate_feedforward: 1.0,
                },
            );
            q_ref[i] = cmd.q_ref[i];
            qd_ref[i] = cmd.qd_ref[i];
            tau[i] = cmd.tau_ff[i];
        }
        let soles = [0, 1].map(|leg| {
            let p = sim.sole_pose(model, leg).translation;
            [p.x, p.y, p.z]
        });
        for _ in 0..ticks {
            sim.step_with(&q_ref, Some(&qd_ref), Some(&tau))
                .map_err(|e| DriverError::Scenario(ScenarioError::Sim(e)))?;
        }
        seq += 1;
        send(&ports.sensors, &frame(model, &sim, seq));
        answer.record(os::now_ns() - got_at);
        meas = sim.measure();
        receive_newest(&ports.plan, &mut plan);
        let support_foot = match plan.support_foot {
            0 => Some(Foot::Left),
            1 => Some(Foot::Right),
            _ => None,
        };
        if mode == CommandMode::Track {
            records.push(Record {
                t: plan.t,
                phase: match plan.phase {
                    1 => Some(PhaseLabel::Support),
                    2 => Some(PhaseLabel::Flight),
                    _ => None,
                },
                support_foot,
                stance_sole: (plan.zmp_valid != 0).then_some(plan.stance_sole),
                soles,
                com_ref: plan.com_ref,
                zmp_ref: (plan.zmp_valid != 0).then_some(plan.zmp_ref),
                grf_ref: plan.grf_ref,
                q_ref: q_ref.clone(),
                measured: meas.clone(),
            });
        }
        if let Some(why) = fall(&meas, start_rpy, start_z) {
            fell = true;
            stop = Some(why);
            break;
        }
        if mode == CommandMode::Hold {
            let reason = SafeReason::from_u32(status.reason).unwrap_or(SafeReason::None);
            stop = Some(format!("t = {:.3} s: the loop went safe ({reason:?})", meas.t));
            break;
        }
    }
    let mut m = metrics(model, &records, fell, start.flights_planned, start_rpy);
    m.stop_reason = stop;
    eprintln!("driver: command to next frame {}", answer.summary());
    Ok((m, records))
}
