"""state_dict round trips: a restored sampler continues exactly as the original."""

import io

import numpy as np
import pytest
import torch

from hacl.curricula import make_curriculum
from hacl.errors import HaclError

from .conftest import feed


def _through_disk(state):
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


@pytest.mark.parametrize("predictor", ["rnn", "lstm", "gru", "mlp", "cnn"])
def test_hacl_round_trip_every_predictor(predictor):
    original = make_curriculum("hacl", predictor=predictor, seed=5)
    feed(original, iterations=3, num_envs=200)
    restored = make_curriculum("hacl", predictor=predictor, seed=99)
    restored.load_state_dict(_through_disk(original.state_dict()))
    _assert_same_future(original, restored)


def test_round_trip_every_sampler(trained, sampler_name):
    restored = make_curriculum(sampler_name, seed=1234)
    restored.load_state_dict(_through_disk(trained.state_dict()))
    _assert_same_future(trained, restored)


def _assert_same_future(a, b):
    for step in range(3):
        bins_a, cmd_a = a.sample(512)
        bins_b, cmd_b = b.sample(512)
        np.testing.assert_array_equal(bins_a, bins_b)
        np.testing.assert_array_equal(cmd_a, cmd_b)
        rewards = np.random.default_rng(step).random((2, 512))
        a.update(bins_a, *rewards)
        b.update(bins_b, *rewards)
    np.testing.assert_array_equal(a.probabilities(), b.probabilities())
    assert a.stats() == pytest.approx(b.stats(), nan_ok=True)


def test_state_of_another_sampler_is_refused():
    with pytest.raises(HaclError, match="curriculum 'ucb', not 'hacl'"):
        make_curriculum("hacl").load_state_dict(make_curriculum("ucb").state_dict())


def test_state_of_another_grid_is_refused():
    state = make_curriculum("uniform").state_dict()
    state["grid_shape"] = [10, 10, 10]
    with pytest.raises(HaclError, match="grid"):
        make_curriculum("uniform").load_state_dict(state)


def test_foreign_dict_is_refused():
    with pytest.raises(HaclError, match="not a hacl curriculum state"):
        make_curriculum("uniform").load_state_dict({"model": torch.zeros(3)})
