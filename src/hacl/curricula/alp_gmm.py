"""``alp_gmm``: absolute learning progress with Gaussian mixtures (Portelas et al., CoRL 2019).

Tasks are commands, written as normalised bin centres in [-1, 1]^3. When an episode of bin b ends with
utility ``u = alpha r_lin + (1 - alpha) r_ang``, its absolute learning progress is
``|u - u_prev(b)|``, with ``u_prev`` the utility of the previous episode of that bin (0 for a first
visit: nothing was known before). Every ``fit_every`` episodes (at most once per update call) GMMs with
2..10 components are fitted on the last ``window`` (task, ALP) pairs and the one of lowest AIC is kept.
A command is then drawn uniformly over the full box with probability ``random_fraction`` (0.2), and
otherwise from a Gaussian chosen in proportion to its mean ALP (clipped to the box). Until the first
fit every command is uniform. The whole box is open from the start: the range grows only as far as the
mixture wanders.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import multivariate_normal
from sklearn.mixture import GaussianMixture

from hacl.curricula.base import Curriculum, Events, normalise, register, tensor
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


@dataclass(frozen=True)
class ALPGMMConfig:
    alpha: float = 0.5
    """Utility mix, as HACL's eq. 6."""
    fit_every: int = 250
    """Episodes between two GMM fits (Portelas: 250)."""
    window: int = 250
    """Most recent (task, ALP) pairs the GMMs are fitted on."""
    min_components: int = 2
    """Fewest GMM components tried (Portelas: 2)."""
    max_components: int = 10
    """Most GMM components tried (Portelas: 10); the lowest AIC wins."""
    random_fraction: float = 0.2
    """Share of commands drawn uniformly over the box (Portelas: 20 %)."""

    def __post_init__(self) -> None:
        if not 1 <= self.min_components <= self.max_components:
            raise HaclError("alp_gmm: need 1 <= min_components <= max_components")
        if not 0.0 <= self.random_fraction <= 1.0:
            raise HaclError(f"alp_gmm.random_fraction must lie in [0, 1], got {self.random_fraction}")
        if self.fit_every < 1 or self.window < self.max_components:
            raise HaclError("alp_gmm: fit_every must be >= 1 and window >= max_components")


@register
class ALPGMM(Curriculum):
    name = "alp_gmm"
    config_class = ALPGMMConfig

    def __init__(self, grid: CommandGrid, config: ALPGMMConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.last_utility = np.zeros(grid.num_bins)
        self.history = np.zeros((0, 4))  # rows: normalised task (3), ALP
        self.since_fit = 0
        self.gmm_weights = np.zeros(0)
        self.gmm_means = np.zeros((0, 4))
        self.gmm_covariances = np.zeros((0, 4, 4))
        self._uniform = normalise(np.zeros(grid.num_bins), grid.overlap_volume(grid.limits))
        self._tasks = grid.centers / grid.limits

    @property
    def half_width(self) -> np.ndarray:
        return self.grid.limits

    def _component_probabilities(self) -> np.ndarray:
        alp = np.clip(self.gmm_means[:, 3], 0.0, None)
        return alp / alp.sum() if alp.sum() > 0 else np.full(len(alp), 1.0 / len(alp))

    def probabilities(self) -> np.ndarray:
        """The mixture's density at the cell centres blended with the uniform share (for logging)."""
        if len(self.gmm_weights) == 0:
            return self._uniform
        density = np.zeros(self.grid.num_bins)
        for q, mean, cov in zip(self._component_probabilities(), self.gmm_means, self.gmm_covariances, strict=True):
            density += q * multivariate_normal(mean[:3], cov[:3, :3], allow_singular=True).pdf(self._tasks)
        rf = self.config.random_fraction
        return rf * self._uniform + (1 - rf) * normalise(np.clip(density, 0.0, None), self._uniform)

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        grid = self.grid
        commands = grid.floor + self.rng.random((n, 3)) * (grid.limits - grid.floor)
        if len(self.gmm_weights):
            from_gmm = np.flatnonzero(self.rng.random(n) >= self.config.random_fraction)
            k = self.rng.choice(len(self.gmm_weights), size=len(from_gmm), p=self._component_probabilities())
            z = self.rng.standard_normal((len(from_gmm), 3))
            chol = np.linalg.cholesky(self.gmm_covariances[:, :3, :3] + 1e-9 * np.eye(3))
            x = self.gmm_means[k, :3] + np.einsum("nij,nj->ni", chol[k], z)
            commands[from_gmm] = grid.clip(x * grid.limits)
        return self.grid.bin_of(commands), commands.astype(np.float32)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        a = self.config.alpha
        utility = a * r_lin + (1 - a) * r_ang
        # Each event is compared with the previous episode of its bin, which may be earlier in this batch.
        order = np.argsort(bin_ids, kind="stable")
        bins, u = bin_ids[order], utility[order]
        first = np.r_[True, bins[1:] != bins[:-1]]
        previous = np.r_[0.0, u[:-1]]
        previous[first] = self.last_utility[bins[first]]
        alp = np.empty_like(utility)
        alp[order] = np.abs(u - previous)
        last = np.r_[bins[1:] != bins[:-1], True]
        self.last_utility[bins[last]] = u[last]
        rows = np.concatenate([self._tasks[bin_ids], alp[:, None]], axis=1)
        self.history = np.concatenate([self.history, rows])[-self.config.window :]
        self.since_fit += len(bin_ids)
        if self.since_fit >= self.config.fit_every and len(self.history) >= self.config.max_components:
            self._fit()
            self.since_fit = 0

    def _fit(self) -> None:
        cfg = self.config
        best, best_aic = None, np.inf
        for k in range(cfg.min_components, cfg.max_components + 1):
            gmm = GaussianMixture(k, covariance_type="full", random_state=int(self.rng.integers(2**31)))
            gmm.fit(self.history)
            aic = gmm.aic(self.history)
            if aic < best_aic:
                best, best_aic = gmm, aic
        self.gmm_weights, self.gmm_means, self.gmm_covariances = best.weights_, best.means_, best.covariances_

    def _sampler_state(self) -> dict[str, Any]:
        return {
            "last_utility": tensor(self.last_utility),
            "history": tensor(self.history),
            "since_fit": self.since_fit,
            "gmm": [tensor(self.gmm_weights), tensor(self.gmm_means), tensor(self.gmm_covariances)],
        }

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.last_utility = state["last_utility"].numpy().copy()
        self.history = state["history"].numpy().copy()
        self.since_fit = int(state["since_fit"])
        self.gmm_weights, self.gmm_means, self.gmm_covariances = (t.numpy().copy() for t in state["gmm"])

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        return {
            "gmm_components": float(len(self.gmm_weights)),
            "mean_alp": float(self.history[:, 3].mean()) if len(self.history) else 0.0,
        }
