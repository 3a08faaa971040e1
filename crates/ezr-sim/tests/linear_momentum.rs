//! Regression: the simulated robot moved its whole-body CoM with its legs' motion in the
//! air. With each rapier body's frame at the link's frame and its centre of mass offset in
//! it, rapier's multibody gave the shipped robot 0.3 m/s of horizontal CoM speed from a
//! swinging hip with no external horizontal force (in the run, the CoM sped up by 0.1 m/s
//! within a flight), so every flight and every landing was off by what the simulator, not
//! the controller, did. The bodies' frames now sit at their centres of mass.

use ezr_rt::robot::RobotModel;
use ezr_rt::task::ServoGains;
use ezr_sim::SimRobot;
use nalgebra::Isometry3;

/// Largest horizontal CoM speed (m/s) and largest vertical speed error against free fall
/// (m/s) over 0.3 s in the air, with leg joint `joint` (index in the leg) of the left leg
/// swung by ±0.5 rad at 10 rad/s, from rest 3 m above the ground.
fn flight_with_swinging_legs(model: &RobotModel, joint: usize) -> (f64, f64) {
    let dt = 0.001;
    let g = ezr_core::body::STANDARD_GRAVITY;
    let gains = ServoGains {
        kp: 20000.0,
        kd: 200.0,
        max_torque: 400.0,
        rate_feedforward: 1.0,
    };
    let q0 = vec![0.0; model.nq];
    let mut sim = SimRobot::new(
        model,
        &Isometry3::translation(0.0, 0.0, 3.0),
        &q0,
        gains,
        dt,
    )
    .unwrap();
    let mut q = q0.clone();
    let mut com = vec![sim.measure().com];
    for k in 0..300 {
        let t = k as f64 * dt;
        // One leg only: the two legs swung mirrored cancel much of the error.
        let leg = &model.legs[0];
        q[leg.q[joint]] = 0.5 * (10.0 * t).sin();
        sim.step(&q).unwrap();
        let m = sim.measure();
        assert_eq!(m.feet[0].force_z + m.feet[1].force_z, 0.0, "in the air");
        com.push(m.com);
    }
    let v: Vec<[f64; 3]> = com
        .windows(2)
        .map(|w| [0, 1, 2].map(|i| (w[1][i] - w[0][i]) / dt))
        .collect();
    let horizontal = v.iter().map(|x| x[0].hypot(x[1])).fold(0.0, f64::max);
    // The vertical speed against free fall from the first step's.
    let vertical = v
        .iter()
        .enumerate()
        .map(|(k, x)| (x[2] - (v[0][2] - g * k as f64 * dt)).abs())
        .fold(0.0, f64::max);
    (horizontal, vertical)
}

#[test]
fn the_simulated_robot_conserves_its_linear_momentum_in_the_air() {
    let model = RobotModel::default_robot().unwrap();
    // Hip roll, hip pitch, knee: each moves a heavy part of the leg. Before the fix the
    // horizontal CoM speed reached 0.29, 0.31 and 0.13 m/s.
    for joint in [1, 2, 3] {
        let (horizontal, vertical) = flight_with_swinging_legs(&model, joint);
        assert!(
            horizontal < 1e-3,
            "leg joint {joint}: the CoM moved at {horizontal} m/s horizontally"
        );
        assert!(
            vertical < 0.01,
            "leg joint {joint}: the CoM's vertical speed is {vertical} m/s off free fall"
        );
    }
}

/// A robot started turning (`SimRobot::set_base_velocity` with an angular velocity, the
/// joints held): its base turns at that rate, its angular momentum about the CoM is the
/// composite inertia of ezr-rt's kinematics times the rate, and its CoM moves at the base
/// velocity plus the rate's `ω × (c − base)`: the root joint's generalized velocity is
/// taken at the root body's origin, world axes.
#[test]
fn a_robot_started_turning_has_the_composite_inertias_angular_momentum() {
    use ezr_rt::kinematics::{KinematicsData, centroidal_inertia, com, forward};
    use nalgebra::Vector3;
    let model = RobotModel::default_robot().unwrap();
    let dt = 0.001;
    let gains = ServoGains {
        kp: 20000.0,
        kd: 200.0,
        max_torque: 400.0,
        rate_feedforward: 1.0,
    };
    let base = Isometry3::translation(0.0, 0.0, 3.0);
    let q = model.flexed_knees(0.6);
    let mut sim = SimRobot::new(&model, &base, &q, gains, dt).unwrap();
    let (v, w) = (Vector3::new(1.0, 0.0, 0.5), Vector3::new(0.4, -1.5, 0.2));
    sim.set_base_velocity([v.x, v.y, v.z], [w.x, w.y, w.z]);
    let mut data = KinematicsData::new(&model);
    forward(&model, &mut data, &base, &q);
    let l = centroidal_inertia(&model, &data) * w;
    let c0 = com(&model, &data);
    let vc = v + w.cross(&(c0 - base.translation.vector));
    let m0 = sim.measure();
    sim.step(&q).unwrap();
    let m1 = sim.measure();
    let (_, wm) = sim.base_velocity();
    for i in 0..3 {
        assert!((wm[i] - w[i]).abs() < 0.02, "ω[{i}]: {} vs {}", wm[i], w[i]);
        let lm = m1.angular_momentum[i];
        assert!(
            (lm - l[i]).abs() < 0.03 * l.amax(),
            "L[{i}]: {lm} vs {}",
            l[i]
        );
        // The CoM's velocity over the step, less gravity's half step.
        let g = if i == 2 {
            -0.5 * ezr_core::body::STANDARD_GRAVITY * dt
        } else {
            0.0
        };
        let vm = (m1.com[i] - m0.com[i]) / dt;
        assert!((vm - vc[i] - g).abs() < 0.01, "v_c[{i}]: {vm} vs {}", vc[i]);
    }
}
