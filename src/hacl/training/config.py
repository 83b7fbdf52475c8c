"""Training configuration: frozen dataclasses with the anchors' defaults, and presets."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal, Union

import torch
import tyro

from hacl.curricula import CURRICULA
from hacl.curricula.base import curriculum_label, sampler_name
from hacl.curricula.grid import GridConfig
from hacl.curricula.hacl import HACLConfig
from hacl.envs.config import EnvConfig, with_robot_defaults
from hacl.envs.motors import MotorConfig
from hacl.envs.terrains import TERRAINS
from hacl.errors import HaclError
from hacl.robots import get_robot

PresetName = Literal["cpu", "cpu-motors", "gpu", "paper"]
"""The names of :data:`PRESETS`."""


@dataclass(frozen=True)
class PPOConfig:
    """rsl-rl PPO hyper-parameters (rapid-locomotion / legged_gym defaults)."""

    num_steps_per_env: int = 24
    """Rollout length: policy steps per env per iteration (24 x 20 ms = 0.48 s)."""
    num_learning_epochs: int = 5
    """Passes over each rollout per update."""
    num_mini_batches: int = 4
    """Minibatches per epoch (each of num_envs x num_steps_per_env / num_mini_batches transitions)."""
    learning_rate: float = 1e-3
    """Adam's step size (the start value under the adaptive schedule)."""
    schedule: Literal["adaptive", "fixed"] = "adaptive"
    """'adaptive': the step size follows the policy's KL divergence towards ``desired_kl``; 'fixed': constant."""
    desired_kl: float = 0.01
    """The KL divergence per update the adaptive schedule aims at."""
    gamma: float = 0.99
    """Discount factor."""
    lam: float = 0.95
    """GAE's lambda."""
    clip_param: float = 0.2
    """PPO's ratio clip (and the value function's)."""
    entropy_coef: float = 0.01
    """Weight of the policy's entropy bonus in the loss."""
    value_loss_coef: float = 1.0
    """Weight of the value loss in the loss."""
    max_grad_norm: float = 1.0
    """Gradients are clipped to this global norm."""

    def __post_init__(self) -> None:
        if min(self.num_steps_per_env, self.num_learning_epochs, self.num_mini_batches) < 1:
            raise HaclError(
                "ppo.num_steps_per_env, num_learning_epochs and num_mini_batches must be >= 1, got "
                f"{self.num_steps_per_env}, {self.num_learning_epochs} and {self.num_mini_batches}"
            )
        if min(self.learning_rate, self.desired_kl, self.clip_param, self.max_grad_norm) <= 0:
            raise HaclError("ppo.learning_rate, desired_kl, clip_param and max_grad_norm must be positive")
        if not (0.0 < self.gamma <= 1.0 and 0.0 <= self.lam <= 1.0):
            raise HaclError(f"ppo.gamma must lie in (0, 1] and ppo.lam in [0, 1], got {self.gamma} and {self.lam}")
        if min(self.entropy_coef, self.value_loss_coef) < 0:
            raise HaclError("ppo.entropy_coef and value_loss_coef must be >= 0")


@dataclass(frozen=True)
class PolicyConfig:
    """Actor-critic MLPs (the paper's: 512-256-128)."""

    hidden_dims: tuple[int, ...] = (512, 256, 128)
    """Hidden layer sizes of the actor and of the critic."""
    activation: Literal[
        "elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish", "identity"
    ] = "elu"
    """Hidden-layer activation (rsl-rl's names)."""
    init_std: float | None = None
    """Initial action std of the Gaussian policy; None: the robot's ``init_action_std`` (1.0 for the Go1 and
    Go2, rsl-rl's default; 0.5 for the Mini Cheetah)."""
    obs_normalization: bool = True
    """Normalise the actor's and the critic's inputs by running mean and std (rsl-rl's)."""
    encoder_hidden_dims: tuple[int, ...] = (64, 32)
    """The teacher's privileged encoder e(extrinsics) (13 inputs; 14 with the joint friction randomised)."""
    latent_dim: int = 8
    """Size of the privileged latent z_t the student infers."""


@dataclass(frozen=True)
class StudentConfig:
    """The adaptation module, trained beside PPO on every rollout (rapid-locomotion style), and optionally on
    rollouts the student drives itself (DAgger, as in RMA's second phase)."""

    hidden_dims: tuple[int, ...] = (128, 64)
    """Hidden layer sizes of the adaptation module (proprioceptive history -> latent)."""
    learning_rate: float = 1e-3
    """Adam's step size for the adaptation module."""
    num_learning_epochs: int = 1
    """Passes over each rollout per student update."""
    num_mini_batches: int = 4
    """Minibatches per student epoch."""
    dagger_interval: int = 0
    """0: never; N >= 2: from ``dagger_start`` on, every N-th iteration the student drives the rollout
    (deterministic, as deployed) and only the adaptation module learns, on the states its own errors lead to,
    which the teacher's rollouts do not visit; PPO skips that iteration."""
    dagger_start: int = 0
    """The first iteration that may be a student-driven one (the teacher has to run before its student can)."""

    def student_drives(self, iteration: int) -> bool:
        """Whether iteration ``iteration`` (0-based) is a student-driven (DAgger) one."""
        interval, begin = self.dagger_interval, self.dagger_start
        return interval > 0 and iteration >= begin and (iteration - begin) % interval == interval - 1


TRAINING_CURRICULA = tuple(name for name in CURRICULA if name != "fixed_command")
"""Every sampler a run can train with (fixed_command holds constant commands: evaluation, play, tests)."""
CurriculumConfig = Union[  # noqa: UP007  (built from the registry, so that a new sampler needs no edit here)
    tuple(Annotated[CURRICULA[name].config_class, tyro.conf.subcommand(name)] for name in TRAINING_CURRICULA)
]
"""The typed config of any training curriculum: on the command line `--curriculum NAME --curriculum.OPTION V`."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run: env, curriculum, PPO, policy, and where it writes."""

    env: EnvConfig = field(default_factory=EnvConfig)
    curriculum: CurriculumConfig = field(default_factory=HACLConfig)
    """The sampler and its options (HACL with a GRU predictor by default); see docs/curricula.md."""
    grid: GridConfig = field(default_factory=GridConfig)
    """The command box and its bins (paper: +-7 m/s, +-1 m/s, +-4 rad/s in 20 x 10 x 20 cells)."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    student: StudentConfig = field(default_factory=StudentConfig)
    damping_warmup_iterations: int = 0
    """Iterations over which the leg joints' passive damping falls linearly from the robot model's own
    (menagerie's 1-2 N m s / rad for the Go1) to ``env.joint_damping`` (the Go1's 0): the damped Go1 learns to
    walk in fewer iterations, the undamped one runs faster (docs/training.md). 0: off, the paper's; a no-op for a
    robot whose damping is the model's."""
    iterations: int = 1500
    """PPO iterations to train (each num_envs x ppo.num_steps_per_env env steps); a resume trains up to it."""
    max_minutes: float | None = None
    """Wall-clock budget of one invocation: stop (checkpoint, report) after the iteration that exceeds it."""
    save_interval: int = 50
    """Iterations between checkpoints (the last iteration is always saved)."""
    seed: int = 0
    """Seeds torch, the curriculum and the env: a run at a fixed seed and thread count repeats bit for bit."""
    device: str = "cpu"
    """Where PPO and the student train ("cuda", "cuda:1"); the physics and the curriculum stay on the CPU."""
    update_precision: Literal["fp32", "bf16"] = "fp32"
    """'bf16': the PPO and student updates run under bfloat16 autocast (matrix products in bf16, weights,
    optimiser state and rollout in fp32); docs/training.md has what it buys and its loss check."""
    preset: Annotated[PresetName | None, tyro.conf.Suppress] = None
    """The preset the config started from (a record: its fields hold what the preset set)."""
    log_dir: Path = Path("runs")
    """The folder the run folder is made in."""
    logger: Literal["tensorboard", "wandb"] = "tensorboard"
    """Where the scalars go: TensorBoard events in the run folder; 'wandb' also to Weights & Biases (rsl-rl's
    writer; ``pip install -e ".[wandb]"``, ``WANDB_MODE=offline`` to log without an account)."""
    wandb_project: str = "hacl"
    """The Weights & Biases project of a 'wandb' run (its run is named as the run folder)."""
    run_name: str | None = None
    """Folder name under log_dir; default: <robot>_<curriculum>_seed<seed>."""

    def __post_init__(self) -> None:
        if self.run_name is not None and (
            not self.run_name.strip() or Path(self.run_name).name != self.run_name or self.run_name in (".", "..")
        ):
            raise HaclError(f"run_name must be a folder name, not a path: {self.run_name!r}")
        if sampler_name(self.curriculum) not in TRAINING_CURRICULA:
            raise HaclError(f"curriculum '{sampler_name(self.curriculum)}' cannot train a policy")
        if self.iterations < 1 or self.save_interval < 1:
            raise HaclError("iterations and save_interval must be >= 1")
        if self.damping_warmup_iterations < 0:
            raise HaclError(f"damping_warmup_iterations must be >= 0, got {self.damping_warmup_iterations}")
        if self.max_minutes is not None and not self.max_minutes > 0:  # nan too
            raise HaclError(f"max_minutes must be positive, got {self.max_minutes}")
        for name, dims in (
            ("policy.hidden_dims", self.policy.hidden_dims),
            ("policy.encoder_hidden_dims", self.policy.encoder_hidden_dims),
            ("student.hidden_dims", self.student.hidden_dims),
        ):
            if min(dims, default=0) < 1:
                raise HaclError(f"{name} must be positive, got {dims}")
        if self.policy.init_std is not None and not self.policy.init_std > 0:  # nan too
            raise HaclError(f"policy.init_std must be positive, got {self.policy.init_std}")
        if self.policy.latent_dim < 1 or self.student.num_mini_batches < 1 or self.student.num_learning_epochs < 1:
            raise HaclError("policy.latent_dim, student.num_mini_batches and student.num_learning_epochs must be >= 1")
        if self.student.dagger_interval == 1 or self.student.dagger_interval < 0 or self.student.dagger_start < 0:
            raise HaclError(
                "student.dagger-interval must be 0 (off) or >= 2 (1 would leave PPO no iteration) and "
                f"student.dagger-start >= 0, got {self.student.dagger_interval} and {self.student.dagger_start}"
            )
        if self.device != "cpu" and not self.device.startswith("cuda"):
            raise HaclError(f"unknown device '{self.device}' (known: cpu, cuda, cuda:N)")
        batch = self.env.num_envs * self.ppo.num_steps_per_env
        if batch < self.ppo.num_mini_batches:
            raise HaclError(f"{batch} transitions per iteration cannot fill {self.ppo.num_mini_batches} minibatches")

    def check_device(self) -> None:
        """One line if this machine cannot train on ``device`` (checked where training starts, not where a config
        is read: a run trained on a GPU evaluates on a laptop)."""
        if self.device != "cpu" and not torch.cuda.is_available():
            raise HaclError(f"device '{self.device}' is not available here (torch sees no CUDA GPU); use --device cpu")

    def resolved(self) -> TrainConfig:
        """This config with every field it leaves to the robot (None: the reward clip, the progress term's scale,
        the joint damping, the initial action std) set to the robot's value: what a run stores in config.yaml and
        its checkpoints, so that a run folder keeps its meaning when a robot's default changes. Resolve after
        choosing the robot (a resolved config carries its robot's values into a ``replace`` of the robot)."""
        robot = get_robot(self.env.robot)
        init_std = robot.init_action_std if self.policy.init_std is None else self.policy.init_std
        return dataclasses.replace(
            self,
            env=with_robot_defaults(self.env, robot),
            policy=dataclasses.replace(self.policy, init_std=init_std),
        )

    def summary(self) -> str:
        """What this config trains, in one line (printed before a run starts)."""
        steps = self.iterations * self.env.num_envs * self.ppo.num_steps_per_env
        preset = f"preset {self.preset}: " if self.preset else ""
        return (
            f"{preset}{self.env.robot} with {sampler_name(self.curriculum)}, {self.iterations} iterations x "
            f"{self.env.num_envs} envs x {self.ppo.num_steps_per_env} steps ({steps / 1e6:.1f} M env steps), "
            f"policy {'-'.join(map(str, self.policy.hidden_dims))}, PPO on {self.device}, physics on "
            f"{self.env.backend}"
        )

    @property
    def run_dir(self) -> Path:
        name = self.run_name or run_label(
            self.env.robot,
            self.curriculum,
            self.seed,
            terrains=self.env.terrain.kinds,
            within_motors=self.env.motor.envelope != MotorConfig.envelope,
        )
        return Path(self.log_dir) / name


def run_label(
    robot: str,
    curriculum: object,
    seed: int,
    *,
    terrains: tuple[str, ...] = ("flat",),
    within_motors: bool = False,
    bins: tuple[int, int, int] | None = None,
) -> str:
    """A run folder's name, the same from ``hacl train`` and ``hacl experiment``: robot, curriculum (its
    predictor and reading of eq. 7 for HACL), what differs from flat ground under the torque clip, and the seed,
    e.g. ``go1_hacl-gru_seed0`` or ``go1_grid_adaptive_mixed_motors_seed1``."""
    parts = [robot, curriculum_label(curriculum)]
    if bins is not None:
        parts.append("bins" + "x".join(map(str, bins)))
    if tuple(terrains) != ("flat",):
        parts.append("mixed" if set(terrains) == set(TERRAINS) else "-".join(terrains))
    if within_motors:
        parts.append("motors")
    return "_".join([*parts, f"seed{seed}"])


def _fast_recipe(config: TrainConfig) -> TrainConfig:
    """The recipe that reaches the paper's speeds (docs/training.md, "The fast recipe", has the measurements behind
    each part): the heading hold at gain 1.0 (legged_gym's 0.5 drifts more at speed); a command box for forward
    speed, backward at most 1 m/s and turns at most 2 rad/s with the paper's cell sizes (the paper's box spends
    most draws backward and on fast turns); the progress term where the robot asks for it
    (``RobotSpec.tracking_progress``: the Go1); from iteration 300 every 5th rollout the student's own (DAgger); and
    the Go1's joint damping warmed up over 400 iterations from menagerie's (it learns to walk sooner; a no-op for
    robots that keep their model's damping)."""
    rewards = dataclasses.replace(config.env.rewards, tracking_progress=None)
    env = dataclasses.replace(config.env, heading_gain=1.0, rewards=rewards)
    grid = dataclasses.replace(config.grid, limits=(7.0, 1.0, 2.0), bins=(20, 10, 10), reverse_vx_limit=1.0)
    student = dataclasses.replace(config.student, dagger_interval=5, dagger_start=300)
    return dataclasses.replace(config, env=env, grid=grid, student=student, damping_warmup_iterations=400)


def _cpu_size(config: TrainConfig) -> TrainConfig:
    """1024 envs and 256-128-64 MLPs: what 2 CPU cores train in an hour."""
    env = dataclasses.replace(config.env, num_envs=1024)
    return dataclasses.replace(config, env=env, policy=dataclasses.replace(config.policy, hidden_dims=(256, 128, 64)))


def within_motors(config: TrainConfig) -> TrainConfig:
    """The motors as a robot has them: each joint's DC torque-speed line in place of the torque clip, and its dry
    friction (x 0.9-1.1) and armature (x 1.0-1.05) drawn per episode (mujoco_playground's Go1 ranges) and observed
    by the teacher (docs/environment.md)."""
    randomization = dataclasses.replace(config.env.randomization, joint_friction=(0.9, 1.1), joint_armature=(1.0, 1.05))
    env = dataclasses.replace(config.env, motor=MotorConfig(envelope="dc"), randomization=randomization)
    return dataclasses.replace(config, env=env)


def _gpu_size(config: TrainConfig) -> TrainConfig:
    """The paper's 4096 envs and 512-256-128 MLPs, PPO on CUDA and the physics on MuJoCo Warp."""
    return dataclasses.replace(config, env=dataclasses.replace(config.env, backend="warp"), device="cuda")


PRESETS: dict[PresetName, Callable[[TrainConfig], TrainConfig]] = {
    "cpu": lambda config: _cpu_size(_fast_recipe(config)),
    "cpu-motors": lambda config: _cpu_size(within_motors(_fast_recipe(config))),
    "gpu": lambda config: _gpu_size(_fast_recipe(config)),
    "paper": lambda config: config,
}
"""A recipe at a size. cpu: the fast recipe at 2-core size; cpu-motors: the same within the motors' torque-speed
lines, with the joint friction randomised; gpu: the fast recipe at the paper's size on a GPU;
paper: the paper's setup as it prints it (4096 envs, 512-256-128, none of the recipe's additions)."""


def default_preset() -> PresetName:
    """The preset of a bare ``hacl train``: the fast recipe at the size this machine trains (gpu with CUDA)."""
    return "gpu" if torch.cuda.is_available() else "cpu"


def apply_preset(config: TrainConfig, preset: str) -> TrainConfig:
    """The config with a preset applied and named (before any command-line field, which wins)."""
    if preset not in PRESETS:
        raise HaclError(f"unknown preset '{preset}' (known: {', '.join(PRESETS)})")
    return PRESETS[preset](dataclasses.replace(config, preset=preset))
