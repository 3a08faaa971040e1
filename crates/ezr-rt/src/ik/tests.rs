use super::*;

/// The analytic Jacobian against central differences of the residual, on the default
/// robot at a bent, yawed, off-target posture (non-zero orientation residuals).
#[test]
fn analytic_jacobian_matches_finite_differences() {
    let model = RobotModel::default_robot().unwrap();
    let mut data = KinematicsData::new(&model);
    let mut q = vec![0.0; model.nq];
    for (k, v) in q.iter_mut().enumerate() {
        *v = 0.1 + 0.05 * (k as f64).sin();
    }
    let target = IkTarget {
        com: Vector3::new(0.02, -0.01, 0.75),
        base_rotation: UnitQuaternion::from_euler_angles(0.05, -0.1, 0.2),
        soles: [
            Isometry3::from_parts(
                nalgebra::Translation3::new(0.1, 0.1, 0.05),
                UnitQuaternion::from_euler_angles(0.0, 0.1, 0.3),
            ),
            Isometry3::from_parts(
                nalgebra::Translation3::new(-0.05, -0.09, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, -0.2),
            ),
        ],
    };
    let mut vars = [0usize; 12];
    vars[..6].copy_from_slice(&model.legs[0].q);
    vars[6..].copy_from_slice(&model.legs[1].q);
    let base = Vector3::new(0.0, 0.0, 0.8);
    let r = residual(&model, &mut data, &target, &base, &q);
    assert!(r.amax() > 0.05, "the posture is off target");
    let j = jacobian(&model, &data, &target, &vars, &r);
    let h = 1e-6;
    for c in 0..15 {
        let (mut bp, mut bm) = (base, base);
        let (mut qp, mut qm) = (q.clone(), q.clone());
        if c < 3 {
            bp[c] += h;
            bm[c] -= h;
        } else {
            qp[vars[c - 3]] += h;
            qm[vars[c - 3]] -= h;
        }
        let fd = (residual(&model, &mut data, &target, &bp, &qp)
            - residual(&model, &mut data, &target, &bm, &qm))
            / (2.0 * h);
        let err = (fd - j.column(c)).amax();
        assert!(err < 1e-7, "column {c}: error {err}");
    }
}

/// The rates of `velocity` at the IK solution of the shipped robot's test target with its
/// base turned to `base_rpy` (rad) against a finite difference of two IK solutions along
/// it: the CoM and the soles move and the base turns (world frame) for `dt`, the re-solved
/// posture changes by `q̇ dt` and the base by its returned velocity times `dt`. Returns
/// `q̇`.
fn rates_against_two_solutions(base_rpy: [f64; 3], v: IkVelocity) -> Vec<f64> {
    let model = RobotModel::default_robot().unwrap();
    let mut data = KinematicsData::new(&model);
    let mut q = model.flexed_knees(0.8);
    let mut base = Vector3::new(0.0, 0.0, 0.75);
    let mut target = IkTarget {
        com: Vector3::new(0.01, -0.02, 0.72),
        base_rotation: UnitQuaternion::from_euler_angles(base_rpy[0], base_rpy[1], base_rpy[2]),
        soles: [
            Isometry3::translation(0.05, 0.09, 0.03),
            Isometry3::translation(0.0, -0.09, 0.0),
        ],
    };
    solve(&model, &mut data, &target, &mut base, &mut q).unwrap();
    let mut qd = vec![0.0; model.nq];
    let bd = rates(&model, &mut data, &target, &v, &base, &q, &mut qd).unwrap();
    let dt = 1e-5;
    let (mut b2, mut q2) = (base, q.clone());
    target.com += v.com * dt;
    for (sole, sv) in target.soles.iter_mut().zip(&v.soles) {
        sole.translation.vector += sv * dt;
    }
    target.base_rotation =
        UnitQuaternion::from_scaled_axis(v.base_angular * dt) * target.base_rotation;
    solve(&model, &mut data, &target, &mut b2, &mut q2).unwrap();
    for i in 0..model.nq {
        let fd = (q2[i] - q[i]) / dt;
        assert!(
            (fd - qd[i]).abs() < 1e-3 * (1.0 + fd.abs()),
            "q[{i}]: {fd} vs {}",
            qd[i]
        );
    }
    assert!(((b2 - base) / dt - bd).amax() < 1e-3);
    qd
}

/// The rates against a finite difference of two IK solutions along the velocity: the
/// CoM and a foot move for 1 ms, the re-solved posture changes by `q̇ dt`.
#[test]
fn rates_match_the_difference_of_two_solutions() {
    let qd = rates_against_two_solutions(
        [0.0, 0.0, 0.1],
        IkVelocity {
            com: Vector3::new(0.8, -0.1, -0.3),
            soles: [Vector3::new(1.5, 0.0, 0.4), Vector3::zeros()],
            base_angular: Vector3::zeros(),
        },
    );
    assert!(qd.iter().any(|v| v.abs() > 0.5), "the legs move");
}

/// With the base turning, the rates against two IK solutions whose base orientations
/// differ by `ω dt` (applied in the world frame): the legs counter-rotate so that the
/// soles and the CoM move as asked (here: not at all but one foot).
#[test]
fn rates_with_a_turning_base_match_the_difference_of_two_solutions() {
    rates_against_two_solutions(
        [0.02, 0.06, 0.1],
        IkVelocity {
            com: Vector3::new(0.3, 0.0, 0.1),
            soles: [Vector3::new(0.5, 0.0, 0.2), Vector3::zeros()],
            base_angular: Vector3::new(0.4, -1.2, 0.3),
        },
    );
}
