"""Figures and their data: every PNG hacl writes gets a CSV of exactly the numbers it draws beside it."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def series(history: list[dict[str, float]], key: str) -> np.ndarray:
    """One logged scalar over iterations (NaN where an iteration did not log it)."""
    return np.array([h.get(key, np.nan) for h in history], dtype=np.float64)


def write_csv(path: Path, columns: dict[str, Sequence[float]]) -> None:
    """Columns of equal length as a CSV (the data of a plot)."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(zip(*columns.values(), strict=True))


def save_figure(fig, path: Path, data: dict[str, Sequence[float]]) -> None:
    """The figure as PNG at ``path`` and ``data`` as the CSV of the same name."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    write_csv(path.with_suffix(".csv"), data)
