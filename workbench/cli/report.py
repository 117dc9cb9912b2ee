"""``workbench report FOLDER``: regenerate the Markdown and HTML report of a saved folder."""
from __future__ import annotations

import argparse
from pathlib import Path


def run(args: argparse.Namespace) -> int:
    from workbench.api import render_report

    path = render_report(args.folder)
    print(f"md   report: {path}")
    html = path.with_suffix(".html")
    if html.is_file():
        print(f"html report: {html}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("report", help="regenerate the report of a saved results folder from disk")
    p.add_argument("folder", type=Path, help="a results folder (compare, simulate, study or sweep)")
    p.set_defaults(func=run)
