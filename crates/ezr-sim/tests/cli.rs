//! The `ezr-sim` binary as a user runs it.
// The iceoryx2 transport and the binaries: only with the `ipc` feature.
#![cfg(feature = "ipc")]
use std::process::Command;

fn ezr_sim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ezr-sim"))
        .args(args)
        .output()
        .unwrap()
}

/// The metric cells of a planner's row of the printed table.
fn cells(out: &str, planner: &str) -> Vec<String> {
    let row = out
        .lines()
        .find(|l| l.starts_with(&format!("| {planner}")))
        .unwrap_or_else(|| panic!("no {planner} row in {out}"));
    row.split('|')
        .skip(2)
        .map(|c| c.trim().to_string())
        .collect()
}

/// Every printed row of a planner (the checks' and the tracking table's), its cells.
fn rows(out: &str, planner: &str) -> Vec<Vec<String>> {
    out.lines()
        .filter(|l| l.starts_with(&format!("| {planner}")))
        .map(|r| r.split('|').skip(2).map(|c| c.trim().to_string()).collect())
        .collect()
}

/// With the ZMP stabilizer off the jump stays on the pole, and the two planners print the
/// same metrics; with the default gain they do not (the tracking table parts in its last
/// digit), and neither falls (exit status 0).
#[test]
fn zmp_gain_zero_makes_ezr_and_the_point_mass_coincide() {
    let off = ezr_sim(&["jump", "--quiet", "--zmp-gain", "0"]);
    assert!(off.status.success(), "{off:?}");
    let text = String::from_utf8_lossy(&off.stdout);
    assert_eq!(cells(&text, "EZR"), cells(&text, "point mass"));
    assert_eq!(rows(&text, "EZR").len(), 2, "{text}");
    assert_eq!(rows(&text, "EZR"), rows(&text, "point mass"));
    let on = ezr_sim(&["jump", "--quiet"]);
    assert!(on.status.success(), "{on:?}");
    let text = String::from_utf8_lossy(&on.stdout);
    assert_ne!(rows(&text, "EZR"), rows(&text, "point mass"));
}

/// A gain out of range is refused before anything runs, naming the option and the range.
#[test]
fn zmp_gain_out_of_range_is_refused() {
    let out = ezr_sim(&["jump", "--quiet", "--zmp-gain", "1.5"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--zmp-gain") && err.contains("from 0 to 1"),
        "{err}"
    );
}

/// The README's main-job block is exactly what `ezr-sim jump` prints (both planners' rows,
/// every column).
#[test]
fn readme_main_job_block_is_what_the_binary_prints() {
    readme_block_is_printed("jump", &["jump", "--quiet"]);
}

/// The README's commanded-gaits block is exactly what `ezr-sim commands` prints with the
/// shipped example timeline.
#[test]
fn readme_commands_block_is_what_the_binary_prints() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/commands.toml");
    let file = file.to_str().unwrap();
    readme_block_is_printed(
        "commands",
        &["commands", file, "--planner", "ezr", "--quiet"],
    );
}

/// The README's block after `<!-- metrics:{marker} -->` is what `ezr-sim args` prints.
fn readme_block_is_printed(marker: &str, args: &[&str]) {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"),
    )
    .unwrap();
    let block = readme
        .split(&format!("<!-- metrics:{marker} -->"))
        .nth(1)
        .and_then(|b| b.split("```text").nth(1))
        .and_then(|b| b.split("```").next())
        .unwrap();
    let out = ezr_sim(args);
    assert!(out.status.success(), "{out:?}");
    let printed = String::from_utf8_lossy(&out.stdout);
    let want: Vec<&str> = block
        .lines()
        .map(str::trim_end)
        .filter(|l| !l.is_empty())
        .collect();
    let got: Vec<&str> = printed.lines().map(str::trim_end).collect();
    assert_eq!(got, want);
}

/// Another run from the command line: 3 strides of 0.20 m with 0.25 s of support fly all
/// three planned flights; the options are refused for the jump, and a bad value is
/// refused naming the field and its range (exit status 2).
#[test]
fn run_shape_options_plan_another_run() {
    let out = ezr_sim(&[
        "run",
        "--quiet",
        "--planner",
        "ezr",
        "--strides",
        "3",
        "--stride-length",
        "0.2",
        "--support-time",
        "0.25",
    ]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    let c = cells(&text, "EZR");
    assert_eq!((c[0].as_str(), c[1].as_str()), ("no", "3/3"), "{text}");
    let jump = ezr_sim(&["jump", "--quiet", "--strides", "3"]);
    assert_eq!(jump.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&jump.stderr).contains("--strides applies to the run only"));
    let bad = ezr_sim(&["run", "--quiet", "--flight-time=-0.1"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("flight_time") && err.contains("> 0 s"),
        "{err}"
    );
}

/// The run's caps are the Python module's, checked before the robot is loaded or anything
/// simulated: strides 1 to 32, each time and the whole run at most 600 s. Before them,
/// `--flight-time 1e4` planned (and would have simulated) hours of running.
#[test]
fn run_limits_are_refused_up_front_naming_the_option() {
    for (args, needle) in [
        (&["--strides", "33"][..], "strides = 33: allowed 1 to 32"),
        (&["--strides", "0"][..], "strides = 0: allowed 1 to 32"),
        (
            &["--flight-time", "1e4"][..],
            "flight_time = 10000: allowed > 0 s and <= 600 s",
        ),
        (&["--support-time", "700"][..], "support_time = 700"),
        (
            &["--strides", "32", "--support-time", "20"][..],
            "strides × (support_time + flight_time)): at most 600 s",
        ),
        // A robot file that does not exist is not even read.
        (
            &["--flight-time", "1e4", "--robot", "/nonexistent.toml"][..],
            "flight_time",
        ),
    ] {
        let out = ezr_sim(&[&["run", "--quiet"][..], args].concat());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// `point-mass` and `point_mass` (the Python spelling) both name the baseline.
#[test]
fn both_spellings_of_the_point_mass_planner() {
    for name in ["point-mass", "point_mass"] {
        // Refused for the stride count, so the planner's name was accepted.
        let out = ezr_sim(&["run", "--quiet", "--planner", name, "--strides", "0"]);
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("strides = 0"), "{name}: {err}");
    }
    let out = ezr_sim(&["run", "--quiet", "--planner", "point mass"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--planner"));
}
