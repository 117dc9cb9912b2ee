"""``workbench study NAME``: run (or resume) a grid study — methods × conditions × seeds.

    workbench study vdp-filters-vs-ukf --json out.json
    workbench study vdp-filters-vs-ukf --seeds 5 --workers 2 --methods fpi-2,ukf-thesis-2z

Finished runs are stored one file each under OUT/runs (default results/study-NAME), so an
interrupted study resumes where it stopped; --fresh recomputes everything.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from workbench.cli.common import add_json_argument, add_run_arguments, check_paths, emit_json, human, plain
from workbench.cli.options import HelpFormatter, add_options, options_from_namespace


def run(args: argparse.Namespace) -> int:
    from workbench.api import list_studies, run_study

    study = list_studies()[args.study]  # argparse chose among these names
    if args.out is None:
        args.out = Path("results") / f"study-{study.name}"
    out = check_paths(args, owner=("study", study.name))  # the study's own folder resumes
    options = options_from_namespace(study.options, args)
    result = run_study(study.name, options, out=out, progress=not args.quiet, overwrite=args.overwrite,
                       force=args.force)
    where = human(args)
    print(result.text(), file=where)
    print(f"html report: {result.folder / 'report.html'}", file=where)
    print(f"md   report: {result.folder / 'report.md'} (the tables alone: study.md)", file=where)
    print(f"data:        {result.folder}/ (study.json, runs/)", file=where)
    emit_json(args, result)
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
        add_json_argument(g)
        g.add_argument("--out", type=Path, default=None, metavar="DIR",
                       help="study folder (default results/study-NAME); the same study resumes in it, a folder of "
                            "another run is refused unless --overwrite")
        add_run_arguments(g, "run")
        g.add_argument("--quiet", action="store_true", help="no progress bar")
        sub.set_defaults(func=run)
