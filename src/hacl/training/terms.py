"""Which training terms a run's config asks for: its curriculum's own (:meth:`Curriculum.training_terms`) and the
recipe's damping warm-up."""

from __future__ import annotations

from typing import Any

from hacl.curricula.base import Curriculum
from hacl.curricula.terms import TerrainLevels, TrainingTerm
from hacl.envs.model import model_joint_damping
from hacl.envs.training_terms import DampingWarmup
from hacl.training.config import TrainConfig


def training_terms(config: TrainConfig, curriculum: Curriculum) -> list[TrainingTerm]:
    """The curriculum's own terms, counting iterations in PPO's steps per env, then the recipe's damping warm-up."""
    terms: list[TrainingTerm] = list(curriculum.training_terms(config.ppo.num_steps_per_env))
    if config.damping_warmup_iterations > 0:
        start = model_joint_damping(config.env)
        terms.append(DampingWarmup(config.damping_warmup_iterations, config.ppo.num_steps_per_env, start))
    return terms


def moved_into_the_env(state: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint's env state with its training terms' state: a checkpoint written before the env held them
    kept the terrain levels' move counts in the curriculum's state."""
    env = state["env"]
    if "training_terms" in env:
        return env
    sampler = state["curriculum"].get("sampler", {}) if isinstance(state["curriculum"], dict) else {}
    moved = {TerrainLevels.name: {"moves": sampler["moves"]}} if "moves" in sampler else {}
    return env | {"training_terms": moved}
