"""``workbench sweep FILE.toml [--scheduler ADDRESS] [--workers N] [--serial] [--executor NAME] [--dry-run]``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def run(args: argparse.Namespace) -> int:
    from workbench.api import check_output_folder, plan_sweep, run_sweep

    if args.out is not None:  # resolved before anything is read: nothing the run does moves it
        args.out = args.out.absolute()
    plan = plan_sweep(args.file, out=args.out, problem_files=args.problem_file or ())
    spec, out = plan.spec, plan.folder.absolute()
    if not args.dry_run:
        check_output_folder(out, "--out", overwrite=args.overwrite, owner=("sweep", spec.name))
    if args.dry_run:
        runs = plan.runs()
        print(f"sweep {spec.name} ({spec.kind}): {len(runs)} runs, {sum(done for _, _, done in runs)} already in {out}")
        for rid, run_, done in runs:
            print(f"  [{'done' if done else 'todo'}] {rid} " + " ".join(f"{k}={v}" for k, v in run_.items()
                                                                       if k != "kind" and v is not None))
        return 0
    res = run_sweep(spec, out=out, scheduler=args.scheduler, workers=args.workers, serial=args.serial,
                    progress=not args.quiet, retry_failed=args.retry_failed, executor=args.executor,
                    problem_files=args.problem_file or (), overwrite=args.overwrite, force=args.force)
    if res.interrupted:  # one line on stderr, as every interruption
        print(("\n" if sys.stderr.isatty() else "") + f"interrupted: {res.skipped + res.computed} of {res.total} runs are "
              f"stored in {res.folder / 'runs'}; run the same command again to resume (finished runs are not "
              "recomputed)", file=sys.stderr)
        return 130
    print(res.text())
    print(f"data:        {res.folder}/  (load with workbench.load_sweep)")
    if (res.folder / "report.html").is_file():
        print(f"html report: {res.folder / 'report.html'}")
    if res.errors:
        print(f"{res.errors} run(s) raised: see 'error' in load_sweep(...) or runs/<id>.json; "
              "--retry-failed reruns them")
    return 0 if res.lost == 0 and res.errors == 0 else 1


def _files(text: str) -> tuple[str, ...]:
    items = tuple(t.strip() for t in text.split(","))
    if not all(items):
        raise argparse.ArgumentTypeError(f"expected comma-separated paths of problem files, got {text!r}")
    return items


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="a grid of runs on local processes or Dask, resumable")
    p.add_argument("file", type=Path, help="sweep file (TOML), e.g. sweeps/furuta-horizon.toml")
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler, e.g. tcp://HOST:8786 "
                   "(more than one machine)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count; 1: in this "
                   "process)")
    p.add_argument("--serial", action="store_true", help="run in this process")
    p.add_argument("--executor", choices=("serial", "processes", "dask"), default=None,
                   help="how the runs are executed (default: dask with --scheduler, else processes; dask without "
                   "--scheduler starts a LocalCluster)")
    p.add_argument("--dry-run", action="store_true", help="list the runs (and which are done) without running")
    p.add_argument("--out", type=Path, default=None, help="results folder (default: [sweep] out or results/sweep-NAME)")
    p.add_argument("--retry-failed", action="store_true", help="rerun runs stored with status 'error'")
    p.add_argument("--problem-file", default=None, type=_files, metavar="PATH,…",
                   help="problem files (comma-separated .py paths) the sweep file may name, by path or by their "
                        "problem's name; a sweep file alone names registered problems only")
    p.add_argument("--overwrite", action="store_true", help="replace a results folder of another run whole (a "
                   "folder of the same sweep is resumed, not replaced)")
    p.add_argument("--force", action="store_true", help="run even where the sizes exceed what this machine holds")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
