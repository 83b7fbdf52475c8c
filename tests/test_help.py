"""Every option of `hacl train` says what it is (its help line is more than its default), and choices are listed."""

import contextlib
import io
import itertools
import re
import typing

import pytest

from hacl.cli import main
from hacl.curricula import CURRICULA
from hacl.experiments import definitions
from hacl.training.config import TRAINING_CURRICULA


def _help_of_each_option(args: list[str], monkeypatch) -> dict[str, str]:
    """Each option of a help page and the first line below it (its help, or only its default)."""
    monkeypatch.setenv("COLUMNS", "100")  # one column: each option's help on the lines below it
    captured = io.StringIO()
    with contextlib.redirect_stdout(captured), pytest.raises(SystemExit):
        main(args)
    assert captured.getvalue().startswith("usage: hacl train"), captured.getvalue()[:400]
    lines = [line.strip(" │") for line in captured.getvalue().splitlines()]
    return {a.split()[0].rstrip(","): b for a, b in itertools.pairwise(lines) if a.startswith("--")}


def _without_help(options: dict[str, str]) -> list[str]:
    return [name for name, below in options.items() if below.startswith("(default")]


def test_every_train_option_has_a_help_line(monkeypatch):
    options = _help_of_each_option(["train", "--help-config"], monkeypatch)
    assert {"--iterations", "--seed", "--log-dir", "--ppo.learning-rate", "--env.num-envs"} <= set(options)
    assert _without_help(options) == []


@pytest.mark.parametrize("name", [n for n in sorted(CURRICULA) if n in TRAINING_CURRICULA])
def test_every_curriculum_option_has_a_help_line(name, monkeypatch):
    assert _without_help(_help_of_each_option(["train", "--curriculum", name, "--help-config"], monkeypatch)) == []


def _help_text(args: list[str], monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "100")
    captured = io.StringIO()
    with contextlib.redirect_stdout(captured), pytest.raises(SystemExit):
        main(args)
    return captured.getvalue()


def test_choices_are_listed_for_the_scale_the_engine_and_the_backend(monkeypatch):
    text = _help_text(["experiment", "--help"], monkeypatch)
    for listed in ("--scale {smoke,hour,paper,gpu}", "--engine {local,ray}", "--env.backend {cpu,warp}"):
        assert listed in text, listed
    assert set(typing.get_args(definitions.ScaleName)) == set(definitions.SCALES)
    assert "--env.backend {cpu,warp}" in _help_text(["train", "--help-config"], monkeypatch)


def test_the_main_options_of_train_help_are_real_options(monkeypatch, capsys):
    main(["train", "--help"])
    listed = set(re.findall(r"^  (--[a-z.-]+)", capsys.readouterr().out, flags=re.MULTILINE))
    config = set(_help_of_each_option(["train", "--help-config"], monkeypatch))
    own = {"--preset", "--resume", "--curriculum", "--help-config"}  # hacl train's own flags
    assert {"--iterations", "--seed", "--logger", "--preset"} <= listed and listed - own <= config


def test_train_help_names_each_curriculum_as_the_flag_takes_it(monkeypatch):
    text = _help_text(["train", "--help-config"], monkeypatch)
    assert "curriculum:grid_adaptive" in text and "grid-adaptive" not in text.lower()
    assert main(["train", "--curriculum", "grid-adaptive"]) == 2  # refused before anything trains: the name only
