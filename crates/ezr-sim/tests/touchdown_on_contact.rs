//! Touchdown on contact (`ControlGains::touchdown_on_contact`): a landing foot loaded
//! before the flight's planned end starts the support phase there.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// What the user relies on: the CoM nearer the plan, against the same control with every
/// support phase started at its planned tick; and the early landing still measured as
/// early (the plan's clock jumps at the touchdown, the metrics do not).
#[test]
fn starting_the_support_at_the_contact_brings_the_com_closer_and_the_timing_error_stays_seen() {
    let m = robot("ezr_biped.toml");
    for (sc, share) in [(Scenario::Jump, 0.8), (Scenario::Hop, 0.95)] {
        let on = Config::for_robot(sc, &m).unwrap();
        assert!(on.control.touchdown_on_contact);
        let mut off = on;
        off.control.touchdown_on_contact = false;
        let (mon, ron) = simulate(&m, &on).unwrap();
        let (moff, _) = simulate(&m, &off).unwrap();
        assert!(!mon.fell && !moff.fell);
        let (a, b) = (&mon.tracking, &moff.tracking);
        // Measured: 0.61 of the error in the jump, 0.86 in the hop.
        assert!(
            a.com_error_rms_m.unwrap() < share * b.com_error_rms_m.unwrap(),
            "{sc:?}: {a:?} against {b:?}"
        );
        // The feet land early either way (measured: 5 ms in the jump, 8-9 in the hop), and
        // each measure says so.
        let (ta, tb) = (
            a.touchdown_time_error_max_s.unwrap(),
            b.touchdown_time_error_max_s.unwrap(),
        );
        assert!(
            ta >= 0.003 && (ta - tb).abs() <= 0.0015,
            "{sc:?}: {ta} against {tb}"
        );
        let (fa, fb) = (
            mon.flight_time_error_max_s.unwrap(),
            moff.flight_time_error_max_s.unwrap(),
        );
        assert!(
            fa >= 0.003 && (fa - fb).abs() <= 0.0015,
            "{sc:?}: {fa} against {fb}"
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
