"""Rewards and terminations are declared terms: one table, one scale field each, evaluated by the env."""

import dataclasses

import numpy as np
import pytest

from hacl.envs import terms
from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.randomization import RandomizationConfig
from hacl.envs.rewards import RewardScales

QUIET = EnvConfig(num_envs=3, randomization=RandomizationConfig(enabled=False), stagger_episodes=False)
KERNEL_PARAMETERS = {"tracking_sigma", "air_time_target", "soft_dof_pos_limit"}


def test_every_reward_term_has_a_scale_and_every_scale_a_term():
    names = [term.name for term in terms.REWARD_TERMS]
    assert len(names) == len(set(names))
    scales = {f.name for f in dataclasses.fields(RewardScales)} - KERNEL_PARAMETERS
    assert set(names) == scales
    assert set(terms.CURRICULUM_TERMS) <= set(names)


def test_the_step_reward_is_the_sum_of_the_logged_terms_and_a_zero_scale_drops_a_term():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (3, 12))
    every_term = dataclasses.replace(RewardScales(), tracking_progress=1.0)  # the one term off by default
    full_config = dataclasses.replace(QUIET, rewards=every_term)
    no_torques = dataclasses.replace(QUIET, rewards=dataclasses.replace(every_term, torques=0.0))
    full, reduced = (LocomotionEnv(config).step(actions) for config in (full_config, no_torques))
    logged = {k: v for k, v in full.log.items() if k.startswith("reward/")}
    assert len(logged) == len(terms.REWARD_TERMS)
    assert full.rewards.mean() == pytest.approx(sum(logged.values()))
    np.testing.assert_allclose(full.rewards, sum(full.reward_terms.values()))  # per env, what eval's table reads
    assert {f"reward/{name}": float(v.mean()) for name, v in full.reward_terms.items()} == pytest.approx(logged)
    assert "reward/torques" not in reduced.log and full.log["reward/torques"] < 0
    assert reduced.rewards.mean() == pytest.approx(full.rewards.mean() - full.log["reward/torques"])


def test_the_step_result_carries_torques_and_contacts_and_terminations_are_logged_by_name():
    env = LocomotionEnv(QUIET)
    for _ in range(25):  # spawned 2 cm up: 0.5 s to settle on its feet
        result = env.step(np.zeros((3, 12)))
    assert result.joint_torques.shape == (3, 12) and np.abs(result.joint_torques).max() > 0
    assert result.body_contact.shape == (3, 5) and result.foot_contact.shape == (3, 4)
    assert result.foot_contact.all() and not result.dones.any()  # standing: every foot down
    for name in (*(t.name for t in terms.TERMINATION_TERMS), "nan_actions", "blown_up", "time_outs"):
        assert f"env/{name}" in result.log
    assert set(result.terminations) == {*(t.name for t in terms.TERMINATION_TERMS), "nan_actions", "blown_up"}
    assert not any(ended.any() for ended in result.terminations.values())


def test_a_thigh_on_the_ground_ends_an_episode_unless_only_the_trunk_is_to():
    env = LocomotionEnv(QUIET)
    env.step(np.zeros((3, 12)))
    contact = np.zeros((3, 5))
    contact[0, 0] = contact[1, 4] = 20.0  # env 0: the trunk; env 1: the rear-left thigh; env 2: nothing
    data = dataclasses.replace(env._measure(), body_contact=contact)
    assert terms.terminations(data, QUIET)["fell"].tolist() == [True, True, False]
    trunk_only = dataclasses.replace(QUIET, thighs_end_episodes=False)
    assert terms.terminations(data, trunk_only)["fell"].tolist() == [True, False, False]
    weighted = terms.weighted_rewards(terms.reward_values(data, trunk_only.rewards), trunk_only.rewards, env.dt)
    assert weighted["collision"][1] < 0  # the thigh still pays its collision penalty
