"""``hacl experiment NAME --scale S``: run an experiment's trials (reusing finished ones), then its table and plots.

Writes ``<out>/<experiment>/<scale>/``: ``results.csv`` (one row per run), ``table.md`` (the paper's
layout, mean ± 95 % CI over seeds with n, the paper's figure beside ours), plots, and ``runs.json``
(commit, config and outcome of every run). Failed runs are listed in the table and make the command
exit non-zero after everything else is written.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import tyro

from hacl.envs.config import Backend
from hacl.errors import HaclError
from hacl.evaluation.statistics import finite_mean
from hacl.experiments import definitions
from hacl.experiments.records import RunRecord, grouped, run_record
from hacl.experiments.sweep import (
    HISTORY_CSV,
    LocalEngine,
    Outcome,
    RayEngine,
    Trial,
    archive_run,
    evaluation_of,
    history_of,
    is_archived,
    is_done,
    needs_archiving,
    pool_lock,
    record_dir,
    say,
    trained_at,
)
from hacl.experiments.tables import headline_markdown, table_markdown
from hacl.plotting import series, write_csv
from hacl.provenance import commit, distinct_commits
from hacl.serialization import portable
from hacl.training.run_folder import checkpoint_iteration, iteration_checkpoints


@dataclass(frozen=True)
class ExperimentConfig:
    """``hacl experiment``: which experiment, how big, where, and on what."""

    scale: definitions.ScaleName = "smoke"
    """smoke (seconds a run, tests), hour (900 iterations of the cpu preset: about an hour a run on 2 cores),
    paper (the paper's setup at its size: a GPU box or a cluster), gpu (the fast recipe at the paper's size)."""
    out: Path = Path("results")
    runs: Path | None = None
    """Where the run folders (checkpoints) go, one pool per scale (``<runs>/<scale>/<name>``); None: ``<out>/runs``.
    Given, each finished run's small outputs are archived under ``<out>/runs/<scale>/<name>/`` (to commit), and an
    archived run is never trained again."""
    engine: Literal["local", "ray"] = "local"
    """local (this machine) or ray (Ray Tune: a local Ray, or a cluster with --ray-address)."""
    workers: int = 1
    """local: trials at once (each in its own process)."""
    max_runs: int | None = None
    """Train at most this many of the pending runs in this call (in order), then write the table from what is done;
    0 writes the table alone. None: every pending run."""
    dry_run: bool = False
    """List every run with its state (committed result, finished run folder, partial, to train), where it would
    train and the machine-hours left; train nothing, write nothing."""
    only: tuple[str, ...] = ()
    """Train only these runs (by name, e.g. go1_hacl-gru_seed2, in this order) if pending: to bring a row's seed
    forward or share a table's runs between machines. The table is still written from every run done."""
    ray_address: str | None = None
    """ray: address of an existing cluster (e.g. ray://head:10001); None starts a local Ray."""
    ray_num_cpus: int | None = None
    cpus_per_trial: int = 1
    device: str = "cpu"
    """Where each run's PPO update and student train (e.g. cuda)."""
    backend: Annotated[Backend, tyro.conf.arg(name="env.backend")] = "cpu"
    """Each run's physics (``--env.backend``, as hacl train names it): cpu (mujoco.batch) or warp (MuJoCo Warp;
    on a GPU if there is one)."""

    def __post_init__(self) -> None:
        if self.workers < 1 or self.cpus_per_trial < 1:
            raise HaclError("workers and cpus_per_trial must be >= 1")
        if self.max_runs is not None and self.max_runs < 0:
            raise HaclError(f"max_runs must be >= 0, got {self.max_runs}")

    @property
    def threads_per_trial(self) -> int:
        """Each trial's share of the cores: ray's cpus_per_trial, or this machine's cores over local workers."""
        if self.engine == "ray":
            return self.cpus_per_trial
        return max(1, (os.cpu_count() or 1) // self.workers)

    def make_engine(self):
        if self.engine == "ray":
            return RayEngine(self.ray_address, self.ray_num_cpus, self.cpus_per_trial, self.out / "ray")
        return LocalEngine(self.workers)


def run_experiment(name: str, config: ExperimentConfig) -> Path | None:
    """Run (or finish) experiment ``name`` and write its results folder; returns that folder (None for a dry
    run, which only lists the runs)."""
    experiment = definitions.experiment(name)
    trials = definitions.trials(
        name, config.scale, config.out, config.threads_per_trial, config.device, config.backend, config.runs
    )
    waiting = [t for t in trials if not is_done(t)]
    done_before = len(trials) - len(waiting)
    if config.only:
        waiting = _named(trials, waiting, config.only, name, config.scale)
    pending = waiting[: config.max_runs]
    pool = trials[0].run_dir.parent
    say(
        f"{name} ({config.scale}): {len(trials)} runs, {done_before} done; "
        f"{'would run' if config.dry_run else 'this call runs'} {len(pending)}, training in {pool}"
    )
    if config.scale == "smoke":
        say("scale smoke: seconds a run on shrunk sizes, to check the pipeline; it measures nothing (--scale hour)")
    if config.dry_run:
        for line in dry_run_lines(name, config.scale, trials, set(t.name for t in pending)):
            say(line)
        return None
    unarchived = [t for t in trials if needs_archiving(t)]
    for trial in unarchived:  # finished, but a sweep was killed while archiving it
        say(f"{trial.name}: archives its finished run")
        archive_run(trial)
    start = time.perf_counter()
    with pool_lock(pool) if pending else contextlib.nullcontext():
        outcomes = {o.name: o for o in config.make_engine().run(pending)} if pending else {}
    wall = time.perf_counter() - start
    out = Path(config.out) / name / config.scale
    out.mkdir(parents=True, exist_ok=True)
    histories = {t.name: history_of(t) for t in trials if is_done(t)}
    rows = [trial_record(name, config.scale, t, histories[t.name]) for t in trials if t.name in histories]
    failed = [o for o in outcomes.values() if not o.ok]
    write_csv(out / "results.csv", [r.csv_row() for r in rows])
    done = [t for t in trials if is_done(t)]
    commits = distinct_commits(record_dir(t) for t in done)
    table = table_markdown(name, config.scale, trials[0].train, rows, failed, len(pending), wall, commits)
    if len(done) < len(trials):
        table += pending_markdown(name, config.scale, [t for t in trials if not is_done(t)], len(trials))
    (out / "table.md").write_text(table)
    if experiment.reference is not None:
        (out / "headline.md").write_text(headline_markdown(name, rows, len(trials)))
    plot_experiment(name, histories, rows, out)
    runs = {
        t.name: {
            "run_dir": t.name,  # under the scale's pool: no path of the machine it ran on
            "trained_at_commit": trained_at(t),
            "config": _portable_trial(t.to_plain()),
            "outcome": _outcome(t, outcomes),
        }
        for t in trials
    }
    (out / "runs.json").write_text(json.dumps({"commit": commit(), "scale": config.scale, "runs": runs}, indent=2))
    if failed:
        raise HaclError(
            f"{len(failed)} run(s) failed after a retry ({', '.join(o.name for o in failed)}); see {out}/table.md"
        )
    return out


def trial_state(trial: Trial) -> str:
    """Where a trial stands: a committed result, a finished run folder, partial (and where it resumes) or to train."""
    if is_archived(trial):
        return f"committed result ({trial.archive})"
    if (trial.run_dir / "eval" / "eval.json").exists():
        if (trial.run_dir / HISTORY_CSV).exists() and not iteration_checkpoints(trial.run_dir):
            return f"committed result ({trial.run_dir})"  # an archive read in place (the default --runs)
        return "finished run folder"
    saved = iteration_checkpoints(trial.run_dir)
    if saved:
        return f"partial: resumes from iteration {checkpoint_iteration(saved[-1])}"
    return "to train"


def dry_run_lines(name: str, scale: str, trials: list[Trial], pending: set[str]) -> list[str]:
    """One line per trial (its state, and where it would train if this call would train it), then the
    machine-hours the pending trials need at the pace of this scale's finished runs."""
    lines = [
        f"  {t.name}: {trial_state(t)}" + (f" -> trains in {t.run_dir}" if t.name in pending else "") for t in trials
    ]
    minutes = [
        trial_record(name, scale, t, history_of(t)).train_minutes for t in trials if is_done(t)
    ]  # training time of the finished runs, summed over their resumes
    minutes = [m for m in minutes if np.isfinite(m)]
    if not pending:
        lines.append("Nothing to train.")
    elif minutes:
        pace = float(np.median(minutes))
        lines.append(
            f"{len(pending)} run(s) to train: about {len(pending) * pace / 60:.1f} machine-hours at the median "
            f"{pace:.0f} min a run of the {len(minutes)} finished (a busier or slower machine takes longer)."
        )
    else:
        lines.append(f"{len(pending)} run(s) to train; no finished run of this scale gives a pace yet.")
    return lines


def _named(trials: list[Trial], waiting: list[Trial], names: tuple[str, ...], name: str, scale: str) -> list[Trial]:
    """The ``waiting`` trials among ``names``, in the order given; a name no trial has is an error."""
    known = [t.name for t in trials]
    unknown = [n for n in names if n not in known]
    if unknown:
        raise HaclError(f"{name} ({scale}) has no run {', '.join(unknown)} (its runs: {', '.join(known)})")
    by_name = {t.name: t for t in waiting}
    return [by_name[n] for n in dict.fromkeys(names) if n in by_name]


def pending_markdown(name: str, scale: str, pending: list[Trial], total: int) -> str:
    """How many runs each row still waits for (rows with none done are absent from the table above)."""
    experiment = definitions.experiment(name)
    key = experiment.group_by
    counts: dict[str, int] = defaultdict(int)
    for trial in pending:
        if key == "curriculum":
            group = trial.spec.row
        elif key == "predictor":
            group = trial.spec.predictor
        else:
            group = trial.name.rsplit("_seed", 1)[0]
        counts[group] += 1
    rows = ", ".join(f"{group} {n}" for group, n in counts.items())
    partial = "cells with fewer seeds than the scale's are partial"
    return f"\n**Pending**: {len(pending)} of {total} runs ({rows}); {partial}.\n"


def _portable_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """A trial's plain config without the machine's paths (its pool and archive folders)."""
    return trial | {"train": portable(trial["train"]), "archive": None if trial["archive"] is None else "."}


def _outcome(trial: Trial, outcomes: dict[str, Outcome]) -> dict[str, Any]:
    if trial.name in outcomes:
        o = outcomes[trial.name]
        return {"ok": o.ok, "attempts": o.attempts, "error": o.error}
    return {"ok": True, "reused": True}


def trial_record(name: str, scale: str, trial: Trial, history: list[dict[str, float]]) -> RunRecord:
    """One run's record, from its spec and ``eval.json``."""
    bins = int(np.prod(trial.train.grid.bins))
    return run_record(trial.name, trial.spec, evaluation_of(trial), history, bins, trial.spec.row, trained_at(trial))


BOX_AXES = (("vx_max", "m/s"), ("vy_max", "m/s"), ("wz_max", "rad/s"))
"""The command box's reach per axis, as Fig. 3 plots it."""


def plot_experiment(name: str, histories: dict[str, list[dict[str, float]]], rows: list[RunRecord], out: Path) -> None:
    """The experiment's figure: the command box's reach on each axis over iterations (Fig. 3's panels), mean over
    seeds with the min-max band, per group; then the achieved speed per group."""
    if not rows:
        return
    fig, axes = plt.subplots(1, len(BOX_AXES) + 1, figsize=(18, 4))
    key = definitions.experiment(name).group_by or "curriculum"
    for panel, (axis, unit) in zip(axes[: len(BOX_AXES)], BOX_AXES, strict=True):
        curves: dict[Any, list[np.ndarray]] = defaultdict(list)
        for row in rows:
            curves[getattr(row, key)].append(series(histories[row.run], f"curriculum/{axis}"))
        for group, members in curves.items():
            length = min(len(m) for m in members)
            stacked = np.stack([m[:length] for m in members])
            steps = np.arange(1, length + 1)
            line = panel.plot(steps, stacked.mean(axis=0), label=str(group))[0]
            if len(members) > 1:
                panel.fill_between(steps, stacked.min(0), stacked.max(0), color=line.get_color(), alpha=0.2)
        panel.set_xlabel("iteration")
        panel.set_ylabel(f"active box {axis} ({unit})")
        panel.grid(alpha=0.3)
    axes[0].set_title("range expansion: mean over seeds, band min-max", fontsize=9)
    axes[0].legend(fontsize=7)
    right = axes[-1]
    groups = grouped(rows, key)
    labels = [str(g) for g in groups]
    for offset, (metric, label) in enumerate((("vx_at_top", "vx at top command"), ("top_speed", "top speed"))):
        x = np.arange(len(labels)) + 0.4 * offset
        seeds = [np.array([getattr(m, metric) for m in members], dtype=np.float64) for members in groups.values()]
        means = [finite_mean(v) for v in seeds]
        bars = right.bar(x, means, 0.4, label=label, alpha=0.7)
        for xi, values in zip(x, seeds, strict=True):
            right.plot(np.full(len(values), xi), values, "o", color=bars.patches[0].get_facecolor(), mec="k", ms=4)
    right.set_xticks(np.arange(len(labels)) + 0.2, labels, rotation=30, fontsize=8)
    right.set_ylabel("achieved vx (m/s)")
    right.set_title("bars: mean over seeds, dots: each seed (95 % CIs: table.md)", fontsize=9)
    right.grid(alpha=0.3, axis="y")
    right.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
