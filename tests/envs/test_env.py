"""The batched env on the real Go1 model: conventions, randomisation, determinism, faults, curriculum events."""

import dataclasses

import gymnasium
import numpy as np
import pytest

from hacl.curricula import make_curriculum
from hacl.curricula.fixed_command import FixedCommand, FixedCommandConfig
from hacl.curricula.grid import CommandGrid
from hacl.curricula.uniform import Uniform
from hacl.envs import terms
from hacl.envs.config import EnvConfig, with_robot_defaults
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.observations import POLICY_NAMES
from hacl.envs.randomization import COLUMN, GO1_MASS, PRIVILEGED_PARAMETERS, RandomizationConfig, sample_parameters
from hacl.envs.terrains import TERRAINS, TerrainConfig
from hacl.errors import HaclError
from hacl.robots import get_robot

QUIET = EnvConfig(num_envs=2, randomization=RandomizationConfig(enabled=False), stagger_episodes=False)


def _level_and_moving(env, ids, vx):
    env.qpos[ids, 3:7] = (1.0, 0.0, 0.0, 0.0)
    env.qvel[ids, :] = 0.0
    env.qvel[ids, 0] = vx
    env.physics.forward(ids)


def test_forward_velocity_tracks_a_forward_command_and_not_a_backward_one():
    env = LocomotionEnv(QUIET)
    env.commands[:] = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
    _level_and_moving(env, np.arange(2), 1.0)
    env.step(np.zeros((2, 12)))
    assert env.state.lin_vel[0, 0] > 0.5  # body x is forward
    assert env.command.episode_r_lin[0] > 0.5 > env.command.episode_r_lin[1]


def test_yaw_rotates_the_world_velocity_into_the_body_frame():
    env = LocomotionEnv(QUIET)
    yaw = np.pi / 2  # facing world +y
    env.qpos[:, 3:7] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
    env.qvel[:, :] = 0.0
    env.qvel[:, 1] = 1.0  # world +y: straight ahead
    env.physics.forward()
    env.step(np.zeros((2, 12)))
    assert env.state.lin_vel[0, 0] > 0.5 and abs(env.state.lin_vel[0, 1]) < 0.3


def test_friction_reaches_the_physics_and_the_privileged_observation():
    env = LocomotionEnv(QUIET)
    env.parameters[:, COLUMN["friction"]] = [0.1, 1.5]
    env.events.apply(np.arange(2))
    _level_and_moving(env, np.arange(2), 2.0)
    for _ in range(10):
        env.step(np.zeros((2, 12)))
    assert env.qvel[0, 0] > env.qvel[1, 0] + 0.2  # the low-friction robot keeps more of its 2 m/s (1.8 vs 1.5)
    column = len(env.layout.privileged) - len(PRIVILEGED_PARAMETERS) + PRIVILEGED_PARAMETERS.index("friction")
    np.testing.assert_allclose(env.observations["privileged"][:, column], [0.1, 1.5], rtol=1e-6)
    assert env.layout.privileged[column] == "friction"


def test_added_mass_and_motor_strength_reach_the_model():
    env = LocomotionEnv(dataclasses.replace(QUIET, randomization=RandomizationConfig()))
    trunk = env.trunk_id
    added_mass = env.parameters[:, COLUMN["added_mass"]]
    np.testing.assert_allclose(env.events.body_mass[:, trunk], env.events.nominal_trunk_mass + added_mass)
    kp = env.robot.kp * env.parameters[:, COLUMN["motor_strength"]] * env.parameters[:, COLUMN["kp_factor"]]
    np.testing.assert_allclose(env.events.gainprm[:, 0, 0], kp)
    assert len(set(env.parameters[:, COLUMN["friction"]])) == 2  # two envs, two frictions


def test_a_restitution_above_one_is_refused():
    from hacl.errors import HaclError

    with pytest.raises(HaclError, match="restitution must lie in"):
        RandomizationConfig(restitution=(0.0, 2.0))


@pytest.mark.parametrize("damping", [True, -0.1, float("nan"), float("inf"), "menagerie"])
def test_a_joint_damping_that_is_no_number_at_least_zero_is_refused(damping):
    """A bool is refused, not read as 1.0 N m s/rad; NaN and inf would poison every joint's passive force."""
    from hacl.errors import HaclError

    with pytest.raises(HaclError, match="joint_damping must be a number >= 0"):
        dataclasses.replace(QUIET, joint_damping=damping)


def test_the_payload_range_scales_with_the_robots_mass_unless_absolute():
    """The anchors' -1 .. 3 kg is for the Go1; a robot of half its mass draws -0.5 .. 1.5 kg."""
    half = GO1_MASS / 2
    relative = sample_parameters(RandomizationConfig(), 4000, np.random.default_rng(0), robot_mass=half)
    absolute = sample_parameters(RandomizationConfig(mass_relative=False), 4000, np.random.default_rng(0), half)
    column = COLUMN["added_mass"]
    assert -0.5 <= relative[:, column].min() < -0.45 and 1.45 < relative[:, column].max() <= 1.5
    np.testing.assert_allclose(absolute[:, column], 2 * relative[:, column])
    mini_cheetah = LocomotionEnv(EnvConfig(robot="mini_cheetah", num_envs=64))
    scale = mini_cheetah.robot.total_mass / GO1_MASS
    assert mini_cheetah.parameters[:, column].max() <= 3.0 * scale


def test_same_seed_same_observations_and_different_seed_differs():
    config = EnvConfig(num_envs=3, seed=7)
    actions = np.random.default_rng(0).uniform(-1, 1, (10, 3, 12))
    runs = []
    for seed in (7, 7, 8):
        env = LocomotionEnv(dataclasses.replace(config, seed=seed), make_curriculum("uniform", seed=seed))
        for a in actions:
            env.step(a)
        runs.append(env.observations["policy"].copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_nan_action_and_blown_up_state_reset_only_that_env():
    env = LocomotionEnv(dataclasses.replace(QUIET, num_envs=3))
    for _ in range(3):
        env.step(np.zeros((3, 12)))
    actions = np.zeros((3, 12))
    actions[0, 4] = np.nan
    env.qvel[1, 7] = np.inf
    result = env.step(actions)
    assert result.dones.tolist() == [True, True, False]
    assert result.log["env/nan_actions"] == 1 and result.log["env/blown_up"] == 1
    assert env.episode_step.tolist() == [0, 0, 4]
    for group in result.observations.values():
        assert np.all(np.isfinite(group))
    assert np.all(np.isfinite(result.rewards))


def test_a_blow_up_on_the_first_step_after_a_reset_is_counted():
    """MuJoCo resets a sim whose velocity passes 1e10 (finite, so our own check passes) before it steps; on an
    episode's first step its clock used to end where a good step ends, and the blow-up went unseen."""
    env = LocomotionEnv(dataclasses.replace(QUIET, num_envs=2))
    env.step(np.zeros((2, 12)))
    env.reset_envs(np.array([0, 1]))
    env.qvel[0, 7] = 1e11
    result = env.step(np.zeros((2, 12)))
    assert result.log["env/blown_up"] == 1 and result.dones.tolist() == [True, False]


class CountingCurriculum(Uniform):
    """Uniform, recording every event it is handed."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.events = []

    def _learn(self, events):
        self.events.extend(zip(events.bins.tolist(), events.r_lin.tolist(), events.r_ang.tolist(), strict=True))


def test_curriculum_gets_one_event_per_finished_episode():
    grid_curriculum = make_curriculum("uniform", seed=0)
    curriculum = CountingCurriculum(grid_curriculum.grid, grid_curriculum.config, seed=0)
    config = EnvConfig(num_envs=4, episode_length_s=0.2, seed=1)  # 10 control steps an episode
    env = LocomotionEnv(config, curriculum)
    bins_at_start = env.command.bins.copy()
    rng = np.random.default_rng(0)
    finished, first = 0, None
    for _ in range(35):
        bins_before = env.command.bins.copy()
        result = env.step(rng.uniform(-1, 1, (4, 12)))
        finished += int(result.dones.sum())
        if first is None and result.dones.any():
            first = bins_before[result.dones]
    assert finished >= 12
    assert len(curriculum.events) == finished
    assert [e[0] for e in curriculum.events[: len(first)]] == first.tolist()  # the bin the episode was given
    assert set(first) <= set(bins_at_start)
    assert all(0.0 <= e[1] <= 1.0 and 0.0 <= e[2] <= 1.0 for e in curriculum.events)


class StandStillRecorder(FixedCommand):
    """Command (0, 0, 0) for every env, recording every event it is handed."""

    def __init__(self):
        super().__init__(CommandGrid(), FixedCommandConfig(commands=((0.0, 0.0, 0.0),)))
        self.events = []

    def _learn(self, events):
        self.events.extend(zip(events.r_lin.tolist(), events.r_ang.tolist(), strict=True))


def test_a_fall_after_two_seconds_scores_as_a_failure_for_the_curriculum():
    """The curriculum's r_lin is the episode's sum over its full length (Margolis et al.)."""
    recorder = StandStillRecorder()
    env = LocomotionEnv(dataclasses.replace(QUIET, episode_length_s=20.0), recorder)
    for step in range(env.max_episode_steps):
        if step == round(2.0 / env.dt):  # env 0 is turned upside down after 2 s of standing perfectly still
            env.qpos[0, 3:7] = (0.0, 1.0, 0.0, 0.0)
            env.physics.forward(np.array([0]))
        env.step(np.zeros((2, 12)))
    (fell_lin, _), (full_lin, _) = recorder.events[:2]
    assert full_lin > 0.9 and fell_lin <= 0.15 * full_lin


def test_observation_groups_and_history():
    env = LocomotionEnv(EnvConfig(num_envs=5, history_length=4))
    obs = env.observations
    assert obs["policy"].shape == (5, 45) and obs["privileged"].shape == (5, 45 + 3 + len(PRIVILEGED_PARAMETERS))
    assert obs["history"].shape == (5, 4 * 45)
    env.step(np.zeros((5, 12)))
    history = env.observations["history"].reshape(5, 4, 45)
    np.testing.assert_array_equal(history[:, -1], env.observations["policy"])


@pytest.mark.parametrize("kind", TERRAINS)
def test_every_terrain_holds_a_standing_robot(kind):
    env = LocomotionEnv(EnvConfig(num_envs=2, terrain=TerrainConfig(kinds=(kind,)), seed=0))
    for _ in range(50):
        result = env.step(np.zeros((2, 12)))
        assert not result.log["env/blown_up"]
    assert np.all(np.isfinite(env.qpos))
    assert result.log.get("env/fell", 0) == 0


def test_terrains_mix_across_envs():
    env = LocomotionEnv(EnvConfig(num_envs=4, terrain=TerrainConfig(kinds=("flat", "tile", "slope15", "rough"))))
    assert env.terrain.env_terrain.tolist() == ["flat", "tile", "slope15", "rough"]
    assert env.terrain.friction.tolist() == [1.0, 0.35, 1.0, 1.0]


def test_gymnasium_view_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    import hacl.envs.gym  # noqa: F401  (registers the ids)

    env = gymnasium.make("hacl/Go1-v0", command=(1.0, 0.0, 0.0))
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (45,) and info["command"].tolist() == [1.0, 0.0, 0.0]


def test_rsl_rl_vec_env_view():
    import torch

    from hacl.envs.vec_env import HaclVecEnv

    env = HaclVecEnv(EnvConfig(num_envs=3, episode_length_s=0.1, stagger_episodes=False))
    obs = env.get_observations()
    assert set(obs.keys()) == {"policy", "privileged", "extrinsics", "history"} and obs["policy"].dtype == torch.float32
    for _ in range(5):
        obs, rewards, dones, extras = env.step(torch.zeros(3, 12))
    assert rewards.shape == (3,) and dones.dtype == torch.long
    assert extras["time_outs"].all() and dones.all()  # 0.1 s = 5 control steps
    assert "episode/r_lin" in extras["log"]


def test_heading_hold_steers_back_to_the_heading_and_the_curriculum_keeps_its_command():
    commands = ((1.0, 0.0, 0.0), (1.0, 0.0, 0.5))
    held = dataclasses.replace(QUIET, heading_gain=0.5, heading_correction_limit=1.0)
    env = LocomotionEnv(held, make_curriculum("fixed_command", commands=commands))
    turned = env.command.target_heading + np.array([0.4, -3.0])  # env 0 turned left of its target; env 1 far right
    env.qpos[:, 3:7] = np.stack([np.cos(turned / 2), 0 * turned, 0 * turned, np.sin(turned / 2)], axis=1)
    env.physics.forward()
    env.step(np.zeros((2, 12)))
    # the target turned by wz * dt in the step; env 1's correction saturates at the limit
    assert env.command.heading_correction[0] == pytest.approx(-0.2, abs=0.02)
    assert env.command.heading_correction[1] == pytest.approx(1.0)
    assert env.commands.tolist() == [list(c) for c in commands]
    assert env.command.policy_commands[:, 2] == pytest.approx([-0.2, 1.5], abs=0.02)
    wz_column = POLICY_NAMES.index("command_wz")
    assert env.observations["policy"][:, wz_column] == pytest.approx(env.command.policy_commands[:, 2] * 0.25, abs=1e-6)
    off = LocomotionEnv(QUIET, make_curriculum("fixed_command", commands=commands))
    off.step(np.zeros((2, 12)))
    assert off.command.policy_commands.tolist() == off.commands.tolist()


def test_only_positive_rewards_clips_the_step_reward_at_zero():
    rewards = {}
    for clip in (False, True):
        env = LocomotionEnv(dataclasses.replace(QUIET, only_positive_rewards=clip))
        env.commands[:] = [[3.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # env 0 stands under a 3 m/s command: penalties win
        env.step(np.full((2, 12), 5.0))
        rewards[clip] = env.step(np.full((2, 12), -5.0)).rewards
    assert rewards[False][0] < 0.0
    assert rewards[True][0] == 0.0 and np.all(rewards[True] >= 0.0)
    # None (the default) is the robot's choice, resolved when the env is built: on for the Mini Cheetah only.
    assert LocomotionEnv(dataclasses.replace(QUIET, robot="mini_cheetah")).config.only_positive_rewards is True


def test_fields_left_to_the_robot_take_its_values_and_a_config_value_wins():
    go1, cheetah = get_robot("go1"), get_robot("mini_cheetah")
    left = dataclasses.replace(QUIET, rewards=dataclasses.replace(QUIET.rewards, tracking_progress=None))
    assert left.only_positive_rewards is None
    assert with_robot_defaults(left, go1).rewards.tracking_progress == 1.0
    assert with_robot_defaults(left, cheetah).rewards.tracking_progress == 0.0
    assert with_robot_defaults(left, go1).only_positive_rewards is False
    assert with_robot_defaults(left, cheetah).only_positive_rewards is True
    given = dataclasses.replace(
        left, only_positive_rewards=False, rewards=dataclasses.replace(left.rewards, tracking_progress=0.5)
    )
    assert with_robot_defaults(given, cheetah).only_positive_rewards is False
    assert with_robot_defaults(given, go1).rewards.tracking_progress == 0.5
    assert with_robot_defaults(QUIET, go1).rewards.tracking_progress == 0.0  # the paper's default is no robot's
    assert with_robot_defaults(left, go1).joint_damping == 0.0  # None: the robot's, the model's for the others
    assert with_robot_defaults(left, cheetah).joint_damping == "model"
    assert with_robot_defaults(dataclasses.replace(left, joint_damping="model"), go1).joint_damping == "model"


def test_randomised_joint_friction_reaches_the_physics_and_the_teachers_observation():
    randomization = RandomizationConfig(joint_friction=(0.5, 1.5))
    env = LocomotionEnv(dataclasses.replace(QUIET, num_envs=4, randomization=randomization))
    friction = env.physics.expand("dof_frictionloss")[:, env.leg_dofs]
    factor = env.parameters[:, -1]
    assert env.layout.extrinsics[-1] == "joint_friction" and env.observations["extrinsics"].shape == (4, 14)
    assert np.allclose(friction, 0.2 * factor[:, None]) and len(np.unique(factor)) == 4 and np.all(factor >= 0.5)
    assert np.allclose(env.observations["extrinsics"][:, -1], factor)
    assert LocomotionEnv(QUIET).observations["extrinsics"].shape == (2, 13)  # off: the layout as before


def test_randomised_joint_armature_comes_after_the_friction_and_leaves_its_draws_alone():
    friction_only = RandomizationConfig(joint_friction=(0.5, 1.5))
    both = dataclasses.replace(friction_only, joint_armature=(1.0, 1.05))
    drawn = [sample_parameters(config, 4, np.random.default_rng(0)) for config in (friction_only, both)]
    assert np.array_equal(drawn[1][:, :-1], drawn[0])  # one draw's other parameters as without it
    env = LocomotionEnv(dataclasses.replace(QUIET, num_envs=4, randomization=both))
    assert env.layout.extrinsics[-2:] == ("joint_friction", "joint_armature")
    factor = env.parameters[:, -1]
    armature = env.physics.expand("dof_armature")[:, env.leg_dofs]
    assert np.allclose(armature, 0.01 * factor[:, None]) and np.all((factor >= 1.0) & (factor <= 1.05))
    assert np.allclose(env.observations["extrinsics"][:, -1], factor) and len(np.unique(factor)) == 4
    with pytest.raises(HaclError, match=r"joint_armature needs 0 <= low <= high"):
        RandomizationConfig(joint_armature=(1.05, 1.0))


def test_a_reward_term_that_gives_nan_stops_the_env_in_one_line_naming_it(monkeypatch):
    """A term of one's own (here the torque penalty edited to return NaN for one env) cannot poison PPO."""

    def nan_for_env_1(data, scales):
        return np.where(np.arange(len(data.actions)) == 1, np.nan, 0.0)

    edited = tuple(
        dataclasses.replace(term, value=nan_for_env_1) if term.name == "torques" else term
        for term in terms.REWARD_TERMS
    )
    monkeypatch.setattr(terms, "REWARD_TERMS", edited)
    env = LocomotionEnv(QUIET)
    with pytest.raises(HaclError, match=r"^reward term 'torques' \(1 envs\) is not finite"):
        env.step(np.zeros((2, 12)))


class FailingSampler(Uniform):
    """A plugin's bug: its update raises."""

    def _learn(self, events):
        raise RuntimeError("the model is not fitted")


def test_a_curriculum_that_raises_in_update_is_one_line_naming_it():
    uniform = make_curriculum("uniform", seed=0)
    env = LocomotionEnv(dataclasses.replace(QUIET, episode_length_s=0.1), FailingSampler(uniform.grid, uniform.config))
    with pytest.raises(HaclError, match="curriculum 'uniform' failed in update: RuntimeError: the model is not fitted"):
        for _ in range(10):
            env.step(np.zeros((2, 12)))
