"""HACL's ``weight_rule="bump"`` (eq. 7 as the authors' public code applies it) against grid_adaptive."""

import numpy as np
import pytest

from hacl.curricula import make_curriculum


def _events(curriculum, rng, n=200):
    """Draws from the curriculum, successful when the commanded speed is modest (a policy learning outward)."""
    bins, commands = curriculum.sample(n)
    r_lin = np.clip(1.0 - np.abs(commands[:, 0]) / 6.0 + 0.1 * rng.standard_normal(n), 0, 1)
    r_ang = np.clip(1.0 - np.abs(commands[:, 2]) / 6.0, 0, 1)
    return bins, commands, r_lin, r_ang


def _predicting(curriculum, scores):
    curriculum.predictor.score_all = lambda: scores
    return curriculum


def test_a_predictor_of_ones_draws_exactly_what_grid_adaptive_draws():
    hacl = make_curriculum("hacl", weight_rule="bump", seed=5)
    _predicting(hacl, np.ones((hacl.grid.num_bins, 2)))
    grid_adaptive = make_curriculum("grid_adaptive", seed=5)
    rng = np.random.default_rng(0)
    for _ in range(60):
        bins, commands, r_lin, r_ang = _events(hacl, rng)
        bins_ga, commands_ga = grid_adaptive.sample(200)
        np.testing.assert_array_equal(bins, bins_ga)
        np.testing.assert_array_equal(commands, commands_ga)
        hacl.update(bins, r_lin, r_ang, commands=commands)
        grid_adaptive.update(bins, r_lin, r_ang, commands=commands)
    np.testing.assert_array_equal(hacl.weights, grid_adaptive.weights)
    np.testing.assert_array_equal(hacl.half_width, grid_adaptive.half_width)
    assert hacl.half_width[0] > hacl.grid.initial[0]  # the box grew: the comparison covered growth


def test_bumps_go_to_successful_bins_and_their_neighbours_scaled_by_the_prediction():
    c = make_curriculum("hacl", weight_rule="bump")
    g = c.grid
    scores = np.full((g.num_bins, 2), 0.5)
    commands = np.array([[0.9, 0.0, 0.0], [-0.9, 0.0, 0.0]])
    succeeded, failed = g.bin_of(commands)
    high = g.bin_of(np.array([[1.5, 0.0, 0.0]]))[0]  # the vx neighbour beyond the box edge of the success
    low = g.bin_of(np.array([[0.9, 0.0, 0.5]]))[0]  # a wz neighbour
    scores[high] = 1.0
    scores[low] = 0.1
    _predicting(c, scores)
    before = c.weights.copy()
    c.update([succeeded, failed], [0.95, 0.1], [0.95, 0.9], commands=commands)
    changed = np.flatnonzero(c.weights != before)
    centres = (g.cell_low + g.cell_high) / 2
    near = np.all(np.abs(centres[changed] - centres[succeeded]) <= np.array([0.75, 0.0, 0.55]) + 1e-9, axis=1)
    assert near.all() and failed not in changed  # only the success and its neighbourhood moved
    assert c.weights[high] == pytest.approx(0.2 * 1.0)  # kappa * u, from 0 outside the initial box
    assert c.weights[low] == pytest.approx(1.0)  # inside the initial box: already at 1
    assert c.half_width[0] == pytest.approx(g.cell_high[high][0])  # the support reached the bumped cell


def test_a_bin_predicted_low_gets_a_smaller_bump_and_the_support_grows_outward():
    c = make_curriculum("hacl", weight_rule="bump")
    g = c.grid
    scores = np.full((g.num_bins, 2), 0.9)
    forward = g.bin_of(np.array([[1.5, 0.0, 0.0]]))[0]
    backward = g.bin_of(np.array([[-1.5, 0.0, 0.0]]))[0]
    scores[backward] = 0.2
    _predicting(c, scores)
    commands = np.array([[0.9, 0.0, 0.0], [-0.9, 0.0, 0.0]])
    c.update(g.bin_of(commands), [0.95, 0.95], [0.95, 0.95], commands=commands)
    assert c.weights[forward] > c.weights[backward] > 0
    p = c.probabilities()
    assert p[forward] > p[backward] > 0
    assert np.all(p[~(c.weights > 0)] == 0)  # an unbumped bin is never drawn
    assert c.half_width[0] == pytest.approx(2.1)  # the neighbouring cells' edge, as grid_adaptive's hull


def test_gru_and_mlp_differ_under_a_history_dependent_stream():
    c = make_curriculum("hacl", weight_rule="bump", predictor="gru", compare_predictor="mlp", seed=1)
    rng = np.random.default_rng(1)
    for it in range(40):
        bins, commands, r_lin, r_ang = _events(c, rng)
        if (it // 10) % 2:  # a regime the history reveals: every other stretch of updates goes badly
            r_lin = r_lin * 0.5
        c.update(bins, r_lin, r_ang, commands=commands)
    kl = c.stats()["kl_compare_predictor"]
    assert np.isfinite(kl) and kl > 1e-6


def test_the_bump_box_and_the_rule_survive_a_checkpoint():
    c = make_curriculum("hacl", weight_rule="bump", seed=2)
    rng = np.random.default_rng(2)
    for _ in range(30):
        bins, commands, r_lin, r_ang = _events(c, rng)
        c.update(bins, r_lin, r_ang, commands=commands)
    resumed = make_curriculum("hacl", weight_rule="bump", seed=2)
    resumed.load_state_dict(c.state_dict())
    np.testing.assert_array_equal(resumed.half_width, c.half_width)
    np.testing.assert_array_equal(resumed.sample(50)[1], c.sample(50)[1])


def test_eq10_box_bounds_the_bumped_support_when_asked():
    c = make_curriculum("hacl", weight_rule="bump", expand_by_eq10=True, expansion={"min_episodes": 10**6})
    rng = np.random.default_rng(3)
    for _ in range(30):
        bins, commands, r_lin, r_ang = _events(c, rng)
        c.update(bins, r_lin, r_ang, commands=commands)
    np.testing.assert_array_equal(c.half_width, c.grid.initial)  # eq. 10 never judged: the box stays
    assert np.any((c.weights > 0) & (c.volume() == 0))  # bumps beyond it wait until eq. 10 reaches them
