"""HACL inside mjlab's Go1 velocity task, on Warp's CPU device (runs where mjlab is installed: .ci/run's mjlab venv)."""

import dataclasses
from collections import Counter

import numpy as np
import pytest
import torch

mjlab = pytest.importorskip("mjlab")

from mjlab.envs import ManagerBasedRlEnv  # noqa: E402
from mjlab.scripts.train import TrainConfig, launch_training  # noqa: E402
from mjlab.tasks.registry import list_tasks, load_rl_cfg  # noqa: E402

from hacl.integrations.mjlab import TASKS, CurriculumRunner, curriculum_terms, go1_flat_env_cfg  # noqa: E402

pytestmark = pytest.mark.integration


def _small_cfg(curriculum="hacl"):
    cfg = go1_flat_env_cfg(curriculum)
    cfg.scene.num_envs = 4
    cfg.episode_length_s = 2.0
    cfg.commands["twist"].resampling_time_range = (0.6, 1.2)  # segments end often: many events
    return cfg


def test_the_tasks_are_registered_through_the_entry_point():
    assert set(TASKS.values()) <= set(list_tasks())


def test_every_command_comes_from_the_sampler_and_every_segment_reaches_it_once():
    env = ManagerBasedRlEnv(_small_cfg(), device="cpu")
    term = curriculum_terms(env)["twist"]
    sampler = term.sampler
    drawn, events = [], []
    sample, update = sampler.sample, sampler.update

    def recording_sample(env_ids):
        bins, commands = sample(env_ids)
        low, high = sampler.grid.box_low(sampler.half_width), sampler.half_width
        assert np.all(commands >= low - 1e-5) and np.all(commands <= high + 1e-5)  # inside the active box
        drawn.extend(zip(bins.tolist(), map(tuple, commands.tolist()), strict=True))
        return bins, commands

    def recording_update(bins, r_lin, r_ang, commands=None):
        events.extend(zip(np.asarray(bins).tolist(), map(tuple, np.asarray(commands).tolist()), strict=True))
        assert np.all((np.asarray(r_lin) >= 0) & (np.asarray(r_lin) <= 1))
        assert np.all((np.asarray(r_ang) >= 0) & (np.asarray(r_ang) <= 1))
        update(bins, r_lin, r_ang, commands=commands)

    sampler.sample, sampler.update = recording_sample, recording_update
    env.reset()
    finished = 0
    generator = torch.Generator().manual_seed(0)
    for _ in range(250):
        actions = 0.5 * torch.randn(env.num_envs, env.action_manager.total_action_dim, generator=generator)
        _, _, terminated, timed_out, _ = env.step(actions)
        finished += int((terminated | timed_out).sum())
        np.testing.assert_allclose(term.command.numpy(), term.sampled.numpy())  # the policy sees the draw
    assert finished >= 4 and len(events) >= finished  # every finished episode (and resample) was reported
    counts = Counter(drawn)
    assert all(counts[event] >= n for event, n in Counter(events).items())  # each event is a draw, once
    assert sampler.num_episodes == len(events)
    env.close()


def test_a_short_mjlab_ppo_run_trains_saves_and_restores_the_sampler(tmp_path):
    agent = dataclasses.replace(
        load_rl_cfg(TASKS["hacl"]), max_iterations=3, num_steps_per_env=24, save_interval=1, logger="tensorboard"
    )
    args = TrainConfig(env=_small_cfg(), agent=agent, log_root=str(tmp_path), gpu_ids=None)
    launch_training(TASKS["hacl"], args)
    checkpoints = sorted(tmp_path.rglob("model_*.pt"))
    assert checkpoints, "the run saved no checkpoint"
    saved = torch.load(checkpoints[-1], weights_only=False)["infos"]["curricula"]["twist"]
    assert saved["name"] == "hacl" and saved["counters"][1] > 0  # the sampler had seen episodes

    env = ManagerBasedRlEnv(_small_cfg(), device="cpu")
    from mjlab.rl import RslRlVecEnvWrapper

    runner = CurriculumRunner(RslRlVecEnvWrapper(env), dataclasses.asdict(agent), str(tmp_path / "again"), "cpu")
    runner.load(str(checkpoints[-1]))
    restored = curriculum_terms(env)["twist"].sampler.state_dict()
    assert restored["counters"] == saved["counters"]
    env.close()


def test_every_mjlab_internal_the_integration_lists_is_there():
    import inspect
    from importlib.metadata import version
    from pathlib import Path

    from mjlab.managers.command_manager import CommandManager
    from mjlab.tasks.velocity.mdp import UniformVelocityCommand

    from hacl.integrations.mjlab import MJLAB_INTERNALS

    pinned = Path(__file__).parents[2] / "requirements-mjlab.txt"
    pins = dict(line.split("==") for line in pinned.read_text().splitlines() if "==" in line and line[0] != "#")
    assert version("mjlab") == pins["mjlab"], "re-check hacl/integrations/mjlab.py's list, then the pin"
    classes = {"UniformVelocityCommand": UniformVelocityCommand, "ManagerBasedRlEnv": ManagerBasedRlEnv}
    classes["CommandManager"] = CommandManager
    for name, members in MJLAB_INTERNALS.items():
        source = "".join(
            inspect.getsource(c) for c in inspect.getmro(classes[name]) if c.__module__.startswith("mjlab")
        )
        for member in members:
            assert hasattr(classes[name], member) or f"self.{member}" in source, f"{name}.{member}"


def test_an_unknown_sampler_option_is_one_line_naming_it():
    from hacl.errors import HaclError

    cfg = _small_cfg()
    cfg.commands["twist"].curriculum_options = {"no_such_option": 1}
    with pytest.raises(HaclError, match="has no option 'no_such_option'"):
        ManagerBasedRlEnv(cfg, device="cpu")


def test_an_installed_plugin_curriculum_is_a_task_of_its_own(tmp_path):
    from tests.plugin_package import plugin_site, run_with

    code = (
        "from mjlab.envs import ManagerBasedRlEnv; from mjlab.tasks.registry import list_tasks;"
        "from hacl.integrations.mjlab import TASKS, curriculum_terms, go1_flat_env_cfg;"
        "cfg = go1_flat_env_cfg('full_box'); cfg.scene.num_envs = 2;"
        "term = curriculum_terms(ManagerBasedRlEnv(cfg, device='cpu'))['twist'];"
        "print(TASKS['full_box'] in list_tasks(), TASKS['full_box'], term.sampler.name)"
    )
    done = run_with(plugin_site(tmp_path / "site"), "-c", code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-3:] == ["True", "Mjlab-Velocity-Flat-Unitree-Go1-FullBox", "full_box"]
