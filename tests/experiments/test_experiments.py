"""Experiments at smoke scale: well-formed tables, reuse after an interruption, failures reported, engines agree."""

import csv
import dataclasses
import itertools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import typing
from pathlib import Path

import pytest

from hacl.curricula.base import curriculum_row
from hacl.errors import HaclError, TrainingInterrupted
from hacl.experiments import definitions
from hacl.experiments.run import ExperimentConfig, run_experiment
from hacl.experiments.sweep import POOL_LOCK, LocalEngine, pool_lock
from hacl.training.config import TrainConfig, apply_preset

pytestmark = pytest.mark.integration

HEADER = {
    "table2": "| curriculum |",
    "table3": "| predictor |",
    "fig3": "| curriculum |",
    "fig4": "| bins |",
    "terrain": "| terrain |",
    "motors": "| curriculum |",
    "morphology": "| robot |",
}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return tmp_path_factory.mktemp("results")


@pytest.mark.parametrize("name", list(definitions.EXPERIMENTS))
def test_every_experiment_runs_at_smoke_scale_and_writes_a_well_formed_table(name, results):
    out = run_experiment(name, ExperimentConfig(scale="smoke", out=results))
    table = (out / "table.md").read_text().splitlines()
    header = next(i for i, line in enumerate(table) if line.startswith(HEADER[name]))
    width = table[header].count("|")
    body = list(itertools.takewhile(lambda line: line.startswith("|"), table[header + 2 :]))
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(definitions.trials(name, "smoke", results))
    groups = (
        len(definitions.TERRAINS)
        if name == "terrain"
        else len({row[definitions.EXPERIMENTS[name].group_by] for row in rows})
    )
    assert len(body) == groups
    assert all(line.count("|") == width for line in body)
    assert (out / f"{name}.png").exists() and (out / "runs.json").exists()
    if name == "table2":
        assert "| 6.70 |" in table[header + 2]  # the paper's figure beside ours
    if name != "terrain":  # the whole forward sweep: one row per group, one column per command
        tracking = table.index("## Tracking at each forward command (wz = 0)")
        commands = {c[0] for c in definitions.SCALES["smoke"].evaluate.commands if c[2] == 0}
        rows_ = list(itertools.takewhile(lambda line: line.startswith("|"), table[tracking + 4 :]))
        assert rows_[0].count("|") == len(commands) + 2 and len(rows_) == groups + 2
    if name == "motors":  # every run's joints against the envelope, measured by its own evaluation
        joints = table.index("## The joints against their motors' published envelope")
        rows_ = list(itertools.takewhile(lambda line: line.startswith("|"), table[joints + 4 :]))
        assert len(rows_) == groups + 2 and all("| – |" not in line for line in rows_[2:])


def test_a_killed_experiment_reruns_only_the_missing_runs(tmp_path):
    command = [sys.executable, "-m", "hacl.cli", "experiment", "table3", "--scale", "smoke", "--out", str(tmp_path)]
    pool = tmp_path / "runs" / "smoke"
    killed = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while len(list(pool.glob("*/eval/eval.json"))) < 2:
            assert time.time() < deadline and killed.poll() is None
            time.sleep(0.05)
        killed.send_signal(signal.SIGKILL)
        killed.wait()
    finally:
        if killed.poll() is None:
            killed.kill()
    finished = {p.parent.parent.name: p.stat().st_mtime_ns for p in pool.glob("*/eval/eval.json")}
    assert 2 <= len(finished) < 5
    out = run_experiment("table3", ExperimentConfig(scale="smoke", out=tmp_path))
    after = {p.parent.parent.name: p.stat().st_mtime_ns for p in pool.glob("*/eval/eval.json")}
    assert len(after) == 5
    assert all(after[name] == mtime for name, mtime in finished.items())  # reused, not retrained
    assert f"{5 - len(finished)} run(s) trained" in (out / "table.md").read_text()


def test_runs_elsewhere_are_archived_and_an_archived_run_is_never_retrained(tmp_path):
    config = ExperimentConfig(scale="smoke", out=tmp_path / "results", runs=tmp_path / "pool")
    out = run_experiment("fig3", config)
    archives = sorted((tmp_path / "results" / "runs" / "smoke").iterdir())
    assert [a.name for a in archives] == sorted(t.name for t in definitions.trials("fig3", "smoke", tmp_path))
    for archive in archives:
        assert {"config.yaml", "commits.txt", "report.md", "history.csv"} <= {p.name for p in archive.iterdir()}
        assert (archive / "eval" / "eval.json").exists() and not (archive / "checkpoints").exists()
    table = (out / "table.md").read_text()
    victim = archives[0]  # a sweep killed with -9 while it archived this run: half an archive, under another name
    partial = victim.with_name(victim.name + ".partial")
    shutil.move(victim, partial)
    (partial / "history.csv").unlink()
    run_experiment("fig3", dataclasses.replace(config, max_runs=0))
    assert (victim / "history.csv").exists() and not partial.exists()
    for folder in (tmp_path / "pool").iterdir():  # the checkpoints are gone: only the archive is left
        shutil.rmtree(folder)
    again = run_experiment("fig3", config)
    assert "0 run(s) trained" in (again / "table.md").read_text()
    assert "commit(s) unknown" not in (again / "table.md").read_text()  # the archive keeps what the runs trained at
    runs = json.loads((again / "runs.json").read_text())["runs"]
    assert all(run["trained_at_commit"] != "unknown" for run in runs.values())
    assert (again / "table.md").read_text().split("| curriculum |")[1] == table.split("| curriculum |")[1]


def test_a_failing_trial_is_retried_once_and_reported(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the sweep locks the broken trial's relative pool: not in the work tree
    trial = definitions.trials("table2", "smoke", tmp_path)[0]
    relative = dataclasses.replace(trial, train=dataclasses.replace(trial.train, log_dir=Path("relative")))
    (outcome,) = LocalEngine().run([relative])
    assert not outcome.ok and outcome.attempts == 2 and "absolute" in outcome.error

    original = definitions.trials

    def one_broken(name, scale, out, threads=1, device="cpu", backend="cpu", runs=None):
        trials = original(name, scale, out, threads, device, backend, runs)
        broken = dataclasses.replace(trials[0].train, log_dir=Path("relative"))
        return [dataclasses.replace(trials[0], train=broken), *trials[1:2]]

    monkeypatch.setattr(definitions, "trials", one_broken)
    with pytest.raises(HaclError, match="1 run\\(s\\) failed"):
        run_experiment("table2", ExperimentConfig(scale="smoke", out=tmp_path))
    assert "## Failed runs" in (tmp_path / "table2" / "smoke" / "table.md").read_text()


def test_a_signal_stops_the_sweep_instead_of_counting_as_a_failed_attempt(tmp_path, monkeypatch):
    from hacl.experiments import sweep

    started = []

    def interrupted(trial):
        started.append(trial.name)
        raise TrainingInterrupted("SIGTERM at iteration 3: checkpoint and report written")

    monkeypatch.setattr(sweep, "run_trial", interrupted)
    trials = definitions.trials("table2", "smoke", tmp_path)[:2]
    with pytest.raises(TrainingInterrupted):
        LocalEngine().run(trials)
    assert started == [trials[0].name]  # neither retried nor followed by the next trial


def test_a_crashed_trial_is_recorded_by_its_exception_and_place():
    """A crash is recorded by its exception and where it was raised, not by its traceback's caret line."""
    from hacl.experiments.sweep import failure_line

    try:
        [1][0] / 0
    except ZeroDivisionError as err:
        line = failure_line(err)
    assert line.startswith("ZeroDivisionError: division by zero (at test_experiments.py:")
    assert failure_line(HaclError("bad option\nmore")) == "bad option"


def test_local_and_ray_engines_give_the_same_table(tmp_path):
    pytest.importorskip("ray")
    local = run_experiment("fig3", ExperimentConfig(scale="smoke", out=tmp_path / "local", workers=2))
    ray = run_experiment("fig3", ExperimentConfig(scale="smoke", out=tmp_path / "ray", engine="ray", ray_num_cpus=2))

    def numbers(out):  # every column but the wall time
        with (out / "results.csv").open() as f:
            return [{k: v for k, v in row.items() if k != "train_minutes"} for row in csv.DictReader(f)]

    assert numbers(local) == numbers(ray)


def test_unknown_experiment_or_scale_is_one_line():
    for args in (["experiment", "table9"], ["experiment", "table2", "--scale", "huge"]):
        done = subprocess.run(
            [sys.executable, "-m", "hacl.cli", *args],
            capture_output=True,
            text=True,
            env=os.environ | {"COLUMNS": "200"},
        )
        assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr


@pytest.mark.parametrize("name", ["table2", "table3"])
def test_an_hour_scale_trial_is_the_cpu_preset_with_only_what_the_experiment_varies(name, tmp_path):
    preset = apply_preset(TrainConfig(), "cpu").resolved()  # a trial stores its robot's values, as hacl train does
    varied = {"curriculum", "seed", "iterations", "save_interval", "log_dir", "run_name"}
    trials = definitions.trials(name, "hour", tmp_path, runs=tmp_path / "pool")
    # rows x seeds 0-1, then seeds 2-4 of the rows the paper's claims rest on (table2: 3 of them, table3: 3)
    assert len(trials) == (12 * 2 + 3 * 3 if name == "table2" else 5 * 2 + 3 * 3)
    for trial in trials:
        train = trial.train
        assert train.iterations == 900 and trial.evaluated_at == (300, 600)
        if train.env.terrain != preset.env.terrain:  # terrain progression trains on its levels
            assert curriculum_row(train.curriculum) == "terrain_progression"
            train = dataclasses.replace(train, env=dataclasses.replace(train.env, terrain=preset.env.terrain))
        changed = {f.name for f in dataclasses.fields(TrainConfig) if getattr(train, f.name) != getattr(preset, f.name)}
        assert changed <= varied, (trial.name, changed - varied)


@pytest.mark.parametrize("name", ["table2", "terrain", "motors"])
def test_hacl_train_names_a_run_folder_as_the_experiment_names_its_trial(name, tmp_path):
    """The same config trained by hand lands in the folder the experiment would use (and so is found by it)."""
    for trial in definitions.trials(name, "hour", tmp_path, runs=tmp_path / "pool"):
        assert dataclasses.replace(trial.train, run_name=None).run_dir.name == trial.name


def test_max_runs_zero_writes_the_table_of_what_is_done_and_names_what_is_pending(tmp_path):
    config = ExperimentConfig(scale="smoke", out=tmp_path / "results", runs=tmp_path / "pool", max_runs=1)
    out = run_experiment("table3", config)
    assert "1 run(s) trained" in (out / "table.md").read_text()
    again = run_experiment("table3", dataclasses.replace(config, max_runs=0))
    table = (again / "table.md").read_text()
    assert "0 run(s) trained" in table and "**Pending**: 4 of 5 runs" in table
    assert len(list((tmp_path / "pool" / "smoke").iterdir())) == 1  # nothing else was trained


def test_only_trains_the_named_runs_in_their_order_and_an_unknown_name_is_refused(tmp_path):
    config = ExperimentConfig(scale="smoke", out=tmp_path / "results", runs=tmp_path / "pool")
    names = [t.name for t in definitions.trials("table3", "smoke", tmp_path)]
    with pytest.raises(HaclError, match="has no run go1_nothing_seed0"):
        run_experiment("table3", dataclasses.replace(config, only=(names[0], "go1_nothing_seed0")))
    assert not (tmp_path / "pool").exists()  # refused before anything trained
    out = run_experiment("table3", dataclasses.replace(config, only=(names[-1], names[1])))
    trained = sorted((tmp_path / "pool" / "smoke").iterdir(), key=lambda p: (p / "config.yaml").stat().st_mtime_ns)
    assert [p.name for p in trained] == [names[-1], names[1]]
    assert "2 run(s) trained" in (out / "table.md").read_text()
    assert f"**Pending**: {len(names) - 2} of {len(names)} runs" in (out / "table.md").read_text()


def test_a_dry_run_lists_each_runs_state_and_trains_and_writes_nothing(tmp_path, capsys):
    config = ExperimentConfig(scale="smoke", out=tmp_path / "results", runs=tmp_path / "pool", dry_run=True)
    assert run_experiment("table3", config) is None
    listed = capsys.readouterr().out
    assert listed.count(": to train -> trains in ") == 5 and "would run 5" in listed
    assert not (tmp_path / "results").exists() and not (tmp_path / "pool").exists()
    run_experiment("table3", dataclasses.replace(config, dry_run=False, max_runs=1))
    capsys.readouterr()
    run_experiment("table3", config)
    listed = capsys.readouterr().out
    assert listed.count(": committed result (") == 1 and listed.count(": to train") == 4
    assert "4 run(s) to train: about" in listed  # the pace of the finished run


def test_the_command_lines_experiment_names_are_the_experiments():
    assert set(typing.get_args(definitions.ExperimentName)) == set(definitions.EXPERIMENTS)


def test_the_motors_experiment_trains_the_two_fastest_rows_within_their_motors_beside_them_without(tmp_path):
    trials = {t.name: t for t in definitions.trials("motors", "hour", tmp_path, runs=tmp_path / "pool")}
    within = [t for name, t in trials.items() if name.endswith(("_motors_seed0", "_motors_seed1"))]
    assert len(within) == 4
    for trial in within:
        assert trial.train.env.motor.envelope == "dc" and trial.train.env.randomization.joint_friction == (0.9, 1.1)
    assert trials["go1_grid_adaptive_seed0"].train.env.motor.envelope == "clip"  # Table II's own run, shared
    assert trials["go1_hacl-gru-bump_motors_seed1"].spec.row == "hacl (authors' code), within its motors"


def test_fig4_has_the_papers_bin_counts_and_the_presets_own_grid_once_as_the_presets_run(tmp_path):
    hour = definitions.trials("fig4", "hour", tmp_path, runs=tmp_path / "pool")
    counts = [math.prod(t.train.grid.bins) for t in hour if t.spec.seed == 0]
    assert counts == [250, 1000, 2000, 4000, 6000]  # the rows in order of their cell count
    default = {t.name for t in definitions.trials("table2", "hour", tmp_path) if t.spec.row == "hacl"}
    assert {t.name for t in hour if math.prod(t.train.grid.bins) == 2000} == default  # Table II's runs, not new
    paper = definitions.trials("fig4", "paper", tmp_path)  # its preset's grid is the paper's 4000: no fifth row
    assert sorted({math.prod(t.train.grid.bins) for t in paper}) == [250, 1000, 4000, 6000]
    assert len({t.name for t in paper}) == len(paper)


def test_one_sweep_trains_in_a_pool_at_a_time_and_a_killed_sweeps_lock_is_taken_over(tmp_path):
    refused = pytest.raises(HaclError, match=rf"another hacl experiment \(pid {os.getpid()}\) is training in")
    with pool_lock(tmp_path), refused, pool_lock(tmp_path):
        pass
    assert not (tmp_path / POOL_LOCK).exists()
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / POOL_LOCK).write_text(gone.stdout.strip())  # a sweep killed with -9 left its lock
    with pool_lock(tmp_path):
        assert (tmp_path / POOL_LOCK).read_text() == str(os.getpid())
