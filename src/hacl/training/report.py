"""A run's own report: report.md and training.png from its logged metrics (also redrawn by ``hacl eval``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from hacl.curricula.base import curriculum_label
from hacl.plotting import latest, save_figure, series
from hacl.provenance import trained_at

LEARNING_KEYS = ("episode/r_lin", "episode/r_ang")
EPISODE_KEYS = ("episode/return", "episode/length_s")
EXPANSION_KEYS = ("curriculum/vx_max", "curriculum/vy_max", "curriculum/wz_max")
LINE_STYLES = ("-", "--", ":")
"""One per curve of a panel, so that equal curves (vx_max and wz_max before the box grows) stay visible."""


def _draw_history(ax, history: list[dict[str, float]], keys: tuple[str, ...], ylabel: str) -> dict[str, np.ndarray]:
    data = {"iteration": series(history, "iteration")} | {key: series(history, key) for key in keys}
    for key, style in zip(keys, LINE_STYLES, strict=False):  # each through the iterations that logged it
        logged = np.isfinite(data[key])
        ax.plot(data["iteration"][logged], data[key][logged], style, label=key.split("/")[-1])
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    return data


def _draw_episodes(ax, history: list[dict[str, float]]) -> dict[str, np.ndarray]:
    """Return (left axis) and episode length (right axis): the early dive, when PPO first learns to end episodes."""
    data = _draw_history(ax, history, EPISODE_KEYS[:1], "episode return")
    twin = ax.twinx()
    length = series(history, EPISODE_KEYS[1])
    logged = np.isfinite(length)
    twin.plot(data["iteration"][logged], length[logged], "--", color="tab:orange", label="length_s")
    twin.set_ylabel("episode length (s)")
    twin.legend(loc="lower right")
    return data | {EPISODE_KEYS[1]: length}


def plot_learning_curves(history: list[dict[str, float]], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    save_figure(fig, path, _draw_history(ax, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)"))


def plot_range_expansion(history: list[dict[str, float]], path: Path) -> None:
    """vx_max, vy_max, wz_max of the active command box over iterations (the paper's Fig. 3)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    save_figure(fig, path, _draw_history(ax, history, EXPANSION_KEYS, "active box half-width (m/s, rad/s)"))


def plot_training(history: list[dict[str, float]], path: Path) -> None:
    """Tracking, return and episode length, and range expansion side by side (a run's training.png)."""
    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(17, 4))
    data = _draw_history(left, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)")
    data |= _draw_episodes(middle, history)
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
    ("entropy_normalised", "entropy (norm.)", "H(pi) / log(active cells): 1 is uniform over the cells"),
    ("density_ratio", "max/min density", "largest over smallest draw density pi / |cell in box|: 1 is uniform"),
    ("frontier_draw_share", "frontier draws", "share of draws on the box's growing edge, where eq. 10 judges"),
    ("frontier_volume_share", "frontier volume", "share of the box's volume those edge cells hold"),
    ("spearman_pi_utility", "Spearman(pi, u)", "HACL: rank correlation of draw density and predicted return"),
    ("kl_compare_predictor", "KL to twin predictor", "HACL: KL(pi || pi of the compare_predictor twin)"),
)
"""Whether the sampler is alive (Curriculum.stats): key, column label, what it says; shown at a few iterations."""


def sampler_diagnostics(history: list[dict[str, float]], rows: int = 8) -> list[str]:
    """A table of the sampler's diagnostics at ``rows`` evenly spaced iterations (and the last), each explained."""
    keys = [(k, label) for k, label, _ in DIAGNOSTICS if f"curriculum/{k}" in history[-1]]
    picks = sorted({round(i) for i in np.linspace(0, len(history) - 1, rows)})
    lines = ["", "Sampler diagnostics (`Curriculum.stats`, docs/curricula.md):", ""]
    lines += [f"- {label}: {meaning}" for k, label, meaning in DIAGNOSTICS if f"curriculum/{k}" in history[-1]]
    lines += [""]
    lines += ["| iteration | vx_max | " + " | ".join(label for _, label in keys) + " |"]
    lines += ["|" + " --- |" * (len(keys) + 2)]
    for i in picks:
        row = history[i]
        cells = " | ".join(f"{row.get(f'curriculum/{k}', float('nan')):.3f}" for k, _ in keys)
        lines.append(f"| {int(row['iteration'])} | {row['curriculum/vx_max']:.1f} | {cells} |")
    return lines


def summary(config: Any, history: list[dict[str, float]]) -> str:
    """One line: how long the run trained and what it reached (the 1 m/s bar, the box, the tracking)."""
    last = latest(history)
    iterations = int(last["iteration"])
    steps = iterations * config.env.num_envs * config.ppo.num_steps_per_env
    wall = last.get("perf/wall_s", float("nan")) / 60
    marks = {what: it for what, it, _ in milestones(history)}
    bar = next(
        (f"reached the 1 m/s bar at iteration {it}" for what, it in marks.items() if what.startswith("r_lin")), None
    )
    reached = bar or "has not reached the 1 m/s bar (r_lin >= 0.8 on forward ~1 m/s)"
    box = "/".join(f"{last.get(key, float('nan')):g}" for key in EXPANSION_KEYS)
    return (
        f"{iterations} iterations ({steps / 1e6:.1f} M env steps) in {wall:.1f} min of training; {reached}; "
        f"command box vx/vy/wz {box}; last r_lin {last.get('episode/r_lin', float('nan')):.2f}."
    )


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
        f"**{summary(config, history)}**",
        "",
        f"Trained at commit {trained_at(run_dir)} (`commits.txt`: each invocation, its library versions and machine).",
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
        "Files: `config.yaml`, `commits.txt`, TensorBoard events (`tensorboard --logdir .`), `checkpoints/`",
        "(`last.pt` resumes), `training.csv` (the plotted numbers). Next: `hacl eval`, `hacl play`, `hacl export`.",
        "",
    ]
    (run_dir / "report.md").write_text("\n".join(lines))
