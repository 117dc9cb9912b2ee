"""``workbench study NAME``: run (or resume) a grid study defined by a problem module's ``STUDIES``.

    workbench study vdp-filters-vs-ukf --json out.json
    workbench study vdp-filters-vs-ukf --seeds 5 --workers 2 --methods fpi-2,ukf-thesis-2z
    workbench study list

Finished runs are stored one file each under ``OUT/runs`` (default ``results/study-NAME``), so an
interrupted study resumes where it stopped; ``--fresh`` recomputes everything.
"""
from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["register"]


def _split(text: str | None) -> list[str] | None:
    return [t.strip() for t in text.split(",") if t.strip()] if text else None


def cmd_study(args: argparse.Namespace) -> int:
    from workbench.core.io import atomic_write_json
    from workbench.experiments.study import all_studies, find_study, run_study

    if args.name == "list":
        for name, study in sorted(all_studies().items()):
            print(f"{name}: {study.description}\n  methods: {', '.join(study.methods)}\n"
                  f"  conditions: {', '.join(study.conditions)}; seeds {study.seeds}")
        return 0
    study = find_study(args.name)
    parser = argparse.ArgumentParser(prog=f"workbench study {study.name}", description=study.description)
    parser.add_argument("--json", type=Path, default=None, help="write the summary JSON here as well")
    parser.add_argument("--out", type=Path, default=None, help="study folder (default results/study-NAME)")
    parser.add_argument("--methods", default=None, help=f"comma-separated subset (default: {','.join(study.methods)})")
    parser.add_argument("--conditions", default=None,
                        help=f"comma- (or ';'-) separated subset of: {'; '.join(study.conditions)}")
    parser.add_argument("--seeds", type=int, default=study.seeds, help="seeds per noisy condition (0, 1, …)")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all local cores)")
    parser.add_argument("--fresh", action="store_true", help="recompute runs already stored in OUT/runs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    study.add_arguments(parser)
    sub = parser.parse_args(args.rest)
    if sub.seeds < 1:
        raise ValueError(f"seeds: must be ≥ 1, got {sub.seeds}")
    if sub.workers is not None and sub.workers < 1:
        raise ValueError(f"workers: must be ≥ 1, got {sub.workers}")
    conditions = [c.strip() for c in sub.conditions.split(";")] if sub.conditions and ";" in sub.conditions \
        else _split(sub.conditions)
    out = sub.out or Path("results") / f"study-{study.name}"
    summary = run_study(study, out, methods=_split(sub.methods), conditions=conditions, seeds=sub.seeds,
                        workers=sub.workers, options=study.case_options(sub), fresh=sub.fresh,
                        progress=not sub.quiet)
    print((Path(out) / "study.md").read_text())
    if sub.json:
        atomic_write_json(sub.json, summary)
        print(f"json: {sub.json}")
    print(f"results: {out} ({summary['computed']} computed, {summary['reused']} reused, "
          f"{summary['wall_time_s']:.1f} s)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("study", help="grid study: methods × conditions × seeds in parallel (resumable)",
                              add_help=False)
    p.add_argument("name", help="study name, or 'list'")
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p.set_defaults(func=cmd_study)
