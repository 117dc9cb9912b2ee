"""The ``workbench`` command: argv → typed options → the Python API (:mod:`workbench.api`).

Errors in what the user gave (a ValueError at the API boundary) end as one line on stderr and
exit code 2; Ctrl-C ends with one line and exit code 130.
"""
from __future__ import annotations

import argparse
import sys

from workbench.cli import benchmark, listing, compare, export, identify, report, reproduce, simulate, study, sweep
from workbench.cli.options import HelpFormatter

__all__ = ["main", "build_parser"]

DESCRIPTION = """\
ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head.

  workbench list                          problems, scenarios, experiments, studies
  workbench compare furuta                every formulation x solver on the Furuta pendulum
  workbench benchmark --size quick        every method on every problem: performance profiles, ratios with intervals
  workbench simulate NAME --help          the options of one experiment of the thesis
  workbench report results/RUN            regenerate a saved folder's report
  workbench export furuta --method embedded/riccati-newton --out DIR   the solve as standalone C
"""

COMMANDS = (listing, compare, benchmark, simulate, report, study, identify, sweep, reproduce, export)


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="workbench", description=DESCRIPTION, formatter_class=HelpFormatter)
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.register(subs)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0) if isinstance(exc.code, int) else 2
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # a grid's GridInterrupted carries its own line: what is stored, how to resume
        print("\n" + (str(exc) or "interrupted: nothing half-written was kept; a study or sweep resumes when you run "
                                  "the same command again"), file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
