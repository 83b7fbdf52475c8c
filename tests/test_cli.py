"""The CLI end to end: the main job's outputs, and one clear line for bad input."""

import json
import os
import re
import subprocess
import sys

import pytest
import torch
import yaml

from hacl.cli import RENAMED, main


@pytest.mark.integration
def test_testbed_writes_table_plot_report_and_states(tmp_path):
    out = tmp_path / "tb"
    code = main(
        [
            "testbed",
            "--out",
            str(out),
            "--num-seeds",
            "2",
            "--iterations",
            "6",
            "--env.num-envs",
            "64",
            "--samplers",
            "uniform",
            "hacl:predictor=lstm",
        ]
    )
    assert code == 0
    for name in ("report.md", "table.md", "results.csv", "comparison.png", "config.yaml", "series.json"):
        assert (out / name).stat().st_size > 0
    table = (out / "table.md").read_text()
    assert "SURROGATE" in table and "`hacl:predictor=lstm` | 2 |" in table
    stored = yaml.safe_load((out / "config.yaml").read_text())
    assert stored["variants"]["hacl:predictor=lstm"]["predictor"] == "lstm"  # stored resolved, with every option
    series = json.loads((out / "series.json").read_text())
    assert len(series["uniform"]) == 2 and len(series["uniform"][0]["mastered"]) == 6
    state = torch.load(out / "checkpoints" / "hacl-predictor_lstm.pt", weights_only=True)
    assert state["name"] == "hacl" and state["counters"][0] == 6


def _run_cli(*args):
    return subprocess.run([sys.executable, "-m", "hacl.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.integration
def test_unknown_curriculum_is_one_line_and_exit_2(tmp_path):
    result = _run_cli("testbed", "--out", str(tmp_path / "x"), "--samplers", "hcal")
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "hacl: error: unknown curriculum 'hcal' (known: alp_gmm, fixed_command, fixed_schedule, grid_adaptive, "
        "hacl, rma, self_paced, terrain_progression, thompson, ucb, uniform)"
    )
    assert not (tmp_path / "x").exists()  # nothing written


@pytest.mark.integration
def test_bad_option_and_impossible_grid_are_one_line(tmp_path):
    result = _run_cli("testbed", "--out", str(tmp_path / "x"), "--samplers", "hacl:predictor=transformer")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and "predictor must be one of 'rnn'" in result.stderr
    result = _run_cli("testbed", "--out", str(tmp_path / "x"), "--grid.limits", "0.5", "1", "4")
    assert result.returncode == 2 and "initial vx half-width 1.0" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.integration
def test_wrong_typed_curriculum_option_is_one_line_before_any_folder(tmp_path):
    """Typed curriculum options are checked by the parser, before the run folder exists."""
    log_dir = tmp_path / "runs"
    for args in (
        ("--curriculum.kappa", "abc"),
        ("--curriculum.expansion", "5"),
        ("--curriculum", "grid_adaptive", "--curriculum.kappa", "0.1"),
        ("--curriculum", "hcal"),
        ("--curriculum.weight-rule", "greedy"),
    ):
        result = _run_cli("train", "--log-dir", str(log_dir), "--iterations", "1", *args)
        assert result.returncode == 2 and "Traceback" not in result.stderr, args
        assert result.stderr.count("\n") == 1 and result.stderr.startswith("hacl: error: "), result.stderr
    assert not log_dir.exists()


@pytest.mark.integration
def test_impossible_training_options_are_one_line_before_any_folder(tmp_path):
    """PPO, policy, env and run-name values that cannot train are refused by the parser."""
    log_dir = tmp_path / "runs"
    for args, says in (
        (("--ppo.num-mini-batches", "0"), "num_mini_batches must be >= 1"),
        (("--ppo.num-learning-epochs", "0"), "num_learning_epochs"),
        (("--ppo.learning-rate", "-1"), "learning_rate"),
        (("--policy.activation", "foo"), "activation"),
        (("--env.action-clip", "-1"), "action_clip"),
        (("--run-name", "../../escaped"), "run_name must be a folder name"),
        (("--run-name", str(tmp_path / "absolute")), "run_name must be a folder name"),
    ):
        result = _run_cli("train", "--log-dir", str(log_dir), "--iterations", "1", *args)
        assert result.returncode == 2 and "Traceback" not in result.stderr, args
        assert result.stderr.count("\n") == 1 and says in result.stderr, result.stderr
    assert not log_dir.exists() and not (tmp_path / "absolute").exists()
    assert not (tmp_path.parent / "escaped").exists()


@pytest.mark.integration
def test_unwritable_output_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = _run_cli("testbed", "--out", str(blocker / "sub"), "--samplers", "uniform", "--iterations", "1")
    assert result.returncode == 2 and result.stderr.startswith("hacl: error: cannot write to")
    assert blocker.read_text() == "not a folder"


def test_top_level_help_lists_every_command(capsys):
    try:
        main(["--help"])
    except SystemExit as done:
        assert done.code == 0
    listed = capsys.readouterr().out
    for command in ("train", "testbed", "eval", "play", "export", "experiment"):
        assert f"• {command}" in listed


def test_output_into_a_pipe_whose_reader_left_ends_quietly():
    reader, writer = os.pipe()
    os.close(reader)  # `hacl ... | head` once head has read its lines
    try:
        result = subprocess.run(
            [sys.executable, "-m", "hacl.cli", "train", "--help"], stdout=writer, stderr=subprocess.PIPE, text=True
        )
    finally:
        os.close(writer)
    assert result.returncode == 141 and result.stderr == ""


def test_an_old_spelling_of_an_option_still_works_with_a_notice(capsys):
    from hacl.cli import _renamed

    assert _renamed(["play", "runs/x", "--overwrite", "--vx", "6"]) == ["play", "runs/x", "--force", "--vx", "6"]
    assert capsys.readouterr().err == "hacl: note: play --overwrite is now --force\n"
    assert _renamed(["export", "runs/x", "--overwrite"]) == ["export", "runs/x", "--overwrite"]  # not export's


@pytest.mark.parametrize("renamed", sorted(RENAMED.items()))
def test_each_renamed_option_is_its_commands_option_and_the_old_spelling_is_not(renamed, monkeypatch, capsys):
    (command, old), new = renamed
    monkeypatch.setenv("COLUMNS", "200")
    with pytest.raises(SystemExit):
        main([command, "--help"])
    listed = set(re.findall(r"(?<![\w.-])(--[a-z][a-z0-9.-]*)", capsys.readouterr().out))
    assert new in listed and old not in listed
