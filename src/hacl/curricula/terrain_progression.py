"""``terrain_progression``: terrain levels of rising difficulty, the row of Aractingi et al. (Solo12) in Table II.

As in legged_gym's terrain curriculum (Rudin et al. 2022), which Aractingi et al. and Hutter's group use:
the env's terrains, in the order of ``EnvConfig.terrain.kinds``, are levels of rising difficulty (the
``terrain_progression`` experiments use flat, rough, stones, slope15, slope20). When an episode ends, an
env that walked farther than ``promote_distance_m`` moves up a level, and one that walked less than
``demote_fraction`` of the distance its command asked for (``|v_cmd| x episode length``) moves down; an
env that climbs past the last level is sent to a random level, so that the hardest terrain never
empties the easy ones (legged_gym). The levels are the curriculum's training term
(:class:`hacl.curricula.terms.TerrainLevels`, declared by :meth:`TerrainProgression.training_terms`); commands
follow the fixed command-range schedule of :mod:`hacl.curricula.fixed_schedule`. Envs start spread over the
levels round-robin.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hacl.curricula.base import register
from hacl.curricula.fixed_schedule import FixedSchedule, FixedScheduleConfig
from hacl.curricula.terms import TerrainLevels, TrainingTerm
from hacl.errors import HaclError


@dataclass(frozen=True)
class TerrainProgressionConfig(FixedScheduleConfig):
    promote_distance_m: float = 4.0
    """Distance (m) an episode must cover to move up a level (legged_gym: half its 8 m terrain tile)."""
    demote_fraction: float = 0.5
    """Move down when the distance walked is below this share of the commanded distance (legged_gym: 0.5)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.promote_distance_m <= 0 or not 0.0 <= self.demote_fraction <= 1.0:
            raise HaclError("terrain_progression: promote_distance_m must be > 0 and demote_fraction in [0, 1]")


@register
class TerrainProgression(FixedSchedule):
    """The fixed schedule's commands; the terrain levels are the env's training term."""

    name = "terrain_progression"
    config_class = TerrainProgressionConfig

    def training_terms(self, steps_per_iteration: int) -> tuple[TrainingTerm, ...]:
        """The schedule's clock, then the terrain levels (drawing from this sampler's generator)."""
        cfg = self.config
        levels = TerrainLevels(cfg.promote_distance_m, cfg.demote_fraction, self.rng)
        return (*super().training_terms(steps_per_iteration), levels)

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        super()._load_sampler_state({k: v for k, v in state.items() if k != "moves"})  # older states held the term's
