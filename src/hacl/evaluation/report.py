"""``hacl eval RUN [RUN ...]``: evaluate runs, write eval.json + eval.md + plots, aggregate over runs (seeds)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from hacl.curricula.base import Curriculum, curriculum_label
from hacl.envs.motors import ENVELOPE_WORDS
from hacl.evaluation import effort, metrics, plots
from hacl.evaluation.evaluate import (
    METRICS,
    TRANSFER_CONDITIONS,
    EvalConfig,
    command_episodes,
    command_label,
    evaluate_policy,
    summarize,
    write_json,
)
from hacl.evaluation.statistics import finite_mean_ci, format_ci
from hacl.serialization import make_output_folder, plain
from hacl.training.config import TrainConfig
from hacl.training.policies import load_policies
from hacl.training.report import plot_learning_curves, plot_range_expansion
from hacl.training.run_folder import curriculum_for, iteration_checkpoints, load_checkpoint, run_checkpoint

COT_NOTE = (
    "CoT (eq. 16) uses the positive mechanical power sum_j max(tau_j qdot_j, 0) at the 50 Hz control rate, "
    "the robot's total mass including payload, and the trunk's horizontal path length (NaN under 0.1 m)."
)
S_NOTE = (
    "S (eq. 17) = (1/N) sum_i exp(-sum_k W_k p_k(i)) over every step from steady_from_s, 0 from a failure on: "
    "in [0, 1], higher is better (the paper's S is another scale); the W_k are listed."
)


def top_speed(rows: list[dict[str, float]], min_success: float = 0.5) -> dict[str, float]:
    """The forward-sweep row with the highest achieved vx among those with success >= min_success."""
    forward = [
        r for r in rows if r["wz_command"] == 0 and r["success"] >= min_success and math.isfinite(r["vx_achieved"])
    ]
    return max(forward, key=lambda r: r["vx_achieved"]) if forward else {}


def evaluate_run(run_dir: Path, config: EvalConfig, out: Path | None = None) -> dict[str, Any]:
    """Evaluate one run folder's checkpoint; write ``eval.json``, ``eval.md`` and plots into ``out`` (RUN/eval)."""
    run_dir = Path(run_dir)
    checkpoint = run_checkpoint(run_dir, config.checkpoint)
    policies = load_policies(checkpoint)  # a missing or foreign checkpoint fails here, before anything is written
    out = Path(out) if out is not None else run_dir / "eval"
    make_output_folder(out)

    def act(observations: dict[str, np.ndarray]) -> np.ndarray:
        return policies.act(observations, config.policy)

    env_config = dataclasses.replace(policies.config.env, motor=config.env_motor(policies.config.env))
    results: dict[str, dict[str, list[dict[str, float]]]] = {}
    traces = {}
    conditions = ["nominal", *(TRANSFER_CONDITIONS if config.transfer else ())]
    for terrain in config.terrain_list:
        results[terrain] = {}
        for condition in conditions if terrain == config.terrain_list[0] else ["nominal"]:
            per_episode, trace = evaluate_policy(act, env_config, config, terrain, condition)
            results[terrain][condition] = summarize(per_episode, config.commands)
            if condition == "nominal":
                traces[terrain] = trace
            if terrain == config.terrain_list[0] and condition == "nominal":
                picks = [command_episodes(per_episode, vx, wz) for vx, _, wz in config.commands]
                effort_rows = effort.effort_rows(per_episode, picks)
    result = {
        "run": str(run_dir),
        "checkpoint": str(checkpoint),
        "iteration": policies.iteration,
        "robot": env_config.robot,
        "curriculum": curriculum_label(policies.config.curriculum),
        "seed": policies.config.seed,
        "heading_gain": config.env_heading_gain(env_config),
        "motors": {"evaluated": env_config.motor.envelope, "trained": policies.config.env.motor.envelope},
        "eval_config": plain(config),
        "stability_weights": metrics.weights_table(),
        "notes": [COT_NOTE, S_NOTE],
        "results": results,
        "effort": effort_rows,
    }
    write_json(out / "eval.json", result)
    first = config.terrain_list[0]
    plots.plot_commanded_vs_achieved(results[first]["nominal"], out / "commanded_vs_achieved.png")
    plots.plot_traces(traces[first], out / "tracking_traces.png", out / "joints_high_speed.png")
    plot_range_expansion(policies.history, out / "range_expansion.png")
    plot_learning_curves(policies.history, out / "learning_curves.png")
    plots.plot_bin_heatmaps(checkpoint_curricula(run_dir, policies.config), out / "bin_probabilities.png")
    (out / "eval.md").write_text(markdown(result))
    return result


def checkpoint_curricula(run_dir: Path, config: TrainConfig, count: int = 4) -> list[tuple[int, Curriculum]]:
    """The curriculum as it was at up to ``count`` evenly spaced checkpoints of a run (the last included)."""
    paths = iteration_checkpoints(run_dir)
    picked = [paths[i] for i in sorted({round(x) for x in np.linspace(0, len(paths) - 1, min(count, len(paths)))})]
    curricula = []
    for path in picked:
        state = load_checkpoint(path)
        curriculum = curriculum_for(config)
        curriculum.load_state_dict(state["curriculum"])
        curricula.append((int(state["iteration"]), curriculum))
    return curricula


def _cell(row: dict[str, float], name: str, digits: int = 2) -> str:
    n = 1 if row.get(f"{name}_n") == 1 else None
    return format_ci(row.get(name, math.nan), row.get(f"{name}_ci", math.nan), digits, n)


def _success(row: dict[str, float]) -> str:
    return f"{100 * row['success']:.0f} % [{100 * row['success_ci_low']:.0f}, {100 * row['success_ci_high']:.0f}]"


def _failures(row: dict[str, float]) -> str:
    """What ended a command's failed episodes, e.g. "rear thigh 6, tipped 1" ("–" where none failed)."""
    counts = [(cause, int(row.get(f"failed/{cause}", 0))) for cause in metrics.FAILURE_CAUSES]
    return ", ".join(f"{cause} {count}" for cause, count in counts if count) or "–"


def command_table(rows: list[dict[str, float]], aggregated: bool = False) -> list[str]:
    """One row per command; over episodes (success with its Wilson interval, and what ended the failed ones) or,
    aggregated, over runs."""
    middle = "success" if aggregated else "episodes | success [95 % CI]"
    failed = "" if aggregated else " failed by |"
    lines = [
        f"| command | {middle} | achieved vx (m/s) | achieved wz (rad/s) | CoT | S | drift (m) |{failed}",
        "| --- |" + " --- |" * (6 if aggregated else 8),
    ]
    for r in rows:
        command = command_label(r)
        success = _cell(r, "success") if aggregated else f"{r['episodes']} | {_success(r)}"
        lines.append(
            f"| {command} | {success} | {_cell(r, 'vx_achieved')} | {_cell(r, 'wz_achieved')} "
            f"| {_cell(r, 'cost_of_transport')} | {_cell(r, 'stability', 3)} | {_cell(r, 'lateral_drift_m')} |"
            + ("" if aggregated else f" {_failures(r)} |")
        )
    return lines


def _motors(result: dict[str, Any]) -> str:
    """Which motor model the evaluation ran, and the one the run trained with where they differ."""
    motors = result.get("motors")
    if motors is None:  # an evaluation from before it was recorded: the run's own
        return ""
    text = f"; motors: {ENVELOPE_WORDS[motors['evaluated']].plain}"
    if motors["evaluated"] != motors["trained"]:
        text += f" (trained with {ENVELOPE_WORDS[motors['trained']].plain})"
    return text


def markdown(result: dict[str, Any]) -> str:
    config = result["eval_config"]
    results = result["results"]
    terrains = list(results)
    lines = [
        f"# Evaluation of `{result['run']}`",
        "",
        f"{result['robot']}, curriculum `{result['curriculum']}`, training seed {result['seed']}, checkpoint iteration "
        f"{result['iteration']}; {config['policy']} policy, deterministic; {config['episodes']} episodes per command "
        f"and seed, seeds {config['seeds']}, {config['duration_s']} s each, "
        f"steady part from {config['steady_from_s']} s; "
        f"the run's domain randomisation, no pushes, heading hold gain {result.get('heading_gain', 0.0):g} "
        f"(0: none){_motors(result)}. Mean ± 95 % CI over episodes.",
        "",
        f"## Command sweep ({terrains[0]})",
        "",
        *command_table(results[terrains[0]]["nominal"]),
        "",
        "![commanded vs achieved](commanded_vs_achieved.png)",
        "",
    ]
    if len(terrains) > 1:
        flat = top_speed(results["flat"]["nominal"]) if "flat" in results else {}
        lines += [
            "## Terrains",
            "",
            "Top speed: the highest mean achieved vx over the sweep among commands with success ≥ 50 %.",
            "",
            "| terrain | top speed (m/s) | at command | success [95 % CI] | vs flat | drift (m) | S |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for terrain in terrains:
            top = top_speed(results[terrain]["nominal"])
            if not top:
                lines.append(f"| {terrain} | – | – | no command with success ≥ 50 % | – | – | – |")
                continue
            relative = f"{100 * top['vx_achieved'] / flat['vx_achieved']:.0f} %" if flat else "–"
            lines.append(
                f"| {terrain} | {_cell(top, 'vx_achieved')} | {top['vx_command']:g} | {_success(top)} | {relative} "
                f"| {_cell(top, 'lateral_drift_m')} | {_cell(top, 'stability', 3)} |"
            )
        lines.append("")
    conditions = [c for c in results[terrains[0]] if c != "nominal"]
    if conditions:
        lines += [
            f"## Sim-to-sim transfer ({terrains[0]}; conditions outside the training ranges)",
            "",
            "| condition | top speed (m/s) | at command | success at that command | mean success over the sweep |",
            "| --- | --- | --- | --- | --- |",
        ]
        for condition in ["nominal", *conditions]:
            rows = results[terrains[0]][condition]
            top = top_speed(rows)
            sweep = np.mean([r["success"] for r in rows])
            if top:
                lines.append(
                    f"| {condition} | {_cell(top, 'vx_achieved')} | {top['vx_command']:g} | {_success(top)} "
                    f"| {100 * sweep:.0f} % |"
                )
            else:
                lines.append(f"| {condition} | – | – | – | {100 * sweep:.0f} % |")
        lines.append("")
    if result.get("effort"):
        labels = [command_label(r) for r in results[terrains[0]]["nominal"]]
        lines += [
            f"## Where the reward and the torque go ({terrains[0]})",
            "",
            "Per reward term the mean weighted reward per step (scale x value x dt, as TensorBoard's reward/<term>) "
            f"over the steady part; per joint kind (four legs) the share of steady steps with the torque at >= "
            f"{effort.SATURATED:.0%} of its limit, past the motor's published torque-speed line (from the peak torque "
            "at rest to 0 at the velocity limit) or with the speed past its limit; then the peak speed and torque. "
            "Penalties that cost as much as faster tracking would add, or a joint at its torque limit, are what hold "
            "a command back.",
            "",
            effort.envelope_line(labels, result["effort"]),
            "",
            *effort.effort_table(labels, result["effort"]),
            "",
        ]
    weights = ", ".join(f"{k} {v:g}" for k, v in result["stability_weights"].items())
    lines += [
        "## Plots",
        "",
        "![velocity tracking](tracking_traces.png) ![joints at high speed](joints_high_speed.png)",
        "![range expansion](range_expansion.png) ![bin probabilities](bin_probabilities.png)",
        "![learning curves](learning_curves.png)",
        "",
        "## Definitions",
        "",
        f"- {COT_NOTE}",
        f"- {S_NOTE} Weights W_k: {weights}.",
        "- Success: no fall, no tip-over (tilt > 1 rad), no trunk or thigh contact with the ground for the whole "
        "episode; 95 % Wilson interval. Drift: displacement perpendicular to the heading at the start of the steady "
        "part.",
        "",
    ]
    return "\n".join(lines)


def aggregate(results: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """Across runs (training seeds): per command, mean ± 95 % CI of the runs' means; eval.json + eval.md in out."""
    make_output_folder(out)
    first = results[0]
    terrain = next(iter(first["results"]))
    rows = []
    for i, row in enumerate(first["results"][terrain]["nominal"]):
        merged: dict[str, float] = {k: row[k] for k in ("vx_command", "wz_command")}
        merged["episodes"] = sum(r["results"][terrain]["nominal"][i]["episodes"] for r in results)
        for name in METRICS:
            values = np.array([r["results"][terrain]["nominal"][i][name] for r in results], dtype=np.float64)
            mean, half, n = finite_mean_ci(values)
            merged |= {name: mean, f"{name}_ci": half, f"{name}_n": n}
        rows.append(merged)
    summary = {"runs": [r["run"] for r in results], "terrain": terrain, "rows": rows}
    write_json(out / "eval.json", summary)
    lines = [
        f"# Evaluation over {len(results)} runs ({terrain})",
        "",
        "Runs: " + ", ".join(f"`{r['run']}` (seed {r['seed']}, iteration {r['iteration']})" for r in results),
        "",
        "Each cell: mean ± 95 % CI (Student t) over the runs' own means; success as a mean rate over runs.",
        "",
        *command_table(rows, aggregated=True),
    ]
    (out / "eval.md").write_text("\n".join(lines) + "\n")
    return summary


def evaluate_runs(run_dirs: list[Path], config: EvalConfig, out: Path | None = None) -> list[dict[str, Any]]:
    """``hacl eval``: one run into ``out`` (default RUN/eval); several runs each into RUN/eval, their aggregate into
    ``out`` (default <parent>/eval_summary)."""
    if len(run_dirs) == 1:
        return [evaluate_run(run_dirs[0], config, out)]
    results = [evaluate_run(run, config) for run in run_dirs]
    if len(results) > 1:
        aggregate(results, Path(out) if out is not None else Path(run_dirs[0]).parent / "eval_summary")
    return results
