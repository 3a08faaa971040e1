//! The driver interface: the fixed-size messages the servo loop exchanges with hardware
//! drivers over iceoryx2 shared memory (publish-subscribe, zero copy).
//!
//! Every message is `#[repr(C)]`, holds only `u32`, `u64`, `i32` and `f64` fields laid out
//! without padding, and starts with `version` ([`INTERFACE_VERSION`]). The C header
//! `crates/ezr-rt/include/ezr_driver.h` declares the same structs for drivers written in C
//! or C++ (iceoryx2's C and C++ bindings); a test compiles it and checks every size and
//! field offset against these types.
//!
//! iceoryx2 checks the payload's type name and size when a port connects: the type names
//! below carry the interface version (`"ezr.SensorFrame.v2"`), so a driver built against
//! another version or layout is refused at connect (see
//! [`ConnectError::IncompatibleLayout`](crate::ipc::ConnectError::IncompatibleLayout)). The
//! `version` field is checked again on every frame, for drivers that register the type
//! name by hand.
//!
//! Units are SI (m, rad, N, N·m, s; time stamps in ns); "world" is the loop's world frame
//! (x forward, y left, z up, ground at z = 0); joint arrays are in the robot model's `q`
//! order ([`RobotModel::joint_names`](crate::robot::RobotModel::joint_names)), entries past
//! `joint_count` are ignored and should be zero.
//!
//! The services (names configurable, see [`Services`]):
//!
//! | service | type | publisher | subscribers |
//! |---|---|---|---|
//! | `ezr/sensors` | [`SensorFrame`] | the driver | the loop |
//! | `ezr/commands` | [`JointCommand`] | the loop | the driver |
//! | `ezr/status` | [`Status`] | the loop | monitors, the driver |
//! | `ezr/plan` | [`PlanTelemetry`] | the loop | monitors, the simulation |
//! | `ezr/gait` | [`GaitCommandMsg`] | an operator (`ezr-rt command`) | the loop of a live task |

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

/// Version of this interface; bumped whenever a message's layout or meaning changes.
pub const INTERFACE_VERSION: u32 = 5;

/// Joint capacity of the messages (the model's `nq` must not exceed it): 64, room for
/// whole humanoids with hands (Romeo has 55 revolute joints).
pub const MAX_JOINTS: usize = 64;

/// One sensor reading of the whole robot, published by the driver once per servo period.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("ezr.SensorFrame.v2"))]
#[repr(C)]
pub struct SensorFrame {
    /// [`INTERFACE_VERSION`].
    pub version: u32,
    /// Number of joints filled in (the model's `nq`).
    pub joint_count: u32,
    /// Increases by one per frame (a restarted driver may start again from any value: the
    /// loop accepts any change of `driver_pid` as a new driver).
    pub sequence: u64,
    /// Monotonic time the measurement was taken, ns, in the driver's time base (a
    /// simulation: simulated time). The loop uses differences only.
    pub stamp_ns: u64,
    /// The driver's process id: the loop checks that it is alive when a frame is late
    /// (0: unknown, staleness only).
    pub driver_pid: u32,
    /// 1 when `base_position` and `base_velocity` hold a state estimate, 0 otherwise (the
    /// loop then keeps its own start base position and fails safe when it needs one).
    pub base_valid: u32,
    /// Joint positions, rad.
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities, rad/s.
    pub qd: [f64; MAX_JOINTS],
    /// Per-foot wrench `[left, right]`, each `[fx, fy, fz, τx, τy, τz]`: the force the
    /// ground exerts on the foot (N) and its moment about the sole frame's origin (the sole
    /// centre, on its bottom face; N·m), both in the sole frame (x forward, z up out of
    /// the sole). Zero when the foot is in the air.
    pub foot_wrench: [[f64; 6]; 2],
    /// Base orientation, unit quaternion `[w, x, y, z]`, base to world.
    pub imu_orientation: [f64; 4],
    /// Base angular velocity, base frame, rad/s.
    pub imu_angular_velocity: [f64; 3],
    /// Base specific force (accelerometer), base frame, m/s².
    pub imu_linear_acceleration: [f64; 3],
    /// Estimated base (root link) position, world, m (see `base_valid`).
    pub base_position: [f64; 3],
    /// Estimated base linear velocity, world, m/s (see `base_valid`).
    pub base_velocity: [f64; 3],
}

impl SensorFrame {
    /// The base orientation `imu_orientation` as a unit quaternion (base to world),
    /// normalized; `None` when it is zero or not finite.
    pub fn orientation(&self) -> Option<nalgebra::UnitQuaternion<f64>> {
        let [w, x, y, z] = self.imu_orientation;
        let q = nalgebra::Quaternion::new(w, x, y, z);
        (q.norm() > 0.0 && q.norm().is_finite())
            .then(|| nalgebra::UnitQuaternion::from_quaternion(q))
    }
}

impl Default for SensorFrame {
    fn default() -> Self {
        SensorFrame {
            version: INTERFACE_VERSION,
            joint_count: 0,
            sequence: 0,
            stamp_ns: 0,
            driver_pid: 0,
            base_valid: 0,
            q: [0.0; MAX_JOINTS],
            qd: [0.0; MAX_JOINTS],
            foot_wrench: [[0.0; 6]; 2],
            imu_orientation: [1.0, 0.0, 0.0, 0.0],
            imu_angular_velocity: [0.0; 3],
            imu_linear_acceleration: [0.0; 3],
            base_position: [0.0; 3],
            base_velocity: [0.0; 3],
        }
    }
}

/// What the driver does with a [`JointCommand`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandMode {
    /// No torque (the loop has not started; a driver keeps its own safe behaviour).
    Off = 0,
    /// Track the references with the servo law of [`JointCommand`].
    Track = 1,
    /// Safe state: the same servo law, with the references holding a posture at rest and
    /// soft gains (the loop went safe; see [`Status::reason`]).
    Hold = 2,
}

impl CommandMode {
    /// The mode of a raw `mode` field (`None`: unknown value).
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(CommandMode::Off),
            1 => Some(CommandMode::Track),
            2 => Some(CommandMode::Hold),
            _ => None,
        }
    }
}

/// Joint references for one servo period, published by the loop after each tick.
///
/// Servo law, per joint `i`, that the driver applies until the next command:
/// `τ = clamp(kp·(q_ref − q) + kd·(qd_ref − q̇) + tau_ff, −max_torque, max_torque)`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("ezr.JointCommand.v2")
)]
#[repr(C)]
pub struct JointCommand {
    /// [`INTERFACE_VERSION`].
    pub version: u32,
    /// Number of joints filled in.
    pub joint_count: u32,
    /// Increases by one per command.
    pub sequence: u64,
    /// Monotonic time the command was published, ns (the loop's clock).
    pub stamp_ns: u64,
    /// The `sequence` of the sensor frame this command was computed from.
    pub sensor_sequence: u64,
    /// [`CommandMode`] as `u32`.
    pub mode: u32,
    /// Zero.
    pub reserved: u32,
    /// Position references, rad.
    pub q_ref: [f64; MAX_JOINTS],
    /// Velocity references, rad/s.
    pub qd_ref: [f64; MAX_JOINTS],
    /// Feedforward torques, N·m.
    pub tau_ff: [f64; MAX_JOINTS],
    /// Position gains, N·m/rad.
    pub kp: [f64; MAX_JOINTS],
    /// Velocity gains, N·m·s/rad.
    pub kd: [f64; MAX_JOINTS],
    /// Torque limits, N·m.
    pub max_torque: [f64; MAX_JOINTS],
}

impl Default for JointCommand {
    fn default() -> Self {
        JointCommand {
            version: INTERFACE_VERSION,
            joint_count: 0,
            sequence: 0,
            stamp_ns: 0,
            sensor_sequence: 0,
            mode: CommandMode::Off as u32,
            reserved: 0,
            q_ref: [0.0; MAX_JOINTS],
            qd_ref: [0.0; MAX_JOINTS],
            tau_ff: [0.0; MAX_JOINTS],
            kp: [0.0; MAX_JOINTS],
            kd: [0.0; MAX_JOINTS],
            max_torque: [0.0; MAX_JOINTS],
        }
    }
}

/// The loop's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum LoopState {
    /// Waiting for the first valid sensor frame at the start posture.
    Waiting = 0,
    /// Running the plan.
    Running = 1,
    /// Safe state (holding a posture with damping) after a failure: see [`SafeReason`].
    Safe = 2,
    /// The plan is done; holding its last posture.
    Finished = 3,
}

impl LoopState {
    /// The state of a raw `state` field (`None`: unknown value).
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(LoopState::Waiting),
            1 => Some(LoopState::Running),
            2 => Some(LoopState::Safe),
            3 => Some(LoopState::Finished),
            _ => None,
        }
    }
}

/// Why the loop went to its safe state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum SafeReason {
    /// Not in the safe state.
    None = 0,
    /// No new sensor frame for [`ServoConfig::stale_periods`](crate::servo::ServoConfig)
    /// periods.
    Stale = 1,
    /// [`ServoConfig::reject_limit`](crate::servo::ServoConfig) consecutive frames were
    /// rejected (non-finite, non-unit quaternion, frozen, wrong version or joint count).
    Rejected = 2,
    /// The driver's process is gone.
    DriverDead = 3,
    /// [`ServoConfig::miss_limit`](crate::servo::ServoConfig) consecutive ticks each missed
    /// at least one deadline.
    Overruns = 4,
    /// The control block failed (target out of reach, planner error).
    ControlFailed = 5,
}

impl SafeReason {
    /// The reason of a raw `reason` field (`None`: unknown value).
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(SafeReason::None),
            1 => Some(SafeReason::Stale),
            2 => Some(SafeReason::Rejected),
            3 => Some(SafeReason::DriverDead),
            4 => Some(SafeReason::Overruns),
            5 => Some(SafeReason::ControlFailed),
            _ => None,
        }
    }
}

/// The loop's health, published every tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("ezr.Status.v2"))]
#[repr(C)]
pub struct Status {
    /// [`INTERFACE_VERSION`].
    pub version: u32,
    /// [`LoopState`] as `u32`.
    pub state: u32,
    /// [`SafeReason`] as `u32`.
    pub reason: u32,
    /// Zero.
    pub reserved: u32,
    /// Ticks run since the loop started.
    pub tick: u64,
    /// Monotonic time of this status, ns (the loop's clock).
    pub stamp_ns: u64,
    /// Valid sensor frames received.
    pub frames_received: u64,
    /// Sensor frames rejected (non-finite, non-unit quaternion, frozen, wrong version or
    /// joint count).
    pub frames_rejected: u64,
    /// Ticks that found no new sensor frame.
    pub ticks_without_frame: u64,
    /// Deadlines missed (a tick that ended after the next deadline counts each deadline it
    /// overran).
    pub deadline_misses: u64,
    /// Planner time, s (since the plan's start).
    pub plan_time: f64,
    /// Ticks whose inverse kinematics ran out of its per-tick budget
    /// (`ControlGains::ik_budget`): each commanded the best posture found so far instead of
    /// the converged one. Added in interface version 2.
    pub ik_budget_exhausted: u64,
}

/// What the plan asked for this tick, published by the loop after each tick (for monitors
/// and for the simulation's metrics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("ezr.PlanTelemetry.v3")
)]
#[repr(C)]
pub struct PlanTelemetry {
    /// [`INTERFACE_VERSION`].
    pub version: u32,
    /// 0: no phase (before the start or after the end), 1: support, 2: flight, 3: stand
    /// (double support).
    pub phase: u32,
    /// Planned stance foot: 0 left, 1 right, −1 none (flight).
    pub support_foot: i32,
    /// 1 when `zmp_ref`, `zmp_cmd` and `stance_sole` are set (support or stand), 0 otherwise.
    pub zmp_valid: u32,
    /// The sequence of the command published with this telemetry.
    pub command_sequence: u64,
    /// Planner time, s.
    pub t: f64,
    /// Planned CoM, world, m: the plan before any feedback moved it (no stabilizer
    /// correction; a periodic gait's plan restarts at touchdown from the measured state).
    pub com_ref: [f64; 3],
    /// Planned ZMP, world, m (see `zmp_valid`), before any feedback moved it: the plan's
    /// ZMP reference about the planned foothold, plus the whole-body shift of the
    /// planner's model (`PlannerKind::WholeBody`; zero otherwise).
    pub zmp_ref: [f64; 2],
    /// Planned stance sole centre (the foothold; in a stand the stand's origin between the
    /// soles), world, m (see `zmp_valid`).
    pub stance_sole: [f64; 3],
    /// Planned vertical ground reaction force, N.
    pub grf_ref: f64,
    /// `zmp_ref` plus the ZMP stabilizer's correction this tick, world, m (see
    /// `zmp_valid`): the ZMP the planner was driven with (and, with the whole-body model,
    /// its shift).
    pub zmp_cmd: [f64; 2],
    /// The CoM target given to the inverse kinematics this tick, world, m: the corrected
    /// plan's CoM plus the stabilizers' offsets and the stance sole's displacement from
    /// its foothold.
    pub com_cmd: [f64; 3],
    /// The CoM of the plan as the ZMP stabilizer drove it (the planner's own state this
    /// tick), world, m: `com_ref` moved by the corrections so far.
    pub com_driven: [f64; 3],
    /// Planned sole centres `[left, right]`, world, m (the plan before feedback; a swing
    /// foot along its planned path).
    pub feet_ref: [[f64; 3]; 2],
    /// The body's planned heading, yaw about world z, rad (`ezr_core::Sample::heading`;
    /// added in interface 5).
    pub heading: f64,
}

/// Which gait a [`GaitCommandMsg`] asks for (its `gait` field).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum GaitKind {
    /// Stand (and stop: decelerate, land and stand at rest on both feet).
    Stand = 0,
    /// Run at `speed` (m/s) turning at `yaw_rate` (rad/s), drifting at `lateral_speed`
    /// (m/s).
    Run = 1,
    /// `count` one-legged jumps of `flight_time` (s).
    Jump = 2,
    /// `count` hops of `flight_time` (s).
    Hop = 3,
}

/// A gait command for the loop of a live task (`ezr-rt loop commands --live-commands`),
/// published by an operator's process (`ezr-rt command`) on its own service. The loop reads
/// the newest each tick, without blocking, and takes it when its `(sender_pid, sequence)`
/// is new: a publisher repeats a command as often as it likes. A missing or stale stream
/// keeps the last command taken; a publisher that dies is no fault.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("ezr.GaitCommand.v2"))]
#[repr(C)]
pub struct GaitCommandMsg {
    /// [`INTERFACE_VERSION`].
    pub version: u32,
    /// [`GaitKind`] as `u32`.
    pub gait: u32,
    /// Increases by one per new command of this publisher.
    pub sequence: u64,
    /// Monotonic time the command was issued, ns (the publisher's clock; information).
    pub stamp_ns: u64,
    /// The publisher's process id.
    pub sender_pid: u32,
    /// Jumps or hops (≥ 1; [`GaitKind::Jump`], [`GaitKind::Hop`]).
    pub count: u32,
    /// Forward speed, m/s (≥ 0; [`GaitKind::Run`]).
    pub speed: f64,
    /// Yaw rate, rad/s, positive turning left (finite; [`GaitKind::Run`]).
    pub yaw_rate: f64,
    /// Flight time, s (> 0; [`GaitKind::Jump`], [`GaitKind::Hop`]).
    pub flight_time: f64,
    /// Lateral speed, m/s, positive to the left of the heading (finite; [`GaitKind::Run`];
    /// added in interface 5).
    pub lateral_speed: f64,
}

/// Why a [`GaitCommandMsg`] is not a command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitMessageError {
    /// `version` is not [`INTERFACE_VERSION`].
    Version {
        /// The message's.
        got: u32,
    },
    /// `gait` is none of [`GaitKind`]'s values (0 to 3).
    Gait {
        /// The message's.
        got: u32,
    },
}

impl std::fmt::Display for GaitMessageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GaitMessageError::Version { got } => write!(
                f,
                "gait command version {got}: this loop speaks {INTERFACE_VERSION}"
            ),
            GaitMessageError::Gait { got } => {
                write!(
                    f,
                    "gait command gait = {got}: allowed 0 (stand), 1 (run), 2 (jump), 3 (hop)"
                )
            }
        }
    }
}
impl std::error::Error for GaitMessageError {}

impl GaitCommandMsg {
    /// The message of `command` (sequence, stamp and pid zero: the publisher sets them).
    pub fn of(command: &ezr_core::sequencer::GaitCommand) -> Self {
        use ezr_core::sequencer::GaitCommand as G;
        let mut m = GaitCommandMsg {
            version: INTERFACE_VERSION,
            ..GaitCommandMsg::default()
        };
        match *command {
            G::Stand => m.gait = GaitKind::Stand as u32,
            G::Run {
                speed,
                yaw_rate,
                lateral_speed,
            } => {
                m.gait = GaitKind::Run as u32;
                m.speed = speed;
                m.yaw_rate = yaw_rate;
                m.lateral_speed = lateral_speed;
            }
            G::Jump { flight_time, count } | G::Hop { flight_time, count } => {
                m.gait = if matches!(command, G::Jump { .. }) {
                    GaitKind::Jump as u32
                } else {
                    GaitKind::Hop as u32
                };
                m.flight_time = flight_time;
                m.count = count;
            }
        }
        m
    }

    /// The command this message carries. Its values are checked where it applies (the
    /// sequencer refuses a negative speed, a flight time not above zero, a count of zero).
    pub fn command(&self) -> Result<ezr_core::sequencer::GaitCommand, GaitMessageError> {
        use ezr_core::sequencer::GaitCommand as G;
        if self.version != INTERFACE_VERSION {
            return Err(GaitMessageError::Version { got: self.version });
        }
        Ok(match self.gait {
            0 => G::Stand,
            1 => G::Run {
                speed: self.speed,
                yaw_rate: self.yaw_rate,
                lateral_speed: self.lateral_speed,
            },
            2 => G::Jump {
                flight_time: self.flight_time,
                count: self.count,
            },
            3 => G::Hop {
                flight_time: self.flight_time,
                count: self.count,
            },
            got => return Err(GaitMessageError::Gait { got }),
        })
    }
}

/// The iceoryx2 service names of one robot's interface. Several robots (or tests) share
/// a machine by using different prefixes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Services {
    /// [`SensorFrame`]s, driver → loop.
    pub sensors: String,
    /// [`JointCommand`]s, loop → driver.
    pub commands: String,
    /// [`Status`], loop → anyone.
    pub status: String,
    /// [`PlanTelemetry`], loop → anyone.
    pub plan: String,
    /// [`GaitCommandMsg`]s, an operator → the loop of a live task.
    pub gait: String,
}

impl Services {
    /// `{prefix}/sensors`, `{prefix}/commands`, `{prefix}/status`, `{prefix}/plan`,
    /// `{prefix}/gait`.
    pub fn with_prefix(prefix: &str) -> Self {
        Services {
            sensors: format!("{prefix}/sensors"),
            commands: format!("{prefix}/commands"),
            status: format!("{prefix}/status"),
            plan: format!("{prefix}/plan"),
            gait: format!("{prefix}/gait"),
        }
    }
}

impl Default for Services {
    /// Prefix `ezr`.
    fn default() -> Self {
        Services::with_prefix("ezr")
    }
}
