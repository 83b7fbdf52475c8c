"""``self_paced``: a self-paced context distribution (SPDL, Klink et al., NeurIPS 2020 / JMLR 2021).

Commands are drawn from a diagonal Gaussian ``p = N(mu, diag(sigma^2))`` over the normalised box
``[-1, 1]^3``, truncated to it. It starts matching the initial box (``mu = 0``, ``sigma`` of a uniform
over it) and is moved toward the target, ``N(0, diag(1/3))``, the moment-matched stand-in for a uniform
over the full box. Every ``update_every`` episodes it solves the performance-constrained SPDL step
(Klink et al. 2021, eq. 8):

    min_p KL(p || target)   s.t.   J(p) >= delta,   KL(p || q) <= kl_bound

where ``q`` is the current distribution and ``J(p)`` the self-normalised importance-sampled mean
utility ``u = alpha r_lin + (1 - alpha) r_ang`` of the buffered episodes (tasks are their bin centres).
If even ``q`` falls short of ``delta``, the step maximises ``J(p)`` inside the trust region instead.
KL terms ignore the truncation. The range grows only as far as the distribution moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize
from scipy.special import ndtr

from hacl.curricula.base import Curriculum, Events, register, tensor
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError


def gaussian_kl(mu_p: np.ndarray, sd_p: np.ndarray, mu_q: np.ndarray, sd_q: np.ndarray) -> float:
    """KL(p || q) between diagonal Gaussians."""
    return float(np.sum(np.log(sd_q / sd_p) + (sd_p**2 + (mu_p - mu_q) ** 2) / (2 * sd_q**2) - 0.5))


def _log_density(x: np.ndarray, mu: np.ndarray, sd: np.ndarray) -> np.ndarray:
    return np.sum(-0.5 * ((x - mu) / sd) ** 2 - np.log(sd), axis=1)


@dataclass(frozen=True)
class SelfPacedConfig:
    alpha: float = 0.5
    """Utility mix, as HACL's eq. 6."""
    delta: float = 0.65
    """Mean utility the distribution must keep (0.5 * 0.8 + 0.5 * 0.5, the success thresholds)."""
    kl_bound: float = 0.05
    """Largest KL(p || q) of one step (the trust region)."""
    update_every: int = 250
    """Episodes buffered between two steps."""
    min_sd: float = 1e-3
    """Smallest standard deviation, in normalised units."""

    def __post_init__(self) -> None:
        if self.kl_bound <= 0 or self.update_every < 2 or self.min_sd <= 0:
            raise HaclError("self_paced: kl_bound and min_sd must be positive and update_every >= 2")


@register
class SelfPaced(Curriculum):
    name = "self_paced"
    config_class = SelfPacedConfig

    def __init__(self, grid: CommandGrid, config: SelfPacedConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.mu = np.zeros(3)
        self.sd = grid.initial / grid.limits / np.sqrt(3.0)
        self.target_mu = np.zeros(3)
        self.target_sd = np.full(3, 1.0 / np.sqrt(3.0))
        self.buffer = np.zeros((0, 4))  # rows: normalised task (3), utility
        self._tasks = grid.centers / grid.limits

    @property
    def half_width(self) -> np.ndarray:
        return self.grid.limits

    def probabilities(self) -> np.ndarray:
        """Exact cell masses of the truncated diagonal Gaussian."""
        low = self.grid.cell_low / self.grid.limits
        high = self.grid.cell_high / self.grid.limits
        mass = ndtr((high - self.mu) / self.sd) - ndtr((low - self.mu) / self.sd)  # (N, 3)
        p = np.prod(np.clip(mass, 0.0, None), axis=1) * self.grid.reachable
        return p / p.sum()

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        x = self.mu + self.sd * self.rng.standard_normal((n, 3))
        for _ in range(32):  # truncation by rejection; what is still outside after that is clipped
            outside = np.flatnonzero(np.any(np.abs(x) > 1.0, axis=1))
            if len(outside) == 0:
                break
            x[outside] = self.mu + self.sd * self.rng.standard_normal((len(outside), 3))
        commands = self.grid.clip(x * self.grid.limits)  # a floored backward side clips too (grid.reverse_vx_limit)
        return self.grid.bin_of(commands), commands.astype(np.float32)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        a = self.config.alpha
        rows = np.concatenate([self._tasks[bin_ids], (a * r_lin + (1 - a) * r_ang)[:, None]], axis=1)
        self.buffer = np.concatenate([self.buffer, rows])
        if len(self.buffer) >= self.config.update_every:
            self._step()
            self.buffer = np.zeros((0, 4))

    def _step(self) -> None:
        cfg = self.config
        x, utility = self.buffer[:, :3], self.buffer[:, 3]
        log_q = _log_density(x, self.mu, self.sd)
        mu_q, sd_q = self.mu.copy(), self.sd.copy()

        def unpack(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return np.clip(theta[:3], -1.0, 1.0), np.exp(np.clip(theta[3:], np.log(cfg.min_sd), np.log(10.0)))

        def performance(theta: np.ndarray) -> float:
            mu, sd = unpack(theta)
            w = np.exp(np.clip(_log_density(x, mu, sd) - log_q, -50.0, 50.0))
            return float(np.sum(w * utility) / np.sum(w))

        def trust(theta: np.ndarray) -> float:
            return cfg.kl_bound - gaussian_kl(*unpack(theta), mu_q, sd_q)

        theta0 = np.concatenate([mu_q, np.log(sd_q)])
        constraints = [{"type": "ineq", "fun": trust}]
        if performance(theta0) >= cfg.delta:
            constraints.append({"type": "ineq", "fun": lambda t: performance(t) - cfg.delta})
            objective = lambda t: gaussian_kl(*unpack(t), self.target_mu, self.target_sd)  # noqa: E731
        else:
            objective = lambda t: -performance(t)  # noqa: E731
        result = optimize.minimize(objective, theta0, method="SLSQP", constraints=constraints)
        if np.all(np.isfinite(result.x)) and trust(result.x) >= -1e-6:
            self.mu, self.sd = (np.array(v) for v in unpack(result.x))

    def _sampler_state(self) -> dict[str, Any]:
        return {"mu": tensor(self.mu), "sd": tensor(self.sd), "buffer": tensor(self.buffer)}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.mu = state["mu"].numpy().copy()
        self.sd = state["sd"].numpy().copy()
        self.buffer = state["buffer"].numpy().copy()

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        out = {}
        for i, axis in enumerate(("vx", "vy", "wz")):
            out[f"{axis}_mean"] = float(self.mu[i] * self.grid.limits[i])
            out[f"{axis}_sd"] = float(self.sd[i] * self.grid.limits[i])
        return out | {"kl_to_target": gaussian_kl(self.mu, self.sd, self.target_mu, self.target_sd)}
