"""Every rsl-rl internal hacl reaches past rsl-rl's public API, in one place (rsl-rl-lib as pinned in
constraints.txt; ``tests/adapters/test_rsl_rl.py`` checks each against the installed release, so that an
upgrade breaks here, in one place):

- ``RolloutStorage.mini_batch_generator`` is replaced per storage (:func:`use_fast_update`), and our generator
  builds ``RolloutStorage.Batch`` from the storage's fields (``observations``, ``actions``, ``values``,
  ``advantages``, ``returns``, ``actions_log_prob``, ``distribution_params``, ``num_envs``,
  ``num_transitions_per_env``, ``device``);
- ``PPO.storage.observations``, the rollout's (steps, envs) observation groups, feeds the student's distillation
  (:func:`rollout_observations`);
- ``PPO.optimizer``'s param groups get ``foreach``;
- ``MLPModel._get_latent_dim``, which ``MLPModel.__init__`` sizes its MLP by, and ``MLPModel.get_latent`` are
  overridden by :class:`hacl.training.models.TeacherActor` (the privileged encoder's latent joins the policy's).

PPO's update made cheaper without changing a single value it computes (:func:`use_fast_update`):

- Minibatches as contiguous slices of one shuffled copy of the rollout. rsl-rl's
  ``RolloutStorage.mini_batch_generator`` draws one permutation per update and, for every epoch and
  minibatch, gathers each field at that minibatch's indices: ``epochs x fields`` gathers of the whole
  rollout. Permuting every field once and slicing it yields the same minibatches in the same order, value
  for value (a gather copies, it does not round), for one gather per field.
- Adam's multi-tensor (``foreach``) step in place of the per-tensor loop torch picks on a CPU: the same
  element-wise arithmetic, bit for bit, in fewer kernel launches.
"""

from __future__ import annotations

from collections.abc import Generator
from functools import partial

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.storage import RolloutStorage
from tensordict import TensorDict


def contiguous_mini_batches(
    storage: RolloutStorage, num_mini_batches: int, num_epochs: int = 8
) -> Generator[RolloutStorage.Batch, None, None]:
    """rsl-rl's feed-forward minibatches (the same permutation from the same torch RNG draw), as slices."""
    batch_size = storage.num_envs * storage.num_transitions_per_env
    if not 1 <= num_mini_batches <= batch_size:
        raise ValueError("num_mini_batches must be between 1 and the rollout batch size.")
    order = torch.randperm(batch_size, requires_grad=False, device=storage.device)
    observations = storage.observations.flatten(0, 1)[order]
    fields = [
        storage.actions,
        storage.values,
        storage.advantages,
        storage.returns,
        storage.actions_log_prob,
        *storage.distribution_params,
    ]
    actions, values, advantages, returns, log_prob, *distribution = (f.flatten(0, 1)[order] for f in fields)
    for _ in range(num_epochs):
        for i in range(num_mini_batches):
            part = slice(i * batch_size // num_mini_batches, (i + 1) * batch_size // num_mini_batches)
            yield RolloutStorage.Batch(
                observations=observations[part],
                actions=actions[part],
                values=values[part],
                advantages=advantages[part],
                returns=returns[part],
                old_actions_log_prob=log_prob[part],
                old_distribution_params=tuple(p[part] for p in distribution),
            )


def rollout_observations(alg: PPO) -> TensorDict:
    """The last rollout's observation groups, (steps, envs) per group, as PPO's storage holds them."""
    return alg.storage.observations


def use_fast_update(alg: PPO) -> None:
    """Give rsl-rl's PPO contiguous minibatches (its recurrent and distillation generators stay) and a
    ``foreach`` Adam step. Call it again after loading a checkpoint: an optimiser state carries its flags."""
    alg.storage.mini_batch_generator = partial(contiguous_mini_batches, alg.storage)
    if isinstance(alg.optimizer, torch.optim.Adam):
        for group in alg.optimizer.param_groups:
            group["foreach"] = True
