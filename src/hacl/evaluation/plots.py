"""Plots of a training run from its logged metrics: learning curves and the curriculum's range expansion."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def _series(history: list[dict[str, float]], key: str) -> np.ndarray:
    return np.array([h.get(key, np.nan) for h in history])


def plot_training(history: list[dict[str, float]], path: Path) -> None:
    """Learning curve (episode r_lin, r_ang, return) and range expansion (vx_max, vy_max, wz_max; Fig. 3)."""
    it = _series(history, "iteration")
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4))
    for key, label in (("episode/r_lin", "episode-mean r_lin"), ("episode/r_ang", "episode-mean r_ang")):
        left.plot(it, _series(history, key), label=label)
    left.set_xlabel("iteration")
    left.set_ylabel("tracking reward (0..1)")
    left.grid(alpha=0.3)
    left.legend()
    for key in ("vx_max", "vy_max", "wz_max"):
        right.plot(it, _series(history, f"curriculum/{key}"), label=key)
    right.set_xlabel("iteration")
    right.set_ylabel("active command box half-width (m/s, rad/s)")
    right.grid(alpha=0.3)
    right.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(run_dir: Path, config: Any, history: list[dict[str, float]]) -> None:
    """report.md and training.png in the run folder, from the run's own logged metrics."""
    plot_training(history, run_dir / "training.png")
    last = history[-1]
    lines = [
        f"# Training run `{run_dir.name}`",
        "",
        f"{config.env.robot}, curriculum `{config.curriculum}`"
        + (f" ({config.predictor})" if config.curriculum == "hacl" else "")
        + f", {config.env.num_envs} envs, seed {config.seed}, {int(last['iteration'])} iterations.",
        "",
        "| metric | last iteration |",
        "| --- | --- |",
    ]
    for key in (
        "episode/r_lin",
        "episode/r_ang",
        "episode/length_s",
        "curriculum/vx_max",
        "curriculum/wz_max",
        "perf/env_steps_per_s",
    ):
        if key in last:
            lines.append(f"| {key} | {last[key]:.3f} |")
    lines += [
        "",
        "![learning curve and range expansion](training.png)",
        "",
        "Files: `config.yaml`, TensorBoard events (`tensorboard --logdir .`), `checkpoints/` (`last.pt` resumes).",
        "",
    ]
    (run_dir / "report.md").write_text("\n".join(lines))
