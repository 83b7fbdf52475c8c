"""grid_adaptive and fixed_schedule follow their sources' update rules (Margolis et al.; legged_gym)."""

from types import SimpleNamespace

import numpy as np
import pytest

from hacl.curricula import make_curriculum
from hacl.curricula.grid import GridConfig


def _cell(grid, vx, vy, wz):
    return int(grid.bin_of(np.array([vx, vy, wz]))[0])


def test_grid_adaptive_bumps_the_bins_within_local_range_and_the_bumps_add_up():
    c = make_curriculum("grid_adaptive")
    g = c.grid
    edge = _cell(g, 1.2, 0.1, 0.2)  # vx cell [0.7, 1.4] holds the initial box's edge (1.0)
    out_vx = _cell(g, 1.8, 0.1, 0.2)  # next vx cell [1.4, 2.1]: outside the initial box, weight 0
    two_out = _cell(g, 2.5, 0.1, 0.2)
    out_diag = _cell(g, 1.8, 0.1, 0.6)  # also the adjacent wz cell (within 0.55 rad/s of 0.2)
    out_vy = _cell(g, 1.8, 0.3, 0.2)  # adjacent vy cell: Margolis' grid has no vy neighbours
    assert c.weights[out_vx] == c.weights[two_out] == 0.0
    c.update(np.array([edge, edge]), np.array([0.9, 0.9]), np.array([0.9, 0.9]))
    assert c.weights[out_vx] == pytest.approx(0.4)  # two successes within range: 2 x 0.2
    assert c.weights[out_diag] == pytest.approx(0.4)
    assert c.weights[two_out] == 0.0 and c.weights[out_vy] == 0.0
    assert c.weights[edge] == 1.0  # already 1 (initial box), clipped
    assert c.half_width[0] == pytest.approx(2.1) and c.half_width[1] == pytest.approx(0.5)
    c.update(np.array([out_vx]), np.array([0.9]), np.array([0.9]))
    # own bump (once per call) + its own neighbourhood bump: +0.4 on the successful bin
    assert c.weights[out_vx] == pytest.approx(0.8)
    assert c.weights[two_out] == pytest.approx(0.2)
    before = c.weights.copy()
    c.update(np.array([out_vx]), np.array([0.9]), np.array([0.4]))  # r_ang below 0.5: not a success
    np.testing.assert_array_equal(c.weights, before)


def test_grid_adaptive_never_weights_cells_behind_a_reverse_limit():
    c = make_curriculum("grid_adaptive", grid=GridConfig(reverse_vx_limit=1.0))
    g = c.grid
    floor_cell = _cell(g, -1.2, 0.1, 0.9)  # vx [-1.4, -0.7]: half inside the floored box [-1, 1]
    behind = _cell(g, -1.8, 0.1, 0.9)  # vx [-2.1, -1.4]: wholly behind the floor
    c.update(np.array([floor_cell] * 3), np.full(3, 0.9), np.full(3, 0.9))
    assert c.weights[behind] == 0.0 and c.weights[_cell(g, -1.2, 0.1, 1.4)] > 0  # the wz neighbour grew
    assert c.half_width[0] == pytest.approx(1.0)  # a backward success does not open the forward side
    assert c.half_width[2] == pytest.approx(1.6)


def test_fixed_schedule_is_judged_once_per_episode_length_and_widens_vx_only():
    c = make_curriculum("fixed_schedule")
    (clock,) = c.training_terms(24)
    good = (np.zeros(4, dtype=np.int64), np.full(4, 0.9), np.full(4, 0.9))

    def step(taken):  # the env's clock before a step, which its episodes end in: `taken` + 1 steps in
        clock.at_step(SimpleNamespace(step_count=taken, max_episode_steps=1000))

    step(998)
    c.update(*good)
    np.testing.assert_allclose(c.half_width, c.grid.initial)  # step 999: not a judging step
    step(999)
    c.update(*good)
    np.testing.assert_allclose(c.half_width, c.grid.initial + np.array([0.5, 0.0, 0.0]))
    step(1999)
    c.update(good[0], np.full(4, 0.7), good[2])  # below 0.8: stays
    np.testing.assert_allclose(c.half_width, c.grid.initial + np.array([0.5, 0.0, 0.0]))
    c = make_curriculum("fixed_schedule")
    c.update(*good)
    c.update(*good)  # no clock (the surrogate test bed): judged at every call
    np.testing.assert_allclose(c.half_width, c.grid.initial + np.array([1.0, 0.0, 0.0]))
    every_axis = make_curriculum("fixed_schedule", grow_axes=("vx", "vy", "wz"))
    every_axis.update(*good)
    np.testing.assert_allclose(every_axis.half_width, np.minimum(c.grid.initial + 0.5, c.grid.limits))


def _weighted_vx_cells(curriculum) -> int:
    return len(np.unique(curriculum.grid.cell_low[curriculum.weights > 0][:, 0]))


def test_grid_adaptive_with_margolis_initial_cells_and_draws():
    """Margolis' own choices: the initial cells by their centre (set_to), commands anywhere in the cell."""
    ours = make_curriculum("grid_adaptive")
    margolis = make_curriculum("grid_adaptive", initial_cells="centre", commands_in="cell", seed=1)
    # [-1, 1] on 0.7 m/s cells: the cells meeting it, and those centred in it
    assert _weighted_vx_cells(ours) == 4 and _weighted_vx_cells(margolis) == 2
    _, commands = margolis.sample(4000)
    assert np.abs(commands[:, 0]).max() > 0.69  # the whole cells [-0.7, 0.7], not their part in a box
    assert np.abs(commands[:, 0]).max() <= 0.7 + 1e-6
    p = margolis.probabilities()
    np.testing.assert_allclose(p[margolis.weights > 0], 1 / (margolis.weights > 0).sum())  # w / sum(w)
    _, ours_commands = ours.sample(4000)
    assert np.abs(ours_commands[:, 0]).max() <= 1.0 + 1e-6  # ours stays inside the initial box
