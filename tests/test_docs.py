"""The docs stay true where a machine can tell: every relative link in the README and docs/ resolves, and every
`hacl` command they show parses against the CLI."""

import re
import shlex
from pathlib import Path

ROOT = Path(__file__).parents[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
"""A markdown link or image: ``[text](target)``; the target up to the first space (a title may follow)."""
EXTERNAL = re.compile(r"[a-z][a-z0-9+.-]*:|#")
"""A target that is an address (https:, mailto:) or an anchor in the same page."""


def broken_links(page: Path) -> list[str]:
    """``page:line: target`` for every relative link of ``page`` whose file does not exist."""
    broken = []
    for number, line in enumerate(page.read_text().splitlines(), 1):
        for target in LINK.findall(line):
            if not EXTERNAL.match(target) and not (page.parent / target.split("#")[0]).exists():
                broken.append(f"{page.relative_to(ROOT)}:{number}: {target}")
    return broken


def test_every_relative_link_in_the_readme_and_docs_resolves():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    assert [link for page in pages for link in broken_links(page)] == []


def test_a_broken_link_is_found(tmp_path, monkeypatch):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "here.md").write_text("ok\n")
    page = tmp_path / "docs" / "page.md"
    page.write_text("[fine](here.md) [web](https://example.org) [anchor](#top)\n![gone](../results/gone.png)\n")
    assert broken_links(page) == ["docs/page.md:2: ../results/gone.png"]


COMMAND = re.compile(r"^\s*(?:\.venv/bin/)?hacl\s")
"""A documented command line: ``hacl ...`` or ``.venv/bin/hacl ...`` at the start of a line of a code block."""


def documented_commands(page: Path) -> list[tuple[str, list[str]]]:
    """``(page:line, argv)`` for every ``hacl`` command in the code blocks of ``page`` (comments dropped, lines
    continued with a backslash joined)."""
    commands, fenced, pending = [], False, None
    for number, line in enumerate(page.read_text().splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            continue
        if pending is not None:
            pending[1].append(line)
        elif COMMAND.match(line):
            pending = (f"{page.relative_to(ROOT)}:{number}", [line])
        if pending is not None and not line.rstrip().endswith("\\"):
            text = " ".join(part.rstrip().removesuffix("\\") for part in pending[1])
            commands.append((pending[0], shlex.split(text, comments=True)[1:]))
            pending = None
    return commands


class Reached(Exception):
    """Raised where a command, parsed, would start its work."""


def parses(argv: list[str], monkeypatch) -> bool:
    """Whether the CLI takes ``argv`` as it is: same subcommand, same flags and values; nothing runs."""
    import hacl.cli
    import hacl.evaluation.export
    import hacl.evaluation.report
    import hacl.evaluation.selection
    import hacl.evaluation.video
    import hacl.experiments.run
    import hacl.training.runs

    def reached(*args, **kwargs):
        raise Reached

    for module, name in (
        (hacl.evaluation.report, "evaluate_runs"),
        (hacl.evaluation.selection, "select_checkpoint"),
        (hacl.evaluation.video, "play"),
        (hacl.evaluation.export, "export_run"),
        (hacl.experiments.run, "run_experiment"),
        (hacl.cli, "run_comparison"),
        (hacl.training.runs, "run_training"),
        (hacl.training.runs, "resume_training"),
        (hacl.cli, "_note_versions"),
    ):
        monkeypatch.setattr(module, name, reached)
    try:
        return hacl.cli.main(argv) == 0
    except Reached:
        return True
    except SystemExit as done:  # --help and --help-config print and exit
        return done.code == 0


def test_every_hacl_command_in_the_readme_and_docs_parses(monkeypatch, capsys):
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    commands = [command for page in pages for command in documented_commands(page)]
    assert len(commands) > 30
    refused = [f"{where}: hacl {' '.join(argv)}" for where, argv in commands if not parses(argv, monkeypatch)]
    capsys.readouterr()
    assert refused == []


def test_a_renamed_flag_in_a_doc_is_found(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    page = tmp_path / "page.md"
    lines = [
        "```bash",
        "hacl eval runs/x --vx 6 \\",
        "  --episodes 4   # fine",
        "hacl play runs/x --overwrite-all",
        "```",
    ]
    page.write_text("\n".join(lines) + "\n")
    (fine, argv), (renamed, bad) = documented_commands(page)
    assert (fine, argv) == ("page.md:2", ["eval", "runs/x", "--vx", "6", "--episodes", "4"])
    assert parses(argv, monkeypatch) and not parses(bad, monkeypatch) and renamed == "page.md:4"
