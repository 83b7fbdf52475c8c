"""``hacl play RUN``: one robot at a chosen command, optionally rendered offscreen to an MP4 or shown live in
MuJoCo's interactive viewer.

Rendering uses MuJoCo's own renderer on an offscreen OpenGL context (EGL on headless Linux, set by
``hacl`` unless ``MUJOCO_GL`` is set). Where no backend loads, the rollout still runs and reports;
only the video is skipped, with one line on how to get a backend. The viewer (``--viewer``) needs a display.
"""

from __future__ import annotations

import copy
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from hacl.curricula import make_curriculum
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.terrains import TERRAINS
from hacl.errors import HaclError
from hacl.evaluation.evaluate import check_commands, eval_env_config
from hacl.serialization import file_in_the_way
from hacl.training.policies import load_policies
from hacl.training.run_folder import run_checkpoint

VIDEO_FORMATS = (".mp4", ".gif")
"""What ``hacl play --video`` writes: an MP4 (ffmpeg) or a looping GIF (pillow, for a README)."""

NO_GL_HINT = (
    "no OpenGL backend for offscreen rendering ({error}); on Debian/Ubuntu `sudo apt install libegl1 libgl1` "
    "(EGL) or `sudo apt install libosmesa6` and MUJOCO_GL=osmesa; the rollout ran without a video"
)


@dataclass(frozen=True)
class PlayConfig:
    """What ``hacl play`` runs."""

    vx: float = 2.0
    """Commanded forward velocity (m/s)."""
    vy: float = 0.0
    wz: float = 0.0
    """Commanded yaw rate (rad/s)."""
    duration_s: float = 10.0
    """How long the robot runs (s); the same option as hacl eval's."""
    terrain: str = "flat"
    policy: Literal["student", "teacher"] = "student"
    seed: int = 0
    video: Path | None = None
    """Write the video here (offscreen rendering): an MP4, or a looping GIF (``.gif``)."""
    width: int = 640
    height: int = 480
    fps: int = 25
    """Frames per second, rounded to a whole number of control steps (at 50 Hz: 50, 25, 16.7, 12.5, ...) so that
    the video plays in real time."""
    checkpoint: str = "last.pt"
    force: bool = False
    """Replace a video that is already at ``video`` (otherwise it is refused, and kept)."""
    viewer: bool = False
    """Show the rollout live in MuJoCo's interactive viewer, in real time (needs a display; closing the window
    ends the rollout)."""

    def __post_init__(self) -> None:
        check_commands("play", vx=(self.vx,), vy=(self.vy,), wz=(self.wz,))
        if not 0 < self.duration_s <= 3600:
            raise HaclError(f"play: duration_s must lie in (0, 3600], got {self.duration_s}")
        if self.terrain not in TERRAINS:
            raise HaclError(f"play: unknown terrain '{self.terrain}' (known: {', '.join(TERRAINS)})")
        if self.video is not None:
            if min(self.width, self.height) < 16 or self.fps < 1:
                raise HaclError(
                    f"play: a video needs width and height >= 16 and fps >= 1, got {self.width}x{self.height}"
                )
            blocker = file_in_the_way(self.video.parent)
            if blocker is not None or self.video.is_dir():
                raise HaclError(f"play: cannot write the video {self.video}: {blocker or self.video} is in the way")
            if self.video.suffix.lower() not in VIDEO_FORMATS:
                raise HaclError(f"play: --video must end in {' or '.join(VIDEO_FORMATS)}, got {self.video.name}")
            if self.video.exists() and not self.force:
                raise HaclError(f"play: {self.video} exists: pass --force to replace it")
        if (
            self.viewer
            and sys.platform.startswith("linux")
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        ):
            raise HaclError("play: --viewer needs a display (DISPLAY is not set); --video out.mp4 renders offscreen")


def play(run_dir: Path, config: PlayConfig) -> dict[str, float]:
    """Roll one robot out at the command; returns what it achieved (and writes the video if asked)."""
    policies = load_policies(run_checkpoint(run_dir, config.checkpoint))
    env_config = eval_env_config(policies.config.env, 1, config.terrain, config.seed, config.duration_s)
    command = ((config.vx, config.vy, config.wz),)
    env = LocomotionEnv(env_config, make_curriculum("fixed_command", commands=command))
    every = max(1, round(1.0 / (config.fps * env.dt)))  # a frame every `every` control steps
    frame_rate = 1.0 / (every * env.dt)  # the rate the video is written at, so that it plays in real time
    frames = _Frames(env, config, frame_rate) if config.video is not None else None
    viewer = _Viewer(env) if config.viewer else None
    steps = round(config.duration_s / env.dt)
    velocities, fell_at = [], None
    for step in range(steps):
        result = env.step(policies.act(env.observations, config.policy))
        if result.dones[0] and not result.time_outs[0]:
            fell_at = (step + 1) * env.dt
            break
        velocities.append(env.state.lin_vel[0].copy())
        if frames is not None and step % every == 0:
            frames.add()
        if viewer is not None and not viewer.show():
            break  # the window was closed
    if frames is not None:
        frames.close()
    if viewer is not None:
        viewer.close()
    v = np.array(velocities) if velocities else np.full((1, 3), np.nan)
    second_half = v[len(v) // 2 :]
    return {
        "seconds_run": len(velocities) * env.dt,
        "fell_at_s": float("nan") if fell_at is None else fell_at,
        "vx_achieved_second_half": float(second_half[:, 0].mean()),
        "vy_achieved_second_half": float(second_half[:, 1].mean()),
        "video_frames": 0 if frames is None else frames.count,
        "video_fps": frame_rate,
    }


class _Frames:
    """Renders env 0 with a camera tracking the trunk and streams frames into an MP4 or a GIF written at
    ``frame_rate``: the rate frames are taken at (``--fps`` rounded to a whole number of control steps)."""

    def __init__(self, env: LocomotionEnv, config: PlayConfig, frame_rate: float) -> None:
        self.env, self.count, self.writer, self.renderer = env, 0, None, None
        self.model = _env0_model(env)
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, config.width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, config.height)
        self.data = mujoco.MjData(self.model)
        self.camera = mujoco.MjvCamera()
        _track_trunk(self.camera, env)
        try:
            self.renderer = mujoco.Renderer(self.model, config.height, config.width)
        except Exception as err:  # no GL backend: say how to get one, keep the rollout
            print(f"hacl: warning: {NO_GL_HINT.format(error=str(err).splitlines()[0])}", file=sys.stderr)
            return
        import imageio.v2 as imageio

        config.video.parent.mkdir(parents=True, exist_ok=True)
        if config.video.suffix.lower() == ".gif":  # frame duration in ms, looping for ever
            self.writer = imageio.get_writer(str(config.video), mode="I", duration=1000 / frame_rate, loop=0)
        else:
            self.writer = imageio.get_writer(str(config.video), fps=frame_rate, macro_block_size=1)

    def add(self) -> None:
        if self.writer is None:
            return
        _show_env0(self.env, self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
        self.writer.append_data(self.renderer.render())
        self.count += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
        if self.renderer is not None:
            self.renderer.close()


class _Viewer:
    """MuJoCo's interactive viewer on env 0, paced to real time."""

    def __init__(self, env: LocomotionEnv) -> None:
        import mujoco.viewer

        self.env, self.model = env, _env0_model(env)
        self.data = mujoco.MjData(self.model)
        try:
            self.handle = mujoco.viewer.launch_passive(self.model, self.data)
        except Exception as err:  # no display, no GLFW, or macOS without mjpython
            reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise HaclError(f"play: the viewer cannot open ({reason}); --video out.mp4 renders offscreen") from None
        _track_trunk(self.handle.cam, env)
        self.due = time.perf_counter()

    def show(self) -> bool:
        """Show the current state after waiting for its time; False once the window is closed."""
        if not self.handle.is_running():
            return False
        with self.handle.lock():
            _show_env0(self.env, self.model, self.data)
        self.handle.sync()
        self.due += self.env.dt
        time.sleep(max(0.0, self.due - time.perf_counter()))
        return True

    def close(self) -> None:
        self.handle.close()


def _env0_model(env: LocomotionEnv) -> mujoco.MjModel:
    """A single-world copy of the env's model with env 0's terrain in place."""
    model = copy.deepcopy(env.model)
    model.geom_pos[:] = np.asarray(env.physics.expand("geom_pos"))[0]
    return model


def _track_trunk(camera: mujoco.MjvCamera, env: LocomotionEnv) -> None:
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = env.trunk_id
    camera.distance, camera.elevation, camera.azimuth = 2.0, -20.0, 135.0


def _show_env0(env: LocomotionEnv, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Env 0's state in ``data``, with its derived quantities (positions of every body) computed."""
    data.qpos[:] = env.qpos[0]
    data.qvel[:] = env.qvel[0]
    mujoco.mj_forward(model, data)
