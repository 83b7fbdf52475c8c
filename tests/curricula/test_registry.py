"""Building samplers by name, and one clear error for every bad argument."""

import numpy as np
import pytest

from hacl.curricula import CURRICULA, GridConfig, make_curriculum
from hacl.errors import HaclError


@pytest.mark.parametrize("name", sorted(CURRICULA))
def test_every_registered_sampler_builds_by_name_draws_inside_its_box_and_learns(name):
    sampler = make_curriculum(name, seed=0)
    bins, commands = sampler.sample(256)
    assert commands.shape == (256, 3) and np.all(np.abs(commands) <= np.asarray(sampler.half_width) + 1e-5)
    sampler.update(bins, np.full(256, 0.9), np.full(256, 0.9), commands=commands)
    assert np.isclose(sampler.probabilities().sum(), 1.0)


def test_options_reach_the_config():
    c = make_curriculum("hacl", predictor="lstm", kappa=0.1, expansion={"min_episodes": 7})
    assert c.config.predictor == "lstm" and c.config.kappa == 0.1 and c.config.expansion.min_episodes == 7
    assert c.predictor.model.cell == "lstm"


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: make_curriculum("hcal"), "unknown curriculum 'hcal'"),
        (
            lambda: make_curriculum("hacl", predictor="transformer"),
            "predictor must be one of 'rnn', 'lstm', 'gru', 'mlp', 'cnn', got 'transformer'",
        ),
        (lambda: make_curriculum("hacl", kapa=0.2), "has no option 'kapa'"),
        (lambda: make_curriculum("hacl", alpha=1.5), "alpha must lie in"),
        (lambda: make_curriculum("ucb", grid=GridConfig(bins=(0, 10, 20))), "at least 1 cell"),
        (lambda: make_curriculum("hacl", grid=GridConfig(limits=(0.5, 1.0, 4.0))), "initial vx"),
        (lambda: make_curriculum("fixed_schedule", rule="sometimes"), "rule must be one of 'reward', 'episodes'"),
        (lambda: make_curriculum("alp_gmm", min_components=5, max_components=2), "min_components"),
    ],
)
def test_bad_arguments_raise_one_clear_error(call, message):
    with pytest.raises(HaclError, match=message) as info:
        call()
    assert "\n" not in str(info.value)


def test_bad_updates_raise_and_non_finite_rewards_are_dropped():
    c = make_curriculum("grid_adaptive")
    with pytest.raises(HaclError, match="differ in length"):
        c.update([1, 2], [0.5], [0.5])
    with pytest.raises(HaclError, match="bin ids must lie in"):
        c.update([4000], [0.5], [0.5])
    c.update([1, 2], [np.nan, 0.9], [0.6, np.inf])
    assert c.stats()["dropped_events"] == 2 and c.num_episodes == 0
