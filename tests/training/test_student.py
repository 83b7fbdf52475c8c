"""Teacher and student: the teacher uses the privileged latent, the student learns to infer it from history."""

import dataclasses

import torch

from hacl.envs import EnvConfig
from hacl.training.config import PolicyConfig, TrainConfig
from hacl.training.trainer import Trainer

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
