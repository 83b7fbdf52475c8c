"""What a finished episode tells the log (what it tells the curriculum: :mod:`hacl.curricula.signal`)."""

from __future__ import annotations

import numpy as np


def episode_log(
    commands: np.ndarray,
    fastest_vx: float,
    r_lin: np.ndarray,
    r_ang: np.ndarray,
    steps_run: np.ndarray,
    returns: np.ndarray,
    dt: float,
) -> dict[str, float]:
    """Statistics of the episodes that just ended (their commands, signals, lengths and returns)."""
    log = {}
    forward = (np.abs(commands[:, 0] - 1.0) < 0.3) & (np.abs(commands[:, 1]) < 0.3) & (np.abs(commands[:, 2]) < 0.5)
    if forward.any():  # the 1 m/s learning bar: r_lin on forward commands of about 1 m/s
        log["episode/r_lin_forward_1ms"] = float(r_lin[forward].mean())
    fastest = commands[:, 0] >= 0.9 * fastest_vx
    if fastest_vx > 0 and fastest.any():
        log["episode/vx_fastest_command"] = float(commands[fastest, 0].mean())
    return log | {
        "episode/r_lin": float(r_lin.mean()),
        "episode/r_ang": float(r_ang.mean()),
        "episode/length_s": float(steps_run.mean() * dt),
        "episode/return": float(returns.mean()),
        "episode/count": float(len(r_lin)),
    }
