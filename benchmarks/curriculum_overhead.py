"""Per-iteration cost of every curriculum next to one rsl-rl PPO update, measured side by side in one run.

One PPO iteration of the paper's setup collects ``envs x steps`` transitions (4096 x 24) and updates an
actor-critic MLP 512-256-128 for 5 epochs x 4 minibatches. In the same iteration the curriculum samples
commands for the envs that reset and takes the finished episodes as events (sample + update + predictor
training). Two event loads are timed: every env finishing an episode in the iteration (the worst case,
early in training) and the steady state of 20 s episodes (envs x steps / 1000 control steps per
episode). Curricula are warmed up on the surrogate test bed first so that their state is realistic.

    python benchmarks/curriculum_overhead.py            # the figures recorded in the README
    python benchmarks/curriculum_overhead.py --quick    # a fast smoke run
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from rsl_rl.storage import RolloutStorage
from tensordict import TensorDict

from hacl.curricula import CommandGrid, make_curriculum
from hacl.curricula.base import parse_sampler
from hacl.curricula.predictors import PREDICTORS
from hacl.curricula.testbed import SurrogateLearner
from hacl.experiments.surrogate import DEFAULT_SAMPLERS

BASELINES = tuple(written for written in DEFAULT_SAMPLERS if not written.startswith("hacl"))
SAMPLERS = BASELINES + tuple(f"hacl:predictor={kind}" for kind in PREDICTORS)
POLICY_OBS, CRITIC_OBS, ACTIONS = 48, 65, 12


def ppo_update_seconds(num_envs: int, steps: int, hidden: tuple[int, ...], repeats: int) -> float:
    """Median wall time of ``PPO.update()`` over a filled rollout storage (rsl-rl defaults of the paper)."""
    obs = TensorDict(
        {"policy": torch.randn(num_envs, POLICY_OBS), "critic": torch.randn(num_envs, CRITIC_OBS)},
        batch_size=[num_envs],
    )
    groups = {"actor": ["policy"], "critic": ["critic"]}
    actor = MLPModel(
        obs,
        groups,
        "actor",
        ACTIONS,
        hidden_dims=hidden,
        activation="elu",
        distribution_cfg={"class_name": "GaussianDistribution", "init_std": 1.0},
    )
    critic = MLPModel(obs, groups, "critic", 1, hidden_dims=hidden, activation="elu")
    storage = RolloutStorage("rl", num_envs, steps, obs, [ACTIONS])
    ppo = PPO(actor, critic, storage, num_learning_epochs=5, num_mini_batches=4, learning_rate=1e-3)
    times = []
    for _ in range(repeats):
        with torch.inference_mode():
            for _ in range(steps):
                ppo.act(obs)
                ppo.process_env_step(obs, torch.randn(num_envs), torch.zeros(num_envs, dtype=torch.long), {})
            ppo.compute_returns(obs)
        start = time.perf_counter()
        ppo.update()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def curriculum_seconds(written: str, num_envs: int, events: int, iterations: int) -> float:
    """Mean (amortised) wall time of one iteration's ``sample(events)`` + ``update(events)``, after a warm-up.

    The mean, not the median: a sampler that does heavy work every few iterations (ALP-GMM's refits)
    must pay for it here.
    """
    grid = CommandGrid()
    name, options = parse_sampler(written)
    curriculum = make_curriculum(name, grid=grid, seed=0, **options)
    learner = SurrogateLearner(grid, seed=0)
    for _ in range(5):  # warm-up: a realistic state (weights, fitted GMMs, trained predictor)
        bins, _ = curriculum.sample(num_envs)
        curriculum.update(bins, *learner.run_episodes(bins))
    times = []
    for _ in range(iterations):
        bins, _ = curriculum.sample(num_envs)
        r_lin, r_ang = learner.run_episodes(bins)
        start = time.perf_counter()
        curriculum.sample(events)
        curriculum.update(bins[:events], r_lin[:events], r_ang[:events])
        times.append(time.perf_counter() - start)
    return float(np.mean(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=24)
    parser.add_argument("--iterations", type=int, default=20, help="timed curriculum iterations per sampler")
    parser.add_argument("--ppo-repeats", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="256 envs, 2 iterations, 1 PPO repeat")
    args = parser.parse_args()
    if args.quick:
        args.envs, args.iterations, args.ppo_repeats = 256, 2, 1
    steady = max(1, round(args.envs * args.steps / 1000))
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; {args.envs} envs x {args.steps} steps")
    ppo = ppo_update_seconds(args.envs, args.steps, (512, 256, 128), args.ppo_repeats)
    print(f"rsl-rl PPO update (MLP 512-256-128, 5 epochs x 4 minibatches): {1000 * ppo:.0f} ms\n")
    print(
        f"| sampler | ms / iteration, {args.envs} events | % of PPO update | "
        f"ms / iteration, {steady} events | % of PPO update |"
    )
    print("| --- | --- | --- | --- | --- |")
    for written in SAMPLERS:
        worst = curriculum_seconds(written, args.envs, args.envs, args.iterations)
        typical = curriculum_seconds(written, args.envs, steady, args.iterations)
        print(
            f"| `{written}` | {1000 * worst:.1f} | {100 * worst / ppo:.2f} % | "
            f"{1000 * typical:.1f} | {100 * typical / ppo:.2f} % |",
            flush=True,
        )


if __name__ == "__main__":
    main()
