"""How much torque a joint's motor gives at its speed: the env's motor model.

- ``"clip"`` (the default): the PD torque is clipped to the joint's published peak torque at every speed, as in
  the paper's Isaac Gym setup and every committed table of this project.
- ``"dc"``: a DC motor's torque-speed line. The torque a motor can give in the direction of its motion falls
  linearly from the stall torque at rest to 0 at the no-load speed, ``tau <= stall (1 - w / w0)``, and against it
  ``tau >= -stall (1 + w / w0)``, both capped at the peak torque; past the no-load speed the line turns negative
  and the motor brakes, as a DC motor's back-EMF does, which also bounds the joint's speed.

The line is MuJoCo's own DC motor actuator (``dcmotor``), with its position controller: each physics step the
PD torque ``kp (target - q) - kd w`` becomes the voltage that gives it, ``V = (R / K) tau + K w``, clipped to the
supply's ``Vmax``; the motor gives ``(K / R) (V - K w)``, within the peak torque. Below the line that is the PD
torque; at ``+-Vmax`` it is the line itself, with ``stall = K Vmax / R`` and ``w0 = Vmax / K``. It acts at every
physics step's own speed (a Go1 calf gains ~10 rad/s in one 5 ms step at peak torque, so a range set once per
control step would let it overrun its no-load speed by half again), its velocity terms go to MuJoCo's implicit
integrator, and it runs inside one engine call on both backends (MuJoCo Warp has the same actuator).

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
class EnvelopeWords:
    """What a motor model is, for the two readers of a policy: an evaluation's reader and a robot-side user."""

    plain: str
    """In words, for ``hacl eval``'s report."""
    formula: str
    """As the torque a joint gets, for an exported policy's ``policy.json``."""


ENVELOPE_WORDS: dict[Envelope, EnvelopeWords] = {
    "clip": EnvelopeWords("the torque clipped at its peak", "torque clipped to torque_limits at every joint speed"),
    "dc": EnvelopeWords(
        "the DC motors' torque-speed lines",
        "torque within [-stall (1 + w / w0), stall (1 - w / w0)], capped at +-torque_limits",
    ),
}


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

    def bounds(self, joint_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torque range (low, high) each joint's motor can give at its speed ``joint_vel`` (..., 12):
        ``high = stall (1 - w / w0)``, ``low = -stall (1 + w / w0)``, each within +-peak."""
        ratio = joint_vel / self.no_load
        high = np.clip(self.stall * (1.0 - ratio), -self.peak, self.peak)
        low = np.clip(-self.stall * (1.0 + ratio), -self.peak, self.peak)
        return low, high


MOTOR_CONSTANT = 1.0
"""The DC motors' torque constant K (N m / A). Only ``stall`` and ``w0`` are published, and the line depends on K
only through them: K = 1 makes ``Vmax`` the no-load speed and ``R`` the no-load speed over the stall torque."""
DC_KP, DC_KD = 4, 6
"""Columns of a MuJoCo ``dcmotor`` actuator's ``gainprm`` that hold its position controller's kp and kd."""


def as_dc_motors(model_spec: mujoco.MjSpec, robot: RobotSpec, config: MotorConfig) -> None:
    """Make each joint's actuator (one per joint, in joint order) MuJoCo's DC motor on its line, with the robot's
    PD gains as its position controller and its peak torque as its force range."""
    envelope = MotorEnvelope.of(robot, config)
    for actuator, peak, stall, no_load in zip(
        model_spec.actuators, envelope.peak, envelope.stall, envelope.no_load, strict=True
    ):
        voltage = MOTOR_CONSTANT * no_load
        actuator.set_to_dcmotor(
            motorconst=[MOTOR_CONSTANT, 0.0],
            resistance=MOTOR_CONSTANT * voltage / stall,
            controller=[robot.kp, 0.0, robot.kd, 0.0, 0.0, voltage],  # kp, ki, kd, slew, integral cap, Vmax
            saturation=[peak, 0.0, 0.0],
            ctrlspec=mujoco.mjtCtrlInput.mjINPUT_POS,
        )


def set_pd_gains(
    envelope: Envelope, gainprm: np.ndarray, biasprm: np.ndarray, ids: np.ndarray, kp: np.ndarray, kd: np.ndarray
) -> None:
    """Write the envs ``ids``' PD gains (n,) where their actuators hold them: a position servo's gain and bias
    (the clip), a DC motor's controller (dc)."""
    if envelope == "dc":
        gainprm[ids, :, DC_KP] = kp[:, None]
        gainprm[ids, :, DC_KD] = kd[:, None]
        return
    gainprm[ids, :, 0] = kp[:, None]
    biasprm[ids, :, 1] = -kp[:, None]
    biasprm[ids, :, 2] = -kd[:, None]
