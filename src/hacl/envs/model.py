"""The env's compiled MuJoCo model: the robot (built from its published facts, or a user's MJCF), the
terrains, and the solver options of :class:`hacl.envs.config.SolverConfig`."""

from __future__ import annotations

import mujoco

from hacl.envs.config import MODEL_DAMPING, EnvConfig, with_robot_defaults
from hacl.envs.terrains import add_terrains
from hacl.errors import HaclError
from hacl.robots import RobotSpec, get_robot
from hacl.robots.build import add_robot, load_robot_xml


def build_model(config: EnvConfig) -> tuple[mujoco.MjModel, RobotSpec, dict[str, str]]:
    """The env's model: robot, terrains and solver options."""
    robot = get_robot(config.robot)
    config = with_robot_defaults(config, robot)
    if config.robot_xml is not None:
        spec = load_robot_xml(config.robot_xml, robot)
    else:
        spec = mujoco.MjSpec()
        add_robot(spec, robot)
    spec.modelname = f"hacl_{robot.name}"
    terrains = add_terrains(spec, config.terrain)
    solver = config.solver
    spec.option.timestep = config.sim_dt
    spec.option.cone = {
        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    }[solver.cone]
    spec.option.integrator = {
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
    }[solver.integrator]
    spec.option.iterations = solver.iterations
    spec.option.ls_iterations = solver.ls_iterations
    if config.joint_damping != MODEL_DAMPING:
        for joint in spec.joints:
            if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
                joint.damping = [config.joint_damping, *joint.damping[1:]]  # [linear, higher-order terms]
    if not solver.joint_frictionloss:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    try:
        model = spec.compile()
    except ValueError as err:
        raise HaclError(f"the {robot.name} model does not compile: {str(err).splitlines()[0]}") from None
    return model, robot, terrains
