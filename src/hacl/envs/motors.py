"""How much torque a joint's motor gives at its speed: the env's motor model.

- ``"clip"`` (the default): the PD torque is clipped to the joint's published peak torque at every speed, as in
  the paper's Isaac Gym setup and every committed table of this project.
- ``"dc"``: a DC motor's torque-speed line. The torque a motor can give in the direction of its motion falls
  linearly from the stall torque at rest to 0 at the no-load speed, ``tau <= stall (1 - w / w0)``, and against it
  ``tau >= -stall (1 + w / w0)``, both capped at the peak torque; past the no-load speed the line turns negative
  and the motor brakes, as a DC motor's back-EMF does, which also bounds the joint's speed.

The line is applied inside MuJoCo's step, not only clipped at its start: a Go1 calf accelerates by ~10 rad/s in
one 5 ms step at peak torque, so a range set from the speed at the step's start lets a joint driven hard overrun
its no-load speed by half again. Where the PD torque at the step's start lies beyond the line, that actuator is
made, for that step, the line itself (``tau = +-stall - (stall / w0) w``: an affine bias whose velocity term
MuJoCo's implicit integrator treats implicitly), and its PD parameters are put back after the step.

The stall torque and the no-load speed come from the robot's published facts: each joint's peak torque and its
velocity limit, unless the config overrides them per joint kind. No stall torque above the peak is published
for the Go1, the Go2 or the Mini Cheetah, so the stall torque is the peak, as Isaac Lab's DC motor configs of
these robots set ``saturation_effort = effort_limit``; docs/environment.md gives the numbers and sources.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from hacl.errors import HaclError
from hacl.robots.facts import JOINTS_PER_LEG, LEGS, RobotSpec

Envelope = Literal["clip", "dc"]


@dataclass(frozen=True)
class MotorConfig:
    """The joints' motor model (:mod:`hacl.envs.motors`)."""

    envelope: Envelope = "clip"
    """clip: the torque clipped to each joint's peak at every speed (the paper's setup, the committed tables);
    dc: a DC motor's torque-speed envelope, from the stall torque at rest to 0 at the no-load speed."""
    stall_torque: tuple[float, float, float] | None = None
    """(hip, thigh, calf) torque at 0 rad/s (N m) of the dc envelope; None: each joint's published peak torque."""
    no_load_speed: tuple[float, float, float] | None = None
    """(hip, thigh, calf) speed at which the dc envelope's driving torque reaches 0 (rad/s); None: each joint's
    published velocity limit."""

    def __post_init__(self) -> None:
        for name in ("stall_torque", "no_load_speed"):
            values = getattr(self, name)
            if values is None:
                continue
            if len(values) != len(JOINTS_PER_LEG) or not all(_positive(v) for v in values):
                raise HaclError(f"motor.{name} needs 3 positive numbers (hip, thigh, calf), got {values!r}")


def _positive(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def _per_joint(per_kind: tuple[float, float, float]) -> np.ndarray:
    """A (hip, thigh, calf) triple as the 12 joints' values, in joint order (leg by leg)."""
    return np.tile(np.asarray(per_kind, dtype=np.float64), len(LEGS))


@dataclass(frozen=True)
class MotorEnvelope:
    """The 12 joints' DC envelope parameters: peak and stall torque (N m), no-load speed (rad/s)."""

    peak: np.ndarray
    stall: np.ndarray
    no_load: np.ndarray

    @classmethod
    def of(cls, robot: RobotSpec, config: MotorConfig) -> MotorEnvelope:
        peak = np.asarray(robot.torque_limits, dtype=np.float64)
        stall = peak if config.stall_torque is None else _per_joint(config.stall_torque)
        no_load = np.asarray(robot.velocity_limits, dtype=np.float64)
        if config.no_load_speed is not None:
            no_load = _per_joint(config.no_load_speed)
        return cls(peak=peak, stall=stall, no_load=no_load)

    @property
    def slope(self) -> np.ndarray:
        """The line's torque lost per rad/s of speed (N m s / rad): ``stall / w0``."""
        return self.stall / self.no_load

    def bounds(self, joint_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torque range (low, high) each joint's motor can give at its speed ``joint_vel`` (..., 12):
        ``high = stall (1 - w / w0)``, ``low = -stall (1 + w / w0)``, each within +-peak."""
        ratio = joint_vel / self.no_load
        high = np.clip(self.stall * (1.0 - ratio), -self.peak, self.peak)
        low = np.clip(-self.stall * (1.0 + ratio), -self.peak, self.peak)
        return low, high


class ClippedMotors:
    """The default motors: the actuators' static force range (the peak torque), ``nstep`` physics steps at once."""

    def __init__(self, physics) -> None:
        self.physics = physics

    def step(self, nstep: int) -> np.ndarray:
        return self.physics.step(nstep)


class DcMotors:
    """DC motors: each physics step, every actuator whose PD torque lies beyond its motor's line at its joint's
    speed is that line for the step (gain 0, bias ``+-stall``, velocity bias ``-stall / w0``), in each env; the
    PD parameters the env set (its randomised gains) are put back after the step."""

    def __init__(self, physics, model: mujoco.MjModel, envelope: MotorEnvelope) -> None:
        self.physics = physics
        self.envelope = envelope
        self.gainprm = physics.expand("actuator_gainprm")
        self.biasprm = physics.expand("actuator_biasprm")
        self.qpos, self.qvel, self.ctrl = physics.bind("qpos"), physics.bind("qvel"), physics.bind("ctrl")
        joints = model.actuator_trnid[:, 0]
        self.qpos_of, self.qvel_of = model.jnt_qposadr[joints], model.jnt_dofadr[joints]
        """Each actuator's joint's position and velocity addresses (actuator i drives joint i)."""

    def step(self, nstep: int) -> np.ndarray:
        failed = np.zeros(self.physics.num_envs, dtype=bool)
        kp, kv = self.gainprm[..., 0].copy(), -self.biasprm[..., 2].copy()  # the PD the env set
        slope = self.envelope.slope
        for _ in range(nstep):
            q, w = self.qpos[:, self.qpos_of], self.qvel[:, self.qvel_of]
            pd = kp * (self.ctrl - q) - kv * w
            low, high = self.envelope.bounds(w)
            side = np.where(pd > high, 1.0, np.where(pd < low, -1.0, 0.0))
            on_line = side != 0
            self.gainprm[..., 0] = np.where(on_line, 0.0, kp)
            self.biasprm[..., 0] = side * self.envelope.stall
            self.biasprm[..., 1] = np.where(on_line, 0.0, -kp)
            self.biasprm[..., 2] = np.where(on_line, -slope, -kv)
            failed |= self.physics.step(1)
        self.gainprm[..., 0], self.biasprm[..., 0], self.biasprm[..., 1], self.biasprm[..., 2] = kp, 0.0, -kp, -kv
        return failed


def make_motors(config: MotorConfig, physics, model: mujoco.MjModel, robot: RobotSpec) -> ClippedMotors | DcMotors:
    """The motor model the config names, driving ``physics``."""
    if config.envelope == "dc":
        return DcMotors(physics, model, MotorEnvelope.of(robot, config))
    return ClippedMotors(physics)
