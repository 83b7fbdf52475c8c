"""The recipe's training term: the damping warm-up of the fast recipe (a curriculum's own terms are in
:mod:`hacl.curricula.terms`, with the :class:`~hacl.curricula.terms.TrainingTerm` interface)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hacl.curricula.terms import TrainingTerm

if TYPE_CHECKING:
    from hacl.envs.locomotion import LocomotionEnv


class DampingWarmup(TrainingTerm):
    """The leg joints' passive damping falls linearly from ``start`` (per leg joint: the robot model's own, e.g.
    menagerie's 1-2 N m s / rad for the Go1) to the env's own over ``iterations`` training iterations; from the
    iteration that ends the warm-up on, the env keeps its own. The damped robot learns to walk sooner, the
    undamped one runs faster."""

    name = "damping_warmup"

    def __init__(self, iterations: int, steps_per_iteration: int, start: np.ndarray) -> None:
        self.iterations, self.steps_per_iteration, self.start = iterations, steps_per_iteration, start
        self.final: np.ndarray | None = None
        """The env's own damping of the leg joints (read from its model at the first step)."""

    def at_step(self, env: LocomotionEnv) -> None:
        if self.final is None:
            self.final = env.model.dof_damping[env.leg_dofs].copy()
        iteration = env.step_count // self.steps_per_iteration
        if iteration <= self.iterations:
            share = 1.0 - iteration / self.iterations
            env.dof_damping[:, env.leg_dofs] = self.final + share * (self.start - self.final)
