"""Type stubs of the compiled module ``ezr._ezr`` (re-exported by ``ezr``)."""

from typing import Literal, Sequence, Any
import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
I8 = npt.NDArray[np.int8]
AngularVelocity = Literal["twist_free", "paper"]
FootName = Literal["right", "left"]

MAX_ZENITH: float
"""Largest zenith angle the planner accepts, rad (π/3)."""

MIN_DT: float
"""Shortest control tick of any plan, s (1e-5)."""
MAX_DT: float
"""Longest control tick of any plan, s (0.1)."""
MAX_DURATION: float
"""Longest plan or simulation, s (600)."""
MAX_SAMPLES: int
"""Most samples of one plan, the initial one included (10**7)."""
MAX_STRIDES: int
"""Most strides of a run, in ``plan_run``, ``simulate`` and the command lines (32)."""
MAX_CYCLES: int
"""Most jumps or hops in ``plan_jump`` and ``plan_hop`` (31)."""
MAX_COMMANDS: int
"""Most commands of a timeline in ``plan_commands`` (64)."""

class EzrError(ValueError):
    """A planner input or state outside its allowed range; the message names the field."""

class RigidBody:
    """The robot as one rigid body.

    mass: kg (> 0). inertia: 3×3 inertia matrix about the CoM, kg·m², support-frame axes;
    off-diagonals are the matrix elements as in URDF (the paper's products of inertia are
    their negatives). Must be symmetric positive definite and satisfy the triangle
    inequalities; an all-zero matrix gives a point mass. gravity: m/s² (> 0).
    """

    def __init__(self, mass: float, inertia: npt.ArrayLike, gravity: float = 9.81) -> None: ...
    @property
    def mass(self) -> float:
        """Mass, kg."""
    @property
    def gravity(self) -> float:
        """Gravity, m/s²."""
    @property
    def inertia(self) -> F64:
        """Inertia matrix about the CoM, kg·m², shape (3, 3)."""

class Trajectory:
    """Planned samples, one row per control tick, t = 0 included.

    ``support_phase`` results carry: t (s); theta, phi (rad), theta_dot, phi_dot (rad/s),
    theta_ddot, phi_ddot (rad/s²); x, y, z (m), x_dot, y_dot, z_dot (m/s): CoM in the support
    frame; zmp_x, zmp_y (m): reference ZMP in the support frame; grf_z (N): expected vertical
    ground reaction force m(z̈+g).

    Gait results (``plan_jump``, ``plan_hop``, ``plan_run``) carry: t (s); phase (int8,
    0 support / 1 flight / 2 stand, double support); phase_index; support_foot (int8, -1 none / 0 left / 1 right);
    com, com_velocity, com_acceleration (N×3, world, m, m/s, m/s²); foot_left, foot_right,
    swing_foot (N×3, world sole centres, m; in flight the swing foot is the one landing
    next); zmp (N×2, support frame, m; 0 in flight as in the paper's plots); zmp_world (N×2,
    m; 0 in flight); heading (rad, the body's planned yaw about world z) and feet_yaw (N×2,
    the soles' planned yaw, rad); theta, phi and rates (0 in flight, about the support
    point in the phase's heading frame); grf_z (N; 0 in flight).
    ``plan_run`` adds ``report``: a dict of the periodicity figures. ``plan_commands``
    adds requested, applied (int8, 0 stand / 1 run / 2 jump / 3 hop), requested_speed,
    applied_speed (m/s), requested_yaw_rate, applied_yaw_rate (rad/s),
    requested_flight_time, applied_flight_time (s), requested_lateral_speed,
    applied_lateral_speed (m/s), limit (int8) and zmp_clamped (int8), and ``report``.
    """

    t: F64
    theta: F64
    phi: F64
    theta_dot: F64
    phi_dot: F64
    theta_ddot: F64
    phi_ddot: F64
    grf_z: F64
    x: F64
    y: F64
    z: F64
    x_dot: F64
    y_dot: F64
    z_dot: F64
    zmp_x: F64
    zmp_y: F64
    phase: I8
    phase_index: F64
    support_foot: I8
    com: F64
    com_velocity: F64
    com_acceleration: F64
    foot_left: F64
    foot_right: F64
    swing_foot: F64
    zmp: F64
    zmp_world: F64
    heading: F64
    feet_yaw: F64
    report: dict[str, Any]
    metrics: dict[str, Any]
    com_ref: F64
    zmp_ref: F64
    zmp_valid: npt.NDArray[np.bool_]
    zmp_ref_valid: npt.NDArray[np.bool_]
    grf: F64
    grf_ref: F64
    base_rpy: F64
    q_ref: F64
    q: F64
    soles: F64
    def keys(self) -> list[str]: ...
    def to_dict(self) -> dict[str, npt.NDArray[Any]]: ...
    def __len__(self) -> int: ...
    def __getattr__(self, name: str) -> Any: ...

def support_phase(
    body: RigidBody,
    *,
    duration: float,
    dt: float,
    z_start: tuple[float, float, float],
    z_end: tuple[float, float, float],
    zmp: npt.ArrayLike,
    theta0: float,
    phi0: float,
    theta_dot0: float = 0.0,
    phi_dot0: float = 0.0,
    angular_velocity: AngularVelocity = "twist_free",
    polygon: tuple[float, float, float, float] | None = None,
) -> Trajectory:
    """Resolve one support phase.

    duration, dt: s (duration a whole number of ticks). z_start, z_end: (position m,
    velocity m/s, acceleration m/s²) of the quintic CoM height above the sole. zmp: up to 8
    knots (t s, x m, y m) in the support frame, t from 0 strictly increasing, interpolated
    linearly and held after the last; each inside ``polygon`` (x_min, x_max, y_min, y_max),
    m, default ``default_sole()``. theta0 (rad, 0 to MAX_ZENITH), phi0 (rad), rates rad/s.
    angular_velocity: "twist_free" (default, bounded at the vertical) or "paper" (eq. 7).
    Caps: duration at most 600 s (MAX_DURATION), dt from 1e-5 to 0.1 s (MIN_DT, MAX_DT), at
    most 1e7 samples (MAX_SAMPLES), checked before anything is allocated. Raises EzrError.
    Releases the GIL while planning.
    """

def plan_jump(
    body: RigidBody,
    *,
    flight_time: float | None = None,
    support_time: float | None = None,
    cycles: int | None = None,
    dt: float | None = None,
    z_stand: float | None = None,
    crouch_depth: float | None = None,
    foot_clearance: float | None = None,
    rest_time: float | None = None,
    push_time: float | None = None,
    support_foot: FootName = "right",
    angular_velocity: AngularVelocity = "twist_free",
) -> Trajectory:
    """The paper's one-legged vertical jumping: crouch, push, then ``cycles`` × (flight,
    support), rising to stand at the end. Defaults: flight_time 0.12 s, support_time 0.75 s,
    cycles 5 (1 to 31), dt 0.001 s (1e-5 to 0.1 s), z_stand 0.80 m, crouch_depth 0.06 m,
    foot_clearance 0.02 m, rest_time 0.35 s, push_time 0.20 s. ZMP reference (0, 0). The
    plan lasts at most 600 s and yields at most 1e7 samples. Raises EzrError."""

def plan_hop(
    body: RigidBody,
    *,
    flight_time: float | None = None,
    support_time: float | None = None,
    cycles: int | None = None,
    dt: float | None = None,
    z_stand: float | None = None,
    crouch_depth: float | None = None,
    foot_clearance: float | None = None,
    support_foot: FootName = "right",
    angular_velocity: AngularVelocity = "twist_free",
) -> Trajectory:
    """Hopping in place: repeated one-legged hops with a short bouncing support. Defaults:
    flight_time 0.12 s, support_time 0.25 s, cycles 8 (1 to 31), dt 0.001 s (1e-5 to
    0.1 s). The plan lasts at most 600 s and yields at most 1e7 samples. Raises EzrError."""

def plan_run(
    body: RigidBody,
    *,
    strides: int | None = None,
    stride_length: float = 0.30,
    flight_time: float = 0.08,
    support_time: float = 0.20,
    foot_height: float = 0.06,
    touchdown_speed: float = 0.3,
    lateral_offset: float = 0.16,
    z_nominal: float = 0.78,
    first_foot: FootName = "right",
    dt: float = 0.001,
    angular_velocity: AngularVelocity = "twist_free",
) -> Trajectory:
    """Periodic running with alternating feet. A stride is one support plus one flight;
    stride_length (m) is the distance between consecutive footholds, lateral_offset (m)
    between the feet's centre lines, foot_height (m) the swing apex, z_nominal (m) the CoM
    height at touchdown and lift-off. strides: 1 to 32 (None: 10); dt: 1e-5 to 0.1 s; the run
    lasts at most 600 s and yields at most 1e7 samples. ``report`` holds the lift-off error
    and the stride-to-stride deviation. Raises EzrError (e.g. when the periodic ZMP leaves
    the sole)."""

GaitName = Literal["stand", "run"]

def plan_commands(
    body: RigidBody,
    commands: Sequence[tuple[float, GaitName] | tuple[float, GaitName, dict[str, float] | None]],
    *,
    dt: float = 0.001,
    duration: float | None = None,
    stance_width: float | None = None,
    stand_height: float | None = None,
    support_time: float | None = None,
    flight_time: float | None = None,
    z_nominal: float | None = None,
    zmp_margin: float | None = None,
    max_speed: float | None = None,
    first_foot: FootName = "right",
    angular_velocity: AngularVelocity = "twist_free",
) -> Trajectory:
    """Commanded gaits planned tick by tick by the gait sequencer, from standing at rest on
    both feet (sole centres at y = ±stance_width/2, CoM stand_height above the origin).

    commands: ``(t, gait)`` or ``(t, gait, params)``, t in s (finite, >= 0, non-decreasing),
    gait "stand"; "run" with params ``{"speed": m/s, "yaw_rate": rad/s, "lateral_speed":
    m/s}`` (speed >= 0, above max_speed, default 3, it runs at max_speed, limit 1; yaw_rate
    default 0, positive to the left, beyond 0.6 rad/s it turns at that, limit 5: each
    running stride turns the heading by yaw_rate times its time; lateral_speed default 0,
    positive to the left, beyond (stance_width - sole width) / (2 (support_time +
    flight_time)) it drifts at that, limit 6: the footholds take a change, by as much per
    stride as keeps the soles apart); "jump" or "hop" with ``{"flight_time": s,
    "count": n}`` (flight_time > 0, above 0.2 s it flies that long, limit 4; from standing,
    on the right foot, then standing again); at most ``MAX_COMMANDS``. Each is given at the
    tick nearest its time and applies from the next phase boundary where it is feasible.
    duration: default 5 s after the last command (and after a jump or hop, its bound).
    Defaults: stance_width 0.16 m, stand_height 0.76 m, support_time 0.20 s, flight_time
    0.08 s, z_nominal 0.78 m, zmp_margin 0.25 (share of the sole's half extent the designed
    ZMP keeps off each edge). Per tick: requested, applied (int8, 0 stand / 1 run / 2 jump
    / 3 hop), requested_speed, applied_speed (m/s), requested_yaw_rate, applied_yaw_rate
    (rad/s), requested_flight_time, applied_flight_time (s), requested_lateral_speed,
    applied_lateral_speed (m/s), limit (int8: 0 none, 1 speed clamped, 2 stop deferred, 3
    no feasible stride, 4 flight time clamped, 5 yaw rate clamped, 6 lateral speed
    clamped), zmp_clamped (int8); heading and feet_yaw (rad). ``report``: strides,
    touchdown/liftoff position (m) and velocity (m/s) errors against the designs,
    zmp_clamped_ticks, ended_at_rest. Raises EzrError naming the command or parameter."""

def default_sole() -> tuple[float, float, float, float]:
    """The default sole (x_min, x_max, y_min, y_max), m: 0.22 m × 0.12 m, centred."""

def check_robot(robot: str | None = None) -> dict[str, Any]:
    """Check a robot for EZR without simulating it (what ``ezr-sim check`` prints).

    robot: a role file (None: the shipped default); ``package://`` URIs are resolved
    through ROS_PACKAGE_PATH and this environment's cmeel.prefix/share (pip's
    example-robot-data). Returns name, mass (kg), com (m, standing, soles at z = 0), inertia
    (3×3 kg·m² about the CoM), leg_length, hip_width, foot_y, z_top, z_bottom, z_stand,
    foot_lift (m), pendulum_inertia (kg·m², standing, about the pitch axis through the
    soles: the servo gains scale with it), joint_margin (rad), similarity {length, time,
    mass, inertia}, posture {joint:
    {angle, limits, margin}} and scenarios {"jump" | "hop" | "run": {gait: {...},
    feasible, reason (None when feasible), ranges {joint: (min, max)} when feasible, joint
    (the joint named, when not)}}. Raises EzrError when the robot cannot be loaded or
    cannot stand.
    """

def robot_inertia(
    robot: str | None, q: dict[str, float]
) -> tuple[float, list[float], list[list[float]]]:
    """(mass kg, CoM m, composite inertia about the CoM kg·m²) of a robot at joint angles
    q (name → rad, others 0), its base link at the world origin with the world's axes."""

def simulate(
    scenario: Literal["jump", "hop", "run", "commands"],
    robot: str | None = None,
    planner: Literal["ezr", "paper", "point_mass", "point-mass", "whole_body", "whole-body"] = "ezr",
    log: str | None = None,
    zmp_gain: float | None = None,
    strides: int | None = None,
    stride_length: float | None = None,
    support_time: float | None = None,
    flight_time: float | None = None,
    torso: Literal["balanced", "upright", "causal"] | None = None,
    commands: Sequence[tuple[float, GaitName] | tuple[float, GaitName, dict[str, float] | None]] | None = None,
    live: bool = False,
) -> Trajectory:
    """Run a scenario in rapier physics with the control block in the loop.

    scenario "commands": a command timeline from standing on both feet, as
    ``plan_commands``'s ``commands`` (None: the shipped example, stand, run at 1.0 m/s, at
    4 s at 1.5 m/s turning left at 0.3 rad/s, at 8 s stop, at 11.5 s jump twice; its speeds
    and flight times scaled by √λ, its yaw rate by 1/√λ for another robot), planned whole
    by the gait sequencer with the robot's bounds (its run shape's speed, 1.07 m/s · √λ,
    and 0.45 m/s² of centripetal acceleration: faster or sharper commands are clamped), or
    with ``live=True`` designed
    as each command reaches the servo at its time (nothing planned ahead; the torso
    balanced tick by tick), as over the real-time loop's gait service; ``metrics`` then adds
    ended_standing (both feet loaded and flat, CoM slower than 0.05 m/s) and commands (per
    command: t, gait, speed, yaw_rate, target_speed and target_yaw_rate (clamped to the
    bounds), measured_speed_mps over its steady strides, from the first within 10 % of the
    target speed to the next command; heading_change_rad (the target yaw rate over those
    strides) and measured_heading_change_rad (the measured CoM path's turn over them);
    lateral_speed, target_lateral_speed (clamped) and measured_lateral_speed_mps (across
    the plan's heading over those strides, which for a drifting run start at the first
    gait cycle within 10 % of the target lateral speed too);
    transition_s to the end of that first stride, or for a stand until the CoM stays below
    0.05 m/s; flights, measured_flight_time_s; the span's zmp_error_rms_m,
    tipping_fraction, com_error_rms_m; None where never reached).

    robot: a role file (TOML naming the URDF), default the shipped ezr_biped. planner: "ezr"
    (twist-free angular velocity), "paper" (the paper's eq. 7), "point_mass" (the baseline
    ignoring the angular-momentum rate) or "whole_body" (the point mass's CoM with the ZMP
    of the planned whole-body motion). log: write an MCAP
    file there, created before the run (the real-time loop's topics /ezr/rt/sensors,
    /ezr/rt/command, /ezr/rt/plan, /ezr/rt/status, plus /ezr/truth: what the simulation
    measured). zmp_gain: the ZMP
    stabilizer's gain, 0 to 1 (None: the default 0.2; with 0 a vertical jump stays on the
    pole, where EZR and the point-mass baseline coincide). strides (1 to 32), stride_length
    (m), support_time and flight_time (s) shape the run (None: the shipped robot's 10, 0.30,
    0.20, 0.08, scaled to the robot by dynamic similarity: see check_robot); given
    for another scenario, EzrError. The run lasts at most 600 s (strides × (support_time +
    flight_time), checked before anything is simulated). planner "point-mass" is accepted
    too, as on the command line. torso: "balanced" (roll and pitch turned so that the
    planned whole-body motion has no angular momentum in them, from the whole plan),
    "upright", "causal" (balanced tick by tick from the motion so far, as live commands
    allow), or None (the
    default: balanced for every scenario, a run's about the legs' mean momentum over a
    gait cycle). Per-tick
    arrays: t (s);
    phase, support_foot (planned); com_ref, com (N×3, m); zmp_ref, zmp (N×2, world, m; 0 where
    undefined) with zmp_ref_valid, zmp_valid ("planned": the plan before any feedback
    moved it); zmp_cmd (N×2, planned plus the ZMP stabilizer's correction), com_cmd (N×3,
    the CoM target given to the IK); feet_ref (N×2×3, planned sole centres, m); foothold (N×3, the plan's stance sole centre, m, 0 in
    flight); grf (N×2, N, [left, right]); grf_ref (N, N);
    base_rpy (N×3, rad); q_ref, q (N×nq, rad); soles (N×2×3, m); sole_yaw (N×2, rad);
    angular_momentum (N×3, the simulated whole body's about its CoM, kg·m²/s).
    ``metrics``: fell, flights,
    flights_planned, flight_durations_s, flight_time_error_max_s (None when the detected and
    planned flight counts differ), zmp_inside_fraction (information only: a centre of
    pressure of contact forces is always inside the contact hull),
    torso_roll_peak_deg, torso_pitch_peak_deg, backward_drift_per_jump_m,
    lateral_drift_per_jump_m, speed_mps (the measured CoM's mean horizontal speed from the
    first measured lift-off to the last, m/s; None with fewer than two flights), duration_s,
    stop_reason, ik_budget_exhausted (control ticks
    whose IK ran out of its per-tick budget and commanded its best posture); tracking:
    support_samples (loaded support samples, vertical force >= 20 % of the weight),
    zmp_error_rms_m, zmp_error_max_m (|measured - planned| ZMP over them), tipping_fraction
    (share of them with the measured ZMP within 10 mm of the stance sole's edge),
    com_error_rms_m, com_error_max_m (3-D, every tick), touchdowns (list of {planned_t,
    foot, measured_t, placement_error_m, peak_force_bw, planned_peak_force_bw}: the
    landing foot's largest vertical force from its touchdown to the support phase's end,
    measured and planned, in body weights), touchdowns_missed,
    touchdown_placement_error_max_m, touchdown_time_error_max_s,
    touchdown_peak_force_max_bw (None where nothing was measured). Raises EzrError. Releases the GIL.
    """
