//! MCAP run logs: planned and measured CoM, ZMP, ground reaction force, joint references and
//! angles, phase. JSON messages with JSON schemas (Foxglove reads them; so does Python's
//! `mcap` package: `mcap.reader.make_reader`). Written after the run, off the control loop.
//!
//! Channels (all world frame, SI units; `log_time` is the simulated time in ns):
//! - `/ezr/plan` (schema `ezr.Plan`): `t`, `phase` ("support" | "flight"), `support_foot`
//!   ("left" | "right" | null), `com` [x, y, z], `zmp` [x, y] or null, `grf_z`.
//! - `/ezr/measured` (schema `ezr.Measured`): `t`, `com`, `zmp` or null, `grf_z` [left, right],
//!   `foot_zmp` [[x, y] or null, ...], `base_position`, `base_rpy` [roll, pitch, yaw].
//! - `/ezr/joints` (schema `ezr.Joints`): `t`, `q_ref`, `q` (rad, URDF order of the revolute
//!   joints), `names`.

use crate::scenario::Record;
use ezr_core::plan::{Foot, PhaseLabel};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

const PLAN_SCHEMA: &str = r#"{"type":"object","title":"ezr.Plan","properties":{"t":{"type":"number","description":"s"},"phase":{"type":"string","enum":["support","flight"]},"support_foot":{"type":["string","null"]},"com":{"type":"array","items":{"type":"number"},"description":"planned CoM, world, m"},"zmp":{"type":["array","null"],"items":{"type":"number"},"description":"planned ZMP, world, m"},"grf_z":{"type":"number","description":"planned vertical GRF, N"}}}"#;
const MEASURED_SCHEMA: &str = r#"{"type":"object","title":"ezr.Measured","properties":{"t":{"type":"number"},"com":{"type":"array","items":{"type":"number"},"description":"measured CoM, world, m"},"zmp":{"type":["array","null"],"items":{"type":"number"}},"grf_z":{"type":"array","items":{"type":"number"},"description":"[left, right] vertical GRF, N"},"foot_zmp":{"type":"array"},"base_position":{"type":"array","items":{"type":"number"}},"base_rpy":{"type":"array","items":{"type":"number"},"description":"roll, pitch, yaw, rad"}}}"#;
const JOINTS_SCHEMA: &str = r#"{"type":"object","title":"ezr.Joints","properties":{"t":{"type":"number"},"q_ref":{"type":"array","items":{"type":"number"}},"q":{"type":"array","items":{"type":"number"}},"names":{"type":"array","items":{"type":"string"}}}}"#;

/// Why a log could not be written.
#[derive(Debug)]
pub enum LogError {
    /// The file could not be created or written.
    Io(std::io::Error),
    /// The MCAP writer failed.
    Mcap(String),
}

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogError::Io(e) => write!(f, "log file: {e}"),
            LogError::Mcap(e) => write!(f, "MCAP: {e}"),
        }
    }
}
impl std::error::Error for LogError {}

fn foot(f: Option<Foot>) -> serde_json::Value {
    match f {
        Some(Foot::Left) => "left".into(),
        Some(Foot::Right) => "right".into(),
        None => serde_json::Value::Null,
    }
}

/// Write `records` to an MCAP file at `path`; `joint_names` label the joint vectors.
pub fn write_mcap(path: &Path, records: &[Record], joint_names: &[String]) -> Result<(), LogError> {
    let file = File::create(path).map_err(LogError::Io)?;
    let mcap_err = |e: mcap::McapError| LogError::Mcap(e.to_string());
    let mut w = mcap::WriteOptions::new()
        .create(BufWriter::new(file))
        .map_err(mcap_err)?;
    let meta = BTreeMap::new();
    let mut channels = [0u16; 3];
    for (k, (name, schema, topic)) in [
        ("ezr.Plan", PLAN_SCHEMA, "/ezr/plan"),
        ("ezr.Measured", MEASURED_SCHEMA, "/ezr/measured"),
        ("ezr.Joints", JOINTS_SCHEMA, "/ezr/joints"),
    ]
    .into_iter()
    .enumerate()
    {
        let s = w
            .add_schema(name, "jsonschema", schema.as_bytes())
            .map_err(mcap_err)?;
        channels[k] = w.add_channel(s, topic, "json", &meta).map_err(mcap_err)?;
    }
    for (seq, r) in records.iter().enumerate() {
        let ns = (r.t * 1e9).round() as u64;
        let m = &r.measured;
        let msgs = [
            serde_json::json!({
                "t": r.t,
                "phase": if r.phase == Some(PhaseLabel::Flight) { "flight" } else { "support" },
                "support_foot": foot(r.support_foot),
                "com": r.com_ref,
                "zmp": r.zmp_ref,
                "grf_z": r.grf_ref,
            }),
            serde_json::json!({
                "t": r.t,
                "com": m.com,
                "zmp": m.zmp,
                "grf_z": [m.feet[0].force_z, m.feet[1].force_z],
                "foot_zmp": [m.feet[0].zmp, m.feet[1].zmp],
                "base_position": m.base_position,
                "base_rpy": m.base_rpy,
            }),
            serde_json::json!({ "t": r.t, "q_ref": r.q_ref, "q": m.q, "names": joint_names }),
        ];
        for (ch, msg) in channels.iter().zip(msgs) {
            let header = mcap::records::MessageHeader {
                channel_id: *ch,
                sequence: seq as u32,
                log_time: ns,
                publish_time: ns,
            };
            w.write_to_known_channel(&header, msg.to_string().as_bytes())
                .map_err(mcap_err)?;
        }
    }
    w.finish().map_err(mcap_err)?;
    Ok(())
}
