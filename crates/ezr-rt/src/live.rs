//! The live view: the log's channels (the loop's JSON topics and the 3-D channels of
//! [`crate::foxglove`]) served over Foxglove's WebSocket protocol
//! (`foxglove.websocket.v1`, JSON encoding) while the robot runs, for Foxglove's "Open
//! connection" on `ws://127.0.0.1:PORT`.
//!
//! The real-time side only hands each tick's messages ([`LogEntry`]) to a bounded channel
//! allocated up front ([`LiveSink::push`]: never blocks, never allocates; a full channel
//! drops the tick and counts it). The server thread takes the newest entry, turns it into
//! messages and sends each to the viewers subscribed to its channel. A viewer too slow to
//! take them (its socket's buffer full) misses those ticks: nothing waits for it.
//! The robot's geometry (`/scene/robot`) goes to each new subscriber at once and to all of
//! them once a second.

use crate::foxglove::{Frames, TOPICS};
use crate::robot::RobotModel;
use crate::runlog::{LOOP_TOPICS, LogEntry, loop_messages, schema as schema_json};
use serde_json::{Value, json};
use std::fmt;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;
use tungstenite::handshake::server::{Request, Response};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

/// The WebSocket subprotocol of Foxglove's protocol.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// Entries the channel to the server thread holds.
pub const LIVE_CAPACITY: usize = 64;

/// Bytes a viewer's socket may hold unsent before its messages are dropped.
pub const VIEWER_BUFFER: usize = 4 << 20;

/// Why the live view could not start.
#[derive(Debug)]
pub enum LiveError {
    /// The address could not be bound (in use, not local, malformed).
    Bind {
        /// The address asked for.
        addr: String,
        /// The OS error.
        error: std::io::Error,
    },
    /// The server thread could not start.
    Thread,
}

impl fmt::Display for LiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LiveError::Bind { addr, error } => write!(f, "live view on {addr}: {error}"),
            LiveError::Thread => write!(f, "the live view's thread could not start"),
        }
    }
}
impl std::error::Error for LiveError {}

/// The real-time side of the live view (cheap to clone: a channel end and a counter).
#[derive(Clone, Debug)]
pub struct LiveSink {
    tx: SyncSender<LogEntry>,
    dropped: Arc<AtomicU64>,
}

impl LiveSink {
    /// Hand one tick's messages to the server thread. Never blocks, never allocates.
    pub fn push(&self, entry: &LogEntry) {
        match self.tx.try_send(*entry) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Ticks dropped so far because the server thread was behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// The live view's server: its thread runs until this is dropped.
pub struct LiveServer {
    sink: LiveSink,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl LiveServer {
    /// Serve `model`'s robot on `addr` (e.g. `127.0.0.1:8765`; port 0 picks a free one:
    /// see [`LiveServer::local_addr`]).
    pub fn start(addr: &str, model: &RobotModel) -> Result<Self, LiveError> {
        let bind_err = |error| LiveError::Bind {
            addr: addr.to_string(),
            error,
        };
        let listener = TcpListener::bind(addr).map_err(bind_err)?;
        listener.set_nonblocking(true).map_err(bind_err)?;
        let local = listener.local_addr().map_err(bind_err)?;
        let (tx, rx) = sync_channel(LIVE_CAPACITY);
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let model = model.clone();
        let thread = std::thread::Builder::new()
            .name("ezr-live".into())
            .spawn(move || serve(listener, rx, model, &flag))
            .map_err(|_| LiveError::Thread)?;
        Ok(LiveServer {
            sink: LiveSink {
                tx,
                dropped: Arc::new(AtomicU64::new(0)),
            },
            addr: local,
            stop,
            thread: Some(thread),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The real-time side.
    pub fn sink(&self) -> LiveSink {
        self.sink.clone()
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A connected viewer: its socket and its subscriptions (subscription id, channel id).
struct Viewer {
    ws: WebSocket<TcpStream>,
    subs: Vec<(u32, u32)>,
}

/// Channel ids: the loop's topics 1-5, the 3-D ones 6-9.
fn channels() -> Vec<(u32, &'static str, &'static str)> {
    LOOP_TOPICS
        .iter()
        .chain(TOPICS.iter())
        .enumerate()
        .map(|(k, (topic, schema))| (k as u32 + 1, *topic, *schema))
        .collect()
}

const SCENE_CHANNEL: u32 = LOOP_TOPICS.len() as u32 + 3;

fn accept(stream: TcpStream) -> Option<Viewer> {
    stream.set_nonblocking(false).ok()?;
    stream.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
    let callback = |req: &Request, mut resp: Response| {
        let offered = req
            .headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
        if offered {
            if let Ok(v) = SUBPROTOCOL.parse() {
                resp.headers_mut().insert("Sec-WebSocket-Protocol", v);
            }
        }
        Ok(resp)
    };
    let config = WebSocketConfig::default().max_write_buffer_size(VIEWER_BUFFER);
    let mut ws = tungstenite::accept_hdr_with_config(stream, callback, Some(config)).ok()?;
    ws.get_mut().set_read_timeout(None).ok()?;
    let info = json!({
        "op": "serverInfo", "name": "ezr", "capabilities": [],
        "supportedEncodings": ["json"], "metadata": {}, "sessionId": std::process::id().to_string(),
    });
    let adverts: Vec<Value> = channels()
        .into_iter()
        .map(|(id, topic, schema)| {
            json!({
                "id": id, "topic": topic, "encoding": "json", "schemaName": schema,
                "schema": schema_json(schema), "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    ws.send(Message::text(info.to_string())).ok()?;
    ws.send(Message::text(
        json!({"op": "advertise", "channels": adverts}).to_string(),
    ))
    .ok()?;
    ws.get_mut().set_nonblocking(true).ok()?;
    Some(Viewer {
        ws,
        subs: Vec::new(),
    })
}

/// Read what a viewer sent (non-blocking); `false` when it is gone. Returns the channels
/// it newly subscribed to in `new`.
fn read_requests(v: &mut Viewer, new: &mut Vec<u32>) -> bool {
    loop {
        match v.ws.read() {
            Ok(Message::Text(t)) => {
                let Ok(req) = serde_json::from_str::<Value>(t.as_str()) else {
                    continue;
                };
                match req["op"].as_str() {
                    Some("subscribe") => {
                        for s in req["subscriptions"].as_array().into_iter().flatten() {
                            if let (Some(id), Some(ch)) =
                                (s["id"].as_u64(), s["channelId"].as_u64())
                            {
                                v.subs.push((id as u32, ch as u32));
                                new.push(ch as u32);
                            }
                        }
                    }
                    Some("unsubscribe") => {
                        let ids: Vec<u64> = req["subscriptionIds"]
                            .as_array()
                            .into_iter()
                            .flatten()
                            .filter_map(Value::as_u64)
                            .collect();
                        v.subs.retain(|(id, _)| !ids.contains(&(*id as u64)));
                    }
                    _ => {}
                }
            }
            Ok(Message::Close(_)) => return false,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => return true,
            Err(_) => return false,
        }
    }
}

/// Send `payload` on channel `ch` at time `ns` to every subscriber; `false` for a viewer
/// that is gone (a full buffer only drops this message).
fn send(v: &mut Viewer, ch: u32, ns: u64, payload: &[u8]) -> bool {
    for &(sub, c) in &v.subs {
        if c != ch {
            continue;
        }
        let mut b = Vec::with_capacity(13 + payload.len());
        b.push(0x01);
        b.extend_from_slice(&sub.to_le_bytes());
        b.extend_from_slice(&ns.to_le_bytes());
        b.extend_from_slice(payload);
        match v.ws.send(Message::binary(b)) {
            Ok(()) => {}
            Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::WouldBlock => {}
            Err(tungstenite::Error::WriteBufferFull(_)) => {}
            Err(_) => return false,
        }
    }
    true
}

fn serve(listener: TcpListener, rx: Receiver<LogEntry>, model: RobotModel, stop: &AtomicBool) {
    let names = model.joint_names();
    let mut frames = Frames::new(model);
    let mut viewers: Vec<Viewer> = Vec::new();
    let mut ticks = 0u64;
    let mut last_ns = 0u64;
    while !stop.load(Ordering::Relaxed) {
        while let Ok((stream, _)) = listener.accept() {
            if let Some(v) = accept(stream) {
                viewers.push(v);
            }
        }
        viewers.retain_mut(|v| {
            let mut new = Vec::new();
            let alive = read_requests(v, &mut new);
            if alive && new.contains(&SCENE_CHANNEL) {
                let scene = frames.robot_scene(last_ns).to_string();
                return send(v, SCENE_CHANNEL, last_ns, scene.as_bytes());
            }
            alive
        });
        // The newest entry (a live view shows now; older queued ticks are skipped).
        let mut entry = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(e) => e,
            Err(RecvTimeoutError::Timeout) => {
                // Push out what a full socket held back (an error shows at the next send).
                for v in &mut viewers {
                    let _ = v.ws.flush();
                }
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => break,
        };
        while let Ok(e) = rx.try_recv() {
            entry = e;
        }
        last_ns = entry.status.stamp_ns;
        if viewers.is_empty() {
            ticks += 1;
            continue;
        }
        let ns = entry.status.stamp_ns;
        let mut msgs: Vec<(u32, String)> = Vec::with_capacity(9);
        for (k, m) in loop_messages(&entry, &names).into_iter().enumerate() {
            if let Some(m) = m {
                msgs.push((k as u32 + 1, m.to_string()));
            }
        }
        let [tf, plan, markers] = frames.tick_entry(&entry);
        let base = LOOP_TOPICS.len() as u32;
        msgs.push((base + 1, tf.to_string()));
        msgs.push((base + 2, plan.to_string()));
        msgs.push((base + 4, markers.to_string()));
        if ticks % 1000 == 0 {
            msgs.push((SCENE_CHANNEL, frames.robot_scene(ns).to_string()));
        }
        viewers.retain_mut(|v| msgs.iter().all(|(ch, m)| send(v, *ch, ns, m.as_bytes())));
        ticks += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The real-time side never waits: with the server thread not taking anything (a
    /// channel nobody reads), every push past the capacity returns at once and counts.
    #[test]
    fn a_full_channel_drops_ticks_and_never_blocks() {
        let (tx, _rx) = sync_channel(LIVE_CAPACITY);
        let sink = LiveSink {
            tx,
            dropped: Arc::new(AtomicU64::new(0)),
        };
        let entry = LogEntry {
            frame: Default::default(),
            command: Default::default(),
            plan: Default::default(),
            status: Default::default(),
            truth: None,
        };
        for _ in 0..LIVE_CAPACITY + 10 {
            sink.push(&entry);
        }
        assert_eq!(sink.dropped(), 10);
    }
}
