"""The env's per-env state, declared once: allocation, episode resets and checkpoints follow the declaration.

As mjlab's managers own and reset their buffers, each :class:`Buffer` says its name, per-env shape, dtype and
the value an env's episode reset gives it (None where the env's reset sets it itself: a draw, a pose, a
heading); :func:`allocate` makes the arrays, :func:`reset_episodes` resets them and the env's checkpoint saves
every declared buffer by name.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Buffer:
    """One per-env array of the env."""

    name: str
    shape: tuple[int, ...] = ()
    """Shape of one env's part (the env axis is inserted at ``env_axis``)."""
    dtype: type = np.float64
    reset: float | None = 0.0
    """Value at an env's episode reset; None: the env's reset sets it (drawn, posed or observed)."""
    env_axis: int = 0
    """Where the env axis sits (1 for a history kept newest-first over the envs)."""
    doc: str = ""


def allocate(owner: object, buffers: Iterable[Buffer], num_envs: int) -> None:
    """Set every buffer on ``owner`` as a zero array with the env axis in its place."""
    for b in buffers:
        shape = (*b.shape[: b.env_axis], num_envs, *b.shape[b.env_axis :])
        setattr(owner, b.name, np.zeros(shape, dtype=b.dtype))


def reset_episodes(owner: object, buffers: Iterable[Buffer], ids: np.ndarray) -> None:
    """Give the envs ``ids`` each buffer's reset value (buffers without one are left to the env)."""
    for b in buffers:
        if b.reset is not None:
            getattr(owner, b.name)[(slice(None),) * b.env_axis + (ids,)] = b.reset
