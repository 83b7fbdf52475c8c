"""A curriculum from another package (the ``hacl.curricula`` entry-point group) trains like a built-in one."""

import pytest

from tests.plugin_package import plugin_site, run_with


@pytest.mark.integration
def test_a_plugin_curriculum_trains_with_hacl_train_and_a_broken_one_is_a_note(tmp_path):
    site = plugin_site(tmp_path / "site")
    args = ["-m", "hacl.cli", "train", "--preset", "cpu", "--curriculum", "full_box", "--curriculum.forward-only"]
    args += ["--env.num-envs", "16", "--iterations", "1", "--log-dir", str(tmp_path / "runs")]
    done = run_with(site, *args)
    assert done.returncode == 0, done.stderr
    assert "curriculum plugin 'broken' (hacl_broken:Nothing) did not load: no such sampler" in done.stderr
    (run,) = (tmp_path / "runs").iterdir()
    assert "full_box" in run.name and (run / "checkpoints" / "last.pt").exists()
    assert "forward_only: true" in (run / "config.yaml").read_text()
    listed = run_with(site, "-c", "from hacl.curricula import make_curriculum; print(make_curriculum('full_box').name)")
    assert listed.stdout.strip() == "full_box"
    args = ["-m", "hacl.cli", "train", "--preset", "cpu", "--curriculum", "failing_box", "--env.num-envs", "16"]
    args += ["--env.episode-length-s", "0.4", "--iterations", "1", "--log-dir", str(tmp_path / "failing")]
    failed = run_with(site, *args)
    lines = failed.stderr.strip().splitlines()
    assert failed.returncode == 2 and "Traceback" not in failed.stderr, failed.stderr
    assert lines[-1] == "hacl: error: curriculum 'failing_box' failed in update: RuntimeError: the model is not fitted"
