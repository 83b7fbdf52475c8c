"""Any ``hacl.curricula`` sampler as mjlab's velocity command, and the Go1 tasks that train with it.

mjlab (MuJoCo Warp with Isaac Lab's manager API) resamples each env's velocity command through a command
term. :class:`CurriculumVelocityCommand` is mjlab's ``UniformVelocityCommand`` with the draw replaced: a
command comes from the sampler (``sample(env_ids)``, eq. 9), the env's bin is remembered, and when the env's
command is resampled or the env resets, the sampler gets the finished segment's tracking signal: the sums of
the two tracking kernels (mjlab's ``track_linear_velocity`` and ``track_angular_velocity``) divided by the
steps the segment *could* have run, so that a fall scores low (``update(bins, r_lin, r_ang, commands=...)``,
as this project's env does). Commands and bins stay tensors on the env's device; the sampler lives on the CPU.

Importing this module registers ``Mjlab-Velocity-Flat-Unitree-Go1-HACL`` (and one task per command sampler,
e.g. ``Mjlab-Velocity-Flat-Unitree-Go1-GridAdaptive``, an installed plugin's included): mjlab's Go1 flat velocity
task with this command over the paper's command limits and without mjlab's own command-range curriculum. hacl's
``mjlab.tasks`` entry point imports it whenever mjlab starts, so ``train Mjlab-Velocity-Flat-Unitree-Go1-HACL``
(mjlab's own script) trains it, and ``--env.commands.twist.curriculum grid_adaptive`` switches the sampler.
The samplers' states are saved in the runner's checkpoints (``infos["curricula"]``) and restored with them.

The mjlab internals this module reaches (mjlab as pinned in requirements-mjlab.txt; ``MJLAB_INTERNALS``, checked
by ``tests/integrations/test_mjlab.py`` against the installed release): ``UniformVelocityCommand``'s
``_resample_command`` and ``_update_metrics`` (overridden), its ``time_left``, ``vel_command_b`` /
``vel_command_w``, the ``is_heading_env`` / ``is_standing_env`` / ``is_world_env`` / ``is_forward_env`` masks and
``metrics``; the term's ``_env`` (``max_episode_length``, ``episode_length_buf``, ``step_dt``); and the command
manager's ``active_terms`` and ``get_term``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from mjlab.tasks.registry import register_mjlab_task
from mjlab.tasks.velocity.config.go1.env_cfgs import unitree_go1_flat_env_cfg
from mjlab.tasks.velocity.config.go1.rl_cfg import unitree_go1_ppo_runner_cfg
from mjlab.tasks.velocity.mdp import UniformVelocityCommand, UniformVelocityCommandCfg
from mjlab.tasks.velocity.rl import VelocityOnPolicyRunner

from hacl.curricula import CURRICULA, make_curriculum
from hacl.curricula.base import Curriculum
from hacl.curricula.grid import GridConfig
from hacl.curricula.signal import curriculum_signal

MJLAB_INTERNALS = {
    "UniformVelocityCommand": (
        "_resample_command",
        "_update_metrics",
        "time_left",
        "vel_command_b",
        "vel_command_w",
        "is_heading_env",
        "is_standing_env",
        "is_world_env",
        "is_forward_env",
        "metrics",
        "_env",
    ),
    "ManagerBasedRlEnv": ("max_episode_length", "episode_length_buf", "step_dt", "command_manager"),
    "CommandManager": ("active_terms", "get_term"),
}
"""What this module reads or overrides of each mjlab class, past its public API."""

NOT_COMMAND_SAMPLERS = ("rma", "terrain_progression", "fixed_command")
"""Registered curricula that are no task's command sampler: a reward ramp and terrain levels are env training
terms mjlab's task does not have; fixed_command holds one command (evaluation, play)."""
TASK_NAMES = {"hacl": "HACL", "ucb": "UCB", "alp_gmm": "ALPGMM"}
"""A sampler's part of its task id where it is not the name in CamelCase (``grid_adaptive``: GridAdaptive)."""

STATS_LOGGED = ("vx_max", "vy_max", "wz_max", "entropy_normalised", "active_bins", "episodes")
"""The sampler's ``stats()`` logged as the command term's metrics (``Episode/...`` in mjlab's log)."""


@dataclass(kw_only=True)
class CurriculumVelocityCommandCfg(UniformVelocityCommandCfg):
    """mjlab's velocity command drawn by a ``hacl.curricula`` sampler."""

    curriculum: str = "hacl"
    """The sampler (``hacl.curricula.make_curriculum``'s name: a built-in one or a plugin's)."""
    curriculum_options: dict[str, Any] = field(default_factory=dict)
    """The sampler's options, e.g. ``{"predictor": "lstm"}`` or ``{"weight_rule": "bump"}``."""
    grid: GridConfig = field(default_factory=GridConfig)
    """The command box and its bins (the paper's: 7 m/s, 1 m/s, 4 rad/s in 20 x 10 x 20 cells)."""
    seed: int = 0
    lin_vel_std: float = math.sqrt(0.25)
    """The linear tracking kernel's std (mjlab's ``track_linear_velocity``: sqrt(0.25))."""
    ang_vel_std: float = math.sqrt(0.5)
    """The angular tracking kernel's std (mjlab's ``track_angular_velocity``: sqrt(0.5))."""

    def build(self, env: Any) -> CurriculumVelocityCommand:
        return CurriculumVelocityCommand(self, env)


class CurriculumVelocityCommand(UniformVelocityCommand):
    """A velocity command term whose draws and whose learning signal go through a curriculum sampler."""

    cfg: CurriculumVelocityCommandCfg

    def __init__(self, cfg: CurriculumVelocityCommandCfg, env: Any) -> None:
        super().__init__(cfg, env)
        self.sampler: Curriculum = make_curriculum(
            cfg.curriculum, grid=cfg.grid, seed=cfg.seed, **cfg.curriculum_options
        )
        n, device = self.num_envs, self.device
        self.bins = torch.zeros(n, dtype=torch.long, device=device)
        """Each env's bin of the command it follows."""
        self.sampled = torch.zeros(n, 3, device=device)
        """Each env's command as the sampler drew it."""
        self.r_lin_sum = torch.zeros(n, device=device)
        self.r_ang_sum = torch.zeros(n, device=device)
        self.steps_run = torch.zeros(n, device=device)
        self.segment_steps = torch.zeros(n, device=device)
        """The control steps each env's current segment could run (to its resample time or its episode's end)."""
        self._resetting = False
        for name in STATS_LOGGED:
            self.metrics[f"curriculum/{name}"] = torch.zeros(n, device=device)

    def _update_metrics(self) -> None:
        super()._update_metrics()
        data = self.robot.data
        lin = data.root_link_lin_vel_b
        ang = data.root_link_ang_vel_b
        lin_error = torch.sum(torch.square(self.vel_command_b[:, :2] - lin[:, :2]), dim=1) + torch.square(lin[:, 2])
        ang_error = torch.square(self.vel_command_b[:, 2] - ang[:, 2]) + torch.sum(torch.square(ang[:, :2]), dim=1)
        self.r_lin_sum += torch.exp(-lin_error / self.cfg.lin_vel_std**2)
        self.r_ang_sum += torch.exp(-ang_error / self.cfg.ang_vel_std**2)
        self.steps_run += 1

    def reset(self, env_ids: torch.Tensor | slice | None) -> dict[str, float]:
        stats = self.sampler.stats()  # the sampler's state as of this reset, reduced by the base class
        for name in STATS_LOGGED:
            self.metrics[f"curriculum/{name}"].fill_(float(stats[name]))
        self._resetting = True
        try:
            return super().reset(env_ids)
        finally:
            self._resetting = False

    def _resample_command(self, env_ids: torch.Tensor) -> None:
        self._finish_segments(env_ids)
        bins, commands = self.sampler.sample(env_ids.cpu().numpy())
        self.bins[env_ids] = torch.as_tensor(bins, device=self.device)
        self.sampled[env_ids] = torch.as_tensor(commands, device=self.device)
        self.vel_command_b[env_ids] = self.sampled[env_ids]
        self.vel_command_w[env_ids] = self.sampled[env_ids]
        for mask in (self.is_heading_env, self.is_standing_env, self.is_world_env, self.is_forward_env):
            mask[env_ids] = False  # the command is the sampler's, as drawn
        to_episode_end = torch.full_like(self.time_left[env_ids], self._env.max_episode_length)
        if not self._resetting:  # a resample mid-episode: the episode has run part of its length
            to_episode_end -= self._env.episode_length_buf[env_ids]
        to_resample = torch.round(self.time_left[env_ids] / self._env.step_dt)
        self.segment_steps[env_ids] = torch.clamp(torch.minimum(to_resample, to_episode_end), min=1)
        self.r_lin_sum[env_ids] = 0.0
        self.r_ang_sum[env_ids] = 0.0
        self.steps_run[env_ids] = 0.0

    def _finish_segments(self, env_ids: torch.Tensor) -> None:
        """Hand the sampler the segments these envs end (those that ran at least a step)."""
        ended = env_ids[self.steps_run[env_ids] > 0]
        if len(ended) == 0:
            return
        steps_run = self.steps_run[ended]
        steps_left = (self.segment_steps[ended] - steps_run).clip(min=0)
        r_lin, r_ang = curriculum_signal(self.r_lin_sum[ended], self.r_ang_sum[ended], steps_run, steps_left)
        bins = self.bins[ended].cpu().numpy()
        commands = self.sampled[ended].cpu().numpy().astype(np.float32)
        self.sampler.update(bins, r_lin.cpu().numpy(), r_ang.cpu().numpy(), commands=commands)

    def state_dict(self) -> dict[str, Any]:
        return self.sampler.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sampler.load_state_dict(state)


def curriculum_terms(env: Any) -> dict[str, CurriculumVelocityCommand]:
    """The curriculum command terms of an mjlab env (unwrapped or not), by their name."""
    manager = env.unwrapped.command_manager
    terms = {name: manager.get_term(name) for name in manager.active_terms}
    return {name: term for name, term in terms.items() if isinstance(term, CurriculumVelocityCommand)}


class CurriculumRunner(VelocityOnPolicyRunner):
    """mjlab's velocity runner, whose checkpoints also hold the samplers' states (``infos["curricula"]``)."""

    def save(self, path: str, infos: dict | None = None) -> None:
        states = {name: term.state_dict() for name, term in curriculum_terms(self.env).items()}
        super().save(path, {**(infos or {}), "curricula": states})

    def load(self, path: str, *args: Any, **kwargs: Any) -> dict:
        infos = super().load(path, *args, **kwargs)
        for name, state in ((infos or {}).get("curricula") or {}).items():
            curriculum_terms(self.env)[name].load_state_dict(state)
        return infos


def go1_flat_env_cfg(curriculum: str = "hacl", play: bool = False) -> Any:
    """mjlab's Go1 flat velocity task with the command drawn by ``curriculum`` over the paper's limits."""
    cfg = unitree_go1_flat_env_cfg(play=play)
    twist = cfg.commands["twist"]
    grid = GridConfig()
    limits = grid.limits
    cfg.commands["twist"] = CurriculumVelocityCommandCfg(
        entity_name=twist.entity_name,
        resampling_time_range=twist.resampling_time_range,
        debug_vis=twist.debug_vis,
        viz=dataclasses.replace(twist.viz),
        ranges=UniformVelocityCommandCfg.Ranges(
            lin_vel_x=(-limits[0], limits[0]), lin_vel_y=(-limits[1], limits[1]), ang_vel_z=(-limits[2], limits[2])
        ),
        curriculum=curriculum,
        grid=grid,
    )
    cfg.curriculum.pop("command_vel", None)  # mjlab's staged ranges: the sampler owns the range now
    return cfg


def task_id(sampler: str) -> str:
    """The mjlab task of a sampler: ``Mjlab-Velocity-Flat-Unitree-Go1-GridAdaptive`` for ``grid_adaptive``."""
    name = TASK_NAMES.get(sampler) or "".join(part.capitalize() for part in sampler.split("_"))
    return f"Mjlab-Velocity-Flat-Unitree-Go1-{name}"


TASKS = {name: task_id(name) for name in CURRICULA if name not in NOT_COMMAND_SAMPLERS}
"""The registered task of each command sampler, the installed plugins' included."""


def register_tasks() -> None:
    """Register one mjlab task per sampler (idempotent: mjlab refuses a second registration)."""
    from mjlab.tasks.registry import list_tasks

    known = set(list_tasks())
    for sampler, task_id in TASKS.items():
        if task_id not in known:
            register_mjlab_task(
                task_id=task_id,
                env_cfg=go1_flat_env_cfg(sampler),
                play_env_cfg=go1_flat_env_cfg(sampler, play=True),
                rl_cfg=unitree_go1_ppo_runner_cfg(),
                runner_cls=CurriculumRunner,
            )


register_tasks()
