"""The motor model on the real Go1: the DC line's numbers, the torque it lets through, the speed it leaves."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from hacl.envs.config import EnvConfig
from hacl.envs.locomotion import LocomotionEnv
from hacl.envs.motors import DC_KD, DC_KP, MotorConfig, MotorEnvelope
from hacl.envs.randomization import RandomizationConfig
from hacl.errors import HaclError
from hacl.robots import get_robot
from hacl.serialization import build_config

GO1 = get_robot("go1")
STILL = dict(push_interval_s=0.0, stagger_episodes=False)


def _env(envelope: str, num_envs: int = 16, **fields) -> LocomotionEnv:
    return LocomotionEnv(EnvConfig(num_envs=num_envs, motor=MotorConfig(envelope=envelope), **STILL, **fields))


def test_the_dc_line_runs_from_the_stall_torque_at_rest_to_zero_at_the_no_load_speed():
    envelope = MotorEnvelope.of(GO1, MotorConfig(envelope="dc"))
    calf = 2  # FR calf: 35.55 N m peak, 20.06 rad/s
    assert envelope.stall[calf] == envelope.peak[calf] == 35.55 and envelope.no_load[calf] == 20.06
    speeds = np.zeros((5, 12))
    speeds[:, calf] = (0.0, 10.03, 20.06, -20.06, 30.09)
    low, high = envelope.bounds(speeds)
    assert high[:, calf] == pytest.approx([35.55, 17.775, 0.0, 35.55, -17.775])  # past w0 it brakes
    assert low[:, calf] == pytest.approx([-35.55, -35.55, -35.55, 0.0, -35.55])
    custom = MotorEnvelope.of(GO1, MotorConfig(envelope="dc", stall_torque=(40, 40, 60), no_load_speed=(30, 30, 15)))
    low, high = custom.bounds(np.full((1, 12), 7.5))
    assert high[0, :3] == pytest.approx([23.7, 23.7, 30.0])  # capped at the peak; 60 (1 - 7.5 / 15)


def test_the_default_is_the_torque_clip_and_dc_is_mujocos_dc_motor():
    clip, dc = LocomotionEnv(EnvConfig(num_envs=2)).model, _env("dc", 2).model
    assert set(clip.actuator_gaintype) == {mujoco.mjtGain.mjGAIN_FIXED.value}
    assert set(dc.actuator_gaintype) == {mujoco.mjtGain.mjGAIN_DCMOTOR.value} and dc.nu == 12 and dc.na == 0
    assert np.array_equal(dc.actuator_forcerange, clip.actuator_forcerange)  # the peak torque caps both


def _hung_and_driven_hard(envelope: str) -> np.ndarray:
    """The largest |w| / w0 per joint kind of a Go1 held 1 m up, its targets flipped at random every 0.1 s by
    +-0.5 rad about the pose (within the joints' ranges)."""
    env = _env(envelope, randomization=RandomizationConfig(enabled=False))
    joints = env.model.actuator_trnid[:, 0]
    qvel_of = env.model.jnt_dofadr[joints]
    no_load = np.asarray(GO1.velocity_limits)
    rng = np.random.default_rng(0)
    worst = np.zeros(12)
    for t in range(200):
        if t % 5 == 0:
            actions = rng.choice([-2.0, 2.0], size=(env.num_envs, 12))
        env._act(actions)
        for _ in range(env.config.decimation):
            env.qpos[:, 2], env.qpos[:, 3:7], env.qvel[:, :6] = 1.0, (1.0, 0.0, 0.0, 0.0), 0.0
            env.physics.step(1)
            worst = np.maximum(worst, np.abs(env.qvel[:, qvel_of]).max(axis=0) / no_load)
    return worst.reshape(4, 3).max(axis=0)


@pytest.mark.integration
def test_a_joint_driven_hard_stays_within_fifteen_percent_of_its_no_load_speed():
    dc, clip = _hung_and_driven_hard("dc"), _hung_and_driven_hard("clip")
    assert np.all(dc < 1.15), dc  # measured 1.12 / 1.04 / 1.13 (hip, thigh, calf)
    assert np.all(clip > 1.5), clip  # the torque clip alone: 1.7 / 1.7 / 2.1


@pytest.mark.integration
def test_the_torque_applied_never_leaves_the_line_at_the_joints_speed():
    env = _env("dc")
    envelope = MotorEnvelope.of(GO1, env.config.motor)
    joints = env.model.actuator_trnid[:, 0]
    qvel_of = env.model.jnt_dofadr[joints]
    force = env.physics.bind("actuator_force")
    rng = np.random.default_rng(1)
    past, on_line, set_at = 0.0, 0, 0.0
    for t in range(100):
        env._act(rng.choice([-10.0, 10.0], size=(env.num_envs, 12)) if t % 3 == 0 else env.actions)
        for _ in range(env.config.decimation):
            speed = env.qvel[:, qvel_of].copy()
            low, high = envelope.bounds(speed)
            env.physics.step(1)
            past = max(past, float(np.max(force - high)), float(np.max(low - force)))
            set_at = max(set_at, float(np.max(np.abs(env.physics.bind("actuator_velocity") - speed))))
            on_line += int(np.sum(np.isclose(force, high) | np.isclose(force, low)))
    assert past < 1e-6  # MuJoCo's actuator force is the line at the step's starting speed, or inside it
    assert on_line > 1000  # and the targets drove the motors onto it
    assert set_at < 1e-9  # MuJoCo's actuator_velocity after a step is that speed: where hacl eval judges the torque


def test_below_the_line_a_dc_motor_is_the_pd_the_env_randomised():
    env = _env("dc", 8)
    gainprm = env.physics.expand("actuator_gainprm")
    kp, kd = gainprm[:, :, DC_KP].copy(), gainprm[:, :, DC_KD].copy()
    assert np.unique(kp[:, 0]).size == 8  # each env its own draw
    joints = env.model.actuator_trnid[:, 0]
    q_of, w_of = env.model.jnt_qposadr[joints], env.model.jnt_dofadr[joints]
    env._act(np.full((8, 12), 0.05))  # a small step: the PD torque stays far inside the line
    q, w = env.qpos[:, q_of].copy(), env.qvel[:, w_of].copy()
    env.physics.step(1)
    pd = kp * (env.ctrl - q) - kd * w
    assert np.allclose(env.physics.bind("actuator_force"), pd, atol=1e-9)


@pytest.mark.parametrize(
    "fields", [{"no_load_speed": [30.0, 0.0, 20.0]}, {"stall_torque": [23.7, -1.0, 35.0]}, {"envelope": "dq"}]
)
def test_a_bad_motor_parameter_is_refused(fields):
    with pytest.raises(HaclError, match="motor"):
        build_config(MotorConfig, fields, "motor")  # as a config file holds them


@pytest.mark.integration
def test_a_bad_motor_parameter_on_the_command_line_is_one_line(tmp_path):
    args = ["train", "--env.motor.no-load-speed", "30", "-1", "20", "--log-dir", str(tmp_path), "--iterations", "1"]
    result = subprocess.run([sys.executable, "-m", "hacl.cli", *args], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "motor.no_load_speed needs 3 positive numbers" in result.stderr and not any(tmp_path.iterdir())
