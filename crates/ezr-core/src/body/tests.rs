//! Unit tests of the parent module.
use super::*;

#[test]
fn rotated_box_products_follow_the_paper_sign() {
    // A box longer along x, rotated 30° about z: mass spreads into the +x+y and
    // −x−y quadrants, so ∫xy dm > 0 and the matrix element Ixy < 0.
    let (m, lx, ly, lz, yaw) = (2.0, 0.6, 0.2, 0.1, 30f64.to_radians());
    let i = Inertia::box_rotated_z(m, lx, ly, lz, yaw);
    let a = m * (ly * ly + lz * lz) / 12.0;
    let b = m * (lx * lx + lz * lz) / 12.0;
    let pxy = (b - a) * yaw.sin() * yaw.cos();
    assert!(pxy > 0.0);
    assert!((i.products()[0] - pxy).abs() < 1e-15);
    assert!((i.matrix()[0][1] + pxy).abs() < 1e-15);
    // ∫xy dm by direct quadrature over the rotated box.
    let n = 400;
    let mut acc = 0.0;
    for ix in 0..n {
        for iy in 0..n {
            let u = (ix as f64 + 0.5) / n as f64 * lx - lx / 2.0;
            let v = (iy as f64 + 0.5) / n as f64 * ly - ly / 2.0;
            let (x, y) = (u * yaw.cos() - v * yaw.sin(), u * yaw.sin() + v * yaw.cos());
            acc += x * y * m / (n * n) as f64;
        }
    }
    assert!((acc - pxy).abs() < 1e-5 * pxy, "{acc} vs {pxy}");
    assert!(RigidBody::new(m, i, 9.81).is_ok());
    let j = Inertia::from_products(
        i.matrix()[0][0],
        i.matrix()[1][1],
        i.matrix()[2][2],
        pxy,
        0.0,
        0.0,
    );
    assert!((j.matrix()[0][1] - i.matrix()[0][1]).abs() < 1e-15);
}

#[test]
fn every_body_error_class() {
    let ok = Inertia::diagonal(1.0, 1.0, 1.0);
    assert_eq!(
        RigidBody::new(f64::NAN, ok, 9.81),
        Err(BodyError::NonFinite { field: "mass" })
    );
    assert_eq!(
        RigidBody::new(1.0, ok, f64::INFINITY),
        Err(BodyError::NonFinite { field: "gravity" })
    );
    assert_eq!(
        RigidBody::new(0.0, ok, 9.81),
        Err(BodyError::MassNotPositive { value: 0.0 })
    );
    assert_eq!(
        RigidBody::new(1.0, ok, -1.0),
        Err(BodyError::GravityNotPositive { value: -1.0 })
    );
    let mut m = ok.matrix();
    m[1][2] = f64::NAN;
    assert_eq!(
        RigidBody::new(1.0, Inertia::from_matrix(m), 9.81),
        Err(BodyError::NonFinite {
            field: "inertia[1][2]"
        })
    );
    let mut m = ok.matrix();
    m[0][2] = 0.1;
    assert_eq!(
        RigidBody::new(1.0, Inertia::from_matrix(m), 9.81),
        Err(BodyError::InertiaNotSymmetric { i: 0, j: 2 })
    );
    assert!(matches!(
        RigidBody::new(1.0, Inertia::diagonal(1.0, -1.0, 1.0), 9.81),
        Err(BodyError::InertiaNotPositiveDefinite { .. })
    ));
    assert!(matches!(
        RigidBody::new(1.0, Inertia::diagonal(1.0, 1.0, 3.0), 9.81),
        Err(BodyError::InertiaTriangleInequality { .. })
    ));
    assert!(matches!(
        RigidBody::point_mass(-2.0, 9.81),
        Err(BodyError::MassNotPositive { .. })
    ));
}
