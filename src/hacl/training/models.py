"""Teacher and student (rapid-locomotion style): a privileged encoder, and an adaptation module beside PPO.

The teacher acts on ``[o_t, z_t]`` where ``z_t = e(extrinsics)`` encodes the true base velocity and the
randomised parameters; PPO trains actor, encoder and critic together. Beside PPO, an adaptation
module learns to infer ``z_t`` from the last ``h`` policy observations (MSE to the teacher's latent,
which it never changes). The student is the teacher's MLP head fed by the adaptation module: it needs
only proprioception, so it is the policy that is evaluated for deployment and exported.
"""

from __future__ import annotations

import copy

import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP, EmpiricalNormalization
from tensordict import TensorDict
from torch import nn

from hacl.envs.observations import ACTOR_GROUPS, STUDENT_GROUP
from hacl.training.config import TrainConfig


class TeacherActor(MLPModel):
    """rsl-rl's MLPModel on ``[policy, encoder(extrinsics)]`` (its obs set must be the layout's actor groups)."""

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        encoder_hidden_dims: tuple[int, ...] | list[int] = (64, 32),
        latent_dim: int = 8,
        **mlp_kwargs,
    ) -> None:
        if obs_groups[obs_set] != list(ACTOR_GROUPS):
            raise ValueError(f"TeacherActor needs the groups {list(ACTOR_GROUPS)}, got {obs_groups[obs_set]}")
        self.policy_dim = obs[ACTOR_GROUPS[0]].shape[-1]
        self.latent_dim = latent_dim
        super().__init__(obs, obs_groups, obs_set, output_dim, **mlp_kwargs)
        activation = mlp_kwargs.get("activation", "elu")
        self.encoder = MLP(self.obs_dim - self.policy_dim, latent_dim, list(encoder_hidden_dims), activation)

    def _get_latent_dim(self) -> int:
        return self.policy_dim + self.latent_dim

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state=None) -> torch.Tensor:
        normalized = super().get_latent(obs, masks, hidden_state)
        return torch.cat([normalized[..., : self.policy_dim], self.encoder(normalized[..., self.policy_dim :])], -1)

    def encode(self, obs: TensorDict) -> torch.Tensor:
        """The privileged latent ``z_t`` the student learns to infer."""
        return self.get_latent(obs)[..., self.policy_dim :]

    def policy_standardizer(self) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, scale) so that ``(o - mean) / scale`` is how the actor normalises the policy observation."""
        if not self.obs_normalization:
            return torch.zeros(self.policy_dim), torch.ones(self.policy_dim)
        norm = self.obs_normalizer
        return norm.mean[: self.policy_dim], norm.std[: self.policy_dim] + norm.eps


class AdaptationModule(nn.Module):
    """``z_hat = A(history)``: the last h policy observations (flattened, oldest first) to the teacher's latent."""

    def __init__(self, history_dim: int, latent_dim: int, hidden_dims: tuple[int, ...], activation: str) -> None:
        super().__init__()
        self.normalizer = EmpiricalNormalization(history_dim)
        self.mlp = MLP(history_dim, latent_dim, list(hidden_dims), activation)

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.normalizer(history))


def adaptation_module(config: TrainConfig, history_dim: int) -> AdaptationModule:
    """The adaptation module a config describes (one place, so the trainer and the loader build the same)."""
    return AdaptationModule(history_dim, config.policy.latent_dim, config.student.hidden_dims, config.policy.activation)


class StudentPolicy(nn.Module):
    """The deployable policy: flattened history (n, h * 45), newest last, to actions (n, 12). Deterministic.

    A frozen copy (the teacher's normaliser, MLP head and output transform; the adaptation module), so
    training on afterwards does not change it; TorchScript- and ONNX-exportable.
    """

    def __init__(self, teacher: TeacherActor, adaptation: AdaptationModule) -> None:
        super().__init__()
        mean, scale = teacher.policy_standardizer()
        self.register_buffer("obs_mean", mean.clone())
        self.register_buffer("obs_scale", scale.clone())
        self.adaptation = copy.deepcopy(adaptation).eval()
        self.mlp = copy.deepcopy(teacher.mlp)
        self.output = teacher.distribution.as_deterministic_output_module()
        self.policy_dim = teacher.policy_dim
        self.history_dim = adaptation.normalizer.mean.shape[-1]

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        obs = (history[:, -self.policy_dim :] - self.obs_mean) / self.obs_scale
        return self.output(self.mlp(torch.cat([obs, self.adaptation(history)], dim=-1)))


class Distillation:
    """Trains the adaptation module on each rollout's histories against the teacher's (detached) latents."""

    def __init__(
        self,
        teacher: TeacherActor,
        adaptation: AdaptationModule,
        learning_rate: float,
        num_learning_epochs: int,
        num_mini_batches: int,
    ) -> None:
        self.teacher = teacher
        self.adaptation = adaptation
        self.optimizer = torch.optim.Adam(self.adaptation.parameters(), lr=learning_rate)
        self.num_learning_epochs = num_learning_epochs
        self.num_mini_batches = num_mini_batches

    def update(self, observations: TensorDict) -> dict[str, float]:
        """One pass over a rollout's (steps, envs) observations; mean latent MSE and student-teacher action MSE."""
        obs = observations.flatten(0, 1)
        history = obs[STUDENT_GROUP]
        with torch.no_grad():
            target = self.teacher.encode(obs)
        self.adaptation.train()
        self.adaptation.normalizer.update(history)
        n = history.shape[0]
        size = max(1, n // self.num_mini_batches)
        losses = []
        for _ in range(self.num_learning_epochs):
            order = torch.randperm(n).to(history.device)
            for start in range(0, size * self.num_mini_batches, size):
                batch = order[start : start + size]
                loss = (self.adaptation(history[batch]) - target[batch]).square().mean()
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                losses.append(loss.item())
        with torch.no_grad():  # how well the student imitates the teacher on this rollout (one minibatch)
            sample = obs[order[:size]]
            student = self.student()(sample[STUDENT_GROUP])
            teacher = self.teacher(sample)
            action_mse = (student - teacher).square().mean().item()
        return {"student/latent_mse": sum(losses) / len(losses), "student/action_mse": action_mse}

    def student(self) -> StudentPolicy:
        return StudentPolicy(self.teacher, self.adaptation)

    def state_dict(self) -> dict:
        return {"adaptation": self.adaptation.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.adaptation.load_state_dict(state["adaptation"])
        self.optimizer.load_state_dict(state["optimizer"])
