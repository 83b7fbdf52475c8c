"""Reward terms as small pure functions of batched arrays (one value per env).

Terms and scales follow legged_gym and walk-these-ways. Each term returns its raw
value; the env multiplies it by its scale and by the control period ``dt`` (as legged_gym does) and
sums. Penalties return non-negative values and get negative scales.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RewardScales:
    """Scales of the reward terms (legged_gym / walk-these-ways defaults); 0 switches a term off."""

    tracking_lin_vel: float = 1.0
    """exp(-|v_cmd_xy - v_xy|^2 / sigma): the planar velocity tracked (r_lin)."""
    tracking_ang_vel: float = 0.5
    """exp(-(w_cmd - w_z)^2 / sigma): the turn rate tracked (r_ang)."""
    lin_vel_z: float = -2.0
    """The trunk's vertical velocity squared."""
    ang_vel_xy: float = -0.05
    """The trunk's roll and pitch rates squared."""
    orientation: float = -5.0
    """The trunk's tilt: projected gravity's horizontal part squared."""
    torques: float = -1e-4
    """Joint torques squared."""
    dof_acc: float = -2.5e-7
    """Joint accelerations squared."""
    action_rate: float = -0.01
    """Change of the action between policy steps, squared."""
    collision: float = -1.0
    """Non-foot bodies (trunk, thighs) touching the ground, counted."""
    dof_pos_limits: float = -10.0
    """How far joints go beyond soft_dof_pos_limit of their range."""
    feet_air_time: float = 1.0
    """Each foot's air time beyond air_time_target, paid at touch-down while the command moves."""
    tracking_progress: float | None = 0.0
    """Not in the paper (0): pays the share of the commanded speed reached along its direction, so that a
    policy short of a fast command by more than the kernel's width still gains by running (docs/training.md).
    None: the robot's ``RobotSpec.tracking_progress`` (the cpu preset; 1.0 for the Go1 only)."""
    tracking_sigma: float = 0.25
    """sigma of the tracking kernels exp(-error^2 / sigma) (legged_gym's 0.25)."""
    air_time_target: float = 0.5
    """Air time (s) that the feet_air_time term rewards beyond (legged_gym: 0.5)."""
    soft_dof_pos_limit: float = 0.9
    """Share of each joint's range inside which dof_pos_limits does not penalise (legged_gym: 0.9)."""


def tracking_lin_vel(command_xy: np.ndarray, base_lin_vel_xy: np.ndarray, sigma: float) -> np.ndarray:
    """``exp(-|v_cmd_xy - v_xy|^2 / sigma)``, in the body frame: the ``r_lin`` of the curriculum."""
    return np.exp(-np.sum((command_xy - base_lin_vel_xy) ** 2, axis=1) / sigma)


def tracking_ang_vel(command_wz: np.ndarray, base_ang_vel_z: np.ndarray, sigma: float) -> np.ndarray:
    """``exp(-(w_cmd - w_z)^2 / sigma)``: the ``r_ang`` of the curriculum."""
    return np.exp(-((command_wz - base_ang_vel_z) ** 2) / sigma)


MOVING_COMMAND = 0.1
"""Planar command speed (m/s) up to which a command counts as standing (legged_gym's air-time threshold)."""


def is_moving(command_xy: np.ndarray) -> np.ndarray:
    """Per env, whether the planar command asks to move (faster than :data:`MOVING_COMMAND`)."""
    return np.linalg.norm(command_xy, axis=1) > MOVING_COMMAND


def tracking_progress(command_xy: np.ndarray, base_lin_vel_xy: np.ndarray) -> np.ndarray:
    """``clip(v . c / |c|^2, 0, 1)``: the share of the commanded planar speed reached along the command's
    direction; linear, so it keeps paying where ``exp(-err^2 / sigma)`` is flat at ~0; 0 for standing commands."""
    speed_sq = np.sum(command_xy**2, axis=1)
    moving = is_moving(command_xy)
    share = np.sum(command_xy * base_lin_vel_xy, axis=1) / np.where(moving, speed_sq, 1.0)
    return np.where(moving, np.clip(share, 0.0, 1.0), 0.0)


def lin_vel_z(base_lin_vel: np.ndarray) -> np.ndarray:
    """Vertical base velocity squared."""
    return base_lin_vel[:, 2] ** 2


def ang_vel_xy(base_ang_vel: np.ndarray) -> np.ndarray:
    """Roll and pitch rates squared."""
    return np.sum(base_ang_vel[:, :2] ** 2, axis=1)


def orientation(projected_gravity: np.ndarray) -> np.ndarray:
    """Tilt: the horizontal part of gravity in the body frame, squared (0 when level)."""
    return np.sum(projected_gravity[:, :2] ** 2, axis=1)


def torques(joint_torques: np.ndarray) -> np.ndarray:
    return np.sum(joint_torques**2, axis=1)


def dof_acc(joint_vel: np.ndarray, last_joint_vel: np.ndarray, dt: float) -> np.ndarray:
    return np.sum(((joint_vel - last_joint_vel) / dt) ** 2, axis=1)


def action_rate(action: np.ndarray, last_action: np.ndarray) -> np.ndarray:
    return np.sum((action - last_action) ** 2, axis=1)


def collision(body_contact_forces: np.ndarray, threshold: float = 0.1) -> np.ndarray:
    """Number of non-foot bodies (trunk, thighs) touching the ground."""
    return np.sum(body_contact_forces > threshold, axis=1).astype(np.float64)


def dof_pos_limits(joint_pos: np.ndarray, lower: np.ndarray, upper: np.ndarray, soft: float) -> np.ndarray:
    """How far joints go past the soft limits (the middle ``soft`` share of each range)."""
    middle, half = 0.5 * (lower + upper), 0.5 * (upper - lower) * soft
    below = np.clip((middle - half) - joint_pos, 0.0, None)
    above = np.clip(joint_pos - (middle + half), 0.0, None)
    return np.sum(below + above, axis=1)


def feet_air_time(first_contact: np.ndarray, air_time: np.ndarray, command_xy: np.ndarray, target: float) -> np.ndarray:
    """legged_gym's air-time term: at touch-down, reward ``air_time - target``; nothing when standing still."""
    reward = np.sum((air_time - target) * first_contact, axis=1)
    return reward * is_moving(command_xy)


def base_height(height: np.ndarray, target: float) -> np.ndarray:
    """Squared deviation of the trunk's height above the ground from its standing height."""
    return (height - target) ** 2


def dof_vel(joint_vel: np.ndarray) -> np.ndarray:
    """Joint velocities squared."""
    return np.sum(joint_vel**2, axis=1)


def dof_vel_limits(joint_vel: np.ndarray, limits: np.ndarray, soft: float = 1.0) -> np.ndarray:
    """How far joint speeds go past ``soft`` x their limits (rad/s)."""
    return np.sum(np.clip(np.abs(joint_vel) - soft * limits, 0.0, None), axis=1)


def torque_limits(joint_torques: np.ndarray, limits: np.ndarray, soft: float = 0.9) -> np.ndarray:
    """How far joint torques go past ``soft`` x their limits (N m); the servos clamp at the limit itself."""
    return np.sum(np.clip(np.abs(joint_torques) - soft * limits, 0.0, None), axis=1)
