"""What a run folder records about the code and the libraries that trained it."""

from hacl import provenance


def test_each_invocation_records_its_commit_versions_and_machine(tmp_path):
    provenance.record_commit(tmp_path, 0)
    provenance.record_commit(tmp_path, 50)
    lines = (tmp_path / provenance.COMMITS_FILE).read_text().splitlines()
    assert [line.split("\t")[0] for line in lines] == ["0", "50"]
    assert all(line.split("\t")[2] == provenance.versions() for line in lines)
    assert all(line.split("\t")[3] == provenance.machine() for line in lines)
    assert "mujoco=" in provenance.versions() and "torch=" in provenance.versions()
    assert "threads" in provenance.machine() and "(" in provenance.machine()  # the CPU's vector instructions
    assert provenance.trained_at(tmp_path) == provenance.commit()  # one commit, named once
    assert provenance.version_note(tmp_path) is None  # trained with this install


def test_other_versions_and_other_commits_are_named(tmp_path):
    (tmp_path / provenance.COMMITS_FILE).write_text("0 abc123\n10\tdef456\tmujoco=3.0.0 torch=1.0 rsl-rl-lib=1.0\n")
    assert provenance.trained_at(tmp_path) == "abc123, def456"
    note = provenance.version_note(tmp_path)
    assert note is not None and "mujoco=3.0.0" in note and provenance.versions() in note


def test_older_run_folders_still_say_what_they_know(tmp_path):
    assert provenance.trained_at(tmp_path) == "unknown" and provenance.version_note(tmp_path) is None
    (tmp_path / "commit.txt").write_text("abc123\n")
    assert provenance.trained_at(tmp_path) == "abc123"


def test_a_table_names_each_commit_once(tmp_path):
    resumed, single = tmp_path / "resumed", tmp_path / "single"
    resumed.mkdir()
    single.mkdir()
    (resumed / provenance.COMMITS_FILE).write_text("0\tb2\tv\n10\ta1\tv\n")
    (single / provenance.COMMITS_FILE).write_text("0\tb2\tv\n")
    assert provenance.distinct_commits([resumed, single]) == ["a1", "b2"]
