//! Heap allocations per servo tick, counted by a global allocator over 10⁵ ticks.
//!
//! - The servo tick (frame checks, kinematics, EZR tick, stabilizers, IK, command) and the
//!   iceoryx2 receive allocate nothing.
//! - iceoryx2 0.10 itself allocates one small block per loaned sample (`Rc::new` of the
//!   sample's shared state in `SampleMutUninit::new`, freed on send; upstream issue
//!   eclipse-iceoryx/iceoryx2#101, "Introduce `Rc` with custom allocator"), so the whole loop
//!   tick, which sends three messages, allocates exactly three blocks: pinned here, with a
//!   bare iceoryx2 send as the witness, so that any allocation of ours fails the test.
// The iceoryx2 transport and the binaries: only with the `ipc` feature.
#![cfg(feature = "ipc")]

use ezr_rt::driver::{MockDriver, MockFaults};
use ezr_rt::ipc::{DriverPorts, LoopPorts, ServoLoop};
use ezr_rt::msg::{LoopState, Services};
use ezr_rt::robot::RobotModel;
use ezr_rt::servo::{Servo, ServoConfig};
use ezr_rt::task::{Config, Scenario};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread: the tests run in parallel.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // try_with: the thread-locals may be gone while a thread shuts down.
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCS.try_with(|a| a.set(a.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations counted while `f` runs on this thread.
fn counted<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = ALLOCS.with(|a| a.get());
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCS.with(|a| a.get()) - before)
}

#[test]
fn the_servo_tick_allocates_nothing_over_a_hundred_thousand_ticks() {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Jump, &model).unwrap();
    let (mut ticks, mut running, mut allocs) = (0u64, 0u64, 0);
    while ticks < 100_000 {
        let mut s = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
        let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
        while s.state() != LoopState::Finished {
            ticks += 1;
            let f = d.next_frame(ticks * 1_000_000);
            allocs += counted(|| s.tick(f.as_ref(), true, ticks * 1_000_000)).1;
            d.apply(s.command());
            match s.state() {
                LoopState::Running => running += 1,
                LoopState::Finished => {}
                st => panic!("tick {ticks}: {st:?} {:?}", s.reason()),
            }
        }
    }
    assert!(running > 99_000, "{running} running ticks");
    assert_eq!(allocs, 0, "allocations in {ticks} servo ticks");
}

#[test]
fn a_bare_iceoryx2_send_allocates_one_block_and_a_receive_none() {
    use ezr_rt::ipc::{receive_newest, send};
    use ezr_rt::msg::SensorFrame;
    let services = Services::with_prefix(&format!("ezr_test_alloc_bare_{}", std::process::id()));
    let dp = DriverPorts::connect(&services, "bare_driver").unwrap();
    let lp = LoopPorts::connect(&services, "bare_loop").unwrap();
    let mut f = SensorFrame::default();
    send(&dp.sensors, &f); // the first send sets up the connection
    receive_newest(&lp.sensors, &mut f);
    for k in 0..1000 {
        f.sequence = k;
        let (ok, a) = counted(|| send(&dp.sensors, &f));
        assert!(ok);
        assert_eq!(a, 1, "iceoryx2 send {k}");
        let (got, a) = counted(|| receive_newest(&lp.sensors, &mut f));
        assert!(got);
        assert_eq!(a, 0, "iceoryx2 receive {k}");
    }
}

#[test]
fn a_loop_tick_allocates_only_iceoryx2s_three_sample_blocks() {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Jump, &model).unwrap();
    let services = Services::with_prefix(&format!("ezr_test_alloc_{}", std::process::id()));
    let driver_ports = DriverPorts::connect(&services, "alloc_driver").unwrap();
    let loop_ports = LoopPorts::connect(&services, "alloc_loop").unwrap();
    let servo = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
    let mut lp = ServoLoop::new(servo, loop_ports);
    // With the MCAP log on: handing entries to its writer thread allocates nothing.
    let log = std::env::temp_dir().join(format!("ezr_alloc_{}.mcap", std::process::id()));
    lp.log_to(ezr_rt::runlog::LogSink::create(&log, model.joint_names()).unwrap());
    let (mut ticks, mut running, mut jumps, mut allocs) = (0u64, 0u64, 0, 0);
    let mut now = 0u64;
    while ticks < 100_000 {
        // A fresh jump (set-up allocates; it is not a tick).
        lp.servo = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
        let mut d = MockDriver::new(&model, lp.servo.start(), MockFaults::default()).unwrap();
        jumps += 1;
        loop {
            now += 1_000_000;
            d.cycle(&driver_ports, now);
            allocs += counted(|| lp.tick_once(now)).1;
            ticks += 1;
            match lp.servo.state() {
                LoopState::Running => running += 1,
                LoopState::Finished => break,
                s => panic!("jump {jumps} tick {ticks}: {s:?} {:?}", lp.servo.reason()),
            }
        }
    }
    assert!(running > 99_000, "{running} running ticks");
    // Command, plan telemetry and status: one iceoryx2 sample block each.
    assert_eq!(allocs, 3 * ticks, "allocations in {ticks} loop ticks");
    let summary = lp.finish_log().unwrap().unwrap();
    assert_eq!(summary.written + summary.dropped, ticks);
    std::fs::remove_file(&log).ok();
}

#[test]
fn the_counter_sees_an_allocation() {
    // The instrument itself: a tick-sized Vec is counted.
    let (v, a) = counted(|| std::hint::black_box(vec![0u8; 64]));
    drop(v);
    assert_eq!(a, 1);
}

/// The IK's failure path allocates nothing: a target out of reach, solved within the tick
/// budget, ends in `IkError::JointLimit` (a joint index, not a cloned name) without a
/// single allocation; naming the joint is left to the display.
#[test]
fn the_ik_error_path_allocates_nothing() {
    use ezr_rt::control::IK_TICK_BUDGET;
    use ezr_rt::ik::{IkBudget, IkError, IkTarget, solve_within};
    use ezr_rt::kinematics::KinematicsData;
    use nalgebra::{Isometry3, UnitQuaternion, Vector3};
    let m = RobotModel::default_robot().unwrap();
    let mut d = KinematicsData::new(&m);
    let mut q = m.flexed_knees(0.5);
    let mut base = Vector3::new(0.0, 0.0, 0.8);
    let target = IkTarget {
        // Far above what straight legs reach: the knees stop at their limit.
        com: Vector3::new(0.0, 0.0, 1.6),
        base_rotation: UnitQuaternion::identity(),
        soles: [
            Isometry3::translation(0.0, 0.09, 0.0),
            Isometry3::translation(0.0, -0.09, 0.0),
        ],
    };
    for budget in [IK_TICK_BUDGET, IkBudget::OFFLINE] {
        let mut b = budget;
        let (r, allocs) = counted(|| solve_within(&m, &mut d, &target, &mut base, &mut q, &mut b));
        match budget == IkBudget::OFFLINE {
            true => assert!(matches!(r, Err(IkError::JointLimit { .. })), "{r:?}"),
            false => assert!(r.is_err(), "{r:?}"),
        }
        assert_eq!(allocs, 0, "{r:?}");
    }
}

/// Live ([`Config::live`]): the servo tick that also runs the sequencer, appends its
/// designs and balances the torso, and the gait command it takes, allocate nothing (a
/// stand, two jumps on command, a stand again, against the mock driver).
#[test]
fn a_live_servo_tick_and_its_gait_commands_allocate_nothing() {
    use ezr_core::sequencer::GaitCommand;
    let model = RobotModel::default_robot().unwrap();
    let task = Config {
        live: true,
        ..Config::for_robot(Scenario::Commands, &model).unwrap()
    };
    let mut s = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    let (mut running, mut allocs, mut flying) = (0u64, 0, 0u64);
    let jump = GaitCommand::Jump {
        flight_time: 0.12,
        count: 2,
    };
    for tick in 1..=9000u64 {
        let f = d.next_frame(tick * 1_000_000);
        if tick == 500 {
            let (r, a) = counted(|| s.gait_command(jump));
            r.unwrap();
            allocs += a;
        }
        allocs += counted(|| s.tick(f.as_ref(), true, tick * 1_000_000)).1;
        d.apply(s.command());
        // Planned flight (telemetry phase 2).
        flying += u64::from(s.plan_telemetry().phase == 2);
        match s.state() {
            LoopState::Running => running += 1,
            st => panic!(
                "tick {tick}: {st:?} {:?} {:?}",
                s.reason(),
                s.control_error()
            ),
        }
    }
    assert!(running > 8900, "{running} running ticks");
    // It jumped twice: about 0.24 s of planned flight.
    assert!((200..300).contains(&flying), "{flying} flight ticks");
    assert_eq!(allocs, 0, "allocations in 9000 live servo ticks");
}
