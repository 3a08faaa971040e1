//! A minimal mock driver: a kinematic echo of the commands, for tests and for bringing up
//! a loop without hardware. Its joints close [`SERVO_LAG`] of the error to each command's
//! references per command (a first-order servo), its base
//! is left to the loop's leg odometry (`base_valid = 0`), and the foot the plan stands on
//! (from the loop's plan telemetry; the start's stance foot before the plan runs) carries
//! the robot's weight at the sole centre; in a planned stand (double support) each foot
//! carries half of it; in a planned flight neither foot does. Faults can be injected (see [`MockFaults`]).
//!
//! Like a real force sensor, its force reading is never exactly constant: it carries a
//! deterministic dither of a few mN, so only an injected freeze looks frozen to the loop.

#[cfg(feature = "ipc")]
use crate::ipc::{DriverPorts, receive_newest, send};
use crate::link::DriverLink;
use crate::msg::{
    CommandMode, INTERFACE_VERSION, JointCommand, MAX_JOINTS, PlanTelemetry, SensorFrame, Status,
};
use crate::os;
use crate::robot::RobotModel;
use crate::task::Start;
use std::fmt;

/// Share of the remaining error each joint closes per command (a first-order servo; a
/// perfect echo would make the loop's swing-height feedback, tuned for real servos' lag,
/// oscillate).
pub const SERVO_LAG: f64 = 0.3;

/// Faults the mock driver injects, counted in frames published (`None`: never).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MockFaults {
    /// Stop publishing (but keep running) after this many frames.
    pub stop_after: Option<u64>,
    /// Publish NaN joint positions from this frame on.
    pub nan_after: Option<u64>,
    /// Repeat the same values (new sequence numbers) from this frame on.
    pub freeze_after: Option<u64>,
    /// Publish this interface version instead of [`INTERFACE_VERSION`].
    pub version: Option<u32>,
}

/// Why a mock driver could not be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MockError {
    /// The model has more joints than the messages carry (or a start posture of another
    /// length).
    TooManyJoints {
        /// The model's `nq`.
        nq: usize,
        /// [`MAX_JOINTS`].
        max: usize,
    },
}

impl fmt::Display for MockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MockError::TooManyJoints { nq, max } => {
                write!(
                    f,
                    "the model has {nq} joints, the messages carry at most {max}"
                )
            }
        }
    }
}
impl std::error::Error for MockError {}

/// The mock driver's state.
#[derive(Clone, Debug)]
pub struct MockDriver {
    frame: SensorFrame,
    frozen: Option<SensorFrame>,
    faults: MockFaults,
    published: u64,
    weight: f64,
    /// The loaded foot (`None`: a planned flight, no load).
    stance: Option<usize>,
    /// A planned stand: both feet loaded, half the weight each.
    both: bool,
    /// Commands applied.
    pub commands: u64,
    /// The last command applied.
    pub last_command: JointCommand,
}

impl MockDriver {
    /// A driver standing at `start`'s posture. Refuses a model with more joints than the
    /// messages carry.
    pub fn new(model: &RobotModel, start: &Start, faults: MockFaults) -> Result<Self, MockError> {
        if model.nq > MAX_JOINTS || start.q.len() != model.nq {
            return Err(MockError::TooManyJoints {
                nq: model.nq,
                max: MAX_JOINTS,
            });
        }
        let mut frame = SensorFrame {
            joint_count: model.nq as u32,
            driver_pid: os::pid(),
            ..SensorFrame::default()
        };
        frame.q[..model.nq].copy_from_slice(&start.q);
        Ok(MockDriver {
            frame,
            frozen: None,
            faults,
            published: 0,
            weight: model.mass * ezr_core::body::STANDARD_GRAVITY,
            stance: Some(start.sample.support_foot.map_or(1, |f| f.index())),
            both: start.sample.phase == Some(ezr_core::plan::PhaseLabel::Stand),
            commands: 0,
            last_command: JointCommand::default(),
        })
    }

    /// Apply a command: the joints take its references (not in [`CommandMode::Off`]).
    pub fn apply(&mut self, cmd: &JointCommand) {
        self.commands += 1;
        self.last_command = *cmd;
        if CommandMode::from_u32(cmd.mode).is_some_and(|m| m != CommandMode::Off) {
            let n = (self.frame.joint_count as usize).min(MAX_JOINTS);
            for i in 0..n {
                let step = SERVO_LAG * (cmd.q_ref[i] - self.frame.q[i]);
                self.frame.q[i] += step;
                self.frame.qd[i] = cmd.qd_ref[i];
            }
        }
    }

    /// Take the plan's stance foot from the loop's telemetry: the next frames load it (in a
    /// planned flight, no foot; in a stand, both); a telemetry without a phase (before the
    /// start, after the end) keeps the feet loaded so far.
    pub fn note_plan(&mut self, plan: &PlanTelemetry) {
        match plan.phase {
            1 => {
                self.stance = usize::try_from(plan.support_foot).ok().filter(|&f| f < 2);
                self.both = false;
            }
            2 => {
                self.stance = None;
                self.both = false;
            }
            3 => self.both = true,
            _ => {}
        }
    }

    /// The next frame to publish at `stamp_ns`, or `None` once publishing stopped.
    pub fn next_frame(&mut self, stamp_ns: u64) -> Option<SensorFrame> {
        let k = self.published;
        if self.faults.stop_after.is_some_and(|s| k >= s) {
            return None;
        }
        self.published += 1;
        let mut f = self.frame;
        f.sequence = k + 1;
        f.stamp_ns = stamp_ns;
        f.version = self.faults.version.unwrap_or(INTERFACE_VERSION);
        f.foot_wrench = [[0.0; 6]; 2];
        let dither = 1e-3 * (k % 7) as f64;
        if self.both {
            for w in &mut f.foot_wrench {
                w[2] = 0.5 * self.weight + dither;
            }
        } else if let Some(leg) = self.stance {
            f.foot_wrench[leg][2] = self.weight + dither;
        }
        if self.faults.freeze_after.is_some_and(|s| k >= s) {
            let held = *self.frozen.get_or_insert(f);
            f = SensorFrame {
                sequence: k + 1,
                stamp_ns,
                ..held
            };
        }
        if self.faults.nan_after.is_some_and(|s| k >= s) {
            f.q[0] = f64::NAN;
        }
        Some(f)
    }

    /// The driver's present state as a frame (the values its next frame carries, before
    /// faults).
    pub fn last_frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// Frames published.
    pub fn published(&self) -> u64 {
        self.published
    }

    #[cfg(feature = "ipc")]
    /// One driver period on `ports`: apply the newest command, publish the next frame.
    pub fn cycle(&mut self, ports: &DriverPorts, stamp_ns: u64) {
        let mut cmd = self.last_command;
        if receive_newest(&ports.commands, &mut cmd) {
            self.apply(&cmd);
        }
        let mut plan = PlanTelemetry::default();
        if receive_newest(&ports.plan, &mut plan) {
            self.note_plan(&plan);
        }
        if let Some(f) = self.next_frame(stamp_ns) {
            send(&ports.sensors, &f);
        }
    }
}

/// Lockstep: a received frame is the mock's next one (stamped with the loop's clock), and
/// the tick's command and plan are applied at once.
impl DriverLink for MockDriver {
    fn receive(&mut self, now_ns: u64, frame: &mut SensorFrame) -> bool {
        match self.next_frame(now_ns) {
            Some(f) => {
                *frame = f;
                true
            }
            None => false,
        }
    }

    fn send(&mut self, command: &JointCommand, plan: &PlanTelemetry, _status: &Status) -> bool {
        self.apply(command);
        self.note_plan(plan);
        true
    }
}
