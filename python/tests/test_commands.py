"""ezr.plan_commands: commanded gaits planned tick by tick, checked from its own arrays
(speeds from the CoM samples, the ZMP recomputed from the CoM of a point mass, rest at the
end) and its errors."""

import numpy as np
import pytest

import ezr

G = 9.81
TIMELINE = [(0.5, "stand"), (0.5, "run", {"speed": 1.0}), (5.0, "run", {"speed": 1.5}), (8.0, "stand")]


def touchdowns(r):
    """Indices of the first support sample after each flight."""
    ph = r.phase
    return np.nonzero((ph[:-1] == ezr.FLIGHT) & (ph[1:] == ezr.SUPPORT))[0] + 1


def mean_speed(r, before, n=3):
    td = [k for k in touchdowns(r) if r.t[k] < before]
    a, b = td[-1 - n], td[-1]
    return (r.com[b, 0] - r.com[a, 0]) / (r.t[b] - r.t[a])


@pytest.fixture(scope="module")
def planned():
    body = ezr.RigidBody(60.0, [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]])
    return ezr.plan_commands(body, TIMELINE)


def test_commanded_speeds_are_run_and_it_ends_standing_at_rest(planned):
    r = planned
    assert r.t[-1] == pytest.approx(13.0)
    # Planned stands at the start and over the end (the last record is the plan's end).
    assert r.phase[0] == ezr.STAND and (r.phase[-200:-1] == ezr.STAND).all()
    for before, speed in [(5.0, 1.0), (8.0, 1.5)]:
        assert mean_speed(r, before) == pytest.approx(speed, rel=0.01)
    # The per-tick command columns: requested follows the timeline, applied reaches it.
    k = np.searchsorted(r.t, 4.9)
    assert r.requested[k] == 1 and r.requested_speed[k] == 1.0
    assert r.applied[k] == 1 and r.applied_speed[k] == pytest.approx(1.0)
    assert r.requested[-1] == 0 and r.applied[-1] == 0
    # Accelerations clamped by the sole, the stop deferred, never an infeasible stride.
    assert (r.limit == 1).any() and (r.limit == 2).any() and not (r.limit == 3).any()
    assert r.report["ended_at_rest"] and r.report["zmp_clamped_ticks"] == 0
    assert not r.zmp_clamped.any()
    assert np.abs(r.com_velocity[-1]).max() < 1e-3
    # Both feet flat, side by side, the CoM between them.
    fl, fr = r.foot_left[-1], r.foot_right[-1]
    assert fl[2] == 0.0 and fr[2] == 0.0 and fl[0] == pytest.approx(fr[0])
    assert fl[1] - fr[1] == pytest.approx(0.16)
    assert r.com[-1, :2] == pytest.approx(0.5 * (fl[:2] + fr[:2]), abs=1e-3)
    assert r.report["strides"] > 40
    assert r.report["touchdown_position_error_m"] < 5e-4


def test_the_zmp_recomputed_from_the_com_of_a_point_mass_matches():
    r = ezr.plan_commands(ezr.RigidBody(60.0, np.zeros((3, 3))), TIMELINE)
    dt = r.t[1] - r.t[0]
    acc = (r.com[2:] - 2 * r.com[1:-1] + r.com[:-2]) / dt**2
    pi = r.phase_index
    inside = (pi[:-2] == pi[1:-1]) & (pi[1:-1] == pi[2:])
    ground = inside & (r.phase[1:-1] != ezr.FLIGHT)
    com = r.com[1:-1]
    zmp = com[:, :2] - com[:, 2:3] * acc[:, :2] / (acc[:, 2:3] + G)
    err = np.abs(zmp[ground] - r.zmp_world[1:-1][ground]).max()
    assert ground.sum() > 9000 and err < 1e-3
    flight = inside & (r.phase[1:-1] == ezr.FLIGHT)
    assert flight.sum() > 1000 and np.abs(acc[flight, 2] + G).max() < 1e-4


@pytest.mark.parametrize(
    "commands, needle",
    [
        ([(0.0, "walk")], 'commands[0]: gait = "walk"'),
        ([(0.0, "jump", {"speed": 1.0, "flight_time": 0.1})], "takes no speed"),
        ([(0.0, "run")], "needs a speed"),
        ([(0.0, "run", {"speed": -0.5})], "speed: -0.5 m/s: allowed >= 0"),
        ([(0.0, "run", {"speed": float("nan")})], "speed"),
        ([(0.0, "run", {"speed": 1.0, "yaw_rate": float("nan")})], "yaw_rate"),
        ([(0.0, "run", {"speed": 1.0, "lateral_speed": float("inf")})], "lateral_speed"),
        ([(0.0, "hop", {"flight_time": 0.1, "lateral_speed": 0.1})], "takes no lateral_speed"),
        ([(0.0, "stand", {"speed": 1.0})], "takes no speed"),
        ([(0.0, "run", {"pace": 1.0})], '"pace"'),
        ([(1.0, "stand"), (0.5, "stand")], "commands[1]"),
        ([(-1.0, "stand")], "commands[0]"),
        ([(0.0,)], "commands[0] must be"),
        ("run", "commands must be"),
        ([(float(i), "stand") for i in range(65)], "more than 64"),
    ],
)
def test_bad_commands_are_refused_naming_them(commands, needle):
    body = ezr.RigidBody(60.0, np.zeros((3, 3)))
    with pytest.raises(ezr.EzrError) as e:
        ezr.plan_commands(body, commands, duration=1.0)
    assert needle in str(e.value)


def test_a_speed_above_the_largest_runs_at_it_reported_clamped():
    body = ezr.RigidBody(60.0, np.zeros((3, 3)))
    r = ezr.plan_commands(body, [(0.0, "run", {"speed": 5.0})], duration=6.0, max_speed=1.2)
    assert r.applied_speed.max() == pytest.approx(1.2)
    running = r.applied == 1
    assert (r.limit[running] == 1).all()
    assert mean_speed(r, 6.0) == pytest.approx(1.2, rel=0.01)


def test_bad_parameters_are_refused_naming_them():
    body = ezr.RigidBody(60.0, np.zeros((3, 3)))
    for kw, needle in [({"zmp_margin": 1.0}, "zmp_margin"), ({"dt": 0.0}, "dt"), ({"duration": -1.0}, "duration")]:
        with pytest.raises(ezr.EzrError) as e:
            ezr.plan_commands(body, [], **kw)
        assert needle in str(e.value)


def test_a_timeline_in_physics_from_standing_to_standing():
    """ezr.simulate("commands", commands=...): the robot starts standing at rest, runs at the
    commanded speed (recomputed here from the measured CoM and contact forces), stops and
    ends standing on both feet."""
    r = ezr.simulate("commands", commands=[(0.0, "stand"), (1.0, "run", {"speed": 1.0}), (6.0, "stand")])
    m = r.metrics
    assert not m["fell"] and m["ended_standing"]
    assert [c["gait"] for c in m["commands"]] == ["stand", "run", "stand"]
    # Planned stands at the start and over the end (the last record is the plan's end).
    assert r.phase[0] == ezr.STAND and (r.phase[-200:-1] == ezr.STAND).all()
    assert (r.grf[0] > 0).all() and (r.grf[-1] > 0.2 * r.grf[-1].sum()).all()
    # Steady strides between 4 and 6 s, from the measured lift-offs (total GRF below 20 N).
    air = r.grf.sum(axis=1) < 20.0
    lo = np.nonzero(air[1:] & ~air[:-1])[0] + 1
    lo = lo[(r.t[lo] > 4.0) & (r.t[lo] < 6.0)]
    assert len(lo) >= 5
    v = np.hypot(*(r.com[lo[-1], :2] - r.com[lo[0], :2])) / (r.t[lo[-1]] - r.t[lo[0]])
    assert v == pytest.approx(1.0, rel=0.1)
    assert m["commands"][1]["measured_speed_mps"] == pytest.approx(v, rel=0.05)
    # At rest at the end: the measured CoM over the last 50 ms.
    k = np.searchsorted(r.t, r.t[-1] - 0.05)
    assert np.hypot(*(r.com[-1, :2] - r.com[k, :2])) / (r.t[-1] - r.t[k]) < 0.05


def test_a_commanded_jump_in_physics_flies_twice_and_stands_again():
    """ezr.simulate("commands") with a jump from standing: two flights recomputed from the
    measured contact forces (total GRF below 20 N for at least 50 ms), each within 10 % of
    the commanded 0.12 s and straight up (the measured CoM moves less than 2 cm sideways
    in the air), the metrics' own count and mean flight time equal to them, and the robot
    standing on both feet at the end."""
    r = ezr.simulate("commands", commands=[(0.0, "stand"), (0.5, "jump", {"flight_time": 0.12, "count": 2})])
    m = r.metrics
    assert not m["fell"] and m["ended_standing"], m["stop_reason"]
    air = np.concatenate([[False], r.grf.sum(axis=1) < 20.0, [False]])
    d = np.diff(air.astype(int))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    flights = [(a, b) for a, b in zip(starts, ends) if r.t[b - 1] - r.t[a] >= 0.05]
    assert len(flights) == 2
    durations = [r.t[b] - r.t[a] for a, b in flights]
    for (a, b), tf in zip(flights, durations):
        assert tf == pytest.approx(0.12, rel=0.1)
        assert np.hypot(*(r.com[b, :2] - r.com[a, :2])) < 0.02
    (c,) = [c for c in m["commands"] if c["gait"] == "jump"]
    assert c["flights"] == 2 and c["count"] == 2
    assert c["measured_flight_time_s"] == pytest.approx(np.mean(durations), abs=0.002)


def test_commands_belong_to_the_commands_scenario():
    with pytest.raises(ezr.EzrError, match="commands"):
        ezr.simulate("run", commands=[(0.0, "stand")])
    with pytest.raises(ezr.EzrError, match=r"commands\[0\]"):
        ezr.simulate("commands", commands=[(0.0, "hop", {"flight_time": 0.1, "count": 0})])


def flight_runs(r):
    """(first index, samples) of each run of flight samples."""
    f = np.concatenate([[False], r.phase == ezr.FLIGHT, [False]])
    d = np.diff(f.astype(int))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    return list(zip(starts, ends - starts))


def test_a_commanded_jump_flies_twice_straight_up_and_ends_standing():
    # From standing: two one-legged jumps of 0.12 s, then standing again, checked from
    # the arrays: the flights' length, the lift-off (vertical speed g T_f / 2, no
    # horizontal speed, above the right sole), the free foot off the ground between
    # them, and rest between the feet at the end.
    body = ezr.RigidBody(60.0, [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]])
    # Without a duration: long enough for the jumps and the return to standing.
    r = ezr.plan_commands(body, [(0.2, "jump", {"flight_time": 0.12, "count": 2})])
    runs = flight_runs(r)
    assert len(runs) == 2
    for k, n in runs:
        assert n == 120
        assert r.com_velocity[k, 2] == pytest.approx(0.5 * G * 0.12, abs=0.01)
        assert np.abs(r.com_velocity[k, :2]).max() < 1e-3
        assert r.com[k, 0] == pytest.approx(r.foot_right[k, 0], abs=1e-3)
        assert r.com[k, 1] == pytest.approx(r.foot_right[k, 1], abs=1e-3)
    (a, n), (b, _) = runs
    assert r.foot_left[a + n : b, 2].min() > 0.05
    assert (r.requested == 2).any() and (r.applied == 2).any()
    assert r.applied_flight_time[a] == pytest.approx(0.12)
    assert r.report["ended_at_rest"] and not r.zmp_clamped.any()
    fl, fr = r.foot_left[-1], r.foot_right[-1]
    assert fl[2] == 0.0 and fr[2] == 0.0 and fl[1] - fr[1] == pytest.approx(0.16)


def test_a_flight_time_beyond_the_longest_is_clamped_and_bad_jumps_are_refused():
    body = ezr.RigidBody(60.0, np.zeros((3, 3)))
    r = ezr.plan_commands(body, [(0.0, "hop", {"flight_time": 0.5})], duration=8.0)
    runs = flight_runs(r)
    assert len(runs) == 1 and runs[0][1] == 200
    assert (r.limit == 4).any()
    for params, needle in [
        ({"count": 2}, "needs a flight_time"),
        ({"flight_time": 0.1, "count": 0}, "count: 0"),
        ({"flight_time": 0.1, "count": 1.5}, "whole number"),
        ({"flight_time": -1.0}, "flight_time: -1 s"),
    ]:
        with pytest.raises(ezr.EzrError, match=needle):
            ezr.plan_commands(body, [(0.0, "jump", params)])


def test_a_commanded_turn_turns_the_path_and_the_body():
    """Running at 1.5 m/s turning left at 0.3 rad/s, then stopping: the direction of the
    CoM's path over each gait cycle (touchdown to touchdown of the same foot, recomputed
    from the CoM samples) turns by the yaw rate times the stride's time from stride to
    stride; the planned heading keeps pace; each landing sole is turned to its stance's
    heading (the middle of the body's over the stance); the robot ends at rest with its
    feet side by side across the new heading; a sharper turn is clamped (limit 5)."""
    body = ezr.RigidBody(60.0, [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]])
    r = ezr.plan_commands(body, [(0.5, "run", {"speed": 1.0}), (4.0, "run", {"speed": 1.5, "yaw_rate": 0.3}), (8.0, "stand")])
    stride = 0.2 + 0.08
    td = [k for k in touchdowns(r) if 5.0 < r.t[k] < 8.0]
    assert len(td) > 8
    d = [r.com[b, :2] - r.com[a, :2] for a, b in zip(td[:-2], td[2:])]
    h = np.unwrap([np.arctan2(v[1], v[0]) for v in d])
    assert np.diff(h) == pytest.approx(0.3 * stride, rel=0.05)
    assert np.diff(r.heading[td]) / np.diff(r.t[td]) == pytest.approx(0.3, rel=1e-6)
    k = np.searchsorted(r.t, 6.0)
    assert r.requested_yaw_rate[k] == 0.3 and r.applied_yaw_rate[k] == pytest.approx(0.3)
    assert r.report["ended_at_rest"] and not r.zmp_clamped.any()
    fl, fr = r.foot_left[-1], r.foot_right[-1]
    across = np.arctan2(fl[1] - fr[1], fl[0] - fr[0]) - np.pi / 2
    assert across == pytest.approx(r.heading[-1], abs=1e-9) and r.heading[-1] > 0.5
    assert np.hypot(fl[0] - fr[0], fl[1] - fr[1]) == pytest.approx(0.16)
    assert r.feet_yaw[-1] == pytest.approx([r.heading[-1]] * 2, abs=1e-9)
    sharp = ezr.plan_commands(body, [(0.0, "run", {"speed": 1.0, "yaw_rate": 2.0})], duration=5.0)
    assert (sharp.limit == 5).any() and sharp.applied_yaw_rate.max() == pytest.approx(0.6)


def test_a_commanded_lateral_speed_drifts_the_run_sideways():
    """Running at 1.0 m/s drifting 0.05 m/s to the left, then to the right, then stopping:
    over whole gait cycles (recomputed from the CoM samples) the CoM drifts at the
    commanded lateral speed while the heading stays put and the forward speed holds; the
    footholds take the change (the ZMP is never clamped) and the soles stay at least their
    width (0.12 m) apart across the heading; a drift beyond the bound,
    (stance_width - sole width) / (2 (support_time + flight_time)) = 0.0714 m/s by default,
    drifts at the bound, reported (limit 6); the robot ends at rest."""
    body = ezr.RigidBody(60.0, [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]])
    r = ezr.plan_commands(body, [(0.5, "run", {"speed": 1.0, "lateral_speed": 0.05}),
                                 (6.0, "run", {"speed": 1.0, "lateral_speed": -0.05}), (11.0, "stand")])
    td = touchdowns(r)
    for a, b, u in [(3.5, 6.0, 0.05), (8.5, 11.0, -0.05)]:
        k = [i for i in td if a < r.t[i] < b]
        k = k[: len(k) - (len(k) - 1) % 2]
        d = r.com[k[-1], :2] - r.com[k[0], :2]
        dt = r.t[k[-1]] - r.t[k[0]]
        assert d[1] / dt == pytest.approx(u, rel=0.01)
        assert d[0] / dt == pytest.approx(1.0, rel=0.01)
        assert r.applied_lateral_speed[k[-1]] == pytest.approx(u)
        assert r.requested_lateral_speed[k[-1]] == u
    assert np.abs(r.heading).max() < 1e-12
    assert not r.zmp_clamped.any() and r.report["ended_at_rest"]
    assert min(abs(r.foot_left[i, 1] - r.foot_right[i, 1]) for i in td) >= 0.12 - 1e-9
    wide = ezr.plan_commands(body, [(0.0, "run", {"speed": 1.0, "lateral_speed": 1.0})], duration=8.0)
    assert (wide.limit == 6).any()
    assert wide.applied_lateral_speed.max() == pytest.approx(0.04 / (2 * 0.28))


def test_a_lateral_run_in_physics_drifts_and_stops_standing():
    """The same from standing in physics on the shipped robot: its measured lateral speed
    (across the plan's heading, over the strides from the first gait cycle within 10 % of
    the target) within 10 % of the command, the forward speed within 10 %, ends standing."""
    s = ezr.simulate("commands", commands=[(0.0, "stand"), (1.0, "run", {"speed": 1.0, "lateral_speed": 0.06}),
                                           (5.0, "run", {"speed": 1.0, "lateral_speed": -0.06}), (8.5, "stand")])
    m = s.metrics
    assert not m["fell"] and m["ended_standing"]
    for c in m["commands"][1:3]:
        assert c["target_lateral_speed"] == c["lateral_speed"]
        assert c["measured_lateral_speed_mps"] == pytest.approx(c["lateral_speed"], rel=0.1)
        assert c["measured_speed_mps"] == pytest.approx(1.0, rel=0.1)


def test_the_example_timeline_sent_live_runs_from_standing_to_standing():
    """``live=True``: each command reaches the servo at its time and the gait is designed
    as they arrive (nothing planned ahead), as over the loop's gait service: no fall,
    ended standing, each run within 10 % of its target speed (the 1.5 m/s command clamped
    to the shipped robot's run shape's 1.07: 0.30 m strides of 0.28 s), the turn within
    10 %."""
    m = ezr.simulate("commands", live=True).metrics
    assert not m["fell"], m["stop_reason"]
    assert m["ended_standing"]
    runs = [c for c in m["commands"] if c["gait"] == "run"]
    assert [c["target_speed"] for c in runs] == pytest.approx([1.0, 0.30 / 0.28], rel=1e-9)
    for c in runs:
        assert c["measured_speed_mps"] == pytest.approx(c["target_speed"], rel=0.1), c
    turn = runs[1]
    assert turn["measured_heading_change_rad"] == pytest.approx(turn["heading_change_rad"], rel=0.1)
    with pytest.raises(ezr.EzrError, match="live applies"):
        ezr.simulate("jump", live=True)
