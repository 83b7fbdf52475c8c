"""An experiment run's record: built from eval.json's contents, read by field, flattened only for the CSV."""

import dataclasses
import math
import warnings

import numpy as np
import pytest
from scipy import stats

from hacl.curricula.base import curriculum_config
from hacl.evaluation.statistics import NON_NEGATIVE, format_ci, over_seeds
from hacl.experiments.comparisons import comparison_markdown, intervals_apart, switch_rule_markdown, verdict, welch
from hacl.experiments.definitions import EXPERIMENTS
from hacl.experiments.records import run_record
from hacl.experiments.tables import commits_markdown, joints_markdown
from hacl.experiments.trial import TrialSpec


def _row(vx, wz, achieved, success):
    return {
        "vx_command": vx,
        "wz_command": wz,
        "vx_achieved": achieved,
        "wz_achieved": wz * 0.9,
        "success": success,
        "stability": 0.9,
        "cost_of_transport": 1.2,
        "lateral_drift_m": 0.3,
    }


def test_record_reads_the_top_commands_tracking_and_terrains():
    flat = [_row(1.0, 0.0, 1.0, 1.0), _row(6.0, 0.0, 5.2, 0.75), _row(7.0, 0.0, 3.0, 0.25), _row(0.0, 2.0, 0.0, 1.0)]
    stairs = [_row(1.0, 0.0, 0.8, 1.0), _row(6.0, 0.0, 2.0, 0.0)]
    evaluation = {"iteration": 9, "results": {"flat": {"nominal": flat}, "stairs": {"nominal": stairs}}}
    history = [{"iteration": 1.0, "curriculum/vx_max": 1.0}]
    history.append({"iteration": 2.0, "curriculum/vx_max": 2.5, "episode/r_lin": 0.8, "perf/wall_s": 120.0})
    record = run_record("go1_hacl_s0", TrialSpec(), evaluation, history, 4000, "hacl")
    assert (record.vx_command_top, record.vx_at_top, record.success_at_top) == (7.0, 3.0, 0.25)
    assert record.top_speed == 5.2  # the fastest command with success >= 0.5
    assert (record.bins, record.curriculum) == (4000, "hacl")
    assert record.wz_at_top == 1.8 and record.vx_max_reached == 2.5 and record.train_minutes == 2.0
    assert record.tracking_at(6.0).vx_achieved == 5.2 and math.isnan(record.tracking_at(4.0).vx_achieved)
    assert record.terrain("stairs").top_speed == 0.8 and math.isnan(record.terrain("gaps").top_speed)
    assert math.isnan(record.bar_iteration) and record.box_vx_max == () and math.isnan(record.box_at(300))
    row = record.csv_row()
    assert row["tracking_vx_6"] == 5.2 and row["top_speed_stairs"] == 0.8 and "tracking" not in row


def test_record_keeps_the_box_at_300_600_900_the_bar_and_the_drift_at_4():
    flat = [_row(4.0, 0.0, 4.1, 1.0) | {"lateral_drift_m": 0.7}, _row(7.0, 0.0, 6.5, 1.0)]
    evaluation = {"iteration": 900, "results": {"flat": {"nominal": flat}}}
    history = [
        {"iteration": float(i), "curriculum/vx_max": i / 100, "episode/r_lin_forward_1ms": 0.9 * (i >= 146)}
        for i in range(1, 901)
    ]
    history[-1]["perf/wall_s"] = 3600.0
    record = run_record("go1_hacl_s0", TrialSpec(), evaluation, history, 2000, "hacl")
    assert record.box_vx_max == ((300, 3.0), (600, 6.0), (900, 9.0)) and record.box_at(600) == 6.0
    assert record.bar_iteration == 150 and record.drift_at_4 == 0.7  # its 5-iteration mean passes 0.8 at 150
    assert record.csv_row()["box_vx_max_at_900"] == 9.0


def test_a_record_names_hacls_predictor_and_no_predictor_for_other_samplers():
    evaluation = {"iteration": 9, "results": {"flat": {"nominal": [_row(7.0, 0.0, 6.0, 1.0)]}}}
    history = [{"iteration": 1.0, "curriculum/vx_max": 1.0}]
    lstm = TrialSpec(curriculum=curriculum_config("hacl", predictor="lstm"))
    grid = TrialSpec(curriculum=curriculum_config("grid_adaptive"))
    assert run_record("a", lstm, evaluation, history, 2000, "hacl").predictor == "lstm"
    assert run_record("b", grid, evaluation, history, 2000, "grid_adaptive").predictor == ""


def _joints(line, speed, kind="calf"):
    """An ``effort`` row of eval.json: one joint kind past the torque-speed line and the velocity limit."""
    return {
        f"{prefix}/{k}": (value if k == kind else 0.0)
        for prefix, value in (("torque_past_envelope", line), ("speed_over_limit", speed))
        for k in ("hip", "thigh", "calf")
    }


def test_the_top_speed_within_the_motors_is_the_fastest_command_no_joint_kind_leaves_the_envelope_at():
    flat = [_row(vx, 0.0, vx - 0.1, 1.0) for vx in (3.0, 4.0, 5.0)] + [_row(0.0, 1.0, 0.0, 1.0)]
    shares = [_joints(0.0, 0.0), _joints(0.01, 0.0, "thigh"), _joints(0.20, 0.07), _joints(0.5, 0.5)]
    evaluation = {"iteration": 9, "results": {"flat": {"nominal": flat}}, "effort": shares}
    history = [{"iteration": 1.0, "curriculum/vx_max": 1.0}]
    record = run_record("a", TrialSpec(), evaluation, history, 4000, "hacl")
    assert record.top_speed == 4.9 and record.top_speed_within_motors == 3.9  # at 5 m/s the calves leave it
    assert (record.joints_at(5.0).past_torque_line, record.joints_at(5.0).over_speed_limit) == (0.20, 0.07)
    assert record.joints_at(4.0).within_motors and not record.joints_at(5.0).within_motors
    assert record.csv_row()["over_speed_limit_5"] == 0.07 and "joints" not in record.csv_row()
    # An evaluation from before the torque-speed line was measured: the top speed within it is not known.
    old = [{k: v for k, v in row.items() if k.startswith("speed")} for row in shares]
    before = run_record("b", TrialSpec(), evaluation | {"effort": old}, history, 4000, "hacl")
    assert math.isnan(before.top_speed_within_motors) and before.joints_at(5.0).over_speed_limit == 0.07
    table = "\n".join(joints_markdown([record, before], "curriculum"))
    assert "| curriculum | top speed within the envelope | 4 m/s | 5 m/s |" in table  # from 4 m/s on
    assert "| hacl | 3.90 / – | 1 % / 0 % | 20 % / 7 % |" in table  # 4 m/s: the measured seed's line share alone


def test_welch_comparison_says_ahead_behind_or_not_resolved():
    ahead = welch([6.8, 7.0, 6.9], [6.0, 6.2, 6.1])
    se = math.sqrt(2 * 0.01 / 3)  # both samples: variance 0.01, n 3; Welch's df = 4
    assert ahead[0] == pytest.approx(0.8) and ahead[1] == pytest.approx(0.8 - stats.t.ppf(0.975, 4) * se)
    assert verdict(*ahead[1:], (3, 3)).sentence("vx") == "the default HACL is ahead in vx"
    assert verdict(*welch([6.0, 6.2, 6.1], [6.8, 7.0, 6.9])[1:], (3, 3)).sentence("vx") == (
        "the default HACL is behind in vx"
    )
    assert (
        verdict(*welch([6.0, 7.0], [6.4, 6.6])[1:], (2, 2))
        .sentence("vx")
        .startswith("vx not resolved at this n (n = 2")
    )
    single = welch([6.8], [6.1, 6.3])
    assert single[0] == pytest.approx(0.6) and math.isnan(single[1])
    assert verdict(*single[1:], (1, 2)).sentence("vx").endswith("(n = 1 and 2; Welch's t needs two seeds a side)")
    level = welch([1.0, 1.0], [0.5, 0.5])
    assert level[0] == pytest.approx(0.5) and math.isnan(level[1])
    assert (
        verdict(*level[1:], (2, 2))
        .sentence("success")
        .endswith("(n = 2 and 2; each side's seeds agree: Welch's t has no spread)")
    )


def test_welch_with_one_side_without_spread_is_exact_and_quiet():
    """Two seeds each keeping 1 of 8 up: no spread on that side, Welch's interval is the other side's alone."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        difference, low, high = welch([1.0, 0.5, 0.75], [0.125, 0.125])
    half_width = stats.t.ppf(0.975, 2) * math.sqrt(0.0625 / 3)  # only a's variance counts; Welch's df = n_a - 1
    assert difference == pytest.approx(0.625) and (low, high) == pytest.approx((0.625 - half_width, 0.625 + half_width))


def test_one_mean_ci_format():
    assert format_ci(1.234, 0.05) == "1.23 ± 0.05"
    assert format_ci(1.234, 0.0, 2, n=1) == "1.23 (n=1)"
    assert format_ci(math.nan, math.nan) == "–"


def test_below_five_seeds_a_cell_shows_each_seed_and_from_five_an_interval_inside_the_measures_range():
    assert over_seeds([6.83, 6.44, 6.34]) == "6.83 / 6.44 / 6.34"
    assert over_seeds([62.5, math.nan], 0) == "62 / –"
    # five shares of episodes up: Student's t reaches past 100 %, the cell stops at it
    shares = [100.0, 100.0, 100.0, 100.0, 12.5]
    mean, half = 82.5, stats.t.ppf(0.975, 4) * np.std(shares, ddof=1) / math.sqrt(5)
    assert mean + half > 100 and over_seeds(shares, 0, (0.0, 100.0)) == f"82 [{mean - half:.0f}, 100]"
    bars = [400.0, 450.0, 300.0, 2000.0, 350.0]  # iterations of the 1 m/s bar: t reaches below 0
    half = stats.t.ppf(0.975, 4) * np.std(bars, ddof=1) / math.sqrt(5)
    assert over_seeds(bars, 0, NON_NEGATIVE) == f"700 [0, {700 + half:.0f}]"
    assert over_seeds([1.0, 2.0, 3.0, 4.0, 5.0, math.nan]).endswith("(n=5)")


def _hacl_run(curriculum, seed, vx_at_7, success_at_7):
    evaluation = {"iteration": 900, "results": {"flat": {"nominal": [_row(7.0, 0.0, vx_at_7, success_at_7)]}}}
    history = [{"iteration": 900.0, "curriculum/vx_max": 7.0}]
    return run_record(f"{curriculum}_{seed}", TrialSpec(), evaluation, history, 2000, curriculum)


def test_the_default_switches_only_when_the_authors_reading_is_ahead_with_the_intervals_apart():
    assert intervals_apart([6.0, 6.2, 6.1], [7.0, 7.2, 7.1]) is True
    assert intervals_apart([6.0, 7.0, 6.5], [6.8, 7.2, 7.0]) is False  # ahead on the mean, intervals overlap
    assert intervals_apart([6.0, 6.2], [7.1]) is None
    default = [_hacl_run("hacl", s, vx, 1.0) for s, vx in enumerate((6.0, 6.2, 6.1))]
    close = [_hacl_run("hacl (authors' code)", s, vx, 1.0) for s, vx in enumerate((7.0, 7.2, 7.1))]
    text = "\n".join(switch_rule_markdown(default + close, EXPERIMENTS["table2"]))
    assert "vx at 7 m/s: `hacl (authors' code)` 6.85 to 7.35 (n=3), the default 5.85 to 6.35 (n=3): apart." in text
    assert text.endswith("The rule is not met, so the default stays.")  # success is level: no interval apart
    ahead = [_hacl_run("hacl (authors' code)", s, 7.1, x) for s, x in enumerate((1.0, 0.9, 1.0))]
    behind = [_hacl_run("hacl", s, 6.1, x) for s, x in enumerate((0.2, 0.3, 0.25))]
    met = "\n".join(switch_rule_markdown(behind + ahead, EXPERIMENTS["table2"]))
    assert met.endswith("is ahead on both and becomes the default.")
    assert "success at 7 m/s: `hacl (authors' code)` 0.82 to 1.00 (n=3)" in met  # t reaches past 1: clipped
    assert switch_rule_markdown(default, EXPERIMENTS["table2"]) == []
    one_seed = "\n".join(switch_rule_markdown(default + ahead[:1], EXPERIMENTS["table2"]))
    assert "`hacl (authors' code)` 7.10 (n=1), the default" in one_seed and one_seed.endswith("needs two seeds.")


def test_comparison_counts_the_seeds_with_a_value_of_each_measure():
    """A seed whose every episode fell has a success but no vx: the vx sentence counts one seed, not two."""
    default = [_hacl_run("hacl", s, vx, 1.0) for s, vx in enumerate((6.5, 6.8, 6.6))]
    fallen = [_hacl_run("rma", 0, 4.0, 0.5), _hacl_run("rma", 1, math.nan, 0.0)]
    text = "\n".join(comparison_markdown(default + fallen, "curriculum", "hacl"))
    row = next(line for line in text.splitlines() if line.startswith("| rma |"))
    assert "| 3, 2 |" in row and "+2.63 |" in row  # the vx difference from the one seed with a value
    assert "vx at 7 m/s not resolved at this n (n = 3 and 1; Welch's t needs two seeds a side)" in row
    assert "success at 7 m/s not resolved at this n (n = 3 and 2: the interval holds 0)" in row
    one_seed = "\n".join(comparison_markdown(default + fallen[:1], "curriculum", "hacl"))
    assert (
        "| vx and success at 7 m/s not resolved at this n (n = 3 and 1; Welch's t needs two seeds a side) |" in one_seed
    )
    slow = [_hacl_run("uniform", s, vx, x) for s, (vx, x) in enumerate(((3.0, 0.2), (3.2, 0.3), (3.1, 0.25)))]
    both = "\n".join(comparison_markdown(default + slow, "curriculum", "hacl"))
    assert "| the default HACL is ahead in vx and success at 7 m/s |" in both


def test_a_row_whose_runs_trained_at_different_commits_says_so_seed_by_seed():
    at = {0: "14a5d1e", 1: "14a5d1e", 2: "6b69fc1"}
    runs = [dataclasses.replace(_hacl_run("hacl", s, 6.5, 1.0), seed=s, trained_at=c) for s, c in at.items()]
    runs.append(dataclasses.replace(_hacl_run("grid_adaptive", 0, 6.9, 1.0), trained_at="14a5d1e"))
    lines = commits_markdown(runs, None)
    assert "## Rows trained at more than one commit" in lines
    assert "- `hacl`: seeds 0, 1 at 14a5d1e; seed 2 at 6b69fc1" in lines
    assert not any("grid_adaptive" in line for line in lines)  # one commit: nothing to say
    assert commits_markdown(runs[:2], None) == []
