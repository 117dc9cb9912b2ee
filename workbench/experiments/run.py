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
from workbench.experiments.budget import check_resources, estimate_options
from workbench.experiments.folders import claim_folder
from workbench.experiments.result import ExperimentResult

__all__ = ["run_named_experiment", "run_named_study"]


def run_named_experiment(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                         figures: bool = True, typed: Options | None = None, overwrite: bool = False,
                         force: bool = False, **options: Any) -> ExperimentResult:
    """See :func:`workbench.run_experiment`; ``typed``: the options as one checked instance
    (then ``options`` must be empty); ``figures=False``: the result draws no figures (in memory
    or in its folder)."""
    experiment = find_experiment(name)
    opts = typed if typed is not None else experiment.options.create(options)
    check_resources(estimate_options(opts, f"experiment {experiment.name!r}"), force)
    if out is None:
        result = experiment.run(opts, RunContext(progress=bool(progress)))
        if not figures:
            result.draw = ()
        return result
    owner = ("experiment", experiment.name) if experiment.resumes else None
    with claim_folder(out, overwrite=overwrite, owner=owner) as folder:
        result = experiment.run(opts, RunContext(progress=bool(progress), workdir=folder if owner else None))
        if not figures:
            result.draw = ()
        result.save(folder, overwrite=overwrite, owner=owner)
    return result


def run_named_study(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
                    typed: Options | None = None, overwrite: bool = False, force: bool = False,
                    **options: Any) -> StudyResult:
    """See :func:`workbench.run_study`; ``typed`` as for :func:`run_named_experiment`. The study
    owns its folder: rerun with the same folder, it resumes; a folder of another run is refused
    unless ``overwrite`` (which replaces it whole)."""
    from workbench.experiments.grid.study import build_cases, estimate_study, find_study, run_study as run_grid

    study = find_study(name)
    opts = typed if typed is not None else study.options.create(options)
    check_resources(estimate_study(study, opts), force)
    build_cases(study, list(opts.methods or study.methods), list(opts.conditions or study.conditions),
                opts.seeds or study.seeds, study.case_options(opts))  # every name checked before the folder is made
    target = out if out is not None else Path("results") / f"study-{study.name}"
    with claim_folder(target, overwrite=overwrite, owner=("study", study.name)) as folder:
        summary = run_grid(study, folder, methods=opts.methods, conditions=opts.conditions, seeds=opts.seeds,
                           workers=opts.workers, options=study.case_options(opts), fresh=opts.fresh,
                           progress=progress, scheduler=opts.scheduler)
        from workbench.report import renderers
        renderers.render_kind(folder, "study")  # the report, its figures drawn from runs/
    return StudyResult.of(study.name, opts, folder, summary)
