"""HACL: the history-aware meta-sampler with HA-Greedy weights (paper section III, eqs. 3-10, 12).

Each :meth:`update` is one step ``t`` of the paper:

1. the predictor is trained on the new events, in time order, by one Adam step on the MSE between
   observed and predicted ``[r_lin, r_ang]`` (eq. 12); its hidden state runs through the events (eq. 3);
2. every active bin is scored from the latest hidden state, ``mu(b) = g(h, onehot(b))`` (eq. 5), and
   ``u(b) = alpha * r_lin_hat(b) + (1 - alpha) * r_ang_hat(b)`` (eq. 6);
3. ``w(b) <- clip(w(b) + kappa * u(b), 0, 1)`` (eq. 7) and ``pi_meta = (w + eps) / sum(w + eps)`` over
   the active cells (eq. 8);
4. the active box grows on a frontier success (eq. 10, :mod:`hacl.curricula.expansion`).

Sampling is two-stage (eq. 9): ``b ~ pi_meta``, then a command uniform in ``cell(b) ∩ active box``.

``weight_rule = "paper"`` is eq. 7 as printed. With rewards in [0, 1], ``u >= 0``, so weights only rise:
every bin reaches ``w = 1`` within ``1 / (kappa * u)`` updates and ``pi_meta`` becomes uniform over the
active cells. ``weight_rule = "centered"`` uses ``u(b) - mean_active(u)`` instead, so bins predicted
below the active average lose weight and the history keeps shaping the distribution.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import torch

from hacl.curricula.base import normalise, register, tensor
from hacl.curricula.expansion import ExpandingCurriculum, ExpansionConfig
from hacl.curricula.grid import CommandGrid
from hacl.curricula.predictors import PREDICTORS, RewardPredictor, detach_state, make_predictor
from hacl.errors import HaclError


@dataclass(frozen=True)
class HACLConfig:
    """HA-Greedy and its predictor; defaults are the paper's where it gives one."""

    predictor: Literal["rnn", "lstm", "gru", "mlp", "cnn"] = "gru"
    """Reward predictor: recurrent (rnn, lstm, gru) or the non-history ablations (mlp, cnn)."""
    alpha: float = 0.5
    """Utility mix u = alpha r_lin + (1 - alpha) r_ang (eq. 6; the paper gives no value)."""
    kappa: float = 0.2
    """HA-Greedy step size (eq. 7: 0.2)."""
    eps: float = 1e-3
    """Floor added to every active weight before normalising (eq. 8: 1e-3)."""
    weight_rule: Literal["paper", "centered"] = "paper"
    """'paper': eq. 7 as printed (weights only rise); 'centered': utility minus its active mean."""
    initial_weight: float = 0.0
    """Weight of a bin before its first update (all equal: pi_meta starts uniform)."""
    hidden_dim: int = 64
    """Hidden size of the recurrent cell and of the head's MLP."""
    embed_dim: int = 32
    """Size of the head's bin embedding (the one-hot's first layer)."""
    bptt_length: int = 64
    """Events per truncated back-propagation window of a recurrent predictor."""
    learning_rate: float = 1e-3
    """Adam step size of the predictor (eq. 12)."""
    max_grad_norm: float = 1.0
    """Gradient-norm clip of the predictor's update."""
    expansion: ExpansionConfig = field(default_factory=ExpansionConfig)
    """When the active box grows (eq. 10)."""

    def __post_init__(self) -> None:
        if self.predictor not in PREDICTORS:
            raise HaclError(f"unknown predictor '{self.predictor}' (known: {', '.join(PREDICTORS)})")
        if self.weight_rule not in ("paper", "centered"):
            raise HaclError(f"unknown weight_rule '{self.weight_rule}' (known: paper, centered)")
        if not 0.0 <= self.alpha <= 1.0:
            raise HaclError(f"hacl.alpha must lie in [0, 1], got {self.alpha}")
        if self.kappa <= 0 or self.eps <= 0:
            raise HaclError(f"hacl.kappa and hacl.eps must be positive, got {self.kappa}, {self.eps}")
        if not 0.0 <= self.initial_weight <= 1.0:
            raise HaclError(f"hacl.initial_weight must lie in [0, 1], got {self.initial_weight}")
        if min(self.hidden_dim, self.embed_dim, self.bptt_length) < 1 or self.learning_rate <= 0:
            raise HaclError("hacl.hidden_dim, embed_dim, bptt_length and learning_rate must be positive")


class OnlinePredictor:
    """A reward predictor trained online on the event stream, with its optimiser and hidden state."""

    def __init__(self, config: HACLConfig, grid: CommandGrid, seed: int) -> None:
        self.config = config
        self.model: RewardPredictor = make_predictor(
            config.predictor, grid.shape, config.hidden_dim, config.embed_dim, config.bptt_length, seed
        )
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.learning_rate)
        self.state = self.model.initial_state()
        self.last_loss = float("nan")

    @torch.inference_mode(False)
    @torch.enable_grad()
    def observe(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> float:
        """One gradient step of eq. 12 over the events (truncated BPTT over this batch). Returns the loss.

        Grad is switched on here on purpose: trainers (rsl-rl among them) step envs under
        ``torch.inference_mode()``, and the curriculum learns inside that step.
        """
        bins = torch.from_numpy(bin_ids)
        rewards = torch.from_numpy(np.stack([r_lin, r_ang], axis=1).astype(np.float32))
        predicted, new_state = self.model.forward_events(bins, rewards, self.state)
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
        """Predicted ``[r_lin, r_ang]`` of every bin from the current hidden state: (N, 2)."""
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


@register
class HACL(ExpandingCurriculum):
    """History-Aware Curriculum Learning (HA-Greedy over predicted rewards)."""

    name = "hacl"
    config_class = HACLConfig

    def __init__(self, grid: CommandGrid, config: HACLConfig, seed: int = 0) -> None:
        super().__init__(grid, config, seed)
        self.predictor = OnlinePredictor(config, grid, seed)
        self.weights = np.full(grid.num_bins, config.initial_weight)
        self._last_utility = np.zeros(grid.num_bins)

    def probabilities(self) -> np.ndarray:
        return normalise(self.weights, self.active, self.config.eps)

    def utility(self, predicted: np.ndarray) -> np.ndarray:
        """Eq. 6, centred on the active mean under ``weight_rule='centered'``."""
        a = self.config.alpha
        u = a * predicted[:, 0] + (1.0 - a) * predicted[:, 1]
        if self.config.weight_rule == "centered":
            u = u - u[self.active].mean()
        return u

    def _learn(self, bin_ids: np.ndarray, r_lin: np.ndarray, r_ang: np.ndarray) -> None:
        self.predictor.observe(bin_ids, r_lin, r_ang)
        active = self.active
        u = self.utility(self.predictor.score_all())
        self.weights[active] = np.clip(self.weights[active] + self.config.kappa * u[active], 0.0, 1.0)
        self._last_utility = u

    def _own_state(self) -> dict[str, Any]:
        return {
            "weights": tensor(self.weights),
            "last_utility": tensor(self._last_utility),
            "predictor": self.predictor.state_dict(),
        }

    def _load_own_state(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].numpy().copy()
        self._last_utility = state["last_utility"].numpy().copy()
        self.predictor.load_state_dict(state["predictor"])

    def _stats(self) -> dict[str, float]:
        active = self.active
        return {
            "mean_weight": float(self.weights[active].mean()),
            "saturated_fraction": float((self.weights[active] >= 1.0).mean()),
            "mean_utility": float(self._last_utility[active].mean()),
            "predictor_loss": self.predictor.last_loss,
        }
