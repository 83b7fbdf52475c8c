"""Refactors leave what is learned alone: a fixed-seed 3-iteration cpu-preset run of `hacl`, `rma` and
`terrain_progression` ends in exactly the checkpoint recorded in ``reference_runs.json`` (on the machine and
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
CURRICULA = ("hacl", "rma", "terrain_progression")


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


def _run(name: str) -> str:
    base = apply_preset(TrainConfig(), "cpu")
    env = dataclasses.replace(base.env, num_envs=64)
    if name == "terrain_progression":
        env = dataclasses.replace(env, terrain=TerrainConfig(kinds=("flat", "rough", "stones")))
    config = dataclasses.replace(
        base, env=env, policy=PolicyConfig(hidden_dims=(32, 16)), curriculum=curriculum_config(name), iterations=3
    )
    trainer = Trainer(config)
    trainer.train(3)
    state = trainer.state_dict()
    state.pop("history")  # wall times
    state.pop("config")  # what was asked, not what was learned: a new option with its old default changes nothing
    h = hashlib.sha256()
    _digest(state, h)
    return h.hexdigest()


def test_a_fixed_seed_run_ends_in_the_recorded_checkpoint():
    recorded = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else {}
    machine = _machine()
    digests = {name: _run(name) for name in CURRICULA}
    if os.environ.get("HACL_RECORD_REFERENCE"):
        REFERENCE.write_text(json.dumps(recorded | {machine: digests}, indent=2) + "\n")
    if machine not in recorded and not os.environ.get("HACL_RECORD_REFERENCE"):
        pytest.skip(f"no reference recorded for {machine}")
    assert digests == json.loads(REFERENCE.read_text())[machine]
