"""Sampler behaviour on the surrogate test bed, and numerical health over 10^4 updates."""

import numpy as np
import pytest

from hacl.curricula import CommandGrid, GridConfig, make_curriculum
from hacl.curricula.hacl import HACLConfig
from hacl.curricula.testbed import SurrogateLearner
from hacl.errors import HaclError
from hacl.experiments.surrogate import SurrogateComparisonConfig

from .conftest import ALL_SAMPLERS


def _run(name, iterations=60, num_envs=512, seed=0, **options):
    grid = CommandGrid()
    curriculum = make_curriculum(name, grid=grid, seed=seed, **options)
    learner = SurrogateLearner(grid, seed=seed)
    for _ in range(iterations):
        bins, _ = curriculum.sample(num_envs)
        curriculum.update(bins, *learner.run_episodes(bins))
    return curriculum, learner


def test_the_comparison_resolves_each_sampler_once_into_its_typed_config():
    """Options written on the command line are typed when the config is built, before anything runs or is written."""
    config = SurrogateComparisonConfig(samplers=("hacl:predictor=lstm,kappa=0.1", "ucb"))
    assert config.variants["hacl:predictor=lstm,kappa=0.1"] == HACLConfig(predictor="lstm", kappa=0.1)
    assert type(config.variants["ucb"]).sampler_name == "ucb"
    with pytest.raises(HaclError, match="kappa must be a number"):
        SurrogateComparisonConfig(samplers=("hacl:kappa=fast",))


@pytest.mark.parametrize("name", ["grid_adaptive", "hacl"])
def test_curricula_expand_the_active_box(name):
    curriculum, learner = _run(name)
    initial = curriculum.grid.initial
    assert curriculum.half_width[0] > initial[0] + 0.4  # vx grew by at least one step
    assert learner.mastered_vx() > initial[0]


def test_uniform_needs_no_expansion_and_pays_for_the_wide_range():
    uniform, uniform_learner = _run("uniform")
    np.testing.assert_array_equal(uniform.half_width, uniform.grid.limits)
    _, curriculum_learner = _run("grid_adaptive")
    assert uniform_learner.mastered_fraction() < curriculum_learner.mastered_fraction()


def test_surrogate_competence_spreads_only_from_what_is_mastered():
    grid = CommandGrid()
    learner = SurrogateLearner(grid, seed=0)
    far = grid.bin_of(np.array([[6.5, 0.0, 0.0]]))
    before = learner.competence.copy()
    learner.run_episodes(np.repeat(far, 500))
    assert learner.competence[far][0] == pytest.approx(0.0)  # nothing to build on out there
    assert np.all(learner.competence <= before)  # and it hurt
    edge = grid.bin_of(np.array([[1.2, 0.0, 0.0]]))
    learner.run_episodes(np.repeat(edge, 500))
    assert learner.competence[edge][0] > 0.5


LONG_UPDATES = {"hacl", "alp_gmm"}
"""Samplers whose 10,000 updates train a predictor or refit mixtures (about a minute): integration tests."""


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.integration) if n in LONG_UPDATES else n for n in ALL_SAMPLERS]
)
def test_probabilities_stay_finite_and_normalised_for_ten_thousand_updates(name):
    grid = CommandGrid(GridConfig(limits=(3.0, 1.0, 2.0), bins=(6, 4, 5), initial=(1.0, 0.5, 1.0)))
    # ALP-GMM refits 9 mixtures per fit; fitting every 1000 episodes keeps the test to ~80 fits.
    options = {"hacl": {"predictor": "gru"}, "alp_gmm": {"fit_every": 1000}}.get(name, {})
    curriculum = make_curriculum(name, grid=grid, seed=0, **options)
    learner = SurrogateLearner(grid, seed=0)
    for step in range(10_000):
        bins, commands = curriculum.sample(8)
        assert np.all(np.isfinite(commands))
        curriculum.update(bins, *learner.run_episodes(bins))
        if step % 500 == 0 or step == 9_999:
            p = curriculum.probabilities()
            assert np.all(np.isfinite(p)) and np.all(p >= 0)
            assert p.sum() == pytest.approx(1.0)
            assert all(np.isfinite(v) for k, v in curriculum.stats().items() if k != "predictor_loss")
    assert curriculum.num_updates == 10_000
