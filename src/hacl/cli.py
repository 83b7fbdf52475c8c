"""The ``hacl`` command: parse, build a config, call one function. Input errors are one line, exit 2."""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Annotated

import tyro

from hacl.errors import HaclError, TrainingInterrupted
from hacl.evaluation.evaluate import EvalConfig
from hacl.evaluation.selection import SelectConfig
from hacl.evaluation.video import PlayConfig
from hacl.experiments.run import ExperimentConfig
from hacl.experiments.surrogate import SurrogateComparisonConfig, run_comparison


def testbed(config: Annotated[SurrogateComparisonConfig, tyro.conf.arg(name="")]) -> None:
    """Compare every curriculum on the SURROGATE test bed (a toy learner, not locomotion): table + plot."""
    print(f"surrogate test bed: {len(config.samplers)} samplers x {config.seeds} seeds -> {config.out}")

    def progress(spec: str, seed: int, seconds: float) -> None:
        print(f"  {spec:32s} seed {seed}: {1000 * seconds:7.1f} ms of curriculum per iteration", flush=True)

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
        raise HaclError("hacl eval needs at least one run folder (e.g. runs/go1_hacl_seed0)")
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
        print(f"video: {config.video} ({result['video_frames']} frames at {config.fps} fps)")


def export(
    run: Annotated[Path, tyro.conf.Positional],
    out: Path | None = None,
    checkpoint: str = "last.pt",
    force: bool = False,
) -> None:
    """Export RUN's student as TorchScript + ONNX + a JSON sidecar (joints, gains, pose, observation layout);
    --force overwrites an earlier export in the same folder."""
    from hacl.evaluation.export import export_run

    info = export_run(run, out, checkpoint, force)
    errors = info["max_abs_error_vs_torch"]
    print(
        f"{info['out']}: policy.pt (TorchScript), policy.onnx, policy.json; "
        f"max |error| vs torch: TorchScript {errors['torchscript']:.1e}, ONNX {errors['onnx']:.1e}"
    )


def experiment(
    name: Annotated[str, tyro.conf.Positional],
    config: Annotated[ExperimentConfig, tyro.conf.arg(name="")] = DEFAULT_EXPERIMENT,
) -> None:
    """Run a paper experiment (table2, table3, fig3, fig4, terrain, morphology) at a scale; reuses finished runs."""
    from hacl.experiments.run import run_experiment

    out = run_experiment(name, config)
    print(f"{out}: table.md, results.csv, {name}.png, runs.json")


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
TRAIN_HELP = """usage: hacl train [--preset {default,cpu}] [--resume RUN] [--curriculum NAME] [TrainConfig options ...]

Train a policy with PPO and the curriculum in the loop. --preset sets the env count and network
(default: the paper's 4096 envs and 512-256-128; cpu: 1024 envs and 256-128-64); --resume RUN continues
the run folder RUN from its last checkpoint (up to --iterations, within --max-minutes of this invocation:
both may be given again). With --max-minutes the bar shows the time budget. --curriculum NAME picks the sampler
(default hacl) and --curriculum.OPTION VALUE sets its options (`hacl train --curriculum NAME
--help-config` lists them). Every other option is a TrainConfig field: see `hacl train --help-config`."""


def _curriculum_last(args: list[str]) -> list[str]:
    """``--curriculum NAME`` and the ``--curriculum.*`` options, as tyro's subcommand ``curriculum:NAME`` placed
    after every other option and followed by the sampler's own (so that their order on the line is free)."""
    from hacl.curricula import CURRICULA
    from hacl.training.config import TRAINING_CURRICULA

    named = _pop_option(args, "--curriculum")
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
    rest = [g for g in groups if g not in own]
    flat = [a for g in rest for a in g] + [f"curriculum:{name.replace('_', '-')}"]
    return flat + [a for g in own for a in g]


def _parse(config_class: type, args: list[str], default: object, prog: str) -> object:
    """tyro's parse, its error box turned into one line (exit 2 through HaclError); help prints as usual."""
    import contextlib
    import io

    captured = io.StringIO()
    try:
        with contextlib.redirect_stderr(captured):
            return tyro.cli(config_class, args=args, default=default, prog=prog)
    except SystemExit as exit_:
        if exit_.code in (0, None):
            raise
        text = captured.getvalue().splitlines()
        title = next((line.strip(" ╭╮─") for line in text if "╭─" in line), "invalid arguments")
        first_section = []
        for line in text[1:]:
            if not line.startswith("│") or "──" in line:
                break  # the box's first section ends at a rule (help text and hints follow it)
            first_section.append(re.sub(r"\s*\(applied to .*\)$", "", line.strip(" │")))
        message = " ".join(part for part in first_section if part and not part.startswith(("Arguments are", "matter")))
        raise HaclError(f"{title}: {message}" if message else title) from None


def _note_versions(runs: list[Path] | tuple[Path, ...]) -> None:
    """One line on stderr for each run last trained with other versions of mujoco, torch or rsl-rl-lib."""
    from hacl.provenance import version_note

    for run in runs:
        note = version_note(Path(run))
        if note is not None:
            print(f"hacl: note: {note}", file=sys.stderr)


def _pop_option(args: list[str], flag: str) -> str | None:
    if flag not in args:
        return None
    i = args.index(flag)
    if i + 1 >= len(args):
        raise HaclError(f"{flag} needs a value")
    value = args[i + 1]
    del args[i : i + 2]
    return value


def _number_option(args: list[str], flag: str, kind: type[int] | type[float]) -> int | float | None:
    """A positive number option taken out of ``args`` (None when absent), or one clear error."""
    value = _pop_option(args, flag)
    if value is None:
        return None
    try:
        number = kind(value)
    except ValueError:
        number = 0
    if not number > 0:  # also refuses nan
        raise HaclError(f"{flag} needs a positive {kind.__name__}, got '{value}'")
    return number


TIME_BAR = "{l_bar}{bar}| {n_fmt}/{total_fmt} s of the --max-minutes budget{postfix}"
"""The progress bar of a run with a time budget: the budget fills, whatever --iterations says."""


def train(args: list[str]) -> None:
    """``hacl train``: parse the preset and resume flags, then the TrainConfig, then run with a progress bar."""
    from tqdm import tqdm

    from hacl.training.config import TrainConfig, apply_preset
    from hacl.training.runs import Progress, resume_training, run_training

    if "-h" in args or "--help" in args:
        print(TRAIN_HELP)
        return
    args = ["--help" if a == "--help-config" else a for a in args]
    args = [part for a in args for part in (a.split("=", 1) if a.startswith("--") and "=" in a else [a])]
    preset = _pop_option(args, "--preset")
    resume = _pop_option(args, "--resume")
    if resume is not None and preset is not None:
        raise HaclError("--resume continues a run with its own config; --preset cannot change it")
    if resume is not None:
        iterations = _number_option(args, "--iterations", int)
        max_minutes = _number_option(args, "--max-minutes", float)
        if args:
            given = " ".join(args)
            raise HaclError(
                f"--resume continues a run with its own config; only --iterations and --max-minutes, not {given}"
            )
        config = None
    else:
        config = _parse(
            TrainConfig, _curriculum_last(args), apply_preset(TrainConfig(), preset or "default"), "hacl train"
        )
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
        if resume is not None:
            _note_versions([Path(resume)])
            run_dir = resume_training(Path(resume), iterations, progress, max_minutes)
        else:
            run_dir = run_training(config, progress)
    finally:  # so that an interruption's line starts on a line of its own
        for bar in bars:
            bar.close()
    print(f"run folder: {run_dir}  (report.md, training.png, checkpoints/last.pt, config.yaml, TensorBoard events)")
    print(f"next: hacl eval {run_dir}  |  hacl play {run_dir} --vx 1 --video go1.mp4")


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if args[:1] == ["train"]:
            train(args[1:])
            return 0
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
