//! Live commanded gaits ([`ezr_rt::commanded`]): the rolling plan the sequencer feeds while
//! it runs against the plan made ahead from the same commands, and the gait command
//! message.
use ezr_core::sequencer::{CommandTimeline, GaitCommand, Sequencer, plan_timeline};
use ezr_core::{Planner, RigidBody};
use ezr_rt::commanded::{CommandedGait, planner_of};
use ezr_rt::msg::{GaitCommandMsg, GaitKind, GaitMessageError, INTERFACE_VERSION};
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{Config, PLAN_PHASES, Scenario, example_timeline, sequencer_params};
use nalgebra::Vector3;

/// Fed live (each command at its time, the sequencer `lead` ticks ahead), the planner runs
/// exactly the plan `plan_timeline` makes ahead with every command `lead` ticks later: the
/// same samples to the bit, tick by tick, over the whole example timeline (stand, run,
/// speed change and turn, stop, two jumps). Open loop: nothing moves the footholds.
#[test]
fn a_live_fed_plan_is_the_plan_made_ahead_with_the_commands_lead_ticks_later() {
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Commands, &model).unwrap();
    let params = sequencer_params(&cfg);
    let body = RigidBody::point_mass(model.mass, ezr_core::body::STANDARD_GRAVITY).unwrap();
    let seq = Sequencer::new(body, params).unwrap();
    let mut live = planner_of::<PLAN_PHASES>(&seq).unwrap();
    let mut nominal = live;
    let q = vec![0.0; model.nq];
    let mut gait = CommandedGait::new(&model, seq, Vector3::zeros(), &q, None, None);
    gait.prime(&model, &mut live, &mut nominal).unwrap();
    let lead = gait.lead();
    let dt = params.dt;
    // A quarter of the longest flight (the jump's longest, 0.2 s) and a tick.
    assert_eq!(lead, 51);
    let mut later = CommandTimeline::new();
    for (t, c) in example_timeline().commands() {
        later.push(t + lead as f64 * dt, *c).unwrap();
    }
    let duration = cfg.commands_duration() + lead as f64 * dt;
    let whole = plan_timeline::<PLAN_PHASES, 64>(body, params, &later, duration).unwrap();
    let mut ahead = Planner::new(body, whole).unwrap();
    let mut timeline = example_timeline();
    let mut ticks = 0u64;
    // Up to the plan's last phase (made ahead it ends there; live, a stand follows).
    while ahead.phase_index() + 1 < ahead.plan().len() {
        let t = ticks as f64 * dt;
        if let Some(c) = timeline.due(t + 0.5 * dt) {
            gait.command(c).unwrap();
        }
        gait.feed(&model, &mut live, &mut nominal).unwrap();
        let a = *live.advance([0.0; 2]).unwrap();
        let b = *ahead.advance([0.0; 2]).unwrap();
        assert_eq!((a.tick, a.phase_index), (b.tick, b.phase_index));
        assert_eq!(a.com, b.com, "tick {ticks}");
        assert_eq!(
            (a.feet, a.zmp, a.heading),
            (b.feet, b.zmp, b.heading),
            "tick {ticks}"
        );
        // The uncorrected copy runs the same plan.
        assert_eq!(nominal.plan().len(), live.plan().len());
        ticks += 1;
    }
    // The whole timeline: about 20 s, the jumps included.
    assert!(ticks > 15_000, "{ticks}");
    // Its command is the last one, and it is done with it once settled.
    assert!(gait.at_rest(), "{:?}", gait.status());
}

/// A foothold shift noted by the control moves every phase designed after it.
#[test]
fn phases_designed_after_a_shift_land_moved_by_it() {
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Commands, &model).unwrap();
    let params = sequencer_params(&cfg);
    let body = RigidBody::point_mass(model.mass, ezr_core::body::STANDARD_GRAVITY).unwrap();
    let build = || {
        let seq = Sequencer::new(body, params).unwrap();
        let p = planner_of::<PLAN_PHASES>(&seq).unwrap();
        let q = vec![0.0; model.nq];
        (
            CommandedGait::new(&model, seq, Vector3::zeros(), &q, None, None),
            p,
        )
    };
    let (mut a, mut pa) = build();
    let (mut b, mut pb) = build();
    let (mut na, mut nb) = (pa, pb);
    a.prime(&model, &mut pa, &mut na).unwrap();
    b.prime(&model, &mut pb, &mut nb).unwrap();
    let d = [0.02, -0.01];
    let from = pb.plan().len();
    b.note_shift(d);
    let run = GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    };
    a.command(run).unwrap();
    b.command(run).unwrap();
    for _ in 0..3000 {
        a.feed(&model, &mut pa, &mut na).unwrap();
        b.feed(&model, &mut pb, &mut nb).unwrap();
        pa.advance([0.0; 2]).unwrap();
        pb.advance([0.0; 2]).unwrap();
    }
    let mut checked = 0;
    for i in from..pb.plan().len() {
        let (Some(x), Some(y)) = (pa.plan().phase(i), pb.plan().phase(i)) else {
            continue;
        };
        assert_eq!(x.translated(d), *y, "phase {i}");
        checked += 1;
    }
    assert!(checked >= 2, "{checked}");
}

#[test]
fn a_gait_command_message_carries_every_command_and_refuses_what_it_cannot_carry() {
    for c in [
        GaitCommand::Stand,
        GaitCommand::Run {
            speed: 1.2,
            yaw_rate: -0.3,
            lateral_speed: 0.0,
        },
        GaitCommand::Run {
            speed: 0.8,
            yaw_rate: 0.0,
            lateral_speed: -0.05,
        },
        GaitCommand::Jump {
            flight_time: 0.12,
            count: 2,
        },
        GaitCommand::Hop {
            flight_time: 0.1,
            count: 4,
        },
    ] {
        let m = GaitCommandMsg::of(&c);
        assert_eq!(m.version, INTERFACE_VERSION);
        assert_eq!(m.command(), Ok(c));
    }
    let m = GaitCommandMsg::of(&GaitCommand::Stand);
    assert_eq!(m.gait, GaitKind::Stand as u32);
    let bad = GaitCommandMsg { gait: 7, ..m };
    assert_eq!(bad.command(), Err(GaitMessageError::Gait { got: 7 }));
    assert!(
        bad.command()
            .unwrap_err()
            .to_string()
            .contains("allowed 0 (stand)")
    );
    let old = GaitCommandMsg { version: 3, ..m };
    assert_eq!(old.command(), Err(GaitMessageError::Version { got: 3 }));
}
