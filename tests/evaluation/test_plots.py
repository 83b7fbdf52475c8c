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


def test_the_report_opens_with_what_the_run_reached_and_where_it_came_from(tmp_path):
    history = _history()
    history[-1] |= {"episode/r_lin": 0.9, "curriculum/vy_max": 0.5, "curriculum/wz_max": 1.0}
    write_report(tmp_path, apply_preset(TrainConfig(), "cpu"), history)
    report = (tmp_path / "report.md").read_text()
    # 20 iterations of 1024 envs x 24 steps, 10 minutes (perf/wall_s), the bar at iteration 10, the box at 6
    assert "**20 iterations (0.5 M env steps) in 10.0 min of training; reached the 1 m/s bar at iteration 10;" in report
    assert "command box vx/vy/wz 6/0.5/1" in report and "Trained at commit unknown" in report
    assert "- entropy (norm.): H(pi) / log(active cells)" not in report  # only diagnostics the run logged
    with (tmp_path / "training.csv").open() as f:
        assert {"episode/return", "episode/length_s"} <= set(csv.DictReader(f).fieldnames)
