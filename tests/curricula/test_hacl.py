"""HA-Greedy (eqs. 6-8) against hand computations, with the predictor's scores fixed by the test, and the
behaviour of each weight rule under rewards that favour one direction."""

import numpy as np
import pytest

from hacl.curricula import make_curriculum
from hacl.curricula.grid import GridConfig
from hacl.errors import HaclError

SMALL = GridConfig(limits=(2.0, 1.0, 1.0), bins=(4, 2, 2), initial=(0.5, 0.5, 0.5))
NO_EXPANSION = {"min_episodes": 10**9}


def _with_fixed_scores(curriculum, scores):
    curriculum.predictor.score_all = lambda: scores
    return curriculum


def _scores(n):
    b = np.arange(n) / n
    return np.stack([b, 1.0 - b], axis=1)  # r_lin_hat(b) = b / n, r_ang_hat(b) = 1 - b / n


def test_weight_update_and_normalisation_by_hand():
    c = make_curriculum(
        "hacl", grid=SMALL, alpha=0.75, kappa=0.2, eps=1e-3, weight_rule="paper", expansion=NO_EXPANSION
    )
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
    c = make_curriculum("hacl", grid=SMALL, eps=1e-3, weight_rule="paper")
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
    """With u >= 0 the literal eq. 7 only raises weights, so pi_meta becomes uniform (by volume: eq. 9)."""
    c = make_curriculum("hacl", predictor=predictor, seed=1, weight_rule="paper", expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    previous = c.weights.copy()
    for _ in range(40):
        bins, _ = c.sample(256)
        c.update(bins, rng.random(256), rng.random(256))
        assert np.all(c.weights >= previous)
        previous = c.weights.copy()
    assert c.stats()["saturated_fraction"] == 1.0
    np.testing.assert_allclose(c.probabilities(), c.volume() / c.volume().sum(), atol=1e-12)  # uniform in the box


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


def test_leaky_rule_temperature_and_frontier_floor_by_hand():
    grid = GridConfig(limits=(2.0, 1.0, 1.0), bins=(8, 2, 2), initial=(1.0, 1.0, 1.0))
    c = make_curriculum(
        "hacl",
        grid=grid,
        alpha=0.75,
        kappa=0.2,
        leak=0.2,
        ranking="absolute",
        temperature=0.25,
        frontier_floor=0.5,
        uniform_share=0.0,
        eps=1e-3,
        expansion=NO_EXPANSION,
    )
    n = c.grid.num_bins
    _with_fixed_scores(c, _scores(n))
    active = c.grid.active_mask(c.half_width)
    u = 0.75 * np.arange(n) / n + 0.25 * (1 - np.arange(n) / n)
    w = np.zeros(n)
    for _ in range(3):
        c.update([int(np.flatnonzero(active)[0])], [0.5], [0.5])
        w = np.where(active, np.clip(0.8 * w + 0.2 * u, 0, 1), 0.0)
    np.testing.assert_allclose(c.weights, w)
    ranked = np.where(active, (w + 1e-3) ** 4, 0.0)
    p = ranked / ranked.sum()
    # vx in [-1, 1] holds cells 2..5 of 8; the open frontier is the vx edge cells (vy and wz are at their limits)
    frontier = active & np.isin(c.grid.cell_index[:, 0], [2, 5])
    floor = 0.5 / active.sum()
    raised = frontier & (p < floor)
    assert raised.any() and (frontier & ~raised).any()  # the low-return edge is lifted, the high-return one is not
    expected = np.where(raised, floor, p)
    rest = ~frontier
    expected[rest] *= (1 - expected[frontier].sum()) / expected[rest].sum()
    np.testing.assert_allclose(c.probabilities(), expected)


def test_uniform_share_mixes_the_ranking_with_uniform_draws_over_the_box():
    """pi = (1 - e) pi_ranked + e uniform-by-volume (no frontier floor here), so a cell the ranking starves
    still gets at least e of its uniform share."""
    grid = GridConfig(limits=(2.0, 1.0, 1.0), bins=(8, 2, 2), initial=(1.0, 1.0, 1.0))
    probabilities = {}
    for share in (0.0, 0.4):
        c = make_curriculum(
            "hacl",
            grid=grid,
            alpha=1.0,
            uniform_share=share,
            frontier_floor=0.0,
            axis_frontier_share=0.0,
            expansion=NO_EXPANSION,
        )
        _with_fixed_scores(c, _scores(c.grid.num_bins))
        c.update([int(np.flatnonzero(c.active)[0])], [0.5], [0.5])
        probabilities[share] = c.probabilities()
    uniform = c.volume() / c.volume().sum()
    np.testing.assert_allclose(probabilities[0.4], 0.6 * probabilities[0.0] + 0.4 * uniform)
    starved = c.active & (probabilities[0.0] < 0.4 * uniform)
    assert starved.any() and np.all(probabilities[0.4][starved] >= 0.4 * uniform[starved])
    with pytest.raises(HaclError, match="uniform_share"):
        make_curriculum("hacl", grid=grid, uniform_share=1.5)


def test_spread_ranking_by_hand_and_invariant_to_the_level_of_the_returns():
    """pi ∝ exp(z / T) over the active cells: the same shape whether every bin is predicted 0.9 +- 0.05 or
    0.5 +- 0.05 (what keeps pi_meta shaped once the whole box is tracked)."""
    grid = GridConfig(limits=(2.0, 1.0, 1.0), bins=(8, 2, 2), initial=(1.0, 1.0, 1.0))
    shapes = []
    for level in (0.9, 0.5):
        c = make_curriculum(
            "hacl",
            grid=grid,
            spread_temperature=0.5,
            uniform_share=0.0,
            frontier_floor=0.0,
            axis_frontier_share=0.0,
            expansion=NO_EXPANSION,
        )
        n = c.grid.num_bins
        predicted = level + 0.05 * np.cos(np.arange(n, dtype=np.float64))
        _with_fixed_scores(c, np.stack([predicted, predicted], axis=1))
        active = c.grid.active_mask(c.half_width)
        c.update([int(np.flatnonzero(active)[0])], [0.5], [0.5])
        w = c.weights[active]
        expected = np.exp((w - w.mean()) / w.std() / 0.5)
        expected *= c.volume()[active]
        np.testing.assert_allclose(c.probabilities()[active], expected / expected.sum())
        shapes.append(c.probabilities())
    np.testing.assert_allclose(shapes[0], shapes[1], rtol=1e-9)


def _forward_rewards(commands, rng):
    """Tracking is good going forward, poor backward (and noisy): a policy that only learnt to run forward."""
    vx = commands[:, 0]
    r_lin = np.clip(np.where(vx > 0, 0.9, 0.2) + 0.05 * rng.standard_normal(len(vx)), 0, 1)
    return r_lin, np.clip(0.6 + 0.05 * rng.standard_normal(len(vx)), 0, 1)


@pytest.mark.parametrize("predictor", ["gru", "mlp"])
def test_default_rule_ranks_bins_by_predicted_return_and_keeps_the_frontier(predictor):
    """After 200 updates the default HACL draws vx > 0 at least twice as often as vx < 0, and the
    forward frontier still gets at least half its share of the active volume."""
    c = make_curriculum("hacl", predictor=predictor, seed=0, expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    for _ in range(200):
        bins, commands = c.sample(64)
        c.update(bins, *_forward_rewards(commands, rng))
    _, commands = c.sample(20_000)
    forward, backward = (commands[:, 0] > 0).sum(), (commands[:, 0] < 0).sum()
    assert forward >= 2 * backward
    p, volume = c.probabilities(), c.volume()
    edge = c.grid.cell_high[:, 0] >= c.half_width[0]
    forward_frontier = edge & (volume > 0)
    assert p[forward_frontier].sum() >= 0.5 * volume[forward_frontier].sum() / volume.sum()
    stats = c.stats()
    assert stats["entropy_normalised"] < 0.95 and stats["spearman_pi_utility"] > 0.5


def test_paper_rule_ignores_the_same_signal():
    """The literal eq. 7 under the same rewards: pi_meta is uniform by volume, forward and backward alike."""
    c = make_curriculum("hacl", predictor="mlp", seed=0, weight_rule="paper", expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    for _ in range(200):
        bins, commands = c.sample(64)
        c.update(bins, *_forward_rewards(commands, rng))
    np.testing.assert_allclose(c.probabilities(), c.volume() / c.volume().sum(), atol=1e-12)
    assert c.stats()["density_ratio"] == pytest.approx(1.0)


def test_compare_predictor_reports_how_far_apart_the_two_distributions_are():
    c = make_curriculum("hacl", predictor="gru", compare_predictor="mlp", seed=0, expansion=NO_EXPANSION)
    rng = np.random.default_rng(0)
    for _ in range(30):
        bins, commands = c.sample(64)
        c.update(bins, *_forward_rewards(commands, rng))
    kl = c.stats()["kl_compare_predictor"]
    assert np.isfinite(kl) and kl > 0
    same = make_curriculum("hacl", predictor="mlp", compare_predictor="mlp", seed=0, expansion=NO_EXPANSION)
    for _ in range(5):
        bins, commands = same.sample(64)
        same.update(bins, *_forward_rewards(commands, rng))
    assert same.stats()["kl_compare_predictor"] == pytest.approx(0.0, abs=1e-12)


def test_each_growing_axis_frontier_keeps_its_share_of_the_draws():
    """A thin vx frontier in a wide box (vx 1.5 against wz 3: ~7 % of the volume), predicted to do badly, still
    gets ``axis_frontier_share`` of the draws; without the share it gets what the per-cell floor leaves it."""
    grid = GridConfig(initial=(1.5, 1.0, 3.0))
    shares = {}
    for share in (0.1, 0.0):
        c = make_curriculum("hacl", grid=grid, axis_frontier_share=share, expansion=NO_EXPANSION)
        vx_edge = c.grid.cell_high[:, 0] >= 1.5
        predicted = np.where(vx_edge | (c.grid.cell_low[:, 0] <= -1.5), 0.2, 0.9)
        _with_fixed_scores(c, np.stack([predicted, predicted], axis=1))
        for _ in range(20):
            c.update([0], [0.5], [0.5])
        (vx_frontier,) = c.expansion.open_axis_frontiers[:1]  # vx, then wz (vy is at its limit)
        shares[share] = c.probabilities()[vx_frontier].sum()
        volume = c.volume()
        assert volume[vx_frontier].sum() / volume.sum() < 0.1
    assert shares[0.1] == pytest.approx(0.1) and shares[0.0] < 0.06
