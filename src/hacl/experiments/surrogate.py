"""Every curriculum on the SURROGATE test bed: a table and a plot in seconds, not locomotion results.

Each sampler runs against :class:`hacl.curricula.testbed.SurrogateLearner` for several seeds: every
iteration it draws a command bin for each env, the surrogate runs one episode per env and learns, and
the sampler is updated with the episodes' tracking rewards. The table reports, as mean ± 95 % CI over
seeds, how much of the full command box the surrogate mastered and how far the active box grew.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import matplotlib
import numpy as np
import torch
import tyro
import yaml

from hacl.curricula import CommandGrid, GridConfig
from hacl.curricula.base import curriculum_config, curriculum_from_config, parse_sampler
from hacl.curricula.testbed import SurrogateConfig, SurrogateLearner
from hacl.errors import HaclError
from hacl.evaluation.statistics import format_ci, mean_ci
from hacl.plotting import write_csv
from hacl.serialization import plain

matplotlib.use("Agg")
import matplotlib.pyplot as plt

DEFAULT_SAMPLERS = (
    "uniform",
    "fixed_schedule",
    "grid_adaptive",
    "ucb",
    "thompson",
    "alp_gmm",
    "self_paced",
    "hacl",
    "hacl:weight_rule=centered",
    "hacl:predictor=mlp",
)
SERIES = ("mastered", "vx_max", "mastered_vx", "r_lin", "entropy_normalised")


@dataclass(frozen=True)
class SurrogateComparisonConfig:
    """What the surrogate comparison runs and where it writes."""

    out: Path = Path("runs/testbed")
    """Folder for results.csv, table.md, comparison.png, report.md, config.yaml and curriculum states."""
    samplers: tuple[str, ...] = DEFAULT_SAMPLERS
    """Samplers as NAME or NAME:option=value,option=value (e.g. hacl:predictor=lstm)."""
    num_seeds: int = 3
    """Seeds per sampler (0 .. num_seeds - 1)."""
    num_envs: Annotated[int, tyro.conf.arg(name="env.num_envs")] = 1024
    """Episodes per iteration (one per env)."""
    iterations: int = 150
    """Iterations per run."""
    grid: GridConfig = field(default_factory=GridConfig)
    learner: SurrogateConfig = field(default_factory=SurrogateConfig)

    variants: dict[str, Any] = field(init=False)
    """Each of ``samplers`` resolved once into its sampler's typed config, by the name it was written as."""

    def __post_init__(self) -> None:
        if self.num_seeds < 1 or self.num_envs < 1 or self.iterations < 1:
            raise HaclError("testbed: --num-seeds, --env.num-envs and --iterations must be >= 1")
        variants = {}
        for written in self.samplers:
            name, options = parse_sampler(written)
            variants[written] = curriculum_config(name, **options)
        object.__setattr__(self, "variants", variants)


def run_one(sampler: Any, seed: int, config: SurrogateComparisonConfig) -> tuple[dict[str, np.ndarray], float, Any]:
    """One sampler (its typed config), one seed: per-iteration series, seconds per sample+update, and the final
    curriculum."""
    grid = CommandGrid(config.grid)
    curriculum = curriculum_from_config(sampler, grid=grid, seed=seed)
    learner = SurrogateLearner(grid, config.learner, seed=seed + 10_000)
    env_ids = np.arange(config.num_envs)
    series = {key: np.zeros(config.iterations) for key in SERIES}
    curriculum_seconds = 0.0
    for it in range(config.iterations):
        start = time.perf_counter()
        bins, commands = curriculum.sample(env_ids)
        curriculum_seconds += time.perf_counter() - start
        r_lin, r_ang = learner.run_episodes(bins)
        start = time.perf_counter()
        curriculum.update(bins, r_lin, r_ang, commands=commands)
        curriculum_seconds += time.perf_counter() - start
        stats = curriculum.stats()
        series["mastered"][it] = learner.mastered_fraction()
        series["vx_max"][it] = stats["vx_max"]
        series["mastered_vx"][it] = learner.mastered_vx()
        series["r_lin"][it] = float(r_lin.mean())
        series["entropy_normalised"][it] = stats["entropy_normalised"]
    return series, curriculum_seconds / config.iterations, curriculum


def run_comparison(
    config: SurrogateComparisonConfig, progress_fn: Callable[[str, int, float], None] | None = None
) -> dict[str, Any]:
    """Run every sampler for every seed and write the table, plot and report into ``config.out``."""
    out = Path(config.out)
    try:
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise HaclError(f"cannot write to {out}: {err.strerror}") from None
    runs: dict[str, list[dict[str, np.ndarray]]] = {}
    seconds: dict[str, list[float]] = {}
    for written, sampler in config.variants.items():
        runs[written], seconds[written] = [], []
        for seed in range(config.num_seeds):
            series, per_iteration, curriculum = run_one(sampler, seed, config)
            runs[written].append(series)
            seconds[written].append(per_iteration)
            if seed == 0:
                torch.save(curriculum.state_dict(), out / "checkpoints" / f"{_slug(written)}.pt")
            if progress_fn is not None:
                progress_fn(written, seed, per_iteration)
    rows = _table_rows(runs, seconds)
    _write_outputs(out, config, runs, rows)
    return {"rows": rows, "runs": runs}


def _slug(written: str) -> str:
    return written.replace(":", "-").replace("=", "_").replace(",", "-")


def _table_rows(runs: dict[str, list[dict]], seconds: dict[str, list[float]]) -> list[dict[str, Any]]:
    rows = []
    for written, seed_runs in runs.items():
        row: dict[str, Any] = {"sampler": written, "n": len(seed_runs)}
        for key in ("mastered", "mastered_vx", "vx_max", "r_lin"):
            row[key], row[f"{key}_ci"] = mean_ci(np.array([s[key][-1] for s in seed_runs]))
        row["ms_per_iteration"] = 1000 * float(np.mean(seconds[written]))
        rows.append(row)
    return rows


def _markdown_table(rows: list[dict[str, Any]], config: SurrogateComparisonConfig) -> str:
    lines = [
        f"SURROGATE test bed, not locomotion: {config.num_envs} episodes x {config.iterations} iterations, "
        f"grid {'x'.join(map(str, config.grid.bins))}, mean ± 95 % CI over n seeds.",
        "",
        "| sampler | n | mastered share of box | mastered vx (m/s) | active vx_max (m/s) | "
        "episode r_lin (last) | curriculum ms / iteration |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| `{r['sampler']}` | {r['n']} | {format_ci(r['mastered'], r['mastered_ci'], 3)} | "
            f"{format_ci(r['mastered_vx'], r['mastered_vx_ci'])} | {format_ci(r['vx_max'], r['vx_max_ci'])} | "
            f"{format_ci(r['r_lin'], r['r_lin_ci'], 3)} | {r['ms_per_iteration']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def _plot(path: Path, runs: dict[str, list[dict[str, np.ndarray]]]) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    panels = (
        ("mastered", "share of the full box mastered (c > 0.8)"),
        ("vx_max", "active box vx_max (m/s)"),
        ("entropy_normalised", "normalised entropy of the sampling distribution"),
    )
    for ax, (key, label) in zip(axes, panels, strict=True):
        for written, seed_runs in runs.items():
            data = np.stack([s[key] for s in seed_runs])
            mean = data.mean(axis=0)
            half = np.array([mean_ci(data[:, i])[1] for i in range(data.shape[1])])
            x = np.arange(1, len(mean) + 1)
            ax.plot(x, mean, label=written)
            ax.fill_between(x, mean - half, mean + half, alpha=0.15)
        ax.set_xlabel("iteration")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Curricula on the SURROGATE test bed (a toy learner, not locomotion); bands: 95 % CI over seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _write_outputs(
    out: Path, config: SurrogateComparisonConfig, runs: dict[str, list[dict]], rows: list[dict[str, Any]]
) -> None:
    (out / "config.yaml").write_text(yaml.safe_dump(plain(config), sort_keys=False))
    write_csv(out / "results.csv", rows)
    series = {
        written: [{k: v.tolist() for k, v in s.items()} for s in seed_runs] for written, seed_runs in runs.items()
    }
    (out / "series.json").write_text(json.dumps(series))
    table = _markdown_table(rows, config)
    (out / "table.md").write_text(table)
    _plot(out / "comparison.png", runs)
    (out / "report.md").write_text(
        "# Curricula on the surrogate test bed\n\n"
        "The learner is a toy (`hacl.curricula.testbed`): competence spreads from trained bins to their "
        "neighbours and training far beyond the frontier hurts. It shows how the samplers behave, not how "
        "a robot learns.\n\n" + table + "\n![comparison](comparison.png)\n\n"
        "Files: `results.csv` (this table), `series.json` (every per-iteration series), `config.yaml`, "
        "`checkpoints/` (the seed-0 curriculum states, `torch.load(..., weights_only=True)`).\n"
    )
