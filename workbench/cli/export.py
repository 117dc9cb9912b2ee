"""``workbench export PROBLEM --method M --out DIR``: a compiled solve as standalone C."""
from __future__ import annotations

import argparse


def run(args: argparse.Namespace) -> int:
    from workbench.api import export

    from workbench.api import check_output_folder

    out = check_output_folder(args.out, "--out", overwrite=args.overwrite).absolute()  # before the problem file loads
    result = export(args.problem, args.method, out, scenario=args.scenario, steps=args.steps, name=args.name,
                    build=not args.no_build, repeats=args.repeats, overwrite=args.overwrite)
    print(result.text())
    return 0 if result.matches or not result.built else 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "export", help="export a compiled solve as standalone C (header, example main, Makefile), checked against Python",
        description="Writes DIR/<name>.h (one entry point <name>_solve, sizes, work-space macros, the input layout), "
                    "the generated solver with a static work space, main.c, a Makefile, instances.csv (the "
                    "scenario's replayed instances) and python_solutions.csv; builds DIR/<name>_example, runs it and "
                    "compares every control, status and iteration count with the Python solve; prints the C time "
                    "per solve beside the Python-side time. Exit code 1 if the C solutions differ.")
    p.add_argument("problem", help="built-in problem name (workbench list) or path to a problem .py file")
    p.add_argument("--scenario", default=None, help="scenario name (default: the problem's default)")
    p.add_argument("--method", required=True, metavar="M",
                   help="the method to export, e.g. embedded/riccati-newton (its solve must be one CasADi Function)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the C sources and the instance files")
    p.add_argument("--steps", type=int, default=None, metavar="N",
                   help="receding-horizon instances to record (default: the scenario's)")
    p.add_argument("--name", default=None, help="C prefix of every exported symbol (default: PROBLEM_SOLVER)")
    p.add_argument("--repeats", type=int, default=1, metavar="R", help="timed C solves per instance (default 1)")
    p.add_argument("--no-build", action="store_true", help="write the folder only (no make, no check)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing, non-empty folder DIR whole "
                   "(without it such a folder is refused)")
    p.set_defaults(func=run)
