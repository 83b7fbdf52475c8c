"""Eq. 10's range expansion judged on the episodes drawn from the current box (HACL, UCB, Thompson)."""

import numpy as np
import pytest
import torch

from hacl.curricula import make_curriculum

EXPANDING = ["hacl", "ucb", "thompson"]


def _successes_at(curriculum, vx: float, n: int = 10) -> None:
    """``n`` finished episodes commanded at ``vx`` (calm sideways and turn), each beating both thresholds."""
    commands = np.zeros((n, 3))
    commands[:, 0] = vx
    bins = curriculum.grid.bin_of(commands)
    curriculum.update(bins, np.full(n, 0.95), np.full(n, 0.95), commands=commands)


@pytest.mark.parametrize("name", EXPANDING)
def test_a_step_is_judged_only_on_episodes_commanded_beyond_the_previous_edge(name):
    c = make_curriculum(name, expansion={"min_episodes": 10})
    _successes_at(c, 0.9)
    assert c.half_width[0] == 1.5
    _successes_at(c, 1.45)  # vx cell [1.4, 2.1] is the frontier of the 1.5 box and of the 2.0 box
    assert c.half_width[0] == 2.0
    # episodes commanded at 1.45 could have been drawn while the box ended at 1.5: they do not judge 2.0 -> 2.5
    _successes_at(c, 1.45)
    _successes_at(c, 1.45)
    assert c.half_width[0] == 2.0
    _successes_at(c, 1.9)  # drawn from the 2.0 box
    assert c.half_width[0] == 2.5


def test_without_commands_an_episode_is_judged_by_its_bin():
    c = make_curriculum("hacl", expansion={"min_episodes": 10})
    bins = c.grid.bin_of(np.array([[0.9, 0.0, 0.0]] * 10))
    c.update(bins, np.full(10, 0.95), np.full(10, 0.95))
    assert c.half_width[0] == 1.5


def test_the_previous_edge_survives_a_checkpoint_and_old_states_recover_it():
    c = make_curriculum("hacl", expansion={"min_episodes": 10})
    _successes_at(c, 0.9)
    _successes_at(c, 1.45)
    state = c.state_dict()
    resumed = make_curriculum("hacl", expansion={"min_episodes": 10})
    resumed.load_state_dict(state)
    np.testing.assert_array_equal(resumed.expansion.judged_from, c.expansion.judged_from)
    del state["sampler"]["expansion"]["judged_from"]  # as written before the commands were passed
    old = make_curriculum("hacl", expansion={"min_episodes": 10})
    old.load_state_dict(state)
    np.testing.assert_array_equal(old.expansion.judged_from, [1.5, 0.0, 0.0])
    assert isinstance(c.state_dict()["sampler"]["expansion"]["judged_from"], torch.Tensor)
