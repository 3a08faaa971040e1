//! The simulation's "planned" signals are the plan before any feedback moved it, and the
//! tracking metrics are computed from them: checked against the same plan stepped open
//! loop outside the simulation.
use ezr_rt::robot::RobotModel;
use ezr_rt::task::prepare;
use ezr_sim::scenario::{Config, Scenario, simulate};

#[test]
fn planned_com_and_zmp_are_the_open_loop_plan_not_the_stabilized_one() {
    let model = RobotModel::default_robot().unwrap();
    let mut cfg = Config::for_robot(Scenario::Hop, &model).unwrap();
    assert!(cfg.control.zmp.gain > 0.0);
    // With the plan's clock jumping at each early landing (off by default).
    cfg.control.touchdown_on_contact = true;
    let (m, records) = simulate(&model, &cfg).unwrap();
    assert!(!m.fell && records.len() > 1000);
    // The same plan, stepped without corrections. A landing that ended a flight early made
    // the plan's clock jump: the records skip those ticks of the plan, which is otherwise
    // the same plan. At each touchdown the plan's height restarts from the measured one
    // (`ControlGains::touchdown_reshoot`): re-shot here from the records too, with what
    // the controller read that tick (the last tick's measured CoM height above the stance
    // sole, and its CoM speed differenced over a tick).
    let mut planner = prepare(&model, &cfg).unwrap().planner;
    let mut corrected = 0usize;
    let mut skipped = 0usize;
    let mut reshot = 0usize;
    for (k, r) in records.iter().enumerate() {
        let flying = planner.current().phase == Some(ezr_core::plan::PhaseLabel::Flight);
        let mut s = *planner.advance([0.0; 2]).unwrap();
        while s.t < r.t - 1e-9 {
            s = *planner.advance([0.0; 2]).unwrap();
            skipped += 1;
        }
        if let (true, Some(f), true) = (flying, s.support_foot, k >= 2) {
            let (a, b) = (&records[k - 1], &records[k - 2]);
            let dt = a.measured.t - b.measured.t;
            let start = ezr_core::quintic::Boundary::new(
                a.measured.com[2] - a.soles[f.index()][2],
                (a.measured.com[2] - b.measured.com[2]) / dt,
                s.com.a[2],
            );
            assert!(planner.reshoot_touchdown(start).unwrap());
            s = *planner.current();
            reshot += 1;
        }
        assert!((s.t - r.t).abs() < 1e-9, "{} vs {}", s.t, r.t);
        assert!(
            (0..3).all(|i| (s.com.p[i] - r.com_ref[i]).abs() < 1e-12),
            "t = {}: {:?} against {:?}",
            r.t,
            s.com.p,
            r.com_ref
        );
        match (s.support_foot, s.zmp, r.zmp_ref) {
            (Some(f), Some(z), Some(zr)) => {
                let o = s.feet[f.index()];
                assert!((o[0] + z[0] - zr[0]).abs() < 1e-12 && (o[1] + z[1] - zr[1]).abs() < 1e-12);
                let zc = r.zmp_cmd.unwrap();
                if (zc[0] - zr[0]).hypot(zc[1] - zr[1]) > 1e-3 {
                    corrected += 1;
                }
            }
            (None, None, None) => assert!(r.zmp_cmd.is_none()),
            other => panic!("t = {}: {other:?}", r.t),
        }
    }
    // The stabilizer did move the ZMP the planner was driven with, and the feet landed
    // early (touchdown on contact).
    assert!(corrected > 100, "{corrected}");
    assert!(skipped > 8, "{skipped}");
    assert_eq!(reshot, 8);
    // The metrics measure against these: recomputed here from the records.
    let t = &m.tracking;
    assert!(t.support_samples > 1000);
    let weight = model.mass * 9.80665;
    let e: Vec<f64> = records
        .iter()
        .filter(|r| r.measured.feet[0].force_z + r.measured.feet[1].force_z >= 0.2 * weight)
        .filter_map(|r| Some((r.measured.zmp?, r.zmp_ref?)))
        .map(|(z, zr)| (z[0] - zr[0]).hypot(z[1] - zr[1]))
        .collect();
    assert_eq!(e.len(), t.support_samples);
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    assert!((rms - t.zmp_error_rms_m.unwrap()).abs() < 1e-12);
    // Every planned touchdown was found.
    assert_eq!((t.touchdowns.len(), t.touchdowns_missed), (8, 0));
}

/// The simulated whole body's angular momentum about its CoM (`Measurement::
/// angular_momentum`, the truth for the angular-momentum models) is conserved in flight,
/// where no external force has a moment about the CoM, and changes in support.
#[test]
fn the_simulated_angular_momentum_is_conserved_in_flight() {
    use ezr_core::plan::PhaseLabel;
    let model = RobotModel::default_robot().unwrap();
    let (m, r) = simulate(&model, &Config::for_robot(Scenario::Hop, &model).unwrap()).unwrap();
    assert!(!m.fell);
    let airborne = |x: &ezr_sim::scenario::Record| {
        x.measured.feet[0].force_z + x.measured.feet[1].force_z == 0.0
    };
    let mut flights = 0;
    let mut k = 0;
    while k < r.len() {
        if !airborne(&r[k]) {
            k += 1;
            continue;
        }
        let end = k + r[k..]
            .iter()
            .position(|x| !airborne(x))
            .unwrap_or(r.len() - k);
        if end - k > 50 {
            flights += 1;
            let l0 = r[k + 2].measured.angular_momentum;
            for x in &r[k + 2..end - 1] {
                let d = (0..3)
                    .map(|i| (x.measured.angular_momentum[i] - l0[i]).abs())
                    .fold(0.0, f64::max);
                assert!(d < 0.02, "t = {}: L moved by {d} kg m^2/s in flight", x.t);
            }
        }
        k = end;
    }
    assert!(flights >= 8, "{flights}");
    // In support the legs and the ground change it by far more.
    let support: Vec<_> = r
        .iter()
        .filter(|x| x.phase == Some(PhaseLabel::Support))
        .collect();
    let spread = (0..3)
        .map(|i| {
            let v = support.iter().map(|x| x.measured.angular_momentum[i]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(spread > 0.5, "{spread}");
}

/// Regression: the run, started in the air on its orbit, flew its first flight with the
/// swing legs' angular momentum uncancelled (the torso held still while its balanced table
/// turns it): the shipped robot's first flight carried −1.47 kg·m²/s of roll and 4.13 of
/// pitch, every later flight within ±0.2 and 2.4 to 2.8 (Talos: −1.98 and 6.05 against
/// ±0.3 and 3.8 to 4.1, its first landing on the toe, 13 samples at the sole's edge). The
/// start's base now turns at the table's rate one gait cycle on, so the simulated robot's
/// roll and pitch momentum at its first tick is the plan's there: recomputed here from two
/// IK postures of the plan one tick apart (`momentum::momentum`).
#[test]
fn the_run_starts_in_the_air_with_the_plans_angular_momentum() {
    use ezr_rt::control::Controller;
    use ezr_rt::ik::solve;
    use ezr_rt::kinematics::KinematicsData;
    use ezr_rt::momentum::momentum;
    use ezr_rt::task::{PLAN_PHASES, balance_cycle};
    let model = RobotModel::default_robot().unwrap();
    let cfg = Config::for_robot(Scenario::Run, &model).unwrap();
    let start = prepare(&model, &cfg).unwrap();
    let att = start.attitude.as_ref().unwrap();
    // The plan's momentum one cycle after the start tick, from its IK postures.
    let mut p = start.planner;
    for _ in 0..balance_cycle(&cfg).unwrap() {
        p.advance([0.0; 2]).unwrap();
    }
    let (mut base, mut q) = (start.base, start.q.clone());
    let mut posture = |s: &ezr_core::Sample| {
        let mut t = Controller::<PLAN_PHASES>::target(s, [0.0; 2]);
        t.base_rotation = att.at(s.tick);
        let mut d = KinematicsData::new(&model);
        solve(&model, &mut d, &t, &mut base, &mut q).unwrap();
        d
    };
    let a = posture(p.current());
    p.advance([0.0; 2]).unwrap();
    let b = posture(p.current());
    let planned = momentum(&model, &a, &b, cfg.dt);
    let (_, r) = simulate(&model, &cfg).unwrap();
    let l = r[0].measured.angular_momentum;
    for i in 0..2 {
        assert!(
            (l[i] - planned[i]).abs() < 0.3,
            "L[{i}]: simulated {} against planned {}",
            l[i],
            planned[i]
        );
    }
}
