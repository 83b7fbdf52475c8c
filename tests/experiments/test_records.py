"""An experiment run's record: built from eval.json's contents, read by field, flattened only for the CSV."""

import math

from hacl.evaluation.statistics import format_ci, summarise
from hacl.experiments.definitions import TrialSpec
from hacl.experiments.records import run_record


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
    history = [{"curriculum/vx_max": 1.0}, {"curriculum/vx_max": 2.5, "episode/r_lin": 0.8, "perf/wall_s": 120.0}]
    record = run_record("go1_hacl_s0", TrialSpec(), evaluation, history, 4000, "hacl")
    assert (record.vx_command_top, record.vx_at_top, record.success_at_top) == (7.0, 3.0, 0.25)
    assert record.top_speed == 5.2  # the fastest command with success >= 0.5
    assert (record.bins, record.curriculum) == (4000, "hacl")
    assert record.wz_at_top == 1.8 and record.vx_max_reached == 2.5 and record.train_minutes == 2.0
    assert record.tracking_at(6.0).vx_achieved == 5.2 and math.isnan(record.tracking_at(4.0).vx_achieved)
    assert record.terrain("stairs").top_speed == 0.8 and math.isnan(record.terrain("gaps").top_speed)
    row = record.csv_row()
    assert row["tracking_vx_6"] == 5.2 and row["top_speed_stairs"] == 0.8 and "tracking" not in row


def test_one_mean_ci_format():
    assert format_ci(1.234, 0.05) == "1.23 ± 0.05"
    assert format_ci(1.234, 0.0, 2, n=1) == "1.23 (n=1)"
    assert format_ci(math.nan, math.nan) == "–"
    assert summarise([1.0, 3.0, math.nan]) == "2.00 ± 12.71 (n=2)"
    assert summarise([math.nan]) == "– (n=0)"
