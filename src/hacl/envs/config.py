"""Configuration of the locomotion env: frozen dataclasses with the anchors' defaults."""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from hacl.envs.motors import MotorConfig
from hacl.envs.randomization import RandomizationConfig
from hacl.envs.rewards import RewardScales
from hacl.envs.terrains import TerrainConfig
from hacl.errors import HaclError
from hacl.robots.facts import RobotSpec

MODEL_DAMPING = "model"
"""``EnvConfig.joint_damping``'s value for the robot model's own joint damping."""
Backend = Literal["cpu", "warp"]
"""Physics engines behind hacl.envs.physics: mujoco.batch on the CPU, MuJoCo Warp."""
BACKENDS: tuple[Backend, ...] = typing.get_args(Backend)


@dataclass(frozen=True)
class SolverConfig:
    """MuJoCo solver settings, chosen for speed with sane physics (see docs/environment.md)."""

    cone: Literal["pyramidal", "elliptic"] = "pyramidal"
    """Friction cone: pyramidal steps about 2x faster than elliptic here."""
    iterations: int = 100
    """Largest number of constraint solver iterations (MuJoCo's default; the solver usually stops earlier)."""
    ls_iterations: int = 50
    """Largest number of line-search iterations per solver iteration (MuJoCo's default)."""
    joint_frictionloss: bool = True
    """Keep the joints' dry friction (0.2 N m, published in the robots' models); off steps ~1.45x faster."""
    integrator: Literal["implicitfast", "euler"] = "implicitfast"
    """MuJoCo's integrator: implicitfast is stable with the joints' damping at 5 ms, euler is MuJoCo's default."""
    nthread: int = 0
    """Threads of the batched stepper (0: every core)."""

    def __post_init__(self) -> None:
        if self.iterations < 1 or self.ls_iterations < 1 or self.nthread < 0:
            raise HaclError("solver: iterations and ls_iterations must be >= 1, nthread >= 0")


@dataclass(frozen=True)
class NoiseConfig:
    """Uniform observation noise, in observation units before scaling (legged_gym's noise scales)."""

    level: float = 1.0
    """Multiplier of every scale below (0: no noise)."""
    gravity: float = 0.05
    """Noise of the projected gravity (unit vector)."""
    dof_pos: float = 0.01
    """Noise of the joint positions (rad)."""
    dof_vel: float = 1.5
    """Noise of the joint velocities (rad/s)."""
    ang_vel: float = 0.2
    """Noise of the trunk's angular velocity (rad/s)."""


@dataclass(frozen=True)
class EnvConfig:
    """The batched velocity-tracking task: a quadruped follows (vx, vy, wz) commands the curriculum draws."""

    robot: str = "go1"
    """go1, go2 or mini_cheetah."""
    robot_xml: Path | None = None
    """An MJCF of a 12-joint quadruped to use instead of the built robot (e.g. a menagerie checkout's
    unitree_go1/go1.xml); `robot` still gives the pose, gains and limits. See robots.build.load_robot_xml."""
    num_envs: int = 4096
    """Robots simulated side by side (the paper's 4096; the cpu preset's 1024)."""
    sim_dt: float = 0.005
    """Physics step (s): 5 ms."""
    decimation: int = 4
    """Physics steps per policy step: 4 x 5 ms = 50 Hz."""
    episode_length_s: float = 20.0
    """Longest episode (s); an episode also ends when the robot falls."""
    command_resample_s: float | None = None
    """Resample commands mid-episode every this many seconds; None: once per episode (the paper's bins)."""
    stagger_episodes: bool = True
    """Start the envs at random points of their first episode, so that resets spread out (legged_gym)."""
    action_clip: float = 10.0
    """Actions are clipped to +-action_clip before scaling."""
    push_interval_s: float = 15.0
    """Seconds between pushes of an env (0: no pushes)."""
    push_velocity: float = 1.0
    """Largest horizontal velocity change of a push (m/s)."""
    max_tilt: float = 1.0
    """Tilt (rad) beyond which an episode ends (tip-over)."""
    contact_force_threshold: float = 1.0
    """Trunk or thigh touch force (N) that ends an episode."""
    thighs_end_episodes: bool = True
    """A thigh on the ground ends a training episode, as it fails an evaluation one. False: only the trunk
    does (legged_gym's ``terminate_after_contacts_on = ["base"]``) and thigh contacts pay the collision penalty;
    evaluation still fails them (hacl.evaluation.evaluate.eval_env_config)."""
    joint_damping: float | Literal["model"] | None = None
    """Passive viscous damping of every leg joint (N m s / rad), under the PD's ``kd``. None: the robot's
    (``RobotSpec.joint_damping``: 0 for the Go1, the model's for the others); 'model': the model's as built
    (menagerie's 1-2 on the Go1 and Go2, set for its servo without a D term; a user MJCF's own); a number
    replaces every hinge joint's. See docs/environment.md."""
    only_positive_rewards: bool | None = None
    """Clip each step's summed reward at 0 (legged_gym's only_positive_rewards): when the penalties outweigh
    what a young policy earns, ending the episode at once is otherwise the best it can do. None: the robot's
    ``RobotSpec.only_positive_rewards`` (on for the Mini Cheetah only)."""
    heading_gain: float = 0.0
    """Heading hold (hacl.envs.heading): rad/s of turn-rate correction per rad of heading error (legged_gym:
    0.5); 0: the policy sees the curriculum's turn rate as it is (the paper)."""
    heading_correction_limit: float = 1.0
    """Largest heading correction added to the commanded turn rate (rad/s)."""
    history_length: int = 15
    """Policy observations stacked in the student's history group."""
    seed: int = 0
    """Seed of the env's randomness (training sets it to the run's seed)."""
    backend: Backend = "cpu"
    """Physics engine: 'cpu' (mujoco.batch, MuJoCo's C engine on the CPU's threads) or 'warp' (MuJoCo Warp on a
    GPU or Warp's CPU device; pip install -e ".[gpu]"). See hacl.envs.physics."""
    warp_device: str | None = None
    """The warp backend's device ('cuda', 'cuda:1', 'cpu'); None: the first GPU if there is one, else the CPU."""
    solver: SolverConfig = field(default_factory=SolverConfig)
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    rewards: RewardScales = field(default_factory=RewardScales)
    motor: MotorConfig = field(default_factory=MotorConfig)

    def __post_init__(self) -> None:
        if self.num_envs < 1:
            raise HaclError(f"num_envs must be >= 1, got {self.num_envs}")
        if self.sim_dt <= 0 or self.decimation < 1 or self.episode_length_s <= 0:
            raise HaclError("sim_dt and episode_length_s must be positive and decimation >= 1")
        if self.action_clip <= 0 or self.contact_force_threshold <= 0 or not 0 < self.max_tilt <= math.pi:
            raise HaclError(
                "action_clip and contact_force_threshold must be positive and max_tilt in (0, pi], got "
                f"{self.action_clip}, {self.contact_force_threshold} and {self.max_tilt}"
            )
        if self.push_interval_s < 0 or self.push_velocity < 0:
            raise HaclError("push_interval_s and push_velocity must be >= 0")
        if self.heading_gain < 0 or self.heading_correction_limit < 0:
            raise HaclError("heading_gain and heading_correction_limit must be >= 0")
        damping = self.joint_damping
        if damping not in (None, MODEL_DAMPING) and not _is_nonnegative_number(damping):
            raise HaclError(f"joint_damping must be a number >= 0, '{MODEL_DAMPING}' or None, got {damping!r}")
        if self.history_length < 1:
            raise HaclError(f"history_length must be >= 1, got {self.history_length}")

    @property
    def control_dt(self) -> float:
        return self.sim_dt * self.decimation

    @property
    def max_episode_steps(self) -> int:
        return round(self.episode_length_s / self.control_dt)


def _is_nonnegative_number(value: object) -> bool:
    """A finite int or float >= 0; a bool is not a number here (``True`` would pass as 1.0)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value >= 0


def with_robot_defaults(config: EnvConfig, robot: RobotSpec) -> EnvConfig:
    """The config with the fields it leaves to the robot (None) taken from the robot's facts: the reward clip,
    the progress term's scale and the joint damping, so that one preset serves every robot."""
    clip = robot.only_positive_rewards if config.only_positive_rewards is None else config.only_positive_rewards
    progress = config.rewards.tracking_progress
    progress = robot.tracking_progress if progress is None else progress
    rewards = dataclasses.replace(config.rewards, tracking_progress=progress)
    damping = config.joint_damping
    if damping is None:
        damping = MODEL_DAMPING if robot.joint_damping is None else robot.joint_damping
    return dataclasses.replace(config, only_positive_rewards=clip, rewards=rewards, joint_damping=damping)
