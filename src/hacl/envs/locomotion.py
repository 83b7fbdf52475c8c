"""The batched velocity-tracking env: thousands of robots stepped by ``mujoco.batch.Batch`` or MuJoCo Warp.

One MuJoCo simulation per env, all of one compiled model, behind :mod:`hacl.envs.physics` (``backend``);
per-env physical parameters are per-env model fields (``physics.expand``). Each control step (50 Hz)
writes the joint targets of every env, runs ``decimation`` physics steps of 5 ms in one call (the PD
loop runs inside MuJoCo's position servos), then computes observations, rewards and terminations for
all envs at once with numpy, and resets only the envs that are done.

The curriculum is a side channel: at every reset the env asks it for the commands of the reset envs
(``curriculum.sample(ids)``), and when an episode ends it hands it that episode's ``r_lin`` and ``r_ang``
over the full episode length (:mod:`hacl.envs.episodes`) for the bin it was given
(``curriculum.update``), one event per finished episode.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from hacl.curricula.base import Curriculum
from hacl.envs import observations as obs_terms
from hacl.envs import terms
from hacl.envs.buffers import Buffer, allocate, reset_episodes
from hacl.envs.config import EnvConfig, with_robot_defaults
from hacl.envs.episodes import curriculum_signal, episode_log
from hacl.envs.heading import heading_correction, wrap_angle, yaw_angle
from hacl.envs.model import build_model, leg_dofs
from hacl.envs.motors import make_motors
from hacl.envs.physics import make_physics
from hacl.envs.randomization import COLUMN, COM_OFFSET, parameter_names, sample_parameters
from hacl.envs.terrain_layout import TerrainLayout
from hacl.envs.training_terms import TrainingTerm
from hacl.errors import HaclError
from hacl.robots import LEGS, NUM_JOINTS

BLOWUP_VELOCITY = 1e3  # |qvel| beyond this counts as a blown-up simulation
NOMINAL_FOOT_DAMPRATIO = 1.0
SOLREF_TIMECONST = 0.02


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


def env_buffers(latency_steps: int, history_length: int) -> tuple[Buffer, ...]:
    """The env's per-env state (beside the physics state and the randomised parameters)."""
    joints = (NUM_JOINTS,)
    return (
        Buffer("commands", (3,), reset=None, doc="each env's command from the curriculum (what it judges)"),
        Buffer("heading_correction", reset=None, doc="turn rate the heading hold adds to the command (rad/s)"),
        Buffer("target_heading", reset=None, doc="the heading the hold steers to (set to the spawn yaw)"),
        Buffer("bins", dtype=np.int64, reset=None, doc="each env's command bin"),
        Buffer("actions", joints),
        Buffer("last_actions", joints),
        Buffer("last_joint_vel", joints),
        Buffer("action_history", (latency_steps, *joints), env_axis=1, doc="the last actions, newest first"),
        Buffer("feet_air_time", (4,)),
        Buffer("episode_step", dtype=np.int64, doc="control steps into the episode (time limit; staggered)"),
        Buffer("steps_run", dtype=np.int64, doc="control steps actually run since the reset (episode means)"),
        Buffer("episode_r_lin"),
        Buffer("episode_r_ang"),
        Buffer("episode_return"),
        Buffer("episode_distance", doc="horizontal path walked this episode (m): what terrain levels judge"),
        Buffer("history", (history_length, obs_terms.POLICY_DIM), reset=None, doc="the student's observations"),
    )


class LocomotionEnv:
    """Velocity tracking for ``num_envs`` robots; numpy in, numpy out (see :mod:`hacl.envs.vec_env`)."""

    def __init__(
        self, config: EnvConfig, curriculum: Curriculum | None = None, training_terms: Sequence[TrainingTerm] = ()
    ) -> None:
        self.curriculum = curriculum
        self.training_terms = tuple(training_terms)
        """What training changes in the env as it runs (hacl.envs.training_terms), in the order they act."""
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
        self.motors = make_motors(config.motor, self.physics, self.model, self.robot)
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
        self.foot_geoms = np.array([model.geom(f"{leg}_foot").id for leg in LEGS])
        self.sensor_trunk = model.sensor("trunk_touch").adr[0]
        self.sensor_thighs = np.array([model.sensor(f"{leg}_thigh_touch").adr[0] for leg in LEGS])
        self.sensor_feet = np.array([model.sensor(f"{leg}_foot_touch").adr[0] for leg in LEGS])
        self.nominal_trunk_mass = float(model.body_mass[self.trunk_id])
        self.nominal_trunk_com = model.body_ipos[self.trunk_id].copy()

        # Per-env model fields.
        self.geom_friction = self.physics.expand("geom_friction")
        self.geom_solref = self.physics.expand("geom_solref")
        self.body_mass = self.physics.expand("body_mass")
        self.joint_friction = (  # per env only where it is randomised: otherwise the model's, shared
            self.physics.expand("dof_frictionloss") if config.randomization.joint_friction is not None else None
        )
        self.body_ipos = self.physics.expand("body_ipos")
        self.gainprm = self.physics.expand("actuator_gainprm")
        self.biasprm = self.physics.expand("actuator_biasprm")
        self.dof_damping = self.physics.expand("dof_damping")  # no set_const input: writable at any step
        self.leg_dofs = leg_dofs(model)

        self.terrain = TerrainLayout(model, terrain_geoms, self.physics.expand("geom_pos"), config.terrain)
        self.physics.set_const()
        self.latency_steps = max(config.randomization.max_latency_steps, 0) + 1
        self.buffers = env_buffers(self.latency_steps, config.history_length)
        allocate(self, self.buffers, n)
        self.parameters = sample_parameters(config.randomization, n, self.rng, self.robot.total_mass)
        self.step_count = 0
        self.timings: dict[str, float] = defaultdict(float)
        """Seconds spent per part of ``step`` since construction (physics, rewards, reset, observe)."""
        self.state = obs_terms.read_state(self.qpos, self.qvel)
        self.reset_envs(np.arange(n))
        self._hold_heading()
        if config.stagger_episodes:
            self.episode_step[:] = self.rng.integers(0, self.max_episode_steps, n)
        self.observations = self._observe(fill_history=np.arange(n))

    # ------------------------------------------------------------------ resets
    def reset_envs(self, ids: np.ndarray) -> None:
        """Reset these envs: new pose, new randomised parameters, new commands from the curriculum."""
        if len(ids) == 0:
            return
        cfg, m = self.config, len(ids)
        clock = self.sim_time[ids].copy()
        self.physics.reset(ids, keyframe=0)
        # The clock never restarts on our resets (and starts one control step in), so a clock that went back is
        # always MuJoCo resetting a bad state, even on an episode's first step (_simulate counts it as a blow-up).
        self.sim_time[ids] = np.maximum(clock, self.dt)
        yaw = self.rng.uniform(-np.pi, np.pi, m)
        self.qpos[ids, 2] = self.robot.standing_height + self.terrain.spawn_height[ids] + 0.02
        self.qpos[ids, 3:7] = np.stack([np.cos(yaw / 2), np.zeros(m), np.zeros(m), np.sin(yaw / 2)], axis=1)
        self.target_heading[ids] = yaw
        self.qpos[ids, 7:] = self.default_pose + self.rng.uniform(-0.1, 0.1, (m, NUM_JOINTS))
        self.qvel[ids, :6] = self.rng.uniform(-0.3, 0.3, (m, 6))
        self.ctrl[ids] = self.default_pose

        self.parameters[ids] = sample_parameters(cfg.randomization, m, self.rng, self.robot.total_mass)
        self._apply_parameters(ids)
        self.physics.forward(ids)

        if self.curriculum is not None:
            bins, commands = self.curriculum.sample(ids)
        else:
            bins, commands = np.zeros(m, dtype=np.int64), np.zeros((m, 3))
        self.bins[ids], self.commands[ids] = bins, commands

        reset_episodes(self, self.buffers, ids)

    @property
    def terrain_level(self) -> np.ndarray:
        """Each env's terrain, an index into ``terrain.kinds`` (a saved buffer)."""
        return self.terrain.levels

    @terrain_level.setter
    def terrain_level(self, levels: np.ndarray) -> None:
        self.terrain.place(np.arange(self.num_envs), levels)

    def _apply_parameters(self, ids: np.ndarray) -> None:
        """Write the randomised parameters of these envs into their model fields."""
        p = self.parameters[ids]
        friction = p[:, COLUMN["friction"]] * self.terrain.friction[ids]
        damping = np.maximum(NOMINAL_FOOT_DAMPRATIO - p[:, COLUMN["restitution"]], 0.1)
        for geom in self.foot_geoms:
            self.geom_friction[ids, geom, 0] = friction
            self.geom_solref[ids, geom] = np.stack([np.full(len(ids), SOLREF_TIMECONST), damping], axis=1)
        self.body_mass[ids, self.trunk_id] = self.nominal_trunk_mass + p[:, COLUMN["added_mass"]]
        self.body_ipos[ids, self.trunk_id] = self.nominal_trunk_com + p[:, COM_OFFSET]
        strength = p[:, COLUMN["motor_strength"]]
        kp = self.robot.kp * strength * p[:, COLUMN["kp_factor"]]
        kd = self.robot.kd * strength * p[:, COLUMN["kd_factor"]]
        self.gainprm[ids, :, 0] = kp[:, None]
        self.biasprm[ids, :, 1] = -kp[:, None]
        self.biasprm[ids, :, 2] = -kd[:, None]
        if self.joint_friction is not None:
            self.joint_friction[np.ix_(ids, self.leg_dofs)] = self.model.dof_frictionloss[self.leg_dofs] * p[:, -1:]
        self.physics.set_const(ids)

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
        self.last_joint_vel = data.state.joint_vel.copy()
        self.episode_r_lin += values["tracking_lin_vel"]
        self.episode_r_ang += values["tracking_ang_vel"]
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
        if cfg.command_resample_s is not None:
            self._resample_commands()
        self._hold_heading()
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
        delay = self.parameters[:, COLUMN["latency"]].astype(np.int64)
        applied = self.action_history[(slot - delay) % self.latency_steps, np.arange(n)]
        self.ctrl[:] = self.default_pose + self.robot.action_scale * applied
        self._push()
        return bad_action

    def _simulate(self) -> np.ndarray:
        """``decimation`` physics steps of every env; which envs blew up (their state is put back to the
        keyframe so that no NaN reaches the terms; they end this step)."""
        cfg = self.config
        expected_time = self.sim_time + (cfg.decimation - 0.5) * cfg.sim_dt  # float32 on warp
        failed = ~self._finite_state()
        failed |= self.motors.step(cfg.decimation)
        self.step_count += 1
        self.episode_step += 1
        self.steps_run += 1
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
            commands=self.policy_commands,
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

    def _finish_segments(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand the curriculum one event per ended episode (or command segment): the signal of
        :func:`hacl.envs.episodes.curriculum_signal`, over the steps the segment could have run."""
        left = self.max_episode_steps - self.episode_step[ids]
        if self.config.command_resample_s is not None:
            left = np.minimum(left, round(self.config.command_resample_s / self.dt) - self.steps_run[ids])
        steps = self.steps_run[ids]
        r_lin, r_ang = curriculum_signal(self.episode_r_lin[ids], self.episode_r_ang[ids], steps, np.maximum(left, 0))
        if self.curriculum is not None and len(ids):
            self.curriculum.update(self.bins[ids], r_lin, r_ang, commands=self.commands[ids])
        return r_lin, r_ang

    def _finish_episodes(self, ids: np.ndarray) -> dict[str, float]:
        """Feed the curriculum the episodes that ended; their statistics for the log."""
        if len(ids) == 0:
            return {}
        r_lin, r_ang = self._finish_segments(ids)
        for term in self.training_terms:
            term.at_reset(self, ids)
        steps = np.maximum(self.steps_run[ids], 1)
        return episode_log(
            self.commands[ids], self.commands[:, 0].max(), r_lin, r_ang, steps, self.episode_return[ids], self.dt
        )

    def _resample_commands(self) -> None:
        """Mid-episode resampling: the finished command segment is an event of its own."""
        every = round(self.config.command_resample_s / self.dt)
        ids = np.flatnonzero(self.steps_run >= every)
        if len(ids) == 0 or self.curriculum is None:
            return
        self._finish_segments(ids)
        self.episode_r_lin[ids] = 0.0
        self.episode_r_ang[ids] = 0.0
        self.steps_run[ids] = 0
        self.bins[ids], self.commands[ids] = self.curriculum.sample(ids)
        self.target_heading[ids] = yaw_angle(self.qpos[ids, 3:7])

    def _hold_heading(self) -> None:
        """Turn each env's target heading by its commanded rate; set the commands the policy sees next."""
        cfg = self.config
        self.target_heading = wrap_angle(self.target_heading + self.commands[:, 2] * self.dt)
        yaw = yaw_angle(self.qpos[:, 3:7])
        self.heading_correction = heading_correction(
            self.target_heading, yaw, cfg.heading_gain, cfg.heading_correction_limit
        )

    @property
    def policy_commands(self) -> np.ndarray:
        """(n, 3) the commands the policy sees and is rewarded on: ``commands`` behind the heading hold."""
        held = self.commands.copy()
        held[:, 2] += self.heading_correction
        return held

    def _push(self) -> None:
        cfg = self.config
        if cfg.push_interval_s <= 0 or not cfg.randomization.enabled:
            return
        every = max(1, round(cfg.push_interval_s / self.dt))
        if self.step_count > 0 and self.step_count % every == 0:
            self.qvel[:, :2] += self.rng.uniform(-cfg.push_velocity, cfg.push_velocity, (self.num_envs, 2))

    def _observe(self, fill_history: np.ndarray) -> dict[str, np.ndarray]:
        noise = obs_terms.noise_vector(self.config.noise)
        policy_clean = obs_terms.policy_observation(self.state, self.policy_commands, self.default_pose, self.actions)
        policy = policy_clean + noise * self.rng.uniform(-1.0, 1.0, policy_clean.shape)
        self.history[:, :-1] = self.history[:, 1:]
        self.history[:, -1] = policy
        if len(fill_history):
            self.history[fill_history] = policy[fill_history, None, :]
        extrinsics = np.concatenate([obs_terms.LIN_VEL_SCALE * self.state.lin_vel, self.parameters], axis=1)
        return {
            "policy": policy.astype(np.float32),
            "privileged": np.concatenate([policy_clean, extrinsics], axis=1).astype(np.float32),
            "extrinsics": extrinsics.astype(np.float32),
            "history": self.history.reshape(self.num_envs, -1).astype(np.float32),
        }

    # ------------------------------------------------------------------ checkpoints
    SAVED_BESIDE = ("parameters", "terrain_level")
    """Saved with the declared buffers: the randomised parameters (drawn, not zeroed) and the terrain levels."""
    PHYSICS = ("qpos", "qvel", "ctrl", "qacc_warmstart", "time")

    def state_dict(self) -> dict:
        """Everything a resumed run needs to step on exactly: physics state, buffers, observations, RNG."""
        return {
            "num_envs": self.num_envs,
            "robot": self.robot.name,
            "step_count": self.step_count,
            "rng": self.rng.bit_generator.state,
            "physics": {name: torch.from_numpy(np.array(self.physics.bind(name))) for name in self.PHYSICS},
            "buffers": {name: torch.from_numpy(np.array(getattr(self, name))) for name in self.saved_buffers},
            "observations": {k: torch.from_numpy(v.copy()) for k, v in self.observations.items()},
            "training_terms": {term.name: term.state_dict() for term in self.training_terms},
        }

    def load_state_dict(self, state: dict) -> None:
        if state["num_envs"] != self.num_envs or state["robot"] != self.robot.name:
            raise HaclError(
                f"the checkpoint's env has {state['num_envs']} {state['robot']} robots, "
                f"not {self.num_envs} {self.robot.name}"
            )
        for name, value in state["buffers"].items():
            setattr(self, name, value.numpy().copy())
        self._apply_parameters(np.arange(self.num_envs))
        for name, value in state["physics"].items():
            self.physics.bind(name)[:] = value.numpy()
        self.step_count = int(state["step_count"])
        self.rng.bit_generator.state = state["rng"]
        self.state = obs_terms.read_state(self.qpos, self.qvel)
        self.observations = {k: v.numpy().copy() for k, v in state["observations"].items()}
        saved_terms = state.get("training_terms", {})  # none in a checkpoint written before the env held them
        for term in self.training_terms:
            term.load_state_dict(saved_terms.get(term.name, {}))

    @property
    def saved_buffers(self) -> tuple[str, ...]:
        """Every per-env array a checkpoint holds, by name."""
        return (*(b.name for b in self.buffers), *self.SAVED_BESIDE)

    @property
    def extrinsics_names(self) -> tuple[str, ...]:
        """What the teacher's encoder sees: true base velocity and every randomised parameter."""
        return ("lin_vel_x", "lin_vel_y", "lin_vel_z", *parameter_names(self.config.randomization))

    @property
    def privileged_names(self) -> tuple[str, ...]:
        """What the critic sees: the noise-free policy observation and the extrinsics."""
        return (*obs_terms.POLICY_NAMES, *self.extrinsics_names)
