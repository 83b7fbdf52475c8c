"""Domain randomisation: per-env physical parameters drawn from ranges at every reset.

Each parameter is written into a per-env model field of the batch (``Batch.expand``) so that it really
reaches the physics, and the same values form the privileged observation of the teacher:

| parameter        | model field                                    | default range (walk-these-ways-like) |
| ---------------- | ---------------------------------------------- | ------------------------------------ |
| friction         | feet ``geom_friction`` (x terrain factor)      | 0.5 .. 1.25                          |
| restitution      | feet ``geom_solref`` damping ratio = 1 - e      | 0 .. 0.5                             |
| added mass       | trunk ``body_mass``                            | -1 .. 3 kg x robot mass / Go1's      |
| COM offset       | trunk ``body_ipos``                            | +-0.05 m per axis                    |
| motor strength   | ``actuator_gainprm`` / ``biasprm`` scale        | 0.9 .. 1.1                           |
| Kp, Kd factors   | ``actuator_gainprm`` / ``biasprm``             | 0.9 .. 1.1 each                      |
| action latency   | control steps the targets are held back        | 0 .. 1                               |
| joint friction   | leg joints' ``dof_frictionloss`` scale          | off; the motor recipe 0.9 .. 1.1     |
| joint armature   | leg joints' ``dof_armature`` scale              | off; the motor recipe 1.0 .. 1.05    |

MuJoCo has no restitution coefficient: a soft contact's bounce comes from its damping ratio, so
restitution ``e`` is mapped to the ratio ``1 - e`` (floored at 0.1). Observation noise and pushes are
in the env config. With ``enabled=False`` every env gets the nominal values (the range midpoints for
nothing: friction 1, restitution 0, no added mass, no offsets, factors 1, latency 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.errors import HaclError
from hacl.robots import ROBOTS

GO1_MASS = ROBOTS["go1"].total_mass
"""The mass the anchors' added-mass range is for (kg)."""

PRIVILEGED_PARAMETERS = (
    "friction",
    "restitution",
    "added_mass",
    "com_x",
    "com_y",
    "com_z",
    "motor_strength",
    "kp_factor",
    "kd_factor",
    "latency",
)
COLUMN = {name: i for i, name in enumerate(PRIVILEGED_PARAMETERS)}
"""Column of each parameter in the (n, len(PRIVILEGED_PARAMETERS)) parameter array."""
JOINT_PARAMETERS = {"joint_friction": "dof_frictionloss", "joint_armature": "dof_armature"}
"""The leg joints' parameters an env has only where their ``RandomizationConfig`` range is set, each a factor on
the model field it names: columns after :data:`PRIVILEGED_PARAMETERS`, in this order, and drawn last in this order,
so that a draw's other parameters stay those it gives without them."""
COM_OFFSET = slice(COLUMN["com_x"], COLUMN["com_z"] + 1)
"""The three COM-offset columns (x, y, z)."""


@dataclass(frozen=True)
class RandomizationConfig:
    """Domain randomisation, drawn per env at each reset (ranges are (low, high), uniform)."""

    enabled: bool = True
    """False: every env keeps the nominal model (evaluation of the nominal robot)."""
    friction: tuple[float, float] = (0.5, 1.25)
    """Ground friction coefficient."""
    restitution: tuple[float, float] = (0.0, 0.5)
    """Bounce of the feet, mapped to their contacts' damping ratio 1 - e (MuJoCo has no restitution)."""
    added_mass: tuple[float, float] = (-1.0, 3.0)
    """kg added to the trunk of a robot as heavy as the Go1 (walk-these-ways' range); see mass_relative."""
    mass_relative: bool = True
    """Scale added_mass by the robot's total mass over the Go1's (12.74 kg), so that every robot carries
    the same share of its mass (the Mini Cheetah -0.65 .. 1.94 kg, the Go2 -1.19 .. 3.58 kg); False: the
    same kg on every robot (the transfer check's 5 kg payload)."""
    com_offset: float = 0.05
    """Largest shift of the trunk's COM per axis (m)."""
    motor_strength: tuple[float, float] = (0.9, 1.1)
    """Factor on every joint's torque."""
    kp_factor: tuple[float, float] = (0.9, 1.1)
    """Factor on the PD's stiffness kp."""
    kd_factor: tuple[float, float] = (0.9, 1.1)
    """Factor on the PD's damping kd."""
    max_latency_steps: int = 1
    """Largest action delay, in control steps (20 ms each)."""
    min_latency_steps: int = 0
    """Smallest action delay (raised above the training range by the sim-to-sim transfer check)."""
    joint_friction: tuple[float, float] | None = None
    """Factor on every leg joint's dry friction (the model's 0.2 N m), drawn per episode and observed by the
    teacher; None: the model's, unobserved (the paper's setup as run here, and every committed table). The motor
    recipe draws it from (0.9, 1.1), mujoco_playground's Go1 range (``locomotion/go1/randomize.py``)."""
    joint_armature: tuple[float, float] | None = None
    """Factor on every leg joint's armature (the rotor's inertia reflected through the gearbox: 0.01 kg m^2 for the
    Go1 and the Go2), drawn per episode and observed by the teacher; None: the model's, unobserved. The motor recipe
    draws it from (1.0, 1.05), mujoco_playground's Go1 range (the same file)."""

    def __post_init__(self) -> None:
        for name in ("friction", "restitution", "added_mass", "motor_strength", "kp_factor", "kd_factor"):
            low, high = getattr(self, name)
            if low > high:
                raise HaclError(f"randomization.{name}: low {low} exceeds high {high}")
        if self.friction[0] <= 0 or self.motor_strength[0] <= 0 or self.kp_factor[0] <= 0:
            raise HaclError("randomization: friction, motor_strength and kp_factor must stay positive")
        if not (self.restitution[0] >= 0 and self.restitution[1] <= 1):
            raise HaclError("randomization.restitution must lie in [0, 1]")
        for name in JOINT_PARAMETERS:
            span = getattr(self, name)
            if span is not None and not 0 <= span[0] <= span[1]:
                raise HaclError(f"randomization.{name} needs 0 <= low <= high, got {span}")
        if not 0 <= self.min_latency_steps <= self.max_latency_steps or self.com_offset < 0:
            raise HaclError("randomization: need 0 <= min_latency_steps <= max_latency_steps and com_offset >= 0")


def parameter_names(config: RandomizationConfig) -> tuple[str, ...]:
    """The columns of this config's parameter array: :data:`PRIVILEGED_PARAMETERS`, then each of
    :data:`JOINT_PARAMETERS` that is randomised."""
    return (*PRIVILEGED_PARAMETERS, *(name for name in JOINT_PARAMETERS if getattr(config, name) is not None))


def sample_parameters(
    config: RandomizationConfig, n: int, rng: np.random.Generator, robot_mass: float = GO1_MASS
) -> np.ndarray:
    """(n, len(parameter_names(config))) parameter values, in that column order; added mass in kg."""
    names = parameter_names(config)
    out = np.zeros((n, len(names)))
    factors = ("motor_strength", "kp_factor", "kd_factor")
    if not config.enabled:
        out[:, COLUMN["friction"]] = 1.0
        out[:, [COLUMN[name] for name in factors]] = 1.0
        out[:, len(PRIVILEGED_PARAMETERS) :] = 1.0  # the joint parameters' factors, where there are any
        return out
    for name in ("friction", "restitution", "added_mass"):
        out[:, COLUMN[name]] = rng.uniform(*getattr(config, name), n)
    if config.mass_relative:
        out[:, COLUMN["added_mass"]] *= robot_mass / GO1_MASS
    out[:, COM_OFFSET] = rng.uniform(-config.com_offset, config.com_offset, (n, 3))
    for name in factors:
        out[:, COLUMN[name]] = rng.uniform(*getattr(config, name), n)
    out[:, COLUMN["latency"]] = rng.integers(config.min_latency_steps, config.max_latency_steps + 1, n)
    for column, name in enumerate(names[len(PRIVILEGED_PARAMETERS) :], start=len(PRIVILEGED_PARAMETERS)):
        out[:, column] = rng.uniform(*getattr(config, name), n)
    return out
