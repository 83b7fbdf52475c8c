"""Training at small scale: exact resume, determinism, checkpoints that refuse to be misread, faults."""

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from hacl.curricula.base import curriculum_config
from hacl.envs import EnvConfig
from hacl.envs.model import model_joint_damping
from hacl.envs.terrains import TerrainConfig
from hacl.errors import HaclError
from hacl.provenance import commit, versions
from hacl.serialization import build_config
from hacl.training.config import PolicyConfig, StudentConfig, TrainConfig
from hacl.training.run_folder import (
    CHECKPOINT_FORMAT,
    config_from_checkpoint,
    load_checkpoint,
    prepare_run_dir,
)
from hacl.training.run_folder import checkpoint_path as last_pt
from hacl.training.runs import resume_training, run_training
from hacl.training.trainer import Trainer

pytestmark = pytest.mark.integration

SMALL = TrainConfig(
    env=EnvConfig(num_envs=16), policy=PolicyConfig(hidden_dims=(32, 16)), iterations=4, save_interval=2
)


def _params(trainer):
    """Teacher (actor and encoder) and student (adaptation module) parameters."""
    modules = (trainer.alg.actor, trainer.distillation.adaptation)
    return torch.cat([p.detach().flatten() for module in modules for p in module.parameters()])


DAGGER = dataclasses.replace(SMALL, student=StudentConfig(dagger_interval=2))
WARMUP = dataclasses.replace(SMALL, damping_warmup_iterations=3)


@pytest.mark.parametrize(
    "config", [SMALL, DAGGER, WARMUP], ids=["teacher", "with-student-driven-iterations", "with-damping-warmup"]
)
def test_resume_from_a_checkpoint_is_exact(tmp_path, config):
    straight = Trainer(config)
    straight.train(4)

    first = Trainer(config)
    first.train(2)
    first.save(tmp_path / "half.pt")
    del first
    resumed = Trainer(dataclasses.replace(config, seed=config.seed))
    resumed.load(tmp_path / "half.pt")
    resumed.train(4)

    torch.testing.assert_close(_params(resumed), _params(straight), rtol=0, atol=0)
    np.testing.assert_array_equal(resumed.curriculum.probabilities(), straight.curriculum.probabilities())
    np.testing.assert_array_equal(resumed.env.env.qpos, straight.env.env.qpos)


def test_the_damping_warmup_falls_from_the_models_damping_to_the_envs_own():
    warm, undamped = Trainer(dataclasses.replace(SMALL, damping_warmup_iterations=2)), Trainer(SMALL)
    env = warm.env.env
    model = model_joint_damping(SMALL.env)  # the Go1's menagerie damping, 1 / 2 / 2; its env's own is 0
    assert model.min() > 0 and not undamped.env.env.dof_damping[:, env.leg_dofs].any()
    seen = []
    for until in (1, 2, 3):
        warm.train(until)
        undamped.train(until)
        if until == 1:  # the same seed, so only the damping differs
            assert not np.array_equal(env.qvel, undamped.env.env.qvel)
        seen.append(env.dof_damping[:, env.leg_dofs].copy())
    np.testing.assert_allclose(seen, [np.broadcast_to(share * model, seen[0].shape) for share in (1.0, 0.5, 0.0)])
    assert [row["env/joint_damping"] for row in warm.history] == pytest.approx([model.mean(), model.mean() / 2, 0])
    with pytest.raises(HaclError, match="damping_warmup_iterations must be >= 0"):
        TrainConfig(damping_warmup_iterations=-1)


def test_same_seed_same_policy_and_another_seed_differs():
    a, b, c = Trainer(SMALL), Trainer(SMALL), Trainer(dataclasses.replace(SMALL, seed=1))
    for trainer in (a, b, c):
        trainer.train(2)
    torch.testing.assert_close(_params(a), _params(b), rtol=0, atol=0)
    assert not torch.equal(_params(a), _params(c))


def test_run_folder_checkpoints_report_and_resume(tmp_path):
    config = dataclasses.replace(SMALL, iterations=2, log_dir=tmp_path, run_name="run", preset="cpu")
    run_dir = run_training(config)
    for name in ("config.yaml", "report.md", "training.png", "checkpoints/last.pt", "checkpoints/iter_00002.pt"):
        assert (run_dir / name).exists(), name
    saved = (run_dir / "config.yaml").read_text()
    assert saved.startswith(f"# trained from commit {commit()} with {versions()}")
    stored = yaml.safe_load(saved)
    assert stored["preset"] == "cpu"
    assert config_from_checkpoint(load_checkpoint(last_pt(run_dir))).preset == "cpu"
    # stored resolved: the Go1's values, not the placeholders that leave them to the robot
    assert (stored["env"]["joint_damping"], stored["env"]["only_positive_rewards"]) == (0.0, False)
    assert stored["policy"]["init_std"] == 1.0 and SMALL.env.joint_damping is None and SMALL.policy.init_std is None
    state = load_checkpoint(last_pt(run_dir))
    older = state["config"] | {"env": state["config"]["env"] | {"joint_damping": None, "only_positive_rewards": None}}
    assert config_from_checkpoint(state | {"config": older}) == config_from_checkpoint(state)  # placeholders, as then
    assert list(run_dir.glob("events.out.tfevents.*"))
    with pytest.raises(HaclError, match="already holds a run"):
        run_training(config)
    resume_training(run_dir, iterations=3)
    assert load_checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 3


def test_a_format_2_checkpoint_resumes_with_the_models_joint_damping(tmp_path):
    """Format 2 predates the robot's joint damping: its None (or no key) meant the model's, which it keeps on
    resuming and writes out by name; a format this version does not know is refused."""
    run_dir = run_training(dataclasses.replace(SMALL, iterations=2, log_dir=tmp_path, run_name="old"))
    last = run_dir / "checkpoints" / "last.pt"
    state = load_checkpoint(last)
    assert state["format"] == CHECKPOINT_FORMAT and state["config"]["env"]["joint_damping"] == 0.0  # the Go1's
    env = {key: value for key, value in state["config"]["env"].items() if key != "joint_damping"}
    torch.save(state | {"format": "hacl-checkpoint-2", "config": state["config"] | {"env": env}}, last)
    assert config_from_checkpoint(load_checkpoint(last)).env.joint_damping == "model"
    resume_training(run_dir, iterations=3)
    state = load_checkpoint(last)
    assert state["format"] == CHECKPOINT_FORMAT and state["config"]["env"]["joint_damping"] == "model"
    torch.save(state | {"format": "hacl-checkpoint-1"}, last)
    with pytest.raises(HaclError, match="another hacl version \\(hacl-checkpoint-1"):
        load_checkpoint(last)


def test_a_time_budget_stops_after_the_iteration_that_exceeds_it_and_checkpoints(tmp_path):
    config = dataclasses.replace(SMALL, iterations=50, max_minutes=1e-6, log_dir=tmp_path, run_name="budget")
    seen = []
    run_dir = run_training(config, seen.append)
    assert load_checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 1
    assert (run_dir / "report.md").exists()
    assert [(p.iteration, p.until) for p in seen] == [(1, 50)]  # what the CLI's time-budget bar is drawn from
    assert seen[0].budget_s == pytest.approx(60e-6) and seen[0].elapsed_s > seen[0].budget_s
    resume_training(run_dir, progress_fn=seen.append, max_minutes=2e-6)  # a new budget for the new invocation
    assert load_checkpoint(run_dir / "checkpoints" / "last.pt")["iteration"] == 2
    assert seen[-1].budget_s == pytest.approx(120e-6)


def test_corrupt_and_foreign_checkpoints_are_one_clear_error(tmp_path):
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"not a checkpoint at all")
    with pytest.raises(HaclError, match="not a readable hacl checkpoint"):
        load_checkpoint(corrupt)
    foreign = tmp_path / "foreign.pt"
    torch.save({"model_state_dict": torch.zeros(3)}, foreign)
    with pytest.raises(HaclError, match="is not a hacl checkpoint"):
        load_checkpoint(foreign)
    with pytest.raises(HaclError, match="no checkpoint at"):
        load_checkpoint(tmp_path / "missing.pt")
    trainer = Trainer(SMALL)
    trainer.save(tmp_path / "go1.pt")
    other = Trainer(dataclasses.replace(SMALL, env=dataclasses.replace(SMALL.env, robot="go2")))
    with pytest.raises(HaclError, match="is for go1"):
        other.load(tmp_path / "go1.pt")


def test_unwritable_log_dir_fails_before_training(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(HaclError, match="cannot write to"):
        prepare_run_dir(dataclasses.replace(SMALL, log_dir=blocker))


def test_a_nan_in_one_env_does_not_reach_the_optimiser():
    trainer = Trainer(SMALL)
    trainer.env.env.qvel[3, 8] = np.nan
    trainer.train(1)
    assert all(torch.isfinite(p).all() for p in trainer.alg.actor.parameters())
    assert trainer.history[-1]["env/blown_up"] > 0


def test_bad_training_config_is_one_clear_error():
    with pytest.raises(HaclError, match="num_envs must be >= 1"):
        EnvConfig(num_envs=-4)
    with pytest.raises(HaclError, match="str is not the config of a registered curriculum"):
        dataclasses.replace(SMALL, curriculum="hcal")
    with pytest.raises(HaclError, match=r"curriculum\.predictor must be one of"):
        build_config(TrainConfig, {"curriculum": {"name": "hacl", "predictor": "transformer"}}, "a config")
    with pytest.raises(HaclError, match="iterations"):
        TrainConfig(iterations=0)
    for interval, start in ((1, 0), (-2, 0), (4, -1)):
        with pytest.raises(HaclError, match=r"student.dagger-interval must be 0 \(off\) or >= 2"):
            TrainConfig(student=StudentConfig(dagger_interval=interval, dagger_start=start))
    if not torch.cuda.is_available():
        with pytest.raises(HaclError, match="device 'cuda' is not available"):
            Trainer(dataclasses.replace(SMALL, device="cuda"))  # where training starts; the config itself reads
    with pytest.raises(HaclError, match="device 'tpu'"):
        TrainConfig(device="tpu")
    assert Path(SMALL.run_dir).name == "go1_hacl-gru_seed0"


def _hacl(*args, **kwargs):
    import subprocess
    import sys

    return subprocess.Popen([sys.executable, "-m", "hacl.cli", "train", *args], **kwargs)


TINY = ["--env.num-envs", "16", "--policy.hidden-dims", "32", "16", "--save-interval", "1", "--iterations", "12"]


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path):
    import signal
    import subprocess
    import time

    straight = _hacl(*TINY, "--log-dir", str(tmp_path), "--run-name", "straight", stderr=subprocess.DEVNULL)
    killed = _hacl(*TINY, "--log-dir", str(tmp_path), "--run-name", "killed", stderr=subprocess.DEVNULL)
    resumed = None
    try:
        deadline = time.time() + 120
        while not (tmp_path / "killed" / "checkpoints" / "iter_00004.pt").exists():
            assert time.time() < deadline and killed.poll() is None
            time.sleep(0.05)
        killed.send_signal(signal.SIGKILL)
        killed.wait()
        assert straight.wait(timeout=300) == 0
        resumed = _hacl("--resume", str(tmp_path / "killed"), stderr=subprocess.DEVNULL)
        assert resumed.wait(timeout=300) == 0
    finally:  # never leave a trainer running after a failed test
        for process in (straight, killed, resumed):
            if process is not None and process.poll() is None:
                process.kill()
    a = load_checkpoint(tmp_path / "straight" / "checkpoints" / "last.pt")
    b = load_checkpoint(tmp_path / "killed" / "checkpoints" / "last.pt")
    assert a["iteration"] == b["iteration"] == 12
    for key, value in a["ppo"]["actor_state_dict"].items():
        torch.testing.assert_close(b["ppo"]["actor_state_dict"][key], value, rtol=0, atol=0)
    for key, value in a["student"]["adaptation"].items():
        torch.testing.assert_close(b["student"]["adaptation"][key], value, rtol=0, atol=0)
    weights = a["curriculum"]["sampler"]["ha_greedy"]["weights"]
    torch.testing.assert_close(b["curriculum"]["sampler"]["ha_greedy"]["weights"], weights)


def test_cli_bad_input_is_one_line_and_writes_nothing(tmp_path):
    import subprocess

    corrupt = tmp_path / "run" / "checkpoints"
    corrupt.mkdir(parents=True)
    (corrupt / "last.pt").write_bytes(b"garbage")
    for args, message in [
        (["--resume", str(tmp_path / "run")], "is not a readable hacl checkpoint"),
        (["--resume", str(tmp_path / "run"), "--max-minutes", "soon"], "--max-minutes: no type matching FLOAT"),
        (["--resume", str(tmp_path / "run"), "--seed", "3"], "only --iterations, --max-minutes and --checkpoint"),
        (["--robot", "go3"], None),
        (["--env.robot", "go3", "--log-dir", str(tmp_path / "new")], "unknown robot 'go3'"),
        (["--env.num-envs", "-5", "--log-dir", str(tmp_path / "new")], "num_envs must be >= 1"),
    ]:
        result = _hacl(*args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _, err = result.communicate(timeout=120)
        assert result.returncode == 2 and "Traceback" not in err, err
        if message:
            assert err.strip().endswith(message) or message in err.strip().splitlines()[-1], err
    assert not (tmp_path / "new").exists()
    assert (corrupt / "last.pt").read_bytes() == b"garbage"


def test_a_terrain_progression_checkpoint_from_before_the_env_held_its_terms_resumes(tmp_path):
    """Older checkpoints kept the terrain levels' move counts in the curriculum's state; they resume with them."""
    env = dataclasses.replace(SMALL.env, terrain=TerrainConfig(kinds=("flat", "rough")), episode_length_s=0.5)
    config = dataclasses.replace(
        SMALL, env=env, curriculum=curriculum_config("terrain_progression"), iterations=2, log_dir=tmp_path
    )
    run_dir = run_training(config)
    state = load_checkpoint(last_pt(run_dir))
    moves = state["env"]["training_terms"]["terrain_levels"]["moves"] + 5
    older_env = {k: v for k, v in state["env"].items() if k != "training_terms"}
    older_curriculum = state["curriculum"] | {"sampler": state["curriculum"]["sampler"] | {"moves": moves}}
    torch.save(state | {"env": older_env, "curriculum": older_curriculum}, last_pt(run_dir))
    resume_training(run_dir, iterations=3)
    after = load_checkpoint(last_pt(run_dir))
    assert "moves" not in after["curriculum"]["sampler"]
    assert torch.all(after["env"]["training_terms"]["terrain_levels"]["moves"] >= moves)


def test_resume_from_an_earlier_checkpoint_refuses_to_overwrite_then_retrains_the_same(tmp_path):
    run_dir = run_training(dataclasses.replace(SMALL, iterations=4, log_dir=tmp_path, run_name="run"))
    original = load_checkpoint(last_pt(run_dir, "iter_00004.pt"))["ppo"]["actor_state_dict"]
    with pytest.raises(HaclError, match=r"2 checkpoint\(s\) after iter_00002.pt \(iter_00004.pt, last.pt\)"):
        resume_training(run_dir, iterations=4, checkpoint="iter_00002.pt")
    assert load_checkpoint(last_pt(run_dir))["iteration"] == 4  # nothing was touched
    last_pt(run_dir, "iter_00004.pt").unlink()
    last_pt(run_dir).unlink()
    resume_training(run_dir, iterations=4, checkpoint="iter_00002.pt")
    again = load_checkpoint(last_pt(run_dir))
    assert again["iteration"] == 4
    for name, weights in original.items():
        torch.testing.assert_close(again["ppo"]["actor_state_dict"][name], weights, rtol=0, atol=0)
    # killed between its two saves: last.pt one step behind the newest iter_ file, which a plain resume redoes
    shutil.copy(last_pt(run_dir, "iter_00002.pt"), last_pt(run_dir))
    resume_training(run_dir, iterations=4)
    assert load_checkpoint(last_pt(run_dir))["iteration"] == 4
