"""Trials (train, then evaluate, one run folder each) and the engines that run many: local or Ray Tune.

A trial is fully described by plain data (its TrainConfig and EvalConfig), writes only under its
absolute run folder, and is idempotent: a finished trial (``eval/eval.json`` present) is reused, a
trial with checkpoints resumes from ``last.pt``, anything else trains from scratch. So an interrupted
sweep, run again, redoes only what is missing, and the same trials give the same folders whichever
engine ran them. A trial that raises is retried once, then reported as failed: never dropped.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import dataclasses
import json
import multiprocessing
import os
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import yaml

from hacl import provenance
from hacl.errors import HaclError, TrainingInterrupted
from hacl.evaluation.report import evaluate_run
from hacl.experiments.trial import Trial
from hacl.plotting import write_csv
from hacl.serialization import build_config, plain, portable
from hacl.training.config import TrainConfig
from hacl.training.run_folder import checkpoint_path, iteration_name, load_checkpoint
from hacl.training.runs import Progress, ProgressFn, resume_training, run_training

ATTEMPTS = 2
PROGRESS_EVERY = 50
"""A training trial prints a line every this many iterations, so that the log of a long sweep says where it is."""


@dataclass(frozen=True)
class Outcome:
    name: str
    ok: bool
    attempts: int
    error: str = ""


def record_dir(trial: Trial) -> Path:
    """Where a trial's record of what trained it is read: its archive when it has one (a committed result
    outlives its run folder), else its run folder."""
    return trial.archive if is_archived(trial) else trial.run_dir


def trained_at(trial: Trial) -> str:
    """The commit (or commits, if resumed at others) a trial's run was trained with."""
    return provenance.trained_at(record_dir(trial))


def is_done(trial: Trial) -> bool:
    """Evaluated: in its archive (a committed result, never retrained) or in its run folder."""
    return is_archived(trial) or (trial.run_dir / "eval" / "eval.json").exists()


def is_archived(trial: Trial) -> bool:
    return trial.archive is not None and (trial.archive / "eval" / "eval.json").exists()


ARCHIVED = ("report.md", provenance.COMMITS_FILE)
"""Copied as they are (the config is archived without the machine's paths)."""
HISTORY_CSV = "history.csv"
"""In an archive: the run's per-iteration training and curriculum scalars (its checkpoint's history)."""


PARTIAL = ".partial"
"""Suffix of an archive being written: it takes its name only once whole, so a sweep killed while archiving
leaves no archive that looks finished (the next call archives the run again)."""


def needs_archiving(trial: Trial) -> bool:
    """Finished in its run folder but not archived (a sweep killed while archiving it)."""
    return trial.archive is not None and not is_archived(trial) and (trial.run_dir / "eval" / "eval.json").exists()


def archive_run(trial: Trial) -> None:
    """Copy what a finished trial's table needs and a reader checks (config, commits, report, evaluations and the
    per-iteration history as CSV) from its run folder to ``trial.archive``; checkpoints stay behind. Written
    aside and renamed into place once whole."""
    run_dir, final = trial.run_dir, trial.archive
    archive = final.with_name(final.name + PARTIAL)
    shutil.rmtree(archive, ignore_errors=True)  # what a killed archiving left
    archive.mkdir(parents=True)
    for name in ARCHIVED:
        if (run_dir / name).exists():
            shutil.copy2(run_dir / name, archive / name)
    config = portable(yaml.safe_load((run_dir / "config.yaml").read_text()))
    (archive / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    for folder in sorted(run_dir.glob("eval*")):
        (archive / folder.name).mkdir(exist_ok=True)
        for name in ("eval.json", "eval.md"):
            if (folder / name).exists():  # the run named as its folder, not by the machine's path
                text = (folder / name).read_text().replace(str(run_dir), run_dir.name)
                (archive / folder.name / name).write_text(text)
    write_csv(archive / HISTORY_CSV, load_checkpoint(checkpoint_path(run_dir))["history"])
    if final.exists():
        shutil.rmtree(final)
    os.replace(archive, final)


POOL_LOCK = ".hacl-experiment.lock"
"""In a pool while a sweep trains in it: the sweep's process id."""


@contextlib.contextmanager
def pool_lock(pool: Path):
    """One sweep trains in a pool at a time: a second is refused in one line; a lock whose process is gone (a
    sweep killed with -9) is taken over."""
    pool.mkdir(parents=True, exist_ok=True)
    lock = pool / POOL_LOCK
    while True:
        try:
            handle = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            holder = _holder(lock)
            if holder is not None:
                raise HaclError(
                    f"another hacl experiment (pid {holder}) is training in {pool}; let it finish, or give this one "
                    "another --runs"
                ) from None
            lock.unlink(missing_ok=True)
            continue
        with os.fdopen(handle, "w") as f:
            f.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


def _holder(lock: Path) -> int | None:
    """The live process that holds ``lock``, or None (gone, or the lock unreadable: stale)."""
    try:
        pid = int(lock.read_text().strip())
        os.kill(pid, 0)
    except PermissionError:  # alive, another user's
        return pid
    except (OSError, ValueError):
        return None
    return pid


def history_of(trial: Trial) -> list[dict[str, float]]:
    """A done trial's per-iteration history: from its archive, else its checkpoint, else the run folder's own
    history.csv (a committed archive read as the run folder, as with the default ``--runs``)."""
    folder = trial.archive if is_archived(trial) else trial.run_dir
    if folder == trial.run_dir and checkpoint_path(trial.run_dir).exists():
        return load_checkpoint(checkpoint_path(trial.run_dir))["history"]
    with open(folder / HISTORY_CSV, newline="") as f:
        return [{k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]


def evaluation_of(trial: Trial) -> dict[str, Any]:
    """A done trial's ``eval.json``: from its archive, else its run folder."""
    folder = trial.archive if is_archived(trial) else trial.run_dir
    return json.loads((folder / "eval" / "eval.json").read_text())


def run_trial(trial: Trial) -> dict[str, Any]:
    """Train (or resume, or reuse) and evaluate one trial; returns its eval.json content."""
    torch.set_num_threads(trial.threads)
    run_dir = trial.run_dir
    if not Path(run_dir).is_absolute():
        raise HaclError(f"trial {trial.name}: run folders must be absolute paths, got {run_dir}")
    if is_done(trial):
        return evaluation_of(trial)
    train = dataclasses.replace(
        trial.train,
        env=dataclasses.replace(
            trial.train.env, solver=dataclasses.replace(trial.train.env.solver, nthread=trial.threads)
        ),
    )
    saved = run_dir / "config.yaml"
    if saved.exists() and _identity(yaml.safe_load(saved.read_text())) != _identity(plain(train)):
        raise HaclError(f"{run_dir} holds a run with another config than trial {trial.name}: move it away")
    last = checkpoint_path(run_dir)
    progress = trial_progress(trial.name)
    if last.exists():
        trained = load_checkpoint(last)["iteration"]
        if trained < train.iterations:
            say(f"{trial.name}: resumes at iteration {trained} of {train.iterations}")
            resume_training(run_dir, progress_fn=progress)
    else:  # a trial folder without a checkpoint (killed before its first save) is the sweep's own: start over
        if run_dir.exists():
            shutil.rmtree(run_dir)
        say(f"{trial.name}: trains {train.iterations} iterations")
        run_training(train, progress)
    for iteration in trial.evaluated_at:
        out = run_dir / f"eval_{iteration}"
        if iteration < train.iterations and not (out / "eval.json").exists():
            say(f"{trial.name}: evaluates iteration {iteration}")
            at = dataclasses.replace(trial.evaluate, checkpoint=iteration_name(iteration))
            evaluate_run(run_dir, at, out)
    say(f"{trial.name}: evaluates iteration {train.iterations}")
    evaluation = evaluate_run(run_dir, trial.evaluate)
    if trial.archive is not None:
        archive_run(trial)
    return evaluation


def say(line: str) -> None:
    """A sweep's progress line, flushed: its log is usually a file."""
    print(line, flush=True)


def trial_progress(name: str) -> ProgressFn:
    """A line every PROGRESS_EVERY iterations and at the last: the iteration, env-steps/s and the box's vx_max."""

    def progress(step: Progress) -> None:
        if step.iteration % PROGRESS_EVERY == 0 or step.iteration == step.until:
            say(
                f"{name}: iteration {step.iteration}/{step.until}, "
                f"{step.metrics['perf/env_steps_per_s']:.0f} env-steps/s, "
                f"box vx_max {step.metrics['curriculum/vx_max']:.1f} m/s, {step.elapsed_s / 60:.1f} min"
            )

    return progress


def _identity(config: dict[str, Any]) -> dict[str, Any]:
    """A run's config, resolved, without where it ran and logged (threads, device, logger) and the preset's name
    (a record, absent from run folders written before it was): trials are the same wherever they run."""
    config = plain(build_config(TrainConfig, config, "a trial's config").resolved())  # older folders: placeholders
    config["env"]["solver"].pop("nthread", None)
    config.pop("device", None)
    config.pop("preset", None)
    config.pop("logger", None)
    config.pop("wandb_project", None)
    return config


def failure_line(err: BaseException) -> str:
    """A trial's failure as one readable line: the message of a HaclError; otherwise the exception's type,
    the first line of its message and where it was raised (file:line)."""
    message = str(err).strip().splitlines()[0] if str(err).strip() else ""
    if isinstance(err, HaclError):
        return message
    frames = traceback.extract_tb(err.__traceback__)
    where = f" (at {Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return f"{type(err).__name__}: {message}{where}" if message else f"{type(err).__name__}{where}"


def _attempt(trial: Trial) -> Outcome:
    """Run a trial with one retry; the error of the last attempt is kept. A signal (Ctrl-C, SIGTERM) is not a
    failure: it stops the sweep, with the trial's checkpoint written for the next invocation to resume."""
    error = ""
    start = time.perf_counter()
    for attempt in range(1, ATTEMPTS + 1):
        try:
            run_trial(trial)
            say(f"{trial.name}: done in {(time.perf_counter() - start) / 60:.1f} min")
            return Outcome(trial.name, True, attempt)
        except TrainingInterrupted:
            raise
        except Exception as err:  # a trial's failure must not stop the sweep: it is reported instead
            error = failure_line(err)
            say(f"{trial.name}: attempt {attempt} of {ATTEMPTS} failed: {error}")
    return Outcome(trial.name, False, ATTEMPTS, error)


def _attempt_plain(data: dict[str, Any]) -> Outcome:
    return _attempt(Trial.from_plain(data))


@dataclass(frozen=True)
class LocalEngine:
    """This machine: trials one after another (workers=1) or in a pool of spawned processes."""

    workers: int = 1

    def run(self, trials: list[Trial]) -> list[Outcome]:
        if self.workers <= 1:
            return [_attempt(trial) for trial in trials]
        context = multiprocessing.get_context("spawn")  # no forked torch / MuJoCo thread state
        with concurrent.futures.ProcessPoolExecutor(self.workers, mp_context=context) as pool:
            return list(pool.map(_attempt_plain, [t.to_plain() for t in trials]))


@dataclass(frozen=True)
class RayEngine:
    """Ray Tune: a local Ray (``num_cpus``) or an existing cluster (``address``); ``pip install 'hacl[ray]'``."""

    address: str | None = None
    num_cpus: int | None = None
    cpus_per_trial: int = 1
    storage: Path = Path("results/ray")

    def run(self, trials: list[Trial]) -> list[Outcome]:
        try:
            import ray
            from ray import tune
        except ImportError:
            raise HaclError("the ray engine needs Ray Tune: pip install 'hacl[ray]'") from None
        if not ray.is_initialized():
            ray.init(address=self.address, num_cpus=self.num_cpus, include_dashboard=False, log_to_driver=False)
        tuner = tune.Tuner(
            tune.with_resources(_ray_trainable, {"cpu": self.cpus_per_trial}),
            param_space={"trial": tune.grid_search([t.to_plain() for t in trials])},
            run_config=tune.RunConfig(
                storage_path=str(Path(self.storage).absolute()),
                failure_config=tune.FailureConfig(max_failures=0),
                verbose=0,
            ),
        )
        grid = tuner.fit()
        by_name = {}
        for result in grid:
            name = result.config["trial"]["name"]
            metrics = result.metrics or {}
            by_name[name] = Outcome(
                name,
                bool(metrics.get("ok")),
                int(metrics.get("attempts", ATTEMPTS)),
                str(metrics.get("error", result.error or "")),
            )
        return [by_name.get(t.name, Outcome(t.name, False, 0, "Ray returned no result")) for t in trials]


def _ray_trainable(config: dict[str, Any]) -> dict[str, Any]:
    outcome = _attempt_plain(config["trial"])
    return {"ok": outcome.ok, "attempts": outcome.attempts, "error": outcome.error}
