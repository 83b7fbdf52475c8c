"""PPO training of a teacher and its student with the curriculum in the loop, resumable exactly.

The algorithm is rsl-rl's ``PPO`` (built by ``PPO.construct_algorithm`` from the same config dict its
``OnPolicyRunner`` takes), with the teacher's actor a :class:`TeacherActor` (policy observation plus an
encoded privileged latent). After each PPO update the student's adaptation module learns to infer
that latent from the rollout's observation histories (:class:`Distillation`). The iteration loop is the
runner's own, written out here so that each iteration can train the student, hand its metrics to a
``progress_fn`` (Brax style), log the curriculum's ``stats()``, and checkpoint what
``OnPolicyRunner.save`` does not hold: the student, the curriculum, the env's physics state and
buffers, and every RNG — so that ``--resume`` continues bit for bit.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from rsl_rl.algorithms import PPO
from torch.utils.tensorboard import SummaryWriter

from hacl.curricula.base import build_config, curriculum_from_config
from hacl.envs.observations import POLICY_DIM
from hacl.envs.vec_env import HaclVecEnv
from hacl.errors import HaclError
from hacl.evaluation.plots import write_report
from hacl.serialization import plain
from hacl.training.config import TrainConfig
from hacl.training.models import Distillation, StudentPolicy, TeacherActor, adaptation_module

CHECKPOINT_FORMAT = "hacl-checkpoint-2"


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
        "obs_groups": {"actor": ["policy", "extrinsics"], "critic": ["privileged"]},
        "algorithm": {
            "class_name": "PPO",
            **{k: v for k, v in dataclasses.asdict(config.ppo).items() if k != "num_steps_per_env"},
        },
        "actor": mlp
        | {
            "class_name": TeacherActor,
            "encoder_hidden_dims": list(policy.encoder_hidden_dims),
            "latent_dim": policy.latent_dim,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": policy.init_std},
        },
        "critic": dict(mlp),
        "multi_gpu": None,
    }


def curriculum_for(config: TrainConfig):
    """The run's curriculum, as configured (fresh state)."""
    return curriculum_from_config(config.curriculum, grid=config.grid, seed=config.seed)


class Trainer:
    """Builds env, curriculum and PPO from a TrainConfig; ``train()`` runs it; checkpoints resume it."""

    def __init__(self, config: TrainConfig) -> None:
        self.config = config
        torch.manual_seed(config.seed)
        env_config = dataclasses.replace(config.env, seed=config.seed)
        self.curriculum = curriculum_for(config)
        self.env = HaclVecEnv(env_config, self.curriculum, device=config.device)
        with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the models; the run folder has the config
            self.alg: PPO = PPO.construct_algorithm(
                self.env.get_observations(), self.env, rsl_rl_config(config), config.device
            )
        student = config.student
        self.distillation = Distillation(
            self.alg.actor,
            adaptation_module(config, self.env.get_observations()["history"].shape[-1]).to(config.device),
            student.learning_rate,
            student.num_learning_epochs,
            student.num_mini_batches,
        )
        self.iteration = 0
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
            "env": self.env.env.state_dict(),
            "torch_rng": self.torch_rng,
            "history": self.history,
        }

    def save(self, path: Path) -> None:
        tmp = path.with_suffix(".tmp")
        torch.save(self.state_dict(), tmp)
        tmp.replace(path)  # never a half-written checkpoint under the real name

    def load(self, path: Path) -> None:
        state = load_checkpoint(path)
        if state["robot"] != self.config.env.robot or state["policy_obs_dim"] != POLICY_DIM:
            raise HaclError(
                f"{path} is for {state['robot']} with {state['policy_obs_dim']} policy observations, "
                f"not {self.config.env.robot} with {POLICY_DIM}"
            )
        self.alg.load(state["ppo"], None, strict=True)
        self.alg.learning_rate = state["learning_rate"]
        self.distillation.load_state_dict(state["student"])
        self.curriculum.load_state_dict(state["curriculum"])
        self.env.env.load_state_dict(state["env"])
        self.torch_rng = state["torch_rng"]
        self.iteration = int(state["iteration"])
        self.history = list(state["history"])

    # ------------------------------------------------------------------ training
    def train(self, until: int, run_dir: Path | None = None, progress_fn: ProgressFn | None = None) -> None:
        """Train until iteration ``until`` (or the config's ``max_minutes``), checkpointing into ``run_dir``."""
        writer = SummaryWriter(str(run_dir)) if run_dir is not None else None
        torch.set_rng_state(self.torch_rng)
        obs = self.env.get_observations()
        self.alg.train_mode()
        steps = self.config.ppo.num_steps_per_env
        began = time.perf_counter()
        deadline = began + 60 * (self.config.max_minutes or float("inf"))
        wall_before = self.history[-1].get("perf/wall_s", 0.0) if self.history else 0.0
        while self.iteration < until:
            start = time.perf_counter()
            logs: list[dict[str, float]] = []
            with torch.inference_mode():
                for _ in range(steps):
                    actions = self.alg.act(obs)
                    obs, rewards, dones, extras = self.env.step(actions)
                    self.alg.process_env_step(obs, rewards, dones, extras)
                    logs.append(extras["log"])
                self.alg.compute_returns(obs)
            collect = time.perf_counter() - start
            with self._update_autocast():
                losses = self.alg.update()
                losses |= self.distillation.update(self.alg.storage.observations)
            self.iteration += 1
            metrics = _mean_logs(logs) | {k if "/" in k else f"loss/{k}": float(v) for k, v in losses.items()}
            metrics |= {f"curriculum/{k}": float(v) for k, v in self.curriculum.stats().items()}
            elapsed = time.perf_counter() - start
            metrics |= {
                "perf/env_steps_per_s": self.env.num_envs * steps / elapsed,
                "perf/collect_s": collect,
                "perf/update_s": elapsed - collect,
                "perf/wall_s": wall_before + time.perf_counter() - began,
                "ppo/learning_rate": float(self.alg.learning_rate),
                "iteration": float(self.iteration),
            }
            self.history.append(metrics)
            self.torch_rng = torch.get_rng_state()
            if writer is not None:
                for key, value in metrics.items():
                    writer.add_scalar(key, value, self.iteration)
            if progress_fn is not None:
                budget = None if self.config.max_minutes is None else 60 * self.config.max_minutes
                progress_fn(Progress(self.iteration, until, metrics, time.perf_counter() - began, budget))
            out_of_time = time.perf_counter() >= deadline
            last = self.iteration == until or out_of_time
            if run_dir is not None and (self.iteration % self.config.save_interval == 0 or last):
                self.save(run_dir / "checkpoints" / f"iter_{self.iteration:05d}.pt")
                self.save(run_dir / "checkpoints" / "last.pt")
            if out_of_time:
                break
        if writer is not None:
            writer.close()

    def _update_autocast(self) -> torch.autocast:
        """bfloat16 autocast around the updates when the config asks for it (a no-op context otherwise)."""
        device_type = torch.device(self.config.device).type
        return torch.autocast(device_type, dtype=torch.bfloat16, enabled=self.config.update_precision == "bf16")


def _mean_logs(logs: list[dict[str, float]]) -> dict[str, float]:
    """Mean over the rollout's steps of every logged scalar (episode stats: over the steps that had any)."""
    keys = {k for log in logs for k in log}
    return {k: float(np.mean([log[k] for log in logs if k in log])) for k in sorted(keys)}


def load_checkpoint(path: Path) -> dict[str, Any]:
    """A hacl checkpoint, loaded with ``weights_only=True``; one clear error for anything else."""
    try:
        state = torch.load(path, weights_only=True, map_location="cpu")
    except FileNotFoundError:
        raise HaclError(f"no checkpoint at {path}") from None
    except Exception:
        raise HaclError(f"{path} is not a readable hacl checkpoint (corrupt, or not a torch file)") from None
    found = state.get("format") if isinstance(state, dict) else None
    if isinstance(found, str) and found.startswith("hacl-checkpoint-") and found != CHECKPOINT_FORMAT:
        raise HaclError(f"{path} was written by another hacl version ({found}; this one reads {CHECKPOINT_FORMAT})")
    if found != CHECKPOINT_FORMAT:
        raise HaclError(f"{path} is not a hacl checkpoint")
    return state


def prepare_run_dir(config: TrainConfig, resume: bool) -> Path:
    """Create (or, to resume, find) the run folder, failing early and clearly if it cannot be written."""
    run_dir = config.run_dir
    if resume:
        if not (run_dir / "checkpoints" / "last.pt").exists():
            raise HaclError(f"nothing to resume in {run_dir}: no checkpoints/last.pt")
        return run_dir
    if (run_dir / "checkpoints").exists() and any((run_dir / "checkpoints").iterdir()):
        raise HaclError(f"{run_dir} already holds a run: pass --resume to continue it, or another --run-name")
    try:
        (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
        probe = run_dir / ".write_test"
        probe.write_bytes(b"\0" * (1 << 20))  # a full disk fails here, before any training
        probe.unlink()
    except OSError as err:
        raise HaclError(f"cannot write to {run_dir}: {err.strerror}") from None
    (run_dir / "config.yaml").write_text(yaml.safe_dump(plain(config), sort_keys=False))
    return run_dir


def config_from_checkpoint(state: dict[str, Any]) -> TrainConfig:
    """The TrainConfig a checkpoint was trained with."""
    return build_config(TrainConfig, state["config"], "the checkpoint's config")


def run_training(config: TrainConfig, progress_fn: ProgressFn | None = None) -> Path:
    """``hacl train``: a new run folder with config, TensorBoard scalars, checkpoints and report.md."""
    trainer = Trainer(config)  # bad names and values fail here, before the run folder exists
    run_dir = prepare_run_dir(config, resume=False)
    trainer.train(config.iterations, run_dir, progress_fn)
    write_report(run_dir, config, trainer.history)
    return run_dir


def resume_training(
    run_dir: Path,
    iterations: int | None = None,
    progress_fn: ProgressFn | None = None,
    max_minutes: float | None = None,
) -> Path:
    """``hacl train --resume RUN``: continue RUN from checkpoints/last.pt to ``iterations`` (default: the run's),
    within ``max_minutes`` of this invocation (default: the run's budget, if it had one)."""
    run_dir = Path(run_dir)
    state = load_checkpoint(run_dir / "checkpoints" / "last.pt")
    saved = config_from_checkpoint(state)
    config = dataclasses.replace(
        saved,
        iterations=iterations or saved.iterations,
        max_minutes=max_minutes if max_minutes is not None else saved.max_minutes,
        log_dir=run_dir.parent,
        run_name=run_dir.name,
    )
    trainer = Trainer(config)
    prepare_run_dir(config, resume=True)
    trainer.load(run_dir / "checkpoints" / "last.pt")
    trainer.train(config.iterations, run_dir, progress_fn)
    write_report(run_dir, config, trainer.history)
    return run_dir
