//! The set-up is derived from the robot's model: the shipped robot's stance is what the
//! formulas give for it, the start guess follows the leg's own axes (any hip order), and a
//! plan that needs a joint beyond its limits is refused before anything moves, naming it.
use ezr_rt::robot::RobotModel;
use ezr_rt::setup::{
    DEFAULT_LEG_LENGTH, DEFAULT_MASS, DEFAULT_PENDULUM_INERTIA, JOINT_MARGIN, bent_knees, setup,
};
use ezr_rt::task::{Config, Scenario, Stance, TaskError, prepare};

const URDF: &str = include_str!("../../../robots/ezr_biped.urdf");
const ROLES: &str = include_str!("../../../robots/ezr_biped.toml");

#[test]
fn the_shipped_robots_stance_is_what_its_model_gives() {
    let m = RobotModel::default_robot().unwrap();
    let s = setup(&m).unwrap();
    // The reference of the similarity is this robot itself.
    assert!(
        (s.leg_length - DEFAULT_LEG_LENGTH).abs() < 1e-9,
        "{}",
        s.leg_length
    );
    assert!((m.mass - DEFAULT_MASS).abs() < 1e-9, "{}", m.mass);
    let d = Stance::DEFAULT;
    assert!(
        (s.z_stand - d.z_stand).abs() < 5e-4,
        "{} vs {}",
        s.z_stand,
        d.z_stand
    );
    assert!((s.foot_y - d.foot_y).abs() < 1e-9 && (s.foot_lift - d.foot_lift).abs() < 1e-9);
    // Reachable heights bracket the standing one; the start posture keeps the margins.
    assert!(s.z_bottom < s.z_stand && s.z_stand < s.z_top && s.z_top < 0.80);
    assert!(
        s.margins.iter().all(|j| j.margin >= JOINT_MARGIN),
        "{:?}",
        s.margins
    );
    // Straight legs (knees at their zero lower limit) would reach higher: z_top is the
    // margin's, not the zero posture's.
    assert!(
        s.margins
            .iter()
            .any(|j| j.name.contains("knee") && j.angle > JOINT_MARGIN)
    );
}

/// The shipped robot with its hips' yaw and pitch axes swapped: a pitch-roll-yaw hip.
fn pitch_roll_yaw_hips() -> RobotModel {
    let mut u = URDF.to_string();
    for side in ["l", "r"] {
        let yaw = format!("<joint name=\"{side}_hip_yaw\" type=\"revolute\">");
        let pitch = format!("<joint name=\"{side}_hip_pitch\" type=\"revolute\">");
        for (start, from, to) in [
            (&yaw, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1 0\"/>"),
            (&pitch, "<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 1\"/>"),
        ] {
            let i = u.find(start.as_str()).unwrap();
            let j = i + u[i..].find(from).unwrap();
            u.replace_range(j..j + from.len(), to);
        }
    }
    RobotModel::from_strings(&u, ROLES).unwrap()
}

#[test]
fn the_bent_knee_guess_follows_the_legs_axes_whatever_the_hip_order() {
    let m = pitch_roll_yaw_hips();
    let q = bent_knees(&m, 0.6);
    for leg in &m.legs {
        // The first joint is now the hip pitch: it takes the bend; the third (now yaw)
        // stays at zero. The fixed-order guess would yaw the hip instead.
        assert!((q[leg.q[0]] + 0.3).abs() < 1e-12, "{q:?}");
        assert_eq!(q[leg.q[2]], 0.0);
        assert!((q[leg.q[3]] - 0.6).abs() < 1e-12 && (q[leg.q[4]] + 0.3).abs() < 1e-12);
        assert_ne!(m.flexed_knees(0.6)[leg.q[2]], 0.0);
    }
    // And the robot sets up and prepares its jump within its limits.
    let s = setup(&m).unwrap();
    let d = setup(&RobotModel::default_robot().unwrap()).unwrap();
    assert!(
        (s.z_top - d.z_top).abs() < 0.02,
        "{} vs {}",
        s.z_top,
        d.z_top
    );
    let cfg = Config::for_robot(Scenario::Jump, &m).unwrap();
    let start = prepare(&m, &cfg).unwrap();
    assert!(start.joint_ranges.iter().all(|r| r.margin() >= 0.0));
}

#[test]
fn a_plan_beyond_a_joints_limits_is_refused_before_it_starts_naming_the_joint() {
    // The right ankle's dorsiflexion limited to 0.45 rad: it stands, but the jump's crouch
    // on that foot needs more.
    let from = "<joint name=\"r_ankle_pitch\" type=\"revolute\">";
    let mut u = URDF.to_string();
    let i = u.find(from).unwrap();
    let j = i + u[i..].find("lower=\"-1.2\"").unwrap();
    u.replace_range(j..j + "lower=\"-1.2\"".len(), "lower=\"-0.45\"");
    let m = RobotModel::from_strings(&u, ROLES).unwrap();
    let cfg = Config::for_robot(Scenario::Jump, &m).unwrap();
    match prepare(&m, &cfg) {
        Err(TaskError::Infeasible(r)) => {
            assert_eq!(r.name, "r_ankle_pitch");
            assert!(r.min < -0.45 && r.limits == (-0.45, 1.2), "{r:?}");
            let e = TaskError::Infeasible(r).to_string();
            assert!(
                e.contains("\"r_ankle_pitch\" would need") && e.contains("its limits are -0.450"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
    // The unmodified robot's jump passes the same check.
    let d = RobotModel::default_robot().unwrap();
    prepare(&d, &Config::for_robot(Scenario::Jump, &d).unwrap()).unwrap();
}

/// The robot's inertia about the world y axis through the origin (the midpoint of the
/// sole centres) in its standing posture, summed link by link with the parallel-axis
/// theorem: a second computation, not the set-up's centroidal inertia plus `m c²`.
fn inertia_about_the_soles(m: &RobotModel) -> f64 {
    use ezr_rt::kinematics::{KinematicsData, forward};
    use nalgebra::{Isometry3, Point3};
    let s = setup(m).unwrap();
    let mut data = KinematicsData::new(m);
    forward(
        m,
        &mut data,
        &Isometry3::translation(s.base.x, s.base.y, s.base.z),
        &s.posture,
    );
    m.links
        .iter()
        .zip(&data.link_poses)
        .map(|(l, p)| {
            let r = p.rotation.to_rotation_matrix();
            let c = p * Point3::from(l.com);
            (r.matrix() * l.inertia * r.matrix().transpose())[(1, 1)]
                + l.mass * (c.x * c.x + c.z * c.z)
        })
        .sum()
}

/// `text` with every number of every `{key}="..."` list multiplied by `k` (`key` e.g.
/// `<origin xyz` or ` iyy`).
fn scale_attrs(text: &str, keys: &[&str], k: f64) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some((i, key)) = keys
        .iter()
        .filter_map(|key| rest.find(&format!("{key}=\"")).map(|i| (i, *key)))
        .min_by_key(|p| p.0)
    {
        let start = i + key.len() + 2;
        let end = start + rest[start..].find('"').unwrap();
        out.push_str(&rest[..start]);
        let scaled: Vec<String> = rest[start..end]
            .split_whitespace()
            .map(|v| format!("{}", v.parse::<f64>().unwrap() * k))
            .collect();
        out.push_str(&scaled.join(" "));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// The shipped robot scaled geometrically: lengths by `l`, masses by `mu`, inertias by
/// `mu l²` (joint limits are angles and stay).
fn scaled_copy(l: f64, mu: f64) -> RobotModel {
    let u = scale_attrs(URDF, &["<origin xyz"], l);
    let u = scale_attrs(&u, &["<mass value"], mu);
    let u = scale_attrs(
        &u,
        &[" ixx", " ixy", " ixz", " iyy", " iyz", " izz"],
        mu * l * l,
    );
    let roles = ROLES
        .replace(
            "sole_offset = [0.0, 0.0, -0.08]",
            &format!("sole_offset = [0.0, 0.0, {}]", -0.08 * l),
        )
        .replace(
            "sole_size = [0.22, 0.12]",
            &format!("sole_size = [{}, {}]", 0.22 * l, 0.12 * l),
        );
    assert_ne!(roles, ROLES);
    RobotModel::from_strings(&u, &roles).unwrap()
}

#[test]
fn the_pendulum_inertia_is_the_bodys_about_the_soles_and_the_default_is_the_shipped_robots() {
    let m = RobotModel::default_robot().unwrap();
    let s = setup(&m).unwrap();
    let j = inertia_about_the_soles(&m);
    assert!(
        (s.pendulum_inertia - j).abs() < 1e-9 * j,
        "{} vs {j}",
        s.pendulum_inertia
    );
    assert!((j - DEFAULT_PENDULUM_INERTIA).abs() < 1e-7 * j, "{j}");
    assert!((s.similarity.inertia - 1.0).abs() < 1e-7);
}

#[test]
fn servo_gains_follow_the_robots_inertia_not_only_its_mass_and_leg_length() {
    // The torso's own inertia tensor four times the shipped one: same mass, same CoM,
    // same legs, so the same stance; a larger body to swing.
    let from = "<inertia ixx=\"0.95000\" ixy=\"-0.03000\" ixz=\"0.06000\" iyy=\"0.82000\" iyz=\"-0.02000\" izz=\"0.36000\"/>";
    assert!(URDF.contains(from));
    let heavy = URDF.replace(
        from,
        "<inertia ixx=\"3.8\" ixy=\"-0.12\" ixz=\"0.24\" iyy=\"3.28\" iyz=\"-0.08\" izz=\"1.44\"/>",
    );
    let m = RobotModel::from_strings(&heavy, ROLES).unwrap();
    let d = RobotModel::default_robot().unwrap();
    let (sm, sd) = (setup(&m).unwrap(), setup(&d).unwrap());
    assert_eq!(
        (sm.leg_length, sm.z_stand, m.mass),
        (sd.leg_length, sd.z_stand, d.mass)
    );
    let ratio = inertia_about_the_soles(&m) / inertia_about_the_soles(&d);
    assert!(ratio > 1.05, "{ratio}");
    for scenario in [Scenario::Jump, Scenario::Hop, Scenario::Run] {
        let (cm, cd) = (
            Config::for_robot(scenario, &m).unwrap(),
            Config::for_robot(scenario, &d).unwrap(),
        );
        for (gm, gd) in [(cm.servo, cd.servo), (cm.landing_servo, cd.landing_servo)] {
            // Same closed-loop frequency √(kp / J) and damping ratio kd / (2 √(kp J)).
            assert!(
                (gm.kp / gd.kp - ratio).abs() < 1e-9,
                "{} {}",
                gm.kp / gd.kp,
                ratio
            );
            assert!((gm.kd / gd.kd - ratio).abs() < 1e-9);
            // The torque limit is a static load: mass × length, unchanged.
            assert_eq!(gm.max_torque, gd.max_torque);
        }
    }
}

#[test]
fn a_geometrically_scaled_robot_gets_the_froude_scaled_gains() {
    let (l, mu) = (0.7, 0.4);
    let m = scaled_copy(l, mu);
    let d = RobotModel::default_robot().unwrap();
    let s = setup(&m).unwrap();
    assert!(
        (s.leg_length - l * DEFAULT_LEG_LENGTH).abs() < 1e-9
            && (m.mass - mu * DEFAULT_MASS).abs() < 1e-9
    );
    let j = s.pendulum_inertia / setup(&d).unwrap().pendulum_inertia;
    assert!(
        (j - mu * l * l).abs() < 1e-6 * mu * l * l,
        "{j} {:?}",
        s.similarity
    );
    let (cm, cd) = (
        Config::for_robot(Scenario::Jump, &m).unwrap(),
        Config::for_robot(Scenario::Jump, &d).unwrap(),
    );
    // kp ∝ m g L / rad, kd ∝ kp √(L / g): the same motion in units of the robot's size.
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(
        rel(cm.servo.kp, cd.servo.kp * mu * l) < 1e-5,
        "{} {}",
        cm.servo.kp,
        cd.servo.kp * mu * l
    );
    assert!(rel(cm.servo.kd, cd.servo.kd * mu * l * l.sqrt()) < 1e-5);
    assert!(rel(cm.servo.max_torque, cd.servo.max_torque * mu * l) < 1e-9);
}
