//! The balanced torso ([`ezr_rt::momentum::balanced_attitude`]): the walked plan's
//! whole-body angular momentum about the CoM, recomputed link by link, with the torso
//! upright and balanced.
use ezr_rt::momentum::max_tilt_momentum;
use ezr_rt::robot::RobotModel;
use ezr_rt::task::{Config, Scenario, Torso, prepare};

fn robot(file: &str) -> RobotModel {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    RobotModel::from_role_file(format!("{dir}{file}")).unwrap()
}

#[test]
fn the_balanced_torso_cancels_the_planned_roll_and_pitch_momentum_of_jumps_and_hops() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop] {
            let cfg = Config::for_robot(sc, &m).unwrap();
            assert_eq!(cfg.torso, Torso::Balanced, "the default of {sc:?}");
            let start = prepare(&m, &cfg).unwrap();
            let att = start
                .attitude
                .as_ref()
                .expect("a balanced plan has its table");
            assert_eq!(att.len(), start.planner.sample_count());
            let upright = max_tilt_momentum(&m, &start.planner, &start.q, None).unwrap();
            let balanced = max_tilt_momentum(&m, &start.planner, &start.q, Some(att)).unwrap();
            // The legs' crouch and extension: over 1 kg m²/s upright (1.85 on the shipped
            // robot's jump), a seventh of it balanced.
            assert!(upright > 0.3, "{file} {sc:?}: upright {upright}");
            assert!(
                balanced < 0.2 * upright,
                "{file} {sc:?}: balanced {balanced} against upright {upright} kg m2/s"
            );
            // It starts upright, stays within a few degrees and ends upright (the last
            // landing's crouch undone).
            let first = start.planner.current().tick;
            let tilt = |tick: u64| {
                let (r, p, _) = att.at(tick).euler_angles();
                r.abs().max(p.abs())
            };
            assert_eq!(tilt(first), 0.0);
            assert!(
                att.max_tilt() < 5f64.to_radians(),
                "{}",
                att.max_tilt().to_degrees()
            );
            assert!(
                att.max_tilt() > 1f64.to_radians(),
                "{}",
                att.max_tilt().to_degrees()
            );
            let last = first + start.planner.sample_count() as u64 - 1;
            assert!(
                tilt(last) < 0.5f64.to_radians(),
                "{file} {sc:?}: {}",
                tilt(last).to_degrees()
            );
        }
    }
}

#[test]
fn an_upright_torso_has_no_table_and_every_scenario_is_balanced_by_default() {
    let m = RobotModel::default_robot().unwrap();
    let run = Config::for_robot(Scenario::Run, &m).unwrap();
    assert_eq!(run.torso, Torso::Balanced);
    assert!(prepare(&m, &run).unwrap().attitude.is_some());
    let upright_run = Config {
        torso: Torso::Upright,
        ..run
    };
    assert!(prepare(&m, &upright_run).unwrap().attitude.is_none());
    let jump = Config {
        torso: Torso::Upright,
        ..Config::for_robot(Scenario::Jump, &m).unwrap()
    };
    assert!(prepare(&m, &jump).unwrap().attitude.is_none());
}

#[test]
fn the_causal_torso_cancels_most_of_the_planned_momentum_from_the_past_alone() {
    use ezr_rt::momentum::causal_attitude;
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop] {
            let cfg = Config {
                torso: Torso::Causal,
                ..Config::for_robot(sc, &m).unwrap()
            };
            let start = prepare(&m, &cfg).unwrap();
            let att = start
                .attitude
                .as_ref()
                .expect("a causal torso has its table");
            assert_eq!(att.len(), start.planner.sample_count());
            let upright = max_tilt_momentum(&m, &start.planner, &start.q, None).unwrap();
            let causal = max_tilt_momentum(&m, &start.planner, &start.q, Some(att)).unwrap();
            // Filtered, it cannot follow the steps of lift-off and touchdown: the largest
            // momentum left is about half the upright one (1.04 of 1.85 on the shipped
            // robot's jump; the whole-plan balance leaves a seventh), its RMS far less.
            assert!(upright > 0.3, "{file} {sc:?}: upright {upright}");
            assert!(
                causal < 0.7 * upright,
                "{file} {sc:?}: causal {causal} against upright {upright} kg m2/s"
            );
            assert!(att.max_tilt() < 8f64.to_radians(), "{}", att.max_tilt());
            // Causal: the table of the plan's first phases alone is the whole plan's there.
            let whole = start.planner.plan();
            let mut cut = ezr_core::plan::Plan::<{ ezr_rt::task::PLAN_PHASES }>::new(
                whole.dt(),
                whole.model(),
                whole.initial(),
                whole.phi0(),
                whole.gravity(),
            )
            .unwrap();
            for i in 0..whole.len() / 2 {
                cut.push(*whole.phase(i).unwrap()).unwrap();
            }
            let cut = ezr_core::Planner::new(*start.planner.body(), cut).unwrap();
            let prefix = causal_attitude(&m, &cut, &start.q, None).unwrap();
            let first = start.planner.current().tick;
            assert!(prefix.len() > 100 && prefix.len() < att.len());
            // Up to the cut's last phase (a plan's last phase ends differently: nothing
            // follows it).
            let last = cut.plan().phase_ticks(cut.plan().len() - 1);
            for k in 0..prefix.len() as u64 - last {
                assert_eq!(
                    prefix.at(first + k),
                    att.at(first + k),
                    "{file} {sc:?} tick {k}"
                );
            }
        }
    }
}
