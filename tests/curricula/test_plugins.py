"""A curriculum from another package (the ``hacl.curricula`` entry-point group) trains like a built-in one."""

import os
import subprocess
import sys
import textwrap

import pytest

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


def _run(site, *args):
    env = os.environ | {"PYTHONPATH": os.pathsep.join(filter(None, (str(site), os.environ.get("PYTHONPATH"))))}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.integration
def test_a_plugin_curriculum_trains_with_hacl_train_and_a_broken_one_is_a_note(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    _install(site, "hacl_full_box", "full_box = hacl_full_box:FullBox\nfailing_box = hacl_full_box:FailingBox", PLUGIN)
    _install(site, "hacl_broken", "broken = hacl_broken:Nothing", "raise RuntimeError('no such sampler')\n")
    args = ["-m", "hacl.cli", "train", "--preset", "cpu", "--curriculum", "full_box", "--curriculum.forward-only"]
    args += ["--env.num-envs", "16", "--iterations", "1", "--log-dir", str(tmp_path / "runs")]
    done = _run(site, *args)
    assert done.returncode == 0, done.stderr
    assert "curriculum plugin 'broken' (hacl_broken:Nothing) did not load: no such sampler" in done.stderr
    (run,) = (tmp_path / "runs").iterdir()
    assert "full_box" in run.name and (run / "checkpoints" / "last.pt").exists()
    assert "forward_only: true" in (run / "config.yaml").read_text()
    listed = _run(site, "-c", "from hacl.curricula import make_curriculum; print(make_curriculum('full_box').name)")
    assert listed.stdout.strip() == "full_box"
    args = ["-m", "hacl.cli", "train", "--preset", "cpu", "--curriculum", "failing_box", "--env.num-envs", "16"]
    args += ["--env.episode-length-s", "0.4", "--iterations", "1", "--log-dir", str(tmp_path / "failing")]
    failed = _run(site, *args)
    lines = failed.stderr.strip().splitlines()
    assert failed.returncode == 2 and "Traceback" not in failed.stderr, failed.stderr
    assert lines[-1] == "hacl: error: curriculum 'failing_box' failed in update: RuntimeError: the model is not fitted"
