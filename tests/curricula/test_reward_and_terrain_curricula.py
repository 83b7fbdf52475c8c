"""RMA's penalty ramp and the terrain progression: the two Table II baselines that are not command samplers but
training terms of the env, each on its own and as a run builds them from its config."""

import dataclasses
import itertools

import numpy as np
import pytest

from hacl.curricula import make_curriculum
from hacl.curricula.base import curriculum_config
from hacl.curricula.rma import RMAConfig
from hacl.curricula.terms import PenaltyRamp, TerrainLevels
from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.randomization import RandomizationConfig
from hacl.envs.terrains import PARKED_DEPTH, TerrainConfig
from hacl.errors import HaclError
from hacl.serialization import build_config
from hacl.training.config import TrainConfig
from hacl.training.terms import training_terms

QUIET = EnvConfig(num_envs=2, randomization=RandomizationConfig(enabled=False), stagger_episodes=False)


class _Clock:
    """What a term reads of an env: its control-step count; what the ramp writes: its penalty factor."""

    def __init__(self, step_count):
        self.step_count, self.penalty_scale = step_count, 1.0


def _k(ramp, step_count):
    clock = _Clock(step_count)
    ramp.at_step(clock)
    return clock.penalty_scale


def test_rma_penalty_scale_rises_geometrically_from_k0():
    ramp = PenaltyRamp(0.03, 0.997, 24)
    ks = [_k(ramp, 24 * it) for it in (0, 1, 100, 1000, 5000)]
    assert ks[0] == pytest.approx(0.03) and ks[1] == pytest.approx(0.03**0.997)
    assert ks[2] == pytest.approx(0.03 ** (0.997**100)) and all(a < b for a, b in itertools.pairwise(ks))
    assert 0.8 < ks[3] < 0.9 and ks[4] == pytest.approx(1.0, abs=1e-3)
    assert _k(ramp, 22) == ks[0] and _k(ramp, 23) == ks[1]  # a step's k: the iteration its count ends in
    assert ramp.stats() == {"penalty_scale": ks[1]}


def test_a_run_builds_the_terms_its_config_asks_for():
    def names(curriculum, warmup=0):
        config = TrainConfig(curriculum=curriculum_config(curriculum), damping_warmup_iterations=warmup)
        return [type(t).__name__ for t in training_terms(config, make_curriculum(curriculum, seed=0))]

    assert names("rma") == ["PenaltyRamp", "ScheduleClock"]
    assert names("terrain_progression") == ["ScheduleClock", "TerrainLevels"]
    assert names("fixed_schedule") == ["ScheduleClock"] and names("hacl", warmup=400) == ["DampingWarmup"]


def test_rma_scales_only_the_penalty_terms_of_the_env_reward():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (2, 12))
    logs = {}
    for name, terms in (("fixed_schedule", ()), ("rma", (PenaltyRamp(0.03, 0.997, 24),))):
        env = LocomotionEnv(QUIET, make_curriculum(name, seed=0), terms)
        logs[name] = env.step(actions).log
    base, ramped = logs["fixed_schedule"], logs["rma"]
    assert ramped["reward/tracking_lin_vel"] == pytest.approx(base["reward/tracking_lin_vel"])
    assert base["reward/torques"] < 0
    assert ramped["reward/torques"] == pytest.approx(0.03 * base["reward/torques"])
    assert ramped["reward/orientation"] == pytest.approx(0.03 * base["reward/orientation"])


def test_terrain_progression_moves_envs_up_down_and_wraps_past_the_top():
    levels = TerrainLevels(4.0, 0.5, np.random.default_rng(0))
    before = np.array([0, 1, 2, 4, 4])
    walked = np.array([5.0, 0.5, 2.0, 6.0, 2.0])
    commanded = np.array([10.0, 10.0, 2.0, 10.0, 2.0])
    new = levels.next_levels(before, walked, commanded, count=5)
    assert new[:3].tolist() == [1, 0, 2]  # up (walked > 4 m), down (< half the command), stays
    assert 0 <= new[3] < 5 and new[4] == 4  # past the top: a random level; the top, walked enough: stays
    assert levels.stats() == {"terrain_moves_up": 2.0, "terrain_moves_down": 1.0}
    restored = TerrainLevels(4.0, 0.5, np.random.default_rng(0))
    restored.load_state_dict(levels.state_dict())
    assert restored.stats() == levels.stats()


def test_the_env_moves_an_env_that_walked_far_to_the_next_terrain():
    config = dataclasses.replace(QUIET, terrain=TerrainConfig(kinds=("flat", "rough")), episode_length_s=0.1)
    curriculum = make_curriculum("terrain_progression", seed=0)
    env = LocomotionEnv(config, curriculum, [TerrainLevels(4.0, 0.5, curriculum.rng)])
    assert env.terrain_level.tolist() == [0, 1] and env.terrain.kinds == ("flat", "rough")
    rough_geom = env.model.geom("terrain_rough").id
    assert env.physics.expand("geom_pos")[0, rough_geom, 2] == -PARKED_DEPTH
    for _ in range(round(0.1 / env.dt) - 1):
        env.step(np.zeros((2, 12)))
    env.episode_distance[:] = [9.0, 0.0]  # env 0 walked far; env 1 stood still under its command
    env.commands[1] = (1.0, 0.0, 0.0)
    result = env.step(np.zeros((2, 12)))
    assert result.time_outs.all()
    assert env.terrain_level.tolist() == [1, 0] and env.terrain.env_terrain.tolist() == ["rough", "flat"]
    assert env.physics.expand("geom_pos")[0, rough_geom, 2] == 0.0
    assert result.log["env/terrain_level"] == 0.5


def test_rmas_ramp_counts_ppos_iterations_and_an_older_config_with_its_own_count_still_reads():
    (ramp, _clock) = make_curriculum("rma", seed=0).training_terms(32)
    assert ramp.steps_per_iteration == 32  # PPO's rollout length, not an option of its own
    older = build_config(RMAConfig, {"steps_per_iteration": 24, "initial_penalty_scale": 0.05}, "an older config")
    assert older == RMAConfig(initial_penalty_scale=0.05)
    with pytest.raises(HaclError, match="has no option 'steps_per_episode'"):
        build_config(RMAConfig, {"steps_per_episode": 24}, "a config")
