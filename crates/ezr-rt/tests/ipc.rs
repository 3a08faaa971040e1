//! The loop over iceoryx2 with a mock driver in another process: a killed driver, a
//! restarted one, start-up in either order, overruns, and a layout mismatch at connect.
//! No timing is asserted: counts of ticks and deadlines only.
// The iceoryx2 transport and the binaries: only with the `ipc` feature.
#![cfg(feature = "ipc")]

use ezr_rt::ipc::{
    ConnectError, LoopOptions, LoopPorts, LoopReport, ServoLoop, Stall, receive_newest, subscriber,
};
use ezr_rt::msg::{LoopState, SafeReason, Services, Status};
use ezr_rt::os;
use ezr_rt::robot::RobotModel;
use ezr_rt::servo::{Servo, ServoConfig};
use ezr_rt::task::{Config, Scenario};
use iceoryx2::prelude::ZeroCopySend;
use std::process::{Child, Command, Stdio};
use std::thread::{JoinHandle, sleep};
use std::time::Duration;

fn prefix(test: &str) -> String {
    format!("ezr_test_{test}_{}", std::process::id())
}

fn mock_driver(prefix: &str, periods: u64) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ezr-rt"))
        .args(["mock-driver", "jump", "--prefix", prefix, "--periods"])
        .arg(periods.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// The jump on the default robot.
fn jump_servo(cfg: ServoConfig) -> Servo {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Jump, &model).unwrap();
    Servo::new(model, task, cfg).unwrap()
}

fn start_loop(prefix: &str, cfg: ServoConfig, opts: LoopOptions) -> JoinHandle<LoopReport> {
    let services = Services::with_prefix(prefix);
    std::thread::spawn(move || {
        let servo = jump_servo(cfg);
        let ports = LoopPorts::connect(&services, "test_loop").unwrap();
        ServoLoop::new(servo, ports).run(&opts).unwrap()
    })
}

fn quiet() -> LoopOptions {
    LoopOptions {
        realtime: false,
        ..LoopOptions::default()
    }
}

/// A status monitor on `prefix`.
struct Monitor {
    sub: iceoryx2::port::subscriber::Subscriber<iceoryx2::prelude::ipc::Service, Status, ()>,
    last: Status,
    _f: Box<dyn std::any::Any>,
    _n: ezr_rt::ipc::IpcNode,
}

impl Monitor {
    fn new(prefix: &str) -> Self {
        let n = ezr_rt::ipc::node("test_monitor").unwrap();
        let (f, sub) = subscriber::<Status>(&n, &Services::with_prefix(prefix).status).unwrap();
        Monitor {
            sub,
            last: Status::default(),
            _f: Box::new(f),
            _n: n,
        }
    }
    /// Statuses until `pred` holds (each one checked), or `None` after `secs` seconds.
    fn until(&mut self, secs: f64, mut pred: impl FnMut(&Status) -> bool) -> Option<Status> {
        let end = os::now_ns() + (secs * 1e9) as u64;
        while os::now_ns() < end {
            while let Ok(Some(s)) = self.sub.receive() {
                self.last = *s;
                if pred(&self.last) {
                    return Some(self.last);
                }
            }
            sleep(Duration::from_micros(100));
        }
        None
    }
    fn newest(&mut self) -> Status {
        receive_newest(&self.sub, &mut self.last);
        self.last
    }
}

fn state(s: &Status) -> LoopState {
    LoopState::from_u32(s.state).unwrap()
}

#[test]
fn a_driver_killed_mid_jump_is_caught_within_two_ticks_and_a_restarted_one_reconnects() {
    let p = prefix("kill");
    let mut mon = Monitor::new(&p);
    let lp = start_loop(
        &p,
        // Staleness out of the way: only the liveness check may catch the kill.
        ServoConfig {
            stale_periods: 100_000,
            ..ServoConfig::default()
        },
        LoopOptions {
            linger_ticks: 3000,
            ..quiet()
        },
    );
    let mut d = mock_driver(&p, 100_000);
    // Mid-jump: well into the first support phase.
    mon.until(20.0, |s| {
        state(s) == LoopState::Running && s.plan_time > 0.4
    })
    .expect("the jump runs");
    d.kill().unwrap();
    d.wait().unwrap(); // reaped: the process is gone
    let seen = mon.newest().tick;
    let safe = mon
        .until(5.0, |s| state(s) == LoopState::Safe)
        .expect("went safe");
    assert_eq!(
        SafeReason::from_u32(safe.reason),
        Some(SafeReason::DriverDead)
    );
    // One tick may still be in flight and one may drain the dead driver's last frame.
    assert!(
        safe.tick <= seen + 2,
        "safe at tick {} after {seen}",
        safe.tick
    );
    // A restarted driver connects without any clean-up of the shared memory, and is
    // served hold commands.
    let received = safe.frames_received;
    let d2 = mock_driver(&p, 300);
    mon.until(20.0, |s| s.frames_received > received + 100)
        .expect("the loop receives the restarted driver's frames");
    let out = d2.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let applied: u64 = text
        .split(" commands applied")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("driver output: {text}"));
    assert!(applied > 100, "{text}");
    let r = lp.join().unwrap();
    assert_eq!(r.state, LoopState::Safe);
    assert_eq!(r.reason, SafeReason::DriverDead);
    assert!(!r.completed);
}

#[test]
fn start_up_converges_with_the_loop_first() {
    let p = prefix("loop_first");
    let mut mon = Monitor::new(&p);
    let lp = start_loop(
        &p,
        // Not a staleness test: the parallel tests load this machine.
        ServoConfig {
            stale_periods: 100,
            ..ServoConfig::default()
        },
        LoopOptions {
            max_ticks: Some(1500),
            ..quiet()
        },
    );
    mon.until(10.0, |s| s.tick > 300).expect("the loop ticks");
    assert_eq!(state(&mon.newest()), LoopState::Waiting);
    let mut d = mock_driver(&p, 100_000);
    let s = mon
        .until(20.0, |s| s.frames_received > 200)
        .expect("the plan starts once the driver comes");
    assert_eq!(state(&s), LoopState::Running);
    let r = lp.join().unwrap();
    d.kill().unwrap();
    d.wait().unwrap();
    assert!(r.status.frames_received > 200);
    assert_ne!(r.state, LoopState::Waiting);
}

#[test]
fn start_up_converges_with_the_driver_first() {
    let p = prefix("driver_first");
    let mut d = mock_driver(&p, 100_000);
    sleep(Duration::from_millis(300));
    let mut mon = Monitor::new(&p);
    let lp = start_loop(
        &p,
        ServoConfig {
            stale_periods: 100,
            ..ServoConfig::default()
        },
        LoopOptions {
            max_ticks: Some(1000),
            ..quiet()
        },
    );
    let s = mon
        .until(20.0, |s| s.frames_received > 200)
        .expect("the plan starts");
    assert_eq!(state(&s), LoopState::Running);
    let r = lp.join().unwrap();
    d.kill().unwrap();
    d.wait().unwrap();
    assert!(r.status.frames_received > 200);
}

#[test]
fn one_long_tick_is_counted_and_the_loop_rephases_without_a_burst() {
    let p = prefix("long_tick");
    let mut d = mock_driver(&p, 100_000);
    let ticks = 800;
    let t0 = os::now_ns();
    let r = start_loop(
        &p,
        ServoConfig {
            stale_periods: 100,
            ..ServoConfig::default()
        },
        LoopOptions {
            max_ticks: Some(ticks),
            stall: Some(Stall {
                from: 400,
                count: 1,
                extra_ns: 3_500_000,
            }),
            ..quiet()
        },
    )
    .join()
    .unwrap();
    let elapsed = os::now_ns() - t0;
    d.kill().unwrap();
    d.wait().unwrap();
    assert!(r.status.deadline_misses >= 3, "{r}");
    assert_ne!(r.state, LoopState::Safe, "{r}");
    // Every tick and every missed deadline took a period of its own: no catch-up burst.
    let slots = ticks + r.status.deadline_misses - 1;
    assert!(
        elapsed >= slots * 1_000_000,
        "{elapsed} ns for {slots} periods"
    );
}

#[test]
fn a_sustained_slow_period_goes_safe_after_the_miss_limit() {
    let p = prefix("slow_period");
    let mut d = mock_driver(&p, 100_000);
    let r = start_loop(
        &p,
        ServoConfig {
            stale_periods: 100,
            ..ServoConfig::default()
        },
        LoopOptions {
            linger_ticks: 10,
            max_ticks: Some(2000),
            stall: Some(Stall {
                from: 300,
                count: 15,
                extra_ns: 1_500_000,
            }),
            ..quiet()
        },
    )
    .join()
    .unwrap();
    d.kill().unwrap();
    d.wait().unwrap();
    assert_eq!(r.state, LoopState::Safe, "{r}");
    assert_eq!(r.reason, SafeReason::Overruns, "{r}");
    assert!(r.status.deadline_misses >= 10, "{r}");
}

#[test]
fn the_loop_logs_every_tick_to_mcap_from_a_thread_of_its_own() {
    let p = prefix("mcap");
    let mut d = mock_driver(&p, 100_000);
    let path = std::env::temp_dir().join(format!("{p}.mcap"));
    let services = Services::with_prefix(&p);
    let path2 = path.clone();
    let (report, summary) = std::thread::spawn(move || {
        let servo = jump_servo(ServoConfig {
            stale_periods: 100,
            ..ServoConfig::default()
        });
        // As `ezr-rt loop --log --live` sets it up.
        let model = servo.model().clone();
        let live = ezr_rt::live::LiveServer::start("127.0.0.1:0", &model).unwrap();
        let mut viewer = live_viewer(live.local_addr());
        let ports = LoopPorts::connect(&services, "test_loop").unwrap();
        let mut lp = ServoLoop::new(servo, ports);
        lp.log_to(ezr_rt::runlog::LogSink::create_for(&path2, &model).unwrap());
        lp.live_to(live.sink());
        let r = lp
            .run(&LoopOptions {
                max_ticks: Some(600),
                ..quiet()
            })
            .unwrap();
        // The viewer got the loop's transforms while it ran.
        let tf = loop {
            let tungstenite::Message::Binary(b) = viewer.read().unwrap() else {
                continue;
            };
            break serde_json::from_slice::<serde_json::Value>(&b[13..]).unwrap();
        };
        assert!(tf["transforms"].as_array().unwrap().len() > 12, "{tf}");
        (r, lp.finish_log().unwrap().unwrap())
    })
    .join()
    .unwrap();
    d.kill().unwrap();
    d.wait().unwrap();
    assert_eq!(summary.written + summary.dropped, 600);
    assert_eq!(summary.dropped, 0);
    let bytes = std::fs::read(&path).unwrap();
    let mut per_topic = std::collections::BTreeMap::<String, Vec<serde_json::Value>>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(serde_json::from_slice(&m.data).unwrap());
    }
    let topics: Vec<&str> = per_topic.keys().map(String::as_str).collect();
    assert_eq!(
        topics,
        [
            "/ezr/rt/command",
            "/ezr/rt/plan",
            "/ezr/rt/sensors",
            "/ezr/rt/status",
            "/scene/markers",
            "/scene/robot",
            "/tf",
            "/tf/plan"
        ]
    );
    for (t, v) in &per_topic {
        assert_eq!(v.len(), if t == "/scene/robot" { 1 } else { 600 }, "{t}");
    }
    // The measured tree, from the driver's frames: every joint, rooted at `world` only
    // when the frame has a base pose (the mock driver's has none).
    let tf = &per_topic["/tf"][599]["transforms"];
    let based = per_topic["/ezr/rt/sensors"][599]["base_valid"] != 0;
    assert_eq!(tf[0]["parent_frame_id"] == "world", based, "{}", tf[0]);
    assert_eq!(
        tf.as_array().unwrap().len(),
        12 + 1 + 2 + usize::from(based)
    );
    // The status is the report's, tick by tick.
    let status = &per_topic["/ezr/rt/status"];
    for (k, s) in status.iter().enumerate() {
        assert_eq!(s["tick"], k as u64 + 1);
    }
    assert_eq!(
        status[599]["frames_received"],
        report.status.frames_received
    );
    // The commands carry the model's 12 joints; the plan runs.
    assert_eq!(
        per_topic["/ezr/rt/command"][599]["q_ref"]
            .as_array()
            .unwrap()
            .len(),
        12
    );
    assert!(per_topic["/ezr/rt/plan"][599]["t"].as_f64().unwrap() > 0.3);
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_period_other_than_the_tasks_is_refused() {
    let p = prefix("period");
    let servo = jump_servo(ServoConfig::default());
    let ports = LoopPorts::connect(&Services::with_prefix(&p), "test_loop").unwrap();
    let e = ServoLoop::new(servo, ports)
        .run(&LoopOptions {
            period_ns: 2_000_000,
            ..quiet()
        })
        .unwrap_err();
    assert!(e.to_string().contains("period_ns 2000000"), "{e}");
    assert!(e.to_string().contains("1000000 ns"), "{e}");
}

#[test]
fn real_time_set_up_takes_effect_or_warns_by_name() {
    // No driver: the loop waits, ticks 30 times and returns. Its thread must run under
    // SCHED_FIFO unless the report says why not.
    let p = prefix("realtime");
    let services = Services::with_prefix(&p);
    let (r, policy) = std::thread::spawn(move || {
        let servo = jump_servo(ServoConfig::default());
        let ports = LoopPorts::connect(&services, "test_loop").unwrap();
        let r = ServoLoop::new(servo, ports)
            .run(&LoopOptions {
                max_ticks: Some(30),
                priority: 10,
                ..LoopOptions::default()
            })
            .unwrap();
        #[allow(unsafe_code)]
        // SAFETY: queries the calling thread's policy, no arguments.
        let policy = unsafe { libc::sched_getscheduler(0) };
        (r, policy)
    })
    .join()
    .unwrap();
    assert_eq!(r.state, LoopState::Waiting);
    assert_eq!(r.status.tick, 30);
    for w in &r.warnings {
        assert!(w.contains("mlockall") || w.contains("SCHED_FIFO"), "{w}");
    }
    if !r.warnings.iter().any(|w| w.contains("SCHED_FIFO")) {
        assert_eq!(policy, libc::SCHED_FIFO, "no warning, yet not real-time");
    }
}

/// The sensor frame of an older interface: another type name and size.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("ezr.SensorFrame.v0")]
struct OldFrame {
    sequence: u64,
    q: [f64; 12],
}

#[test]
fn a_peer_with_another_message_layout_is_refused_at_connect() {
    let p = prefix("layout");
    let services = Services::with_prefix(&p);
    let n = ezr_rt::ipc::node("old_driver").unwrap();
    let _old = ezr_rt::ipc::publisher::<OldFrame>(&n, &services.sensors).unwrap();
    let e = LoopPorts::connect(&services, "new_loop")
        .err()
        .expect("refused");
    match &e {
        ConnectError::IncompatibleLayout {
            service, expected, ..
        } => {
            assert_eq!(service, &services.sensors);
            assert_eq!(*expected, "ezr.SensorFrame.v2");
        }
        e => panic!("{e}"),
    }
    assert!(e.to_string().contains("interface version"), "{e}");
}

/// A plan that completed and a driver that then ended is the normal end of a run against
/// the simulation: the report says so instead of "state Safe (reason DriverDead)".
#[test]
fn a_driver_that_ends_after_the_plan_is_reported_as_finished() {
    use ezr_rt::timing::Histogram;
    let report = |completed, reason| LoopReport {
        state: LoopState::Safe,
        reason,
        status: Status::default(),
        compute: Histogram::default(),
        wake: Histogram::default(),
        send_failures: 0,
        frame_waits: 0,
        warnings: vec![],
        control_error: None,
        completed,
        interrupted: false,
        gait_commands: 0,
        gait_refused: 0,
        gait_refusal: None,
    };
    let done = report(true, SafeReason::DriverDead).to_string();
    assert!(
        done.contains("plan completed") && done.contains("the driver finished"),
        "{done}"
    );
    assert!(!done.contains("DriverDead"), "{done}");
    // A driver that died mid-plan is a fault, reported as one.
    let died = report(false, SafeReason::DriverDead).to_string();
    assert!(
        died.contains("DriverDead") && died.contains("not completed"),
        "{died}"
    );
}

/// A WebSocket client of the live view, subscribed to `/tf`.
fn live_viewer(addr: std::net::SocketAddr) -> tungstenite::WebSocket<std::net::TcpStream> {
    use tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        ezr_rt::live::SUBPROTOCOL.parse().unwrap(),
    );
    let stream = std::net::TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(std::time::Duration::from_secs(20)))
        .unwrap();
    let (mut ws, _) = tungstenite::client(req, stream).unwrap();
    let mut tf = None;
    while tf.is_none() {
        let tungstenite::Message::Text(t) = ws.read().unwrap() else {
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
        if v["op"] == "advertise" {
            tf = v["channels"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["topic"] == "/tf")
                .cloned();
        }
    }
    let id = tf.unwrap()["id"].as_u64().unwrap();
    let sub = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": id}]});
    ws.send(tungstenite::Message::text(sub.to_string()))
        .unwrap();
    ws
}
