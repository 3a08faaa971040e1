"""The physics checks again, through the Python API, against independent references."""

import numpy as np
import pytest

import ezr
from conftest import G


def test_point_mass_limit_matches_the_linear_inverted_pendulum(point_mass):
    z, X, Y = 0.8, 0.03, -0.02
    x0, y0, vx0, vy0 = -0.05, 0.04, 0.3, -0.1
    # Start state in spherical coordinates about the support point (z constant).
    rho, phi0 = np.hypot(x0, y0), np.arctan2(y0, x0)
    theta0 = np.arctan(rho / z)
    rho_dot = (x0 * vx0 + y0 * vy0) / rho
    theta_dot0 = z * rho_dot / (z * z + rho * rho)
    phi_dot0 = (x0 * vy0 - y0 * vx0) / rho**2
    r = ezr.support_phase(
        point_mass, duration=0.3, dt=0.001, z_start=(z, 0, 0), z_end=(z, 0, 0),
        zmp=[(0.0, X, Y)], theta0=theta0, phi0=phi0, theta_dot0=theta_dot0, phi_dot0=phi_dot0,
    )
    w = np.sqrt(G / z)
    x = X + (x0 - X) * np.cosh(w * r.t) + vx0 / w * np.sinh(w * r.t)
    y = Y + (y0 - Y) * np.cosh(w * r.t) + vy0 / w * np.sinh(w * r.t)
    assert len(r.t) == 301
    assert np.max(np.abs(r.x - x)) < 1e-9
    assert np.max(np.abs(r.y - y)) < 1e-9


def zmp_residual(body, r, model, dt):
    """ZMP from (z, θ, φ) samples by central differences, eq. (1)-(2) with (6) and the
    model's angular velocity; largest difference from the reference, m."""
    z, th, ph = r.z, r.theta, r.phi
    x, y = z * np.tan(th) * np.cos(ph), z * np.tan(th) * np.sin(ph)
    d = lambda a: np.gradient(a, dt)
    ax, ay, az = d(d(x)), d(d(y)), d(d(z))
    thd, phd = d(th), d(np.unwrap(ph))
    w = np.stack([-thd * np.sin(ph), thd * np.cos(ph), phd], axis=1)
    if model == "twist_free":
        u = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=1)
        w = w - phd[:, None] * u
    wd = np.gradient(w, dt, axis=0)
    inertia = body.inertia
    ldot = wd @ inertia.T + np.cross(w, w @ inertia.T)
    m = body.mass
    X = x - (z * ax + ldot[:, 1] / m) / (az + G)
    Y = y - (z * ay - ldot[:, 0] / m) / (az + G)
    k = slice(3, -3)
    return max(np.max(np.abs(X[k] - r.zmp_x[k])), np.max(np.abs(Y[k] - r.zmp_y[k])))


@pytest.mark.parametrize("model", ["twist_free", "paper"])
@pytest.mark.parametrize("which", ["sym", "unsym"])
def test_zmp_recomputed_from_samples(model, which, request):
    body = request.getfixturevalue(which)
    r = ezr.support_phase(
        body, duration=0.4, dt=0.001, z_start=(0.76, 0, 0), z_end=(0.80, 0.3, -2.0),
        zmp=[(0.0, 0.02, 0.03), (0.2, 0.05, -0.01), (0.4, 0.0, 0.02)],
        theta0=0.15, phi0=0.6, theta_dot0=0.2, phi_dot0=-1.0, angular_velocity=model,
        polygon=(-0.3, 0.3, -0.2, 0.2),
    )
    res = zmp_residual(body, r, model, 0.001)
    assert res < 1e-3
    # The angular-momentum terms are really in there: a point-mass recomputation misses.
    pm = ezr.RigidBody(60.0, np.zeros((3, 3)))
    assert zmp_residual(pm, r, model, 0.001) > 5 * max(res, 1e-4)


@pytest.mark.parametrize("model", ["twist_free", "paper"])
def test_vertical_jump_at_the_pole(unsym, model):
    r = ezr.support_phase(
        unsym, duration=0.5, dt=0.001, z_start=(0.74, 0, 0), z_end=(0.80, 0.59, -G),
        zmp=[(0.0, 0.0, 0.0)], theta0=0.0, phi0=0.0, angular_velocity=model,
    )
    assert np.all(r.theta == 0.0) and np.all(r.x == 0.0) and np.all(r.y == 0.0)
    assert np.all(np.isfinite(r.z)) and np.all(r.grf_z >= -1e-9)
    j = ezr.plan_jump(unsym, angular_velocity=model)
    assert np.all(np.isfinite(j.com)) and np.max(np.abs(j.com[:, :2])) == 0.0


def test_jump_flights_and_grf(unsym):
    j = ezr.plan_jump(unsym)
    flight = j.phase == ezr.FLIGHT
    edges = np.flatnonzero(np.diff(flight.astype(int)))
    starts, ends = edges[::2] + 1, edges[1::2] + 1
    assert len(starts) == 5
    np.testing.assert_allclose(j.t[ends] - j.t[starts], 0.12, atol=1e-9)
    assert np.all(j.grf_z[flight] == 0.0) and np.all(j.support_foot[flight] == ezr.NO_FOOT)
    # Apex from the lift-off speed v = g T_f / 2: v²/(2g) above lift-off.
    v = G * 0.12 / 2
    for a, b in zip(starts, ends):
        apex = j.com[a:b, 2].max() - j.com[a, 2]
        assert abs(apex - v * v / (2 * G)) < G * 0.0005**2
    # Expected vertical GRF is m(z̈+g) in support: check against the CoM acceleration.
    sup = ~flight
    np.testing.assert_allclose(j.grf_z[sup], unsym.mass * (j.com_acceleration[sup, 2] + G), atol=1e-9)


def test_run_is_periodic_and_its_zmp_stays_in_the_sole(unsym):
    r = ezr.plan_run(unsym, strides=12)
    rep = r.report
    assert rep["liftoff_position_error_m"] < 1e-6 and rep["touchdown_velocity_error_mps"] < 1e-6
    sup = r.phase == ezr.SUPPORT
    x0, x1, y0, y1 = ezr.default_sole()
    zx, zy = r.zmp[sup, 0], r.zmp[sup, 1]
    left = r.support_foot[sup] == ezr.LEFT
    assert np.all((zx >= x0) & (zx <= x1))
    assert np.all(np.where(left, (zy >= -y1) & (zy <= -y0), (zy >= y0) & (zy <= y1)))
    # Average speed = stride / (support + flight).
    speed = (r.com[-1, 0] - r.com[0, 0]) / r.t[-1]
    assert abs(speed - 0.30 / 0.28) < 1e-6
    assert abs(rep["speed_mps"] - 0.30 / 0.28) < 1e-12


def _landing_shares(traj, g):
    """The planned ground force in the first support tick after each flight, as a share of
    the weight, recomputed from the planned CoM velocity (finite differences), not from
    the plan's own ``grf_z``."""
    sf = np.asarray(traj.support_foot)
    vz = np.asarray(traj.com_velocity)[:, 2]
    dt = float(traj.t[1] - traj.t[0])
    starts = [k for k in range(1, len(sf) - 1) if sf[k - 1] < 0 <= sf[k]]
    return [((vz[k + 1] - vz[k]) / dt + g) / g for k in starts]


def test_the_hop_lands_with_the_weight_carried_and_the_paper_jump_in_free_fall():
    g = 9.81
    body = ezr.RigidBody(60.0, [[3.0, 0, 0], [0, 3.0, 0], [0, 0, 0.5]], g)
    for plan, default in [(ezr.plan_hop, 1.0), (ezr.plan_jump, 0.0)]:
        shares = _landing_shares(plan(body), g)
        assert len(shares) >= 5
        assert np.allclose(shares, default, atol=0.05), (plan.__name__, shares)
        half = _landing_shares(plan(body, landing_load=0.5), g)
        assert np.allclose(half, 0.5, atol=0.05), (plan.__name__, half)
        with pytest.raises(ezr.EzrError, match="landing_load"):
            plan(body, landing_load=1.5)
