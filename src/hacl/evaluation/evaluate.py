"""``hacl eval``: deterministic evaluation episodes at fixed commands, the paper's metrics, tables and plots.

Each evaluation builds a fresh env (the run's robot and DR, no pushes, no staggered starts, no
curriculum) in which env ``i`` holds command ``i mod len(commands)`` for ``duration_s``; the policy acts
deterministically. An episode succeeds if it never falls, tips over or touches the ground with trunk
or thighs. Velocities, CoT and drift are taken over its steady part (from ``steady_from_s`` until the
end, or until it failed); S over the whole window from ``steady_from_s``, a failed episode scoring 0 from
its failure on.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import tyro

from hacl.curricula import make_curriculum
from hacl.envs.config import EnvConfig
from hacl.envs.heading import yaw_angle
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.motors import Envelope, MotorConfig
from hacl.envs.terrains import TERRAINS, terrain_height
from hacl.errors import HaclError
from hacl.evaluation import effort, metrics
from hacl.evaluation.statistics import finite_mean_ci, proportion_ci

Policy = Callable[[dict[str, np.ndarray]], np.ndarray]
"""Numpy observation groups of all envs to their actions (n, 12)."""

TRANSFER_CONDITIONS: dict[str, dict[str, object]] = {
    "latency_60ms": {"min_latency_steps": 3, "max_latency_steps": 3},
    "friction_0.3": {"friction": (0.3, 0.3)},
    "payload_5kg": {"added_mass": (5.0, 5.0), "mass_relative": False},
    "motors_75pct": {"motor_strength": (0.75, 0.75)},
    "all_four": {
        "min_latency_steps": 3,
        "max_latency_steps": 3,
        "friction": (0.3, 0.3),
        "added_mass": (5.0, 5.0),
        "mass_relative": False,
        "motor_strength": (0.75, 0.75),
    },
}
"""Sim-to-sim transfer: each beyond the training ranges (latency 0-20 ms, friction 0.5-1.25, payload -1..3 kg,
motor strength 0.9-1.1), on top of the run's own randomisation."""


MAX_COMMAND = 20.0
"""Largest |command| eval and play accept (m/s, rad/s): far beyond any robot, short of nonsense."""


def check_commands(where: str, **commands: tuple[float, ...]) -> None:
    """One line if any command is not a finite number within +-MAX_COMMAND."""
    for name, values in commands.items():
        bad = [v for v in values if not math.isfinite(v) or abs(v) > MAX_COMMAND]
        if bad:
            raise HaclError(f"{where}: {name} {bad[0]} is not a command (finite, |{name}| <= {MAX_COMMAND:g})")


@dataclass(frozen=True)
class EvalConfig:
    """What ``hacl eval`` runs."""

    vx: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)
    """Commanded forward velocities (m/s) of the sweep (vy = wz = 0)."""
    wz: tuple[float, ...] = (1.0, 2.0, 3.0)
    """Commanded yaw rates (rad/s) of the sweep (vx = vy = 0)."""
    episodes: int = 8
    """Episodes per command and seed."""
    seeds: tuple[int, ...] = (0,)
    duration_s: float = 10.0
    steady_from_s: float = 3.0
    """Start of the steady part: the robot starts from standing and must first accelerate."""
    policy: Literal["student", "teacher"] = "student"
    """student: the deployable policy (history only); teacher: with the privileged parameters."""
    terrains: Annotated[tuple[str, ...], tyro.conf.arg(name="terrain")] = ("flat",)
    """Terrains to evaluate on, e.g. --terrain flat rough ("all": every terrain of the study)."""
    transfer: bool = False
    """Also evaluate under the out-of-range conditions of TRANSFER_CONDITIONS."""
    checkpoint: str = "last.pt"
    """Checkpoint file under RUN/checkpoints/."""
    heading_gain: float | None = None
    """The evaluation env's heading hold (hacl.envs.heading): None as the run trained; 0 evaluates without it."""
    motor_envelope: Envelope | None = None
    """The motors to evaluate under (hacl.envs.motors): None as the run trained; dc runs a policy trained with the
    torque clip within its motors' torque-speed lines, to see the speed it keeps there."""

    def __post_init__(self) -> None:
        if self.episodes < 1 or not self.seeds or not (self.vx or self.wz):
            raise HaclError("eval needs episodes >= 1, at least one seed and at least one command")
        check_commands("eval", vx=self.vx, wz=self.wz)
        if not 0 <= self.steady_from_s < self.duration_s:
            raise HaclError(f"steady_from_s must lie in [0, duration_s), got {self.steady_from_s}")
        unknown = set(self.terrains) - set(TERRAINS) - {"all"}
        if unknown:
            raise HaclError(f"unknown terrain(s) {sorted(unknown)} (known: {', '.join(TERRAINS)}, all)")
        if self.heading_gain is not None and not self.heading_gain >= 0:
            raise HaclError(f"heading_gain must be >= 0, got {self.heading_gain}")

    def env_motor(self, env_config: EnvConfig) -> MotorConfig:
        """The motor model the evaluation env runs: the run's, with ``motor_envelope`` in place of its own."""
        if self.motor_envelope is None:
            return env_config.motor
        return dataclasses.replace(env_config.motor, envelope=self.motor_envelope)

    def env_heading_gain(self, env_config: EnvConfig) -> float:
        """The heading hold gain the evaluation env runs: the run's, unless ``heading_gain`` overrides it."""
        return env_config.heading_gain if self.heading_gain is None else self.heading_gain

    @property
    def terrain_list(self) -> tuple[str, ...]:
        return TERRAINS if "all" in self.terrains else self.terrains

    @property
    def commands(self) -> np.ndarray:
        """The sweep's commands, each once: vx 0 and wz 0 are both standing, one row of ``episodes`` episodes."""
        rows = [(v, 0.0, 0.0) for v in self.vx] + [(0.0, 0.0, w) for w in self.wz]
        return np.asarray(list(dict.fromkeys(rows)), dtype=np.float64)


@dataclass
class Trajectory:
    """What one evaluation rollout recorded, (steps, envs, ...) arrays at the control rate."""

    commands: np.ndarray
    lin_vel: np.ndarray
    """Body frame."""
    ang_vel: np.ndarray
    world_vel_xy: np.ndarray
    yaw: np.ndarray
    power: np.ndarray
    """Positive mechanical power sum_j max(tau qdot, 0), W."""
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_torques: np.ndarray
    torque_speeds: np.ndarray
    """The joint speeds the recorded torques were set at: the last physics step's start (MuJoCo's
    ``actuator_velocity``), where ``joint_vel`` is its end."""
    reward_terms: dict[str, np.ndarray]
    """Per reward term, the weighted reward of each step (``scale x value x dt``)."""
    penalties: dict[str, np.ndarray]
    alive: np.ndarray
    """(steps, envs): the episode has not failed up to and including this step."""
    failure: np.ndarray
    """(envs,) what ended each failed episode, an index into ``metrics.FAILURE_CAUSES`` (-1: it did not fail)."""
    mass: np.ndarray
    torque_limits: np.ndarray
    velocity_limits: np.ndarray
    """(joints,) the robot's published limits."""
    dt: float


def eval_env_config(base: EnvConfig, num_envs: int, terrain: str, seed: int, duration_s: float) -> EnvConfig:
    """The run's env for evaluation: no pushes, no staggered starts, one terrain, no time-out before the end."""
    return dataclasses.replace(
        base,
        num_envs=num_envs,
        seed=seed,
        stagger_episodes=False,
        thighs_end_episodes=True,  # the success definition, whatever the run trained with
        push_interval_s=0.0,
        command_resample_s=None,
        episode_length_s=duration_s + 1.0,
        terrain=dataclasses.replace(base.terrain, kinds=(terrain,)),
        solver=dataclasses.replace(base.solver, nthread=0),
    )


def rollout(policy: Policy, env_config: EnvConfig, commands: np.ndarray, duration_s: float) -> Trajectory:
    """Run every env of ``env_config`` at its fixed command for ``duration_s``, recording the metrics' inputs."""
    table = tuple(tuple(float(c) for c in row) for row in commands)
    env = LocomotionEnv(env_config, make_curriculum("fixed_command", commands=table))
    n, steps = env.num_envs, round(duration_s / env.dt)
    robot, kind = env.robot, env_config.terrain.kinds[0]
    names = ("lin_vel", "ang_vel", "vel", "yaw", "power", "q", "qd", "tau", "tau_qd", "alive")
    record: dict[str, list[np.ndarray]] = {k: [] for k in names}
    penalties: dict[str, list[np.ndarray]] = {}
    reward_terms: dict[str, list[np.ndarray]] = {}
    alive = np.ones(n, dtype=bool)
    failure = np.full(n, -1)
    mass = np.asarray(env.physics.expand("body_mass")).sum(axis=1)
    for _ in range(steps):
        result = env.step(policy(env.observations))
        failed_now = alive & result.dones & ~result.time_outs
        causes = metrics.failure_causes(result.terminations, result.body_contact, env_config.contact_force_threshold)
        failure[failed_now] = causes[failed_now]
        alive &= ~failed_now
        state, torques, contacts = env.state, result.joint_torques, result.body_contact
        height = env.qpos[:, 2] - terrain_height(kind, env.qpos[:, :2], env_config.terrain)
        step_penalties = metrics.stability_penalties(
            state.gravity,
            height,
            state.lin_vel,
            state.ang_vel,
            state.joint_pos,
            state.joint_vel,
            torques,
            contacts,
            robot,
        )
        for name, value in step_penalties.items():
            penalties.setdefault(name, []).append(value)
        for name, value in result.reward_terms.items():
            reward_terms.setdefault(name, []).append(value)
        record["yaw"].append(yaw_angle(env.qpos[:, 3:7]))
        record["lin_vel"].append(state.lin_vel)
        record["ang_vel"].append(state.ang_vel)
        record["vel"].append(env.qvel[:, :2].copy())
        record["power"].append(metrics.positive_power(torques, state.joint_vel))
        record["q"].append(state.joint_pos)
        record["qd"].append(state.joint_vel)
        record["tau"].append(torques)
        record["tau_qd"].append(env.physics.bind("actuator_velocity").copy())
        record["alive"].append(alive.copy())
    return Trajectory(
        commands=env.commands.copy(),
        lin_vel=np.stack(record["lin_vel"]),
        ang_vel=np.stack(record["ang_vel"]),
        world_vel_xy=np.stack(record["vel"]),
        yaw=np.stack(record["yaw"]),
        power=np.stack(record["power"]),
        joint_pos=np.stack(record["q"]),
        joint_vel=np.stack(record["qd"]),
        joint_torques=np.stack(record["tau"]),
        torque_speeds=np.stack(record["tau_qd"]),
        reward_terms={k: np.stack(v) for k, v in reward_terms.items()},
        penalties={k: np.stack(v) for k, v in penalties.items()},
        alive=np.stack(record["alive"]),
        failure=failure,
        mass=mass,
        torque_limits=np.asarray(robot.torque_limits),
        velocity_limits=np.asarray(robot.velocity_limits),
        dt=env.dt,
    )


def episode_metrics(traj: Trajectory, steady_from_s: float) -> dict[str, np.ndarray]:
    """Per-episode metrics (one value per env) over the steady part of each episode, and where its reward and
    torque went (:mod:`hacl.evaluation.effort`)."""
    steps = traj.alive.shape[0]
    window = np.broadcast_to((np.arange(steps) * traj.dt >= steady_from_s)[:, None], traj.alive.shape)
    steady = window & traj.alive
    world = traj.world_vel_xy
    distance = np.sum(np.where(steady, np.linalg.norm(world, axis=-1), 0.0), axis=0) * traj.dt
    displacement = np.sum(np.where(steady[..., None], world, 0.0), axis=0) * traj.dt
    first = np.argmax(steady, axis=0)
    heading = traj.yaw[first, np.arange(traj.yaw.shape[1])]
    lateral = -np.sin(heading) * displacement[:, 0] + np.cos(heading) * displacement[:, 1]
    failed = {f"failed/{name}": (traj.failure == i).astype(np.float64) for i, name in enumerate(metrics.FAILURE_CAUSES)}
    return {
        "vx_command": traj.commands[:, 0],
        "wz_command": traj.commands[:, 2],
        "success": traj.alive[-1].astype(np.float64),
        "vx_achieved": metrics.masked_mean(traj.lin_vel[..., 0], steady),
        "vy_achieved": metrics.masked_mean(traj.lin_vel[..., 1], steady),
        "wz_achieved": metrics.masked_mean(traj.ang_vel[..., 2], steady),
        "cost_of_transport": metrics.cost_of_transport(traj.power, traj.dt, traj.mass, distance, steady),
        "stability": metrics.stability_score(traj.penalties, traj.alive, window),
        "lateral_drift_m": np.where(steady.any(axis=0), np.abs(lateral), np.nan),
        "distance_m": distance,
        **failed,
    } | effort.episode_effort(
        traj.reward_terms,
        traj.joint_torques,
        traj.joint_vel,
        traj.torque_speeds,
        traj.torque_limits,
        traj.velocity_limits,
        steady,
    )


METRICS = ("success", "vx_achieved", "wz_achieved", "vy_achieved", "cost_of_transport", "stability", "lateral_drift_m")


def command_episodes(per_episode: dict[str, np.ndarray], vx: float, wz: float) -> np.ndarray:
    """Which episodes ran the command (vx, 0, wz): matched to float32 precision, the precision the env holds
    commands in (4.6 m/s is not 4.6 there)."""
    return np.isclose(per_episode["vx_command"], vx, atol=1e-5) & np.isclose(per_episode["wz_command"], wz, atol=1e-5)


def command_axis(row: dict[str, float]) -> str:
    """The axis a sweep command asks for: "vx" for a forward command, "wz" for a turn in place."""
    return "vx" if row["wz_command"] == 0 else "wz"


def command_label(row: dict[str, float]) -> str:
    """A sweep command as a table shows it: "vx 4", "wz 1"."""
    axis = command_axis(row)
    return f"{axis} {row[f'{axis}_command']:g}"


def summarize(per_episode: dict[str, np.ndarray], commands: np.ndarray) -> list[dict[str, float]]:
    """One row per command: mean and 95 % CI of each metric over its episodes (success: Wilson interval), and how
    many of its episodes each cause of failure ended."""
    rows = []
    for vx, _, wz in commands:
        pick = command_episodes(per_episode, vx, wz)
        row: dict[str, float] = {"vx_command": float(vx), "wz_command": float(wz), "episodes": int(pick.sum())}
        for name in METRICS:
            values = per_episode[name][pick]
            if name == "success":
                low, high = proportion_ci(int(values.sum()), len(values))
                row |= {"success": float(values.mean()), "success_ci_low": low, "success_ci_high": high}
                continue
            mean, half, n = finite_mean_ci(values)
            row |= {name: mean, f"{name}_ci": half, f"{name}_n": n}
        row |= {f"failed/{c}": float(per_episode[f"failed/{c}"][pick].sum()) for c in metrics.FAILURE_CAUSES}
        rows.append(row)
    return rows


def evaluate_policy(
    policy: Policy, env_config: EnvConfig, config: EvalConfig, terrain: str = "flat", condition: str = "nominal"
) -> tuple[dict[str, np.ndarray], Trajectory]:
    """Every seed of ``config`` on one terrain and condition: per-episode metrics (concatenated) and the last trace."""
    commands = config.commands
    randomization = env_config.randomization
    if condition != "nominal":
        randomization = dataclasses.replace(randomization, enabled=True, **TRANSFER_CONDITIONS[condition])
    per_seed = []
    for seed in config.seeds:
        env = eval_env_config(env_config, len(commands) * config.episodes, terrain, seed, config.duration_s)
        env = dataclasses.replace(env, randomization=randomization, heading_gain=config.env_heading_gain(env))
        traj = rollout(policy, env, commands, config.duration_s)
        per_seed.append(episode_metrics(traj, config.steady_from_s))
    return {k: np.concatenate([m[k] for m in per_seed]) for k in per_seed[0]}, traj


def write_json(path: Path, data: object) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n")
