//! Gaits: the paper's jump, hopping, running. Flight physics, continuity at every phase
//! boundary, periodicity of running, determinism.
mod common;
use common::*;
use ezr::core::AngularVelocityModel::{Paper, TwistFree};
use ezr::core::flight::apex_and_flight_time;
use ezr::core::gait::{RunParams, VerticalJumpParams, run, vertical_jumps};
use ezr::core::plan::{Foot, PhaseLabel, Plan};
use ezr::core::planner::OrbitStats;
use ezr::core::{Planner, RigidBody, Sample};

fn samples<const N: usize>(body: &RigidBody, plan: Plan<N>) -> Vec<Sample> {
    let mut p = Planner::new(*body, plan).unwrap();
    let mut out = vec![Sample::default(); p.sample_count()];
    let n = p.fill(&mut out).unwrap();
    assert_eq!(n, out.len());
    assert!(p.is_finished());
    out
}

fn samples_and_orbit<const N: usize>(body: &RigidBody, plan: Plan<N>) -> (Vec<Sample>, OrbitStats) {
    let mut p = Planner::new(*body, plan).unwrap();
    let mut out = vec![Sample::default(); p.sample_count()];
    let n = p.fill(&mut out).unwrap();
    out.truncate(n);
    (out, *p.orbit_stats())
}

/// `[x, y, ẋ, ẏ]` of the CoM relative to the stance foot at every touchdown (first sample
/// of each support phase), y mirrored for the left foot.
fn touchdown_states(out: &[Sample]) -> Vec<[f64; 4]> {
    let mut v = vec![];
    for (i, s) in out.iter().enumerate() {
        let starts = i == 0 || out[i - 1].support_foot != s.support_foot;
        if let (true, Some(f), Some(c)) = (starts, s.support_foot, s.com_support) {
            let m = if f == Foot::Left { -1.0 } else { 1.0 };
            v.push([c.p[0], m * c.p[1], c.v[0], m * c.v[1]]);
        }
    }
    v
}

#[test]
fn running_stays_on_its_orbit_for_60_strides_and_after_a_push() {
    let body = unsymmetric();
    let p = RunParams {
        strides: 60,
        ..RunParams::default()
    };
    let (plan, _) = run::<128>(&body, &p).unwrap();
    let (out, stats) = samples_and_orbit(&body, plan);
    assert!(
        stats.touchdown_position < 1e-6 && stats.liftoff_position < 1e-6,
        "{stats:?}"
    );
    let design = touchdown_states(&out);
    // A 5 mm ZMP push held through stride 3 knocks the run off its orbit; the stride-level
    // deadbeat correction brings it back (the open-loop stride map is unstable: without it
    // the error would grow about twofold every stride).
    let mut pl = Planner::new(body, plan).unwrap();
    let mut all = vec![*pl.current()];
    while !pl.is_finished() {
        let push = if pl.current().phase_index == 6 {
            [0.005, -0.0025]
        } else {
            [0.0; 2]
        };
        all.push(pl.step(push).unwrap());
    }
    let pushed = touchdown_states(&all);
    let dev = |k: usize| {
        pushed[k]
            .iter()
            .zip(&design[k])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
    };
    assert!(dev(4) > 1e-3, "the push had no effect: {}", dev(4));
    assert!(
        dev(6) < 1e-4 * dev(4),
        "not corrected: {} then {}",
        dev(4),
        dev(6)
    );
    assert!(
        dev(59) < 1e-6,
        "still {} off the orbit at the last stride",
        dev(59)
    );
}

/// Flight intervals `(start index, end index)` of the sample sequence.
fn flights(out: &[Sample]) -> Vec<(usize, usize)> {
    let mut v = vec![];
    let mut i = 0;
    while i < out.len() {
        if out[i].phase == Some(PhaseLabel::Flight) {
            let j = i + out[i..]
                .iter()
                .position(|s| s.phase != Some(PhaseLabel::Flight))
                .unwrap_or(out.len() - i);
            v.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    v
}

/// Position and velocity of the CoM and the feet are continuous: over each tick the change
/// is what the velocity/acceleration bounds allow.
fn assert_continuous(out: &[Sample], dt: f64) {
    let amax = out
        .iter()
        .flat_map(|s| s.com.a)
        .fold(0.0f64, |m, a| m.max(a.abs()));
    let fvmax = out
        .iter()
        .flat_map(|s| {
            s.feet_velocity
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        })
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for w in out.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        for i in 0..3 {
            let dp = b.com.p[i] - a.com.p[i];
            let mid = 0.5 * (a.com.v[i] + b.com.v[i]) * dt;
            assert!(
                (dp - mid).abs() <= 1.01 * amax * dt * dt,
                "CoM position jump at t = {}: {dp} vs {mid}",
                b.t
            );
            assert!(
                (b.com.v[i] - a.com.v[i]).abs() <= 1.01 * amax * dt,
                "CoM velocity jump at t = {}",
                b.t
            );
            for f in 0..2 {
                // Each foot moves as its own velocities say (trapezoid rule): within 5 µm,
                // above the rule's error for a swing accelerating at tens of m/s² over 1 ms,
                // plus half the velocity change (a touchdown stops a foot within a tick). A planted foot (at rest
                // on both samples) does not move at all.
                let (va, vb) = (a.feet_velocity[f][i], b.feet_velocity[f][i]);
                let df = b.feet[f][i] - a.feet[f][i];
                let bound = if va == 0.0 && vb == 0.0 {
                    1e-12
                } else {
                    0.5 * (vb - va).abs() * dt + 5e-6
                };
                assert!(
                    (df - 0.5 * (va + vb) * dt).abs() <= bound,
                    "foot {f} jump at t = {}: moved {df} m with velocities {va}, {vb} m/s",
                    b.t
                );
                assert!(
                    df.abs() <= 1.01 * fvmax * dt + 1e-12,
                    "foot {f} jump at t = {}",
                    b.t
                );
            }
        }
    }
}

#[test]
fn paper_jump_flight_time_apex_and_continuity() {
    let p = VerticalJumpParams::paper();
    for body in [symmetric(), unsymmetric()] {
        let out = samples(&body, vertical_jumps::<16>(&body, &p).unwrap());
        let fl = flights(&out);
        assert_eq!(fl.len(), p.cycles);
        let (apex_gain, t_flight) = apex_and_flight_time(0.5 * G * p.flight_time, G);
        assert!((t_flight - p.flight_time).abs() < 1e-12);
        for &(i, j) in &fl {
            // Lift-off at the sample where the flight starts, touchdown where it ends.
            let dur = out[j].t - out[i].t;
            assert!((dur - p.flight_time).abs() < 1e-9, "flight {dur} s");
            assert!((out[i].com.v[2] - 0.5 * G * p.flight_time).abs() < 1e-9);
            let apex = out[i..j]
                .iter()
                .map(|s| s.com.p[2])
                .fold(f64::NEG_INFINITY, f64::max);
            // Sampled at 1 ms the apex is missed by at most g·(dt/2)²/2.
            let err = apex - (out[i].com.p[2] + apex_gain);
            assert!(
                err <= 1e-12 && err > -G * 0.0005 * 0.0005 / 2.0 - 1e-12,
                "apex error {err}"
            );
            assert!(
                out[i..j]
                    .iter()
                    .all(|s| s.grf_z == 0.0 && s.support_foot.is_none())
            );
            // The jumping foot leaves the ground and lands back on its foothold.
            let r = Foot::Right.index();
            assert!(
                out[i..j]
                    .iter()
                    .any(|s| s.feet[r][2] > 0.5 * p.foot_clearance)
            );
            assert!(
                out[j].feet[r]
                    .iter()
                    .zip(p.foothold)
                    .all(|(a, b)| (a - b).abs() < 1e-12)
            );
        }
        // Support phases between flights last T_s.
        for w in fl.windows(2) {
            assert!((out[w[1].0].t - out[w[0].1].t - p.support_time).abs() < 1e-9);
        }
        assert_continuous(&out, p.dt);
        assert!(
            out.iter()
                .filter(|s| s.support_foot.is_some())
                .all(|s| s.grf_z >= -1e-6)
        );
    }
}

#[test]
fn hopping_repeats_short_supports() {
    let p = VerticalJumpParams::hopping();
    let body = unsymmetric();
    let out = samples(&body, vertical_jumps::<32>(&body, &p).unwrap());
    let fl = flights(&out);
    assert_eq!(fl.len(), p.cycles);
    for w in fl.windows(2) {
        assert!((out[w[1].0].t - out[w[0].1].t - p.support_time).abs() < 1e-9);
    }
    assert_continuous(&out, p.dt);
}

#[test]
fn running_is_periodic_with_zmp_inside_the_sole() {
    for (body, model) in [
        (symmetric(), TwistFree),
        (unsymmetric(), TwistFree),
        (point_mass(), Paper),
    ] {
        {
            let p = RunParams {
                model,
                ..RunParams::default()
            };
            let (plan, rep) = run::<32>(&body, &p).unwrap();
            assert!(rep.shooting_residual < 1e-12, "{rep:?}");
            let (out, stats) = samples_and_orbit(&body, plan);
            assert_eq!((stats.strides, stats.liftoffs), (p.strides, p.strides));
            assert!(
                stats.liftoff_position < 1e-6 && stats.liftoff_velocity < 1e-6,
                "{stats:?}"
            );
            assert!(
                stats.touchdown_position < 1e-6 && stats.touchdown_velocity < 1e-6,
                "{stats:?}"
            );
            // Independently of the planner's own figures: the touchdown state relative to
            // the foothold, mirrored for the left foot, is the same every stride.
            let td = touchdown_states(&out);
            assert_eq!(td.len(), p.strides);
            for w in td.windows(2) {
                let d = w[0]
                    .iter()
                    .zip(&w[1])
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(d < 1e-6, "stride-to-stride deviation {d}");
            }
            assert_eq!(flights(&out).len(), p.strides);
            // Alternating feet, ZMP inside each sole, never clamped.
            let mut last = None;
            for s in &out {
                if let (Some(f), Some(z)) = (s.support_foot, s.zmp) {
                    let sole = if f == Foot::Right {
                        p.sole
                    } else {
                        p.sole.mirrored()
                    };
                    assert!(sole.contains(z) && !s.zmp_clamped);
                    if last != Some(f) {
                        assert_ne!(last, Some(f));
                        last = Some(f);
                    }
                }
            }
            assert_continuous(&out, p.dt);
            // Average speed = stride length / (T_s + T_f): CoM x advances strides × L.
            let dx = out.last().unwrap().com.p[0] - out[0].com.p[0];
            assert!(
                (dx - p.strides as f64 * p.stride_length).abs() < 1e-6,
                "dx {dx}"
            );
            // Each swing foot lands on its foothold: stride k's touchdown foot.
            for (k, &(_, j)) in flights(&out).iter().enumerate() {
                let j = j.min(out.len() - 1);
                let f = if k % 2 == 0 { Foot::Left } else { Foot::Right };
                let want_x = (k + 1) as f64 * p.stride_length;
                assert!(
                    (out[j].feet[f.index()][0] - want_x).abs() < 1e-9
                        && out[j].feet[f.index()][2].abs() < 1e-12
                );
            }
        }
    }
}

/// Measured, not a bug: with eq. (7) the body yaws with the azimuth, so a CoM passing a few
/// centimetres beside the foot at 1 m/s spins at φ̇ ≈ v/ρ ≈ 18 rad/s and the gyroscopic
/// torque moves the periodic ZMP ~0.1-0.2 m: outside a 0.22 m × 0.12 m sole. The builder
/// must say so with a typed error rather than plan it.
#[test]
fn paper_model_cannot_run_periodically_within_the_sole() {
    for body in [symmetric(), unsymmetric()] {
        let p = RunParams {
            model: Paper,
            ..RunParams::default()
        };
        match run::<32>(&body, &p) {
            Err(ezr::core::gait::RunError::ZmpOutsidePolygon { stride: 0, zmp }) => {
                assert!(
                    !p.sole.contains(zmp) && zmp[0].hypot(zmp[1]) > 0.05,
                    "{zmp:?}"
                )
            }
            other => panic!("expected ZmpOutsidePolygon, got {other:?}"),
        }
    }
}

#[test]
fn same_inputs_give_bit_identical_outputs() {
    let body = unsymmetric();
    let bits = |v: &[Sample]| -> Vec<u64> {
        v.iter()
            .flat_map(|s| {
                s.com
                    .p
                    .iter()
                    .chain(&s.com.v)
                    .chain(&s.com.a)
                    .chain(s.feet.iter().flatten())
                    .chain(std::iter::once(&s.grf_z))
                    .map(|x| x.to_bits())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let jump = || {
        samples(
            &body,
            vertical_jumps::<16>(&body, &VerticalJumpParams::paper()).unwrap(),
        )
    };
    assert_eq!(bits(&jump()), bits(&jump()));
    let running = || samples(&body, run::<32>(&body, &RunParams::default()).unwrap().0);
    let (a, b) = (running(), running());
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(format!("{:?}", a.last()), format!("{:?}", b.last()));
}

/// The running swing foot, from the samples: it never goes below the ground, lifts about
/// `foot_height`, lands on its foothold with no horizontal speed and at `touchdown_speed`
/// downwards (differenced from the positions, not read from the velocity field), and the
/// trailing foot leaves the ground at once (8 mm up 30 ms after lift-off, where a height
/// that starts at rest with no acceleration, `s³`, is 2 mm up).
#[test]
fn running_swing_foot_lands_at_its_touchdown_speed() {
    let body = unsymmetric();
    for v in [0.0, 0.3, 0.5] {
        let p = RunParams {
            touchdown_speed: v,
            ..RunParams::default()
        };
        let (plan, _) = run::<32>(&body, &p).unwrap();
        let out = samples(&body, plan);
        let dt = p.dt;
        let t_swing = p.support_time + 2.0 * p.flight_time;
        let mut apex: f64 = 0.0;
        for s in &out {
            for f in s.feet {
                assert!(f[2] >= -1e-12, "below the ground: {f:?}");
                apex = apex.max(f[2]);
            }
        }
        assert!(
            apex >= 0.99 * p.foot_height && apex <= p.foot_height + 0.15 * v * t_swing,
            "apex {apex} for v = {v}"
        );
        let mut landings = 0;
        for i in 2..out.len() {
            let (a, b) = (&out[i - 1], &out[i]);
            let (Some(f), None) = (b.support_foot, a.support_foot) else {
                continue;
            };
            // `b` is the first support sample: its foot came down over the last flight tick.
            let k = f.index();
            let speed = (out[i - 2].feet[k][2] - a.feet[k][2]) / dt;
            let horizontal = ((a.feet[k][0] - out[i - 2].feet[k][0]) / dt).abs();
            assert!(
                (speed - v).abs() < 0.02,
                "landing at {speed} m/s, planned {v}"
            );
            assert!(horizontal < 0.01, "sliding in at {horizontal} m/s");
            assert!((a.feet[k][0] - b.feet[k][0]).abs() < 1e-3);
            landings += 1;
            // The other foot lifted off one flight before: 30 ms later it is 8 mm up.
            let j = f.other().index();
            let lo = (0..i)
                .rev()
                .find(|&n| out[n].support_foot.is_none() && out[n - 1].support_foot.is_some());
            if let Some(lo) = lo {
                let n = lo + (0.03 / dt) as usize;
                assert!(
                    out[n].feet[j][2] > 0.008,
                    "trailing foot at {} m",
                    out[n].feet[j][2]
                );
            }
        }
        assert!(landings >= 9, "{landings} landings");
    }
}

/// `Planner::touchdown_from`: restarting a support phase from its own planned state changes
/// nothing; from a CoM 5 mm behind, the phase's deadbeat correction brings the lift-off back
/// onto the designed orbit (to second order in the offset); it does nothing mid-phase, and
/// refuses a non-finite state.
#[test]
fn touchdown_from_a_measured_state_is_corrected_within_the_stride() {
    use ezr::core::planner::StepError;
    let body = unsymmetric();
    let (plan, _) = run::<32>(&body, &RunParams::default()).unwrap();
    let reference = samples(&body, plan);
    // Run to the first tick of the third support phase (index 4).
    let mut p = Planner::new(body, plan).unwrap();
    while p.current().phase_index != 4 {
        p.step([0.0; 2]).unwrap();
    }
    let i = p.current().tick as usize;
    let mut same = p;
    let c = same.current().com;
    assert!(same.touchdown_from(&c).unwrap());
    let mut behind = p;
    let mut c1 = c;
    c1.p[0] -= 0.005;
    assert!(behind.touchdown_from(&c1).unwrap());
    assert!((behind.current().com.p[0] - c1.p[0]).abs() < 1e-12);
    // Lift-off of this support: CoM relative to its foot, both ways.
    let liftoff = |pl: &mut Planner<32>| {
        let mut last = *pl.current();
        while pl.current().phase_index == 4 {
            last = *pl.current();
            pl.step([0.0; 2]).unwrap();
        }
        last.com_support.unwrap()
    };
    let (a, b) = (liftoff(&mut same), liftoff(&mut behind));
    let r = reference[i..]
        .iter()
        .take_while(|s| s.phase_index == 4)
        .last()
        .unwrap()
        .com_support
        .unwrap();
    for k in 0..2 {
        assert!((a.p[k] - r.p[k]).abs() < 1e-9 && (a.v[k] - r.v[k]).abs() < 1e-9);
        // Second order in the offset: 5 mm leaves under 5 µm (a 1 cm offset needs more ZMP
        // than the sole has, and the clamped correction leaves 1.7 mm).
        assert!(
            (b.p[k] - r.p[k]).abs() < 5e-6,
            "lift-off {k}: {} vs {}",
            b.p[k],
            r.p[k]
        );
        assert!(
            (b.v[k] - r.v[k]).abs() < 5e-5,
            "lift-off rate {k}: {} vs {}",
            b.v[k],
            r.v[k]
        );
    }
    // Not at a touchdown: nothing happens.
    let mut mid = p;
    mid.step([0.0; 2]).unwrap();
    let before = *mid.current();
    assert!(!mid.touchdown_from(&c1).unwrap());
    assert_eq!(*mid.current(), before);
    let mut bad = c;
    bad.v[2] = f64::NAN;
    let mut q = p;
    assert_eq!(
        q.touchdown_from(&bad),
        Err(StepError::NonFinite { field: "com.v.z" })
    );
    assert_eq!(*q.current(), *p.current());
}

/// A foot that meets the ground before the flight's planned end ends the flight there: the
/// support phase starts at the next tick from the flight's planned end, the plan's clock
/// jumps by the ticks skipped, and the rest of the plan is the same plan, that much
/// earlier.
#[test]
fn a_flight_ended_early_skips_to_the_planned_touchdown_and_keeps_the_rest_of_the_plan() {
    let body = RigidBody::point_mass(60.0, 9.81).unwrap();
    let p = VerticalJumpParams::hopping();
    let plan = vertical_jumps::<32>(&body, &p).unwrap();
    let whole = samples(&body, plan);
    let mut early = Planner::new(body, plan).unwrap();
    let foot = p.foot;
    // Into the first flight, 10 ticks before its planned end.
    let first_flight = whole
        .iter()
        .position(|s| s.phase == Some(PhaseLabel::Flight))
        .unwrap();
    let end = first_flight
        + whole[first_flight..]
            .iter()
            .position(|s| s.phase != Some(PhaseLabel::Flight))
            .unwrap();
    // Not in support, not the other foot, not earlier than allowed.
    assert_eq!(early.end_flight_early(foot, 1000), 0, "in support");
    while early.current().tick + 1 < whole[end - 10].tick {
        early.advance([0.0; 2]).unwrap();
    }
    assert_eq!(early.current().phase, Some(PhaseLabel::Flight));
    assert_eq!(
        early.end_flight_early(foot.other(), 1000),
        0,
        "the other foot"
    );
    assert_eq!(early.end_flight_early(foot, 5), 0, "too early");
    let skipped = early.end_flight_early(foot, 10);
    assert_eq!(skipped, 10);
    // The next sample is the planned touchdown's, to the bit, and so is every later one.
    let next = *early.advance([0.0; 2]).unwrap();
    assert_eq!(next, whole[end], "touchdown sample");
    let mut k = end;
    while let Ok(s) = early.advance([0.0; 2]) {
        k += 1;
        assert_eq!(*s, whole[k], "tick {k}");
    }
    assert_eq!(k + 1, whole.len());
    // At the flight's last tick there is nothing to skip.
    let mut late = Planner::new(body, plan).unwrap();
    while late.current().tick + 1 < whole[end].tick {
        late.advance([0.0; 2]).unwrap();
    }
    assert_eq!(late.end_flight_early(foot, 1000), 0);
}

/// The run's planner on the first tick of its second flight (phase 3), and its samples
/// had nothing changed.
fn at_a_flight_start() -> (RigidBody, Planner<32>, Vec<Sample>) {
    let body = unsymmetric();
    let p = RunParams {
        strides: 6,
        ..RunParams::default()
    };
    let (plan, _) = run::<32>(&body, &p).unwrap();
    let whole = samples(&body, plan);
    let mut pl = Planner::new(body, plan).unwrap();
    while pl.current().phase_index != 3 {
        pl.step([0.0; 2]).unwrap();
    }
    assert_eq!(pl.current().phase, Some(PhaseLabel::Flight));
    (body, pl, whole)
}

/// A flight restarted on its first tick flies the state it is given, and its landing foot
/// and every later foothold move by the shift; feet and CoM stay continuous from there.
#[test]
fn a_flight_restarted_at_lift_off_flies_the_measured_state_and_lands_on_the_moved_foothold() {
    use ezr::core::planner::StepError;
    use ezr::core::spherical::Cartesian;
    let (_, start, whole) = at_a_flight_start();
    let i0 = start.current().tick as usize;
    let mut c: Cartesian = start.current().com;
    c.p[0] -= 0.01;
    c.v[0] -= 0.1;
    c.v[1] += 0.02;
    let shift = [-0.04, 0.015];
    // Not on a flight's first tick: nothing changes.
    let mut later = start;
    later.step([0.0; 2]).unwrap();
    let before = *later.current();
    assert!(!later.restart_flight(&c, shift).unwrap());
    assert_eq!(*later.current(), before);
    // A state that is not finite: an error, the planner unchanged.
    let mut bad = c;
    bad.v[0] = f64::NAN;
    let mut q = start;
    assert_eq!(
        q.restart_flight(&bad, shift),
        Err(StepError::NonFinite { field: "com.v.x" })
    );
    assert_eq!(*q.current(), *start.current());
    // The restart.
    let mut pl = start;
    assert!(pl.restart_flight(&c, shift).unwrap());
    assert_eq!(pl.current().com.p, c.p);
    assert_eq!(pl.current().com.v, c.v);
    let mut out = vec![*pl.current()];
    while let Ok(s) = pl.step([0.0; 2]) {
        out.push(s);
    }
    // The flight is the projectile from the given state.
    let g = G;
    for s in out
        .iter()
        .take_while(|s| s.phase == Some(PhaseLabel::Flight))
    {
        let t = s.t - out[0].t;
        for k in 0..2 {
            assert!((s.com.p[k] - (c.p[k] + c.v[k] * t)).abs() < 1e-12);
        }
        assert!((s.com.p[2] - (c.p[2] + c.v[2] * t - 0.5 * g * t * t)).abs() < 1e-12);
    }
    // The landing foot lands on the moved foothold, and every later support stands on its
    // planned foothold moved by the shift (the samples of an unchanged plan, same tick).
    let mut supports = 0;
    for s in &out {
        let Some(f) = s.support_foot else { continue };
        let planned = whole[s.tick as usize].feet[f.index()];
        assert_eq!(whole[s.tick as usize].support_foot, Some(f));
        for k in 0..2 {
            assert!(
                (s.feet[f.index()][k] - planned[k] - shift[k]).abs() < 1e-12,
                "tick {}: stance foot at {:?}, planned {planned:?}",
                s.tick,
                s.feet[f.index()]
            );
        }
        supports += 1;
    }
    assert!(supports > 500, "{supports}");
    assert_eq!(out.last().unwrap().tick as usize + 1, whole.len());
    assert_continuous(&out, whole[1].t - whole[0].t);
    assert!(i0 > 0);
}

/// Where a touchdown at a velocity off the design should put the CoM: the foothold from
/// `OrbitTarget::placement` asks a smaller deadbeat ZMP ramp than landing at the designed
/// position (the least-squares minimum: moving it either way asks more), and both strides
/// lift off on the design.
#[test]
fn a_foothold_placed_for_the_measured_velocity_asks_a_smaller_zmp_ramp() {
    use ezr::core::plan::PhaseKind;
    use ezr::core::spherical::Cartesian;
    let (_, start, whole) = at_a_flight_start();
    let next = start.current().phase_index + 1;
    let (foothold, orbit) = match &start.plan().phase(next).unwrap().kind {
        PhaseKind::Support {
            foothold, phase, ..
        } => (*foothold, *phase.orbit().unwrap()),
        _ => panic!("not a support"),
    };
    let flight = start.plan().phase(next - 1).unwrap().duration();
    let mut c: Cartesian = start.current().com;
    c.v[0] -= 0.1;
    c.v[1] += 0.02;
    // The ramp the deadbeat correction asks for a touchdown at `rel` (CoM relative to the
    // foothold) with this velocity: |gain · δ|.
    let ramp = |rel: [f64; 2]| {
        let d = [
            rel[0] - orbit.touchdown[0],
            rel[1] - orbit.touchdown[1],
            c.v[0] - orbit.touchdown[2],
            c.v[1] - orbit.touchdown[3],
        ];
        orbit
            .gain
            .iter()
            .map(|row| row.iter().zip(&d).map(|(g, x)| g * x).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let placed = orbit.placement([c.v[0], c.v[1]]);
    let design = [orbit.touchdown[0], orbit.touchdown[1]];
    assert_eq!(
        orbit.placement([orbit.touchdown[2], orbit.touchdown[3]]),
        design
    );
    assert!(
        ramp(placed) < 0.5 * ramp(design),
        "{} {}",
        ramp(placed),
        ramp(design)
    );
    for k in 0..2 {
        for e in [-1e-4, 1e-4] {
            let mut p = placed;
            p[k] += e;
            assert!(ramp(p) > ramp(placed));
        }
    }
    // Fly both: land at the designed position and where placed, and compare the ZMP the
    // next support plans (its excursion from the unchanged plan's) and its lift-off.
    let stride = |rel: [f64; 2]| {
        let shift = [0, 1].map(|k| c.p[k] + c.v[k] * flight - rel[k] - foothold[k]);
        let mut pl = start;
        assert!(pl.restart_flight(&c, shift).unwrap());
        let mut zmp: f64 = 0.0;
        let mut last = *pl.current();
        while pl.current().phase_index <= next {
            let s = pl.step([0.0; 2]).unwrap();
            if let (Some(z), Some(zw)) = (s.zmp, whole[s.tick as usize].zmp) {
                if s.phase_index == next {
                    zmp = zmp.max((z[0] - zw[0]).hypot(z[1] - zw[1]));
                    last = s;
                }
            }
        }
        (zmp, last.com_support.unwrap())
    };
    let (zd, lo_d) = stride(design);
    let (zp, lo_p) = stride(placed);
    assert!(
        zp < 0.5 * zd,
        "ZMP excursion {zp} placed, {zd} at the design position"
    );
    // Both lift off near the design (deadbeat to first order): the placed one within
    // 0.1 mm and 1 mm/s (measured: 0.01 mm, 0.07 mm/s), the one landed at the designed
    // position, whose large ramp the linearisation serves worse, 3.7 mm and 24 mm/s off.
    let end = whole
        .iter()
        .rfind(|s| s.phase_index == next)
        .unwrap()
        .com_support
        .unwrap();
    let off = |lo: &Cartesian| {
        let p = (0..2)
            .map(|k| (lo.p[k] - end.p[k]).abs())
            .fold(0.0, f64::max);
        let v = (0..2)
            .map(|k| (lo.v[k] - end.v[k]).abs())
            .fold(0.0, f64::max);
        (p, v)
    };
    let (pp, vp) = off(&lo_p);
    let (pd, vd) = off(&lo_d);
    assert!(
        pp < 1e-4 && vp < 1e-3,
        "placed: {pp} m, {vp} m/s off the design"
    );
    assert!(
        pd > 10.0 * pp && vd > 10.0 * vp,
        "design position: {pd} m, {vd} m/s"
    );
}

/// A support phase re-planned at touchdown from a measured height and vertical speed: the
/// height starts there and rejoins the plan at the end of the phase's first height
/// segment, the rest of the phase as planned; the ZMP the planner resolves is the
/// reference's with that height (recomputed from the samples with the point mass's ZMP
/// equation); and what the phase cannot take is refused with the planner unchanged.
#[test]
fn a_support_phase_re_shot_at_touchdown_starts_from_the_measured_height() {
    use ezr::core::planner::StepError;
    use ezr::core::quintic::Boundary;
    let body = point_mass();
    let p = VerticalJumpParams::paper();
    let plan = vertical_jumps::<32>(&body, &p).unwrap();
    let whole = samples(&body, plan);
    let mut pl = Planner::new(body, plan).unwrap();
    // The first touchdown: the first support tick after a flight.
    while pl.current().phase != Some(PhaseLabel::Flight) {
        pl.step([0.0; 2]).unwrap();
    }
    while pl.current().phase == Some(PhaseLabel::Flight) {
        pl.step([0.0; 2]).unwrap();
    }
    let td = *pl.current();
    let foot = td.support_foot.unwrap().index();
    let z0 = td.com.p[2] - td.feet[foot][2];
    // Higher and slower than planned, as after an early contact.
    let start = Boundary::new(z0 + 0.004, td.com.v[2] + 0.15, td.com.a[2]);
    // Refused: not finite; a height below the foot; not on the phase's first tick.
    let mut q = pl;
    assert_eq!(
        q.reshoot_touchdown(Boundary::new(f64::NAN, 0.0, 0.0)),
        Err(StepError::NonFinite { field: "start.p" })
    );
    assert!(matches!(
        q.reshoot_touchdown(Boundary::new(-0.1, 0.0, 0.0)),
        Err(StepError::Support { .. })
    ));
    assert_eq!(*q.current(), td);
    let mut later = pl;
    later.step([0.0; 2]).unwrap();
    let before = *later.current();
    assert!(!later.reshoot_touchdown(start).unwrap());
    assert_eq!(*later.current(), before);
    // The re-shoot.
    assert!(pl.reshoot_touchdown(start).unwrap());
    let s0 = *pl.current();
    assert!((s0.com.p[2] - td.feet[foot][2] - start.p).abs() < 1e-12);
    assert!((s0.com.v[2] - start.v).abs() < 1e-12);
    let mut out = vec![s0];
    while let Ok(s) = pl.step([0.0; 2]) {
        out.push(s);
    }
    // Rejoins the plan: the crouch's bottom and everything after it as planned.
    let i0 = td.tick as usize;
    let first = plan.phase(td.phase_index).map(|ph| match &ph.kind {
        ezr::core::plan::PhaseKind::Support { phase, .. } => phase.z().segments()[0].duration(),
        _ => unreachable!(),
    });
    let bottom = (first.unwrap() / 1e-3).round() as usize;
    let mut moved = 0.0f64;
    for (k, s) in out.iter().enumerate() {
        let w = &whole[i0 + k];
        assert_eq!(s.tick, w.tick);
        let dz = (s.com.p[2] - w.com.p[2]).abs();
        if k < bottom {
            moved = moved.max(dz);
        } else if s.phase_index == td.phase_index {
            assert!(
                dz < 1e-9,
                "tick {k} after the touchdown: {dz} m off the plan"
            );
        }
        // The point mass's ZMP equation on the samples: the reference (0, 0), with the
        // re-shot height's acceleration.
        // (Where the ground carries at least a tenth of the weight: at the free-fall
        // touchdown the ZMP is undefined.)
        if let (Some(_), Some(f), true) = (s.zmp, s.support_foot, s.com.a[2] + G > 0.1 * G) {
            let o = s.feet[f.index()];
            for i in 0..2 {
                let x = s.com.p[i] - o[i];
                let zmp = x - (s.com.p[2] - o[2]) * s.com.a[i] / (s.com.a[2] + G);
                assert!(zmp.abs() < 1e-6, "tick {k}: ZMP {zmp} m");
            }
        }
    }
    assert!(moved > 3e-3, "the height barely moved: {moved}");
    assert_eq!(out.last().unwrap().tick as usize + 1, whole.len());
    // From the re-shot sample on, the CoM and the feet move continuously (the re-shot
    // segment meets the next one).
    assert_continuous(&out, whole[1].t - whole[0].t);
}
