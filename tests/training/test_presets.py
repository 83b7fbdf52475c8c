"""Presets: a recipe at a size (the paper's setup; the fast recipe at 2-core and at GPU size), and a command-line
field always wins."""

import dataclasses
import typing

import numpy as np
import pytest
import torch

from hacl.cli import _parse
from hacl.curricula.grid import CommandGrid, GridConfig
from hacl.errors import HaclError
from hacl.training.config import PRESETS, PresetName, TrainConfig, apply_preset, default_preset
from hacl.training.trainer import Trainer, rsl_rl_config


def test_paper_is_the_papers_setup_and_cpu_adds_the_recipe_at_two_core_size():
    paper = apply_preset(TrainConfig(), "paper")
    assert paper == dataclasses.replace(TrainConfig(), preset="paper")
    cpu = apply_preset(TrainConfig(), "cpu")
    assert cpu.preset == "cpu" and cpu.env.num_envs == 1024 and cpu.policy.hidden_dims == (256, 128, 64)
    assert cpu.env.heading_gain == 1.0 and TrainConfig().env.heading_gain == 0.0
    assert cpu.env.rewards.tracking_progress is None and TrainConfig().env.rewards.tracking_progress == 0.0
    assert (cpu.student.dagger_interval, cpu.student.dagger_start) == (5, 300)
    assert TrainConfig().student.dagger_interval == 0
    assert cpu.damping_warmup_iterations == 400 and TrainConfig().damping_warmup_iterations == 0
    assert (
        cpu.grid.reverse_vx_limit == 1.0 and cpu.grid.limits == (7.0, 1.0, 2.0) and TrainConfig().grid == GridConfig()
    )
    np.testing.assert_allclose(CommandGrid(cpu.grid).cell_width, CommandGrid().cell_width)  # the paper's cells
    with pytest.raises(HaclError, match="unknown preset 'tpu'"):
        apply_preset(TrainConfig(), "tpu")
    assert set(typing.get_args(PresetName)) == set(PRESETS)


def test_gpu_is_the_cpu_recipe_at_the_papers_size_on_cuda(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    on_a_laptop = apply_preset(TrainConfig(), "gpu")  # a GPU run's config reads anywhere (its folder evaluates) ...
    with pytest.raises(HaclError, match="device 'cuda' is not available here"):
        Trainer(on_a_laptop)  # ... but a machine without CUDA cannot train it, and is told so
    with pytest.raises(HaclError, match="unknown device 'tpu'"):
        TrainConfig(device="tpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    gpu, cpu = apply_preset(TrainConfig(), "gpu"), apply_preset(TrainConfig(), "cpu")
    assert (gpu.env.num_envs, gpu.policy.hidden_dims) == (TrainConfig().env.num_envs, TrainConfig().policy.hidden_dims)
    assert (gpu.device, gpu.env.backend) == ("cuda", "warp")
    sized = dataclasses.replace(
        gpu,
        env=dataclasses.replace(gpu.env, num_envs=1024, backend="cpu"),
        policy=cpu.policy,
        device="cpu",
        preset="cpu",
    )
    assert sized == cpu  # the same recipe: only the size and the devices differ
    assert default_preset() == "gpu"
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert default_preset() == "cpu"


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


def test_cpu_motors_is_the_cpu_recipe_within_the_motors_torque_speed_lines():
    motors, cpu = apply_preset(TrainConfig(), "cpu-motors"), apply_preset(TrainConfig(), "cpu")
    assert motors.env.motor.envelope == "dc" and cpu.env.motor.envelope == "clip"
    assert motors.env.randomization.joint_friction == (0.9, 1.1) and cpu.env.randomization.joint_friction is None
    same_env = dataclasses.replace(motors.env, motor=cpu.env.motor, randomization=cpu.env.randomization)
    assert dataclasses.replace(motors, env=same_env, preset="cpu") == cpu  # nothing else differs
