"""The env's randomisation and events part: each env's physical parameters, drawn at its resets and written into
its per-env model fields (:mod:`hacl.envs.randomization` has the ranges and what each parameter reaches), and the
periodic pushes."""

from __future__ import annotations

import mujoco
import numpy as np

from hacl.envs.config import EnvConfig
from hacl.envs.model import leg_dofs
from hacl.envs.motors import set_pd_gains
from hacl.envs.randomization import COLUMN, COM_OFFSET, JOINT_PARAMETERS, parameter_names, sample_parameters
from hacl.envs.terrain_layout import TerrainLayout
from hacl.robots import LEGS
from hacl.robots.facts import RobotSpec

NOMINAL_FOOT_DAMPRATIO = 1.0
SOLREF_TIMECONST = 0.02


class RandomizationEvents:
    """Owns ``parameters`` (saved with the env's buffers) and the model fields they are written into."""

    def __init__(
        self,
        config: EnvConfig,
        physics,
        model: mujoco.MjModel,
        robot: RobotSpec,
        terrain: TerrainLayout,
        rng: np.random.Generator,
    ) -> None:
        self.config, self.physics, self.model, self.robot, self.rng = config, physics, model, robot, rng
        self.terrain = terrain
        """Each env's terrain, whose friction factor scales the feet's drawn friction."""
        self.trunk_id = model.body("trunk").id
        self.foot_geoms = np.array([model.geom(f"{leg}_foot").id for leg in LEGS])
        self.nominal_trunk_mass = float(model.body_mass[self.trunk_id])
        self.nominal_trunk_com = model.body_ipos[self.trunk_id].copy()
        self.leg_dofs = leg_dofs(model)
        self.geom_friction = physics.expand("geom_friction")
        self.geom_solref = physics.expand("geom_solref")
        self.body_mass = physics.expand("body_mass")
        names = parameter_names(config.randomization)
        self.joint_fields = {  # per env only where randomised: otherwise the model's, shared
            names.index(name): (physics.expand(field), getattr(model, field)[self.leg_dofs].copy())
            for name, field in JOINT_PARAMETERS.items()
            if name in names
        }
        """Each randomised joint parameter's column: its per-env model field and the model's leg values."""
        self.body_ipos = physics.expand("body_ipos")
        self.gainprm = physics.expand("actuator_gainprm")
        self.biasprm = physics.expand("actuator_biasprm")
        self.envelope = config.motor.envelope

    def draw(self, num: int) -> np.ndarray:
        """Parameters for ``num`` envs from the env's generator."""
        return sample_parameters(self.config.randomization, num, self.rng, self.robot.total_mass)

    def start(self, num_envs: int) -> None:
        """Every env's first parameters (before its first reset draws them again, as the env always did)."""
        self.parameters = self.draw(num_envs)

    def reset(self, ids: np.ndarray) -> None:
        """New parameters for the envs ``ids``, written into their model fields."""
        self.parameters[ids] = self.draw(len(ids))
        self.apply(ids)

    def apply(self, ids: np.ndarray) -> None:
        """Write the parameters of these envs into their model fields."""
        p = self.parameters[ids]
        friction = p[:, COLUMN["friction"]] * self.terrain.friction[ids]
        damping = np.maximum(NOMINAL_FOOT_DAMPRATIO - p[:, COLUMN["restitution"]], 0.1)
        for geom in self.foot_geoms:
            self.geom_friction[ids, geom, 0] = friction
            self.geom_solref[ids, geom] = np.stack([np.full(len(ids), SOLREF_TIMECONST), damping], axis=1)
        self.body_mass[ids, self.trunk_id] = self.nominal_trunk_mass + p[:, COLUMN["added_mass"]]
        self.body_ipos[ids, self.trunk_id] = self.nominal_trunk_com + p[:, COM_OFFSET]
        strength = p[:, COLUMN["motor_strength"]]
        kp = self.robot.kp * strength * p[:, COLUMN["kp_factor"]]
        kd = self.robot.kd * strength * p[:, COLUMN["kd_factor"]]
        set_pd_gains(self.envelope, self.gainprm, self.biasprm, ids, kp, kd)
        for column, (field, nominal) in self.joint_fields.items():
            field[np.ix_(ids, self.leg_dofs)] = nominal * p[:, column : column + 1]
        self.physics.set_const(ids)

    @property
    def latency(self) -> np.ndarray:
        """Each env's action latency (control steps)."""
        return self.parameters[:, COLUMN["latency"]].astype(np.int64)

    def push(self, qvel: np.ndarray, step_count: int, dt: float) -> None:
        """Every ``push_interval_s``, a random horizontal velocity change of every env's trunk."""
        cfg = self.config
        if cfg.push_interval_s <= 0 or not cfg.randomization.enabled:
            return
        every = max(1, round(cfg.push_interval_s / dt))
        if step_count > 0 and step_count % every == 0:
            qvel[:, :2] += self.rng.uniform(-cfg.push_velocity, cfg.push_velocity, (len(qvel), 2))
