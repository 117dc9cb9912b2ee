"""Named runs by name: an experiment or a study, its options checked, its result saved — the
body of :func:`workbench.run_experiment` / :func:`workbench.run_study`, shared with the grid
runner (sweeps of experiments) and ``workbench reproduce`` (so neither reaches up to the API)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from workbench.experiments.experiment import RunContext
from workbench.experiments.problems import find_experiment
from workbench.experiments.result import ExperimentResult, Result, check_output_folder

__all__ = ["run_named_experiment", "run_named_study"]


def run_named_experiment(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                         figures: bool = True, **options: Any) -> ExperimentResult:
    """See :func:`workbench.run_experiment`."""
    experiment = find_experiment(name)
    opts = experiment.options.create(options)
    folder = check_output_folder(out) if out is not None else None
    result = experiment.run(opts, RunContext(progress=bool(progress), figures=bool(figures),
                                             workdir=Path(folder) if folder is not None else None))
    if folder is not None:
        result.save(folder)
    return result


def run_named_study(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                    **options: Any) -> Result:
    """See :func:`workbench.run_study`."""
    from workbench.experiments.grid.study import find_study, run_study as run_grid

    study = find_study(name)
    opts = study.options.create(options)
    folder = check_output_folder(out if out is not None else Path("results") / f"study-{study.name}")
    summary = run_grid(study, folder, methods=opts.methods, conditions=opts.conditions, seeds=opts.seeds,
                       workers=opts.workers, options=study.case_options(opts), fresh=opts.fresh, progress=progress,
                       scheduler=opts.scheduler)
    lines = [f"study {study.name}: {summary['computed']} runs computed, {summary['reused']} reused, "
             f"{summary['wall_time_s']:.1f} s, in {folder}"]
    for v in summary.get("verdicts", []):
        state = "holds" if v["holds"] else ("n/a" if v["holds"] is None else "FAILS")
        extra = f", {v['ukf']}" if v.get("ukf") else ""
        lines.append(f"  [{state}] {v['claim']} (error on {v['error_on']}{extra})")
    return Result("study", summary, {"study": study.name, "options": opts.to_dict()}, lines=lines[:15])
