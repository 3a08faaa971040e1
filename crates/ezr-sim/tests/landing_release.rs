//! The stance leg's servos return from the landing gains to the normal ones gradually
//! (`Config::landing_release`), not in one tick.
use ezr_core::plan::Foot;
use ezr_core::planner::Sample;
use ezr_rt::robot::RobotModel;
use ezr_rt::task::landing_share;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// Regression: the stance leg's stiffness rose fivefold in one tick at `landing_time`
/// after each touchdown.
#[test]
fn the_stance_servos_stiffen_without_a_step_after_landing() {
    let cfg = Config::for_robot(Scenario::Hop, &robot("ezr_biped.toml")).unwrap();
    let (lt, rel, dt) = (cfg.landing_time, cfg.landing_release, cfg.dt);
    assert!(rel > 0.0 && lt > 0.0);
    let stance = Sample {
        support_foot: Some(Foot::Right),
        ..Sample::default()
    };
    let share = |t: f64, force: [f64; 2]| landing_share(&cfg, &stance, t, force);
    let mut last = share(0.0, [0.0; 2])[1];
    let mut k = 0;
    while (k as f64) * dt < lt + rel + 0.05 {
        let t = k as f64 * dt;
        let [left, right] = share(t, [0.0; 2]);
        // The swing leg unloaded: normal gains; a loaded one: landing gains.
        assert_eq!(left, 0.0);
        assert_eq!(share(t, [1e3, 0.0])[0], 1.0);
        if t <= lt {
            assert_eq!(right, 1.0, "{t}");
        }
        if t >= lt + rel {
            assert_eq!(right, 0.0, "{t}");
        }
        // A smoothstep's steepest slope is 1.5 over its span.
        assert!(
            (right - last).abs() <= 1.5 * dt / rel + 1e-12,
            "{t}: {last} -> {right}"
        );
        assert!(right <= last, "{t}");
        last = right;
        k += 1;
    }
    // Halfway through the release, halfway between the gains.
    let mid = cfg
        .servo
        .towards(&cfg.landing_servo, share(lt + 0.5 * rel, [0.0; 2])[1]);
    assert!((mid.kp - 0.5 * (cfg.servo.kp + cfg.landing_servo.kp)).abs() < 1e-9 * mid.kp);
    // The run releases over the servos' time constant (see `Config::landing_release` and
    // the test below).
    let run = Config::for_robot(Scenario::Run, &robot("ezr_biped.toml")).unwrap();
    assert!((run.landing_release - run.servo.kd / run.servo.kp).abs() <= 0.5 * run.dt);
    // Released at once when asked to (0 s), and never a NaN share.
    let mut at_once = cfg;
    at_once.landing_release = 0.0;
    assert_eq!(
        landing_share(&at_once, &stance, lt + 1e-9, [0.0; 2])[1],
        0.0
    );
    for t in [f64::NAN, f64::INFINITY, -1.0] {
        let s = share(t, [f64::NAN; 2]);
        assert!(s.iter().all(|v| v.is_finite()), "{t}: {s:?}");
    }
}

/// What the user relies on: the measured ZMP nearer the plan and off the sole's edges,
/// against the same control with the gains switched at once.
#[test]
fn releasing_the_landing_servos_gradually_brings_the_zmp_closer_to_the_plan() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for (sc, share) in [(Scenario::Hop, 0.8), (Scenario::Jump, 0.95)] {
            let on = Config::for_robot(sc, &m).unwrap();
            let mut off = on;
            off.landing_release = 0.0;
            let (mon, _) = simulate(&m, &on).unwrap();
            let (moff, _) = simulate(&m, &off).unwrap();
            assert!(!mon.fell && !moff.fell);
            let (a, b) = (mon.tracking, moff.tracking);
            // Measured: 0.64 and 0.63 of the error in the hop, 0.73 and 0.66 in the jump
            // (0.70 and 0.59, 0.89 and 0.91 before the angular stabilizer's integral).
            assert!(
                a.zmp_error_rms_m.unwrap() < share * b.zmp_error_rms_m.unwrap(),
                "{file} {sc:?}: {a:?} against {b:?}"
            );
            // The foot no more often at its edges. (Before the simulator conserved the
            // robot's momentum in the air, the hop's share fell from 0.5 to 0.1 % and 0.7 to
            // 0.1 % with the release; now it is 0.0 % either way.)
            assert!(
                a.tipping_fraction.unwrap() <= b.tipping_fraction.unwrap(),
                "{file} {sc:?}: {a:?} against {b:?}"
            );
        }
    }
}

/// The run's landing servos hand over to the normal ones over the servos' own time
/// constant `kd / kp` (`Config::landing_release`), not in one tick: switched at once, the
/// stiffness step on a leg with the landing's position error threw the centre of pressure
/// towards the sole's edge for a tick (the heel in most of Talos's stances). Measured, the
/// largest ZMP error against the plan after the landing windows (where the release acts):
/// 113.4 → 23.2 mm on the shipped robot, 92.4 → 17.4 on the second (over the whole run,
/// before the run started with the plan's angular momentum: 123.6 → 60.2 and 102.9 →
/// 49.2; Talos's run tipping 1.7 → 1.1 %, not checked here).
#[test]
fn the_runs_landing_servos_release_over_the_servos_time_constant() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let on = Config::for_robot(Scenario::Run, &m).unwrap();
        let tau = on.servo.kd / on.servo.kp;
        assert!(
            (on.landing_release - tau).abs() <= 0.5 * on.dt,
            "{file}: release {} s, kd / kp {tau} s",
            on.landing_release
        );
        let mut off = on;
        off.landing_release = 0.0;
        // The largest ZMP error over the loaded stance samples from the end of each
        // landing window on, where the release acts (the first landing's own error at
        // touchdown is the mid-air start's: see `the_run_starts_in_the_air_with_the_plans_
        // angular_momentum`).
        let worst = |c: &Config| {
            let (me, r) = simulate(&m, c).unwrap();
            assert!(
                !me.fell && me.flights == me.flights_planned,
                "{file}: {me:?}"
            );
            let tds: Vec<f64> = me
                .tracking
                .touchdowns
                .iter()
                .filter_map(|t| t.measured_t)
                .collect();
            let weight = m.mass * ezr_core::body::STANDARD_GRAVITY;
            r.iter()
                .filter(|x| x.support_foot.is_some())
                .filter(|x| {
                    let fz = x.measured.feet[0].force_z + x.measured.feet[1].force_z;
                    fz >= ezr_sim::tracking::TRACKED_SUPPORT_SHARE * weight
                })
                .filter(|x| {
                    tds.iter()
                        .rev()
                        .find(|&&td| td <= x.t)
                        .is_some_and(|td| x.t - td >= c.landing_time)
                })
                .filter_map(|x| {
                    let (z, zr) = (x.measured.zmp?, x.zmp_ref?);
                    Some((z[0] - zr[0]).hypot(z[1] - zr[1]))
                })
                .fold(0.0, f64::max)
        };
        let (a, b) = (worst(&on), worst(&off));
        assert!(
            a <= 0.03 && b > 3.0 * a,
            "{file}: ZMP error max {a} m, {b} m switched at once"
        );
    }
}
