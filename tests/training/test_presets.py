"""Presets: the paper's setup by default, the cpu recipe on top, and a command-line field always wins."""

import pytest

from hacl.cli import _parse
from hacl.errors import HaclError
from hacl.training.config import TrainConfig, apply_preset


def test_default_is_the_paper_setup_and_cpu_adds_the_recipe():
    assert apply_preset(TrainConfig(), "default") == TrainConfig()
    cpu = apply_preset(TrainConfig(), "cpu")
    assert cpu.env.num_envs == 1024 and cpu.policy.hidden_dims == (256, 128, 64)
    assert cpu.env.heading_gain == 0.5 and TrainConfig().env.heading_gain == 0.0
    with pytest.raises(HaclError, match="unknown preset 'gpu'"):
        apply_preset(TrainConfig(), "gpu")


def test_a_command_line_field_wins_over_the_preset():
    config = _parse(TrainConfig, ["--env.heading-gain", "0"], apply_preset(TrainConfig(), "cpu"), "hacl train")
    assert config.env.heading_gain == 0.0 and config.env.num_envs == 1024
