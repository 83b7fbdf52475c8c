"""Control steps/s of the full env next to raw stepping of the same model by the same backend, in one run.

The full env: 4096 envs, random actions, resets, domain randomisation and pushes on, a curriculum
drawing commands. The raw stepping: the same compiled model and solver settings, the same random joint
targets, ``decimation`` physics steps and nothing else (``mujoco.batch.Batch.step``; on the warp backend
``WarpPhysics.advance``: on a GPU no host copies). The ratio is the share of the engine's own speed the
env keeps. Then the ms per control step of each part of the env, and (cpu backend) what the solver
settings cost.

    python benchmarks/env_throughput.py                                   # the figures in the README
    python benchmarks/env_throughput.py --quick                           # 256 envs, a smoke run
    python benchmarks/env_throughput.py --backend warp --envs 1024 4096 8192   # on a GPU
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import numpy as np

from hacl.curricula import make_curriculum
from hacl.envs.config import EnvConfig, SolverConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.model import build_model
from hacl.envs.physics import make_physics
from hacl.robots import NUM_JOINTS


def raw_steps_per_second(config: EnvConfig, steps: int) -> float:
    """Control steps/s of bare stepping (``decimation`` physics steps) on the env's model, solver and env count."""
    model, robot, _ = build_model(config)
    physics = make_physics(config.backend, model, config.num_envs, config.solver.nthread, config.warp_device)
    physics.reset(np.arange(config.num_envs), keyframe=0)
    advance = getattr(physics, "advance", physics.step)  # warp: the device steps without host copies
    ctrl = physics.bind("ctrl")
    rng = np.random.default_rng(0)
    targets = robot.default_pose + robot.action_scale * rng.uniform(-1, 1, (steps + 5, config.num_envs, NUM_JOINTS))
    for k in range(5):
        ctrl[:] = targets[k]
        physics.step(config.decimation)
    start = time.perf_counter()
    for k in range(steps):
        ctrl[:] = targets[5 + k]  # on a GPU only the first reaches the device: the figure is the engine's speed
        advance(config.decimation)
    return steps * config.num_envs / (time.perf_counter() - start)


def env_steps_per_second(config: EnvConfig, steps: int) -> tuple[float, dict[str, float]]:
    env = LocomotionEnv(config, make_curriculum("hacl", seed=0))
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps + 5, config.num_envs, NUM_JOINTS))
    for k in range(5):
        env.step(actions[k])
    env.timings.clear()
    start = time.perf_counter()
    for k in range(steps):
        env.step(actions[5 + k])
    elapsed = time.perf_counter() - start
    parts = {name: 1000 * seconds / steps for name, seconds in env.timings.items()}
    parts["other"] = 1000 * elapsed / steps - sum(parts.values())
    return steps * config.num_envs / elapsed, parts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[4096])
    parser.add_argument("--steps", type=int, default=30, help="timed control steps")
    parser.add_argument("--backend", choices=("cpu", "warp"), default="cpu")
    parser.add_argument("--warp-device", default=None, help="warp backend: cuda, cpu (default: a GPU if any)")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.envs, args.steps = [256], 5
    for num_envs in args.envs:
        config = EnvConfig(num_envs=num_envs, backend=args.backend, warp_device=args.warp_device)
        print(f"mujoco {mujoco.__version__}, {args.backend} backend; {num_envs} envs, {args.steps} control steps")
        raw = raw_steps_per_second(config, args.steps)
        full, parts = env_steps_per_second(config, args.steps)
        print(f"raw stepping: {raw:,.0f} control steps/s ({config.decimation * raw:,.0f} physics steps/s)")
        print(f"full env:     {full:,.0f} control steps/s  -> ratio env / raw = {full / raw:.2f}")
        print("ms per control step: " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
    if args.backend != "cpu":
        return
    print("\nsolver settings (raw Batch, same random targets), relative to the default:")
    variants = {
        "default (pyramidal, 100 it, 50 ls, frictionloss)": SolverConfig(),
        "elliptic cone": SolverConfig(cone="elliptic"),
        "20 it, 10 ls": SolverConfig(iterations=20, ls_iterations=10),
        "joint frictionloss off": SolverConfig(joint_frictionloss=False),
        "1 thread": SolverConfig(nthread=1),
    }
    base = None
    for label, solver in variants.items():
        speed = raw_steps_per_second(dataclasses.replace(config, solver=solver), args.steps)
        base = base or speed
        print(f"  {label:50s} {speed:9,.0f} control steps/s  x{speed / base:.2f}")


if __name__ == "__main__":
    main()
