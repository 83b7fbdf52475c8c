"""Curricula: meta-samplers of velocity commands over a grid of bins, all behind one interface.

>>> from hacl.curricula import make_curriculum
>>> curriculum = make_curriculum("hacl", predictor="gru", seed=0)
>>> bins, commands = curriculum.sample(range(4096))   # at env resets
>>> curriculum.update(bins[:3], [0.9, 0.7, 0.8], [0.6, 0.5, 0.9])   # at episode ends, in time order
"""

from hacl.curricula import (  # noqa: F401  (importing a sampler registers it)
    alp_gmm,
    fixed_command,
    fixed_schedule,
    grid_adaptive,
    hacl,
    rma,
    self_paced,
    terrain_progression,
    thompson,
    ucb,
    uniform,
)
from hacl.curricula.base import CURRICULA, Curriculum, make_curriculum
from hacl.curricula.expansion import ExpansionConfig
from hacl.curricula.grid import CommandGrid, GridConfig
from hacl.curricula.plugins import load_plugins

load_plugins()  # the samplers other packages declare (entry points), before any config is built from the registry

__all__ = ["CURRICULA", "CommandGrid", "Curriculum", "ExpansionConfig", "GridConfig", "make_curriculum"]
