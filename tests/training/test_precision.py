"""bf16 autocast of the updates: the losses on a fixed batch stay within the noise of fp32's."""

import copy
import dataclasses

import pytest
import torch

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer

pytestmark = pytest.mark.integration

SMALL = TrainConfig(env=EnvConfig(num_envs=64), policy=PolicyConfig(hidden_dims=(64, 32)), iterations=2)


def _update_losses(trainer: Trainer, precision: str, seed: int) -> dict[str, float]:
    """One PPO update of a copy of the trainer's algorithm over its stored rollout, and its mean losses."""
    alg = copy.deepcopy(trainer.alg)
    probe = copy.copy(trainer)
    probe.alg, probe.config = alg, dataclasses.replace(trainer.config, update_precision=precision)
    torch.manual_seed(seed)  # the minibatch permutation
    with probe._update_autocast():
        return {k: float(v) for k, v in alg.update().items()}


def test_bf16_update_losses_match_fp32_within_its_minibatch_noise():
    trainer = Trainer(SMALL)
    trainer.train(1)  # fill the rollout storage; the next update reads it
    with torch.inference_mode():
        obs = trainer.env.get_observations()
        for _ in range(trainer.config.ppo.num_steps_per_env):
            obs, rewards, dones, extras = trainer.env.step(trainer.alg.act(obs))
            trainer.alg.process_env_step(obs, rewards, dones, extras)
        trainer.alg.compute_returns(obs)
    fp32 = [_update_losses(trainer, "fp32", seed) for seed in (0, 1, 2)]
    bf16 = _update_losses(trainer, "bf16", 0)
    for key in ("value", "surrogate"):
        name = next(k for k in bf16 if key in k)
        noise = max(abs(a[name] - b[name]) for a in fp32 for b in fp32)
        assert abs(bf16[name] - fp32[0][name]) <= 3 * noise + 0.02 * abs(fp32[0][name]), (name, bf16, fp32)
    assert bf16 != fp32[0]  # autocast really changed the arithmetic
