"""One run of an experiment: what distinguishes it from the others (:class:`TrialSpec`) and what runs it
(:class:`Trial`: the configs it trains and evaluates with, and where its outputs go).

A trial is plain data both ways (:meth:`Trial.to_plain`, :meth:`Trial.from_plain`), so that a worker process or a
Ray actor runs the same trial the sweep planned, and ``runs.json`` records it whole.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hacl.curricula.base import curriculum_row
from hacl.curricula.hacl import HACLConfig
from hacl.evaluation.evaluate import EvalConfig
from hacl.serialization import build_config, plain
from hacl.training.config import CurriculumConfig, TrainConfig, run_label


@dataclass(frozen=True)
class TrialSpec:
    """What distinguishes one run of an experiment from another."""

    curriculum: CurriculumConfig = field(default_factory=HACLConfig)
    robot: str = "go1"
    bins: tuple[int, int, int] | None = None
    """Cells per axis; None: the preset's."""
    terrains: tuple[str, ...] = ("flat",)
    seed: int = 0
    evaluate_terrains: tuple[str, ...] = ("flat",)
    within_motors: bool = False
    """Train within the motors' torque-speed lines, joint friction and armature randomised (the ``cpu-motors``
    recipe's change to its scale's preset); False: the paper's torque clip."""

    @property
    def row(self) -> str:
        """The table row the trial belongs to: its curriculum's row, and whether it trained within its motors."""
        return curriculum_row(self.curriculum) + (", within its motors" if self.within_motors else "")

    @property
    def predictor(self) -> str:
        """HACL's reward predictor (Table III's row); empty for every other sampler."""
        return getattr(self.curriculum, "predictor", "")

    @property
    def name(self) -> str:
        return run_label(
            self.robot,
            self.curriculum,
            self.seed,
            terrains=self.terrains,
            within_motors=self.within_motors,
            bins=self.bins,
        )


@dataclass(frozen=True)
class Trial:
    """One run of an experiment: train with ``train``, then evaluate with ``evaluate``."""

    spec: TrialSpec
    """What the trial varies (its row, seed, robot ...): the tables group and name it by this."""
    train: TrainConfig
    evaluate: EvalConfig
    threads: int = 1
    """Torch and physics threads of the trial (not part of its identity: results do not depend on it)."""
    evaluated_at: tuple[int, ...] = ()
    """Iterations whose checkpoints are evaluated as well, each into ``eval_<iteration>/`` (learning curves)."""
    archive: Path | None = None
    """Where the finished run's small outputs are copied (:func:`hacl.experiments.sweep.archive_run`; to be
    committed), if anywhere."""

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def run_dir(self) -> Path:
        return self.train.run_dir

    def to_plain(self) -> dict[str, Any]:
        """The trial as plain data, its name first (for a reader of ``runs.json``)."""
        return {"name": self.name, **plain(self)}

    @classmethod
    def from_plain(cls, data: dict[str, Any]) -> Trial:
        return build_config(cls, {k: v for k, v in data.items() if k != "name"}, f"trial {data.get('name')}")
