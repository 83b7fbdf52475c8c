"""An experiment's table.md: a row per curriculum (predictor, bin count, robot) with every seed's numbers as
mean ± 95 % CI and n, the paper's figures beside them, the tracking at every command, and for Tables II and III
each row against the default HACL (:mod:`hacl.experiments.comparisons`)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from hacl.evaluation import effort
from hacl.evaluation.statistics import NON_NEGATIVE, SEEDS_FOR_AN_INTERVAL, Bounds, finite_mean, over_seeds
from hacl.experiments import definitions
from hacl.experiments.comparisons import comparison_markdown, switch_rule_markdown
from hacl.experiments.records import BOX_AT, RunRecord, grouped
from hacl.training.config import TrainConfig


def _paper(value: Any, digits: int = 2) -> str:
    return "–" if value is None else f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def table_markdown(
    name: str,
    scale: str,
    example: TrainConfig,
    rows: list[RunRecord],
    failed: list[Any],
    trained: int,
    wall: float,
    commits: list[str] = (),
) -> str:
    """``example``: one trial's config (the sizes every run shares); ``commits``: what the runs trained at;
    ``failed``: the sweep's failed outcomes (name and error)."""
    info = definitions.SCALES[scale]
    experiment = definitions.experiment(name)
    seeds = sorted({*info.seeds, *info.extra_seeds})
    trained_at_line = f"Runs trained at commit(s) {', '.join(commits)}. " if commits else ""
    if info.planned_at:
        trained_at_line += f"Rows and seeds fixed before the runs at commit {info.planned_at}. "
    lines = [
        f"# {experiment.title}",
        "",
        f"Scale `{scale}`: {info.description} (preset `{info.preset}`: {example.env.num_envs} envs, "
        f"{'-'.join(map(str, example.policy.hidden_dims))} MLPs, {info.iterations} iterations, seeds {seeds}). "
        f"{trained_at_line}{trained} run(s) trained or finished by this "
        f"call in {wall / 60:.1f} min; the others were reused. {CELLS_NOTE} "
        "Evaluation: the student policy, deterministic, at fixed commands (`hacl eval`), 8 episodes each. Our S "
        "lies in [0, 1], higher is better, a fall scoring 0 for the rest of the episode (docs/evaluation.md); the "
        "paper's S is another scale (~1000s), so only the ordering compares.",
        "",
        "Columns: achieved vx and the share of episodes still up at the end (success) at 7 and 6 m/s; top speed "
        "(the fastest command with success >= 0.5); lateral drift over an episode at 4 m/s; S and CoT at 7 m/s; "
        f"the command box's vx_max at iterations {' / '.join(map(str, BOX_AT))}; the iteration of the 1 m/s bar "
        "(episode-mean r_lin >= 0.8 on forward ~1 m/s commands, 5-iteration mean; – if never); training wall "
        "time summed over resumes (it depends on what else ran on the machine; evaluation not included).",
        "",
    ]
    if experiment.group_by is not None:
        lines += _main_table(experiment, rows) + tracking_markdown(rows, experiment.group_by)
    if experiment.reference is not None:
        lines += comparison_markdown(rows, experiment.group_by, experiment.reference)
    if experiment.challenger is not None:
        lines += switch_rule_markdown(rows, experiment)
    if experiment.per_terrain:
        lines += _terrain_table(rows)
    if experiment.per_joint:
        lines += joints_markdown(rows, experiment.group_by)
    lines += commits_markdown(rows, experiment.group_by)
    if failed:
        lines += ["", "## Failed runs (after one retry)", ""] + [f"- `{o.name}`: {o.error}" for o in failed]
    lines += ["", "Per-run numbers: `results.csv`; commit and config of every run: `runs.json`.", ""]
    return "\n".join(lines)


def commits_markdown(rows: list[RunRecord], group_by: str | None) -> list[str]:
    """The rows whose runs trained at more than one commit, each commit with its seeds: a row never mixes
    training versions without saying so."""
    commits: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.trained_at:
            commits[str(getattr(r, group_by or "curriculum"))][r.trained_at].append(r.seed)
    mixed = {row: at for row, at in commits.items() if len(at) > 1}
    if not mixed:
        return []
    lines = [
        "",
        "## Rows trained at more than one commit",
        "",
        "Their seeds pool into one row only where those commits train the same numbers: the fixed-seed reference "
        "runs (`tests/training/test_reference_runs.py`) hold every commit that does not change what is trained to "
        "the same checkpoints.",
        "",
    ]
    for row, at in sorted(mixed.items()):
        parts = [
            f"seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, sorted(seeds)))} at {_short(shas)}"
            for shas, seeds in sorted(at.items())
        ]
        lines.append(f"- `{row}`: " + "; ".join(parts))
    return lines


def _short(commits: str) -> str:
    """``a, b`` of full commit hashes as their 7-character short forms."""
    return ", ".join(sha.strip()[:7] for sha in commits.split(","))


SHARE: Bounds = (0.0, 1.0)
PERCENT: Bounds = (0.0, 100.0)

CELLS_NOTE = (
    f"Cells: below {SEEDS_FOR_AN_INTERVAL} seeds each seed's value (seed 0 / seed 1 / ...; – where a seed has none, "
    f"e.g. every episode fell); from {SEEDS_FOR_AN_INTERVAL} the mean [95 % interval], Student's t over seeds "
    "clipped to the measure's range (a share to [0, 1], a speed, drift or iteration to >= 0). Achieved vx is each "
    "episode's mean over its steady part while the robot is up (an episode that fell counts until its fall), "
    "averaged over the episodes; success is the share of episodes still up at the end."
)
"""How every table of seeds reads, said under it."""


def headline_markdown(name: str, rows: list[RunRecord], total: int) -> str:
    """The README's results table, so that the README quotes the table's own numbers: per row its seeds, vx
    and success at 6 and 7 m/s, the paper's vx at 7, the drift at 4 m/s and the 1 m/s bar (mean ± 95 % CI
    over seeds, as :func:`over_seeds` writes them), and how many of the ``total`` runs are in it."""
    experiment = definitions.experiment(name)
    key, paper = experiment.group_by, experiment.paper
    lines = [
        f"| {key} | seeds | vx at 6 m/s (while up) | success at 6 (%) | vx at 7 m/s (while up) | success at 7 (%) "
        "| paper: vx at 7 "
        "| drift at 4 m/s (m) | 1 m/s bar (iteration) |",
        "|" + " --- |" * 9,
    ]
    groups = grouped(rows, key)
    for group, members in groups.items():
        at6, at7 = [r.tracking_at(6.0) for r in members], [r.tracking_at(7.0) for r in members]
        lines.append(
            f"| {group} | {len(members)} | {over_seeds([t.vx_achieved for t in at6])} "
            f"| {over_seeds([100 * t.success for t in at6], 0, PERCENT)} "
            f"| {over_seeds([t.vx_achieved for t in at7])} "
            f"| {over_seeds([100 * t.success for t in at7], 0, PERCENT)} "
            f"| {_paper(paper.get(group, {}).get('vx_at_7'))} "
            f"| {over_seeds([r.drift_at_4 for r in members], 2, NON_NEGATIVE)} "
            f"| {over_seeds([r.bar_iteration for r in members], 0, NON_NEGATIVE)} |"
        )
    lines += ["", f"{len(rows)} of the table's {total} runs finished. {CELLS_NOTE}"]
    return "\n".join(lines) + "\n"


def _main_table(experiment: definitions.Experiment, rows: list[RunRecord]) -> list[str]:
    key, paper = experiment.group_by, experiment.paper
    lines = [
        f"| {key} | vx at 7 (paper) | vx at 7 (while up) | success at 7 | vx at 6 (while up) | success at 6 "
        "| top speed | drift at 4 (m) | S (paper) | S | CoT | "
        + " | ".join(f"box vx_max at {it}" for it in BOX_AT)
        + " | 1 m/s bar (iteration) | training (min) |",
        "|" + " --- |" * (13 + len(BOX_AT)),
    ]
    for group, members in grouped(rows, key).items():
        ref = paper.get(group, {})
        at6, at7 = [r.tracking_at(6.0) for r in members], [r.tracking_at(7.0) for r in members]
        box = " | ".join(over_seeds([r.box_at(it) for r in members], 1, NON_NEGATIVE) for it in BOX_AT)
        lines.append(
            f"| {ref.get('label', group)} | {_paper(ref.get('vx_at_7'))} "
            f"| {over_seeds([t.vx_achieved for t in at7])} | {over_seeds([t.success for t in at7], 2, SHARE)} "
            f"| {over_seeds([t.vx_achieved for t in at6])} | {over_seeds([t.success for t in at6], 2, SHARE)} "
            f"| {over_seeds([r.top_speed for r in members], 2, NON_NEGATIVE)} "
            f"| {over_seeds([r.drift_at_4 for r in members], 2, NON_NEGATIVE)} "
            f"| {_paper(ref.get('S'))} | {over_seeds([r.S_at_top for r in members], 3, SHARE)} "
            f"| {over_seeds([r.CoT_at_top for r in members], 2, NON_NEGATIVE)} | {box} "
            f"| {over_seeds([r.bar_iteration for r in members], 0, NON_NEGATIVE)} "
            f"| {over_seeds([r.train_minutes for r in members], 1, NON_NEGATIVE)} |"
        )
    return lines


def tracking_markdown(rows: list[RunRecord], key: str) -> list[str]:
    """Achieved vx and success at every forward command, per group: the whole sweep, not only its top."""
    commands = sorted({t.vx_command for r in rows for t in r.tracking})
    lines = [
        "",
        "## Tracking at each forward command (wz = 0)",
        "",
        "Cells: achieved vx (m/s) while up, per seed below "
        f"{SEEDS_FOR_AN_INTERVAL} seeds, else the mean [95 % interval]; then success (still up at the end), mean "
        "over all seeds.",
        "",
        f"| {key} | " + " | ".join(f"{c:g} m/s" for c in commands) + " |",
        "|" + " --- |" * (len(commands) + 1),
    ]
    return lines + _command_rows(rows, key, commands, _tracking_cell)


def _command_rows(
    rows: list[RunRecord],
    key: str,
    commands: list[float],
    cell: Callable[[list[RunRecord], float], str],
    first: Callable[[list[RunRecord]], str] | None = None,
) -> list[str]:
    """A markdown row per group: its name, ``first``'s cell if given, then ``cell``'s at each command."""
    lines = []
    for group, members in grouped(rows, key).items():
        lead = [first(members)] if first else []
        lines.append("| " + " | ".join([str(group), *lead, *(cell(members, c) for c in commands)]) + " |")
    return lines


def _tracking_cell(members: list[RunRecord], vx: float) -> str:
    """Achieved vx over the seeds, then the mean success."""
    at = [r.tracking_at(vx) for r in members]
    return f"{over_seeds([t.vx_achieved for t in at])}, {100 * finite_mean([t.success for t in at]):.0f} %"


ENVELOPE_FROM = 4.0
"""The forward commands from which the joints' table reads each run (where the measured students begin to leave
the envelope: docs/environment.md)."""


def joints_markdown(rows: list[RunRecord], key: str) -> list[str]:
    """Per group, the top speed within the motors' published envelope, and at each fast forward command the
    shares of steady steps past the torque-speed line and past the velocity limit (where speed is lost to the
    motors)."""
    commands = sorted({j.vx_command for r in rows for j in r.joints if j.vx_command >= ENVELOPE_FROM})
    lines = [
        "",
        "## The joints against their motors' published envelope",
        "",
        "Top speed within the envelope: the fastest forward command with success >= 0.5 at which no joint kind "
        f"(hip, thigh, calf) passes its motors' torque-speed line or velocity limit in more than {effort.WITHIN:.0%} "
        "of steady steps (per seed below "
        f"{SEEDS_FOR_AN_INTERVAL} seeds, else the mean [95 % interval]; – where the run's evaluation did not "
        "measure the envelope). At each command: the share of steady steps past the torque-speed line / past the "
        "velocity limit, the largest over the joint kinds, mean over the seeds that measured it.",
        "",
        f"| {key} | top speed within the envelope | " + " | ".join(f"{c:g} m/s" for c in commands) + " |",
        "|" + " --- |" * (len(commands) + 2),
    ]
    return lines + _command_rows(rows, key, commands, _joints_cell, first=_top_speed_within)


def _top_speed_within(members: list[RunRecord]) -> str:
    return over_seeds([r.top_speed_within_motors for r in members], 2, NON_NEGATIVE)


def _joints_cell(members: list[RunRecord], vx: float) -> str:
    """The shares past the torque-speed line / past the velocity limit, mean over the seeds that measured them."""
    at = [r.joints_at(vx) for r in members]
    shares = (finite_mean([j.past_torque_line for j in at]), finite_mean([j.over_speed_limit for j in at]))
    return " / ".join("–" if not math.isfinite(v) else f"{100 * v:.0f} %" for v in shares)


def _terrain_table(rows: list[RunRecord]) -> list[str]:
    terrains = [t.terrain for t in rows[0].terrains] if rows else []
    flat = [r.terrain("flat").top_speed for r in rows]
    lines = [
        "| terrain | top speed (m/s) | vs flat | success at top speed | lateral drift (m) |",
        "|" + " --- |" * 5,
    ]
    for terrain in terrains:
        tops = [r.terrain(terrain) for r in rows]
        speeds = [t.top_speed for t in tops]
        ratio = [s / f if f else math.nan for s, f in zip(speeds, flat, strict=True)]
        lines.append(
            f"| {terrain} | {over_seeds(speeds, 2, NON_NEGATIVE)} "
            f"| {over_seeds([100 * x for x in ratio], 0, NON_NEGATIVE)} % "
            f"| {over_seeds([t.success for t in tops], 2, SHARE)} "
            f"| {over_seeds([t.lateral_drift_m for t in tops], 2, NON_NEGATIVE)} |"
        )
    return lines
