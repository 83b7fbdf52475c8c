"""A tiny curriculum plugin package, installed the way pip leaves one, for the tests of the entry-point group."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

PLUGIN = '''
from dataclasses import dataclass

import numpy as np

from hacl.curricula.base import Curriculum, normalise


@dataclass(frozen=True)
class FullBoxConfig:
    forward_only: bool = False


class FullBox(Curriculum):
    """Every cell of the grid, weighted by volume (optionally only forward commands)."""

    name = "full_box"
    config_class = FullBoxConfig

    @property
    def half_width(self):
        return self.grid.limits

    def probabilities(self):
        weights = self.volume()
        if self.config.forward_only:
            weights = np.where(self.grid.centers[:, 0] > 0, weights, 0.0)
        return normalise(np.zeros(self.grid.num_bins), weights)

    def _learn(self, events):
        return None


class FailingBoxConfig(FullBoxConfig):
    """Its own config class: a sampler's config names its sampler."""


class FailingBox(FullBox):
    """A plugin with a bug: its update raises."""

    name = "failing_box"
    config_class = FailingBoxConfig

    def _learn(self, events):
        raise RuntimeError("the model is not fitted")
'''


def _install(site, package: str, entry: str, code: str) -> None:
    """A package as pip leaves it: its module and a dist-info that declares the entry point."""
    (site / f"{package}.py").write_text(textwrap.dedent(code))
    info = site / f"{package}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {package}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[hacl.curricula]\n{entry}\n")


def run_with(site: Path, *args: str) -> subprocess.CompletedProcess:
    """``python *args`` with ``site`` on the path."""
    env = os.environ | {"PYTHONPATH": os.pathsep.join(filter(None, (str(site), os.environ.get("PYTHONPATH"))))}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env, timeout=300)


def plugin_site(folder: Path) -> Path:
    """A site folder holding the plugin package (``full_box`` and ``failing_box``) and a broken one."""
    folder.mkdir()
    _install(
        folder, "hacl_full_box", "full_box = hacl_full_box:FullBox\nfailing_box = hacl_full_box:FailingBox", PLUGIN
    )
    _install(folder, "hacl_broken", "broken = hacl_broken:Nothing", "raise RuntimeError('no such sampler')\n")
    return folder
