"""Confidence intervals for results over seeds or episodes."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats


def t_factor(n: int, confidence: float = 0.95) -> float:
    """How many standard errors of the mean of ``n`` values the Student-t interval's half-width is."""
    return float(stats.t.ppf(0.5 + confidence / 2, n - 1))


def mean_ci(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    """Mean and half-width of its Student-t confidence interval (0 half-width for a single value)."""
    x = np.asarray(values, dtype=np.float64)
    mean = float(x.mean())
    if len(x) < 2:
        return mean, 0.0
    half = t_factor(len(x), confidence) * x.std(ddof=1) / np.sqrt(len(x))
    return mean, float(half)


def proportion_ci(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval (low, high) of a success rate; (nan, nan) without trials."""
    if trials == 0:
        return float("nan"), float("nan")
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return float(max(centre - half, 0.0)), float(min(centre + half, 1.0))


def _finite(values: Sequence[float] | np.ndarray) -> np.ndarray:
    x = np.asarray(values, dtype=np.float64)
    return x[np.isfinite(x)]


def finite_mean(values: Sequence[float] | np.ndarray) -> float:
    """Mean of the finite values; NaN when there are none."""
    x = _finite(values)
    return float(x.mean()) if len(x) else math.nan


def finite_mean_ci(values: Sequence[float] | np.ndarray) -> tuple[float, float, int]:
    """Mean, CI half-width and count of the finite values (a NaN metric, e.g. no steady time, is left out);
    NaN, NaN, 0 when there are none."""
    x = _finite(values)
    return (*mean_ci(x), len(x)) if len(x) else (math.nan, math.nan, 0)


def format_ci(mean: float, half: float, digits: int = 2, n: int | None = None) -> str:
    """How hacl prints a mean and its CI: ``mean ± half``; ``mean`` alone for one value (n = 1) or no CI;
    ``–`` for no value; with ``n``, `` (n=…)`` after it."""
    if not math.isfinite(mean):
        text = "–"
    elif n == 1 or not math.isfinite(half):
        text = f"{mean:.{digits}f}"
    else:
        text = f"{mean:.{digits}f} ± {half:.{digits}f}"
    return text if n is None else f"{text} (n={n})"


SEEDS_FOR_AN_INTERVAL = 5
"""Below this many seeds a table shows each seed's value; from it, the mean and its 95 % interval."""

Bounds = tuple[float, float]
UNBOUNDED: Bounds = (-math.inf, math.inf)
NON_NEGATIVE: Bounds = (0.0, math.inf)


def clipped_interval(values: Sequence[float] | np.ndarray, bounds: Bounds = UNBOUNDED) -> tuple[float, float, float]:
    """Mean of the finite values and its 95 % Student-t interval, clipped to the measure's range ``bounds``
    (a share cannot leave [0, 1], an iteration cannot be negative); NaNs with fewer than two values."""
    mean, half, n = finite_mean_ci(values)
    if n < 2:
        return mean, math.nan, math.nan
    return mean, max(mean - half, bounds[0]), min(mean + half, bounds[1])


def over_seeds(values: Sequence[float], digits: int = 2, bounds: Bounds = UNBOUNDED) -> str:
    """One measure over a row's seeds, as a table cell: below :data:`SEEDS_FOR_AN_INTERVAL` finite values each
    seed's value (``6.83 / 6.44 / 6.34``, ``–`` for a seed without one); from it the mean and its 95 % interval
    inside ``bounds`` (``6.54 [5.89, 7.18]``), with the count where a seed has no value."""
    finite = int(np.isfinite(np.asarray(values, dtype=np.float64)).sum())
    if finite < SEEDS_FOR_AN_INTERVAL:
        return " / ".join(f"{v:.{digits}f}" if math.isfinite(v) else "–" for v in values) or "–"
    mean, low, high = clipped_interval(values, bounds)
    text = f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
    return text if finite == len(values) else f"{text} (n={finite})"
