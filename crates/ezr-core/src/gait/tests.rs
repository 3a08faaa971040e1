//! Unit tests of the parent module: the builders' caps, checked from the parameters before
//! anything is planned.
use super::*;

extern crate std;
use std::string::ToString;

fn body() -> RigidBody {
    RigidBody::point_mass(60.0, 9.81).unwrap()
}

fn jump_limit(p: &VerticalJumpParams) -> GaitLimit {
    match vertical_jumps::<GAIT_PHASES>(&body(), p) {
        Err(JumpError::Limit(l)) => l,
        other => panic!("{other:?}"),
    }
}

fn jump_invalid(p: &VerticalJumpParams) -> InvalidParameter {
    match vertical_jumps::<GAIT_PHASES>(&body(), p) {
        Err(JumpError::Invalid(e)) => e,
        other => panic!("{other:?}"),
    }
}

fn run_error(p: &RunParams) -> RunError {
    run::<GAIT_PHASES>(&body(), p).map(|_| ()).unwrap_err()
}

#[test]
fn one_set_of_count_limits() {
    assert_eq!((MAX_STRIDES, MAX_CYCLES), (32, 31));
    assert_eq!((max_strides(256), max_cycles(256)), (128, 127));
    assert_eq!((max_strides(0), max_cycles(0), max_cycles(1)), (0, 0, 0));
    // The largest counts fit: 2 phases a stride, 1 + 2 a jump.
    let paper = VerticalJumpParams::paper();
    let p = VerticalJumpParams {
        cycles: MAX_CYCLES,
        ..paper
    };
    assert_eq!(
        vertical_jumps::<GAIT_PHASES>(&body(), &p).unwrap().len(),
        2 * MAX_CYCLES + 1
    );
    for cycles in [0, MAX_CYCLES + 1, 127, usize::MAX] {
        let p = VerticalJumpParams { cycles, ..paper };
        assert_eq!(
            jump_limit(&p),
            GaitLimit::Count {
                field: "cycles",
                value: cycles,
                max: MAX_CYCLES
            }
        );
    }
    let e = jump_limit(&VerticalJumpParams {
        cycles: 127,
        ..paper
    })
    .to_string();
    assert_eq!(e, "cycles = 127: allowed 1 to 31");
    // Another capacity, its own limit (no overflow at usize::MAX).
    let p = VerticalJumpParams { cycles: 8, ..paper };
    assert!(matches!(
        vertical_jumps::<16>(&body(), &p),
        Err(JumpError::Limit(GaitLimit::Count { max: 7, .. }))
    ));
    for strides in [0, MAX_STRIDES + 1, 128, usize::MAX] {
        let p = RunParams {
            strides,
            ..RunParams::default()
        };
        assert_eq!(
            run_error(&p),
            RunError::Limit(GaitLimit::Count {
                field: "strides",
                value: strides,
                max: MAX_STRIDES
            })
        );
    }
}

#[test]
fn dt_outside_its_range_is_refused_by_name() {
    for dt in [1e-7, 1e-9, 0.0, -1.0, f64::NAN, 0.5] {
        let e = jump_invalid(&VerticalJumpParams {
            dt,
            ..VerticalJumpParams::hopping()
        });
        assert_eq!((e.field, e.allowed), ("dt", DT_RANGE), "{dt}");
        assert!(matches!(
            run_error(&RunParams {
                dt,
                ..RunParams::default()
            }),
            RunError::Invalid(InvalidParameter { field: "dt", .. })
        ));
    }
}

#[test]
fn durations_are_capped_one_by_one_and_in_sum() {
    let paper = VerticalJumpParams::paper();
    for (field, p) in [
        (
            "flight_time",
            VerticalJumpParams {
                flight_time: 1e4,
                ..paper
            },
        ),
        (
            "support_time",
            VerticalJumpParams {
                support_time: 1e20,
                ..paper
            },
        ),
        (
            "crouch_time",
            VerticalJumpParams {
                crouch_time: 700.0,
                ..paper
            },
        ),
        (
            "rest_time",
            VerticalJumpParams {
                rest_time: f64::INFINITY,
                ..paper
            },
        ),
        (
            "push_time",
            VerticalJumpParams {
                push_time: 601.0,
                ..paper
            },
        ),
        (
            "rise_time",
            VerticalJumpParams {
                rise_time: 2e18,
                ..paper
            },
        ),
    ] {
        let e = jump_invalid(&p);
        assert_eq!(e.field, field);
        assert!(e.to_string().contains("<= 600 s"), "{e}");
    }
    // Each time within the cap, the plan not: 31 × 30 s.
    let p = VerticalJumpParams {
        cycles: 31,
        support_time: 30.0,
        ..paper
    };
    match jump_limit(&p) {
        GaitLimit::TooLong { duration, set_by } => {
            assert!((duration - p.duration()).abs() < 1e-9 && duration > MAX_DURATION);
            assert!(set_by.contains("cycles") && set_by.contains("support_time"));
        }
        other => panic!("{other:?}"),
    }
    for (strides, ts, tf) in [(32, 20.0, 0.08), (3, 100.0, 500.0)] {
        let p = RunParams {
            strides,
            support_time: ts,
            flight_time: tf,
            ..RunParams::default()
        };
        assert!(
            matches!(run_error(&p), RunError::Limit(GaitLimit::TooLong { set_by, .. }) if set_by.contains("strides")),
            "{strides}"
        );
    }
    let p = RunParams {
        flight_time: 1e4,
        ..RunParams::default()
    };
    assert!(matches!(
        run_error(&p),
        RunError::Invalid(InvalidParameter {
            field: "flight_time",
            ..
        })
    ));
}

#[test]
fn samples_are_capped_before_planning() {
    // Duration and dt each within their caps, the samples not: 500 s at 1e-5 s.
    let p = VerticalJumpParams {
        cycles: 1,
        support_time: 500.0,
        dt: MIN_DT,
        ..VerticalJumpParams::paper()
    };
    match jump_limit(&p) {
        GaitLimit::TooManySamples { dt, samples, .. } => {
            assert_eq!(dt, MIN_DT);
            assert!(samples > MAX_SAMPLES as f64);
        }
        other => panic!("{other:?}"),
    }
    let e = jump_limit(&p).to_string();
    assert!(
        e.starts_with("dt = 0.00001 s") && e.contains("at most 10000000"),
        "{e}"
    );
    let p = RunParams {
        strides: 32,
        support_time: 10.0,
        dt: MIN_DT,
        ..RunParams::default()
    };
    assert!(matches!(
        run_error(&p),
        RunError::Limit(GaitLimit::TooManySamples { .. })
    ));
}

#[test]
fn the_predicted_durations_are_the_plans() {
    for p in [VerticalJumpParams::paper(), VerticalJumpParams::hopping()] {
        let plan = vertical_jumps::<GAIT_PHASES>(&body(), &p).unwrap();
        assert!(
            (plan.duration() - p.duration()).abs() < 1e-9,
            "{} {}",
            plan.duration(),
            p.duration()
        );
    }
    let p = RunParams::default();
    let (plan, _) = run::<GAIT_PHASES>(&body(), &p).unwrap();
    assert!((plan.duration() - p.duration()).abs() < 1e-9);
}

/// The vertical force the plan's CoM motion asks of the ground in the first ticks of each
/// support after a flight, as a share of the weight: recomputed from the planned CoM
/// velocity by finite differences, `m (Δv_z/Δt + g) / (m g)`, not from the plan's own
/// acceleration or ground force.
fn landing_shares(p: &VerticalJumpParams) -> std::vec::Vec<f64> {
    let b = body();
    let plan = vertical_jumps::<GAIT_PHASES>(&b, p).unwrap();
    let mut planner = crate::planner::Planner::new(b, plan).unwrap();
    let mut shares = std::vec::Vec::new();
    let mut prev = *planner.current();
    // The first support tick's velocity differenced against the second's (the boundary
    // tick between flight and support belongs to neither side's acceleration).
    let mut landing: Option<f64> = None;
    while let Ok(s) = planner.advance([0.0; 2]) {
        let s = *s;
        if let Some(v0) = landing.take() {
            let a = (s.com.v[2] - v0) / p.dt;
            shares.push((a + b.gravity()) / b.gravity());
        }
        if prev.support_foot.is_none() && s.support_foot.is_some() {
            landing = Some(s.com.v[2]);
        }
        prev = s;
    }
    shares
}

#[test]
fn the_landing_load_is_the_share_of_the_weight_the_ground_carries_at_touchdown() {
    for (base, cycles) in [
        (VerticalJumpParams::paper(), 5),
        (VerticalJumpParams::hopping(), 8),
    ] {
        for load in [0.0, 0.5, 1.0] {
            let shares = landing_shares(&VerticalJumpParams {
                landing_load: load,
                ..base
            });
            assert_eq!(shares.len(), cycles, "one landing per flight");
            for s in shares {
                // One tick into a quintic whose jerk brings it off the boundary value.
                assert!((s - load).abs() < 0.05, "load {load}: planned {s}");
            }
        }
    }
    // The defaults: the paper's jump lands in free fall, the hop carries the weight.
    assert_eq!(VerticalJumpParams::paper().landing_load, 0.0);
    assert_eq!(VerticalJumpParams::hopping().landing_load, 1.0);
    for load in [-0.1, 1.5, f64::NAN] {
        let e = jump_invalid(&VerticalJumpParams {
            landing_load: load,
            ..VerticalJumpParams::hopping()
        });
        assert_eq!(
            (e.field, e.allowed),
            ("landing_load", "in [0, 1]"),
            "{load}"
        );
    }
}
