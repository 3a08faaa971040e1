//! The joint servo against its closed form, on the default robot falling freely far above
//! the ground (no contact; a uniform gravity field does not load the joints).
use ezr_rt::robot::RobotModel;
use ezr_sim::{ServoGains, SimRobot};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

fn falling(gains: ServoGains) -> (RobotModel, SimRobot, Vec<f64>) {
    let m = RobotModel::default_robot().unwrap();
    let mut q = vec![0.0; m.nq];
    for leg in &m.legs {
        q[leg.q[3]] = 0.6;
    }
    let base = Isometry3::from_parts(
        Vector3::new(0.0, 0.0, 50.0).into(),
        UnitQuaternion::identity(),
    );
    let sim = SimRobot::new(&m, &base, &q, gains, 0.001).unwrap();
    (m, sim, q)
}

/// Knee lag after 0.2 s of a 2 rad/s ramp of its reference.
fn ramp_lag(rate_feedforward: f64) -> f64 {
    let gains = ServoGains {
        rate_feedforward,
        ..ServoGains::default()
    };
    let (m, mut sim, mut q) = falling(gains);
    let knee = m.legs[0].q[3];
    let mut qd = vec![0.0; m.nq];
    qd[knee] = 2.0;
    for _ in 0..200 {
        q[knee] += 2.0 * 0.001;
        sim.step_with(&q, Some(&qd), None).unwrap();
    }
    q[knee] - sim.joint_angles()[knee]
}

/// `τ = kp (q_ref − q) + kd (r q̇_ref − q̇)`: following a ramp of rate `v`, a servo that
/// damps towards rest (`r = 0`) lags by `kd v / kp` (20 mrad here); one that damps towards
/// the reference's rate (`r = 1`) stays within one tick of the ramp (`v dt` = 2 mrad; the
/// engine's implicit motor lands on the target a step ahead).
#[test]
fn servo_damps_towards_the_reference_rate() {
    let g = ServoGains::default();
    let closed_form = g.kd * 2.0 / g.kp;
    let at_rest = ramp_lag(0.0);
    let tracking = ramp_lag(1.0);
    assert!(
        (at_rest - closed_form).abs() < 0.15 * closed_form,
        "lag {at_rest} rad, closed form {closed_form} rad"
    );
    assert!(tracking.abs() < 1.1 * 2.0 * 0.001, "lag {tracking} rad");
}

/// A feedforward torque shifts the servo's equilibrium by `τ / kp`: a knee held against a
/// constant feedforward torque settles that far from its reference.
#[test]
fn feedforward_torque_offsets_the_equilibrium_by_tau_over_kp() {
    let (m, mut sim, q) = falling(ServoGains::default());
    let knee = m.legs[1].q[3];
    let mut tau = vec![0.0; m.nq];
    tau[knee] = 100.0;
    for _ in 0..500 {
        sim.step_with(&q, None, Some(&tau)).unwrap();
    }
    let offset = sim.joint_angles()[knee] - q[knee];
    let want = 100.0 / ServoGains::default().kp;
    assert!(
        (offset - want).abs() < 0.02 * want,
        "offset {offset} rad, want {want} rad"
    );
}

/// Joint velocities set on a free robot carry it: with the servos off, a knee started at
/// 1 rad/s has turned by about 10 mrad after 10 ms.
#[test]
fn joint_velocities_start_the_robot_in_motion() {
    let off = ServoGains {
        kp: 0.0,
        kd: 0.0,
        max_torque: 0.0,
        rate_feedforward: 0.0,
    };
    let (m, mut sim, q) = falling(off);
    let knee = m.legs[0].q[3];
    let mut qd = vec![0.0; m.nq];
    qd[knee] = 1.0;
    sim.set_joint_velocities(&qd);
    for _ in 0..10 {
        sim.step(&q).unwrap();
    }
    let moved = sim.joint_angles()[knee] - q[knee];
    assert!((moved - 0.010).abs() < 0.001, "moved {moved} rad");
}

/// Bad commands are refused with the array and the index named, and the robot is not
/// stepped.
#[test]
fn non_finite_commands_name_the_array_and_the_index() {
    let (m, mut sim, q) = falling(ServoGains::default());
    let t0 = sim.time();
    let mut tau = vec![0.0; m.nq];
    tau[3] = f64::NAN;
    let e = sim.step_with(&q, None, Some(&tau)).unwrap_err();
    assert_eq!(e.to_string(), "tau_ff[3] must be finite");
    let e = sim.step_with(&q, Some(&[0.0; 2]), None).unwrap_err();
    assert!(e.to_string().contains("2 entries"), "{e}");
    assert_eq!(sim.time(), t0);
}
