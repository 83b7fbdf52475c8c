"""The env's command part: each env's command from the curriculum, the heading hold behind it, and the segment
signal the curriculum learns from.

A *segment* is the stretch of an episode under one command: the whole episode, or ``command_resample_s`` of it
when commands are resampled. The part sums each segment's tracking rewards and, when the segment ends, hands
the curriculum one event (``curriculum.update``) with the signal of :func:`hacl.curricula.signal.curriculum_signal`.
"""

from __future__ import annotations

import numpy as np

from hacl.curricula.base import Curriculum
from hacl.curricula.signal import curriculum_signal
from hacl.envs.buffers import Buffer, allocate, reset_episodes
from hacl.envs.config import EnvConfig
from hacl.envs.heading import heading_correction, wrap_angle
from hacl.errors import HaclError

BUFFERS = (
    Buffer("commands", (3,), reset=None, doc="each env's command from the curriculum (what it judges)"),
    Buffer("heading_correction", reset=None, doc="turn rate the heading hold adds to the command (rad/s)"),
    Buffer("target_heading", reset=None, doc="the heading the hold steers to (set to the spawn yaw)"),
    Buffer("bins", dtype=np.int64, reset=None, doc="each env's command bin"),
    Buffer("steps_run", dtype=np.int64, doc="control steps run in the current segment (its means)"),
    Buffer("episode_r_lin", doc="the segment's summed linear tracking reward"),
    Buffer("episode_r_ang", doc="the segment's summed angular tracking reward"),
)


class Commands:
    """Owns the command buffers; draws from ``curriculum`` at resets and feeds it the ended segments."""

    buffers = BUFFERS

    def __init__(self, config: EnvConfig, curriculum: Curriculum | None, num_envs: int) -> None:
        self.config = config
        self.curriculum = curriculum
        self.dt = config.control_dt
        self.max_episode_steps = config.max_episode_steps
        self.resample_steps = (
            None if config.command_resample_s is None else round(config.command_resample_s / config.control_dt)
        )
        allocate(self, BUFFERS, num_envs)

    def _ask(self, call, *args, **kwargs):
        """``call(...)``, one of the curriculum's methods; a sampler's own failure (a plugin's bug) is one line
        naming the sampler and the method."""
        try:
            return call(*args, **kwargs)
        except HaclError:
            raise
        except Exception as err:
            name = getattr(self.curriculum, "name", type(self.curriculum).__name__)
            raise HaclError(f"curriculum '{name}' failed in {call.__name__}: {type(err).__name__}: {err}") from err

    def reset(self, ids: np.ndarray, yaw: np.ndarray) -> None:
        """New commands for the envs ``ids`` (spawned facing ``yaw``), and a fresh segment."""
        if self.curriculum is not None:
            bins, commands = self._ask(self.curriculum.sample, ids)
        else:
            bins, commands = np.zeros(len(ids), dtype=np.int64), np.zeros((len(ids), 3))
        self.bins[ids], self.commands[ids] = bins, commands
        self.target_heading[ids] = yaw
        reset_episodes(self, BUFFERS, ids)

    def accumulate(self, r_lin: np.ndarray, r_ang: np.ndarray) -> None:
        """Add one control step and its tracking rewards to every env's segment."""
        self.steps_run += 1
        self.episode_r_lin += r_lin
        self.episode_r_ang += r_ang

    def finish_segments(self, ids: np.ndarray, episode_step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand the curriculum one event per segment of ``ids`` that ends now; their (r_lin, r_ang) signals, over
        the steps each segment could have run (``episode_step``: each env's steps into its episode)."""
        left = self.max_episode_steps - episode_step[ids]
        if self.resample_steps is not None:
            left = np.minimum(left, self.resample_steps - self.steps_run[ids])
        steps = self.steps_run[ids]
        r_lin, r_ang = curriculum_signal(self.episode_r_lin[ids], self.episode_r_ang[ids], steps, np.maximum(left, 0))
        if self.curriculum is not None and len(ids):
            self._ask(self.curriculum.update, self.bins[ids], r_lin, r_ang, commands=self.commands[ids])
        return r_lin, r_ang

    def resample(self, episode_step: np.ndarray, yaw_of) -> None:
        """Mid-episode resampling: every segment that ran its ``command_resample_s`` is an event of its own and
        starts anew under a fresh command, heading from where the robot faces (``yaw_of(ids)``)."""
        if self.resample_steps is None or self.curriculum is None:
            return
        ids = np.flatnonzero(self.steps_run >= self.resample_steps)
        if len(ids) == 0:
            return
        self.finish_segments(ids, episode_step)
        self.episode_r_lin[ids] = 0.0
        self.episode_r_ang[ids] = 0.0
        self.steps_run[ids] = 0
        self.bins[ids], self.commands[ids] = self._ask(self.curriculum.sample, ids)
        self.target_heading[ids] = yaw_of(ids)

    def hold_heading(self, yaw: np.ndarray) -> None:
        """Turn each env's target heading by its commanded rate; the correction the policy's command gets."""
        self.target_heading = wrap_angle(self.target_heading + self.commands[:, 2] * self.dt)
        self.heading_correction = heading_correction(
            self.target_heading, yaw, self.config.heading_gain, self.config.heading_correction_limit
        )

    @property
    def policy_commands(self) -> np.ndarray:
        """(n, 3) the commands the policy sees and is rewarded on: ``commands`` behind the heading hold."""
        held = self.commands.copy()
        held[:, 2] += self.heading_correction
        return held
