"""``workbench reproduce [--size quick|full] [--only NAME] --json PATH``: every claim the thesis
makes about its experiments, what the workbench measures, and whether the claim holds."""
from __future__ import annotations

import argparse
import time

from workbench.cli.common import add_output_arguments, check_paths, finish, human, plain


def run(args: argparse.Namespace) -> int:
    from workbench.api import reproduce

    out = check_paths(args, f"reproduce-{args.size}")
    t0 = time.perf_counter()
    only = [n.strip() for n in args.only.split(",")] if args.only is not None else None
    result = reproduce(args.size, only, progress=not args.quiet, out=out, overwrite=args.overwrite)
    finish(result, args, "reproduce", saved=out)
    print(f"wall time {time.perf_counter() - t0:.0f} s", file=human(args))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("reproduce", help="the thesis' claims against what the workbench measures",
                              description=plain(__doc__))
    p.add_argument("--size", choices=("tiny", "quick", "full"), default="quick",
                   help="quick: shortened runs (≤ 10 min on 2 cores); full: the thesis' setups; tiny: a smoke run")
    p.add_argument("--only", default=None, metavar="NAME,…", help="only these experiments (comma-separated)")
    add_output_arguments(p, "reproduction")
    p.set_defaults(func=run)
