"""The ``hacl`` command: parse, build a config, call one function. Input errors are one line, exit 2."""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import tyro

from hacl.adapters.tyro import one_line_parse_errors
from hacl.errors import HaclError, TrainingInterrupted
from hacl.evaluation.evaluate import EvalConfig
from hacl.evaluation.selection import SelectConfig
from hacl.evaluation.video import PlayConfig
from hacl.experiments.definitions import ExperimentName
from hacl.experiments.run import ExperimentConfig
from hacl.experiments.surrogate import SurrogateComparisonConfig, run_comparison
from hacl.training.config import PresetName


def testbed(config: Annotated[SurrogateComparisonConfig, tyro.conf.arg(name="")]) -> None:
    """Compare every curriculum on the SURROGATE test bed (a toy learner, not locomotion): table + plot."""
    print(f"surrogate test bed: {len(config.samplers)} samplers x {config.num_seeds} seeds -> {config.out}")

    def progress(written: str, seed: int, seconds: float) -> None:
        print(f"  {written:32s} seed {seed}: {1000 * seconds:7.1f} ms of curriculum per iteration", flush=True)

    result = run_comparison(config, progress_fn=progress)
    print((config.out / "table.md").read_text())
    print(f"wrote {config.out}/report.md, table.md, results.csv, comparison.png ({len(result['rows'])} rows)")


DEFAULT_EVAL, DEFAULT_SELECT, DEFAULT_PLAY, DEFAULT_EXPERIMENT = (
    EvalConfig(),
    SelectConfig(),
    PlayConfig(),
    ExperimentConfig(),
)


def evaluate(
    runs: Annotated[tuple[Path, ...], tyro.conf.Positional],
    config: Annotated[EvalConfig, tyro.conf.arg(name="")] = DEFAULT_EVAL,
    out: Path | None = None,
) -> None:
    """Evaluate run folders: metrics per command (and terrain, transfer condition), eval.json + eval.md + plots.

    One run: into --out (default RUN/eval). Several: each into RUN/eval, the aggregate into --out.
    """
    from hacl.evaluation.report import evaluate_runs

    if not runs:
        raise HaclError("hacl eval needs at least one run folder (e.g. runs/go1_hacl-gru_seed0)")
    _note_versions(runs)
    results = evaluate_runs(list(runs), config, out)
    for run, result in zip(runs, results, strict=True):
        where = out if out is not None and len(runs) == 1 else f"{run}/eval"
        print(f"{where}: eval.md, eval.json, plots (checkpoint iteration {result['iteration']})")
    if len(runs) > 1:
        print(f"aggregate over {len(runs)} runs: {out or Path(runs[0]).parent / 'eval_summary'}/eval.md")


def select(
    run: Annotated[Path, tyro.conf.Positional],
    config: Annotated[SelectConfig, tyro.conf.arg(name="")] = DEFAULT_SELECT,
    out: Path | None = None,
) -> None:
    """Score RUN's saved checkpoints (every --every iterations and the last) on one sweep and name the best one:
    selection.md, selection.json, selection.png in --out (default RUN/selection)."""
    from hacl.evaluation.selection import select_checkpoint

    result = select_checkpoint(run, config, out)
    best = next(r for r in result["rows"] if r["checkpoint"] == result["best"])
    scored = len(result["rows"])
    print(
        f"{out or Path(run) / 'selection'}: selection.md, selection.json, selection.png ({scored} "
        f"checkpoint{'s' if scored != 1 else ''}); best {best['checkpoint']} (iteration {best['iteration']}, "
        f"score {best['score']:.3f}): hacl eval {run} --checkpoint {best['checkpoint']}"
    )


def play(
    run: Annotated[Path, tyro.conf.Positional], config: Annotated[PlayConfig, tyro.conf.arg(name="")] = DEFAULT_PLAY
) -> None:
    """Run one robot of RUN at a command (--vx/--vy/--wz); --video out.mp4 renders it offscreen."""
    from hacl.evaluation.video import play as play_run

    result = play_run(run, config)
    fell = "" if result["fell_at_s"] != result["fell_at_s"] else f", fell at {result['fell_at_s']:.2f} s"
    print(
        f"command ({config.vx:g}, {config.vy:g}, {config.wz:g}): {result['seconds_run']:.1f} s run{fell}; "
        f"achieved vx {result['vx_achieved_second_half']:.2f} m/s over its second half"
    )
    if result["video_frames"]:
        print(f"video: {config.video} ({result['video_frames']} frames at {result['video_fps']:g} fps, real time)")


def export(
    run: Annotated[Path, tyro.conf.Positional],
    out: Path | None = None,
    checkpoint: str = "last.pt",
    force: bool = False,
) -> None:
    """Export RUN's student as TorchScript + a torch.export program + ONNX + a JSON sidecar (joints, gains, pose,
    observation layout); --force overwrites an earlier export in the same folder."""
    from hacl.evaluation.export import export_run

    info = export_run(run, out, checkpoint, force)
    errors = info["max_abs_error_vs_torch"]
    print(
        f"{info['out']}: policy.pt (TorchScript), policy.pt2 (torch.export), policy.onnx, policy.json; max |error| vs "
        f"torch: TorchScript {errors['torchscript']:.1e}, torch.export {errors['exported_program']:.1e}, "
        f"ONNX {errors['onnx']:.1e}"
    )


def experiment(
    name: Annotated[ExperimentName, tyro.conf.Positional],
    config: Annotated[ExperimentConfig, tyro.conf.arg(name="")] = DEFAULT_EXPERIMENT,
) -> None:
    """Run one of the paper's experiments, or the motor study, at a scale; reuses finished runs."""
    from hacl.experiments.run import run_experiment

    out = run_experiment(name, config)
    if out is not None:  # a dry run writes nothing
        print(f"{out}: {', '.join(sorted(path.name for path in out.iterdir()))}")


def _train_entry() -> None:
    """Train a policy with PPO and the curriculum in the loop (`hacl train --help`)."""
    raise AssertionError("main() handles `hacl train` before tyro sees it")  # listed here only for --help


COMMANDS = {
    "train": _train_entry,
    "testbed": testbed,
    "eval": evaluate,
    "select": select,
    "play": play,
    "export": export,
    "experiment": experiment,
}
TRAIN_HELP = """usage: hacl train [--preset {cpu,cpu-motors,gpu,paper}] [--resume RUN] [--curriculum NAME] [options]

Train a policy with PPO and the curriculum in the loop: a run folder with config.yaml, checkpoints,
TensorBoard events, report.md and training.png.

main options:
  --preset {cpu,cpu-motors,gpu,paper}
                            a recipe at a size. cpu: the recipe that reaches the paper's speeds, 1024 envs and
                            256-128-64 MLPs (2 cores: ~2.5-3 s an iteration); cpu-motors: the same within the
                            motors' torque-speed lines, joint friction randomised; gpu: the same recipe at the
                            paper's 4096 envs and 512-256-128 on CUDA and MuJoCo Warp; paper: the paper's
                            setup as printed. Default: gpu where torch sees CUDA, else cpu.
  --resume RUN              continue the run folder RUN from its last checkpoint, exactly (only --iterations,
                            --max-minutes and --checkpoint iter_NNNNN.pt, to continue from an earlier one)
  --curriculum NAME         the command sampler (default hacl); --curriculum.OPTION VALUE sets its options
  --iterations N            PPO iterations (default 1500)
  --max-minutes M           stop (checkpoint, report) after the iteration that passes M minutes
  --seed S                  seeds torch, the curriculum and the env (default 0)
  --env.robot NAME          go1, go2 or mini_cheetah (default go1)
  --log-dir DIR             where the run folder is made (default runs); --run-name NAME names it
  --device DEVICE           where PPO and the student train: cpu, cuda, cuda:1
  --logger wandb            also log to Weights & Biases (pip install -e ".[wandb]"); default TensorBoard only
  --help-config             every option, with its help and default; after --curriculum NAME, the sampler's"""


@dataclass(frozen=True)
class TrainFlags:
    """`hacl train`'s own flags; every other option is a TrainConfig field."""

    preset: PresetName | None = None
    resume: Path | None = None
    curriculum: str | None = None


@dataclass(frozen=True)
class ResumeOptions:
    """What a resume may change: how far it trains."""

    iterations: int | None = None
    max_minutes: float | None = None
    checkpoint: str = "last.pt"
    """The checkpoint to continue from (``iter_00300.pt``); one before the last resumes once the later are gone."""

    def __post_init__(self) -> None:
        for flag, kind, value in (
            ("--iterations", "int", self.iterations),
            ("--max-minutes", "float", self.max_minutes),
        ):
            if value is not None and not value > 0:  # also refuses nan
                raise HaclError(f"{flag} needs a positive {kind}, got {value}")


def _curriculum_last(args: list[str], named: str | None) -> list[str]:
    """``--curriculum NAME`` and the ``--curriculum.*`` options, as tyro's subcommand ``curriculum:NAME`` placed
    after every other option and followed by the sampler's own (so that their order on the line is free)."""
    from hacl.curricula import CURRICULA
    from hacl.training.config import TRAINING_CURRICULA

    name = named or "hacl"
    if name not in TRAINING_CURRICULA:
        known = ", ".join(n for n in sorted(CURRICULA) if n in TRAINING_CURRICULA)
        raise HaclError(f"unknown curriculum '{name}' (known: {known})")
    groups: list[list[str]] = []
    for arg in args:
        if arg.startswith("--") or not groups:
            groups.append([arg])
        else:
            groups[-1].append(arg)
    own = [g for g in groups if g[0].startswith("--curriculum.") or (g[0] == "--help" and named)]
    rest = [a for g in groups if g not in own for a in g]
    if named is None and not own:
        return rest  # the default sampler, with its defaults: no subcommand token to misread as a value
    return rest + [f"curriculum:{name.replace('_', '-')}"] + [a for g in own for a in g]


SUBCOMMAND_TOKEN = re.compile(r"\b(curriculum:)([a-z][a-z-]*)", re.IGNORECASE)
"""tyro's ``curriculum:grid-adaptive`` in help text; ``--curriculum`` takes the registered name, ``grid_adaptive``."""


def _parse(config_class: type, args: list[str], default: object, prog: str) -> object:
    """tyro's parse of ``args`` into ``config_class`` (its failures are one line: :func:`one_line_parse_errors`);
    its help names each curriculum as ``--curriculum`` takes it."""
    with one_line_parse_errors():
        if "--help" not in args:
            return tyro.cli(config_class, args=args, default=default, prog=prog)
        text = io.StringIO()
        try:
            with contextlib.redirect_stdout(text):
                return tyro.cli(config_class, args=args, default=default, prog=prog)
        finally:
            print(SUBCOMMAND_TOKEN.sub(lambda m: m[1] + m[2].replace("-", "_"), text.getvalue()), end="")


def _note_versions(runs: list[Path] | tuple[Path, ...]) -> None:
    """One line on stderr for each run last trained with other versions of mujoco, torch or rsl-rl-lib."""
    from hacl.provenance import version_note

    for run in runs:
        note = version_note(Path(run))
        if note is not None:
            print(f"hacl: note: {note}", file=sys.stderr)


TIME_BAR = "{l_bar}{bar}| {n_fmt}/{total_fmt} s of the --max-minutes budget{postfix}"
"""The progress bar of a run with a time budget: the budget fills, whatever --iterations says."""


def train(args: list[str]) -> None:
    """``hacl train``: parse the preset and resume flags, then the TrainConfig, then run with a progress bar."""
    from tqdm import tqdm

    from hacl.training.config import TrainConfig, apply_preset, default_preset
    from hacl.training.runs import Progress, resume_training, run_training

    if "-h" in args or "--help" in args:
        print(TRAIN_HELP)
        return
    args = ["--help" if a == "--help-config" else a for a in args]
    with one_line_parse_errors():
        flags, rest = tyro.cli(TrainFlags, args=args, prog="hacl train", return_unknown_args=True, add_help=False)
    if flags.resume is not None:
        if flags.preset is not None or flags.curriculum is not None:
            raise HaclError("--resume continues a run with its own config; --preset and --curriculum cannot change it")
        with one_line_parse_errors():
            resume, rest = tyro.cli(ResumeOptions, args=rest, prog="hacl train", return_unknown_args=True)
        if rest:
            given = " ".join(rest)
            raise HaclError(
                f"--resume continues a run with its own config; only --iterations, --max-minutes and --checkpoint, "
                f"not {given}"
            )
        config = None
    else:
        preset = flags.preset or default_preset()
        config = _parse(
            TrainConfig, _curriculum_last(rest, flags.curriculum), apply_preset(TrainConfig(), preset), "hacl train"
        )
        print(config.summary(), flush=True)  # the trainer resolves the robot's values once, before any folder
    bars: list[tqdm] = []
    teacher_r_lin = float("nan")  # the last PPO iteration's (a student-driven one logs under dagger/)

    def progress(step: Progress) -> None:
        """A bar of the time budget when there is one (so that --iterations 5000 shows no 9-hour ETA), else of
        the iterations; the iteration, throughput, box and the teacher's tracking in the postfix."""
        nonlocal teacher_r_lin
        if not bars:  # made at the first iteration, so that input errors print alone
            if step.budget_s is not None:
                bars.append(tqdm(total=round(step.budget_s), unit="s", bar_format=TIME_BAR))
            else:
                bars.append(tqdm(total=max(step.until, step.iteration), initial=step.iteration - 1, unit="it"))
        bar = bars[0]
        teacher_r_lin = step.metrics.get("episode/r_lin", teacher_r_lin)
        bar.n = min(round(step.elapsed_s), bar.total) if step.budget_s is not None else step.iteration
        bar.set_postfix(
            it=f"{step.iteration}/{step.until}",
            steps_s=f"{step.metrics['perf/env_steps_per_s']:.0f}",
            vx_max=f"{step.metrics['curriculum/vx_max']:.1f}",
            r_lin=f"{teacher_r_lin:.2f}",
        )
        bar.refresh()

    try:
        if flags.resume is not None:
            _note_versions([flags.resume])
            run_dir = resume_training(flags.resume, resume.iterations, progress, resume.max_minutes, resume.checkpoint)
        else:
            run_dir = run_training(config, progress)
    finally:  # so that an interruption's line starts on a line of its own
        for bar in bars:
            bar.close()
    print(f"run folder: {run_dir}  (report.md, training.png, checkpoints/last.pt, config.yaml, TensorBoard events)")
    print(f"next: hacl eval {run_dir}  |  hacl play {run_dir} --vx 1 --video {Path(run_dir).name}.mp4")


def main(argv: list[str] | None = None) -> int:
    try:
        return _dispatch(list(sys.argv[1:] if argv is None else argv))
    except BrokenPipeError:  # `hacl ... | head`: the reader has gone, so there is no one left to tell
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nor at the interpreter's last flush
        return 141  # 128 + SIGPIPE, as a shell reports a writer whose reader left


RENAMED = {
    ("play", "--overwrite"): "--force",
    ("eval", "--terrains"): "--terrain",
    ("testbed", "--seeds"): "--num-seeds",
    ("testbed", "--num-envs"): "--env.num-envs",
}
"""Old spellings of an option (by subcommand) that still work, with a one-line notice, now that every subcommand
names one thing one way."""


def _renamed(args: list[str]) -> list[str]:
    """``args`` with every old spelling of an option replaced by its name, saying so once each on stderr."""
    command = args[0] if args else ""
    out = []
    for arg in args:
        new = RENAMED.get((command, arg))
        if new is not None:
            print(f"hacl: note: {command} {arg} is now {new}", file=sys.stderr)
        out.append(new or arg)
    return out


def _dispatch(args: list[str]) -> int:
    args = _renamed(args)
    try:
        if args[:1] == ["train"]:
            train(args[1:])
            return 0
        with one_line_parse_errors():
            tyro.extras.subcommand_cli_from_dict(COMMANDS, args=args, prog="hacl")
    except TrainingInterrupted as err:
        print(f"hacl: interrupted: {err}", file=sys.stderr)
        return err.exit_code
    except HaclError as err:
        print(f"hacl: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hacl: interrupted", file=sys.stderr)
        return 130
    finally:
        sys.stdout.flush()  # a closed pipe shows here, where main can still answer it
    return 0


if __name__ == "__main__":
    sys.exit(main())
