//! Lift-off placement (`ControlGains::liftoff_placement`): the run steers by where its
//! feet land, not by a ZMP ramp the sole cannot hold.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// The tracking issue's run targets for the CoM (RMS at most 10 mm) and the foot placement
/// (at most 2 cm) hold on both shipped robots with the default control, and fail without
/// the placement: the robot lifts off slower than planned every stride, and a plan that
/// keeps its world footholds leaves it 4-7 cm behind them.
#[test]
fn the_run_lands_where_the_plan_puts_its_feet_and_keeps_its_com_within_10_mm() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let on = Config::for_robot(Scenario::Run, &m).unwrap();
        assert!(on.control.liftoff_placement);
        let mut off = on;
        off.control.liftoff_placement = false;
        let (mon, _) = simulate(&m, &on).unwrap();
        let (moff, _) = simulate(&m, &off).unwrap();
        assert!(!mon.fell && !moff.fell);
        assert_eq!(mon.flights, mon.flights_planned);
        let (a, b) = (&mon.tracking, &moff.tracking);
        assert_eq!(a.touchdowns_missed, 0);
        // Measured (on / off): CoM 7.2 / 51.9 mm, placement 0.8 / 7.3 cm on the shipped
        // robot; 5.1 / 37.5 mm, 0.6 / 5.2 cm on the second.
        assert!(a.com_error_rms_m.unwrap() <= 0.010, "{file}: {a:?}");
        assert!(
            a.touchdown_placement_error_max_m.unwrap() <= 0.02,
            "{file}: {a:?}"
        );
        assert!(b.com_error_rms_m.unwrap() > 0.03, "{file}: {b:?}");
        assert!(
            b.touchdown_placement_error_max_m.unwrap() > 0.04,
            "{file}: {b:?}"
        );
        // The ZMP error falls too (95.6 to 85.3 mm, 73.9 to 62.3 mm), but stays far from the
        // run's 20 mm target: the swing leg's momentum (see the README).
        assert!(a.zmp_error_rms_m.unwrap() < 0.95 * b.zmp_error_rms_m.unwrap());
    }
}
