"""The env's compiled MuJoCo model: the robot (built from its published facts, or a user's MJCF), the
terrains, and the solver options of :class:`hacl.envs.config.SolverConfig`."""

from __future__ import annotations

import mujoco
import numpy as np

from hacl.envs.config import MODEL_DAMPING, EnvConfig, with_robot_defaults
from hacl.envs.motors import as_dc_motors
from hacl.envs.terrains import add_terrains
from hacl.errors import HaclError
from hacl.robots import RobotSpec, get_robot
from hacl.robots.build import add_robot, load_robot_xml


def build_model(config: EnvConfig) -> tuple[mujoco.MjModel, RobotSpec, dict[str, str]]:
    """The env's model: robot, terrains and solver options."""
    robot = get_robot(config.robot)
    config = with_robot_defaults(config, robot)
    model_spec = _robot_spec(config, robot)
    model_spec.modelname = f"hacl_{robot.name}"
    terrains = add_terrains(model_spec, config.terrain)
    solver = config.solver
    model_spec.option.timestep = config.sim_dt
    model_spec.option.cone = {
        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
    }[solver.cone]
    model_spec.option.integrator = {
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
    }[solver.integrator]
    model_spec.option.iterations = solver.iterations
    model_spec.option.ls_iterations = solver.ls_iterations
    if config.joint_damping != MODEL_DAMPING:
        for joint in model_spec.joints:
            if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
                joint.damping = [config.joint_damping, *joint.damping[1:]]  # [linear, higher-order terms]
    if config.motor.envelope == "dc":
        as_dc_motors(model_spec, robot, config.motor)
    if not solver.joint_frictionloss:
        model_spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    return _compile(model_spec, robot), robot, terrains


def model_joint_damping(config: EnvConfig) -> np.ndarray:
    """(joints,) the leg joints' passive damping of the robot model as built (menagerie's for the Go1), whatever
    ``config.joint_damping`` says: where the trainer's damping warm-up starts."""
    robot = get_robot(config.robot)
    model = _compile(_robot_spec(config, robot), robot)
    return model.dof_damping[leg_dofs(model)].copy()


def leg_dofs(model: mujoco.MjModel) -> np.ndarray:
    """The dof addresses of the model's hinge joints (the legs'), in joint order."""
    return model.jnt_dofadr[model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE]


def _robot_spec(config: EnvConfig, robot: RobotSpec) -> mujoco.MjSpec:
    if config.robot_xml is not None:
        return load_robot_xml(config.robot_xml, robot)
    model_spec = mujoco.MjSpec()
    add_robot(model_spec, robot)
    return model_spec


def _compile(model_spec: mujoco.MjSpec, robot: RobotSpec) -> mujoco.MjModel:
    try:
        return model_spec.compile()
    except ValueError as err:
        raise HaclError(f"the {robot.name} model does not compile: {str(err).splitlines()[0]}") from None
