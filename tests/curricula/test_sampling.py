"""Draws follow the sampling distribution and never leave the active box."""

import numpy as np
from scipy import stats

from hacl.curricula import make_curriculum
from hacl.curricula.base import draw_bins
from hacl.curricula.grid import GridConfig

from .conftest import feed


def _chi_square_p(probabilities, bins):
    support = probabilities > 0
    observed = np.bincount(bins, minlength=len(probabilities))
    assert observed[~support].sum() == 0  # a bin of probability 0 is never drawn
    expected = probabilities[support] * len(bins)
    return stats.chisquare(observed[support], expected).pvalue


def test_draws_follow_pi_meta_goodness_of_fit():
    c = make_curriculum("hacl", seed=0)
    rng = np.random.default_rng(1)
    active = c.grid.active_mask(c.half_width)
    c.weights[active] = rng.random(active.sum()) ** 3  # a far from uniform pi_meta
    c.weights[np.flatnonzero(active)[:10]] = 0.0
    p = c.probabilities()
    bins = np.concatenate([c.sample(4096)[0] for _ in range(100)])
    assert _chi_square_p(p, bins) > 1e-3
    # The same test rejects a wrong distribution: the check has teeth.
    wrong = np.where(active, 1.0, 0.0) / active.sum()
    assert _chi_square_p(wrong, bins) < 1e-6


def test_goodness_of_fit_for_weighted_baselines(trained, sampler_name):
    if sampler_name in ("thompson", "alp_gmm"):
        return  # their probabilities() is a summary (posterior means / densities), not the draw law
    bins = np.concatenate([trained.sample(4096)[0] for _ in range(40)])
    assert _chi_square_p(trained.probabilities(), bins) > 1e-3


def test_draw_bins_never_picks_zero_probability():
    p = np.array([0.0, 0.5, 0.0, 0.5, 0.0])
    bins = draw_bins(p, 100_000, np.random.default_rng(0))
    assert set(np.unique(bins)) == {1, 3}


def test_commands_stay_in_their_cell_and_the_active_box(trained):
    grid = trained.grid
    bins, commands = trained.sample(20_000)
    assert bins.dtype == np.int64 and commands.shape == (20_000, 3) and commands.dtype == np.float32
    assert np.all(grid.active_mask(trained.half_width)[bins])
    tol = 1e-5
    assert np.all(commands >= grid.cell_low[bins] - tol) and np.all(commands <= grid.cell_high[bins] + tol)
    assert np.all(np.abs(commands) <= trained.half_width + tol)


def test_no_sampler_draws_behind_a_reverse_limit(sampler_name):
    c = make_curriculum(sampler_name, grid=GridConfig(reverse_vx_limit=0.5), seed=3)
    feed(c, iterations=8, num_envs=300)
    bins, commands = c.sample(20_000)
    assert commands[:, 0].min() >= -0.5 - 1e-6
    behind = c.grid.cell_high[:, 0] <= -0.5
    assert c.probabilities()[behind].sum() == 0 and not np.isin(bins, np.flatnonzero(behind)).any()


def test_sample_accepts_env_ids_of_any_kind():
    import torch

    c = make_curriculum("uniform")
    assert len(c.sample(torch.arange(7))[0]) == 7
    assert len(c.sample(np.arange(5))[0]) == 5
    assert len(c.sample([1, 2])[0]) == 2
    assert c.sample([])[1].shape == (0, 3)


def test_every_sampler_starts_uniform_by_volume_over_its_initial_box(sampler_name):
    """Eq. 9 by overlap: before any update the commands are uniform in the initial box, so a
    cell only partly inside it gets only that part's share. The self-paced Gaussian is the exception: its
    initial distribution is a Gaussian by definition (Klink et al.)."""
    if sampler_name == "self_paced":
        return
    c = make_curriculum(sampler_name, seed=0)
    volume = c.grid.overlap_volume(c.half_width)
    calls = 2000 if sampler_name == "thompson" else 20  # Thompson redraws its weights at every call
    commands = np.concatenate([c.sample(40_000 // calls)[1] for _ in range(calls)])
    assert np.all(np.abs(commands) <= c.half_width + 1e-6)
    bins = c.grid.bin_of(commands)
    assert _chi_square_p(volume / volume.sum(), bins) > 1e-3
    if (
        np.ptp(volume[volume > 0]) > 1e-6 * volume.max()
    ):  # the box cuts cells: equal weight per cell must then be rejected
        equal_cells = np.where(volume > 0, 1.0, 0.0)
        assert _chi_square_p(equal_cells / equal_cells.sum(), bins) < 1e-6
