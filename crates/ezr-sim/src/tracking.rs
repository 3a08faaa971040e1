//! Tracking metrics: how closely the simulated robot did what the pattern said.
//!
//! "Planned" is the plan's reference for the tick before any feedback moved it (the
//! telemetry's `com_ref`, `zmp_ref`: no ZMP-stabilizer correction, no stabilizer offset, no
//! shift to where the stance sole really is), "measured" what the physics did. These
//! metrics can fail, unlike "ZMP inside the sole": the centre of pressure of unilateral
//! contact forces always lies in the hull of the contact points, so a ZMP measured from
//! contact forces is inside the support polygon by physics whatever the robot does.
//!
//! - **ZMP error**: `|measured − planned|` (world x-y) over the loaded support samples
//!   (planned support or stand, measured ZMP, vertical ground force at least
//!   [`TRACKED_SUPPORT_SHARE`] of the weight).
//! - **Tipping**: the share of those samples with the measured ZMP less than [`TIP_MARGIN`]
//!   inside the stance sole's edge (or outside it), the real sole's position and heading;
//!   in a stand, inside the edge of both real soles' convex hull.
//! - **CoM error**: `|measured − planned|` (3-D) over every tracked tick, flights included.
//! - **Touchdowns**: at each planned touchdown (a planned flight followed by a support
//!   phase) the planned stance foot's first loading ([`FOOT_LOADED_FORCE`] after a tick
//!   below it) between the flight's start and the support phase's end; the placement error
//!   is the real sole centre's horizontal distance from the plan's foothold at that tick,
//!   the time error the loading's time less the planned touchdown's. A plan that restarts
//!   from the measured state at touchdown keeps its foothold and its touchdown time: both
//!   are the plan's before the restart. The peak force is the landing foot's largest
//!   measured vertical force from that loading to the support phase's end, in body weights,
//!   against the plan's over the same ticks (a plan's force rises from zero at touchdown):
//!   how hard the robot lands, which no ZMP statistic shows (an impact's centre of
//!   pressure lasts a few ms). A flight restarted at lift-off moves the footholds
//!   ahead (`ControlGains::liftoff_placement`): the foothold is the one of the plan the
//!   robot flew that flight with, and how far the plan gave way shows in the run's speed
//!   against its design ([`crate::scenario::Metrics::speed_mps`]).

use crate::scenario::Record;
use ezr_core::plan::PhaseLabel;
use ezr_rt::contact::FOOT_LOADED_FORCE;
use ezr_rt::robot::RobotModel;

/// Share of the robot's weight the feet must carry for a support sample to enter the ZMP
/// tracking statistics: 20 %, above [`ezr_rt::contact::LOADED_SUPPORT_SHARE`], because
/// while the ground force ramps up or down at touchdown and lift-off the measured centre
/// of pressure of a lightly loaded foot moves across the sole in a few ms and says little
/// about how the robot follows its plan.
pub const TRACKED_SUPPORT_SHARE: f64 = 0.2;

/// A measured ZMP closer than this to the stance sole's edge (m) counts as tipping: the
/// foot is about to roll onto its toe, heel or side.
pub const TIP_MARGIN: f64 = 0.010;

/// One planned touchdown and what the robot did.
#[derive(Clone, Debug, PartialEq)]
pub struct Touchdown {
    /// Planned touchdown time, s.
    pub planned_t: f64,
    /// The planned stance foot, 0 left, 1 right.
    pub foot: usize,
    /// When the foot was first loaded, s; `None` when it was not lifted and loaded again
    /// around this touchdown (missed).
    pub measured_t: Option<f64>,
    /// Horizontal distance of the real sole centre from the planned foothold at that
    /// moment, m.
    pub placement_error_m: Option<f64>,
    /// The largest measured vertical force on the landing foot from its touchdown to the
    /// end of the planned support phase, in body weights (the robot's mass times the
    /// planner's g, [`ezr_core::body::STANDARD_GRAVITY`]): the
    /// landing's impact when it lands harder than the stance pushes, the stance's own peak
    /// otherwise. `None` when missed.
    pub peak_force_bw: Option<f64>,
    /// The plan's largest vertical ground force over the same ticks, body weights (its
    /// force rises from zero at touchdown: a planned landing has no impact). `None` when
    /// missed.
    pub planned_peak_force_bw: Option<f64>,
}

/// The tracking metrics of a run (see the module documentation). Lengths in m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tracking {
    /// Loaded support samples (the ZMP statistics' population).
    pub support_samples: usize,
    /// RMS of the ZMP error; `None` without loaded support samples.
    pub zmp_error_rms_m: Option<f64>,
    /// Largest ZMP error.
    pub zmp_error_max_m: Option<f64>,
    /// Share of loaded support samples with the measured ZMP within [`TIP_MARGIN`] of the
    /// stance sole's edge, 0 to 1.
    pub tipping_fraction: Option<f64>,
    /// RMS of the 3-D CoM error over every tracked tick; `None` without ticks.
    pub com_error_rms_m: Option<f64>,
    /// Largest 3-D CoM error.
    pub com_error_max_m: Option<f64>,
    /// Every planned touchdown of the simulated span.
    pub touchdowns: Vec<Touchdown>,
    /// Planned touchdowns the robot missed (see [`Touchdown::measured_t`]).
    pub touchdowns_missed: usize,
    /// Largest placement error over the touchdowns found; `None` without any.
    pub touchdown_placement_error_max_m: Option<f64>,
    /// Largest |time error| over the touchdowns found, s.
    pub touchdown_time_error_max_s: Option<f64>,
    /// Largest [`Touchdown::peak_force_bw`] over the touchdowns found, body weights.
    pub touchdown_peak_force_max_bw: Option<f64>,
}

fn rms_max(e: &[f64]) -> (Option<f64>, Option<f64>) {
    if e.is_empty() {
        return (None, None);
    }
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    (Some(rms), Some(e.iter().copied().fold(0.0, f64::max)))
}

/// The tracking metrics of the records `r` of a run of `model`.
pub fn tracking(model: &RobotModel, r: &[Record]) -> Tracking {
    let weight = model.mass * ezr_core::body::STANDARD_GRAVITY;
    let mut zmp = vec![];
    let mut tips = 0usize;
    for x in r {
        let (Some(z), Some(zr)) = (x.measured.zmp, x.zmp_ref) else {
            continue;
        };
        let stand = x.phase == Some(PhaseLabel::Stand);
        if x.support_foot.is_none() && !stand {
            continue;
        }
        let fz = x.measured.feet[0].force_z + x.measured.feet[1].force_z;
        if fz < TRACKED_SUPPORT_SHARE * weight {
            continue;
        }
        zmp.push((z[0] - zr[0]).hypot(z[1] - zr[1]));
        let inside = match x.support_foot {
            // The measured ZMP in the real stance sole's frame (flat on the ground).
            Some(f) => {
                let leg = &model.legs[f.index()];
                let c = x.soles[f.index()];
                let (s, co) = x.sole_yaw[f.index()].sin_cos();
                let (dx, dy) = (z[0] - c[0], z[1] - c[1]);
                let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
                (0.5 * leg.sole_size[0] - u.abs()).min(0.5 * leg.sole_size[1] - v.abs())
            }
            None => inside_hull(&sole_corners(model, x), z),
        };
        if inside < TIP_MARGIN {
            tips += 1;
        }
    }
    let com: Vec<f64> = r
        .iter()
        .map(|x| {
            let d = [0, 1, 2].map(|i| x.measured.com[i] - x.com_ref[i]);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .collect();
    let (zmp_error_rms_m, zmp_error_max_m) = rms_max(&zmp);
    let (com_error_rms_m, com_error_max_m) = rms_max(&com);
    let touchdowns = touchdowns(r, weight);
    let placement: Vec<f64> = touchdowns
        .iter()
        .filter_map(|t| t.placement_error_m)
        .collect();
    let time: Vec<f64> = touchdowns
        .iter()
        .filter_map(|t| t.measured_t.map(|m| (m - t.planned_t).abs()))
        .collect();
    Tracking {
        support_samples: zmp.len(),
        zmp_error_rms_m,
        zmp_error_max_m,
        tipping_fraction: (!zmp.is_empty()).then(|| tips as f64 / zmp.len() as f64),
        com_error_rms_m,
        com_error_max_m,
        touchdowns_missed: touchdowns.iter().filter(|t| t.measured_t.is_none()).count(),
        touchdown_placement_error_max_m: rms_max(&placement).1,
        touchdown_time_error_max_s: rms_max(&time).1,
        touchdown_peak_force_max_bw: touchdowns
            .iter()
            .filter_map(|t| t.peak_force_bw)
            .reduce(f64::max),
        touchdowns,
    }
}

/// The corners of both real soles of `x` (world x-y, m), each sole's rectangle at its
/// centre and heading.
fn sole_corners(model: &RobotModel, x: &Record) -> [[f64; 2]; 8] {
    let mut out = [[0.0; 2]; 8];
    for f in 0..2 {
        let [l, w] = model.legs[f].sole_size;
        let c = x.soles[f];
        let (s, co) = x.sole_yaw[f].sin_cos();
        for (k, (u, v)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .iter()
            .enumerate()
        {
            let (a, b) = (0.5 * l * u, 0.5 * w * v);
            out[4 * f + k] = [c[0] + co * a - s * b, c[1] + s * a + co * b];
        }
    }
    out
}

/// How far `p` lies inside the convex hull of `pts` (m; negative outside): the least
/// distance to the lines of the hull's edges (Andrew's monotone chain).
fn inside_hull(pts: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let mut v: Vec<[f64; 2]> = pts.to_vec();
    v.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    // The lower hull left to right, then the upper one right to left.
    let mut hull: Vec<[f64; 2]> = Vec::new();
    let backwards: Vec<[f64; 2]> = v.iter().rev().copied().collect();
    for half in [&v, &backwards] {
        let start = hull.len();
        for &q in half.iter() {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    // Counter-clockwise: a point inside lies left of every edge.
    (0..hull.len())
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if len > 0.0 {
                cross(a, b, p) / len
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The planned touchdowns of `r` and the measured ones (see the module documentation),
/// forces in units of `weight` (N).
fn touchdowns(r: &[Record], weight: f64) -> Vec<Touchdown> {
    let flight = |i: usize| r[i].phase == Some(PhaseLabel::Flight);
    let mut out = vec![];
    for k in 1..r.len() {
        let (Some(f), true) = (r[k].support_foot, flight(k - 1)) else {
            continue;
        };
        let Some(foothold) = r[k].stance_sole else {
            continue;
        };
        let leg = f.index();
        // The window: from the start of this flight to the end of this support phase.
        let mut a = k - 1;
        while a > 0 && flight(a - 1) {
            a -= 1;
        }
        let mut b = k;
        while b + 1 < r.len() && r[b + 1].support_foot == Some(f) && !flight(b + 1) {
            b += 1;
        }
        let loaded = |i: usize| r[i].measured.feet[leg].force_z >= FOOT_LOADED_FORCE;
        // The first load after the foot has been in the air for a quarter of the planned
        // flight (the control's own rule for a touchdown on contact): a foot that scuffs
        // the ground in the ticks after lift-off has not landed.
        let quarter = (k - a).div_ceil(4).max(1);
        let found = (a + quarter..=b).find(|&j| loaded(j) && (j - quarter..j).all(|i| !loaded(i)));
        // The measured time on the plan's clock as it ran in this flight, before a
        // touchdown on contact made it jump to the planned touchdown.
        let offset = r[k - 1].t - r[k - 1].measured.t;
        out.push(Touchdown {
            planned_t: r[k].t,
            foot: leg,
            measured_t: found.map(|j| r[j].measured.t + offset),
            placement_error_m: found.map(|j| {
                let s = r[j].soles[leg];
                (s[0] - foothold[0]).hypot(s[1] - foothold[1])
            }),
            peak_force_bw: found.map(|j| {
                r[j..=b]
                    .iter()
                    .map(|x| x.measured.feet[leg].force_z)
                    .fold(0.0, f64::max)
                    / weight
            }),
            planned_peak_force_bw: found
                .map(|j| r[j..=b].iter().map(|x| x.grf_ref).fold(0.0, f64::max) / weight),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    //! Synthetic runs whose errors are known by construction.
    use super::*;
    use crate::world::{FootContact, Measurement};
    use ezr_core::plan::Foot;

    fn model() -> RobotModel {
        RobotModel::default_robot().unwrap()
    }

    /// A tick of support on `foot` (sole at `sole`, heading `yaw`), the planned ZMP at
    /// `zref`, the measured one at `z`, `load` × the weight on the stance foot.
    fn support(
        t: f64,
        foot: Foot,
        sole: [f64; 3],
        yaw: f64,
        zref: [f64; 2],
        z: [f64; 2],
        load: f64,
    ) -> Record {
        let m = model();
        let mut feet = [FootContact::default(); 2];
        feet[foot.index()].force_z = load * m.mass * ezr_core::body::STANDARD_GRAVITY;
        let mut soles = [[0.0; 3]; 2];
        soles[foot.index()] = sole;
        let mut sole_yaw = [0.0; 2];
        sole_yaw[foot.index()] = yaw;
        Record {
            t,
            phase: Some(PhaseLabel::Support),
            support_foot: Some(foot),
            stance_sole: Some(sole),
            soles,
            sole_yaw,
            zmp_ref: Some(zref),
            measured: Measurement {
                t,
                feet,
                zmp: Some(z),
                ..Measurement::default()
            },
            ..Record::default()
        }
    }

    #[test]
    fn zmp_error_is_the_distance_to_the_plan_over_loaded_support_samples() {
        let m = model();
        let mut r: Vec<Record> = (0..10)
            .map(|k| {
                support(
                    k as f64 * 1e-3,
                    Foot::Right,
                    [0.0; 3],
                    0.0,
                    [0.01, 0.0],
                    [0.013, 0.004],
                    1.0,
                )
            })
            .collect();
        // A lightly loaded sample far off (a foot landing) is not counted.
        r.push(support(
            0.01,
            Foot::Right,
            [0.0; 3],
            0.0,
            [0.01, 0.0],
            [0.1, 0.0],
            0.1,
        ));
        let t = tracking(&m, &r);
        assert_eq!(t.support_samples, 10);
        assert!((t.zmp_error_rms_m.unwrap() - 0.005).abs() < 1e-12);
        assert!((t.zmp_error_max_m.unwrap() - 0.005).abs() < 1e-12);
        assert_eq!(t.tipping_fraction, Some(0.0));
        // Nothing measured: no figure, not a zero.
        assert_eq!(tracking(&m, &[]).zmp_error_rms_m, None);
    }

    #[test]
    fn tipping_is_measured_in_the_real_soles_frame() {
        let m = model();
        let [l, w] = m.legs[1].sole_size;
        let yaw = std::f64::consts::FRAC_PI_2;
        let c = [0.5, -0.1, 0.0];
        // Turned a quarter, the sole's half width lies along world x: 5 mm inside its
        // edge there is tipping; along world y (its half length) 5 mm past the half
        // width is well inside.
        let near_side = [c[0] + 0.5 * w - 0.005, c[1]];
        let along = [c[0], c[1] + 0.5 * w + 0.005];
        assert!(0.5 * w + 0.005 < 0.5 * l - TIP_MARGIN);
        let t = |z: [f64; 2]| {
            tracking(&m, &[support(0.0, Foot::Right, c, yaw, z, z, 1.0)]).tipping_fraction
        };
        assert_eq!(t(near_side), Some(1.0));
        assert_eq!(t(along), Some(0.0));
        // Outside the sole is tipping too.
        assert_eq!(t([c[0] + l, c[1]]), Some(1.0));
    }

    /// Stands count too: the ZMP error against the stand's planned ZMP, and tipping
    /// against both real soles' hull (feet side by side at y = ±0.09: the hull's outer
    /// edge is the outer sole's side, its front the soles' toes; between the feet is
    /// inside).
    #[test]
    fn stand_samples_are_tracked_against_both_soles_hull() {
        let m = model();
        let [l, w] = m.legs[1].sole_size;
        let stand = |z: [f64; 2]| {
            let mut x = support(0.0, Foot::Right, [0.0; 3], 0.0, [0.0, 0.0], z, 0.5);
            x.phase = Some(PhaseLabel::Stand);
            x.support_foot = None;
            x.soles = [[0.0, 0.09, 0.0], [0.0, -0.09, 0.0]];
            x.measured.feet[0].force_z = x.measured.feet[1].force_z;
            tracking(&m, &[x])
        };
        let mid = stand([0.003, 0.004]);
        assert_eq!(mid.support_samples, 1);
        assert!((mid.zmp_error_rms_m.unwrap() - 0.005).abs() < 1e-12);
        assert_eq!(mid.tipping_fraction, Some(0.0));
        // 5 mm inside the right sole's outer side, and 5 mm inside the toes between the
        // feet: tipping; 5 mm past the right sole's inner side (between the feet): not.
        assert_eq!(
            stand([0.0, -0.09 - 0.5 * w + 0.005]).tipping_fraction,
            Some(1.0)
        );
        assert_eq!(stand([0.5 * l - 0.005, 0.0]).tipping_fraction, Some(1.0));
        assert_eq!(
            stand([0.0, -0.09 + 0.5 * w + 0.005]).tipping_fraction,
            Some(0.0)
        );
    }

    #[test]
    fn com_error_is_three_dimensional_over_every_tick() {
        let m = model();
        let mut r = vec![Record::default(); 4];
        for (k, x) in r.iter_mut().enumerate() {
            x.com_ref = [0.0, 0.0, 0.7];
            x.measured.com = [0.0, if k == 3 { 0.004 } else { 0.0 }, 0.703];
        }
        let t = tracking(&m, &r);
        assert!((t.com_error_max_m.unwrap() - 0.005).abs() < 1e-12);
        let rms = ((3.0 * 0.003f64.powi(2) + 0.005f64.powi(2)) / 4.0).sqrt();
        assert!((t.com_error_rms_m.unwrap() - rms).abs() < 1e-12);
    }

    /// Records of a right-foot support (ticks 0-9), a flight, and a left-foot support on
    /// `foothold` from tick `land`, `n` ticks in all: tick `k` at `sim(k)` on the
    /// simulation's clock and `plan(k)` on the plan's; the left foot loaded from `contact`.
    fn stride(
        n: usize,
        land: usize,
        contact: usize,
        foothold: [f64; 3],
        sim: impl Fn(usize) -> f64,
        plan: impl Fn(usize) -> f64,
    ) -> Vec<Record> {
        (0..n)
            .map(|k| {
                let t = plan(k);
                let mut x = if k < 10 {
                    support(
                        t,
                        Foot::Right,
                        [0.0, -0.09, 0.0],
                        0.0,
                        [0.0, -0.09],
                        [0.0, -0.09],
                        1.0,
                    )
                } else if k >= land {
                    support(t, Foot::Left, foothold, 0.0, [0.3, 0.09], [0.3, 0.09], 0.0)
                } else {
                    Record {
                        t,
                        phase: Some(PhaseLabel::Flight),
                        ..Record::default()
                    }
                };
                x.measured.t = sim(k);
                x.measured.feet[0].force_z = if k >= contact { 400.0 } else { 0.0 };
                x
            })
            .collect()
    }

    #[test]
    fn touchdowns_are_timed_and_placed_against_the_plan() {
        let m = model();
        let foothold = [0.3, 0.09, 0.0];
        // Support on the right foot, ticks 0-9; flight 10-19; support on the left 20-29.
        // The left foot lands 3 ms early, 6 mm forward and 8 mm to the left of its
        // foothold; it was in the air before.
        let clock = |k: usize| k as f64 * 1e-3;
        let mut r = stride(30, 20, 17, foothold, clock, clock);
        for x in &mut r {
            x.soles[0] = [foothold[0] + 0.006, foothold[1] + 0.008, 0.0];
        }
        let t = tracking(&m, &r);
        assert_eq!(t.touchdowns.len(), 1);
        let d = &t.touchdowns[0];
        assert_eq!((d.foot, d.planned_t), (0, 0.020));
        assert!((d.measured_t.unwrap() - 0.017).abs() < 1e-12);
        assert!((d.placement_error_m.unwrap() - 0.010).abs() < 1e-12);
        assert!((t.touchdown_time_error_max_s.unwrap() - 0.003).abs() < 1e-12);
        assert_eq!(t.touchdowns_missed, 0);
        // Forces in body weights over the stance from its touchdown: the spike at tick 18
        // (3 weights) is the landing's; a larger load on the left foot at tick 12, before
        // it was in the air a quarter of the flight, is no part of it.
        let w = m.mass * ezr_core::body::STANDARD_GRAVITY;
        let mut r2 = r.clone();
        r2[18].measured.feet[0].force_z = 3.0 * w;
        r2[12].measured.feet[0].force_z = 5.0 * w;
        for (k, x) in r2.iter_mut().enumerate() {
            x.grf_ref = if k >= 20 {
                (k - 19) as f64 * 0.1 * w
            } else {
                0.0
            };
        }
        let t2 = tracking(&m, &r2);
        let d2 = &t2.touchdowns[0];
        assert!((d2.peak_force_bw.unwrap() - 3.0).abs() < 1e-12);
        assert!((d2.planned_peak_force_bw.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(t2.touchdown_peak_force_max_bw, d2.peak_force_bw);
        // A foot that never left the ground has no touchdown: missed, not zero.
        for x in &mut r {
            x.measured.feet[0].force_z = 400.0;
        }
        let t = tracking(&m, &r);
        assert_eq!(
            (t.touchdowns_missed, t.touchdown_time_error_max_s),
            (1, None)
        );
        assert_eq!(t.touchdown_peak_force_max_bw, None);
    }

    /// Regression: a foot that scuffs the ground in the ticks after lift-off has not
    /// landed. Talos's first commanded jump, sent live, lifted off with its toe chattering
    /// on the ground for a few ms (loaded on alternate ticks), and its touchdown was timed
    /// there: 118 ms early and 4.1 cm off its foothold, where it landed 5 ms early and
    /// 2 mm off. The touchdown is the first load after the foot has been in the air for a
    /// quarter of the planned flight (the control's rule for a touchdown on contact).
    #[test]
    fn a_scuff_after_lift_off_is_not_the_touchdown() {
        let m = model();
        let foothold = [0.3, 0.09, 0.0];
        // As above (flight 10-19, the left foot lands at 17), with the left foot loaded
        // at ticks 11 and 13 (the flight's first quarter is 3 ticks).
        let clock = |k: usize| k as f64 * 1e-3;
        let mut r = stride(30, 20, 17, foothold, clock, clock);
        for k in [11, 13] {
            r[k].measured.feet[0].force_z = 400.0;
        }
        let t = tracking(&m, &r);
        let d = &t.touchdowns[0];
        assert!((d.measured_t.unwrap() - 0.017).abs() < 1e-12, "{d:?}");
        // Without the second scuff, loaded 2 ticks before landing and off again (a
        // bounce): that is the touchdown (the foot had been in the air for the quarter
        // before it).
        r[13].measured.feet[0].force_z = 0.0;
        r[15].measured.feet[0].force_z = 400.0;
        let t = tracking(&m, &r);
        assert!((t.touchdowns[0].measured_t.unwrap() - 0.015).abs() < 1e-12);
    }

    /// A touchdown on contact ends the flight where the foot lands, 4 ms early: the plan's
    /// clock jumps there to the planned touchdown, and the error is still the 4 ms.
    #[test]
    fn a_flight_ended_early_is_timed_against_the_planned_touchdown() {
        let m = model();
        let foothold = [0.3, 0.09, 0.0];
        // Support on the right foot, ticks 0-9; flight 10-15 on the simulation's clock,
        // planned 10-19; support on the left from tick 16, on the plan's clock from 20 ms
        // after its start (which is at 0.5 s, as a run's, in its first flight).
        let sim = |k: usize| k as f64 * 1e-3;
        let plan = |k: usize| sim(k) + if k < 16 { 0.5 } else { 0.504 };
        let mut r = stride(26, 16, 16, foothold, sim, plan);
        for x in &mut r {
            x.soles[0] = foothold;
        }
        let t = tracking(&m, &r);
        let d = &t.touchdowns[0];
        assert!((d.planned_t - 0.520).abs() < 1e-12, "{d:?}");
        assert!((d.measured_t.unwrap() - 0.516).abs() < 1e-12, "{d:?}");
        assert!((t.touchdown_time_error_max_s.unwrap() - 0.004).abs() < 1e-12);
    }
}
