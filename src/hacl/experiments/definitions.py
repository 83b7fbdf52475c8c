"""The paper's experiments as lists of trials, at three scales, with the paper's numbers.

Every run of a scale starts from one training preset (``hacl train --preset``: ``cpu`` for the scales a CPU
runs, the ``paper`` preset for the paper's) and changes only what the experiment varies: the curriculum,
the predictor, the bins, the terrains, the robot and the seed (plus the sizes the smoke scale shrinks).
Trials are named by what distinguishes them, and their run folders live in one pool per scale
(``<out>/runs/<scale>/<name>``), so experiments that need the same run share it: table3's GRU runs are
table2's HACL runs, fig3 reuses both.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from hacl.curricula.base import curriculum_config, sampler_name
from hacl.curricula.hacl import HACLConfig
from hacl.envs.terrains import TERRAINS
from hacl.errors import HaclError
from hacl.evaluation.evaluate import EvalConfig
from hacl.experiments.trial import Trial, TrialSpec
from hacl.training.config import TrainConfig, apply_preset, within_motors


@dataclass(frozen=True)
class Sizes:
    """Network and env-count overrides of a scale that shrinks its preset (the smoke scale's)."""

    num_envs: int
    hidden_dims: tuple[int, ...]
    student_hidden_dims: tuple[int, ...]


@dataclass(frozen=True)
class Scale:
    """How big every run of an experiment is, and the preset its runs start from."""

    preset: str
    iterations: int
    seeds: tuple[int, ...]
    evaluate: EvalConfig
    save_interval: int = 50
    sizes: Sizes | None = None
    """None: the preset's env count and networks."""
    more_seeds: tuple[str, ...] = ()
    """Trials (named without their seed) that run ``extra_seeds`` as well (the rows the comparison hinges on)."""
    extra_seeds: tuple[int, ...] = ()
    evaluated_at: tuple[int, ...] = ()
    """Iterations whose checkpoints are evaluated too (beside the last): learning curves from the same runs."""
    description: str = ""
    planned_at: str = ""
    """The commit at which this scale's rows and seeds were fixed, before their runs (docs/experiments.md)."""


SWEEP = EvalConfig()
"""The hour scale's evaluation: forward commands 1-7 m/s, turns 1-3 rad/s, 8 episodes each (with the drift
at 4 m/s that every evaluation reports)."""

ScaleName = Literal["smoke", "hour", "paper", "gpu"]
"""The names of :data:`SCALES`."""
SCALES: dict[ScaleName, Scale] = {
    "smoke": Scale(
        preset="cpu",
        iterations=2,
        seeds=(0,),
        evaluate=EvalConfig(vx=(1.0, 6.0, 7.0), wz=(1.0,), episodes=2, duration_s=1.0, steady_from_s=0.5),
        save_interval=1,
        sizes=Sizes(num_envs=16, hidden_dims=(32, 16), student_hidden_dims=(32, 16)),
        description="seconds per run, for tests: checks the pipeline, measures nothing",
    ),
    "hour": Scale(
        preset="cpu",
        iterations=900,
        seeds=(0, 1),
        more_seeds=("go1_hacl-gru", "go1_hacl-gru-bump", "go1_grid_adaptive", "go1_hacl-cnn", "go1_hacl-mlp"),
        extra_seeds=(2, 3, 4),
        planned_at="6b69fc1",
        evaluate=SWEEP,
        evaluated_at=(300, 600),
        description="the cpu preset as `hacl train --preset cpu` trains it, 900 iterations (about an hour on 2 "
        "cores), seeds 0-1, and 0-4 for the rows the paper's claims rest on (HACL, its authors'-code reading, "
        "grid_adaptive, and the cnn and mlp predictors)",
    ),
    "paper": Scale(
        preset="paper",
        iterations=1500,
        seeds=(0, 1, 2, 3, 4),
        evaluate=EvalConfig(episodes=10),
        description="the paper's 4096 envs, 512-256-128, 1500 iterations, n = 5 seeds (a GPU box or a cluster)",
    ),
    "gpu": Scale(
        preset="gpu",
        iterations=1500,
        seeds=(0, 1, 2, 3, 4),
        evaluate=SWEEP,
        evaluated_at=(300, 600, 900),
        description="the fast recipe at the paper's 4096 envs and 512-256-128 (`hacl train --preset gpu`), 1500 "
        "iterations, n = 5 seeds (a GPU box: --device cuda --env.backend warp)",
    ),
}

TABLE2_CURRICULA = (
    HACLConfig(),
    HACLConfig(weight_rule="bump"),
    HACLConfig(weight_rule="paper"),
    *(
        curriculum_config(name)
        for name in (
            "grid_adaptive",
            "rma",
            "terrain_progression",
            "alp_gmm",
            "self_paced",
            "ucb",
            "thompson",
            "fixed_schedule",
            "uniform",
        )
    ),
)
"""Table II's rows: HACL as this project reads eq. 7 (the default), as its authors' code does, as printed; the
paper's baselines; and two controls."""
PROGRESSION_TERRAINS = ("flat", "rough", "stones", "slope15", "slope20")
"""terrain_progression's levels, easiest first (its Table II row trains on them, and is evaluated on flat)."""
PREDICTORS = ("rnn", "lstm", "gru", "cnn", "mlp")
BIN_COUNTS = {250: (10, 5, 5), 1000: (10, 10, 10), 4000: (20, 10, 20), 6000: (20, 15, 20)}
"""Fig. 4's bin counts as (vx, vy, wz) cells; the paper gives only the totals (4000 = its 20 x 10 x 20). Each
spans the scale's preset box."""
ROBOTS = ("go1", "go2", "mini_cheetah")

PAPER_TABLE2 = {
    "rma": {"label": "RMA (penalty ramp)", "vx_at_7": 4.7, "S": 1200},
    "terrain_progression": {"label": "Aractingi (terrain progression)", "vx_at_7": 5.5, "S": 1100},
    "fixed_schedule": {"label": "fixed command schedule (legged_gym)", "vx_at_7": None, "S": None},
    "grid_adaptive": {"label": "RLvRL (grid adaptive)", "vx_at_7": 5.7, "S": 1400},
    "alp_gmm": {"label": "ALP-GMM", "vx_at_7": 3.5, "S": 750},
    "self_paced": {"label": "Self-paced", "vx_at_7": 2.6, "S": 700},
    "ucb": {"label": "UCB", "vx_at_7": 0.2, "S": 780},
    "thompson": {"label": "Thompson", "vx_at_7": 0.11, "S": 640},
    "hacl": {"label": "HACL", "vx_at_7": 6.7, "S": 2000},
    "hacl (authors' code)": {"label": "HACL, eq. 7 as its authors' code reads it", "vx_at_7": 6.7, "S": 2000},
    "hacl (eq. 7 as printed)": {"label": "HACL, eq. 7 as printed", "vx_at_7": 6.7, "S": 2000},
    "uniform": {"label": "uniform (no curriculum)", "vx_at_7": None, "S": None},
}
"""Paper Table II: simulated vx at a 7 m/s command and S (its S is ~1000s, ours lies in [0, 1]: only the
direction, higher is better, is common). fixed_schedule and uniform are controls the paper does not report."""
PAPER_TABLE3 = {
    "rnn": {"vx_at_6": 6.0, "vx_at_7": 6.62, "wz": 1.25, "CoT": 2.60, "S": 2000, "success": 0.9},
    "lstm": {"vx_at_6": 6.0, "vx_at_7": 6.58, "wz": 1.2, "CoT": 4.00, "S": 2100, "success": 0.9},
    "gru": {"vx_at_6": 6.0, "vx_at_7": 6.72, "wz": 1.28, "CoT": 5.20, "S": 1900, "success": 0.9},
    "cnn": {"vx_at_6": 0.6, "vx_at_7": 0.62, "wz": 0.0, "CoT": None, "S": 2000, "success": 0.0},
    "mlp": {"vx_at_6": 0.56, "vx_at_7": 0.5, "wz": 0.0, "CoT": None, "S": 1100, "success": 0.0},
}
"""Paper Table III (n = 5); its CoT for CNN and MLP is given only as 60x and 100x the RNN's."""


def _seeded(scale: str, row: TrialSpec) -> tuple[TrialSpec, ...]:
    """A row's trials at ``scale``: its seeds, and the scale's extra seeds where the row is one that gets them."""
    info = SCALES[scale]
    extra = info.extra_seeds if row.name.rsplit("_seed", 1)[0] in info.more_seeds else ()
    return tuple(dataclasses.replace(row, seed=seed) for seed in (*info.seeds, *extra))


@dataclass(frozen=True)
class Experiment:
    """One of the paper's experiments, whole: what it trains (a row of trials per :class:`TrialSpec`, seeded by the
    scale), how its table groups and compares them, and the paper's numbers beside them. Adding a figure is one
    entry of :data:`EXPERIMENTS`."""

    title: str
    rows: tuple[TrialSpec, ...]
    """The experiment's rows at seed 0; each scale gives every row its seeds."""
    group_by: str | None = "curriculum"
    """The run record's field the table's rows are made of (None: the experiment has a table of its own)."""
    reference: str | None = None
    """The row every other row is compared with by Welch's t (the default HACL), if any."""
    challenger: str | None = None
    """The row that replaces the reference if the switch rule says so (Table II's authors'-code reading)."""
    paper: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """The paper's numbers per row (vx at 7 m/s, S, its label)."""
    per_terrain: bool = False
    """Whether the table reads each run per evaluation terrain (the terrain study)."""
    per_joint: bool = False
    """Whether the table reads each run's joints against its motors' published envelope (the motor study)."""
    preset_grid_row: bool = False
    """Whether the scale preset's own grid is a row as well, the rows in order of their cell count (Fig. 4: the cpu
    preset's 20 x 10 x 10 = 2000 cells over its +-2 rad/s have the paper's 4000 cell sizes)."""

    def specs(self, scale: str) -> tuple[TrialSpec, ...]:
        """Every trial of the experiment at ``scale``, row by row; a row with the scale preset's own grid is the
        preset's run (its name without bins, shared with the other tables), once."""
        preset_bins = apply_preset(TrainConfig(), SCALES[scale].preset).grid.bins
        rows = self.rows
        if self.preset_grid_row:
            rows = tuple(sorted((*rows, TrialSpec(bins=preset_bins)), key=lambda row: math.prod(row.bins or ())))
        rows = dict.fromkeys(dataclasses.replace(r, bins=None) if r.bins == preset_bins else r for r in rows)
        return tuple(spec for row in rows for spec in _seeded(scale, row))


ExperimentName = Literal["table2", "table3", "fig3", "fig4", "terrain", "motors", "morphology"]
"""The names of :data:`EXPERIMENTS` (the command line's choices)."""
EXPERIMENTS: dict[ExperimentName, Experiment] = {
    "table2": Experiment(
        "Table II: every curriculum, Go1 flat, commanded 7 m/s: achieved velocity, S, CoT, success",
        tuple(
            TrialSpec(
                curriculum=c, terrains=PROGRESSION_TERRAINS if sampler_name(c) == "terrain_progression" else ("flat",)
            )
            for c in TABLE2_CURRICULA
        ),
        reference="hacl",
        challenger=HACLConfig(weight_rule="bump").row,
        paper=PAPER_TABLE2,
    ),
    "table3": Experiment(
        "Table III: HACL with rnn / lstm / gru / cnn / mlp reward predictors",
        tuple(TrialSpec(curriculum=HACLConfig(predictor=p)) for p in PREDICTORS),
        group_by="predictor",
        reference="gru",
        paper=PAPER_TABLE3,
    ),
    "fig3": Experiment(
        "Fig. 3: curriculum range expansion (vx_max, vy_max, wz_max over iterations), HACL and grid_adaptive",
        tuple(TrialSpec(curriculum=curriculum_config(c)) for c in ("hacl", "grid_adaptive")),
    ),
    "fig4": Experiment(
        "Fig. 4: HACL with 250 / 1000 / 4000 / 6000 command bins, and the scale preset's own grid",
        tuple(TrialSpec(bins=bins) for bins in BIN_COUNTS.values()),
        group_by="bins",
        preset_grid_row=True,
    ),
    "terrain": Experiment(
        "Terrain table: HACL trained on the mixed terrains, evaluated on each",
        (TrialSpec(terrains=TERRAINS, evaluate_terrains=("all",)),),
        group_by=None,
        per_terrain=True,
    ),
    "motors": Experiment(
        "Within the motors: the two fastest Table II rows trained within their motors' torque-speed lines, beside "
        "the same rows with the paper's torque clip",
        tuple(
            TrialSpec(curriculum=c, within_motors=within)
            for within in (True, False)
            for c in (HACLConfig(weight_rule="bump"), curriculum_config("grid_adaptive"))
        ),
        per_joint=True,
    ),
    "morphology": Experiment(
        "Morphology: the same pipeline on Go1, Go2 and Mini Cheetah",
        tuple(TrialSpec(robot=robot) for robot in ROBOTS),
        group_by="robot",
    ),
}
"""The paper's experiments by name (``hacl experiment NAME``)."""


def experiment(name: str) -> Experiment:
    """The experiment called ``name``; an unknown name is one line naming the known ones."""
    if name not in EXPERIMENTS:
        raise HaclError(f"unknown experiment '{name}' (known: {', '.join(EXPERIMENTS)})")
    return EXPERIMENTS[name]


def trials(
    name: str,
    scale: str,
    out: Path,
    threads: int = 1,
    device: str = "cpu",
    backend: str = "cpu",
    runs: Path | None = None,
) -> list[Trial]:
    """The trials of experiment ``name`` at ``scale``: run folders (checkpoints) under ``runs/<scale>/`` (default
    ``out/runs``, then nothing is archived), and each finished run's small outputs archived under
    ``out/runs/<scale>/<name>/``, one pool per scale that experiments share; ``device`` trains PPO and the
    student, ``backend`` steps the physics. Ordered seed by seed, so that an interrupted sweep has every row's
    first seed before any row's second."""
    config = SCALES[scale]
    archive = Path(out).absolute() / "runs" / scale
    pool = (Path(runs).absolute() if runs is not None else Path(out).absolute() / "runs") / scale
    specs = sorted(
        experiment(name).specs(scale), key=lambda each: each.seed
    )  # stable: rows keep their order within a seed
    return [
        Trial(
            trial_spec,
            trial_config(trial_spec, scale, pool, device, backend),
            dataclasses.replace(config.evaluate, terrains=trial_spec.evaluate_terrains),
            threads,
            config.evaluated_at,
            None if pool == archive else archive / trial_spec.name,
        )
        for trial_spec in specs
    ]


def trial_config(
    trial_spec: TrialSpec, scale: str, pool: Path, device: str = "cpu", backend: str = "cpu"
) -> TrainConfig:
    """The scale's preset with only what ``trial_spec`` varies changed (and the smoke scale's sizes)."""
    config = SCALES[scale]
    base = apply_preset(TrainConfig(), config.preset)
    if trial_spec.within_motors:
        base = within_motors(base)
    env = dataclasses.replace(
        base.env,
        robot=trial_spec.robot,
        terrain=dataclasses.replace(base.env.terrain, kinds=trial_spec.terrains),
        backend=backend,
    )
    grid = base.grid if trial_spec.bins is None else dataclasses.replace(base.grid, bins=trial_spec.bins)
    policy, student = base.policy, base.student
    if config.sizes is not None:
        env = dataclasses.replace(env, num_envs=config.sizes.num_envs)
        policy = dataclasses.replace(policy, hidden_dims=config.sizes.hidden_dims)
        student = dataclasses.replace(student, hidden_dims=config.sizes.student_hidden_dims)
    return dataclasses.replace(
        base,
        env=env,
        curriculum=trial_spec.curriculum,
        grid=grid,
        policy=policy,
        student=student,
        iterations=config.iterations,
        save_interval=config.save_interval,
        seed=trial_spec.seed,
        device=device,
        log_dir=pool,
        run_name=trial_spec.name,
    ).resolved()
