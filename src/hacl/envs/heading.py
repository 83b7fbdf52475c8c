"""Heading hold: the commanded turn rate closes a loop on the robot's heading (legged_gym's heading command).

Without it a policy asked for ``wz = 0`` turns at whatever small rate its tracking error leaves, and at
4 m/s a 0.1 rad/s error is metres of sideways drift over a few seconds. With ``gain > 0`` each env keeps
a target heading that turns at the commanded rate, and the turn rate the policy sees and is rewarded on
is ``wz + clip(gain * wrap(target - yaw), -limit, limit)``: a straight command runs straight, a turn
command turns by the commanded angle on average. The curriculum still gives and judges the cell's
command; this is a controller in front of the policy, the way an operator's joystick would be on the
robot (its heading from the IMU's yaw).
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


def yaw_angle(quat: np.ndarray) -> np.ndarray:
    """(n,) heading (rad, about world z) of (n, 4) quaternions (w, x, y, z)."""
    w, x, y, z = (quat[:, i] for i in range(4))
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def heading_correction(target_heading: np.ndarray, yaw: np.ndarray, gain: float, limit: float) -> np.ndarray:
    """(n,) the turn rate (rad/s) that steers each env towards its target heading, at most ``limit``."""
    return np.clip(gain * wrap_angle(target_heading - yaw), -limit, limit)
