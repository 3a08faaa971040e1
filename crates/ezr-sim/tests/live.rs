//! The live view over Foxglove's WebSocket protocol: a client subscribes and receives the
//! robot's transforms while a simulation runs; a viewer that never reads does not slow the
//! run down or change it.
use ezr_rt::live::{LiveServer, SUBPROTOCOL};
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, RunOptions, Scenario, simulate_with};
use serde_json::Value;
use std::net::TcpStream;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

fn connect(addr: std::net::SocketAddr) -> WebSocket<TcpStream> {
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
    let stream = TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let (ws, resp) = tungstenite::client(req, stream).unwrap();
    assert_eq!(
        resp.headers().get("Sec-WebSocket-Protocol").unwrap(),
        SUBPROTOCOL
    );
    ws
}

fn text(ws: &mut WebSocket<TcpStream>) -> Value {
    match ws.read().unwrap() {
        Message::Text(t) => serde_json::from_str(t.as_str()).unwrap(),
        other => panic!("{other:?}"),
    }
}

/// Subscribe to `topic` as subscription `sub`; returns its channel id.
fn subscribe(
    ws: &mut WebSocket<TcpStream>,
    adverts: &Value,
    topic: &str,
    sub: u32,
) -> (u32, String) {
    let ch = adverts["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == topic)
        .unwrap_or_else(|| panic!("{topic} advertised"));
    let id = ch["id"].as_u64().unwrap() as u32;
    let req =
        serde_json::json!({"op": "subscribe", "subscriptions": [{"id": sub, "channelId": id}]});
    ws.send(Message::text(req.to_string())).unwrap();
    (id, ch["schemaName"].as_str().unwrap().to_string())
}

#[test]
fn a_viewer_subscribes_and_receives_the_robots_transforms_while_it_jumps() {
    let m = RobotModel::default_robot().unwrap();
    let server = LiveServer::start("127.0.0.1:0", &m).unwrap();
    let mut ws = connect(server.local_addr());
    let info = text(&mut ws);
    assert_eq!(info["op"], "serverInfo");
    assert!(
        info["supportedEncodings"]
            .as_array()
            .unwrap()
            .contains(&"json".into())
    );
    let adverts = text(&mut ws);
    assert_eq!(adverts["op"], "advertise");
    let (_, schema) = subscribe(&mut ws, &adverts, "/tf", 7);
    assert_eq!(schema, "foxglove.FrameTransforms");
    let (_, scene) = subscribe(&mut ws, &adverts, "/scene/robot", 8);
    assert_eq!(scene, "foxglove.SceneUpdate");
    let sink = server.sink();
    let run = std::thread::spawn(move || {
        let cfg = Config::for_robot(Scenario::Jump, &m).unwrap();
        let opts = RunOptions {
            live: Some(sink),
            ..RunOptions::default()
        };
        simulate_with(&m, &cfg, &opts, &mut |_| {}).unwrap()
    });
    let (mut tf, mut geometry, mut stamps) = (0, 0, std::collections::BTreeSet::new());
    let deadline = Instant::now() + Duration::from_secs(60);
    while (tf < 50 || geometry == 0) && Instant::now() < deadline {
        let Message::Binary(b) = ws.read().unwrap() else {
            continue;
        };
        assert_eq!(b[0], 0x01, "message data opcode");
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let ns = u64::from_le_bytes(b[5..13].try_into().unwrap());
        let msg: Value = serde_json::from_slice(&b[13..]).unwrap();
        match sub {
            7 => {
                let frames: Vec<&str> = msg["transforms"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|t| t["child_frame_id"].as_str().unwrap())
                    .collect();
                assert!(
                    frames.contains(&"left_sole") && frames.contains(&"r_foot"),
                    "{frames:?}"
                );
                stamps.insert(ns);
                tf += 1;
            }
            8 => {
                assert!(msg["entities"].as_array().unwrap().len() > 10);
                geometry += 1;
            }
            other => panic!("subscription {other}"),
        }
    }
    assert!(
        tf >= 50 && geometry >= 1,
        "{tf} transforms, {geometry} scenes"
    );
    // The transforms of a moving robot: many ticks, not one repeated.
    assert!(stamps.len() >= 50, "{}", stamps.len());
    let (me, _) = run.join().unwrap();
    assert!(!me.fell);
}

#[test]
fn a_viewer_that_never_reads_changes_nothing_and_blocks_nothing() {
    let m = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Hop, &m).unwrap();
    let (alone, _) = simulate_with(&m, &cfg, &RunOptions::default(), &mut |_| {}).unwrap();
    let server = LiveServer::start("127.0.0.1:0", &m).unwrap();
    let mut ws = connect(server.local_addr());
    let _ = text(&mut ws);
    let adverts = text(&mut ws);
    for (k, topic) in ["/tf", "/tf/plan", "/scene/markers", "/ezr/rt/sensors"]
        .iter()
        .enumerate()
    {
        subscribe(&mut ws, &adverts, topic, k as u32);
    }
    // Never read again: its socket fills, the server drops its messages.
    let opts = RunOptions {
        live: Some(server.sink()),
        ..RunOptions::default()
    };
    let (watched, _) = simulate_with(&m, &cfg, &opts, &mut |_| {}).unwrap();
    assert_eq!(format!("{watched:?}"), format!("{alone:?}"));
}
