"""Configs to plain data and back: ``build_config`` is ``plain``'s inverse for every config of the package, and
plain data a config cannot hold is one line naming the field."""

import dataclasses
import json
from pathlib import Path

import pytest
import yaml

from hacl.curricula import CURRICULA, make_curriculum
from hacl.curricula.base import curriculum_config
from hacl.errors import HaclError
from hacl.evaluation.evaluate import EvalConfig
from hacl.experiments.definitions import EXPERIMENTS, SCALES, trials
from hacl.experiments.trial import Trial
from hacl.serialization import build_config, plain
from hacl.training.config import PRESETS, TrainConfig, apply_preset


def _round_trip(config):
    """Through YAML text, as a run folder stores it."""
    return build_config(type(config), yaml.safe_load(yaml.safe_dump(plain(config))), "a config")


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_and_every_curriculum_reads_back_as_itself(preset):
    config = apply_preset(TrainConfig(), preset)
    assert _round_trip(config) == config
    for name in CURRICULA:
        curriculum = curriculum_config(name)
        assert _round_trip(curriculum) == curriculum  # its type included: the name picks it from the union


def test_every_experiments_trial_reads_back_as_itself(tmp_path):
    for scale in SCALES:
        for name in EXPERIMENTS:
            for trial in trials(name, scale, tmp_path, runs=tmp_path / "pool"):
                back = Trial.from_plain(json.loads(json.dumps(trial.to_plain())))  # as a worker process gets it
                assert back == trial and back.name == trial.name
                assert isinstance(back.train.log_dir, Path) and isinstance(back.train.grid.bins, tuple)
    assert _round_trip(EvalConfig()) == EvalConfig()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"iterations": "many"}, "a config.iterations must be an int, got 'many'"),
        ({"iterations": True}, "a config.iterations must be an int, got True"),
        ({"preset": "tpu"}, "a config.preset must be one of 'cpu', 'cpu-motors', 'gpu', 'paper', got 'tpu'"),
        ({"env": {"backend": "opencl"}}, "a config.env.backend must be one of 'cpu', 'warp', got 'opencl'"),
        ({"env": {"joint_damping": "stiff"}}, "a config.env.joint_damping must be a number or 'model', got 'stiff'"),
        ({"env": {"solver": {"cone": "round"}}}, "cone must be one of 'pyramidal', 'elliptic'"),
        ({"env": {"motor": {"envelope": "ac"}}}, "envelope must be one of 'clip', 'dc'"),
        ({"grid": {"bins": [20, 10]}}, "a config.grid.bins needs 3 values, got 2"),
        ({"grid": {"bins": 20}}, "a config.grid.bins must be a list, got 20"),
        ({"grid": "paper"}, "a config.grid must be a mapping of options, got 'paper'"),
        ({"curriculum": {"name": "hcal"}}, "a config.curriculum: unknown curriculum 'hcal'"),
        ({"curriculum": {"kappa": 0.2}}, "a config.curriculum: unknown curriculum None"),
        ({"curriculum": {"name": "hacl", "ranking": "best"}}, "ranking must be one of 'spread', 'absolute'"),
        ({"curriculum": {"name": "hacl", "weight_rule": "greedy"}}, "weight_rule must be one of 'leaky'"),
        ({"curriculum": {"name": "hacl", "compare_predictor": "tcn"}}, "compare_predictor must be one of 'rnn'"),
        ({"curriculum": {"name": "grid_adaptive", "initial_cells": "all"}}, "initial_cells must be one of"),
        ({"curriculum": {"name": "fixed_schedule", "grow_axes": ["vx", "vz"]}}, r"grow_axes\[1\] must be one of"),
        ({"curriculum": {"name": "hacl", "expansion": {"judged_on": "middle"}}}, "judged_on must be one of"),
    ],
)
def test_plain_data_a_config_cannot_hold_is_one_line_naming_the_field(data, message):
    with pytest.raises(HaclError, match=message) as info:
        build_config(TrainConfig, data, "a config")
    assert "\n" not in str(info.value)


def test_a_curriculum_given_as_its_config_and_options_is_read_as_plain_data_is():
    config = curriculum_config("hacl", predictor="lstm")
    sampler = make_curriculum("hacl", config=config, kappa=0.1)
    assert sampler.config == dataclasses.replace(config, kappa=0.1)
    with pytest.raises(HaclError, match=r"curriculum 'hacl'\.ranking must be one of"):
        make_curriculum("hacl", config=config, ranking="best")
