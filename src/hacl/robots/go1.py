"""Unitree Go1: trunk, links and joints from MuJoCo Menagerie (derived from the Unitree URDF), the pose of
walk-these-ways and the PD gains of mujoco_playground Go1 joystick (kp 35, kd 0.5).

Transcribed from published sources (listed in ``sources`` below, by repository, path and commit). Choices
where the sources disagree: the pose is the walk-these-ways one (the deep 0 / 0.9 / -1.8 pose lets the
rear thighs sag onto the floor under soft gains); kp 35 rather than the kp 20 of walk-these-ways and
unitree_rl_gym because under kp 20 the trunk sags to 83 % of the pose's height in MuJoCo; the standing
height is the geometric trunk height of that pose on flat ground; the collision capsule radii of the
thigh and calf are this project's primitives (the sources use meshes or several small capsules). The
joints' damping is transcribed (menagerie's 1 / 2 / 2 N m s / rad, for its kp-100 servo that has no D term)
but not used by default (``joint_damping=0``): the gains' source, mujoco_playground, replaces it by its Kd,
as the paper's Isaac Gym PD on the Unitree URDF does, and on top of our kd it held the thighs at their torque
limit from 6 m/s (docs/training.md).

Legs as data: the front-right leg is written out, the rear-right one differs by its hip (origin and
link mirrored front to back, as in the sources), and the left legs are their mirror images. The
sources give every calf the right calf's COM (y +0.98 mm on both sides); the mirror puts the left
calves' at -0.98 mm.
"""

from dataclasses import replace

from hacl.robots.facts import Inertial, JointSpec, LegSpec, RobotSpec, mirrored_legs

HIP_JOINT = JointSpec(
    axis=(1.0, 0.0, 0.0),
    range=(-0.863, 0.863),
    torque_limit=23.7,
    velocity_limit=30.1,
    damping=1.0,
    armature=0.01,
    frictionloss=0.2,
)
THIGH_JOINT = JointSpec(
    axis=(0.0, 1.0, 0.0),
    range=(-0.686, 4.501),
    torque_limit=23.7,
    velocity_limit=30.1,
    damping=2.0,
    armature=0.01,
    frictionloss=0.2,
)
CALF_JOINT = JointSpec(
    axis=(0.0, 1.0, 0.0),
    range=(-2.818, -0.888),
    torque_limit=35.55,
    velocity_limit=20.06,
    damping=2.0,
    armature=0.01,
    frictionloss=0.2,
)

FRONT_RIGHT = LegSpec(
    hip_pos=(0.1881, -0.04675, 0.0),
    thigh_pos=(0.0, -0.08, 0.0),
    calf_pos=(0.0, 0.0, -0.213),
    foot_pos=(0.0, 0.0, -0.213),
    hip=Inertial(
        mass=0.68,
        com=(-0.0049166, 0.00762615, -8.865e-05),
        diaginertia=(0.000734064, 0.000468438, 0.000398719),
        inertia_quat=(0.507341, 0.514169, 0.495027, 0.482891),
    ),
    thigh=Inertial(
        mass=1.009,
        com=(-0.00304722, 0.019315, -0.0305004),
        diaginertia=(0.00478717, 0.00460903, 0.000709268),
        inertia_quat=(0.65243, -0.0272313, 0.0775126, 0.753383),
    ),
    calf=Inertial(
        mass=0.195862,
        com=(0.00429862, 0.000976676, -0.146197),
        diaginertia=(0.00149767, 0.00148468, 3.58427e-05),
        inertia_quat=(0.691246, 0.00357467, 0.00511118, 0.722592),
    ),
    joints=(HIP_JOINT, THIGH_JOINT, CALF_JOINT),
)
REAR_RIGHT = replace(FRONT_RIGHT, hip_pos=(-0.1881, -0.04675, 0.0), hip=FRONT_RIGHT.hip.mirrored("x"))

GO1 = RobotSpec(
    name="go1",
    trunk=Inertial(
        mass=5.204,
        com=(0.0223, 0.002, -0.0005),
        diaginertia=(0.0716565, 0.0630105, 0.0168101),
        inertia_quat=(-0.00342088, 0.705204, 0.000106698, 0.708996),
    ),
    trunk_box=(0.1881, 0.04675, 0.057),
    legs=mirrored_legs(FRONT_RIGHT, REAR_RIGHT),
    foot_radius=0.023,
    thigh_radius=0.02,
    calf_radius=0.012,
    default_pose=(-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5),
    standing_height=0.3201,
    kp=35.0,
    kd=0.5,
    action_scale=0.25,
    total_mass=12.743448,
    tracking_progress=1.0,
    joint_damping=0.0,
    sources=(
        "google-deepmind/mujoco_menagerie/unitree_go1/go1.xml@28ffb48b5c1d",
        "google-deepmind/mujoco_menagerie/unitree_go1/go1.xml@785e57b07f3d",
        "google-deepmind/mujoco_menagerie/unitree_go1/scene.xml@55017c5f04db",
        "unitreerobotics/unitree_ros/robots/go1_description/urdf/go1.urdf@4590b76ec8fb",
        "unitreerobotics/unitree_ros/robots/go1_description/urdf/go1.urdf@2e8877329ccb",
        "unitreerobotics/unitree_ros/robots/go1_description/xacro/const.xacro@2bf4935031ab",
        "Improbable-AI/walk-these-ways/go1_gym/envs/go1/go1_config.py@c7060d13d30e",
        "Improbable-AI/walk-these-ways/resources/robots/go1/urdf/go1.urdf@6ef280d9126b",
        "Improbable-AI/rapid-locomotion-rl/mini_gym/envs/go1/go1_config.py@159cf2d7049b",
        "google-deepmind/mujoco_playground/mujoco_playground/_src/locomotion/go1/joystick.py@43d180a226da",
        "google-deepmind/mujoco_playground/mujoco_playground/_src/locomotion/go1/xmls/go1_mjx_feetonly.xml@4c7f5a2c93e3",
    ),
    balance_inertia=False,
)
