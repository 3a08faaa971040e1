//! Every error class is a typed error naming the field; random valid and invalid models
//! and references give finite output or a typed error, never a panic or a NaN.
mod common;
use common::*;
use ezr::core::AngularVelocityModel::{Paper, TwistFree};
use ezr::core::gait::{JumpError, RunError, RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr::core::plan::{Foot, FootMotion, Phase, PhaseKind, Plan, PlanError};
use ezr::core::planner::StepError;
use ezr::core::quintic::{Boundary, Quintic};
use ezr::core::support::{
    SupportError, SupportIntegrator, SupportPhase, SupportState, ZSchedule, ZmpKnots,
};
use ezr::core::zmp_reference::SupportPolygon;
use ezr::core::{Inertia, Planner, RigidBody};
use proptest::prelude::*;

fn zs(d: f64, a: Boundary, b: Boundary) -> ZSchedule {
    ZSchedule::single(Quintic::new(d, a, b).unwrap())
}

#[test]
fn support_phase_errors() {
    let poly = big_polygon();
    let zmp = ZmpKnots::constant(0.0, 0.0, &poly).unwrap();
    let ok = zs(0.5, Boundary::rest(0.8), Boundary::rest(0.8));
    assert_eq!(
        SupportPhase::new(0.0, ok, zmp, poly, G),
        Err(SupportError::DurationNotPositive { duration: 0.0 })
    );
    assert!(matches!(
        SupportPhase::new(0.4, ok, zmp, poly, G),
        Err(SupportError::ScheduleDurationMismatch { .. })
    ));
    let low = zs(0.5, Boundary::rest(0.1), Boundary::rest(-0.1));
    assert!(matches!(
        SupportPhase::new(0.5, low, zmp, poly, G),
        Err(SupportError::HeightNotPositive { .. })
    ));
    // Falling faster than gravity while on the ground: the floor would have to pull.
    let pull = zs(0.2, Boundary::rest(0.8), Boundary::new(0.6, -3.0, -20.0));
    let e = SupportPhase::new(0.2, pull, zmp, poly, G).unwrap_err();
    assert!(matches!(e, SupportError::PullingForce { zdd_plus_g } if zdd_plus_g < 0.0));
    assert!(e.to_string().contains(">= 0"));
    let small = SupportPolygon::centered(0.1, 0.1).unwrap();
    let far = ZmpKnots::new(&[[0.0, 0.0, 0.0], [0.2, 0.2, 0.0]], &poly).unwrap();
    assert_eq!(
        SupportPhase::new(0.5, ok, far, small, G),
        Err(SupportError::ZmpOutsidePolygon {
            knot: 1,
            zmp: [0.2, 0.0]
        })
    );
    let ph = SupportPhase::new(0.5, ok, zmp, poly, G).unwrap();
    let body = unsymmetric();
    assert_eq!(
        SupportIntegrator::new(&body, TwistFree, &ph, SupportState::default(), -1e-3),
        Err(SupportError::StepNotPositive { dt: -1e-3 })
    );
    let nan = SupportState {
        s: [f64::NAN, 0.0],
        sd: [0.0; 2],
    };
    assert_eq!(
        SupportIntegrator::new(&body, TwistFree, &ph, nan, 1e-3),
        Err(SupportError::NonFinite { field: "s.x" })
    );
    // Falling over: the zenith limit stops the integration with a typed error.
    let tilted = SupportState {
        s: [0.5, 0.0],
        sd: [2.0, 0.0],
    };
    let mut it = SupportIntegrator::new(&body, TwistFree, &ph, tilted, 1e-3).unwrap();
    let err = (0..500)
        .find_map(|_| it.step(&body, TwistFree, &ph, [0.0; 2]).err())
        .unwrap();
    assert!(
        matches!(err, SupportError::ZenithLimit { theta, .. } if theta > ezr::core::support::MAX_ZENITH)
    );
}

fn support(d: f64, z: ZSchedule) -> Phase {
    let poly = big_polygon();
    Phase {
        kind: PhaseKind::Support {
            foot: Foot::Right,
            foothold: [0.0; 3],
            phase: SupportPhase::new(d, z, ZmpKnots::constant(0.0, 0.0, &poly).unwrap(), poly, G)
                .unwrap(),
        },
        feet: [FootMotion::Planted([0.0; 3]); 2],
    }
}

#[test]
fn plan_and_step_errors() {
    let init = SupportState::default();
    assert_eq!(
        Plan::<2>::new(0.0, TwistFree, init, 0.0, G).unwrap_err(),
        PlanError::StepNotPositive { dt: 0.0 }
    );
    assert!(matches!(
        Plan::<2>::new(1e-3, TwistFree, init, f64::NAN, G),
        Err(PlanError::NonFinite { field: "phi0" })
    ));
    let mut plan = Plan::<3>::new(1e-3, TwistFree, init, 0.0, G).unwrap();
    let fl = Phase {
        kind: PhaseKind::Flight { duration: 0.1 },
        feet: [FootMotion::Planted([0.0; 3]); 2],
    };
    assert_eq!(plan.push(fl), Err(PlanError::FirstPhaseNotSupport));
    let odd = support(0.0105, zs(0.0105, Boundary::rest(0.8), Boundary::rest(0.8)));
    assert!(matches!(
        plan.push(odd),
        Err(PlanError::DurationNotMultipleOfDt { index: 0, .. })
    ));
    // A support that ends at rest cannot be followed by a flight.
    plan.push(support(
        0.2,
        zs(0.2, Boundary::rest(0.8), Boundary::rest(0.8)),
    ))
    .unwrap();
    assert!(matches!(
        plan.push(fl),
        Err(PlanError::NoUpwardSpeed { index: 1, .. })
    ));
    let lower = support(0.2, zs(0.2, Boundary::rest(0.75), Boundary::rest(0.8)));
    assert!(matches!(
        plan.push(lower),
        Err(PlanError::Discontinuous {
            index: 1,
            quantity: "height",
            ..
        })
    ));
    let moving = support(
        0.2,
        zs(0.2, Boundary::new(0.8, 0.3, 0.0), Boundary::rest(0.8)),
    );
    assert!(matches!(
        plan.push(moving),
        Err(PlanError::Discontinuous {
            index: 1,
            quantity: "vertical velocity",
            ..
        })
    ));
    let up = support(
        0.2,
        zs(0.2, Boundary::rest(0.8), Boundary::new(0.85, 0.5, -G)),
    );
    plan.push(up).unwrap();
    plan.push(fl).unwrap();
    assert!(matches!(plan.push(fl), Err(PlanError::Full { .. })));
    let mut p2 = Plan::<4>::new(1e-3, TwistFree, init, 0.0, G).unwrap();
    p2.push(up).unwrap();
    p2.push(fl).unwrap();
    assert_eq!(p2.push(fl), Err(PlanError::ConsecutiveFlights { index: 2 }));
    // Landing at a different height than the projectile gives.
    let wrong = support(
        0.2,
        zs(0.2, Boundary::new(0.9, -0.48, -G), Boundary::rest(0.8)),
    );
    assert!(matches!(
        p2.push(wrong),
        Err(PlanError::Discontinuous {
            index: 2,
            quantity: "height",
            ..
        })
    ));

    // Tick errors: non-finite correction, finished plan; nothing produced is lost.
    let mut pl = Planner::new(unsymmetric(), plan).unwrap();
    assert_eq!(
        pl.step([f64::NAN, 0.0]),
        Err(StepError::NonFinite {
            field: "zmp_correction.x"
        })
    );
    let before = *pl.current();
    assert_eq!(
        pl.step([0.0, f64::INFINITY]),
        Err(StepError::NonFinite {
            field: "zmp_correction.y"
        })
    );
    assert_eq!(*pl.current(), before);
    while !pl.is_finished() {
        pl.step([0.0; 2]).unwrap();
    }
    assert_eq!(pl.step([0.0; 2]), Err(StepError::Finished));
    let other_g = Plan::<1>::new(1e-3, TwistFree, init, 0.0, 9.7).unwrap();
    assert!(matches!(
        Planner::new(unsymmetric(), other_g),
        Err(StepError::BadPlan)
    ));
}

#[test]
fn gait_builder_errors() {
    let body = unsymmetric();
    let bad = VerticalJumpParams {
        flight_time: -0.1,
        ..VerticalJumpParams::paper()
    };
    let e = vertical_jumps::<16>(&body, &bad).unwrap_err();
    assert!(matches!(e, JumpError::Invalid(p) if p.field == "flight_time"));
    assert!(e.to_string().contains("flight_time") && e.to_string().contains("> 0 s"));
    let tight = VerticalJumpParams {
        support_time: 0.5,
        ..VerticalJumpParams::paper()
    };
    assert!(
        matches!(vertical_jumps::<16>(&body, &tight), Err(JumpError::Invalid(p)) if p.field == "support_time")
    );
    // Too many jumps for the plan's capacity: found from the parameters, before planning,
    // naming the count and the most that fit (PlanError::Full is tested above).
    assert_eq!(
        vertical_jumps::<4>(&body, &VerticalJumpParams::paper()).unwrap_err(),
        JumpError::Limit(ezr::core::gait::GaitLimit::Count {
            field: "cycles",
            value: 5,
            max: 1
        })
    );
    let off = VerticalJumpParams {
        dt: 0.0007,
        ..VerticalJumpParams::paper()
    };
    assert!(matches!(
        vertical_jumps::<16>(&body, &off),
        Err(JumpError::Plan(PlanError::DurationNotMultipleOfDt { .. }))
    ));
    // A flight too long for the support: the push would need the ground to pull.
    let pull = VerticalJumpParams {
        flight_time: 0.6,
        ..VerticalJumpParams::paper()
    };
    assert!(matches!(
        vertical_jumps::<16>(&body, &pull),
        Err(JumpError::Support {
            error: SupportError::PullingForce { .. },
            ..
        })
    ));
    let long = RunParams {
        stride_length: 1.2,
        ..RunParams::default()
    };
    assert!(matches!(
        run::<32>(&body, &long),
        Err(RunError::ZmpOutsidePolygon { .. })
    ));
    let neg = RunParams {
        foot_height: f64::NAN,
        ..RunParams::default()
    };
    assert!(
        matches!(run::<32>(&body, &neg), Err(RunError::Invalid(p)) if p.field == "foot_height")
    );
    let up = RunParams {
        touchdown_speed: -0.1,
        ..RunParams::default()
    };
    assert!(
        matches!(run::<32>(&body, &up), Err(RunError::Invalid(p)) if p.field == "touchdown_speed")
    );
}

#[test]
fn zmp_correction_moves_the_zmp_and_is_clamped_to_the_sole() {
    let body = unsymmetric();
    let mut p = Planner::new(
        body,
        vertical_jumps::<16>(&body, &VerticalJumpParams::paper()).unwrap(),
    )
    .unwrap();
    let s = p.step([0.01, -0.005]).unwrap();
    assert_eq!(s.zmp, Some([0.01, -0.005]));
    assert!(!s.zmp_clamped);
    let s = p.step([1.0, 0.0]).unwrap();
    assert_eq!(s.zmp, Some([0.11, 0.0]));
    assert!(s.zmp_clamped);
    // The correction changes the motion: the CoM accelerates backwards (away from the ZMP).
    assert!(s.com.a[0] < 0.0);
}

/// A physical inertia tensor, kg·m²: principal moments `a`, `b` and `c ∈ [|a − b|, a + b]`
/// (so the triangle inequalities hold), turned by the rotation of the unit quaternion
/// `quat` (normalised here): `R diag(a, b, c) Rᵀ`, a full tensor with products of inertia.
fn rotated_tensor(a: f64, b: f64, c_share: f64, quat: [f64; 4]) -> [[f64; 3]; 3] {
    let c = (a - b).abs() + c_share * (a + b - (a - b).abs());
    let n = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
    let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        quat[0] / n,
        quat[1] / n,
        quat[2] / n,
        quat[3] / n,
    ));
    let r = q.to_rotation_matrix().into_inner();
    let m = r * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(a, b, c)) * r.transpose();
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| 0.5 * (m[(i, j)] + m[(j, i)])))
}

/// A quaternion away from zero (normalised by `rotated_tensor`).
fn quat_strategy() -> impl Strategy<Value = [f64; 4]> {
    prop::array::uniform4(-1.0f64..1.0).prop_filter("away from zero", |q| {
        q.iter().map(|v| v * v).sum::<f64>() > 0.01
    })
}

/// Random tensors that are not a body's: asymmetric, not positive definite, or breaking a
/// triangle inequality, built so that each case breaks exactly the rule it names.
fn invalid_tensor_strategy() -> impl Strategy<Value = ([[f64; 3]; 3], &'static str)> {
    (
        0.5f64..10.0,
        0.5f64..10.0,
        0.0f64..1.0,
        quat_strategy(),
        0usize..3,
        0.05f64..5.0,
    )
        .prop_map(|(a, b, share, quat, kind, d)| match kind {
            0 => {
                let mut m = rotated_tensor(a, b, share, quat);
                m[0][1] += d; // m[1][0] unchanged: asymmetric
                (m, "symmetric")
            }
            1 => (rotated_tensor(a, -d, share.min(0.0), quat), "positive"),
            _ => {
                // c beyond a + b by d.
                let (a, b) = (a, b);
                let c_share = 1.0 + d / (a + b - (a - b).abs()).max(1e-9);
                (rotated_tensor(a, b, c_share, quat), "triangle")
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    /// Every generated body is valid (the model is accepted: a rejection fails the case),
    /// so every case reaches the integrator, which runs 300 ticks or stops with a typed
    /// error; every state it returns is finite.
    #[test]
    fn random_valid_models_reach_the_integrator_and_stay_finite_or_typed(
        mass in 1.0f64..120.0,
        a in 0.05f64..12.0, b in 0.05f64..12.0, c_share in 0.0f64..1.0, quat in quat_strategy(),
        // A CoM height schedule the phase accepts (no pulling force: |z̈| < g).
        z0 in 0.5f64..1.0, dz in -0.05f64..0.05, v1 in -0.3f64..0.3,
        knots in prop::collection::vec((0.0f64..0.3, -0.1f64..0.1, -0.05f64..0.05), 1..5),
        s0 in -0.3f64..0.3, s1 in -0.3f64..0.3, sd0 in -1.0f64..1.0, sd1 in -1.0f64..1.0,
        paper in any::<bool>(),
        corr in -0.3f64..0.3,
    ) {
        let m = rotated_tensor(a, b, c_share, quat);
        let body = RigidBody::new(mass, Inertia::from_matrix(m), G);
        prop_assert!(body.is_ok(), "a valid tensor was refused: {:?} ({:?})", m, body);
        let body = body.unwrap();
        let model = if paper { Paper } else { TwistFree };
        let poly = SupportPolygon::centered(0.22, 0.12).unwrap();
        let mut ks: Vec<[f64; 3]> = knots.iter().map(|k| [k.0, k.1, k.2]).collect();
        ks[0][0] = 0.0;
        ks.sort_by(|p, q| p[0].total_cmp(&q[0]));
        ks.dedup_by(|p, q| p[0] == q[0]);
        let zmp = ZmpKnots::new(&ks, &poly);
        prop_assert!(zmp.is_ok(), "{:?}", zmp);
        let q = Quintic::new(0.3, Boundary::rest(z0), Boundary::new(z0 + dz, v1, 0.0)).unwrap();
        let ph = SupportPhase::new(0.3, ZSchedule::single(q), zmp.unwrap(), poly, G);
        prop_assert!(ph.is_ok(), "{:?}", ph);
        let ph = ph.unwrap();
        let init = SupportState { s: [s0, s1], sd: [sd0, sd1] };
        let it = SupportIntegrator::new(&body, model, &ph, init, 1e-3);
        prop_assert!(it.is_ok(), "{:?}", it.err());
        let mut it = it.unwrap();
        for _ in 0..300 {
            match it.step(&body, model, &ph, [corr, -corr]) {
                Ok(_) => {
                    let st = it.state();
                    prop_assert!(st.s.iter().chain(&st.sd).chain(&it.sdd()).all(|v| v.is_finite()));
                }
                Err(e) => { prop_assert!(!e.to_string().is_empty()); break; }
            }
        }
    }

    /// Every invalid tensor is refused, by the rule it breaks.
    #[test]
    fn random_invalid_models_are_refused_by_the_rule_they_break(
        mass in 1.0f64..120.0,
        (m, rule) in invalid_tensor_strategy(),
    ) {
        let e = RigidBody::new(mass, Inertia::from_matrix(m), G);
        prop_assert!(e.is_err(), "{rule}: accepted {:?}", m);
        let text = e.unwrap_err().to_string();
        prop_assert!(text.contains(rule), "{rule}: {text}");
    }

    /// A mass that is not finite and positive is refused by name, whatever the tensor.
    #[test]
    fn random_bad_masses_are_refused_by_name(
        mass in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), -120.0f64..=0.0],
        a in 0.05f64..12.0, b in 0.05f64..12.0, c_share in 0.0f64..1.0, quat in quat_strategy(),
    ) {
        let e = RigidBody::new(mass, Inertia::from_matrix(rotated_tensor(a, b, c_share, quat)), G);
        prop_assert!(e.is_err());
        prop_assert!(e.unwrap_err().to_string().contains("mass"));
    }

    #[test]
    fn random_jump_and_run_parameters_are_finite_or_typed(
        tf in -0.05f64..0.4, ts in 0.05f64..1.0, len in -0.1f64..0.8, width in 0.0f64..0.4,
        z in 0.3f64..1.1, paper in any::<bool>(),
    ) {
        let body = unsymmetric();
        let model = if paper { Paper } else { TwistFree };
        let round = |x: f64| (x * 1000.0).round() / 1000.0;
        let jp = VerticalJumpParams { flight_time: round(tf), support_time: round(ts) + 0.6, z_stand: z, model, ..VerticalJumpParams::paper() };
        if let Ok(plan) = vertical_jumps::<16>(&body, &jp) {
            let mut p = Planner::new(body, plan).unwrap();
            while !p.is_finished() {
                match p.step([0.0; 2]) {
                    Ok(s) => prop_assert!(s.com.p.iter().chain(&s.com.v).all(|v| v.is_finite())),
                    Err(e) => { prop_assert!(!e.to_string().is_empty()); break; }
                }
            }
        }
        let rp = RunParams { strides: 3, flight_time: round(tf), support_time: round(ts), stride_length: len, lateral_offset: width, z_nominal: z, model, ..RunParams::default() };
        if let Ok((plan, rep)) = run::<8>(&body, &rp) {
            prop_assert!(rep.shooting_residual.is_finite());
            let mut p = Planner::new(body, plan).unwrap();
            while !p.is_finished() {
                match p.step([0.0; 2]) {
                    Ok(s) => prop_assert!(s.com.p.iter().chain(&s.com.v).chain(s.feet.iter().flatten()).all(|v| v.is_finite())),
                    Err(e) => { prop_assert!(!e.to_string().is_empty()); break; }
                }
            }
        }
    }
}

#[test]
fn state_observer_blends_towards_the_measured_state() {
    use ezr::core::spherical::Cartesian;
    let body = unsymmetric();
    let mut p = Planner::new(
        body,
        vertical_jumps::<16>(&body, &VerticalJumpParams::paper()).unwrap(),
    )
    .unwrap();
    let before = *p.current();
    // Gain 0: nothing moves; gain 1: the planner takes the measured state.
    p.blend_com(
        &Cartesian {
            p: [0.05, 0.02, 0.8],
            v: [0.1, 0.0, 0.0],
            a: [0.0; 3],
        },
        0.0,
    )
    .unwrap();
    assert_eq!(p.current().com.p, before.com.p);
    p.blend_com(
        &Cartesian {
            p: [0.05, 0.02, 0.8],
            v: [0.1, 0.0, 0.0],
            a: [0.0; 3],
        },
        1.0,
    )
    .unwrap();
    let c = p.current().com;
    assert!(
        (c.p[0] - 0.05).abs() < 1e-12
            && (c.p[1] - 0.02).abs() < 1e-12
            && (c.v[0] - 0.1).abs() < 1e-12
    );
    // The new state is resolved: the next tick starts from it with its own accelerations.
    assert!(c.a[0] != 0.0);
    let e = p
        .blend_com(
            &Cartesian {
                p: [0.0, 0.0, 0.8],
                ..Default::default()
            },
            1.5,
        )
        .unwrap_err();
    assert!(matches!(
        e,
        StepError::Support {
            error: SupportError::GainOutOfRange { gain: 1.5 },
            ..
        }
    ));
    assert_eq!(p.current().com.p, c.p, "a refused blend changes nothing");
}
