"""``hacl train`` and ``hacl train --resume``: a run folder trained to its end, with its report."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from hacl.errors import HaclError, TrainingInterrupted
from hacl.provenance import record_commit
from hacl.training.config import TrainConfig
from hacl.training.report import write_report
from hacl.training.run_folder import (
    LAST,
    check_not_training,
    check_resumable,
    checkpoint_iteration,
    checkpoint_path,
    config_from_checkpoint,
    iteration_checkpoints,
    load_checkpoint,
    prepare_run_dir,
    run_checkpoint,
    training_lock,
)
from hacl.training.trainer import Progress, ProgressFn, Trainer

__all__ = ["Progress", "ProgressFn", "resume_training", "run_training"]


def _train_and_report(trainer: Trainer, run_dir: Path, progress_fn: ProgressFn | None) -> None:
    """Train to the end of the trainer's (resolved) config, or its budget, or a signal, then write the report; a
    signal ends in TrainingInterrupted."""
    record_commit(run_dir, trainer.iteration)
    trainer.train(trainer.config.iterations, run_dir, progress_fn)
    write_report(run_dir, trainer.config, trainer.history)
    if trainer.stop_requested is not None:
        raise TrainingInterrupted(
            f"{trainer.stop_requested} at iteration {trainer.iteration}: checkpoint and report written; "
            f"`hacl train --resume {run_dir}` continues"
        )


def run_training(config: TrainConfig, progress_fn: ProgressFn | None = None) -> Path:
    """``hacl train``: a new run folder with config, TensorBoard scalars, checkpoints and report.md."""
    trainer = Trainer(config)  # bad names and values fail here, before the run folder exists
    run_dir = prepare_run_dir(trainer.config)  # resolved: the robot's values, not placeholders
    with training_lock(run_dir):
        _train_and_report(trainer, run_dir, progress_fn)
    return run_dir


def resume_training(
    run_dir: Path,
    iterations: int | None = None,
    progress_fn: ProgressFn | None = None,
    max_minutes: float | None = None,
    checkpoint: str = LAST,
) -> Path:
    """``hacl train --resume RUN``: continue RUN from ``checkpoint`` (default checkpoints/last.pt) to
    ``iterations`` (default: the run's), within ``max_minutes`` of this invocation (default: the run's budget, if
    it had one). An earlier checkpoint resumes only once the later ones are gone: nothing is overwritten."""
    run_dir = Path(run_dir)
    check_not_training(run_dir)  # before anything else: its checkpoints may be mid-write
    last = run_checkpoint(run_dir, checkpoint)
    state = load_checkpoint(last)
    check_resumable(state, last)  # before any env is built
    if checkpoint != LAST:  # last.pt may lag the newest iter_ file of a run killed between the two saves
        check_nothing_after(run_dir, state["iteration"], checkpoint)
    saved = config_from_checkpoint(state, last)
    config = dataclasses.replace(
        saved,
        iterations=iterations or saved.iterations,
        max_minutes=max_minutes if max_minutes is not None else saved.max_minutes,
        log_dir=run_dir.parent,
        run_name=run_dir.name,
    )
    if config.iterations <= state["iteration"]:
        raise HaclError(
            f"nothing to do: {run_dir} is at iteration {state['iteration']} and --iterations is {config.iterations}"
            " (pass a larger --iterations)"
        )
    trainer = Trainer(config)
    with training_lock(run_dir):
        trainer.load(last)
        _train_and_report(trainer, run_dir, progress_fn)
    return run_dir


def check_nothing_after(run_dir: Path, iteration: int, checkpoint: str) -> None:
    """One line if ``run_dir`` holds checkpoints past ``iteration``, which resuming from it would overwrite."""
    later = [p.name for p in iteration_checkpoints(run_dir) if checkpoint_iteration(p) > iteration]
    final = checkpoint_path(run_dir)
    if final.exists() and load_checkpoint(final)["iteration"] > iteration:
        later.append(LAST)
    if later:
        raise HaclError(
            f"{run_dir} has {len(later)} checkpoint(s) after {checkpoint} ({', '.join(later)}): resuming from it "
            "would overwrite them; delete them first (or resume a copy of the folder without them)"
        )
