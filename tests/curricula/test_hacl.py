"""HA-Greedy (eqs. 6-8) against hand computations, with the predictor's scores fixed by the test."""

import numpy as np
import pytest

from hacl.curricula import make_curriculum
from hacl.curricula.grid import GridConfig

SMALL = GridConfig(limits=(2.0, 1.0, 1.0), bins=(4, 2, 2), initial=(0.5, 0.5, 0.5))
NO_EXPANSION = {"min_episodes": 10**9}


def _with_fixed_scores(curriculum, scores):
    curriculum.predictor.score_all = lambda: scores
    return curriculum


def _scores(n):
    b = np.arange(n) / n
    return np.stack([b, 1.0 - b], axis=1)  # r_lin_hat(b) = b / n, r_ang_hat(b) = 1 - b / n


def test_weight_update_and_normalisation_by_hand():
    c = make_curriculum("hacl", grid=SMALL, alpha=0.75, kappa=0.2, eps=1e-3, expansion=NO_EXPANSION)
    n = c.grid.num_bins
    _with_fixed_scores(c, _scores(n))
    active = c.grid.active_mask(c.half_width)
    u = 0.75 * np.arange(n) / n + 0.25 * (1 - np.arange(n) / n)  # eq. 6
    c.update([int(np.flatnonzero(active)[0])], [0.5], [0.5])
    expected_w = np.where(active, 0.2 * u, 0.0)  # eq. 7 from w = 0
    np.testing.assert_allclose(c.weights, expected_w)
    expected_p = np.where(active, expected_w + 1e-3, 0.0)
    np.testing.assert_allclose(c.probabilities(), expected_p / expected_p.sum())  # eq. 8
    for _ in range(9):
        c.update([int(np.flatnonzero(active)[0])], [0.5], [0.5])
    np.testing.assert_allclose(c.weights, np.where(active, np.minimum(2.0 * u, 1.0), 0.0))  # clipped at 1


def test_eps_normalisation_by_hand():
    c = make_curriculum("hacl", grid=SMALL, eps=1e-3)
    active = np.flatnonzero(c.grid.active_mask(c.half_width))
    c.weights[active] = 0.0
    c.weights[active[:3]] = [1.0, 0.0, 0.5]
    p = c.probabilities()
    denominator = 1.001 + 0.001 + 0.501 + 0.001 * (len(active) - 3)
    assert p[active[0]] == pytest.approx(1.001 / denominator)
    assert p[active[1]] == pytest.approx(0.001 / denominator)
    assert p[active[2]] == pytest.approx(0.501 / denominator)
    assert p.sum() == pytest.approx(1.0)
    assert np.all(p[~c.grid.active_mask(c.half_width)] == 0)


def test_centered_rule_by_hand_lets_weights_fall():
    c = make_curriculum(
        "hacl", grid=SMALL, alpha=0.75, weight_rule="centered", initial_weight=0.5, expansion=NO_EXPANSION
    )
    n = c.grid.num_bins
    _with_fixed_scores(c, _scores(n))
    active = c.grid.active_mask(c.half_width)
    u = 0.75 * np.arange(n) / n + 0.25 * (1 - np.arange(n) / n)
    centred = u - u[active].mean()
    c.update([int(np.flatnonzero(active)[0])], [0.5], [0.5])
    np.testing.assert_allclose(c.weights[active], np.clip(0.5 + 0.2 * centred[active], 0, 1))
    assert (c.weights[active] < 0.5).sum() == (centred[active] < 0).sum() > 0


@pytest.mark.parametrize("predictor", ["gru", "mlp"])
def test_paper_rule_saturates_to_uniform(predictor):
    """SPEC: with u >= 0 the literal eq. 7 only raises weights, so pi_meta becomes uniform."""
    c = make_curriculum("hacl", predictor=predictor, seed=1, expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    previous = c.weights.copy()
    for _ in range(40):
        bins, _ = c.sample(256)
        c.update(bins, rng.random(256), rng.random(256))
        assert np.all(c.weights >= previous)
        previous = c.weights.copy()
    assert c.stats()["saturated_fraction"] == 1.0
    p = c.probabilities()[c.grid.active_mask(c.half_width)]
    assert p.max() - p.min() < 1e-12


def test_centered_rule_keeps_the_distribution_shaped():
    c = make_curriculum("hacl", weight_rule="centered", seed=1, expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    fell = False
    for _ in range(40):
        bins, commands = c.sample(256)
        before = c.weights.copy()
        c.update(bins, np.clip(1 - np.abs(commands[:, 0]) + 0.05 * rng.standard_normal(256), 0, 1), rng.random(256))
        fell |= bool(np.any(c.weights < before))
    assert fell
    assert c.stats()["entropy_normalised"] < 0.99


def test_predictor_learns_inside_a_trainers_inference_mode():
    """rsl-rl steps envs under torch.inference_mode(); the curriculum's update runs inside that step."""
    import torch

    c = make_curriculum("hacl", predictor="gru", seed=0)
    before = [p.detach().clone() for p in c.predictor.model.parameters()]
    with torch.inference_mode():
        bins, _ = c.sample(64)
        c.update(bins, np.full(64, 0.9), np.full(64, 0.6))
        c.update(bins, np.full(64, 0.9), np.full(64, 0.6))
    after = list(c.predictor.model.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(after, before, strict=True))
    assert np.isfinite(c.stats()["predictor_loss"])
