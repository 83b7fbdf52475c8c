"""A single-robot Gymnasium view of the batched env, registered as ``hacl/Go1-v0``, ``hacl/Go2-v0`` and
``hacl/MiniCheetah-v0``.

    import gymnasium as gym
    import hacl.envs.gym  # registers the ids (or: gym.make("hacl.envs.gym:hacl/Go1-v0"))
    env = gym.make("hacl/Go1-v0")

Observations are the 45-value proprioceptive vector, actions the 12 joint-target offsets (scaled by the
robot's action scale). Commands come from a curriculum (``uniform`` by default) or are fixed with
``command=(vx, vy, wz)``. An episode ends on a fall or tip-over (terminated) or after 20 s (truncated).
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import gymnasium
import numpy as np

from hacl.curricula import make_curriculum
from hacl.curricula.base import Curriculum
from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.observations import POLICY_DIM
from hacl.robots import NUM_JOINTS


class QuadrupedGymEnv(gymnasium.Env):
    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(
        self,
        robot: str = "go1",
        curriculum: str = "uniform",
        command: tuple[float, float, float] | None = None,
        config: EnvConfig | None = None,
    ) -> None:
        self._config = dataclasses.replace(config or EnvConfig(), robot=robot, num_envs=1)
        self._curriculum_name = curriculum
        self._command = command
        self._env: LocomotionEnv | None = None
        limit = self._config.action_clip
        self.action_space = gymnasium.spaces.Box(-limit, limit, (NUM_JOINTS,), np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (POLICY_DIM,), np.float32)

    def _curriculum(self, seed: int) -> Curriculum:
        if self._command is not None:
            return make_curriculum("fixed_command", commands=(tuple(self._command),))
        return make_curriculum(self._curriculum_name, seed=seed)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        env_seed = int(self.np_random.integers(2**31))
        self._env = LocomotionEnv(dataclasses.replace(self._config, seed=env_seed), self._curriculum(env_seed))
        return self._env.observations["policy"][0], self._info()

    def step(self, action):
        if self._env is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        result = self._env.step(np.asarray(action, dtype=np.float64)[None, :])
        truncated = bool(result.time_outs[0])
        terminated = bool(result.dones[0]) and not truncated
        return result.observations["policy"][0], float(result.rewards[0]), terminated, truncated, self._info()

    def _info(self) -> dict[str, Any]:
        env = self._env
        return {"command": env.commands[0].copy(), "base_lin_vel": env.state.lin_vel[0].copy()}


IDS = {"go1": "hacl/Go1-v0", "go2": "hacl/Go2-v0", "mini_cheetah": "hacl/MiniCheetah-v0"}
for _robot, _id in IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=QuadrupedGymEnv, kwargs={"robot": _robot})
