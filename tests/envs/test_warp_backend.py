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
pytestmark = pytest.mark.integration  # compiles Warp's kernels and steps both backends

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


def test_the_motor_recipe_matches_the_cpu_backend():
    """The DC line, and the joint friction and armature drawn per env: per-env model fields on both engines."""
    from hacl.envs.motors import MotorConfig
    from hacl.envs.randomization import RandomizationConfig

    joints = RandomizationConfig(joint_friction=(0.9, 1.1), joint_armature=(1.0, 1.05))
    config = EnvConfig(num_envs=4, stagger_episodes=False, seed=3, motor=MotorConfig(envelope="dc"))
    worst = _run_both(dataclasses.replace(config, randomization=joints))
    assert worst["qpos"] < 1.5e-2 and worst["rewards"] < 2e-3, worst  # measured 3.1e-3 and 3.4e-4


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


def test_host_mirrors_of_the_gpu_path_step_like_views():
    """On a GPU the env's arrays are host copies synced around each call; on Warp's CPU device they can be made
    so too (mirror=True), and must then give exactly what the views give."""
    from hacl.envs.model import build_model
    from hacl.envs.warp_physics import WarpPhysics

    model, robot, _ = build_model(EnvConfig(terrain=TerrainConfig(kinds=("flat", "rough"))))
    runs = []
    for mirror in (False, True):
        physics = WarpPhysics(model, 2, "cpu", mirror=mirror)
        physics.reset(np.arange(2), keyframe=0)
        mass, geom_pos = physics.expand("body_mass"), physics.expand("geom_pos")
        mass[1] *= 1.5
        geom_pos[0, -1, 2] -= 100.0  # park the last terrain of env 0
        physics.set_const()
        ctrl, qpos = physics.bind("ctrl"), physics.bind("qpos")
        for k in range(20):
            ctrl[:] = robot.default_pose + 0.2 * np.sin(0.3 * k + np.arange(12))
            physics.step(4)
        physics.reset(np.array([1]), keyframe=0)
        runs.append(qpos.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_allclose(runs[0][1], model.key_qpos[0], atol=1e-6)  # env 1 back at the keyframe


def test_the_mujoco_pair_known_not_to_work_is_refused_in_one_line():
    from hacl.envs.warp_physics import check_versions
    from hacl.errors import HaclError

    check_versions("4.1.0", "4.0.0")  # the tested pair
    check_versions("4.2.0", "4.2.0")
    with pytest.raises(HaclError, match=r"mujoco 4\.2\.0 does not work with mujoco-warp 4\.0\.0") as refused:
        check_versions("4.2.0", "4.0.0")
    assert "\n" not in str(refused.value)
