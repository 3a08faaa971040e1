"""No panic from any input: every input outside its range raises EzrError naming the
parameter, and the caps on dt, duration and samples hold before anything is allocated.

The inputs that used to abort the interpreter, exhaust memory or run unbounded run in a
child process with a memory limit and a timeout, so that a regression fails the test
instead of taking the test run (or the machine) down with it.
"""

import json
import resource
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import ezr
from conftest import UNSYM


def support(body, **kw):
    a = dict(duration=0.2, dt=0.001, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),
             zmp=[(0.0, 0.0, 0.0)], theta0=0.0, phi0=0.0)
    a.update(kw)
    return ezr.support_phase(body, **a)


def test_the_caps_are_exported_and_documented():
    assert ezr.MIN_DT == 1e-5 and ezr.MAX_DT == 0.1
    assert ezr.MAX_DURATION == 600.0 and ezr.MAX_SAMPLES == 10**7
    assert ezr.MAX_STRIDES == 32 and ezr.MAX_CYCLES == 31
    for f in [ezr.support_phase, ezr.plan_jump, ezr.plan_hop, ezr.plan_run, ezr.simulate]:
        assert "600 s" in f.__doc__, f.__name__
    for f in [ezr.plan_jump, ezr.plan_hop]:
        assert "1 to 31" in f.__doc__, f.__name__
    for f in [ezr.plan_run, ezr.simulate]:
        assert "1 to 32" in f.__doc__, f.__name__


# (call, the parameter the message must name). Each raised something other than EzrError,
# or nothing, before the caps.
IN_PROCESS = [
    # support_phase: the duration's tick count overflowed ("capacity overflow" panic).
    (lambda b: support(b, duration=2e18, dt=1.0), "duration"),
    (lambda b: support(b, duration=600.5), "duration"),
    (lambda b: support(b, duration=float("inf")), "duration"),
    (lambda b: support(b, duration=float("nan")), "duration"),
    (lambda b: support(b, dt=1e-7), "dt"),
    (lambda b: support(b, dt=0.5), "dt"),
    # Duration and dt within their caps, the samples not: 2e7 of them.
    (lambda b: support(b, duration=200.0, dt=1e-5), "dt"),
    # Wrong shapes: a numpy TypeError ("dimensionality mismatch") before.
    (lambda b: support(b, zmp=[]), "zmp"),
    (lambda b: support(b, zmp=None), "zmp"),
    (lambda b: support(b, zmp=[0.0, 0.0, 0.0]), "zmp"),
    (lambda b: support(b, zmp=np.zeros((2, 2))), "zmp"),
    (lambda b: support(b, zmp=np.zeros((1, 3, 1))), "zmp"),
    (lambda b: support(b, zmp="abc"), "zmp"),
    (lambda b: support(b, zmp=[(0.0, "x", 0.0)]), "zmp"),
    (lambda b: support(b, z_start=(0.8, 0.0)), "z_start"),
    (lambda b: support(b, z_end=None), "z_end"),
    (lambda b: support(b, polygon=(0.1, 0.1)), "polygon"),
    # Counts: negative ones raised OverflowError, others went up to 127/128.
    (lambda b: ezr.plan_run(b, strides=-1), "strides"),
    (lambda b: ezr.plan_run(b, strides=10**30), "strides"),
    (lambda b: ezr.plan_run(b, strides=2.5), "strides"),
    (lambda b: ezr.plan_run(b, strides=33), "strides"),
    (lambda b: ezr.plan_hop(b, cycles=-3), "cycles"),
    (lambda b: ezr.plan_jump(b, cycles=-3), "cycles"),
    (lambda b: ezr.plan_jump(b, cycles="5"), "cycles"),
    (lambda b: ezr.plan_jump(b, cycles=32), "cycles"),
    # ~1e9 samples asked for: the count is out of range first, then the dt.
    (lambda b: ezr.plan_jump(b, cycles=127, dt=1e-7), "cycles"),
    (lambda b: ezr.plan_run(b, strides=128, dt=1e-7), "strides"),
    (lambda b: ezr.plan_jump(b, cycles=31, dt=1e-7), "dt"),
    (lambda b: ezr.plan_run(b, strides=32, dt=1e-7), "dt"),
    (lambda b: ezr.plan_hop(b, dt=1e-6), "dt"),
    (lambda b: ezr.plan_run(b, dt=0.2), "dt"),
    # Each time within its cap, the plan not (duration, then samples).
    (lambda b: ezr.plan_jump(b, cycles=31, support_time=30.0), "cycles"),
    (lambda b: ezr.plan_run(b, strides=32, support_time=20.0), "strides"),
    (lambda b: ezr.plan_jump(b, cycles=1, support_time=500.0, dt=1e-5), "dt"),
    (lambda b: ezr.plan_run(b, flight_time=1e4), "flight_time"),
    (lambda b: ezr.plan_hop(b, support_time=1e20), "support_time"),
    # simulate: refused before the robot is loaded or anything simulated.
    (lambda b: ezr.simulate("run", strides=-1), "strides"),
    (lambda b: ezr.simulate("run", strides=33), "strides"),
    (lambda b: ezr.simulate("run", strides=32, support_time=20.0), "strides"),
    (lambda b: ezr.simulate("run", support_time=700.0), "support_time"),
    (lambda b: ezr.simulate("run", robot="/nonexistent.toml", flight_time=1e4), "flight_time"),
    (lambda b: ezr.simulate("jump", planner="point mass"), "planner"),
    # RigidBody: numpy TypeError before.
    (lambda b: ezr.RigidBody(60.0, None), "inertia"),
    (lambda b: ezr.RigidBody(60.0, [[1, 0, 0], [0, 1, 0]]), "inertia"),
    (lambda b: ezr.RigidBody(60.0, [[1, 0, 0], [0, 1], [0, 0, 1]]), "inertia"),
    (lambda b: ezr.RigidBody(60.0, np.eye(3)[None]), "inertia"),
    (lambda b: ezr.RigidBody(60.0, "eye"), "inertia"),
]


@pytest.mark.parametrize("call,name", IN_PROCESS)
def test_bad_input_raises_ezr_error_naming_the_parameter(unsym, call, name):
    with pytest.raises(ezr.EzrError) as e:
        call(unsym)
    msg = str(e.value)
    assert name in msg, msg
    assert "allowed" in msg or "must be" in msg or "at most" in msg, msg


def test_messages_give_the_allowed_range(unsym):
    with pytest.raises(ezr.EzrError, match=r"strides = -1: allowed 1 to 32"):
        ezr.plan_run(unsym, strides=-1)
    with pytest.raises(ezr.EzrError, match=r"cycles = 127: allowed 1 to 31"):
        ezr.plan_jump(unsym, cycles=127, dt=1e-7)
    with pytest.raises(ezr.EzrError, match=r"dt = 1e-9 s: allowed 1e-5 to 0\.1 s"):
        support(unsym, dt=1e-9)
    with pytest.raises(ezr.EzrError, match=r"duration = 2e18 s: allowed > 0 s and <= 600 s"):
        support(unsym, duration=2e18, dt=1.0)
    with pytest.raises(ezr.EzrError, match=r"at most 10000000"):
        support(unsym, duration=200.0, dt=1e-5)
    with pytest.raises(ezr.EzrError, match=r"flight_time = 10000: allowed > 0 s and <= 600 s"):
        ezr.simulate("run", flight_time=1e4)
    with pytest.raises(ezr.EzrError, match=r"at most 600 s"):
        ezr.simulate("run", strides=32, support_time=20.0)


def test_the_limits_themselves_are_accepted(unsym):
    # The largest counts and the smallest dt are inside the caps.
    assert len(ezr.plan_run(unsym, strides=ezr.MAX_STRIDES).t) > 1
    assert len(ezr.plan_hop(unsym, cycles=ezr.MAX_CYCLES).t) > 1
    r = support(unsym, duration=0.01, dt=ezr.MIN_DT)
    assert len(r) == 1001
    r = support(unsym, duration=0.2, dt=ezr.MAX_DT)
    assert len(r) == 3
    # numpy inputs still work: ints, arrays, a numpy integer count.
    assert ezr.RigidBody(60, np.array(UNSYM)).mass == 60.0
    assert ezr.RigidBody(60, np.zeros((3, 3), dtype=int)).mass == 60.0
    assert len(ezr.plan_run(unsym, strides=np.int64(2)).t) > 1
    assert len(support(unsym, zmp=np.array([[0.0, 0.0, 0.0], [0.1, 0.01, 0.0]])).t) == 201
    assert len(support(unsym, polygon=np.array([-0.1, 0.1, -0.05, 0.05])).t) == 201


@pytest.mark.parametrize("planner", ["point_mass", "point-mass"])
def test_both_spellings_of_the_point_mass_planner(planner):
    # The name is checked first: refused for the shape (fast, before the robot is loaded),
    # not for the planner's name.
    with pytest.raises(ezr.EzrError, match="strides"):
        ezr.simulate("run", planner=planner, strides=0)


# Inputs that aborted the interpreter on an allocation (1e12 s, dt = 1e-9 s), ran until
# the memory was gone (1e20 s), took 73 s and 16.9 GB (dt = 1e-7 s) or ran unbounded with
# the GIL released (flight_time = 1e4 s). In a child process with 2 GiB of address space
# and a timeout: before the caps each of these fails here.
ISOLATED = [
    ("ezr.support_phase(body, duration=1e12, dt=1.0, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),"
     " zmp=[(0, 0, 0)], theta0=0.0, phi0=0.0)", "duration"),
    ("ezr.support_phase(body, duration=1e12, dt=0.001, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),"
     " zmp=[(0, 0, 0)], theta0=0.0, phi0=0.0)", "duration"),
    ("ezr.support_phase(body, duration=1e20, dt=1.0, z_start=(0.8, 0, 0), z_end=(0.8, 0, 0),"
     " zmp=[(0, 0, 0)], theta0=0.0, phi0=0.0)", "duration"),
    ("ezr.plan_run(body, dt=1e-9)", "dt"),
    ("ezr.plan_jump(body, dt=1e-9)", "dt"),
    ("ezr.plan_hop(body, dt=1e-9)", "dt"),
    ("ezr.plan_jump(body, dt=1e-7)", "dt"),
    ("ezr.simulate('run', flight_time=1e4)", "flight_time"),
]

CHILD = textwrap.dedent("""
    import json, sys
    import ezr
    body = ezr.RigidBody(60.0, {inertia!r})
    try:
        {call}
        out = {{"raised": None}}
    except BaseException as e:
        out = {{"raised": type(e).__name__, "ezr": isinstance(e, ezr.EzrError), "msg": str(e)}}
    print(json.dumps(out))
""")


def _limit_memory():
    two_gib = 2 << 30
    resource.setrlimit(resource.RLIMIT_AS, (two_gib, two_gib))


@pytest.mark.parametrize("call,name", ISOLATED)
def test_inputs_that_used_to_abort_or_run_away(call, name):
    code = CHILD.format(inertia=UNSYM, call=call)
    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           timeout=120, preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{call} ran for more than 120 s")
    assert p.returncode == 0, f"{call}: exit {p.returncode}\n{p.stderr[-2000:]}"
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["raised"] and out["ezr"], out
    assert name in out["msg"], out
