//! The workload that `scripts/tick-cost` counts instructions of under callgrind: one whole
//! gait, tick by tick, with every measured tick inside [`measured_planner_tick`] or
//! [`measured_servo_tick`] and a call of [`ezr_tick_cost_mark`] after each (callgrind
//! collects inside the first two only and dumps its counters after the third, so each dump
//! is one tick's instructions).
//!
//! ```text
//! cargo run --release --example tick_cost -- planner|sequencer|servo-mock|servo-sim jump|hop|run|commands|live|lateral [ROBOT.toml]
//! ```
//! - `planner`: `Planner::advance_with`, restarting each touchdown of a periodic support
//!   phase from a measured state (as the control block does), on the task's plan.
//! - `sequencer`: `Sequencer::advance` (the live gait sequencer: a planner tick, and at
//!   each phase boundary the design of the phase after the next), over the `commands`
//!   scenario's timeline, each command given before its tick.
//! - `servo-mock`: `Servo::tick` fed in lockstep by the mock driver (a kinematic echo that
//!   loads the planned stance foot).
//! - `servo-sim`: `Servo::tick` fed in lockstep by the simulated robot (rapier physics).
//!
//! Scenario `live` is the `commands` timeline sent live ([`Config::live`]): the servo tick
//! then also runs the sequencer and the torso balance's IK (servo kinds only). Scenario
//! `lateral` is a timeline drifting sideways ([`LATERAL`]), sent live for the servo kinds:
//! its strides' designs change the drift through the footholds (`Sequencer`'s lean).
//!
//! [`LATERAL`]: LATERAL
//!
//! Without callgrind it prints the number of measured ticks.

use ezr::rt::driver::{MockDriver, MockFaults};
use ezr::rt::link::DriverLink;
use ezr::rt::msg::{LoopState, SensorFrame};
use ezr::rt::robot::RobotModel;
use ezr::rt::servo::{Servo, ServoConfig};
use ezr::rt::task::{Config, Scenario, prepare};
use ezr::sim::driver::SimDriver;
use ezr_core::planner::{Planner, Touchdown};
use ezr_core::sequencer::{GaitCommand, Sequencer};
use ezr_core::spherical::Cartesian;
use std::hint::black_box;
use std::process::ExitCode;

/// Called after each measured tick: callgrind dumps its counters here.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn ezr_tick_cost_mark(tick: u64) {
    black_box(tick);
}

/// One planner tick as the control block runs it: `advance_with`, which at each
/// touchdown of a periodic support phase restarts the phase from a measured CoM state
/// (here the planned state moved by 1 mm, so that the restart does real work).
#[inline(never)]
fn measured_planner_tick<const N: usize>(p: &mut Planner<N>) -> bool {
    p.advance_with([0.0; 2], &mut |td: &Touchdown| {
        td.periodic.then(|| Cartesian {
            p: [td.com.p[0] - 1e-3, td.com.p[1], td.com.p[2]],
            v: td.com.v,
            a: [0.0; 3],
        })
    })
    .is_ok()
}

#[inline(never)]
fn measured_sequencer_tick(s: &mut Sequencer) -> bool {
    s.advance([0.0; 2]).is_ok()
}

#[inline(never)]
fn measured_servo_tick(
    s: &mut Servo,
    frame: Option<&SensorFrame>,
    now_ns: u64,
    command: Option<GaitCommand>,
) {
    // A live loop takes a gait command in its tick (`ServoLoop::tick_once`): counted too.
    if let Some(c) = command {
        let _ = s.gait_command(c);
    }
    s.tick(black_box(frame), true, now_ns);
}

/// Lockstep ticks of `servo` against `link` until the plan ends or the servo goes safe; a
/// live task ([`Config::live`]) gets its timeline's commands at their times (inside the
/// measured tick, as the loop takes them from the gait service in its tick) and ends with
/// it.
fn servo_ticks(
    servo: &mut Servo,
    link: &mut dyn DriverLink,
    dt_ns: u64,
    cfg: &Config,
) -> (u64, LoopState) {
    let mut frame = SensorFrame::default();
    let mut k = 0u64;
    let mut timeline = cfg.commands;
    let end = (cfg.commands_duration() / cfg.dt).round() as u64;
    loop {
        k += 1;
        let now = k * dt_ns;
        let mut command = None;
        if cfg.live {
            command = timeline.due((k as f64 - 0.5) * cfg.dt);
            if k > end {
                return (k - 1, servo.state());
            }
        }
        let fresh = link.receive(now, &mut frame);
        measured_servo_tick(servo, fresh.then_some(&frame), now, command);
        ezr_tick_cost_mark(k);
        link.send(servo.command(), servo.plan_telemetry(), servo.status());
        match servo.state() {
            LoopState::Running | LoopState::Waiting if k < 10_000_000 => {}
            st => return (k, st),
        }
    }
}

/// Stand, at 1 s run at 1.0 m/s drifting 0.06 m/s to the left, at 5 s to the right, at
/// 8.5 s stop (the drifting test of `crates/ezr-sim/tests/commands.rs`).
const LATERAL: [(f64, GaitCommand); 4] = [
    (0.0, GaitCommand::Stand),
    (
        1.0,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: 0.06,
        },
    ),
    (
        5.0,
        GaitCommand::Run {
            speed: 1.0,
            yaw_rate: 0.0,
            lateral_speed: -0.06,
        },
    ),
    (8.5, GaitCommand::Stand),
];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: tick_cost planner|sequencer|servo-mock|servo-sim jump|hop|run|commands|live|lateral [ROBOT.toml]";
    let (Some(mode), Some(sc)) = (args.get(1), args.get(2)) else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    let scenario = match sc.as_str() {
        "jump" => Scenario::Jump,
        "hop" => Scenario::Hop,
        "run" => Scenario::Run,
        "commands" | "live" | "lateral" => Scenario::Commands,
        _ => {
            eprintln!("{usage}");
            return ExitCode::from(2);
        }
    };
    let model = match args.get(3) {
        Some(p) => RobotModel::from_role_file(std::path::Path::new(p)),
        None => RobotModel::default_robot(),
    };
    let model = match model {
        Ok(m) => m,
        Err(e) => {
            eprintln!("tick_cost: {e}");
            return ExitCode::from(2);
        }
    };
    let mut cfg = Config {
        // The command timeline sent live: the sequencer and the torso balance in the tick.
        live: sc == "live" || sc == "lateral",
        ..Config::for_robot(scenario, &model).unwrap()
    };
    if sc == "lateral" {
        let mut t = ezr_core::sequencer::CommandTimeline::new();
        for (at, c) in LATERAL {
            if t.push(at, c).is_err() {
                eprintln!("tick_cost: the lateral timeline does not fit");
                return ExitCode::from(2);
            }
        }
        cfg.commands = t;
    }
    let dt_ns = (cfg.dt * 1e9).round() as u64;
    let result = match mode.as_str() {
        "planner" => prepare(&model, &cfg)
            .map_err(|e| e.to_string())
            .map(|start| {
                let mut p = start.planner;
                let mut k = 0u64;
                while !p.is_finished() && measured_planner_tick(&mut p) {
                    k += 1;
                    ezr_tick_cost_mark(k);
                }
                (
                    k,
                    if p.is_finished() {
                        "finished"
                    } else {
                        "failed"
                    }
                    .to_string(),
                )
            }),
        "sequencer" => prepare(&model, &cfg)
            .map_err(|e| e.to_string())
            .and_then(|start| {
                let p = ezr::rt::task::sequencer_params(&cfg);
                let mut s = Sequencer::new(*start.planner.body(), p).map_err(|e| e.to_string())?;
                let mut timeline = cfg.commands;
                let duration = cfg.commands_duration();
                let ticks = (duration / cfg.dt).round() as u64;
                let mut k = 0u64;
                while k < ticks {
                    if let Some(c) = timeline.due((k as f64 + 0.5) * cfg.dt) {
                        s.command(c).map_err(|e| e.to_string())?;
                    }
                    if !measured_sequencer_tick(&mut s) {
                        return Ok((k, "failed".to_string()));
                    }
                    k += 1;
                    ezr_tick_cost_mark(k);
                }
                Ok((k, "finished".to_string()))
            }),
        "servo-mock" | "servo-sim" => Servo::new(model.clone(), cfg, ServoConfig::default())
            .map_err(|e| e.to_string())
            .and_then(|mut servo| {
                let start = servo.start().clone();
                let (k, st) = if mode == "servo-mock" {
                    let mut d = MockDriver::new(&model, &start, MockFaults::default())
                        .map_err(|e| e.to_string())?;
                    servo_ticks(&mut servo, &mut d, dt_ns, &cfg)
                } else {
                    let mut d = SimDriver::new(&model, &cfg, &start).map_err(|e| e.to_string())?;
                    servo_ticks(&mut servo, &mut d, dt_ns, &cfg)
                };
                let why = servo
                    .control_error()
                    .map(|e| format!(" ({})", e.named(&model)))
                    .unwrap_or_default();
                Ok((k, format!("{st:?}{why}")))
            }),
        _ => Err(usage.to_string()),
    };
    match result {
        Ok((k, end)) => {
            println!("{k} ticks measured, ended {end}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("tick_cost: {e}");
            ExitCode::from(2)
        }
    }
}
