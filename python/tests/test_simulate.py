"""ezr.simulate: the paper's jump in physics through Python, its log and figures."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import ezr

ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "robots"


@pytest.fixture(scope="module")
def jump(tmp_path_factory):
    log = tmp_path_factory.mktemp("sim") / "jump.mcap"
    return ezr.simulate("jump", log=str(log)), log


def test_jump_meets_the_papers_checks(jump):
    s, _ = jump
    m = s.metrics
    for k in ["fell", "flights", "flight_time_error_max_s", "zmp_inside_fraction", "torso_roll_peak_deg",
              "torso_pitch_peak_deg", "backward_drift_per_jump_m", "lateral_drift_per_jump_m"]:
        assert k in m, k
    assert m["fell"] is False and m["flights"] == m["flights_planned"] == 5
    assert m["flight_time_error_max_s"] <= 0.020
    assert m["zmp_inside_fraction"] >= 0.95
    assert m["backward_drift_per_jump_m"] < 0.037
    n = len(s.t)
    assert s.com.shape == (n, 3) and s.q.shape[0] == n and s.soles.shape == (n, 2, 3)
    assert s.zmp_valid.dtype == np.bool_ and s.grf.shape == (n, 2)
    # Recomputed from the arrays, independently of the metrics code: the robot was airborne
    # (zero force on both feet) for most of the planned 5 × 0.12 s of flight.
    assert np.sum(s.grf.sum(axis=1) == 0.0) * 0.001 > 0.8 * 5 * 0.12


def test_tracking_metrics_are_recomputed_from_the_arrays(jump):
    """The tracking metrics from the raw arrays, as a user would compute them."""
    s, _ = jump
    m = s.metrics
    c = ezr.check_robot()
    weight = c["mass"] * 9.80665
    loaded = (s.grf.sum(axis=1) >= 0.2 * weight) & s.zmp_valid & s.zmp_ref_valid
    e = np.linalg.norm(s.zmp - s.zmp_ref, axis=1)[loaded]
    assert m["support_samples"] == loaded.sum() > 3000
    assert m["zmp_error_rms_m"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-9)
    assert m["zmp_error_max_m"] == pytest.approx(e.max(), rel=1e-9)
    # Tipping: the measured ZMP in the real stance sole's frame, within 10 mm of its edge.
    foot = s.support_foot[loaded]
    i = np.nonzero(loaded)[0]
    d = s.zmp[loaded] - s.soles[i, foot, :2]
    yaw = s.sole_yaw[i, foot]
    u = np.cos(yaw) * d[:, 0] + np.sin(yaw) * d[:, 1]
    v = -np.sin(yaw) * d[:, 0] + np.cos(yaw) * d[:, 1]
    inside = np.minimum(0.11 - np.abs(u), 0.06 - np.abs(v))
    assert m["tipping_fraction"] == pytest.approx(np.mean(inside < 0.010), rel=1e-9)
    ce = np.linalg.norm(s.com - s.com_ref, axis=1)
    assert m["com_error_rms_m"] == pytest.approx(np.sqrt(np.mean(ce ** 2)), rel=1e-9)
    assert len(m["touchdowns"]) == 5 and m["touchdowns_missed"] == 0
    n_ticks = len(s.t)
    assert m["touchdown_time_error_max_s"] == pytest.approx(
        max(abs(t["measured_t"] - t["planned_t"]) for t in m["touchdowns"]))
    # The landing's peak force: the landing foot's largest vertical force from the tick of
    # its measured touchdown (on the plan's clock) to the end of that support phase.
    for td in m["touchdowns"]:
        j = int(np.searchsorted(s.t, td["measured_t"] - 1e-9))
        k = int(np.searchsorted(s.t, td["planned_t"] - 1e-9))
        b = k
        while b + 1 < n_ticks and s.support_foot[b + 1] == td["foot"] and s.phase[b + 1] == ezr.SUPPORT:
            b += 1
        peak, planned = s.grf[j:b + 1, td["foot"]].max(), s.grf_ref[j:b + 1].max()
        # Body weights with the planner's g, 9.81 m/s².
        assert td["peak_force_bw"] == pytest.approx(peak / (c["mass"] * 9.81), rel=1e-9)
        assert td["planned_peak_force_bw"] == pytest.approx(planned / (c["mass"] * 9.81), rel=1e-9)
    assert m["touchdown_peak_force_max_bw"] == max(t["peak_force_bw"] for t in m["touchdowns"])
    # The plan lands without an impact, the robot does not: its landings peak above the plan.
    assert all(t["peak_force_bw"] > t["planned_peak_force_bw"] for t in m["touchdowns"])
    # "Planned" is before feedback: the stabilizer's ZMP differs from it, the plan's does not
    # move in a jump in place.
    assert np.abs(s.zmp_cmd - s.zmp_ref)[s.zmp_ref_valid].max() > 0.005
    assert np.abs(s.com_ref[:, :2] - s.com_ref[0, :2]).max() < 0.002


def test_log_is_readable_by_the_mcap_package(jump):
    mcap_reader = pytest.importorskip("mcap.reader")
    s, log = jump
    counts, first = {}, {}
    with open(log, "rb") as f:
        for _schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            first.setdefault(channel.topic, json.loads(message.data))
    # The real-time loop's four topics plus the simulation's truth, one message per tick.
    topics = ["/ezr/rt/sensors", "/ezr/rt/command", "/ezr/rt/plan", "/ezr/rt/status", "/ezr/truth"]
    # ... the 3-D channels (test_log3d.py), the geometry once a second, and the metrics,
    # once, after the last tick.
    topics += ["/tf", "/tf/plan", "/scene/markers"]
    assert counts == {**{t: len(s.t) for t in topics}, "/ezr/metrics": 1,
                      "/scene/robot": -(-len(s.t) // 1000)}
    for k in ["zmp_error_rms_m", "tipping_fraction", "com_error_rms_m", "touchdown_time_error_max_s",
              "touchdown_peak_force_max_bw"]:
        assert first["/ezr/metrics"][k] == pytest.approx(s.metrics[k], rel=1e-12), k
    assert set(first["/ezr/truth"]) >= {"com", "zmp", "grf_z", "base_rpy", "soles"}
    np.testing.assert_allclose(first["/ezr/truth"]["com"], s.com[0])
    np.testing.assert_allclose(first["/ezr/rt/command"]["q_ref"], s.q_ref[0])
    np.testing.assert_allclose(first["/ezr/rt/plan"]["com_ref"], s.com_ref[0])


def test_figures_refuse_a_loop_recording_by_name(tmp_path):
    # An ezr-rt loop log has the loop's topics but no /ezr/truth: refused, naming the file.
    pytest.importorskip("matplotlib")
    writer = pytest.importorskip("mcap.writer")
    log = tmp_path / "loop.mcap"
    with open(log, "wb") as f:
        w = writer.Writer(f)
        w.start()
        schema = w.register_schema(name="ezr.PlanTelemetry", encoding="jsonschema", data=b"{}")
        ch = w.register_channel(topic="/ezr/rt/plan", message_encoding="json", schema_id=schema)
        for k in range(3):
            msg = {"t": k * 1e-3, "phase": 1, "support_foot": 1, "com_ref": [0, 0, 0.8],
                   "zmp_ref": [0, 0], "stance_sole": [0, 0, 0], "grf_ref": 545.0}
            w.add_message(channel_id=ch, log_time=k, publish_time=k, data=json.dumps(msg).encode())
        w.finish()
    out = subprocess.run([sys.executable, "-m", "ezr.figures", str(tmp_path), "--log", str(log)],
                         capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    assert str(log) in out.stderr and "/ezr/truth" in out.stderr and "Traceback" not in out.stderr


def test_metrics_count_the_ticks_whose_ik_ran_out_of_budget(jump):
    s, _ = jump
    n = s.metrics["ik_budget_exhausted"]
    # A count of ticks: an integer, a few of the 5800 (each within 1e-7 of convergence).
    assert isinstance(n, int) and 0 <= n < 0.01 * len(s.t)


def test_point_mass_baseline_and_second_robot():
    b = ezr.simulate("jump", planner="point_mass")
    assert b.metrics["flights"] == 5 and not b.metrics["fell"]
    small = ezr.simulate("jump", robot=str(ROBOTS / "ezr_small.toml"))
    assert small.metrics["flights"] == 5 and not small.metrics["fell"]


def test_simulate_errors(tmp_path):
    with pytest.raises(ezr.EzrError, match="scenario"):
        ezr.simulate("dance")
    with pytest.raises(ezr.EzrError, match="planner"):
        ezr.simulate("jump", planner="lipm")
    with pytest.raises(ezr.EzrError, match="no_such.toml"):
        ezr.simulate("jump", robot=str(tmp_path / "no_such.toml"))
    with pytest.raises(OSError):
        ezr.simulate("jump", log=str(tmp_path / "no" / "dir" / "x.mcap"))
    with pytest.raises(ezr.EzrError, match="zmp_gain = -0.1: allowed 0 to 1"):
        ezr.simulate("jump", zmp_gain=-0.1)


def test_zmp_gain_zero_keeps_the_jump_on_the_pole():
    # On the pole the angular-momentum rate is zero: EZR and the point mass coincide.
    a = ezr.simulate("jump", zmp_gain=0.0)
    b = ezr.simulate("jump", planner="point_mass", zmp_gain=0.0)
    assert a.metrics == b.metrics
    np.testing.assert_array_equal(a.com_ref, b.com_ref)
    c = ezr.simulate("jump")
    # The stabilizer moves the CoM the robot is driven to by up to a millimetre, far above
    # round-off (1e-12 m), while the plan before feedback (com_ref) stays the same plan
    # until the first touchdown, where the plan's height restarts from the robot's
    # (the touchdown re-shoot), which each run measures for itself.
    assert np.max(np.abs(a.com_cmd - c.com_cmd)) > 1e-4
    flight = np.flatnonzero(~a.zmp_valid)[0]
    touchdown = flight + np.flatnonzero(a.zmp_valid[flight:])[0]
    np.testing.assert_array_equal(a.com_ref[:touchdown], c.com_ref[:touchdown])
    assert np.max(np.abs(a.com_ref[touchdown:] - c.com_ref[touchdown:])) > 0


def test_sim_figures_from_a_log(jump, tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("mcap")
    _, log = jump
    out = subprocess.run([sys.executable, "-m", "ezr.figures", str(tmp_path), "--log", str(log)],
                         capture_output=True, text=True, check=True).stdout
    for n in ["sim_grf_torso.png", "sim_com.png", "sim_zmp.png", "sim_zmp_feet.png"]:
        p = tmp_path / n
        assert p.read_bytes()[:4] == b"\x89PNG" and p.stat().st_size > 20_000 and str(p) in out


def test_per_foot_zmp_of_the_figures_is_the_simulations(jump):
    """What the Fig. 7 figure draws, from the log, against ezr.simulate's arrays."""
    pytest.importorskip("mcap")
    from ezr.figures import read_log, zmp_per_foot
    s, log = jump
    feet = zmp_per_foot(read_log(log))
    i = np.nonzero((s.support_foot == 1) & s.zmp_valid & s.zmp_ref_valid)[0]
    assert len(feet[1]["t"]) == len(i) > 3000 and len(feet[0]["t"]) == 0
    np.testing.assert_allclose(feet[1]["t"], s.t[i], atol=1e-12)
    np.testing.assert_allclose(feet[1]["measured"], s.zmp[i] - s.soles[i, 1, :2], atol=1e-9)
    np.testing.assert_allclose(feet[1]["planned"], s.zmp_ref[i] - s.foothold[i, :2], atol=1e-9)


def test_ten_stride_run_completes_in_physics():
    # The 10-stride run from Python: every planned flight flown, paired with its plan, the
    # flight times within 20 ms, the ZMP inside the sole, every metric a finite number.
    m = ezr.simulate("run").metrics
    assert m["fell"] is False and m["flights"] == 10
    e = m["flight_time_error_max_s"]
    assert e is not None and 0.0 <= e <= 0.020
    assert m["zmp_inside_fraction"] >= 0.95
    assert all(np.isfinite(v) for k, v in m.items() if isinstance(v, float))


def test_the_runs_speed_is_recomputed_from_the_arrays():
    # speed_mps: the CoM's horizontal distance over the time from the first measured
    # lift-off to the last, recomputed here from
    # the raw arrays. The robot runs at the designed 0.30 m / 0.28 s = 1.07 m/s within 5 %
    # (measured 1.07: see the README).
    s = ezr.simulate("run")
    m = s.metrics
    # Airborne: under 5 N on both feet together for at least ten ticks.
    air = s.grf.sum(axis=1) < 5.0
    starts = [i for i in range(1, len(air) - 10) if air[i] and not air[i - 1] and air[i : i + 10].all()]
    a, b = starts[0], starts[-1]
    # Per tick (1 ms): `t` is the plan's clock, which skips the ticks of a flight ended early.
    want = np.hypot(*(s.com[b, :2] - s.com[a, :2])) / ((b - a) * 0.001)
    assert m["speed_mps"] == pytest.approx(want, rel=0.01)
    assert abs(m["speed_mps"] / (0.3 / 0.28) - 1.0) <= 0.05
    assert ezr.simulate("jump").metrics["speed_mps"] < 0.01


def test_run_shape_from_python():
    # A shorter, slower run: 3 strides of 0.20 m with 0.25 s of support fly all three
    # planned flights; the shape is refused for the jump and a bad value names its field.
    m = ezr.simulate("run", strides=3, stride_length=0.2, support_time=0.25).metrics
    assert m["fell"] is False and m["flights"] == 3 == m["flights_planned"]
    with pytest.raises(ezr.EzrError, match="run"):
        ezr.simulate("jump", strides=3)
    with pytest.raises(ezr.EzrError, match="flight_time"):
        ezr.simulate("run", flight_time=-0.1)


def test_angular_momentum_models_from_python():
    """The paper's angular velocity and the whole-body model are selectable; the whole-body
    plan keeps the point mass's CoM and states the ZMP of its whole-body motion."""
    # The torso upright: the motion whose limbs' momentum the whole-body shift models.
    pm = ezr.simulate("hop", planner="point_mass", torso="upright")
    wb = ezr.simulate("hop", planner="whole_body", torso="upright")
    assert not wb.metrics["fell"]
    n = min(len(pm.t), len(wb.t))
    # The same plan for the CoM before any feedback (until the first touchdown, where each
    # plan's height restarts from its own robot's); a ZMP shifted by the limbs' L-dot.
    flight = np.flatnonzero(~pm.zmp_valid)[0]
    touchdown = flight + np.flatnonzero(pm.zmp_valid[flight:])[0]
    np.testing.assert_array_equal(wb.com_ref[:touchdown], pm.com_ref[:touchdown])
    both = pm.zmp_ref_valid[:n] & wb.zmp_ref_valid[:n]
    shift = np.abs(wb.zmp_ref[:n] - pm.zmp_ref[:n])[both]
    assert shift.max() > 0.01
    assert wb.metrics["zmp_error_rms_m"] < pm.metrics["zmp_error_rms_m"]
    # The simulated bodies' angular momentum is an array of the trajectory.
    assert wb.angular_momentum.shape == (len(wb.t), 3) and wb.feet_ref.shape == (len(wb.t), 2, 3)
    with pytest.raises(ezr.EzrError, match="whole_body"):
        ezr.simulate("hop", planner="rigid")
    with pytest.raises(ezr.EzrError, match="torso"):
        ezr.simulate("hop", torso="leaning")
    with pytest.raises(ezr.EzrError, match="support polygon"):
        ezr.simulate("run", planner="paper")


def test_the_balanced_torso_is_the_jumps_default_and_takes_off_without_pitch_momentum():
    """torso=None is "balanced" for a jump; the simulated bodies' pitch momentum in flight
    (the physics engine's own) is a fraction of the upright torso's."""
    d = ezr.simulate("jump")
    b = ezr.simulate("jump", torso="balanced")
    u = ezr.simulate("jump", torso="upright")
    np.testing.assert_array_equal(d.com, b.com)
    flight = lambda r: np.abs(r.angular_momentum[r.phase == 1, 1]).mean()
    assert flight(u) > 1.0 and flight(b) < 0.25 * flight(u), (flight(b), flight(u))
    assert b.metrics["zmp_error_rms_m"] < u.metrics["zmp_error_rms_m"]
    assert b.metrics["com_error_rms_m"] < u.metrics["com_error_rms_m"]
