"""MIT Mini Cheetah: inertias and kinematics from Cheetah-Software, joint limits and foot from the
rapid-locomotion-rl URDF, pose and PD damping of rapid-locomotion-rl, kp 40 (measured, below). Thigh and
calf axes are -y, as in its URDF.

Transcribed from published sources (listed in ``sources`` below, by repository, path and commit).
Choices where the sources disagree: the pose is the rapid-locomotion one; kp 40 rather than its kp 20
because under kp 20 the trunk settles at 88 % of the pose's geometric height and, with the domain
randomisation's payload on the rear of the trunk, the rear thighs touch the ground within 0.5 s (57 of
192 envs end within 5 s of zero action; kp 30: 3 of 384, kp 35: 1 of 384, kp 40: none;
docs/environment.md); the standing height is the geometric trunk height of that pose on flat ground; the
collision capsule radii of the thigh and calf are this project's primitives (the sources use meshes or
several small capsules).

Its policy starts with half rsl-rl's action noise (``init_action_std`` 0.5): under Gaussian actions of std
1.0 (a fresh policy's), 92 % of 128 Mini Cheetahs end within 2 s (median 0.79 s, tipped or fell), against
10 % at std 0.5 and none of the Go1s or Go2s at std 1.0 (DR on; benchmarks/action_noise_survival.py), so
at 1.0 PPO learns that ending at once is the best it can do. Its step reward is clipped at 0
(``only_positive_rewards``, legged_gym's default): at iteration 5 its penalties (dof_acc, ang_vel_xy: a light
robot) were 3x its tracking rewards, and without the clip a 10-minute run stood still (docs/log.md).

Legs as data: the front-right leg is written out, the rear-right one differs by its hip origin only
(the sources use one hip link front and rear), and the left legs are their mirror images.
"""

from dataclasses import replace

from hacl.robots.facts import Inertial, JointSpec, LegSpec, RobotSpec, mirrored_legs

HIP_JOINT = JointSpec(
    axis=(1.0, 0.0, 0.0),
    range=(-1.6, 1.6),
    torque_limit=17.0,
    velocity_limit=40.0,
    damping=0.01,
    armature=0.002268,
    frictionloss=0.2,
)
THIGH_JOINT = JointSpec(
    axis=(0.0, -1.0, 0.0),
    range=(-2.6, 2.6),
    torque_limit=17.0,
    velocity_limit=40.0,
    damping=0.01,
    armature=0.002268,
    frictionloss=0.2,
)
CALF_JOINT = JointSpec(
    axis=(0.0, -1.0, 0.0),
    range=(-2.6, 2.6),
    torque_limit=26.0,
    velocity_limit=26.0,
    damping=0.01,
    armature=0.005484,
    frictionloss=0.2,
)

FRONT_RIGHT = LegSpec(
    hip_pos=(0.19, -0.049, 0.0),
    thigh_pos=(0.0, -0.062, 0.0),
    calf_pos=(0.0, 0.0, -0.209),
    foot_pos=(0.0, 0.0, -0.19),
    hip=Inertial(
        mass=0.54,
        com=(0.0, -0.036, 0.0),
        fullinertia=(0.000381, 0.00056, 0.000444, -5.8e-05, 4.5e-07, -9.5e-07),
    ),
    thigh=Inertial(
        mass=0.634,
        com=(0.0, 0.016, -0.02),
        fullinertia=(0.001983, 0.002103, 0.000408, -0.000245, -1.3e-05, 1.5e-06),
    ),
    calf=Inertial(
        mass=0.064,
        com=(0.0, 0.0, -0.061),
        fullinertia=(0.000245, 0.000248, 6e-06, 0.0, 0.0, 0.0),
    ),
    joints=(HIP_JOINT, THIGH_JOINT, CALF_JOINT),
)
REAR_RIGHT = replace(FRONT_RIGHT, hip_pos=(-0.19, -0.049, 0.0))

MINI_CHEETAH = RobotSpec(
    name="mini_cheetah",
    trunk=Inertial(
        mass=3.3,
        com=(0.0, 0.0, 0.0),
        diaginertia=(0.011253, 0.036203, 0.042673),
        inertia_quat=(1.0, 0.0, 0.0, 0.0),
    ),
    trunk_box=(0.19, 0.049, 0.05),
    legs=mirrored_legs(FRONT_RIGHT, REAR_RIGHT),
    foot_radius=0.02,
    thigh_radius=0.015,
    calf_radius=0.01,
    default_pose=(-0.1, -0.8, 1.62, 0.1, -0.8, 1.62, -0.1, -0.8, 1.62, 0.1, -0.8, 1.62),
    standing_height=0.2877,
    kp=40.0,
    kd=0.5,
    action_scale=0.25,
    init_action_std=0.5,
    only_positive_rewards=True,
    total_mass=8.252,
    sources=(
        "mit-biomimetics/Cheetah-Software/common/include/Dynamics/MiniCheetah.h@c54e50bf5d68",
        "mit-biomimetics/Cheetah-Software/common/include/Dynamics/MiniCheetah.h@aa89b8ae95a6",
        "mit-biomimetics/Cheetah-Software/common/src/Dynamics/Quadruped.cpp@c54e50bf5d68",
        "mit-biomimetics/Cheetah-Software/common/include/Dynamics/Quadruped.h@aa89b8ae95a6",
        "mit-biomimetics/Cheetah-Software/robot/src/rt/rt_spi.cpp@c54e50bf5d68",
        "mit-biomimetics/Cheetah-Software/user/MIT_Controller/FSM_States/FSM_State_RecoveryStand.cpp@58d1e2b45b8f",
        "mit-biomimetics/Cheetah-Software/user/MIT_Controller/FSM_States/FSM_State.cpp@aa89b8ae95a6",
        "Improbable-AI/rapid-locomotion-rl/mini_gym/envs/mini_cheetah/mini_cheetah_config.py@159cf2d7049b",
        "Ijxuan/rapid-locomotion-rl-train/resources/robots/mini_cheetah/urdf/mini_cheetah.urdf@ae058d1d6a07",
        "bulletphysics/bullet3/examples/pybullet/gym/pybullet_data/mini_cheetah/mini_cheetah.urdf@17bea4f323d2",
    ),
    balance_inertia=True,
)
