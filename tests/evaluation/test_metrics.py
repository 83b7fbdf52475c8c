"""The metrics against hand computations, and against scripted robots that stand, fall or flail."""

import numpy as np
import pytest

from hacl.envs import EnvConfig
from hacl.envs.randomization import RandomizationConfig
from hacl.evaluation import metrics
from hacl.evaluation.evaluate import EvalConfig, evaluate_policy, summarize
from hacl.evaluation.statistics import proportion_ci

EVAL = EvalConfig(vx=(1.0,), wz=(), episodes=4, duration_s=3.0, steady_from_s=1.0)
NOMINAL = EnvConfig(randomization=RandomizationConfig(enabled=False))


def test_cost_of_transport_and_stability_equal_a_hand_computation():
    rng = np.random.default_rng(0)
    steps, envs, dt = 6, 3, 0.02
    torques, joint_vel = rng.normal(0, 5, (steps, envs, 12)), rng.normal(0, 3, (steps, envs, 12))
    mask = rng.random((steps, envs)) > 0.3
    mass, distance = np.array([12.0, 13.0, 14.0]), np.array([1.5, 0.05, 2.0])
    power = metrics.positive_power(torques, joint_vel)
    cot = metrics.cost_of_transport(power, dt, mass, distance, mask)
    for e in range(envs):
        energy = 0.0
        for t in range(steps):
            if mask[t, e]:
                energy += sum(max(torques[t, e, j] * joint_vel[t, e, j], 0.0) for j in range(12)) * dt
        expected = energy / (mass[e] * 9.81 * distance[e]) if distance[e] >= 0.1 else np.nan
        np.testing.assert_allclose(cot[e], expected, rtol=1e-12)

    penalties = {"orientation": rng.random((steps, envs)), "collision": rng.integers(0, 3, (steps, envs)) * 1.0}
    weights = metrics.StabilityWeights()
    alive = np.cumprod(rng.random((steps, envs)) > 0.15, axis=0).astype(bool)  # up until a failure
    window = np.zeros((steps, envs), dtype=bool)
    window[2:] = True  # scored from step 2 on
    score = metrics.stability_score(penalties, alive, window, weights)
    for e in range(envs):
        total = 0.0
        for t in range(2, steps):
            if alive[t, e]:
                total += np.exp(
                    -weights.orientation * penalties["orientation"][t, e]
                    - weights.collision * penalties["collision"][t, e]
                )
        np.testing.assert_allclose(score[e], total / (steps - 2), rtol=1e-12)
    assert np.all((score >= 0) & (score <= 1))


def test_a_failure_is_named_by_the_body_that_touched_and_then_by_the_other_terminations():
    names = ("fell", "tipped", "nan_actions", "blown_up")
    ended = {name: np.zeros(6, bool) for name in names}
    ended["fell"][:4] = True
    ended["tipped"][[0, 4]] = True
    ended["blown_up"][5] = True
    contact = np.zeros((6, 5))  # trunk, FR, FL, RR, RL thighs
    contact[0, 0] = contact[1, 2] = contact[2, 4] = 50.0
    contact[3, [1, 3]] = 50.0  # a front and a rear thigh: the front one names it
    contact[4, 0] = 0.05  # under the threshold: not a touch
    causes = metrics.failure_causes(ended, contact, threshold=1.0)
    named = [metrics.FAILURE_CAUSES[c] if c >= 0 else None for c in causes]
    assert named == ["trunk", "front thigh", "rear thigh", "front thigh", "tipped", "blown_up"]
    assert metrics.failure_causes({n: np.zeros(2, bool) for n in names}, np.zeros((2, 5)), 1.0).tolist() == [-1, -1]


def test_wilson_interval():
    low, high = proportion_ci(8, 10)
    assert 0.44 < low < 0.5 and 0.94 < high < 0.97  # the textbook values 0.490, 0.943
    assert proportion_ci(10, 10)[1] == pytest.approx(1.0)


def _zeros(obs):
    return np.zeros((len(obs["policy"]), 12))


def test_a_standing_policy_stands_still_and_succeeds():
    per_episode, _ = evaluate_policy(_zeros, NOMINAL, EVAL)
    assert per_episode["success"].mean() == 1.0
    assert np.all(np.abs(per_episode["vx_achieved"]) < 0.1)


def test_standing_asked_for_twice_is_one_row_of_its_own_episodes():
    """vx 0 and wz 0 are the same command: one table row of ``episodes`` episodes, not two rows of twice as many."""
    config = EvalConfig(vx=(0.0, 1.0), wz=(0.0,), episodes=2, duration_s=1.0, steady_from_s=0.5)
    np.testing.assert_array_equal(config.commands, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    per_episode, _ = evaluate_policy(_zeros, NOMINAL, config)
    rows = summarize(per_episode, config.commands)
    assert [(row["vx_command"], row["episodes"]) for row in rows] == [(0.0, 2), (1.0, 2)]


def test_a_scripted_fall_is_a_failure_and_a_random_policy_is_less_stable():
    def fold(obs):  # thighs forward, calves folded: the trunk drops onto the ground
        actions = np.zeros((len(obs["policy"]), 12))
        actions[:, 1::3], actions[:, 2::3] = 6.0, 6.0
        return actions

    fallen, _ = evaluate_policy(fold, NOMINAL, EVAL)
    assert fallen["success"].mean() == 0.0
    named = sum(fallen[f"failed/{cause}"] for cause in metrics.FAILURE_CAUSES)
    np.testing.assert_array_equal(named, 1.0)  # every failed episode has exactly one cause
    assert np.all(fallen["stability"] < 0.05)  # a fall costs the rest of the episode (scored, not dropped)
    standing, _ = evaluate_policy(_zeros, NOMINAL, EVAL)
    rng = np.random.default_rng(0)
    flailing, _ = evaluate_policy(lambda obs: rng.normal(0, 1.0, (len(obs["policy"]), 12)), NOMINAL, EVAL)
    assert np.mean(flailing["stability"]) < np.mean(standing["stability"])
    assert np.all(standing["stability"] > 0.9)
