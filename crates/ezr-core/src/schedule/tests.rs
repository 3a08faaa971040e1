//! Unit tests of the parent module.
use super::*;

#[test]
fn push_checks_continuity_and_capacity() {
    let mut s: Schedule<2> = Schedule::new();
    s.push(Quintic::new(0.5, Boundary::rest(0.8), Boundary::rest(0.74)).unwrap())
        .unwrap();
    let bad = Quintic::new(0.3, Boundary::rest(0.75), Boundary::rest(0.8)).unwrap();
    assert!(matches!(
        s.push(bad),
        Err(ScheduleError::Discontinuous {
            index: 1,
            quantity: "position",
            ..
        })
    ));
    s.push_to(0.3, Boundary::new(0.8, 0.59, -9.81)).unwrap();
    assert!((s.duration() - 0.8).abs() < 1e-15);
    let extra = Quintic::constant(0.1, 0.8).unwrap();
    assert_eq!(s.push(extra), Err(ScheduleError::Full { rejected: extra }));
    let mid = s.eval(0.5);
    assert!((mid.p - 0.74).abs() < 1e-12 && mid.v.abs() < 1e-12);
    assert!((s.eval(0.8).v - 0.59).abs() < 1e-10);
    assert_eq!(s.eval(5.0), s.eval(0.8));
}
