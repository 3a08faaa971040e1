//! The tracking issue's targets on both shipped robots, with the default control: each
//! assertion is one target at its value (ZMP error RMS at most 10 mm in the jump and the
//! hop, CoM error RMS at most 5 mm, tipping at most 1 %, foot placement at most 2 cm, no
//! fall), the run's ZMP (20 mm), tipping (1 %) and CoM (10 mm) too. Talos's (all met):
//! `python/tests/test_robots.py`.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, Scenario, Torso, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

/// Every jump and hop of both shipped robots meets the ZMP (10 mm), tipping (1 %),
/// placement (2 cm) and CoM (5 mm) targets. The CoM measured 3.2 and 4.3 mm on the
/// shipped robot's jump and hop, 2.4 and 3.3 on the second's (3.7 and 4.7, 2.8 and 3.6
/// before the angular stabilizer's integral). Before the touchdown re-shoot
/// was made in the plan (a command offset back to the plan by lift-off, the ZMP resolved
/// without it) the jump read 7.4 and 5.3 mm; before the landing foot went to its planned
/// world foothold (`ControlGains::land_on_foothold`) the shipped robot's hop read 5.5.
#[test]
fn jumps_and_hops_meet_the_zmp_tipping_placement_and_com_targets_on_both_shipped_robots() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop] {
            let (me, _) = simulate(&m, &Config::for_robot(sc, &m).unwrap()).unwrap();
            let t = &me.tracking;
            assert!(
                !me.fell && t.touchdowns_missed == 0,
                "{file} {sc:?}: {me:?}"
            );
            assert!(t.zmp_error_rms_m.unwrap() <= 0.010, "{file} {sc:?}: {t:?}");
            assert!(t.tipping_fraction.unwrap() <= 0.01, "{file} {sc:?}: {t:?}");
            assert!(
                t.touchdown_placement_error_max_m.unwrap() <= 0.02,
                "{file} {sc:?}: {t:?}"
            );
            let rms = t.com_error_rms_m.unwrap();
            assert!(rms <= 0.005, "{file} {sc:?}: CoM error RMS {rms} m");
        }
    }
}

/// The angular-trajectory stabilizer's integral (`AngularStabilizer::integral_time`, the
/// standing pendulum's time constant): the jumps and hops keep no steady horizontal CoM
/// offset. A proportional push alone leaves a share of any steady tilt (a sole that rolls a
/// fraction of a degree on the ground puts the whole robot millimetres off); measured on
/// the shipped robot, the horizontal mean of the CoM error over the gait 1.8 → 0.4 mm in
/// the jump, 1.9 → 0.7 in the hop; its RMS 3.7 → 3.2 and 4.7 → 4.3 mm (Talos's hop 5.3 →
/// 4.4, `python/tests/test_robots.py`).
#[test]
fn jumps_and_hops_keep_no_steady_com_offset_with_the_angular_integral() {
    let m = robot("ezr_biped.toml");
    for sc in [Scenario::Jump, Scenario::Hop] {
        let on = Config::for_robot(sc, &m).unwrap();
        let want = (on.stance.z_stand / ezr_core::body::STANDARD_GRAVITY).sqrt();
        assert!((on.control.angular.integral_time - want).abs() < 1e-12);
        let mut off = on;
        off.control.angular.integral_time = 0.0;
        let bias = |cfg: &Config| {
            let (me, rec) = simulate(&m, cfg).unwrap();
            assert!(!me.fell, "{sc:?}");
            let n = rec.len() as f64;
            let mean = [0, 1].map(|i| {
                rec.iter()
                    .map(|r| r.measured.com[i] - r.com_ref[i])
                    .sum::<f64>()
                    / n
            });
            (mean[0].hypot(mean[1]), me.tracking.com_error_rms_m.unwrap())
        };
        let ((b_on, rms_on), (b_off, rms_off)) = (bias(&on), bias(&off));
        assert!(
            b_on <= 0.001 && b_on < 0.5 * b_off,
            "{sc:?}: steady CoM offset {b_on} m, {b_off} m without the integral"
        );
        assert!(
            rms_on < rms_off - 0.0003,
            "{sc:?}: CoM error RMS {rms_on} m, {rms_off} m without the integral"
        );
    }
}

/// The landing foot goes to its planned world foothold (`ControlGains::land_on_foothold`):
/// in flight the legs are solved from the measured horizontal CoM, not the planned one.
/// Off, a CoM a few mm off its plan at lift-off put the foot that far off its foothold,
/// the support phase followed the real sole, and the drift added up over the jumps
/// (measured on the shipped robot, largest placement error 0.48 → 0.16 cm in the jump and
/// 0.42 → 0.16 in the hop, CoM error RMS 4.5 → 3.7 and 5.5 → 4.7 mm).
///
/// Checked without the angular stabilizer's integral (`AngularStabilizer::integral_time`),
/// which holds the CoM on its plan by itself and so takes up most of the same drift: with
/// it, off → on measured 0.20 → 0.16 cm (jump) and 0.3 → 0.2 (hop), CoM error RMS 3.2 mm
/// and 4.3 mm either way; Talos's hop 0.3 → 0.2 cm. The foot is still sent to its
/// foothold.
#[test]
fn jumps_and_hops_land_on_their_planned_footholds_and_the_com_stays_with_the_plan() {
    let m = robot("ezr_biped.toml");
    for sc in [Scenario::Jump, Scenario::Hop] {
        let mut on = Config::for_robot(sc, &m).unwrap();
        on.control.angular.integral_time = 0.0;
        assert!(on.control.land_on_foothold);
        let mut off = on;
        off.control.land_on_foothold = false;
        let (a, _) = simulate(&m, &on).unwrap();
        let (b, _) = simulate(&m, &off).unwrap();
        assert!(!a.fell && !b.fell);
        let (ta, tb) = (&a.tracking, &b.tracking);
        let (pa, pb) = (
            ta.touchdown_placement_error_max_m.unwrap(),
            tb.touchdown_placement_error_max_m.unwrap(),
        );
        assert!(
            pa <= 0.003 && pa < 0.5 * pb,
            "{sc:?}: placement {pa} m against {pb} m off"
        );
        let (ca, cb) = (ta.com_error_rms_m.unwrap(), tb.com_error_rms_m.unwrap());
        assert!(
            ca < cb - 0.0005,
            "{sc:?}: CoM error RMS {ca} m against {cb} m off"
        );
    }
}

/// Lift-off placement (`ControlGains::liftoff_placement`): the run steers by where its
/// feet land, not by a ZMP ramp the sole cannot hold.
///
/// The tracking issue's run targets for the ZMP (RMS at most 20 mm), tipping (at most 1 %),
/// the CoM (RMS at most 10 mm) and the foot placement (at most 2 cm) hold on both shipped robots with the
/// default control. Without the placement the run falls. (Measured with the upright run of
/// then: after 6 and 7 of its 10 flights; the robot lifted off slower than planned every
/// stride, and a plan that keeps its world footholds left it further behind them each
/// stride.) (With the touchdown on contact on, as it was, it ran on, 4-7 cm
/// behind the footholds with its CoM 38-52 mm from its plan.)
#[test]
fn the_run_lands_where_the_plan_puts_its_feet_and_keeps_its_com_within_10_mm() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let on = Config::for_robot(Scenario::Run, &m).unwrap();
        assert!(on.control.liftoff_placement);
        let mut off = on;
        off.control.liftoff_placement = false;
        let (mon, _) = simulate(&m, &on).unwrap();
        let (moff, _) = simulate(&m, &off).unwrap();
        assert!(!mon.fell, "{file}: {mon:?}");
        assert!(moff.fell, "{file}: {moff:?}");
        assert_eq!(mon.flights, mon.flights_planned);
        let a = &mon.tracking;
        assert_eq!(a.touchdowns_missed, 0);
        // Measured: CoM 6.9 mm, placement 0.36 cm on the shipped robot; 5.2 mm, 0.27 cm
        // on the second.
        assert!(a.com_error_rms_m.unwrap() <= 0.010, "{file}: {a:?}");
        assert!(
            a.touchdown_placement_error_max_m.unwrap() <= 0.02,
            "{file}: {a:?}"
        );
        // The ZMP (RMS at most 20 mm) and tipping (at most 1 %) targets: measured 13.9 mm,
        // 0.8 % and 10.9 mm, 0.9 % (0.4 and 0.6 % before the run's start in the air had
        // the plan's angular momentum: its first landing is now on the heel; see
        // `the_runs_zmp_follows_its_plan_with_a_balanced_torso_and_feet_that_hold_it` and
        // `the_runs_plan_keeps_its_zmp_off_the_soles_edge_and_the_foot_flat`).
        assert!(a.zmp_error_rms_m.unwrap() <= 0.02, "{file}: {a:?}");
        assert!(a.tipping_fraction.unwrap() <= 0.01, "{file}: {a:?}");
    }
}

/// What makes the run's ZMP follow its plan: a torso balanced so that the commanded
/// whole-body motion has the momentum its plan's ZMP assumes, and stance feet that drive
/// their centre of pressure to that ZMP from touchdown, deadbeat (`Config::new`). Upright,
/// the commanded motion's pitch momentum ran from −7 to +9 kg·m²/s within each stance of
/// the shipped robot (the legs' swing, recomputed from the joint references), which no
/// centre of pressure on the plan's ZMP can give. Measured with the default control (ZMP
/// error RMS mm, speed of the designed): 13.9, 1.00 (shipped) and 10.9, 1.00 (second);
/// upright 57.9, 0.87 and 47.3, 0.87; without the foot torque control 85.6, 0.93 and 63.1,
/// 0.92.
#[test]
fn the_runs_zmp_follows_its_plan_with_a_balanced_torso_and_feet_that_hold_it() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let on = Config::for_robot(Scenario::Run, &m).unwrap();
        assert_eq!(on.torso, Torso::Balanced);
        let design = on.run.stride_length / (on.run.support_time + on.run.flight_time);
        let mut upright = on;
        upright.torso = Torso::Upright;
        let mut loose = on;
        loose.control.foot.rate = 0.0;
        let run = |c: &Config| {
            let me = simulate(&m, c).unwrap().0;
            assert!(
                !me.fell && me.flights == me.flights_planned,
                "{file}: {me:?}"
            );
            (
                me.tracking.zmp_error_rms_m.unwrap(),
                me.speed_mps.unwrap() / design,
            )
        };
        let (zmp, speed) = run(&on);
        assert!(zmp <= 0.020, "{file}: ZMP error RMS {zmp} m");
        assert!(
            (speed - 1.0).abs() <= 0.05,
            "{file}: {speed} of the designed speed"
        );
        for (label, c) in [("upright", &upright), ("no foot torque control", &loose)] {
            let (z, _) = run(c);
            assert!(z > 2.0 * 0.020, "{file} {label}: ZMP error RMS {z} m");
        }
    }
}

/// The run's tipping target (at most 1 % of the loaded support samples within 10 mm of the
/// sole's edge) holds because its plan keeps its ZMP the ZMP stabilizer's limit inside the
/// sole (`Config::sole_margin`, `Stance::plan_polygon`). Planned on the whole sole, the
/// deadbeat stride correction ramped the ZMP to within 5-10 mm of the outer edge before
/// every lift-off and the foot rolled onto it (measured: 7.4 % and 3.7 % on the shipped and
/// the second robot, against 0.4 % and 0.6 % with the margin; the ZMP errors within 0.4 mm
/// and the CoM errors within 0.1 mm either way; 5.5 % and 3.4 % against 0.5 % and 0.7 %
/// with the landing servos switched in one tick, as they were).
#[test]
fn the_runs_plan_keeps_its_zmp_off_the_soles_edge_and_the_foot_flat() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let on = Config::for_robot(Scenario::Run, &m).unwrap();
        assert!(on.sole_margin > 0.0);
        let mut off = on;
        off.sole_margin = 0.0;
        let tipping = |c: &Config| {
            let me = simulate(&m, c).unwrap().0;
            assert!(
                !me.fell && me.flights == me.flights_planned,
                "{file}: {me:?}"
            );
            me.tracking.tipping_fraction.unwrap()
        };
        let (a, b) = (tipping(&on), tipping(&off));
        assert!(a <= 0.01, "{file}: tipping {a}");
        assert!(b > 0.03, "{file}: tipping {b} without the margin");
    }
}

/// A heuristic the run no longer needs, removed and measured: the touchdown re-shoot
/// (`ControlGains::touchdown_reshoot`), which re-plans a support phase's height from the
/// robot's at touchdown. The run's touchdown restart already starts each support phase
/// from the measured CoM; with the re-shoot on as well the CoM error is larger on both
/// shipped robots (measured: 8.9 against 6.8 mm, 6.7 against 5.2) and the ZMP error too
/// (14.0 against 13.1, 12.0 against 10.2). The jumps and the hops keep it (see
/// `ControlGains::touchdown_reshoot`).
#[test]
fn the_run_needs_no_touchdown_reshoot() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let off = Config::for_robot(Scenario::Run, &m).unwrap();
        assert!(!off.control.touchdown_reshoot && off.control.touchdown_reset);
        assert!(
            Config::for_robot(Scenario::Jump, &m)
                .unwrap()
                .control
                .touchdown_reshoot
        );
        let mut on = off;
        on.control.touchdown_reshoot = true;
        let track = |c: &Config| {
            let me = simulate(&m, c).unwrap().0;
            assert!(
                !me.fell && me.flights == me.flights_planned,
                "{file}: {me:?}"
            );
            let t = me.tracking;
            (t.zmp_error_rms_m.unwrap(), t.com_error_rms_m.unwrap())
        };
        let ((zoff, coff), (zon, con)) = (track(&off), track(&on));
        assert!(
            coff < con - 0.001,
            "{file}: CoM {coff} against {con} m with the re-shoot"
        );
        assert!(
            zoff < zon,
            "{file}: ZMP {zoff} against {zon} m with the re-shoot"
        );
    }
}
