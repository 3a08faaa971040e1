//! The angular-momentum models compared in physics (the README's "Which model"): what
//! each does on the shipped robots, pinned as measured.
use ezr_rt::control::ControlGains;
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{TaskError, prepare};
use ezr_sim::scenario::{Config, Metrics, PlannerKind, Record, Scenario, Torso, simulate};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

fn run(
    m: &RobotModel,
    scenario: Scenario,
    planner: PlannerKind,
    open_loop: bool,
) -> (Metrics, Vec<Record>) {
    run_with(
        m,
        scenario,
        planner,
        open_loop,
        Torso::default_for(scenario),
    )
}

fn run_with(
    m: &RobotModel,
    scenario: Scenario,
    planner: PlannerKind,
    open_loop: bool,
    torso: Torso,
) -> (Metrics, Vec<Record>) {
    let mut cfg = Config {
        planner,
        torso,
        ..Config::for_robot(scenario, m).unwrap()
    };
    if open_loop {
        cfg.control = ControlGains::open_loop();
    }
    simulate(m, &cfg).unwrap()
}

#[test]
fn the_papers_angular_velocity_cannot_plan_the_run() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let cfg = Config {
            planner: PlannerKind::EzrPaper,
            ..Config::for_robot(Scenario::Run, &m).unwrap()
        };
        match prepare(&m, &cfg) {
            Err(TaskError::Plan(e)) => assert!(e.contains("leaves the support polygon"), "{e}"),
            other => panic!("{file}: {other:?}"),
        }
        // The twist-free EZR plans it.
        prepare(&m, &Config::for_robot(Scenario::Run, &m).unwrap()).unwrap();
    }
}

#[test]
fn open_loop_on_the_pole_every_model_moves_the_robot_the_same() {
    // A vertical jump keeps the CoM on the pole, where the angular-momentum rate of the
    // rigid body is zero in both orientation models and the whole-body model only restates
    // the ZMP: with no feedback the commands, hence the motion, are the same to the bit.
    let m = robot("ezr_biped.toml");
    let (base, rb) = run(&m, Scenario::Jump, PlannerKind::PointMass, true);
    for p in [
        PlannerKind::Ezr,
        PlannerKind::EzrPaper,
        PlannerKind::WholeBody,
    ] {
        let (me, r) = run(&m, Scenario::Jump, p, true);
        assert_eq!(me.commands, base.commands, "{p:?}");
        assert!(
            r.iter().zip(&rb).all(|(a, b)| a.measured == b.measured),
            "{p:?}"
        );
    }
    // The whole-body plan's ZMP is the point mass's moved by its table's shift of the same
    // tick (the table's indexing), and the shift is not zero.
    let cfg = Config {
        planner: PlannerKind::WholeBody,
        ..Config::for_robot(Scenario::Jump, &m).unwrap()
    };
    let ff = prepare(&m, &cfg).unwrap().feedforward.unwrap();
    let (_, rw) = run(&m, Scenario::Jump, PlannerKind::WholeBody, true);
    let mut moved = 0;
    for (w, p) in rw.iter().zip(&rb) {
        let (Some(zw), Some(zp)) = (w.zmp_ref, p.zmp_ref) else {
            assert_eq!(w.zmp_ref.is_none(), p.zmp_ref.is_none());
            continue;
        };
        let d = ff.at((w.t / cfg.dt).round() as u64);
        assert!(
            (zw[0] - zp[0] - d[0]).abs() < 1e-12 && (zw[1] - zp[1] - d[1]).abs() < 1e-12,
            "t = {}",
            w.t
        );
        moved += usize::from(d[0].abs() > 1e-3);
    }
    assert!(moved > 500, "{moved}");
    // Open loop the robot lands without bouncing: as many flights as planned. With the
    // landing servos switched back to the stiff gains in one tick it bounced (15 flights
    // for the 5 planned).
    assert_eq!(base.flights, base.flights_planned, "{base:?}");
    let mut step = Config {
        planner: PlannerKind::PointMass,
        ..Config::for_robot(Scenario::Jump, &m).unwrap()
    };
    step.control = ezr_rt::control::ControlGains::open_loop();
    step.landing_release = 0.0;
    let (ms, _) = ezr_sim::scenario::simulate(&m, &step).unwrap();
    assert!(ms.flights > ms.flights_planned, "{ms:?}");
}

/// With the stabilizers and without the angular stabilizer's integral, the paper's model
/// tracks worse than the twist-free EZR on the jump and the hop (ZMP error RMS 5.1 against
/// 4.7 mm, 8.0 against 5.7 mm on the shipped robot). Before the simulator conserved the
/// robot's linear momentum in the air (`linear_momentum.rs`), the paper's model fell in
/// both.
///
/// Its pass in closed loop is luck: the stabilizers' corrections move the plan off the pole,
/// where the paper's chart is singular (the README's models section). Measured: with the
/// angular gain at 0.51 instead of 0.5 both fail within 0.2 s (the hop's plan leaves its
/// 60° zenith range at 0.06 s, the jump's robot falls at 0.17 s); with the integral (the
/// default) the jump's plan leaves its zenith range after 4.9 s, while the twist-free EZR
/// jumps all five.
#[test]
fn with_the_stabilizers_the_papers_model_tracks_worse_than_twist_free_ezr_and_is_fragile() {
    let m = robot("ezr_biped.toml");
    let with = |sc, planner, integral: bool, angular_gain: f64| {
        let mut cfg = Config {
            planner,
            ..Config::for_robot(sc, &m).unwrap()
        };
        if !integral {
            cfg.control.angular.integral_time = 0.0;
        }
        cfg.control.angular.gain = angular_gain;
        simulate(&m, &cfg).unwrap().0
    };
    let gain = Config::for_robot(Scenario::Jump, &m)
        .unwrap()
        .control
        .angular
        .gain;
    for (sc, margin) in [(Scenario::Jump, 1e-4), (Scenario::Hop, 3e-4)] {
        let paper = with(sc, PlannerKind::EzrPaper, false, gain);
        let ezr = with(sc, PlannerKind::Ezr, false, gain);
        assert!(!paper.fell && !ezr.fell, "{sc:?}: {paper:?}");
        let rms = |x: &Metrics| x.tracking.zmp_error_rms_m.unwrap();
        assert!(
            rms(&paper) > rms(&ezr) + margin,
            "{sc:?}: paper {} against twist-free {}",
            rms(&paper),
            rms(&ezr)
        );
        let nudged = with(sc, PlannerKind::EzrPaper, false, gain * 1.02);
        assert!(nudged.fell && nudged.duration_s < 0.2, "{sc:?}: {nudged:?}");
        assert!(
            !with(sc, PlannerKind::Ezr, false, gain * 1.02).fell,
            "{sc:?}"
        );
    }
    let jump = with(Scenario::Jump, PlannerKind::EzrPaper, true, gain);
    let why = jump.stop_reason.clone().unwrap_or_default();
    assert!(jump.fell && why.contains("zenith angle"), "{jump:?}");
    let ezr = with(Scenario::Jump, PlannerKind::Ezr, true, gain);
    assert!(!ezr.fell && ezr.flights == ezr.flights_planned, "{ezr:?}");
}

#[test]
fn without_the_angular_integral_the_whole_body_zmp_beats_the_point_mass_on_jumps_and_hops() {
    // With the torso upright, the motion the whole-body shift was made for (balanced,
    // the motion has no such shift to model). Without the angular stabilizer's integral:
    // with it the point mass's steady error is held off too, and the ZMP errors no longer
    // part one way (measured, point mass / whole body, mm: the shipped robot's jump 9.4 /
    // 9.8, hop 17.8 / 17.6; the second's 7.4 / 7.8 and 13.1 / 14.0), while the CoM errors
    // still do (3.6 / 3.4, 5.0 / 4.5, 2.7 / 2.5, 3.6 / 3.3).
    let run_with = |m: &RobotModel, sc: Scenario, planner: PlannerKind, torso: Torso| {
        let mut cfg = Config {
            planner,
            torso,
            ..Config::for_robot(sc, m).unwrap()
        };
        cfg.control.angular.integral_time = 0.0;
        simulate(m, &cfg).unwrap()
    };
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop] {
            let (pm, _) = run_with(&m, sc, PlannerKind::PointMass, Torso::Upright);
            let (wb, _) = run_with(&m, sc, PlannerKind::WholeBody, Torso::Upright);
            assert!(!pm.fell && !wb.fell);
            let (a, b) = (pm.tracking, wb.tracking);
            assert!(
                b.zmp_error_rms_m.unwrap() < a.zmp_error_rms_m.unwrap(),
                "{file} {sc:?}: {b:?} vs {a:?}"
            );
            assert!(
                b.com_error_rms_m.unwrap() < a.com_error_rms_m.unwrap(),
                "{file} {sc:?}"
            );
        }
    }
}

/// A second method for the whole-body model: the ZMP shift it computes from the plan's
/// kinematics before anything moves, against the one the physics engine's own angular
/// momentum gives, `(−L̇_y, L̇_x) / F` of the simulated bodies, over the jump's push-offs.
#[test]
fn the_planned_whole_body_zmp_shift_is_the_simulated_bodies_one_at_push_off() {
    use ezr_core::plan::PhaseLabel;
    let m = robot("ezr_biped.toml");
    // The torso upright: the motion whose limbs' momentum the shift models.
    let cfg = Config {
        planner: PlannerKind::WholeBody,
        torso: Torso::Upright,
        ..Config::for_robot(Scenario::Jump, &m).unwrap()
    };
    let ff = prepare(&m, &cfg).unwrap().feedforward.unwrap();
    // The physics of the point mass's run: the same planned CoM and feet, its stabilizer
    // steering towards the point mass's ZMP, not towards the shift being checked.
    let (me, r) = run_with(
        &m,
        Scenario::Jump,
        PlannerKind::PointMass,
        false,
        Torso::Upright,
    );
    assert!(!me.fell);
    let dt = cfg.dt;
    // The simulated L̇ by central difference, averaged over 9 ticks.
    let l: Vec<[f64; 3]> = r.iter().map(|x| x.measured.angular_momentum).collect();
    let ld = |k: usize| [0, 1].map(|i| (l[k + 1][i] - l[k - 1][i]) / (2.0 * dt));
    let weight = m.mass * 9.80665;
    let (mut d2, mut e2, mut n) = (0.0, 0.0, 0usize);
    for k in 10..r.len() - 10 {
        // The last 150 ms before a planned lift-off.
        let lo = (k..(k + 150).min(r.len() - 1)).any(|j| r[j].phase == Some(PhaseLabel::Flight));
        let fz = r[k].measured.feet[0].force_z + r[k].measured.feet[1].force_z;
        if !lo || r[k].phase != Some(PhaseLabel::Support) || fz < 0.5 * weight {
            continue;
        }
        let mut s = [0.0; 2];
        for j in k - 4..=k + 4 {
            let v = ld(j);
            s[0] += v[0] / 9.0;
            s[1] += v[1] / 9.0;
        }
        let sim = [-s[1] / fz, s[0] / fz];
        let tick = (r[k].t / dt).round() as u64;
        let d = ff.at(tick);
        d2 += d[0] * d[0] + d[1] * d[1];
        e2 += (d[0] - sim[0]).powi(2) + (d[1] - sim[1]).powi(2);
        n += 1;
    }
    assert!(n > 300, "{n}");
    let (d, e) = ((d2 / n as f64).sqrt(), (e2 / n as f64).sqrt());
    // The shift is centimetres, and the two methods agree to a third of it.
    assert!(d > 0.008, "{d}");
    assert!(
        e < 0.35 * d,
        "planned {d} m RMS, differs from the simulation's by {e} m RMS"
    );
}

/// The README's table of the models (after `<!-- models -->`) is what the simulation
/// measures on the shipped default robot: every cell recomputed.
#[test]
fn readme_models_table_is_true() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let block = readme.split("<!-- models -->").nth(1).unwrap();
    let rows: Vec<&str> = block
        .lines()
        .skip(3)
        .take_while(|l| l.starts_with('|'))
        .collect();
    let m = robot("ezr_biped.toml");
    let mut want = vec![];
    // The torso: `None` is each scenario's default (balanced).
    for (name, p, torso) in [
        ("ezr", PlannerKind::Ezr, None),
        ("paper", PlannerKind::EzrPaper, None),
        ("point-mass", PlannerKind::PointMass, None),
        (
            "point-mass, upright",
            PlannerKind::PointMass,
            Some(Torso::Upright),
        ),
        (
            "whole-body, upright",
            PlannerKind::WholeBody,
            Some(Torso::Upright),
        ),
    ] {
        let mut cells = vec![name.to_string()];
        for open in [false, true] {
            for sc in [Scenario::Jump, Scenario::Hop, Scenario::Run] {
                let mut cfg = Config {
                    planner: p,
                    ..Config::for_robot(sc, &m).unwrap()
                };
                cfg.torso = torso.unwrap_or(cfg.torso);
                if open {
                    cfg.control = ControlGains::open_loop();
                }
                cells.push(match simulate(&m, &cfg) {
                    Err(_) => "cannot be planned".to_string(),
                    Ok((me, _)) if me.fell => "fell".to_string(),
                    Ok((me, _)) => format!(
                        "{:.1} / {:.1}",
                        me.tracking.zmp_error_rms_m.unwrap() * 1e3,
                        me.tracking.com_error_rms_m.unwrap() * 1e3
                    ),
                });
            }
        }
        want.push(format!("| {} |", cells.join(" | ")));
    }
    assert_eq!(rows, want, "README rows should be:\n{}", want.join("\n"));
}

/// The balanced torso, checked by the physics engine's own angular momentum: the robot
/// leaves the ground with the momentum the plan has (none), where with the torso upright
/// the legs' extension gave it 1.6 kg·m²/s in pitch, which turned it 5° in every flight.
#[test]
fn with_the_balanced_torso_the_robot_takes_off_without_pitch_momentum() {
    use ezr_core::plan::PhaseLabel;
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let flight_pitch_momentum = |torso| {
            let (me, r) = run_with(&m, Scenario::Jump, PlannerKind::Ezr, false, torso);
            assert!(!me.fell, "{file} {torso:?}");
            let fl: Vec<f64> = r
                .iter()
                .filter(|x| x.phase == Some(PhaseLabel::Flight))
                .map(|x| x.measured.angular_momentum[1].abs())
                .collect();
            assert!(fl.len() > 400, "{file}: {} flight ticks", fl.len());
            fl.iter().sum::<f64>() / fl.len() as f64
        };
        let (up, bal) = (
            flight_pitch_momentum(Torso::Upright),
            flight_pitch_momentum(Torso::Balanced),
        );
        assert!(up > 0.3, "{file}: upright {up} kg m2/s");
        assert!(
            bal < 0.25 * up,
            "{file}: balanced {bal} against upright {up} kg m2/s"
        );
    }
}

/// A run's balanced torso balances the legs' momentum about its mean over one gait cycle
/// (`ezr_rt::momentum::gait_cycle_ticks`), not about zero. Regression: balanced about zero,
/// the torso turned on by the integral of that mean, 26° within the shipped robot's ten
/// strides, and the second robot's run went out of the legs' reach at 2.37 s. Now the
/// planned torso swings within each stride (−3.3° to 6.6° on the shipped robot) and is
/// back where it was two gait cycles later (the plan's second cycle against its fourth, in
/// pitch), and both robots run their ten strides with it.
#[test]
fn a_runs_balanced_torso_swings_within_each_stride_and_does_not_turn_on() {
    use ezr_core::plan::PhaseLabel;
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let cfg = Config {
            torso: Torso::Balanced,
            ..Config::for_robot(Scenario::Run, &m).unwrap()
        };
        let start = prepare(&m, &cfg).unwrap();
        let att = start.attitude.as_ref().unwrap();
        let cycle = ezr_rt::momentum::gait_cycle_ticks(&start.planner).unwrap() as u64;
        let plan = start.planner.plan();
        let first_support = (0..plan.len())
            .find(|&i| plan.phase(i).map(|p| p.label()) == Some(PhaseLabel::Support))
            .unwrap();
        let t0: u64 = (0..first_support).map(|i| plan.phase_ticks(i)).sum();
        assert!(
            t0 + 4 * cycle <= plan.total_ticks(),
            "{file}: {t0} + 4 x {cycle}"
        );
        let pitch = |k: u64| att.at(k).euler_angles().1.to_degrees();
        let (mut lo, mut hi, mut apart) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64);
        // The second cycle against the fourth: both clear of the plan's ends, where the
        // cycle's mean is taken over fewer ticks.
        for k in t0 + cycle..t0 + 2 * cycle {
            let (a, b) = (pitch(k), pitch(k + 2 * cycle));
            lo = lo.min(a);
            hi = hi.max(a);
            apart = apart.max((a - b).abs());
        }
        assert!(hi - lo > 3.0, "{file}: the torso swings {lo}..{hi}°");
        assert!(
            apart < 1.0,
            "{file}: two cycles on, the torso is {apart}° off"
        );
        assert!(
            att.max_tilt().to_degrees() < 12.0,
            "{file}: {}°",
            att.max_tilt().to_degrees()
        );
        let (me, _) = simulate(&m, &cfg).unwrap();
        assert!(
            !me.fell && me.flights == me.flights_planned,
            "{file}: {me:?}"
        );
    }
}

/// Only a periodic gait's plan has a gait cycle to balance its torso over: two strides,
/// one per foot (a run of one stride: twice its stride). Jumps and hops have none, so
/// their balanced torso is balanced about zero as before.
#[test]
fn only_a_run_has_a_gait_cycle_of_two_strides() {
    let m = robot("ezr_biped.toml");
    for sc in [Scenario::Jump, Scenario::Hop] {
        let start = prepare(&m, &Config::for_robot(sc, &m).unwrap()).unwrap();
        assert_eq!(
            ezr_rt::momentum::gait_cycle_ticks(&start.planner),
            None,
            "{sc:?}"
        );
    }
    for strides in [10, 1] {
        let mut cfg = Config::for_robot(Scenario::Run, &m).unwrap();
        cfg.run.strides = strides;
        let start = prepare(&m, &cfg).unwrap();
        let stride = ((cfg.run.support_time + cfg.run.flight_time) / cfg.dt).round() as usize;
        assert_eq!(
            ezr_rt::momentum::gait_cycle_ticks(&start.planner),
            Some(2 * stride),
            "{strides} strides"
        );
    }
}
