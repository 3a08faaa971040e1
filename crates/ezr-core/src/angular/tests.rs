//! Unit tests of the parent module.
use super::*;
use crate::spherical::{Angles, Tilt, angles_from_tilt, tilt_from_angles};

fn state(a: &Angles) -> Tilt {
    tilt_from_angles(a)
}

#[test]
fn paper_model_equals_eq7_and_eq8() {
    let a = Angles {
        theta: 0.2,
        phi: 0.7,
        theta_dot: 0.5,
        phi_dot: -0.9,
        theta_ddot: 1.3,
        phi_ddot: 2.2,
    };
    let t = state(&a);
    let at = angular_terms(AngularVelocityModel::Paper, t.s, t.sd);
    let w = omega_paper(a.phi, a.theta_dot, a.phi_dot);
    let wd = omega_dot_paper(a.phi, a.theta_dot, a.phi_dot, a.theta_ddot, a.phi_ddot);
    let wd2 = at.omega_dot(t.sdd);
    for i in 0..3 {
        assert!((at.omega[i] - w[i]).abs() < 1e-12, "{i}");
        assert!((wd2[i] - wd[i]).abs() < 1e-11, "{i}");
    }
}

#[test]
fn twist_free_is_eq7_minus_phi_dot_u() {
    let a = Angles {
        theta: 0.3,
        phi: -1.2,
        theta_dot: -0.4,
        phi_dot: 1.7,
        theta_ddot: 0.6,
        phi_ddot: -3.0,
    };
    let t = state(&a);
    let at = angular_terms(AngularVelocityModel::TwistFree, t.s, t.sd);
    let w7 = omega_paper(a.phi, a.theta_dot, a.phi_dot);
    let (st, ct) = a.theta.sin_cos();
    let (sp, cp) = a.phi.sin_cos();
    let u = [st * cp, st * sp, ct];
    for i in 0..3 {
        assert!((at.omega[i] - (w7[i] - a.phi_dot * u[i])).abs() < 1e-12);
    }
}

#[test]
fn omega_dot_matches_finite_difference_of_omega() {
    for model in [AngularVelocityModel::TwistFree, AngularVelocityModel::Paper] {
        // A smooth path in the tilt chart.
        let s = |t: f64| [0.1 + 0.2 * t - 0.3 * t * t, -0.05 + 0.4 * t * t];
        let sd = |t: f64| [0.2 - 0.6 * t, 0.8 * t];
        let sdd = [-0.6, 0.8];
        let (t, h) = (0.4, 1e-5);
        let at = angular_terms(model, s(t), sd(t));
        let wp = angular_terms(model, s(t + h), sd(t + h)).omega;
        let wm = angular_terms(model, s(t - h), sd(t - h)).omega;
        let wd = at.omega_dot(sdd);
        for i in 0..3 {
            let fd = (wp[i] - wm[i]) / (2.0 * h);
            assert!(
                (fd - wd[i]).abs() < 1e-7,
                "{model:?} {i}: {fd} vs {}",
                wd[i]
            );
        }
    }
}

#[test]
fn twist_free_is_bounded_at_the_pole_and_paper_is_not() {
    // Passing 1 mm beside the vertical at 0.6 m/s, z = 0.8 m.
    let s = [0.0, 0.001 / 0.8];
    let sd = [0.6 / 0.8, 0.0];
    let tf = angular_terms(AngularVelocityModel::TwistFree, s, sd);
    let pp = angular_terms(AngularVelocityModel::Paper, s, sd);
    assert!(tf.omega.iter().all(|w| w.abs() < 1.0));
    assert!(pp.omega[2].abs() > 500.0);
    let a = angles_from_tilt(
        &Tilt {
            s,
            sd,
            sdd: [0.0; 2],
        },
        0.0,
    );
    assert!((pp.omega[2] - a.phi_dot).abs() < 1e-9 * a.phi_dot.abs());
    let zero = angular_terms(AngularVelocityModel::Paper, [0.0; 2], [0.3, 0.1]);
    assert!(
        zero.omega
            .iter()
            .chain(zero.omega_dot0.iter())
            .all(|v| v.is_finite())
    );
}

#[test]
fn euler_equation_matches_the_papers_component_form() {
    // Eq. (6) as printed, with the paper's positive products P.
    let (ixx, iyy, izz, pxy, pxz, pyz) = (2.0, 3.0, 1.5, 0.2, -0.1, 0.15);
    let inertia = Inertia::from_products(ixx, iyy, izz, pxy, pxz, pyz);
    let w = [0.3, -0.7, 1.1];
    let wd = [2.0, 0.5, -1.2];
    let l = angular_momentum_rate(&inertia, w, wd);
    let (x, y, z) = (w[0], w[1], w[2]);
    let (xd, yd, zd) = (wd[0], wd[1], wd[2]);
    let tx = ixx * xd - (iyy - izz) * y * z - (y * y - z * z) * pyz - (x * y + zd) * pxz
        + (x * z - yd) * pxy;
    let ty = iyy * yd - (izz - ixx) * z * x - (z * z - x * x) * pxz - (y * z + xd) * pxy
        + (y * x - zd) * pyz;
    let tz = izz * zd - (ixx - iyy) * x * y - (x * x - y * y) * pxy - (z * x + yd) * pyz
        + (z * y - xd) * pxz;
    for (a, b) in l.iter().zip([tx, ty, tz]) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}
