"""HACL: the history-aware meta-sampler with HA-Greedy weights (paper section III, eqs. 3-11).

Each :meth:`update` is one step ``t`` of the paper:

1. the predictor is trained on the new events, in time order, by one Adam step on the MSE between
   observed and predicted ``[r_lin, r_ang]`` (eq. 11); its hidden state runs through the events (eq. 3);
2. every active bin is scored from the latest hidden state, ``mu(b) = g(h, onehot(b))`` (eq. 5), and
   ``u(b) = alpha * r_lin_hat(b) + (1 - alpha) * r_ang_hat(b)`` (eq. 6);
3. the weights move with ``u`` (eq. 7, by ``weight_rule``) and ``pi_meta`` normalises them (eq. 8);
4. the active box grows on a frontier success (eq. 10, :mod:`hacl.curricula.expansion`).

Sampling is two-stage (eq. 9): ``b ~ pi_meta``, then a command uniform in ``cell(b) ∩ active box``.

Eq. 7 as printed (``weight_rule="paper"``), ``w <- clip(w + kappa u, 0, 1)``, only raises weights when
rewards lie in [0, 1]: every bin reaches 1 within ``1 / (kappa u)`` updates and ``pi_meta`` turns
uniform, so the history stops mattering. The default reading, ``"leaky"``, is the paper's text ("chooses
the bins with the highest predicted return while ignoring the low-return bins"):
``w <- clip((1 - lambda) w + kappa u, 0, 1)`` has the fixed point ``kappa u / lambda`` (``= u`` at the
defaults), so ``pi_meta`` ranks bins by predicted return for the whole run: ``pi ∝ exp(z / T)``, ``z`` the
weight relative to the spread of the active weights (``ranking="spread"``; ``"absolute"``,
``pi ∝ (w + eps)^(1 / T)``, turns uniform once every bin is predicted high); and floors on the frontier
cells (a share of what uniform sampling would give each, and a share of all draws for each growing axis)
keep the frontier that eq. 10 judges from starving. ``"centered"`` (``u - mean_active(u)``) is kept for
comparison.

``"bump"`` is eq. 7 as the first author's public follow-up code applies it (``RewardThresholdCurriculum`` in
``go2_gym/envs/base/curriculum.py`` of github.com/prakharmishra27/morfic-rl): Margolis et al.'s grid
curriculum (``grid_adaptive``), whose weights start at 1 on the initial box and 0 elsewhere and are bumped
where an episode succeeded and around it, with the bump ``kappa u(b)`` instead of a constant, and
``pi_meta = w / sum(w)``. The support grows through the neighbour bumps (no eq. 10 step, unless
``expand_by_eq10``). docs/curricula.md sets the readings side by side.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import torch
from scipy import stats as scipy_stats

from hacl.curricula.base import Events, normalise, register, tensor
from hacl.curricula.expansion import ExpandingCurriculum, ExpansionConfig
from hacl.curricula.grid import CommandGrid
from hacl.curricula.grid_adaptive import NeighbourBumps, check_local_range
from hacl.curricula.predictors import PredictorName, RewardPredictor, detach_state, make_predictor
from hacl.errors import HaclError

WEIGHT_RULE_ROWS = {"leaky": "hacl", "bump": "hacl (authors' code)", "paper": "hacl (eq. 7 as printed)"}
"""The Table II row of each reading of eq. 7 the tables train."""


@dataclass(frozen=True)
class HACLConfig:
    """HA-Greedy and its predictor; defaults are the paper's where it gives one."""

    predictor: PredictorName = "gru"
    """Reward predictor: recurrent (rnn, lstm, gru) or the non-history ablations (mlp, cnn)."""
    alpha: float = 0.5
    """Utility mix u = alpha r_lin + (1 - alpha) r_ang (eq. 6; the paper gives no value)."""
    kappa: float = 0.2
    """HA-Greedy step size (eq. 7: 0.2)."""
    eps: float = 1e-3
    """Floor added to every active weight before normalising (eq. 8: 1e-3) under the paper and centered rules,
    and the absolute ranking's; the spread ranking and the bump rule do not use it."""
    weight_rule: Literal["leaky", "paper", "centered", "bump"] = "leaky"
    """'leaky': w <- clip((1 - leak) w + kappa u, 0, 1), pi ranks bins by predicted return (default);
    'paper': eq. 7 as printed (weights only rise; pi turns uniform); 'centered': u minus its active mean;
    'bump': the authors' code, w <- clip(w + kappa u, 0, 1) only where grid_adaptive would bump."""
    leak: float = 0.2
    """lambda of the leaky rule: the weights follow kappa u / lambda (= u at kappa = lambda = 0.2)."""
    ranking: Literal["spread", "absolute"] = "spread"
    """Leaky rule, how weights become pi_meta: 'spread' ranks a bin by its weight relative to the spread over the
    active cells, pi ∝ exp(z / spread_temperature) with z the weight's z-score, so pi_meta stays shaped when
    every predicted return is high (default); 'absolute', pi ∝ (w + eps)^(1 / temperature), flattens then."""
    spread_temperature: float = 1.0
    """'spread' ranking: a bin one standard deviation above the active mean is drawn e^(1/T) as often."""
    temperature: float = 0.1
    """'absolute' ranking: pi ∝ (w + eps)^(1 / temperature); below 1 sharpens the ranking by predicted return
    (docs/curricula.md has how 0.1 was chosen)."""
    frontier_floor: float = 0.5
    """Leaky rule: an open frontier cell (where eq. 10 judges) is drawn at least this fraction as often as
    under uniform sampling of the box, whatever its predicted return."""
    uniform_share: float = 0.5
    """Leaky rule: this share of the draws is uniform over the active box (epsilon-greedy), the rest follows
    the ranking, so that cells the policy cannot yet track are still trained on (a greedy ranking starves the
    forward cells of a Go1 that walks backward first: docs/curricula.md)."""
    axis_frontier_share: float = 0.1
    """Leaky rule: each growing axis's frontier cells together get at least this share of the draws (spread
    over them by volume), so that an axis whose frontier is a thin slice of a wide box (vx once wz has grown)
    is still judged and trained on; 0 switches it off (docs/curricula.md)."""
    local_range: tuple[float, float, float] = (0.75, 0.0, 0.55)
    """Bump rule: the neighbourhood a success bumps, between bin centres (vx m/s, vy m/s, wz rad/s), as
    grid_adaptive's (the authors' code passes Margolis' 0.5; 0.75 reaches the adjacent 0.7 m/s vx cell)."""
    success_thresholds: tuple[float, float] = (0.8, 0.5)
    """Bump rule: the episode-mean (r_lin, r_ang) an episode must beat to bump its bin (Margolis: 0.8, 0.5)."""
    expand_by_eq10: bool = False
    """Bump rule: draw only inside eq. 10's box as well (the authors' code has no eq. 10 step: False)."""
    stateless: bool = False
    """Start every update's events from the predictor's initial hidden state, as the authors' code does (its RNN
    runs one step from a zero state each call): nothing of the history is carried but the weights."""
    initial_weight: float = 0.0
    """Weight of a bin before its first update (all equal: pi_meta starts uniform)."""
    compare_predictor: PredictorName | None = None
    """Diagnostic: a second predictor and weight set fed the same events, never sampled from; stats()
    reports the KL divergence of pi_meta from its distribution (e.g. 'mlp' beside the default 'gru')."""
    hidden_dim: int = 64
    """Hidden size of the recurrent cell and of the head's MLP."""
    embed_dim: int = 32
    """Size of the head's bin embedding (the one-hot's first layer)."""
    bptt_length: int = 64
    """Events per truncated back-propagation window of a recurrent predictor."""
    learning_rate: float = 1e-3
    """Adam step size of the predictor (eq. 11)."""
    max_grad_norm: float = 1.0
    """Gradient-norm clip of the predictor's update."""
    expansion: ExpansionConfig = field(default_factory=ExpansionConfig)
    """When the active box grows (eq. 10)."""

    @property
    def row(self) -> str:
        """Its Table II row: ``hacl``, and which reading of eq. 7 where it is not the default."""
        return WEIGHT_RULE_ROWS.get(self.weight_rule, f"hacl ({self.weight_rule})")

    @property
    def label(self) -> str:
        """``hacl-<predictor>``, and ``-<weight_rule>`` where the reading of eq. 7 is not the default."""
        rule = "" if self.weight_rule == HACLConfig.weight_rule else f"-{self.weight_rule}"
        return f"hacl-{self.predictor}{rule}"

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0:
            raise HaclError(f"hacl.alpha must lie in [0, 1], got {self.alpha}")
        if min(self.kappa, self.eps, self.temperature, self.spread_temperature) <= 0:
            raise HaclError(
                f"hacl.kappa, eps, temperature and spread_temperature must be positive, got {self.kappa}, "
                f"{self.eps}, {self.temperature}, {self.spread_temperature}"
            )
        if not 0.0 < self.leak <= 1.0 or not 0.0 <= self.frontier_floor <= 1.0:
            raise HaclError(
                f"hacl.leak must lie in (0, 1] and hacl.frontier_floor in [0, 1], "
                f"got {self.leak} and {self.frontier_floor}"
            )
        if not 0.0 <= self.uniform_share <= 1.0:
            raise HaclError(f"hacl.uniform_share must lie in [0, 1], got {self.uniform_share}")
        if not 0.0 <= self.axis_frontier_share <= 1.0 / 3.0:
            raise HaclError(f"hacl.axis_frontier_share must lie in [0, 1/3], got {self.axis_frontier_share}")
        check_local_range(self.local_range, "hacl")
        if len(self.success_thresholds) != 2:
            raise HaclError("hacl.success_thresholds needs 2 values (r_lin, r_ang)")
        if not 0.0 <= self.initial_weight <= 1.0:
            raise HaclError(f"hacl.initial_weight must lie in [0, 1], got {self.initial_weight}")
        if min(self.hidden_dim, self.embed_dim, self.bptt_length) < 1 or self.learning_rate <= 0:
            raise HaclError("hacl.hidden_dim, embed_dim, bptt_length and learning_rate must be positive")


class OnlinePredictor:
    """A reward predictor trained online on the event stream, with its optimiser and hidden state."""

    def __init__(self, name: str, config: HACLConfig, grid: CommandGrid, seed: int) -> None:
        self.config = config
        self.model: RewardPredictor = make_predictor(
            name, grid.shape, config.hidden_dim, config.embed_dim, config.bptt_length, seed
        )
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.learning_rate)
        self.state = self.model.initial_state()
        self.last_loss = float("nan")

    @torch.inference_mode(False)
    @torch.enable_grad()
    def observe(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> float:
        """One gradient step of eq. 11 over the events (truncated BPTT over this batch). Returns the loss.

        Grad is switched on here on purpose: trainers (rsl-rl among them) step envs under
        ``torch.inference_mode()``, and the curriculum learns inside that step.
        """
        bins = torch.from_numpy(bin_ids)
        rewards = torch.from_numpy(np.stack([r_lin, r_ang], axis=1).astype(np.float32))
        start = self.model.initial_state() if self.config.stateless else self.state
        predicted, new_state = self.model.forward_events(bins, rewards, start)
        loss = torch.mean(torch.sum((rewards - predicted) ** 2, dim=1))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.config.max_grad_norm)
        self.optimizer.step()
        self.state = detach_state(new_state)
        self.last_loss = float(loss.detach())
        return self.last_loss

    @torch.no_grad()
    def score_all(self) -> np.ndarray:
        """Predicted ``[r_lin, r_ang]`` of every bin from the current hidden state: (N, 2). The state was run
        through the events with the weights before this update's Adam step, the head scores with those after."""
        return self.model.score_all(self.state).numpy().astype(np.float64)

    def state_dict(self) -> dict[str, Any]:
        state = self.state
        if isinstance(state, tuple):
            state = list(state)
        return {
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "hidden": state,
            "last_loss": self.last_loss,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        hidden = state["hidden"]
        self.state = tuple(hidden) if isinstance(hidden, list) else hidden
        self.last_loss = float(state["last_loss"])


class HAGreedy:
    """A predictor and the bin weights it drives (eqs. 5-8): HACL's sampler, or its diagnostic twin."""

    def __init__(self, predictor: str, config: HACLConfig, grid: CommandGrid, seed: int) -> None:
        self.config = config
        self.predictor = OnlinePredictor(predictor, config, grid, seed)
        self.bumps = NeighbourBumps(grid, config.local_range) if config.weight_rule == "bump" else None
        if self.bumps is None:
            self.weights = np.full(grid.num_bins, config.initial_weight)
        else:  # the authors' code: the initial box's bins at 1, the rest at 0 (walk-these-ways' set_to)
            self.weights = self.bumps.initial_cells.astype(np.float64)
        self.utility = np.zeros(grid.num_bins)
        """u(b) of eq. 6 at the last update (before centring)."""

    def learn(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray, active: np.ndarray) -> None:
        """Train the predictor on the events, score every bin, move the active weights (eq. 7 by rule)."""
        cfg = self.config
        self.predictor.observe(bin_ids, r_lin, r_ang)
        predicted = self.predictor.score_all()
        self.utility = u = cfg.alpha * predicted[:, 0] + (1.0 - cfg.alpha) * predicted[:, 1]
        if self.bumps is not None:
            lin_threshold, ang_threshold = cfg.success_thresholds
            success = (r_lin > lin_threshold) & (r_ang > ang_threshold)
            if success.any():
                bumps = self.bumps.counts(bin_ids, success)
                self.weights = np.clip(self.weights + cfg.kappa * u * bumps, 0.0, 1.0)
            return
        w = self.weights[active]
        if cfg.weight_rule == "leaky":
            w = (1.0 - cfg.leak) * w + cfg.kappa * u[active]
        elif cfg.weight_rule == "centered":
            w = w + cfg.kappa * (u[active] - u[active].mean())
        else:
            w = w + cfg.kappa * u[active]
        self.weights[active] = np.clip(w, 0.0, 1.0)

    def probabilities(self, volume: np.ndarray, axis_frontiers: np.ndarray) -> np.ndarray:
        """pi_meta by eq. 8 (and, under the leaky rule, the ranking and the frontier floors). ``axis_frontiers``:
        (open axes, N) masks of each growing axis's frontier cells."""
        cfg = self.config
        if cfg.weight_rule == "bump":  # eq. 8 with no floor: an unbumped bin is never drawn, as in grid_adaptive
            return normalise(self.weights, volume)
        if cfg.weight_rule != "leaky":
            return normalise(self.weights, volume, cfg.eps)
        uniform = volume / volume.sum()
        p = (1.0 - cfg.uniform_share) * normalise(self._ranked(volume > 0), volume) + cfg.uniform_share * uniform
        frontier = axis_frontiers.any(axis=0)
        floor = cfg.frontier_floor * uniform
        for cells in axis_frontiers:
            if cells.any():
                floor = np.where(
                    cells, np.maximum(floor, cfg.axis_frontier_share * volume / volume[cells].sum()), floor
                )
        raised = frontier & (p < floor)
        if not raised.any():
            return p
        p = np.where(raised, floor, p)
        rest = ~frontier
        excess = p.sum() - 1.0
        if excess < p[rest].sum():  # take the frontier's top-up from the other cells, in proportion
            p[rest] *= 1.0 - excess / p[rest].sum()
        return p / p.sum()

    def _ranked(self, active: np.ndarray) -> np.ndarray:
        """The leaky rule's unnormalised draw weights of the active bins (0 elsewhere), by ``ranking``."""
        cfg, w = self.config, self.weights
        if cfg.ranking == "absolute":
            return np.where(active, (w + cfg.eps) ** (1.0 / cfg.temperature), 0.0)
        spread = w[active].std() if active.any() else 0.0
        if spread <= 0.0:  # all equal (before the first update): uniform by volume
            return active.astype(np.float64)
        z = (w - w[active].max()) / spread
        return np.where(active, np.exp(z / cfg.spread_temperature), 0.0)

    def state_dict(self) -> dict[str, Any]:
        return {
            "weights": tensor(self.weights),
            "utility": tensor(self.utility),
            "predictor": self.predictor.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].numpy().copy()
        self.utility = state["utility"].numpy().copy()
        self.predictor.load_state_dict(state["predictor"])


@register
class HACL(ExpandingCurriculum):
    """History-Aware Curriculum Learning (HA-Greedy over predicted rewards)."""

    name = "hacl"
    config_class = HACLConfig

    def __init__(self, grid: CommandGrid, config: HACLConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.sampler = HAGreedy(config.predictor, config, grid, seed)
        self.twin = None if config.compare_predictor is None else HAGreedy(config.compare_predictor, config, grid, seed)
        self.expands = config.weight_rule != "bump" or config.expand_by_eq10
        self._bump_half_width = grid.initial.copy()
        """Bump rule: the box that holds every weighted bin (grid_adaptive's), where the draws are made."""

    @property
    def half_width(self) -> np.ndarray:
        return self.expansion.half_width if self.expands else self._bump_half_width

    def frontier(self) -> np.ndarray:
        return self.expansion.open_frontier if self.expands else self.grid.open_frontier(self.half_width)

    @property
    def predictor(self) -> OnlinePredictor:
        return self.sampler.predictor

    @property
    def weights(self) -> np.ndarray:
        return self.sampler.weights

    def probabilities(self) -> np.ndarray:
        return self.sampler.probabilities(self.volume(), self.expansion.open_axis_frontiers)

    def _learn(self, events: Events) -> None:
        bin_ids, r_lin, r_ang = events.bins, events.r_lin, events.r_ang
        active = self.active
        for greedy in (self.sampler, self.twin):
            if greedy is not None:
                greedy.learn(bin_ids, r_lin, r_ang, active)
        if self.sampler.bumps is not None:
            self._bump_half_width = self.sampler.bumps.hull(self.weights, self._bump_half_width)

    def _sampler_state(self) -> dict[str, Any]:
        twin = {} if self.twin is None else {"twin": self.twin.state_dict()}
        return {"ha_greedy": self.sampler.state_dict(), "bump_half_width": tensor(self._bump_half_width), **twin}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        self.sampler.load_state_dict(state["ha_greedy"])
        if "bump_half_width" in state:  # states written before the bump rule existed lack it (and need none)
            self._bump_half_width = state["bump_half_width"].numpy().copy()
        if self.twin is not None:
            if "twin" not in state:
                raise HaclError("the curriculum state holds no compare_predictor twin")
            self.twin.load_state_dict(state["twin"])

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        """Weights, and whether pi_meta follows the predicted utility (Spearman's rank correlation over the
        active cells of the draw density ``pi / |cell ∩ box|`` and ``u``; 0 while pi_meta is uniform)."""
        active, volume = self.active, self.volume()
        w = self.weights[active] + self.config.eps
        density = p[active] / volume[active]
        u = self.sampler.utility[active]
        rho = scipy_stats.spearmanr(density, u).statistic if np.ptp(density) > 0 and np.ptp(u) > 0 else 0.0
        out = {
            "mean_weight": float(self.weights[active].mean()),
            "saturated_fraction": float((self.weights[active] >= 1.0).mean()),
            "weight_ratio": float(w.max() / w.min()),
            "mean_utility": float(u.mean()),
            "spearman_pi_utility": float(rho),
            "predictor_loss": self.predictor.last_loss,
        }
        if self.twin is not None:
            q = self.twin.probabilities(volume, self.expansion.open_axis_frontiers)
            support = p > 0
            out["kl_compare_predictor"] = float(np.sum(p[support] * np.log(p[support] / q[support])))
        return out
