"""Where the scalars go: TensorBoard events always; Weights & Biases through rsl-rl's writer when asked."""

import dataclasses
import importlib.util

import pytest

from hacl.envs import EnvConfig
from hacl.errors import HaclError
from hacl.training.config import PolicyConfig, PPOConfig, TrainConfig
from hacl.training.runs import run_training
from hacl.training.trainer import Trainer

TINY = TrainConfig(
    env=EnvConfig(num_envs=8), policy=PolicyConfig(hidden_dims=(16,)), ppo=PPOConfig(num_steps_per_env=4), iterations=2
)


@pytest.mark.integration
def test_the_wandb_logger_writes_an_offline_run_beside_the_tensorboard_events(tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_DIR", str(tmp_path))
    monkeypatch.setenv("WANDB_SILENT", "true")
    config = dataclasses.replace(TINY, log_dir=tmp_path / "runs", run_name="logged", logger="wandb")
    run_dir = run_training(config)
    assert list(run_dir.glob("events.out.tfevents.*"))
    (offline,) = (tmp_path / "wandb").glob("offline-run-*")
    (log,) = offline.glob("*.wandb")
    assert log.stat().st_size > 1000  # the config and two iterations of scalars


def test_the_wandb_logger_without_wandb_installed_is_one_line(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "wandb" else real(name, *a))
    with pytest.raises(HaclError, match=r'--logger wandb needs the wandb package: pip install -e "\.\[wandb\]"'):
        Trainer(dataclasses.replace(TINY, logger="wandb"))
