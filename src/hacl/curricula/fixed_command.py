"""``fixed_command``: every env gets the same command. Not a curriculum: for evaluation, play and tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.curricula.base import Curriculum, register
from hacl.curricula.grid import CommandGrid


@dataclass(frozen=True)
class FixedCommandConfig:
    command: tuple[float, float, float] = (1.0, 0.0, 0.0)
    """(vx m/s, vy m/s, wz rad/s), used as given (it may lie outside the grid's limits)."""


@register
class FixedCommand(Curriculum):
    name = "fixed_command"
    config_class = FixedCommandConfig

    def __init__(self, grid: CommandGrid, config: FixedCommandConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.command = np.asarray(config.command, dtype=np.float32)
        self.bin = int(grid.bin_of(self.command)[0])

    @property
    def half_width(self) -> np.ndarray:
        return np.maximum(np.abs(self.command), 1e-6)

    def probabilities(self) -> np.ndarray:
        p = np.zeros(self.grid.num_bins)
        p[self.bin] = 1.0
        return p

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        return np.full(n, self.bin, dtype=np.int64), np.tile(self.command, (n, 1))

    def _update(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> None:
        return None
