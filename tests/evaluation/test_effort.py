"""Where the reward and the torque go: hand-made steps give the shares and means by hand, and eval reports them."""

import json
import math

import numpy as np
import pytest

from hacl.evaluation import effort
from hacl.evaluation.evaluate import EvalConfig
from hacl.evaluation.report import evaluate_run

LIMITS = np.tile([20.0, 20.0, 30.0], 4)
SPEEDS = np.tile([30.0, 30.0, 20.0], 4)


def test_shares_and_means_count_only_the_steady_steps_of_each_episode():
    steps, envs = 4, 2
    torques = np.zeros((steps, envs, 12))
    torques[:, 0, 1] = 19.5  # env 0: FR thigh at 97.5 % of its limit on every step
    torques[:, 0, 4] = -19.0  # FL thigh at exactly 95 %: counts, either sign
    torques[:, 0, 2] = 28.0  # FR calf at 93 %: does not
    joint_vel = np.zeros((steps, envs, 12))
    joint_vel[:, 0, 2] = 25.0  # FR calf past its 20 rad/s
    steady = np.array([[False, False], [True, False], [True, False], [True, False]])  # env 1 never steady
    rewards = {"tracking_lin_vel": np.array([[9.0, 1], [1, 1], [2, 1], [3, 1]]), "torques": -np.ones((steps, envs))}
    out = effort.episode_effort(rewards, torques, joint_vel, joint_vel, LIMITS, SPEEDS, steady)
    assert out["reward/tracking_lin_vel"][0] == pytest.approx(2.0)  # the mean of steps 1-3, not step 0's 9
    assert out["reward/total"][0] == pytest.approx(1.0)
    assert out["torque_at_limit/thigh"][0] == pytest.approx(0.5)  # two of the four thighs
    assert out["torque_at_limit/calf"][0] == 0.0 and out["torque_at_limit/hip"][0] == 0.0
    assert out["speed_over_limit/calf"][0] == pytest.approx(0.25) and out["speed_over_limit/thigh"][0] == 0.0
    assert all(math.isnan(v[1]) for v in out.values())  # no steady step: no figure rather than a zero


def test_rows_average_a_commands_episodes_and_the_table_puts_the_largest_term_first():
    per_episode = {
        "reward/torques": np.array([-0.01, -0.03, np.nan]),
        "reward/tracking_lin_vel": np.array([0.02, 0.04, 0.5]),
        "reward/total": np.array([0.01, 0.01, 0.5]),
        "vx_achieved": np.array([1.0, 2.0, 3.0]),
    }
    per_episode |= {f"{p}/{k}": np.zeros(3) for p in ("torque_at_limit", "speed_over_limit") for k in ("hip", "calf")}
    per_episode |= {"torque_at_limit/thigh": np.array([0.2, 0.4, 1.0]), "speed_over_limit/thigh": np.zeros(3)}
    rows = effort.effort_rows(per_episode, [np.array([True, True, False]), np.array([False, False, True])])
    assert rows[0]["reward/torques"] == pytest.approx(-0.02) and rows[0]["torque_at_limit/thigh"] == pytest.approx(0.3)
    assert math.isnan(rows[1]["reward/torques"]) and "vx_achieved" not in rows[0]
    table = effort.effort_table(["vx 1", "vx 2"], rows)
    assert table[0] == "| | vx 1 | vx 2 |"
    assert table[2].startswith("| tracking_lin_vel | +0.0300 | +0.5000")  # largest magnitude first
    assert table[3] == "| torques | -0.0200 | – |" and table[4].startswith("| **total** |")
    assert "| thigh torque >= 95% of limit | 30 % | 100 % |" in table


def test_eval_reports_the_reward_terms_the_env_logs_and_the_torque_shares(runs, tmp_path):
    config = EvalConfig(vx=(1.0,), wz=(1.0,), episodes=2, duration_s=1.0, steady_from_s=0.2)
    result = evaluate_run(runs[0], config, tmp_path)
    saved = json.loads((tmp_path / "eval.json").read_text())
    assert len(saved["effort"]) == len(result["effort"]) == 2
    for written, returned in zip(saved["effort"], result["effort"], strict=True):
        assert written == pytest.approx(returned, nan_ok=True)
    row = saved["effort"][0]
    terms = {k: v for k, v in row.items() if k.startswith("reward/") and k != "reward/total"}
    assert "reward/torques" in terms and row["reward/torques"] < 0  # a real run's penalty, not a placeholder
    assert row["reward/total"] == pytest.approx(sum(terms.values()))
    assert all(0 <= row[f"torque_at_limit/{kind}"] <= 1 for kind in ("hip", "thigh", "calf"))
    markdown = (tmp_path / "eval.md").read_text()
    assert "## Where the reward and the torque go (flat)" in markdown and "| thigh torque >= 95% of limit |" in markdown


def test_a_torque_past_the_motors_line_at_its_speed_counts_and_the_line_says_whether_the_policy_stays_within():
    steps, envs = 2, 1
    torques = np.zeros((steps, envs, 12))
    joint_vel = np.zeros((steps, envs, 12))
    joint_vel[:, 0, 2] = 10.0  # FR calf at half its 20 rad/s: its line allows 30 (1 - 0.5) = 15 N m forward
    torques[0, 0, 2] = 14.0  # inside the line
    torques[1, 0, 2] = 25.0  # inside the 30 N m peak, past the line by more than the 5 % margin
    joint_vel[1, 0, 5] = -22.0  # FL calf past its speed limit, braking at its peak: inside its line
    torques[1, 0, 5] = 30.0
    steady = np.ones((steps, envs), dtype=bool)
    out = effort.episode_effort({}, torques, joint_vel, joint_vel, LIMITS, SPEEDS, steady)
    assert out["torque_past_envelope/calf"][0] == pytest.approx(0.125)  # one calf of four on one step of two
    assert out["torque_past_envelope/hip"][0] == 0.0 and out["torque_at_limit/calf"][0] == pytest.approx(0.125)
    assert out["peak_speed/calf"][0] == 22.0 and out["peak_torque/calf"][0] == 30.0
    rows = effort.effort_rows(out, [np.array([True])])
    assert effort.envelope_line(["vx 7"], rows).startswith("Within the motors' published envelope at every command: no")
    assert "calves past the torque-speed line in 12 % of steady steps at vx 7" in effort.envelope_line(["vx 7"], rows)
    fast = {k: 0.0 for k in rows[0]} | {"speed_over_limit/calf": 0.02}
    assert effort.envelope_line(["vx 7"], [fast]).endswith(
        ": no (the calves past the velocity limit in 2 % of steady steps at vx 7)."
    )  # only what leaves the envelope is named
    still = np.zeros_like(joint_vel)
    calm = effort.episode_effort({}, np.zeros_like(torques), still, still, LIMITS, SPEEDS, steady)
    assert ": yes (" in effort.envelope_line(["vx 7"], effort.effort_rows(calm, [np.array([True])]))


def test_a_torque_is_judged_at_the_speed_it_was_set_at_not_at_the_steps_end():
    torques, set_at, end = np.zeros((1, 1, 12)), np.zeros((1, 1, 12)), np.zeros((1, 1, 12))
    torques[0, 0, 2], set_at[0, 0, 2], end[0, 0, 2] = 14.0, 10.0, 15.0  # FR calf on its way up through the step
    steady = np.ones((1, 1), dtype=bool)
    out = effort.episode_effort({}, torques, end, set_at, LIMITS, SPEEDS, steady)
    assert out["torque_past_envelope/calf"][0] == 0.0  # inside 30 (1 - 10 / 20) = 15 N m where it was set
    late = effort.episode_effort({}, torques, end, end, LIMITS, SPEEDS, steady)
    assert late["torque_past_envelope/calf"][0] == pytest.approx(0.25)  # the line at 15 rad/s allows only 7.5
