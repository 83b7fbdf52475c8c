"""Observation terms: the robot's state in its body frame, and the policy's proprioceptive vector.

The policy sees (45 values, legged_gym order and scales): projected gravity (3), commands scaled by
(2, 2, 0.25) (3), joint positions minus the default pose (12), joint velocities x 0.05 (12), the last
actions (12), base angular velocity x 0.25 (3). No base linear velocity: that is privileged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.envs.buffers import Buffer, allocate
from hacl.envs.config import EnvConfig, NoiseConfig
from hacl.envs.randomization import parameter_names
from hacl.robots.facts import NUM_JOINTS

COMMAND_SCALE = np.array([2.0, 2.0, 0.25])
LIN_VEL_SCALE = 2.0
ANG_VEL_SCALE = 0.25
DOF_VEL_SCALE = 0.05
POLICY_NAMES = (
    *(f"gravity_{a}" for a in "xyz"),
    "command_vx",
    "command_vy",
    "command_wz",
    *(f"dof_pos_{i}" for i in range(NUM_JOINTS)),
    *(f"dof_vel_{i}" for i in range(NUM_JOINTS)),
    *(f"last_action_{i}" for i in range(NUM_JOINTS)),
    *(f"ang_vel_{a}" for a in "xyz"),
)
POLICY_DIM = len(POLICY_NAMES)


@dataclass
class RobotState:
    """Per-env state in the body frame (x forward, y left, z up)."""

    lin_vel: np.ndarray
    """(n, 3) base linear velocity."""
    ang_vel: np.ndarray
    """(n, 3) base angular velocity."""
    gravity: np.ndarray
    """(n, 3) unit gravity vector: (0, 0, -1) when level."""
    joint_pos: np.ndarray
    joint_vel: np.ndarray


def rotation_matrices(quat: np.ndarray) -> np.ndarray:
    """(n, 3, 3) body-to-world rotations from (n, 4) unit quaternions (w, x, y, z)."""
    w, x, y, z = (quat[:, i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def read_state(qpos: np.ndarray, qvel: np.ndarray) -> RobotState:
    """Body-frame state from a free-joint robot's qpos (n, 19) and qvel (n, 18)."""
    quat = qpos[:, 3:7] / np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    rot = rotation_matrices(quat)
    return RobotState(
        lin_vel=np.einsum("nji,nj->ni", rot, qvel[:, 0:3]),  # R^T v: the free joint's velocity is in world axes
        ang_vel=qvel[:, 3:6].copy(),  # a free joint's angular velocity is already in the body frame
        gravity=-rot[:, 2, :],  # R^T (0, 0, -1)
        joint_pos=qpos[:, 7 : 7 + NUM_JOINTS].copy(),
        joint_vel=qvel[:, 6 : 6 + NUM_JOINTS].copy(),
    )


def policy_observation(
    state: RobotState, commands: np.ndarray, default_pose: np.ndarray, last_actions: np.ndarray
) -> np.ndarray:
    """The 45-value proprioceptive observation, noise-free."""
    return np.concatenate(
        [
            state.gravity,
            commands * COMMAND_SCALE,
            state.joint_pos - default_pose,
            state.joint_vel * DOF_VEL_SCALE,
            last_actions,
            state.ang_vel * ANG_VEL_SCALE,
        ],
        axis=1,
    )


def noise_vector(noise: NoiseConfig) -> np.ndarray:
    """Half-width of the uniform noise on each of the 45 policy values (after scaling)."""
    return noise.level * np.concatenate(
        [
            np.full(3, noise.gravity),
            np.zeros(3),
            np.full(NUM_JOINTS, noise.dof_pos),
            np.full(NUM_JOINTS, noise.dof_vel * DOF_VEL_SCALE),
            np.zeros(NUM_JOINTS),
            np.full(3, noise.ang_vel * ANG_VEL_SCALE),
        ]
    )


ACTOR_GROUPS = ("policy", "extrinsics")
"""The teacher's inputs: the proprioceptive observation and the privileged parameters it encodes."""
CRITIC_GROUPS = ("privileged",)
"""The critic's input: the noise-free observation and the privileged parameters."""
STUDENT_GROUP = "history"
"""The student's (and the exported policy's) input: the last ``history_length`` noisy observations."""


@dataclass(frozen=True)
class ObservationLayout:
    """Every observation group of an env config, by name and width, declared once: the env fills them; the
    trainer's actor, critic and student, the rebuilt policies and the export read them."""

    extrinsics: tuple[str, ...]
    """The teacher's privileged inputs: the true base velocity and every randomised parameter."""
    history_length: int
    policy: tuple[str, ...] = POLICY_NAMES

    @property
    def privileged(self) -> tuple[str, ...]:
        return (*self.policy, *self.extrinsics)

    @property
    def widths(self) -> dict[str, int]:
        """Each group's width (the history flattened, oldest frame first)."""
        return {
            "policy": len(self.policy),
            "extrinsics": len(self.extrinsics),
            "privileged": len(self.privileged),
            STUDENT_GROUP: self.history_length * len(self.policy),
        }


def observation_layout(config: EnvConfig) -> ObservationLayout:
    """The layout of an env of ``config`` (its randomised parameters decide the extrinsics)."""
    extrinsics = ("lin_vel_x", "lin_vel_y", "lin_vel_z", *parameter_names(config.randomization))
    return ObservationLayout(extrinsics=extrinsics, history_length=config.history_length)


class Observations:
    """The observation part: owns the student's history; builds every group of the layout each control step
    (the policy's with its noise, drawn from the env's generator)."""

    def __init__(self, config: EnvConfig, num_envs: int, rng: np.random.Generator) -> None:
        self.layout = observation_layout(config)
        self.noise = noise_vector(config.noise)
        self.rng = rng
        self.num_envs = num_envs
        self.buffers = (
            Buffer("history", (config.history_length, POLICY_DIM), reset=None, doc="the student's frames, newest last"),
        )
        allocate(self, self.buffers, num_envs)

    def observe(
        self,
        state: RobotState,
        commands: np.ndarray,
        default_pose: np.ndarray,
        actions: np.ndarray,
        parameters: np.ndarray,
        fill_history: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """Every group for this step; the envs ``fill_history`` (just reset) get a history of this frame only."""
        policy_clean = policy_observation(state, commands, default_pose, actions)
        policy = policy_clean + self.noise * self.rng.uniform(-1.0, 1.0, policy_clean.shape)
        self.history[:, :-1] = self.history[:, 1:]
        self.history[:, -1] = policy
        if len(fill_history):
            self.history[fill_history] = policy[fill_history, None, :]
        extrinsics = np.concatenate([LIN_VEL_SCALE * state.lin_vel, parameters], axis=1)
        return {
            "policy": policy.astype(np.float32),
            "privileged": np.concatenate([policy_clean, extrinsics], axis=1).astype(np.float32),
            "extrinsics": extrinsics.astype(np.float32),
            STUDENT_GROUP: self.history.reshape(self.num_envs, -1).astype(np.float32),
        }
