"""Presets: a recipe at a size (the paper's setup; the fast recipe at 2-core and at GPU size), and a command-line
field always wins."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from hacl.cli import _parse
from hacl.curricula.grid import CommandGrid
from hacl.errors import HaclError
from hacl.serialization import plain
from hacl.training.config import PRESETS, TrainConfig, apply_preset, default_preset
from hacl.training.trainer import Trainer, rsl_rl_config


def _options(config: TrainConfig) -> dict[str, object]:
    """A config's options as dotted names (``env.heading_gain``) and their plain values."""

    def flat(data: dict, prefix: str = "") -> dict[str, object]:
        out: dict[str, object] = {}
        for key, value in data.items():
            out |= flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key: value}
        return out

    return flat(plain(config))


@pytest.mark.parametrize("preset", [p for p in PRESETS if p != "paper"])
def test_every_option_a_preset_changes_from_the_papers_setup_is_documented(preset):
    paper, preset_config = _options(apply_preset(TrainConfig(), "paper")), _options(apply_preset(TrainConfig(), preset))
    changed = {k for k in paper if paper[k] != preset_config[k]} - {"preset"}
    assert changed  # a preset that changes nothing would be the paper's under another name
    text = (Path(__file__).parents[2] / "docs" / "training.md").read_text()
    assert not {k for k in changed if f"`{k}" not in text}, "a preset option docs/training.md does not name"


def test_the_paper_preset_is_the_papers_setup_and_the_cpu_one_keeps_its_cells():
    paper = apply_preset(TrainConfig(), "paper")
    assert paper == dataclasses.replace(TrainConfig(), preset="paper")
    assert (paper.env.num_envs, paper.policy.hidden_dims, paper.grid.limits) == (4096, (512, 256, 128), (7, 1, 4))
    cpu = apply_preset(TrainConfig(), "cpu")
    np.testing.assert_allclose(CommandGrid(cpu.grid).cell_width, CommandGrid().cell_width)  # a smaller box
    with pytest.raises(HaclError, match="unknown preset 'tpu'"):
        apply_preset(TrainConfig(), "tpu")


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
    assert motors.env.randomization.joint_armature == (1.0, 1.05) and cpu.env.randomization.joint_armature is None
    same_env = dataclasses.replace(motors.env, motor=cpu.env.motor, randomization=cpu.env.randomization)
    assert dataclasses.replace(motors, env=same_env, preset="cpu") == cpu  # nothing else differs
