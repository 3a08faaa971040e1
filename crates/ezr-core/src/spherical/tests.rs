//! Unit tests of the parent module.
use super::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn spherical_round_trip_with_derivatives() {
    let q = Spherical {
        r: 0.83,
        theta: 0.21,
        phi: -2.4,
        r_dot: 0.3,
        theta_dot: -0.7,
        phi_dot: 1.9,
        r_ddot: -2.0,
        theta_ddot: 3.1,
        phi_ddot: -4.2,
    };
    let c = to_cartesian(&q);
    let back = from_cartesian(&c, 0.0).unwrap();
    for (a, b) in [
        (back.r, q.r),
        (back.theta, q.theta),
        (back.phi, q.phi),
        (back.r_dot, q.r_dot),
        (back.theta_dot, q.theta_dot),
        (back.phi_dot, q.phi_dot),
        (back.r_ddot, q.r_ddot),
        (back.theta_ddot, q.theta_ddot),
        (back.phi_ddot, q.phi_ddot),
    ] {
        assert!(close(a, b, 1e-12), "{a} vs {b}");
    }
}

#[test]
fn cartesian_derivatives_match_finite_differences() {
    // A smooth path in spherical coordinates; velocity and acceleration from
    // `to_cartesian` against central differences of the positions.
    let path = |t: f64| Spherical {
        r: 0.8 + 0.05 * t * t,
        theta: 0.1 + 0.3 * t,
        phi: 0.5 - 0.8 * t + 0.2 * t * t,
        r_dot: 0.1 * t,
        theta_dot: 0.3,
        phi_dot: -0.8 + 0.4 * t,
        r_ddot: 0.1,
        theta_ddot: 0.0,
        phi_ddot: 0.4,
    };
    let (t, h) = (0.37, 1e-4);
    let p = |t| to_cartesian(&path(t)).p;
    let c = to_cartesian(&path(t));
    for i in 0..3 {
        let v = (p(t + h)[i] - p(t - h)[i]) / (2.0 * h);
        let a = (p(t + h)[i] - 2.0 * p(t)[i] + p(t - h)[i]) / (h * h);
        assert!((v - c.v[i]).abs() < 1e-7);
        assert!((a - c.a[i]).abs() < 1e-5);
    }
}

#[test]
fn tilt_round_trips() {
    let a = Angles {
        theta: 0.3,
        phi: 2.0,
        theta_dot: 0.4,
        phi_dot: -1.1,
        theta_ddot: 2.5,
        phi_ddot: 0.7,
    };
    let t = tilt_from_angles(&a);
    let b = angles_from_tilt(&t, 0.0);
    for (x, y) in [
        (b.theta, a.theta),
        (b.phi, a.phi),
        (b.theta_dot, a.theta_dot),
        (b.phi_dot, a.phi_dot),
        (b.theta_ddot, a.theta_ddot),
        (b.phi_ddot, a.phi_ddot),
    ] {
        assert!(close(x, y, 1e-12), "{x} vs {y}");
    }
    let c = cartesian_from_tilt(&t, [0.8, -0.2, 1.5]);
    let t2 = tilt_from_cartesian(&c).unwrap();
    for i in 0..2 {
        assert!(
            close(t2.s[i], t.s[i], 1e-14)
                && close(t2.sd[i], t.sd[i], 1e-13)
                && close(t2.sdd[i], t.sdd[i], 1e-12)
        );
    }
}

#[test]
fn pole_is_finite() {
    let t = Tilt {
        s: [0.0, 0.0],
        sd: [0.0, 0.3],
        sdd: [0.0, 0.0],
    };
    let a = angles_from_tilt(&t, 1.0);
    assert_eq!((a.theta, a.phi, a.phi_dot), (0.0, 1.0, 0.0));
    assert!((a.theta_dot - 0.3).abs() < 1e-15);
    let s = from_cartesian(
        &Cartesian {
            p: [0.0, 0.0, 0.8],
            ..Default::default()
        },
        0.25,
    )
    .unwrap();
    assert_eq!((s.theta, s.phi, s.phi_dot), (0.0, 0.25, 0.0));
    assert_eq!(
        from_cartesian(&Cartesian::default(), 0.0),
        Err(SphericalError::AtOrigin)
    );
    assert!(matches!(
        tilt_from_cartesian(&Cartesian::default()),
        Err(SphericalError::HeightNotPositive { .. })
    ));
    let mut bad = Cartesian::default();
    bad.v[1] = f64::NAN;
    assert_eq!(
        from_cartesian(&bad, 0.0),
        Err(SphericalError::NonFinite { field: "v.y" })
    );
}
