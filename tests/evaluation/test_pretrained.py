"""The pretrained students committed in ``policies/``: each folder's exports are one policy, and it loads."""

import json
import math
from pathlib import Path

import numpy as np
import onnxruntime
import pytest
import torch

from hacl.evaluation.video import PlayConfig, play
from hacl.training.policies import load_policies

POLICY_FOLDERS = sorted(p for p in (Path(__file__).parents[2] / "policies").iterdir() if p.is_dir())


@pytest.mark.parametrize("name", ["go1_hacl", "go1_grid_adaptive", "go1_dc_motors"])
def test_the_readmes_students_play_from_a_clone_and_run_near_their_command(name):
    result = play(POLICY_FOLDERS[0].parent / name, PlayConfig(vx=2.0, duration_s=4.0))
    assert math.isnan(result["fell_at_s"]) and result["vx_achieved_second_half"] == pytest.approx(2.0, abs=0.4)


def test_the_within_motors_student_trained_and_plays_on_its_dc_motors():
    folder = POLICY_FOLDERS[0].parent / "go1_dc_motors"
    assert load_policies(folder / "checkpoints" / "last.pt").config.env.motor.envelope == "dc"  # what play runs
    assert json.loads((folder / "policy.json").read_text())["motor"]["model"] == "dc"  # what a robot-side user reads


@pytest.mark.parametrize("folder", POLICY_FOLDERS, ids=lambda folder: folder.name)
def test_a_committed_student_is_the_same_policy_in_each_export_and_its_checkpoint(folder):
    policies = load_policies(folder / "checkpoints" / "last.pt")  # weights_only, as every checkpoint loads
    sidecar = json.loads((folder / "policy.json").read_text())
    assert sidecar["robot"] == policies.config.env.robot and sidecar["iteration"] == policies.iteration
    assert sidecar["motor"]["model"] == policies.config.env.motor.envelope  # the motors it trained against
    assert policies.config.log_dir == Path(".")  # no path of the machine it trained on
    history = torch.randn(4, sidecar["input"]["shape"][1], generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        expected = policies.student(history).numpy()
        scripted = torch.jit.load(str(folder / "policy.pt"))(history).numpy()
        program = torch.export.load(folder / "policy.pt2").module()(history).numpy()
    onnx = onnxruntime.InferenceSession(str(folder / "policy.onnx"), providers=["CPUExecutionProvider"])
    assert expected.shape == (4, len(sidecar["joint_names"]))
    np.testing.assert_allclose(scripted, expected, atol=1e-6)
    np.testing.assert_allclose(program, expected, atol=1e-6)
    np.testing.assert_allclose(onnx.run(["actions"], {"history": history.numpy()})[0], expected, atol=1e-5)
