"""A SURROGATE learner over the command grid, for testing and comparing curricula in seconds.

This is not a robot and its numbers are not locomotion results. It keeps a competence ``c(b)`` in
[0, 1] per bin and mimics two facts the paper relies on:

- *competence spreads*: an episode in bin b teaches b and its neighbours (a Gaussian kernel in cells),
  and teaches only as much as the best competence around b allows, so skill grows outward from what is
  already mastered;
- *training far beyond the frontier hurts* ("a wide initial range destabilises learning"): every
  episode in a bin whose neighbourhood is below ``frontier_competence`` shrinks all competences a little.

An episode's tracking rewards are noisy readings of the competence of its bin before it learns:
``r_lin = c + noise`` and ``r_ang = 0.3 + 0.7 c + noise``, clipped to [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class SurrogateConfig:
    """Dynamics of the surrogate learner (no physical units: it is a toy)."""

    learning_rate: float = 0.1
    """Competence an episode teaches, spread over its neighbourhood."""
    spread_cells: float = 1.0
    """Standard deviation, in cells, of the kernel that spreads what an episode teaches."""
    frontier_competence: float = 0.3
    """Neighbourhood competence below which an episode is 'far beyond the frontier'."""
    harm: float = 0.003
    """Relative competence lost per iteration when every episode of it is far beyond the frontier."""
    noise: float = 0.05
    """Standard deviation of the reward noise."""
    initial_competence: float = 0.9
    """Competence of the cells that meet the grid's initial box; 0 elsewhere."""

    def __post_init__(self) -> None:
        if min(self.learning_rate, self.spread_cells, self.noise, self.harm) < 0:
            raise HaclError("surrogate: learning_rate, spread_cells, noise and harm must be >= 0")


class SurrogateLearner:
    """The surrogate: ``run_episodes(bins) -> (r_lin, r_ang)``, learning from every batch it runs."""

    def __init__(self, grid: CommandGrid, config: SurrogateConfig | None = None, seed: int = 0) -> None:
        self.grid = grid
        self.config = config or SurrogateConfig()
        self.rng = np.random.default_rng(seed)
        self.competence = np.where(grid.active_mask(grid.initial), self.config.initial_competence, 0.0)

    def neighbourhood_competence(self) -> np.ndarray:
        """Best competence in each bin's 3x3x3 neighbourhood: how learnable the bin is now."""
        return ndimage.maximum_filter(self.grid.as_volume(self.competence), size=3, mode="nearest").reshape(-1)

    def run_episodes(self, bin_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One episode per bin id: the rewards they earn, then what the learner takes from them."""
        cfg = self.config
        c = self.competence[bin_ids]
        noise = cfg.noise * self.rng.standard_normal((2, len(bin_ids)))
        r_lin = np.clip(c + noise[0], 0.0, 1.0)
        r_ang = np.clip(0.3 + 0.7 * c + noise[1], 0.0, 1.0)

        reach = self.neighbourhood_competence()
        taught = np.bincount(bin_ids, weights=reach[bin_ids], minlength=self.grid.num_bins)
        spread = ndimage.gaussian_filter(self.grid.as_volume(taught), cfg.spread_cells, mode="constant")
        self.competence = 1.0 - (1.0 - self.competence) * np.exp(-cfg.learning_rate * spread.reshape(-1))
        far = float(np.mean(reach[bin_ids] < cfg.frontier_competence)) if len(bin_ids) else 0.0
        self.competence *= np.exp(-cfg.harm * far)
        return r_lin, r_ang

    def mastered_fraction(self, threshold: float = 0.8) -> float:
        """Share of all bins of the full box with competence above ``threshold``."""
        return float(np.mean(self.competence > threshold))

    def mastered_vx(self, threshold: float = 0.8) -> float:
        """Largest |vx| cell centre, of bins with vy and wz near 0, whose competence beats ``threshold``."""
        centers = self.grid.centers
        near_zero = (np.abs(centers[:, 1]) <= self.grid.cell_width[1]) & (
            np.abs(centers[:, 2]) <= self.grid.cell_width[2]
        )
        good = near_zero & (self.competence > threshold)
        return float(np.abs(centers[good, 0]).max()) if good.any() else 0.0
