"""The reward predictors learn, and the recurrent ones use the history (paper Table III's claim)."""

import numpy as np
import pytest
import torch
from scipy.stats import spearmanr

from hacl.curricula.grid import CommandGrid, GridConfig
from hacl.curricula.hacl import HACLConfig, OnlinePredictor
from hacl.curricula.predictors import PREDICTORS, make_predictor

GRID = CommandGrid(GridConfig(limits=(2.0, 1.0, 2.0), bins=(5, 4, 5), initial=(1.0, 0.5, 1.0)))


def _stationary_map():
    x = GRID.centers / GRID.limits
    return np.stack([1 - 0.5 * (x[:, 0] ** 2 + x[:, 1] ** 2), 0.9 - 0.6 * np.abs(x[:, 2])], axis=1)


@pytest.mark.parametrize("kind", PREDICTORS)
def test_predictor_learns_a_stationary_map(kind):
    true = _stationary_map()
    p = OnlinePredictor(kind, HACLConfig(), GRID, seed=0)
    rng = np.random.default_rng(0)
    initial_mse = np.mean((p.score_all() - true) ** 2)
    losses = []
    for _ in range(300):
        bins = rng.integers(0, GRID.num_bins, 64)
        r = true[bins] + 0.05 * rng.standard_normal((64, 2))
        losses.append(p.observe(bins, r[:, 0], r[:, 1]))
    scores = p.score_all()
    assert scores.shape == (GRID.num_bins, 2)
    assert np.mean((scores - true) ** 2) < 0.25 * initial_mse
    assert np.mean(losses[-50:]) < 0.5 * np.mean(losses[:20])  # the training loss (eq. 12) falls
    assert spearmanr(scores.mean(axis=1), true.mean(axis=1)).statistic > 0.8  # it ranks bins right


def _regime_stream(seed, updates, batch):
    """Each bin pays lo(b) or hi(b) depending on a hidden regime that flips with probability 2 % per event."""
    rng = np.random.default_rng(seed)
    lo = 0.2 + 0.2 * rng.random(GRID.num_bins)
    hi = 0.6 + 0.3 * rng.random(GRID.num_bins)
    flips = rng.random(updates * batch) < 0.02
    regime = np.cumsum(flips) % 2
    bins = rng.integers(0, GRID.num_bins, updates * batch)
    r_lin = np.where(regime == 1, hi[bins], lo[bins]) + 0.03 * rng.standard_normal(len(bins))
    r_ang = 0.5 + 0.03 * rng.standard_normal(len(bins))
    return bins.reshape(updates, batch), r_lin.reshape(updates, batch), r_ang.reshape(updates, batch)


def _late_prediction_error(kind):
    p = OnlinePredictor(kind, HACLConfig(), GRID, seed=0)
    errors = []
    for bins, r_lin, r_ang in zip(*_regime_stream(seed=1, updates=300, batch=32), strict=True):
        rewards = torch.from_numpy(np.stack([r_lin, r_ang], axis=1).astype(np.float32))
        with torch.no_grad():  # predict each event from the history before it, then learn from the batch
            predicted, _ = p.model.forward_events(torch.from_numpy(bins), rewards, p.state)
        errors.append(float(((predicted - rewards) ** 2).sum(dim=1).mean()))
        p.observe(bins, r_lin, r_ang)
    return float(np.mean(errors[-100:]))


def test_recurrent_predictors_beat_non_history_ones_on_a_history_dependent_stream():
    error = {kind: _late_prediction_error(kind) for kind in PREDICTORS}
    best_without_history = min(error["mlp"], error["cnn"])
    for kind in ("rnn", "lstm", "gru"):
        assert error[kind] < 0.5 * best_without_history, error


@pytest.mark.parametrize("cell", ["rnn", "lstm", "gru"])
def test_chunked_truncated_bptt_has_the_exact_forward_values(cell):
    model = make_predictor(cell, GRID.shape, hidden_dim=16, embed_dim=8, bptt_length=7, seed=0)
    bins = torch.randint(0, GRID.num_bins, (100,))
    rewards = torch.rand(100, 2)
    chunked, chunked_state = model.forward_events(bins, rewards, model.initial_state())
    model.bptt_length = 1000
    whole, whole_state = model.forward_events(bins, rewards, model.initial_state())
    torch.testing.assert_close(chunked, whole)
    first = chunked_state[0] if isinstance(chunked_state, tuple) else chunked_state
    second = whole_state[0] if isinstance(whole_state, tuple) else whole_state
    torch.testing.assert_close(first, second)


def test_predictor_init_does_not_touch_the_global_rng():
    torch.manual_seed(0)
    expected = torch.rand(3)
    torch.manual_seed(0)
    make_predictor("gru", GRID.shape, 16, 8, 64, seed=123)
    torch.testing.assert_close(torch.rand(3), expected)


def _hidden_after(config, batches):
    predictor = OnlinePredictor(config.predictor, config, GRID, seed=0)
    for bins, rewards in batches:
        predictor.observe(bins, rewards[:, 0], rewards[:, 1])
    state = predictor.state
    return (state[0] if isinstance(state, tuple) else state).clone()


@pytest.mark.parametrize("cell", ["rnn", "lstm", "gru"])
def test_the_hidden_state_carries_across_updates(cell):
    """Events A then B in two updates leave the state that A + B leave in one (eq. 3's h_t runs on); a
    predictor that starts every update from h_0 (``stateless``, the authors' code) does not."""
    rng = np.random.default_rng(0)
    bins = rng.integers(0, GRID.num_bins, 60)
    rewards = rng.random((60, 2))
    a, b = (bins[:57], rewards[:57]), (bins[57:], rewards[57:])  # B short: h has not forgotten A
    carried = HACLConfig(predictor=cell, learning_rate=1e-12)  # the weights all but still: only h differs
    whole = _hidden_after(carried, [(bins, rewards)])
    torch.testing.assert_close(_hidden_after(carried, [a, b]), whole, atol=1e-6, rtol=0)
    reset = HACLConfig(predictor=cell, learning_rate=1e-12, stateless=True)
    assert not torch.allclose(_hidden_after(reset, [a, b]), whole, atol=1e-3)
