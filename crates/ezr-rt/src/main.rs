//! `ezr-rt`: the real-time servo loop as a process, and a mock driver.
//!
//! ```text
//! ezr-rt loop jump                   # serve the jump to whichever driver publishes on ezr/*
//! ezr-rt loop hop --prefix robot2 --rate 1000 --stale-periods 5
//! ezr-rt mock-driver jump --periods 3000      # kinematic echo, for bring-up and tests
//! ezr-rt loop commands --commands examples/commands.toml   # a command timeline, from standing
//! ezr-rt loop commands --live-commands     # live: the gait follows `ezr-rt command`
//! ezr-rt command run --speed 1.0 --yaw-rate 0.3     # (also stand, stop, jump, hop)
//! ezr-rt command timeline examples/commands.toml    # a timeline sent live by loop time
//! ```
//! `ezr-sim jump --driver` is the simulated robot as a driver. Exit status of `loop`: 0 when
//! the plan ran to its end, 3 when the loop went safe before, 4 when no driver came
//! (`--wait-ticks`), 5 when SIGINT or SIGTERM stopped a plan before its end, 2 on errors.

use clap::{Args as ClapArgs, Parser, Subcommand, ValueEnum};
use ezr_rt::driver::{MockDriver, MockFaults};
use ezr_rt::ipc::{DriverPorts, LoopOptions, LoopPorts, ServoLoop, Stall};
use ezr_rt::msg::{LoopState, Services};
use ezr_rt::os;
use ezr_rt::robot::RobotModel;
use ezr_rt::runlog::LogSink;
use ezr_rt::servo::{Servo, ServoConfig};
use ezr_rt::task::{Config, PlannerKind, Scenario};
use ezr_rt::timing::Deadline;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, ValueEnum)]
enum Gait {
    /// The paper's one-legged vertical jump.
    Jump,
    /// Hopping in place.
    Hop,
    /// A 10-stride run.
    Run,
    /// A command timeline from standing (`--commands FILE`, TOML as ezr-sim's; default
    /// the shipped example), planned whole: the same FILE must be given to the driver.
    Commands,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlannerArg {
    /// EZR with the robot's composite inertia.
    Ezr,
    /// EZR with the paper's angular velocity, eq. (7).
    Paper,
    /// The point mass with the planned motion's whole-body angular momentum.
    #[value(alias = "whole_body")]
    WholeBody,
    /// The point-mass baseline (also spelt `point_mass`, as in Python).
    #[value(alias = "point_mass")]
    PointMass,
}

#[derive(ClapArgs)]
struct Common {
    /// The gait.
    scenario: Gait,
    /// Robot role file (TOML naming the URDF); default: the shipped robots/ezr_biped.toml.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Planner.
    #[arg(long, value_enum, default_value = "ezr")]
    planner: PlannerArg,
    /// Service-name prefix: services `{prefix}/sensors`, `/commands`, `/status`, `/plan`.
    #[arg(long, default_value = "ezr")]
    prefix: String,
    /// Rate, Hz (the control period is its inverse).
    #[arg(long, default_value_t = 1000.0)]
    rate: f64,
    /// The command timeline of `commands` (TOML: `[[command]]` tables of t, gait and its
    /// parameters, as examples/commands.toml).
    #[arg(long, value_name = "FILE")]
    commands: Option<PathBuf>,
    /// `commands` only: no timeline planned ahead; the gait is designed while the loop
    /// runs, from the gait commands arriving on `{prefix}/gait` (`ezr-rt command`).
    #[arg(long)]
    live_commands: bool,
}

#[derive(ClapArgs)]
struct LoopArgs {
    #[command(flatten)]
    common: Common,
    /// Ticks without a new sensor frame before the safe state.
    #[arg(long, default_value_t = 3)]
    stale_periods: u32,
    /// Consecutive rejected frames before the safe state.
    #[arg(long, default_value_t = 3)]
    reject_limit: u32,
    /// Identical frames in a row that count as frozen.
    #[arg(long, default_value_t = 20)]
    frozen_frames: u32,
    /// Consecutive missed deadlines before the safe state.
    #[arg(long, default_value_t = 10)]
    miss_limit: u32,
    /// Ticks to keep serving hold commands once finished or safe.
    #[arg(long, default_value_t = 500)]
    linger_ticks: u64,
    /// Give up after this many ticks without a driver.
    #[arg(long)]
    wait_ticks: Option<u64>,
    /// A tick that wakes without a new frame polls this long (µs) for one (for a driver
    /// that answers each command with a frame, as the simulation does; 0: never).
    #[arg(long, default_value_t = 0)]
    frame_wait_us: u64,
    /// Do not try mlockall and SCHED_FIFO.
    #[arg(long)]
    no_realtime: bool,
    /// Write an MCAP log of every tick here (by a thread of its own).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Serve every tick live over Foxglove's WebSocket protocol on this address (e.g.
    /// 127.0.0.1:8765), off the real-time thread; a slow viewer misses ticks, the loop
    /// never waits.
    #[arg(long, value_name = "ADDR")]
    live: Option<String>,
    /// With --live-commands: from this plan time on (s), end once the robot stands at rest
    /// on the stand command (default: run until stopped).
    #[arg(long, value_name = "S")]
    end_after: Option<f64>,
    /// Fault injection: slow ticks from this tick on (with --stall-ticks, --stall-us).
    #[arg(long, default_value_t = 0)]
    stall_from: u64,
    /// Fault injection: number of slow ticks.
    #[arg(long, default_value_t = 0)]
    stall_ticks: u64,
    /// Fault injection: extra time per slow tick, µs.
    #[arg(long, default_value_t = 0)]
    stall_us: u64,
}

#[derive(ClapArgs)]
struct MockArgs {
    #[command(flatten)]
    common: Common,
    /// Exit after this many periods.
    #[arg(long, default_value_t = 10_000)]
    periods: u64,
    /// Fault: stop publishing after this many frames.
    #[arg(long)]
    stop_after: Option<u64>,
    /// Fault: NaN joint positions from this frame on.
    #[arg(long)]
    nan_after: Option<u64>,
    /// Fault: frozen values from this frame on.
    #[arg(long)]
    freeze_after: Option<u64>,
}

#[derive(Subcommand)]
enum Action {
    /// Run the servo loop.
    Loop(LoopArgs),
    /// Run the mock driver (joints echo the commands).
    MockDriver(MockArgs),
    /// Publish a gait command to a live loop (`loop commands --live-commands`).
    Command(SendArgs),
}

#[derive(ClapArgs)]
struct SendArgs {
    /// What to ask for.
    #[command(subcommand)]
    gait: Send,
    /// Service-name prefix of the loop (its `{prefix}/gait`).
    #[arg(long, default_value = "ezr", global = true)]
    prefix: String,
    /// Keep publishing the (last) command this long, s, so that a loop ticking meanwhile
    /// surely reads it (it takes each command once).
    #[arg(long, default_value_t = 0.5, global = true)]
    hold: f64,
}

#[derive(Subcommand)]
enum Send {
    /// Stand (from running: decelerate and stop on both feet).
    Stand,
    /// The same as `stand`.
    Stop,
    /// Run.
    Run {
        /// Forward speed, m/s (clamped to the robot's bound).
        #[arg(long)]
        speed: f64,
        /// Yaw rate, rad/s, positive turning left (clamped to the robot's bound).
        #[arg(long, default_value_t = 0.0)]
        yaw_rate: f64,
        /// Lateral speed, m/s, positive to the left (clamped to what the robot's stance
        /// width allows).
        #[arg(long, default_value_t = 0.0)]
        lateral_speed: f64,
    },
    /// One-legged jumps.
    Jump {
        /// Flight time, s.
        #[arg(long, default_value_t = 0.12)]
        flight_time: f64,
        /// Number of jumps.
        #[arg(long, default_value_t = 1)]
        count: u32,
    },
    /// Hops.
    Hop {
        /// Flight time, s.
        #[arg(long, default_value_t = 0.12)]
        flight_time: f64,
        /// Number of hops.
        #[arg(long, default_value_t = 1)]
        count: u32,
    },
    /// A command timeline (TOML as `ezr-sim commands FILE`), each command sent when the
    /// loop's plan time (its status) reaches the command's time; ends after the last
    /// (held `--hold` s) or when the loop ends.
    Timeline {
        /// The timeline.
        file: PathBuf,
        /// Give up when the loop publishes no status for this long, s.
        #[arg(long, default_value_t = 30.0)]
        timeout: f64,
    },
}

/// Publish `command` on `publisher` as the next command of this process (sequence `seq`).
fn publish_gait(
    publisher: &ezr_rt::ipc::GaitPublisher,
    command: &ezr_core::sequencer::GaitCommand,
    seq: u64,
) -> bool {
    let mut m = ezr_rt::msg::GaitCommandMsg::of(command);
    m.sequence = seq;
    m.sender_pid = std::process::id();
    m.stamp_ns = os::now_ns();
    ezr_rt::ipc::send(publisher, &m)
}

fn run_send(a: &SendArgs) -> Result<ExitCode, String> {
    use ezr_core::sequencer::GaitCommand;
    if !(a.hold.is_finite() && (0.0..=60.0).contains(&a.hold)) {
        return Err(format!("--hold {}: allowed 0 to 60 s", a.hold));
    }
    let services = Services::with_prefix(&a.prefix);
    let node = ezr_rt::ipc::node("ezr_rt_command").map_err(|e| e.to_string())?;
    let (_gait_service, publisher) =
        ezr_rt::ipc::publisher::<ezr_rt::msg::GaitCommandMsg>(&node, &services.gait)
            .map_err(|e| e.to_string())?;
    let hold = |command: &GaitCommand, seq: u64| {
        let until = os::now_ns() + (a.hold * 1e9) as u64;
        loop {
            publish_gait(&publisher, command, seq);
            if os::now_ns() >= until {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    };
    let one = match a.gait {
        Send::Stand | Send::Stop => Some(GaitCommand::Stand),
        Send::Run {
            speed,
            yaw_rate,
            lateral_speed,
        } => Some(GaitCommand::Run {
            speed,
            yaw_rate,
            lateral_speed,
        }),
        Send::Jump { flight_time, count } => Some(GaitCommand::Jump { flight_time, count }),
        Send::Hop { flight_time, count } => Some(GaitCommand::Hop { flight_time, count }),
        Send::Timeline { .. } => None,
    };
    if let Some(c) = one {
        hold(&c, 1);
        println!("ezr-rt: sent {c:?} on {}", services.gait);
        return Ok(ExitCode::SUCCESS);
    }
    let Send::Timeline { file, timeout } = &a.gait else {
        return Ok(ExitCode::SUCCESS);
    };
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let timeline =
        ezr_rt::commands::parse_commands(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    let (_status_service, status_sub) =
        ezr_rt::ipc::subscriber::<ezr_rt::msg::Status>(&node, &services.status)
            .map_err(|e| e.to_string())?;
    let mut status = ezr_rt::msg::Status::default();
    let mut heard = os::now_ns();
    let mut seq = 0u64;
    let mut last: Option<GaitCommand> = None;
    for (t, c) in timeline.commands() {
        // Until the loop's plan time reaches t, repeating the last command sent.
        loop {
            if ezr_rt::ipc::receive_newest(&status_sub, &mut status) {
                heard = os::now_ns();
            }
            let state = LoopState::from_u32(status.state);
            if matches!(state, Some(LoopState::Finished | LoopState::Safe)) {
                println!("ezr-rt: the loop ended ({state:?}) before the command at {t} s");
                return Ok(ExitCode::SUCCESS);
            }
            if state == Some(LoopState::Running) && status.plan_time >= *t {
                break;
            }
            if os::now_ns().saturating_sub(heard) > (timeout * 1e9) as u64 {
                return Err(format!(
                    "no status from {} for {timeout} s",
                    services.status
                ));
            }
            if let Some(l) = &last {
                publish_gait(&publisher, l, seq);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        seq += 1;
        publish_gait(&publisher, c, seq);
        println!(
            "ezr-rt: sent {c:?} at plan time {:.3} s (timeline {t} s)",
            status.plan_time
        );
        last = Some(*c);
    }
    if let Some(l) = &last {
        hold(l, seq);
    }
    Ok(ExitCode::SUCCESS)
}

/// The EZR real-time servo loop over iceoryx2.
#[derive(Parser)]
#[command(name = "ezr-rt", version)]
struct Args {
    #[command(subcommand)]
    command: Action,
}

fn task(c: &Common) -> Result<(RobotModel, Config), String> {
    let model = match &c.robot {
        Some(p) => RobotModel::from_role_file(p),
        None => RobotModel::default_robot(),
    }
    .map_err(|e| format!("robot: {e}"))?;
    let scenario = match c.scenario {
        Gait::Jump => Scenario::Jump,
        Gait::Hop => Scenario::Hop,
        Gait::Run => Scenario::Run,
        Gait::Commands => Scenario::Commands,
    };
    let timeline = match (&c.commands, scenario) {
        (None, _) => None,
        (Some(f), Scenario::Commands) => {
            let text = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
            Some(
                ezr_rt::commands::parse_commands(&text)
                    .map_err(|e| format!("{}: {e}", f.display()))?,
            )
        }
        (Some(_), _) => return Err("--commands applies to `commands` only".into()),
    };
    if !(c.rate.is_finite() && (10.0..=20_000.0).contains(&c.rate)) {
        return Err(format!("--rate {}: allowed 10 to 20000 Hz", c.rate));
    }
    let mut cfg = Config::for_robot_at(scenario, &model, 1.0 / c.rate)
        .map_err(|e| format!("robot set-up: {e}"))?;
    cfg.planner = match c.planner {
        PlannerArg::Ezr => PlannerKind::Ezr,
        PlannerArg::Paper => PlannerKind::EzrPaper,
        PlannerArg::WholeBody => PlannerKind::WholeBody,
        PlannerArg::PointMass => PlannerKind::PointMass,
    };
    if let Some(t) = timeline {
        cfg.commands = t;
    }
    if c.live_commands {
        if scenario != Scenario::Commands {
            return Err("--live-commands applies to `commands` only".into());
        }
        cfg.live = true;
    }
    Ok((model, cfg))
}

fn run_loop(a: &LoopArgs) -> Result<ExitCode, String> {
    let (model, cfg) = task(&a.common)?;
    let scfg = ServoConfig {
        stale_periods: a.stale_periods,
        reject_limit: a.reject_limit,
        frozen_frames: a.frozen_frames,
        miss_limit: a.miss_limit,
        ..ServoConfig::default()
    };
    let servo = Servo::new(model, cfg, scfg).map_err(|e| e.to_string())?;
    let services = Services::with_prefix(&a.common.prefix);
    let ports = LoopPorts::connect(&services, "ezr_rt_loop").map_err(|e| e.to_string())?;
    os::catch_termination();
    let opts = LoopOptions {
        period_ns: (1e9 / a.common.rate).round() as u64,
        realtime: !a.no_realtime,
        linger_ticks: a.linger_ticks,
        wait_ticks: a.wait_ticks,
        frame_wait_ns: a.frame_wait_us.min(1_000_000) * 1000,
        stall: (a.stall_ticks > 0).then_some(Stall {
            from: a.stall_from,
            count: a.stall_ticks,
            extra_ns: a.stall_us.saturating_mul(1000),
        }),
        end_after: match a.end_after {
            Some(t) if !(t.is_finite() && t >= 0.0) => {
                return Err(format!("--end-after {t}: allowed a plan time >= 0 s"));
            }
            Some(_) if !cfg.live => {
                return Err("--end-after applies to --live-commands only".into());
            }
            t => t,
        },
        ..LoopOptions::default()
    };
    eprintln!(
        "ezr-rt: serving {:?} at {} Hz on {}/*",
        cfg.scenario, a.common.rate, a.common.prefix
    );
    let model = servo.model().clone();
    let mut lp = ServoLoop::new(servo, ports);
    if let Some(path) = &a.log {
        lp.log_to(LogSink::create_for(path, &model).map_err(|e| e.to_string())?);
    }
    // Kept alive until the loop ends (dropping it stops the server).
    let _live = match &a.live {
        Some(addr) => {
            let s = ezr_rt::live::LiveServer::start(addr, &model).map_err(|e| e.to_string())?;
            eprintln!("ezr-rt: live on ws://{}", s.local_addr());
            lp.live_to(s.sink());
            Some(s)
        }
        None => None,
    };
    let report = lp.run(&opts).map_err(|e| e.to_string())?;
    for w in &report.warnings {
        eprintln!("ezr-rt: warning: {w}");
    }
    println!("{report}");
    if let (Some(summary), Some(path)) = (lp.finish_log(), &a.log) {
        let s = summary.map_err(|e| e.to_string())?;
        println!(
            "log: {} ticks written to {}, {} dropped",
            s.written,
            path.display(),
            s.dropped
        );
    }
    Ok(ExitCode::from(match report.state {
        _ if report.completed => 0,
        _ if report.interrupted => 5,
        LoopState::Waiting => 4,
        LoopState::Safe => 3,
        LoopState::Finished | LoopState::Running => 0,
    }))
}

fn run_mock(a: &MockArgs) -> Result<ExitCode, String> {
    let (model, cfg) = task(&a.common)?;
    let start = ezr_rt::task::prepare(&model, &cfg).map_err(|e| e.to_string())?;
    let services = Services::with_prefix(&a.common.prefix);
    let ports = DriverPorts::connect(&services, "ezr_mock_driver").map_err(|e| e.to_string())?;
    os::catch_termination();
    let faults = MockFaults {
        stop_after: a.stop_after,
        nan_after: a.nan_after,
        freeze_after: a.freeze_after,
        version: None,
    };
    let mut d = MockDriver::new(&model, &start, faults).map_err(|e| e.to_string())?;
    let period = (1e9 / a.common.rate).round() as u64;
    let mut deadline = Deadline::new(os::now_ns(), period);
    for _ in 0..a.periods {
        os::sleep_until(deadline.next());
        d.cycle(&ports, os::now_ns());
        deadline.after_tick(os::now_ns());
        if os::terminate_requested() {
            break;
        }
    }
    println!(
        "mock driver: {} frames published, {} commands applied",
        d.published(),
        d.commands
    );
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let args = Args::parse();
    let r = match &args.command {
        Action::Loop(a) => run_loop(a),
        Action::MockDriver(a) => run_mock(a),
        Action::Command(a) => run_send(a),
    };
    r.unwrap_or_else(|e| {
        eprintln!("ezr-rt: {e}");
        ExitCode::from(2)
    })
}
