"""The command grid: the box of velocity commands cut into cells, and uniform sampling inside them.

The box ``[-Vx, Vx] x [-Vy, Vy] x [-Wz, Wz]`` is normalised to ``[-1, 1]^3`` and cut into
``nx x ny x nz`` cells (paper eq. 2, section IV "Discretization": 20 x 10 x 20 = 4000 bins). A bin id
is the C-order flat index of the cell, ``ix * ny * nz + iy * nz + iz``. The *active box* is a
symmetric box ``[-a, a]`` inside the limits; only cells that intersect it may be drawn, and a command is
drawn uniformly in ``cell ∩ active box`` (eq. 9). ``reverse_vx_limit`` optionally floors the box's backward
side (the box becomes ``[max(-a, -R), a]`` in vx, the cells keep their geometry): what a run that is judged on
forward speed should not spend its samples on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.errors import HaclError

AXES = ("vx", "vy", "wz")
EDGE_TOLERANCE = 1e-9
"""How close (in command units) a cell edge must be to the box's edge to count as on it: 1.0 + 0.5 * 5 and
-7 + 15 * 0.7 are both 3.5 only up to rounding, and an exact test once lost the vx frontier at 3.5 m/s."""


@dataclass(frozen=True)
class GridConfig:
    """Command box, cells and active range. Units: m/s for vx and vy, rad/s for wz."""

    limits: tuple[float, float, float] = (7.0, 1.0, 4.0)
    """Half-widths (Vx, Vy, Wz) of the full box: the paper commands 7 m/s; its Go1 turned at 3.7 rad/s."""
    bins: tuple[int, int, int] = (20, 10, 20)
    """Cells per axis (paper: 20 x 10 x 20 = 4000)."""
    initial: tuple[float, float, float] = (1.0, 0.5, 1.0)
    """Half-widths of the initial active box (paper: [-1, 1] for vx and wz; vy is not given, 0.5 chosen)."""
    step: tuple[float, float, float] = (0.5, 0.5, 0.5)
    """Growth (dv, dv, dw) of the active box on a success (paper eq. 10: 0.5)."""
    reverse_vx_limit: float | None = None
    """Largest backward speed ever commanded (m/s); None: the paper's symmetric box. Cells wholly behind it
    are never drawn, and the box's backward side stops growing there."""

    def __post_init__(self) -> None:
        for field in ("limits", "bins", "initial", "step"):
            if len(getattr(self, field)) != 3:
                raise HaclError(f"grid.{field} needs 3 values (vx, vy, wz), got {getattr(self, field)!r}")
        for axis, n, v, a, s in zip(AXES, self.bins, self.limits, self.initial, self.step, strict=True):
            if int(n) != n or n < 1:
                raise HaclError(f"grid.bins: {axis} needs at least 1 cell, got {n}")
            if not v > 0:
                raise HaclError(f"grid.limits: {axis} limit must be positive, got {v}")
            if not 0 < a <= v:
                raise HaclError(f"grid: initial {axis} half-width {a} must lie in (0, limit {v}]")
            if s < 0:
                raise HaclError(f"grid.step: {axis} step must be >= 0, got {s}")
        if self.reverse_vx_limit is not None and not 0 < self.reverse_vx_limit <= self.limits[0]:
            raise HaclError(
                f"grid.reverse_vx_limit must lie in (0, vx limit {self.limits[0]}], got {self.reverse_vx_limit}"
            )


class CommandGrid:
    """Cell geometry of a :class:`GridConfig`, precomputed once for vectorised lookups."""

    def __init__(self, config: GridConfig | None = None) -> None:
        self.config = config or GridConfig()
        self.shape = tuple(int(n) for n in self.config.bins)
        self.num_bins = int(np.prod(self.shape))
        self.limits = np.asarray(self.config.limits, dtype=np.float64)
        self.initial = np.asarray(self.config.initial, dtype=np.float64)
        self.step = np.asarray(self.config.step, dtype=np.float64)
        self.cell_width = 2.0 * self.limits / np.asarray(self.shape)
        index = np.indices(self.shape).reshape(3, -1).T  # (N, 3), C order
        self.cell_index = index
        self.cell_low = -self.limits + index * self.cell_width
        self.cell_high = -self.limits + (index + 1) * self.cell_width  # a cell's high edge is its neighbour's low
        self.centers = 0.5 * (self.cell_low + self.cell_high)
        self.floor = -self.limits.copy()
        """The lowest command of each axis: ``-limits``, or ``-reverse_vx_limit`` in vx."""
        if self.config.reverse_vx_limit is not None:
            self.floor[0] = -self.config.reverse_vx_limit
        self.reachable = self.active_mask(self.limits)
        """Cells the full box meets: every cell, unless ``reverse_vx_limit`` floors the box."""

    def box_low(self, half_width: np.ndarray) -> np.ndarray:
        """The active box's lower corner: ``-a``, floored at :attr:`floor`."""
        return np.maximum(-np.asarray(half_width), self.floor)

    def clip(self, commands: np.ndarray) -> np.ndarray:
        """Commands clipped into the full box ``[floor, limits]`` (for samplers that draw off the grid)."""
        return np.clip(commands, self.floor, self.limits)

    def active_mask(self, half_width: np.ndarray) -> np.ndarray:
        """Cells that intersect the open active box ``(low, a)``: the only ones that may be drawn."""
        a = np.asarray(half_width)
        tol = EDGE_TOLERANCE
        return np.all((self.cell_low < a - tol) & (self.cell_high > self.box_low(a) + tol), axis=1)

    def overlap_volume(self, half_width: np.ndarray) -> np.ndarray:
        """Volume of ``cell ∩ active box`` per cell: the weights that make two-stage sampling uniform."""
        a = np.asarray(half_width)
        extent = np.minimum(self.cell_high, a) - np.maximum(self.cell_low, self.box_low(a))
        return np.prod(np.clip(extent, 0.0, None), axis=1)

    def frontier_masks(self, half_width: np.ndarray, core: np.ndarray | None = None) -> np.ndarray:
        """(3, N): for each axis, the active cells that hold the active box's edge on that axis; with ``core``
        (half-widths), only those that also meet ``(-core, core)`` on the two other axes."""
        a = np.asarray(half_width)
        active = self.active_mask(a)
        tol = EDGE_TOLERANCE
        # a floored side is no frontier once the box reaches its floor: it cannot grow further, so a success there
        # (a Go1 walks backward long before forward) must not grow the axis
        low_side_grows = -a > self.floor + tol
        on_edge = (self.cell_high >= a - tol) | ((self.cell_low <= -a + tol) & low_side_grows)  # (N, 3)
        masks = on_edge & active[:, None]
        if core is not None:
            c = np.asarray(core)
            in_core = (self.cell_low < c - tol) & (self.cell_high > -c + tol)  # (N, 3)
            for axis in range(3):
                others = [b for b in range(3) if b != axis]
                masks[:, axis] &= in_core[:, others].all(axis=1)
        return masks.T

    def open_frontier(self, half_width: np.ndarray, core: np.ndarray | None = None) -> np.ndarray:
        """The frontier cells (:meth:`frontier_masks`) of the axes that can still grow (below their limit): where
        eq. 10 judges the next expansion, and what every sampler's frontier diagnostics count."""
        a = np.asarray(half_width)
        open_axes = a < self.limits
        if not open_axes.any():
            return np.zeros(self.num_bins, bool)
        return self.frontier_masks(a, core)[open_axes].any(axis=0)

    def sample_in_cells(self, bin_ids: np.ndarray, half_width: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A command per bin, uniform in ``cell ∩ active box`` (eq. 9). Shape (n, 3), float32."""
        a = np.asarray(half_width)
        low = np.maximum(self.cell_low[bin_ids], self.box_low(a))
        high = np.minimum(self.cell_high[bin_ids], a)
        return (low + rng.random(low.shape) * (high - low)).astype(np.float32)

    def bin_of(self, commands: np.ndarray) -> np.ndarray:
        """The bin holding each command (commands outside the box go to the nearest edge cell)."""
        c = np.asarray(commands, dtype=np.float64).reshape(-1, 3)
        index = np.floor((c + self.limits) / self.cell_width).astype(np.int64)
        index = np.clip(index, 0, np.asarray(self.shape) - 1)
        return np.ravel_multi_index(index.T, self.shape)

    def as_volume(self, values: np.ndarray) -> np.ndarray:
        """Per-bin values reshaped to the (nx, ny, nz) grid."""
        return np.asarray(values).reshape(self.shape)
