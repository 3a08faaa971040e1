//! The paper's one-legged vertical jump, hopping in place and a 10-stride run in physics, on
//! both shipped robots, with the checks of the paper's evidence: a flight every cycle,
//! flight time close to planned, ZMP inside the sole, small backward drift, no fall.
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, PlannerKind, Scenario, simulate};

fn robot(file: &str) -> RobotModel {
    RobotModel::from_role_file(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(file),
    )
    .unwrap()
}

fn assert_paper_checks(file: &str) {
    assert_checks(file, Scenario::Jump, 5);
}

fn assert_checks(file: &str, scenario: Scenario, flights: usize) {
    let m = robot(file);
    assert_config_checks(file, &m, &Config::for_robot(scenario, &m).unwrap(), flights);
}

fn assert_config_checks(file: &str, m: &RobotModel, cfg: &Config, flights: usize) {
    let (me, rec) = simulate(m, cfg).unwrap();
    assert!(!me.fell, "{file}: fell: {me:?}");
    assert_eq!(
        (me.flights, me.flights_planned),
        (flights, flights),
        "{file}: {me:?}"
    );
    assert!(
        me.flight_time_error_max_s.is_some_and(|e| e <= 0.020),
        "{file}: flight time error {:?} s",
        me.flight_time_error_max_s
    );
    assert!(
        me.zmp_inside_fraction >= 0.95,
        "{file}: ZMP inside {}",
        me.zmp_inside_fraction
    );
    assert!(
        me.backward_drift_per_jump_m < 0.037,
        "{file}: backward drift {} m",
        me.backward_drift_per_jump_m
    );
    // Independent of the metrics code: the planned flights are really airborne in physics.
    let airborne = rec
        .iter()
        .filter(|r| r.measured.feet[0].force_z + r.measured.feet[1].force_z == 0.0)
        .count();
    let planned = rec
        .iter()
        .filter(|r| r.phase == Some(ezr_core::plan::PhaseLabel::Flight))
        .count();
    assert!(
        airborne as f64 > 0.8 * planned as f64,
        "{file}: only {airborne} airborne ticks of {planned} planned"
    );
}

#[test]
fn ten_stride_run_on_the_default_robot() {
    assert_checks("ezr_biped.toml", Scenario::Run, 10);
}

#[test]
fn ten_stride_run_on_the_second_robot() {
    assert_checks("ezr_small.toml", Scenario::Run, 10);
}

/// The README's other runs: shorter and longer strides, shorter and longer supports, a
/// shorter flight, one change at a time, on both robots: 0.20 and 0.35 m strides, 0.18 and
/// 0.24 s supports, a 0.06 s flight on the default robot, and the same shares of the
/// robot's own scaled run on the second (dynamic similarity: see `Config::for_robot`).
#[test]
fn other_runs_pass_the_same_checks() {
    use ezr_sim::scenario::RunShape;
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let base = Config::for_robot(Scenario::Run, &m).unwrap();
        let d = base.run;
        let tick = |t: f64| (t / base.dt).round() * base.dt;
        for shape in [
            RunShape {
                stride_length: d.stride_length * 0.20 / 0.30,
                ..d
            },
            RunShape {
                stride_length: d.stride_length * 0.35 / 0.30,
                ..d
            },
            RunShape {
                support_time: tick(d.support_time * 0.18 / 0.20),
                ..d
            },
            RunShape {
                support_time: tick(d.support_time * 0.24 / 0.20),
                ..d
            },
            RunShape {
                flight_time: tick(d.flight_time * 0.06 / 0.08),
                ..d
            },
        ] {
            let cfg = Config { run: shape, ..base };
            assert_config_checks(&format!("{file} {shape:?}"), &m, &cfg, 10);
        }
    }
}

#[test]
fn hopping_in_place_on_the_default_robot() {
    assert_checks("ezr_biped.toml", Scenario::Hop, 8);
}

#[test]
fn hopping_in_place_on_the_second_robot() {
    assert_checks("ezr_small.toml", Scenario::Hop, 8);
}

#[test]
fn paper_jump_on_the_default_robot() {
    assert_paper_checks("ezr_biped.toml");
}

#[test]
fn paper_jump_on_the_second_robot() {
    assert_paper_checks("ezr_small.toml");
}

/// Measured, not a bug: a vertical jump with a zero ZMP reference keeps θ = 0 for the whole
/// support, where the angular-momentum rate is zero, so with the ZMP stabilizer off EZR and
/// the point-mass planner produce the same plan and the same physics to the bit. With the
/// stabilizer on (the default) its corrections move the ZMP off the pole and the plans
/// differ, by hundredths of a millimetre.
#[test]
fn at_the_pole_ezr_and_the_point_mass_baseline_coincide() {
    let m = robot("ezr_small.toml");
    let run = |planner, zmp_gain| {
        let mut cfg = Config {
            planner,
            ..Config::for_robot(Scenario::Jump, &m).unwrap()
        };
        cfg.control.zmp.gain = zmp_gain;
        simulate(&m, &cfg).unwrap()
    };
    let a = run(PlannerKind::Ezr, 0.0);
    let b = run(PlannerKind::PointMass, 0.0);
    assert_eq!(a.0, b.0);
    assert!(
        a.1.iter()
            .zip(&b.1)
            .all(|(x, y)| x.com_driven == y.com_driven && x.measured.com == y.measured.com)
    );
    let gain = ezr_rt::control::ControlGains::default().zmp.gain;
    assert!(gain > 0.0);
    let c = run(PlannerKind::Ezr, gain);
    let d = run(PlannerKind::PointMass, gain);
    // They differ by what the angular-momentum rate does, not by round-off: the planned
    // CoMs part by more than 0.01 mm (10¹¹ times the CoM height's ulp) at some tick
    // (measured: 0.026 mm; 0.1 mm and more before the simulator conserved the robot's
    // linear momentum in the air, when the stabilizer moved the ZMP further).
    let apart =
        c.1.iter()
            .zip(&d.1)
            .flat_map(|(x, y)| (0..3).map(move |i| (x.com_driven[i] - y.com_driven[i]).abs()))
            .fold(0.0, f64::max);
    assert!(
        apart > 1e-5,
        "EZR and the point mass plans part by only {apart} m"
    );
    assert!(!c.0.fell && !d.0.fell);
}

/// The README's metrics table is what `ezr-sim jump` prints: recompute its EZR row.
#[test]
fn readme_metrics_table_is_true() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let block = readme.split("<!-- metrics:jump -->").nth(1).unwrap();
    let row = block.lines().find(|l| l.starts_with("| EZR")).unwrap();
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let m = RobotModel::default_robot().unwrap();
    let (me, _) = simulate(&m, &Config::for_robot(Scenario::Jump, &m).unwrap()).unwrap();
    assert_eq!(cells[2], if me.fell { "yes" } else { "no" });
    assert_eq!(cells[3], format!("{}/{}", me.flights, me.flights_planned));
    let err = me.flight_time_error_max_s.expect("flights paired");
    assert_eq!(cells[4], format!("{:.1}", err * 1e3));
    assert_eq!(cells[5], format!("{:.1} %", me.zmp_inside_fraction * 100.0));
    assert_eq!(
        cells[8],
        format!("{:.2}", me.backward_drift_per_jump_m * 100.0)
    );
}

/// The README's sentences on hopping, running and the second robot quote these figures.
#[test]
fn readme_hop_and_second_robot_figures_are_true() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let text = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    // "(8 hops, 10 ms, 100.0 %, 0.8 cm)" for a hop, "(10 flights, 12 ms, 97.5 %, 2.7 cm)"
    // for a run, "(10 ms, 100.0 %, 0.5 cm)" for a jump.
    let quote = |file: &str, scenario: Scenario| {
        let m = robot(file);
        let (me, _) = simulate(&m, &Config::for_robot(scenario, &m).unwrap()).unwrap();
        let hops = match scenario {
            Scenario::Hop => format!("{} hops, ", me.flights),
            Scenario::Run | Scenario::Commands => format!("{} flights, ", me.flights),
            Scenario::Jump => String::new(),
        };
        let want = format!(
            "({hops}{:.0} ms, {:.1} %, {:.1} cm)",
            me.flight_time_error_max_s.expect("flights paired") * 1e3,
            me.zmp_inside_fraction * 100.0,
            me.backward_drift_per_jump_m * 100.0
        );
        assert!(text.contains(&want), "README should quote {want}");
    };
    quote("ezr_biped.toml", Scenario::Hop);
    quote("ezr_small.toml", Scenario::Hop);
    quote("ezr_small.toml", Scenario::Jump);
    quote("ezr_biped.toml", Scenario::Run);
    quote("ezr_small.toml", Scenario::Run);
}

/// Regression: a run whose detected flights could not be paired with the planned ones
/// reported an infinite flight-time error (printed as NaN). Whatever a scenario does, its
/// metrics are finite numbers; a scenario that flies every planned flight has an error.
#[test]
fn metrics_are_finite_even_when_flights_cannot_be_paired() {
    let m = robot("ezr_biped.toml");
    for sc in [Scenario::Run, Scenario::Jump] {
        let (me, _) = simulate(&m, &Config::for_robot(sc, &m).unwrap()).unwrap();
        if !me.fell && me.flights == me.flights_planned {
            assert!(me.flight_time_error_max_s.is_some(), "{sc:?}: {me:?}");
        }
        for v in [
            me.flight_time_error_max_s.unwrap_or(0.0),
            me.zmp_inside_fraction,
            me.torso_roll_peak_deg,
            me.torso_pitch_peak_deg,
            me.backward_drift_per_jump_m,
            me.lateral_drift_per_jump_m,
            me.duration_s,
        ]
        .iter()
        .chain(&me.flight_durations)
        {
            assert!(v.is_finite(), "{sc:?}: {me:?}");
        }
    }
}

/// The README's tracking table (after `<!-- tracking -->`) is what the simulation measures:
/// every row recomputed.
#[test]
fn readme_tracking_table_is_true() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let block = readme.split("<!-- tracking -->").nth(1).unwrap();
    let table: Vec<&str> = block
        .lines()
        .skip(3)
        .take_while(|l| l.starts_with('|'))
        .collect();
    let mut want = vec![];
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        for sc in [Scenario::Jump, Scenario::Hop, Scenario::Run] {
            let cfg = Config::for_robot(sc, &m).unwrap();
            let (me, _) = simulate(&m, &cfg).unwrap();
            let t = &me.tracking;
            assert_eq!(t.touchdowns_missed, 0, "{file} {sc:?}");
            // The designed speed: a run's stride over its period, none in place.
            let designed = match sc {
                Scenario::Run => {
                    cfg.run.stride_length / (cfg.run.support_time + cfg.run.flight_time)
                }
                _ => 0.0,
            };
            want.push(format!(
                "| {} | {} | {:.1} / {:.1} | {:.1} | {:.1} / {:.1} | {:.2} | {:.0} | {:.1} ({:.1}) | {:.2} ({:.2}) |",
                file.trim_end_matches(".toml"),
                format!("{sc:?}").to_lowercase(),
                t.zmp_error_rms_m.unwrap() * 1e3,
                t.zmp_error_max_m.unwrap() * 1e3,
                t.tipping_fraction.unwrap() * 100.0,
                t.com_error_rms_m.unwrap() * 1e3,
                t.com_error_max_m.unwrap() * 1e3,
                t.touchdown_placement_error_max_m.unwrap() * 1e2,
                t.touchdown_time_error_max_s.unwrap() * 1e3,
                t.touchdown_peak_force_max_bw.unwrap(),
                t.touchdowns
                    .iter()
                    .filter_map(|d| d.planned_peak_force_bw)
                    .fold(0.0, f64::max),
                me.speed_mps.unwrap(),
                designed,
            ));
        }
    }
    assert_eq!(table, want, "README rows should be:\n{}", want.join("\n"));
}
