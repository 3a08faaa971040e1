//! Unit tests of the parent module: the caps on `dt`, duration and samples, and the
//! checked tick arithmetic.
use super::*;
use crate::gait::DEFAULT_SOLE;
use crate::quintic::Quintic;
use crate::support::{ZSchedule, ZmpKnots};
use crate::{Planner, RigidBody};

extern crate std;
use std::string::ToString;

const G: f64 = 9.81;

/// A standing support phase of `d` seconds (CoM 0.8 m above the sole).
fn stand(d: f64) -> Phase {
    let z = ZSchedule::single(Quintic::constant(d, 0.8).unwrap());
    let zmp = ZmpKnots::constant(0.0, 0.0, &DEFAULT_SOLE).unwrap();
    Phase {
        kind: PhaseKind::Support {
            foot: Foot::Right,
            foothold: [0.0; 3],
            phase: SupportPhase::new(d, z, zmp, DEFAULT_SOLE, G).unwrap(),
        },
        feet: [FootMotion::Planted([0.0; 3]); 2],
    }
}

fn flight(d: f64) -> Phase {
    Phase {
        kind: PhaseKind::Flight { duration: d },
        feet: [FootMotion::Planted([0.0; 3]); 2],
    }
}

fn plan<const N: usize>(dt: f64) -> Result<Plan<N>, PlanError> {
    Plan::new(
        dt,
        AngularVelocityModel::TwistFree,
        SupportState::default(),
        0.0,
        G,
    )
}

#[test]
fn dt_is_bounded_on_both_sides() {
    assert!(plan::<1>(MIN_DT).is_ok());
    assert!(plan::<1>(MAX_DT).is_ok());
    for dt in [
        MIN_DT * 0.99,
        1e-7,
        1e-9,
        f64::MIN_POSITIVE,
        MAX_DT * 1.01,
        1.0,
        1e300,
    ] {
        assert_eq!(plan::<1>(dt), Err(PlanError::StepOutOfRange { dt }), "{dt}");
    }
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(plan::<1>(dt), Err(PlanError::StepNotPositive { .. })),
            "{dt}"
        );
    }
    let msg = PlanError::StepOutOfRange { dt: 1e-7 }.to_string();
    assert!(
        msg.contains("dt = 0.0000001 s") && msg.contains("allowed 0.00001 to 0.1 s"),
        "{msg}"
    );
}

#[test]
fn range_words_match_the_constants() {
    // The static strings used in error messages say what the constants say.
    assert_eq!(MIN_DT, 1e-5);
    assert_eq!(MAX_DT, 0.1);
    assert_eq!(DT_RANGE, "1e-5 to 0.1 s");
    assert_eq!(MAX_DURATION, 600.0);
    assert_eq!(DURATION_RANGE, "> 0 s and <= 600 s");
}

#[test]
fn a_phase_longer_than_the_cap_is_refused_before_its_ticks_are_counted() {
    // 2e18 s at 1 ms would be 2e21 ticks (past u64), 1e20 s wraps any count; both and the
    // non-finite durations are refused by the duration cap, the plan unchanged.
    for d in [600.5, 1e12, 2e18, 1e20] {
        let mut p = plan::<2>(0.001).unwrap();
        assert_eq!(
            p.push(stand(d)),
            Err(PlanError::TooLong {
                index: 0,
                duration: d
            })
        );
        assert!(p.is_empty() && p.total_ticks() == 0);
    }
    let mut p = plan::<2>(0.001).unwrap();
    p.push(stand(0.5)).unwrap();
    for d in [f64::NAN, f64::INFINITY, 1e20] {
        assert!(
            matches!(p.push(flight(d)), Err(PlanError::TooLong { index: 1, .. })),
            "{d}"
        );
    }
    assert_eq!((p.len(), p.total_ticks()), (1, 500));
}

#[test]
fn the_plans_total_duration_is_capped() {
    let mut p = plan::<3>(0.01).unwrap();
    p.push(stand(400.0)).unwrap();
    let e = p.push(stand(300.0)).unwrap_err();
    assert!(
        matches!(e, PlanError::TooLong { index: 1, duration } if (duration - 700.0).abs() < 1e-6),
        "{e:?}"
    );
    assert!(e.to_string().contains("at most 600 s"), "{e}");
    assert_eq!((p.len(), p.total_ticks()), (1, 40_000));
    // Up to the cap exactly is fine.
    p.push(stand(200.0)).unwrap();
    assert_eq!(p.total_ticks(), 60_000);
    assert!((p.duration() - MAX_DURATION).abs() < 1e-9);
}

#[test]
fn the_sample_count_is_capped_and_fits_usize() {
    // At the smallest dt, MAX_SAMPLES - 1 ticks fit exactly; one tick more does not.
    let ticks = MAX_SAMPLES - 1;
    let mut p = plan::<2>(MIN_DT).unwrap();
    p.push(stand(ticks as f64 * MIN_DT)).unwrap();
    assert_eq!(p.total_ticks(), ticks);
    assert_eq!(p.sample_count(), MAX_SAMPLES as usize);
    let e = p.push(stand(MIN_DT)).unwrap_err();
    assert_eq!(
        e,
        PlanError::TooManySamples {
            index: 1,
            samples: MAX_SAMPLES + 1,
            dt: MIN_DT
        }
    );
    assert!(e.to_string().contains("at most 10000000"), "{e}");
    // Refused in one phase too: 100 s at 1e-5 s is 10^7 ticks, 10^7 + 1 samples.
    let mut q = plan::<1>(MIN_DT).unwrap();
    assert!(matches!(
        q.push(stand(100.0)),
        Err(PlanError::TooManySamples {
            index: 0,
            samples: 10_000_001,
            ..
        })
    ));
    assert_eq!(q.sample_count(), 1);
    // Every count the caps allow fits a 32-bit usize.
    assert!(MAX_SAMPLES <= u64::from(u32::MAX));
}

#[test]
fn tick_sums_are_exact_and_the_planner_agrees() {
    let mut p = plan::<4>(0.001).unwrap();
    for d in [0.25, 0.5, 0.125] {
        p.push(stand(d)).unwrap();
    }
    assert_eq!(p.total_ticks(), 875);
    assert_eq!(
        p.total_ticks(),
        (0..p.len()).map(|i| p.phase_ticks(i)).sum::<u64>()
    );
    assert_eq!(p.sample_count(), 876);
    assert!((p.duration() - 0.875).abs() < 1e-12);
    let body = RigidBody::point_mass(60.0, G).unwrap();
    let mut planner = Planner::new(body, p).unwrap();
    assert_eq!(planner.sample_count(), 876);
    let mut n = 1;
    while !planner.is_finished() {
        planner.advance([0.0; 2]).unwrap();
        n += 1;
    }
    assert_eq!(n, 876);
}

/// A rolling plan: a planner of capacity 2 runs five phases, each appended while the one
/// before runs and the run phases retired; indices stay global, the retired phases are
/// gone, the window is full at N, and the samples are those of the same plan built whole.
#[test]
fn a_rolling_plan_runs_more_phases_than_its_capacity_with_global_indices() {
    let dt = 1e-3;
    let body = RigidBody::point_mass(60.0, G).unwrap();
    let mut whole = plan::<8>(dt).unwrap();
    for _ in 0..5 {
        whole.push(stand(0.05)).unwrap();
    }
    let mut rolling = plan::<2>(dt).unwrap();
    rolling.push(stand(0.05)).unwrap();
    rolling.push(stand(0.05)).unwrap();
    // Two held: full, the phase handed back.
    assert!(matches!(
        rolling.push(stand(0.05)),
        Err(PlanError::Full { .. })
    ));
    let mut a = Planner::new(body, whole).unwrap();
    let mut b = Planner::new(body, rolling).unwrap();
    let mut pushed = 2;
    while !a.is_finished() {
        let sa = *a.advance([0.0; 2]).unwrap();
        let sb = *b.advance([0.0; 2]).unwrap();
        assert_eq!(sa, sb, "tick {}", sa.tick);
        if b.phase_index() + 1 == pushed && pushed < 5 {
            b.retire_done();
            assert_eq!(b.plan().first(), b.phase_index());
            assert!(b.plan().phase(b.phase_index() - 1).is_none());
            b.push_phase(stand(0.05)).unwrap();
            pushed += 1;
        }
    }
    assert!(b.is_finished());
    assert_eq!(b.current().phase_index, 4);
    assert_eq!(b.plan().len(), 5);
    assert_eq!(b.plan().total_ticks(), 250);
    // A finished planner takes no more phases.
    assert!(matches!(
        b.push_phase(stand(0.05)),
        Err(crate::planner::PushPhaseError::Finished { .. })
    ));
}

/// The caps apply to the phases held: a rolling plan goes past `MAX_DURATION` in all.
#[test]
fn a_rolling_plan_is_capped_by_the_phases_it_holds_not_by_all_it_ran() {
    let mut p = plan::<2>(0.1).unwrap();
    for i in 0..8 {
        p.retire_before(i);
        p.push(stand(250.0)).unwrap();
    }
    assert!((p.duration() - 2000.0).abs() < 1e-9);
    assert_eq!((p.first(), p.len()), (6, 8));
    // The same phases held at once: the third would make 750 s, refused, the plan unchanged.
    let mut q = plan::<8>(0.1).unwrap();
    q.push(stand(250.0)).unwrap();
    q.push(stand(250.0)).unwrap();
    assert!(matches!(
        q.push(stand(250.0)),
        Err(PlanError::TooLong { index: 2, .. })
    ));
    assert_eq!(q.len(), 2);
}

#[test]
fn a_phase_translated_whole_is_the_plans_translation_after_both_feet_moved() {
    // A run: after its first flight is translated, every phase from the third on (both
    // feet have landed or stood on moved footholds by then) is that phase translated whole.
    let body = RigidBody::point_mass(60.0, 9.81).unwrap();
    let (plan, _) = crate::gait::run::<64>(&body, &crate::gait::RunParams::default()).unwrap();
    let d = [0.03, -0.02];
    let flight = (0..plan.len())
        .find(|&i| matches!(plan.phase(i).unwrap().kind, PhaseKind::Flight { .. }))
        .unwrap();
    let mut moved = plan;
    moved.translate_from(flight, d);
    for i in flight + 3..plan.len() {
        assert_eq!(
            plan.phase(i).unwrap().translated(d),
            *moved.phase(i).unwrap(),
            "phase {i}"
        );
    }
    assert_eq!(
        plan.phase(0).unwrap().translated([0.0; 2]),
        *plan.phase(0).unwrap()
    );
}
