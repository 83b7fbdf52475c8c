"""The ``hacl`` command: parse, build a config, call one function. Input errors are one line, exit 2."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import tyro

from hacl.errors import HaclError
from hacl.experiments.surrogate import SurrogateComparisonConfig, run_comparison


def testbed(config: Annotated[SurrogateComparisonConfig, tyro.conf.arg(name="")]) -> None:
    """Compare every curriculum on the SURROGATE test bed (a toy learner, not locomotion): table + plot."""
    print(f"surrogate test bed: {len(config.samplers)} samplers x {config.seeds} seeds -> {config.out}")

    def progress(spec: str, seed: int, seconds: float) -> None:
        print(f"  {spec:32s} seed {seed}: {1000 * seconds:7.1f} ms of curriculum per iteration", flush=True)

    result = run_comparison(config, progress_fn=progress)
    print((config.out / "table.md").read_text())
    print(f"wrote {config.out}/report.md, table.md, results.csv, comparison.png ({len(result['rows'])} rows)")


COMMANDS = {"testbed": testbed}
TRAIN_HELP = """usage: hacl train [--preset {default,cpu}] [--resume RUN] [TrainConfig options ...]

Train a policy with PPO and the curriculum in the loop. --preset sets the env count and network
(default: the paper's 4096 envs and 512-256-128; cpu: 1024 envs and 256-128-64); --resume RUN continues
the run folder RUN from its last checkpoint (up to --iterations). Every other option is a TrainConfig
field: see `hacl train --help-config`."""


def _pop_option(args: list[str], flag: str) -> str | None:
    if flag not in args:
        return None
    i = args.index(flag)
    if i + 1 >= len(args):
        raise HaclError(f"{flag} needs a value")
    value = args[i + 1]
    del args[i : i + 2]
    return value


def train(args: list[str]) -> None:
    """``hacl train``: parse the preset and resume flags, then the TrainConfig, then run with a progress bar."""
    from tqdm import tqdm

    from hacl.training.config import TrainConfig, apply_preset
    from hacl.training.trainer import resume_training, run_training

    if "-h" in args or "--help" in args:
        print(TRAIN_HELP)
        return
    args = ["--help" if a == "--help-config" else a for a in args]
    preset = _pop_option(args, "--preset") or "default"
    resume = _pop_option(args, "--resume")
    if resume is not None:
        iterations = _pop_option(args, "--iterations")
        if args:
            raise HaclError(f"--resume continues a run with its own config; only --iterations may be given, not {args}")
        config = None
    else:
        config = tyro.cli(TrainConfig, args=args, default=apply_preset(TrainConfig(), preset), prog="hacl train")
    bars: list[tqdm] = []

    def progress(iteration: int, metrics: dict[str, float]) -> None:
        if not bars:  # made at the first iteration, so that input errors print alone
            total = config.iterations if config is not None else int(iterations or 0)
            bars.append(tqdm(total=max(total, iteration), initial=iteration - 1, unit="it"))
        bar = bars[0]
        bar.n = iteration
        bar.set_postfix(
            steps_s=f"{metrics['perf/env_steps_per_s']:.0f}",
            vx_max=f"{metrics['curriculum/vx_max']:.1f}",
            r_lin=f"{metrics.get('episode/r_lin', float('nan')):.2f}",
        )
        bar.refresh()

    if resume is not None:
        run_dir = resume_training(Path(resume), int(iterations) if iterations else None, progress)
    else:
        run_dir = run_training(config, progress)
    for bar in bars:
        bar.close()
    print(f"run folder: {run_dir}  (report.md, training.png, checkpoints/last.pt, config.yaml, TensorBoard events)")


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if args[:1] == ["train"]:
            train(args[1:])
            return 0
        tyro.extras.subcommand_cli_from_dict(COMMANDS, args=args, prog="hacl")
    except HaclError as err:
        print(f"hacl: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hacl: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
