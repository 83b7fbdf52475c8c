"""Command grid geometry and the range expansion of eq. 10, against hand computations."""

import numpy as np
import pytest

from hacl.curricula.expansion import ExpansionConfig, RangeExpansion
from hacl.curricula.grid import CommandGrid, GridConfig
from hacl.errors import HaclError
from hacl.serialization import build_config

# A small grid whose cells are unit cubes: x in [-2, 2] (4 cells), y and z in [-1, 1] (2 cells each).
SMALL = GridConfig(limits=(2.0, 1.0, 1.0), bins=(4, 2, 2), initial=(0.5, 0.5, 0.5), step=(0.5, 0.5, 0.5))


def test_default_grid_is_the_papers():
    grid = CommandGrid()
    assert grid.shape == (20, 10, 20) and grid.num_bins == 4000
    np.testing.assert_allclose(grid.cell_width, [0.7, 0.2, 0.4])


def test_active_cells_and_overlap_volume_by_hand():
    grid = CommandGrid(SMALL)
    active = grid.active_mask(grid.initial)
    # x cells [-1, 0] and [0, 1] meet (-0.5, 0.5); both y and both z cells do: 2 * 2 * 2 = 8.
    assert active.sum() == 8
    assert set(grid.cell_index[active][:, 0]) == {1, 2}
    volume = grid.overlap_volume(grid.initial)
    np.testing.assert_allclose(volume[active], 0.5**3)
    assert np.all(volume[~active] == 0)
    # A box edge on a cell boundary does not activate the next cell (open box).
    assert grid.active_mask(np.array([1.0, 1.0, 1.0])).sum() == 8


def test_bin_layout_and_lookup_are_inverse():
    grid = CommandGrid()
    assert np.array_equal(grid.bin_of(grid.centers), np.arange(grid.num_bins))
    # C order: the last axis (wz) varies fastest.
    assert grid.cell_index[1].tolist() == [0, 0, 1]
    assert grid.bin_of(np.array([[100.0, -100.0, 0.01]]))[0] == np.ravel_multi_index((19, 0, 10), (20, 10, 20))


def test_commands_lie_in_their_cell_and_the_active_box():
    grid = CommandGrid()
    rng = np.random.default_rng(0)
    a = np.array([1.3, 0.5, 2.2])
    active = np.flatnonzero(grid.active_mask(a))
    bins = rng.choice(active, size=50_000)
    c = grid.sample_in_cells(bins, a, rng)
    assert np.all(c >= grid.cell_low[bins] - 1e-6) and np.all(c <= grid.cell_high[bins] + 1e-6)
    assert np.all(np.abs(c) <= a + 1e-6)
    # Uniform inside the clipped cell: the edge cell [0.7, 1.4] x .. clipped to [0.7, 1.3] has mean 1.0.
    edge = np.isclose(grid.cell_low[bins, 0], 0.7)
    assert edge.sum() > 1000
    assert c[edge, 0].mean() == pytest.approx(1.0, abs=0.01)


def test_frontier_is_the_outer_active_layer():
    grid = CommandGrid(SMALL)
    frontier = grid.frontier_masks(grid.initial)
    active = grid.active_mask(grid.initial)
    # Every active cell reaches past +-0.5 on every axis here, so all of them are on every frontier.
    assert np.array_equal(frontier[0], active)
    a = np.array([1.5, 0.5, 0.5])  # x now spans cells 0..3; only cells 0 and 3 hold the x edge
    frontier = grid.frontier_masks(a)
    assert set(grid.cell_index[frontier[0]][:, 0]) == {0, 3}


def test_a_reverse_limit_floors_the_box_and_its_backward_frontier():
    # SMALL's x cells are [-2,-1], [-1,0], [0,1], [1,2]; a floor at -0.5 keeps cell [-1,0] half in the box.
    grid = CommandGrid(GridConfig(**{**SMALL.__dict__, "reverse_vx_limit": 0.5}))
    a = np.array([1.5, 0.5, 0.5])
    active = grid.active_mask(a)
    assert set(grid.cell_index[active][:, 0]) == {1, 2, 3}
    volume = grid.overlap_volume(a)
    backward = active & (grid.cell_index[:, 0] == 1)
    np.testing.assert_allclose(volume[backward], 0.5 * 0.5 * 0.5)  # [-0.5, 0] x [-0.5, 0] x [-0.5, 0]
    c = grid.sample_in_cells(np.flatnonzero(backward).repeat(1000), a, np.random.default_rng(0))
    assert c[:, 0].min() >= -0.5 and c[:, 0].mean() == pytest.approx(-0.25, abs=0.02)
    # Past the floor only the forward edge is a vx frontier: a backward success must not grow the box.
    assert set(grid.cell_index[grid.frontier_masks(a)[0]][:, 0]) == {3}
    np.testing.assert_allclose(grid.clip(np.array([[-3.0, 0.0, 3.0]])), [[-0.5, 0.0, 1.0]])
    # A box that reaches its floor exactly cannot grow backward either: its backward edge is no frontier.
    at_floor = CommandGrid(GridConfig(**{**SMALL.__dict__, "reverse_vx_limit": 1.0}))
    a = np.array([1.0, 0.5, 0.5])
    assert set(at_floor.cell_index[at_floor.active_mask(a)][:, 0]) == {1, 2}
    assert set(at_floor.cell_index[at_floor.frontier_masks(a)[0]][:, 0]) == {2}
    unfloored = CommandGrid(SMALL)
    assert set(unfloored.cell_index[unfloored.frontier_masks(a)[0]][:, 0]) == {1, 2}
    with pytest.raises(HaclError, match="reverse_vx_limit must lie in"):
        GridConfig(reverse_vx_limit=8.0)


@pytest.mark.parametrize("reverse_vx_limit", [None, 1.0])
def test_every_box_the_expansion_reaches_has_a_forward_vx_frontier(reverse_vx_limit):
    """1.0 + 0.5 k and the cell edges -7 + 0.7 i meet at 3.5 and 7.0 only up to rounding: an exact edge test left
    the box at 3.5 m/s without a forward frontier (and, with the backward side floored, without any)."""
    grid = CommandGrid(GridConfig(reverse_vx_limit=reverse_vx_limit))
    for growths in range(13):  # vx 1.0, 1.5, ..., 7.0
        a = np.array([1.0 + 0.5 * growths, 0.5, 1.0])
        forward = grid.frontier_masks(a)[0] & (grid.cell_high[:, 0] > 0)
        assert forward.sum() == 36, a[0]  # the outermost forward vx cells: 6 vy x 6 wz cells meet the box
        assert np.all(grid.active_mask(a)[forward])


def _events(grid, bins, r_lin, r_ang):
    n = len(bins)
    return np.asarray(bins), np.full(n, r_lin), np.full(n, r_ang)


def test_expansion_by_hand():
    grid = CommandGrid(SMALL)
    exp = RangeExpansion(grid, ExpansionConfig(r_lin_threshold=0.8, r_ang_threshold=0.5, min_episodes=10))
    frontier_bin = np.flatnonzero(grid.frontier_masks(grid.initial)[0])[0]
    # 9 good episodes: not enough for a decision.
    assert not exp.observe(*_events(grid, [frontier_bin] * 9, 0.9, 0.6))
    np.testing.assert_allclose(exp.half_width, [0.5, 0.5, 0.5])
    # The 10th: mean r_lin 0.9 > 0.8 and r_ang 0.6 > 0.5 on every axis -> each axis grows by 0.5.
    assert exp.observe(*_events(grid, [frontier_bin], 0.9, 0.6))
    np.testing.assert_allclose(exp.half_width, [1.0, 1.0, 1.0])  # y and z capped at their limit 1
    # A failing window (mean r_lin 0.7) resets without growth.
    frontier_bin = np.flatnonzero(grid.frontier_masks(exp.half_width)[0])[0]
    assert not exp.observe(*_events(grid, [frontier_bin] * 10, 0.7, 0.9))
    np.testing.assert_allclose(exp.half_width, [1.0, 1.0, 1.0])
    # Mixed window: 5 at 0.9 and 5 at 0.75 -> mean 0.825 > 0.8 -> grows to 1.5, then 2.0, then capped.
    bins, lin, ang = _events(grid, [frontier_bin] * 10, 0.9, 0.6)
    lin[5:] = 0.75
    assert exp.observe(bins, lin, ang)
    assert exp.half_width[0] == pytest.approx(1.5)
    for _ in range(3):
        exp.observe(*_events(grid, [np.flatnonzero(grid.frontier_masks(exp.half_width)[0])[0]] * 10, 1, 1))
    assert exp.half_width[0] == pytest.approx(2.0)


@pytest.mark.parametrize("rule", ["mean", "share"])
def test_a_few_falls_veto_a_mean_window_but_not_a_share_window(rule):
    """8 of 10 frontier episodes track at 0.9, 2 fall (~0): mean 0.72 fails, a 0.8 success share passes."""
    grid = CommandGrid(SMALL)
    config = ExpansionConfig(min_episodes=10, success_rule=rule, success_share=0.5)
    exp = RangeExpansion(grid, config)
    bins, lin, ang = _events(grid, [np.flatnonzero(grid.frontier_masks(grid.initial)[0])[0]] * 10, 0.9, 0.6)
    lin[:2] = 0.0
    assert exp.observe(bins, lin, ang) == (rule == "share")
    np.testing.assert_allclose(exp.last_window[0], [0.72, 0.6, 0.8])
    # Under 'share', a window where most episodes miss fails although its mean would pass on r_lin alone.
    exp = RangeExpansion(grid, config)
    lin = np.r_[np.full(4, 1.0), np.full(6, 0.79)]  # mean 0.874 > 0.8, success share 0.4 < 0.5
    assert exp.observe(bins, lin, ang) == (rule == "mean")


@pytest.mark.parametrize("judged_on", ["core", "edge"])
def test_vx_is_judged_away_from_the_corners_of_the_other_axes(judged_on):
    """At box 1.5 / 1.0 / 2.5 the default judges vx on edge cells within the initial vy/wz box: corners
    (vy 1, wz 2.5) that fail do not hold the forward speed back; with 'edge' they do."""
    grid = CommandGrid()
    exp = RangeExpansion(grid, ExpansionConfig(min_episodes=50, judged_on=judged_on))
    exp.half_width = np.array([1.5, 1.0, 2.5])
    exp._set_frontier()
    vx_frontier = grid.frontier_masks(exp.half_width, grid.initial if judged_on == "core" else None)[0]
    centres = grid.centers[vx_frontier]
    if judged_on == "core":
        assert np.all(np.abs(centres[:, 1]) < 0.5 + grid.cell_width[1]) and np.all(
            np.abs(centres[:, 2]) < 1.0 + grid.cell_width[2]
        )
    core = grid.bin_of(np.array([[1.45, 0.1, 0.3]]))[0]
    corner = grid.bin_of(np.array([[1.45, 0.9, 2.4]]))[0]
    lin = np.r_[np.full(60, 0.9), np.full(90, 0.3)]  # edge: mean 0.54, share 0.4; core: mean 0.9, share 1
    exp.observe(np.r_[np.full(60, core), np.full(90, corner)], lin, np.full(150, 0.9))
    assert (exp.half_width[0] == 2.0) == (judged_on == "core")


def test_events_off_the_frontier_do_not_count():
    grid = CommandGrid(GridConfig(limits=(3.0, 1.0, 1.0), bins=(6, 2, 2), initial=(1.5, 1.0, 1.0)))
    exp = RangeExpansion(grid, ExpansionConfig(min_episodes=5))
    inner = grid.bin_of(np.array([[0.2, 0.2, 0.2]]))[0]
    assert not grid.frontier_masks(exp.half_width)[0][inner]
    exp.observe(*_events(grid, [inner] * 100, 1.0, 1.0))
    assert exp.half_width[0] == 1.5


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"bins": (0, 10, 20)}, "at least 1 cell"),
        ({"limits": (0.5, 1.0, 4.0)}, "initial vx half-width 1.0"),
        ({"limits": (7.0, -1.0, 4.0)}, "must be positive"),
        ({"initial": (1.0, 0.5)}, "needs 3 values"),
        ({"step": (0.5, -0.1, 0.5)}, "step must be >= 0"),
    ],
)
def test_impossible_grids_raise_one_clear_error(kwargs, message):
    with pytest.raises(HaclError, match=message):
        GridConfig(**kwargs)


def test_expansion_needs_a_positive_window_and_a_known_rule():
    with pytest.raises(HaclError, match="min_episodes"):
        ExpansionConfig(min_episodes=0)
    with pytest.raises(HaclError, match="success_rule must be one of 'mean', 'share', got 'median'"):
        build_config(ExpansionConfig, {"success_rule": "median"}, "expansion")
    with pytest.raises(HaclError, match="success_share"):
        ExpansionConfig(success_share=0.0)
