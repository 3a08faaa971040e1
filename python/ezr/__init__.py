"""EZR: Eulerian ZMP Resolution for bipedal running and jumping.

Plans CoM and foot trajectories tick by tick (1 kHz by default) with the angular-momentum
rate about the CoM from Euler's equations for an unsymmetrical body. SI units; world frame
x forward, y left, z up; support frame: world axes at the stance sole centre.

Every planner error is raised as :class:`EzrError`, a :class:`ValueError` whose message
names the field and its allowed range. Caps of every plan and simulation: ``MIN_DT`` to
``MAX_DT`` per tick, ``MAX_DURATION`` seconds, ``MAX_SAMPLES`` samples, ``MAX_STRIDES``
strides and ``MAX_CYCLES`` jumps.
"""

from ._ezr import (
    MAX_COMMANDS,
    MAX_CYCLES,
    MAX_DT,
    MAX_DURATION,
    MAX_SAMPLES,
    MAX_STRIDES,
    MAX_ZENITH,
    MIN_DT,
    EzrError,
    RigidBody,
    Trajectory,
    check_robot,
    default_sole,
    plan_commands,
    plan_hop,
    plan_jump,
    plan_run,
    robot_inertia,
    simulate,
    support_phase,
)

#: ``Trajectory.phase`` value of a support sample.
SUPPORT = 0
#: ``Trajectory.phase`` value of a flight sample.
FLIGHT = 1
#: ``Trajectory.phase`` value of a stand sample (double support).
STAND = 2
#: ``Trajectory.support_foot`` values.
NO_FOOT, LEFT, RIGHT = -1, 0, 1

__all__ = [
    "MAX_COMMANDS",
    "MAX_CYCLES",
    "MAX_DT",
    "MAX_DURATION",
    "MAX_SAMPLES",
    "MAX_STRIDES",
    "MAX_ZENITH",
    "MIN_DT",
    "EzrError",
    "RigidBody",
    "Trajectory",
    "check_robot",
    "default_sole",
    "plan_hop",
    "plan_jump",
    "plan_run",
    "plan_commands",
    "support_phase",
    "simulate",
    "robot_inertia",
    "SUPPORT",
    "FLIGHT",
    "STAND",
    "NO_FOOT",
    "LEFT",
    "RIGHT",
]
