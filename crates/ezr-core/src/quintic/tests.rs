//! Unit tests of the parent module.
use super::*;

#[test]
fn meets_its_boundaries() {
    let a = Boundary::new(0.74, 0.0, 0.0);
    let b = Boundary::new(0.80, 0.59, -9.81);
    let q = Quintic::new(0.35, a, b).unwrap();
    let (s, e) = (q.eval(0.0), q.eval(0.35));
    for (x, y) in [
        (s.p, a.p),
        (s.v, a.v),
        (s.a, a.a),
        (e.p, b.p),
        (e.v, b.v),
        (e.a, b.a),
    ] {
        assert!((x - y).abs() < 1e-11, "{x} vs {y}");
    }
    // min_acceleration is a lower bound of a dense sampling and is attained.
    let dense = (0..=10_000)
        .map(|i| q.eval(0.35 * i as f64 / 1e4).a)
        .fold(f64::INFINITY, f64::min);
    assert!((q.min_acceleration() - dense).abs() < 1e-6);
    let dense_p = (0..=10_000)
        .map(|i| q.eval(0.35 * i as f64 / 1e4).p)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (q.min_value() - dense_p).abs() < 1e-9,
        "{} vs {dense_p}",
        q.min_value()
    );
}

#[test]
fn errors() {
    assert_eq!(
        Quintic::new(0.0, Boundary::rest(0.0), Boundary::rest(1.0)),
        Err(QuinticError::DurationNotPositive { duration: 0.0 })
    );
    assert_eq!(
        Quintic::new(1.0, Boundary::new(0.0, f64::NAN, 0.0), Boundary::rest(1.0)),
        Err(QuinticError::NonFinite { field: "start.v" })
    );
    assert!(Quintic::new(1e-300, Boundary::rest(0.0), Boundary::rest(1.0)).is_err());
}
