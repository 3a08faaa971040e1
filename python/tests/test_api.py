"""Shapes, dtypes, the error paths and the GIL."""

import threading
import time

import numpy as np
import pytest

import ezr
from conftest import UNSYM


def test_support_phase_arrays(unsym):
    r = ezr.support_phase(unsym, duration=0.2, dt=0.001, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),
                          zmp=np.array([[0.0, 0.0, 0.0]]), theta0=0.05, phi0=0.3)
    names = ["t", "theta", "phi", "theta_dot", "phi_dot", "x", "y", "z", "zmp_x", "zmp_y"]
    for n in names:
        a = getattr(r, n)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (201,), n
    assert len(r) == 201 and r.t[0] == 0.0 and abs(r.t[-1] - 0.2) < 1e-12
    assert set(names) <= set(r.keys()) and set(r.to_dict()) == set(r.keys())
    with pytest.raises(AttributeError):
        r.no_such_array


@pytest.mark.parametrize("plan", [ezr.plan_jump, ezr.plan_hop, ezr.plan_run])
def test_gait_arrays(unsym, plan):
    g = plan(unsym)
    n = len(g.t)
    for name, shape, dtype in [
        ("t", (n,), np.float64), ("phase", (n,), np.int8), ("support_foot", (n,), np.int8),
        ("com", (n, 3), np.float64), ("com_velocity", (n, 3), np.float64),
        ("swing_foot", (n, 3), np.float64), ("zmp", (n, 2), np.float64), ("grf_z", (n,), np.float64),
    ]:
        a = getattr(g, name)
        assert a.shape == shape and a.dtype == dtype, name
        assert np.all(np.isfinite(a))
    assert set(np.unique(g.phase)) == {ezr.SUPPORT, ezr.FLIGHT}
    # The swing foot is the other foot in support.
    sup = g.support_foot == ezr.RIGHT
    np.testing.assert_array_equal(g.swing_foot[sup], g.foot_left[sup])


def test_rigid_body_round_trip():
    b = ezr.RigidBody(60.0, UNSYM, gravity=9.8)
    assert b.mass == 60.0 and b.gravity == 9.8
    np.testing.assert_array_equal(b.inertia, np.array(UNSYM))
    assert "RigidBody(mass=60" in repr(b)


BAD_BODIES = [
    ((-1.0, np.eye(3)), "mass"),
    ((float("nan"), np.eye(3)), "mass"),
    ((60.0, np.eye(2)), "3x3"),
    ((60.0, [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "symmetric"),
    ((60.0, np.diag([1.0, -1.0, 1.0])), "positive definite"),
    ((60.0, np.diag([1.0, 1.0, 3.0])), "triangle"),
    ((60.0, [[1, 0, float("inf")], [0, 1, 0], [0, 0, 1]]), r"inertia\[0\]\[2\] must be finite"),
]


@pytest.mark.parametrize("args,needle", BAD_BODIES)
def test_bad_bodies(args, needle):
    with pytest.raises(ezr.EzrError, match=needle) as e:
        ezr.RigidBody(*args)
    assert isinstance(e.value, ValueError)


def support(body, **kw):
    a = dict(duration=0.2, dt=0.001, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),
             zmp=[(0.0, 0.0, 0.0)], theta0=0.0, phi0=0.0)
    a.update(kw)
    return ezr.support_phase(body, **a)


@pytest.mark.parametrize("kw,needle", [
    (dict(dt=0.0), "dt"),
    (dict(dt=0.0007), "whole number"),
    (dict(duration=-1.0), "duration"),
    (dict(zmp=[(0.0, 0.5, 0.0)]), "outside the support polygon"),
    (dict(zmp=[(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]), "increase strictly"),
    (dict(zmp=[(0.0, 0.0)]), "knots"),
    (dict(zmp=[(0.01 * i, 0.0, 0.0) for i in range(9)]), "at most 8"),
    (dict(theta0=2.0), "theta0"),
    (dict(phi0=float("nan")), "phi0"),
    (dict(z_end=(0.2, -3.0, -30.0)), "ground cannot pull"),
    (dict(z_end=(-0.1, 0, 0)), "must stay > 0"),
    (dict(z_start=(float("inf"), 0, 0)), "z_start"),
    (dict(angular_velocity="euler"), "angular_velocity"),
    (dict(polygon=(0.1, -0.1, -0.1, 0.1)), "polygon"),
    (dict(theta0=0.6, theta_dot0=5.0, duration=1.0), "zenith angle"),
])
def test_support_phase_errors(unsym, kw, needle):
    with pytest.raises(ValueError, match=needle):
        support(unsym, **kw)


@pytest.mark.parametrize("call,needle", [
    (lambda b: ezr.plan_jump(b, flight_time=-0.1), "flight_time"),
    (lambda b: ezr.plan_jump(b, support_time=0.3), "support_time"),
    (lambda b: ezr.plan_jump(b, cycles=500), "cycles"),
    (lambda b: ezr.plan_jump(b, flight_time=0.6), "pull"),
    (lambda b: ezr.plan_jump(b, support_foot="middle"), "foot"),
    (lambda b: ezr.plan_hop(b, dt=0.0007), "whole number"),
    (lambda b: ezr.plan_run(b, stride_length=1.2), "leaves the support polygon"),
    (lambda b: ezr.plan_run(b, strides=0), "strides"),
    (lambda b: ezr.plan_run(b, foot_height=float("nan")), "foot_height"),
    (lambda b: ezr.plan_run(b, touchdown_speed=-0.1), "touchdown_speed"),
    (lambda b: ezr.plan_run(b, angular_velocity="paper"), "leaves the support polygon"),
])
def test_gait_errors(unsym, call, needle):
    with pytest.raises(ezr.EzrError, match=needle):
        call(unsym)


def test_planning_releases_the_gil_and_threads_run_in_parallel(unsym):
    # Long plans: 32 strides (MAX_STRIDES) at 4 kHz each, ~36 k samples (as many as 120
    # strides at 1 kHz). If the GIL were held, two concurrent calls would be serialised and
    # the other thread's Python code could not run during a call.
    barrier = threading.Barrier(2)
    spans, results = {}, {}

    def work(name):
        barrier.wait()
        t0 = time.perf_counter()
        results[name] = ezr.plan_run(unsym, strides=32, dt=0.00025)
        spans[name] = (t0, time.perf_counter())

    threads = [threading.Thread(target=work, args=(n,)) for n in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = spans["a"], spans["b"]
    assert max(a0, b0) < min(a1, b1), "the two plans did not overlap in time"
    np.testing.assert_array_equal(results["a"].com, results["b"].com)  # deterministic

    # And plain Python keeps running in another thread while a plan is being computed.
    ticks, done = [0], threading.Event()

    def spin():
        while not done.is_set():
            ticks[0] += 1

    s = threading.Thread(target=spin)
    s.start()
    time.sleep(0.01)
    before = ticks[0]
    ezr.plan_run(unsym, strides=32, dt=0.00025)
    during = ticks[0] - before
    done.set()
    s.join()
    assert during > 1000, f"other thread ran only {during} loop iterations during the plan"


def test_stubs_cover_the_module():
    import pathlib
    stub = (pathlib.Path(ezr.__file__).parent / "_ezr.pyi").read_text()
    for name in ["RigidBody", "Trajectory", "EzrError", "support_phase", "plan_jump", "plan_hop",
                 "plan_run", "default_sole", "MAX_ZENITH", "simulate"]:
        assert hasattr(ezr, name) and name in stub, name
    assert (pathlib.Path(ezr.__file__).parent / "py.typed").exists()


def test_functions_carry_docstrings_with_units():
    for f in [ezr.support_phase, ezr.plan_jump, ezr.plan_hop, ezr.plan_run]:
        assert f.__doc__ and "EzrError" in f.__doc__ and " s" in f.__doc__, f.__name__
    assert "kg" in ezr.RigidBody.__doc__
