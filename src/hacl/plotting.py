"""Figures and their data: every PNG hacl writes gets a CSV of exactly the numbers it draws beside it."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def series(history: list[dict[str, float]], key: str) -> np.ndarray:
    """One logged scalar over iterations (NaN where an iteration did not log it)."""
    return np.array([h.get(key, np.nan) for h in history], dtype=np.float64)


def latest(history: list[dict[str, float]]) -> dict[str, float]:
    """Each logged scalar's value at the last iteration that logged it (iterations log different sets: PPO's
    losses and the teacher's episodes are absent from student-driven ones)."""
    return {key: value for row in history for key, value in row.items()}


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows as a CSV whose header is every key in order of first appearance (a missing value is empty)."""
    keys = list(dict.fromkeys(k for row in rows for k in row))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, keys)
        writer.writeheader()
        writer.writerows(rows)


def save_figure(fig, path: Path, data: dict[str, Sequence[float]]) -> None:
    """The figure as PNG at ``path`` and ``data`` as the CSV of the same name."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    names = list(data)
    rows = [dict(zip(names, values, strict=True)) for values in zip(*data.values(), strict=True)]
    write_csv(path.with_suffix(".csv"), rows)
