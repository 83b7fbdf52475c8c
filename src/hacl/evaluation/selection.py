"""``hacl select RUN``: a run's saved checkpoints scored on one fixed sweep, to choose the one to deploy.

A student's speed near the edge of its command box moves by ~0.5 m/s from one checkpoint to the next
(docs/log.md), so the last checkpoint is not always the best one. Every scored checkpoint runs the same
commands on the same episodes; selection has its own evaluation seeds (1 by default, where ``hacl eval``'s
default is 0) so that the episodes that pick a checkpoint are not the ones that then report it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import matplotlib.pyplot as plt
import numpy as np

from hacl.errors import HaclError
from hacl.evaluation.evaluate import (
    EvalConfig,
    command_axis,
    command_episodes,
    command_label,
    evaluate_policy,
    summarize,
    write_json,
)
from hacl.plotting import save_figure
from hacl.serialization import check_output_folder, make_output_folder, plain
from hacl.training.policies import load_policies
from hacl.training.run_folder import checkpoint_iteration, iteration_checkpoints, run_checkpoint

SCORE_NOTE = (
    "Score: the mean over the sweep's commands of the mean over their episodes of "
    "success x max(0, 1 - |achieved - commanded| / |commanded|), achieved vx for a forward command and wz for a "
    "turn over the steady part; a failed episode scores 0, and over- and undershoot cost alike."
)


@dataclass(frozen=True)
class SelectConfig:
    """What ``hacl select`` scores: the sweep (fast forward commands and turns in place) and which checkpoints."""

    vx: tuple[float, ...] = (4.0, 5.0, 6.0, 7.0)
    """Commanded forward velocities (m/s), vy = wz = 0."""
    wz: tuple[float, ...] = (1.0, 2.0)
    """Commanded yaw rates (rad/s), vx = vy = 0."""
    episodes: int = 8
    """Episodes per command and seed."""
    seeds: tuple[int, ...] = (1,)
    """Evaluation seeds of the selection (hacl eval's default is 0: other episodes report the chosen one)."""
    duration_s: float = EvalConfig.duration_s
    steady_from_s: float = EvalConfig.steady_from_s
    every: int = 100
    """Score the checkpoints at multiples of this many iterations, and the last saved one."""
    policy: Literal["student", "teacher"] = "student"

    def __post_init__(self) -> None:
        if self.every < 1:
            raise HaclError(f"every must be >= 1 iteration, got {self.every}")
        if any(c == 0 for c in (*self.vx, *self.wz)):
            raise HaclError("select scores tracking relative to the command: a command of 0 has no scale")
        self.sweep()  # its own checks: commands, episodes, seeds

    def sweep(self) -> EvalConfig:
        return EvalConfig(
            vx=self.vx,
            wz=self.wz,
            episodes=self.episodes,
            seeds=self.seeds,
            duration_s=self.duration_s,
            steady_from_s=self.steady_from_s,
            policy=self.policy,
        )


def tracking_scores(per_episode: dict[str, np.ndarray], commands: np.ndarray) -> list[float]:
    """Per command (rows of ``commands``): the mean over its episodes of success x relative tracking (SCORE_NOTE)."""
    scores = []
    for vx, _, wz in commands:
        pick = command_episodes(per_episode, vx, wz)
        commanded, achieved = (vx, per_episode["vx_achieved"]) if wz == 0 else (wz, per_episode["wz_achieved"])
        accuracy = np.clip(1.0 - np.abs(achieved[pick] - commanded) / abs(commanded), 0.0, 1.0)
        scores.append(float(np.mean(per_episode["success"][pick] * np.nan_to_num(accuracy, nan=0.0))))
    return scores


def scored_checkpoints(run_dir: Path, every: int) -> list[Path]:
    """The run's ``iter_*.pt`` at multiples of ``every`` iterations and its last one (``last.pt`` if it has none)."""
    paths = iteration_checkpoints(run_dir)
    if not paths:  # a run shorter than its save interval, or no run: the run folder's own one-line errors
        return [run_checkpoint(run_dir)]
    return [p for p in paths if checkpoint_iteration(p) % every == 0 or p == paths[-1]]


def select_checkpoint(run_dir: Path, config: SelectConfig, out: Path | None = None) -> dict[str, Any]:
    """Score ``run_dir``'s checkpoints (``scored_checkpoints``); write selection.json, .md and .png into ``out``.

    One checkpoint is held at a time (a long run's logged histories would not fit together), and nothing is
    written before all are scored, so a foreign or damaged checkpoint among them leaves no output behind.
    """
    run_dir = Path(run_dir)
    paths = scored_checkpoints(run_dir, config.every)
    out = check_output_folder(Path(out) if out is not None else run_dir / "selection")
    sweep = config.sweep()
    rows = []
    for path in paths:
        policies = load_policies(path)

        def act(observations: dict[str, np.ndarray], policies=policies) -> np.ndarray:
            return policies.act(observations, config.policy)

        per_episode, _ = evaluate_policy(act, policies.config.env, sweep)
        scores = tracking_scores(per_episode, sweep.commands)
        rows.append(
            {
                "checkpoint": path.name,
                "iteration": policies.iteration,
                "score": float(np.mean(scores)),
                "command_scores": scores,
                "commands": summarize(per_episode, sweep.commands),
            }
        )
    best = max(rows, key=lambda r: (r["score"], r["iteration"]))
    result = {"run": str(run_dir), "select_config": plain(config), "best": best["checkpoint"], "rows": rows}
    make_output_folder(out)
    write_json(out / "selection.json", result)
    plot_selection(rows, out / "selection.png")
    (out / "selection.md").write_text(markdown(result, config))
    return result


def _achieved(row: dict[str, float]) -> str:
    value = row[f"{command_axis(row)}_achieved"]
    shown = "–" if not math.isfinite(value) else f"{value:.2f}"
    return f"{shown} ({round(row['success'] * row['episodes'])}/{row['episodes']})"


def markdown(result: dict[str, Any], config: SelectConfig) -> str:
    rows = result["rows"]
    names = [command_label(r) for r in rows[0]["commands"]]
    best = next(r for r in rows if r["checkpoint"] == result["best"])
    run = result["run"]
    lines = [
        f"# Checkpoint selection of `{run}`",
        "",
        f"{config.policy} policy, deterministic, {config.episodes} episodes per command and seed, seeds "
        f"{list(config.seeds)}; each cell: achieved vx (m/s) or wz (rad/s) over the steady part, and the episodes "
        "that succeeded. " + SCORE_NOTE,
        "",
        "| iteration | score | " + " | ".join(names) + " |",
        "| --- | --- |" + " --- |" * len(names),
    ]
    for r in rows:
        mark = "**" if r is best else ""
        cells = " | ".join(_achieved(c) for c in r["commands"])
        lines.append(f"| {mark}{r['iteration']}{mark} | {mark}{r['score']:.3f}{mark} | {cells} |")
    lines += [
        "",
        f"Best: iteration {best['iteration']} (`{best['checkpoint']}`), score {best['score']:.3f} (the later one "
        "on a tie). Report it on other episodes and export it:",
        "",
        "```bash",
        f"hacl eval {run} --checkpoint {best['checkpoint']}",
        f"hacl export {run} --checkpoint {best['checkpoint']}",
        "```",
        "",
        "![score and achieved speed by checkpoint](selection.png)",
        "",
    ]
    return "\n".join(lines)


def plot_selection(rows: list[dict[str, Any]], path: Path) -> None:
    """The score and each command's achieved speed against the checkpoint's iteration."""
    iterations = [r["iteration"] for r in rows]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6))
    data: dict[str, list[float]] = {"iteration": iterations, "score": [r["score"] for r in rows]}
    left.plot(iterations, data["score"], marker="o")
    left.set_xlabel("iteration")
    left.set_ylabel("score")
    left.set_ylim(0, 1)
    for i, command in enumerate(rows[0]["commands"]):
        name = command_label(command)
        data[name] = [r["commands"][i][f"{command_axis(command)}_achieved"] for r in rows]
        right.plot(iterations, data[name], marker=".", label=name)
    right.set_xlabel("iteration")
    right.set_ylabel("achieved (m/s, rad/s)")
    right.legend(fontsize=7)
    save_figure(fig, path, data)
