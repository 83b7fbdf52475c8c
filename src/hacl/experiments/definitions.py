"""The paper's experiments (SPEC section 6) as lists of trials, at three scales, with the paper's numbers.

Trials are named by what distinguishes them (robot, curriculum, predictor, bins, terrains, seed), and
their run folders live in one pool per scale (``<out>/runs/<scale>/<name>``), so experiments that need
the same run share it: table3's GRU runs are table2's HACL runs, fig3 reuses both.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from hacl.curricula.base import curriculum_config, curriculum_label
from hacl.curricula.grid import GridConfig
from hacl.curricula.hacl import HACLConfig
from hacl.envs.config import EnvConfig
from hacl.envs.terrains import TERRAINS, TerrainConfig
from hacl.evaluation.evaluate import EvalConfig
from hacl.experiments.sweep import Trial
from hacl.training.config import CurriculumConfig, PolicyConfig, StudentConfig, TrainConfig


@dataclass(frozen=True)
class Scale:
    """How big every run of an experiment is."""

    num_envs: int
    hidden_dims: tuple[int, ...]
    iterations: int
    seeds: tuple[int, ...]
    evaluate: EvalConfig
    student_hidden_dims: tuple[int, ...] = (128, 64)
    save_interval: int = 50
    description: str = ""


SCALES: dict[str, Scale] = {
    "smoke": Scale(
        num_envs=16,
        hidden_dims=(32, 16),
        iterations=2,
        seeds=(0,),
        evaluate=EvalConfig(vx=(1.0, 6.0, 7.0), wz=(1.0,), episodes=2, duration_s=1.0, steady_from_s=0.5),
        student_hidden_dims=(32, 16),
        save_interval=1,
        description="seconds per run, for tests: checks the pipeline, measures nothing",
    ),
    "cpu": Scale(
        num_envs=1024,
        hidden_dims=(256, 128, 64),
        iterations=120,
        seeds=(0, 1),
        evaluate=EvalConfig(episodes=8),
        save_interval=20,
        description="the cpu preset, 120 iterations (~7.5 min per run on 2 cores), 2 seeds: table2 + table3 took 2.5 h",
    ),
    "paper": Scale(
        num_envs=4096,
        hidden_dims=(512, 256, 128),
        iterations=1500,
        seeds=(0, 1, 2, 3, 4),
        evaluate=EvalConfig(episodes=10),
        description="the paper's 4096 envs, 512-256-128, 1500 iterations, n = 5 seeds (a GPU box or a cluster)",
    ),
}

TABLE2_CURRICULA = (
    "hacl",
    "grid_adaptive",
    "rma",
    "terrain_progression",
    "fixed_schedule",
    "uniform",
    "ucb",
    "thompson",
    "alp_gmm",
    "self_paced",
)
CPU_TABLE2_CURRICULA = ("hacl", "grid_adaptive", "fixed_schedule", "uniform", "ucb", "thompson")
"""At cpu scale Table II runs the six the 2-hour budget holds; smoke and paper run all ten."""
PROGRESSION_TERRAINS = ("flat", "rough", "stones", "slope15", "slope20")
"""terrain_progression's levels, easiest first (its Table II row trains on them, and is evaluated on flat)."""
PREDICTORS = ("rnn", "lstm", "gru", "cnn", "mlp")
BIN_COUNTS = {250: (10, 5, 5), 1000: (10, 10, 10), 4000: (20, 10, 20), 6000: (20, 15, 20)}
"""Fig. 4's bin counts as (vx, vy, wz) cells; the paper gives only the totals (4000 = its 20 x 10 x 20)."""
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
    "uniform": {"label": "uniform (no curriculum)", "vx_at_7": None, "S": None},
}
"""Paper Table II: simulated vx at a 7 m/s command and S (its S is ~1000s, ours lies in [0, 1]: only the
direction, higher is better, is shared). fixed_schedule and uniform are controls the paper does not report."""
PAPER_TABLE3 = {
    "rnn": {"vx_at_6": 6.0, "vx_at_7": 6.62, "wz": 1.25, "CoT": 2.60, "S": 2000, "success": 0.9},
    "lstm": {"vx_at_6": 6.0, "vx_at_7": 6.58, "wz": 1.2, "CoT": 4.00, "S": 2100, "success": 0.9},
    "gru": {"vx_at_6": 6.0, "vx_at_7": 6.72, "wz": 1.28, "CoT": 5.20, "S": 1900, "success": 0.9},
    "cnn": {"vx_at_6": 0.6, "vx_at_7": 0.62, "wz": 0.0, "CoT": None, "S": 2000, "success": 0.0},
    "mlp": {"vx_at_6": 0.56, "vx_at_7": 0.5, "wz": 0.0, "CoT": None, "S": 1100, "success": 0.0},
}
"""Paper Table III (n = 5); its CoT for CNN and MLP is given only as 60x and 100x the RNN's."""


@dataclass(frozen=True)
class TrialSpec:
    """What distinguishes one run of an experiment from another."""

    curriculum: CurriculumConfig = field(default_factory=HACLConfig)
    robot: str = "go1"
    bins: tuple[int, int, int] = (20, 10, 20)
    terrains: tuple[str, ...] = ("flat",)
    seed: int = 0
    evaluate_terrains: tuple[str, ...] = ("flat",)

    @property
    def name(self) -> str:
        parts = [self.robot, curriculum_label(self.curriculum)]
        if self.bins != (20, 10, 20):
            parts.append("bins" + "x".join(map(str, self.bins)))
        if self.terrains != ("flat",):
            parts.append("mixed" if set(self.terrains) == set(TERRAINS) else "-".join(self.terrains))
        return "_".join([*parts, f"seed{self.seed}"])


def _seeded(scale: str, **kwargs) -> tuple[TrialSpec, ...]:
    return tuple(TrialSpec(seed=seed, **kwargs) for seed in SCALES[scale].seeds)


def _specs(name: str, scale: str) -> tuple[TrialSpec, ...]:
    if name == "table2":
        curricula = CPU_TABLE2_CURRICULA if scale == "cpu" else TABLE2_CURRICULA
        return tuple(
            s
            for c in curricula
            for s in _seeded(
                scale,
                curriculum=curriculum_config(c),
                terrains=PROGRESSION_TERRAINS if c == "terrain_progression" else ("flat",),
            )
        )
    if name == "table3":
        return tuple(s for p in PREDICTORS for s in _seeded(scale, curriculum=HACLConfig(predictor=p)))
    if name == "fig3":
        return tuple(s for c in ("hacl", "grid_adaptive") for s in _seeded(scale, curriculum=curriculum_config(c)))
    if name == "fig4":
        return tuple(s for bins in BIN_COUNTS.values() for s in _seeded(scale, bins=bins))
    if name == "terrain":
        return _seeded(scale, terrains=TERRAINS, evaluate_terrains=("all",))
    if name == "morphology":
        return tuple(s for robot in ROBOTS for s in _seeded(scale, robot=robot))
    raise KeyError(name)


EXPERIMENTS = {
    "table2": "Table II: every curriculum, Go1 flat, commanded 7 m/s: achieved velocity, S, CoT, success",
    "table3": "Table III: HACL with rnn / lstm / gru / cnn / mlp reward predictors",
    "fig3": "Fig. 3: curriculum range expansion (vx_max, vy_max, wz_max over iterations), HACL and grid_adaptive",
    "fig4": "Fig. 4: HACL with 250 / 1000 / 4000 / 6000 command bins",
    "terrain": "Terrain table: HACL trained on the mixed terrains, evaluated on each",
    "morphology": "Morphology: the same pipeline on Go1, Go2 and Mini Cheetah",
}


def trials(
    name: str, scale: str, out: Path, threads: int = 1, device: str = "cpu", backend: str = "cpu"
) -> list[Trial]:
    """The trials of experiment ``name`` at ``scale``, their run folders under ``out/runs/<scale>/``; ``device``
    trains PPO and the student, ``backend`` steps the physics (:mod:`hacl.envs.physics`)."""
    config = SCALES[scale]
    pool = Path(out).absolute() / "runs" / scale
    result = []
    for spec in _specs(name, scale):
        terrain = TerrainConfig(kinds=spec.terrains)
        env = EnvConfig(robot=spec.robot, num_envs=config.num_envs, terrain=terrain, backend=backend)
        train = TrainConfig(
            env=env,
            curriculum=spec.curriculum,
            grid=GridConfig(bins=spec.bins),
            policy=PolicyConfig(hidden_dims=config.hidden_dims),
            student=StudentConfig(hidden_dims=config.student_hidden_dims),
            iterations=config.iterations,
            save_interval=config.save_interval,
            seed=spec.seed,
            device=device,
            log_dir=pool,
            run_name=spec.name,
        )
        evaluate = dataclasses.replace(config.evaluate, terrains=spec.evaluate_terrains)
        result.append(Trial(spec.name, train, evaluate, threads))
    return result


def spec_of(trial_name: str, name: str, scale: str) -> TrialSpec:
    return next(s for s in _specs(name, scale) if s.name == trial_name)
