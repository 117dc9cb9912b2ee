"""``workbench benchmark [COLLECTION] [--problems FILE...] [--methods …] [--size tiny|quick|full]
[--json PATH] [--out DIR]``: every applicable method on every problem of a collection, with
performance profiles, solved counts, shifted geometric means and speed ratios with intervals."""
from __future__ import annotations

import argparse
from pathlib import Path

from workbench.cli.common import add_json_argument, check_paths, emit_json, human


def run(args: argparse.Namespace) -> int:
    from workbench.api import benchmark

    if args.out is None:
        args.out = Path("results") / f"benchmark-{args.collection}-{args.size}"
    out = check_paths(args, owner=("benchmark", args.collection))  # the benchmark's own folder resumes
    if args.serial and (args.workers not in (None, 1) or args.scheduler):
        raise ValueError("--serial: runs in this process; give no --workers above 1 and no --scheduler with it")
    workers = 1 if args.serial else args.workers
    if workers is None and not (args.scheduler or args.executor):
        workers = 1  # the default: one problem at a time, in this process
    result = benchmark(args.collection, args.problems or (), args.methods, args.size, out=out, jit=args.jit,
                       workers=workers,
                       scheduler=args.scheduler, executor=args.executor, progress=not args.quiet,
                       report=not args.no_render, overwrite=args.overwrite)
    where = human(args)
    print(result.text(), file=where)
    folder = result.folder
    for file in ("report.html", "report.md"):
        if (folder / file).is_file():
            print(f"{file.split('.')[1]:4s} report: {folder / file}", file=where)
    print(f"data:        {folder}/ (benchmark.json, records.csv, runs/)", file=where)
    emit_json(args, result)
    for e in result.summary.get("errors", []):
        print(f"error: {e['problem']}: {e['error']} (runs/ holds its traceback; it reruns next time)", file=where)
    return 1 if result.summary.get("errors") else 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "benchmark", help="every method on every problem of a collection: performance profiles, honest ratios",
        description="Every applicable formulation × solver on every problem of a collection, on the same replayed "
                    "instances, under a stated timing protocol (warm-ups excluded, methods interleaved round by round, "
                    "load and a noise estimate recorded); writes per (problem, method) rows, performance profiles "
                    "(Dolan & Moré) of solve time, iterations and build time, solved counts, shifted geometric means "
                    "and speed ratios with bootstrap 95 %% intervals. Resumable: run the same command again after an "
                    "interruption.")
    p.add_argument("collection", nargs="?", default="standard",
                   help="problem collection (default: standard; 'none': only the --problems files)")
    p.add_argument("--problems", nargs="+", type=Path, default=None, metavar="FILE",
                   help="problem files (.py defining PROBLEM) that join the run at their default scenario")
    p.add_argument("--methods", default=None, metavar="A,B,…",
                   help="comma-separated methods (formulation/solver, or a bare formulation or solver name); "
                        "default: every non-peer pair, each tried on every problem")
    p.add_argument("--size", choices=("tiny", "quick", "full"), default="quick",
                   help="tiny: 3 problems, 3 instances, no JIT (the tests'); quick: ≤ 10 instances, 3 rounds "
                        "(≤ 10 min on 2 cores with a warm compile cache); full: every instance, 5 rounds (default: quick)")
    p.add_argument("--jit", action=argparse.BooleanOptionalAction, default=None,
                   help="JIT-compile every method's functions (default: the size's — on, off for tiny)")
    g = p.add_argument_group("execution (the grid runner)")
    g.add_argument("--workers", type=int, default=None,
                   help="local worker processes, one problem each (default 1: in this process, so no two problems "
                        "are timed at once)")
    g.add_argument("--scheduler", default=None, help="address of a dask scheduler, e.g. tcp://HOST:8786")
    g.add_argument("--executor", choices=("serial", "processes", "dask"), default=None,
                   help="how the problems are run (default: serial for one worker, processes for more, dask with "
                        "--scheduler)")
    g.add_argument("--serial", action="store_true", help="in this process (the default)")
    o = p.add_argument_group("output")
    add_json_argument(o, "also write benchmark.json here (- : standard output, the human lines then go to stderr)")
    o.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="the benchmark's folder (default: results/benchmark-COLLECTION-SIZE; a rerun resumes there)")
    o.add_argument("--no-report", dest="no_render", action="store_true",
                   help="write the data only, no report.md/report.html (the folder is written all the same)")
    o.add_argument("--overwrite", action="store_true", help="replace a results folder of another run whole (a "
                   "folder of the same collection's benchmark is resumed, not replaced)")
    o.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
