"""The batched velocity-tracking env: thousands of robots stepped by ``mujoco.batch.Batch`` or MuJoCo Warp.

One MuJoCo simulation per env, all of one compiled model, behind :mod:`hacl.envs.physics` (``backend``);
per-env physical parameters are per-env model fields (``physics.expand``). Each control step (50 Hz)
writes the joint targets of every env, runs ``decimation`` physics steps of 5 ms in one call (the PD
loop runs inside MuJoCo's position servos), then computes observations, rewards and terminations for
all envs at once with numpy, and resets only the envs that are done.

The env is the loop over its parts, each owning its per-env buffers and their resets:
:class:`~hacl.envs.commands.Commands` (the curriculum's commands, the heading hold and the segment signal the
curriculum learns from), :class:`~hacl.envs.events.RandomizationEvents` (physical parameters and pushes),
:class:`~hacl.envs.observations.Observations` (every observation group of one declared layout), and the reward and
termination terms of :mod:`hacl.envs.terms`. What is left here is the robot's pose, its actions and the episode's
clock.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from hacl.curricula.base import Curriculum
from hacl.curricula.terms import TrainingTerm
from hacl.envs import observations as obs_terms
from hacl.envs import terms
from hacl.envs.buffers import Buffer, allocate, reset_episodes
from hacl.envs.commands import Commands
from hacl.envs.config import EnvConfig, with_robot_defaults
from hacl.envs.episodes import episode_log
from hacl.envs.events import RandomizationEvents
from hacl.envs.heading import yaw_angle
from hacl.envs.model import build_model
from hacl.envs.physics import make_physics
from hacl.envs.terrain_layout import TerrainLayout
from hacl.errors import HaclError
from hacl.robots import LEGS, NUM_JOINTS

BLOWUP_VELOCITY = 1e3  # |qvel| beyond this counts as a blown-up simulation


@dataclass
class StepResult:
    """What one control step returns: numpy arrays, one row per env."""

    observations: dict[str, np.ndarray]
    rewards: np.ndarray
    dones: np.ndarray
    time_outs: np.ndarray
    log: dict[str, float]
    joint_torques: np.ndarray
    """(n, joints) actuator torques of the step (N m), before any reset."""
    body_contact: np.ndarray
    """(n, 5) normal force on the trunk and the four thighs (N)."""
    foot_contact: np.ndarray
    """(n, 4) bool: each foot on the ground."""
    reward_terms: dict[str, np.ndarray]
    """Per switched-on reward term, its weighted reward (``scale x value x dt``) of each env."""
    terminations: dict[str, np.ndarray]
    """Per termination term (fell, tipped, nan_actions, blown_up), (n,) bool: whether it ended the env this step."""


def env_buffers(latency_steps: int) -> tuple[Buffer, ...]:
    """The env's own per-env state: its actions and the episode's clock and sums (the parts own the rest)."""
    joints = (NUM_JOINTS,)
    return (
        Buffer("actions", joints),
        Buffer("last_actions", joints),
        Buffer("last_joint_vel", joints),
        Buffer("action_history", (latency_steps, *joints), env_axis=1, doc="the last actions, newest first"),
        Buffer("feet_air_time", (4,)),
        Buffer("episode_step", dtype=np.int64, doc="control steps into the episode (time limit; staggered)"),
        Buffer("episode_return"),
        Buffer("episode_distance", doc="horizontal path walked this episode (m): what terrain levels judge"),
    )


def _not_finite(weighted: dict[str, np.ndarray], counted: np.ndarray) -> str:
    """One line naming the reward terms that gave a non-finite reward to an env whose step counts."""
    bad = {name: int((~np.isfinite(w[counted])).sum()) for name, w in weighted.items()}
    named = ", ".join(f"'{name}' ({k} envs)" for name, k in bad.items() if k) or "the sum"
    return f"reward term {named} is not finite (NaN or inf): check the term's function"


class LocomotionEnv:
    """Velocity tracking for ``num_envs`` robots; numpy in, numpy out (see :mod:`hacl.envs.vec_env`)."""

    def __init__(
        self, config: EnvConfig, curriculum: Curriculum | None = None, training_terms: Sequence[TrainingTerm] = ()
    ) -> None:
        self.curriculum = curriculum
        self.training_terms = tuple(training_terms)
        """What training changes in the env as it runs (hacl.curricula.terms), in the order they act."""
        self.penalty_scale = 1.0
        """Factor on every penalty term of the reward (a training term may ramp it)."""
        self.model, self.robot, terrain_geoms = build_model(config)
        self.config = config = with_robot_defaults(config, self.robot)
        self.num_envs = n = config.num_envs
        self.num_actions = NUM_JOINTS
        self.dt = config.control_dt
        self.max_episode_steps = config.max_episode_steps
        self.rng = np.random.default_rng(config.seed)

        self.physics = make_physics(config.backend, self.model, n, config.solver.nthread, config.warp_device)
        self.qpos = self.physics.bind("qpos")
        self.qvel = self.physics.bind("qvel")
        self.ctrl = self.physics.bind("ctrl")
        self.sim_time = self.physics.bind("time")

        model = self.model
        self.default_pose = np.asarray(self.robot.default_pose)
        ranges = np.asarray(self.robot.joint_ranges)
        self.joint_lower, self.joint_upper = ranges[:, 0], ranges[:, 1]
        self.torque_limits = np.asarray(self.robot.torque_limits)
        self.trunk_id = model.body("trunk").id
        self.sensor_trunk = model.sensor("trunk_touch").adr[0]
        self.sensor_thighs = np.array([model.sensor(f"{leg}_thigh_touch").adr[0] for leg in LEGS])
        self.sensor_feet = np.array([model.sensor(f"{leg}_foot_touch").adr[0] for leg in LEGS])

        self.terrain = TerrainLayout(model, terrain_geoms, self.physics.expand("geom_pos"), config.terrain)
        self.events = RandomizationEvents(config, self.physics, model, self.robot, self.terrain, self.rng)
        self.dof_damping = self.physics.expand("dof_damping")  # no set_const input: writable at any step
        self.leg_dofs = self.events.leg_dofs
        self.physics.set_const()
        self.latency_steps = max(config.randomization.max_latency_steps, 0) + 1
        self.buffers = env_buffers(self.latency_steps)
        allocate(self, self.buffers, n)
        self.command = Commands(config, curriculum, n)
        self.observation = obs_terms.Observations(config, n, self.rng)
        self.parts = (self.command, self.observation)
        """The parts that own per-env buffers beside the env's own (the events own ``parameters``)."""
        self.events.start(n)
        self.step_count = 0
        self.timings: dict[str, float] = defaultdict(float)
        """Seconds spent per part of ``step`` since construction (physics, rewards, reset, observe)."""
        self.state = obs_terms.read_state(self.qpos, self.qvel)
        self.reset_envs(np.arange(n))
        self.command.hold_heading(yaw_angle(self.qpos[:, 3:7]))
        if config.stagger_episodes:
            self.episode_step[:] = self.rng.integers(0, self.max_episode_steps, n)
        self.observations = self._observe(fill_history=np.arange(n))

    @property
    def layout(self) -> obs_terms.ObservationLayout:
        """The observation groups this env writes, by name and width."""
        return self.observation.layout

    @property
    def commands(self) -> np.ndarray:
        """(n, 3) each env's command as the curriculum drew it (the command part's)."""
        return self.command.commands

    @property
    def parameters(self) -> np.ndarray:
        """(n, parameters) each env's randomised physical parameters (the events part's)."""
        return self.events.parameters

    # ------------------------------------------------------------------ resets
    def reset_envs(self, ids: np.ndarray) -> None:
        """Reset these envs: new pose, new randomised parameters, new commands from the curriculum."""
        if len(ids) == 0:
            return
        m = len(ids)
        clock = self.sim_time[ids].copy()
        self.physics.reset(ids, keyframe=0)
        # The clock never restarts on our resets (and starts one control step in), so a clock that went back is
        # always MuJoCo resetting a bad state, even on an episode's first step (_simulate counts it as a blow-up).
        self.sim_time[ids] = np.maximum(clock, self.dt)
        yaw = self.rng.uniform(-np.pi, np.pi, m)
        self.qpos[ids, 2] = self.robot.standing_height + self.terrain.spawn_height[ids] + 0.02
        self.qpos[ids, 3:7] = np.stack([np.cos(yaw / 2), np.zeros(m), np.zeros(m), np.sin(yaw / 2)], axis=1)
        self.qpos[ids, 7:] = self.default_pose + self.rng.uniform(-0.1, 0.1, (m, NUM_JOINTS))
        self.qvel[ids, :6] = self.rng.uniform(-0.3, 0.3, (m, 6))
        self.ctrl[ids] = self.default_pose
        self.events.reset(ids)
        self.physics.forward(ids)
        self.command.reset(ids, yaw)
        reset_episodes(self, self.buffers, ids)

    @property
    def terrain_level(self) -> np.ndarray:
        """Each env's terrain, an index into ``terrain.kinds`` (a saved buffer)."""
        return self.terrain.levels

    @terrain_level.setter
    def terrain_level(self, levels: np.ndarray) -> None:
        self.terrain.place(np.arange(self.num_envs), levels)

    # ------------------------------------------------------------------ stepping
    def step(self, actions: np.ndarray) -> StepResult:
        """One control step of every env: act, simulate, measure, reward, terminate, reset, observe."""
        cfg = self.config
        for term in self.training_terms:
            term.at_step(self)
        bad_action = self._act(actions)
        start = time.perf_counter()
        blown_up = self._simulate()
        self.timings["physics"] += (now := time.perf_counter()) - start
        start = now
        data = self._measure()
        values = terms.reward_values(data, cfg.rewards)
        weighted = terms.weighted_rewards(values, cfg.rewards, self.dt, self.penalty_scale)
        rewards = np.sum(list(weighted.values()), axis=0)
        if cfg.only_positive_rewards:
            rewards = np.maximum(rewards, 0.0)
        rewards[bad_action | blown_up] = 0.0
        if not np.all(np.isfinite(rewards)):
            raise HaclError(_not_finite(weighted, ~(bad_action | blown_up)))
        self.last_joint_vel = data.state.joint_vel.copy()
        self.command.accumulate(values["tracking_lin_vel"], values["tracking_ang_vel"])
        self.episode_return += rewards
        self.episode_distance += np.linalg.norm(self.qvel[:, :2], axis=1) * self.dt

        ended = terms.terminations(data, cfg) | {"nan_actions": bad_action, "blown_up": blown_up}
        terminated = np.any(list(ended.values()), axis=0)
        time_outs = self.episode_step >= self.max_episode_steps
        done_ids = np.flatnonzero(terminated | time_outs)
        self.timings["rewards"] += (now := time.perf_counter()) - start
        start = now
        log = {f"reward/{name}": float(w.mean()) for name, w in weighted.items()}
        log |= self._finish_episodes(done_ids)
        log |= {f"env/{name}": float(e.sum()) for name, e in ended.items()}
        log |= {"env/time_outs": float(time_outs.sum()), "env/terrain_level": float(self.terrain_level.mean())}
        self.reset_envs(done_ids)
        self.command.resample(self.episode_step, lambda ids: yaw_angle(self.qpos[ids, 3:7]))
        self.command.hold_heading(yaw_angle(self.qpos[:, 3:7]))
        self.timings["reset"] += (now := time.perf_counter()) - start
        self.observations = self._observe(fill_history=done_ids)
        self.timings["observe"] += time.perf_counter() - now
        contacts = data.joint_torques, data.body_contact, data.foot_contact
        return StepResult(
            self.observations, rewards, terminated | time_outs, time_outs & ~terminated, log, *contacts, weighted, ended
        )

    def _act(self, actions: np.ndarray) -> np.ndarray:
        """Clip the actions, hold them back by each env's latency, write the joint targets; which envs sent a
        non-finite action (they get zeros and end)."""
        cfg, n = self.config, self.num_envs
        actions = np.asarray(actions, dtype=np.float64).reshape(n, self.num_actions)
        bad_action = ~np.all(np.isfinite(actions), axis=1)
        actions = np.where(bad_action[:, None], 0.0, np.clip(actions, -cfg.action_clip, cfg.action_clip))
        self.last_actions = self.actions
        self.actions = actions
        slot = self.step_count % self.latency_steps
        self.action_history[slot] = actions
        applied = self.action_history[(slot - self.events.latency) % self.latency_steps, np.arange(n)]
        self.ctrl[:] = self.default_pose + self.robot.action_scale * applied
        self.events.push(self.qvel, self.step_count, self.dt)
        return bad_action

    def _simulate(self) -> np.ndarray:
        """``decimation`` physics steps of every env; which envs blew up (their state is put back to the
        keyframe so that no NaN reaches the terms; they end this step)."""
        cfg = self.config
        expected_time = self.sim_time + (cfg.decimation - 0.5) * cfg.sim_dt  # float32 on warp
        failed = ~self._finite_state()
        failed |= self.physics.step(cfg.decimation)
        self.step_count += 1
        self.episode_step += 1
        # MuJoCo resets a simulation whose state went bad (its clock restarts): that is a blow-up too.
        blown_up = failed | (self.sim_time < expected_time)
        blown_up |= ~self._finite_state()
        blown_up |= np.any(np.abs(self.qvel) > BLOWUP_VELOCITY, axis=1)
        if blown_up.any():
            self.qpos[blown_up] = self.model.key_qpos[0]
            self.qvel[blown_up] = 0.0
        self.terrain.wrap(self.qpos)
        return blown_up

    def _measure(self) -> terms.StepData:
        """Read the state, torques and contacts the terms need; advance the feet's air time."""
        self.state = state = obs_terms.read_state(self.qpos, self.qvel)
        touch = self.physics.bind("sensordata")
        foot_contact = touch[:, self.sensor_feet] > 1.0
        first_contact = (self.feet_air_time > 0) & foot_contact
        self.feet_air_time += self.dt
        air_time = self.feet_air_time.copy()
        self.feet_air_time *= ~foot_contact
        return terms.StepData(
            state=state,
            commands=self.command.policy_commands,
            actions=self.actions,
            last_actions=self.last_actions,
            last_joint_vel=self.last_joint_vel,
            joint_torques=np.nan_to_num(self.physics.bind("actuator_force")),
            body_contact=np.concatenate([touch[:, [self.sensor_trunk]], touch[:, self.sensor_thighs]], axis=1),
            foot_contact=foot_contact,
            first_contact=first_contact,
            feet_air_time=air_time,
            joint_lower=self.joint_lower,
            joint_upper=self.joint_upper,
            dt=self.dt,
        )

    def _finite_state(self) -> np.ndarray:
        """Per env: are qpos and qvel all finite."""
        return np.all(np.isfinite(self.qpos), axis=1) & np.all(np.isfinite(self.qvel), axis=1)

    def _finish_episodes(self, ids: np.ndarray) -> dict[str, float]:
        """Feed the curriculum the episodes that ended; their statistics for the log."""
        if len(ids) == 0:
            return {}
        r_lin, r_ang = self.command.finish_segments(ids, self.episode_step)
        for term in self.training_terms:
            term.at_reset(self, ids)
        steps = np.maximum(self.command.steps_run[ids], 1)
        commands = self.command.commands
        return episode_log(commands[ids], commands[:, 0].max(), r_lin, r_ang, steps, self.episode_return[ids], self.dt)

    def _observe(self, fill_history: np.ndarray) -> dict[str, np.ndarray]:
        return self.observation.observe(
            self.state, self.command.policy_commands, self.default_pose, self.actions, self.parameters, fill_history
        )

    # ------------------------------------------------------------------ checkpoints
    PHYSICS = ("qpos", "qvel", "ctrl", "qacc_warmstart", "time")

    @property
    def buffer_owners(self) -> dict[str, object]:
        """Every per-env array a checkpoint holds, by name, and the part that owns it: the declared buffers, the
        randomised parameters (drawn, not zeroed) and the terrain levels."""
        owners: dict[str, object] = {b.name: self for b in self.buffers}
        for part in self.parts:
            owners |= {b.name: part for b in part.buffers}
        return owners | {"parameters": self.events, "terrain_level": self}

    def state_dict(self) -> dict:
        """Everything a resumed run needs to step on exactly: physics state, buffers, observations, RNG."""
        return {
            "num_envs": self.num_envs,
            "robot": self.robot.name,
            "step_count": self.step_count,
            "rng": self.rng.bit_generator.state,
            "physics": {name: torch.from_numpy(np.array(self.physics.bind(name))) for name in self.PHYSICS},
            "buffers": {
                name: torch.from_numpy(np.array(getattr(owner, name))) for name, owner in self.buffer_owners.items()
            },
            "observations": {k: torch.from_numpy(v.copy()) for k, v in self.observations.items()},
            "training_terms": {term.name: term.state_dict() for term in self.training_terms},
        }

    def load_state_dict(self, state: dict) -> None:
        if state["num_envs"] != self.num_envs or state["robot"] != self.robot.name:
            raise HaclError(
                f"the checkpoint's env has {state['num_envs']} {state['robot']} robots, "
                f"not {self.num_envs} {self.robot.name}"
            )
        owners = self.buffer_owners
        for name, value in state["buffers"].items():
            setattr(owners[name], name, value.numpy().copy())
        self.events.apply(np.arange(self.num_envs))
        for name, value in state["physics"].items():
            self.physics.bind(name)[:] = value.numpy()
        self.step_count = int(state["step_count"])
        self.rng.bit_generator.state = state["rng"]
        self.state = obs_terms.read_state(self.qpos, self.qvel)
        self.observations = {k: v.numpy().copy() for k, v in state["observations"].items()}
        saved_terms = state.get("training_terms", {})  # none in a checkpoint written before the env held them
        for term in self.training_terms:
            term.load_state_dict(saved_terms.get(term.name, {}))
