"""What each lever of the PPO update buys, measured side by side on one filled rollout.

A trainer of the preset trains one iteration (so its rollout storage holds a real rollout), then its PPO update
(``alg.update``: 5 epochs x 4 minibatches of that rollout) and the student's distillation pass are timed again and
again, the levers interleaved round by round so that the machine's drift falls on all of them alike:

- ``foreach``: the trainer's path (:mod:`hacl.adapters.rsl_rl`);
- ``fused``: Adam's fused CPU kernel in place of the ``foreach`` step (it rounds differently);
- ``fused+compile``: also ``torch.compile`` (inductor) of actor and critic; its warm-up is reported apart.

It prints each lever's median update time over the rounds, with the rounds' spread, its ratio to ``foreach``,
and the Adam step alone (the share of the update a faster optimiser can save).

    python benchmarks/update_levers.py                 # the cpu preset, 3 rounds
    python benchmarks/update_levers.py --preset paper --rounds 5
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from hacl.training.config import TrainConfig, apply_preset
from hacl.training.trainer import Trainer


def _set_adam(optimizer: torch.optim.Optimizer, fused: bool) -> None:
    for group in optimizer.param_groups:
        group["fused"], group["foreach"] = fused, not fused


def _seconds(function, repeats: int = 1) -> float:
    start = time.perf_counter()
    for _ in range(repeats):
        function()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", choices=("cpu", "paper", "gpu"), default="cpu")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    trainer = Trainer(apply_preset(TrainConfig(), args.preset))
    trainer.train(1)
    alg, student = trainer.alg, trainer.distillation
    rollout = alg.storage.observations
    print(f"preset {args.preset}: torch {torch.__version__}, {torch.get_num_threads()} threads")
    updates: dict[str, list[float]] = {"foreach": [], "fused": []}
    steps: dict[str, list[float]] = {"foreach": [], "fused": []}
    students: dict[str, list[float]] = {"foreach": [], "fused": []}
    alg.update()  # first-call allocations
    for _ in range(args.rounds):
        for lever in ("foreach", "fused"):
            _set_adam(alg.optimizer, lever == "fused")
            _set_adam(student.optimizer, lever == "fused")
            updates[lever].append(_seconds(alg.update))
            steps[lever].append(_seconds(alg.optimizer.step, 50))  # the last minibatch's gradients are still set
            students[lever].append(_seconds(lambda: student.update(rollout)))
    warm = _seconds(lambda: (alg.compile("default"), alg.update()))
    updates["fused+compile"] = [_seconds(alg.update) for _ in range(args.rounds)]
    base = statistics.median(updates["foreach"])
    print("| lever | update (s), median [min, max] | ratio | Adam step (ms) | student pass (s) |")
    print("| --- | --- | --- | --- | --- |")
    for lever, times in updates.items():
        median = statistics.median(times)
        step = f"{1000 * statistics.median(steps[lever]):.2f}" if lever in steps else "as fused"
        pass_ = f"{statistics.median(students[lever]):.3f}" if lever in students else "–"
        spread = f"[{min(times):.3f}, {max(times):.3f}]"
        print(f"| {lever} | {median:.3f} {spread} | {median / base:.2f} | {step} | {pass_} |")
    print(f"compile warm-up (first compiled update): {warm:.1f} s")


if __name__ == "__main__":
    main()
