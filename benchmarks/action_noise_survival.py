"""How many robots a fresh policy's action noise ends, per robot and noise level (docs/environment.md's table).

A PPO policy starts as Gaussian actions of std ``init_std`` around zero; a robot that falls under that noise
teaches PPO that ending the episode at once is the best it can do. Each row: 128 envs, DR on, 2 s of
Gaussian actions (hips optionally scaled, as rapid-locomotion-rl's ``hip_scale_reduction``), the share of envs
that ended, the median time of the first end and what ended them.

    python benchmarks/action_noise_survival.py
    python benchmarks/action_noise_survival.py --robots mini_cheetah --stds 1.0 0.75 --hip-factors 1.0 0.5
"""

from __future__ import annotations

import argparse

import numpy as np

from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.robots import JOINTS_PER_LEG, LEGS, ROBOTS

ENDING_TERMS = ("fell", "tipped", "blown_up", "nan_actions")


def survival(robot: str, std: float, hip_factor: float, num_envs: int, seconds: float) -> tuple[float, float, dict]:
    """(share of envs that ended, median seconds to their first end, ends per termination term)."""
    env = LocomotionEnv(EnvConfig(robot=robot, num_envs=num_envs, stagger_episodes=False))
    scale = np.tile([hip_factor] + [1.0] * (len(JOINTS_PER_LEG) - 1), len(LEGS))
    rng = np.random.default_rng(0)
    first_end = np.full(num_envs, np.inf)
    causes = dict.fromkeys(ENDING_TERMS, 0)
    for step in range(round(seconds / env.dt)):
        result = env.step(rng.normal(0.0, std, (num_envs, len(scale))) * scale)
        first_end[result.dones & np.isinf(first_end)] = (step + 1) * env.dt
        for term in ENDING_TERMS:
            causes[term] += int(result.log[f"env/{term}"])
    ended = np.isfinite(first_end)
    return float(ended.mean()), float(np.median(first_end[ended])) if ended.any() else float("nan"), causes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=sorted(ROBOTS))
    parser.add_argument("--stds", type=float, nargs="+", default=[1.0, 0.75, 0.5, 0.25])
    parser.add_argument("--hip-factors", type=float, nargs="+", default=[1.0])
    parser.add_argument("--envs", type=int, default=128)
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    print(f"{args.envs} envs, DR on, {args.seconds:g} s of Gaussian actions")
    print("| robot | action std | hips x | ended | median time to end (s) | ends by term |")
    print("| --- | --- | --- | --- | --- | --- |")
    for robot in args.robots:
        for std in args.stds:
            for hip in args.hip_factors:
                share, median, causes = survival(robot, std, hip, args.envs, args.seconds)
                terms = ", ".join(f"{k} {v}" for k, v in causes.items() if v) or "-"
                print(f"| {robot} | {std:g} | {hip:g} | {100 * share:.0f} % | {median:.2f} | {terms} |", flush=True)


if __name__ == "__main__":
    main()
