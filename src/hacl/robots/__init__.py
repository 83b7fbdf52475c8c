"""Robots built here from published facts: Unitree Go1 (default), Unitree Go2 and MIT Mini Cheetah."""

from hacl.errors import HaclError
from hacl.robots.facts import JOINTS_PER_LEG, LEGS, NUM_JOINTS, RobotSpec
from hacl.robots.go1 import GO1
from hacl.robots.go2 import GO2
from hacl.robots.mini_cheetah import MINI_CHEETAH

ROBOTS: dict[str, RobotSpec] = {r.name: r for r in (GO1, GO2, MINI_CHEETAH)}


def get_robot(name: str) -> RobotSpec:
    """The robot of that name, or one clear error listing the known ones."""
    if name not in ROBOTS:
        raise HaclError(f"unknown robot '{name}' (known: {', '.join(ROBOTS)})")
    return ROBOTS[name]


__all__ = ["JOINTS_PER_LEG", "LEGS", "NUM_JOINTS", "ROBOTS", "RobotSpec", "get_robot"]
