"""A shortened learning run (slow: `pytest -m slow`): the tracking reward rises clearly above the untrained one."""

import numpy as np
import pytest

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer


@pytest.mark.slow
def test_go1_learns_to_track_forward_commands():
    """With the model's joint damping, where 70 iterations lift r_lin; the Go1's own (0) needs 200-500 iterations
    to track 1 m/s (docs/results.md, session 17), past what this test can spend. Measured 2026-12-17: with the
    Go1's own damping this run does not rise by 0.15 in 70 iterations."""
    env = EnvConfig(num_envs=1024, joint_damping="model")
    config = TrainConfig(env=env, policy=PolicyConfig(hidden_dims=(256, 128, 64)), seed=0)
    trainer = Trainer(config)
    trainer.train(70)  # about 4 minutes on 2 cores; docs/results.md has the full curve
    r_lin = np.array([h.get("episode/r_lin", np.nan) for h in trainer.history])
    untrained, trained = np.nanmean(r_lin[:5]), np.nanmean(r_lin[-5:])
    assert trained > untrained + 0.15, (untrained, trained)
