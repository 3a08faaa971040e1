//! Unit tests of the parent module: a stand's ZMP box against the soles it joins, a stand
//! held still, the CoM against the linear inverted pendulum's closed form, the plan's
//! rules, and a stand handing over to single support.
use super::*;
use crate::angular::AngularVelocityModel;
use crate::body::{Inertia, RigidBody};
use crate::gait::DEFAULT_SOLE;
use crate::plan::{Foot, Plan, PlanError};
use crate::planner::Planner;
use crate::quintic::Quintic;
use crate::support::SupportState;

extern crate std;
use std::vec::Vec;

const G: f64 = 9.81;
const DT: f64 = 1e-3;
const Z0: f64 = 0.8;
const FEET: [[f64; 3]; 2] = [[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]];

fn held(d: f64) -> ZSchedule {
    ZSchedule::single(Quintic::constant(d, Z0).unwrap())
}

fn plan_of(phases: &[Phase]) -> Result<Plan<8>, PlanError> {
    let mut p = Plan::new(
        DT,
        AngularVelocityModel::TwistFree,
        SupportState::default(),
        0.0,
        G,
    )?;
    for ph in phases {
        p.push(*ph)?;
    }
    Ok(p)
}

fn run(body: RigidBody, plan: Plan<8>) -> Vec<crate::Sample> {
    let mut planner = Planner::new(body, plan).unwrap();
    let mut out = std::vec![*planner.current()];
    while !planner.is_finished() {
        out.push(*planner.advance([0.0; 2]).unwrap());
    }
    out
}

#[test]
fn the_double_support_box_is_the_soles_hull_side_by_side_and_inside_it_staggered() {
    let s = DEFAULT_SOLE;
    // Side by side: the bounding box of both soles, about the midpoint.
    let b = SupportPolygon::double_support([0.0, 0.1], [0.0, -0.1], &s, [0.0, 0.0]).unwrap();
    assert_eq!((b.x_min, b.x_max), (s.x_min, s.x_max));
    assert_eq!((b.y_min, b.y_max), (-0.1 - s.y_max, 0.1 + s.y_max));
    // Left foot 5 cm ahead: each corner lies in one sole (so the box is in their hull),
    // and the box is shorter than either sole by the stagger.
    let (l, r) = ([0.05, 0.1], [0.0, -0.1]);
    let b = SupportPolygon::double_support(l, r, &s, [0.025, 0.0]).unwrap();
    assert!((b.x_max - b.x_min - (s.x_max - s.x_min - 0.05)).abs() < 1e-12);
    let left = |p: [f64; 2]| s.contains([p[0] - l[0], p[1] - l[1]]);
    let right = |p: [f64; 2]| s.mirrored().contains([p[0] - r[0], p[1] - r[1]]);
    for (x, y) in [
        (b.x_min, b.y_min),
        (b.x_max, b.y_min),
        (b.x_min, b.y_max),
        (b.x_max, b.y_max),
    ] {
        let p = [x + 0.025, y];
        assert!(left(p) || right(p), "corner {p:?}");
    }
    // Soles apart along x, or the left foot on the right: no box.
    for (l, r) in [([0.3, 0.1], [0.0, -0.1]), ([0.0, -0.3], [0.0, -0.1])] {
        assert_eq!(
            SupportPolygon::double_support(l, r, &s, [0.0, 0.0]),
            Err(ZmpReferenceError::EmptyPolygon),
            "{l:?} {r:?}"
        );
    }
}

/// With the ZMP under the CoM the stand is an equilibrium, for a point mass and for a body
/// whose inertia has products (the angular-momentum rate is zero at rest, whatever the
/// tensor): the CoM stays where it is, to the last bits.
#[test]
fn a_stand_with_its_zmp_under_the_com_holds_still() {
    let inertia = Inertia::from_products(2.0, 1.5, 0.8, 0.1, -0.05, 0.02);
    for body in [
        RigidBody::point_mass(60.0, G).unwrap(),
        RigidBody::new(60.0, inertia, G).unwrap(),
    ] {
        let stand = stand_phase(FEET, &DEFAULT_SOLE, held(1.0), &[[0.0, 0.0, 0.0]], G).unwrap();
        let samples = run(body, plan_of(&[stand]).unwrap());
        assert_eq!(samples.len(), 1001);
        for s in &samples {
            assert!(
                s.com.p[0].abs() < 1e-12 && s.com.p[1].abs() < 1e-12,
                "{:?}",
                s.com
            );
            assert!((s.com.p[2] - Z0).abs() < 1e-12 && s.com.v.iter().all(|v| v.abs() < 1e-12));
            assert_eq!(s.phase, Some(crate::plan::PhaseLabel::Stand));
            assert_eq!(s.support_foot, None);
            assert_eq!(s.feet, [FEET[0], FEET[1]]);
            assert!((s.grf_z - 60.0 * G).abs() < 1e-9);
        }
    }
}

/// At a constant height a point mass obeys `ẍ = ω² (x − X(t))`, `ω² = g / z`: for a ZMP
/// ramp `X = X₀ + k t` from rest at `x₀`, `x(t) = X₀ + k t + (x₀ − X₀) cosh ωt − (k / ω)
/// sinh ωt`. The stand's RK4 ticks against that closed form, and the sample's ZMP against
/// the reference.
#[test]
fn a_stands_com_follows_the_linear_inverted_pendulum_closed_form() {
    let (x0, k, t_end) = (0.03, 0.05, 0.5);
    let stand = stand_phase(
        FEET,
        &DEFAULT_SOLE,
        held(t_end),
        &[[0.0, x0, 0.0], [t_end, x0 + k * t_end, 0.0]],
        G,
    )
    .unwrap();
    let samples = run(
        RigidBody::point_mass(60.0, G).unwrap(),
        plan_of(&[stand]).unwrap(),
    );
    let w = (G / Z0).sqrt();
    let mut worst: f64 = 0.0;
    for s in &samples {
        let t = s.t;
        let want = x0 + k * t + (0.0 - x0) * (w * t).cosh() - (k / w) * (w * t).sinh();
        worst = worst.max((s.com.p[0] - want).abs());
        assert!(s.com.p[1].abs() < 1e-12);
        let zmp = s.zmp.unwrap();
        assert!((zmp[0] - (x0 + k * t)).abs() < 1e-12, "{t}: {zmp:?}");
    }
    // The pendulum moved (several cm), and RK4 at 1 ms is on the closed form to 1e-9 m.
    assert!(samples.last().unwrap().com.p[0] < -0.02);
    assert!(worst < 1e-9, "largest error {worst} m");
}

#[test]
fn a_plan_starts_standing_and_a_stand_keeps_both_feet_on_the_ground() {
    let stand = stand_phase(FEET, &DEFAULT_SOLE, held(0.5), &[[0.0, 0.0, 0.0]], G).unwrap();
    assert!(plan_of(&[stand]).is_ok());
    // A foot off the ground, or planted at another height than the stand's origin.
    for feet in [
        [
            FootMotion::Tucked([0.0, 0.1, -0.5]),
            FootMotion::Planted(FEET[1]),
        ],
        [
            FootMotion::Planted(FEET[0]),
            FootMotion::Planted([0.0, -0.1, 0.01]),
        ],
    ] {
        let bad = Phase { feet, ..stand };
        assert_eq!(
            plan_of(&[bad]),
            Err(PlanError::StandFeetNotPlanted { index: 0 })
        );
    }
    // A flight needs the stand to end rising; a stand after a phase at another height is
    // refused.
    let flight = Phase {
        kind: PhaseKind::Flight { duration: 0.1 },
        ..stand
    };
    assert!(matches!(
        plan_of(&[stand, flight]),
        Err(PlanError::NoUpwardSpeed { index: 1, .. })
    ));
    let lower = stand_phase(
        FEET,
        &DEFAULT_SOLE,
        ZSchedule::single(Quintic::constant(0.5, Z0 - 0.01).unwrap()),
        &[[0.0, 0.0, 0.0]],
        G,
    )
    .unwrap();
    assert!(matches!(
        plan_of(&[stand, lower]),
        Err(PlanError::Discontinuous { index: 1, .. })
    ));
    // Errors name what is wrong.
    assert_eq!(
        stand_phase(
            [[0.0, 0.1, 0.0], [0.0, -0.1, 0.02]],
            &DEFAULT_SOLE,
            held(0.5),
            &[[0.0, 0.0, 0.0]],
            G
        ),
        Err(StandError::FeetNotLevel {
            left: 0.0,
            right: 0.02
        })
    );
    assert!(matches!(
        stand_phase(FEET, &DEFAULT_SOLE, held(0.5), &[[0.0, 0.0, 0.5]], G),
        Err(StandError::Zmp(ZmpReferenceError::OutsidePolygon { .. }))
    ));
    assert_eq!(
        stand_phase(
            [[f64::NAN, 0.1, 0.0], FEET[1]],
            &DEFAULT_SOLE,
            held(0.5),
            &[[0.0; 3]],
            G
        ),
        Err(StandError::NonFinite { field: "left" })
    );
}

/// From a stand to single support on the right foot: the support phase starts from the
/// CoM state the stand ends with, re-expressed about the foothold. Checked against the
/// pendulum's closed form at the boundary.
#[test]
fn from_a_stand_the_com_carries_over_into_single_support() {
    let (x0, t_stand) = (0.02, 0.3);
    let stand = stand_phase(FEET, &DEFAULT_SOLE, held(t_stand), &[[0.0, x0, 0.0]], G).unwrap();
    let foothold = FEET[1];
    let support = Phase {
        kind: PhaseKind::Support {
            foot: Foot::Right,
            foothold,
            phase: SupportPhase::new(
                0.2,
                held(0.2),
                ZmpKnots::constant(0.0, 0.05, &DEFAULT_SOLE).unwrap(),
                DEFAULT_SOLE,
                G,
            )
            .unwrap(),
        },
        feet: [FootMotion::Planted(FEET[0]), FootMotion::Planted(foothold)],
    };
    let samples = run(
        RigidBody::point_mass(60.0, G).unwrap(),
        plan_of(&[stand, support]).unwrap(),
    );
    let w = (G / Z0).sqrt();
    let k = (t_stand / DT).round() as usize;
    let b = &samples[k];
    assert_eq!(b.phase_index, 1);
    assert_eq!(b.support_foot, Some(Foot::Right));
    let want_x = x0 - x0 * (w * t_stand).cosh();
    let want_v = -x0 * w * (w * t_stand).sinh();
    assert!(
        (b.com.p[0] - want_x).abs() < 1e-9,
        "{:?} against {want_x}",
        b.com
    );
    assert!(
        (b.com.v[0] - want_v).abs() < 1e-8,
        "{:?} against {want_v}",
        b.com
    );
    assert!(b.com.p[1].abs() < 1e-12);
    // About the foothold now: the support frame's CoM is the world one less the foothold.
    let rel = b.com_support.unwrap();
    for i in 0..3 {
        assert!((rel.p[i] - (b.com.p[i] - foothold[i])).abs() < 1e-12);
    }
    assert_eq!(samples[k - 1].support_foot, None);
}
