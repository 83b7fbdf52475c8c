"""Unitree Go2: trunk, links and joints from MuJoCo Menagerie (derived from the Unitree URDF), the pose of
unitree_rl_gym and the PD gains of menagerie's go2_mjx (kp 50, kd 0.5).

Transcribed from published sources (listed in ``sources`` below, by repository, path and commit). Choices
where the sources disagree: the pose is the unitree-rl-gym one (the deep 0 / 0.9 / -1.8 pose lets the
rear thighs sag onto the floor under soft gains); kp 50 rather than the kp 20 of walk-these-ways and
unitree_rl_gym because under kp 20 the trunk sags to 77 % of the pose's height in MuJoCo; the standing
height is the geometric trunk height of that pose on flat ground; the collision capsule radii of the
thigh and calf are this project's primitives (the sources use meshes or several small capsules).

Legs as data: the front-right leg is written out, the rear-right one differs by its hip (origin and
link mirrored front to back, as in the sources) and its thigh joint's range, and the left legs are
their mirror images.
"""

from dataclasses import replace

from hacl.robots.facts import Inertial, JointSpec, LegSpec, RobotSpec, mirrored_legs

HIP_JOINT = JointSpec(
    axis=(1.0, 0.0, 0.0),
    range=(-1.0472, 1.0472),
    torque_limit=23.7,
    velocity_limit=30.1,
    damping=2.0,
    armature=0.01,
    frictionloss=0.2,
)
THIGH_JOINT = JointSpec(
    axis=(0.0, 1.0, 0.0),
    range=(-1.5708, 3.4907),
    torque_limit=23.7,
    velocity_limit=30.1,
    damping=2.0,
    armature=0.01,
    frictionloss=0.2,
)
CALF_JOINT = JointSpec(
    axis=(0.0, 1.0, 0.0),
    range=(-2.7227, -0.83776),
    torque_limit=45.43,
    velocity_limit=15.7,
    damping=2.0,
    armature=0.01,
    frictionloss=0.2,
)
REAR_THIGH_JOINT = replace(THIGH_JOINT, range=(-0.5236, 4.5379))

FRONT_RIGHT = LegSpec(
    hip_pos=(0.1934, -0.0465, 0.0),
    thigh_pos=(0.0, -0.0955, 0.0),
    calf_pos=(0.0, 0.0, -0.213),
    foot_pos=(-0.002, 0.0, -0.213),
    hip=Inertial(
        mass=0.678,
        com=(-0.0054, -0.00194, -0.000105),
        diaginertia=(0.00088403, 0.000596003, 0.000479967),
        inertia_quat=(0.498237, 0.505462, 0.499245, 0.497014),
    ),
    thigh=Inertial(
        mass=1.152,
        com=(-0.00374, 0.0223, -0.0327),
        diaginertia=(0.00594973, 0.00584149, 0.000878787),
        inertia_quat=(0.551623, -0.0200632, 0.0847635, 0.829533),
    ),
    calf=Inertial(
        mass=0.241352,
        com=(0.00629595, 0.000622121, -0.141417),
        diaginertia=(0.0014901, 0.00146356, 5.31397e-05),
        inertia_quat=(0.703508, -0.00450087, 0.00154099, 0.710672),
    ),
    joints=(HIP_JOINT, THIGH_JOINT, CALF_JOINT),
)
REAR_RIGHT = replace(
    FRONT_RIGHT,
    hip_pos=(-0.1934, -0.0465, 0.0),
    hip=FRONT_RIGHT.hip.mirrored("x"),
    joints=(HIP_JOINT, REAR_THIGH_JOINT, CALF_JOINT),
)

GO2 = RobotSpec(
    name="go2",
    trunk=Inertial(
        mass=6.921,
        com=(0.021112, 0.0, -0.005366),
        diaginertia=(0.107027, 0.0980771, 0.0244531),
        inertia_quat=(-0.000543471, 0.713435, -0.00173769, 0.700719),
    ),
    trunk_box=(0.1881, 0.04675, 0.057),
    legs=mirrored_legs(FRONT_RIGHT, REAR_RIGHT),
    foot_radius=0.022,
    thigh_radius=0.02,
    calf_radius=0.012,
    default_pose=(-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5),
    standing_height=0.3176,
    kp=50.0,
    kd=0.5,
    action_scale=0.25,
    total_mass=15.206408,
    sources=(
        "google-deepmind/mujoco_menagerie/unitree_go2/go2.xml@2ffe3e33bbf5",
        "google-deepmind/mujoco_menagerie/unitree_go2/go2_mjx.xml@0b2491b868fa",
        "google-deepmind/mujoco_menagerie/unitree_go2/scene.xml@55017c5f04db",
        "unitreerobotics/unitree_ros/robots/go2_description/urdf/go2_description.urdf@a3b70cae6fd4",
        "unitreerobotics/unitree_ros/robots/go2_description/urdf/go2_description.urdf@3b6a691e72e9",
        "unitreerobotics/unitree_ros/robots/go2_description/xacro/const.xacro@69795ef9df12",
        "unitreerobotics/unitree_rl_gym/legged_gym/envs/go2/go2_config.py@25877c7eaf92",
    ),
    balance_inertia=False,
)
