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

/// min_value against a dense sampling where the rate is exactly 0: a constant (every
/// sub-interval flat), a start at rest that dips before it rises (the minimum inside), and
/// a rest-to-rest rise (the minimum at the start).
#[test]
fn min_value_where_the_rate_is_zero() {
    let cases = [
        Quintic::constant(0.4, 0.76).unwrap(),
        Quintic::new(0.4, Boundary::rest(0.76), Boundary::new(0.78, 0.39, -9.81)).unwrap(),
        Quintic::new(0.4, Boundary::rest(0.70), Boundary::rest(0.78)).unwrap(),
    ];
    for q in cases {
        let dense = (0..=10_000)
            .map(|i| q.eval(0.4 * i as f64 / 1e4).p)
            .fold(f64::INFINITY, f64::min);
        assert!(
            (q.min_value() - dense).abs() < 1e-9,
            "{} vs {dense}",
            q.min_value()
        );
    }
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

/// `lower_bound` never exceeds the smallest value (found densely), and for a landing's
/// crouch well above the ground it is positive, so the search is skipped.
#[test]
fn lower_bound_is_below_every_value() {
    let cases = [
        (0.2, Boundary::new(0.76, -0.6, -9.8), Boundary::rest(0.71)),
        (
            0.1,
            Boundary::new(0.0, 3.0, 0.0),
            Boundary::new(-0.2, -1.0, 5.0),
        ),
        (
            1.5,
            Boundary::new(1.0, -2.0, 4.0),
            Boundary::new(0.5, 2.0, -3.0),
        ),
    ];
    for (d, a, b) in cases {
        let q = Quintic::new(d, a, b).unwrap();
        let dense = (0..=10_000)
            .map(|i| q.eval(d * i as f64 / 10_000.0).p)
            .fold(f64::INFINITY, f64::min);
        assert!(
            q.lower_bound() <= dense + 1e-12,
            "{} > {dense}",
            q.lower_bound()
        );
    }
    let crouch = Quintic::new(0.2, Boundary::new(0.76, -0.6, -9.8), Boundary::rest(0.71)).unwrap();
    assert!(crouch.lower_bound() > 0.5, "{}", crouch.lower_bound());
}
