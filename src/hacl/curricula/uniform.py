"""``uniform``: commands uniform over the full box from the first episode (the "wide range" control).

Margolis et al. and the paper report that a wide initial range such as [-5, 5] destabilises learning;
this sampler is that control. Cells are weighted by their volume inside the box, so the two-stage draw
is uniform in the box itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.curricula.base import Curriculum, Events, normalise, register


@dataclass(frozen=True)
class UniformConfig:
    """No options: the box is the grid's limits."""


@register
class Uniform(Curriculum):
    name = "uniform"
    config_class = UniformConfig

    @property
    def half_width(self) -> np.ndarray:
        return self.grid.limits

    def probabilities(self) -> np.ndarray:
        return normalise(np.zeros(self.grid.num_bins), self.volume())

    def _learn(self, events: Events) -> None:
        """Uniform sampling learns nothing."""
