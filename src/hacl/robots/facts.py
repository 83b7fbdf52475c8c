"""A quadruped's published facts as frozen dataclasses: the one input of the model builder.

Conventions (those of the robots' sources): SI units, angles in radians; trunk frame x forward, y left,
z up; each link frame sits at its joint and is aligned with the trunk when every joint is at zero;
quaternions w, x, y, z; inertia about the COM. Legs are ordered FR, FL, RR, RL and each leg's joints
hip (abduction), thigh, calf, so the 12 actuated joints are in that order everywhere in hacl.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

LEGS = ("FR", "FL", "RR", "RL")
JOINTS_PER_LEG = ("hip", "thigh", "calf")
NUM_JOINTS = len(LEGS) * len(JOINTS_PER_LEG)
"""Actuated joints: the action size and the joint blocks of every observation."""

Vec3 = tuple[float, float, float]


def joint_name(leg: str, part: str) -> str:
    """The MuJoCo name of a leg's joint: FR_hip_joint ... RL_calf_joint (the Unitree and menagerie names)."""
    return f"{leg}_{part}_joint"


Axis = Literal["x", "y"]
_AXIS_INDEX = {"x": 0, "y": 1}


def _mirror_vec(v: Vec3, axis: Axis) -> Vec3:
    k = _AXIS_INDEX[axis]
    return tuple(-c if i == k else c for i, c in enumerate(v))  # type: ignore[return-value]


@dataclass(frozen=True)
class Inertial:
    """Mass, COM and inertia of a link: principal moments with their rotation, or a full tensor."""

    mass: float
    com: Vec3
    diaginertia: Vec3 | None = None
    inertia_quat: tuple[float, float, float, float] | None = None
    fullinertia: tuple[float, float, float, float, float, float] | None = None
    """(ixx, iyy, izz, ixy, ixz, iyz) about the COM, used when diaginertia is None."""

    def mirrored(self, axis: Axis) -> Inertial:
        """The mirror image through the plane normal to ``axis`` (y: right <-> left, x: front <-> rear).

        A reflection M keeps the mass and the principal moments and maps the inertia tensor to M I M:
        the products of inertia that involve the mirrored axis change sign, and the principal frame's
        quaternion keeps its w and its ``axis`` component while the other two change sign.
        """
        k = _AXIS_INDEX[axis]
        quat = self.inertia_quat
        if quat is not None:
            quat = (quat[0], *(c if i == k else -c for i, c in enumerate(quat[1:])))
        full = self.fullinertia
        if full is not None:
            ixy, ixz, iyz = full[3:]
            full = (*full[:3], -ixy, -ixz if k == 0 else ixz, iyz if k == 0 else -iyz)
        return replace(self, com=_mirror_vec(self.com, axis), inertia_quat=quat, fullinertia=full)


@dataclass(frozen=True)
class JointSpec:
    """One joint type (hip, thigh or calf), common to the legs that have it; named by ``joint_name``."""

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

    def mirrored(self) -> LegSpec:
        """The left leg that is this right leg's mirror image (y -> -y), with the same joint types."""
        return replace(
            self,
            hip_pos=_mirror_vec(self.hip_pos, "y"),
            thigh_pos=_mirror_vec(self.thigh_pos, "y"),
            calf_pos=_mirror_vec(self.calf_pos, "y"),
            foot_pos=_mirror_vec(self.foot_pos, "y"),
            hip=self.hip.mirrored("y"),
            thigh=self.thigh.mirrored("y"),
            calf=self.calf.mirrored("y"),
        )


def mirrored_legs(front_right: LegSpec, rear_right: LegSpec) -> tuple[LegSpec, LegSpec, LegSpec, LegSpec]:
    """FR, FL, RR, RL from the two right legs: each left leg is the mirror image of its right leg."""
    return front_right, front_right.mirrored(), rear_right, rear_right.mirrored()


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
    init_action_std: float = 1.0
    """The policy's initial action noise (std, in action units) that this robot survives long enough to learn
    from (rsl-rl's default 1.0; the Mini Cheetah's is lower, see its module)."""
    only_positive_rewards: bool = False
    """Clip each step's summed reward at 0 by default (``EnvConfig.only_positive_rewards``): for a robot whose
    penalties outweigh what a young policy earns (the Mini Cheetah's, see its module)."""
    tracking_progress: float = 0.0
    """The progress term's scale where the config leaves it to the robot (``RewardScales.tracking_progress``
    None, as the cpu preset does): 1.0 made a Go1 fast; a Go2 and a Mini Cheetah lost their 10-minute 1 m/s bar
    with it (docs/training.md), so theirs is 0."""
    joint_damping: float | None = None
    """The leg joints' passive damping that goes with this robot's PD gains, in place of the model's, where the
    config leaves it to the robot (``EnvConfig.joint_damping`` None); None: the model's own. The Go1's is 0
    (its module says why)."""
    balance_inertia: bool = False
    """Compile with balanceinertia (needed where a published inertia breaks the triangle inequality)."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(joint_name(leg, part) for leg in LEGS for part in JOINTS_PER_LEG)

    @property
    def torque_limits(self) -> tuple[float, ...]:
        return tuple(j.torque_limit for leg in self.legs for j in leg.joints)

    @property
    def joint_ranges(self) -> tuple[tuple[float, float], ...]:
        return tuple(j.range for leg in self.legs for j in leg.joints)

    @property
    def velocity_limits(self) -> tuple[float, ...]:
        return tuple(j.velocity_limit for leg in self.legs for j in leg.joints)
