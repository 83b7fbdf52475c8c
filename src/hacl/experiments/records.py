"""One experiment run's numbers as a typed record: what the tables, plots and ``results.csv`` are made of.

A record is built once from the run's ``TrialSpec``, its ``eval.json`` and its training history; tables read its
fields (``record.tracking_at(6.0)``, ``record.terrain("stairs")``), never column names parsed back.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np

from hacl.evaluation import effort
from hacl.evaluation.report import top_speed
from hacl.experiments.trial import TrialSpec
from hacl.plotting import latest, series
from hacl.robots.facts import JOINTS_PER_LEG
from hacl.training.report import milestones

NAN = math.nan
BOX_AT = (300, 600, 900)
"""Iterations at which a record keeps the command box's reach (the hour scale's evaluations and its end)."""


@dataclass(frozen=True)
class CommandTracking:
    """The student at one forward command (wz = 0)."""

    vx_command: float
    vx_achieved: float
    success: float


@dataclass(frozen=True)
class CommandEffort:
    """The student's joints at one forward command (wz = 0), over the steady steps: the largest share over the
    joint kinds (hip, thigh, calf) past the motors' published torque-speed line and past their velocity limit (NaN
    where the run's evaluation predates the measure: ``hacl eval`` it again)."""

    vx_command: float
    past_torque_line: float
    over_speed_limit: float

    @property
    def within_motors(self) -> bool:
        """Whether no joint kind leaves its motors' published envelope in more than :data:`effort.WITHIN` of
        the steady steps (False where not measured)."""
        return self.past_torque_line <= effort.WITHIN and self.over_speed_limit <= effort.WITHIN


@dataclass(frozen=True)
class TerrainTopSpeed:
    """The fastest forward command a run survives on one terrain (success >= 0.5)."""

    terrain: str
    top_speed: float
    success: float
    lateral_drift_m: float


@dataclass(frozen=True)
class RunRecord:
    """One trial: what it varies, the metrics at the top commands, how far its command box grew."""

    run: str
    curriculum: str
    """The Table II row: the sampler, and for HACL the reading of eq. 7."""
    predictor: str
    robot: str
    bins: int
    seed: int
    iterations: int
    vx_command_top: float
    vx_at_top: float
    success_at_top: float
    S_at_top: float
    CoT_at_top: float
    wz_command_top: float
    wz_at_top: float
    top_speed: float
    vx_max_reached: float
    box_vx_max: tuple[tuple[int, float], ...]
    """(iteration, the command box's vx_max then) at :data:`BOX_AT` (those the run reached)."""
    bar_iteration: float
    """The first iteration of the 1 m/s learning bar (hacl.training.report.milestones); NaN if never reached."""
    drift_at_4: float
    """Lateral drift (m) over an episode at the 4 m/s forward command."""
    r_lin_last: float
    train_minutes: float
    tracking: tuple[CommandTracking, ...]
    terrains: tuple[TerrainTopSpeed, ...]
    joints: tuple[CommandEffort, ...] = ()
    top_speed_within_motors: float = NAN
    """The fastest forward command with success >= 0.5 at which the student stays within its motors' published
    envelope (:attr:`CommandEffort.within_motors`); NaN where the evaluation did not measure the envelope."""
    trained_at: str = ""
    """The commit(s) the run trained at (comma-separated where its resumes differ)."""

    def tracking_at(self, vx: float) -> CommandTracking:
        """The forward command ``vx`` (NaNs if the run's evaluation did not command it)."""
        return next((t for t in self.tracking if t.vx_command == vx), CommandTracking(vx, NAN, NAN))

    def joints_at(self, vx: float) -> CommandEffort:
        """The joints at the forward command ``vx`` (NaNs if the run's evaluation did not command it)."""
        return next((j for j in self.joints if j.vx_command == vx), CommandEffort(vx, NAN, NAN))

    def box_at(self, iteration: int) -> float:
        """The command box's vx_max at ``iteration`` (NaN if the run did not log it)."""
        return next((vx for it, vx in self.box_vx_max if it == iteration), NAN)

    def terrain(self, name: str) -> TerrainTopSpeed:
        return next((t for t in self.terrains if t.terrain == name), TerrainTopSpeed(name, NAN, NAN, NAN))

    def csv_row(self) -> dict[str, Any]:
        """The record as one flat ``results.csv`` row (an output format; nothing reads it back)."""
        nested = ("tracking", "terrains", "box_vx_max", "joints")
        row = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in nested}
        row |= {f"box_vx_max_at_{it}": vx for it, vx in self.box_vx_max}
        for t in self.tracking:
            row[f"tracking_vx_{t.vx_command:g}"] = t.vx_achieved
            row[f"tracking_success_{t.vx_command:g}"] = t.success
        for j in self.joints:
            row[f"past_torque_line_{j.vx_command:g}"] = j.past_torque_line
            row[f"over_speed_limit_{j.vx_command:g}"] = j.over_speed_limit
        for t in self.terrains:
            row |= {
                f"top_speed_{t.terrain}": t.top_speed,
                f"success_at_top_speed_{t.terrain}": t.success,
                f"drift_at_top_speed_{t.terrain}": t.lateral_drift_m,
            }
        return row


def grouped(records: list[RunRecord], key: str) -> dict[Any, list[RunRecord]]:
    """The records by the value of their field ``key`` (a table's rows), in the order first seen."""
    groups: dict[Any, list[RunRecord]] = defaultdict(list)
    for record in records:
        groups[getattr(record, key)].append(record)
    return dict(groups)


def _at(rows: list[dict[str, float]], vx: float = 0.0, wz: float = 0.0) -> dict[str, float]:
    return next((r for r in rows if r["vx_command"] == vx and r["wz_command"] == wz), {})


def _worst(effort_row: dict[str, float], prefix: str) -> float:
    """The largest share over the joint kinds of one effort quantity (NaN if the evaluation lacks it)."""
    return float(np.max([effort_row.get(f"{prefix}/{kind}", NAN) for kind in JOINTS_PER_LEG]))


def _joints(flat: list[dict[str, float]], effort_rows: list[dict[str, float]]) -> tuple[CommandEffort, ...]:
    """Per forward command, the joints' shares past the envelope (``eval.json``'s ``effort`` has a row per
    command, in the order of its ``results``)."""
    return tuple(
        CommandEffort(r["vx_command"], _worst(e, "torque_past_envelope"), _worst(e, "speed_over_limit"))
        for r, e in zip(flat, effort_rows, strict=True)
        if r["wz_command"] == 0
    )


def _top_speed_within(flat: list[dict[str, float]], joints: tuple[CommandEffort, ...]) -> float:
    """:attr:`RunRecord.top_speed_within_motors`: NaN unless every forward command's envelope was measured."""
    if not joints or not all(math.isfinite(j.past_torque_line + j.over_speed_limit) for j in joints):
        return NAN
    within = {j.vx_command for j in joints if j.within_motors}
    rows = [r for r in flat if r["wz_command"] == 0 and r["vx_command"] in within]
    return top_speed(rows).get("vx_achieved", NAN)


def run_record(
    name: str,
    trial_spec: TrialSpec,
    evaluation: dict[str, Any],
    history: list[dict[str, float]],
    bins: int,
    row: str,
    trained_at: str = "",
) -> RunRecord:
    """The record of the trial ``name`` (``trial_spec``: what the trial varies; ``bins``: its grid's cell
    count; ``row``: its Table II row; ``trained_at``: its commits) from its ``eval.json`` contents and its
    training history."""
    flat = next(iter(evaluation["results"].values()))["nominal"]
    vx_top = max(r["vx_command"] for r in flat)
    wz_top = max(r["wz_command"] for r in flat)
    at_top = _at(flat, vx=vx_top)
    effort_rows = evaluation.get("effort")
    joints = _joints(flat, effort_rows) if effort_rows else ()
    terrains = []
    for terrain, conditions in evaluation["results"].items():
        top = top_speed(conditions["nominal"])
        terrains.append(
            TerrainTopSpeed(
                terrain, top.get("vx_achieved", NAN), top.get("success", NAN), top.get("lateral_drift_m", NAN)
            )
        )
    return RunRecord(
        run=name,
        curriculum=row,
        predictor=trial_spec.predictor,
        robot=trial_spec.robot,
        bins=bins,
        seed=trial_spec.seed,
        iterations=evaluation["iteration"],
        vx_command_top=vx_top,
        vx_at_top=at_top.get("vx_achieved", NAN),
        success_at_top=at_top.get("success", NAN),
        S_at_top=at_top.get("stability", NAN),
        CoT_at_top=at_top.get("cost_of_transport", NAN),
        wz_command_top=wz_top,
        wz_at_top=_at(flat, wz=wz_top).get("wz_achieved", NAN),
        top_speed=top_speed(flat).get("vx_achieved", NAN),
        vx_max_reached=float(np.nanmax(series(history, "curriculum/vx_max"))),
        box_vx_max=tuple(
            (int(row["iteration"]), float(row["curriculum/vx_max"])) for row in history if row["iteration"] in BOX_AT
        ),
        bar_iteration=next((float(it) for what, it, _ in milestones(history) if what.startswith("r_lin")), NAN),
        drift_at_4=_at(flat, vx=4.0).get("lateral_drift_m", NAN),
        r_lin_last=latest(history).get("episode/r_lin", NAN),
        train_minutes=history[-1].get("perf/wall_s", NAN) / 60,
        tracking=tuple(
            CommandTracking(r["vx_command"], r["vx_achieved"], r["success"]) for r in flat if r["wz_command"] == 0
        ),
        terrains=tuple(terrains),
        joints=joints,
        top_speed_within_motors=_top_speed_within(flat, joints),
        trained_at=trained_at,
    )
