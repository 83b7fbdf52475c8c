"""A quadruped's published facts as frozen dataclasses: the one input of the model builder.

Conventions (those of the robots' sources): SI units, angles in radians; trunk frame x forward, y left,
z up; each link frame sits at its joint and is aligned with the trunk when every joint is at zero;
quaternions w, x, y, z; inertia about the COM. Legs are ordered FR, FL, RR, RL and each leg's joints
hip (abduction), thigh, calf, so the 12 actuated joints are in that order everywhere in hacl.
"""

from __future__ import annotations

from dataclasses import dataclass

LEGS = ("FR", "FL", "RR", "RL")
JOINTS_PER_LEG = ("hip", "thigh", "calf")
NUM_JOINTS = len(LEGS) * len(JOINTS_PER_LEG)
"""Actuated joints: the action size and the joint blocks of every observation."""

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Inertial:
    """Mass, COM and inertia of a link: principal moments with their rotation, or a full tensor."""

    mass: float
    com: Vec3
    diaginertia: Vec3 | None = None
    inertia_quat: tuple[float, float, float, float] | None = None
    fullinertia: tuple[float, float, float, float, float, float] | None = None
    """(ixx, iyy, izz, ixy, ixz, iyz) about the COM, used when diaginertia is None."""


@dataclass(frozen=True)
class JointSpec:
    name: str
    axis: Vec3
    range: tuple[float, float]
    torque_limit: float
    velocity_limit: float
    damping: float
    armature: float
    frictionloss: float


@dataclass(frozen=True)
class LegSpec:
    hip_pos: Vec3
    """Abduction joint origin in the trunk frame."""
    thigh_pos: Vec3
    """Thigh (hip pitch) joint origin in the hip link frame."""
    calf_pos: Vec3
    """Knee origin in the thigh frame."""
    foot_pos: Vec3
    """Foot sphere centre in the calf frame."""
    hip: Inertial
    thigh: Inertial
    calf: Inertial
    joints: tuple[JointSpec, JointSpec, JointSpec]
    """hip, thigh, calf."""


@dataclass(frozen=True)
class RobotSpec:
    """Everything the builder and the env need to know about one quadruped."""

    name: str
    trunk: Inertial
    trunk_box: Vec3
    """Half-sizes of the trunk's collision box."""
    legs: tuple[LegSpec, LegSpec, LegSpec, LegSpec]
    """FR, FL, RR, RL."""
    foot_radius: float
    thigh_radius: float
    """Radius of the thigh's collision capsule (joint to knee)."""
    calf_radius: float
    """Radius of the calf's visual capsule (knee to foot)."""
    default_pose: tuple[float, ...]
    """12 joint angles the policy's actions are offsets from, in joint order."""
    standing_height: float
    """Trunk-origin height above flat ground in the default pose (for resets and the stand test)."""
    kp: float
    """PD stiffness (N m / rad)."""
    kd: float
    """PD damping (N m s / rad)."""
    action_scale: float
    """Joint target = default_pose + action_scale * action."""
    total_mass: float
    """Sum of all link masses, for checking the build."""
    sources: tuple[str, ...]
    """Where the numbers come from (repository, path, commit)."""
    balance_inertia: bool = False
    """Compile with balanceinertia (needed where a published inertia breaks the triangle inequality)."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for leg in self.legs for j in leg.joints)

    @property
    def torque_limits(self) -> tuple[float, ...]:
        return tuple(j.torque_limit for leg in self.legs for j in leg.joints)

    @property
    def joint_ranges(self) -> tuple[tuple[float, float], ...]:
        return tuple(j.range for leg in self.legs for j in leg.joints)

    @property
    def velocity_limits(self) -> tuple[float, ...]:
        return tuple(j.velocity_limit for leg in self.legs for j in leg.joints)
