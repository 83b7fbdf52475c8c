"""Which code produced a result: the git commit of the package's checkout, the versions of the libraries that
decide what is learned, and each run's record of both."""

from __future__ import annotations

import platform
import subprocess
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path

import torch

COMMITS_FILE = "commits.txt"
"""In a run folder: one line per training invocation,
``<iteration it started at>\t<commit>\t<versions>\t<machine>``."""
TRACKED = ("mujoco", "torch", "rsl-rl-lib")
"""The libraries whose version is recorded with every training invocation: the physics, the maths, the PPO."""


def commit() -> str:
    """The git commit of the code that runs (marked if the package's files have changes: results and docs
    written beside it do not count), or why it is unknown."""
    here = Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, check=True)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", "."],  # the package's own files
            cwd=here,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return head.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")


def versions() -> str:
    """``mujoco=4.1.0 torch=2.13.0 rsl-rl-lib=5.5.2``: the installed versions of :data:`TRACKED`."""
    found = []
    for name in TRACKED:
        try:
            found.append(f"{name}={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name}=none")
    return " ".join(found)


def machine() -> str:
    """``AMD EPYC (AVX512) | 2 threads``: the CPU, the vector instructions torch's kernels dispatch to, and torch's
    threads. Two hosts of one CPU name with other instructions (AVX2, AVX512) round differently, so a fixed-seed
    run is bit-exact only on the same machine string and :func:`versions`."""
    cpuinfo = Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    cpu = next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), platform.machine())
    return f"{cpu} ({torch.backends.cpu.get_cpu_capability()}) | {torch.get_num_threads()} threads"


def record_commit(run_dir: Path, iteration: int) -> None:
    """Append the commit, versions and machine that train ``run_dir`` from ``iteration`` on (one line per
    invocation)."""
    with open(Path(run_dir) / COMMITS_FILE, "a") as f:
        f.write(f"{iteration}\t{commit()}\t{versions()}\t{machine()}\n")


def _records(run_dir: Path) -> list[tuple[str, str]]:
    """(commit, versions) of each recorded invocation ('' where a line predates the versions)."""
    path = Path(run_dir) / COMMITS_FILE
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        if "\t" in line:
            _, sha, recorded = [*line.split("\t"), ""][:3]
            records.append((sha, recorded))
        elif " " in line:  # written before the versions were: "<iteration> <commit>"
            records.append((line.split(" ", 1)[1], ""))
    return records


def trained_commits(run_dir: Path) -> list[str]:
    """The commits a run was trained with, each once, in the order its invocations used them; ['unknown'] if
    the folder does not say."""
    records = _records(run_dir)
    if not records:
        legacy = Path(run_dir) / "commit.txt"  # run folders written before every invocation was recorded
        return [legacy.read_text().strip() if legacy.exists() else "unknown"]
    return list(dict.fromkeys(sha for sha, _ in records))


def trained_at(run_dir: Path) -> str:
    """The commit a run was trained with; several, comma-separated, if its invocations differ; else 'unknown'."""
    return ", ".join(trained_commits(run_dir))


def distinct_commits(run_dirs: Iterable[Path]) -> list[str]:
    """Each commit once, sorted, over several runs (a resumed run may name several)."""
    return sorted({sha for run_dir in run_dirs for sha in trained_commits(run_dir)})


def version_note(run_dir: Path) -> str | None:
    """One line when ``run_dir`` was last trained with other versions of :data:`TRACKED` than these, else None."""
    recorded = [v for _, v in _records(run_dir) if v]
    if not recorded or recorded[-1] == versions():
        return None
    return f"{run_dir} was trained with {recorded[-1]}; this install has {versions()}"
