//! Tracking metrics of the shipped robots' scenarios with control settings changed:
//! `cargo run --release -p ezr-sim --example ablation -- [key=value ...]`.
//!
//! Keys: `robot` (role file, repeatable; default both shipped robots), `scenario`
//! (jump|hop|run, repeatable; default all), `planner` (ezr|paper|point-mass|whole-body), `zmp_gain`,
//! `angular_gain`, `angular_integral` (s, 0 disables), `force_rate` (0 disables the ground-force control), `reshoot` (0|1),
//! `reset` (0|1), `liftoff_placement` (0|1), `land_on_foothold` (0|1), `touchdown_on_contact` (0|1), `compliance`, `swing_feedback`, `landing_time` (s), `landing_release` (s),
//! `landing_rate_feedforward` (0 to 1), `landing_kp`, `landing_kd` (factors), `foot_rate`
//! (1/s, 0 disables the foot torque control), `foot_after` (s), `foot_tc` (s),
//! `sole_margin` (m), `torso`
//! (upright|balanced). `dump=FILE` writes every tick's record as CSV (t, phase, support
//! foot, CoM planned and measured, ZMP planned and measured, angular momentum, base
//! roll-pitch-yaw, vertical forces, measured soles' centres and headings, the ZMP the planner
//! was driven with, the planned foothold, joint angles measured then referenced). `breakdown=1` adds where the ZMP and the CoM errors come from.
//! `open_loop=1` turns
//! every stabilizer, restart and re-shoot off (the servos track the plan's IK alone).
use ezr_rt::robot::RobotModel;
use ezr_sim::scenario::{Config, PlannerKind, Scenario, Torso, simulate};

fn main() {
    let args: Vec<(String, String)> = std::env::args()
        .skip(1)
        .filter_map(|a| {
            a.split_once('=')
                .map(|(k, v)| (k.to_string(), v.to_string()))
        })
        .collect();
    let get = |k: &str| {
        args.iter()
            .filter(|(a, _)| a == k)
            .map(|(_, v)| v.clone())
            .collect::<Vec<_>>()
    };
    let num = |k: &str| get(k).first().map(|v| v.parse::<f64>().expect(k));
    let mut robots = get("robot");
    if robots.is_empty() {
        robots = vec![
            "robots/ezr_biped.toml".into(),
            "robots/ezr_small.toml".into(),
        ];
    }
    let mut scenarios: Vec<Scenario> = get("scenario")
        .iter()
        .map(|s| match s.as_str() {
            "jump" => Scenario::Jump,
            "hop" => Scenario::Hop,
            "run" => Scenario::Run,
            other => panic!("scenario {other}"),
        })
        .collect();
    if scenarios.is_empty() {
        scenarios = vec![Scenario::Jump, Scenario::Hop, Scenario::Run];
    }
    println!(
        "| robot | scenario | fell | flights | ZMP rms/max mm | tip % | CoM rms/max mm | TD cm | TD ms | m/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for file in &robots {
        let model = RobotModel::from_role_file(file).expect("robot");
        for &sc in &scenarios {
            let mut cfg = Config::for_robot(sc, &model).expect("set-up");
            match get("planner").first().map(String::as_str) {
                Some("paper") => cfg.planner = PlannerKind::EzrPaper,
                Some("whole-body") | Some("whole_body") => cfg.planner = PlannerKind::WholeBody,
                Some(p) if p.starts_with("point") => cfg.planner = PlannerKind::PointMass,
                _ => {}
            }
            let c = &mut cfg.control;
            match get("torso").first().map(String::as_str) {
                Some("upright") => cfg.torso = Torso::Upright,
                Some("balanced") => cfg.torso = Torso::Balanced,
                Some(other) => panic!("torso {other}"),
                None => {}
            }
            if num("open_loop") == Some(1.0) {
                *c = ezr_rt::control::ControlGains::open_loop();
            }
            if let Some(v) = num("zmp_gain") {
                c.zmp.gain = v;
            }
            if let Some(v) = num("angular_integral") {
                c.angular.integral_time = v;
                c.rest_angular.integral_time = v;
            }
            if let Some(v) = num("angular_gain") {
                c.angular.gain = v;
                c.rest_angular.gain = v;
            }
            if let Some(v) = num("force_rate") {
                c.force.rate = v;
            }
            if let Some(v) = num("reshoot") {
                c.touchdown_reshoot = v != 0.0;
            }
            if let Some(v) = num("touchdown_on_contact") {
                c.touchdown_on_contact = v != 0.0;
            }
            if let Some(v) = num("liftoff_placement") {
                c.liftoff_placement = v != 0.0;
            }
            if let Some(v) = num("land_on_foothold") {
                c.land_on_foothold = v != 0.0;
            }
            if let Some(v) = num("reset") {
                c.touchdown_reset = v != 0.0;
            }
            if let Some(v) = num("compliance") {
                c.torso_compliance = v;
            }
            if let Some(v) = num("swing_feedback") {
                c.swing_feedback = v;
            }
            if let Some(v) = num("support_time") {
                cfg.run.support_time = v;
            }
            if let Some(v) = num("landing_time") {
                cfg.landing_time = v;
            }
            if let Some(v) = num("landing_release") {
                cfg.landing_release = v;
            }
            if let Some(v) = num("sole_margin") {
                cfg.sole_margin = v;
            }
            if let Some(v) = num("foot_after") {
                cfg.control.foot.after_touchdown = v;
            }
            if let Some(v) = num("foot_tc") {
                cfg.control.foot.time_constant = v;
            }
            if let Some(v) = num("foot_rate") {
                cfg.control.foot.rate = v;
            }
            if let Some(v) = num("landing_rate_feedforward") {
                cfg.landing_servo.rate_feedforward = v;
            }
            if let Some(v) = num("landing_kp") {
                cfg.landing_servo.kp *= v;
            }
            if let Some(v) = num("landing_kd") {
                cfg.landing_servo.kd *= v;
            }
            let name = std::path::Path::new(file)
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .to_string();
            match simulate(&model, &cfg) {
                Ok((m, records)) => {
                    if let Some(path) = get("dump").first() {
                        dump(path, &records);
                    }
                    if num("breakdown") == Some(1.0) {
                        breakdown(&records, model.mass * 9.80665);
                        com_breakdown(&records);
                        support_profile(&records);
                    }
                    let t = &m.tracking;
                    let f = |v: Option<f64>, k: f64| {
                        v.map_or("-".to_string(), |v| format!("{:.1}", v * k))
                    };
                    println!(
                        "| {name} | {sc:?} | {} | {}/{} | {} / {} | {} | {} / {} | {} | {} | {} |",
                        if m.fell { "FELL" } else { "no" },
                        m.flights,
                        m.flights_planned,
                        f(t.zmp_error_rms_m, 1e3),
                        f(t.zmp_error_max_m, 1e3),
                        f(t.tipping_fraction, 100.0),
                        f(t.com_error_rms_m, 1e3),
                        f(t.com_error_max_m, 1e3),
                        f(t.touchdown_placement_error_max_m, 1e2),
                        f(t.touchdown_time_error_max_s, 1e3),
                        m.speed_mps.map_or("-".to_string(), |v| format!("{v:.2}")),
                    );
                    if let (true, Some(why)) = (m.fell, &m.stop_reason) {
                        println!("  stopped: {why}");
                    }
                }
                Err(e) => println!("| {name} | {sc:?} | error: {e} |"),
            }
        }
    }
}

/// Where the ZMP error comes from: its mean square by time since the planned touchdown
/// and until the planned lift-off (loaded support samples, as the tracking metrics).
fn breakdown(r: &[ezr_sim::scenario::Record], weight: f64) {
    use ezr_core::plan::PhaseLabel;
    let n = r.len();
    let support = |k: usize| r[k].phase == Some(PhaseLabel::Support);
    let mut since = vec![f64::INFINITY; n];
    let mut until = vec![f64::INFINITY; n];
    let mut start: Option<f64> = None;
    for k in 0..n {
        if support(k) && (k == 0 || !support(k - 1)) {
            start = if k == 0 { None } else { Some(r[k].t) };
        }
        since[k] = start.map_or(f64::INFINITY, |s| r[k].t - s);
    }
    let mut end: Option<f64> = None;
    for k in (0..n).rev() {
        if support(k) && (k + 1 == n || !support(k + 1)) {
            end = if k + 1 == n { None } else { Some(r[k].t) };
        }
        until[k] = end.map_or(f64::INFINITY, |e| e - r[k].t);
    }
    let mut e2 = vec![None; n];
    let mut total = 0.0;
    for k in 0..n {
        let fz = r[k].measured.feet[0].force_z + r[k].measured.feet[1].force_z;
        if let (true, Some(a), Some(b)) = (fz >= 0.2 * weight, r[k].zmp_ref, r[k].measured.zmp) {
            let e = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
            e2[k] = Some(e);
            total += e;
        }
    }
    let bins = [
        (0.0, 0.02),
        (0.02, 0.05),
        (0.05, 0.1),
        (0.1, 0.2),
        (0.2, 0.4),
        (0.4, 1e9),
    ];
    let show = |label: &str, x: &[f64], lo: f64, hi: f64| {
        let (mut s, mut c) = (0.0, 0);
        for k in 0..n {
            if let Some(e) = e2[k] {
                if x[k] >= lo && x[k] < hi {
                    s += e;
                    c += 1;
                }
            }
        }
        if c > 0 {
            println!(
                "  {label} {lo:.2}-{hi:.2} s: {c:5} samples, {:4.1} % of the mean square, RMS {:.1} mm",
                100.0 * s / total,
                1e3 * (s / c as f64).sqrt()
            );
        }
    };
    for (lo, hi) in bins {
        show("since touchdown", &since, lo, hi);
    }
    for (lo, hi) in &bins[..4] {
        show("until lift-off ", &until, *lo, *hi);
    }
    let first: Vec<f64> = since
        .iter()
        .map(|s| if s.is_infinite() { 0.0 } else { 1.0 })
        .collect();
    show("before the first flight", &first, 0.0, 0.5);
}

/// Where the CoM error comes from: its mean square per axis, in support and in flight.
fn com_breakdown(r: &[ezr_sim::scenario::Record]) {
    use ezr_core::plan::PhaseLabel;
    let mut sum = [[0.0f64; 3]; 2];
    let mut count = [0usize; 2];
    for x in r {
        let k = usize::from(x.phase == Some(PhaseLabel::Flight));
        count[k] += 1;
        for (i, s) in sum[k].iter_mut().enumerate() {
            *s += (x.measured.com[i] - x.com_ref[i]).powi(2);
        }
    }
    let total: f64 = sum.iter().flatten().sum();
    for (k, label) in ["support", "flight "].iter().enumerate() {
        if count[k] == 0 {
            continue;
        }
        let share = |i: usize| 100.0 * sum[k][i] / total;
        let rms = |i: usize| 1e3 * (sum[k][i] / count[k] as f64).sqrt();
        println!(
            "  CoM {label}: {:5} ticks; x {:4.1} % (RMS {:.1} mm), y {:4.1} % ({:.1}), z {:4.1} % ({:.1})",
            count[k],
            share(0),
            rms(0),
            share(1),
            rms(1),
            share(2),
            rms(2)
        );
    }
}

/// Mean signed errors (measured − planned) by time since touchdown, 25 ms bins: the CoM's
/// x and z (mm), its x velocity (differenced over one record, mm/s) and the ZMP's x over
/// samples with more than 100 N on the feet (mm).
fn support_profile(r: &[ezr_sim::scenario::Record]) {
    use ezr_core::plan::PhaseLabel;
    let mut start = None;
    let mut bins = vec![[0.0f64; 6]; 12];
    for k in 1..r.len() {
        let sup = r[k].phase == Some(PhaseLabel::Support);
        if sup && r[k - 1].phase != Some(PhaseLabel::Support) {
            start = Some(r[k].t);
        }
        if !sup {
            continue;
        }
        let Some(t0) = start else { continue };
        let b = &mut bins[(((r[k].t - t0) / 0.025) as usize).min(11)];
        let dt = r[k].measured.t - r[k - 1].measured.t;
        b[0] += 1.0;
        b[1] += r[k].measured.com[0] - r[k].com_ref[0];
        b[2] += r[k].measured.com[2] - r[k].com_ref[2];
        if dt > 0.0 && r[k - 1].phase == Some(PhaseLabel::Support) {
            let vm = (r[k].measured.com[0] - r[k - 1].measured.com[0]) / dt;
            let vp = (r[k].com_ref[0] - r[k - 1].com_ref[0]) / dt;
            b[3] += vm - vp;
        }
        let fz = r[k].measured.feet[0].force_z + r[k].measured.feet[1].force_z;
        if let (Some(zr), Some(zm), true) = (r[k].zmp_ref, r[k].measured.zmp, fz > 100.0) {
            b[4] += zm[0] - zr[0];
            b[5] += 1.0;
        }
    }
    for (i, b) in bins.iter().enumerate() {
        if b[0] > 0.0 {
            println!(
                "  since TD {:.3} s: n {:5}, CoM x {:6.1} mm, z {:6.1} mm, vx {:6.0} mm/s, ZMP x {:6.1} mm (n {})",
                i as f64 * 0.025,
                b[0],
                1e3 * b[1] / b[0],
                1e3 * b[2] / b[0],
                1e3 * b[3] / b[0],
                if b[5] > 0.0 {
                    1e3 * b[4] / b[5]
                } else {
                    f64::NAN
                },
                b[5]
            );
        }
    }
}

/// Every tick's record as CSV, for analysis outside (see the module docs for the columns).
fn dump(path: &str, r: &[ezr_sim::scenario::Record]) {
    use std::fmt::Write as _;
    let mut out = String::new();
    for x in r {
        let m = &x.measured;
        let z = |v: Option<[f64; 2]>| v.map_or([f64::NAN; 2], |v| v);
        let mut row: Vec<f64> = vec![
            x.t,
            x.phase.map_or(-1.0, |p| {
                f64::from(u8::from(p == ezr_core::plan::PhaseLabel::Flight))
            }),
            x.support_foot.map_or(-1.0, |f| {
                f64::from(u8::from(f == ezr_core::plan::Foot::Right))
            }),
        ];
        row.extend(x.com_ref);
        row.extend(m.com);
        row.extend(z(x.zmp_ref));
        row.extend(z(m.zmp));
        row.extend(m.angular_momentum);
        row.extend(m.base_rpy);
        row.extend([m.feet[0].force_z, m.feet[1].force_z]);
        row.extend(x.soles[0]);
        row.extend(x.soles[1]);
        row.extend(x.sole_yaw);
        row.extend(z(x.zmp_cmd));
        row.extend(x.stance_sole.map_or([f64::NAN; 3], |v| v));
        row.extend(&m.q);
        row.extend(&x.q_ref);
        let line: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        let _ = writeln!(out, "{}", line.join(","));
    }
    if let Err(e) = std::fs::write(path, out) {
        eprintln!("dump {path}: {e}");
    }
}
