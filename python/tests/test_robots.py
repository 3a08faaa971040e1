"""Robots we did not make: Talos and Romeo from example-robot-data (PyPI), checked against
Pinocchio (``pin`` on PyPI), set up from their own models and run in physics; and role
files that rotate frames (an upside-down sole link, a base facing backwards).

The role files in robots/example-robot-data/ name the URDFs by package:// URI; they are read
where pip installed example-robot-data (this environment's cmeel.prefix/share), never copied.
"""

import os
import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import ezr

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
ERD = ROBOTS / "example-robot-data"


def share():
    """The cmeel.prefix/share directory where pip put example-robot-data."""
    for p in sys.path:
        d = pathlib.Path(p) / "cmeel.prefix" / "share"
        if (d / "example-robot-data").is_dir():
            return d
    raise AssertionError("example-robot-data is not installed (pip install example-robot-data)")


URDFS = {
    "talos": "example-robot-data/robots/talos_data/robots/talos_reduced.urdf",
    "romeo": "example-robot-data/robots/romeo_description/urdf/romeo.urdf",
}


@pytest.mark.parametrize("name", ["talos", "romeo"])
def test_mass_com_and_inertia_equal_pinocchios_at_three_poses(name):
    model = pin.buildModelFromUrdf(str(share() / URDFS[name]), pin.JointModelFreeFlyer())
    data = model.createData()
    rng = np.random.default_rng(12)
    lo = np.maximum(model.lowerPositionLimit[7:], -1.0)
    hi = np.minimum(model.upperPositionLimit[7:], 1.0)
    for pose in range(3):
        q = pin.neutral(model)
        if pose:
            q[7:] = rng.uniform(lo, hi)
        angles = {model.names[j]: float(q[model.joints[j].idx_q])
                  for j in range(2, model.njoints) if model.joints[j].nq == 1}
        assert len(angles) > 30
        pin.ccrba(model, data, q, np.zeros(model.nv))
        com = pin.centerOfMass(model, data, q)
        mass, c, inertia = ezr.robot_inertia(str(ERD / f"{name}.toml"), angles)
        m_pin = pin.computeTotalMass(model)
        assert abs(mass - m_pin) <= 1e-9 * m_pin
        assert np.abs(np.array(c) - com).max() <= 1e-9 * np.linalg.norm(com)
        ig = data.Ig.inertia
        assert np.abs(np.array(inertia) - ig).max() <= 1e-9 * np.abs(ig).max()


def test_talos_is_set_up_from_its_model_and_every_scenario_is_feasible():
    c = ezr.check_robot(str(ERD / "talos.toml"))
    assert c["name"] == "talos" and c["mass"] == pytest.approx(90.27, abs=0.01)
    # The standing height lies within the reachable ones, under the straight-leg height
    # the issue measured (0.928 m): the old 0.9 x (base to sole) asked for 0.975 m.
    assert c["z_bottom"] < c["z_stand"] < c["z_top"] < 0.93
    assert c["z_stand"] == pytest.approx(c["z_top"] - 0.042 * c["leg_length"], abs=1e-9)
    # Soles under the hips (the URDF puts the hips at y = +/-0.085 m).
    assert c["hip_width"] == pytest.approx(0.17, abs=1e-9) and c["foot_y"] == pytest.approx(0.085)
    for joint in c["posture"].values():
        assert joint["margin"] >= c["joint_margin"]
    for name in ["jump", "hop", "run"]:
        s = c["scenarios"][name]
        assert s["feasible"] and s["reason"] is None, (name, s["reason"])
        for joint, (lo, hi) in s["ranges"].items():
            lower, upper = c["posture"][joint]["limits"]
            assert lower <= lo <= hi <= upper, (name, joint)
    # Gait scaled by dynamic similarity from the shipped robot's (Talos's legs are 1.5 %
    # longer, times scale by the square root).
    run = c["scenarios"]["run"]["gait"]
    assert run["stride_length"] == pytest.approx(0.30 * c["similarity"]["length"])
    assert run["support_time"] == pytest.approx(round(200 * c["similarity"]["time"]) / 1000)
    # Servo gains from its inertia: the pendulum inertia is the standing body's about the
    # pitch axis through the soles (recomputed from the check's CoM and centroidal
    # inertia, which equal Pinocchio's above); kp keeps the shipped robot's sqrt(kp / J)
    # in units of the robot's time, kd its damping ratio.
    j = c["inertia"][1][1] + c["mass"] * (c["com"][0] ** 2 + c["com"][2] ** 2)
    assert c["pendulum_inertia"] == pytest.approx(j, rel=1e-9)
    d = ezr.check_robot()
    ratio = j / d["pendulum_inertia"]
    assert ratio > 2.0  # Talos: 1.6 x the mass, its CoM higher over its soles
    lam = c["similarity"]["length"]
    for name in ["jump", "hop", "run"]:
        g, g0 = c["scenarios"][name]["gait"], d["scenarios"][name]["gait"]
        assert g["servo_kp"] == pytest.approx(g0["servo_kp"] * ratio / lam, rel=1e-6)
        assert g["servo_kd"] == pytest.approx(g0["servo_kd"] * ratio / lam ** 0.5, rel=1e-6)


@pytest.mark.parametrize("scenario, flights", [("jump", 5), ("hop", 8), ("run", 10)])
def test_talos_completes_every_scenario_in_physics(scenario, flights):
    m = ezr.simulate(scenario, robot=str(ERD / "talos.toml")).metrics
    assert m["fell"] is False, m["stop_reason"]
    assert m["flights"] == m["flights_planned"] == flights
    assert m["flight_time_error_max_s"] <= 0.020


def test_romeo_is_refused_by_the_check_with_the_joint_named_before_any_physics():
    c = ezr.check_robot(str(ERD / "romeo.toml"))
    assert c["mass"] == pytest.approx(40.53, abs=0.01)
    ankles = {"LAnklePitch", "RAnklePitch"}
    for name in ["jump", "hop", "run"]:
        s = c["scenarios"][name]
        # Romeo's ankle pitch allows -0.52 rad: with the default torso (balanced, a lean of
        # a few degrees), a crouch (or the run's inclined stance leg, or a lifted free foot)
        # needs more.
        assert not s["feasible"] and s["joint"] in ankles, (name, s["reason"])
        assert s["joint"] in s["reason"] and "infeasible" in s["reason"]
    # The run's reason gives the range it would need against the limits.
    assert "would need" in c["scenarios"]["run"]["reason"]
    assert "limits are -0.524 to 0.785 rad" in c["scenarios"]["run"]["reason"]
    # ... and a simulation stops with that reason at once, not as a fall.
    with pytest.raises(ezr.EzrError, match="infeasible"):
        ezr.simulate("run", robot=str(ERD / "romeo.toml"))


def test_a_package_uri_that_cannot_be_found_names_the_package_and_the_path_variable(tmp_path):
    roles = tmp_path / "r.toml"
    text = (ERD / "talos.toml").read_text().replace("package://example-robot-data/", "package://no-such-pkg/")
    roles.write_text(text)
    with pytest.raises(ezr.EzrError, match="package://no-such-pkg/.*ROS_PACKAGE_PATH"):
        ezr.check_robot(str(roles))


def test_the_cli_resolves_package_uris_through_ros_package_path():
    exe = ROOT / "target" / "release" / "ezr-sim"
    if not exe.exists():
        pytest.skip("ezr-sim is built by the Rust steps of ./scripts/test")
    env = dict(os.environ, ROS_PACKAGE_PATH=str(share()))
    out = subprocess.run([str(exe), "check", "--robot", str(ERD / "talos.toml")],
                         capture_output=True, text=True, env=env, check=True).stdout
    assert "robot talos" in out and out.count("feasible: least margin") == 3
    env.pop("ROS_PACKAGE_PATH")
    r = subprocess.run([str(exe), "check", "--robot", str(ERD / "talos.toml")],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "ROS_PACKAGE_PATH" in r.stderr


def turned_copies(tmp_path):
    """The shipped robot twice more: with its pelvis frame turned half a turn about z (so
    its -x axis faces forward), and with its left foot given by an upside-down link."""
    src = ROBOTS / "ezr_biped.urdf"
    tree = ET.parse(src)
    root = tree.getroot()

    def turn(origin):
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        origin.set("xyz", f"{-xyz[0]!r} {-xyz[1]!r} {xyz[2]!r}")
        origin.set("rpy", f"{rpy[0]!r} {rpy[1]!r} {rpy[2] - np.pi!r}")

    for j in root.findall("joint"):
        if j.find("parent").get("link") == "pelvis":
            if j.find("origin") is None:
                ET.SubElement(j, "origin")
            turn(j.find("origin"))
    pelvis = next(link for link in root.findall("link") if link.get("name") == "pelvis")
    inertial = pelvis.find("inertial")
    if inertial.find("origin") is None:
        ET.SubElement(inertial, "origin")
    turn(inertial.find("origin"))
    (tmp_path / "backwards.urdf").write_text(ET.tostring(root, encoding="unicode"))
    roles = (ROBOTS / "ezr_biped.toml").read_text()
    (tmp_path / "backwards.toml").write_text(
        roles.replace('urdf = "ezr_biped.urdf"', 'urdf = "backwards.urdf"\nbase_forward = "-x"'))
    # An upside-down sole link under the left foot, at the sole.
    root = ET.parse(src).getroot()
    link = ET.SubElement(root, "link", name="l_sole_down")
    joint = ET.SubElement(root, "joint", name="l_sole_down_joint", type="fixed")
    ET.SubElement(joint, "parent", link="l_foot")
    ET.SubElement(joint, "child", link="l_sole_down")
    ET.SubElement(joint, "origin", xyz="0 0 -0.08", rpy=f"{np.pi!r} 0 0")
    del link
    (tmp_path / "sole.urdf").write_text(ET.tostring(root, encoding="unicode"))
    left = 'foot_link = "l_foot"\nsole_offset = [0.0, 0.0, -0.08]'
    assert left in roles
    (tmp_path / "sole.toml").write_text(
        roles.replace('urdf = "ezr_biped.urdf"', 'urdf = "sole.urdf"').replace(
            left, f'foot_link = "l_sole_down"\nsole_offset = [0.0, 0.0, 0.0]\nsole_rotation = [{np.pi!r}, 0.0, 0.0]'))
    return tmp_path / "backwards.toml", tmp_path / "sole.toml"


def test_turned_frames_described_in_the_role_file_give_the_same_robot(tmp_path):
    backwards, sole = turned_copies(tmp_path)
    ref = ezr.check_robot(str(ROBOTS / "ezr_biped.toml"))
    for path in [backwards, sole]:
        c = ezr.check_robot(str(path))
        for k in ["z_top", "z_bottom", "z_stand", "foot_y", "foot_lift", "leg_length"]:
            assert c[k] == pytest.approx(ref[k], abs=1e-6), (path.name, k)
        assert np.allclose(c["com"], ref["com"], atol=1e-6)
        assert np.allclose(c["inertia"], ref["inertia"], atol=1e-6)


def test_a_robot_whose_base_faces_backwards_hops_in_physics(tmp_path):
    backwards, _ = turned_copies(tmp_path)
    m = ezr.simulate("hop", robot=str(backwards)).metrics
    ref = ezr.simulate("hop").metrics
    assert m["fell"] is False and m["flights"] == m["flights_planned"] == 8
    # The same robot: the same torso excursions (measured in the body frame) to 0.5 degree.
    assert m["torso_pitch_peak_deg"] == pytest.approx(ref["torso_pitch_peak_deg"], abs=0.5)
    assert m["torso_roll_peak_deg"] == pytest.approx(ref["torso_roll_peak_deg"], abs=0.5)


def test_bad_frames_are_refused_by_name(tmp_path):
    roles = (ROBOTS / "ezr_biped.toml").read_text()
    urdf = 'urdf = "' + str(ROBOTS / "ezr_biped.urdf") + '"'
    cases = [
        ('base_forward = "w"', "base_forward"),
        ('base_forward = "z"', "base_up"),
    ]
    for extra, field in cases:
        p = tmp_path / "bad.toml"
        p.write_text(roles.replace('urdf = "ezr_biped.urdf"', urdf + "\n" + extra))
        with pytest.raises(ezr.EzrError, match=field):
            ezr.check_robot(str(p))


@pytest.mark.parametrize("scenario", ["jump", "hop"])
def test_on_talos_with_the_torso_upright_the_whole_body_zmp_is_no_closer_in_the_jump(scenario):
    """The README's Talos figures, torso upright: the ZMP error RMS (mm) with the point
    mass's and with the whole-body model's planned ZMP. The whole-body model is closer in
    the hop only. Before the angular stabilizer's integral it was closer in both (11.7
    against 9.7 mm in the jump, 19.7 against 15.5 in the hop): the integral holds off the
    point mass's steady error too."""
    robot = str(ERD / "talos.toml")
    pm = ezr.simulate(scenario, robot=robot, planner="point_mass", torso="upright").metrics
    wb = ezr.simulate(scenario, robot=robot, planner="whole_body", torso="upright").metrics
    assert not pm["fell"] and not wb["fell"]
    want = {"jump": (8.8, 8.9), "hop": (16.1, 15.5)}[scenario]
    assert (round(pm["zmp_error_rms_m"] * 1e3, 1), round(wb["zmp_error_rms_m"] * 1e3, 1)) == want


@pytest.mark.parametrize("scenario", ["jump", "hop"])
def test_on_talos_the_balanced_torso_cuts_the_tracking_errors(scenario):
    """The README's Talos figures for the balanced torso (the default), against the same
    control with the torso upright: ZMP and CoM error RMS, mm. The ZMP error falls by about
    half or more and the CoM error by a tenth in both scenarios, the ZMP error below the
    whole-body model's with the torso upright too (8.9 and 15.5 mm, test above)."""
    robot = str(ERD / "talos.toml")
    up = ezr.simulate(scenario, robot=robot, torso="upright").metrics
    bal = ezr.simulate(scenario, robot=robot).metrics
    assert not up["fell"] and not bal["fell"]
    mm = lambda m: (round(m["zmp_error_rms_m"] * 1e3, 1), round(m["com_error_rms_m"] * 1e3, 1))
    want = {"jump": ((8.8, 3.6), (4.7, 3.3)), "hop": ((16.0, 5.0), (6.1, 4.4))}[scenario]
    assert (mm(up), mm(bal)) == want


def test_readme_robots_table_physics_cells_are_true():
    """The README's robots table: each scenario's cell (fell, flights measured/planned,
    largest flight-time error, share of the ZMP inside the sole) is what simulate measures
    with the default control."""
    readme = (ROOT / "README.md").read_text()
    files = {
        "ezr_biped": ROBOTS / "ezr_biped.toml",
        "ezr_small": ROBOTS / "ezr_small.toml",
        "Talos": ERD / "talos.toml",
    }
    rows = [
        l for l in readme.splitlines()
        if l.startswith("| ") and ("(shipped" in l or l.startswith("| Talos (example"))
    ]
    assert len(rows) == 3, rows
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        name = cells[0].split()[0]
        for scenario, cell in zip(["jump", "hop", "run"], cells[-3:]):
            m = ezr.simulate(scenario, robot=str(files[name])).metrics
            want = "{}, {}/{}, {:.0f} ms, {:.1f} %".format(
                "fell" if m["fell"] else "no fall",
                m["flights"],
                m["flights_planned"],
                m["flight_time_error_max_s"] * 1e3,
                m["zmp_inside_fraction"] * 100,
            )
            assert cell == want, (name, scenario, cell, want)


def test_on_talos_the_run_meets_its_zmp_tipping_com_and_placement_targets():
    """The tracking issue's run targets at their values on a robot we did not make (the
    balanced torso, the foot holding its centre of pressure, the lift-off placement: see
    the README), default control: ZMP error RMS at most 20 mm (measured 15.4), at most 1 %
    of the loaded support samples at the sole's edge (0.2 %, 3 of about 1800), CoM error
    RMS at most 10 mm (5.5), every touchdown within 2 cm of its foothold (0.37 cm). The
    tipping read 1.1 % (19 samples, 13 of them on the toes in the first landing) before the
    run's start in the air carried the plan's angular momentum (README, "The run's
    start")."""
    m = ezr.simulate("run", robot=str(ERD / "talos.toml")).metrics
    assert not m["fell"] and m["flights"] == m["flights_planned"] and m["touchdowns_missed"] == 0
    assert m["zmp_error_rms_m"] <= 0.020
    assert m["com_error_rms_m"] <= 0.010
    assert m["touchdown_placement_error_max_m"] <= 0.02
    assert m["tipping_fraction"] <= 0.01


@pytest.mark.parametrize("scenario", ["jump", "hop"])
def test_on_talos_jumps_and_hops_meet_the_zmp_tipping_placement_and_com_targets(scenario):
    """The tracking issue's jump and hop targets at their values on a robot we did not
    make, default control: ZMP error RMS at most 10 mm (measured 4.7 and 6.1), at most 1 %
    of the loaded support samples at the sole's edge (0.0 %), every touchdown within 2 cm
    of its foothold (0.18 and 0.17 cm), CoM error RMS at most 5 mm (3.3 and 4.4), no fall.
    The hop's CoM read 5.3 mm before the angular stabilizer's integral: its stance sole
    rolls 0.2° on the ground under the single-leg load, which put the robot 2.7 mm
    sideways on average."""
    m = ezr.simulate(scenario, robot=str(ERD / "talos.toml")).metrics
    assert not m["fell"] and m["touchdowns_missed"] == 0
    assert m["zmp_error_rms_m"] <= 0.010
    assert m["tipping_fraction"] <= 0.01
    assert m["touchdown_placement_error_max_m"] <= 0.02
    assert m["com_error_rms_m"] <= 0.005


def test_on_talos_the_example_command_timeline_runs_from_standing_to_standing():
    """The commanded-gaits example (stand, run at 1.0 m/s, at 4 s at 1.5 m/s turning left
    at 0.3 rad/s, at 8 s stop, at 11.5 s jump twice with 0.12 s flights; speeds and flight
    times scaled by √λ, the yaw rate by 1/√λ: 1.01 and 1.51 m/s, 0.30 rad/s, 0.121 s) on a
    robot we did not make, from standing on the floor: no fall, each run command's steady
    strides within 10 % of its speed as the robot's bounds clamp it (1.51 m/s to its run
    shape's speed, 1.08 m/s: ``check_robot``'s run; measured 0.953 and 1.057 m/s along the
    path) with its CoM error RMS at most 10 mm (4.5 and 5.5) and its ZMP error RMS at most
    20 mm (17.0 and 14.0), the turn's measured path heading change within 10 % of the
    commanded, its span's tipping at most 1 % (0.14 %), the stop settled, both jumps flown
    within 10 % of their flight time, ended standing on both feet, every touchdown within
    2 cm of its foothold, the whole timeline's CoM error RMS at most 10 mm and ZMP error
    RMS at most 20 mm (13.3), and the jump command's span (standing to standing) within the
    jump's targets: ZMP error RMS at most 10 mm (9.4), tipping at most 1 % (0.1), CoM error
    RMS at most 5 mm (3.2; before the stands' load split 21.0 mm, 2.5 %, 7.3 mm). The first
    run's span (from standing, accelerating) tips 1.75 % and the stop's 3.9 %, as on the
    shipped robots."""
    run = ezr.check_robot(str(ERD / "talos.toml"))["scenarios"]["run"]["gait"]
    bound = run["stride_length"] / (run["support_time"] + run["flight_time"])
    m = ezr.simulate("commands", robot=str(ERD / "talos.toml")).metrics
    assert not m["fell"], m["stop_reason"]
    assert m["ended_standing"] and m["touchdowns_missed"] == 0
    assert [c["gait"] for c in m["commands"]] == ["stand", "run", "run", "stand", "jump"]
    assert [c["yaw_rate"] != 0.0 for c in m["commands"]].count(True) == 1
    for c in m["commands"]:
        assert c["transition_s"] is not None, c
        if c["gait"] == "run":
            # Against the command as the robot's bounds clamp it: speed at most the run
            # shape's (1.08 m/s on Talos: its 1.51 is clamped), the centripetal
            # acceleration 0.45 m/s².
            speed = min(c["speed"], bound)
            assert c["target_speed"] == pytest.approx(speed, rel=1e-9), c
            assert c["target_yaw_rate"] == pytest.approx(min(c["yaw_rate"], 0.45 / speed), rel=1e-9), c
            assert c["measured_speed_mps"] == pytest.approx(speed, rel=0.1), c
            assert c["com_error_rms_m"] <= 0.010, c
            assert c["zmp_error_rms_m"] <= 0.020, c
            if c["yaw_rate"] != 0.0:
                assert c["tipping_fraction"] <= 0.01, c
                assert c["heading_change_rad"] > 0.3, c
                assert c["measured_heading_change_rad"] == pytest.approx(c["heading_change_rad"], rel=0.1), c
        if c["gait"] == "jump":
            assert c["flights"] == c["count"] == 2, c
            assert c["measured_flight_time_s"] == pytest.approx(c["flight_time"], rel=0.1), c
            assert c["zmp_error_rms_m"] <= 0.010, c
            assert c["tipping_fraction"] <= 0.01, c
            assert c["com_error_rms_m"] <= 0.005, c
    assert m["touchdown_placement_error_max_m"] <= 0.02
    assert m["com_error_rms_m"] <= 0.010
    assert m["zmp_error_rms_m"] <= 0.020
