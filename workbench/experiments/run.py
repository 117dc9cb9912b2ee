"""Named runs by name: an experiment or a study, its options checked, its result saved — the
body of :func:`workbench.run_experiment` / :func:`workbench.run_study`, shared with the grid
runner (sweeps of experiments) and ``workbench reproduce`` (so neither reaches up to the API)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from workbench.experiments.experiment import RunContext
from workbench.experiments.problems import find_experiment
from workbench.experiments.grid.results import StudyResult
from workbench.experiments.options import Options
from workbench.experiments.result import ExperimentResult, check_output_folder

__all__ = ["run_named_experiment", "run_named_study"]


def run_named_experiment(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                         figures: bool = True, typed: Options | None = None, **options: Any) -> ExperimentResult:
    """See :func:`workbench.run_experiment`; ``typed``: the options as one checked instance
    (then ``options`` must be empty); ``figures=False``: the result draws no figures (in memory
    or in its folder)."""
    experiment = find_experiment(name)
    opts = typed if typed is not None else experiment.options.create(options)
    folder = check_output_folder(out) if out is not None else None
    result = experiment.run(opts, RunContext(progress=bool(progress),
                                             workdir=Path(folder) if folder is not None else None))
    if not figures:
        result.draw = ()
    if folder is not None:
        result.save(folder)
    return result


def run_named_study(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                    typed: Options | None = None, **options: Any) -> StudyResult:
    """See :func:`workbench.run_study`; ``typed`` as for :func:`run_named_experiment`."""
    from workbench.experiments.grid.study import find_study, run_study as run_grid

    study = find_study(name)
    opts = typed if typed is not None else study.options.create(options)
    folder = check_output_folder(out if out is not None else Path("results") / f"study-{study.name}")
    summary = run_grid(study, folder, methods=opts.methods, conditions=opts.conditions, seeds=opts.seeds,
                       workers=opts.workers, options=study.case_options(opts), fresh=opts.fresh, progress=progress,
                       scheduler=opts.scheduler)
    from workbench.report import renderers
    renderers.render_kind(folder, "study")  # the report, its figures drawn from runs/
    return StudyResult.of(study.name, opts, folder, summary)
