"""``workbench compare PROBLEM``: every formulation × solver head to head on one scenario."""
from __future__ import annotations

import argparse
import time

from workbench.cli.common import add_output_arguments, check_paths, finish, human


def run(args: argparse.Namespace) -> int:
    from workbench.api import compare

    out = check_paths(args, f"compare-{args.problem}")  # before the problem file is loaded
    t0 = time.perf_counter()
    result = compare(args.problem, scenario=args.scenario, methods=args.methods, steps=args.steps,
                     jit="auto" if args.jit is None else args.jit, progress=not args.quiet, c_timing=args.c_timing,
                     cache_dir=args.cache_dir, out=out, overwrite=args.overwrite, force=args.force)
    finish(result, args, "compare", saved=out)
    print(f"wall time {time.perf_counter() - t0:.1f} s", file=human(args))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="head-to-head comparison of formulations × solvers on one problem",
                              description="Every applicable formulation × solver pair of a problem solves the same "
                                          "replayed receding-horizon instances; prints the ranking and writes a "
                                          "report folder.")
    p.add_argument("problem", help="built-in problem name (workbench list) or path to a problem .py file")
    p.add_argument("--scenario", default=None, help="scenario name (default: the problem's default)")
    p.add_argument("--methods", default=None, metavar="A,B,…",
                   help="comma-separated subset, e.g. embedded/gradient-newton,constrained/ipopt")
    p.add_argument("--steps", type=int, default=None, metavar="N",
                   help="receding-horizon steps to replay (default: the scenario's, 50)")
    p.add_argument("--jit", action=argparse.BooleanOptionalAction, default=None,
                   help="--jit: JIT-compile every method's CasADi functions where a C compiler exists; --no-jit: none "
                        "(default: auto — compile a method only where its solves pay for the compile time)")
    p.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="the persistent compile cache (default: $WORKBENCH_CACHE or ~/.cache/ocp-workbench)")
    p.add_argument("--c-timing", action="store_true",
                   help="also export every exportable method as standalone C and report its time per solve measured "
                        "in C (a t_C column; needs a C compiler and make)")
    add_output_arguments(p, "comparison")
    p.set_defaults(func=run)
