"""Which training terms a run's config asks for (hacl.envs.training_terms): its curriculum's and the recipe's."""

from __future__ import annotations

from typing import Any

from hacl.curricula.base import Curriculum
from hacl.curricula.fixed_schedule import FixedScheduleConfig
from hacl.curricula.rma import RMAConfig
from hacl.curricula.terrain_progression import TerrainProgressionConfig
from hacl.envs.model import model_joint_damping
from hacl.envs.training_terms import DampingWarmup, PenaltyRamp, ScheduleClock, TerrainLevels, TrainingTerm
from hacl.training.config import TrainConfig


def training_terms(config: TrainConfig, curriculum: Curriculum) -> list[TrainingTerm]:
    """From the curriculum config: RMA's penalty ramp, a terrain progression's levels and the clock of legged_gym's
    schedule (which rma and terrain_progression command by); and the recipe's damping warm-up."""
    terms: list[TrainingTerm] = []
    chosen = config.curriculum
    if isinstance(chosen, RMAConfig):
        terms.append(PenaltyRamp(chosen.initial_penalty_scale, chosen.penalty_exponent, chosen.steps_per_iteration))
    if isinstance(chosen, FixedScheduleConfig) and chosen.rule == "reward":  # rma and terrain_progression too
        terms.append(ScheduleClock(curriculum))
    if isinstance(chosen, TerrainProgressionConfig):
        terms.append(TerrainLevels(chosen.promote_distance_m, chosen.demote_fraction, curriculum.rng))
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
