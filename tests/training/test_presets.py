"""Presets: the paper's setup by default, the cpu recipe on top, and a command-line field always wins."""

import numpy as np
import pytest

from hacl.cli import _parse
from hacl.curricula.grid import CommandGrid, GridConfig
from hacl.errors import HaclError
from hacl.training.config import TrainConfig, apply_preset
from hacl.training.trainer import rsl_rl_config


def test_default_is_the_paper_setup_and_cpu_adds_the_recipe():
    assert apply_preset(TrainConfig(), "default") == TrainConfig()
    cpu = apply_preset(TrainConfig(), "cpu")
    assert cpu.env.num_envs == 1024 and cpu.policy.hidden_dims == (256, 128, 64)
    assert cpu.env.heading_gain == 1.0 and TrainConfig().env.heading_gain == 0.0
    assert cpu.env.rewards.tracking_progress is None and TrainConfig().env.rewards.tracking_progress == 0.0
    assert (cpu.student.dagger_interval, cpu.student.dagger_start) == (5, 300)
    assert TrainConfig().student.dagger_interval == 0
    assert cpu.damping_warmup_iterations == 400 and TrainConfig().damping_warmup_iterations == 0
    assert (
        cpu.grid.reverse_vx_limit == 1.0 and cpu.grid.limits == (7.0, 1.0, 2.0) and TrainConfig().grid == GridConfig()
    )
    np.testing.assert_allclose(CommandGrid(cpu.grid).cell_width, CommandGrid().cell_width)  # the paper's cells
    with pytest.raises(HaclError, match="unknown preset 'gpu'"):
        apply_preset(TrainConfig(), "gpu")


def test_a_command_line_field_wins_over_the_preset():
    config = _parse(TrainConfig, ["--env.heading-gain", "0"], apply_preset(TrainConfig(), "cpu"), "hacl train")
    assert config.env.heading_gain == 0.0 and config.env.num_envs == 1024


def test_the_initial_action_noise_is_the_robots_unless_the_command_line_sets_it():
    def init_std(*args):
        config = _parse(TrainConfig, list(args), apply_preset(TrainConfig(), "cpu"), "hacl train")
        return rsl_rl_config(config)["actor"]["distribution_cfg"]["init_std"]

    assert init_std() == 1.0 and init_std("--env.robot", "go2") == 1.0
    assert init_std("--env.robot", "mini_cheetah") == 0.5
    assert init_std("--env.robot", "mini_cheetah", "--policy.init-std", "0.8") == 0.8
    with pytest.raises(HaclError, match=r"policy\.init_std must be positive"):
        init_std("--policy.init-std", "0")
