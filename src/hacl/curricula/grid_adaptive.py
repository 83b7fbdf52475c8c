"""``grid_adaptive``: the grid curriculum of Margolis et al., *Rapid Locomotion via RL* (RSS 2022).

Bins start at weight 1 if they meet the initial box and 0 elsewhere. An episode whose mean tracking
rewards beat every threshold (r_lin > 0.8, r_ang > 0.5) raises its bin, and every bin within
``neighbour_cells`` of it on each axis, by ``bump`` (0.2), clipped to 1; weights never fall. Bins are
drawn with ``p = w / sum(w)``. Margolis' ``local_range`` of 0.55 m/s on 0.5 m/s bins reaches the
adjacent bins, so the default here is one cell on each axis, diagonals included.

The active box is the initial box widened to hold every bin that gained weight outside it: the range
grows through the neighbour bumps, not through eq. 10.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from hacl.curricula.base import Curriculum, normalise, register, tensor
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class GridAdaptiveConfig:
    r_lin_threshold: float = 0.8
    """Episode-mean r_lin an episode must beat (Margolis: 0.8)."""
    r_ang_threshold: float = 0.5
    """Episode-mean r_ang an episode must beat (Margolis: 0.5)."""
    bump: float = 0.2
    """Weight added to a successful bin and its neighbours (Margolis: 0.2)."""
    neighbour_cells: tuple[int, int, int] = (1, 1, 1)
    """Neighbourhood half-size in cells per axis (Margolis' local_range 0.55 on 0.5-wide bins: 1)."""

    def __post_init__(self) -> None:
        if len(self.neighbour_cells) != 3 or min(self.neighbour_cells) < 0:
            raise HaclError("grid_adaptive.neighbour_cells needs 3 values >= 0")
        if not 0 < self.bump <= 1:
            raise HaclError(f"grid_adaptive.bump must lie in (0, 1], got {self.bump}")


@register
class GridAdaptive(Curriculum):
    name = "grid_adaptive"
    config_class = GridAdaptiveConfig

    def __init__(self, grid: CommandGrid, config: GridAdaptiveConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self._initial_cells = grid.active_mask(grid.initial)
        self.weights = self._initial_cells.astype(np.float64)
        self._structure = np.ones([2 * k + 1 for k in config.neighbour_cells], dtype=bool)
        self._half_width = grid.initial.copy()

    @property
    def half_width(self) -> np.ndarray:
        return self._half_width

    def probabilities(self) -> np.ndarray:
        return normalise(self.weights, self.volume())

    def _update(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> None:
        cfg = self.config
        success = (r_lin > cfg.r_lin_threshold) & (r_ang > cfg.r_ang_threshold)
        if not success.any():
            return
        seeds = np.zeros(self.grid.num_bins, dtype=bool)
        seeds[bin_ids[success]] = True
        bumped = ndimage.binary_dilation(self.grid.as_volume(seeds), structure=self._structure).reshape(-1)
        self.weights[bumped] = np.minimum(self.weights[bumped] + cfg.bump, 1.0)
        grown = (self.weights > 0) & ~self._initial_cells
        if grown.any():
            edge = np.maximum(self.grid.cell_high[grown], -self.grid.cell_low[grown]).max(axis=0)
            self._half_width = np.minimum(np.maximum(self._half_width, edge), self.grid.limits)

    def _state(self) -> dict[str, Any]:
        return {"weights": tensor(self.weights), "half_width": tensor(self._half_width)}

    def _load_state(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].numpy().copy()
        self._half_width = state["half_width"].numpy().copy()

    def _stats(self) -> dict[str, float]:
        return {
            "mean_weight": float(self.weights[self.weights > 0].mean()),
            "weighted_bins": float((self.weights > 0).sum()),
        }
