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


def summarise(values: Sequence[float], digits: int = 2) -> str:
    """``mean ± CI (n)`` over the finite values (seeds, runs)."""
    mean, half, n = finite_mean_ci(values)
    return format_ci(mean, half, digits, n)
