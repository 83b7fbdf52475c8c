"""``hacl export RUN``: the student as TorchScript, a torch.export program and ONNX, with the JSON sidecar a
robot-side runner needs.

The exported function is ``actions = policy(history)``: ``history`` is (batch, h * 45) float32, the last
h policy observations oldest first, each laid out as ``observation.names`` with its scales applied;
joint targets are ``default_pose + action_scale * actions`` (radians, joint order as listed), tracked by
a PD loop with the listed gains at the listed rate. TorchScript (``policy.pt``) is what libtorch deployments
load; torch deprecates it for ``torch.export``, whose program (``policy.pt2``: ``torch.export.load(path).module()``)
is written beside it. Every file is checked against the torch policy on random inputs before it is reported.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from hacl.envs.motors import ENVELOPE_WORDS, MotorConfig, MotorEnvelope
from hacl.envs.observations import ANG_VEL_SCALE, COMMAND_SCALE, DOF_VEL_SCALE, STUDENT_GROUP, observation_layout
from hacl.errors import HaclError
from hacl.robots import NUM_JOINTS, get_robot
from hacl.serialization import make_output_folder, plain, portable
from hacl.training.policies import example_observations, load_policies
from hacl.training.run_folder import (
    CHECKPOINTS,
    LAST,
    checkpoint_path,
    load_checkpoint,
    policy_checkpoint,
    run_checkpoint,
    save_checkpoint,
)

TOLERANCE = 1e-5


def source_checkpoint(run_dir: Path, path: Path) -> str:
    """``<run>/checkpoints/<file>`` of the checkpoint a policy came from, with no machine's paths: for a policy
    folder (an export), the one its own sidecar names, so that an export of an export keeps its origin."""
    exported = Path(run_dir) / "policy.json"
    if exported.is_file():
        with contextlib.suppress(ValueError, AttributeError):
            origin = json.loads(exported.read_text()).get("checkpoint")
            if isinstance(origin, str):
                return origin
    return "/".join(Path(path).parts[-3:])


def sidecar(policies, checkpoint: str) -> dict[str, Any]:
    """Everything besides the weights that running the policy on a robot needs; ``checkpoint`` is where the
    policy came from (:func:`source_checkpoint`)."""
    config = policies.config
    env = config.env
    robot = get_robot(env.robot)
    layout = observation_layout(env)
    return {
        "robot": robot.name,
        "checkpoint": checkpoint,
        "iteration": policies.iteration,
        "input": {
            "name": STUDENT_GROUP,
            "shape": ["batch", layout.widths[STUDENT_GROUP]],
            "layout": f"{env.history_length} frames of the observation below, oldest first, newest last",
        },
        "output": {"name": "actions", "shape": ["batch", NUM_JOINTS], "clip": env.action_clip},
        "observation": {
            "names": list(layout.policy),
            "scales": {
                "projected_gravity": 1.0,
                "commands (vx, vy, wz)": COMMAND_SCALE.tolist(),
                "dof_pos (minus default_pose)": 1.0,
                "dof_vel": DOF_VEL_SCALE,
                "last_actions": 1.0,
                "base_ang_vel (body frame)": ANG_VEL_SCALE,
            },
            "frames": "trunk frame x forward, y left, z up; gravity is the unit vector (0, 0, -1) when level",
        },
        "joint_names": list(robot.joint_names),
        "default_pose": list(robot.default_pose),
        "action_scale": robot.action_scale,
        "joint_target": "default_pose + action_scale * actions",
        "kp": robot.kp,
        "kd": robot.kd,
        "torque_limits": list(robot.torque_limits),
        "motor": _motor(env.motor, robot),
        "control_hz": 1.0 / env.control_dt,
        "pd_hz": 1.0 / env.sim_dt,
        "history_length": env.history_length,
        "action_latency_trained_steps": [env.randomization.min_latency_steps, env.randomization.max_latency_steps],
    }


def _motor(motor: MotorConfig, robot) -> dict[str, Any]:
    """The motor model the policy trained against, so that a robot-side user knows what it expects."""
    words = {"model": motor.envelope, "meaning": ENVELOPE_WORDS[motor.envelope].formula}
    if motor.envelope == "clip":
        return words
    envelope = MotorEnvelope.of(robot, motor)
    return words | {
        "stall_torque": envelope.stall.tolist(),
        "no_load_speed": envelope.no_load.tolist(),
    }


EXPORTED = ("policy.pt", "policy.pt2", "policy.onnx", "policy.json", f"{CHECKPOINTS}/{LAST}", "config.yaml")
"""An export folder is also a policy folder: ``hacl eval``, ``play`` and ``export`` take it as they take a run."""


def export_run(
    run_dir: Path, out: Path | None = None, checkpoint: str = "last.pt", force: bool = False
) -> dict[str, Any]:
    """Write policy.pt (TorchScript), policy.pt2 (torch.export), policy.onnx and policy.json into ``out`` (default
    RUN/export), and the policy's slim checkpoint and config, so that ``out`` is a folder ``hacl eval`` and ``hacl
    play`` take; an existing export is overwritten only with ``force``."""
    path = run_checkpoint(run_dir, checkpoint)
    origin = source_checkpoint(run_dir, path)
    policies = load_policies(path)
    out = Path(out) if out is not None else Path(run_dir) / "export"
    existing = [name for name in EXPORTED if (out / name).exists()]
    if existing and not force:
        raise HaclError(f"{out} already holds {', '.join(existing)}: pass --force to overwrite")
    make_output_folder(out)
    student = policies.student.eval()
    example = example_observations(policies.config, 4)[STUDENT_GROUP]

    with warnings.catch_warnings():  # TorchScript is deprecated in torch but still what libtorch deployments load
        warnings.simplefilter("ignore", DeprecationWarning)
        scripted = torch.jit.script(student)
    scripted.save(str(out / "policy.pt"))
    batch = torch.export.Dim("batch", min=1)
    program = torch.export.export(student, (example,), dynamic_shapes={STUDENT_GROUP: {0: batch}})
    torch.export.save(program, out / "policy.pt2")
    onnx_log = logging.getLogger("torch.onnx")
    level = onnx_log.level
    onnx_log.setLevel(logging.ERROR)  # the exporter logs every optional op library it does not find
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            student,
            (example,),
            str(out / "policy.onnx"),
            input_names=[STUDENT_GROUP],
            output_names=["actions"],
            dynamic_shapes={STUDENT_GROUP: {0: batch}},
            dynamo=True,
        )
    onnx_log.setLevel(level)
    errors = check_exports(student, out, example.shape[-1])
    info = sidecar(policies, origin) | {"max_abs_error_vs_torch": errors}
    (out / "policy.json").write_text(json.dumps(info, indent=2) + "\n")
    (out / CHECKPOINTS).mkdir(exist_ok=True)
    save_checkpoint(policy_checkpoint(load_checkpoint(path)), checkpoint_path(out))
    (out / "config.yaml").write_text(yaml.safe_dump(portable(plain(policies.config)), sort_keys=False))
    return info | {"out": str(out)}


def check_exports(student: torch.nn.Module, folder: Path, input_dim: int) -> dict[str, float]:
    """Largest |exported - torch| of each of ``folder``'s exports over random inputs of several batch sizes; fails
    if any is above TOLERANCE."""
    import onnxruntime

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        torchscript = torch.jit.load(str(folder / "policy.pt"))
    program = torch.export.load(folder / "policy.pt2").module()
    onnx_runtime = onnxruntime.InferenceSession(str(folder / "policy.onnx"), providers=["CPUExecutionProvider"])
    generator = torch.Generator().manual_seed(0)
    errors = {"torchscript": 0.0, "exported_program": 0.0, "onnx": 0.0}
    for batch in (1, 7, 64):
        history = torch.randn(batch, input_dim, generator=generator)
        with torch.no_grad():
            reference = student(history).numpy()
            for name, module in (("torchscript", torchscript), ("exported_program", program)):
                errors[name] = max(errors[name], float(np.abs(module(history).numpy() - reference).max()))
        result = onnx_runtime.run(["actions"], {STUDENT_GROUP: history.numpy()})[0]
        errors["onnx"] = max(errors["onnx"], float(np.abs(result - reference).max()))
    if max(errors.values()) > TOLERANCE:
        raise HaclError(f"exported policy differs from the torch policy by {errors} (tolerance {TOLERANCE})")
    return errors
