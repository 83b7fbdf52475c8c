"""A shortened learning run (slow: `pytest -m slow`): the tracking reward rises clearly above the untrained one."""

import numpy as np
import pytest

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer


@pytest.mark.slow
def test_go1_learns_to_track_forward_commands():
    config = TrainConfig(env=EnvConfig(num_envs=1024), policy=PolicyConfig(hidden_dims=(256, 128, 64)), seed=0)
    trainer = Trainer(config)
    trainer.train(70)  # about 4 minutes on 2 cores; docs/results.md has the full curve
    r_lin = np.array([h.get("episode/r_lin", np.nan) for h in trainer.history])
    untrained, trained = np.nanmean(r_lin[:5]), np.nanmean(r_lin[-5:])
    assert trained > untrained + 0.15, (untrained, trained)
