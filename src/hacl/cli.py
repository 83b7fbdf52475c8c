"""The ``hacl`` command: parse, build a config, call one function. Input errors are one line, exit 2."""

from __future__ import annotations

import sys
from typing import Annotated

import tyro

from hacl.errors import HaclError
from hacl.experiments.surrogate import SurrogateComparisonConfig, run_comparison


def testbed(config: Annotated[SurrogateComparisonConfig, tyro.conf.arg(name="")]) -> None:
    """Compare every curriculum on the SURROGATE test bed (a toy learner, not locomotion): table + plot."""
    print(f"surrogate test bed: {len(config.samplers)} samplers x {config.seeds} seeds -> {config.out}")

    def progress(spec: str, seed: int, seconds: float) -> None:
        print(f"  {spec:32s} seed {seed}: {1000 * seconds:7.1f} ms of curriculum per iteration", flush=True)

    result = run_comparison(config, progress_fn=progress)
    print((config.out / "table.md").read_text())
    print(f"wrote {config.out}/report.md, table.md, results.csv, comparison.png ({len(result['rows'])} rows)")


COMMANDS = {"testbed": testbed}


def main(argv: list[str] | None = None) -> int:
    try:
        tyro.extras.subcommand_cli_from_dict(COMMANDS, args=argv, prog="hacl")
    except HaclError as err:
        print(f"hacl: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hacl: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
