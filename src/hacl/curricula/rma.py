"""``rma``: the curriculum of RMA (Kumar et al., *Rapid Motor Adaptation*, RSS 2021), the row "RMA" of Table II.

RMA's curriculum is on the reward, not on the commands: every penalty coefficient is multiplied by a
factor ``k`` that starts small (``k0 = 0.03``) and rises geometrically towards full weight,
``k <- k ** 0.997`` once per training iteration, so that the policy first learns to move and only then to
move economically. The env reads it through the curriculum hook :meth:`Curriculum.penalty_scale` and
applies it to every reward term with a negative scale. Commands come from the fixed command-range
schedule of :mod:`hacl.curricula.fixed_schedule`, as in legged_gym.

``k`` is a pure function of the env's control-step count (``iteration = step // steps_per_iteration``),
so a resumed run continues the ramp exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hacl.curricula.base import register
from hacl.curricula.fixed_schedule import FixedSchedule, FixedScheduleConfig
from hacl.errors import HaclError


@dataclass(frozen=True)
class RMAConfig(FixedScheduleConfig):
    initial_penalty_scale: float = 0.03
    """k0: the penalty coefficients' factor at the start (RMA: 0.03)."""
    penalty_exponent: float = 0.997
    """k <- k ** exponent once per iteration (RMA: 0.997; k is 0.84 after 1000 iterations, 0.9 after ~1170)."""
    steps_per_iteration: int = 24
    """Env control steps per training iteration (PPO's num_steps_per_env)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.initial_penalty_scale <= 1.0 or not 0.0 < self.penalty_exponent < 1.0:
            raise HaclError("rma: initial_penalty_scale must lie in (0, 1] and penalty_exponent in (0, 1)")
        if self.steps_per_iteration < 1:
            raise HaclError(f"rma.steps_per_iteration must be >= 1, got {self.steps_per_iteration}")


@register
class RMA(FixedSchedule):
    name = "rma"
    config_class = RMAConfig

    def penalty_scale(self, env_step: int) -> float:
        cfg = self.config
        iteration = env_step // cfg.steps_per_iteration
        self._last_penalty_scale = float(cfg.initial_penalty_scale ** (cfg.penalty_exponent**iteration))
        return self._last_penalty_scale

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        return {"penalty_scale": getattr(self, "_last_penalty_scale", self.config.initial_penalty_scale)}
