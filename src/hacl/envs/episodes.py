"""What a finished episode tells the curriculum, and what it tells the log.

The curriculum signal is Margolis et al.'s (rapid-locomotion-rl, walk-these-ways): the episode's summed
tracking rewards divided by the steps the episode *could* have run, not the steps it did, so a robot that
tracks perfectly for 2 s of a 20 s episode and falls scores 0.1, not 1. Every curriculum and eq. 10's
range expansion see this one signal.
"""

from __future__ import annotations

import numpy as np


def curriculum_signal(
    r_lin_sum: np.ndarray, r_ang_sum: np.ndarray, steps_run: np.ndarray, steps_left: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per episode: ``(sum r_lin, sum r_ang) / (steps run + steps it still had)``; a fall keeps its zeros. Numpy
    arrays or torch tensors alike (the mjlab command term passes its tensors)."""
    full = (steps_run + steps_left).clip(min=1)
    return r_lin_sum / full, r_ang_sum / full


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
