"""Milestones and plots read the logged history as logged."""

import csv

from hacl.training.config import TrainConfig, apply_preset
from hacl.training.report import milestones, plot_training, write_report


def _history():
    history = []
    for i in range(1, 21):
        entry = {"iteration": float(i), "perf/wall_s": 30.0 * i, "curriculum/vx_max": 1.0 + 0.25 * i}
        if i % 2 == 0:  # the forward-command statistic is logged only in iterations with such episodes
            entry["episode/r_lin_forward_1ms"] = 0.1 * i
        history.append(entry)
    return history


def test_milestones_are_first_crossings_with_their_minutes():
    marks = {what: (it, minutes) for what, it, minutes in milestones(_history())}
    # the 5-iteration mean over logged values first reaches 0.8 at iteration 10 (values 0.6, 0.8, 1.0)
    assert marks["r_lin >= 0.8 on forward ~1 m/s (5-it mean)"] == (10, 5.0)
    assert marks["active box vx_max >= 2 m/s"] == (4, 2.0)
    assert marks["active box vx_max >= 6 m/s"] == (20, 10.0)
    assert "active box vx_max >= 7 m/s" not in marks


def test_the_training_plot_writes_exactly_the_logged_series(tmp_path):
    history = _history()
    plot_training(history, tmp_path / "training.png")
    with (tmp_path / "training.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert (tmp_path / "training.png").stat().st_size > 0
    assert [float(r["curriculum/vx_max"]) for r in rows] == [h["curriculum/vx_max"] for h in history]


def test_the_report_shows_each_metric_at_the_last_iteration_that_logged_it(tmp_path):
    history = _history()
    history[-2] |= {"episode/r_lin": 0.75, "episode/length_s": 19.0}  # a PPO iteration
    history[-1] |= {"dagger/episode/r_lin": 0.5, "dagger/student/latent_mse": 0.1}  # then a student-driven one
    write_report(tmp_path, apply_preset(TrainConfig(), "cpu"), history)
    table = (tmp_path / "report.md").read_text()
    assert "| episode/r_lin | 0.750 |" in table and "| dagger/episode/r_lin | 0.500 |" in table
    assert "20 iterations" in table
