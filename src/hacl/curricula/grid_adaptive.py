"""``grid_adaptive``: the grid curriculum of Margolis et al., *Rapid Locomotion via RL* (RSS 2022).

Bins start at weight 1 if they meet the initial box and 0 elsewhere, and are drawn with ``p = w / sum(w)``
(by overlap with the active box, eq. 9). An episode whose mean tracking rewards beat every threshold
(r_lin > 0.8, r_ang > 0.5, the signal divided by the full episode length) is a success, and, as in
Margolis' update:

- its own bin gains ``bump`` (0.2) once per update call;
- every bin whose centre lies within ``local_range`` of the successful bin's centre on every axis (itself
  included) gains ``bump`` per success, so the bumps of several successes in one call add up;

weights are clipped to 1 and never fall. ``local_range`` is in command units, as Margolis', and where
this project's grid forces a choice the default says so: Margolis' 0.55 reaches the adjacent ~0.5-wide
bins; on the paper's grid the vx cells are 0.7 m/s wide, so 0.55 would never reach a neighbour and the box
could not grow in vx: the default is 0.75 m/s (the adjacent vx cell, not the one after). The yaw-rate
cells are 0.4 rad/s wide and keep 0.55 (the adjacent cell). Margolis' Go1/Mini Cheetah grid has no lateral
axis to spread along, so vy gets 0 (no vy neighbours: vy stays in the initial box).

The active box is the initial box widened to hold every bin that gained weight outside it: the range
grows through the neighbour bumps, not through eq. 10.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy import ndimage

from hacl.curricula.base import Curriculum, Events, draw_bins, normalise, register, tensor
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


def check_local_range(local_range: tuple[float, ...], where: str) -> None:
    if len(local_range) != 3 or min(local_range) < 0:
        raise HaclError(f"{where}.local_range needs 3 values >= 0 (vx, vy, wz)")


@dataclass(frozen=True)
class GridAdaptiveConfig:
    r_lin_threshold: float = 0.8
    """Episode-mean r_lin an episode must beat (Margolis: 0.8)."""
    r_ang_threshold: float = 0.5
    """Episode-mean r_ang an episode must beat (Margolis: 0.5)."""
    bump: float = 0.2
    """Weight added to a successful bin and to each bin within local_range, per success (Margolis: 0.2)."""
    local_range: tuple[float, float, float] = (0.75, 0.0, 0.55)
    """Neighbourhood half-size (vx m/s, vy m/s, wz rad/s) between bin centres (Margolis: 0.55 on ~0.5-wide
    bins; here 0.75 on vx to reach the adjacent 0.7 m/s cell, 0 on vy, which Margolis' grid lacks)."""
    initial_cells: Literal["overlap", "centre"] = "overlap"
    """The cells at weight 1 from the start: those that meet the initial box ('overlap', every sampler's rule
    here), or those whose centre lies in it ('centre': Margolis' ``set_to``; 2 vx cells of [-1, 1] instead of 4)."""
    commands_in: Literal["box", "cell"] = "box"
    """Where a command lands: uniform in its cell ∩ the active box, cells drawn by weight x overlap ('box', eq. 9,
    every sampler's rule here), or anywhere in its cell, cells drawn by weight alone ('cell': Margolis)."""

    def __post_init__(self) -> None:
        check_local_range(self.local_range, "grid_adaptive")
        if not 0 < self.bump <= 1:
            raise HaclError(f"grid_adaptive.bump must lie in (0, 1], got {self.bump}")


class NeighbourBumps:
    """Where Margolis' update bumps: a successful bin once per update call, and every bin whose centre lies
    within ``local_range`` of a successful bin's centre on every axis once per success; and the box that holds
    every weighted bin. Used by ``grid_adaptive`` and HACL's ``weight_rule="bump"``."""

    def __init__(
        self, grid: CommandGrid, local_range: tuple[float, float, float], initial_cells: str = "overlap"
    ) -> None:
        self.grid = grid
        if initial_cells == "centre":
            low = grid.box_low(grid.initial)
            self.initial_cells = np.all((grid.centers >= low) & (grid.centers <= grid.initial), axis=1)
        else:
            self.initial_cells = grid.active_mask(grid.initial)
        # bin centres are a cell width apart: the neighbours within local_range are whole cells on each axis
        reach = np.floor(np.asarray(local_range) / grid.cell_width + 1e-9).astype(int)
        self._neighbourhood = np.ones(2 * reach + 1)

    def counts(self, bin_ids: np.ndarray, success: np.ndarray) -> np.ndarray:
        """(N,) how many bumps each bin gets from these events (0 off the reachable grid)."""
        successes = np.bincount(bin_ids[success], minlength=self.grid.num_bins).astype(np.float64)
        near = ndimage.convolve(self.grid.as_volume(successes), self._neighbourhood, mode="constant").reshape(-1)
        return np.where(self.grid.reachable, (successes > 0) + np.rint(near), 0.0)

    def hull(self, weights: np.ndarray, half_width: np.ndarray) -> np.ndarray:
        """``half_width`` widened to hold every bin outside the initial box that gained weight."""
        grown = (weights > 0) & ~self.initial_cells
        if not grown.any():
            return half_width
        g = self.grid  # a floored backward side (grid.reverse_vx_limit) reaches no further than its floor
        edge = np.maximum(g.cell_high[grown], -np.maximum(g.cell_low[grown], g.floor)).max(axis=0)
        return np.minimum(np.maximum(half_width, edge), g.limits)


@register
class GridAdaptive(Curriculum):
    name = "grid_adaptive"
    config_class = GridAdaptiveConfig

    def __init__(self, grid: CommandGrid, config: GridAdaptiveConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.bumps = NeighbourBumps(grid, config.local_range, config.initial_cells)
        self.weights = self.bumps.initial_cells.astype(np.float64)
        self._half_width = grid.initial.copy()

    @property
    def half_width(self) -> np.ndarray:
        return self._half_width

    def probabilities(self) -> np.ndarray:
        if self.config.commands_in == "cell":  # Margolis: p = w / sum(w), whatever part of the cell the box holds
            return normalise(self.weights, self.grid.reachable.astype(np.float64))
        return normalise(self.weights, self.volume())

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        if self.config.commands_in == "box":
            return super()._draw(n)
        bins = draw_bins(self.probabilities(), n, self.rng)
        return bins, self.grid.sample_in_cells(bins, self.grid.limits, self.rng)  # the whole cell

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        cfg = self.config
        success = (r_lin > cfg.r_lin_threshold) & (r_ang > cfg.r_ang_threshold)
        if not success.any():
            return
        self.weights = np.minimum(self.weights + cfg.bump * self.bumps.counts(bin_ids, success), 1.0)
        self._half_width = self.bumps.hull(self.weights, self._half_width)

    def _sampler_state(self) -> dict[str, Any]:
        return {"weights": tensor(self.weights), "half_width": tensor(self._half_width)}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].numpy().copy()
        self._half_width = state["half_width"].numpy().copy()

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        return {
            "mean_weight": float(self.weights[self.weights > 0].mean()),
            "weighted_bins": float((self.weights > 0).sum()),
        }
