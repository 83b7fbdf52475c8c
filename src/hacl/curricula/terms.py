"""Training terms: what training changes in the env while it runs, beside the command sampler's commands.

mjlab and Isaac Lab call these curriculum terms. A curriculum declares its own
(:meth:`hacl.curricula.base.Curriculum.training_terms`): RMA's penalty ramp (the reward's curriculum of Kumar et
al. 2021), the terrain levels of a terrain progression (legged_gym's terrain curriculum) and the clock of
legged_gym's command schedule; the recipe adds the damping warm-up (:mod:`hacl.envs.training_terms`). A term acts
on the env at two moments, before each control step (:meth:`TrainingTerm.at_step`) and when episodes end
(:meth:`TrainingTerm.at_reset`, with their env ids); it owns its state, which is checkpointed with the env, and
its log statistics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import torch

if TYPE_CHECKING:
    from hacl.envs.locomotion import LocomotionEnv


class TrainingTerm:
    """A change to the env over training. Every hook is optional: the default leaves the env alone."""

    name = "term"

    def at_step(self, env: LocomotionEnv) -> None:
        """Before each control step (``env.step_count`` control steps have been taken)."""

    def at_reset(self, env: LocomotionEnv, ids: np.ndarray) -> None:
        """When the episodes of envs ``ids`` have ended, after the sampler heard of them, before they restart."""

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`'s state (empty for a checkpoint written before the term kept any)."""

    def stats(self) -> dict[str, float]:
        return {}


class PenaltyRamp(TrainingTerm):
    """RMA's reward curriculum: every penalty term (a reward term with a negative scale) is multiplied by ``k``,
    which starts at ``k0`` and rises as ``k <- k ** exponent`` once per training iteration, so that the policy
    first learns to move and only then to move economically. ``k`` is a pure function of the env's step count,
    so a resumed run continues the ramp exactly; a step's ``k`` is that of the iteration its count ends in."""

    name = "penalty_ramp"

    def __init__(self, initial_scale: float, exponent: float, steps_per_iteration: int) -> None:
        self.initial_scale, self.exponent, self.steps_per_iteration = initial_scale, exponent, steps_per_iteration
        self.scale = initial_scale

    def at_step(self, env: LocomotionEnv) -> None:
        iteration = (env.step_count + 1) // self.steps_per_iteration
        self.scale = float(self.initial_scale ** (self.exponent**iteration))
        env.penalty_scale = self.scale

    def stats(self) -> dict[str, float]:
        return {"penalty_scale": self.scale}


class TerrainLevels(TrainingTerm):
    """legged_gym's terrain curriculum over the env's terrains, in the order of ``EnvConfig.terrain.kinds``
    (easiest first): an env whose episode walked farther than ``promote_distance_m`` moves up a level, one that
    walked less than ``demote_fraction`` of the distance its command asked for (``|v_cmd| x episode length``)
    moves down, and one that climbs past the last level goes to a random level, so that the hardest terrain
    never empties the easy ones. It draws from ``rng``: the generator of the terrain progression that declares it,
    one seeded stream per run."""

    name = "terrain_levels"

    def __init__(self, promote_distance_m: float, demote_fraction: float, rng: np.random.Generator) -> None:
        self.promote_distance_m, self.demote_fraction, self.rng = promote_distance_m, demote_fraction, rng
        self.moves = np.zeros(2)
        """Episodes that moved their env up, down."""

    def next_levels(self, levels: np.ndarray, walked_m: np.ndarray, commanded_m: np.ndarray, count: int) -> np.ndarray:
        """Each env's next level from its current one and how far it walked and was asked to walk."""
        up = walked_m > self.promote_distance_m
        down = (walked_m < self.demote_fraction * commanded_m) & ~up
        new = np.maximum(levels + up.astype(np.int64) - down.astype(np.int64), 0)
        past_top = new >= count
        new[past_top] = self.rng.integers(0, count, int(past_top.sum()))
        self.moves += (up.sum(), down.sum())
        return new

    def at_reset(self, env: LocomotionEnv, ids: np.ndarray) -> None:
        count = len(env.terrain.kinds)
        if count < 2:
            return
        commanded = np.linalg.norm(env.commands[ids, :2], axis=1) * env.config.episode_length_s
        env.terrain.place(ids, self.next_levels(env.terrain_level[ids], env.episode_distance[ids], commanded, count))

    def state_dict(self) -> dict[str, Any]:
        return {"moves": torch.from_numpy(self.moves.copy())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if "moves" in state:
            self.moves = state["moves"].numpy().copy()

    def stats(self) -> dict[str, float]:
        return {"terrain_moves_up": float(self.moves[0]), "terrain_moves_down": float(self.moves[1])}


class ScheduleClock(TrainingTerm):
    """legged_gym judges its command schedule once per episode length of the env's clock: before each step, the
    clock says (:attr:`judging`) whether the episodes that end in it are judged. The schedule that declares it
    reads it; without a clock (the surrogate test bed, one batch of whole episodes per call) every call is judged."""

    name = "schedule_clock"

    def __init__(self) -> None:
        self.judging = True

    def at_step(self, env: LocomotionEnv) -> None:
        self.judging = (env.step_count + 1) % env.max_episode_steps == 0  # the count once it is taken
