//! `ezr-sim`: plan a gait with EZR, run it in physics on a biped, print the metrics.
//!
//! ```text
//! ezr-sim jump                      # the paper's one-legged jump on the shipped robot
//! ezr-sim hop --robot robots/ezr_small.toml --planner point-mass --out hop.mcap
//! ezr-sim run --stride-length 0.25 --support-time 0.22   # another run
//! ezr-sim jump --driver & ezr-rt loop jump    # the same jump, the loop in its own process
//! ezr-sim check --robot my_robot.toml        # set-up and feasible gaits, no physics
//! ezr-sim commands examples/commands.toml    # a command timeline from standing
//! ```
//! Exit status: 0 when the robot did not fall, 1 when it fell, 2 on errors.

use clap::{Parser, ValueEnum};
use ezr_rt::msg::Services;
use ezr_rt::robot::RobotModel;
use ezr_rt::runlog::LogSink;
use ezr_sim::driver::{DriverOptions, run_driver};
use ezr_sim::scenario::{
    Config, Metrics, PlannerKind, RunOptions, RunShape, Scenario, simulate_with,
};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, ValueEnum)]
enum Gait {
    /// The paper's one-legged vertical jump (T_f = 0.12 s, T_s = 0.75 s, 5 cycles).
    Jump,
    /// Hopping in place: repeated one-legged hops with a short support.
    Hop,
    /// A 10-stride run.
    Run,
    /// A timeline of commanded gaits from standing (FILE, TOML; default the shipped
    /// example: stand, run at 1.0 then 1.5 m/s, stop and stand, jump twice, stand).
    Commands,
    /// No simulation: load the robot, print its set-up (mass, CoM, reachable CoM heights,
    /// the start posture's joint margins), the scaled gaits and which are feasible.
    Check,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum PlannerArg {
    /// EZR with the robot's composite inertia (twist-free angular velocity).
    Ezr,
    /// EZR with the paper's angular velocity, eq. (7) (the body yaws with the azimuth).
    Paper,
    /// The point mass with the planned motion's whole-body angular momentum fed forward
    /// into the ZMP (also spelt `whole_body`).
    #[value(alias = "whole_body")]
    WholeBody,
    /// The baseline: a point mass (angular-momentum rate ignored); also spelt
    /// `point_mass`, as in Python.
    #[value(alias = "point_mass")]
    PointMass,
    /// EZR and the point mass, side by side.
    Both,
    /// EZR, the paper's EZR, the point mass and the whole-body model.
    All,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum TorsoArg {
    /// Roll and pitch turned so that the planned motion has no angular momentum in them
    /// (the default; a run's about the legs' mean over a gait cycle).
    Balanced,
    /// Upright.
    Upright,
    /// Balanced tick by tick from the motion so far (what live commands allow).
    Causal,
}

/// Plan a gait with Eulerian ZMP Resolution and run it in rapier physics.
#[derive(Parser)]
#[command(name = "ezr-sim", version)]
struct Args {
    /// The gait to run.
    scenario: Gait,
    /// The command timeline of `commands` (TOML: `[[command]]` tables of t, gait and its
    /// parameters, as examples/commands.toml).
    file: Option<PathBuf>,
    /// Robot role file (TOML naming the URDF); default: the shipped robots/ezr_biped.toml.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Planner.
    #[arg(long, value_enum, default_value = "both")]
    planner: PlannerArg,
    /// Write an MCAP log here (with `--planner both`, the EZR run).
    #[arg(long)]
    out: Option<PathBuf>,
    /// ZMP stabilizer gain, 0 to 1 (default: the control block's, 0.2). With 0 a vertical
    /// jump stays on the pole, where EZR and the point-mass baseline coincide.
    #[arg(long, value_parser = zmp_gain)]
    zmp_gain: Option<f64>,
    /// The torso in support (default: balanced).
    #[arg(long, value_enum)]
    torso: Option<TorsoArg>,
    /// Commands only: send the timeline's commands to the servo while it runs, each at its
    /// time, the gait designed as they arrive (as `ezr-rt loop commands --live-commands` with
    /// `ezr-rt command`), instead of planned from the whole timeline before the first tick.
    #[arg(long)]
    live_commands: bool,
    /// Run only: number of strides (1 to 32, ezr_core::gait::MAX_STRIDES; default 10).
    #[arg(long)]
    strides: Option<usize>,
    /// Run only: distance between consecutive footholds, m (default 0.30).
    #[arg(long)]
    stride_length: Option<f64>,
    /// Run only: support time per stride, s (default 0.20).
    #[arg(long)]
    support_time: Option<f64>,
    /// Run only: flight time per stride, s (default 0.08).
    #[arg(long)]
    flight_time: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Serve the run live over Foxglove's WebSocket protocol on this address (default
    /// 127.0.0.1:8765; Foxglove: Open connection, ws://127.0.0.1:8765), paced to the wall
    /// clock. Only the first planner's run is served.
    #[arg(long, num_args = 0..=1, default_missing_value = "127.0.0.1:8765", value_name = "ADDR")]
    live: Option<String>,
    /// Be the robot's driver over iceoryx2 instead of running the control in-process:
    /// serve `ezr-rt loop` (started with the same scenario, robot and planner) on the
    /// services `{prefix}/*`, one physics step per command. Takes the first planner of
    /// `--planner` (EZR for `both`).
    #[arg(long)]
    driver: bool,
    /// Service-name prefix with `--driver`.
    #[arg(long, default_value = "ezr")]
    prefix: String,
}

fn zmp_gain(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(g) if (0.0..=1.0).contains(&g) => Ok(g),
        _ => Err(format!("{s:?}: allowed a number from 0 to 1")),
    }
}

fn row(name: &str, m: &Metrics) -> String {
    format!(
        "| {name:<10} | {:>5} | {:>4}/{:<4} | {:>8} | {:>6.1} % | {:>6.2} | {:>6.2} | {:>7.2} | {:>7.2} |",
        if m.fell { "yes" } else { "no" },
        m.flights,
        m.flights_planned,
        // No figure when the flights cannot be paired with the planned ones.
        m.flight_time_error_max_s
            .map_or_else(|| "-".to_string(), |e| format!("{:.1}", e * 1e3)),
        m.zmp_inside_fraction * 100.0,
        m.torso_roll_peak_deg,
        m.torso_pitch_peak_deg,
        m.backward_drift_per_jump_m * 100.0,
        m.lateral_drift_per_jump_m * 100.0,
    )
}

/// The tracking table's row: ZMP and CoM error (RMS / max, mm), tipping (%), the largest
/// touchdown placement (cm) and time (ms) errors, the missed touchdowns and the largest
/// landing force (body weights); `-` where there is nothing to measure.
fn tracking_row(name: &str, m: &Metrics) -> String {
    let t = &m.tracking;
    let f = |v: Option<f64>, k: f64, d: usize| {
        v.map_or_else(|| "-".to_string(), |v| format!("{:.d$}", v * k))
    };
    format!(
        "| {name:<10} | {:>6} / {:<6} | {:>6} | {:>6} / {:<6} | {:>7} | {:>7} | {:>6}/{:<3} | {:>10} |",
        f(t.zmp_error_rms_m, 1e3, 1),
        f(t.zmp_error_max_m, 1e3, 1),
        f(t.tipping_fraction, 100.0, 1),
        f(t.com_error_rms_m, 1e3, 1),
        f(t.com_error_max_m, 1e3, 1),
        f(t.touchdown_placement_error_max_m, 1e2, 2),
        f(t.touchdown_time_error_max_s, 1e3, 0),
        t.touchdowns_missed,
        t.touchdowns.len(),
        f(t.touchdown_peak_force_max_bw, 1.0, 1),
    )
}

/// The robot of `--robot` (the shipped default without it); on error the message is
/// printed and the exit status (2) returned.
fn commands_rows(name: &str, m: &Metrics) -> String {
    let mut out = String::new();
    for c in &m.command_results {
        let (cmd, measured) = match c.gait {
            // Drifting sideways: the lateral speed after the forward one, both measured.
            "run" if c.lateral_speed != 0.0 => (
                if c.yaw_rate != 0.0 {
                    format!(
                        "run {:.2} {:+.2} rad/s {:+.2} lat",
                        c.speed, c.yaw_rate, c.lateral_speed
                    )
                } else {
                    format!("run {:.2} m/s {:+.2} lat", c.speed, c.lateral_speed)
                },
                match (c.measured_speed_mps, c.measured_lateral_speed_mps) {
                    (Some(v), Some(u)) => format!("{v:.3} {u:+.3}"),
                    _ => "-".to_string(),
                },
            ),
            "run" if c.yaw_rate != 0.0 => (
                format!("run {:.2} m/s {:+.2} rad/s", c.speed, c.yaw_rate),
                c.measured_speed_mps
                    .map_or_else(|| "-".to_string(), |v| format!("{v:.3} m/s")),
            ),
            "run" => (
                format!("run {:.2} m/s", c.speed),
                c.measured_speed_mps
                    .map_or_else(|| "-".to_string(), |v| format!("{v:.3} m/s")),
            ),
            "jump" | "hop" => (
                format!("{} {}×{:.3} s", c.gait, c.count, c.flight_time),
                c.measured_flight_time_s.map_or_else(
                    || "no flight".to_string(),
                    |v| format!("{}×{v:.3} s", c.flights),
                ),
            ),
            g => (g.to_string(), "-".to_string()),
        };
        let tr = &c.tracking;
        let mm = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{:.1}", v * 1e3));
        out += &format!(
            "| {name:<10} | {:>6.2} | {cmd:<24} | {measured:>13} | {:>11} | {:>12} | {:>10} | {:>6} | {:>10} | {:>14} |\n",
            c.t,
            match (c.measured_heading_change_rad, c.heading_change_rad) {
                (Some(m), Some(w)) => format!("{m:+.2}/{w:+.2}"),
                _ => "-".to_string(),
            },
            c.transition_s
                .map_or_else(|| "never".to_string(), |v| format!("{v:.2}")),
            mm(tr.zmp_error_rms_m),
            tr.tipping_fraction
                .map_or_else(|| "-".to_string(), |v| format!("{:.1}", v * 1e2)),
            mm(tr.com_error_rms_m),
            if m.ended_standing { "yes" } else { "no" },
        );
    }
    out
}

/// Stack of each simulation thread, bytes: setting a run up holds several whole plans
/// (about 110 kB each) in its frames, 2.1 MB deep measured for the commanded timeline
/// (a thread's default is 2 MiB).
const SIM_THREAD_STACK: usize = 32 << 20;

fn load(args: &Args) -> Result<RobotModel, ExitCode> {
    match &args.robot {
        Some(p) => RobotModel::from_role_file(p),
        None => RobotModel::default_robot(),
    }
    .map_err(|e| {
        eprintln!("ezr-sim: {e}");
        ExitCode::from(2)
    })
}

/// `ezr-sim check`: exit 0 when the robot loads and can stand (whatever its scenarios'
/// feasibility), 2 otherwise.
fn check(args: &Args) -> ExitCode {
    let model = match load(args) {
        Ok(m) => m,
        Err(code) => return code,
    };
    let c = match ezr_rt::task::check_robot(&model, Config::new(Scenario::Jump).dt) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("ezr-sim: robot {} ({:.1} kg): {e}", model.name, model.mass);
            return ExitCode::from(2);
        }
    };
    print!("{}", ezr_sim::check::report(&model, &c));
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args = Args::parse();
    let scenario = match args.scenario {
        Gait::Jump => Scenario::Jump,
        Gait::Hop => Scenario::Hop,
        Gait::Run => Scenario::Run,
        Gait::Commands => Scenario::Commands,
        Gait::Check => return check(&args),
    };
    let timeline = match (&args.file, scenario) {
        (None, _) => None,
        (Some(f), Scenario::Commands) => {
            match std::fs::read_to_string(f)
                .map_err(|e| format!("{}: {e}", f.display()))
                .and_then(|text| {
                    ezr_rt::commands::parse_commands(&text)
                        .map_err(|e| format!("{}: {e}", f.display()))
                }) {
                Ok(t) => Some(t),
                Err(e) => {
                    eprintln!("ezr-sim: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        (Some(_), _) => {
            eprintln!("ezr-sim: a FILE applies to `commands` only");
            return ExitCode::from(2);
        }
    };
    // The run's options replacing a shape's values.
    let options = |shape: RunShape| {
        shape.with(
            scenario,
            args.strides,
            args.stride_length,
            args.support_time,
            args.flight_time,
        )
    };
    // The options first, on the default shape, before the robot is loaded: the same caps
    // as in Python (checked again on the robot's scaled shape when the run is planned).
    let checked = options(RunShape::default())
        .map_err(|name| format!("--{} applies to the run only", name.replace('_', "-")));
    if let Err(e) =
        checked.and_then(|s| s.check(Config::new(scenario).dt).map_err(|e| e.to_string()))
    {
        eprintln!("ezr-sim: {e}");
        return ExitCode::from(2);
    }
    let model = match load(&args) {
        Ok(m) => m,
        Err(code) => return code,
    };
    // The robot's set-up and scaled gait, with the options (their names checked above).
    let mut base_cfg = match Config::for_robot(scenario, &model) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("ezr-sim: robot set-up: {e}");
            return ExitCode::from(2);
        }
    };
    base_cfg.run = options(base_cfg.run).unwrap_or(base_cfg.run);
    if let Some(t) = timeline {
        base_cfg.commands = t;
    }
    if args.live_commands {
        if scenario != Scenario::Commands {
            eprintln!("ezr-sim: --live-commands applies to `commands` only");
            return ExitCode::from(2);
        }
        base_cfg.live = true;
    }
    match args.torso {
        Some(TorsoArg::Balanced) => base_cfg.torso = ezr_sim::scenario::Torso::Balanced,
        Some(TorsoArg::Upright) => base_cfg.torso = ezr_sim::scenario::Torso::Upright,
        Some(TorsoArg::Causal) => base_cfg.torso = ezr_sim::scenario::Torso::Causal,
        None => {}
    }
    let mut planners: Vec<(&str, PlannerKind)> = match args.planner {
        PlannerArg::Ezr => vec![("EZR", PlannerKind::Ezr)],
        PlannerArg::Paper => vec![("EZR paper", PlannerKind::EzrPaper)],
        PlannerArg::WholeBody => vec![("whole body", PlannerKind::WholeBody)],
        PlannerArg::PointMass => vec![("point mass", PlannerKind::PointMass)],
        PlannerArg::Both => vec![
            ("EZR", PlannerKind::Ezr),
            ("point mass", PlannerKind::PointMass),
        ],
        PlannerArg::All => vec![
            ("EZR", PlannerKind::Ezr),
            ("EZR paper", PlannerKind::EzrPaper),
            ("point mass", PlannerKind::PointMass),
            ("whole body", PlannerKind::WholeBody),
        ],
    };
    if args.driver {
        planners.truncate(1);
    }
    println!(
        "robot {} ({:.1} kg), scenario {:?}",
        model.name, model.mass, scenario
    );
    let live = match &args.live {
        Some(addr) => match ezr_rt::live::LiveServer::start(addr, &model) {
            Ok(s) => {
                println!("live: ws://{} (Foxglove: Open connection)", s.local_addr());
                Some(s)
            }
            Err(e) => {
                eprintln!("ezr-sim: {e}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let live_sink = live.as_ref().map(|s| s.sink());
    // The planners' runs are independent: one thread each (the machine's cores are the
    // limit; the physics itself is serial).
    let multi = if args.quiet {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::new()
    };
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = planners
            .iter()
            .enumerate()
            .map(|(k, &(name, kind))| {
                let mut cfg = Config {
                    planner: kind,
                    ..base_cfg
                };
                if let Some(g) = args.zmp_gain {
                    cfg.control.zmp.gain = g;
                }
                let bar = multi.add(ProgressBar::new(1000));
                bar.set_style(
                    ProgressStyle::with_template("{msg:>12} [{bar:40}] {percent:>3}% {elapsed}")
                        .unwrap_or_else(|_| ProgressStyle::default_bar()),
                );
                bar.set_message(name.to_string());
                let model = &model;
                let (driver, prefix) = (args.driver, &args.prefix);
                // The log is of the first planner's run; its file is created before the
                // run, so a bad path fails at once.
                let log = if k == 0 { args.out.clone() } else { None };
                let live = if k == 0 { live_sink.clone() } else { None };
                let thread = std::thread::Builder::new().stack_size(SIM_THREAD_STACK);
                thread.spawn_scoped(scope, move || {
                    let r = if driver {
                        bar.finish_and_clear();
                        let services = Services::with_prefix(prefix);
                        let sink = match &log {
                            Some(p) => {
                                Some(LogSink::create_for(p, &model).map_err(|e| e.to_string())?)
                            }
                            None => None,
                        };
                        println!("driver: waiting for `ezr-rt loop` on {prefix}/*");
                        let r = run_driver(model, &cfg, &services, &DriverOptions::default(), sink)
                            .map_err(|e| e.to_string());
                        if let Ok((m, _)) = &r {
                            // Every figure to the bit (Rust's `{:?}` of an f64 reads back
                            // as the same f64): comparable with an in-process run.
                            println!("driver applied {}", m.commands);
                            println!("driver metrics {m:?}");
                        }
                        r
                    } else {
                        let opts = RunOptions {
                            log,
                            real_time: live.is_some(),
                            live,
                            ..RunOptions::default()
                        };
                        simulate_with(model, &cfg, &opts, &mut |f| {
                            bar.set_position((f * 1000.0) as u64)
                        })
                        .map_err(|e| e.to_string())
                    };
                    bar.finish_and_clear();
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join(),
                Err(e) => Ok(Err(format!("the simulation thread could not start: {e}"))),
            })
            .collect()
    });
    let mut rows = vec![];
    let mut tracking = vec![];
    let mut budget = vec![];
    let mut commands = vec![];
    let mut fell = false;
    for (k, ((name, _), result)) in planners.iter().zip(results).enumerate() {
        let (metrics, _records) = match result {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => {
                eprintln!("ezr-sim: {e}");
                return ExitCode::from(2);
            }
            Err(_) => {
                eprintln!("ezr-sim: the {name} simulation thread panicked");
                return ExitCode::from(2);
            }
        };
        if let (Some(out), 0) = (&args.out, k) {
            println!("log written to {}", out.display());
        }
        if metrics.ik_budget_exhausted > 0 {
            budget.push(format!(
                "{} of {} ticks ({name})",
                metrics.ik_budget_exhausted, metrics.commands.count
            ));
        }
        if let Some(why) = &metrics.stop_reason {
            println!("{name}: stopped at {why}");
        }
        fell |= metrics.fell;
        if !metrics.command_results.is_empty() {
            commands.push(commands_rows(name, &metrics));
        }
        rows.push(row(name, &metrics));
        tracking.push(tracking_row(name, &metrics));
    }
    println!(
        "| planner    | fell  | flights   | ft err ms | ZMP in   | roll ° | pitch ° | back cm | lat cm  |"
    );
    println!(
        "|------------|-------|-----------|----------|----------|--------|--------|---------|---------|"
    );
    for r in rows {
        println!("{r}");
    }
    println!(
        "Tracking, measured against the plan before feedback (ZMP over loaded support and stand samples):"
    );
    println!(
        "| planner    | ZMP rms/max mm  | tip %  | CoM rms/max mm  | TD cm   | TD ms   | TD missed  | TD peak ×W |"
    );
    println!(
        "|------------|-----------------|--------|-----------------|---------|---------|------------|------------|"
    );
    for r in tracking {
        println!("{r}");
    }
    if !commands.is_empty() {
        println!(
            "Commands, measured (run: mean speed along the path over the strides from the first within 10 % of the command, as the robot's bounds clamp it, to the next command, and the heading change over them, measured / commanded; jump, hop: flights × mean flight time; tracking from the command to the next):"
        );
        println!(
            "| planner    | t s    | command                  | measured      | turn rad    | transition s | ZMP rms mm | tip %  | CoM rms mm | ended standing |"
        );
        println!(
            "|------------|--------|--------------------------|---------------|-------------|--------------|------------|--------|------------|----------------|"
        );
        for c in commands {
            print!("{c}");
        }
    }
    if !budget.is_empty() {
        let b = ezr_rt::control::IK_TICK_BUDGET;
        println!(
            "IK out of its tick budget ({} iterations, {} factorizations; the best posture commanded): {}",
            b.iterations,
            b.factorizations,
            budget.join(", ")
        );
    }
    if fell {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
