"""``fixed_schedule``: uniform commands in a box that widens by a fixed rule (legged_gym's command curriculum).

Two rules, as config:
- ``reward`` (legged_gym, Rudin et al. 2022): once per episode length of the env's clock, the episodes ending
  at that step are judged: if their mean ``r_lin`` (divided by the full episode length) exceeds
  ``reward_fraction`` of its maximum (1.0), the box widens by the grid's step on the ``grow_axes`` (legged_gym:
  lin_vel_x only). The env's clock is the schedule's training term (:class:`hacl.curricula.terms.ScheduleClock`,
  which :meth:`FixedSchedule.training_terms` declares); without one (the surrogate test bed, one batch of whole
  episodes per call) every call is judged;
- ``episodes``: the ``grow_axes`` widen by the step every ``every_episodes`` episodes, whatever happens.

Commands are uniform in the box (cells weighted by their volume inside it), with no per-bin memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from hacl.curricula.base import Curriculum, Events, normalise, register, tensor
from hacl.curricula.grid import AXES, CommandGrid
from hacl.curricula.terms import ScheduleClock, TrainingTerm
from hacl.errors import HaclError


@dataclass(frozen=True)
class FixedScheduleConfig:
    rule: Literal["reward", "episodes"] = "reward"
    """'reward': legged_gym's rule, judged once per episode length; 'episodes': grow on a timer."""
    reward_fraction: float = 0.8
    """legged_gym: widen when the tracking reward exceeds 0.8 of its maximum."""
    grow_axes: tuple[Literal["vx", "vy", "wz"], ...] = ("vx",)
    """Axes that widen (legged_gym: lin_vel_x only; the others stay at the initial box)."""
    every_episodes: int = 20_000
    """Episodes between two widenings under the episodes rule."""

    def __post_init__(self) -> None:
        if not self.grow_axes:
            raise HaclError(f"fixed_schedule.grow_axes must name some of {', '.join(AXES)}")
        if self.every_episodes < 1:
            raise HaclError("fixed_schedule.every_episodes must be >= 1")


@register
class FixedSchedule(Curriculum):
    name = "fixed_schedule"
    config_class = FixedScheduleConfig

    def __init__(self, grid: CommandGrid, config: FixedScheduleConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self._half_width = grid.initial.copy()
        self._growth = np.where(np.isin(AXES, config.grow_axes), grid.step, 0.0)
        self.clock: ScheduleClock | None = None
        """The env's clock, once :meth:`training_terms` declared it: whether the next update's episodes are judged."""

    @property
    def half_width(self) -> np.ndarray:
        return self._half_width

    def probabilities(self) -> np.ndarray:
        return normalise(np.zeros(self.grid.num_bins), self.volume())

    def _grow(self) -> None:
        self._half_width = np.minimum(self._half_width + self._growth, self.grid.limits)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin = events.bins, events.r_lin
        cfg = self.config
        if cfg.rule == "episodes":
            before = self.num_episodes // cfg.every_episodes
            after = (self.num_episodes + len(bin_ids)) // cfg.every_episodes
            for _ in range(after - before):
                self._grow()
            return
        judging = self.clock is None or self.clock.judging
        if judging and r_lin.mean() > cfg.reward_fraction:
            self._grow()

    def training_terms(self, steps_per_iteration: int) -> tuple[TrainingTerm, ...]:
        """The reward rule's clock (the episodes rule needs none)."""
        if self.config.rule != "reward":
            return ()
        self.clock = ScheduleClock()
        return (self.clock,)

    def _sampler_state(self) -> dict[str, Any]:
        return {"half_width": tensor(self._half_width)}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self._half_width = state["half_width"].numpy().copy()
