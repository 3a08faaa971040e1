//! Unit tests of the parent module.
use super::*;

#[test]
fn landing_meets_target_with_zero_speed() {
    let lo = Cartesian {
        p: [0.1, -0.05, 0.8],
        v: [0.5, 0.1, 0.6],
        a: [0.0, 0.0, -9.81],
    };
    let t = 0.12;
    let mut z = FootZ::new();
    z.push(Quintic::new(t / 2.0, Boundary::rest(0.0), Boundary::rest(0.04)).unwrap())
        .unwrap();
    z.push_to(t / 2.0, Boundary::rest(0.0)).unwrap();
    let target = [0.2, 0.0, 0.0];
    let l = Landing::plan(&lo, 9.81, t, [0.05, -0.05, 0.0], [0.0; 3], target, z).unwrap();
    let (p0, v0) = l.foot(&lo, 0.0);
    assert!((p0[0] - 0.05).abs() < 1e-12 && (p0[1] + 0.05).abs() < 1e-12);
    assert!(v0[0].abs() < 1e-12 && v0[1].abs() < 1e-12);
    let td = projectile(&lo, 9.81, t);
    let (p1, v1) = l.foot(&td, t);
    for i in 0..3 {
        assert!((p1[i] - target[i]).abs() < 1e-12, "{i}");
        assert!(v1[i].abs() < 1e-10, "{i}");
    }
    let bad = Cartesian {
        v: [0.0, 0.0, -0.1],
        ..lo
    };
    assert_eq!(
        Landing::plan(&bad, 9.81, t, [0.0; 3], [0.0; 3], target, z),
        Err(FlightError::NoUpwardSpeed { vz: -0.1 })
    );
}
