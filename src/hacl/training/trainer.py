"""PPO training of a teacher and its student with the curriculum in the loop, resumable exactly.

The algorithm is rsl-rl's ``PPO`` (built by ``PPO.construct_algorithm`` from the same config dict its
``OnPolicyRunner`` takes), with the teacher's actor a :class:`TeacherActor` (policy observation plus an
encoded privileged latent). After each PPO update the student's adaptation module learns to infer
that latent from the rollout's observation histories (:class:`Distillation`); with
``student.dagger_interval`` some iterations are the student's own rollouts instead. The iteration loop is the
runner's own, written out here so that each iteration can train the student, hand its metrics to a
``progress_fn`` (Brax style), log the curriculum's ``stats()``, and checkpoint what
``OnPolicyRunner.save`` does not hold: the student, the curriculum, the env's physics state and
buffers, and every RNG — so that ``--resume`` continues bit for bit.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import io
import os
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rsl_rl.algorithms import PPO
from rsl_rl.utils.log_writer import LogWriter
from tensordict import TensorDict
from torch.utils.tensorboard import SummaryWriter

from hacl.adapters.rsl_rl import rollout_observations, use_fast_update
from hacl.envs.observations import ACTOR_GROUPS, CRITIC_GROUPS, POLICY_DIM, STUDENT_GROUP
from hacl.envs.vec_env import HaclVecEnv
from hacl.errors import HaclError
from hacl.serialization import plain
from hacl.training.config import TrainConfig
from hacl.training.models import Distillation, StudentPolicy, TeacherActor, adaptation_module
from hacl.training.run_folder import (
    CHECKPOINT_FORMAT,
    check_resumable,
    checkpoint_path,
    copy_checkpoint,
    curriculum_for,
    iteration_name,
    load_checkpoint,
    restoring,
    save_checkpoint,
)
from hacl.training.terms import moved_into_the_env, training_terms


@dataclasses.dataclass(frozen=True)
class Progress:
    """What the loop hands its ``progress_fn`` after each iteration (a CLI draws its bar from it)."""

    iteration: int
    until: int
    """The iteration the run stops at unless the time budget ends it first."""
    metrics: dict[str, float]
    elapsed_s: float
    """Wall time of this invocation so far."""
    budget_s: float | None
    """This invocation's time budget (``max_minutes``), None without one."""


ProgressFn = Callable[[Progress], None]


def rsl_rl_config(config: TrainConfig) -> dict[str, Any]:
    """The rsl-rl runner/algorithm config dict: teacher actor on `policy` + `extrinsics`, critic on `privileged`."""
    policy = config.policy
    mlp = {
        "class_name": "MLPModel",
        "hidden_dims": list(policy.hidden_dims),
        "activation": policy.activation,
        "obs_normalization": policy.obs_normalization,
    }
    return {
        "num_steps_per_env": config.ppo.num_steps_per_env,
        "obs_groups": {"actor": list(ACTOR_GROUPS), "critic": list(CRITIC_GROUPS)},
        "algorithm": {
            "class_name": "PPO",
            **{k: v for k, v in dataclasses.asdict(config.ppo).items() if k != "num_steps_per_env"},
        },
        "actor": mlp
        | {
            "class_name": TeacherActor,
            "encoder_hidden_dims": list(policy.encoder_hidden_dims),
            "latent_dim": policy.latent_dim,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": config.resolved().policy.init_std},
        },
        "critic": dict(mlp),
        "multi_gpu": None,
    }


MIB_PER_ENV_STEP = 0.45 / 24
"""Resident memory per env and rollout step (MiB): 0.45 MiB per env at 24 steps per env, measured as the peak
RSS of one cpu-preset iteration at 256 and 2048 envs (566 and 1378 MiB). MuJoCo's data and the rollout
storage grow with the env count; the networks do not."""
BASE_MIB = 450.0


def available_memory_mib() -> float:
    """Memory the kernel says a new allocation can get (MemAvailable), in MiB."""
    try:
        with open("/proc/meminfo") as f:
            fields = dict(line.split(":", 1) for line in f)
        return int(fields["MemAvailable"].split()[0]) / 1024
    except (OSError, KeyError, ValueError):
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2**20


def check_memory(config: TrainConfig) -> None:
    """Refuse an env count whose estimated memory exceeds what the machine has, before allocating any of it."""
    steps = max(config.ppo.num_steps_per_env, 24)
    needed = BASE_MIB + config.env.num_envs * steps * MIB_PER_ENV_STEP
    available = available_memory_mib()
    if needed > available:
        raise HaclError(
            f"num_envs {config.env.num_envs} needs about {needed / 1024:.1f} GiB of memory "
            f"({steps * MIB_PER_ENV_STEP:.2f} MiB per env at {steps} steps per env); "
            f"this machine has {available / 1024:.1f} GiB available"
        )


class Trainer:
    """Builds env, curriculum and PPO from a TrainConfig; ``train()`` runs it; checkpoints resume it."""

    def __init__(self, config: TrainConfig) -> None:
        config.check_device()
        config = config.resolved()
        check_memory(config)
        if config.logger == "wandb" and importlib.util.find_spec("wandb") is None:
            raise HaclError('--logger wandb needs the wandb package: pip install -e ".[wandb]"')
        self.config = config
        torch.manual_seed(config.seed)
        env_config = dataclasses.replace(config.env, seed=config.seed)
        self.curriculum = curriculum_for(config)
        terms = training_terms(config, self.curriculum)
        self.env = HaclVecEnv(env_config, self.curriculum, device=config.device, training_terms=terms)
        with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the models; the run folder has the config
            self.alg: PPO = PPO.construct_algorithm(
                self.env.get_observations(), self.env, rsl_rl_config(config), config.device
            )
        use_fast_update(self.alg)
        student = config.student
        self.distillation = Distillation(
            self.alg.actor,
            adaptation_module(config, self.env.get_observations()[STUDENT_GROUP].shape[-1]).to(config.device),
            student.learning_rate,
            student.num_learning_epochs,
            student.num_mini_batches,
        )
        self.iteration = 0
        self.stop_requested: str | None = None
        """The signal (SIGINT, SIGTERM) that asked training to stop after the current iteration."""
        self.history: list[dict[str, float]] = []
        self.torch_rng = torch.get_rng_state()
        """This run's torch RNG (action sampling, minibatches), swapped in while it trains."""

    def student_policy(self) -> StudentPolicy:
        """The deployable policy (proprioceptive history to actions), as a frozen copy."""
        return self.distillation.student()

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT,
            "robot": self.config.env.robot,
            "policy_obs_dim": POLICY_DIM,
            "config": plain(self.config),
            "iteration": self.iteration,
            "ppo": self.alg.save(),
            "learning_rate": self.alg.learning_rate,
            "student": self.distillation.state_dict(),
            "curriculum": self.curriculum.state_dict(),
            "env": self.env.state_dict(),
            "torch_rng": self.torch_rng,
            "history": self.history,
        }

    def save(self, path: Path) -> None:
        save_checkpoint(self.state_dict(), path)

    def load(self, path: Path) -> None:
        state = load_checkpoint(path)
        check_resumable(state, path)
        if state["robot"] != self.config.env.robot or state["policy_obs_dim"] != POLICY_DIM:
            raise HaclError(
                f"{path} is for {state['robot']} with {state['policy_obs_dim']} policy observations, "
                f"not {self.config.env.robot} with {POLICY_DIM}"
            )
        with restoring(path):
            self.alg.load(state["ppo"], None, strict=True)
            use_fast_update(self.alg)
            self.distillation.load_state_dict(state["student"])
            self.curriculum.load_state_dict(state["curriculum"])
            self.env.load_state_dict(moved_into_the_env(state))
        self.alg.learning_rate = state["learning_rate"]
        self.torch_rng = state["torch_rng"]
        self.iteration = int(state["iteration"])
        self.history = list(state["history"])

    # ------------------------------------------------------------------ training
    @contextlib.contextmanager
    def _stop_on_signals(self):
        """While training, SIGINT and SIGTERM ask the loop to stop after the current iteration (and its
        checkpoint); a second one stops at once. Only the main thread can take signals (Ray's workers do)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def request_stop(signum, _frame):
            if self.stop_requested:
                raise KeyboardInterrupt
            self.stop_requested = signal.Signals(signum).name

        previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    def train(self, until: int, run_dir: Path | None = None, progress_fn: ProgressFn | None = None) -> None:
        """Train until iteration ``until`` (or the config's ``max_minutes``), checkpointing into ``run_dir``."""
        writer = self._writer(run_dir) if run_dir is not None else None
        torch.set_rng_state(self.torch_rng)
        obs = self.env.get_observations()
        self.alg.train_mode()
        steps = self.config.ppo.num_steps_per_env
        began = time.perf_counter()
        budget = None if self.config.max_minutes is None else 60 * self.config.max_minutes
        deadline = began + (budget if budget is not None else float("inf"))
        wall_before = self.history[-1].get("perf/wall_s", 0.0) if self.history else 0.0
        with self._stop_on_signals():
            while self.iteration < until:
                start = time.perf_counter()
                student_drives = self.config.student.student_drives(self.iteration)
                run_iteration = self._dagger_iteration if student_drives else self._ppo_iteration
                obs, metrics, collected = run_iteration(obs, steps)
                self.iteration += 1
                metrics |= {f"curriculum/{k}": float(v) for k, v in self.curriculum.stats().items()}
                metrics |= {f"curriculum/{k}": v for k, v in self.env.training_term_stats().items()}
                elapsed = time.perf_counter() - start
                collect = collected - start
                metrics |= {
                    "perf/env_steps_per_s": self.env.num_envs * steps / elapsed,
                    "perf/collect_s": collect,
                    "perf/update_s": elapsed - collect,
                    "perf/wall_s": wall_before + time.perf_counter() - began,
                    "ppo/learning_rate": float(self.alg.learning_rate),
                    "env/joint_damping": self.env.joint_damping(),
                    "iteration": float(self.iteration),
                }
                self.history.append(metrics)
                self.torch_rng = torch.get_rng_state()
                if writer is not None:
                    for key, value in metrics.items():
                        writer.add_scalar(key, value, self.iteration)
                if progress_fn is not None:
                    progress_fn(Progress(self.iteration, until, metrics, time.perf_counter() - began, budget))
                stop = time.perf_counter() >= deadline or self.stop_requested is not None
                if run_dir is not None and (
                    self.iteration % self.config.save_interval == 0 or stop or self.iteration == until
                ):
                    saved = checkpoint_path(run_dir, iteration_name(self.iteration))
                    self.save(saved)
                    copy_checkpoint(saved, checkpoint_path(run_dir))
                if stop:
                    break
        if writer is not None:
            writer.close()
            if isinstance(writer, LogWriter):
                writer.stop()

    def _writer(self, run_dir: Path) -> SummaryWriter:
        """TensorBoard events in ``run_dir``; with ``logger='wandb'`` rsl-rl's writer, which also sends every
        scalar and the config to a Weights & Biases run named as the folder (one per invocation)."""
        if self.config.logger == "tensorboard":
            return SummaryWriter(str(run_dir))
        from rsl_rl.utils.wandb_log_writer import WandbLogWriter

        writer = WandbLogWriter(str(run_dir), self.config.wandb_project)
        writer.store_config(self.config.env, plain(self.config))
        return writer

    def _ppo_iteration(self, obs: TensorDict, steps: int) -> tuple[TensorDict, dict[str, float], float]:
        """The teacher's rollout, its PPO update and the student's update on the same histories."""
        logs: list[dict[str, float]] = []
        with torch.inference_mode():
            for _ in range(steps):
                actions = self.alg.act(obs)
                obs, rewards, dones, extras = self.env.step(actions)
                self.alg.process_env_step(obs, rewards, dones, extras)
                logs.append(extras["log"])
            self.alg.compute_returns(obs)
        collected = time.perf_counter()
        with self._update_autocast():
            losses = self.alg.update()
            losses |= self.distillation.update(rollout_observations(self.alg))
        return obs, _mean_logs(logs) | {k if "/" in k else f"loss/{k}": float(v) for k, v in losses.items()}, collected

    def _dagger_iteration(self, obs: TensorDict, steps: int) -> tuple[TensorDict, dict[str, float], float]:
        """The student's rollout (deterministic) and the student's update on it; its metrics under ``dagger/``."""
        logs: list[dict[str, float]] = []
        visited = []
        student = self.student_policy()
        with torch.inference_mode():
            for _ in range(steps):
                visited.append(obs.clone())
                obs, _, _, extras = self.env.step(student(obs[STUDENT_GROUP]))
                logs.append(extras["log"])
        collected = time.perf_counter()
        with self._update_autocast():
            losses = self.distillation.update(torch.stack(visited))
        return obs, {f"dagger/{k}": v for k, v in (_mean_logs(logs) | losses).items()}, collected

    def _update_autocast(self) -> torch.autocast:
        """bfloat16 autocast around the updates when the config asks for it (a no-op context otherwise)."""
        device_type = torch.device(self.config.device).type
        return torch.autocast(device_type, dtype=torch.bfloat16, enabled=self.config.update_precision == "bf16")


def _mean_logs(logs: list[dict[str, float]]) -> dict[str, float]:
    """Mean over the rollout's steps of every logged scalar (episode stats: over the steps that had any)."""
    keys = {k for log in logs for k in log}
    return {k: float(np.mean([log[k] for log in logs if k in log])) for k in sorted(keys)}
