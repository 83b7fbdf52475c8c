"""Refactors leave what is learned alone: a fixed-seed 3-iteration cpu-preset run of every row the hour-scale
tables train on (the default `hacl`, its authors'-code reading, `grid_adaptive`, the cnn and mlp predictors, `rma`
and `terrain_progression`) ends in exactly the checkpoint recorded in ``reference_runs.json`` (on the machine and
library versions it was recorded with; elsewhere the test skips). A change that alters the numbers on purpose
is a new training-code version: record anew with ``HACL_RECORD_REFERENCE=1 pytest
tests/training/test_reference_runs.py`` and say so in the log, since the hour-scale tables' runs must all train
on one version."""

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


def _run(row: str) -> str:
    name, options = REFERENCE_ROWS[row]
    base = apply_preset(TrainConfig(), "cpu")
    env = dataclasses.replace(base.env, num_envs=64)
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
    state = trainer.state_dict()
    state.pop("history")  # wall times
    state.pop("config")  # what was asked, not what was learned: a new option with its old default changes nothing
    h = hashlib.sha256()
    _digest(state, h)
    return h.hexdigest()


@pytest.mark.parametrize("row", REFERENCE_ROWS)
def test_a_fixed_seed_run_ends_in_the_recorded_checkpoint(row):
    recorded = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
    machine = _machine()
    digest = _run(row)
    if os.environ.get("HACL_RECORD_REFERENCE"):
        recorded.setdefault(machine, {})[row] = digest
        REFERENCE.write_text(json.dumps(recorded, indent=2) + "\n")
    if row not in recorded.get(machine, {}):
        pytest.skip(f"no reference recorded for {row} on {machine}")
    assert digest == recorded[machine][row]
