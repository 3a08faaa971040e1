//! The foot torque control (`ControlGains::foot`) in physics: the measured centre of
//! pressure follows the ZMP the control commands, and the robot follows its plan closer.
use ezr_core::plan::PhaseLabel;
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Record, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// RMS of the measured ZMP against the commanded one (world, m) over the loaded support
/// samples after each landing window (`after`, s), recomputed from the records. The
/// command is about the real stance sole (where the control puts it), not the foothold.
fn cop_error(r: &[Record], weight: f64, after: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    let mut since = f64::INFINITY;
    for (k, x) in r.iter().enumerate() {
        let support = x.phase == Some(PhaseLabel::Support);
        if support && k > 0 && r[k - 1].phase == Some(PhaseLabel::Flight) {
            since = 0.0;
        }
        let fz = x.measured.feet[0].force_z + x.measured.feet[1].force_z;
        let loaded = support && since >= after && fz >= 0.2 * weight;
        if let (true, Some(c), Some(o), Some(f), Some(z)) = (
            loaded,
            x.zmp_cmd,
            x.stance_sole,
            x.support_foot,
            x.measured.zmp,
        ) {
            let real = x.soles[f.index()];
            let want = [real[0] + c[0] - o[0], real[1] + c[1] - o[1]];
            s += (want[0] - z[0]).powi(2) + (want[1] - z[1]).powi(2);
            n += 1;
        }
        since += x.t - if k > 0 { r[k - 1].t } else { x.t };
    }
    assert!(n > 1000, "{n}");
    (s / n as f64).sqrt()
}

#[test]
fn the_centre_of_pressure_follows_the_commanded_zmp_with_foot_torque_control() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop] {
            let on = Config::for_robot(sc, &m).unwrap();
            assert!(on.control.foot.rate > 0.0);
            let mut off = on;
            off.control.foot.rate = 0.0;
            let (mon, ron) = simulate(&m, &on).unwrap();
            let (moff, roff) = simulate(&m, &off).unwrap();
            assert!(!mon.fell && !moff.fell);
            let w = m.mass * ezr_core::body::STANDARD_GRAVITY;
            let after = on.control.foot.after_touchdown;
            let (a, b) = (cop_error(&ron, w, after), cop_error(&roff, w, after));
            // What it controls: a fifth or more off the CoP's distance from the command
            // (measured: 0.56, 0.72, 0.59 and 0.72 of it).
            assert!(a < 0.8 * b, "{file} {sc:?}: {a} against {b} m RMS");
            // What the user relies on: the measured ZMP nearer the plan before feedback
            // (measured: 0.63, 0.71, 0.68 and 0.81 of the error without).
            let (ta, tb) = (mon.tracking, moff.tracking);
            assert!(
                ta.zmp_error_rms_m.unwrap() < 0.9 * tb.zmp_error_rms_m.unwrap(),
                "{file} {sc:?}: {ta:?} against {tb:?}"
            );
            // No more samples at the sole's edge (counted: the fractions' denominators, the
            // loaded support samples, differ by a few; the jump has 5 of about 5180 either
            // way).
            let tips = |t: &ezr_sim::tracking::Tracking| {
                (t.tipping_fraction.unwrap() * t.support_samples as f64).round()
            };
            assert!(
                tips(&ta) <= tips(&tb),
                "{file} {sc:?}: {ta:?} against {tb:?}"
            );
        }
    }
}

#[test]
fn the_foot_torque_control_is_derived_from_the_robot_and_deadbeat_from_touchdown_in_the_run() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let c = Config::for_robot(Scenario::Jump, &m).unwrap();
        let f = c.control.foot;
        assert!((f.rate - c.servo.kp / c.servo.kd).abs() < 1e-9 * f.rate);
        let g = ezr_core::body::STANDARD_GRAVITY;
        assert!((f.time_constant - (c.stance.z_stand / g).sqrt()).abs() < 1e-12);
        assert_eq!(f.after_touchdown, c.landing_time);
        assert_eq!(f.limit, c.servo.max_torque);
        // The run's: each tick adds the whole F_z × CoP error, from touchdown, and its
        // angular-trajectory stabilizer is off (see `Config::new`).
        let run = Config::for_robot(Scenario::Run, &m).unwrap();
        assert!((run.control.foot.rate * run.dt - 1.0).abs() < 1e-12);
        assert_eq!(run.control.foot.after_touchdown, 0.0);
        assert_eq!(run.control.foot.time_constant, f.time_constant);
        assert_eq!(run.control.angular.gain, 0.0);
        assert!(c.control.angular.gain > 0.0);
    }
}
