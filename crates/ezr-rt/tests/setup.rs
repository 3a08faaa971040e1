//! The set-up is derived from the robot's model: the shipped robot's stance is what the
//! formulas give for it, the start guess follows the leg's own axes (any hip order), and a
//! plan that needs a joint beyond its limits is refused before anything moves, naming it.
use ezr_rt::robot::RobotModel;
use ezr_rt::setup::{DEFAULT_LEG_LENGTH, DEFAULT_MASS, JOINT_MARGIN, bent_knees, setup};
use ezr_rt::task::{Config, Scenario, Stance, TaskError, prepare};

const URDF: &str = include_str!("../../../robots/ezr_biped.urdf");
const ROLES: &str = include_str!("../../../robots/ezr_biped.toml");

#[test]
fn the_shipped_robots_stance_is_what_its_model_gives() {
    let m = RobotModel::default_robot().unwrap();
    let s = setup(&m).unwrap();
    // The reference of the similarity is this robot itself.
    assert!((s.leg_length - DEFAULT_LEG_LENGTH).abs() < 1e-9, "{}", s.leg_length);
    assert!((m.mass - DEFAULT_MASS).abs() < 1e-9, "{}", m.mass);
    let d = Stance::DEFAULT;
    assert!((s.z_stand - d.z_stand).abs() < 5e-4, "{} vs {}", s.z_stand, d.z_stand);
    assert!((s.foot_y - d.foot_y).abs() < 1e-9 && (s.foot_lift - d.foot_lift).abs() < 1e-9);
    // Reachable heights bracket the standing one; the start posture keeps the margins.
    assert!(s.z_bottom < s.z_stand && s.z_stand < s.z_top && s.z_top < 0.80);
    assert!(s.margins.iter().all(|j| j.margin >= JOINT_MARGIN), "{:?}", s.margins);
    // Straight legs (knees at their zero lower limit) would reach higher: z_top is the
    // margin's, not the zero posture's.
    assert!(s.margins.iter().any(|j| j.name.contains("knee") && j.angle > JOINT_MARGIN));
}

/// The shipped robot with its hips' yaw and pitch axes swapped: a pitch-roll-yaw hip.
fn pitch_roll_yaw_hips() -> RobotModel {
    let mut u = URDF.to_string();
    for side in ["l", "r"] {
        let yaw = format!("<joint name=\"{side}_hip_yaw\" type=\"revolute\">");
        let pitch = format!("<joint name=\"{side}_hip_pitch\" type=\"revolute\">");
        for (start, from, to) in [(&yaw, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1 0\"/>"),
                                  (&pitch, "<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 1\"/>")] {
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
    assert!((s.z_top - d.z_top).abs() < 0.02, "{} vs {}", s.z_top, d.z_top);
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
            assert!(e.contains("\"r_ankle_pitch\" would need") && e.contains("its limits are -0.450"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // The unmodified robot's jump passes the same check.
    let d = RobotModel::default_robot().unwrap();
    prepare(&d, &Config::for_robot(Scenario::Jump, &d).unwrap()).unwrap();
}
