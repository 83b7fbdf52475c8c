"""Where a policy's reward and torque go at each command: what limits its speed.

Over the steady part of each episode (from ``steady_from_s``, before any failure): per reward term the mean
weighted reward per step (``scale x value x dt``, what the env logs as ``reward/<term>``), and per joint kind
(hip, thigh, calf; the four legs together) the share of steps at which the joint's torque is at
>= ``SATURATED`` of its limit, past the published motor envelope at the joint's speed (the DC line from the peak
torque at rest to 0 at the velocity limit, :class:`hacl.envs.motors.MotorEnvelope`), or its speed past its limit;
and the peak speed and torque. A command whose thigh torque sits at the limit
while the penalties cost as much as faster tracking would add is held back by the actuators and the reward
scales, not by training time.
"""

from __future__ import annotations

import math

import numpy as np

from hacl.envs.motors import MotorEnvelope
from hacl.evaluation import metrics
from hacl.robots.facts import JOINTS_PER_LEG, LEGS

SATURATED = 0.95
"""A joint's torque counts as at its limit from this fraction of the limit on."""

TOTAL = "total"
"""The row of the reward table with the sum over the terms (the reward PPO sees, before any clipping)."""

ENVELOPE_MARGIN = 0.05
"""A torque counts as past the envelope beyond this share of the peak torque (judged at the speed it was set at,
the last physics step's start)."""
WITHIN = 0.01
"""A policy stays within its motors' published envelope where no joint kind is past it (torque or speed) in more
than this share of steady steps at any command."""

SHARES = {
    "torque_at_limit": f"torque >= {SATURATED:.0%} of limit",
    "torque_past_envelope": "torque past the motor envelope",
    "speed_over_limit": "speed over limit",
}
"""The per-joint-kind shares of steady steps, by key prefix, with the label the table gives them."""
PLURAL = {"hip": "hips", "thigh": "thighs", "calf": "calves"}

PEAKS = {"peak_speed": "peak speed (rad/s)", "peak_torque": "peak torque (N m)"}
"""The per-joint-kind largest values over the steady steps (the largest over a command's episodes)."""


def episode_effort(
    reward_terms: dict[str, np.ndarray],
    joint_torques: np.ndarray,
    joint_vel: np.ndarray,
    torque_speeds: np.ndarray,
    torque_limits: np.ndarray,
    velocity_limits: np.ndarray,
    steady: np.ndarray,
) -> dict[str, np.ndarray]:
    """Per episode (one value per env; NaN without a steady step): ``reward/<term>``, ``reward/total``,
    the per-kind shares (:data:`SHARES`) and peaks (:data:`PEAKS`). Arrays are (steps, envs[, joints]);
    ``torque_speeds`` are the speeds the torques were set at (a control step's torque is its last physics step's,
    set at that step's start: a calf at its peak torque gains ~10 rad/s in one 5 ms step, so judging it at the
    step's end speed would count a motor on its line as past it)."""
    out = {f"reward/{name}": metrics.masked_mean(value, steady) for name, value in reward_terms.items()}
    out[f"reward/{TOTAL}"] = metrics.masked_mean(sum(reward_terms.values()), steady)
    published = MotorEnvelope(peak=torque_limits, stall=torque_limits, no_load=velocity_limits)
    low, high = published.bounds(torque_speeds)
    margin = ENVELOPE_MARGIN * torque_limits
    flags = {
        "torque_at_limit": np.abs(joint_torques) >= SATURATED * torque_limits,
        "torque_past_envelope": (joint_torques > high + margin) | (joint_torques < low - margin),
        "speed_over_limit": np.abs(joint_vel) > velocity_limits,
    }
    shape = (*steady.shape, len(LEGS), len(JOINTS_PER_LEG))
    for prefix, flag in flags.items():
        per_kind = flag.reshape(shape).mean(axis=-2)  # (steps, envs, kinds): the share of the four legs
        for k, kind in enumerate(JOINTS_PER_LEG):
            out[f"{prefix}/{kind}"] = metrics.masked_mean(per_kind[..., k], steady)
    for prefix, value in (("peak_speed", joint_vel), ("peak_torque", joint_torques)):
        per_kind = np.abs(value).reshape(shape).max(axis=-2)  # (steps, envs, kinds): the largest of the four legs
        for k, kind in enumerate(JOINTS_PER_LEG):
            seen = np.where(steady, per_kind[..., k], -np.inf).max(axis=0)
            out[f"{prefix}/{kind}"] = np.where(steady.any(axis=0), seen, np.nan)
    return out


def effort_rows(per_episode: dict[str, np.ndarray], picks: list[np.ndarray]) -> list[dict[str, float]]:
    """Per command (one boolean episode mask each), the mean of every effort quantity over its episodes that had
    a steady part."""
    names = [k for k in per_episode if k.split("/")[0] in ("reward", *SHARES, *PEAKS)]
    rows = []
    for pick in picks:
        row = {}
        for name in names:
            values = per_episode[name][pick]
            values = values[np.isfinite(values)]
            pool = np.max if name.split("/")[0] in PEAKS else np.mean
            row[name] = float(pool(values)) if len(values) else math.nan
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
            cells = " | ".join(_share(r.get(f"{prefix}/{kind}", math.nan)) for r in rows)
            lines.append(f"| {kind} {text} | {cells} |")
    for prefix, text in PEAKS.items():
        for kind in JOINTS_PER_LEG:
            value = (r.get(f"{prefix}/{kind}", math.nan) for r in rows)
            lines.append(
                f"| {kind} {text} | " + " | ".join("–" if not math.isfinite(v) else f"{v:.1f}" for v in value) + " |"
            )
    return lines


def envelope_line(labels: list[str], rows: list[dict[str, float]]) -> str:
    """One line: whether the policy stays within its motors' published envelope at every command, and if not,
    where it leaves it most (the joint kind, the share of steady steps, the command)."""
    worst = {}
    for prefix in ("torque_past_envelope", "speed_over_limit"):
        found = [
            (r.get(f"{prefix}/{kind}", math.nan), kind, label)
            for r, label in zip(rows, labels, strict=True)
            for kind in JOINTS_PER_LEG
        ]
        found = [f for f in found if math.isfinite(f[0])]
        worst[prefix] = max(found) if found else (math.nan, "", "")
    torque, speed = worst["torque_past_envelope"], worst["speed_over_limit"]
    if not (math.isfinite(torque[0]) and math.isfinite(speed[0])):
        return "Within the motors' published envelope: not measured (no steady steps)."
    if torque[0] <= WITHIN and speed[0] <= WITHIN:
        return (
            f"Within the motors' published envelope at every command: yes (at most {100 * torque[0]:.1f} % of steady "
            f"steps past the torque-speed line, {100 * speed[0]:.1f} % past the velocity limit)."
        )
    past = [
        f"the {PLURAL[kind]} past the {what} in {100 * share:.0f} % of steady steps at {label}"
        for (share, kind, label), what in ((torque, "torque-speed line"), (speed, "velocity limit"))
        if share > WITHIN
    ]
    return f"Within the motors' published envelope at every command: no ({'; '.join(past)})."


def _number(value: float) -> str:
    if not math.isfinite(value):
        return "–"
    return "0" if abs(value) < 5e-5 else f"{value:+.4f}"


def _share(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{100 * value:.0f} %"
