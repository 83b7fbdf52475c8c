"""Whether the student's distillation pays to run beside the next rollout instead of after the PPO update.

A trainer of the preset runs iterations of rollout, PPO update and distillation, alternating two schedules so that
the machine's drift falls on both alike:

- ``after``: the trainer's order (the distillation on a rollout's histories after that rollout's update);
- ``beside``: the distillation on the previous rollout's histories in a thread while the next rollout runs.

It prints each schedule's median iteration wall over the rounds, with their spread and the ratio, and each phase's
CPU use (process CPU seconds per wall second: 2 on two busy cores), which says how much of a core a phase leaves
for work beside it. The ``beside`` schedule is a measurement only: the student would learn one rollout late.

    python benchmarks/student_overlap.py               # the cpu preset, 5 rounds of each
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import threading
import time

import torch

from hacl.adapters.rsl_rl import rollout_observations
from hacl.training.config import TrainConfig, apply_preset
from hacl.training.trainer import Trainer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    trainer = Trainer(dataclasses.replace(apply_preset(TrainConfig(), args.preset), iterations=2 * args.rounds + 2))
    alg, env, steps = trainer.alg, trainer.env, trainer.config.ppo.num_steps_per_env
    obs = env.get_observations()
    alg.train_mode()
    busy: dict[str, list[float]] = {"rollout": [], "PPO update": [], "distillation": []}

    def timed(phase: str, function):
        wall, cpu = time.perf_counter(), time.process_time()
        result = function()
        busy[phase].append((time.process_time() - cpu) / (time.perf_counter() - wall))
        return result

    def rollout():
        nonlocal obs
        with torch.inference_mode():
            for _ in range(steps):
                actions = alg.act(obs)
                obs, rewards, dones, extras = env.step(actions)
                alg.process_env_step(obs, rewards, dones, extras)
            alg.compute_returns(obs)

    walls: dict[str, list[float]] = {"after": [], "beside": []}
    histories = None
    for round_ in range(2 * args.rounds + 2):
        schedule = "after" if round_ % 2 == 0 else "beside"
        start = time.perf_counter()
        if schedule == "beside" and histories is not None:
            student = threading.Thread(target=trainer.distillation.update, args=(histories,))
            student.start()
            rollout()
            student.join()
        else:
            if histories is not None:
                timed("distillation", lambda h=histories: trainer.distillation.update(h))
            timed("rollout", rollout)
        timed("PPO update", alg.update)
        histories = rollout_observations(alg).clone()
        if round_ >= 2:  # the first two: warm-up
            walls[schedule].append(time.perf_counter() - start)
    for phase, values in busy.items():
        print(f"{phase:13s} cores busy {statistics.median(values):.2f}")
    after, beside = (statistics.median(walls[s]) for s in ("after", "beside"))
    for schedule, median in (("after", after), ("beside", beside)):
        spread = f"[{min(walls[schedule]):.3f}, {max(walls[schedule]):.3f}]"
        print(f"{schedule:7s} iteration {median:.3f} s {spread}  ratio {median / after:.2f}")


if __name__ == "__main__":
    main()
