"""Teacher and student: the teacher uses the privileged latent, the student learns to infer it from history."""

import dataclasses

import pytest
import torch

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer

pytestmark = pytest.mark.integration

SMALL = TrainConfig(env=EnvConfig(num_envs=32), policy=PolicyConfig(hidden_dims=(32, 16)), iterations=2)


def test_the_teacher_acts_on_the_privileged_parameters_and_the_critic_sees_them():
    trainer = Trainer(SMALL)
    obs = trainer.env.get_observations()
    changed = obs.clone()
    changed["extrinsics"][:, 3] += 1.0  # friction
    with torch.no_grad():
        assert not torch.allclose(trainer.alg.actor(obs), trainer.alg.actor(changed))
        assert not torch.allclose(trainer.alg.actor.encode(obs), trainer.alg.actor.encode(changed))
    assert trainer.alg.actor.obs_groups == ["policy", "extrinsics"]
    assert trainer.alg.critic.obs_groups == ["privileged"]


def test_the_adaptation_module_learns_the_teachers_latent_from_history():
    trainer = Trainer(dataclasses.replace(SMALL, env=dataclasses.replace(SMALL.env, num_envs=64)))
    trainer.train(1)  # one rollout in storage, encoder trained once
    rollout = trainer.alg.storage.observations
    first = trainer.distillation.update(rollout)["student/latent_mse"]
    for _ in range(40):
        last = trainer.distillation.update(rollout)["student/latent_mse"]
    assert last < 0.5 * first, (first, last)


def test_the_student_is_a_frozen_exportable_copy_that_needs_only_history():
    trainer = Trainer(SMALL)
    trainer.train(1)
    student = trainer.student_policy()
    obs = trainer.env.get_observations()
    with torch.no_grad():
        before = student(obs["history"])
    trainer.train(2)
    with torch.no_grad():
        torch.testing.assert_close(student(obs["history"]), before, rtol=0, atol=0)
        assert before.shape == (32, 12) and torch.isfinite(before).all()
        scripted = torch.jit.script(student)
        torch.testing.assert_close(scripted(obs["history"]), before, rtol=1e-6, atol=1e-6)
        # the newest frame of the history is the current policy observation, as the docstring says
        torch.testing.assert_close(obs["history"][:, -obs["policy"].shape[-1] :], obs["policy"])


def _dagger(interval: int, start: int) -> TrainConfig:
    return dataclasses.replace(
        SMALL, student=dataclasses.replace(SMALL.student, dagger_interval=interval, dagger_start=start)
    )


def test_dagger_iterations_come_every_interval_from_the_start_and_never_when_off():
    every_third = _dagger(3, 2).student
    assert [i for i in range(12) if every_third.student_drives(i)] == [4, 7, 10]
    assert not any(SMALL.student.student_drives(i) for i in range(12))


def test_a_student_driven_iteration_trains_only_the_student_on_its_own_rollout():
    trainer = Trainer(_dagger(2, 0))
    trainer.train(1)  # a PPO iteration
    teacher = [p.detach().clone() for m in (trainer.alg.actor, trainer.alg.critic) for p in m.parameters()]
    student = [p.detach().clone() for p in trainer.distillation.adaptation.parameters()]
    trainer.train(2)  # the student drives
    after = [p for m in (trainer.alg.actor, trainer.alg.critic) for p in m.parameters()]
    assert all(torch.equal(a, b) for a, b in zip(teacher, after, strict=True))
    assert not all(
        torch.equal(a, b) for a, b in zip(student, trainer.distillation.adaptation.parameters(), strict=True)
    )
    ppo, dagger = trainer.history
    assert "loss/surrogate" in ppo and "episode/length_s" in ppo and not any(k.startswith("dagger/") for k in ppo)
    assert "dagger/student/latent_mse" in dagger and "dagger/episode/length_s" in dagger
    assert not any(k.startswith(("loss/", "episode/", "student/")) for k in dagger)


def test_a_teacher_that_observes_the_joint_friction_trains_and_loads_without_an_env(tmp_path):
    from hacl.envs.randomization import RandomizationConfig
    from hacl.training.config import apply_preset
    from hacl.training.policies import load_policies
    from hacl.training.runs import run_training

    base = apply_preset(TrainConfig(), "cpu")
    env = dataclasses.replace(base.env, num_envs=16, randomization=RandomizationConfig(joint_friction=(0.9, 1.1)))
    config = dataclasses.replace(
        base, env=env, policy=PolicyConfig(hidden_dims=(16,)), iterations=1, log_dir=tmp_path, run_name="friction"
    )
    run_dir = run_training(config)
    policies = load_policies(run_dir / "checkpoints" / "last.pt")
    assert policies.teacher.encoder[0].in_features == 14
