"""tyro's internals as the adapter reaches them, on the pinned release: a renamed one breaks here, not as a
traceback in front of a user who mistyped a flag."""

import dataclasses
from importlib.metadata import version
from pathlib import Path

import pytest
from tyro import _errors

from hacl.adapters.tyro import INTERNALS
from hacl.cli import main

CONSTRAINTS = Path(__file__).parents[2] / "constraints.txt"


def test_the_installed_tyro_is_the_release_the_adapter_was_checked_against():
    pins = dict(line.split("==") for line in CONSTRAINTS.read_text().splitlines() if "==" in line)
    assert version("tyro") == pins["tyro"], "re-check hacl/adapters/tyro.py's list, then the pin"


@pytest.mark.parametrize("name", sorted(INTERNALS))
def test_every_tyro_internal_the_adapter_lists_is_there(name):
    member = getattr(_errors, name)
    if INTERNALS[name]:
        assert set(INTERNALS[name]) <= {field.name for field in dataclasses.fields(member)}
    else:
        assert callable(member)


@pytest.mark.parametrize(
    "argv",
    [
        ["eval", "runs/x", "--no-such-flag"],  # unrecognised
        ["eval", "runs/x", "--policy", "robot"],  # an invalid choice
        ["eval", "runs/x", "--episodes"],  # a value missing
        ["eval", "runs/x", "--episodes", "many"],  # not an int
    ],
)
def test_each_kind_of_parse_failure_is_one_line(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("hacl: error: "), err
