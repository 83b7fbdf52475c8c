"""``thompson``: Thompson sampling with a Beta posterior per bin (Chapelle & Li 2011; paper eq. 14).

An episode is a success when its mean tracking rewards beat the thresholds (r_lin > 0.8, r_ang > 0.5).
Each bin keeps ``Beta(successes + 1, failures + 1)``; at every :meth:`sample` call one ``theta_b`` is
drawn per bin and used as its weight (eq. 14 in place of eq. 7), normalised over the active cells with
eq. 8. :meth:`probabilities` reports the distribution of the posterior means, for logging. The active
box follows eq. 10.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hacl.curricula.base import Events, draw_bins, normalise, register, tensor
from hacl.curricula.expansion import ExpandingCurriculum, ExpansionConfig
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class ThompsonConfig:
    r_lin_threshold: float = 0.8
    """Episode-mean r_lin an episode must beat to count as a success."""
    r_ang_threshold: float = 0.5
    """Episode-mean r_ang an episode must beat to count as a success."""
    eps: float = 1e-3
    """Floor added before normalising (eq. 8)."""
    expansion: ExpansionConfig = field(default_factory=ExpansionConfig)

    def __post_init__(self) -> None:
        if self.eps <= 0:
            raise HaclError(f"thompson.eps must be positive, got {self.eps}")


@register
class Thompson(ExpandingCurriculum):
    name = "thompson"
    config_class = ThompsonConfig

    def __init__(self, grid: CommandGrid, config: ThompsonConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.successes = np.zeros(grid.num_bins)
        self.failures = np.zeros(grid.num_bins)

    def probabilities(self) -> np.ndarray:
        mean = (self.successes + 1) / (self.successes + self.failures + 2)
        return normalise(mean, self.volume(), self.config.eps)

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        theta = self.rng.beta(self.successes + 1, self.failures + 1)
        bins = draw_bins(normalise(theta, self.volume(), self.config.eps), n, self.rng)
        return bins, self.grid.sample_in_cells(bins, self.half_width, self.rng)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        cfg = self.config
        success = (r_lin > cfg.r_lin_threshold) & (r_ang > cfg.r_ang_threshold)
        n = self.grid.num_bins
        self.successes += np.bincount(bin_ids[success], minlength=n)
        self.failures += np.bincount(bin_ids[~success], minlength=n)

    def _sampler_state(self) -> dict[str, Any]:
        return {"successes": tensor(self.successes), "failures": tensor(self.failures)}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.successes = state["successes"].numpy().copy()
        self.failures = state["failures"].numpy().copy()

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        seen = self.successes + self.failures
        return {
            "visited_bins": float((seen > 0).sum()),
            "success_rate": float(self.successes.sum() / max(seen.sum(), 1)),
        }
