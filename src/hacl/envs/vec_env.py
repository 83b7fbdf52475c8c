"""The rsl-rl ``VecEnv`` view of :class:`LocomotionEnv`: torch tensors and a ``TensorDict`` of groups.

Observation groups: ``policy`` (proprioception with noise), ``extrinsics`` (true base velocity and
every randomised parameter: what the teacher's encoder sees), ``privileged`` (the clean policy
observation and the extrinsics: the critic's input) and ``history`` (the last ``history_length``
policy observations, oldest first: the student's input).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from hacl.curricula.base import Curriculum
from hacl.curricula.terms import TrainingTerm
from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv


class HaclVecEnv(VecEnv):
    """rsl-rl adapter; the physics and the curriculum stay in numpy on the CPU."""

    def __init__(
        self,
        config: EnvConfig,
        curriculum: Curriculum | None = None,
        device: str = "cpu",
        training_terms: Sequence[TrainingTerm] = (),
    ) -> None:
        self.env = LocomotionEnv(config, curriculum, training_terms)
        self.cfg = config
        self.num_envs = config.num_envs
        self.num_actions = self.env.num_actions
        self.max_episode_length = self.env.max_episode_steps
        self.device = device
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)

    def _tensordict(self, observations: dict[str, np.ndarray]) -> TensorDict:
        return TensorDict(
            {k: torch.from_numpy(v).to(self.device) for k, v in observations.items()},
            batch_size=[self.num_envs],
            device=self.device,
        )

    def training_term_stats(self) -> dict[str, float]:
        """The log statistics of the env's training terms (RMA's penalty scale, the terrain moves)."""
        return {k: float(v) for term in self.env.training_terms for k, v in term.stats().items()}

    def joint_damping(self) -> float:
        """The leg joints' passive damping now (N m s / rad, env 0's mean; a warm-up changes it over training)."""
        return float(self.env.dof_damping[0, self.env.leg_dofs].mean())

    def state_dict(self) -> dict:
        """The env's state for a checkpoint (:meth:`LocomotionEnv.state_dict`)."""
        return self.env.state_dict()

    def load_state_dict(self, state: dict) -> None:
        self.env.load_state_dict(state)

    def get_observations(self) -> TensorDict:
        return self._tensordict(self.env.observations)

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        result = self.env.step(actions.detach().cpu().numpy())
        self.episode_length_buf = torch.from_numpy(self.env.episode_step.copy())
        extras = {"time_outs": torch.from_numpy(result.time_outs).to(self.device), "log": result.log}
        rewards = torch.from_numpy(result.rewards.astype(np.float32)).to(self.device)
        dones = torch.from_numpy(result.dones).to(self.device, dtype=torch.long)
        return self._tensordict(result.observations), rewards, dones, extras
