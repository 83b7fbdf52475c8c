"""rsl-rl's internals as the adapter reaches them, on the pinned release; the cheaper PPO update computes the very
values rsl-rl's own does."""

import inspect
from importlib.metadata import version
from pathlib import Path

import pytest
import torch
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from rsl_rl.modules import EmpiricalNormalization
from rsl_rl.storage import RolloutStorage

from hacl.adapters.rsl_rl import contiguous_mini_batches
from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer

CONSTRAINTS = Path(__file__).parents[2] / "constraints.txt"


def test_the_installed_rsl_rl_is_the_release_the_adapter_was_checked_against():
    pins = dict(line.split("==") for line in CONSTRAINTS.read_text().splitlines() if "==" in line)
    assert version("rsl-rl-lib") == pins["rsl-rl-lib"], "re-check hacl/adapters/rsl_rl.py's list, then the pin"


def test_every_rsl_rl_internal_the_adapter_lists_is_there():
    generator = inspect.signature(RolloutStorage.mini_batch_generator)
    assert list(generator.parameters) == ["self", "num_mini_batches", "num_epochs"]
    batch = set(inspect.signature(RolloutStorage.Batch).parameters)
    assert {"observations", "actions", "values", "advantages", "returns", "old_actions_log_prob"} <= batch
    assert "old_distribution_params" in batch
    storage = inspect.getsource(RolloutStorage)
    fields = ("observations", "actions", "values", "advantages", "returns", "actions_log_prob", "distribution_params")
    for field in (*fields, "num_envs", "num_transitions_per_env", "device"):
        assert f"self.{field}" in storage, field
    assert "self._get_latent_dim()" in inspect.getsource(MLPModel.__init__)  # TeacherActor sizes the MLP by it
    assert "get_latent" in dict(inspect.getmembers(MLPModel)) and isinstance(EmpiricalNormalization.mean, property)
    assert "self.storage" in inspect.getsource(PPO) and "self.optimizer" in inspect.getsource(PPO)


@pytest.mark.integration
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
