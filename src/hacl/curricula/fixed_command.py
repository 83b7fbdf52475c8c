"""``fixed_command``: fixed commands per env. Not a curriculum: for evaluation sweeps, play and tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.curricula.base import Curriculum, EnvIds, Events, register
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class FixedCommandConfig:
    commands: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0),)
    """(vx m/s, vy m/s, wz rad/s) rows; env i always gets row i mod len. Used as given (may lie outside the grid)."""


@register
class FixedCommand(Curriculum):
    name = "fixed_command"
    config_class = FixedCommandConfig

    def __init__(self, grid: CommandGrid, config: FixedCommandConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.commands = np.asarray(config.commands, dtype=np.float32).reshape(-1, 3)
        if len(self.commands) == 0:
            raise HaclError("fixed_command needs at least one command")
        self.command_bins = grid.bin_of(self.commands)

    @property
    def half_width(self) -> np.ndarray:
        return np.maximum(np.abs(self.commands).max(axis=0), 1e-6)

    def probabilities(self) -> np.ndarray:
        p = np.bincount(self.command_bins, minlength=self.grid.num_bins).astype(np.float64)
        return p / p.sum()

    def sample(self, env_ids: EnvIds) -> tuple[np.ndarray, np.ndarray]:
        ids = np.arange(env_ids) if isinstance(env_ids, int) else np.asarray(env_ids, dtype=np.int64)
        rows = ids % len(self.commands)
        return self.command_bins[rows], self.commands[rows].copy()

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        return self.sample(n)

    def _learn(self, events: Events) -> None:
        """Fixed commands learn nothing."""
