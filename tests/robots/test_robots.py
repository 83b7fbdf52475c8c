"""The built robots match their parameter files, stand in their default pose and survive a drop."""

import mujoco
import numpy as np
import pytest

from hacl.envs.config import EnvConfig
from hacl.envs.model import build_model
from hacl.envs.randomization import COLUMN
from hacl.errors import HaclError
from hacl.robots import JOINTS_PER_LEG, LEGS, NUM_JOINTS, ROBOTS, get_robot
from hacl.robots.build import robot_spec
from hacl.robots.facts import Inertial

NAMES = sorted(ROBOTS)


@pytest.mark.parametrize("name", NAMES)
def test_model_matches_the_parameter_file(name):
    robot = ROBOTS[name]
    model = robot_spec(robot).compile()
    assert model.body_subtreemass[model.body("trunk").id] == pytest.approx(robot.total_mass, rel=1e-6)
    assert model.nu == 12 and model.nq == 19 and model.nv == 18
    hinge_names = [model.joint(i).name for i in range(1, model.njnt)]
    assert hinge_names == [f"{leg}_{part}_joint" for leg in LEGS for part in JOINTS_PER_LEG]
    assert tuple(hinge_names) == robot.joint_names
    np.testing.assert_allclose(model.jnt_range[1:], robot.joint_ranges)
    np.testing.assert_allclose(model.actuator_forcerange[:, 1], robot.torque_limits)
    np.testing.assert_allclose(model.actuator_forcerange[:, 0], -np.asarray(robot.torque_limits))
    assert [model.actuator(i).trnid[0] for i in range(12)] == list(range(1, 13))  # actuator k drives joint k


def _inertia_tensor(model, body):
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[body])
    rotation = rotation.reshape(3, 3)
    return rotation @ np.diag(model.body_inertia[body]) @ rotation.T


@pytest.mark.parametrize("name", NAMES)
def test_left_legs_are_the_mirror_images_of_the_right_legs(name):
    """The robot files give the right legs; the compiled left legs are their reflections y -> -y."""
    model = robot_spec(ROBOTS[name]).compile()
    mirror = np.diag([1.0, -1.0, 1.0])
    for right, left in (("FR", "FL"), ("RR", "RL")):
        for part in JOINTS_PER_LEG:
            rb, lb = model.body(f"{right}_{part}").id, model.body(f"{left}_{part}").id
            np.testing.assert_allclose(model.body_pos[lb], mirror @ model.body_pos[rb], atol=1e-12)
            np.testing.assert_allclose(model.body_ipos[lb], mirror @ model.body_ipos[rb], atol=1e-12)
            assert model.body_mass[lb] == model.body_mass[rb]
            np.testing.assert_allclose(
                _inertia_tensor(model, lb), mirror @ _inertia_tensor(model, rb) @ mirror, rtol=1e-6, atol=1e-12
            )
    np.testing.assert_array_equal(
        model.jnt_range[1:].reshape(4, 3, 2)[[0, 2]], model.jnt_range[1:].reshape(4, 3, 2)[[1, 3]]
    )


@pytest.mark.parametrize("axis", ["x", "y"])
def test_a_mirrored_inertial_is_the_reflected_tensor(axis):
    """Inertial.mirrored on both inertia forms equals M I M of the original's tensor."""
    m = np.eye(3)
    m["xy".index(axis), "xy".index(axis)] = -1.0
    principal = Inertial(mass=1.0, com=(0.1, 0.2, 0.3), diaginertia=(3.0, 2.0, 1.0), inertia_quat=(0.8, 0.2, 0.5, 0.26))
    full = Inertial(mass=1.0, com=(0.1, 0.2, 0.3), fullinertia=(3.0, 2.0, 1.5, 0.1, -0.2, 0.3))

    def tensor(inertial):
        if inertial.fullinertia is not None:
            ixx, iyy, izz, ixy, ixz, iyz = inertial.fullinertia
            return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        quat = np.asarray(inertial.inertia_quat) / np.linalg.norm(inertial.inertia_quat)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, quat)
        rotation = rotation.reshape(3, 3)
        return rotation @ np.diag(inertial.diaginertia) @ rotation.T

    for inertial in (principal, full):
        mirrored = inertial.mirrored(axis)
        np.testing.assert_allclose(tensor(mirrored), m @ tensor(inertial) @ m, atol=1e-12)
        np.testing.assert_allclose(mirrored.com, m @ np.asarray(inertial.com))


def _standing_model(name, z_offset=0.0):
    model, robot, _ = build_model(EnvConfig(robot=name, num_envs=1))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] += z_offset
    return model, robot, data


@pytest.mark.parametrize("name", NAMES)
def test_robot_stands_in_its_default_pose(name):
    model, robot, data = _standing_model(name)
    feet = {model.geom(f"{leg}_foot").id for leg in LEGS}
    floor = model.geom("terrain_flat").id
    lowest = np.inf
    for _ in range(round(5.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        lowest = min(lowest, data.qpos[2])
        for contact in data.contact[: data.ncon]:
            pair = {int(contact.geom1), int(contact.geom2)}
            assert floor in pair and pair - {floor} <= feet, "something other than a foot touched the ground"
    tilt = np.degrees(np.arccos(np.clip(data.xmat[model.body("trunk").id][8], -1, 1)))
    assert lowest > 0.8 * robot.standing_height
    assert tilt < 10.0


DAMPINGS = [(name, None) for name in NAMES] + [("go1", "model"), ("go2", 0.0), ("mini_cheetah", 0.0)]
"""Every robot with its own damping (the Go1's 0, the others' model's), and each with the other choice."""


@pytest.mark.parametrize(("name", "joint_damping"), DAMPINGS)
def test_every_env_stands_5s_under_zero_action_with_domain_randomisation(name, joint_damping):
    """Payload, COM offset, friction, restitution, motor and gain factors, latency all drawn (no
    pushes): no env of 64 may end before its 5 s are up (under kp 20 a Mini Cheetah lost 57 of 192)."""
    from hacl.envs.locomotion import LocomotionEnv

    n = 64
    config = EnvConfig(
        robot=name, num_envs=n, stagger_episodes=False, push_interval_s=0.0, seed=1, joint_damping=joint_damping
    )
    env = LocomotionEnv(config)
    heaviest = env.parameters[:, COLUMN["added_mass"]].max()
    assert heaviest > 0.8 * 3.0 * ROBOTS[name].total_mass / ROBOTS["go1"].total_mass
    ended = np.zeros(n, dtype=bool)
    for _ in range(round(5.0 / env.config.control_dt)):
        result = env.step(np.zeros((n, 12)))
        ended |= result.dones & ~result.time_outs
    assert not ended.any(), f"{ended.sum()} of {n} envs ended"


@pytest.mark.parametrize("name", NAMES)
def test_every_robot_survives_its_initial_action_noise(name):
    """A fresh policy acts with Gaussian noise of the robot's ``init_action_std``; at most 3 envs in 10
    may end within 2 s under it (DR on), or PPO's first lesson is to fall (a Mini Cheetah at std 1.0: 92 %). The
    Go1 without the model's joint damping: 25 % (0 % with it), and it learns (docs/log.md)."""
    from hacl.envs.locomotion import LocomotionEnv

    n, robot = 128, ROBOTS[name]
    env = LocomotionEnv(EnvConfig(robot=name, num_envs=n, stagger_episodes=False))
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    for _ in range(round(2.0 / env.config.control_dt)):
        ended |= env.step(rng.normal(0.0, robot.init_action_std, (n, 12))).dones
    assert ended.mean() <= 0.3, f"{ended.sum()} of {n} envs ended"


@pytest.mark.parametrize("name", NAMES)
def test_robot_dropped_from_30cm_settles_without_nan(name):
    model, robot, data = _standing_model(name, z_offset=0.3)
    for _ in range(round(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.abs(data.qvel).max() < 0.5  # it came to rest
    assert data.qpos[2] > 0.5 * robot.standing_height


def test_unknown_robot_is_one_clear_error():
    with pytest.raises(HaclError, match="unknown robot 'go3' \\(known: go1, go2, mini_cheetah\\)"):
        get_robot("go3")


def test_a_users_mjcf_runs_in_the_env(tmp_path):
    """--robot-xml: an MJCF with its own names and no hacl sensors (here: our Go1 written out bare)."""
    from hacl.envs.locomotion import LocomotionEnv

    path = tmp_path / "go1.xml"
    path.write_text(robot_spec(ROBOTS["go1"], instrumented=False).to_xml())
    env = LocomotionEnv(EnvConfig(num_envs=2, robot_xml=path, seed=0))
    assert env.model.nu == 12 and env.model.nsensor == 9
    for _ in range(50):
        result = env.step(np.zeros((2, 12)))
    assert result.log["env/fell"] == 0 and np.all(env.qpos[:, 2] > 0.8 * ROBOTS["go1"].standing_height)


def test_a_foreign_mjcf_with_other_joints_is_one_clear_error(tmp_path):
    from hacl.envs.model import build_model

    path = tmp_path / "arm.xml"
    path.write_text(
        '<mujoco><worldbody><body><joint name="j" type="hinge"/><geom size="0.1"/></body></worldbody></mujoco>'
    )
    with pytest.raises(HaclError, match="expected the 12 hinge joints"):
        build_model(EnvConfig(num_envs=1, robot_xml=path))
    path.write_text("<mujoco><worldbody>")
    with pytest.raises(HaclError, match="cannot load robot MJCF"):
        build_model(EnvConfig(num_envs=1, robot_xml=path))


@pytest.mark.parametrize("name", ["go1", "go2"])
@pytest.mark.parametrize("joint_damping", [None, "model", 0.3])
def test_joint_damping_replaces_the_models_passive_damping_of_every_leg_joint(name, joint_damping):
    """The passive force MuJoCo applies to a spinning thigh is the robot's (None: 0 for the Go1, the model's for
    the Go2), the model's (menagerie's 2 N m s / rad) or the config's; the trunk's free joint stays undamped.
    This force is not bounded by the motor's torque limit."""
    model, robot, _ = build_model(EnvConfig(robot=name, num_envs=1, joint_damping=joint_damping))
    published = [joint.damping for leg in robot.legs for joint in leg.joints]
    value = robot.joint_damping if joint_damping is None else joint_damping
    expected = published if value in (None, "model") else [value] * NUM_JOINTS
    assert (name, joint_damping, expected[1]) != ("go1", None, 2.0)  # the Go1's recipe is not the model's
    np.testing.assert_allclose(model.dof_damping[6:], expected)
    np.testing.assert_array_equal(model.dof_damping[:6], 0.0)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    thigh = model.joint("FR_thigh_joint")
    data.qvel[thigh.dofadr[0]] = 10.0
    mujoco.mj_forward(model, data)
    assert data.qfrc_damper[thigh.dofadr[0]] == pytest.approx(-10.0 * expected[robot.joint_names.index(thigh.name)])


def test_negative_joint_damping_is_one_clear_error():
    with pytest.raises(HaclError, match=r"joint_damping must be a number >= 0, 'model' or None, got -1\.0"):
        EnvConfig(joint_damping=-1.0)
    with pytest.raises(HaclError, match="got 'menagerie'"):
        EnvConfig(joint_damping="menagerie")
