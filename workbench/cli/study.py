"""``workbench study NAME``: run (or resume) a grid study — methods × conditions × seeds.

    workbench study vdp-filters-vs-ukf --json out.json
    workbench study vdp-filters-vs-ukf --seeds 5 --workers 2 --methods fpi-2,ukf-thesis-2z

Finished runs are stored one file each under OUT/runs (default results/study-NAME), so an
interrupted study resumes where it stopped; --fresh recomputes everything.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from workbench.cli.common import check_json_path, plain
from workbench.cli.options import HelpFormatter, add_options, options_from_namespace


def run(args: argparse.Namespace) -> int:
    from workbench.api import list_studies, run_study, write_json

    check_json_path(args.json)
    study = list_studies()[args.study]  # argparse chose among these names
    options = options_from_namespace(study.options, args)
    result = run_study(study.name, options, out=args.out, progress=not args.quiet)
    print(result.text())
    print(f"html report: {result.folder / 'report.html'}")
    print(f"md   report: {result.folder / 'report.md'} (the tables alone: study.md)")
    print(f"data:        {result.folder}/ (study.json, runs/)")
    if args.json:
        write_json(args.json, result.summary)
        print(f"json:        {args.json}")
    return 0


def register(subparsers) -> None:
    from workbench.api import list_studies

    p = subparsers.add_parser("study", help="grid study: methods × conditions × seeds in parallel (resumable)",
                              description=plain(__doc__), formatter_class=HelpFormatter)
    names = p.add_subparsers(dest="study", metavar="NAME", required=True)
    for name, study in list_studies().items():
        sub = names.add_parser(name, help=study.description.split(":")[0], description=study.description,
                               formatter_class=HelpFormatter)
        add_options(sub, study.options, "study options")
        g = sub.add_argument_group("output")
        g.add_argument("--json", type=Path, default=None, metavar="PATH", help="also write the summary JSON here")
        g.add_argument("--out", type=Path, default=None, metavar="DIR", help="study folder (default results/study-NAME)")
        g.add_argument("--quiet", action="store_true", help="no progress bar")
        sub.set_defaults(func=run)
