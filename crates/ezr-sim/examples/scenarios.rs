//! Runs every scenario with both planners on the shipped robots and prints the metrics.
use ezr_sim::scenario::{Config, PlannerKind, Scenario, simulate};
fn main() {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    for robot in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = ezr_rt::robot::RobotModel::from_role_file(here.join(robot)).unwrap();
        for sc in [Scenario::Jump, Scenario::Hop, Scenario::Run] {
            for pk in [PlannerKind::Ezr, PlannerKind::PointMass] {
                let t = std::time::Instant::now();
                match simulate(
                    &m,
                    &Config {
                        planner: pk,
                        ..Config::for_robot(sc, &m).unwrap()
                    },
                ) {
                    Ok((me, _)) => println!(
                        "{robot} {sc:?} {pk:?}: wall {:.2}s sim {:.2}s fell {} flights {}/{} ft_err {:?} zmp_in {:.3} roll {:.1} pitch {:.1} back {:.4} lat {:.4} {:?}",
                        t.elapsed().as_secs_f64(),
                        me.duration_s,
                        me.fell,
                        me.flights,
                        me.flights_planned,
                        me.flight_time_error_max_s,
                        me.zmp_inside_fraction,
                        me.torso_roll_peak_deg,
                        me.torso_pitch_peak_deg,
                        me.backward_drift_per_jump_m,
                        me.lateral_drift_per_jump_m,
                        me.stop_reason
                    ),
                    Err(e) => println!("{robot} {sc:?} {pk:?}: {e}"),
                }
            }
        }
    }
}
