//! End to end: the simulated robot as a driver process (`ezr-sim jump --driver`) and the
//! servo loop as another (`ezr-rt loop jump`) complete the one-legged jump over iceoryx2,
//! with the in-process simulation's checks: every flight detected, the ZMP inside the
//! sole, no fall, flight times within 20 ms of the plan.
// The iceoryx2 transport and the binaries: only with the `ipc` feature.
#![cfg(feature = "ipc")]

use std::path::PathBuf;
use std::process::{Command, Stdio};

/// `ezr-rt`, built beside `ezr-sim` by `cargo test --workspace`.
fn ezr_rt() -> PathBuf {
    let sim = PathBuf::from(env!("CARGO_BIN_EXE_ezr-sim"));
    let p = sim.with_file_name(format!("ezr-rt{}", std::env::consts::EXE_SUFFIX));
    assert!(
        p.exists(),
        "{} is missing: build the workspace's binaries (cargo test --workspace)",
        p.display()
    );
    p
}

/// The simulated robot as a driver (`ezr-sim {driver_args} --driver`) and the loop
/// (`ezr-rt loop {loop_args}`) on a fresh service prefix, each to its end: the driver's and
/// the loop's output, both checked to have succeeded with the plan completed.
fn run_pair(name: &str, driver_args: &[&str], loop_args: &[&str]) -> (String, String) {
    let (text, loop_text, _) = run_with(name, driver_args, loop_args, None);
    (text, loop_text)
}

/// [`run_pair`] with, when given, a third process `ezr-rt {sender_args}` on the same
/// prefix started after the two (checked to have succeeded; its output third).
fn run_with(
    name: &str,
    driver_args: &[&str],
    loop_args: &[&str],
    sender_args: Option<&[&str]>,
) -> (String, String, String) {
    let prefix = format!("ezr_test_{name}_{}", std::process::id());
    let driver = Command::new(env!("CARGO_BIN_EXE_ezr-sim"))
        .args(driver_args)
        .args(["--driver", "--quiet", "--prefix", &prefix])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // This shared CI machine is no real-time system: it stalls a process for up to ~0.1 s
    // now and then. The comparison below is to the bit, so the loop must see every frame:
    // a tick that finds none waits for the simulation's, up to 1 s (scripts/servo-sim waits
    // 0.2 s), and the stale limit (200 periods, default 3) and the miss limit (1000 ticks,
    // default 10) let the late ticks pass.
    let lp = Command::new(ezr_rt())
        .arg("loop")
        .args(loop_args)
        .args(["--no-realtime", "--stale-periods", "200"])
        .args(["--miss-limit", "1000", "--frame-wait-us", "1000000"])
        .args(["--linger-ticks", "100", "--prefix", &prefix])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let sent = sender_args.map(|a| {
        let out = Command::new(ezr_rt())
            .args(a)
            .args(["--prefix", &prefix])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(out.status.success(), "sender: {text}");
        text
    });
    let lp = lp.wait_with_output().unwrap();
    let out = driver.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let loop_text = String::from_utf8_lossy(&lp.stdout).to_string();
    assert!(lp.status.success(), "loop: {loop_text}\ndriver: {text}");
    assert!(loop_text.contains("plan completed"), "{loop_text}");
    assert!(
        out.status.success(),
        "driver: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (text, loop_text, sent.unwrap_or_default())
}

#[test]
fn the_jump_runs_over_iceoryx2_between_two_processes() {
    let (text, loop_text) = run_pair("e2e", &["jump"], &["jump"]);
    // The driver stops with the plan: a normal end, never reported as a dead driver.
    assert!(!loop_text.contains("DriverDead"), "{loop_text}");
    // The timing report: compute time and wake-up latency quantiles, misses.
    for key in [
        "compute: p50",
        "wake-up latency: p50",
        "p99.9",
        "max",
        "deadline misses",
    ] {
        assert!(loop_text.contains(key), "{key}: {loop_text}");
    }
    let row = text
        .lines()
        .find(|l| l.starts_with("| EZR"))
        .unwrap_or_else(|| panic!("no metrics row: {text}"));
    let cols: Vec<&str> = row.split('|').map(str::trim).collect();
    // | planner | fell | flights | ft err ms | ZMP in | roll | pitch | back | lat |
    assert_eq!(cols[2], "no", "{row}");
    assert_eq!(cols[3], "5/5", "{row}");
    let ft_err: f64 = cols[4].parse().unwrap();
    assert!(ft_err <= 20.0, "{row}");
    let zmp_in: f64 = cols[5].trim_end_matches('%').trim().parse().unwrap();
    assert!(zmp_in >= 95.0, "{row}");
    let back: f64 = cols[8].parse().unwrap();
    assert!(
        back < 3.7,
        "backward drift per jump {back} cm, the paper's EZR figure is 3.7: {row}"
    );
    // The same jump in process: the same servo tick drives the same physics through the
    // in-process link, so every command and every metric is the same, to the bit.
    let model = ezr_rt::robot::RobotModel::default_robot().unwrap();
    let cfg =
        ezr_sim::scenario::Config::for_robot(ezr_sim::scenario::Scenario::Jump, &model).unwrap();
    let (m, recs) = ezr_sim::scenario::simulate(&model, &cfg).unwrap();
    assert_eq!(m.commands.count as usize, recs.len());
    let line = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key:?} line: {text}"))
            .to_string()
    };
    assert_eq!(line("driver applied "), m.commands.to_string());
    assert_eq!(line("driver metrics "), format!("{m:?}"));
}

/// The example command timeline over iceoryx2 between two processes (`ezr-sim commands
/// FILE --driver`, `ezr-rt loop commands --commands FILE`), from standing to standing: no
/// fall, every planned flight flown, ended standing. (Scripted: the loop runs the
/// timeline's whole plan; sent live, see the next test.)
#[test]
fn the_example_command_timeline_runs_over_iceoryx2_from_standing_to_standing() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/commands.toml");
    let file = file.to_str().unwrap();
    let (text, _) = run_pair(
        "cmd",
        &["commands", file],
        &["commands", "--commands", file],
    );
    let row = text
        .lines()
        .find(|l| l.starts_with("| EZR") && l.contains('/'))
        .unwrap_or_else(|| panic!("no metrics row: {text}"));
    let cols: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cols[2], "no", "{row}");
    let (flown, planned) = cols[3].split_once('/').unwrap();
    assert_eq!(flown.trim(), planned.trim(), "{row}");
    // The commands table: every row ended standing.
    let ended: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("| EZR") && (l.contains("run ") || l.contains("stand")))
        .collect();
    assert_eq!(ended.len(), 4, "{text}");
    assert!(
        ended.iter().all(|l| l.trim_end().ends_with("yes |")),
        "{text}"
    );
}

/// The example timeline sent live by a third process: the simulated robot as a driver
/// (`ezr-sim commands FILE --driver --live-commands`, FILE only for its metrics), the loop
/// with no plan made ahead (`ezr-rt loop commands --live-commands --end-after T`) and
/// `ezr-rt command timeline FILE` publishing each command on the gait service when the
/// loop's plan time reaches it. The in-process checks: no fall, ended standing, each run
/// command's speed within 10 % of the command as the robot's bounds clamp it, the turn's
/// measured heading change within 10 % of the commanded, both jumps flown; and the loop
/// took the timeline's five commands.
#[test]
fn the_example_command_timeline_sent_live_over_iceoryx2_runs_from_standing_to_standing() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/commands.toml");
    let file = file.to_str().unwrap();
    let (text, loop_text, sent_text) = run_with(
        "live",
        &["commands", file, "--live-commands"],
        &["commands", "--live-commands", "--end-after", "20"],
        Some(&["command", "timeline", file]),
    );
    assert_eq!(sent_text.matches("ezr-rt: sent").count(), 5, "{sent_text}");
    assert!(
        loop_text.contains("gait commands taken 5, refused 0"),
        "{loop_text}"
    );
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with("| EZR"))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    // The metrics row: | planner | fell | flights | ...
    assert_eq!(rows[0][2], "no", "{text}");
    // The commands table: | planner | t s | command | measured | turn rad | transition s |
    // ZMP rms | tip | CoM rms | ended standing |
    let commands: Vec<&Vec<&str>> = rows.iter().filter(|r| r.len() == 12).collect();
    assert_eq!(commands.len(), 5, "{text}");
    assert!(commands.iter().all(|r| r[10] == "yes"), "{text}");
    // Clamped to the robot's bounds: its run shape's 1.07 m/s (0.30 m strides of 0.28 s;
    // the timeline asks 1.5).
    for (r, want) in [(&commands[1], 1.0), (&commands[2], 0.30 / 0.28)] {
        let v: f64 = r[4].trim_end_matches(" m/s").parse().unwrap();
        assert!((v - want).abs() <= 0.1 * want, "{r:?}");
    }
    let (turned, want) = commands[2][5].split_once('/').unwrap();
    let (turned, want): (f64, f64) = (turned.parse().unwrap(), want.parse().unwrap());
    assert!(want > 0.5 && (turned - want).abs() <= 0.1 * want, "{text}");
    assert!(commands[4][4].starts_with("2×"), "{text}");
}
