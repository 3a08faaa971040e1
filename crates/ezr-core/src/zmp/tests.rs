//! Unit tests of the parent module.
use super::*;
use crate::body::Inertia;

#[test]
fn static_com_puts_zmp_under_it_and_errors_are_typed() {
    let b = RigidBody::new(50.0, Inertia::diagonal(2.0, 2.0, 1.0), 9.81).unwrap();
    let c = Cartesian {
        p: [0.03, -0.02, 0.8],
        ..Default::default()
    };
    let z = forward_zmp(&b, &c, [0.0; 3]).unwrap();
    assert!((z[0] - 0.03).abs() < 1e-15 && (z[1] + 0.02).abs() < 1e-15);
    // A pitch torque L̇_y > 0 moves the ZMP backwards by L̇_y/(m g).
    let z = forward_zmp(&b, &c, [0.0, 4.905, 0.0]).unwrap();
    assert!((z[0] - (0.03 - 0.01)).abs() < 1e-12);
    let mut free = c;
    free.a[2] = -9.81;
    assert!(matches!(
        forward_zmp(&b, &free, [0.0; 3]),
        Err(ZmpError::NoNormalForce { .. })
    ));
    assert!(zmp_torques(&b, &free, [0.0; 3]).tau_x.is_finite());
    let mut nan = c;
    nan.a[1] = f64::NAN;
    assert_eq!(
        forward_zmp(&b, &nan, [0.0; 3]),
        Err(ZmpError::NonFinite { field: "com.a.y" })
    );
}
