"""Terrains of the robustness study (paper section V, simulated), selectable per run and mixable across envs.

| name      | what                                                         | paper's surface        |
| --------- | ------------------------------------------------------------ | ---------------------- |
| `flat`    | plane, high friction                                         | woolen carpet          |
| `tile`    | plane, friction scaled by `tile_friction` (0.35)             | tile                   |
| `rough`   | periodic heightfield of smooth noise, `rough_amplitude` high | cement, grass          |
| `stones`  | periodic heightfield of scattered square stones              | pebbles, broken rocks  |
| `slope15` | plane tilted 15 degrees about y (uphill along +x)            | slope cement (15 deg)  |
| `slope20` | plane tilted 20 degrees about y                              | slope wooden (20 deg)  |

Every terrain is one geom of the same model; an env uses one of them and the others are moved 100 m
below it (``geom_pos`` is a per-env model field), so one batch mixes terrains at no cost. Heightfields
are periodic with period ``2 * size``: an env that walks off one is shifted back by a period, which
changes nothing it can feel. Friction lives on the feet (contact friction is the larger of the two
geoms'), so terrains carry a tiny friction and the per-env foot friction sets the contact's.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hacl.errors import HaclError

TERRAINS = ("flat", "tile", "rough", "stones", "slope15", "slope20")
HEIGHTFIELDS = ("rough", "stones")
PARKED_DEPTH = 100.0  # how far below the active terrain the unused ones wait (m)
WORLD_CONTYPE = 1


@dataclass(frozen=True)
class TerrainConfig:
    """Which terrains the envs use and how they are made."""

    kinds: tuple[str, ...] = ("flat",)
    """Terrains assigned to the envs round-robin (env i gets kinds[i % len(kinds)])."""
    tile_friction: float = 0.35
    """Friction multiplier of `tile` against `flat`."""
    rough_amplitude: float = 0.04
    """Peak-to-peak height of the `rough` noise (m)."""
    stone_height: float = 0.06
    """Largest stone height of `stones` (m)."""
    stone_size: float = 0.2
    """Side of a stone (m)."""
    stone_density: float = 0.35
    """Share of the `stones` ground covered by stones."""
    size: float = 10.0
    """Half-size of a heightfield's periodic patch (m)."""
    resolution: float = 0.05
    """Heightfield cell size (m)."""
    seed: int = 0
    """Seed of the heightfields' shapes."""

    def __post_init__(self) -> None:
        if not self.kinds:
            raise HaclError("terrain.kinds needs at least one terrain")
        for kind in self.kinds:
            if kind not in TERRAINS:
                raise HaclError(f"unknown terrain '{kind}' (known: {', '.join(TERRAINS)})")
        if self.size <= 0 or self.resolution <= 0 or self.resolution > self.size:
            raise HaclError("terrain.size and terrain.resolution must be positive, resolution < size")


def _periodic_noise(n: int, rng: np.random.Generator, smooth_cells: float) -> np.ndarray:
    """Smooth periodic noise in [0, 1] on an n x n grid (low-pass filtered in Fourier space)."""
    freq = np.fft.fftfreq(n)
    kx, ky = np.meshgrid(freq, freq, indexing="ij")
    spectrum = np.fft.fft2(rng.standard_normal((n, n))) * np.exp(-((kx**2 + ky**2) * (smooth_cells**2) * 20.0))
    field = np.real(np.fft.ifft2(spectrum))
    return (field - field.min()) / max(np.ptp(field), 1e-9)


def heightfield(kind: str, config: TerrainConfig) -> np.ndarray:
    """The (n, n) heights in metres of a heightfield terrain; periodic by construction."""
    n = round(2 * config.size / config.resolution)
    rng = np.random.default_rng(config.seed + TERRAINS.index(kind))
    if kind == "rough":
        return config.rough_amplitude * _periodic_noise(n, rng, smooth_cells=3.0)
    cells = max(1, round(config.stone_size / config.resolution))
    blocks = -(-n // cells)
    stones = rng.random((blocks, blocks)) < config.stone_density
    heights = np.where(stones, rng.uniform(0.3, 1.0, (blocks, blocks)) * config.stone_height, 0.0)
    return np.kron(heights, np.ones((cells, cells)))[:n, :n]


def add_terrains(model_spec: mujoco.MjSpec, config: TerrainConfig) -> dict[str, str]:
    """Add one geom per terrain kind used; returns kind -> geom name."""
    names = {}
    texture = model_spec.add_texture(name="checker", type=mujoco.mjtTexture.mjTEXTURE_2D, width=256, height=256)
    texture.builtin = mujoco.mjtBuiltin.mjBUILTIN_CHECKER
    texture.rgb1, texture.rgb2 = (0.62, 0.62, 0.66), (0.42, 0.42, 0.46)
    material = model_spec.add_material(name="checker", texrepeat=(1.0, 1.0), texuniform=True)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "checker"  # 1 m squares: speed is visible in videos
    model_spec.worldbody.add_light(
        name="sun", pos=(0.0, 0.0, 10.0), dir=(0.3, 0.3, -1.0), type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    for kind in dict.fromkeys(config.kinds):
        name = f"terrain_{kind}"
        if kind in HEIGHTFIELDS:
            heights = np.pad(heightfield(kind, config), ((0, 1), (0, 1)), mode="wrap")  # last row = first
            top = max(float(heights.max()), 1e-3)
            hfield = model_spec.add_hfield(name=name, size=(config.size, config.size, top, 0.1))
            hfield.nrow, hfield.ncol = heights.shape
            hfield.userdata = (heights / top).astype(np.float32).reshape(-1).tolist()
            geom = model_spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=name)
        else:
            geom = model_spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=(0, 0, 0.05))
            if kind.startswith("slope"):
                angle = np.radians(float(kind.removeprefix("slope")))
                geom.quat = (np.cos(-angle / 2), 0.0, np.sin(-angle / 2), 0.0)  # uphill along +x
        geom.contype, geom.conaffinity = WORLD_CONTYPE, 0
        geom.friction = (0.01, 0.005, 0.0001)  # the feet carry the friction (see module doc)
        if kind in HEIGHTFIELDS:
            geom.rgba = (0.45, 0.5, 0.45, 1)
        else:
            geom.material = "checker"
        names[kind] = name
    return names


def terrain_height(kind: str, xy: np.ndarray, config: TerrainConfig) -> np.ndarray:
    """Ground height under each (x, y) for a terrain kind (heightfields by nearest cell)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if kind in HEIGHTFIELDS:
        heights = heightfield(kind, config)
        n = heights.shape[0]  # one period; MuJoCo rows run along y, columns along x, from -size to +size
        index = np.round((xy + config.size) / (2 * config.size) * n).astype(int) % n
        return heights[index[:, 1], index[:, 0]]
    if kind.startswith("slope"):
        return np.tan(np.radians(float(kind.removeprefix("slope")))) * xy[:, 0]
    return np.zeros(len(xy))
