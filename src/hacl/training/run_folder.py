"""The run folder and the checkpoint format: the one module that knows where a run's files are and what a
checkpoint holds.

A run folder ``<log_dir>/<run_name>/`` holds ``config.yaml``, TensorBoard events, ``report.md`` with
``training.png`` and ``training.csv``, and ``checkpoints/`` (``iter_NNNNN.pt`` every save interval and
``last.pt``). A checkpoint is a dict of tensors and plain values (``weights_only=True`` loads it) whose
top-level keys and types are ``CHECKPOINT_KEYS``; anything else is refused with one line before any of
it is used. Saves go to a temporary name that is renamed, so a kill never leaves a half-written
checkpoint, and a failed save (a full disk) removes its partial file and keeps the previous one.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
import yaml

from hacl.curricula.base import curriculum_from_config
from hacl.envs.config import MODEL_DAMPING
from hacl.errors import HaclError
from hacl.provenance import COMMITS_FILE, commit, versions
from hacl.serialization import build_config, plain, portable
from hacl.training.config import TrainConfig

CHECKPOINT_FORMAT = "hacl-checkpoint-3"


def _with_the_models_joint_damping(config: dict[str, Any]) -> dict[str, Any]:
    """A format-2 config: its ``env.joint_damping`` None (or absent) meant the model's damping, which
    format 3 names 'model' (None became the robot's)."""
    env = config.get("env", {})
    if not isinstance(env, dict) or env.get("joint_damping") is not None:
        return config  # a damaged env is build_config's to name
    return {**config, "env": {**env, "joint_damping": MODEL_DAMPING}}


OLDER_FORMATS: dict[str, Callable[[dict[str, Any]], dict[str, Any]]] = {
    "hacl-checkpoint-2": _with_the_models_joint_damping,
}
"""The formats this version still reads, each with what turns its saved config into this format's, so that
an older run evaluates and resumes with the physics it was trained with."""
CHECKPOINTS = "checkpoints"
LAST = "last.pt"
CHECKPOINT_KEYS: dict[str, type | tuple[type, ...]] = {
    "format": str,
    "robot": str,
    "policy_obs_dim": int,
    "config": dict,
    "iteration": int,
    "ppo": dict,
    "learning_rate": (float, int),
    "student": dict,
    "curriculum": dict,
    "env": dict,
    "torch_rng": torch.Tensor,
    "history": list,
}
"""Every top-level key of a checkpoint and the type its value must have."""
POLICY_ONLY = "policy_only"
"""Set in a policy folder's checkpoint (:func:`policy_checkpoint`): the student and teacher, nothing to resume."""


TRAINING_LOCK = ".training.pid"
"""In a run folder while a process trains it: that process's id (a second trainer on the folder is refused)."""


@contextlib.contextmanager
def training_lock(run_dir: Path):
    """Hold ``run_dir`` for this process while it trains; one line if a live process already holds it (a lock
    whose process has died is taken over)."""
    check_not_training(run_dir)
    path = Path(run_dir) / TRAINING_LOCK
    path.write_text(f"{os.getpid()}\n")
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def check_not_training(run_dir: Path) -> None:
    """One line if another live process is training ``run_dir`` now."""
    path = Path(run_dir) / TRAINING_LOCK
    try:
        pid = int(path.read_text().strip())
    except (OSError, ValueError):
        return
    if pid == os.getpid():
        return
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return  # that process is gone: the lock is stale
    except PermissionError:
        pass  # alive, someone else's
    raise HaclError(
        f"{run_dir} is being trained by process {pid}: wait for it or stop it (or delete {TRAINING_LOCK} if {pid} "
        "is not a hacl training)"
    )


def check_resumable(state: dict[str, Any], path: Path) -> None:
    """One line if ``state`` is a policy folder's checkpoint, which holds nothing to resume from."""
    if state.get(POLICY_ONLY):
        raise HaclError(f"{path} holds an exported policy, not a run to resume (its optimiser and env are not kept)")


def policy_checkpoint(state: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint with only what evaluation, video and export need (the teacher's actor, the student's
    adaptation module, the config and the logged history): a few MB instead of the run's optimiser, critic,
    curriculum and env state. Marked :data:`POLICY_ONLY`, so that a resume refuses it in one line. Its config's
    ``log_dir`` is ``.``: a shipped policy names no path of the machine it trained on."""
    return state | {
        "config": portable(state["config"]),
        "ppo": {"actor_state_dict": state["ppo"]["actor_state_dict"]},
        "student": {"adaptation": state["student"]["adaptation"]},
        "curriculum": {},
        "env": {},
        POLICY_ONLY: True,
    }


def checkpoint_path(run_dir: Path, name: str = LAST) -> Path:
    """A checkpoint of a run folder by file name (``last.pt``, ``iter_00040.pt``)."""
    return Path(run_dir) / CHECKPOINTS / name


def iteration_name(iteration: int) -> str:
    return f"iter_{iteration:05d}.pt"


def iteration_checkpoints(run_dir: Path) -> list[Path]:
    """The run's ``iter_NNNNN.pt`` checkpoints, oldest first (other files in the folder are not checkpoints)."""
    paths = (Path(run_dir) / CHECKPOINTS).glob("iter_*.pt")
    return sorted((p for p in paths if p.stem.removeprefix("iter_").isdigit()), key=checkpoint_iteration)


def checkpoint_iteration(path: Path) -> int:
    """The iteration an ``iter_NNNNN.pt`` checkpoint is named after."""
    return int(Path(path).stem.removeprefix("iter_"))


def run_checkpoint(run_dir: Path, name: str = LAST) -> Path:
    """The checkpoint ``name`` of the run folder ``run_dir``, or one line saying what is missing."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise HaclError(f"{run_dir} is not a run folder" + (" (it is a file)" if run_dir.exists() else ""))
    path = checkpoint_path(run_dir, name)
    if not path.is_file():
        raise HaclError(f"{run_dir} has no checkpoint {CHECKPOINTS}/{name}")
    return path


def save_checkpoint(state: dict[str, Any], path: Path) -> None:
    """Write ``state`` to ``path`` through a temporary file; on failure remove it and say why in one line."""
    tmp = path.with_suffix(".tmp")
    try:
        torch.save(state, tmp)
        tmp.replace(path)  # never a half-written checkpoint under the real name
    except (OSError, RuntimeError) as err:
        tmp.unlink(missing_ok=True)
        reason = getattr(err, "strerror", None) or str(err).splitlines()[0]
        raise HaclError(f"could not save {path} ({reason}); the previous checkpoint is kept") from None


def copy_checkpoint(source: Path, path: Path) -> None:
    """``source``'s bytes at ``path`` (the latest checkpoint as ``last.pt``: one serialisation, two names), through a
    temporary file as :func:`save_checkpoint` writes."""
    tmp = path.with_suffix(".tmp")
    try:
        shutil.copyfile(source, tmp)
        tmp.replace(path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise HaclError(f"could not save {path} ({err.strerror or err}); the previous checkpoint is kept") from None


def load_checkpoint(path: Path) -> dict[str, Any]:
    """A hacl checkpoint, loaded with ``weights_only=True`` and checked key by key; one line for anything else."""
    try:
        state = torch.load(path, weights_only=True, map_location="cpu")
    except FileNotFoundError:
        raise HaclError(f"no checkpoint at {path}") from None
    except Exception:
        raise HaclError(f"{path} is not a readable hacl checkpoint (corrupt, or not a torch file)") from None
    found = state.get("format") if isinstance(state, dict) else None
    readable = (CHECKPOINT_FORMAT, *OLDER_FORMATS)
    if isinstance(found, str) and found.startswith("hacl-checkpoint-") and found not in readable:
        raise HaclError(f"{path} was written by another hacl version ({found}; this one reads {', '.join(readable)})")
    if found not in readable:
        raise HaclError(f"{path} is not a hacl checkpoint")
    for key, kind in CHECKPOINT_KEYS.items():
        if key not in state:
            raise HaclError(f"{path} is a damaged hacl checkpoint: it has no '{key}'")
        if not isinstance(state[key], kind) or isinstance(state[key], bool):
            raise HaclError(f"{path} is a damaged hacl checkpoint: '{key}' is a {type(state[key]).__name__}")
    return state


@contextlib.contextmanager
def restoring(path: Path):
    """Loading a checkpoint's tensors into models built from its config: a mismatch (a missing entry, a
    wrong shape or type: a damaged or edited file) becomes one line instead of torch's traceback."""
    try:
        yield
    except (KeyError, RuntimeError, TypeError, ValueError, IndexError) as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise HaclError(f"{path} does not fit its own config (damaged or edited): {reason}") from None


def config_from_checkpoint(state: dict[str, Any], path: Path | None = None) -> TrainConfig:
    """The TrainConfig a checkpoint was trained with (one line if it is not a valid one, or names another robot)."""
    saved = OLDER_FORMATS.get(state["format"], lambda config: config)(state["config"])
    config = build_config(TrainConfig, saved, f"the config in {path or 'the checkpoint'}")
    if config.env.robot != state["robot"]:
        raise HaclError(f"{path or 'the checkpoint'} says robot '{state['robot']}' but its config '{config.env.robot}'")
    return config.resolved()  # a config saved before runs stored resolved ones: its placeholders, as then


def curriculum_for(config: TrainConfig):
    """The run's curriculum, as configured (fresh state)."""
    return curriculum_from_config(config.curriculum, grid=config.grid, seed=config.seed)


def _holds_files(folder: Path) -> bool:
    return any(p.is_file() or p.is_symlink() for p in folder.rglob("*"))


def prepare_run_dir(config: TrainConfig) -> Path:
    """Create a new run's folder, failing early and clearly if it cannot be written.

    A new run never reuses a folder that holds any file (a finished run, a killed one, or someone else's
    files): only ``--resume`` continues one. Empty folders are fine.
    """
    run_dir = config.run_dir
    if run_dir.exists() and not run_dir.is_dir():
        raise HaclError(f"{run_dir} is a file, not a run folder: pick another --run-name or --log-dir")
    if run_dir.is_dir() and _holds_files(run_dir):
        if checkpoint_path(run_dir).exists():
            raise HaclError(f"{run_dir} already holds a run: pass --resume to continue it, or another --run-name")
        raise HaclError(f"{run_dir} already holds files but no checkpoint to resume: pick another --run-name")
    try:
        (run_dir / CHECKPOINTS).mkdir(parents=True, exist_ok=True)
        probe = run_dir / ".write_test"
        probe.write_bytes(b"\0" * (1 << 20))  # a full disk fails here, before any training
        probe.unlink()
    except OSError as err:
        raise HaclError(f"cannot write to {run_dir}: {err.strerror}") from None
    header = f"# trained from commit {commit()} with {versions()}; every invocation's: {COMMITS_FILE}\n"
    (run_dir / "config.yaml").write_text(header + yaml.safe_dump(plain(config), sort_keys=False))
    return run_dir
