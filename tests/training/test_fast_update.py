"""The cheaper PPO update computes the very values rsl-rl's own does."""

import pytest
import torch

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.fast_update import contiguous_mini_batches
from hacl.training.trainer import Trainer

pytestmark = pytest.mark.integration


def test_contiguous_minibatches_equal_rsl_rls_gathers():
    trainer = Trainer(TrainConfig(env=EnvConfig(num_envs=16), policy=PolicyConfig(hidden_dims=(32, 16))))
    trainer.train(1)
    assert all(group["foreach"] for group in trainer.alg.optimizer.param_groups)
    storage = trainer.alg.storage
    torch.manual_seed(0)
    gathered = list(type(storage).mini_batch_generator(storage, 4, 3))
    torch.manual_seed(0)
    sliced = list(contiguous_mini_batches(storage, 4, 3))
    assert len(gathered) == len(sliced) == 12
    for a, b in zip(gathered, sliced, strict=True):
        assert (a.observations == b.observations).all()
        for field in ("actions", "values", "advantages", "returns", "old_actions_log_prob"):
            assert torch.equal(getattr(a, field), getattr(b, field))
        for p, q in zip(a.old_distribution_params, b.old_distribution_params, strict=True):
            assert torch.equal(p, q)


def test_the_foreach_adam_step_is_bit_identical_to_the_loop():
    def trained(foreach: bool) -> list[torch.Tensor]:
        torch.manual_seed(0)
        params = [torch.randn(shape, requires_grad=True) for shape in ((64, 32), (64,), (8, 64))]
        optimizer = torch.optim.Adam(params, lr=1e-3, foreach=foreach)
        for _ in range(20):
            for p in params:
                p.grad = torch.randn_like(p)
            optimizer.step()
        return params

    for a, b in zip(trained(False), trained(True), strict=True):
        assert torch.equal(a, b)
