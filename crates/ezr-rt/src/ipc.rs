//! The iceoryx2 side: the loop's and the driver's ports on the [`msg`](crate::msg)
//! services, and the real-time loop ([`ServoLoop`]) that runs a [`Servo`] on an absolute
//! deadline schedule.
//!
//! Each period the loop wakes at its deadline (`clock_nanosleep`, `TIMER_ABSTIME`,
//! `CLOCK_MONOTONIC`), takes the newest sensor frame (older ones in the buffer are
//! dropped), asks whether the driver still lives when no frame came, runs
//! [`Servo::tick`], and writes the command, the plan telemetry and the status once each
//! into loaned shared-memory samples. It records the wake-up latency (actual wake-up less
//! the deadline) and the compute time (wake-up to last send) of every tick in two
//! [`Histogram`]s, and counts missed deadlines (see [`Deadline`]).
//!
//! Services are opened or created by whichever side comes first, with the same settings:
//! the driver and the loop may start in either order. iceoryx2 removes the resources of a
//! dead process when the next node is created (its default), so a driver killed with
//! SIGKILL can be restarted without cleaning shared memory by hand.

use crate::link::DriverLink;
use crate::msg::{
    GaitCommandMsg, JointCommand, LoopState, PlanTelemetry, SafeReason, SensorFrame, Services,
    Status,
};
use crate::os;
use crate::runlog::{LogEntry, LogError, LogSink, LogSummary};
use crate::servo::Servo;
use crate::timing::{Deadline, Histogram};
use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use std::fmt;
use std::fmt::Debug;

/// Samples a subscriber buffers (the loop reads the newest).
const BUFFER: usize = 4;

/// Why ports could not connect.
#[derive(Clone, Debug, PartialEq)]
pub enum ConnectError {
    /// A service or node name is not valid for iceoryx2.
    Name {
        /// The name.
        name: String,
    },
    /// The iceoryx2 node could not be created (no `/dev/shm`, no write access to its
    /// root folder, ...).
    Node {
        /// iceoryx2's error.
        reason: String,
    },
    /// The service exists with another payload type or size: the peer was built against
    /// another version or layout of the interface.
    IncompatibleLayout {
        /// The service's name.
        service: String,
        /// The payload type this side expects (its iceoryx2 type name).
        expected: &'static str,
        /// Its size, bytes.
        size: usize,
    },
    /// The service could not be opened or created for another reason.
    Service {
        /// The service's name.
        service: String,
        /// iceoryx2's error.
        reason: String,
    },
    /// A port could not be created (for example: all of the service's publisher slots
    /// are taken).
    Port {
        /// The service's name.
        service: String,
        /// iceoryx2's error.
        reason: String,
    },
}

impl fmt::Display for ConnectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConnectError::Name { name } => write!(f, "{name:?} is not a valid iceoryx2 name"),
            ConnectError::Node { reason } => write!(f, "iceoryx2 node: {reason}"),
            ConnectError::IncompatibleLayout {
                service,
                expected,
                size,
            } => write!(
                f,
                "service {service:?} carries another message layout or interface version \
                 than {expected} ({size} bytes): rebuild the peer against the same \
                 ezr-rt interface version"
            ),
            ConnectError::Service { service, reason } => {
                write!(f, "service {service:?}: {reason}")
            }
            ConnectError::Port { service, reason } => write!(f, "port on {service:?}: {reason}"),
        }
    }
}
impl std::error::Error for ConnectError {}

/// The iceoryx2 node type used by the loop and the drivers (inter-process, single
/// threaded ports).
pub type IpcNode = Node<ipc::Service>;

/// A node named `name` that leaves SIGINT and SIGTERM to the program.
pub fn node(name: &str) -> Result<IpcNode, ConnectError> {
    // iceoryx2 warns on stderr that it runs on its default configuration: expected here.
    set_log_level(LogLevel::Error);
    let n = NodeName::new(name).map_err(|_| ConnectError::Name { name: name.into() })?;
    NodeBuilder::new()
        .name(&n)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ConnectError::Node {
            reason: format!("{e:?}"),
        })
}

/// Open or create the publish-subscribe service `name` for `T`.
pub fn service<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &IpcNode,
    name: &str,
) -> Result<PortFactory<ipc::Service, T, ()>, ConnectError> {
    let sn = ServiceName::new(name).map_err(|_| ConnectError::Name { name: name.into() })?;
    node.service_builder(&sn)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(BUFFER)
        .history_size(1)
        .max_publishers(4)
        .max_subscribers(8)
        .max_nodes(16)
        .open_or_create()
        .map_err(|e| match e {
            PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                PublishSubscribeOpenError::IncompatibleTypes,
            ) => ConnectError::IncompatibleLayout {
                service: name.into(),
                expected: type_name::<T>(),
                size: size_of::<T>(),
            },
            e => ConnectError::Service {
                service: name.into(),
                reason: format!("{e:?}"),
            },
        })
}

/// The iceoryx2 type name of a message (`"ezr.SensorFrame.v1"`, ...).
pub fn type_name<T: ZeroCopySend>() -> &'static str {
    // The derive macro's `type_name` is an `unsafe fn` only because a hand-written impl
    // could lie about its type; ours are generated.
    #[allow(unsafe_code)]
    // SAFETY: returns a static string, no other effect.
    unsafe {
        <T as ZeroCopySend>::type_name()
    }
}

fn port_err(service: &str) -> impl Fn(&dyn Debug) -> ConnectError + '_ {
    move |e| ConnectError::Port {
        service: service.into(),
        reason: format!("{e:?}"),
    }
}

/// A publisher on `name` (the service opened or created for `T`).
pub fn publisher<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &IpcNode,
    name: &str,
) -> Result<
    (
        PortFactory<ipc::Service, T, ()>,
        Publisher<ipc::Service, T, ()>,
    ),
    ConnectError,
> {
    let f = service::<T>(node, name)?;
    let p = f
        .publisher_builder()
        .create()
        .map_err(|e| port_err(name)(&e))?;
    Ok((f, p))
}

/// A subscriber on `name` (the service opened or created for `T`).
pub fn subscriber<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &IpcNode,
    name: &str,
) -> Result<
    (
        PortFactory<ipc::Service, T, ()>,
        Subscriber<ipc::Service, T, ()>,
    ),
    ConnectError,
> {
    let f = service::<T>(node, name)?;
    let s = f
        .subscriber_builder()
        .buffer_size(BUFFER)
        .create()
        .map_err(|e| port_err(name)(&e))?;
    Ok((f, s))
}

/// Copy the newest sample waiting on `sub` into `into`; `false` when none was waiting or
/// the subscriber failed.
pub fn receive_newest<T: Debug + ZeroCopySend + Copy + 'static>(
    sub: &Subscriber<ipc::Service, T, ()>,
    into: &mut T,
) -> bool {
    let mut got = false;
    while let Ok(Some(s)) = sub.receive() {
        *into = *s;
        got = true;
    }
    got
}

/// Write `value` into a loaned shared-memory sample and send it; `false` on failure.
pub fn send<T: Debug + ZeroCopySend + Copy + 'static>(
    publisher: &Publisher<ipc::Service, T, ()>,
    value: &T,
) -> bool {
    match publisher.loan_uninit() {
        Ok(s) => s.write_payload(*value).send().is_ok(),
        Err(_) => false,
    }
}

/// A gait command publisher ([`crate::msg::GaitCommandMsg`]).
pub type GaitPublisher = Publisher<ipc::Service, GaitCommandMsg, ()>;

/// The four services' port factories (kept open as long as the ports).
type Factories = (
    PortFactory<ipc::Service, SensorFrame, ()>,
    PortFactory<ipc::Service, JointCommand, ()>,
    PortFactory<ipc::Service, Status, ()>,
    PortFactory<ipc::Service, PlanTelemetry, ()>,
);

/// The loop's ports: sensors in; commands, status and plan telemetry out.
pub struct LoopPorts {
    /// Sensor frames from the driver.
    pub sensors: Subscriber<ipc::Service, SensorFrame, ()>,
    /// Joint commands to the driver.
    pub commands: Publisher<ipc::Service, JointCommand, ()>,
    /// Loop health.
    pub status: Publisher<ipc::Service, Status, ()>,
    /// What the plan asked for.
    pub plan: Publisher<ipc::Service, PlanTelemetry, ()>,
    /// Gait commands from an operator (a live task; see [`crate::commanded`]).
    pub gait: Subscriber<ipc::Service, GaitCommandMsg, ()>,
    _services: Factories,
    _gait_service: PortFactory<ipc::Service, GaitCommandMsg, ()>,
    _node: IpcNode,
}

impl LoopPorts {
    /// Connect the loop's side of `services` (node `name`).
    pub fn connect(services: &Services, name: &str) -> Result<Self, ConnectError> {
        let node = node(name)?;
        let (f0, sensors) = subscriber::<SensorFrame>(&node, &services.sensors)?;
        let (f1, commands) = publisher::<JointCommand>(&node, &services.commands)?;
        let (f2, status) = publisher::<Status>(&node, &services.status)?;
        let (f3, plan) = publisher::<PlanTelemetry>(&node, &services.plan)?;
        let (f4, gait) = subscriber::<GaitCommandMsg>(&node, &services.gait)?;
        Ok(LoopPorts {
            sensors,
            commands,
            status,
            plan,
            gait,
            _services: (f0, f1, f2, f3),
            _gait_service: f4,
            _node: node,
        })
    }
}

impl DriverLink for LoopPorts {
    fn receive(&mut self, _now_ns: u64, frame: &mut SensorFrame) -> bool {
        receive_newest(&self.sensors, frame)
    }

    fn driver_alive(&self, last: &SensorFrame) -> bool {
        os::process_alive(last.driver_pid)
    }

    fn send(&mut self, command: &JointCommand, plan: &PlanTelemetry, status: &Status) -> bool {
        send(&self.commands, command) & send(&self.plan, plan) & send(&self.status, status)
    }
}

/// A driver's ports: sensors out; commands, status and plan telemetry in.
pub struct DriverPorts {
    /// Sensor frames to the loop.
    pub sensors: Publisher<ipc::Service, SensorFrame, ()>,
    /// Joint commands from the loop.
    pub commands: Subscriber<ipc::Service, JointCommand, ()>,
    /// Loop health.
    pub status: Subscriber<ipc::Service, Status, ()>,
    /// What the plan asked for.
    pub plan: Subscriber<ipc::Service, PlanTelemetry, ()>,
    _services: Factories,
    _node: IpcNode,
}

impl DriverPorts {
    /// Connect a driver's side of `services` (node `name`).
    pub fn connect(services: &Services, name: &str) -> Result<Self, ConnectError> {
        let node = node(name)?;
        let (f0, sensors) = publisher::<SensorFrame>(&node, &services.sensors)?;
        let (f1, commands) = subscriber::<JointCommand>(&node, &services.commands)?;
        let (f2, status) = subscriber::<Status>(&node, &services.status)?;
        let (f3, plan) = subscriber::<PlanTelemetry>(&node, &services.plan)?;
        Ok(DriverPorts {
            sensors,
            commands,
            status,
            plan,
            _services: (f0, f1, f2, f3),
            _node: node,
        })
    }
}

/// How the loop runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopOptions {
    /// Period, ns (default 1 000 000: 1 kHz). Must equal the task's `dt`.
    pub period_ns: u64,
    /// Try `mlockall` and `SCHED_FIFO` (warns on stderr when not permitted).
    pub realtime: bool,
    /// `SCHED_FIFO` priority (1 to 99, default 80).
    pub priority: i32,
    /// Ticks the loop keeps running once the plan finished or the loop went safe, before
    /// it returns (default 500; a driver served with hold commands meanwhile).
    pub linger_ticks: u64,
    /// Stop after this many ticks in any state (`None`: no limit).
    pub max_ticks: Option<u64>,
    /// Return while still waiting for a driver after this many ticks (`None`: wait for
    /// ever).
    pub wait_ticks: Option<u64>,
    /// Fault injection: make some ticks slow (`None`: none).
    pub stall: Option<Stall>,
    /// At most this long (ns) a running tick that wakes without a new frame polls for one
    /// before it runs on the last frame (default 0: never). For a driver that answers each
    /// command with a frame (the simulation): a tick that woke late leaves it less than a
    /// period, and the next tick would find no frame. Bounded by this value only: a wait
    /// longer than the period makes the loop miss deadlines (counted, and re-phased), which
    /// lets a lockstep simulation's loop follow it through a stalled process.
    pub frame_wait_ns: u64,
    /// A live task ([`crate::task::Config::live`]): from this plan time on (s) the loop
    /// ends once the robot stands at rest on the stand command
    /// ([`Servo::request_end`]); `None`: it runs until stopped.
    pub end_after: Option<f64>,
}

/// Slow ticks on purpose (to test and measure the overrun handling): ticks `from` to
/// `from + count − 1` (counted from 1) busy-wait `extra_ns` after their work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stall {
    /// First slow tick.
    pub from: u64,
    /// Number of slow ticks.
    pub count: u64,
    /// Extra time per slow tick, ns.
    pub extra_ns: u64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            period_ns: 1_000_000,
            realtime: true,
            priority: 80,
            linger_ticks: 500,
            max_ticks: None,
            wait_ticks: None,
            stall: None,
            frame_wait_ns: 0,
            end_after: None,
        }
    }
}

/// What a loop run measured.
#[derive(Clone, Debug)]
pub struct LoopReport {
    /// The state the loop ended in.
    pub state: LoopState,
    /// Why it went safe, if it did.
    pub reason: SafeReason,
    /// The final status (counters).
    pub status: Status,
    /// Compute time per tick, from the wake-up (or the end of a frame wait) to the last
    /// send, ns.
    pub compute: Histogram,
    /// Wake-up latency per tick, actual wake-up less the deadline, ns.
    pub wake: Histogram,
    /// Ticks whose command, status or telemetry could not be sent.
    pub send_failures: u64,
    /// Ticks that woke without a new frame and polled for one
    /// ([`LoopOptions::frame_wait_ns`]).
    pub frame_waits: u64,
    /// Warnings from the real-time set-up (memory lock, priority).
    pub warnings: Vec<String>,
    /// The control block's error, when it made the loop safe.
    pub control_error: Option<String>,
    /// Whether the plan ran to its end.
    pub completed: bool,
    /// Whether SIGINT or SIGTERM ended the run.
    pub interrupted: bool,
    /// Gait commands taken from the gait service (a live task).
    pub gait_commands: u64,
    /// Gait commands refused, and why the last one was.
    pub gait_refused: u64,
    /// The last refusal (see `gait_refused`).
    pub gait_refusal: Option<String>,
}

/// Why the loop would not run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// [`LoopOptions::period_ns`] is not the task's control period.
    PeriodMismatch {
        /// The period asked for, ns.
        period_ns: u64,
        /// The task's `dt`, s.
        dt: f64,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::PeriodMismatch { period_ns, dt } => write!(
                f,
                "period_ns {period_ns}: allowed only the task's control period, {} ns",
                (dt * 1e9).round()
            ),
        }
    }
}
impl std::error::Error for RunError {}

impl fmt::Display for LoopReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.status;
        if self.completed && self.reason == SafeReason::DriverDead {
            // The normal end of a run against a driver that stops with the plan.
            writeln!(
                f,
                "plan completed after {} ticks, plan time {:.3} s; then the driver finished \
                 (its process ended) and the loop held the last posture",
                s.tick, s.plan_time
            )?;
        } else {
            writeln!(
                f,
                "state {:?} (reason {:?}) after {} ticks, plan time {:.3} s, plan {}",
                self.state,
                self.reason,
                s.tick,
                s.plan_time,
                if self.completed {
                    "completed"
                } else {
                    "not completed"
                }
            )?;
        }
        if let Some(e) = &self.control_error {
            writeln!(f, "control failed: {e}")?;
        }
        writeln!(f, "compute: {}", self.compute.summary())?;
        writeln!(f, "wake-up latency: {}", self.wake.summary())?;
        write!(
            f,
            "deadline misses {}, frames received {}, rejected {}, ticks without a frame {}, \
             frame waits {}, send failures {}, IK budget exhausted {}",
            s.deadline_misses,
            s.frames_received,
            s.frames_rejected,
            s.ticks_without_frame,
            self.frame_waits,
            self.send_failures,
            s.ik_budget_exhausted
        )?;
        if self.gait_commands + self.gait_refused > 0 {
            write!(
                f,
                "\ngait commands taken {}, refused {}",
                self.gait_commands, self.gait_refused
            )?;
            if let Some(r) = &self.gait_refusal {
                write!(f, " (last: {r})")?;
            }
        }
        Ok(())
    }
}

/// The real-time loop: a [`Servo`] on [`LoopPorts`].
pub struct ServoLoop {
    /// The servo tick and its state.
    pub servo: Servo,
    ports: LoopPorts,
    compute: Histogram,
    wake: Histogram,
    send_failures: u64,
    frame_waits: u64,
    log: Option<LogSink>,
    live: Option<crate::live::LiveSink>,
    /// The last gait command taken: its publisher's pid and sequence.
    gait_last: Option<(u32, u64)>,
    gait_commands: u64,
    gait_refused: u64,
    gait_refusal: Option<GaitRefusal>,
}

/// Why a gait command from the service was refused (kept without allocating in the tick).
#[derive(Clone, Debug, PartialEq)]
enum GaitRefusal {
    Message(crate::msg::GaitMessageError),
    Command(crate::commanded::GaitCommandError),
}

impl ServoLoop {
    /// A loop for `servo` on `ports`.
    pub fn new(servo: Servo, ports: LoopPorts) -> Self {
        ServoLoop {
            servo,
            ports,
            compute: Histogram::default(),
            wake: Histogram::default(),
            send_failures: 0,
            frame_waits: 0,
            log: None,
            live: None,
            gait_last: None,
            gait_commands: 0,
            gait_refused: 0,
            gait_refusal: None,
        }
    }

    /// Take the newest gait command waiting on the gait service, if it is new (module docs
    /// of [`crate::msg::GaitCommandMsg`]): no blocking, no allocation.
    fn take_gait_command(&mut self) {
        let mut m = GaitCommandMsg::default();
        if !receive_newest(&self.ports.gait, &mut m) {
            return;
        }
        let id = (m.sender_pid, m.sequence);
        if self.gait_last == Some(id) {
            return;
        }
        self.gait_last = Some(id);
        let taken = match m.command() {
            Ok(c) => self.servo.gait_command(c).map_err(GaitRefusal::Command),
            Err(e) => Err(GaitRefusal::Message(e)),
        };
        match taken {
            Ok(()) => self.gait_commands += 1,
            Err(e) => {
                self.gait_refused += 1;
                self.gait_refusal = Some(e);
            }
        }
    }

    /// Serve every tick to the live view `sink` (see [`crate::live`]; a tick the view is
    /// not ready for is dropped, never waited for).
    pub fn live_to(&mut self, sink: crate::live::LiveSink) {
        self.live = Some(sink);
    }

    /// Log every tick to `sink` (see [`crate::runlog`]).
    pub fn log_to(&mut self, sink: LogSink) {
        self.log = Some(sink);
    }

    /// Stop logging: the writer finishes the file.
    pub fn finish_log(&mut self) -> Option<Result<LogSummary, LogError>> {
        self.log.take().map(LogSink::finish)
    }

    /// Whether a sensor frame is waiting (for a loop driven by arrivals, as in the
    /// round-trip benchmark, instead of the clock).
    pub fn frame_waiting(&self) -> bool {
        self.ports.sensors.has_samples().unwrap_or(false)
    }

    /// One tick at `now_ns`: receive, tick, send. Allocates nothing of its own (iceoryx2
    /// 0.10 allocates one small block per sent sample: see `tests/alloc.rs`).
    pub fn tick_once(&mut self, now_ns: u64) {
        self.take_gait_command();
        if !self.servo.cycle(&mut self.ports, now_ns) {
            self.send_failures += 1;
        }
        if self.log.is_some() || self.live.is_some() {
            let entry = LogEntry {
                frame: *self.servo.last_good_frame(),
                command: *self.servo.command(),
                plan: *self.servo.plan_telemetry(),
                status: *self.servo.status(),
                truth: None,
            };
            if let Some(log) = &mut self.log {
                log.push(&entry);
            }
            if let Some(live) = &self.live {
                live.push(&entry);
            }
        }
    }

    /// Run on the absolute-deadline schedule until the plan is done or the loop is safe
    /// (plus [`LoopOptions::linger_ticks`]), a tick limit, or SIGINT/SIGTERM (with
    /// [`os::catch_termination`]). Refuses a period other than the task's `dt`.
    pub fn run(&mut self, opts: &LoopOptions) -> Result<LoopReport, RunError> {
        let dt = self.servo.task().dt;
        if opts.period_ns == 0 || ((opts.period_ns as f64) * 1e-9 - dt).abs() > 1e-9 {
            return Err(RunError::PeriodMismatch {
                period_ns: opts.period_ns,
                dt,
            });
        }
        let mut warnings = vec![];
        if opts.realtime {
            if let Err(e) = os::lock_memory() {
                warnings.push(format!(
                    "memory not locked (mlockall: {e}); running unlocked"
                ));
            }
            if let Err(e) = os::realtime_priority(opts.priority) {
                warnings.push(format!(
                    "no real-time priority (SCHED_FIFO {}: {e}); running under the default \
                     scheduler",
                    opts.priority
                ));
            }
        }
        let mut deadline = Deadline::new(os::now_ns() + opts.period_ns, opts.period_ns);
        let mut ended_at: Option<u64> = None;
        let mut interrupted = false;
        let mut ticks = 0u64;
        loop {
            let due = deadline.next();
            os::sleep_until(due);
            let mut woke = os::now_ns();
            self.wake.record(woke.saturating_sub(due));
            // Only while the plan runs: a finished or safe loop has nothing to wait for.
            if opts.frame_wait_ns > 0
                && self.servo.state() == LoopState::Running
                && !self.frame_waiting()
            {
                let until = woke.saturating_add(opts.frame_wait_ns);
                while !self.frame_waiting() && os::now_ns() < until {
                    std::hint::spin_loop();
                }
                self.frame_waits += 1;
                woke = os::now_ns();
            }
            self.tick_once(woke);
            ticks += 1;
            if let Some(st) = opts.stall {
                if ticks >= st.from && ticks < st.from.saturating_add(st.count) {
                    let until = os::now_ns().saturating_add(st.extra_ns);
                    while os::now_ns() < until {
                        std::hint::spin_loop();
                    }
                }
            }
            if opts
                .end_after
                .is_some_and(|t| self.servo.status().plan_time >= t)
            {
                self.servo.request_end();
            }
            let done = os::now_ns();
            self.compute.record(done.saturating_sub(woke));
            let w = deadline.after_tick(done);
            self.servo.note_misses(w.missed);
            let state = self.servo.state();
            if matches!(state, LoopState::Finished | LoopState::Safe) && ended_at.is_none() {
                ended_at = Some(ticks);
            }
            let lingered = ended_at.is_some_and(|t| ticks - t >= opts.linger_ticks);
            let waited_out =
                state == LoopState::Waiting && opts.wait_ticks.is_some_and(|w| ticks >= w);
            if os::terminate_requested() {
                interrupted = true;
                break;
            }
            if lingered || waited_out || opts.max_ticks.is_some_and(|m| ticks >= m) {
                break;
            }
        }
        let mut r = self.report(warnings);
        r.interrupted = interrupted;
        Ok(r)
    }

    /// The report so far.
    pub fn report(&self, warnings: Vec<String>) -> LoopReport {
        LoopReport {
            state: self.servo.state(),
            reason: self.servo.reason(),
            status: *self.servo.status(),
            compute: self.compute.clone(),
            wake: self.wake.clone(),
            send_failures: self.send_failures,
            frame_waits: self.frame_waits,
            warnings,
            control_error: self
                .servo
                .control_error()
                .map(|e| e.named(self.servo.model()).to_string()),
            completed: self.servo.completed(),
            interrupted: false,
            gait_commands: self.gait_commands,
            gait_refused: self.gait_refused,
            gait_refusal: self.gait_refusal.as_ref().map(|r| match r {
                GaitRefusal::Message(e) => e.to_string(),
                GaitRefusal::Command(e) => e.to_string(),
            }),
        }
    }
}
