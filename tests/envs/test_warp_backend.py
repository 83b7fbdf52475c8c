"""The warp backend (MuJoCo Warp on Warp's CPU device) against the default one: same env code, same actions.

Warp computes in float32, MuJoCo's C engine in float64, so trajectories drift apart slowly; the tolerances
below are ~5x what was measured over 200 control steps (docs/environment.md). The first run compiles
Warp's kernels (~70 s on 2 cores, then cached in ~/.cache/warp).
"""

import dataclasses
import os

import numpy as np
import pytest

from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.terrains import TerrainConfig

pytest.importorskip("mujoco_warp")

STEPS = 200
DEVICE = os.environ.get("HACL_WARP_DEVICE", "cpu")  # benchmarks/gpu_check.sh sets cuda


def _run_both(config):
    envs = {b: LocomotionEnv(dataclasses.replace(config, backend=b, warp_device=DEVICE)) for b in ("cpu", "warp")}
    worst = {"qpos": 0.0, "rewards": 0.0}
    for k in range(STEPS):
        actions = np.tile(0.3 * np.sin(0.1 * k + np.arange(12)), (config.num_envs, 1))
        cpu, warp = (envs[b].step(actions) for b in ("cpu", "warp"))
        assert np.array_equal(cpu.dones, warp.dones), f"step {k}: terminations differ"
        worst["rewards"] = max(worst["rewards"], float(np.abs(cpu.rewards - warp.rewards).max()))
        worst["qpos"] = max(worst["qpos"], float(np.abs(envs["cpu"].qpos - envs["warp"].qpos).max()))
    return worst


def test_flat_ground_with_domain_randomisation_matches_the_cpu_backend():
    worst = _run_both(EnvConfig(num_envs=4, stagger_episodes=False, seed=3))
    assert worst["qpos"] < 1e-3 and worst["rewards"] < 1e-4, worst  # measured 2.0e-4 and 2.2e-6


def test_heightfields_slopes_and_parked_terrains_match_the_cpu_backend():
    terrain = TerrainConfig(kinds=("rough", "flat", "stones", "slope15"))
    worst = _run_both(EnvConfig(num_envs=4, stagger_episodes=False, seed=3, terrain=terrain))
    assert worst["qpos"] < 4e-2 and worst["rewards"] < 2e-3, worst  # measured 7.6e-3 and 2.7e-4


def test_hacl_train_runs_on_the_warp_backend(tmp_path):
    from hacl.cli import main

    args = ["train", "--preset", "cpu", "--env.backend", "warp", "--env.warp-device", "cpu", "--env.num-envs", "16"]
    args += ["--iterations", "2", "--log-dir", str(tmp_path), "--run-name", "warp"]
    assert main(args) == 0
    assert (tmp_path / "warp" / "checkpoints" / "last.pt").exists()
