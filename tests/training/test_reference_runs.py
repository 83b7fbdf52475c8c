"""Refactors leave what is learned alone: a fixed-seed 3-iteration cpu-preset run of every row the hour-scale
tables train on (the default `hacl`, its authors'-code reading, `grid_adaptive`, the cnn and mlp predictors,
`rma` and `terrain_progression`) ends in exactly the checkpoint recorded in ``reference_runs.json`` on a machine
whose digest is recorded (CPU, vector instructions, torch threads, library versions), and on any other machine in
the same learning: its mean losses, rewards, box and step size over the three iterations within ``SUMMARY_RTOL``
of the recorded ones. That tolerance is ~5x the largest difference measured with torch's and MKL's vector kernels
forced down to SSE (``ATEN_CPU_CAPABILITY=default MKL_ENABLE_INSTRUCTIONS=SSE4_2``: at most 9e-4, most below
3e-5) and a fifth of what a 5 % change of one reward weight moves (1e-2 and more). A change that alters the
numbers on purpose is a new training-code version: record anew with ``HACL_RECORD_REFERENCE=1 pytest
tests/training/test_reference_runs.py`` and say so in the changelog, since the hour-scale tables' runs must all
train on one version."""

import dataclasses
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch

from hacl.curricula.base import curriculum_config
from hacl.envs.terrains import TerrainConfig
from hacl.provenance import machine, versions
from hacl.training.config import PolicyConfig, TrainConfig, apply_preset
from hacl.training.trainer import Trainer

pytestmark = pytest.mark.integration

REFERENCE = Path(__file__).with_name("reference_runs.json")
REFERENCE_ROWS: dict[str, tuple[str, dict]] = {
    "hacl": ("hacl", {}),
    "hacl-bump": ("hacl", {"weight_rule": "bump"}),
    "grid_adaptive": ("grid_adaptive", {}),
    "hacl-cnn": ("hacl", {"predictor": "cnn"}),
    "hacl-mlp": ("hacl", {"predictor": "mlp"}),
    "rma": ("rma", {}),
    "terrain_progression": ("terrain_progression", {}),
}
"""Each reference run's name: its curriculum and the options the table's row sets."""
SUMMARY = (
    "loss/value",
    "loss/surrogate",
    "loss/entropy",
    "student/action_mse",
    "reward/tracking_lin_vel",
    "episode/r_lin",
    "curriculum/vx_max",
    "ppo/learning_rate",
)
"""What a run learned, as the host-independent check compares it: each a mean over the three iterations."""
SUMMARY_RTOL = 5e-3


def _machine() -> str:
    """The CPU, its vector instructions, torch's threads and the library versions: what a bit-exact result
    depends on."""
    return f"{machine()} | {versions()}"


def _digest(value, h) -> None:
    """Every tensor, array and scalar of a checkpoint, in key order, into one hash (NaNs hash alike)."""
    if isinstance(value, dict):
        for key in sorted(value, key=str):
            h.update(str(key).encode())
            _digest(value[key], h)
    elif isinstance(value, list | tuple):
        for item in value:
            _digest(item, h)
    elif isinstance(value, torch.Tensor):
        h.update(value.detach().contiguous().cpu().numpy().tobytes())
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())


def _run(row: str, tracking_weight: float = 1.0) -> tuple[str, dict[str, float]]:
    """The run's checkpoint digest and its :data:`SUMMARY`; ``tracking_weight`` scales one reward weight."""
    name, options = REFERENCE_ROWS[row]
    base = apply_preset(TrainConfig(), "cpu")
    rewards = dataclasses.replace(
        base.env.rewards, tracking_lin_vel=base.env.rewards.tracking_lin_vel * tracking_weight
    )
    env = dataclasses.replace(base.env, num_envs=64, rewards=rewards)
    if name == "terrain_progression":
        env = dataclasses.replace(env, terrain=TerrainConfig(kinds=("flat", "rough", "stones")))
    config = dataclasses.replace(
        base,
        env=env,
        policy=PolicyConfig(hidden_dims=(32, 16)),
        curriculum=curriculum_config(name, **options),
        iterations=3,
    )
    trainer = Trainer(config)
    trainer.train(3)
    summary = {key: float(np.mean([h[key] for h in trainer.history if key in h])) for key in SUMMARY}
    state = trainer.state_dict()
    state.pop("history")  # wall times
    state.pop("config")  # what was asked, not what was learned: a new option with its old default changes nothing
    h = hashlib.sha256()
    _digest(state, h)
    return h.hexdigest(), summary


def _recorded() -> dict:
    return json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {"digests": {}, "summaries": {}}


def _far(summary: dict[str, float], recorded: dict[str, float]) -> dict[str, tuple[float, float]]:
    """The summary's values farther than :data:`SUMMARY_RTOL` from the recorded ones: (got, recorded)."""
    return {
        k: (v, recorded[k]) for k, v in summary.items() if not np.isclose(v, recorded[k], rtol=SUMMARY_RTOL, atol=1e-9)
    }


@pytest.mark.parametrize("row", REFERENCE_ROWS)
def test_a_fixed_seed_run_ends_in_the_recorded_checkpoint_or_learning(row):
    recorded, machine = _recorded(), _machine()
    digest, summary = _run(row)
    if os.environ.get("HACL_RECORD_REFERENCE"):
        recorded["digests"].setdefault(machine, {})[row] = digest
        recorded["summaries"][row] = summary
        REFERENCE.write_text(json.dumps(recorded, indent=2) + "\n")
    assert row in recorded["summaries"], f"no reference recorded for {row}: HACL_RECORD_REFERENCE=1"
    if row in recorded["digests"].get(machine, {}):
        assert digest == recorded["digests"][machine][row]
    assert _far(summary, recorded["summaries"][row]) == {}


def test_a_changed_reward_weight_is_found_on_any_machine():
    _, summary = _run("hacl", tracking_weight=0.95)
    assert len(_far(summary, _recorded()["summaries"]["hacl"])) >= 3
