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


class _Once:
    """Mixed into every optional action: an option given twice is an error, never a silent
    "the last one wins" (``--methods A --methods B`` would drop A)."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault("_given_options", {})
        if self.dest in given:
            first = given[self.dest]
            again = "given twice" if first == option_string else f"given twice (also as {first})"
            parser.error(f"{option_string}: {again}; give it once"
                         + (" with a comma-separated list" if isinstance(values, str) and "," not in values
                            and self.metavar and "," in str(self.metavar) else ""))
        given[self.dest] = option_string
        super().__call__(parser, namespace, values, option_string)


_ONCE: dict[type, type] = {}


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the usage is one ``--help`` away), an option given twice
    refused, and an empty value (``--scenario ""``) refused like a missing one."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args=None, namespace=None):
        for action in self._actions:  # the actions of argument groups too (they share this list)
            cls = type(action)
            if action.option_strings and not issubclass(cls, (_Once, argparse._HelpAction, argparse._VersionAction)):
                if cls not in _ONCE:
                    _ONCE[cls] = type(cls.__name__, (_Once, cls), {})
                action.__class__ = _ONCE[cls]
        return super().parse_known_args(args, namespace)

    def _get_values(self, action, arg_strings):
        if not isinstance(action, argparse._SubParsersAction):
            for text in arg_strings:
                if isinstance(text, str) and not text.strip():
                    name = "/".join(action.option_strings) or action.dest
                    self.error(f"{name}: an empty value; give a value, or leave the {'option' if action.option_strings else 'argument'} out"
                               if action.option_strings else f"{name}: an empty value")
        return super()._get_values(action, arg_strings)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="workbench", description=DESCRIPTION, formatter_class=HelpFormatter)
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.register(subs)
    return parser


class _QuietInterrupts:
    """sys.stderr without CasADi's warning that it caught a KeyboardInterrupt inside a solver
    (``CasADi - … WARNING("KeyboardInterruptException") …``, written in pieces): the interrupt
    is re-raised (:mod:`workbench.core.boundary.interrupt`) and reported in one line. A CasADi message is
    held until its line is complete; everything else passes at once."""

    def __init__(self, stream) -> None:
        self._stream, self._held = stream, ""

    def write(self, text: str) -> int:
        if not self._held and not text.startswith("CasADi - "):
            return self._stream.write(text)
        self._held += text
        if "\n" in self._held or len(self._held) > 4096:
            line, self._held = self._held, ""
            if "KeyboardInterruptException" not in line:
                self._stream.write(line)
        return len(text)

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    stderr, sys.stderr = sys.stderr, _QuietInterrupts(sys.stderr)
    try:
        try:
            parser = build_parser()
            args = parser.parse_args(argv)
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
            return int(exc.code or 0) if isinstance(exc.code, int) else 2
        return int(args.func(args) or 0)  # every run of the API is interruptible itself
    except ValueError as exc:
        print(f"error: {exc}", file=stderr)
        return 2
    except SystemExit as exc:  # sys.exit from a user's problem file or function: not the command's own exit
        if exc.code == 130:  # pragma: no cover - a nested main's interruption
            return 130
        print(f"error: the run called sys.exit({exc.code!r}) (a problem file or one of its functions); nothing "
              "was saved", file=stderr)
        return 2
    except KeyboardInterrupt as exc:  # a grid's GridInterrupted carries its own line: what is stored, how to resume
        text = str(exc) or ("interrupted: nothing half-written was kept; a study or sweep resumes when you run the "
                            "same command again")
        print(("\n" if stderr.isatty() else "") + text, file=stderr)
        return 130
    finally:
        sys.stderr = stderr


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
