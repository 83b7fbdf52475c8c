"""Control steps/s of the full env next to raw ``mujoco.batch.Batch`` stepping of the same model, in one run.

The full env: 4096 envs, random actions, resets, domain randomisation and pushes on, a curriculum
drawing commands. The raw batch: the same compiled model and solver settings, the same random joint
targets, ``step(nstep=decimation)`` and nothing else. The ratio is the share of MuJoCo's own speed the
env keeps. Then the ms per control step of each part of the env, and what the solver settings cost.

    python benchmarks/env_throughput.py            # the figures recorded in the README
    python benchmarks/env_throughput.py --quick    # 256 envs, a smoke run
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import mujoco.batch
import numpy as np

from hacl.curricula import make_curriculum
from hacl.envs.config import EnvConfig, SolverConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.model import build_model
from hacl.robots import NUM_JOINTS


def raw_steps_per_second(config: EnvConfig, steps: int) -> float:
    """Control steps/s of bare ``Batch.step(nstep=decimation)`` on the env's model, solver and env count."""
    model, robot, _ = build_model(config)
    batch = mujoco.batch.Batch(model, config.num_envs, nthread=config.solver.nthread, persistent=True)
    batch.reset(None, keyframe=0)
    ctrl = batch.bind("ctrl")
    rng = np.random.default_rng(0)
    targets = robot.default_pose + robot.action_scale * rng.uniform(-1, 1, (steps + 5, config.num_envs, NUM_JOINTS))
    for k in range(5):
        ctrl[:] = targets[k]
        batch.step(nstep=config.decimation)
    start = time.perf_counter()
    for k in range(steps):
        ctrl[:] = targets[5 + k]
        batch.step(nstep=config.decimation)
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
    parser.add_argument("--envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=30, help="timed control steps")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.envs, args.steps = 256, 5
    config = EnvConfig(num_envs=args.envs)
    print(f"mujoco {mujoco.__version__}; {args.envs} envs, {args.steps} control steps of 4 x 5 ms; Go1, flat")
    raw = raw_steps_per_second(config, args.steps)
    full, parts = env_steps_per_second(config, args.steps)
    print(f"raw Batch: {raw:,.0f} control steps/s ({4 * raw:,.0f} physics steps/s)")
    print(f"full env:  {full:,.0f} control steps/s  -> ratio env / raw = {full / raw:.2f}")
    print("ms per control step: " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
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
