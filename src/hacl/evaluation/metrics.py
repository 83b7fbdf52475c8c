"""The paper's evaluation metrics (section IV.C) as pure functions of recorded trajectories.

Arrays are (steps, envs[, ...]); ``mask`` (steps, envs) marks the steps that count (the steady part of
an episode, before any failure).

- Cost of transport (eq. 16): ``CoT = sum_t sum_j max(tau_j qdot_j, 0) dt / (m g distance)``, with the
  *positive* mechanical power (negative joint work is not recovered by the Go1's motors), joint torques
  and velocities sampled at the control rate, ``m`` the robot's total mass including any added payload
  and ``distance`` the horizontal path length of the trunk.
- Stability score (eq. 17), higher is better and bounded in [0, 1]: ``S = (1/N) sum_i s(i)`` over *every*
  step ``i`` of the scored window, with ``s(i) = exp(-sum_k W_k p_k(i))`` while the robot is up and
  ``s(i) = 0`` from the step it failed on, so a fall costs the rest of the episode. ``p_k >= 0`` are the
  stability penalties below (the terms eq. 17 lists) with the fixed weights of :class:`StabilityWeights`:
  ``S = 1`` is an episode that stayed up, level and calm throughout, ``S = 0`` one that fell at once.
  The paper's S is another scale (HACL ~2000); only its direction is common.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hacl.envs import rewards as terms
from hacl.envs.terms import THIGH_CONTACTS, TRUNK_CONTACT
from hacl.robots import LEGS

GRAVITY = 9.81


@dataclass(frozen=True)
class StabilityWeights:
    """W_k of eq. 17 (legged_gym magnitudes where it has the term), one per stability penalty."""

    orientation: float = 5.0
    """Tilt: |horizontal gravity in the body frame|^2."""
    base_height: float = 30.0
    """(trunk height above ground - standing height)^2, m^2."""
    ang_vel_xy: float = 0.05
    """Roll and pitch rate^2, (rad/s)^2."""
    lin_vel_z: float = 2.0
    """Vertical velocity^2, (m/s)^2."""
    dof_pos_limits: float = 10.0
    """rad past the middle 90 % of each joint's range."""
    dof_vel_limits: float = 1.0
    """rad/s past each joint's velocity limit."""
    dof_vel: float = 1e-4
    """Joint velocity^2, (rad/s)^2."""
    collision: float = 1.0
    """Trunk and thigh contacts with the ground (count). The models only collide with the ground, so this is
    the collision term of legged_gym: the paper's "self-collision" has no other meaning here."""
    torque_limits: float = 0.1
    """N m past 90 % of each joint's torque limit."""


def positive_power(joint_torques: np.ndarray, joint_vel: np.ndarray) -> np.ndarray:
    """``sum_j max(tau_j qdot_j, 0)`` (W) over the last axis of (..., joints) arrays."""
    return np.sum(np.clip(joint_torques * joint_vel, 0.0, None), axis=-1)


MIN_COT_DISTANCE = 0.1
"""m: below this a robot has not travelled and its CoT is undefined (NaN), e.g. standing or turning on the spot."""


def cost_of_transport(
    power: np.ndarray, dt: float, mass: np.ndarray, distance: np.ndarray, mask: np.ndarray
) -> np.ndarray:
    """Per env: positive mechanical energy over the masked steps / (m g distance)."""
    energy = np.sum(np.where(mask, power, 0.0), axis=0) * dt
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(distance >= MIN_COT_DISTANCE, energy / (mass * GRAVITY * distance), np.nan)


def stability_penalties(
    gravity: np.ndarray,
    height: np.ndarray,
    lin_vel: np.ndarray,
    ang_vel: np.ndarray,
    joint_pos: np.ndarray,
    joint_vel: np.ndarray,
    joint_torques: np.ndarray,
    body_contacts: np.ndarray,
    robot,
) -> dict[str, np.ndarray]:
    """The p_k of eq. 17 for one step of every env (n,), from body-frame state and the robot's limits."""
    ranges = np.asarray(robot.joint_ranges)
    return {
        "orientation": terms.orientation(gravity),
        "base_height": terms.base_height(height, robot.standing_height),
        "ang_vel_xy": terms.ang_vel_xy(ang_vel),
        "lin_vel_z": terms.lin_vel_z(lin_vel),
        "dof_pos_limits": terms.dof_pos_limits(joint_pos, ranges[:, 0], ranges[:, 1], 0.9),
        "dof_vel_limits": terms.dof_vel_limits(joint_vel, np.asarray(robot.velocity_limits)),
        "dof_vel": terms.dof_vel(joint_vel),
        "collision": terms.collision(body_contacts),
        "torque_limits": terms.torque_limits(joint_torques, np.asarray(robot.torque_limits)),
    }


def stability_score(
    penalties: dict[str, np.ndarray],
    alive: np.ndarray,
    window: np.ndarray,
    weights: StabilityWeights = StabilityWeights(),
) -> np.ndarray:
    """Per env: ``(1/N) sum_i alive(i) exp(-sum_k W_k p_k(i))`` over the N steps of ``window`` (NaN if N = 0).

    ``alive`` and ``window`` are (steps, envs) masks: the episode has not failed yet; the step is scored.
    """
    weighted = sum(getattr(weights, name) * value for name, value in penalties.items())
    per_step = np.where(alive, np.exp(-weighted), 0.0)
    count = window.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(count > 0, np.sum(np.where(window, per_step, 0.0), axis=0) / count, np.nan)


def masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Per env: mean of (steps, envs) values over the masked steps (NaN where none)."""
    count = mask.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(count > 0, np.sum(np.where(mask, values, 0.0), axis=0) / count, np.nan)


def weights_table(weights: StabilityWeights = StabilityWeights()) -> dict[str, float]:
    """The weights as plain data, written beside every S."""
    return dataclasses.asdict(weights)


FAILURE_CAUSES = ("trunk", "front thigh", "rear thigh", "tipped", "nan_actions", "blown_up")
"""What ended a failed episode, in the order a step that ends for several reasons is named by."""


def failure_causes(terminations: dict[str, np.ndarray], body_contact: np.ndarray, threshold: float) -> np.ndarray:
    """(n,) index into FAILURE_CAUSES of what ended each env this step (-1: nothing did). A fall (``fell``) is
    named by the body that touched: the trunk, a front thigh or a rear thigh (``body_contact``: trunk, then the
    thighs in ``LEGS`` order), which tells a sagging rear from a nose-dive."""
    touched = body_contact > threshold
    front = np.array([leg.startswith("F") for leg in LEGS])
    fell = terminations["fell"]
    named = (
        fell & touched[:, TRUNK_CONTACT],
        fell & touched[:, THIGH_CONTACTS][:, front].any(axis=1),
        fell & touched[:, THIGH_CONTACTS][:, ~front].any(axis=1),
        terminations["tipped"],
        terminations["nan_actions"],
        terminations["blown_up"],
    )
    stacked = np.stack(named)
    return np.where(stacked.any(axis=0), np.argmax(stacked, axis=0), -1)
