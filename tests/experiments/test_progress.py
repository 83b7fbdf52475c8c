"""What a long sweep prints into its log: a plan, a line every 50 iterations, each trial's end or failure."""

from hacl.errors import HaclError
from hacl.experiments import definitions, sweep
from hacl.experiments.sweep import LocalEngine, trial_progress
from hacl.training.runs import Progress


def test_a_training_trial_prints_a_line_every_fifty_iterations_and_at_its_last(capsys):
    progress = trial_progress("go1_ucb_seed0")
    metrics = {"perf/env_steps_per_s": 6012.4, "curriculum/vx_max": 2.5}
    for iteration in range(1, 121):
        progress(Progress(iteration, 120, metrics, elapsed_s=3.0 * iteration, budget_s=None))
    assert capsys.readouterr().out.splitlines() == [
        "go1_ucb_seed0: iteration 50/120, 6012 env-steps/s, box vx_max 2.5 m/s, 2.5 min",
        "go1_ucb_seed0: iteration 100/120, 6012 env-steps/s, box vx_max 2.5 m/s, 5.0 min",
        "go1_ucb_seed0: iteration 120/120, 6012 env-steps/s, box vx_max 2.5 m/s, 6.0 min",
    ]


def test_each_trial_ends_in_a_line_saying_done_or_why_it_failed(tmp_path, monkeypatch, capsys):
    first, second = definitions.trials("table2", "smoke", tmp_path)[:2]

    def run_trial(trial):
        if trial.name == second.name:
            raise HaclError("no such terrain")

    monkeypatch.setattr(sweep, "run_trial", run_trial)
    outcomes = LocalEngine().run([first, second])
    assert [o.ok for o in outcomes] == [True, False]
    assert capsys.readouterr().out.splitlines() == [
        f"{first.name}: done in 0.0 min",
        f"{second.name}: attempt 1 of 2 failed: no such terrain",
        f"{second.name}: attempt 2 of 2 failed: no such terrain",
    ]
