"""Fault injection through the CLI: every bad input, damaged checkpoint and misused folder is one
line on stderr, no traceback, a non-zero exit, and the files that were there before are byte-identical.

The cases run as ``hacl.cli.main`` calls inside one child Python (one import of torch and MuJoCo instead of
one per case); each case's exit code and stderr come back as JSON.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import torch

from hacl.errors import HaclError
from hacl.experiments.sweep import POOL_LOCK
from hacl.training.run_folder import checkpoint_path, load_checkpoint, save_checkpoint

TINY = ["--env.num-envs", "8", "--policy.hidden-dims", "16", "--ppo.num-steps-per-env", "4"]

DRIVER = """
import contextlib, io, json, sys, traceback
from hacl.cli import main
outcomes = []
for args in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err):  # stdout stays: tyro writes its errors differently without it
        try:
            code = main(args)
        except BaseException:
            traceback.print_exc(file=err)
            code = -1
    outcomes.append([code, err.getvalue()])
print(json.dumps(outcomes))
"""


def _snapshot(root):
    return {p: p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _run_cases(cases):
    result = subprocess.run(
        [sys.executable, "-c", DRIVER, json.dumps([args for args, _ in cases])],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def _assert_each_is_one_line_and_touches_nothing(root, cases):
    """Every case exits non-zero with one line that says what it should, and no file under ``root`` changes."""
    before = _snapshot(root)
    outcomes = _run_cases(cases)
    for (args, says), (code, stderr) in zip(cases, outcomes, strict=True):
        lines = stderr.strip().splitlines()
        assert code not in (0, -1) and "Traceback" not in stderr, (args, stderr)
        assert len(lines) == 1 and says in lines[0], (args, stderr)
    assert _snapshot(root) == before


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A 2-iteration run folder and damaged copies of its checkpoint."""
    from hacl.cli import main

    root = tmp_path_factory.mktemp("faults")
    assert main(["train", *TINY, "--iterations", "2", "--log-dir", str(root), "--run-name", "run"]) == 0
    run = root / "run"
    state = load_checkpoint(checkpoint_path(run))
    damaged = {
        "missing_key": {k: v for k, v in state.items() if k != "student"},
        "wrong_shape": state
        | {"ppo": state["ppo"] | {"actor_state_dict": _reshaped(state["ppo"]["actor_state_dict"])}},
        "wrong_type": state | {"config": state["config"] | {"iterations": "many"}},
        "other_robot": state | {"robot": "go2"},
    }
    for name, broken in damaged.items():
        (root / name / "checkpoints").mkdir(parents=True)
        torch.save(broken, checkpoint_path(root / name))
    (root / "leftovers").mkdir()
    (root / "leftovers" / "notes.txt").write_text("someone's files")
    (root / "a_file").write_text("not a folder")
    (root / "export").mkdir()
    (root / "export" / "policy.pt").write_bytes(b"an earlier export")
    (root / "truncated" / "checkpoints").mkdir(parents=True)
    checkpoint_path(root / "truncated").write_bytes(checkpoint_path(run).read_bytes()[:1000])
    (root / "earlier.mp4").write_bytes(b"an earlier video")
    return root


def _reshaped(weights):
    first = next(iter(weights))
    return weights | {first: torch.zeros(3, 3)}


@pytest.mark.integration
def test_every_fault_is_one_line_nonzero_and_touches_nothing(finished_run):
    root = finished_run
    run = str(root / "run")
    logs = ["--log-dir", str(root)]
    cases = [
        # 1. memory
        (["train", "--env.num-envs", "10000000", "--iterations", "3", *logs], "GiB available"),
        # 3. tracebacks before
        (["train", *TINY, *logs, "--curriculum.kappa", "abc"], "kappa"),
        (["train", *TINY, *logs, "--ppo.num-mini-batches", "0"], "num_mini_batches"),
        (["train", *TINY, *logs, "--ppo.num-learning-epochs", "0"], "num_learning_epochs"),
        (["train", *TINY, *logs, "--policy.activation", "foo"], "activation"),
        (["train", *TINY, *logs, "--ppo.learning-rate", "-1"], "learning_rate"),
        (["train", *TINY, *logs, "--env.robot", "!!python/object/apply:os.system ['true']"], "unknown robot"),
        (
            ["train", "--resume", run, "--iterations", "abc"],
            "--iterations: no type matching INT could be instantiated from ['abc']",
        ),
        (["train", "--resume", run, "--max-minutes", "nan"], "--max-minutes needs a positive float"),
        (["train", *TINY, *logs, "--max-minutes", "nan"], "max_minutes must be positive"),
        (["play", run, "--video", str(root / "a_file" / "v.mp4")], "is in the way"),
        (["eval", run, "--out", str(root / "a_file"), "--episodes", "1"], "is a file"),
        (["eval", str(root / "missing_key")], "has no 'student'"),
        (["eval", str(root / "wrong_shape")], "does not fit"),
        (["train", "--resume", str(root / "wrong_shape"), "--iterations", "3"], "does not fit"),
        (["eval", str(root / "wrong_type")], "iterations"),
        # 4. nonsense accepted before
        (["train", *TINY, *logs, "--env.action-clip", "-1"], "action_clip"),
        (["train", *TINY, *logs, "--env.joint-damping", "menagerie"], "--env.joint-damping"),
        (["train", *TINY, *logs, "--env.joint-damping=-1"], "joint_damping must be a number >= 0"),
        (["play", run, "--vx", "nan"], "is not a command"),
        (["play", run, "--vx", "inf"], "is not a command"),
        (["play", run, "--vx", "1e9"], "is not a command"),
        (["play", run, "--duration-s", "0"], "duration_s must lie in"),
        (["play", run, "--duration-s", "-1"], "duration_s must lie in"),
        (["eval", run, "--vx", "nan"], "is not a command"),
        (["play", run, "--video", str(root / "v.mp4"), "--width", "0"], "width and height"),
        (["eval", str(root / "other_robot")], "says robot 'go2'"),
        # 5. folders
        (["train", *TINY, *logs, "--run-name", "leftovers", "--iterations", "1"], "holds files but no checkpoint"),
        (["train", *TINY, *logs, "--run-name", "run", "--iterations", "1"], "already holds a run"),
        (["train", *TINY, *logs, "--run-name", "../../escaped"], "must be a folder name"),
        (["export", run, "--out", str(root / "export")], "--force"),
        # 6. silent no-ops
        (["train", "--resume", run, "--preset", "cpu"], "--preset and --curriculum cannot change it"),
        (["train", "--resume", run, "--iterations", "1"], "nothing to do"),
        (["train", "--resume", run, "--iterations", "0"], "--iterations needs a positive int"),
        # 8. misleading messages
        (["eval", str(root / "run" / "report.md")], "is not a run folder (it is a file)"),
    ]
    _assert_each_is_one_line_and_touches_nothing(root, cases)
    assert not (root.parent / "escaped").exists()


def test_a_full_disk_during_a_save_keeps_the_previous_checkpoint_and_no_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    save_checkpoint({"iteration": 1}, path)
    previous = path.read_bytes()

    def fill_the_disk(obj, target):
        with open(target, "wb") as f:
            f.write(b"\0" * 4096)  # a partial file, then the disk is full
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(torch, "save", fill_the_disk)
    with pytest.raises(HaclError, match=r"No space left on device.*previous checkpoint is kept"):
        save_checkpoint({"iteration": 2}, path)
    assert path.read_bytes() == previous
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last.pt"]


@pytest.mark.integration
def test_round_two_faults_are_one_line_nonzero_and_touch_nothing(finished_run):
    root = finished_run
    run = str(root / "run")
    logs = ["--log-dir", str(root)]
    cases = [
        (["eval", run, "--checkpoint", "../../../etc/passwd"], "has no checkpoint"),
        (["export", run, "--out", str(root / "a_file")], "is a file"),
        (["export", run, "--checkpoint", "missing.pt", "--out", str(root / "new_export")], "has no checkpoint"),
        (["experiment", "table2", "--scale", "smoke", "--max-runs", "-1"], "max_runs must be >= 0"),
        (["experiment", "table2", "--scale", "smoke", "--workers", "0"], "workers and cpus_per_trial"),
        (["testbed", "--num-seeds", "0"], "--num-seeds, --env.num-envs and --iterations must be >= 1"),
        (["testbed", "--samplers", "nope"], "unknown curriculum 'nope'"),
        (["select", run, "--every", "0"], "every must be >= 1"),
        (["train", *TINY, *logs, "--iterations", "-5"], "iterations and save_interval must be >= 1"),
        (["train", *TINY, *logs, "--seed", "abc"], "--seed"),
        (["train", *TINY, *logs, "--grid.bins", "0", "10", "10"], "needs at least 1 cell"),
        (
            ["train", *TINY, *logs, "--curriculum.weight-rule", "bump", "--curriculum.local-range", "-1", "0", "0"],
            "local_range",
        ),
        (
            ["train", *TINY, *logs, "--curriculum", "grid_adaptive", "--curriculum.initial-cells", "middle"],
            "initial-cells",
        ),
        (["play", run, "--wz", "nan"], "is not a command"),
        (["eval", run, "--no-such-option", "1"], "unrecognized options --no-such-option 1"),
        (["play"], "missing run"),
        (["play", run, "--viewer"], "--viewer needs a display"),
        (["export", run, "--out"], "--out needs a value"),
        (["train", *TINY, *logs, "--preset", "tpu"], "--preset: 'tpu' is not one of"),
        (["train", *TINY, *logs, "--policy.activation", "sine"], "--policy.activation: 'sine' is not one of elu"),
        (["eval", run, "--episodes", "0"], "episodes >= 1"),
        (["eval", str(root / "truncated")], "not a readable hacl checkpoint"),
        (["train", "--resume", str(root / "truncated"), "--iterations", "5"], "not a readable hacl checkpoint"),
        (["play", run, "--video", str(root / "run" / "report.md")], "must end in .mp4 or .gif"),
        (["play", run, "--video", str(root / "earlier.mp4")], "pass --force to replace it"),
    ]
    _assert_each_is_one_line_and_touches_nothing(root, cases)
    assert not (root / "new_export").exists()


def _read_in_background(stream) -> tuple[list[str], threading.Thread]:
    """A list that fills with what ``stream`` yields, read by a daemon thread (so the test can watch it)."""
    chunks: list[str] = []

    def read() -> None:
        for chunk in iter(lambda: stream.read(1), ""):
            chunks.append(chunk)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return chunks, reader


@pytest.mark.integration
def test_ctrl_c_finishes_the_iteration_saves_and_resumes(tmp_path):
    args = [*TINY, "--iterations", "500", "--save-interval", "1000", "--log-dir", str(tmp_path), "--run-name", "r"]
    child = subprocess.Popen(
        [sys.executable, "-m", "hacl.cli", "train", *args], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True
    )
    bar, reader = _read_in_background(child.stderr)
    try:
        deadline = time.time() + 120
        while "it=2/500" not in "".join(bar):  # the progress bar: two iterations in, none checkpointed
            assert time.time() < deadline and child.poll() is None
            time.sleep(0.05)
        second = subprocess.run(  # a second trainer on the same folder is refused while the first trains
            [sys.executable, "-m", "hacl.cli", "train", "--resume", str(tmp_path / "r"), "--iterations", "600"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert second.returncode == 2 and f"is being trained by process {child.pid}" in second.stderr
        assert len(second.stderr.strip().splitlines()) == 1
        child.send_signal(signal.SIGINT)
        child.wait(timeout=120)
        reader.join(timeout=10)  # the stream's end: everything the child wrote has been read
        stderr = "".join(bar)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130
    assert "Traceback" not in stderr and "hacl: interrupted: SIGINT at iteration" in stderr
    state = load_checkpoint(checkpoint_path(tmp_path / "r"))
    assert 1 <= state["iteration"] < 500 and (tmp_path / "r" / "report.md").exists()
    assert not (tmp_path / "r" / ".training.pid").exists()  # released on the way out
    from hacl.cli import main

    assert main(["train", "--resume", str(tmp_path / "r"), "--iterations", str(state["iteration"] + 1)]) == 0
    assert load_checkpoint(checkpoint_path(tmp_path / "r"))["iteration"] == state["iteration"] + 1


@pytest.mark.integration
def test_round_three_faults_are_one_line_nonzero_and_touch_nothing(finished_run, tmp_path):
    """A checkpoint from a newer hacl, and a second sweep on a pool another one trains in."""
    root = finished_run
    newer = load_checkpoint(checkpoint_path(root / "run")) | {"format": "hacl-checkpoint-99"}
    (tmp_path / "newer" / "checkpoints").mkdir(parents=True)
    torch.save(newer, checkpoint_path(tmp_path / "newer"))
    pool = tmp_path / "pool"
    (pool / "smoke").mkdir(parents=True)
    (pool / "smoke" / POOL_LOCK).write_text(str(os.getpid()))  # this test's process: alive while the cases run
    sweep = ["experiment", "fig3", "--scale", "smoke", "--runs", str(pool), "--out", str(tmp_path / "out")]
    cases = [
        (["eval", str(tmp_path / "newer")], "was written by another hacl version (hacl-checkpoint-99"),
        (["train", "--resume", str(tmp_path / "newer")], "was written by another hacl version (hacl-checkpoint-99"),
        (sweep, f"another hacl experiment (pid {os.getpid()}) is training in"),
    ]
    _assert_each_is_one_line_and_touches_nothing(tmp_path, cases)
    assert not (tmp_path / "out").exists()
