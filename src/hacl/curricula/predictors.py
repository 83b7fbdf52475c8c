"""Reward predictors of HACL: recurrent ones that read the event history, and non-history ablations.

Recurrent (paper eqs. 3-5): ``h_t = f(h_{t-1}, [onehot(b_t), r_t])`` with ``f`` a vanilla RNN, LSTM or
GRU cell, and ``mu(b) = g(h_{t-1}, onehot(b)) = [r_lin_hat(b), r_ang_hat(b)]``. A one-hot vector times
a weight matrix is a row lookup, so both one-hot inputs are ``nn.Embedding`` layers, and scoring all
bins at once is one batched pass of the head over every bin's embedding.

Non-history ablations (paper Table III) see only the bin:
- ``mlp``: ``g(onehot(b))``, the same head without ``h``;
- ``cnn``: a learned feature volume (16 channels) over the (nx, ny, nz) grid passed through two 3-D
  convolutions and read out at the bin, so neighbouring bins share evidence but nothing depends on the
  order of events.

Every predictor outputs rewards in (0, 1) through a sigmoid, as the tracking rewards are.
"""

from __future__ import annotations

import typing
from typing import Any, ClassVar, Literal

import torch
from torch import nn

PredictorName = Literal["rnn", "lstm", "gru", "mlp", "cnn"]
"""The reward predictors: recurrent (rnn, lstm, gru) and the non-history ablations (mlp, cnn)."""
PREDICTORS: tuple[PredictorName, ...] = typing.get_args(PredictorName)
State = torch.Tensor | tuple[torch.Tensor, torch.Tensor] | None


class BinHead(nn.Module):
    """``g(context, onehot(b))``: an MLP on the bin's embedding, concatenated with a context if any."""

    def __init__(self, num_bins: int, context_dim: int, embed_dim: int, hidden_dim: int) -> None:
        super().__init__()
        self.bin_embedding = nn.Embedding(num_bins, embed_dim)
        self.mlp = nn.Sequential(nn.Linear(context_dim + embed_dim, hidden_dim), nn.ELU(), nn.Linear(hidden_dim, 2))

    def forward(self, context: torch.Tensor | None, bins: torch.Tensor) -> torch.Tensor:
        x = self.bin_embedding(bins)
        if context is not None:
            x = torch.cat([context, x], dim=-1)
        return torch.sigmoid(self.mlp(x))

    def score_all(self, context: torch.Tensor | None) -> torch.Tensor:
        """Predictions for every bin under one context vector: (N, 2)."""
        x = self.bin_embedding.weight
        if context is not None:
            x = torch.cat([context.expand(x.shape[0], -1), x], dim=-1)
        return torch.sigmoid(self.mlp(x))


class RewardPredictor(nn.Module):
    """Predicts ``[r_lin, r_ang]`` per bin. ``forward_events`` predicts event t from the state before it."""

    is_recurrent: ClassVar[bool] = False

    def initial_state(self) -> State:
        return None

    def forward_events(self, bins: torch.Tensor, rewards: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        """Predictions (T, 2) for a time-ordered event sequence, and the state after its last event."""
        raise NotImplementedError

    def score_all(self, state: State) -> torch.Tensor:
        """Predictions (N, 2) for every bin given the current state."""
        raise NotImplementedError


class RecurrentPredictor(RewardPredictor):
    """Vanilla RNN, LSTM or GRU over the event stream (eqs. 3-5).

    A batch of ``T`` events is one sequence. Its hidden states are computed exactly, chunk after chunk of
    ``bptt_length`` events without gradients; then all chunks are run again side by side, each from its
    exact starting state, for the gradient. This is truncated back-propagation through time with
    windows of ``bptt_length`` events: the same forward values, and a cost that grows with ``T / L``
    sequential chunk calls instead of ``T`` autograd steps.
    """

    is_recurrent = True
    CELLS: ClassVar[dict[str, type[nn.RNNBase]]] = {"rnn": nn.RNN, "lstm": nn.LSTM, "gru": nn.GRU}

    def __init__(self, cell: str, num_bins: int, hidden_dim: int, embed_dim: int, bptt_length: int) -> None:
        super().__init__()
        self.cell = cell
        self.hidden_dim = hidden_dim
        self.bptt_length = bptt_length
        self.bin_input = nn.Embedding(num_bins, hidden_dim)  # onehot(b_t) @ W_x
        self.reward_input = nn.Linear(2, hidden_dim)  # r_t @ W_r + bias
        self.rnn = self.CELLS[cell](hidden_dim, hidden_dim)
        self.head = BinHead(num_bins, hidden_dim, embed_dim, hidden_dim)

    def initial_state(self) -> State:
        h = torch.zeros(1, 1, self.hidden_dim)
        return (h, torch.zeros_like(h)) if self.cell == "lstm" else h

    @staticmethod
    def _hidden(state: State) -> torch.Tensor:
        """The h of a state, as (batch, H)."""
        h = state[0] if isinstance(state, tuple) else state
        return h[-1]

    def forward_events(self, bins: torch.Tensor, rewards: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        x = self.bin_input(bins) + self.reward_input(rewards)  # (T, H)
        num_events = x.shape[0]
        length = min(self.bptt_length, num_events)
        chunks = -(-num_events // length)
        starts, carry = [], state
        with torch.no_grad():
            for j in range(chunks):
                starts.append(carry)
                _, carry = self.rnn(x[j * length : (j + 1) * length].unsqueeze(1), carry)
        padded = torch.cat([x, x.new_zeros(chunks * length - num_events, x.shape[1])])
        windows = padded.reshape(chunks, length, -1).transpose(0, 1)  # (L, chunks, H)
        if isinstance(state, tuple):
            start_state = tuple(torch.cat([s[i] for s in starts], dim=1) for i in range(2))
        else:
            start_state = torch.cat(starts, dim=1)
        out, _ = self.rnn(windows, start_state)  # out[i, j] = h after event j * L + i
        h_before = torch.cat([self._hidden(start_state).unsqueeze(0), out[:-1]])  # (L, chunks, H)
        h_before = h_before.transpose(0, 1).reshape(chunks * length, -1)[:num_events]
        return self.head(h_before, bins), carry

    def score_all(self, state: State) -> torch.Tensor:
        return self.head.score_all(self._hidden(state))


class MLPPredictor(RewardPredictor):
    """``g(onehot(b))``: the head with no history."""

    def __init__(self, num_bins: int, hidden_dim: int, embed_dim: int) -> None:
        super().__init__()
        self.head = BinHead(num_bins, 0, embed_dim, hidden_dim)

    def forward_events(self, bins: torch.Tensor, rewards: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return self.head(None, bins), None

    def score_all(self, state: State) -> torch.Tensor:
        return self.head.score_all(None)


class CNNPredictor(RewardPredictor):
    """A learned feature volume over the bin grid, through 3-D convolutions, read out at the bin."""

    def __init__(self, grid_shape: tuple[int, int, int], channels: int = 16) -> None:
        super().__init__()
        self.grid_shape = grid_shape
        self.features = nn.Parameter(0.1 * torch.randn(1, channels, *grid_shape))
        self.conv = nn.Sequential(
            nn.Conv3d(channels, channels, 3, padding=1),
            nn.ELU(),
            nn.Conv3d(channels, 2, 3, padding=1),
        )

    def score_all(self, state: State) -> torch.Tensor:
        return torch.sigmoid(self.conv(self.features)).reshape(2, -1).T

    def forward_events(self, bins: torch.Tensor, rewards: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return self.score_all(None)[bins], None


def make_predictor(
    kind: str, grid_shape: tuple[int, int, int], hidden_dim: int, embed_dim: int, bptt_length: int, seed: int
) -> RewardPredictor:
    """A predictor initialised from ``seed`` without touching torch's global RNG."""
    num_bins = grid_shape[0] * grid_shape[1] * grid_shape[2]
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        if kind in RecurrentPredictor.CELLS:
            return RecurrentPredictor(kind, num_bins, hidden_dim, embed_dim, bptt_length)
        if kind == "mlp":
            return MLPPredictor(num_bins, hidden_dim, embed_dim)
        if kind == "cnn":
            return CNNPredictor(grid_shape)
    raise ValueError(f"unknown predictor '{kind}'")


def detach_state(state: State) -> Any:
    if state is None:
        return None
    if isinstance(state, tuple):
        return tuple(s.detach() for s in state)
    return state.detach()
