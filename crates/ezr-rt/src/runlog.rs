//! The loop's MCAP log, written off the real-time thread.
//!
//! Each tick the loop hands a copy of its messages ([`LogEntry`]: the last good frame, the
//! command, the plan telemetry and the status) to a bounded channel allocated up front
//! ([`LogSink::push`]: no allocation, never blocks; when the writer falls behind the entry
//! is dropped and counted). A writer thread serializes them into an MCAP file, JSON
//! messages with JSON schemas (Foxglove and Python's `mcap` read them):
//!
//! | topic | schema | content |
//! |---|---|---|
//! | `/ezr/rt/sensors` | `ezr.SensorFrame` | the last frame the checks accepted, the one the tick's feedback came from ([`SensorFrame`]) |
//! | `/ezr/rt/command` | `ezr.JointCommand` | the command sent ([`JointCommand`]) |
//! | `/ezr/rt/plan` | `ezr.PlanTelemetry` | what the plan asked for ([`PlanTelemetry`]) |
//! | `/ezr/rt/status` | `ezr.Status` | the loop's health ([`Status`]) |
//! | `/ezr/truth` | `ezr.Truth` | only where the driver knows it (the simulation): what really happened, [`Truth`] |
//! | `/ezr/metrics` | `ezr.Metrics` | the simulation only: one message after the last tick, its metrics (tracking included) |
//! | `/tf`, `/tf/plan`, `/scene/robot`, `/scene/markers` | Foxglove's `foxglove.FrameTransforms`, `foxglove.SceneUpdate` | with [`LogSink::create_for`]: the robot in 3-D (see [`crate::foxglove`]), computed on the writer thread |
//!
//! The same writer logs the real-time loop (`ezr-rt loop --log`) and the simulation
//! (`ezr-sim --out`, `ezr.simulate(log=...)`): a simulation log is a loop log plus the
//! `/ezr/truth` topic.
//!
//! Field names and units are those of [`crate::msg`]; joint arrays carry the
//! `joint_count` used entries only. `log_time` is the loop's monotonic clock, ns.

use crate::foxglove::{Frames, TOPICS};
use crate::msg::{JointCommand, PlanTelemetry, SensorFrame, Status};
use crate::robot::RobotModel;
use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Entries the channel holds (2.8 kB each with the optional truth, about 5.7 MB; at 1 kHz
/// 2 s of the writer's lag).
pub const LOG_CAPACITY: usize = 2048;

/// What really happened at a tick, from a source outside the robot's own sensors (the
/// simulator's state; a motion-capture system). World frame, SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Truth {
    /// The source's time, s.
    pub t: f64,
    /// Whole-body CoM, m.
    pub com: [f64; 3],
    /// ZMP of both feet together (centre of pressure of the contact forces), m; `None`
    /// without contact.
    pub zmp: Option<[f64; 2]>,
    /// Vertical ground reaction force `[left, right]`, N.
    pub grf_z: [f64; 2],
    /// Each foot's centre of pressure `[left, right]`, m.
    pub foot_zmp: [Option<[f64; 2]>; 2],
    /// Base link origin, m.
    pub base_position: [f64; 3],
    /// Base orientation as roll, pitch, yaw, rad.
    pub base_rpy: [f64; 3],
    /// Sole centres `[left, right]` when the physics was measured, m.
    pub soles: [[f64; 3]; 2],
}

/// One tick's messages.
#[derive(Clone, Copy, Debug)]
pub struct LogEntry {
    /// The last frame the checks accepted (the tick's feedback came from it).
    pub frame: SensorFrame,
    /// The command sent.
    pub command: JointCommand,
    /// The plan telemetry sent.
    pub plan: PlanTelemetry,
    /// The status sent.
    pub status: Status,
    /// What really happened (written to `/ezr/truth`), where the driver knows it.
    pub truth: Option<Truth>,
}

/// Why the log could not be written.
#[derive(Debug)]
pub enum LogError {
    /// The file could not be created or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The MCAP writer failed.
    Mcap(String),
    /// The writer thread could not start or panicked.
    Writer,
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io { path, error } => write!(f, "log file {}: {error}", path.display()),
            LogError::Mcap(e) => write!(f, "MCAP: {e}"),
            LogError::Writer => write!(f, "the log writer thread failed"),
        }
    }
}
impl std::error::Error for LogError {}

/// The real-time side of the log.
pub struct LogSink {
    tx: Option<SyncSender<LogEntry>>,
    writer: Option<JoinHandle<Result<u64, LogError>>>,
    dropped: u64,
    /// A last message for the writer (see [`LogSink::finish_with_summary`]).
    summary: Arc<Mutex<Option<Summary>>>,
}

/// A message written once, after every tick: topic, schema title and JSON text.
type Summary = (String, String, String);

/// What the writer did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogSummary {
    /// Ticks written.
    pub written: u64,
    /// Ticks dropped because the writer fell behind.
    pub dropped: u64,
}

impl LogSink {
    /// Create `path` and start the writer thread; `joint_names` label the joints.
    pub fn create(path: &Path, joint_names: Vec<String>) -> Result<Self, LogError> {
        Self::start(path, joint_names, None)
    }

    /// [`LogSink::create`] for `model`'s robot, with the 3-D channels of
    /// [`crate::foxglove`] (transforms and geometry, computed on the writer thread).
    pub fn create_for(path: &Path, model: &RobotModel) -> Result<Self, LogError> {
        Self::start(path, model.joint_names(), Some(model.clone()))
    }

    fn start(
        path: &Path,
        joint_names: Vec<String>,
        model: Option<RobotModel>,
    ) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|error| LogError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let (tx, rx) = sync_channel(LOG_CAPACITY);
        let summary = Arc::new(Mutex::new(None));
        let last = Arc::clone(&summary);
        let writer = std::thread::Builder::new()
            .name("ezr-log".into())
            .spawn(move || write(BufWriter::new(file), rx, &joint_names, &last, model))
            .map_err(|_| LogError::Writer)?;
        Ok(LogSink {
            tx: Some(tx),
            writer: Some(writer),
            dropped: 0,
            summary,
        })
    }

    /// Hand one tick's messages to the writer. Never blocks, never allocates.
    pub fn push(&mut self, entry: &LogEntry) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(*entry) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => self.dropped += 1,
        }
    }

    /// Hand one tick's messages to the writer, waiting while its channel is full: for a
    /// run that is not real time (the in-process simulation), which must log every tick.
    /// Returns `false` when the writer has stopped (its error comes with
    /// [`LogSink::finish`]).
    pub fn push_wait(&mut self, entry: &LogEntry) -> bool {
        let Some(tx) = &self.tx else { return false };
        let ok = tx.send(*entry).is_ok();
        if !ok {
            self.dropped += 1;
        }
        ok
    }

    /// [`LogSink::finish`], writing one last JSON message `json` on `topic` (schema title
    /// `title`) after every tick: e.g. the simulation's metrics on `/ezr/metrics`.
    pub fn finish_with_summary(
        self,
        topic: &str,
        title: &str,
        json: String,
    ) -> Result<LogSummary, LogError> {
        if let Ok(mut s) = self.summary.lock() {
            *s = Some((topic.to_string(), title.to_string(), json));
        }
        self.finish()
    }

    /// Close the channel, wait for the writer to finish the file.
    pub fn finish(mut self) -> Result<LogSummary, LogError> {
        self.tx = None;
        let written = match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => r?,
            _ => return Err(LogError::Writer),
        };
        Ok(LogSummary {
            written,
            dropped: self.dropped,
        })
    }
}

/// The JSON schema of a channel whose schema is named `title`: the loop's own
/// (`ezr.*`: fields and units in `crate::msg`) or Foxglove's well-known ones
/// (`foxglove.*`: Foxglove's panels go by the name; the fields are Foxglove's, see
/// `crate::foxglove`). The log and the live view advertise the same.
pub fn schema(title: &str) -> String {
    let what = if title.starts_with("foxglove.") {
        format!("Foxglove well-known schema {title}")
    } else {
        format!("ezr-rt {title} (fields and units: ezr_rt::msg)")
    };
    format!(r#"{{"type":"object","title":"{title}","description":"{what}"}}"#)
}

/// The loop's topics and their schema titles, in the order [`loop_messages`] returns
/// their messages.
pub const LOOP_TOPICS: [(&str, &str); 5] = [
    ("/ezr/rt/sensors", "ezr.SensorFrame"),
    ("/ezr/rt/command", "ezr.JointCommand"),
    ("/ezr/rt/plan", "ezr.PlanTelemetry"),
    ("/ezr/rt/status", "ezr.Status"),
    ("/ezr/truth", "ezr.Truth"),
];

/// One tick's JSON messages on [`LOOP_TOPICS`] (`/ezr/truth` only with a truth);
/// `names` label the joints.
pub fn loop_messages(e: &LogEntry, names: &[String]) -> [Option<serde_json::Value>; 5] {
    let j = e.frame.joint_count.min(e.frame.q.len() as u32) as usize;
    let c = e.command.joint_count.min(e.command.q_ref.len() as u32) as usize;
    let (f, m, p, s) = (&e.frame, &e.command, &e.plan, &e.status);
    [
        Some(serde_json::json!({
            "sequence": f.sequence, "stamp_ns": f.stamp_ns, "q": &f.q[..j],
            "qd": &f.qd[..j], "foot_wrench": f.foot_wrench,
            "imu_orientation": f.imu_orientation,
            "imu_angular_velocity": f.imu_angular_velocity,
            "imu_linear_acceleration": f.imu_linear_acceleration,
            "base_valid": f.base_valid, "base_position": f.base_position,
            "base_velocity": f.base_velocity, "names": names,
        })),
        Some(serde_json::json!({
            "sequence": m.sequence, "sensor_sequence": m.sensor_sequence, "mode": m.mode,
            "q_ref": &m.q_ref[..c], "qd_ref": &m.qd_ref[..c], "tau_ff": &m.tau_ff[..c],
            "kp": &m.kp[..c], "kd": &m.kd[..c], "max_torque": &m.max_torque[..c],
        })),
        Some(serde_json::json!({
            "t": p.t, "phase": p.phase, "support_foot": p.support_foot,
            "com_ref": p.com_ref,
            "zmp_ref": (p.zmp_valid != 0).then_some(p.zmp_ref),
            "stance_sole": (p.zmp_valid != 0).then_some(p.stance_sole),
            "grf_ref": p.grf_ref,
            "zmp_cmd": (p.zmp_valid != 0).then_some(p.zmp_cmd),
            // `zmp_ref` is world already (see `PlanTelemetry::zmp_ref`); this key once added
            // the stance sole to it a second time.
            "zmp_ref_world": (p.zmp_valid != 0).then_some(p.zmp_ref),
            "com_cmd": p.com_cmd, "com_driven": p.com_driven, "feet_ref": p.feet_ref,
            "heading": p.heading,
        })),
        Some(serde_json::json!({
            "tick": s.tick, "state": s.state, "reason": s.reason,
            "frames_received": s.frames_received, "frames_rejected": s.frames_rejected,
            "ticks_without_frame": s.ticks_without_frame,
            "deadline_misses": s.deadline_misses, "plan_time": s.plan_time,
            "ik_budget_exhausted": s.ik_budget_exhausted,
        })),
        e.truth.map(|t| {
            serde_json::json!({
                "t": t.t, "com": t.com, "zmp": t.zmp, "grf_z": t.grf_z, "foot_zmp": t.foot_zmp,
                "base_position": t.base_position, "base_rpy": t.base_rpy, "soles": t.soles,
            })
        }),
    ]
}

fn write(
    out: BufWriter<File>,
    rx: Receiver<LogEntry>,
    names: &[String],
    summary: &Mutex<Option<Summary>>,
    model: Option<RobotModel>,
) -> Result<u64, LogError> {
    let mcap_err = |e: mcap::McapError| LogError::Mcap(e.to_string());
    let mut w = mcap::WriteOptions::new().create(out).map_err(mcap_err)?;
    let meta = BTreeMap::new();
    let mut ch = [0u16; 5];
    for (k, (topic, title)) in LOOP_TOPICS.into_iter().enumerate() {
        let s = w
            .add_schema(title, "jsonschema", schema(title).as_bytes())
            .map_err(mcap_err)?;
        ch[k] = w.add_channel(s, topic, "json", &meta).map_err(mcap_err)?;
    }
    // The 3-D channels: [/tf, /tf/plan, /scene/robot, /scene/markers].
    let mut frames = model.map(Frames::new);
    let mut fx = [0u16; 4];
    if frames.is_some() {
        for (k, (topic, title)) in TOPICS.iter().enumerate() {
            let s = w
                .add_schema(title, "jsonschema", schema(title).as_bytes())
                .map_err(mcap_err)?;
            fx[k] = w.add_channel(s, topic, "json", &meta).map_err(mcap_err)?;
        }
    }
    let mut n = 0u64;
    let mut last_stamp = 0;
    for e in rx {
        let s = &e.status;
        if let Some(fr) = frames.as_mut() {
            let ns = e.status.stamp_ns;
            let [tf, plan, markers] = fr.tick_entry(&e);
            // The geometry once a second (a viewer that seeks or joins late gets it).
            let scene = (n % 1000 == 0).then(|| fr.robot_scene(ns));
            for (id, msg) in [
                (fx[0], Some(tf)),
                (fx[1], Some(plan)),
                (fx[2], scene),
                (fx[3], Some(markers)),
            ] {
                let Some(msg) = msg else { continue };
                let header = mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: n as u32,
                    log_time: ns,
                    publish_time: ns,
                };
                w.write_to_known_channel(&header, msg.to_string().as_bytes())
                    .map_err(mcap_err)?;
            }
        }
        last_stamp = e.status.stamp_ns;
        for (id, msg) in ch.iter().zip(loop_messages(&e, names)) {
            let Some(msg) = msg else { continue };
            let header = mcap::records::MessageHeader {
                channel_id: *id,
                sequence: n as u32,
                log_time: s.stamp_ns,
                publish_time: s.stamp_ns,
            };
            w.write_to_known_channel(&header, msg.to_string().as_bytes())
                .map_err(mcap_err)?;
        }
        n += 1;
    }
    // The channel is closed: `finish_with_summary` has set its message, if any.
    let last = summary.lock().ok().and_then(|mut s| s.take());
    if let Some((topic, title, json)) = last {
        let s = w
            .add_schema(&title, "jsonschema", schema(&title).as_bytes())
            .map_err(mcap_err)?;
        let id = w.add_channel(s, &topic, "json", &meta).map_err(mcap_err)?;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: n as u32,
            log_time: last_stamp,
            publish_time: last_stamp,
        };
        w.write_to_known_channel(&header, json.as_bytes())
            .map_err(mcap_err)?;
    }
    w.finish().map_err(mcap_err)?;
    Ok(n)
}
