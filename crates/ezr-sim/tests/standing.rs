//! Standing still: the ground carries the weight and the ZMP sits under the CoM.
use ezr_rt::ik::{IkTarget, solve};
use ezr_rt::kinematics::{KinematicsData, com, forward};
use ezr_rt::robot::RobotModel;
use ezr_sim::{ServoGains, SimRobot};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

#[test]
fn standing_still_keeps_zmp_at_the_com_projection_and_grf_at_the_weight() {
    let m = RobotModel::default_robot().unwrap();
    let mut d = KinematicsData::new(&m);
    let mut q = m.flexed_knees(0.6);
    let mut base = Vector3::new(0.0, 0.0, 0.8);
    let target = IkTarget {
        com: Vector3::new(0.01, 0.0, 0.78),
        base_rotation: UnitQuaternion::identity(),
        soles: [
            Isometry3::translation(0.0, 0.09, 0.0),
            Isometry3::translation(0.0, -0.09, 0.0),
        ],
    };
    let sol = solve(&m, &mut d, &target, &mut base, &mut q).unwrap();
    forward(&m, &mut d, &sol.base, &q);
    assert!((com(&m, &d) - target.com).norm() < 1e-9);
    let mut sim = SimRobot::new(&m, &sol.base, &q, ServoGains::default(), 0.001).unwrap();
    let mut last = sim.measure();
    let (mut fz, mut zx, mut zy, mut n) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..2000 {
        sim.step(&q).unwrap();
        last = sim.measure();
        if k >= 1000 {
            // Average over the last second (contact solvers chatter a little).
            fz += last.feet[0].force_z + last.feet[1].force_z;
            let z = last.zmp.unwrap();
            zx += z[0];
            zy += z[1];
            n += 1.0;
        }
    }
    let weight = m.mass * 9.81;
    let (fz, zx, zy) = (fz / n, zx / n, zy / n);
    assert!(
        (fz - weight).abs() < 0.01 * weight,
        "GRF {fz} N vs weight {weight} N"
    );
    assert!(
        (zx - last.com[0]).abs() < 0.005 && (zy - last.com[1]).abs() < 0.005,
        "ZMP ({zx}, {zy}) vs CoM ({}, {})",
        last.com[0],
        last.com[1]
    );
    assert!(
        (last.base_position[2] - sol.base.translation.z).abs() < 0.01,
        "sank or fell: {:?}",
        last.base_position
    );
    // Each foot carries about half the weight.
    assert!(
        last.feet.iter().all(|f| f.force_z > 0.3 * weight),
        "{:?}",
        last.feet
    );
}
