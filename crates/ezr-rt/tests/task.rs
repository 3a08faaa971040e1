//! A run that cannot be planned is explained in the terms the user set: the parameter, its
//! value and the limit of what this robot's run plans, and that limit is true.
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{Config, Scenario, TaskError, prepare};

fn run_with(model: &RobotModel, f: impl Fn(&mut Config)) -> Result<(), TaskError> {
    let mut cfg = Config::for_robot(Scenario::Run, model).unwrap();
    f(&mut cfg);
    prepare(model, &cfg).map(|_| ())
}

/// Whether the run planned: no error, or one of the start posture (after planning).
fn plans(r: Result<(), TaskError>) -> bool {
    !matches!(r, Err(TaskError::Plan(_)))
}

/// The limit `… plans up to X unit` in `message`.
fn limit(message: &str) -> f64 {
    let tail = message
        .split("plans up to ")
        .nth(1)
        .unwrap_or_else(|| panic!("{message}"));
    tail.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn a_stride_too_long_names_stride_length_and_the_longest_that_plans() {
    let m = RobotModel::default_robot().unwrap();
    let e = run_with(&m, |c| c.run.stride_length = 5.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stride_length = 5 m"), "{e}");
    let x = limit(&e);
    assert!(x > 0.3 && x < 5.0, "{e}");
    // The limit is true: it plans (the robot may still be unable to take its start
    // posture), 1 mm more does not.
    assert!(plans(run_with(&m, |c| c.run.stride_length = x)), "{x}");
    assert!(
        !plans(run_with(&m, |c| c.run.stride_length = x + 0.001)),
        "{x}"
    );
}

#[test]
fn a_flight_too_long_names_flight_time_and_the_longest_that_plans() {
    let m = RobotModel::default_robot().unwrap();
    let e = run_with(&m, |c| c.run.flight_time = 2.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("flight_time = 2 s"), "{e}");
    let x = limit(&e);
    assert!(plans(run_with(&m, |c| c.run.flight_time = x)), "{x}");
    assert!(
        !plans(run_with(&m, |c| c.run.flight_time = x + 0.001)),
        "{x}"
    );
}

/// The plans keep their ZMP the ZMP stabilizer's limit inside the sole
/// (`Stance::plan_polygon`), cut to a quarter of each side; no margin is the sole.
#[test]
fn the_plans_polygon_is_the_sole_less_the_stabilizers_limit() {
    let m = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Run, &m).unwrap();
    assert_eq!(cfg.sole_margin, cfg.control.zmp.limit);
    let s = cfg.stance;
    let sole = s.polygon();
    let p = s.plan_polygon(0.03);
    assert!((p.x_max - (sole.x_max - 0.03)).abs() < 1e-12);
    assert!((p.y_min - (sole.y_min + 0.03)).abs() < 1e-12);
    // Cut to a quarter of each side: the 0.12 m wide sole keeps its middle 0.06 m.
    let wide = s.plan_polygon(0.05);
    assert!((wide.y_max - 0.25 * s.sole[1]).abs() < 1e-12, "{wide:?}");
    assert!((wide.x_max - (sole.x_max - 0.05)).abs() < 1e-12, "{wide:?}");
    for none in [0.0, -0.01, f64::NAN] {
        assert_eq!(s.plan_polygon(none), sole);
    }
}
