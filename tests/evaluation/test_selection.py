"""hacl select: the score's definition on hand-made episodes, and a real run folder's checkpoints scored."""

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from hacl.errors import HaclError
from hacl.evaluation.selection import SelectConfig, scored_checkpoints, select_checkpoint, tracking_scores

pytestmark = pytest.mark.integration

TINY_SELECT = SelectConfig(vx=(1.0, 2.0), wz=(1.0,), episodes=2, duration_s=1.0, steady_from_s=0.4, every=2)


def test_the_score_is_relative_tracking_with_failures_at_zero():
    commands = np.array([(2.0, 0.0, 0.0), (0.0, 0.0, 1.0)])
    per_episode = {
        "vx_command": np.array([2.0, 2.0, 2.0, 0.0]),
        "wz_command": np.array([0.0, 0.0, 0.0, 1.0]),
        "success": np.array([1.0, 1.0, 0.0, 1.0]),
        "vx_achieved": np.array([1.5, 2.5, 2.0, 0.3]),  # under- and overshoot by 0.5; a perfect one that fell
        "wz_achieved": np.array([0.0, 0.0, 0.0, np.nan]),  # a turn with no steady part scores 0
    }
    assert tracking_scores(per_episode, commands) == pytest.approx([(0.75 + 0.75 + 0.0) / 3, 0.0])


def test_select_scores_every_nth_and_the_last_checkpoint_and_names_the_best(runs, tmp_path):
    assert [p.name for p in scored_checkpoints(runs[0], 2)] == ["iter_00002.pt", "iter_00003.pt"]
    result = select_checkpoint(runs[0], TINY_SELECT, tmp_path)
    assert [r["iteration"] for r in result["rows"]] == [2, 3]
    for row in result["rows"]:
        assert 0.0 <= row["score"] <= 1.0 and row["score"] == pytest.approx(np.mean(row["command_scores"]))
        assert [c["episodes"] for c in row["commands"]] == [2, 2, 2]
    best = max(result["rows"], key=lambda r: (r["score"], r["iteration"]))
    assert result["best"] == best["checkpoint"]
    assert json.loads((tmp_path / "selection.json").read_text())["best"] == best["checkpoint"]
    markdown = (tmp_path / "selection.md").read_text()
    assert f"--checkpoint {best['checkpoint']}" in markdown and (tmp_path / "selection.csv").exists()


def test_select_bad_input_is_one_line_and_writes_nothing(runs, tmp_path):
    foreign = tmp_path / "foreign" / "checkpoints"
    foreign.mkdir(parents=True)
    torch.save({"weights": torch.zeros(2)}, foreign / "iter_00001.pt")
    (tmp_path / "a_file").write_text("notes")
    for args in (
        ["select", str(runs[0]), "--out", str(tmp_path / "a_file" / "selection")],
        ["select", str(tmp_path / "missing")],
        ["select", str(tmp_path / "foreign")],
        ["select", str(tmp_path / "foreign"), "--every", "0"],
    ):
        done = subprocess.run([sys.executable, "-m", "hacl.cli", *args], capture_output=True, text=True)
        assert done.returncode == 2, (args, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "foreign" / "selection").exists()
    with pytest.raises(HaclError, match="has no scale"):
        SelectConfig(vx=(0.0, 1.0))
