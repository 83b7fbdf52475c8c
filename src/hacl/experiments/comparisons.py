"""Each row of a table against its reference at 7 m/s: the difference of the seeds' means with Welch's 95 %
interval and what it shows (ahead, behind, not resolved at this n), and the rule that decides which reading of
eq. 7 is the default (Table II's authors'-code reading against the project's)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

from scipy import stats

from hacl.evaluation.statistics import NON_NEGATIVE, UNBOUNDED, Bounds, clipped_interval, finite_mean, format_ci
from hacl.experiments import definitions
from hacl.experiments.records import RunRecord, grouped


@dataclass(frozen=True)
class Measure:
    """One of the measures the comparisons at 7 m/s weigh."""

    name: str
    """How the table names it."""
    field: str
    """The tracking field of a run's record."""
    bounds: Bounds
    """The measure's range, which an interval of a row's mean is clipped to."""
    difference_bounds: Bounds
    """The range of a difference of two rows' means, which the difference's interval is clipped to."""


AT_SEVEN = (
    Measure("vx at 7 m/s", "vx_achieved", NON_NEGATIVE, UNBOUNDED),
    Measure("success at 7 m/s", "success", (0.0, 1.0), (-1.0, 1.0)),
)
"""What the comparisons at 7 m/s weigh."""


def _at_seven(members: list[RunRecord], field: str) -> list[float]:
    """One tracking field at the 7 m/s command, a value per run."""
    return [getattr(r.tracking_at(7.0), field) for r in members]


def welch(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """Mean of ``a`` minus mean of ``b`` and its 95 % confidence interval by Welch's t (unequal variances);
    NaN bounds with fewer than two finite values on a side, or no spread on either."""
    a = [x for x in a if math.isfinite(x)]
    b = [x for x in b if math.isfinite(x)]
    if not a or not b:
        return math.nan, math.nan, math.nan
    difference = finite_mean(a) - finite_mean(b)
    if min(len(a), len(b)) < 2 or (len(set(a)) == 1 and len(set(b)) == 1):
        return difference, math.nan, math.nan
    with warnings.catch_warnings():
        # A side whose seeds agree (1 of 8 up on each) has no spread; scipy warns on it though Welch's interval
        # stays exact, and the warning would reach every table command's output.
        warnings.filterwarnings("ignore", "Precision loss", RuntimeWarning)
        interval = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    return difference, float(interval.low), float(interval.high)


@dataclass(frozen=True)
class Verdict:
    """What a difference's 95 % interval shows: ``"ahead"``, ``"behind"`` or ``"not resolved"``, and for the
    last why (the seeds on each side with a value, and what is missing). Kept apart from the measure it is
    about, so that two measures with one verdict read as one sentence."""

    outcome: Literal["ahead", "behind", "not resolved"]
    why: str = ""

    def sentence(self, what: str) -> str:
        if self.outcome == "not resolved":
            return f"{what} not resolved at this n ({self.why})"
        return f"the default HACL is {self.outcome} in {what}"


def verdict(low: float, high: float, counts: tuple[int, int]) -> Verdict:
    """The verdict on a difference's 95 % interval, where ``counts`` are the seeds on each side with a value
    of the measure (a seed whose every episode fell has no vx)."""
    seeds = f"n = {counts[0]} and {counts[1]}"
    if not (math.isfinite(low) and math.isfinite(high)):
        if min(counts) < 2:
            return Verdict("not resolved", f"{seeds}; Welch's t needs two seeds a side")
        return Verdict("not resolved", f"{seeds}; each side's seeds agree: Welch's t has no spread")
    if low > 0:
        return Verdict("ahead")
    if high < 0:
        return Verdict("behind")
    return Verdict("not resolved", f"{seeds}: the interval holds 0")


def _sentences(verdicts: list[Verdict]) -> str:
    """One sentence per measure at 7 m/s; measures with one verdict share a sentence ("vx and success ...")."""
    if len(set(verdicts)) == 1:
        measures = " and ".join(m.name.removesuffix(" at 7 m/s") for m in AT_SEVEN)
        return verdicts[0].sentence(f"{measures} at 7 m/s")
    return "; ".join(v.sentence(m.name) for v, m in zip(verdicts, AT_SEVEN, strict=True))


def comparison_markdown(rows: list[RunRecord], key: str, reference: str) -> list[str]:
    """Each row against the reference row at 7 m/s: the difference in achieved vx and in success, 95 % CI."""
    groups = grouped(rows, key)
    if reference not in groups:
        return []
    base = groups[reference]
    lines = [
        "",
        f"## The default HACL (`{reference}`) against each row, at 7 m/s",
        "",
        "Differences are the default's mean minus the row's, with the 95 % CI of Welch's t over seeds (a "
        "difference in success clipped to [-1, +1]).",
        "",
        f"| {key} | n | difference in vx at 7 (m/s) | difference in success at 7 | what it shows |",
        "| --- | --- | --- | --- | --- |",
    ]
    for group, members in groups.items():
        if group == reference:
            continue
        cells, verdicts = [], []
        for measure in AT_SEVEN:
            ours, theirs = _at_seven(base, measure.field), _at_seven(members, measure.field)
            difference, low, high = welch(ours, theirs)
            low, high = max(low, measure.difference_bounds[0]), min(high, measure.difference_bounds[1])
            interval = f" [{low:+.2f}, {high:+.2f}]" if math.isfinite(low) else ""
            cells.append(f"{difference:+.2f}{interval}" if math.isfinite(difference) else "–")
            counts = (sum(map(math.isfinite, ours)), sum(map(math.isfinite, theirs)))
            verdicts.append(verdict(low, high, counts))
        lines.append(f"| {group} | {len(base)}, {len(members)} | {cells[0]} | {cells[1]} | {_sentences(verdicts)} |")
    return lines


def intervals_apart(default: list[float], challenger: list[float], bounds: Bounds = UNBOUNDED) -> bool | None:
    """Whether the challenger's 95 % interval over seeds (clipped to the measure's range ``bounds``, which decides
    nothing: a clipped end is one the other interval cannot pass) lies wholly above the default's; None with fewer
    than two finite values on a side (no interval to compare)."""
    ours, theirs = clipped_interval(default, bounds), clipped_interval(challenger, bounds)
    if not (math.isfinite(ours[2]) and math.isfinite(theirs[1])):
        return None
    return theirs[1] > ours[2]


def _interval(values: list[float], bounds: Bounds) -> str:
    """``low to high (n = k)``: the 95 % interval over seeds inside ``bounds``; the mean alone with one value, –
    with none."""
    mean, low, high = clipped_interval(values, bounds)
    n = sum(map(math.isfinite, values))
    if n < 2:
        return format_ci(mean, math.nan, 2, n)
    return f"{low:.2f} to {high:.2f} (n={n})"


def switch_rule_markdown(rows: list[RunRecord], experiment: definitions.Experiment) -> list[str]:
    """The rule that decides the default reading of eq. 7, applied to the runs at hand: the experiment's
    challenger (the authors'-code reading) replaces its reference if at 7 m/s it is ahead on achieved vx and on
    success, the two rows' 95 % intervals apart."""
    groups = grouped(rows, experiment.group_by)
    reference, challenger_name = experiment.reference, experiment.challenger
    default, challenger = groups.get(reference, []), groups.get(challenger_name, [])
    if not default or not challenger:
        return []
    lines = [
        "",
        f"## Which reading of eq. 7 is the default: `{challenger_name}` against `{reference}`",
        "",
        "The rule, fixed before the runs: the authors'-code reading becomes the default if at 7 m/s it is ahead on "
        "achieved vx and on success with the two rows' 95 % intervals over seeds apart.",
        "",
    ]
    decisions = []
    for measure in AT_SEVEN:
        ours, theirs = _at_seven(default, measure.field), _at_seven(challenger, measure.field)
        apart = intervals_apart(ours, theirs, measure.bounds)
        decisions.append(apart)
        judged = {None: "no interval yet (a row has fewer than two seeds)", True: "apart", False: "not apart"}[apart]
        intervals = (
            f"`{challenger_name}` {_interval(theirs, measure.bounds)}, the default {_interval(ours, measure.bounds)}"
        )
        lines.append(f"- {measure.name}: {intervals}: {judged}.")
    if None in decisions:
        outcome = "Not decided yet: each row needs two seeds."
    elif all(decisions):
        outcome = f"The rule is met: `{challenger_name}` is ahead on both and becomes the default."
    else:
        outcome = "The rule is not met, so the default stays."
    return [*lines, "", outcome]
