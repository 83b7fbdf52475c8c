"""Plots from logged or recorded data; each PNG gets a CSV of exactly the numbers it draws beside it.

Training: learning curves and the curriculum's range expansion (the paper's Fig. 3), sampling
probability over the command grid at a few checkpoints. Evaluation: commanded vs achieved velocity,
velocity tracking traces, joint positions over time at the highest command (Fig. 5, bottom).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hacl.curricula.base import curriculum_label

LEARNING_KEYS = ("episode/r_lin", "episode/r_ang")
EXPANSION_KEYS = ("curriculum/vx_max", "curriculum/vy_max", "curriculum/wz_max")


def series(history: list[dict[str, float]], key: str) -> np.ndarray:
    """One logged scalar over iterations (NaN where an iteration did not log it)."""
    return np.array([h.get(key, np.nan) for h in history], dtype=np.float64)


def write_csv(path: Path, columns: dict[str, Sequence[float]]) -> None:
    """Columns of equal length as a CSV (the data of a plot)."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(zip(*columns.values(), strict=True))


def _draw_history(ax, history: list[dict[str, float]], keys: tuple[str, ...], ylabel: str) -> dict[str, np.ndarray]:
    data = {"iteration": series(history, "iteration")} | {key: series(history, key) for key in keys}
    for key in keys:
        ax.plot(data["iteration"], data[key], label=key.split("/")[-1])
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    return data


def _save(fig, path: Path, data: dict[str, Sequence[float]]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    write_csv(path.with_suffix(".csv"), data)


def plot_learning_curves(history: list[dict[str, float]], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    _save(fig, path, _draw_history(ax, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)"))


def plot_range_expansion(history: list[dict[str, float]], path: Path) -> None:
    """vx_max, vy_max, wz_max of the active command box over iterations (the paper's Fig. 3)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    _save(fig, path, _draw_history(ax, history, EXPANSION_KEYS, "active box half-width (m/s, rad/s)"))


def plot_training(history: list[dict[str, float]], path: Path) -> None:
    """Learning curve and range expansion side by side (a run's training.png)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4))
    data = _draw_history(left, history, LEARNING_KEYS, "episode-mean tracking reward (0..1)")
    data |= _draw_history(right, history, EXPANSION_KEYS, "active box half-width (m/s, rad/s)")
    _save(fig, path, data)


def plot_bin_heatmaps(curricula: list[tuple[int, Any]], path: Path) -> None:
    """Sampling probability over (vx, wz) cells (summed over vy) for (iteration, curriculum) pairs."""
    if not curricula:
        return
    fig, axes = plt.subplots(1, len(curricula), figsize=(3.2 * len(curricula), 3.2), squeeze=False)
    data: dict[str, list[float]] = {"iteration": [], "vx": [], "wz": [], "probability": []}
    for ax, (iteration, curriculum) in zip(axes[0], curricula, strict=True):
        grid = curriculum.grid
        volume = grid.as_volume(curriculum.probabilities()).sum(axis=1)  # (nx, nz)
        lim = np.asarray(grid.limits)
        image = ax.imshow(
            volume.T, origin="lower", extent=(-lim[0], lim[0], -lim[2], lim[2]), aspect="auto", cmap="viridis"
        )
        fig.colorbar(image, ax=ax, fraction=0.046, label="P(cell)")
        ax.set_title(f"iteration {iteration}")
        ax.set_xlabel("vx (m/s)")
        ax.set_ylabel("wz (rad/s)")
        vx = (np.arange(volume.shape[0]) + 0.5) * 2 * lim[0] / volume.shape[0] - lim[0]
        wz = (np.arange(volume.shape[1]) + 0.5) * 2 * lim[2] / volume.shape[1] - lim[2]
        for i, j in np.ndindex(volume.shape):
            data["iteration"].append(iteration)
            data["vx"].append(float(vx[i]))
            data["wz"].append(float(wz[j]))
            data["probability"].append(float(volume[i, j]))
    _save(fig, path, data)


def plot_commanded_vs_achieved(rows: list[dict[str, float]], path: Path) -> None:
    """Achieved vs commanded forward velocity and yaw rate, mean ± 95 % CI over episodes."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    data: dict[str, list[float]] = {"axis": [], "command": [], "achieved": [], "ci": [], "success": []}
    for ax, axis, key in ((left, "vx", "vx_achieved"), (right, "wz", "wz_achieved")):
        picked = [r for r in rows if (r["wz_command"] == 0) == (axis == "vx")]
        if not picked:
            ax.set_visible(False)
            continue
        command = np.array([r[f"{axis}_command"] for r in picked])
        achieved = np.array([r[key] for r in picked])
        ci = np.array([r[f"{key}_ci"] for r in picked])
        ax.errorbar(command, achieved, yerr=ci, marker="o", capsize=3, label="achieved")
        ax.plot(command, command, "k--", alpha=0.5, label="commanded")
        ax.set_xlabel(f"commanded {axis}")
        ax.set_ylabel(f"achieved {axis}")
        ax.grid(alpha=0.3)
        ax.legend()
        data["axis"] += [axis] * len(picked)
        data["command"] += command.tolist()
        data["achieved"] += achieved.tolist()
        data["ci"] += ci.tolist()
        data["success"] += [r["success"] for r in picked]
    _save(fig, path, data)


def plot_traces(trajectory, tracking_path: Path, joints_path: Path) -> None:
    """Body-frame vx over time for the first env of each forward command; 12 joint angles at the top command."""
    t = np.arange(trajectory.alive.shape[0]) * trajectory.dt
    commands = trajectory.commands
    sweep = np.flatnonzero((commands[:, 2] == 0) & (commands[:, 0] > 0))
    forward = [int(sweep[commands[sweep, 0] == vx][0]) for vx in np.unique(commands[sweep, 0])]
    fig, ax = plt.subplots(figsize=(7, 4))
    data: dict[str, Sequence[float]] = {"t": t}
    for i in forward:
        vx = np.where(trajectory.alive[:, i], trajectory.lin_vel[:, i, 0], np.nan)
        line = ax.plot(t, vx, label=f"command {commands[i, 0]:g} m/s")[0]
        ax.axhline(commands[i, 0], color=line.get_color(), ls="--", alpha=0.4)
        data[f"vx_env{i}_command{commands[i, 0]:g}"] = vx
    ax.set_xlabel("time (s)")
    ax.set_ylabel("body-frame vx (m/s); dashed: command")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, tracking_path, data)
    if not forward:
        return
    top = max(forward, key=lambda i: commands[i, 0])
    fig, ax = plt.subplots(figsize=(7, 4))
    joints: dict[str, Sequence[float]] = {"t": t}
    for j in range(trajectory.joint_pos.shape[2]):
        q = np.where(trajectory.alive[:, top], trajectory.joint_pos[:, top, j], np.nan)
        ax.plot(t, q, lw=0.8, label=f"joint {j}")
        joints[f"q{j}"] = q
    ax.set_title(f"joint positions at command vx {commands[top, 0]:g} m/s (env {top})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rad")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=4)
    _save(fig, joints_path, joints)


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
    last = history[-1]
    lines = [
        f"# Training run `{run_dir.name}`",
        "",
        f"{config.env.robot}, curriculum `{curriculum_label(config.curriculum)}`"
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
        "curriculum/vy_max",
        "curriculum/wz_max",
        "student/latent_mse",
        "student/action_mse",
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
