//! Touchdown on contact (`ControlGains::touchdown_on_contact`): a landing foot loaded
//! before the flight's planned end starts the support phase there.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// Off by default since the plan re-shoots its height at touchdown and the simulator
/// conserves the robot's momentum in the air: ending a flight at the contact now counts
/// the impact's ticks as support, and the ZMP error is larger with it (measured, on →
/// off: RMS 6.8 → 5.8 mm in the jump, 7.7 → 6.4 in the hop; largest 108.7 → 32.0 mm),
/// the CoM's no smaller (4.7 → 4.5, 5.8 → 5.5). Switched on, it still ends each landing's
/// flight at the contact (one clock jump per landing) and the early landing is still
/// measured as early (the plan's clock jumps at the touchdown, the metrics do not).
#[test]
fn ending_flights_at_the_contact_is_off_by_default_and_still_measured_right_when_on() {
    let m = robot("ezr_biped.toml");
    for sc in [Scenario::Jump, Scenario::Hop] {
        let off = Config::for_robot(sc, &m).unwrap();
        assert!(!off.control.touchdown_on_contact);
        let mut on = off;
        on.control.touchdown_on_contact = true;
        let (mon, ron) = simulate(&m, &on).unwrap();
        let (moff, _) = simulate(&m, &off).unwrap();
        assert!(!mon.fell && !moff.fell);
        let (a, b) = (&mon.tracking, &moff.tracking);
        assert!(
            b.zmp_error_rms_m.unwrap() < 0.9 * a.zmp_error_rms_m.unwrap(),
            "{sc:?}: {a:?} against {b:?}"
        );
        assert!(b.com_error_rms_m.unwrap() <= a.com_error_rms_m.unwrap());
        // The feet land early either way (measured: 5-6 ms), and each measure says so.
        // Both early by 3 ms or more, within 1.5 ms of each other (on, off).
        let early = |what: &str, on: Option<f64>, off: Option<f64>| {
            let (on, off) = (on.unwrap(), off.unwrap());
            assert!(
                on >= 0.003 && (on - off).abs() <= 0.0015,
                "{sc:?} {what}: {on} against {off}"
            );
        };
        early(
            "touchdown time",
            a.touchdown_time_error_max_s,
            b.touchdown_time_error_max_s,
        );
        early(
            "flight time",
            mon.flight_time_error_max_s,
            moff.flight_time_error_max_s,
        );
        // The plan's clock did jump: some ticks' plan time runs ahead of the simulation's
        // by more than a tick.
        let dt = on.dt;
        let jumps = ron
            .windows(2)
            .filter(|w| (w[1].t - w[0].t) - (w[1].measured.t - w[0].measured.t) > 1.5 * dt)
            .count();
        assert_eq!(jumps, mon.flights, "{sc:?}: one jump per landing");
    }
}
