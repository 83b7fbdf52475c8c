"""Which terrain each env of a batch stands on, and what that changes for it (spawn height, friction, wrapping).

Every terrain is a geom of the one model; an env's own terrain sits at the origin and the others are parked
``PARKED_DEPTH`` below it through the per-env ``geom_pos`` field (:mod:`hacl.envs.terrains`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from hacl.envs.terrains import HEIGHTFIELDS, PARKED_DEPTH, TerrainConfig, terrain_height

SPAWN_PATCH = np.stack(np.meshgrid(np.linspace(-0.4, 0.4, 9), np.linspace(-0.4, 0.4, 9)), -1).reshape(-1, 2)
"""Points around the spawn point whose highest ground a robot is dropped above."""


class TerrainLayout:
    """The terrain of every env: assigned round-robin from ``config.kinds``, moved by a terrain curriculum."""

    def __init__(
        self, model: mujoco.MjModel, geoms: dict[str, str], geom_pos: np.ndarray, config: TerrainConfig
    ) -> None:
        self.config = config
        self.kinds = tuple(dict.fromkeys(config.kinds))
        """The distinct terrains of the model, in order: a terrain curriculum's levels of rising difficulty."""
        self._geom_pos = geom_pos  # (num_envs, ngeom, 3), the batch's per-env view
        self._geoms = np.array([model.geom(geoms[kind]).id for kind in self.kinds])
        self._spawn_height = np.array([terrain_height(k, SPAWN_PATCH, config).max() for k in self.kinds])
        n = len(geom_pos)
        self.levels = np.array([self.kinds.index(config.kinds[i % len(config.kinds)]) for i in range(n)])
        self.place(np.arange(n), self.levels)

    def place(self, ids: np.ndarray, levels: np.ndarray) -> None:
        """Put these envs on these terrains (indices into ``kinds``): that geom at the origin, the others parked
        below. Takes effect with the next ``set_const`` (every reset makes one)."""
        self.levels[ids] = levels
        for level, geom in enumerate(self._geoms):
            self._geom_pos[ids, geom, 2] = np.where(levels == level, 0.0, -PARKED_DEPTH)

    @property
    def env_terrain(self) -> np.ndarray:
        """Each env's terrain kind."""
        return np.asarray(self.kinds)[self.levels]

    @property
    def spawn_height(self) -> np.ndarray:
        return self._spawn_height[self.levels]

    @property
    def friction(self) -> np.ndarray:
        """Each env's terrain friction factor (tile is slippery)."""
        return np.where(self.env_terrain == "tile", self.config.tile_friction, 1.0)

    def wrap(self, qpos: np.ndarray) -> None:
        """Shift envs that walked off a periodic heightfield back by one period (in place)."""
        on_heightfield = np.isin(self.env_terrain, HEIGHTFIELDS)
        if not on_heightfield.any():
            return
        period = 2.0 * self.config.size
        for axis in (0, 1):
            coord = qpos[:, axis]
            far = on_heightfield & (np.abs(coord) > 0.5 * period)
            qpos[far, axis] -= np.sign(coord[far]) * period
