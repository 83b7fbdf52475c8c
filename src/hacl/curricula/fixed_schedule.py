"""``fixed_schedule``: uniform commands in a box that widens by a fixed rule (legged_gym / RMA style).

Two rules, as config:
- ``reward`` (legged_gym's command curriculum): when the mean episode ``r_lin`` over the last
  ``window_episodes`` episodes exceeds ``reward_fraction`` of its maximum (1.0), every axis grows by the
  grid's step;
- ``episodes``: every axis grows by the step every ``every_episodes`` episodes, whatever happens.

Commands are uniform in the box (cells weighted by their volume inside it), with no per-bin memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

from hacl.curricula.base import Curriculum, normalise, register, tensor
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class FixedScheduleConfig:
    rule: Literal["reward", "episodes"] = "reward"
    """'reward': grow when the windowed mean r_lin beats reward_fraction; 'episodes': grow on a timer."""
    reward_fraction: float = 0.8
    """legged_gym: widen when the tracking reward exceeds 0.8 of its maximum."""
    window_episodes: int = 500
    """Episodes averaged for one decision of the reward rule."""
    every_episodes: int = 20_000
    """Episodes between two widenings under the episodes rule."""

    def __post_init__(self) -> None:
        if self.rule not in ("reward", "episodes"):
            raise HaclError(f"unknown fixed_schedule rule '{self.rule}' (known: reward, episodes)")
        if self.window_episodes < 1 or self.every_episodes < 1:
            raise HaclError("fixed_schedule.window_episodes and every_episodes must be >= 1")


@register
class FixedSchedule(Curriculum):
    name = "fixed_schedule"
    config_class = FixedScheduleConfig

    def __init__(self, grid: CommandGrid, config: FixedScheduleConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self._half_width = grid.initial.copy()
        self._window_sum = 0.0
        self._window_count = 0

    @property
    def half_width(self) -> np.ndarray:
        return self._half_width

    def probabilities(self) -> np.ndarray:
        return normalise(np.zeros(self.grid.num_bins), self.volume())

    def _grow(self) -> None:
        self._half_width = np.minimum(self._half_width + self.grid.step, self.grid.limits)

    def _update(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> None:
        cfg = self.config
        if cfg.rule == "episodes":
            before = self.num_episodes // cfg.every_episodes
            after = (self.num_episodes + len(bin_ids)) // cfg.every_episodes
            for _ in range(after - before):
                self._grow()
            return
        self._window_sum += float(r_lin.sum())
        self._window_count += len(r_lin)
        if self._window_count >= cfg.window_episodes:
            if self._window_sum / self._window_count > cfg.reward_fraction:
                self._grow()
            self._window_sum, self._window_count = 0.0, 0

    def _state(self) -> dict[str, Any]:
        return {
            "half_width": tensor(self._half_width),
            "window": torch.tensor([self._window_sum, float(self._window_count)], dtype=torch.float64),
        }

    def _load_state(self, state: dict[str, Any]) -> None:
        self._half_width = state["half_width"].numpy().copy()
        self._window_sum, count = (float(x) for x in state["window"])
        self._window_count = int(count)
