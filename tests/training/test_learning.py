"""A shortened learning run (slow: `pytest -m slow`): the tracking reward rises clearly above the untrained one."""

import numpy as np
import pytest

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer


@pytest.mark.slow
def test_go1_learns_to_track_forward_commands():
    """The Go1's own damping (0) after the cpu preset's 400-iteration warm-up from menagerie's: these 70
    iterations run at 83-100 % of menagerie's damping and lift r_lin. Without the warm-up the undamped Go1 needs
    200-500 iterations to track 1 m/s (docs/log.md, "2026-12-17: why the undamped Go1 is slow to its 1 m/s bar")
    and this run does not rise by 0.15 in 70 (measured 2026-12-17)."""
    env = EnvConfig(num_envs=1024)
    policy = PolicyConfig(hidden_dims=(256, 128, 64))
    config = TrainConfig(env=env, policy=policy, damping_warmup_iterations=400, seed=0)
    trainer = Trainer(config)
    trainer.train(70)  # about 4 minutes on 2 cores; docs/results.md has the full curve
    r_lin = np.array([h.get("episode/r_lin", np.nan) for h in trainer.history])
    untrained, trained = np.nanmean(r_lin[:5]), np.nanmean(r_lin[-5:])
    assert trained > untrained + 0.15, (untrained, trained)
