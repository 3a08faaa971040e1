//! Commanded gaits in physics, from standing on the floor: the shipped example timeline
//! (stand 1 s, run at 1.0 m/s, at 4 s at 1.5 m/s turning left at 0.3 rad/s, at 8 s stop,
//! at 11.5 s jump twice on one leg; its speeds and flight times scaled by `√λ`, its yaw
//! rate by `1/√λ`, on the second robot) on both shipped robots, checked from the measured
//! motion, planned ahead and sent live ([`Config::live`]): no fall, each run command's
//! steady strides within 10 % of its speed as the robot's bounds clamp it (the example's
//! 1.5 m/s to 1.4 m/s · √λ), the
//! turn's measured path heading change within 10 % of the commanded (measured 0.68 rad for
//! 0.76 on the shipped robot, 0.93 for 0.92 on the second; live 0.68 for 0.67 and 0.85 for 0.84), the stop settled, the jump's
//! two flights measured within 10 % of the commanded flight time, ending standing on both
//! feet, the CoM (of the whole timeline and of each run command) and the touchdowns
//! tracked as the tracking issue asks of a run (CoM RMS ≤ 10 mm, foot placement ≤ 2 cm),
//! and the jump command's span (from standing to standing) as it asks of a jump (ZMP RMS
//! ≤ 10 mm, tipping ≤ 1 %, CoM RMS ≤ 5 mm, placement ≤ 2 cm; measured 9.5 mm, 0.1 %, 3.6
//! mm on the shipped robot, 7.5, 0.2 %, 2.9 on the second; live 6.5 and 6.3 mm). Not
//! checked here because they do not hold yet: the run's ZMP RMS ≤ 20 mm and tipping ≤ 1 %
//! (measured over the whole timeline's support and stand samples 16.6 mm / 1.5 % on the
//! shipped robot, 13.1 mm / 1.5 % on the second; the turning span 24.2 mm / 2.9 %, the
//! stop's 25.2 mm / 4.2 %). Tipping swings with small changes upstream (the jump's span
//! read 0.8 to 7.1 % over versions and robots before the stands' load split). Per
//! stance on the shipped robot the ZMP error RMS grows with the speed: 16-24 mm up to
//! 1.0 m/s, 26-36 mm at 1.45 m/s, 11-18 mm while decelerating, 54 mm in the landing
//! stance; the fixed run at 1.45 m/s (`ezr-sim run --stride-length 0.406`) reads 24.2 mm
//! and 1.3 % too, against 13 mm at its 1.07 m/s: the control at that speed, not the
//! sequencer's designs.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn check(model: &RobotModel, live: bool) {
    let cfg = Config {
        live,
        ..Config::for_robot(Scenario::Commands, model).unwrap()
    };
    let (m, records) = simulate(model, &cfg).unwrap();
    let name = &format!("{} (live {live})", model.name);
    let bounds = ezr_rt::task::sequencer_params(&cfg);
    assert!(!m.fell, "{name}: {:?}", m.stop_reason);
    // It started standing on both feet, at rest (no velocity injected).
    let first = &records[0];
    assert_eq!(first.phase, Some(ezr_core::plan::PhaseLabel::Stand));
    assert!(first.measured.feet.iter().all(|f| f.force_z > 0.0));
    assert!(m.ended_standing, "{name}: did not end standing");
    assert_eq!(m.command_results.len(), 5);
    let turns = m
        .command_results
        .iter()
        .filter(|c| c.yaw_rate != 0.0)
        .count();
    assert_eq!(turns, 1, "{name}: the example turns once");
    // The telemetry's planned heading (what a lateral speed is measured across) is the
    // plan's: standing at the end, the planned feet side by side across it, turned left.
    let last = records.last().unwrap();
    let (l, r) = (last.feet_ref[0], last.feet_ref[1]);
    let across = (l[1] - r[1]).atan2(l[0] - r[0]) - std::f64::consts::FRAC_PI_2;
    assert!(
        ezr_core::heading::wrap(across - last.heading).abs() < 1e-6 && last.heading > 0.5,
        "{name}: heading {} against the feet's {across}",
        last.heading
    );
    for c in &m.command_results {
        match c.gait {
            "run" => {
                // Measured against the command as the robot's bounds clamp it: the
                // example's 1.5 m/s (scaled) is beyond the 1.4 m/s (scaled) it follows.
                let speed = c.speed.min(bounds.max_speed);
                let yaw = c.yaw_rate.min(bounds.max_turn_acceleration / speed);
                assert!(
                    (c.target.0 - speed).abs() < 1e-9 && (c.target.1 - yaw).abs() < 1e-9,
                    "{name}: {c:?}"
                );
                let v = c.measured_speed_mps.unwrap_or(0.0);
                assert!((v - speed).abs() <= 0.1 * speed, "{name}: {c:?}");
                if c.yaw_rate != 0.0 {
                    // The measured path turned as commanded over the steady strides.
                    let (m, w) = (c.measured_heading_change_rad, c.heading_change_rad);
                    let (m, w) = (m.unwrap(), w.unwrap());
                    assert!(
                        w.abs() > 0.3 && (m - w).abs() <= 0.1 * w.abs(),
                        "{name}: {c:?}"
                    );
                }
                assert!(c.transition_s.is_some(), "{name}: {c:?}");
                let com = c.tracking.com_error_rms_m.unwrap();
                assert!(com <= 0.010, "{name}: {c:?}");
            }
            "jump" => {
                assert_eq!(c.flights, c.count as usize, "{name}: {c:?}");
                let tf = c.measured_flight_time_s.unwrap();
                assert!(
                    (tf - c.flight_time).abs() <= 0.1 * c.flight_time,
                    "{name}: {c:?}"
                );
                assert!(c.transition_s.is_some(), "{name}: {c:?}");
                // The tracking issue's jump targets over the command's span (from standing
                // to standing: the shift onto one foot, the balance, both jumps).
                let t = &c.tracking;
                assert!(t.zmp_error_rms_m.unwrap() <= 0.010, "{name}: {t:?}");
                assert!(t.tipping_fraction.unwrap() <= 0.01, "{name}: {t:?}");
                assert!(t.com_error_rms_m.unwrap() <= 0.005, "{name}: {t:?}");
                assert!(
                    t.touchdown_placement_error_max_m.unwrap() <= 0.02,
                    "{name}: {t:?}"
                );
            }
            _ => assert!(c.transition_s.is_some(), "{name}: {c:?}"),
        }
    }
    let t = &m.tracking;
    assert!(t.com_error_rms_m.unwrap() <= 0.010, "{name}: {t:?}");
    assert!(
        t.touchdown_placement_error_max_m.unwrap() <= 0.02,
        "{name}: {t:?}"
    );
    assert_eq!(t.touchdowns_missed, 0, "{name}");
    assert!(m.flights >= 25, "{name}: {} flights", m.flights);
}

#[test]
fn the_example_timeline_runs_from_standing_to_standing_on_the_shipped_robot() {
    check(&RobotModel::default_robot().unwrap(), false);
}

#[test]
fn the_example_timeline_runs_from_standing_to_standing_on_the_second_robot() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ezr_small.toml");
    check(&RobotModel::from_role_file(&path).unwrap(), false);
}

/// The same timeline live ([`Config::live`]): each command reaches the servo at its time,
/// the sequencer designs the gait as they arrive (no plan before the first tick), the
/// torso balanced tick by tick: the same checks.
#[test]
fn the_example_timeline_sent_live_runs_from_standing_to_standing_on_the_shipped_robot() {
    check(&RobotModel::default_robot().unwrap(), true);
}

#[test]
fn the_example_timeline_sent_live_runs_from_standing_to_standing_on_the_second_robot() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ezr_small.toml");
    check(&RobotModel::from_role_file(&path).unwrap(), true);
}

/// Hops commanded from standing (four 0.12 s hops on one leg, then standing again) on the
/// shipped robot: no fall, the four flights measured within 10 % of the commanded time,
/// ended standing, and over the hops' span (stands included) the tracking issue's hop
/// targets: ZMP error RMS at most 10 mm, tipping at most 1 %, CoM error RMS at most 5 mm,
/// placement at most 2 cm (measured 9.7 mm, 0.1 %, 3.4 mm, 0.13 cm; before the stands'
/// load split 21.5 mm, 2.3 %, 7.5 mm).
#[test]
fn hops_on_command_from_standing_on_the_shipped_robot() {
    use ezr_core::sequencer::{CommandTimeline, GaitCommand};
    let model = RobotModel::default_robot().unwrap();
    let mut cfg = Config::for_robot(Scenario::Commands, &model).unwrap();
    let mut t = CommandTimeline::new();
    t.push(0.0, GaitCommand::Stand).unwrap();
    t.push(
        0.5,
        GaitCommand::Hop {
            flight_time: 0.12,
            count: 4,
        },
    )
    .unwrap();
    cfg.commands = t;
    let (m, _) = simulate(&model, &cfg).unwrap();
    assert!(!m.fell, "{:?}", m.stop_reason);
    assert!(m.ended_standing);
    let hop = &m.command_results[1];
    assert_eq!((hop.gait, hop.flights), ("hop", 4), "{hop:?}");
    let tf = hop.measured_flight_time_s.unwrap();
    assert!((tf - 0.12).abs() <= 0.012, "{hop:?}");
    let t = &hop.tracking;
    assert!(t.zmp_error_rms_m.unwrap() <= 0.010, "{t:?}");
    assert!(t.tipping_fraction.unwrap() <= 0.01, "{t:?}");
    assert!(t.com_error_rms_m.unwrap() <= 0.005, "{t:?}");
    assert!(t.touchdown_placement_error_max_m.unwrap() <= 0.02, "{t:?}");
}

/// The shipped robot's commands task: stand, at `t` run at `speed` (m/s) turning at
/// `yaw_rate` (rad/s), stand again at `stop` (s).
fn run_and_stop((t, speed, yaw_rate): (f64, f64, f64), stop: f64) -> (RobotModel, Config) {
    use ezr_core::sequencer::{CommandTimeline, GaitCommand};
    let model = RobotModel::default_robot().unwrap();
    let mut cfg = Config::for_robot(Scenario::Commands, &model).unwrap();
    let mut tl = CommandTimeline::new();
    tl.push(0.0, GaitCommand::Stand).unwrap();
    tl.push(
        t,
        GaitCommand::Run {
            speed,
            yaw_rate,
            lateral_speed: 0.0,
        },
    )
    .unwrap();
    tl.push(stop, GaitCommand::Stand).unwrap();
    cfg.commands = tl;
    (model, cfg)
}

/// Drifting sideways on command (`GaitCommand::Run`'s `lateral_speed`), from standing and
/// back: stand, at 1 s run at 1.0 m/s drifting 0.06 m/s to the left, at 5 s 0.06 m/s to
/// the right, at 8.5 s stop; on both shipped robots, planned ahead and live. No fall,
/// ending standing; each drifting command's steady strides (from the first gait cycle
/// within 10 % of the target lateral speed) drift within 10 % of it, measured across the
/// plan's heading (planned ahead, 0.065 m/s for 0.06 on both robots: the lift-off
/// placement follows the robot's lateral lift-off velocity, 8 % above the design's; the
/// design alone drifts at 0.0598), at the forward speed within 10 %, with no turn, and the
/// CoM tracked as the tracking issue asks of a run (RMS ≤ 10 mm).
#[test]
fn it_drifts_sideways_on_command_and_stops_standing_on_both_robots() {
    use ezr_core::sequencer::{CommandTimeline, GaitCommand};
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(file);
        let model = RobotModel::from_role_file(&path).unwrap();
        let mut cfg = Config::for_robot(Scenario::Commands, &model).unwrap();
        let run = |u: f64| GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: u,
        };
        let mut tl = CommandTimeline::new();
        for (t, c) in [
            (0.0, GaitCommand::Stand),
            (1.0, run(0.06)),
            (5.0, run(-0.06)),
            (8.5, GaitCommand::Stand),
        ] {
            tl.push(t, c).unwrap();
        }
        cfg.commands = tl;
        let bound = ezr_rt::task::sequencer_params(&cfg).lateral_speed_bound();
        assert!(bound > 0.06, "{file}: bound {bound}");
        for live in [false, true] {
            let cfg = Config { live, ..cfg };
            let (m, _) = simulate(&model, &cfg).unwrap();
            let name = format!("{file} (live {live})");
            assert!(!m.fell && m.ended_standing, "{name}: {:?}", m.stop_reason);
            for c in &m.command_results[1..3] {
                assert_eq!(c.target_lateral_speed, c.lateral_speed, "{name}: {c:?}");
                let u = c.measured_lateral_speed_mps.expect("drift reached");
                assert!((u - c.lateral_speed).abs() <= 0.1 * 0.06, "{name}: {c:?}");
                let v = c.measured_speed_mps.unwrap();
                assert!((v - 1.0).abs() <= 0.1, "{name}: {c:?}");
                // (Over two gait cycles or more: the first command's window after its
                // 3.3 s transition, forward speed and drift, is shorter.)
                if let Some(turned) = c.measured_heading_change_rad {
                    assert!(turned.abs() < 0.02, "{name}: {c:?}");
                }
                assert!(
                    c.tracking.com_error_rms_m.unwrap() <= 0.010,
                    "{name}: {c:?}"
                );
            }
        }
    }
}

/// A command beyond what the robot was measured to follow (2.0 m/s turning at 0.6 rad/s on
/// the shipped robot, which falls at 1.5 m/s turning 0.3 rad/s with the torso balanced
/// tick by tick, or at 0.56 m/s²) is clamped to the robot's bounds, 1.4 m/s and 0.45 m/s²
/// (0.32 rad/s at that speed), and the robot runs, turns at the clamped rate and stops
/// standing: a command that is not feasible is clamped, never a fall.
#[test]
fn a_command_beyond_the_robots_bounds_is_clamped_not_a_fall() {
    let (model, cfg) = run_and_stop((1.0, 2.0, 0.6), 10.0);
    let (m, _) = simulate(&model, &cfg).unwrap();
    assert!(!m.fell, "{:?}", m.stop_reason);
    assert!(m.ended_standing);
    let run = &m.command_results[1];
    // Measured against the clamped command: 1.4 m/s (within 10 %), turning 0.45/1.4 rad/s.
    assert!(
        (run.target.0 - 1.4).abs() < 1e-9 && (run.target.1 - 0.45 / 1.4).abs() < 1e-9,
        "{run:?}"
    );
    let v = run.measured_speed_mps.unwrap_or(0.0);
    assert!((v - 1.4).abs() <= 0.14, "{run:?}");
    let (turned, want) = (run.measured_heading_change_rad, run.heading_change_rad);
    let (turned, want) = (turned.unwrap(), want.unwrap());
    assert!(want > 0.3 && (turned - want).abs() <= 0.1 * want, "{run:?}");
}

/// Live, the plan rolls: a 30 s run (about 100 strides, over 200 phases) does not fit a
/// plan made ahead (its capacity: `ezr_rt::task::PLAN_PHASES`, a typed error before the
/// first tick), and sent live it runs, holds its speed and stops standing.
#[test]
fn a_live_run_longer_than_any_plan_made_ahead_runs_and_stops_standing() {
    let (model, mut cfg) = run_and_stop((0.5, 1.0, 0.0), 30.0);
    let ahead = simulate(&model, &cfg).unwrap_err().to_string();
    assert!(ahead.contains("phases"), "{ahead}");
    cfg.live = true;
    let (m, _) = simulate(&model, &cfg).unwrap();
    assert!(!m.fell, "{:?}", m.stop_reason);
    assert!(m.ended_standing);
    assert!(m.flights > 90, "{} flights", m.flights);
    let run = &m.command_results[1];
    let v = run.measured_speed_mps.unwrap_or(0.0);
    assert!((v - 1.0).abs() <= 0.1, "{run:?}");
}

/// The stand's load split (`ControlGains::stand_split`): before the commanded jump's
/// balance lifts a foot, the stand has handed that foot's load to the other. Without it the
/// servos' postures kept a fifth of the weight on the foot to be lifted (126 N of 545 on
/// the shipped robot), and once it lifted the other sole's edge carried the weight for
/// 70 ms: the jump's span read 20.8 mm ZMP error RMS, 1.0 % tipping, 7.5 mm CoM error RMS
/// (9.5 mm, 0.1 %, 3.6 mm with it).
#[test]
fn the_stand_unloads_the_foot_the_jump_lifts_before_it_lifts_it() {
    use ezr_core::plan::PhaseLabel;
    let model = RobotModel::default_robot().unwrap();
    let on = Config::for_robot(Scenario::Commands, &model).unwrap();
    assert!(on.control.stand_split.time_constant > 0.0);
    let mut off = on;
    off.control.stand_split.time_constant = 0.0;
    // The load on the foot the balance lifts, at the stand's last tick before it, N, and
    // the jump command's span's ZMP error RMS, m.
    let run = |c: &Config| {
        let (m, r) = simulate(&model, c).unwrap();
        assert!(!m.fell && m.ended_standing, "{:?}", m.stop_reason);
        let k = r
            .windows(2)
            .position(|w| {
                w[0].phase == Some(PhaseLabel::Stand)
                    && w[1].phase == Some(PhaseLabel::Support)
                    && w[1].t > 11.5
            })
            .unwrap();
        let lifted = r[k + 1].support_foot.unwrap().other().index();
        let jump = m.command_results.iter().find(|c| c.gait == "jump").unwrap();
        (
            r[k].measured.feet[lifted].force_z,
            jump.tracking.zmp_error_rms_m.unwrap(),
        )
    };
    let weight = model.mass * ezr_core::body::STANDARD_GRAVITY;
    let ((f_on, z_on), (f_off, z_off)) = (run(&on), run(&off));
    assert!(f_on < 0.02 * weight, "{f_on} N on the lifted foot");
    assert!(
        f_off > 0.15 * weight,
        "{f_off} N on the lifted foot without the split"
    );
    assert!(z_on <= 0.010 && z_off > 0.015, "{z_on} m against {z_off} m");
}
