//! Timing of the servo loop. Run: `cargo bench --bench servo`.
//!
//! - `servo/tick_whole_chain`: one `Servo::tick` (frame checks, forward kinematics, ZMP
//!   from the wrenches, ZMP stabilizer, EZR tick, angular stabilizer, IK, command) on the
//!   jump, fed by the mock driver; `servo/planner_step` is the EZR tick alone (baseline).
//! - `roundtrip/through_loop`: a sensor frame sent, received by a thread running
//!   `ServoLoop::tick_once` (receive, tick, three sends), and its command received back;
//!   `roundtrip/through_loop_hold`: the same with the loop in its safe state, where the
//!   tick only checks the frame and holds (the loop's transport and bookkeeping without
//!   the control chain); `roundtrip/bare_pingpong`: the same two threads, the other one
//!   answering each frame with a command at once (baseline). Both threads busy-poll.
//! - After criterion, the wake-up latency of the loop's schedule (`clock_nanosleep` to an
//!   absolute deadline, then a servo tick) against a bare `clock_nanosleep` loop, 5000
//!   periods of 1 ms each, run one after the other in the same process: p50, p99, p99.9,
//!   max.
use criterion::{Criterion, criterion_group};
use ezr::rt::driver::{MockDriver, MockFaults};
use ezr::rt::ipc::{DriverPorts, LoopPorts, ServoLoop, receive_newest, send};
use ezr::rt::msg::{CommandMode, JointCommand, LoopState, SensorFrame, Services};
use ezr::rt::os;
use ezr::rt::robot::RobotModel;
use ezr::rt::servo::{Servo, ServoConfig};
use ezr::rt::task::{Config, Scenario};
use ezr::rt::timing::{Deadline, Histogram};
use std::hint::black_box;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn task() -> (RobotModel, Config) {
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Jump, &model).unwrap();
    (model, cfg)
}

fn ticks(c: &mut Criterion) {
    let (model, cfg) = task();
    let mut g = c.benchmark_group("servo");
    let mut s = Servo::new(model.clone(), cfg, ServoConfig::default()).unwrap();
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    let mut k = 0u64;
    g.bench_function("tick_whole_chain", |b| {
        b.iter(|| {
            if s.state() != LoopState::Running && k > 0 {
                s = Servo::new(model.clone(), cfg, ServoConfig::default()).unwrap();
                d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
            }
            k += 1;
            let f = d.next_frame(k * 1_000_000);
            s.tick(black_box(f.as_ref()), true, k * 1_000_000);
            d.apply(s.command());
        })
    });
    let start = ezr::rt::task::prepare(&model, &cfg).unwrap();
    let mut p = start.planner;
    g.bench_function("planner_step", |b| {
        b.iter(|| {
            if p.is_finished() {
                p = start.planner;
            }
            black_box(p.step([0.0; 2]).unwrap());
        })
    });
    g.finish();
}

#[derive(Clone, Copy, PartialEq)]
enum Responder {
    Bare,
    Loop,
    LoopHold,
}

/// A thread on `services` that answers each frame: through a `ServoLoop`, or at once.
fn responder(
    services: Services,
    how: Responder,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let (model, cfg) = task();
        let ports = LoopPorts::connect(&services, "bench_loop").unwrap();
        if how == Responder::Bare {
            let mut f = SensorFrame::default();
            let mut cmd = JointCommand::default();
            while !stop.load(Ordering::Relaxed) {
                if receive_newest(&ports.sensors, &mut f) {
                    cmd.sensor_sequence = f.sequence;
                    send(&ports.commands, &cmd);
                }
                std::hint::spin_loop();
            }
            return;
        }
        // The bench stops and starts; a pause is not a failure here.
        let fresh = || {
            let c = ServoConfig {
                stale_periods: u32::MAX,
                ..ServoConfig::default()
            };
            Servo::new(model.clone(), cfg, c).unwrap()
        };
        let mut servo = fresh();
        if how == Responder::LoopHold {
            // Start, then lose the driver: the safe state.
            let mut d = MockDriver::new(&model, servo.start(), MockFaults::default()).unwrap();
            servo.tick(d.next_frame(0).as_ref(), true, 0);
            servo.tick(None, false, 1);
            assert_eq!(servo.state(), LoopState::Safe);
        }
        let mut lp = ServoLoop::new(servo, ports);
        let mut now = 0;
        while !stop.load(Ordering::Relaxed) {
            if lp.frame_waiting() {
                now += 1_000_000;
                lp.tick_once(now);
                // A finished (or failed) jump starts again: the driver side resets its
                // mock when it sees a command that is not a tracking one.
                let ended = matches!(lp.servo.state(), LoopState::Finished | LoopState::Safe);
                if how == Responder::Loop && ended {
                    lp.servo = fresh();
                }
            }
            std::hint::spin_loop();
        }
        assert_eq!(lp.servo.status().frames_rejected, 0);
    })
}

fn roundtrip(c: &mut Criterion) {
    let (model, cfg) = task();
    let mut g = c.benchmark_group("roundtrip");
    for (name, how) in [
        ("bare_pingpong", Responder::Bare),
        ("through_loop", Responder::Loop),
        ("through_loop_hold", Responder::LoopHold),
    ] {
        let services = Services::with_prefix(&format!("ezr_bench_{name}_{}", std::process::id()));
        let dp = DriverPorts::connect(&services, "bench_driver").unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let h = responder(services, how, stop.clone());
        std::thread::sleep(std::time::Duration::from_millis(200));
        let start = ezr::rt::task::prepare(&model, &cfg).unwrap();
        let mut d = MockDriver::new(&model, &start, MockFaults::default()).unwrap();
        let mut cmd = JointCommand::default();
        let mut seq_seen = 0;
        let (mut k, mut tracked) = (0u64, 0u64);
        g.bench_function(name, |b| {
            b.iter(|| {
                // Simulated 1 kHz stamps: the loop differentiates the CoM over them.
                k += 1;
                let f = d.next_frame(k * 1_000_000).unwrap();
                send(&dp.sensors, &f);
                loop {
                    if receive_newest(&dp.commands, &mut cmd) && cmd.sensor_sequence >= f.sequence {
                        break;
                    }
                    std::hint::spin_loop();
                }
                seq_seen = cmd.sensor_sequence;
                if how != Responder::Loop || cmd.mode == CommandMode::Track as u32 {
                    tracked += 1;
                    d.apply(&cmd);
                } else {
                    d = MockDriver::new(&model, &start, MockFaults::default()).unwrap();
                }
            })
        });
        black_box(seq_seen);
        println!("{name}: {tracked} of {k} round trips answered by a tracking command");
        stop.store(true, Ordering::Relaxed);
        h.join().unwrap();
    }
    g.finish();
}

/// Wake-up latency of `n` periods of `period` ns, running `work` after each wake-up.
fn wake_latency(n: u64, period: u64, mut work: impl FnMut(u64)) -> Histogram {
    let mut h = Histogram::default();
    let mut dl = Deadline::new(os::now_ns() + period, period);
    for _ in 0..n {
        let due = dl.next();
        os::sleep_until(due);
        let woke = os::now_ns();
        h.record(woke.saturating_sub(due));
        work(woke);
        dl.after_tick(os::now_ns());
    }
    h
}

fn jitter() {
    let (model, cfg) = task();
    let n = 5000;
    let bare = wake_latency(n, 1_000_000, |_| {});
    let mut s = Servo::new(model.clone(), cfg, ServoConfig::default()).unwrap();
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    let servo = wake_latency(n, 1_000_000, |now| {
        let f = d.next_frame(now);
        s.tick(f.as_ref(), true, now);
        d.apply(s.command());
    });
    println!("wake-up latency, {n} periods of 1 ms (no real-time priority unless permitted):");
    println!("  bare clock_nanosleep loop: {}", bare.summary());
    println!("  servo loop schedule:       {}", servo.summary());
}

criterion_group!(benches, ticks, roundtrip);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    jitter();
}
