"""A run's own report: report.md and training.png from its logged metrics (also redrawn by ``hacl eval``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from hacl.curricula.base import curriculum_label
from hacl.plotting import latest, save_figure, series

LEARNING_KEYS = ("episode/r_lin", "episode/r_ang")
EXPANSION_KEYS = ("curriculum/vx_max", "curriculum/vy_max", "curriculum/wz_max")


def _draw_history(ax, history: list[dict[str, float]], keys: tuple[str, ...], ylabel: str) -> dict[str, np.ndarray]:
    data = {"iteration": series(history, "iteration")} | {key: series(history, key) for key in keys}
    for key in keys:  # each through the iterations that logged it (student-driven ones log other keys)
        logged = np.isfinite(data[key])
        ax.plot(data["iteration"][logged], data[key][logged], label=key.split("/")[-1])
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    return data


def plot_learning_curves(history: list[dict[str, float]], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    save_figure(fig, path, _draw_history(ax, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)"))


def plot_range_expansion(history: list[dict[str, float]], path: Path) -> None:
    """vx_max, vy_max, wz_max of the active command box over iterations (the paper's Fig. 3)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    save_figure(fig, path, _draw_history(ax, history, EXPANSION_KEYS, "active box half-width (m/s, rad/s)"))


def plot_training(history: list[dict[str, float]], path: Path) -> None:
    """Learning curve and range expansion side by side (a run's training.png)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4))
    data = _draw_history(left, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)")
    data |= _draw_history(right, history, EXPANSION_KEYS, "active box half-width (m/s, rad/s)")
    save_figure(fig, path, data)


def milestones(history: list[dict[str, float]]) -> list[tuple[str, int, float]]:
    """(what, first iteration, training minutes by then): the learning bar and each 1 m/s of box growth.

    The learning bar is a 5-iteration mean of episode-mean r_lin >= 0.8 on forward commands of about 1 m/s.
    Minutes come from ``perf/wall_s`` (or the summed iteration times where a run predates it).
    """
    if "perf/wall_s" in history[-1]:
        minutes = series(history, "perf/wall_s") / 60
    else:
        minutes = np.cumsum(series(history, "perf/collect_s") + series(history, "perf/update_s")) / 60
    iteration = series(history, "iteration").astype(int)
    found = []
    forward = series(history, "episode/r_lin_forward_1ms")
    windows = [forward[max(0, i - 4) : i + 1] for i in range(len(forward))]
    smooth = np.array([w[np.isfinite(w)].mean() if np.isfinite(w).any() else np.nan for w in windows])
    hit = np.flatnonzero(smooth >= 0.8)
    if len(hit):
        found.append(("r_lin >= 0.8 on forward ~1 m/s (5-it mean)", int(iteration[hit[0]]), float(minutes[hit[0]])))
    vx_max = series(history, "curriculum/vx_max")
    for level in range(2, 8):
        hit = np.flatnonzero(vx_max >= level)
        if len(hit):
            found.append((f"active box vx_max >= {level} m/s", int(iteration[hit[0]]), float(minutes[hit[0]])))
    return found


DIAGNOSTICS = (
    ("entropy_normalised", "entropy (norm.)"),
    ("density_ratio", "max/min density"),
    ("frontier_draw_share", "frontier draws"),
    ("frontier_volume_share", "frontier volume"),
    ("spearman_pi_utility", "Spearman(pi, u)"),
    ("kl_compare_predictor", "KL to twin predictor"),
)
"""Whether the sampler is alive (Curriculum.stats): shown in the report at a few iterations."""


def sampler_diagnostics(history: list[dict[str, float]], rows: int = 8) -> list[str]:
    """A table of the sampler's diagnostics at ``rows`` evenly spaced iterations (and the last)."""
    keys = [(k, label) for k, label in DIAGNOSTICS if f"curriculum/{k}" in history[-1]]
    picks = sorted({round(i) for i in np.linspace(0, len(history) - 1, rows)})
    lines = ["", "Sampler diagnostics (`Curriculum.stats`, docs/curricula.md):", ""]
    lines += ["| iteration | vx_max | " + " | ".join(label for _, label in keys) + " |"]
    lines += ["|" + " --- |" * (len(keys) + 2)]
    for i in picks:
        row = history[i]
        cells = " | ".join(f"{row.get(f'curriculum/{k}', float('nan')):.3f}" for k, _ in keys)
        lines.append(f"| {int(row['iteration'])} | {row['curriculum/vx_max']:.1f} | {cells} |")
    return lines


def write_report(run_dir: Path, config: Any, history: list[dict[str, float]]) -> None:
    """report.md and training.png in the run folder, from the run's own logged metrics."""
    plot_training(history, run_dir / "training.png")
    last = latest(history)
    lines = [
        f"# Training run `{run_dir.name}`",
        "",
        f"{config.env.robot}, curriculum `{curriculum_label(config.curriculum)}`"
        + f", {config.env.num_envs} envs, seed {config.seed}, {int(last['iteration'])} iterations.",
        "",
        "| metric | last logged value |",
        "| --- | --- |",
    ]
    for key in (
        "episode/r_lin",
        "episode/r_ang",
        "episode/length_s",
        "curriculum/vx_max",
        "curriculum/vy_max",
        "curriculum/wz_max",
        "student/latent_mse",
        "student/action_mse",
        "dagger/episode/r_lin",
        "dagger/student/latent_mse",
        "perf/env_steps_per_s",
    ):
        if key in last:
            lines.append(f"| {key} | {last[key]:.3f} |")
    lines += sampler_diagnostics(history)
    marks = milestones(history)
    if marks:
        lines += ["", "| milestone | first iteration | training minutes |", "| --- | --- | --- |"]
        lines += [f"| {what} | {it} | {minutes:.1f} |" for what, it, minutes in marks]
    lines += [
        "",
        "![learning curve and range expansion](training.png)",
        "",
        "Files: `config.yaml`, TensorBoard events (`tensorboard --logdir .`), `checkpoints/` (`last.pt` resumes),",
        "`training.csv` (the plotted numbers). Next: `hacl eval`, `hacl play`, `hacl export` on this folder.",
        "",
    ]
    (run_dir / "report.md").write_text("\n".join(lines))
