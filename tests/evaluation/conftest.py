"""A real (tiny) pair of run folders that the evaluation tests read: 16 envs, 3 iterations, every one saved."""

import dataclasses

import pytest

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.runs import run_training


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    config = TrainConfig(
        env=EnvConfig(num_envs=16),
        policy=PolicyConfig(hidden_dims=(32, 16)),
        iterations=3,
        save_interval=1,
        log_dir=root,
    )
    return [run_training(dataclasses.replace(config, seed=seed, run_name=f"seed{seed}")) for seed in (0, 1)]
