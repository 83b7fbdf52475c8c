"""eval / play / export on a real (tiny) run folder: files written, numbers from the logs, exports exact."""

import contextlib
import csv
import dataclasses
import json
import shutil
import subprocess
import sys

import mujoco
import mujoco.viewer
import numpy as np
import pytest
import torch

from hacl.envs.observations import POLICY_DIM
from hacl.errors import HaclError
from hacl.evaluation.evaluate import EvalConfig
from hacl.evaluation.export import export_run
from hacl.evaluation.metrics import FAILURE_CAUSES
from hacl.evaluation.report import evaluate_run, evaluate_runs
from hacl.evaluation.video import PlayConfig, play
from hacl.training.policies import load_policies
from hacl.training.run_folder import load_checkpoint
from hacl.training.runs import resume_training

pytestmark = pytest.mark.integration

TINY_EVAL = EvalConfig(vx=(1.0, 2.3), wz=(1.0,), episodes=2, duration_s=1.5, steady_from_s=0.5)
"""2.3 m/s is not a float32 number: its episodes must still be found (the env holds commands in float32)."""


def test_eval_writes_tables_and_plots_from_the_logged_data(runs, tmp_path):
    results = evaluate_runs(runs, dataclasses.replace(TINY_EVAL, terrains=("flat", "tile"), transfer=True), tmp_path)
    out = runs[0] / "eval"
    for name in (
        "eval.json",
        "eval.md",
        "commanded_vs_achieved.png",
        "tracking_traces.png",
        "joints_high_speed.png",
        "range_expansion.png",
        "bin_probabilities.png",
        "learning_curves.png",
    ):
        assert (out / name).exists(), name
    saved = json.loads((out / "eval.json").read_text())
    assert set(saved["results"]) == {"flat", "tile"} and "latency_60ms" in saved["results"]["flat"]
    assert saved["stability_weights"]["orientation"] > 0 and results[0]["iteration"] == 3
    markdown = (out / "eval.md").read_text()
    assert "## Terrains" in markdown and "## Sim-to-sim transfer" in markdown
    for row in saved["results"]["flat"]["nominal"]:  # each failed episode is counted under one cause
        failed = sum(row[f"failed/{cause}"] for cause in FAILURE_CAUSES)
        assert failed == round(row["episodes"] * (1 - row["success"])), row
    assert "| failed by |" in markdown
    history = load_checkpoint(runs[0] / "checkpoints" / "last.pt")["history"]
    with (out / "range_expansion.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [float(r["curriculum/vx_max"]) for r in rows] == [h["curriculum/vx_max"] for h in history]
    with (out / "bin_probabilities.csv").open() as f:
        heat = list(csv.DictReader(f))
    for iteration in {int(r["iteration"]) for r in heat}:
        assert sum(float(r["probability"]) for r in heat if int(r["iteration"]) == iteration) == pytest.approx(1.0)
    summary = json.loads((tmp_path / "eval.json").read_text())
    assert len(summary["runs"]) == 2 and summary["rows"][0]["success_n"] == 2
    assert [row["episodes"] for row in results[0]["results"]["flat"]["nominal"]] == [2, 2, 2]
    assert saved["heading_gain"] == 0.0 and "heading hold gain 0 (0: none)" in markdown


def test_eval_can_run_a_policy_behind_another_heading_hold(runs, tmp_path):
    result = evaluate_run(runs[0], dataclasses.replace(TINY_EVAL, heading_gain=0.5), tmp_path)
    assert result["heading_gain"] == 0.5 and "heading hold gain 0.5" in (tmp_path / "eval.md").read_text()
    with pytest.raises(HaclError, match="heading_gain must be >= 0"):
        EvalConfig(heading_gain=-1.0)


def test_eval_can_run_a_policy_trained_with_the_clip_within_its_motors_lines(runs, tmp_path, monkeypatch):
    from hacl.evaluation import report

    evaluated = []

    def recording(policy, env_config, *args, **kwargs):
        evaluated.append(env_config.motor.envelope)
        return evaluate_policy(policy, env_config, *args, **kwargs)

    evaluate_policy = report.evaluate_policy
    monkeypatch.setattr(report, "evaluate_policy", recording)
    result = evaluate_run(runs[0], dataclasses.replace(TINY_EVAL, motor_envelope="dc"), tmp_path)
    assert evaluated == ["dc"] and result["motors"] == {"evaluated": "dc", "trained": "clip"}
    kinds = ("hip", "thigh", "calf")
    assert all(row[f"torque_past_envelope/{k}"] == 0 for row in result["effort"] for k in kinds)  # the motors' own
    assert (
        "motors: the DC motors' torque-speed lines (trained with the torque clipped at its peak)"
        in (tmp_path / "eval.md").read_text()
    )
    evaluate_run(runs[0], TINY_EVAL, tmp_path / "as_trained")
    assert (
        evaluated[-1] == "clip"
        and "motors: the torque clipped at its peak." in (tmp_path / "as_trained" / "eval.md").read_text()
    )


def test_a_run_trained_within_its_motors_plays_evaluates_and_exports_on_them(runs, tmp_path, monkeypatch):
    from hacl.evaluation import video
    from hacl.robots.go1 import GO1
    from hacl.training.config import within_motors
    from hacl.training.runs import run_training

    trained = load_policies(runs[0] / "checkpoints" / "last.pt").config
    motors = dataclasses.replace(within_motors(trained), iterations=1, log_dir=tmp_path, run_name="motors")
    run = run_training(motors)
    played = []

    def recording(env_config, *args, **kwargs):
        played.append(env_config.motor.envelope)
        return locomotion_env(env_config, *args, **kwargs)

    locomotion_env = video.LocomotionEnv
    monkeypatch.setattr(video, "LocomotionEnv", recording)
    play(run, PlayConfig(vx=1.0, duration_s=0.2))
    assert played == ["dc"]
    assert evaluate_run(run, TINY_EVAL, tmp_path / "eval")["motors"] == {"evaluated": "dc", "trained": "dc"}
    export_run(run, tmp_path / "export")
    motor = json.loads((tmp_path / "export" / "policy.json").read_text())["motor"]
    assert motor["model"] == "dc" and motor["no_load_speed"] == list(GO1.velocity_limits)
    assert motor["stall_torque"] == list(GO1.torque_limits)  # no stall torque above the peak is published


def test_export_round_trip_matches_the_torch_policy(runs, tmp_path):
    import onnxruntime

    info = export_run(runs[0], tmp_path)
    assert max(info["max_abs_error_vs_torch"].values()) <= 1e-5
    sidecar = json.loads((tmp_path / "policy.json").read_text())
    assert len(sidecar["joint_names"]) == len(sidecar["default_pose"]) == 12 and sidecar["control_hz"] == 50
    assert sidecar["motor"]["model"] == "clip"  # the motor model the policy trained against
    student = load_policies(runs[0] / "checkpoints" / "last.pt").student
    history = torch.randn(5, sidecar["input"]["shape"][1])
    expected = student(history).detach().numpy()
    session = onnxruntime.InferenceSession(str(tmp_path / "policy.onnx"))
    np.testing.assert_allclose(session.run(None, {"history": history.numpy()})[0], expected, atol=1e-5)
    scripted = torch.jit.load(str(tmp_path / "policy.pt"))
    np.testing.assert_allclose(scripted(history).detach().numpy(), expected, atol=1e-5)
    program = torch.export.load(tmp_path / "policy.pt2").module()
    np.testing.assert_allclose(program(history).detach().numpy(), expected, atol=1e-5)


def test_an_export_folder_is_a_policy_folder_eval_and_play_take_and_resume_refuses(runs, tmp_path):
    folder = tmp_path / "policies" / "go1_hacl"
    export_run(runs[0], folder)
    slim = (folder / "checkpoints" / "last.pt").stat().st_size
    assert slim < (runs[0] / "checkpoints" / "last.pt").stat().st_size  # no optimiser, critic or env state
    assert str(runs[0].parent) not in (folder / "checkpoints" / "last.pt").read_bytes().decode("latin-1")
    original = load_policies(runs[0] / "checkpoints" / "last.pt")
    again = load_policies(folder / "checkpoints" / "last.pt")
    history = torch.randn(3, original.config.env.history_length * POLICY_DIM)
    torch.testing.assert_close(again.student(history), original.student(history))
    config = EvalConfig(vx=(1.0,), wz=(), episodes=1, duration_s=0.5, steady_from_s=0.2)
    assert evaluate_runs([folder], config, tmp_path / "eval")[0]["iteration"] == original.iteration
    assert play(folder, PlayConfig(vx=1.0, duration_s=0.5))["seconds_run"] > 0
    again = export_run(folder, tmp_path / "re-exported")  # an export of an export is the same policy, of one origin
    assert (
        again["checkpoint"]
        == f"{runs[0].name}/checkpoints/last.pt"
        == json.loads((folder / "policy.json").read_text())["checkpoint"]
    )
    with pytest.raises(HaclError, match="exported policy, not a run to resume"):
        resume_training(folder, iterations=10)


def test_play_runs_and_renders_a_video(runs, tmp_path):
    result = play(runs[0], PlayConfig(vx=1.0, duration_s=1.0, video=tmp_path / "out.mp4", width=160, height=120))
    assert result["seconds_run"] > 0
    if result["video_frames"] == 0:
        pytest.skip("no OpenGL backend on this machine: the rollout ran, the video was skipped")
    assert (tmp_path / "out.mp4").stat().st_size > 1000


def test_a_gif_plays_in_real_time_at_a_rate_that_is_not_a_whole_number_of_control_steps(runs, tmp_path):
    from PIL import Image

    # 20 fps at 50 Hz control is a frame every 2.5 steps: frames come every 2 steps, so the GIF must say 25 fps
    result = play(runs[0], PlayConfig(vx=1.0, duration_s=1.0, video=tmp_path / "out.gif", width=64, height=48, fps=20))
    if result["video_frames"] == 0:
        pytest.skip("no OpenGL backend on this machine: the rollout ran, the video was skipped")
    assert result["video_fps"] == pytest.approx(25.0)
    with Image.open(tmp_path / "out.gif") as gif:
        played_s = sum(_frame_ms(gif, i) for i in range(gif.n_frames)) / 1000
    assert played_s == pytest.approx(result["seconds_run"], abs=0.05)


def _frame_ms(gif, index: int) -> float:
    gif.seek(index)
    return gif.info["duration"]


def test_eval_and_export_bad_input_is_one_line(runs, tmp_path):
    foreign = tmp_path / "foreign" / "checkpoints"
    foreign.mkdir(parents=True)
    torch.save({"weights": torch.zeros(2)}, foreign / "last.pt")
    for args in (
        ["eval", str(tmp_path / "missing")],
        ["export", str(tmp_path / "foreign")],
        ["eval", str(runs[0]), "--terrain", "lava"],
    ):
        done = subprocess.run([sys.executable, "-m", "hacl.cli", *args], capture_output=True, text=True)
        assert done.returncode == 2, (args, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / "foreign" / "export").exists()


def test_play_without_an_opengl_backend_says_how_to_get_one_and_still_runs(runs, tmp_path, monkeypatch, capsys):
    import mujoco

    def no_gl(*args, **kwargs):
        raise mujoco.FatalError("an OpenGL platform library has not been loaded into this process")

    monkeypatch.setattr(mujoco, "Renderer", no_gl)
    result = play(runs[0], PlayConfig(vx=1.0, duration_s=0.5, video=tmp_path / "out.mp4"))
    warning = capsys.readouterr().err.strip().splitlines()
    assert len(warning) == 1 and "apt install" in warning[0] and "without a video" in warning[0]
    assert result["seconds_run"] > 0 and result["video_frames"] == 0 and not (tmp_path / "out.mp4").exists()


class _FakeViewer:
    """Stands in for MuJoCo's viewer window (no display here): open for ``frames`` syncs, then closed."""

    def __init__(self, model, data, frames):
        self.model, self.data, self.left, self.shown, self.closed = model, data, frames, [], False
        self.cam = mujoco.MjvCamera()

    def is_running(self):
        return self.left > 0

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.left -= 1
        self.shown.append(self.data.qpos.copy())

    def close(self):
        self.closed = True


def test_play_with_the_viewer_shows_env_0_each_step_and_ends_when_the_window_closes(runs, monkeypatch):
    opened = []
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(
        mujoco.viewer, "launch_passive", lambda model, data: opened.append(_FakeViewer(model, data, 10)) or opened[-1]
    )
    result = play(runs[0], PlayConfig(vx=1.0, duration_s=2.0, viewer=True))
    (window,) = opened
    assert len(window.shown) == 10 and window.closed and result["seconds_run"] < 1.0  # closed: the rollout ends
    assert not np.array_equal(window.shown[0], window.shown[-1])  # the robot moves in the window
    assert window.cam.trackbodyid > 0


def test_play_with_the_viewer_and_no_display_is_one_line(runs, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(HaclError, match="--viewer needs a display"):
        PlayConfig(viewer=True)


def test_a_run_trained_on_a_gpu_plays_on_a_machine_without_one(runs, tmp_path):
    gpu_run = tmp_path / "gpu_run"
    shutil.copytree(runs[0], gpu_run)
    last = gpu_run / "checkpoints" / "last.pt"
    state = torch.load(last, weights_only=True)
    torch.save(state | {"config": state["config"] | {"device": "cuda"}}, last)
    config = PlayConfig(vx=1.0, duration_s=0.5)
    on_this_machine = play(runs[0], config)
    assert on_this_machine["seconds_run"] > 0
    assert play(gpu_run, config) == pytest.approx(on_this_machine, nan_ok=True)  # the same rollout, step for step
