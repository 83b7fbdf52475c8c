"""Rewards and terminations as declared terms: a name and a pure function of one control step's data.

The env measures a :class:`StepData` after each control step and evaluates these tables; a term is one
line here, and a reward term's scale is the field of the same name in
:class:`~hacl.envs.rewards.RewardScales` (0 switches it off and it is not computed). The functions
themselves live in :mod:`hacl.envs.rewards`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hacl.envs import rewards as r
from hacl.envs.config import EnvConfig
from hacl.envs.observations import RobotState
from hacl.envs.rewards import RewardScales

TRUNK_CONTACT = 0
"""The trunk's column of ``body_contact``; the four thighs follow it in ``LEGS`` order (``THIGH_CONTACTS``)."""
THIGH_CONTACTS = slice(1, None)

CURRICULUM_TERMS = ("tracking_lin_vel", "tracking_ang_vel")
"""The terms the curriculum is fed (r_lin, r_ang), computed whatever their scale."""


@dataclass(frozen=True)
class StepData:
    """What the terms read after a control step, one row per env (body frame, SI units)."""

    state: RobotState
    commands: np.ndarray
    """(n, 3) commanded vx, vy, wz."""
    actions: np.ndarray
    last_actions: np.ndarray
    last_joint_vel: np.ndarray
    joint_torques: np.ndarray
    """(n, joints) actuator torques of the last physics step (N m)."""
    body_contact: np.ndarray
    """(n, 5) normal force on the trunk and the four thighs (N)."""
    foot_contact: np.ndarray
    """(n, 4) bool: the foot touches the ground."""
    first_contact: np.ndarray
    """(n, 4) bool: the foot touched down this step."""
    feet_air_time: np.ndarray
    """(n, 4) seconds each foot has been in the air, this step included."""
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    dt: float


@dataclass(frozen=True)
class RewardTerm:
    name: str
    value: Callable[[StepData, RewardScales], np.ndarray]


@dataclass(frozen=True)
class TerminationTerm:
    name: str
    ends: Callable[[StepData, EnvConfig], np.ndarray]


REWARD_TERMS = (
    RewardTerm(
        "tracking_lin_vel", lambda d, s: r.tracking_lin_vel(d.commands[:, :2], d.state.lin_vel[:, :2], s.tracking_sigma)
    ),
    RewardTerm(
        "tracking_ang_vel", lambda d, s: r.tracking_ang_vel(d.commands[:, 2], d.state.ang_vel[:, 2], s.tracking_sigma)
    ),
    RewardTerm("tracking_progress", lambda d, s: r.tracking_progress(d.commands[:, :2], d.state.lin_vel[:, :2])),
    RewardTerm("lin_vel_z", lambda d, s: r.lin_vel_z(d.state.lin_vel)),
    RewardTerm("ang_vel_xy", lambda d, s: r.ang_vel_xy(d.state.ang_vel)),
    RewardTerm("orientation", lambda d, s: r.orientation(d.state.gravity)),
    RewardTerm("torques", lambda d, s: r.torques(d.joint_torques)),
    RewardTerm("dof_acc", lambda d, s: r.dof_acc(d.state.joint_vel, d.last_joint_vel, d.dt)),
    RewardTerm("action_rate", lambda d, s: r.action_rate(d.actions, d.last_actions)),
    RewardTerm("collision", lambda d, s: r.collision(d.body_contact)),
    RewardTerm(
        "dof_pos_limits",
        lambda d, s: r.dof_pos_limits(d.state.joint_pos, d.joint_lower, d.joint_upper, s.soft_dof_pos_limit),
    ),
    RewardTerm(
        "feet_air_time",
        lambda d, s: r.feet_air_time(d.first_contact, d.feet_air_time, d.commands[:, :2], s.air_time_target),
    ),
)


def ending_contacts(data: StepData, config: EnvConfig) -> np.ndarray:
    """The body-contact columns whose touch ends an episode: trunk and thighs, or the trunk alone."""
    return data.body_contact if config.thighs_end_episodes else data.body_contact[:, [TRUNK_CONTACT]]


TERMINATION_TERMS = (
    TerminationTerm("fell", lambda d, c: np.any(ending_contacts(d, c) > c.contact_force_threshold, axis=1)),
    TerminationTerm("tipped", lambda d, c: d.state.gravity[:, 2] > -np.cos(c.max_tilt)),
)


def reward_values(data: StepData, scales: RewardScales) -> dict[str, np.ndarray]:
    """The raw value of every switched-on term (and of the curriculum's two, always)."""
    return {
        term.name: term.value(data, scales)
        for term in REWARD_TERMS
        if getattr(scales, term.name) != 0 or term.name in CURRICULUM_TERMS
    }


def weighted_rewards(
    values: dict[str, np.ndarray], scales: RewardScales, dt: float, penalty_factor: float = 1.0
) -> dict[str, np.ndarray]:
    """Per term ``scale x value x dt`` (legged_gym), a penalty's (negative) scale times ``penalty_factor``
    (RMA's curriculum ramps it; 1 otherwise)."""
    out = {}
    for name, value in values.items():
        scale = getattr(scales, name)
        out[name] = (scale * penalty_factor if scale < 0 else scale) * value * dt
    return out


def terminations(data: StepData, config: EnvConfig) -> dict[str, np.ndarray]:
    """Per termination term, which envs it ends."""
    return {term.name: term.ends(data, config) for term in TERMINATION_TERMS}
