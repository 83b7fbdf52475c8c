"""The README's results table is the committed hour-scale table, and that table is what the committed runs give."""

import re
from pathlib import Path

import pytest

from hacl.experiments import definitions
from hacl.experiments.records import run_record
from hacl.experiments.run import trial_record
from hacl.experiments.sweep import history_of, is_archived
from hacl.experiments.tables import headline_markdown
from hacl.experiments.trial import TrialSpec

ROOT = Path(__file__).parents[2]
BLOCK = re.compile(r"<!-- (results/\S+/headline\.md) -->\n(.*?)<!-- end of \1 -->", re.DOTALL)


def _flat(vx_at_6, vx_at_7, success_at_7):
    rows = [(6.0, vx_at_6, 1.0), (7.0, vx_at_7, success_at_7), (4.0, 4.0, 1.0)]
    nominal = [
        {"vx_command": c, "wz_command": 0.0, "vx_achieved": vx, "wz_achieved": 0.0, "success": ok, "stability": 0.9,
         "cost_of_transport": 0.7, "lateral_drift_m": 0.5}
        for c, vx, ok in rows
    ]  # fmt: skip
    return {"iteration": 900, "results": {"flat": {"nominal": nominal}}}


def _record(name, curriculum, vx_at_7, success_at_7):
    history = [{"iteration": 1.0, "curriculum/vx_max": 1.0}]
    return run_record(name, TrialSpec(), _flat(6.0, vx_at_7, success_at_7), history, 2000, curriculum)


def test_headline_gives_each_seeds_value_below_five_seeds_and_an_interval_in_range_from_five():
    rows = [
        _record("a0", "hacl", 6.8, 1.0),
        _record("a1", "hacl", 7.0, 0.5),
        _record("b0", "ucb", float("nan"), 0.0),
        _record("b1", "ucb", 6.0, 0.25),
    ]
    rows += [_record(f"c{seed}", "grid_adaptive", 7.0, share) for seed, share in enumerate((1, 1, 1, 1, 0.125))]
    lines = headline_markdown("table2", rows, 12).splitlines()
    hacl, ucb, grid = ([cell.strip() for cell in line.split("|")[1:-1]] for line in lines[2:5])
    assert hacl[:2] == ["hacl", "2"] and hacl[4] == "6.80 / 7.00" and hacl[5] == "100 / 50" and hacl[6] == "6.70"
    assert ucb[4] == "– / 6.00" and ucb[5] == "0 / 25" and ucb[6] == "0.20"
    assert grid[1] == "5" and grid[4] == "7.00 [7.00, 7.00]" and grid[5].endswith(", 100]")  # t alone reaches 126 %
    assert lines[-1].startswith("9 of the table's 12 runs finished")


@pytest.mark.parametrize("name", ["table2", "table3"])
def test_the_committed_headline_is_what_the_committed_runs_give(name, tmp_path):
    path = ROOT / "results" / name / "hour" / "headline.md"
    if not path.exists():
        pytest.skip(f"no {name} hour-scale run is committed yet")
    trials = definitions.trials(name, "hour", ROOT / "results", runs=tmp_path)
    done = [t for t in trials if is_archived(t)]
    rows = [trial_record(name, "hour", t, history_of(t)) for t in done]
    assert path.read_text() == headline_markdown(name, rows, len(trials))


def test_the_readme_quotes_the_committed_headlines():
    blocks = BLOCK.findall((ROOT / "README.md").read_text())
    assert blocks, "the README quotes no results table"
    for relative, text in blocks:
        assert text == (ROOT / relative).read_text(), f"README's copy of {relative} is stale"
