//! Robot model, kinematics and IK against hand-checkable closed forms.
use ezr_rt::ik::{IkError, IkTarget, solve};
use ezr_rt::kinematics::{KinematicsData, centroidal_inertia, com, forward, rigid_body, sole_pose};
use ezr_rt::robot::{LoadError, RobotModel};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

const ROLES: &str = r#"
urdf = "unused.urdf"
base_link = "base"
[left]
foot_link = "lf"
sole_offset = [0.0, 0.0, -0.05]
sole_size = [0.2, 0.1]
[right]
foot_link = "rf"
sole_offset = [0.0, 0.0, -0.05]
sole_size = [0.2, 0.1]
"#;

/// A minimal biped: a base and two legs of six revolute joints with massless links except
/// the thigh (a 2 kg point-like box) and the foot; masses and offsets chosen to be checked
/// by hand.
fn tiny(extra_link: &str, knee_type: &str) -> String {
    let leg = |p: &str, y: f64| {
        let names = ["a", "b", "c", "d", "e"];
        let axes = ["0 0 1", "1 0 0", "0 1 0", "0 1 0", "0 1 0", "1 0 0"];
        let mut s = String::new();
        let mut parent = "base".to_string();
        for (k, ax) in axes.iter().enumerate() {
            let child = if k == 5 {
                format!("{p}f")
            } else {
                format!("{p}{}", names[k])
            };
            let (xyz, kind) = match k {
                0 => (format!("0 {y} -0.1"), "revolute"),
                3 => ("0 0 -0.4".to_string(), knee_type),
                4 => ("0 0 -0.4".to_string(), "revolute"),
                _ => ("0 0 0".to_string(), "revolute"),
            };
            let mass = if k == 2 {
                2.0
            } else if k == 5 {
                1.0
            } else {
                0.0
            };
            let com = if k == 2 { "0 0 -0.2" } else { "0 0 0" };
            let ii = if mass > 0.0 { 0.01 } else { 0.0 };
            s += &format!(
                r#"<link name="{child}"><inertial><origin xyz="{com}"/><mass value="{mass}"/><inertia ixx="{ii}" ixy="0" ixz="0" iyy="{ii}" iyz="0" izz="{ii}"/></inertial></link>
<joint name="{child}_j" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}"/><axis xyz="{ax}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
"#
            );
            parent = child;
        }
        s
    };
    format!(
        r#"<robot name="tiny"><link name="base"><inertial><origin xyz="0 0 0.1"/><mass value="10"/><inertia ixx="1" ixy="0.1" ixz="0" iyy="2" iyz="0" izz="1.5"/></inertial></link>
{}{}{extra_link}</robot>"#,
        leg("l", 0.1),
        leg("r", -0.1)
    )
}

#[test]
fn com_and_composite_inertia_match_the_closed_form() {
    let m = RobotModel::from_strings(&tiny("", "revolute"), ROLES).unwrap();
    assert_eq!((m.nq, m.mass), (12, 16.0));
    let mut d = KinematicsData::new(&m);
    // Straight legs, base at the origin: masses at (0, 0, 0.1)·10, thighs (0, ±0.1, −0.3)·2,
    // feet (0, ±0.1, −0.9)·1.
    forward(&m, &mut d, &Isometry3::identity(), &[0.0; 12]);
    let c = com(&m, &d);
    let want = Vector3::new(0.0, 0.0, (10.0 * 0.1 + 4.0 * -0.3 + 2.0 * -0.9) / 16.0);
    assert!((c - want).norm() < 1e-14, "{c} vs {want}");
    // Parallel-axis theorem by hand.
    let pts = [
        (10.0, Vector3::new(0.0, 0.0, 0.1)),
        (2.0, Vector3::new(0.0, 0.1, -0.3)),
        (2.0, Vector3::new(0.0, -0.1, -0.3)),
        (1.0, Vector3::new(0.0, 0.1, -0.9)),
        (1.0, Vector3::new(0.0, -0.1, -0.9)),
    ];
    let mut i = Matrix3::new(1.0, 0.1, 0.0, 0.1, 2.0, 0.0, 0.0, 0.0, 1.5)
        + Matrix3::from_diagonal_element(0.01) * 4.0;
    for (mass, p) in pts {
        let r = p - want;
        i += mass * (Matrix3::identity() * r.dot(&r) - r * r.transpose());
    }
    assert!((centroidal_inertia(&m, &d) - i).norm() < 1e-12);
    // Rotate the left hip pitch by 90°: the left thigh's CoM swings to (0.2, 0.1, −0.1) and
    // the left foot (massless links below) to (0.8, 0.1, −0.1).
    let mut q = [0.0; 12];
    q[m.legs[0].q[2]] = -std::f64::consts::FRAC_PI_2;
    forward(&m, &mut d, &Isometry3::identity(), &q);
    let want: Vector3<f64> = (10.0 * Vector3::new(0.0, 0.0, 0.1)
        + 2.0 * Vector3::new(0.2, 0.1, -0.1)
        + 2.0 * Vector3::new(0.0, -0.1, -0.3)
        + Vector3::new(0.8, 0.1, -0.1)
        + Vector3::new(0.0, -0.1, -0.9))
        / 16.0;
    assert!(
        (com(&m, &d) - want).norm() < 1e-12,
        "{} vs {want}",
        com(&m, &d)
    );
    let sole = sole_pose(&m, &d, 0);
    assert!((sole.translation.vector - Vector3::new(0.85, 0.1, -0.1)).norm() < 1e-12);
    // The composite tensor feeds a valid planner body.
    assert!(rigid_body(&m, &d, 9.81).is_ok());
}

fn stand_target(m: &RobotModel, z: f64) -> IkTarget {
    let half = m.legs[0].sole_size[1].max(0.09);
    IkTarget {
        com: Vector3::new(0.01, 0.0, z),
        base_rotation: UnitQuaternion::identity(),
        soles: [
            Isometry3::translation(0.0, half, 0.0),
            Isometry3::translation(0.0, -half, 0.0),
        ],
    }
}

#[test]
fn ik_round_trip_on_both_shipped_robots() {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    for (file, z) in [("ezr_biped.toml", 0.78), ("ezr_small.toml", 0.55)] {
        let m = RobotModel::from_role_file(here.join(file)).unwrap();
        assert_eq!(m.nq, 12);
        let mut d = KinematicsData::new(&m);
        let mut q = m.flexed_knees(0.6);
        let mut base = Vector3::new(0.0, 0.0, z);
        // Stance, then a swing foot lifted 5 cm and moved 10 cm forward with a 3° yawed sole.
        let mut t = stand_target(&m, z);
        for step in 0..2 {
            if step == 1 {
                t.soles[0] = Isometry3::from_parts(
                    Translation3::new(0.1, 0.1, 0.05),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, 0.05),
                );
                t.com.x = 0.03;
            }
            let sol = solve(&m, &mut d, &t, &mut base, &mut q).unwrap();
            forward(&m, &mut d, &sol.base, &q);
            assert!(
                (com(&m, &d) - t.com).norm() < 1e-9,
                "CoM error {}",
                (com(&m, &d) - t.com).norm()
            );
            for leg in 0..2 {
                let s = sole_pose(&m, &d, leg);
                assert!((s.translation.vector - t.soles[leg].translation.vector).norm() < 1e-9);
                assert!(s.rotation.angle_to(&t.soles[leg].rotation) < 1e-9);
            }
        }
        // The composite inertia of the real robot has products of inertia.
        let rb = rigid_body(&m, &d, 9.81).unwrap();
        let p = rb.inertia().products();
        assert!(p.iter().any(|v| v.abs() > 1e-4), "{p:?}");
    }
}

/// `r` is a joint-limit error naming one of the model's joints with a value past a limit.
fn assert_joint_limit(m: &RobotModel, r: Result<ezr_rt::ik::IkSolution, IkError>) {
    match r {
        Err(
            e @ IkError::JointLimit {
                joint,
                value,
                lower,
                upper,
                ..
            },
        ) => {
            assert!(
                joint < m.joints.len() && (value < lower || value > upper),
                "{joint} {value}"
            );
            // Displayed with the model, the error names the joint.
            let name = &m.joints[joint].name;
            assert!(
                e.named(&m).to_string().contains(&format!("{name:?}")),
                "{}",
                e.named(&m)
            );
        }
        other => panic!("expected a joint at its limit, got {other:?}"),
    }
}

#[test]
fn ik_errors_name_the_problem() {
    let m = RobotModel::default_robot().unwrap();
    let mut d = KinematicsData::new(&m);
    let mut q = vec![0.0; m.nq];
    for leg in &m.legs {
        q[leg.q[3]] = 0.5;
    }
    let mut base = Vector3::new(0.0, 0.0, 0.8);
    let mut t = stand_target(&m, 0.8);
    t.com.z = 1.5; // out of reach: the legs straighten until a joint stops at its limit
    assert_joint_limit(&m, solve(&m, &mut d, &t, &mut base, &mut q));
    // The iterations never leave the limits (a nearly straight knee pushed through zero
    // used to end on the backward-bent mirror solution): even the failed solve's last
    // iterate is a posture the robot can take.
    for (i, &v) in q.iter().enumerate() {
        let jt = m.joints.iter().find(|j| j.q_index == Some(i)).unwrap();
        assert!(v >= jt.limits.0 && v <= jt.limits.1, "{} {v}", jt.name);
    }
    let mut t = stand_target(&m, 0.8);
    t.com.x = f64::NAN;
    assert_eq!(
        solve(&m, &mut d, &t, &mut base, &mut q).unwrap_err(),
        IkError::NonFinite { field: "com" }
    );
    // A deep squat bends the knees past the 2.4 rad limit.
    let mut q = m.flexed_knees(2.0);
    let mut base = Vector3::new(0.0, 0.0, 0.3);
    let t = stand_target(&m, 0.22);
    assert_joint_limit(&m, solve(&m, &mut d, &t, &mut base, &mut q));
}

#[test]
fn load_errors_name_the_element() {
    let e = RobotModel::from_strings("<robot name='x'><link name='a'>", ROLES).unwrap_err();
    assert!(matches!(e, LoadError::Urdf { .. }), "{e}");
    let e = RobotModel::from_strings(&tiny("", "revolute"), &ROLES.replace("\"lf\"", "\"nope\""))
        .unwrap_err();
    assert!(
        e.to_string().contains("left.foot_link") && e.to_string().contains("nope"),
        "{e}"
    );
    let e = RobotModel::from_strings(&tiny("", "fixed"), ROLES).unwrap_err();
    assert!(
        matches!(
            e,
            LoadError::NotSixDofLeg {
                leg: "left",
                revolute: 5,
                ..
            }
        ),
        "{e}"
    );
    let e = RobotModel::from_strings(&tiny("", "prismatic"), ROLES).unwrap_err();
    assert!(
        e.to_string().contains("lc_j") || e.to_string().contains("ld_j"),
        "{e}"
    );
    let e = RobotModel::from_strings(
        &tiny("", "revolute"),
        &ROLES.replace(
            "sole_size = [0.2, 0.1]\n[right]",
            "sole_size = [0.0, 0.1]\n[right]",
        ),
    )
    .unwrap_err();
    assert!(matches!(e, LoadError::BadSole { leg: "left" }), "{e}");
    let e = RobotModel::from_strings(
        &tiny("", "revolute"),
        &ROLES.replace("base_link", "bass_link"),
    )
    .unwrap_err();
    assert!(
        matches!(e, LoadError::Roles { .. }) && e.to_string().contains("bass_link"),
        "{e}"
    );
    let bad = tiny(
        r#"<link name="z"><inertial><mass value="-1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link><joint name="zj" type="fixed"><parent link="base"/><child link="z"/></joint>"#,
        "revolute",
    );
    let e = RobotModel::from_strings(&bad, ROLES).unwrap_err();
    assert!(
        matches!(&e, LoadError::BadInertial { link } if link == "z"),
        "{e}"
    );
    let e = RobotModel::from_role_file("/no/such/file.toml").unwrap_err();
    assert!(matches!(e, LoadError::Io { .. }));
}

/// The README states these figures.
#[test]
fn shipped_robots_have_the_documented_masses_and_feet() {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let big = RobotModel::default_robot().unwrap();
    assert!((big.mass - 55.6).abs() < 1e-9 && big.legs[0].sole_size == [0.22, 0.12]);
    let small = RobotModel::from_role_file(here.join("ezr_small.toml")).unwrap();
    assert!((small.mass - 30.9).abs() < 1e-9 && small.legs[1].sole_size == [0.18, 0.10]);
}

/// The stance-leg feedforward against virtual work: for a force `F` at a point fixed in the
/// foot, the torque of joint `j` is `−(∂p/∂q_j) · F` (finite difference of that point's
/// position with the base held), on both shipped robots and both legs.
#[test]
fn stance_torques_are_the_virtual_work_of_the_ground_force() {
    use ezr_rt::control::stance_torques;
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let mut d = KinematicsData::new(&m);
        let mut q = vec![0.0; m.nq];
        for (k, v) in q.iter_mut().enumerate() {
            *v = 0.2 * ((k as f64) * 1.7).sin();
        }
        let base = Isometry3::from_parts(
            Translation3::new(0.1, -0.05, 0.8),
            UnitQuaternion::from_euler_angles(0.05, -0.1, 0.3),
        );
        let force = Vector3::new(-120.0, 45.0, 900.0);
        for leg in 0..2 {
            forward(&m, &mut d, &base, &q);
            let foot = d.link_poses[m.legs[leg].foot_link];
            let local = nalgebra::Point3::new(0.04, -0.02, -0.06);
            let point = (foot * local).coords;
            let mut tau = vec![0.0; m.nq];
            stance_torques(&m, &d, leg, &point, &force, &mut tau);
            let h = 1e-7;
            for &j in &m.legs[leg].q {
                let mut qp = q.clone();
                qp[j] += h;
                forward(&m, &mut d, &base, &qp);
                let moved = (d.link_poses[m.legs[leg].foot_link] * local).coords;
                let expected = -((moved - point) / h).dot(&force);
                assert!(
                    (tau[j] - expected).abs() < 1e-4 * (1.0 + expected.abs()),
                    "{file} leg {leg} q[{j}]: {} vs {expected}",
                    tau[j]
                );
            }
            let other = &m.legs[1 - leg].q;
            assert!(other.iter().all(|&j| tau[j] == 0.0), "only the stance leg");
            assert!(m.legs[leg].q.iter().any(|&j| tau[j].abs() > 10.0));
        }
    }
}

fn robot(file: &str) -> RobotModel {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    RobotModel::from_role_file(here.join(file)).unwrap()
}

/// The control block checks its output buffers against the model and names the bad one.
#[test]
fn controller_refuses_buffers_of_the_wrong_length() {
    use ezr_core::gait::{VerticalJumpParams, vertical_jumps};
    use ezr_core::{Planner, RigidBody};
    use ezr_rt::control::{ControlError, ControlGains, Controller, Feedback};
    let m = robot("ezr_biped.toml");
    let body = RigidBody::point_mass(m.mass, 9.81).unwrap();
    let plan = vertical_jumps::<16>(&body, &VerticalJumpParams::paper()).unwrap();
    let planner = Planner::new(body, plan).unwrap();
    let mut ctl = Controller::new(&m, planner, ControlGains::default(), Vector3::zeros());
    let fb = Feedback {
        zmp: None,
        com: [0.0, 0.0, 0.8],
        com_velocity: [0.0; 3],
        base_rotation: UnitQuaternion::identity(),
        soles: [Isometry3::identity(); 2],
        foot_force: [0.0; 2],
        foot_cop: [None; 2],
    };
    let (mut q, mut qd, mut tau) = (vec![0.0; m.nq], vec![0.0; m.nq - 1], vec![0.0; m.nq]);
    let e = ctl.tick(&m, &fb, &mut q, &mut qd, &mut tau).unwrap_err();
    assert_eq!(
        e,
        ControlError::WrongLength {
            field: "qd",
            expected: m.nq,
            got: m.nq - 1
        }
    );
    assert!(e.to_string().contains("qd has 11 entries"), "{e}");
}

/// The flexed-knee posture keeps both soles parallel to the pelvis and shortens the legs.
#[test]
fn flexed_knees_keep_the_soles_level() {
    for file in ["ezr_biped.toml", "ezr_small.toml"] {
        let m = robot(file);
        let mut d = KinematicsData::new(&m);
        forward(&m, &mut d, &Isometry3::identity(), &vec![0.0; m.nq]);
        let straight = sole_pose(&m, &d, 0).translation.z;
        forward(&m, &mut d, &Isometry3::identity(), &m.flexed_knees(0.8));
        for leg in 0..2 {
            let s = sole_pose(&m, &d, leg);
            assert!(s.rotation.angle() < 1e-12, "{file} leg {leg}");
            assert!(
                s.translation.z > straight + 0.02,
                "{file}: the leg is shorter"
            );
        }
    }
}

/// A role file whose URDF is not XML is refused with the URDF file's name.
#[test]
fn a_urdf_that_is_not_xml_is_refused_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("ezr-urdf-not-xml-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("broken.urdf");
    std::fs::write(&urdf, "this is not XML {").unwrap();
    let roles = dir.join("robot.toml");
    std::fs::write(
        &roles,
        ROLES.replacen("urdf = ", "urdf = \"broken.urdf\"\n# was: ", 1),
    )
    .unwrap();
    let e = RobotModel::from_role_file(&roles).unwrap_err();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(matches!(e, LoadError::Urdf { path: Some(_), .. }), "{e}");
    assert!(e.to_string().contains("broken.urdf"), "{e}");
}

/// Elements the model does not use (meshes with `package://` URIs, materials with empty
/// textures, which urdf-rs alone refuses, `<gazebo>`, `<transmission>`, sensors) do not stop
/// a load, and the model is the one without them; what the model needs is still refused by
/// name when it is wrong.
#[test]
fn urdf_elements_we_do_not_use_do_not_stop_a_load() {
    let extras = r#"<material name="grey"><color rgba="0.5 0.5 0.5 1"/><texture/></material>
<link name="head"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  <visual><geometry><mesh filename="package://tiny/meshes/head.dae"/></geometry><material name="m"><texture/></material></visual>
  <collision><geometry><mesh filename="package://tiny/meshes/head.stl"/></geometry></collision></link>
<joint name="neck" type="fixed"><parent link="base"/><child link="head"/><origin xyz="0 0 0.5"/></joint>
<gazebo reference="head"><sensor name="cam" type="camera"/></gazebo>
<transmission name="t"><type>transmission_interface/SimpleTransmission</type><joint name="la_j"/></transmission>"#;
    let bare = r#"<link name="head"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="neck" type="fixed"><parent link="base"/><child link="head"/><origin xyz="0 0 0.5"/></joint>"#;
    // urdf-rs by itself refuses the empty textures.
    assert!(urdf_rs::read_from_string(&tiny(extras, "revolute")).is_err());
    let m = RobotModel::from_strings(&tiny(extras, "revolute"), ROLES).unwrap();
    let b = RobotModel::from_strings(&tiny(bare, "revolute"), ROLES).unwrap();
    assert_eq!(
        (m.nq, m.mass, m.joint_names()),
        (b.nq, b.mass, b.joint_names())
    );
    // Still refused by name: a negative mass among the extras.
    let bad = extras.replace(r#"<mass value="1"/>"#, r#"<mass value="-1"/>"#);
    let e = RobotModel::from_strings(&tiny(&bad, "revolute"), ROLES)
        .unwrap_err()
        .to_string();
    assert!(e.contains("head"), "{e}");
}
