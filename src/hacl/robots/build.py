"""RobotSpec -> mujoco.MjSpec: a floating trunk, 12 hinge joints, primitive geoms and PD actuators.

Bodies: ``trunk`` (free joint ``root``, collision box, IMU site) and per leg ``<leg>_hip``,
``<leg>_thigh``, ``<leg>_calf``. Collision geoms are the trunk box, a capsule per thigh and a sphere per
foot; the calves are drawn but do not collide (they rarely touch the ground before a thigh does, and
every geom pair costs physics time). Robot geoms never collide with each other.

Actuators are MuJoCo position servos, ``tau = kp (q_target - q) - kd qdot`` clipped to the joint's
torque limit, so the PD loop runs inside MuJoCo at every 5 ms physics step while the policy sets the
targets at 50 Hz. Touch sensors on sites around each foot, each thigh and the trunk report normal
contact force: feet for air time, thighs and trunk for termination.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hacl.errors import HaclError
from hacl.robots.facts import JOINTS_PER_LEG, LEGS, Inertial, RobotSpec, joint_name

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 0, 1  # robot geoms touch the world, never each other
SENSOR_MARGIN = 0.01  # touch sites are this much larger than the geoms they watch (m)


def _set_inertial(body: mujoco.MjsBody, inertial: Inertial) -> None:
    body.mass = inertial.mass
    body.ipos = inertial.com
    if inertial.diaginertia is not None:
        body.inertia = inertial.diaginertia
        body.iquat = inertial.inertia_quat
    else:
        body.fullinertia = inertial.fullinertia
    body.explicitinertial = True


def _add_geom(body: mujoco.MjsBody, collide: bool, **kwargs) -> mujoco.MjsGeom:
    geom = body.add_geom(**kwargs)
    geom.contype = ROBOT_CONTYPE if collide else 0
    geom.conaffinity = ROBOT_CONAFFINITY if collide else 0
    return geom


def add_robot(
    model_spec: mujoco.MjSpec, robot: RobotSpec, foot_friction: float = 1.0, instrumented: bool = True
) -> None:
    """Add the robot's bodies to ``model_spec``'s world body, and (``instrumented``) its servos and sensors."""
    model_spec.compiler.degree = False  # every angle in hacl is in radians
    if robot.balance_inertia:
        model_spec.compiler.balanceinertia = True
    trunk = model_spec.worldbody.add_body(name="trunk", pos=(0.0, 0.0, robot.standing_height))
    trunk.add_freejoint(name="root")
    _set_inertial(trunk, robot.trunk)
    _add_geom(
        trunk,
        True,
        name="trunk",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=robot.trunk_box,
        rgba=(0.2, 0.2, 0.25, 1),
    )
    trunk.add_site(name="imu", pos=(0, 0, 0))
    for leg_name, leg in zip(LEGS, robot.legs, strict=True):
        hip = trunk.add_body(name=f"{leg_name}_hip", pos=leg.hip_pos)
        _set_inertial(hip, leg.hip)
        thigh = hip.add_body(name=f"{leg_name}_thigh", pos=leg.thigh_pos)
        _set_inertial(thigh, leg.thigh)
        calf = thigh.add_body(name=f"{leg_name}_calf", pos=leg.calf_pos)
        _set_inertial(calf, leg.calf)
        for body, part, joint in zip((hip, thigh, calf), JOINTS_PER_LEG, leg.joints, strict=True):
            body.add_joint(
                name=joint_name(leg_name, part),
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=joint.axis,
                range=joint.range,
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                damping=joint.damping,
                armature=joint.armature,
                frictionloss=joint.frictionloss,
            )
        _add_geom(
            hip,
            False,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=(0.04, 0.02, 0),
            quat=(0.7071068, 0.7071068, 0, 0),
            pos=leg.thigh_pos,
            rgba=(0.3, 0.3, 0.35, 1),
        )
        thigh_fromto = (0, 0, 0, *leg.calf_pos)
        _add_geom(
            thigh,
            True,
            name=f"{leg_name}_thigh",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=(robot.thigh_radius, 0, 0),
            fromto=thigh_fromto,
            rgba=(0.35, 0.35, 0.4, 1),
        )
        _add_geom(
            calf,
            False,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=(robot.calf_radius, 0, 0),
            fromto=(0, 0, 0, *leg.foot_pos),
            rgba=(0.5, 0.5, 0.55, 1),
        )
        foot = _add_geom(
            calf,
            True,
            name=f"{leg_name}_foot",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=(robot.foot_radius, 0, 0),
            pos=leg.foot_pos,
            rgba=(0.1, 0.1, 0.1, 1),
        )
        foot.friction = (foot_friction, 0.005, 0.0001)
    if instrumented:
        instrument(model_spec, robot)


def instrument(
    model_spec: mujoco.MjSpec, robot: RobotSpec, trunk_box: tuple[float, float, float] | None = None
) -> None:
    """Add what the env needs to a quadruped model: PD servos, touch sites and sensors, the home keyframe.

    Expects bodies ``trunk`` and ``<leg>_thigh`` / ``<leg>_calf``, joints named as in ``robot`` and foot
    spheres named ``<leg>_foot`` in the calf bodies (as :func:`add_robot` makes them, and as
    :func:`load_robot_xml` renames them).
    """
    trunk = model_spec.body("trunk")
    trunk.add_site(
        name="trunk_touch",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=np.add(trunk_box or robot.trunk_box, SENSOR_MARGIN),
        group=4,
    )
    for leg_name in LEGS:
        thigh, calf = model_spec.body(f"{leg_name}_thigh"), model_spec.body(f"{leg_name}_calf")
        thigh.add_site(
            name=f"{leg_name}_thigh_touch",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=(robot.thigh_radius + SENSOR_MARGIN, 0, 0),
            fromto=(0, 0, 0, *calf.pos),
            group=4,
        )
        foot = model_spec.geom(f"{leg_name}_foot")
        calf.add_site(
            name=f"{leg_name}_foot_touch",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=(foot.size[0] + SENSOR_MARGIN, 0, 0),
            pos=foot.pos,
            group=4,
        )
    for leg_name, leg in zip(LEGS, robot.legs, strict=True):
        for part, joint in zip(JOINTS_PER_LEG, leg.joints, strict=True):
            actuator = model_spec.add_actuator(name=f"{leg_name}_{part}", target=joint_name(leg_name, part))
            actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
            actuator.set_to_position(kp=robot.kp, kv=robot.kd)
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = (-joint.torque_limit, joint.torque_limit)
    for site in (
        "trunk_touch",
        *(f"{leg}_thigh_touch" for leg in LEGS),
        *(f"{leg}_foot_touch" for leg in LEGS),
    ):
        model_spec.add_sensor(
            name=site, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site
        )
    home = model_spec.add_key(name="home")
    home.qpos = [0.0, 0.0, robot.standing_height, 1.0, 0.0, 0.0, 0.0, *robot.default_pose]
    home.ctrl = list(robot.default_pose)


def load_robot_xml(path: str, robot: RobotSpec) -> mujoco.MjSpec:
    """A user's MJCF of a 12-joint quadruped (a menagerie checkout, say), made ready for the env.

    The file must have one free-jointed root body and hinge joints named as ``robot``'s
    (``FR_hip_joint`` ... ``RL_calf_joint``, the menagerie's Unitree names), with bodies ``<leg>_thigh``
    and ``<leg>_calf`` and a sphere geom in each calf body as the foot. Its actuators, sensors and
    keyframes are replaced by hacl's PD servos (gains, pose and limits from ``robot``), its ground planes
    dropped, and its geoms set to touch the world but not each other.
    """
    try:
        model_spec = mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # MuJoCo raises ValueError with the parser's message
        raise HaclError(f"cannot load robot MJCF {path}: {str(err).splitlines()[0]}") from None
    hinges = [j.name for j in model_spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    if hinges != list(robot.joint_names):
        raise HaclError(f"{path}: expected the 12 hinge joints {', '.join(robot.joint_names)}; found {hinges}")
    roots = [j for j in model_spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if len(roots) != 1:
        raise HaclError(f"{path}: expected one free joint (the trunk's), found {len(roots)}")
    for element in (*model_spec.actuators, *model_spec.sensors, *model_spec.keys):
        model_spec.delete(element)
    for geom in list(model_spec.worldbody.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
            model_spec.delete(geom)
    trunk = roots[0].parent
    trunk.name = "trunk"
    for geom in model_spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    for leg in LEGS:
        calf = model_spec.body(f"{leg}_calf")
        if calf is None or model_spec.body(f"{leg}_thigh") is None:
            raise HaclError(f"{path}: expected bodies {leg}_thigh and {leg}_calf")
        spheres = [g for g in calf.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE and (g.contype or g.conaffinity)]
        if not spheres:
            raise HaclError(f"{path}: no colliding sphere (foot) in body {leg}_calf")
        spheres[0].name = f"{leg}_foot"
    boxes = [g for g in trunk.geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX]
    instrument(model_spec, robot, trunk_box=tuple(boxes[0].size) if boxes else None)
    return model_spec


def robot_spec(robot: RobotSpec, instrumented: bool = True) -> mujoco.MjSpec:
    """A model (an MjSpec) holding only the robot (no ground): for inspection, export and tests of the build itself."""
    model_spec = mujoco.MjSpec()
    model_spec.modelname = robot.name
    add_robot(model_spec, robot, instrumented=instrumented)
    return model_spec
