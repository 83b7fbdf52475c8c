"""Where a policy's reward and torque go at each command: what limits its speed.

Over the steady part of each episode (from ``steady_from_s``, before any failure): per reward term the mean
weighted reward per step (``scale x value x dt``, what the env logs as ``reward/<term>``), and per joint kind
(hip, thigh, calf; the four legs together) the share of steps at which the joint's torque is at
>= ``SATURATED`` of its limit or its speed past its limit. A command whose thigh torque sits at the limit
while the penalties cost as much as faster tracking would add is held back by the actuators and the reward
scales, not by training time.
"""

from __future__ import annotations

import math

import numpy as np

from hacl.evaluation import metrics
from hacl.robots.facts import JOINTS_PER_LEG, LEGS

SATURATED = 0.95
"""A joint's torque counts as at its limit from this fraction of the limit on."""

TOTAL = "total"
"""The row of the reward table with the sum over the terms (the reward PPO sees, before any clipping)."""

SHARES = {"torque_at_limit": f"torque >= {SATURATED:.0%} of limit", "speed_over_limit": "speed over limit"}
"""The per-joint-kind shares of steady steps, by key prefix, with the label the table gives them."""


def episode_effort(
    reward_terms: dict[str, np.ndarray],
    joint_torques: np.ndarray,
    joint_vel: np.ndarray,
    torque_limits: np.ndarray,
    velocity_limits: np.ndarray,
    steady: np.ndarray,
) -> dict[str, np.ndarray]:
    """Per episode (one value per env; NaN without a steady step): ``reward/<term>``, ``reward/total``,
    ``torque_at_limit/<kind>`` and ``speed_over_limit/<kind>``. Arrays are (steps, envs[, joints])."""
    out = {f"reward/{name}": metrics.masked_mean(value, steady) for name, value in reward_terms.items()}
    out[f"reward/{TOTAL}"] = metrics.masked_mean(sum(reward_terms.values()), steady)
    flags = {
        "torque_at_limit": np.abs(joint_torques) >= SATURATED * torque_limits,
        "speed_over_limit": np.abs(joint_vel) > velocity_limits,
    }
    shape = (*steady.shape, len(LEGS), len(JOINTS_PER_LEG))
    for prefix, flag in flags.items():
        per_kind = flag.reshape(shape).mean(axis=-2)  # (steps, envs, kinds): the share of the four legs
        for k, kind in enumerate(JOINTS_PER_LEG):
            out[f"{prefix}/{kind}"] = metrics.masked_mean(per_kind[..., k], steady)
    return out


def effort_rows(per_episode: dict[str, np.ndarray], picks: list[np.ndarray]) -> list[dict[str, float]]:
    """Per command (one boolean episode mask each), the mean of every effort quantity over its episodes that had
    a steady part."""
    names = [k for k in per_episode if k.split("/")[0] in ("reward", *SHARES)]
    rows = []
    for pick in picks:
        row = {}
        for name in names:
            values = per_episode[name][pick]
            values = values[np.isfinite(values)]
            row[name] = float(values.mean()) if len(values) else math.nan
        rows.append(row)
    return rows


def effort_table(labels: list[str], rows: list[dict[str, float]]) -> list[str]:
    """Markdown: one column per command, one row per reward term (largest magnitude first), then the total and
    the joint kinds' torque and speed shares."""
    if not rows:
        return []
    terms = [k for k in rows[0] if k.startswith("reward/") and k != f"reward/{TOTAL}"]
    terms.sort(key=lambda k: -max(abs(r[k]) if math.isfinite(r[k]) else 0.0 for r in rows))
    lines = ["| | " + " | ".join(labels) + " |", "| --- |" + " --- |" * len(labels)]
    for name in [*terms, f"reward/{TOTAL}"]:
        label = name.removeprefix("reward/")
        cells = " | ".join(_number(r[name]) for r in rows)
        lines.append(f"| {'**total**' if label == TOTAL else label} | {cells} |")
    for prefix, text in SHARES.items():
        for kind in JOINTS_PER_LEG:
            cells = " | ".join(_share(r[f"{prefix}/{kind}"]) for r in rows)
            lines.append(f"| {kind} {text} | {cells} |")
    return lines


def _number(value: float) -> str:
    if not math.isfinite(value):
        return "–"
    return "0" if abs(value) < 5e-5 else f"{value:+.4f}"


def _share(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{100 * value:.0f} %"
