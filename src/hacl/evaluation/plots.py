"""Evaluation plots; each PNG gets a CSV of exactly the numbers it draws beside it (hacl.plotting).

Sampling probability over the command grid at a few checkpoints, commanded vs achieved velocity,
velocity tracking traces, joint positions over time at the highest command (Fig. 5, bottom). The
learning curves and range expansion (the paper's Fig. 3) are the run's own, in training/report.py.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from hacl.evaluation.evaluate import command_axis
from hacl.plotting import save_figure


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
    save_figure(fig, path, data)


def plot_commanded_vs_achieved(rows: list[dict[str, float]], path: Path) -> None:
    """Achieved vs commanded forward velocity and yaw rate, mean ± 95 % CI over episodes."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    data: dict[str, list[float]] = {"axis": [], "command": [], "achieved": [], "ci": [], "success": []}
    for ax, axis, key in ((left, "vx", "vx_achieved"), (right, "wz", "wz_achieved")):
        picked = [r for r in rows if command_axis(r) == axis]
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
    save_figure(fig, path, data)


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
    save_figure(fig, tracking_path, data)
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
    save_figure(fig, joints_path, joints)
