//! The text of `ezr-sim check`: a robot's set-up, scaled gaits and their feasibility
//! ([`ezr_rt::task::check_robot`]), as the CLI prints it.

use ezr_rt::robot::RobotModel;
use ezr_rt::setup::JOINT_MARGIN;
use ezr_rt::task::{RobotCheck, Scenario, jump_params};
use std::fmt::Write;

/// The report of `check` for `model`.
pub fn report(model: &RobotModel, c: &RobotCheck) -> String {
    let s = &c.setup;
    let mut o = String::new();
    let i = &c.inertia;
    // Writing to a String cannot fail.
    let _ = writeln!(
        o,
        "robot {} ({:.2} kg, {} joints)",
        model.name, model.mass, model.nq
    );
    let _ = writeln!(
        o,
        "CoM standing       ({:.4}, {:.4}, {:.4}) m, world, soles at z = 0",
        c.com[0], c.com[1], c.com[2]
    );
    let _ = writeln!(
        o,
        "inertia about CoM  [[{:.3}, {:.3}, {:.3}], [{:.3}, {:.3}, {:.3}], [{:.3}, {:.3}, {:.3}]] kg m^2 (I_yy / (m L^2) = {:.3})",
        i[0][0],
        i[0][1],
        i[0][2],
        i[1][0],
        i[1][1],
        i[1][2],
        i[2][0],
        i[2][1],
        i[2][2],
        i[1][1] / (model.mass * s.leg_length * s.leg_length)
    );
    let _ = writeln!(
        o,
        "leg length         {:.4} m (hip to sole, zero posture)",
        s.leg_length
    );
    let _ = writeln!(
        o,
        "hip width          {:.4} m; soles at y = +/-{:.4} m",
        s.hip_width, s.foot_y
    );
    let _ = writeln!(
        o,
        "CoM height         reachable {:.4} to {:.4} m (every leg joint {JOINT_MARGIN} rad from its limits); standing {:.4} m",
        s.z_bottom, s.z_top, s.z_stand
    );
    let _ = writeln!(o, "swing-foot lift    {:.4} m", s.foot_lift);
    let _ = writeln!(
        o,
        "pendulum inertia   {:.3} kg m^2 (about the pitch axis through the soles, standing)",
        s.pendulum_inertia
    );
    let _ = writeln!(
        o,
        "similarity         length x{:.3}, time x{:.3}, mass x{:.3}, inertia x{:.3} (against the shipped default robot)",
        s.similarity.length, s.similarity.time, s.similarity.mass, s.similarity.inertia
    );
    let _ = writeln!(o, "start posture (double support at the standing height):");
    let _ = writeln!(
        o,
        "  {:<24} {:>8} {:>18} {:>8}",
        "joint", "rad", "limits", "margin"
    );
    for m in &s.margins {
        let _ = writeln!(
            o,
            "  {:<24} {:>8.3} {:>8.3} to {:<7.3} {:>8.3}",
            m.name, m.angle, m.limits.0, m.limits.1, m.margin
        );
    }
    for sc in &c.scenarios {
        let cfg = &sc.config;
        let gait = match sc.scenario {
            Scenario::Jump | Scenario::Hop => {
                let p = jump_params(sc.scenario, cfg.dt, &cfg.stance);
                format!(
                    "{} cycles, flight {:.3} s, support {:.3} s, crouch {:.3} m, CoM {:.3} m",
                    p.cycles, p.flight_time, p.support_time, p.crouch_depth, p.z_stand
                )
            }
            Scenario::Run => {
                let r = &cfg.run;
                format!(
                    "{} strides of {:.3} m, support {:.3} s, flight {:.3} s ({:.2} m/s), CoM {:.3} m",
                    r.strides,
                    r.stride_length,
                    r.support_time,
                    r.flight_time,
                    r.stride_length / (r.support_time + r.flight_time),
                    cfg.stance.z_stand
                )
            }
            Scenario::Commands => format!(
                "{} commands over {:.1} s",
                cfg.commands.commands().len(),
                cfg.commands_duration()
            ),
        };
        let name = format!("{:?}", sc.scenario).to_lowercase();
        let _ = writeln!(
            o,
            "{name:<5} {gait}; servo kp {:.0} N m/rad, kd {:.1} N m s/rad",
            cfg.servo.kp, cfg.servo.kd
        );
        match &sc.result {
            Ok(ranges) => {
                let worst = ranges
                    .iter()
                    .min_by(|a, b| a.margin().total_cmp(&b.margin()));
                match worst {
                    Some(w) => {
                        let _ = writeln!(
                            o,
                            "      feasible: least margin {:.3} rad ({} over {:.3} to {:.3} rad)",
                            w.margin(),
                            w.name,
                            w.min,
                            w.max
                        );
                    }
                    None => {
                        let _ = writeln!(o, "      feasible");
                    }
                }
            }
            Err(e) => {
                let _ = writeln!(o, "      NOT feasible: {e}");
            }
        }
    }
    o
}
