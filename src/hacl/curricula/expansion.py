"""Range expansion of the active command box (paper eq. 10), used by HACL, UCB and Thompson sampling.

``v_max <- min(v_max + (dv, dv, dw), V)`` on a success. The paper does not say what the success is
measured on, and its Fig. 3 shows vx, vy and wz growing at different rates, which one joint rule cannot
produce. So each axis is judged on its own frontier: the active cells that hold the box's edge on that
axis, by default only where the two other axes stay inside the initial box (``judged_on="core"``: a
faster vx is judged at modest sideways and turn commands, not at the box's corners, where a Go1 at
vx 1.5, vy 1, wz 2.5 never tracks 0.8 and the box stalled for 270 iterations with ``"edge"``). Events that
land in them are accumulated; once ``min_episodes`` of them have arrived the axis grows if the window
succeeds, and the window starts again either way. What succeeds is ``success_rule``: ``"share"`` (the
default, chosen by measurement: docs/curricula.md), at least ``success_share`` of its episodes beat both
thresholds (Margolis et al.: 0.8 and 0.5), each on its own (grid_adaptive's per-episode success, voted over the
window), so that a few falls, which score ~0, do not veto a frontier the policy otherwise tracks; or
``"mean"``, the window's mean ``r_lin`` and mean ``r_ang`` both beat them.

Episodes end about an episode length after they were drawn, and a frontier cell is wider than a step (a
0.7 m/s vx cell against a 0.5 m/s step), so after a step the episodes still in flight, drawn under the old
box, land in the new frontier cells. Given the events' commands, an axis's window counts only episodes
commanded beyond the edge before its last step (:attr:`RangeExpansion.judged_from`): the step from 2.0 to 2.5
is judged on commands above 2.0, never on those drawn while the box ended at 2.0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

from hacl.curricula.base import Curriculum
from hacl.curricula.grid import AXES, EDGE_TOLERANCE, CommandGrid
from hacl.errors import HaclError

FLOAT32_TOLERANCE = 1e-6
"""Commands reach the curriculum as float32: one drawn at an edge may round a little above it."""


@dataclass(frozen=True)
class ExpansionConfig:
    """When the active box grows."""

    r_lin_threshold: float = 0.8
    """r_lin a frontier episode ('share') or the window's mean ('mean') must beat (Margolis et al.: 0.8)."""
    r_ang_threshold: float = 0.5
    """r_ang a frontier episode ('share') or the window's mean ('mean') must beat (Margolis et al.: 0.5)."""
    min_episodes: int = 50
    """Frontier episodes per axis averaged for one decision (the update window)."""
    judged_on: Literal["core", "edge"] = "core"
    """An axis's frontier: its edge cells within the initial box on the other axes ('core'), or all of them
    ('edge', corners included)."""
    success_rule: Literal["mean", "share"] = "share"
    """When a window succeeds: at least ``success_share`` of its episodes beat both thresholds ('share', the
    default), or its mean r_lin and mean r_ang do ('mean', the literal reading)."""
    success_share: float = 0.5
    """'share' rule: the fraction of a window's episodes that must each beat both thresholds."""

    def __post_init__(self) -> None:
        if self.min_episodes < 1:
            raise HaclError(f"expansion.min_episodes must be >= 1, got {self.min_episodes}")
        if not 0 < self.success_share <= 1:
            raise HaclError(f"expansion.success_share must lie in (0, 1], got {self.success_share}")


class RangeExpansion:
    """The active box and its per-axis frontier windows."""

    def __init__(self, grid: CommandGrid, config: ExpansionConfig) -> None:
        self.grid = grid
        self.config = config
        self.half_width = grid.initial.copy()
        self._sums = np.zeros((3, 3))  # per axis: summed r_lin, r_ang and successes of frontier episodes
        self._counts = np.zeros(3, dtype=np.int64)
        self.last_window = np.full((3, 3), np.nan)
        """Per axis, the last decided window's mean r_lin, mean r_ang and success share (for the log)."""
        self.judged_from = np.zeros(3)
        """Per axis, the edge before its last step (0 before the first): only an episode commanded beyond it on
        that axis, so drawn from the current box, judges the current edge (when the events carry commands)."""
        self._set_frontier()

    def observe(
        self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray, commands: np.ndarray | None = None
    ) -> bool:
        """Feed finished episodes (and their commands, where known); grow the axes whose frontier window
        succeeded. True if the box grew."""
        grew = False
        cfg = self.config
        for axis in range(3):
            if self.half_width[axis] >= self.grid.limits[axis]:
                continue
            on_frontier = self.axis_frontiers[axis][bin_ids]
            if commands is not None:
                on_frontier &= np.abs(commands[:, axis]) > self.judged_from[axis] + FLOAT32_TOLERANCE
            lin, ang = r_lin[on_frontier], r_ang[on_frontier]
            successes = np.sum((lin > cfg.r_lin_threshold) & (ang > cfg.r_ang_threshold))
            self._sums[axis] += (lin.sum(), ang.sum(), successes)
            self._counts[axis] += len(lin)
            if self._counts[axis] >= cfg.min_episodes:
                window = self._sums[axis] / self._counts[axis]
                self.last_window[axis] = window
                mean_lin, mean_ang, share = window
                if cfg.success_rule == "share":
                    succeeded = share >= cfg.success_share
                else:
                    succeeded = mean_lin > cfg.r_lin_threshold and mean_ang > cfg.r_ang_threshold
                if succeeded:
                    self.judged_from[axis] = self.half_width[axis]
                    self.half_width[axis] = min(self.half_width[axis] + self.grid.step[axis], self.grid.limits[axis])
                    grew = True
                self._sums[axis] = 0.0
                self._counts[axis] = 0
        if grew:
            self._set_frontier()
        return grew

    def _set_frontier(self) -> None:
        """Recompute the frontier masks of the current box (only when it changes: samplers read them per draw)."""
        core = self.grid.initial if self.config.judged_on == "core" else None
        self.axis_frontiers = self.grid.frontier_masks(self.half_width, core)
        """(3, N): each axis's frontier cells, where its window collects episodes."""
        self.open_frontier = self.grid.open_frontier(self.half_width, core)
        """Cells on the edge of an axis that can still grow: where eq. 10's next decisions are judged."""
        self.open_axis_frontiers = self.axis_frontiers[self.half_width < self.grid.limits]
        """(open axes, N): each growing axis's own frontier cells (their union is ``open_frontier``)."""

    def state_dict(self) -> dict:
        return {
            "half_width": torch.from_numpy(self.half_width.copy()),
            "sums": torch.from_numpy(self._sums.copy()),
            "counts": torch.from_numpy(self._counts.copy()),
            "last_window": torch.from_numpy(self.last_window.copy()),
            "judged_from": torch.from_numpy(self.judged_from.copy()),
        }

    def load_state_dict(self, state: dict) -> None:
        self.half_width = state["half_width"].numpy().astype(np.float64).copy()
        self._sums = state["sums"].numpy().astype(np.float64).copy()
        self._counts = state["counts"].numpy().astype(np.int64).copy()
        # a log-only value that checkpoints before 2026-12-16 lack: unknown until the next decision
        last_window = state.get("last_window", torch.full((3, 3), float("nan")))
        self.last_window = last_window.numpy().astype(np.float64).copy()
        # states written before episodes were judged by their commands: the edge one step back
        grown = self.half_width > self.grid.initial + EDGE_TOLERANCE
        judged_from = np.where(grown, np.maximum(self.half_width - self.grid.step, 0.0), 0.0)
        self.judged_from = state.get("judged_from", torch.from_numpy(judged_from)).numpy().astype(np.float64).copy()
        self._set_frontier()


class ExpandingCurriculum(Curriculum):
    """A sampler whose active box follows eq. 10. Subclasses learn from events in :meth:`_learn`."""

    def __init__(self, grid: CommandGrid, config: Any, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.expansion = RangeExpansion(grid, config.expansion)
        self.expands = True

    @property
    def half_width(self) -> np.ndarray:
        return self.expansion.half_width

    @property
    def active(self) -> np.ndarray:
        """Mask of the cells that meet the active box."""
        return self.grid.active_mask(self.half_width)

    def frontier(self) -> np.ndarray:
        """The cells eq. 10 judges (by ``expansion.judged_on``)."""
        return self.expansion.open_frontier

    def _frontier_stats(self, p: np.ndarray) -> dict[str, float]:
        """Per axis, the share of draws its frontier gets (0 once it stopped growing) and what its last
        decided window measured (from the first decision on)."""
        if not self.expands:
            return {}
        growing = self.half_width < self.grid.limits
        out = {}
        for axis, cells, open_, window in zip(
            AXES, self.expansion.axis_frontiers, growing, self.expansion.last_window, strict=True
        ):
            out[f"frontier_draw_share_{axis}"] = float(p[cells].sum()) if open_ else 0.0
            if np.isfinite(window[0]):
                out[f"window_r_lin_{axis}"], out[f"window_success_share_{axis}"] = float(window[0]), float(window[2])
        return out
