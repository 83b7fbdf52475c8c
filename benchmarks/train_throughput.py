"""End-to-end training throughput and where the time goes, for the paper and the cpu preset, in one run.

Each preset runs warm-up iterations, then timed ones of the trainer's own loop (rsl-rl PPO, the env,
HACL with its GRU predictor), split into: physics (MuJoCo stepping), obs/reward (state, rewards,
terminations, observations, resets), curriculum (sample + update + predictor training), policy
inference (actor and critic forward, storage), PPO update (returns and the optimisation epochs), student
(the adaptation module's pass over the rollout); each preset with fp32 and with bf16-autocast
updates, and each update path: ``rsl-rl`` (its per-minibatch gathers and per-tensor Adam), ``fast`` (the
trainer's: :mod:`hacl.adapters.rsl_rl`, the same values) and ``fast+compile`` (also ``torch.compile`` of
actor and critic: measured, not used in training). Beside it, in the same run, raw ``mujoco.batch`` stepping
of the same model, solver and env count (``env_throughput.raw_steps_per_second``); the ratio end-to-end
env-steps/s / raw control steps/s is the share of MuJoCo's own speed that training keeps.

    python benchmarks/train_throughput.py            # the figures recorded in docs/results.md
    python benchmarks/train_throughput.py --quick    # 64 envs, a smoke run
    python benchmarks/train_throughput.py --precisions fp32   # skip bf16 (slow where the CPU emulates it)
    python benchmarks/train_throughput.py --presets cpu --precisions fp32 --paths rsl-rl fast fast+compile
    python benchmarks/train_throughput.py --presets cpu cpu-motors --precisions fp32 --iterations 3   # the DC line
    python benchmarks/train_throughput.py --backend warp --device cuda --envs 1024 4096 8192   # on a GPU
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import time

import torch

from env_throughput import raw_steps_per_second
from hacl.training.config import PRESETS, TrainConfig, apply_preset
from hacl.training.trainer import Trainer


def _timed(function, bucket: dict[str, float], key: str):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            bucket[key] += time.perf_counter() - start

    return wrapper


def _set_update_path(trainer: Trainer, path: str) -> None:
    """``rsl-rl``: undo the trainer's fast update; ``fast+compile``: also compile actor and critic."""
    if path == "rsl-rl":
        del trainer.alg.storage.mini_batch_generator  # the class's own generator again
        for group in trainer.alg.optimizer.param_groups:
            group["foreach"] = False
    elif path == "fast+compile":
        trainer.alg.compile("default")


def measure(config: TrainConfig, warmup: int, iterations: int, path: str) -> tuple[float, dict[str, float]]:
    trainer = Trainer(config)
    _set_update_path(trainer, path)
    trainer.train(warmup)
    parts = dict.fromkeys(("curriculum", "policy inference", "PPO update", "student"), 0.0)
    curriculum = trainer.curriculum
    curriculum.sample = _timed(curriculum.sample, parts, "curriculum")
    curriculum.update = _timed(curriculum.update, parts, "curriculum")
    alg = trainer.alg
    alg.act = _timed(alg.act, parts, "policy inference")
    alg.process_env_step = _timed(alg.process_env_step, parts, "policy inference")
    alg.compute_returns = _timed(alg.compute_returns, parts, "PPO update")
    alg.update = _timed(alg.update, parts, "PPO update")
    trainer.distillation.update = _timed(trainer.distillation.update, parts, "student")
    env = trainer.env.env
    env.timings.clear()
    start = time.perf_counter()
    trainer.train(warmup + iterations)
    total = time.perf_counter() - start
    physics = env.timings["physics"]
    obs_reward = env.timings["rewards"] + env.timings["reset"] + env.timings["observe"] - parts["curriculum"]
    shares = {"physics": physics, "obs/reward/reset": obs_reward, **parts}
    shares["other"] = total - sum(shares.values())
    steps = config.env.num_envs * config.ppo.num_steps_per_env * iterations
    return steps / total, {k: v / total for k, v in shares.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--backend", choices=("cpu", "warp"), default="cpu")
    parser.add_argument("--device", default="cpu", help="where PPO and the student train (cpu, cuda)")
    parser.add_argument("--envs", type=int, nargs="+", default=None, help="env counts (default: the preset's)")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument(
        "--precisions",
        nargs="+",
        choices=("fp32", "bf16"),
        default=("fp32", "bf16"),
        help="update precisions to time (bf16 takes ~10x longer on a CPU that emulates it)",
    )
    parser.add_argument("--presets", nargs="+", choices=tuple(PRESETS), default=("paper", "cpu"))
    parser.add_argument(
        "--paths", nargs="+", choices=("rsl-rl", "fast", "fast+compile"), default=("fast",), help="update paths"
    )
    args = parser.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; Go1, flat, DR on, hacl (gru)")
    print(f"physics: {args.backend} backend; PPO and student on {args.device}")
    print(
        "| preset | updates | path | envs | MLP | env-steps/s | raw control steps/s | ratio | physics | "
        "obs/reward/reset | curriculum | policy inference | PPO update | student | other |"
    )
    print("| --- " * 15 + "|")
    runs = itertools.product(args.presets, args.precisions, args.envs or [None], args.paths)
    for preset, precision, num_envs, path in runs:
        config = dataclasses.replace(
            apply_preset(TrainConfig(), preset), update_precision=precision, device=args.device
        )
        num_envs = 64 if args.quick else num_envs or config.env.num_envs
        env = dataclasses.replace(config.env, num_envs=num_envs, backend=args.backend)
        config = dataclasses.replace(config, env=env)
        speed, shares = measure(config, args.warmup, args.iterations, path)
        raw = raw_steps_per_second(config.env, steps=5 if args.quick else 20)
        dims = "-".join(map(str, config.policy.hidden_dims))
        cells = " | ".join(f"{100 * shares[k]:.0f} %" for k in shares)
        head = f"| {preset} | {precision} | {path} | {config.env.num_envs} | {dims}"
        print(f"{head} | {speed:,.0f} | {raw:,.0f} | {speed / raw:.2f} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
