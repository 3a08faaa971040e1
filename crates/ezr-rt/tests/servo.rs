//! The servo tick's safety state machine, driven in lockstep by the mock driver (no
//! transport, no clock): each failure of the issue, and the ticks it takes to be caught.

use ezr_rt::driver::{MockDriver, MockFaults};
use ezr_rt::msg::{CommandMode, INTERFACE_VERSION, LoopState, SafeReason, SensorFrame};
use ezr_rt::robot::RobotModel;
use ezr_rt::servo::{FrameFault, Servo, ServoConfig};
use ezr_rt::task::{Config, Scenario};

const MS: u64 = 1_000_000;

fn servo(cfg: ServoConfig) -> (RobotModel, Servo) {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Jump, &model).unwrap();
    let s = Servo::new(model.clone(), task, cfg).unwrap();
    (model, s)
}

/// Run `ticks` lockstep ticks; returns the tick (1-based) at which the loop went safe.
fn run(s: &mut Servo, d: &mut MockDriver, ticks: u64) -> Option<u64> {
    for k in 1..=ticks {
        // The mock as the servo's driver link: its next frame in, the command and the plan
        // (whose stance foot it loads) out.
        s.cycle(d, k * MS);
        if s.state() == LoopState::Safe {
            return Some(k);
        }
    }
    None
}

#[test]
fn the_mock_driver_runs_the_whole_jump_in_lockstep() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    assert_eq!(run(&mut s, &mut d, 7000), None, "{:?}", s.control_error());
    assert_eq!(s.state(), LoopState::Finished);
    assert!(s.completed());
    assert_eq!(s.status().frames_rejected, 0);
    assert!(
        (s.status().plan_time - 5.8).abs() < 0.01,
        "{}",
        s.status().plan_time
    );
}

/// Every gait on both shipped robots runs to its end against the mock driver, which loads
/// the planned stance foot (one that always loaded the right foot sent the run's IK into
/// 200-280 iterations a tick, and the loop safe).
#[test]
fn the_mock_driver_runs_every_gait_on_both_robots_to_the_end() {
    let robots = [
        RobotModel::default_robot().unwrap(),
        RobotModel::from_role_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/ezr_small.toml"
        )))
        .unwrap(),
    ];
    for model in &robots {
        for sc in [Scenario::Jump, Scenario::Hop, Scenario::Run] {
            let task = Config::for_robot(sc, model).unwrap();
            let mut s = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
            let mut d = MockDriver::new(model, s.start(), MockFaults::default()).unwrap();
            let mut k = 0;
            while s.state() != LoopState::Finished && s.state() != LoopState::Safe && k < 7000 {
                k += 1;
                s.cycle(&mut d, k * MS);
            }
            assert_eq!(
                s.state(),
                LoopState::Finished,
                "{sc:?}: {:?}",
                s.control_error()
            );
            assert!(s.completed());
        }
    }
}

#[test]
fn stale_data_goes_safe_after_the_configured_periods_and_holds_the_posture() {
    for stale in [1, 3, 7] {
        let (model, mut s) = servo(ServoConfig {
            stale_periods: stale,
            ..ServoConfig::default()
        });
        let mut d = MockDriver::new(
            &model,
            s.start(),
            MockFaults {
                stop_after: Some(400),
                ..MockFaults::default()
            },
        )
        .unwrap();
        let mut last_sent = None;
        let mut at = None;
        for k in 1..=1000 {
            let f = d.next_frame(k * MS);
            last_sent = f.or(last_sent);
            s.tick(f.as_ref(), true, k * MS);
            d.apply(s.command());
            if s.state() == LoopState::Safe {
                at = Some(k);
                break;
            }
        }
        let (at, last_sent) = (at.expect("went safe"), last_sent.unwrap());
        // Frames 1..=400 came in ticks 1..=400; ticks 401.. have none.
        assert_eq!(at, 400 + u64::from(stale), "stale_periods {stale}");
        assert_eq!(last_sent.sequence, 400);
        assert_eq!(s.reason(), SafeReason::Stale);
        let c = s.command();
        assert_eq!(c.mode, CommandMode::Hold as u32);
        // The hold is the last measured posture, at rest, with the soft landing gains.
        let n = model.nq;
        assert_eq!(&c.q_ref[..n], &last_sent.q[..n]);
        assert!(c.qd_ref.iter().all(|v| *v == 0.0));
        let soft = s.task().landing_servo;
        assert!(c.kp[..n].iter().all(|k| *k == soft.kp));
        assert!(c.kd[..n].iter().all(|k| *k == soft.kd));
        // Latched: frames that come back do not resume the plan.
        let mut f = SensorFrame {
            sequence: 10_000,
            ..last_sent
        };
        f.q[0] += 1e-3;
        s.tick(Some(&f), true, 2000 * MS);
        assert_eq!(s.state(), LoopState::Safe);
    }
}

#[test]
fn a_dead_driver_is_caught_at_the_first_tick_without_a_frame() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    assert_eq!(run(&mut s, &mut d, 300), None);
    s.tick(None, false, 301 * MS);
    assert_eq!(s.state(), LoopState::Safe);
    assert_eq!(s.reason(), SafeReason::DriverDead);
}

#[test]
fn non_finite_frames_are_rejected_counted_and_go_safe_past_the_limit() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(
        &model,
        s.start(),
        MockFaults {
            nan_after: Some(500),
            ..MockFaults::default()
        },
    )
    .unwrap();
    let at = run(&mut s, &mut d, 1000).expect("went safe");
    assert_eq!(at, 503, "three rejected frames, the third one trips");
    assert_eq!(s.reason(), SafeReason::Rejected);
    assert_eq!(s.last_fault(), Some(FrameFault::NonFinite));
    assert_eq!(s.status().frames_rejected, 3);
    assert_eq!(s.status().frames_received, 500);
    // The command never carries the NaN.
    assert!(s.command().q_ref.iter().all(|v| v.is_finite()));
}

#[test]
fn a_single_bad_frame_is_rejected_without_going_safe() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    assert_eq!(run(&mut s, &mut d, 200), None);
    let mut bad = d.next_frame(201 * MS).unwrap();
    bad.foot_wrench[1][2] = f64::INFINITY;
    s.tick(Some(&bad), true, 201 * MS);
    assert_eq!(s.status().frames_rejected, 1);
    assert_eq!(run(&mut s, &mut d, 300), None);
    assert_eq!(s.state(), LoopState::Running);
}

#[test]
fn frozen_values_count_as_rejected_after_the_frozen_run() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(
        &model,
        s.start(),
        MockFaults {
            freeze_after: Some(300),
            ..MockFaults::default()
        },
    )
    .unwrap();
    let at = run(&mut s, &mut d, 1000).expect("went safe");
    // Frame 301 (mock index 300) is the first to repeat frame 301's values; repeats are
    // counted from frame 302 on, the 20th repeat (frame 321) is the first rejected and
    // the 3rd rejected one (frame 323) trips.
    assert_eq!(at, 323, "tick {at}");
    assert_eq!(s.last_fault(), Some(FrameFault::Frozen));
    assert_eq!(s.reason(), SafeReason::Rejected);
}

#[test]
fn a_frame_of_another_interface_version_or_joint_count_is_rejected() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(
        &model,
        s.start(),
        MockFaults {
            version: Some(INTERFACE_VERSION + 1),
            ..MockFaults::default()
        },
    )
    .unwrap();
    assert_eq!(
        run(&mut s, &mut d, 50),
        None,
        "no safe state before the start"
    );
    assert_eq!(s.state(), LoopState::Waiting);
    assert_eq!(s.last_fault(), Some(FrameFault::Version));
    assert_eq!(s.status().frames_rejected, 50);
    let (_, mut s) = servo(ServoConfig::default());
    let mut f = *d.last_frame();
    f.version = INTERFACE_VERSION;
    f.joint_count = 11;
    s.tick(Some(&f), true, MS);
    assert_eq!(s.last_fault(), Some(FrameFault::JointCount));
}

#[test]
fn the_plan_waits_for_a_frame_at_the_start_posture() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    let mut f = d.next_frame(MS).unwrap();
    f.q[3] += 0.2; // a knee 0.2 rad off
    s.tick(Some(&f), true, MS);
    assert_eq!(s.state(), LoopState::Waiting);
    assert_eq!(s.command().mode, CommandMode::Off as u32);
    assert_eq!(s.status().plan_time, 0.0);
    // Without frames, a waiting loop stays waiting (no driver yet is not a failure).
    for k in 2..100 {
        s.tick(None, true, k * MS);
    }
    assert_eq!(s.state(), LoopState::Waiting);
    assert_eq!(run(&mut s, &mut d, 10), None);
    assert_eq!(s.state(), LoopState::Running);
}

#[test]
fn consecutive_missed_deadlines_go_safe_isolated_ones_do_not() {
    let (model, mut s) = servo(ServoConfig::default());
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    assert_eq!(run(&mut s, &mut d, 100), None);
    // Nine misses in a row, then an on-time tick, repeatedly: never safe.
    for _ in 0..5 {
        for _ in 0..9 {
            s.note_misses(2);
        }
        s.note_misses(0);
    }
    assert_eq!(s.state(), LoopState::Running);
    assert_eq!(s.status().deadline_misses, 90);
    for _ in 0..10 {
        s.note_misses(1);
    }
    assert_eq!(s.state(), LoopState::Safe);
    assert_eq!(s.reason(), SafeReason::Overruns);
}

#[test]
fn the_servo_refuses_bad_settings_by_name() {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Jump, &model).unwrap();
    let e = Servo::new(
        model.clone(),
        task,
        ServoConfig {
            stale_periods: 0,
            ..ServoConfig::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("stale_periods"), "{e}");
    let e = Servo::new(
        model,
        task,
        ServoConfig {
            start_tolerance: f64::NAN,
            ..ServoConfig::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("start_tolerance"), "{e}");
}

#[test]
fn missed_deadlines_before_the_start_are_counted_but_do_not_go_safe() {
    let (_, mut s) = servo(ServoConfig::default());
    for k in 1..=50 {
        s.tick(None, true, k * MS);
        s.note_misses(3);
    }
    assert_eq!(s.state(), LoopState::Waiting);
    assert_eq!(s.status().deadline_misses, 150);
}

/// The mock driver loads both feet with half the weight each while the plan stands (a
/// command timeline starts standing), one foot in support, none in flight.
#[test]
fn the_mock_driver_loads_both_feet_in_a_planned_stand() {
    let model = RobotModel::default_robot().unwrap();
    let task = Config::for_robot(Scenario::Commands, &model).unwrap();
    let s = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
    let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
    let weight = model.mass * ezr_core::body::STANDARD_GRAVITY;
    let f = d.next_frame(0).unwrap();
    for w in f.foot_wrench {
        assert!((w[2] - 0.5 * weight).abs() < 0.01, "{:?}", f.foot_wrench);
    }
    let mut plan = ezr_rt::msg::PlanTelemetry {
        phase: 1,
        support_foot: 1,
        ..Default::default()
    };
    d.note_plan(&plan);
    let f = d.next_frame(MS).unwrap();
    assert!(f.foot_wrench[0][2] == 0.0 && (f.foot_wrench[1][2] - weight).abs() < 0.01);
    plan.phase = 3;
    d.note_plan(&plan);
    let f = d.next_frame(2 * MS).unwrap();
    assert!(
        f.foot_wrench
            .iter()
            .all(|w| (w[2] - 0.5 * weight).abs() < 0.01)
    );
    plan.phase = 2;
    d.note_plan(&plan);
    assert!(
        d.next_frame(3 * MS)
            .unwrap()
            .foot_wrench
            .iter()
            .all(|w| w[2] == 0.0)
    );
}
