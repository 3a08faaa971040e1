//! Lift-off placement (`ControlGains::liftoff_placement`): the run steers by where its
//! feet land, not by a ZMP ramp the sole cannot hold.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// The tracking issue's run targets for the CoM (RMS at most 10 mm) and the foot placement
/// (at most 2 cm) hold on both shipped robots with the default control. Without the
/// placement the run falls (after 6 and 7 of its 10 flights): the robot lifts off slower
/// than planned every stride, and a plan that keeps its world footholds leaves it further
/// behind them each stride. (With the touchdown on contact on, as it was, it ran on, 4-7 cm
/// behind the footholds with its CoM 38-52 mm from its plan.)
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
        assert!(!mon.fell, "{file}: {mon:?}");
        assert!(moff.fell, "{file}: {moff:?}");
        assert_eq!(mon.flights, mon.flights_planned);
        let a = &mon.tracking;
        assert_eq!(a.touchdowns_missed, 0);
        // Measured: CoM 7.1 mm, placement 0.8 cm on the shipped robot; 5.1 mm, 0.6 cm on
        // the second.
        assert!(a.com_error_rms_m.unwrap() <= 0.010, "{file}: {a:?}");
        assert!(
            a.touchdown_placement_error_max_m.unwrap() <= 0.02,
            "{file}: {a:?}"
        );
        // The ZMP error stays far from the run's 20 mm target (75.1 and 54.2 mm): the swing
        // leg's momentum (see the README).
        assert!(a.zmp_error_rms_m.unwrap() > 0.02, "{file}: {a:?}");
    }
}
