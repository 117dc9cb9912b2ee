"""What every sub-command shares: output places resolved and checked before a run (before a
problem file is even loaded), the end-of-run lines, ``--json -`` for stdout."""
from __future__ import annotations

import argparse
import os
import re
import sys
from datetime import datetime
from pathlib import Path
from typing import Any

from workbench import Result
from workbench.api import check_output_folder, check_json_file, write_json

__all__ = ["add_output_arguments", "add_run_arguments", "check_paths", "check_json_path", "json_target", "default_out",
           "finish", "emit_json", "human"]


_ROLE = re.compile(r":(?:mod|class|func|data|attr|meth):`~?([^`]+)`")
STDOUT = "-"


def plain(doc: str | None) -> str:
    """A docstring as terminal text: ``code`` and :role:`name` markup dropped (help is read, not rendered)."""
    return _ROLE.sub(r"\1", (doc or "").replace("``", "")).strip()


def json_target(text: str) -> "Path | str":
    """The value of ``--json``: ``-`` (standard output) or a file path."""
    if text == STDOUT:
        return STDOUT
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; give a file name such as out.json, or - for standard output")
    return Path(text)


def add_json_argument(group: Any, help_text: str = "also write the summary JSON here (- : standard output, "
                                                  "the human lines then go to stderr)") -> None:
    group.add_argument("--json", type=json_target, default=None, metavar="PATH", help=help_text)


def add_run_arguments(group: Any, what: str = "run") -> None:
    """--overwrite and --force: replace a results folder whole, run past the size limits."""
    group.add_argument("--overwrite", action="store_true",
                       help=f"replace an existing results folder whole (without it a folder that holds another {what}'s "
                            "files is refused)")
    group.add_argument("--force", action="store_true",
                       help="run even where the sizes exceed what this machine holds (memory, a day of computing)")


def add_output_arguments(parser: argparse.ArgumentParser, what: str = "run", report: bool = True) -> None:
    g = parser.add_argument_group("output")
    add_json_argument(g)
    g.add_argument("--print-json", action="store_true", help="print the whole summary JSON at the end")
    g.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help=f"folder for the {what}'s results (default: results/NAME-TIME); refused if it holds files, "
                        "unless --overwrite")
    if report:
        g.add_argument("--no-report", action="store_true", help="write no results folder (the summary only)")
    add_run_arguments(g, what)
    g.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true", help="no progress bars")


def default_out(name: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    name = Path(name).stem if name.endswith(".py") else name
    return Path("results") / f"{name.replace('/', '_').replace(os.sep, '_')}-{stamp}"


def check_json_path(path: "Path | str | None") -> "Path | str | None":
    """``--json``'s file made absolute and checked (its folder exists and is writable), or ``-``."""
    if path is None or path == STDOUT:
        return path
    path = check_json_file(Path(path), "--json")
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"--json: {str(path)!r} is not writable")
    return path.absolute()


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def check_paths(args: argparse.Namespace, name: str | None = None, owner: tuple[str, str] | None = None) -> Path | None:
    """--json and --out resolved (absolute: nothing the run does moves them) and checked before
    anything runs or any problem file is loaded — a run is never lost to a bad path, and --json
    never lands among the folder's own files. Sets ``args.json`` / ``args.out``; returns the
    results folder (``name``: the default one's name; None: --no-report or no folder)."""
    out, json_path = getattr(args, "out", None), getattr(args, "json", None)
    if getattr(args, "no_report", False):
        if out is not None:
            raise ValueError("--out, --no-report: choose one (--no-report writes no results folder)")
        args.json = check_json_path(json_path)
        return None
    if out is None and name is not None:
        out = default_out(name)
    if out is None:
        args.json = check_json_path(json_path)
        return None
    folder = Path(out).absolute()
    if isinstance(json_path, Path) and _inside(json_path.absolute(), folder):
        raise ValueError(f"--json: {str(json_path)!r} is inside the results folder {str(out)!r}, which has its "
                         "own summary.json; write it outside the folder (or use - for standard output)")
    check_output_folder(out, "--out", overwrite=getattr(args, "overwrite", False), owner=owner)
    args.json = check_json_path(json_path)
    args.out = folder
    return folder


def human(args: argparse.Namespace):
    """Where the human lines go: stdout, or stderr when the JSON goes to stdout (``--json -``)."""
    return sys.stderr if getattr(args, "json", None) == STDOUT else sys.stdout


def emit_json(args: argparse.Namespace, result: Result, label: str = "json:       ") -> None:
    """Write the result's summary where ``--json`` says: a file (atomically), or stdout for ``-``."""
    if args.json is None:
        return
    if args.json == STDOUT:
        sys.stdout.write(result.json(ensure_ascii=False))
        sys.stdout.flush()
        return
    write_json(args.json, result.summary)
    print(f"{label} {args.json}", file=human(args))


def finish(result: Result, args: argparse.Namespace, name: str, saved: Path | None = None) -> int:
    """Print the compact summary and where everything is (``saved``: the results folder the run
    wrote, None: none), then write the JSON where ``--json`` says."""
    out = human(args)
    folder = saved
    print(result.text(), file=out)
    if getattr(args, "print_json", False):
        print(result.json(ensure_ascii=False), end="", file=out)
    if folder is not None:
        for file in ("report.html", "report.md"):
            if (folder / file).is_file():
                print(f"{file.split('.')[1]:4s} report: {folder / file}", file=out)
        print(f"data:        {folder}/ (summary.json, config.json" + (", logs" if any(folder.glob("*.nc")) else "")
              + ")", file=out)
    emit_json(args, result)
    return 0
