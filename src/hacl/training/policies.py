"""The trained policies of a checkpoint, rebuilt without an env: the student (deployable) and the teacher."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from hacl.envs.observations import ACTOR_GROUPS, STUDENT_GROUP, observation_layout
from hacl.robots import NUM_JOINTS
from hacl.training.config import TrainConfig
from hacl.training.models import StudentPolicy, TeacherActor, adaptation_module
from hacl.training.run_folder import config_from_checkpoint, load_checkpoint, restoring
from hacl.training.trainer import rsl_rl_config


@dataclass
class Policies:
    """A checkpoint's student and teacher (eval mode), its config, iteration and logged history."""

    student: StudentPolicy
    teacher: TeacherActor
    config: TrainConfig
    iteration: int
    history: list[dict[str, float]]

    def act(self, observations: dict[str, np.ndarray], which: str = "student") -> np.ndarray:
        """Deterministic actions from an env's numpy observation groups (``which``: student or teacher)."""
        with torch.no_grad():
            if which == "student":
                actions = self.student(torch.from_numpy(observations[STUDENT_GROUP]))
            else:
                obs = {k: torch.from_numpy(observations[k]) for k in ACTOR_GROUPS}
                actions = self.teacher(TensorDict(obs, batch_size=[len(observations[ACTOR_GROUPS[0]])]))
        return actions.numpy()


def example_observations(config: TrainConfig, n: int = 1) -> TensorDict:
    """Zero observations with the shapes a policy of this config takes (for building and export)."""
    widths = observation_layout(config.env).widths
    return TensorDict({k: torch.zeros(n, d) for k, d in widths.items()}, batch_size=[n])


def load_policies(path: Path) -> Policies:
    """Student and teacher of a hacl checkpoint (``weights_only=True``; one clear error for anything else)."""
    state = load_checkpoint(Path(path))
    config = config_from_checkpoint(state, path)
    actor_cfg = dict(rsl_rl_config(config)["actor"])
    actor_class = actor_cfg.pop("class_name")
    obs = example_observations(config)
    teacher = actor_class(obs, {"actor": list(ACTOR_GROUPS)}, "actor", NUM_JOINTS, **actor_cfg)
    adaptation = adaptation_module(config, obs[STUDENT_GROUP].shape[-1])
    with restoring(path):
        teacher.load_state_dict(state["ppo"]["actor_state_dict"])
        adaptation.load_state_dict(state["student"]["adaptation"])
    teacher.eval()
    return Policies(StudentPolicy(teacher, adaptation), teacher, config, int(state["iteration"]), state["history"])
