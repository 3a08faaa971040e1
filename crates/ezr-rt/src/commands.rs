//! Command timelines from files and front ends: the gait names and parameters an operator
//! writes (`stand`, `run` with `speed`, `yaw_rate` and `lateral_speed`, `jump` and `hop` with `flight_time` and `count`),
//! checked and turned into
//! [`GaitCommand`]s, and the TOML timeline of `ezr-sim commands FILE`:
//!
//! ```toml
//! [[command]]
//! t = 0.0          # s from the start
//! gait = "stand"
//!
//! [[command]]
//! t = 1.0
//! gait = "run"
//! speed = 1.0      # m/s
//! yaw_rate = 0.0   # rad/s, positive to the left (default 0)
//! lateral_speed = 0.0  # m/s, positive to the left (default 0)
//!
//! [[command]]
//! t = 8.0
//! gait = "stand"   # stop: decelerate, land and stand
//!
//! [[command]]
//! t = 12.0
//! gait = "jump"    # on one leg, then stand again
//! flight_time = 0.12  # s
//! count = 2
//! ```

use ezr_core::sequencer::{CommandTimeline, GaitCommand, MAX_COMMANDS};
use serde::Deserialize;
use std::fmt;

/// Why a command could not be made from a gait name and its parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum CommandSpecError {
    /// The gait is not one the sequencer knows.
    UnknownGait {
        /// The name given.
        gait: String,
    },
    /// A parameter the gait does not take, or a value it cannot have yet.
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// Why, with the allowed values.
        reason: String,
    },
}

impl fmt::Display for CommandSpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandSpecError::UnknownGait { gait } => {
                write!(
                    f,
                    "gait = {gait:?}: allowed \"stand\", \"run\", \"jump\" or \"hop\""
                )
            }
            CommandSpecError::Parameter { name, reason } => write!(f, "{name}: {reason}"),
        }
    }
}
impl std::error::Error for CommandSpecError {}

/// The parameters a command may carry (SI units); `None` where not given.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandSpec {
    /// Forward speed of `run`, m/s (required for it).
    pub speed: Option<f64>,
    /// Turn rate of `run`, rad/s (finite; positive to the left; default 0).
    pub yaw_rate: Option<f64>,
    /// Lateral speed of `run`, m/s (finite; positive to the left; default 0).
    pub lateral_speed: Option<f64>,
    /// Flight time of each `jump` or `hop`, s (required for them).
    pub flight_time: Option<f64>,
    /// Number of jumps or hops (default 1).
    pub count: Option<u32>,
}

/// The command of `gait` (`"stand"`, `"run"`, `"jump"` or `"hop"`) with `spec`: a run
/// needs a finite speed ≥ 0 (above the sequencer's `max_speed` it runs at that,
/// [`Limit::SpeedClamped`](ezr_core::sequencer::Limit::SpeedClamped)); a jump or a hop a
/// flight time > 0 (above the shape's longest it flies that,
/// [`Limit::FlightTimeClamped`](ezr_core::sequencer::Limit::FlightTimeClamped)) and a count
/// ≥ 1 (default 1).
pub fn gait_command(gait: &str, spec: &CommandSpec) -> Result<GaitCommand, CommandSpecError> {
    let none = |name: &'static str, v: Option<f64>| match v {
        None => Ok(()),
        Some(_) => Err(CommandSpecError::Parameter {
            name,
            reason: format!("{gait:?} takes no {name}"),
        }),
    };
    let none_count = |v: Option<u32>| match v {
        None => Ok(()),
        Some(_) => Err(CommandSpecError::Parameter {
            name: "count",
            reason: format!("{gait:?} takes no count"),
        }),
    };
    match gait {
        "stand" => {
            none("speed", spec.speed)?;
            none("yaw_rate", spec.yaw_rate)?;
            none("lateral_speed", spec.lateral_speed)?;
            none("flight_time", spec.flight_time)?;
            none_count(spec.count)?;
            Ok(GaitCommand::Stand)
        }
        "run" => {
            none("flight_time", spec.flight_time)?;
            none_count(spec.count)?;
            // An optional rate (default 0) must be finite; beyond the robot's bound the
            // sequencer clamps it.
            let finite = |name: &'static str, v: Option<f64>, unit: &str, beyond: &str| {
                let x = v.unwrap_or(0.0);
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(CommandSpecError::Parameter {
                        name,
                        reason: format!("{x} {unit}: allowed finite ({beyond})"),
                    })
                }
            };
            let yaw_rate = finite(
                "yaw_rate",
                spec.yaw_rate,
                "rad/s",
                "beyond the sequencer's max_yaw_rate it turns at that",
            )?;
            let speed = spec.speed.ok_or_else(|| CommandSpecError::Parameter {
                name: "speed",
                reason: "\"run\" needs a speed, m/s".into(),
            })?;
            if !(speed.is_finite() && speed >= 0.0) {
                return Err(CommandSpecError::Parameter {
                    name: "speed",
                    reason: format!(
                        "{speed} m/s: allowed >= 0 (above the robot's largest speed it runs at that)"
                    ),
                });
            }
            let lateral_speed = finite(
                "lateral_speed",
                spec.lateral_speed,
                "m/s",
                "beyond what the robot's stance width allows it drifts at that",
            )?;
            Ok(GaitCommand::Run {
                speed,
                yaw_rate,
                lateral_speed,
            })
        }
        "jump" | "hop" => {
            none("speed", spec.speed)?;
            none("yaw_rate", spec.yaw_rate)?;
            none("lateral_speed", spec.lateral_speed)?;
            let flight_time = spec
                .flight_time
                .ok_or_else(|| CommandSpecError::Parameter {
                    name: "flight_time",
                    reason: format!("{gait:?} needs a flight_time, s"),
                })?;
            if !(flight_time.is_finite() && flight_time > 0.0) {
                return Err(CommandSpecError::Parameter {
                    name: "flight_time",
                    reason: format!(
                        "{flight_time} s: allowed > 0 (above the robot's longest flight it flies that)"
                    ),
                });
            }
            let count = spec.count.unwrap_or(1);
            if count == 0 {
                return Err(CommandSpecError::Parameter {
                    name: "count",
                    reason: "0: allowed >= 1".into(),
                });
            }
            Ok(if gait == "jump" {
                GaitCommand::Jump { flight_time, count }
            } else {
                GaitCommand::Hop { flight_time, count }
            })
        }
        other => Err(CommandSpecError::UnknownGait { gait: other.into() }),
    }
}

/// Why a timeline file could not be read.
#[derive(Clone, Debug, PartialEq)]
pub enum CommandsFileError {
    /// Not TOML of the expected shape (the message names the key or line).
    Syntax(String),
    /// Entry `index` (from 0) is not a command.
    Command {
        /// The entry's index.
        index: usize,
        /// Why.
        error: CommandSpecError,
    },
    /// Entry `index`'s time is not finite, negative or before the previous one's.
    Time {
        /// The entry's index.
        index: usize,
        /// The time given, s.
        t: f64,
    },
    /// More than [`MAX_COMMANDS`] entries.
    TooMany {
        /// How many the file has.
        count: usize,
    },
}

impl fmt::Display for CommandsFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandsFileError::Syntax(e) => write!(f, "command timeline: {e}"),
            CommandsFileError::Command { index, error } => {
                write!(f, "command timeline: command[{index}]: {error}")
            }
            CommandsFileError::Time { index, t } => write!(
                f,
                "command timeline: command[{index}]: t = {t} s: allowed finite, >= 0 and >= the previous command's"
            ),
            CommandsFileError::TooMany { count } => write!(
                f,
                "command timeline: {count} commands: allowed at most {MAX_COMMANDS}"
            ),
        }
    }
}
impl std::error::Error for CommandsFileError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    command: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    t: f64,
    gait: String,
    speed: Option<f64>,
    yaw_rate: Option<f64>,
    lateral_speed: Option<f64>,
    flight_time: Option<f64>,
    count: Option<u32>,
}

/// A timeline from TOML text (module docs): `[[command]]` tables with `t` (s), `gait` and
/// the gait's parameters.
pub fn parse_commands(text: &str) -> Result<CommandTimeline, CommandsFileError> {
    let file: File = toml::from_str(text).map_err(|e| CommandsFileError::Syntax(e.to_string()))?;
    if file.command.len() > MAX_COMMANDS {
        return Err(CommandsFileError::TooMany {
            count: file.command.len(),
        });
    }
    let mut timeline = CommandTimeline::new();
    for (index, e) in file.command.iter().enumerate() {
        let spec = CommandSpec {
            speed: e.speed,
            yaw_rate: e.yaw_rate,
            lateral_speed: e.lateral_speed,
            flight_time: e.flight_time,
            count: e.count,
        };
        let c = gait_command(&e.gait, &spec)
            .map_err(|error| CommandsFileError::Command { index, error })?;
        timeline
            .push(e.t, c)
            .map_err(|_| CommandsFileError::Time { index, t: e.t })?;
    }
    Ok(timeline)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_example_file_parses_to_the_example_timeline() {
        let text = include_str!("../../../examples/commands.toml");
        let t = parse_commands(text).unwrap();
        assert_eq!(t.commands(), &crate::task::EXAMPLE_COMMANDS[..]);
    }

    #[test]
    fn a_jump_and_a_hop_parse_with_their_flight_time_and_count() {
        let text = "[[command]]\nt = 1.0\ngait = \"jump\"\nflight_time = 0.12\ncount = 2\n\
                    [[command]]\nt = 9.0\ngait = \"hop\"\nflight_time = 0.1\n";
        let t = parse_commands(text).unwrap();
        assert_eq!(
            t.commands(),
            &[
                (
                    1.0,
                    GaitCommand::Jump {
                        flight_time: 0.12,
                        count: 2
                    }
                ),
                (
                    9.0,
                    GaitCommand::Hop {
                        flight_time: 0.1,
                        count: 1
                    }
                ),
            ][..]
        );
    }

    #[test]
    fn a_run_parses_with_its_yaw_rate_and_lateral_speed() {
        let text = "[[command]]\nt = 1.0\ngait = \"run\"\nspeed = 1.0\nyaw_rate = 0.2\nlateral_speed = -0.05\n";
        let t = parse_commands(text).unwrap();
        assert_eq!(
            t.commands(),
            &[(
                1.0,
                GaitCommand::Run {
                    speed: 1.0,
                    yaw_rate: 0.2,
                    lateral_speed: -0.05
                }
            )][..]
        );
    }

    #[test]
    fn bad_files_are_refused_naming_the_entry() {
        let cases = [
            (
                "[[command]]\nt = 0.0\ngait = \"run\"\nspeed = 1.0\nlateral_speed = inf\n",
                "lateral_speed: inf m/s",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"jump\"\nflight_time = 0.1\nlateral_speed = 0.1\n",
                "takes no lateral_speed",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"walk\"\n",
                "command[0]: gait = \"walk\"",
            ),
            ("[[command]]\nt = 0.0\ngait = \"run\"\n", "needs a speed"),
            (
                "[[command]]\nt = 0.0\ngait = \"jump\"\ncount = 2\n",
                "needs a flight_time",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"hop\"\nflight_time = 0.1\ncount = 0\n",
                "count: 0",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"hop\"\nflight_time = -0.1\n",
                "flight_time: -0.1 s",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"run\"\nspeed = 1.0\ncount = 2\n",
                "takes no count",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"run\"\nspeed = 1.0\nyaw_rate = nan\n",
                "yaw_rate: NaN rad/s",
            ),
            (
                "[[command]]\nt = 0.0\ngait = \"stand\"\nspeed = 1.0\n",
                "takes no speed",
            ),
            (
                "[[command]]\nt = 1.0\ngait = \"stand\"\n[[command]]\nt = 0.5\ngait = \"stand\"\n",
                "command[1]: t = 0.5",
            ),
            ("[[command]]\nt = 0.0\ngait = \"stand\"\npace = 2\n", "pace"),
            (
                "[[command]]\nt = 0.0\ngait = \"run\"\nspeed = -1.0\n",
                "speed: -1 m/s",
            ),
        ];
        for (text, needle) in cases {
            let e = parse_commands(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{e:?} should name {needle:?}");
        }
        let many: String = (0..65)
            .map(|i| format!("[[command]]\nt = {i}.0\ngait = \"stand\"\n"))
            .collect();
        assert_eq!(
            parse_commands(&many).unwrap_err(),
            CommandsFileError::TooMany { count: 65 }
        );
    }
}
