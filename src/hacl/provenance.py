"""Which code produced a result: the git commit of the package's checkout, and each run's record of it."""

from __future__ import annotations

import subprocess
from pathlib import Path

COMMITS_FILE = "commits.txt"
"""In a run folder: one line per training invocation, ``<iteration it started at> <commit>``."""


def commit() -> str:
    """The git commit of the code that runs (with a mark if the tree has changes), or why it is unknown."""
    here = Path(__file__).parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, check=True)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return head.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")


def record_commit(run_dir: Path, iteration: int) -> None:
    """Append the commit that trains ``run_dir`` from ``iteration`` on (a resumed run gets one line per invocation)."""
    with open(Path(run_dir) / COMMITS_FILE, "a") as f:
        f.write(f"{iteration} {commit()}\n")


def trained_at(run_dir: Path) -> str:
    """The commit a run was trained with; several, comma-separated, if its invocations differ; else 'unknown'."""
    path = Path(run_dir) / COMMITS_FILE
    if not path.exists():
        legacy = Path(run_dir) / "commit.txt"  # run folders written before every invocation was recorded
        return legacy.read_text().strip() if legacy.exists() else "unknown"
    commits = [line.split(" ", 1)[1] for line in path.read_text().splitlines() if " " in line]
    return ", ".join(dict.fromkeys(commits)) or "unknown"
