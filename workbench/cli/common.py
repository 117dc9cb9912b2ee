"""What every sub-command shares: output paths checked before a run, the end-of-run lines."""
from __future__ import annotations

import argparse
import os
import re
from datetime import datetime
from pathlib import Path

from workbench import Result
from workbench.api import check_output_folder, write_json

__all__ = ["add_output_arguments", "check_paths", "default_out", "finish"]


_ROLE = re.compile(r":(?:mod|class|func|data|attr|meth):`~?([^`]+)`")


def plain(doc: str | None) -> str:
    """A docstring as terminal text: ``code`` and :role:`name` markup dropped (help is read, not rendered)."""
    return _ROLE.sub(r"\1", (doc or "").replace("``", "")).strip()


def add_output_arguments(parser: argparse.ArgumentParser, what: str = "run", report: bool = True) -> None:
    g = parser.add_argument_group("output")
    g.add_argument("--json", type=Path, default=None, metavar="PATH", help="also write the summary JSON here")
    g.add_argument("--print-json", action="store_true", help="print the whole summary JSON at the end")
    g.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help=f"folder for the {what}'s results (default: results/NAME-TIME)")
    if report:
        g.add_argument("--no-report", action="store_true", help="write no results folder (the summary only)")
    g.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true", help="no progress bars")


def default_out(name: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("results") / f"{name.replace('/', '_').removesuffix('.py')}-{stamp}"


def check_json_path(path: Path | None) -> None:
    if path is None:
        return
    if str(path) == "" or path.is_dir():
        raise ValueError(f"--json: {str(path)!r} is a folder; give a file name such as out.json")
    parent = path.absolute().parent
    if not parent.is_dir():
        raise ValueError(f"--json: the folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"--json: the folder {str(parent)!r} is not writable")


def check_paths(args: argparse.Namespace) -> None:
    """--json and --out are checked before anything runs (a run is never lost to a bad path)."""
    check_json_path(getattr(args, "json", None))
    if getattr(args, "out", None) is not None:
        check_output_folder(args.out, "--out")


def finish(result: Result, args: argparse.Namespace, name: str, saved: Path | None = None) -> int:
    """Save (unless --no-report, or already ``saved`` there by the run), then print the compact
    summary and where everything is."""
    folder = saved
    if folder is None and not getattr(args, "no_report", False):
        folder = result.save(args.out or default_out(name))
    print(result.text())
    if getattr(args, "print_json", False):
        print(result.json(ensure_ascii=False), end="")
    if folder is not None:
        for file in ("report.html", "report.md"):
            if (folder / file).is_file():
                print(f"{file.split('.')[1]:4s} report: {folder / file}")
        print(f"data:        {folder}/ (summary.json, config.json" + (", logs" if any(folder.glob("*.nc")) else "")
              + ")")
    if args.json is not None:
        write_json(args.json, result.summary)
        print(f"json:        {args.json}")
    return 0
