import numpy as np
import pytest

from hacl.curricula import CURRICULA, make_curriculum

ALL_SAMPLERS = sorted(name for name in CURRICULA if name != "fixed_command")  # a constant, not a sampler


def feed(curriculum, iterations: int, num_envs: int, seed: int = 0) -> None:
    """Drive a curriculum with rewards that fall with the commanded speed (good near 0, bad far out)."""
    rng = np.random.default_rng(seed)
    limits = curriculum.grid.limits
    for _ in range(iterations):
        bins, commands = curriculum.sample(num_envs)
        difficulty = np.abs(commands) / limits
        r_lin = np.clip(1.0 - difficulty[:, 0] - 0.5 * difficulty[:, 1] + 0.05 * rng.standard_normal(num_envs), 0, 1)
        r_ang = np.clip(1.0 - difficulty[:, 2] + 0.05 * rng.standard_normal(num_envs), 0, 1)
        curriculum.update(bins, r_lin, r_ang)


@pytest.fixture(params=ALL_SAMPLERS)
def sampler_name(request):
    return request.param


@pytest.fixture
def trained(sampler_name):
    c = make_curriculum(sampler_name, seed=3)
    feed(c, iterations=8, num_envs=300)
    return c
