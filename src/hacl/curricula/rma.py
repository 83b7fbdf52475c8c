"""``rma``: the curriculum of RMA (Kumar et al., *Rapid Motor Adaptation*, RSS 2021), the row "RMA" of Table II.

RMA's curriculum is on the reward, not on the commands: every penalty coefficient is multiplied by a
factor ``k`` that starts small (``k0 = 0.03``) and rises geometrically towards full weight,
``k <- k ** 0.997`` once per training iteration, so that the policy first learns to move and only then to
move economically. That ramp is the curriculum's training term (:class:`hacl.curricula.terms.PenaltyRamp`,
declared by :meth:`RMA.training_terms`, once per PPO iteration); commands come from the fixed
command-range schedule of :mod:`hacl.curricula.fixed_schedule`, as in legged_gym.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from hacl.curricula.base import register
from hacl.curricula.fixed_schedule import FixedSchedule, FixedScheduleConfig
from hacl.curricula.terms import PenaltyRamp, TrainingTerm
from hacl.errors import HaclError


@dataclass(frozen=True)
class RMAConfig(FixedScheduleConfig):
    initial_penalty_scale: float = 0.03
    """k0: the penalty coefficients' factor at the start (RMA: 0.03)."""
    penalty_exponent: float = 0.997
    """k <- k ** exponent once per iteration (RMA: 0.997; k is 0.84 after 1000 iterations, 0.9 after ~1170)."""

    REMOVED_OPTIONS: ClassVar[tuple[str, ...]] = ("steps_per_iteration",)
    """Options of older configs, read and ignored: the ramp now counts PPO's own steps per iteration."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.initial_penalty_scale <= 1.0 or not 0.0 < self.penalty_exponent < 1.0:
            raise HaclError("rma: initial_penalty_scale must lie in (0, 1] and penalty_exponent in (0, 1)")


@register
class RMA(FixedSchedule):
    """The fixed schedule's commands; the reward's ramp is the env's training term."""

    name = "rma"
    config_class = RMAConfig

    def training_terms(self, steps_per_iteration: int) -> tuple[TrainingTerm, ...]:
        """The penalty ramp, once per PPO iteration, before the schedule's clock."""
        cfg = self.config
        ramp = PenaltyRamp(cfg.initial_penalty_scale, cfg.penalty_exponent, steps_per_iteration)
        return (ramp, *super().training_terms(steps_per_iteration))
