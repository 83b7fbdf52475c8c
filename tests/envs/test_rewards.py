"""Reward terms against hand computations; penalties are 0 where they should be and grow the right way."""

import numpy as np
import pytest

from hacl.envs import rewards as r


def test_tracking_rewards_by_hand():
    cmd = np.array([[1.0, 0.0], [1.0, 0.0]])
    vel = np.array([[0.5, 0.2], [1.0, 0.0]])
    np.testing.assert_allclose(r.tracking_lin_vel(cmd, vel, 0.25), [np.exp(-(0.25 + 0.04) / 0.25), 1.0])
    np.testing.assert_allclose(r.tracking_ang_vel(np.array([1.0, -2.0]), np.array([0.5, -2.0]), 0.25), [np.exp(-1), 1])


def test_tracking_progress_is_linear_in_the_commanded_direction_and_capped():
    cmd = np.array([[6.0, 0.0], [6.0, 0.0], [6.0, 0.0], [6.0, 0.0], [0.0, 2.0], [0.05, 0.0]])
    vel = np.array([[5.0, 1.0], [0.0, 0.0], [7.0, 0.0], [-1.0, 0.0], [3.0, 1.0], [0.05, 0.0]])
    np.testing.assert_allclose(r.tracking_progress(cmd, vel), [5 / 6, 0, 1, 0, 0.5, 0])
    # where the kernel pays ~0, running 5 m/s at a 6 m/s command still pays far more than standing
    assert r.tracking_lin_vel(cmd[:2], vel[:2], 0.25)[0] < 0.02


def test_penalties_vanish_when_still_and_level_and_grow():
    zero3 = np.zeros((1, 3))
    assert r.lin_vel_z(zero3)[0] == 0 and r.ang_vel_xy(zero3)[0] == 0
    assert r.lin_vel_z(np.array([[0, 0, 0.2]]))[0] < r.lin_vel_z(np.array([[0, 0, 0.4]]))[0]
    assert r.ang_vel_xy(np.array([[0.1, 0, 5.0]]))[0] == pytest.approx(0.01)  # yaw rate is not penalised
    assert r.orientation(np.array([[0.0, 0.0, -1.0]]))[0] == 0
    tilt = [r.orientation(np.array([[np.sin(a), 0, -np.cos(a)]]))[0] for a in (0.1, 0.3)]
    assert 0 < tilt[0] < tilt[1]
    a = np.ones((1, 12))
    assert r.action_rate(a, a)[0] == 0 and r.action_rate(a, 0 * a)[0] == 12
    assert r.torques(np.zeros((1, 12)))[0] == 0 and r.torques(np.full((1, 12), 2.0))[0] == 48
    assert r.dof_acc(a, a, 0.02)[0] == 0 and r.dof_acc(a, 0 * a, 0.02)[0] == pytest.approx(12 * 2500)
    assert r.collision(np.zeros((1, 5)))[0] == 0 and r.collision(np.array([[0, 3.0, 0, 0, 2.0]]))[0] == 2


def test_joint_limit_penalty_by_hand():
    lower, upper = np.full(12, -1.0), np.full(12, 1.0)
    inside = np.zeros((1, 12))
    assert r.dof_pos_limits(inside, lower, upper, 0.9)[0] == 0
    past = inside.copy()
    past[0, 3] = 0.95  # 0.05 past the soft limit 0.9
    past[0, 7] = -1.0  # 0.1 past -0.9
    assert r.dof_pos_limits(past, lower, upper, 0.9)[0] == pytest.approx(0.15)


def test_feet_air_time_by_hand():
    first = np.array([[True, False, False, True]])
    air = np.array([[0.7, 0.1, 0.2, 0.3]])
    assert r.feet_air_time(first, air, np.array([[1.0, 0.0]]), 0.5)[0] == pytest.approx(0.2 - 0.2)
    first = np.array([[True, False, False, False]])
    assert r.feet_air_time(first, air, np.array([[1.0, 0.0]]), 0.5)[0] == pytest.approx(0.2)
    assert r.feet_air_time(first, air, np.array([[0.0, 0.05]]), 0.5)[0] == 0  # standing: no reward
