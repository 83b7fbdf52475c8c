"""The env's one seam to a physics engine: ``num_envs`` simulations of one model, stepped together.

Both backends give the env the same things: ``bind(name)`` a writable ``(num_envs, ...)`` array of a data
field (``qpos``, ``qvel``, ``ctrl``, ``time``, ``sensordata``, ``actuator_force``, ...), ``expand(name)``
the same for a model field made per-env (domain randomisation, terrain placement), and ``reset``,
``forward``, ``set_const`` and ``step``. Everything else (rewards, observations, terminations, resets,
randomisation) is the env's own code and runs unchanged on either.

- ``"cpu"``: ``mujoco.batch.Batch``, MuJoCo's C engine over the CPU's threads (the default);
- ``"warp"``: MuJoCo Warp (``pip install -e ".[gpu]"``) on a CUDA GPU or Warp's CPU device. On the CPU device
  the arrays are views of Warp's memory (no copies); on a GPU they are host mirrors, copied to and from the
  device around each call (:mod:`hacl.envs.warp_physics`), and the steps of one control step are one CUDA
  graph.
"""

from __future__ import annotations

from typing import Protocol

import mujoco
import mujoco.batch
import numpy as np

from hacl.envs.config import BACKENDS
from hacl.errors import HaclError


class Physics(Protocol):
    num_envs: int

    def bind(self, name: str) -> np.ndarray: ...

    def expand(self, name: str) -> np.ndarray: ...

    def reset(self, ids: np.ndarray, keyframe: int) -> None: ...

    def forward(self, ids: np.ndarray | None = None) -> None: ...

    def set_const(self, ids: np.ndarray | None = None) -> None: ...

    def step(self, nstep: int) -> np.ndarray:
        """``nstep`` physics steps of every env; a bool mask of the envs the engine refused to step."""
        ...


class BatchPhysics:
    """``mujoco.batch.Batch``: one MuJoCo simulation per env on the CPU's threads."""

    def __init__(self, model: mujoco.MjModel, num_envs: int, nthread: int = 0) -> None:
        self.num_envs = num_envs
        self.batch = mujoco.batch.Batch(model, num_envs, nthread=nthread, persistent=True)

    def bind(self, name: str) -> np.ndarray:
        return self.batch.bind(name)

    def expand(self, name: str) -> np.ndarray:
        return self.batch.expand(name)

    def reset(self, ids: np.ndarray, keyframe: int) -> None:
        self.batch.reset(ids, keyframe=keyframe, stage=mujoco.mjtStage.mjSTAGE_NONE)

    def forward(self, ids: np.ndarray | None = None) -> None:
        self.batch.forward() if ids is None else self.batch.forward(ids)

    def set_const(self, ids: np.ndarray | None = None) -> None:
        self.batch.set_const() if ids is None else self.batch.set_const(ids)

    def step(self, nstep: int) -> np.ndarray:
        failed = np.zeros(self.num_envs, dtype=bool)
        try:
            self.batch.step(nstep=nstep)
        except mujoco.batch.SimulationError as err:  # those sims kept their state; the others stepped
            failed[err.ids] = True
        return failed


def make_physics(backend: str, model: mujoco.MjModel, num_envs: int, nthread: int, device: str | None) -> Physics:
    """The backend by name (``EnvConfig.backend``)."""
    if backend == "cpu":
        return BatchPhysics(model, num_envs, nthread)
    if backend == "warp":
        from hacl.envs.warp_physics import WarpPhysics  # optional dependency: only imported when asked for

        return WarpPhysics(model, num_envs, device)
    raise HaclError(f"unknown physics backend '{backend}' (known: {', '.join(BACKENDS)})")
