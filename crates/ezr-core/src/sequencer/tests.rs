//! Unit tests of the parent module: the commanded timeline stand → run → faster → stop →
//! stand against what it was asked (speeds from the CoM samples, rest at the end, the ZMP
//! never clamped), the ZMP recomputed from the CoM samples of a point mass, the feet, the
//! command and parameter errors, and a stop during the shift onto the first foot.
use super::*;
use crate::body::Inertia;
use crate::plan::PhaseLabel;

extern crate std;
use std::vec::Vec;

const DT: f64 = 0.001;

fn body() -> RigidBody {
    // A human-scale body with an unsymmetrical inertia tensor (products of inertia).
    let i = Inertia::from_urdf(6.0, 0.1, 0.3, 5.5, -0.2, 1.8);
    RigidBody::new(60.0, i, 9.81).unwrap()
}

/// Run `ticks` ticks, giving `commands` (tick, command) on their ticks; the samples from
/// the first, and the status after each tick.
fn run(
    body: RigidBody,
    commands: &[(u64, GaitCommand)],
    ticks: u64,
) -> (Sequencer, Vec<Sample>, Vec<CommandStatus>) {
    let mut s = Sequencer::new(body, SequencerParams::default()).unwrap();
    let mut out = std::vec![*s.current()];
    let mut status = std::vec![*s.status()];
    for k in 0..ticks {
        for (t, c) in commands {
            if *t == k {
                s.command(*c).unwrap();
            }
        }
        out.push(*s.advance([0.0; 2]).unwrap());
        status.push(*s.status());
    }
    (s, out, status)
}

/// Ticks of the touchdowns (a flight's last sample is followed by a support's first).
fn touchdowns(out: &[Sample]) -> Vec<usize> {
    (1..out.len())
        .filter(|&k| {
            out[k - 1].phase == Some(PhaseLabel::Flight)
                && out[k].phase == Some(PhaseLabel::Support)
        })
        .collect()
}

/// Mean forward CoM speed over the last `n` strides (touchdown to touchdown) before tick
/// `before`, m/s.
fn mean_speed(out: &[Sample], before: usize, n: usize) -> f64 {
    let td: Vec<usize> = touchdowns(out)
        .into_iter()
        .filter(|&k| k < before)
        .collect();
    assert!(td.len() > n, "only {} touchdowns before {before}", td.len());
    let (a, b) = (td[td.len() - 1 - n], td[td.len() - 1]);
    (out[b].com.p[0] - out[a].com.p[0]) / ((b - a) as f64 * DT)
}

const TIMELINE: [(u64, GaitCommand); 3] = [
    (
        500,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        },
    ),
    (
        5000,
        GaitCommand::Run {
            speed: 1.5,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        },
    ),
    (8000, GaitCommand::Stand),
];

/// The timeline of the issue without its turn and jumps, from standing: the steady strides
/// run at the commanded speeds (within 1 %: the orbit's speed is the design's), the speed
/// changes over strides that the sole limits (reported as clamped), the stop is deferred
/// until a landing fits, and the robot ends standing at rest between its feet, both feet
/// flat. The ZMP the planner used never had to be clamped to its polygon: every designed
/// phase, with the deadbeat corrections, kept it inside.
#[test]
fn from_standing_it_runs_at_the_commanded_speeds_and_stops_standing_at_rest() {
    let (s, out, status) = run(body(), &TIMELINE, 13_000);
    // Steady strides: the three before each change of command.
    for (until, speed) in [(5000, 1.0), (8000, 1.5)] {
        let v = mean_speed(&out, until, 3);
        assert!((v - speed).abs() < 0.01 * speed, "{v} for {speed}");
    }
    // The first strides accelerate, each at most what the sole allows, reported.
    let clamped: Vec<f64> = status
        .iter()
        .filter_map(|st| match st.limit {
            Some(Limit::SpeedClamped { speed }) => Some(speed),
            _ => None,
        })
        .collect();
    assert!(!clamped.is_empty());
    assert!(
        clamped
            .windows(2)
            .all(|w| w[1] >= w[0] - 1e-12 || w[1] < 1.0)
    );
    assert!(
        status
            .iter()
            .any(|st| st.limit == Some(Limit::StopDeferred))
    );
    assert!(
        status
            .iter()
            .all(|st| !matches!(st.limit, Some(Limit::NoFeasibleStride { .. })))
    );
    // It started standing and ends standing at rest.
    let last = out.last().unwrap();
    assert_standing_at_rest(last);
    assert!(last.feet[0][0] > 7.0, "it ran {} m", last.feet[0][0]);
    assert_eq!(s.status().applied, GaitCommand::Stand);
    // The ZMP was never clamped.
    assert!(out.iter().all(|x| !x.zmp_clamped));
    // The designs chain: each support starts within 0.5 mm and 5 mm/s of its design (the
    // first-order maps' error, corrected deadbeat at the next boundary; measured 0.14 mm
    // and 1.1 mm/s, and 1.8 mm and 1.0 cm/s with the stance linearized about rest only).
    let o = s.planner().orbit_stats();
    assert!(o.strides > 40, "{o:?}");
    assert!(
        o.touchdown_position < 5e-4 && o.touchdown_velocity < 5e-3,
        "{o:?}"
    );
}

/// The ZMP recomputed from the CoM samples alone (central differences) for a point mass,
/// `X = x − z ẍ / (z̈ + g)` about the ground, against the ZMP the sequencer reports, in
/// every support and stand sample of the timeline; and in flight, `z̈ = −g`.
#[test]
fn the_zmp_recomputed_from_the_com_samples_matches_in_every_phase() {
    let pm = RigidBody::point_mass(60.0, 9.81).unwrap();
    let (_, out, _) = run(pm, &TIMELINE, 13_000);
    let (checked, flight) = assert_zmp_recomputes(&out);
    assert!(checked > 9000 && flight > 1000, "{checked} {flight}");
    // And in the jumps and hops (crouch, push, landing, the one-leg balance).
    let (_, out, _) = run(pm, &JUMPS, 10_000);
    let (checked, flight) = assert_zmp_recomputes(&out);
    assert!(checked > 8000 && flight > 200, "{checked} {flight}");
    let hops = [(
        0,
        GaitCommand::Hop {
            flight_time: 0.1,
            count: 3,
        },
    )];
    let (_, out, _) = run(pm, &hops, 9_000);
    let (checked, flight) = assert_zmp_recomputes(&out);
    assert!(checked > 6000 && flight > 250, "{checked} {flight}");
}

/// [`the_zmp_recomputed_from_the_com_samples_matches_in_every_phase`] on `out`: the
/// support samples checked and the flight samples.
fn assert_zmp_recomputes(out: &[Sample]) -> (usize, usize) {
    let (mut worst, mut checked, mut flight) = (0.0f64, 0, 0);
    for k in 1..out.len() - 1 {
        let (a, b, c) = (&out[k - 1], &out[k], &out[k + 1]);
        // Only inside a phase (the acceleration jumps at boundaries).
        if a.phase_index != b.phase_index || b.phase_index != c.phase_index {
            continue;
        }
        let acc = [0, 1, 2].map(|i| (c.com.p[i] - 2.0 * b.com.p[i] + a.com.p[i]) / (DT * DT));
        match (b.zmp, b.com_support) {
            (Some(zmp), Some(rel)) => {
                let origin = [b.com.p[0] - rel.p[0], b.com.p[1] - rel.p[1]];
                let z = rel.p[2];
                for i in 0..2 {
                    let x = b.com.p[i] - z * acc[i] / (acc[2] + 9.81);
                    worst = worst.max((x - (origin[i] + zmp[i])).abs());
                }
                checked += 1;
            }
            _ => {
                assert!((acc[2] + 9.81).abs() < 1e-4, "{:?}", acc);
                flight += 1;
            }
        }
    }
    assert!(worst < 1e-3, "ZMP recomputed differs by {worst} m");
    (checked, flight)
}

/// The feet: each moves continuously (no jump between ticks beyond 8 m/s · dt: the swing foot peaks at 1.875 · 2 strides / (2 T_f + T_s), 4.4 m/s at 1.5 m/s), never
/// below the ground, and a stance foot stays on its foothold.
#[test]
fn the_feet_move_continuously_and_stay_above_the_ground() {
    let (_, out, _) = run(body(), &TIMELINE, 13_000);
    assert_feet_continuous(&out, 8.0);
    // Jumping, the free foot is held off the CoM (peak 0.6 m/s in the push) and the
    // jumping foot lifts 2 cm in flight: no foot moves faster than 2 m/s, so a free foot
    // taken over from its lift or handed to its set-down off by 2 mm would show.
    let (_, out, _) = run(body(), &JUMPS, 10_000);
    assert_feet_continuous(&out, 2.0);
}

/// No foot of `out` moves more than `speed` (m/s) · dt in a tick or is below the ground; a
/// stance foot stays on its foothold.
fn assert_feet_continuous(out: &[Sample], speed: f64) {
    for w in out.windows(2) {
        for f in 0..2 {
            let d: f64 = (0..3)
                .map(|i| (w[1].feet[f][i] - w[0].feet[f][i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d < speed * DT, "tick {}: foot {f} jumps {d} m", w[1].tick);
            assert!(
                w[1].feet[f][2] > -1e-9,
                "tick {}: foot {f} below ground",
                w[1].tick
            );
        }
        if let (Some(f), Some(g)) = (w[0].support_foot, w[1].support_foot) {
            if f == g && w[0].phase_index == w[1].phase_index {
                assert_eq!(w[0].feet[f.index()], w[1].feet[f.index()]);
                assert_eq!(w[1].feet[f.index()][2], 0.0);
            }
        }
    }
}

/// A stop before the CoM shifts onto the first foot (the shift designed at once, as the
/// robot stood settled: it starts when the running stand ends, at tick 200): the push-off
/// is never taken, and the robot comes back to rest between its feet.
#[test]
fn a_stop_during_the_shift_brings_the_com_back_between_the_feet() {
    let commands = [
        (
            100,
            GaitCommand::Run {
                speed: 1.0,
                yaw_rate: 0.0,
                lateral_speed: 0.0,
            },
        ),
        (150, GaitCommand::Stand),
    ];
    let (_, out, _) = run(body(), &commands, 4000);
    assert!(out.iter().all(|x| x.phase == Some(PhaseLabel::Stand)));
    assert!(
        out.iter().any(|x| x.com.p[1].abs() > 0.01),
        "it never shifted"
    );
    let last = out.last().unwrap();
    assert!(
        last.com.p.iter().take(2).all(|v| v.abs() < 1e-3),
        "{:?}",
        last.com.p
    );
    assert!(last.com.v.iter().all(|v| v.abs() < 1e-3));
}

/// A command out of range is refused naming the field, and the previous one stays; one
/// above the largest speed runs at it, reported as clamped.
#[test]
fn a_bad_command_is_refused_and_the_previous_one_stays() {
    let mut s = Sequencer::new(body(), SequencerParams::default()).unwrap();
    s.command(GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    })
    .unwrap();
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        match s.command(GaitCommand::Run {
            speed: bad,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        }) {
            Err(CommandError::Invalid(e)) => assert_eq!(e.field, "speed"),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(
        s.status().requested,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        }
    );
    let p = SequencerParams {
        max_speed: 1.2,
        ..SequencerParams::default()
    };
    let mut s = Sequencer::new(body(), p).unwrap();
    s.command(GaitCommand::Run {
        speed: 3.5,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    })
    .unwrap();
    let mut fastest = 0.0f64;
    for _ in 0..6000 {
        s.advance([0.0; 2]).unwrap();
        if let GaitCommand::Run { speed, .. } = s.status().applied {
            fastest = fastest.max(speed);
            assert!(matches!(s.status().limit, Some(Limit::SpeedClamped { .. })));
        }
    }
    assert!((fastest - 1.2).abs() < 1e-9, "{fastest}");
    let e = Sequencer::new(
        body(),
        SequencerParams {
            zmp_margin: 1.0,
            ..SequencerParams::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        SequencerError::Invalid(InvalidParameter {
            field: "zmp_margin",
            ..
        })
    ));
    let e = Sequencer::new(
        body(),
        SequencerParams {
            push_time: f64::NAN,
            ..SequencerParams::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        SequencerError::Invalid(InvalidParameter {
            field: "push_time",
            ..
        })
    ));
}

/// The rolling plan never holds more than the phase running and the next one.
#[test]
fn the_rolling_plan_holds_two_phases() {
    let mut s = Sequencer::new(body(), SequencerParams::default()).unwrap();
    s.command(GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    })
    .unwrap();
    for _ in 0..3000 {
        s.advance([0.0; 2]).unwrap();
        let plan = s.planner().plan();
        assert_eq!(plan.len() - plan.first(), 2);
        assert_eq!(plan.first(), s.planner().phase_index());
    }
}

/// A timeline hands each command out once, the newest of those due, and refuses (handing
/// back) commands out of order, not finite, or past its capacity.
#[test]
fn a_timeline_hands_out_due_commands_once_and_refuses_bad_ones() {
    let mut t = Timeline::<3>::new();
    let run1 = GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    };
    let run2 = GaitCommand::Run {
        speed: 2.0,
        yaw_rate: 0.0,
        lateral_speed: 0.0,
    };
    t.push(0.5, run1).unwrap();
    t.push(0.5, run2).unwrap();
    assert_eq!(
        t.push(0.4, GaitCommand::Stand),
        Err(TimelineError::Time {
            rejected: (0.4, GaitCommand::Stand),
            previous: 0.5
        })
    );
    assert!(matches!(
        t.push(f64::NAN, GaitCommand::Stand),
        Err(TimelineError::Time { .. })
    ));
    t.push(2.0, GaitCommand::Stand).unwrap();
    assert_eq!(
        t.push(3.0, run1),
        Err(TimelineError::Full {
            rejected: (3.0, run1)
        })
    );
    assert_eq!(t.last_time(), 2.0);
    assert_eq!(t.due(0.49), None);
    assert_eq!(t.due(0.5), Some(run2));
    assert_eq!(t.due(1.0), None);
    assert_eq!(t.due(5.0), Some(GaitCommand::Stand));
    assert_eq!(t.due(6.0), None);
    assert_eq!(t.commands().len(), 3);
}

/// The whole plan of the timeline, run by a plain planner, gives the live sequencer's
/// samples, tick for tick.
#[test]
fn the_whole_plan_of_a_timeline_runs_as_the_live_sequencer() {
    let mut tl = Timeline::<4>::new();
    for (k, c) in TIMELINE {
        tl.push(k as f64 * DT, c).unwrap();
    }
    // It ends once settled after the stop, with a stand at rest, before the 13 s given.
    let ticks = 13_000;
    let whole =
        plan_timeline::<72, 4>(body(), SequencerParams::default(), &tl, ticks as f64 * DT).unwrap();
    let (_, live, _) = run(body(), &TIMELINE, ticks);
    let mut p = Planner::new(body(), whole).unwrap();
    assert_eq!(p.current(), &live[0]);
    let mut n = 0;
    for x in &live[1..] {
        let y = *p.advance([0.0; 2]).unwrap();
        n += 1;
        if p.is_finished() {
            // The plan's last sample ends its last phase; the live one starts the next
            // stand there: the same motion.
            assert_eq!((y.com.p, y.com.v, y.feet), (x.com.p, x.com.v, x.feet));
            break;
        }
        assert_eq!(&y, x);
    }
    assert!(p.is_finished() && n > 9000 && n < 13_000, "{n} ticks");
    let last = p.current();
    assert_eq!(last.phase, Some(PhaseLabel::Stand));
    assert!(
        last.com.v.iter().all(|v| v.abs() < 1e-3),
        "{:?}",
        last.com.v
    );
    let e = plan_timeline::<8, 4>(body(), SequencerParams::default(), &tl, 10.0).unwrap_err();
    assert!(
        matches!(e, PlanTimelineError::TooManyPhases { capacity: 8, .. }),
        "{e:?}"
    );
}

/// The jump of the timeline: from standing, `count` jumps of 0.12 s (the paper's).
const JUMPS: [(u64, GaitCommand); 1] = [(
    200,
    GaitCommand::Jump {
        flight_time: 0.12,
        count: 2,
    },
)];

/// Runs of consecutive flight samples: (first tick, ticks) each.
fn flights(out: &[Sample]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut k = 0;
    while k < out.len() {
        if out[k].phase == Some(PhaseLabel::Flight) {
            let start = k;
            while k < out.len() && out[k].phase == Some(PhaseLabel::Flight) {
                k += 1;
            }
            runs.push((start, k - start));
        } else {
            k += 1;
        }
    }
    runs
}

/// One jump of `flight_time` s commanded from standing: the samples and statuses.
fn one_jump(flight_time: f64) -> (Vec<Sample>, Vec<CommandStatus>) {
    let cmds = [(
        0,
        GaitCommand::Jump {
            flight_time,
            count: 1,
        },
    )];
    let (_, out, status) = run(body(), &cmds, 8_000);
    (out, status)
}

/// A lift-off straight up: horizontal CoM speed below 1 mm/s.
fn assert_vertical(lo: &Sample) {
    assert!(
        lo.com.v[0].abs() < 1e-3 && lo.com.v[1].abs() < 1e-3,
        "tick {}: {:?}",
        lo.tick,
        lo.com.v
    );
}

/// Standing at rest between the feet at `(0, ±0.08)`, both feet flat and still.
fn assert_standing_at_rest(last: &Sample) {
    assert_eq!(last.phase, Some(PhaseLabel::Stand));
    assert!(
        last.com.v.iter().all(|v| v.abs() < 1e-3),
        "{:?}",
        last.com.v
    );
    let [l, r] = last.feet;
    assert!(
        (l[0] - r[0]).abs() < 1e-9 && l[2] == 0.0 && r[2] == 0.0,
        "{l:?} {r:?}"
    );
    assert!((l[1] - r[1] - 0.16).abs() < 1e-9);
    let mid = [0.5 * (l[0] + r[0]), 0.5 * (l[1] + r[1])];
    assert!((last.com.p[0] - mid[0]).abs() < 1e-3 && (last.com.p[1] - mid[1]).abs() < 1e-3);
    assert!(last.feet_velocity.iter().flatten().all(|v| *v == 0.0));
}

/// Stand → jump twice → stand: the CoM balances over the right foot, the left one lifts,
/// exactly two flights of the commanded time, each lifting off straight up (horizontal
/// CoM speed below 1 mm/s) above the right sole's centre, the free foot held clear of the
/// ground, and the robot ends standing at rest between its feet where it started; the
/// status reports the jump while it is designed; the ZMP never clamped.
#[test]
fn from_standing_it_jumps_twice_and_stands_again() {
    let (s, out, status) = run(body(), &JUMPS, 10_000);
    let fl = flights(&out);
    assert_eq!(fl.len(), 2, "{fl:?}");
    for &(k, n) in &fl {
        // Samples of a flight: its ticks; the first is the lift-off.
        assert_eq!(n, 120, "flight of {n} ticks");
        let lo = &out[k];
        assert!(
            lo.com.v[0].abs() < 1e-3 && lo.com.v[1].abs() < 1e-3,
            "{:?}",
            lo.com.v
        );
        assert!(
            (lo.com.p[0]).abs() < 1e-3 && (lo.com.p[1] + 0.08).abs() < 1e-3,
            "{:?}",
            lo.com.p
        );
        assert!(
            (lo.com.v[2] - 0.5 * 9.81 * 0.12).abs() < 0.01,
            "{}",
            lo.com.v[2]
        );
    }
    // On one leg, the free (left) foot is clear of the ground by the swing's lift.
    let one_leg: Vec<&Sample> = out
        .iter()
        .filter(|x| x.support_foot == Some(Foot::Right) && x.phase == Some(PhaseLabel::Support))
        .collect();
    assert!(one_leg.len() > 2000, "{}", one_leg.len());
    let lowest_between = fl[0].0 + fl[0].1..fl[1].0;
    for x in &out[lowest_between] {
        assert!(
            x.feet[0][2] > 0.05,
            "tick {}: free foot at {}",
            x.tick,
            x.feet[0][2]
        );
    }
    assert!(status.iter().any(|st| st.applied
        == GaitCommand::Jump {
            flight_time: 0.12,
            count: 1
        }));
    assert!(status.iter().all(|st| st.limit.is_none()));
    assert!(out.iter().all(|x| !x.zmp_clamped));
    assert_standing_at_rest(out.last().unwrap());
    assert!(out.last().unwrap().feet[0][0].abs() < 1e-9);
    assert!(s.is_settled());
    assert_eq!(s.status().applied, GaitCommand::Stand);
}

/// Hops: three flights of the commanded 0.1 s with one bouncing support of the hop's
/// support time between them; then standing at rest.
#[test]
fn hops_bounce_between_flights_of_the_commanded_time() {
    let hops = [(
        0,
        GaitCommand::Hop {
            flight_time: 0.1,
            count: 3,
        },
    )];
    let (_, out, _) = run(body(), &hops, 9_000);
    let fl = flights(&out);
    assert_eq!(fl.len(), 3, "{fl:?}");
    let support = (JumpShape::hop().support_time / DT).round() as usize;
    for w in fl.windows(2) {
        assert_eq!(w[0].1, 100);
        assert_eq!(w[1].0 - (w[0].0 + w[0].1), support);
    }
    assert!(out.iter().all(|x| !x.zmp_clamped));
    assert_standing_at_rest(out.last().unwrap());
}

/// A flight time beyond the shape's longest flies the longest, reported as clamped; a
/// flight time off the nominal one (the maps' operating point) still lifts off straight
/// up and lands back at rest.
#[test]
fn a_flight_time_beyond_the_longest_is_clamped_and_off_nominal_ones_stay_vertical() {
    let max = JumpShape::jump().max_flight_time;
    let (out, status) = one_jump(0.5);
    let fl = flights(&out);
    assert_eq!(fl.len(), 1);
    assert_eq!(fl[0].1, (max / DT).round() as usize);
    assert!(
        status
            .iter()
            .any(|st| st.limit == Some(Limit::FlightTimeClamped { flight_time: max }))
    );
    assert_vertical(&out[fl[0].0]);
    assert_standing_at_rest(out.last().unwrap());
    // A flight time between ticks flies the nearest whole number of them (0.1039 s:
    // 104 ticks), off the maps' nominal 0.12 s, still straight up.
    let (out, status) = one_jump(0.12 * 0.75f64.sqrt());
    let fl = flights(&out);
    assert_eq!(fl.len(), 1);
    assert_eq!(fl[0].1, 104);
    assert!(status.iter().all(|st| st.limit.is_none()));
    assert_vertical(&out[fl[0].0]);
    assert_standing_at_rest(out.last().unwrap());
}

/// A jump commanded while running: the run stops (a landing stance), the robot stands,
/// then jumps, and ends standing at rest.
#[test]
fn a_jump_while_running_stops_the_run_first() {
    let cmds = [
        (
            100,
            GaitCommand::Run {
                speed: 1.0,
                yaw_rate: 0.0,
                lateral_speed: 0.0,
            },
        ),
        (
            3000,
            GaitCommand::Jump {
                flight_time: 0.12,
                count: 1,
            },
        ),
    ];
    let (_, out, _) = run(body(), &cmds, 14_000);
    let fl = flights(&out);
    // The last flight is the jump's, after a stand.
    let (k, n) = *fl.last().unwrap();
    assert_eq!(n, 120);
    let (j, m) = fl[fl.len() - 2];
    assert!(fl.len() > 10, "{} flights", fl.len());
    assert!(
        out[j + m..k]
            .iter()
            .any(|x| x.phase == Some(PhaseLabel::Stand))
    );
    assert!(out[k].com.v[0].abs() < 1e-3);
    assert!(out.iter().all(|x| !x.zmp_clamped));
    assert_standing_at_rest(out.last().unwrap());
}

/// A jump or hop command out of range is refused naming its field; the previous command
/// stays.
#[test]
fn a_bad_jump_command_is_refused_naming_its_field() {
    let mut s = Sequencer::new(body(), SequencerParams::default()).unwrap();
    for (bad, field) in [
        (
            GaitCommand::Jump {
                flight_time: f64::NAN,
                count: 1,
            },
            "flight_time",
        ),
        (
            GaitCommand::Hop {
                flight_time: 0.0,
                count: 1,
            },
            "flight_time",
        ),
        (
            GaitCommand::Jump {
                flight_time: 0.1,
                count: 0,
            },
            "count",
        ),
    ] {
        match s.command(bad) {
            Err(CommandError::Invalid(e)) => assert_eq!(e.field, field),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(s.status().requested, GaitCommand::Stand);
    let e = Sequencer::new(
        body(),
        SequencerParams {
            hop: JumpShape {
                crouch_depth: 2.0,
                ..JumpShape::hop()
            },
            ..SequencerParams::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SequencerError::Invalid(InvalidParameter {
                field: "hop.crouch_depth",
                ..
            })
        ),
        "{e:?}"
    );
}

/// A support entered from a stand (the one-leg balance before a jump) is not a touchdown:
/// the planner tells its host so (`Touchdown::after_flight`), and a host restarting its
/// supports from the measured CoM only at touchdowns leaves it on its design. (Regression:
/// restarted from the measured CoM, 2.4 cm off after the balance in physics, the commanded
/// jump's lift phase left the sole's reach and the robot fell.)
#[test]
fn a_support_entered_from_a_stand_is_not_a_touchdown() {
    let mut s = Sequencer::new(body(), SequencerParams::default()).unwrap();
    let mut seen = Vec::new();
    for k in 0..10_000u64 {
        if k == 200 {
            s.command(JUMPS[0].1).unwrap();
        }
        let before = s.current().phase;
        s.advance_with([0.0; 2], &mut |td: &Touchdown| {
            seen.push((before, td.after_flight));
            None
        })
        .unwrap();
    }
    // The lift (from the balance's stand), the set-down (from the rise's support), the
    // first takeoff (from the lift) and the two landings (after flights).
    assert!(seen.contains(&(Some(PhaseLabel::Stand), false)), "{seen:?}");
    assert_eq!(
        seen.iter()
            .filter(|(p, a)| *a && *p == Some(PhaseLabel::Flight))
            .count(),
        2,
        "{seen:?}"
    );
    assert!(
        seen.iter()
            .all(|(p, a)| *a == (*p == Some(PhaseLabel::Flight))),
        "{seen:?}"
    );
}

/// `jumps_duration` bounds the time a jump or a hop command takes from standing back to
/// standing: run that long from the command, the sequencer is settled; a stand or a run
/// has none.
#[test]
fn jumps_duration_bounds_the_jumps_from_standing_to_standing() {
    let p = SequencerParams::default();
    for c in [
        JUMPS[0].1,
        GaitCommand::Hop {
            flight_time: 0.2,
            count: 3,
        },
    ] {
        let d = p.jumps_duration(&c);
        let (s, out, _) = run(body(), &[(0, c)], (d / DT).round() as u64);
        assert!(s.is_settled(), "{c:?}: not settled after {d} s");
        assert!(!flights(&out).is_empty());
    }
    assert_eq!(p.jumps_duration(&GaitCommand::Stand), 0.0);
    assert_eq!(
        p.jumps_duration(&GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        }),
        0.0
    );
}

/// The timeline with its turn: 1.0 m/s, at 4 s 1.5 m/s turning left at 0.3 rad/s,
/// at 8 s stop.
const TURNING: [(u64, GaitCommand); 3] = [
    (
        500,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        },
    ),
    (
        4000,
        GaitCommand::Run {
            speed: 1.5,
            yaw_rate: 0.3,
            lateral_speed: 0.0,
        },
    ),
    (8000, GaitCommand::Stand),
];

/// Heading (rad) of the CoM's horizontal displacement from tick `a` to tick `b`.
fn path_heading(out: &[Sample], a: usize, b: usize) -> f64 {
    let (p, q) = (out[a].com.p, out[b].com.p);
    (q[1] - p[1]).atan2(q[0] - p[0])
}

/// Turning while running: the CoM's path itself turns (the direction of its displacement
/// over a gait cycle, touchdown to touchdown of the same foot, turns by the commanded yaw
/// rate times the stride's time from one stride to the next, within 5 %, measured from
/// the samples, not from the plan's heading), at the commanded speed along the path; the body's planned heading turns at
/// the commanded rate; the stance sole is turned to its phase's heading and the ZMP stays
/// inside it (in the sole's own axes) with the margin; the ZMP is never clamped; the
/// designs chain; and the robot stops standing at rest, its feet side by side across the
/// new heading.
#[test]
fn running_it_turns_at_the_commanded_yaw_rate_and_stops_facing_the_new_heading() {
    let (s, out, status) = run(body(), &TURNING, 13_000);
    let p = SequencerParams::default();
    let stride = p.support_time + p.flight_time;
    let td: Vec<usize> = touchdowns(&out)
        .into_iter()
        .filter(|&k| (5000..8000).contains(&k))
        .collect();
    assert!(td.len() > 8, "{} strides", td.len());
    for w in td.windows(4) {
        // Over a gait cycle (two strides) the sideways sway cancels.
        let turn = path_heading(&out, w[1], w[3]) - path_heading(&out, w[0], w[2]);
        assert!(
            (turn - 0.3 * stride).abs() < 0.05 * 0.3 * stride,
            "{turn} per stride"
        );
        let (a, b) = (out[w[0]].com.p, out[w[1]].com.p);
        let v = (b[0] - a[0]).hypot(b[1] - a[1]) / ((w[1] - w[0]) as f64 * DT);
        assert!((v - 1.5).abs() < 0.02 * 1.5, "{v} m/s along the path");
        let rate = (out[w[1]].heading - out[w[0]].heading) / ((w[1] - w[0]) as f64 * DT);
        assert!((rate - 0.3).abs() < 1e-9, "heading rate {rate}");
    }
    // Every support: the stance sole turned to the phase's heading at touchdown, the ZMP in
    // the sole's inner part in its own axes; the soles turn continuously.
    for x in &out {
        if let (Some(f), Some(z)) = (x.support_foot, x.zmp) {
            let local = rotate(-x.feet_yaw[f.index()], z);
            let sole = if f == Foot::Right {
                p.sole
            } else {
                p.sole.mirrored()
            };
            let b = inside(&sole, 0.0);
            assert!(
                fits2(&local, &b),
                "tick {}: ZMP {local:?} off the sole",
                x.tick
            );
        }
    }
    // A stance's frame is its middle heading: the landing sole turned to it.
    for &k in &touchdowns(&out) {
        let (x, f) = (&out[k], out[k].support_foot.unwrap().index());
        let end = (k..out.len())
            .take_while(|&j| out[j].phase_index == x.phase_index)
            .last()
            .unwrap();
        let mid = 0.5 * (x.heading + out[end].heading);
        assert!(
            (x.feet_yaw[f] - mid).abs() < 1e-3, // the last sample is a tick before the end
            "tick {k}: lands turned {} for {mid}",
            x.feet_yaw[f]
        );
    }
    for w in out.windows(2) {
        for f in 0..2 {
            let d = (w[1].feet_yaw[f] - w[0].feet_yaw[f]).abs();
            assert!(
                d < 2.0 * DT,
                "tick {}: sole {f} turns {d} rad in a tick",
                w[1].tick
            );
        }
    }
    assert!(out.iter().all(|x| !x.zmp_clamped));
    assert_feet_continuous(&out, 8.0);
    assert!(
        status
            .iter()
            .all(|st| st.limit != Some(Limit::YawRateClamped { yaw_rate: 0.6 }))
    );
    let o = s.planner().orbit_stats();
    assert!(
        o.touchdown_position < 1e-3 && o.touchdown_velocity < 1e-2,
        "{o:?}"
    );
    // The ZMP recomputed from a point mass's CoM samples, turning.
    let pm = RigidBody::point_mass(60.0, 9.81).unwrap();
    let (_, out_pm, _) = run(pm, &TURNING, 13_000);
    assert_zmp_recomputes(&out_pm);
    // At rest, facing the heading the turn left it at.
    let last = out.last().unwrap();
    assert_standing_facing_its_heading(last);
    assert!(last.heading > 0.5, "turned {} rad", last.heading);
    assert!((last.feet_yaw[0] - last.heading).abs() < 1e-9);
    assert!((last.feet_yaw[1] - last.heading).abs() < 1e-9);
}

/// A turn sharper than [`SequencerParams::max_yaw_rate`] at the largest speed turns at
/// that rate, reported, and the run goes on and stops (no design leaves the chart), for
/// either direction.
#[test]
fn a_turn_too_sharp_is_clamped_and_the_run_goes_on() {
    for w in [2.0, -2.0] {
        let commands = [
            (
                500,
                GaitCommand::Run {
                    speed: 2.0,
                    yaw_rate: w,
                    lateral_speed: 0.0,
                },
            ),
            (9000, GaitCommand::Stand),
        ];
        let (_, out, status) = run(body(), &commands, 14_000);
        let max = SequencerParams::default().max_yaw_rate;
        assert!(status.iter().any(|st| st.limit
            == Some(Limit::YawRateClamped {
                yaw_rate: max * w.signum()
            })));
        let last = out.last().unwrap();
        assert_eq!(last.phase, Some(PhaseLabel::Stand));
        assert!(
            last.com.v.iter().all(|v| v.abs() < 1e-3),
            "{:?}",
            last.com.v
        );
        // Turned the way it was asked, at the clamped rate while running.
        assert!(
            last.heading * w > 0.0 && last.heading.abs() > 1.0,
            "{}",
            last.heading
        );
        assert!(out.iter().all(|x| !x.zmp_clamped));
    }
}

/// A centripetal bound clamps the yaw rate to it over the stride's speed: 1.5 m/s with
/// at most 0.45 m/s² turns at 0.3 rad/s when 0.5 is asked, reported; a bad bound is
/// refused naming it.
#[test]
fn the_turn_acceleration_bound_clamps_the_yaw_rate_by_the_speed() {
    let p = SequencerParams {
        max_turn_acceleration: 0.45,
        ..SequencerParams::default()
    };
    let mut s = Sequencer::new(body(), p).unwrap();
    s.command(GaitCommand::Run {
        speed: 1.5,
        yaw_rate: 0.5,
        lateral_speed: 0.0,
    })
    .unwrap();
    let mut applied = Vec::new();
    for _ in 0..8000 {
        s.advance([0.0; 2]).unwrap();
        if let (
            GaitCommand::Run {
                speed, yaw_rate, ..
            },
            true,
        ) = (
            s.status().applied,
            matches!(s.status().limit, Some(Limit::YawRateClamped { .. })),
        ) {
            applied.push((speed, yaw_rate));
        }
    }
    let &(v, w) = applied.last().unwrap();
    assert!((v - 1.5).abs() < 1e-9 && (w - 0.3).abs() < 1e-9, "{v} {w}");
    let bad = SequencerParams {
        max_turn_acceleration: f64::NAN,
        ..SequencerParams::default()
    };
    match Sequencer::new(body(), bad) {
        Err(SequencerError::Invalid(e)) => assert_eq!(e.field, "max_turn_acceleration"),
        other => panic!("{other:?}"),
    }
}

/// Turning either way in one run, and on the spot: left at 0.4 rad/s, then right at
/// 0.4 rad/s, then running in place (speed 0) turning left at 0.5 rad/s, then a stop: the
/// heading follows each command within a stride's turn of its integral, the ZMP is never
/// clamped, and the robot ends standing at rest with its feet across its final heading.
#[test]
fn it_turns_either_way_and_on_the_spot() {
    let commands = [
        (
            500,
            GaitCommand::Run {
                speed: 1.0,
                yaw_rate: 0.4,
                lateral_speed: 0.0,
            },
        ),
        (
            4000,
            GaitCommand::Run {
                speed: 1.0,
                yaw_rate: -0.4,
                lateral_speed: 0.0,
            },
        ),
        (
            7000,
            GaitCommand::Run {
                speed: 0.0,
                yaw_rate: 0.5,
                lateral_speed: 0.0,
            },
        ),
        (10_000, GaitCommand::Stand),
    ];
    let (_, out, _) = run(body(), &commands, 15_000);
    let at = |t: usize| out[t].heading;
    let p = SequencerParams::default();
    let stride = p.support_time + p.flight_time;
    // Changes over each command's last two seconds (its strides turning steadily).
    for (a, b, w) in [(2000, 4000, 0.4), (5000, 7000, -0.4), (8000, 10_000, 0.5)] {
        let turned = at(b) - at(a);
        let want = w * (b - a) as f64 * DT;
        assert!(
            (turned - want).abs() <= (w * stride).abs() + 1e-9,
            "{turned} for {want}"
        );
    }
    assert!(out.iter().all(|x| !x.zmp_clamped));
    let last = out.last().unwrap();
    assert_standing_facing_its_heading(last);
    assert_feet_continuous(&out, 8.0);
}

/// `last` stands at rest (a stand, the CoM slower than 1 mm/s) with its feet side by side
/// across its heading.
fn assert_standing_facing_its_heading(last: &Sample) {
    assert_eq!(last.phase, Some(PhaseLabel::Stand));
    assert!(
        last.com.v.iter().all(|v| v.abs() < 1e-3),
        "{:?}",
        last.com.v
    );
    let [l, r] = last.feet;
    let across = (l[1] - r[1]).atan2(l[0] - r[0]) - core::f64::consts::FRAC_PI_2;
    assert!(
        (across - last.heading).abs() < 1e-9,
        "{across} vs {}",
        last.heading
    );
}

/// A command to run while standing settled starts when the running stand ends: the stand
/// designed after it (not run yet) is designed again as the shift onto the first foot
/// (without that, the shift came one stand later, at tick 400 instead of 200).
#[test]
fn a_command_while_standing_settled_starts_at_the_running_stands_end() {
    let commands = [(
        100,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.0,
        },
    )];
    let (s, out, _) = run(body(), &commands, 600);
    let moving = out
        .iter()
        .position(|x| x.com.v.iter().any(|v| v.abs() > 1e-9))
        .unwrap();
    let hold = (SequencerParams::default().hold_time / DT).round() as usize;
    assert!(
        moving > 100 && moving <= hold + 1,
        "moves from tick {moving}"
    );
    assert_eq!(s.replaced(), 1);
}

/// Mean CoM velocity `[x, y]` over whole gait cycles (touchdown to the touchdown two
/// strides on) between ticks `from` and `until`, m/s.
fn mean_velocity(out: &[Sample], from: usize, until: usize) -> [f64; 2] {
    let td: Vec<usize> = touchdowns(out)
        .into_iter()
        .filter(|&k| k >= from && k < until)
        .collect();
    assert!(td.len() >= 3, "only {} touchdowns", td.len());
    let (a, b) = (td[0], td[td.len() - 1 - (td.len() - 1) % 2]);
    let dt = (b - a) as f64 * DT;
    [0, 1].map(|i| (out[b].com.p[i] - out[a].com.p[i]) / dt)
}

/// Drifting sideways while running: at 1.0 m/s forward, 0.06 m/s to the left and then
/// 0.06 m/s to the right (the default's bound is 0.071), and a stop. The steady strides drift at the commanded lateral
/// speed (recomputed from the CoM samples over whole gait cycles, within 1 %) at the
/// commanded forward speed; the change is the footholds' (the ZMP is never clamped);
/// at every touchdown the soles are at least their width apart;
/// the stop brings the drift to zero and ends standing at rest.
#[test]
fn it_drifts_sideways_at_the_commanded_lateral_speed_and_stops() {
    let drift = |u: f64| GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: u,
    };
    let commands = [
        (500, drift(0.0)),
        (4000, drift(0.06)),
        (8000, drift(-0.06)),
        (12000, GaitCommand::Stand),
    ];
    let (s, out, status) = run(body(), &commands, 17_000);
    for (from, until, u) in [(5500, 8000, 0.06), (9500, 12000, -0.06)] {
        let v = mean_velocity(&out, from, until);
        assert!(
            (v[1] - u).abs() < 0.01 * u.abs(),
            "lateral {} for {u}",
            v[1]
        );
        assert!((v[0] - 1.0).abs() < 0.01, "forward {}", v[0]);
    }
    assert!(out.iter().all(|x| !x.zmp_clamped));
    let p = s.params();
    // The soles never nearer than the stance width leaves at twice the bound: their width.
    let gap = p.stance_width - 2.0 * s.max_lateral_speed() * (p.support_time + p.flight_time);
    assert!((gap - (p.sole.y_max - p.sole.y_min)).abs() < 1e-12);
    for k in touchdowns(&out) {
        let d = (out[k].feet[0][1] - out[k].feet[1][1]).abs();
        assert!(d >= gap - 1e-9, "feet {d} m apart at tick {k}, gap {gap}");
    }
    // The applied lateral speed reaches each command and is 0 after the stop.
    let applied = |k: usize| match status[k].applied {
        GaitCommand::Run { lateral_speed, .. } => lateral_speed,
        _ => 0.0,
    };
    assert_eq!(applied(7900), 0.06);
    assert_eq!(applied(11900), -0.06);
    assert!(s.is_settled() && out.last().unwrap().com.v.iter().all(|v| v.abs() < 1e-3));
}

/// A lateral speed beyond what the stance width allows drifts at the bound, reported
/// (`Limit::LateralSpeedClamped` with the bound); the bound is half the room between the
/// soles over the stride's time, and the sequencer's own `max_lateral_speed` lowers it; a
/// reversal from the bound on one side to the other's is taken in smaller steps, the soles
/// never nearer than their width; a lateral speed
/// that is not finite is refused naming it, and a bad bound too.
#[test]
fn a_lateral_speed_beyond_the_stance_width_is_clamped_and_a_bad_one_refused() {
    let p = SequencerParams::default();
    let s = Sequencer::new(body(), p).unwrap();
    let width = p.sole.y_max - p.sole.y_min;
    let bound = (p.stance_width - width) / (2.0 * (p.support_time + p.flight_time));
    assert!((s.max_lateral_speed() - bound).abs() < 1e-12 && bound > 0.07);
    let lower = SequencerParams {
        max_lateral_speed: 0.05,
        ..p
    };
    assert_eq!(
        Sequencer::new(body(), lower).unwrap().max_lateral_speed(),
        0.05
    );
    let drift = |u: f64| GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: u,
    };
    // Far right, then far left: the reversal (twice the bound) is too much for one stride.
    let commands = [(500, drift(-2.0)), (9000, drift(2.0))];
    let (_, out, status) = run(body(), &commands, 14000);
    let v = mean_velocity(&out, 6000, 9000);
    assert!(
        (v[1] + bound).abs() < 0.01 * bound,
        "{} for {}",
        v[1],
        -bound
    );
    let v = mean_velocity(&out, 11500, 14000);
    assert!((v[1] - bound).abs() < 0.01 * bound, "{} for {bound}", v[1]);
    assert!(status[..9000].iter().any(|st| matches!(st.limit,
        Some(Limit::LateralSpeedClamped { lateral_speed }) if (lateral_speed + bound).abs() < 1e-12)));
    // The reversal goes through smaller steps (halved), and the soles never come nearer
    // than their width.
    assert!(status[9000..].iter().any(|st| matches!(st.limit,
        Some(Limit::LateralSpeedClamped { lateral_speed }) if lateral_speed.abs() < 0.99 * bound)));
    for k in touchdowns(&out) {
        let d = (out[k].feet[0][1] - out[k].feet[1][1]).abs();
        assert!(d >= width - 1e-9, "feet {d} m apart at tick {k}");
    }
    let mut s = Sequencer::new(body(), p).unwrap();
    match s.command(GaitCommand::Run {
        speed: 1.0,
        yaw_rate: 0.0,
        lateral_speed: f64::NAN,
    }) {
        Err(CommandError::Invalid(e)) => assert_eq!(e.field, "lateral_speed"),
        other => panic!("{other:?}"),
    }
    let bad = SequencerParams {
        max_lateral_speed: -1.0,
        ..p
    };
    match Sequencer::new(body(), bad) {
        Err(SequencerError::Invalid(e)) => assert_eq!(e.field, "max_lateral_speed"),
        other => panic!("{other:?}"),
    }
}
