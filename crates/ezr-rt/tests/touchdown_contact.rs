//! Touchdown on contact (`ControlGains::touchdown_on_contact`) needs a foot that left the
//! ground: a force reading that never falls ends no flight.
use ezr_rt::driver::{MockDriver, MockFaults};
use ezr_rt::msg::LoopState;
use ezr_rt::robot::RobotModel;
use ezr_rt::servo::{Servo, ServoConfig};
use ezr_rt::task::{Config, Scenario};

/// Regression: the mock driver, never told the plan, kept the start's foot loaded through
/// every flight; the loop took that for a landing half a flight early, the references
/// jumped by that much and the IK failed (`ControlFailed`).
#[test]
fn a_foot_reading_loaded_through_a_flight_ends_no_flight() {
    let model = RobotModel::default_robot().unwrap();
    for scenario in [Scenario::Jump, Scenario::Hop] {
        let mut task = Config::for_robot(scenario, &model).unwrap();
        // Off by default: this is the regression of the setting switched on.
        task.control.touchdown_on_contact = true;
        let mut s = Servo::new(model.clone(), task, ServoConfig::default()).unwrap();
        let mut d = MockDriver::new(&model, s.start(), MockFaults::default()).unwrap();
        let (mut k, mut last_t) = (0u64, None::<f64>);
        while s.state() != LoopState::Finished {
            k += 1;
            let f = d.next_frame(k * 1_000_000);
            s.tick(f.as_ref(), true, k * 1_000_000);
            d.apply(s.command());
            assert!(
                matches!(s.state(), LoopState::Running | LoopState::Finished),
                "{scenario:?} tick {k}: {:?} {:?} {:?}",
                s.state(),
                s.reason(),
                s.control_error()
            );
            // The plan's clock never jumped: one tick per tick.
            let t = s.plan_telemetry().t;
            if let Some(l) = last_t {
                assert!(
                    (t - l - task.dt).abs() < 1e-9,
                    "{scenario:?} tick {k}: {l} -> {t}"
                );
            }
            last_t = Some(t);
        }
        assert!(k > 1000, "{k}");
    }
}
