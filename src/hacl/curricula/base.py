"""The curriculum interface every sampler implements, and the name -> class registry.

A curriculum is a side channel of the env: the env asks it for commands when envs reset
(:meth:`Curriculum.sample`) and hands it the episode-mean tracking rewards of each finished episode
(:meth:`Curriculum.update`). It never sees the policy. Everything it holds is in
:meth:`Curriculum.state_dict`, made only of tensors and Python scalars so that checkpoints load with
``torch.load(..., weights_only=True)``.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import torch
import yaml

from hacl.curricula.grid import AXES, CommandGrid, GridConfig
from hacl.errors import HaclError
from hacl.serialization import build_config, tag

STATE_FORMAT = 1
EnvIds = np.ndarray | torch.Tensor | Sequence[int] | int


@dataclasses.dataclass(frozen=True)
class Events:
    """The finished episodes (or command segments) of one :meth:`Curriculum.update`, in time order, finite."""

    bins: np.ndarray
    """(n,) int64: each event's bin."""
    r_lin: np.ndarray
    """(n,) its linear tracking signal (hacl.curricula.signal.curriculum_signal)."""
    r_ang: np.ndarray
    """(n,) its angular tracking signal."""
    commands: np.ndarray | None = None
    """(n, 3) the commands :meth:`Curriculum.sample` gave those episodes, where the caller passed them."""


def normalise(weights: np.ndarray, volume: np.ndarray, eps: float = 0.0) -> np.ndarray:
    """Eq. 8 with eq. 9 by overlap: ``(w + eps) |cell ∩ box| / sum``, so a cell only partly inside the box is
    drawn in proportion to the part that is (equal weights are uniform over the box itself). A cell of
    volume 0 (outside the box) is never drawn; if every weight is 0, the result is uniform by volume."""
    v = np.asarray(volume, dtype=np.float64)
    p = (np.asarray(weights, dtype=np.float64) + eps) * v
    total = p.sum()
    if not np.isfinite(total) or total <= 0.0:
        p, total = v, v.sum()
    return p / total


def draw_bins(probabilities: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` bins drawn from ``probabilities`` by inverse CDF; a bin of probability 0 is never drawn."""
    cdf = np.cumsum(probabilities)
    u = rng.random(n) * cdf[-1]
    return np.minimum(np.searchsorted(cdf, u, side="right"), len(cdf) - 1).astype(np.int64)


def entropy(p: np.ndarray) -> float:
    """Shannon entropy (nats) of a distribution over bins."""
    nz = p[p > 0]
    return float(-(nz * np.log(nz)).sum())


class Curriculum(ABC):
    """A meta-sampler over the command grid. Subclasses set ``name`` and ``config_class``."""

    name: ClassVar[str]
    config_class: ClassVar[type]

    def __init__(self, grid: CommandGrid, config: Any, seed: int = 0) -> None:
        self.grid = grid
        self.config = config
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.num_updates = 0
        self.num_episodes = 0
        self.num_dropped = 0
        self.expansion = None
        """Eq. 10's range expansion (:class:`hacl.curricula.expansion.RangeExpansion`) of a sampler whose box
        follows it, else None; its state is saved with the sampler's."""
        self.expands = False
        """Whether eq. 10 sets the box (False where a sampler grows it otherwise: HACL's bump rule)."""

    # ----------------------------------------------------------------- the three calls
    def sample(self, env_ids: EnvIds) -> tuple[np.ndarray, np.ndarray]:
        """Bins and commands for the given envs: ``(bin_ids (n,) int64, commands (n, 3) float32)``."""
        n = int(env_ids) if isinstance(env_ids, int) else len(env_ids)
        if n == 0:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 3), dtype=np.float32)
        return self._draw(n)

    def update(
        self,
        bin_ids: Any,
        r_lin: Any,
        r_ang: Any,
        commands: Any = None,
    ) -> None:
        """Feed the episode means of finished episodes, in time order. Non-finite rewards are dropped.

        ``commands`` (n, 3), the commands :meth:`sample` gave those episodes, let eq. 10 judge a box's edge
        only on episodes commanded beyond the previous edge (:mod:`hacl.curricula.expansion`); without them
        an episode is judged by its bin alone.
        """
        bins = np.asarray(_numpy(bin_ids), dtype=np.int64).reshape(-1)
        lin = np.asarray(_numpy(r_lin), dtype=np.float64).reshape(-1)
        ang = np.asarray(_numpy(r_ang), dtype=np.float64).reshape(-1)
        if not len(bins) == len(lin) == len(ang):
            raise HaclError(
                f"curriculum.update: bin_ids, r_lin and r_ang differ in length ({len(bins)}, {len(lin)}, {len(ang)})"
            )
        if len(bins) and (bins.min() < 0 or bins.max() >= self.grid.num_bins):
            raise HaclError(f"curriculum.update: bin ids must lie in [0, {self.grid.num_bins})")
        cmds = None if commands is None else np.asarray(_numpy(commands), dtype=np.float64).reshape(-1, 3)
        if cmds is not None and len(cmds) != len(bins):
            raise HaclError(f"curriculum.update: {len(cmds)} commands for {len(bins)} events")
        finite = np.isfinite(lin) & np.isfinite(ang)
        self.num_dropped += int((~finite).sum())
        events = Events(bins[finite], lin[finite], ang[finite], None if cmds is None else cmds[finite])
        if len(events.bins) == 0:
            return
        self._learn(events)
        if self.expansion is not None and self.expands:
            self.expansion.observe(events.bins, events.r_lin, events.r_ang, events.commands)
        self.num_updates += 1
        self.num_episodes += len(bins)

    def state_dict(self) -> dict[str, Any]:
        """All a resumed run needs: weights, models, optimiser, active box, RNG, counters."""
        return {
            "format": STATE_FORMAT,
            "name": self.name,
            "grid_shape": list(self.grid.shape),
            "counters": [self.num_updates, self.num_episodes, self.num_dropped],
            "rng": self.rng.bit_generator.state,
            "sampler": self._saved_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT or "sampler" not in state:
            raise HaclError("not a hacl curriculum state")
        if state["name"] != self.name:
            raise HaclError(f"the state is of curriculum '{state['name']}', not '{self.name}'")
        if list(state["grid_shape"]) != list(self.grid.shape):
            raise HaclError(f"the state is for a {state['grid_shape']} grid, not {list(self.grid.shape)}")
        self.num_updates, self.num_episodes, self.num_dropped = (int(c) for c in state["counters"])
        self.rng.bit_generator.state = state["rng"]
        saved = state["sampler"]
        if self.expansion is not None:
            self.expansion.load_state_dict(saved["expansion"])
        self._load_sampler_state(saved)

    def _saved_state(self) -> dict[str, Any]:
        """The state under ``"sampler"``: eq. 10's expansion where the sampler has one, then its own."""
        expansion = {} if self.expansion is None else {"expansion": self.expansion.state_dict()}
        return expansion | self._sampler_state()

    def training_terms(self, steps_per_iteration: int) -> tuple[Any, ...]:
        """What this curriculum changes in the env over training beside its commands
        (:class:`hacl.curricula.terms.TrainingTerm`s, in the order they act); ``steps_per_iteration`` is PPO's
        rollout length, what a term counts iterations in. None by default."""
        return ()

    def volume(self) -> np.ndarray:
        """Per cell, the volume of ``cell ∩ active box`` (0 outside it): the weights of a uniform draw."""
        return self.grid.overlap_volume(self.half_width)

    def frontier(self) -> np.ndarray:
        """Mask of the cells on the box's edge along an axis that can still grow (what eq. 10 would judge)."""
        return self.grid.open_frontier(self.half_width)

    def stats(self) -> dict[str, float]:
        """Scalars for logging: active box, how alive the sampling distribution is, counters, sampler's own.

        ``entropy_normalised`` is ``H(p) / log(active cells)`` (1: uniform over the cells); ``density_ratio``
        the largest over the smallest draw density ``p / |cell ∩ box|`` over the cells that can be
        drawn (1: uniform in the box); ``frontier_draw_share`` the probability that a draw lands in a
        :meth:`frontier` cell, next to
        ``frontier_volume_share``, the share of the box's volume those cells hold.
        """
        p = self.probabilities()
        volume = self.volume()
        active = volume > 0
        n_active = int(active.sum())
        frontier = self.frontier()
        drawn = p > 0
        density = p[drawn] / volume[drawn]
        out = {f"{axis}_max": float(a) for axis, a in zip(AXES, self.half_width, strict=True)}
        h = entropy(p)
        out |= {
            "active_bins": float(n_active),
            "entropy": h,
            "entropy_normalised": h / np.log(n_active) if n_active > 1 else 1.0,
            "density_ratio": float(density.max() / density.min()),
            "frontier_draw_share": float(p[frontier].sum()),
            "frontier_volume_share": float(volume[frontier].sum() / volume.sum()),
            "episodes": float(self.num_episodes),
            "dropped_events": float(self.num_dropped),
        }
        return out | self._frontier_stats(p) | self._stats(p)

    # ----------------------------------------------------------------- what samplers provide
    @property
    @abstractmethod
    def half_width(self) -> np.ndarray:
        """Half-widths (vx, vy, wz) of the active box."""

    @abstractmethod
    def probabilities(self) -> np.ndarray:
        """The sampling distribution over all bins (0 outside the active box), for logging and tests."""

    @abstractmethod
    def _learn(self, events: Events) -> None:
        """What the sampler learns from the finished episodes (eq. 10's expansion, where it has one, follows)."""

    def _draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Two-stage sampling (eq. 9): a bin from the distribution, then a command uniform in it."""
        bins = draw_bins(self.probabilities(), n, self.rng)
        return bins, self.grid.sample_in_cells(bins, self.half_width, self.rng)

    def _sampler_state(self) -> dict[str, Any]:
        """The sampler's own state (tensors and scalars), beside its expansion's."""
        return {}

    def _load_sampler_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`_sampler_state` (``state`` holds the expansion's too, under ``"expansion"``)."""
        return None

    def _frontier_stats(self, p: np.ndarray) -> dict[str, float]:
        """Frontier diagnostics beyond the common ones, from the draw probabilities ``p`` stats() computed."""
        return {}

    def _stats(self, p: np.ndarray) -> dict[str, float]:
        """The sampler's own scalars; ``p`` is the draw distribution stats() already computed."""
        return {}


def _numpy(x: Any) -> Any:
    return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x


def tensor(x: np.ndarray) -> torch.Tensor:
    """A numpy array as a tensor for a state dict (copied, so later in-place changes do not leak in)."""
    return torch.from_numpy(np.array(x, copy=True))


# --------------------------------------------------------------------- registry
CURRICULA: dict[str, type[Curriculum]] = {}


def register(cls: type[Curriculum]) -> type[Curriculum]:
    """Class decorator: make a sampler available to :func:`make_curriculum` under ``cls.name``.

    Its config class is tagged with the same name (``sampler_name``), so that a config alone says which
    sampler it configures: in a TrainConfig, a YAML run folder and a checkpoint.
    """
    CURRICULA[cls.name] = cls
    tag(cls.config_class, cls.name)
    return cls


def sampler_name(config: Any) -> str:
    """The registered name of the sampler a config instance belongs to."""
    name = getattr(type(config), "sampler_name", None)
    if name not in CURRICULA or CURRICULA[name].config_class is not type(config):
        raise HaclError(f"{type(config).__name__} is not the config of a registered curriculum")
    return name


def curriculum_row(config: Any) -> str:
    """A curriculum's Table II row: the config's own ``row`` where it has one (HACL's names its reading of eq. 7),
    else the sampler's registered name."""
    return getattr(config, "row", None) or sampler_name(config)


def curriculum_label(config: Any) -> str:
    """A short name for reports and run folders: the config's own ``label`` where it has one (HACL's names its
    predictor and a non-default reading of eq. 7), else the sampler's registered name."""
    return getattr(config, "label", None) or sampler_name(config)


def make_curriculum(
    name: str,
    grid: GridConfig | CommandGrid | None = None,
    seed: int = 0,
    config: Any = None,
    **overrides: Any,
) -> Curriculum:
    """Build a registered sampler: ``make_curriculum("hacl", predictor="gru", kappa=0.2)``."""
    if name not in CURRICULA:
        raise HaclError(f"unknown curriculum '{name}' (known: {', '.join(sorted(CURRICULA))})")
    cls = CURRICULA[name]
    if config is None:
        config = build_config(cls.config_class, overrides, f"curriculum '{name}'")
    elif overrides:
        options = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
        config = build_config(type(config), options | overrides, f"curriculum '{name}'")
    if not isinstance(grid, CommandGrid):
        grid = CommandGrid(grid)
    return cls(grid, config, seed)


def curriculum_config(name: str, **options: Any) -> Any:
    """The typed config of sampler ``name`` with ``options`` set: ``curriculum_config("hacl", predictor="mlp")``."""
    if name not in CURRICULA:
        raise HaclError(f"unknown curriculum '{name}' (known: {', '.join(sorted(CURRICULA))})")
    return build_config(CURRICULA[name].config_class, options, f"curriculum '{name}'")


def curriculum_from_config(config: Any, grid: GridConfig | CommandGrid | None = None, seed: int = 0) -> Curriculum:
    """The sampler a typed config (e.g. ``HACLConfig(predictor="mlp")``) belongs to, built from it."""
    return make_curriculum(sampler_name(config), grid=grid, seed=seed, config=config)


def parse_sampler(written: str) -> tuple[str, dict[str, Any]]:
    """A sampler variant written on a command line for the test bed and benchmarks, e.g.
    ``"hacl:predictor=lstm,kappa=0.1"`` -> ``("hacl", {"predictor": "lstm", "kappa": 0.1})``; values are
    YAML scalars, checked by the sampler's config when it is built."""
    name, _, options = written.partition(":")
    if name not in CURRICULA:
        raise HaclError(f"unknown curriculum '{name}' (known: {', '.join(sorted(CURRICULA))})")
    overrides = {}
    for item in filter(None, options.split(",")):
        key, sep, value = item.partition("=")
        if not sep:
            raise HaclError(f"sampler option '{item}' in '{written}' needs the form key=value")
        try:
            overrides[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise HaclError(f"sampler option '{item}' in '{written}': '{value}' is not a plain value") from None
    return name, overrides
