"""The API's grid-runner entry points (exported by :mod:`workbench.api`): studies, sweeps and the
solver benchmark — resumable runs that own their folder and store every finished run at once."""
from __future__ import annotations

import os
from typing import Any, Sequence

from workbench.api.arguments import flag, method_names, results_folder, path_argument, problem_file_paths, typed_options
from workbench.core.boundary.interrupt import interruptible
from workbench.experiments.options import Options
from workbench.experiments.result import Result

__all__ = ["run_study", "run_sweep", "plan_sweep", "load_sweep", "list_collections", "benchmark"]


@interruptible
def run_study(name: str, options: Options | None = None, *, out: "str | os.PathLike | None" = None,
              progress: bool = True, overwrite: bool = False, force: bool = False, **values: Any) -> Result:
    """Run (or resume) the grid study ``name`` (``workbench list`` shows them) in ``out``
    (default results/study-NAME): every finished case is stored at once, so a second call
    recomputes nothing that finished. options: one instance of the study's options dataclass
    (``wb.list_studies()[name].options``), or values: its fields as keywords (methods,
    conditions, seeds, workers, fresh and its case options); progress: a progress bar. Returns a
    :class:`~workbench.experiments.grid.results.StudyResult` whose summary is the study.json
    dict. Ctrl-C stops it at once: a :class:`~workbench.experiments.grid.runner.GridInterrupted`
    (a KeyboardInterrupt) says how to resume. The folder is the study's own: a folder of another
    run is refused unless ``overwrite`` (replaced whole); force: run sizes past what the
    machine holds."""
    from workbench.experiments.grid.study import find_study
    from workbench.experiments.run import run_named_study

    study = find_study(name)
    out = results_folder(out, overwrite, ("study", study.name))
    flag(force, "force")
    typed = typed_options(study.options, options, values, f"study {study.name!r}")
    return run_named_study(name, out=out, progress=flag(progress, "progress"), typed=typed, overwrite=overwrite,
                           force=force, **values)


def run_sweep(spec: Any, *, out: "str | os.PathLike | None" = None, scheduler: str | None = None,
              workers: int | None = None, serial: bool = False, progress: bool = True,
              retry_failed: bool = False, executor: str | None = None, report: bool = True,
              problem_files: "Sequence[str | os.PathLike]" = (), overwrite: bool = False, force: bool = False) -> Result:
    """Run (or resume) a sweep: ``spec`` is a path to a sweep file (TOML), its text, a mapping
    or a loaded spec (:func:`plan_sweep` ``.spec``). Every finished run is stored at once under
    OUT/runs, so a second call recomputes nothing that finished. out: its folder (None: the
    file's ``[sweep] out``, else results/sweep-NAME); scheduler: address of a Dask scheduler
    (more than one machine); workers: local worker processes (1: in this process);
    serial: in this process; executor: "serial" | "processes" | "dask" (None: dask on a
    scheduler, else processes; dask without a scheduler starts a LocalCluster); progress: a
    progress bar; retry_failed: rerun the runs stored with status "error"; report: render the
    sweep's report once every run finished; problem_files: problem files (paths) the sweep may
    name — a sweep file names registered problems only, a file only when it is given here (by
    its path or its problem's name); overwrite: replace a folder of another run (a folder of the
    same sweep is resumed); force: run sizes past what the machine holds. Ctrl-C returns at once
    with ``interrupted`` set. Returns a :class:`~workbench.experiments.grid.results.SweepResult`
    (folder, runs done, computed, errors); :func:`load_sweep` reads the results as one table."""
    from workbench.experiments.grid.sweep import run_sweep as run_grid

    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    for value, what in ((serial, "serial"), (progress, "progress"), (retry_failed, "retry_failed"),
                        (report, "report"), (force, "force")):
        flag(value, what)
    flag(overwrite, "overwrite")
    out = None if out is None else path_argument(out, "out").absolute()  # checked against the sweep's own name when claimed
    return run_grid(spec, out=out, scheduler=scheduler, workers=workers, serial=serial, progress=progress,
                    retry_failed=retry_failed, executor=executor, report=report,
                    problem_files=problem_file_paths(problem_files), overwrite=overwrite, force=force)


def plan_sweep(spec: Any, out: "str | os.PathLike | None" = None, *,
               problem_files: "Sequence[str | os.PathLike]" = ()) -> Any:
    """A sweep before it runs (``workbench sweep --dry-run``): ``spec`` as for :func:`run_sweep`
    (parsed and checked here, nothing runs); out: its folder (None: the file's ``[sweep] out``,
    else results/sweep-NAME); problem_files: as for :func:`run_sweep`. Returns a
    :class:`~workbench.experiments.grid.sweep.SweepPlan`: ``.spec`` (name, kind, runs),
    ``.folder``, and ``.runs()`` → (id, run, already stored: a readable run record) per run."""
    from workbench.experiments.grid.sweep import plan_sweep as plan

    if out is not None:
        path_argument(out, "out")
    return plan(spec, out, problem_files=problem_file_paths(problem_files))


def load_sweep(folder: "str | os.PathLike", level: str = "run") -> Any:
    """The finished runs of a sweep folder as one pandas DataFrame: one row per run (``level="run"``,
    the cost gaps recomputed across the methods of each grid point) or per step (``"step"``)."""
    from workbench.report.readers import load_sweep as load

    return load(path_argument(folder, "folder"), level)  # checks that it is a sweep folder and the level


def list_collections() -> dict[str, Any]:
    """name → :class:`~workbench.experiments.compare.collection.ProblemCollection` (its
    ``entries``: problem, scenario, horizon, steps, source) for every problem collection the
    built-in problems declare (``workbench benchmark COLLECTION``), sorted by name."""
    from workbench.experiments.compare.benchmark import list_collections as collections
    return collections()


@interruptible
def benchmark(collection: str = "standard", problems: "Sequence[str | os.PathLike] | str | os.PathLike" = (),
              methods: "Sequence[str] | str | None" = None, size: str = "quick", *,
              out: "str | os.PathLike | None" = None, jit: bool | None = None, workers: int | None = 1,
              scheduler: str | None = None, executor: str | None = None, progress: bool = True,
              report: bool = True, overwrite: bool = False) -> Any:
    """Every applicable method on every problem of a collection (``workbench benchmark``), judged
    as solver benchmarks are: performance profiles of solve time, iterations and build time
    (over all problems and per kind), solved counts, shifted geometric means, and the speed ratio
    of the best embedded method over constrained/fatrop and constrained/ipopt per problem with a
    bootstrap 95 % interval — under the timing protocol the report states (same instances,
    warm-ups excluded, methods interleaved round by round, load recorded, a noise estimate).

    collection: a collection name (:func:`list_collections`; "none": only ``problems``);
    problems: paths of problem files that join the run (each at its default scenario);
    methods: names as for :func:`compare` (None: every non-peer formulation × solver pair, each
    tried on every problem); size: "tiny" (the tests'), "quick" (≤ 10 min on 2 cores) or "full";
    out: the folder (None: results/benchmark-COLLECTION-SIZE) — the benchmark's own: a rerun
    resumes there, stored problems are not recomputed; a folder of another run is refused unless
    ``overwrite`` (replaced whole); jit: JIT for every method (None: the size's, off for tiny);
    workers: local worker processes (1: in this process, the default, so no two problems are
    timed at once); scheduler: a Dask scheduler address; executor: "serial" | "processes" |
    "dask"; progress: a progress bar; report: render report.md/report.html.
    Returns a :class:`~workbench.experiments.compare.benchmark.BenchmarkResult` whose summary is
    ``benchmark.json`` (rows, "profiles": {metric: {method: [[τ, ρ], …]}}, "solved_rule", …).
    Ctrl-C stops it at once: a :class:`~workbench.experiments.grid.runner.GridInterrupted` says
    how to resume.
    """
    from workbench.core.fastcall import compiler_available
    from workbench.experiments.compare.benchmark import benchmark_folder, run_benchmark
    from workbench.experiments.compare.collection import check_size

    if not isinstance(collection, str) or not collection:
        raise ValueError(f"collection: expected a collection name, got {collection!r}")
    files = [problems] if isinstance(problems, (str, os.PathLike)) else list(problems or ())
    for f in files:
        if not isinstance(f, (str, os.PathLike)):
            raise ValueError(f"problems: expected paths of problem files, got {f!r}")
    check_size(size)
    if jit is not None and not isinstance(jit, bool):
        raise ValueError(f"jit: expected True, False or None, got {jit!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    for value, what in ((progress, "progress"), (report, "report")):
        flag(value, what)
    out = results_folder(benchmark_folder(collection, size, out), overwrite, ("benchmark", collection))
    if jit is None:
        from workbench.experiments.compare.collection import SIZES
        jit = SIZES[size].jit
    return run_benchmark(collection, [os.fspath(f) for f in files], method_names(methods), size, out=out,
                         jit=bool(jit) and compiler_available(), workers=workers, scheduler=scheduler,
                         executor=executor, progress=progress, report=report, overwrite=overwrite)
