"""``ucb``: per-bin upper confidence bound on the utility (Auer et al. 2002; paper eq. 15).

``w(b) = mean_u(b) + c * sqrt(2 ln t / n_b)``, with ``u = alpha r_lin + (1 - alpha) r_ang`` the same
utility as HACL's, ``n_b`` the episodes seen in bin b and ``t`` all episodes seen. A bin never visited
counts as ``n_b = 1`` with the optimistic mean ``unvisited_mean`` (1.0, the largest reward), so every
weight stays finite. Weights are normalised over the active cells as in eq. 8; the active box follows
eq. 10.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hacl.curricula.base import Events, normalise, register, tensor
from hacl.curricula.expansion import ExpandingCurriculum, ExpansionConfig
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class UCBConfig:
    alpha: float = 0.5
    """Utility mix, as HACL's eq. 6."""
    exploration: float = 1.0
    """Scale c of the bonus (eq. 15: 1)."""
    unvisited_mean: float = 1.0
    """Mean utility assumed for a bin never visited (optimism)."""
    eps: float = 1e-3
    """Floor added before normalising (eq. 8)."""
    expansion: ExpansionConfig = field(default_factory=ExpansionConfig)

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0 or self.exploration < 0 or self.eps <= 0:
            raise HaclError("ucb: alpha must lie in [0, 1], exploration >= 0 and eps > 0")


@register
class UCB(ExpandingCurriculum):
    name = "ucb"
    config_class = UCBConfig

    def __init__(self, grid: CommandGrid, config: UCBConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.utility_sum = np.zeros(grid.num_bins)
        self.counts = np.zeros(grid.num_bins)

    def weights(self) -> np.ndarray:
        visited = self.counts > 0
        mean = np.where(visited, self.utility_sum / np.maximum(self.counts, 1), self.config.unvisited_mean)
        t = max(self.counts.sum(), 1.0)
        return mean + self.config.exploration * np.sqrt(2.0 * np.log(t) / np.maximum(self.counts, 1))

    def probabilities(self) -> np.ndarray:
        return normalise(self.weights(), self.volume(), self.config.eps)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        a = self.config.alpha
        n = self.grid.num_bins
        self.utility_sum += np.bincount(bin_ids, a * r_lin + (1 - a) * r_ang, minlength=n)
        self.counts += np.bincount(bin_ids, minlength=n)

    def _sampler_state(self) -> dict[str, Any]:
        return {"utility_sum": tensor(self.utility_sum), "counts": tensor(self.counts)}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.utility_sum = state["utility_sum"].numpy().copy()
        self.counts = state["counts"].numpy().copy()

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        return {
            "visited_bins": float((self.counts > 0).sum()),
            "mean_weight": float(self.weights()[self.active].mean()),
        }
