"""What a finished episode (or command segment) tells the curriculum, for every trainer that feeds one.

The curriculum signal is Margolis et al.'s (rapid-locomotion-rl, walk-these-ways): the episode's summed
tracking rewards divided by the steps the episode *could* have run, not the steps it did, so a robot that
tracks perfectly for 2 s of a 20 s episode and falls scores 0.1, not 1. Every curriculum and eq. 10's
range expansion see this one signal, from this project's env and from the mjlab command term alike.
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
