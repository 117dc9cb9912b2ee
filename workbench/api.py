"""The Python API under the CLI: everything ``workbench …`` does, callable from a script or a notebook.

    import workbench as wb
    comp = wb.compare("furuta")                                  # -> Comparison
    comp.summary                                                 # == workbench compare furuta --json
    comp.rows                                                    # one MethodRow per method
    res = wb.run_experiment("furuta-adaptive-rhc", compare_adaptive=True, steps=1000)
    res.summary, res.log, res.figures                            # -> ExperimentResult
    res.save("results/far")                                      # log, config, figures, report

Every function checks its arguments before computing (a ``ValueError`` naming the argument);
options of an experiment are the fields of its options dataclass
(``wb.experiment_options("furuta-adaptive-rhc")`` lists them with their documentation), given
as keywords or as one typed instance (``options=``). The command line (:mod:`workbench.cli`) and
the benchmarks call only the functions here and the names of :mod:`workbench`.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from workbench.experiments.identification.from_log import IdentificationResult, IdentifyOptions
from workbench.experiments.options import Options
from workbench.experiments.problems import ProblemDefinition, find_experiment, load_problem
from workbench.experiments.result import ExperimentResult, Result, check_output_folder

__all__ = ["compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options",
           "list_problems", "list_experiments", "list_studies", "identify", "IdentifyOptions", "render_report",
           "plan_sweep", "load_sweep", "observe_closed_loops", "machine_info", "jit_available", "compile_log",
           "write_json", "check_output_folder", "export", "benchmark", "list_collections"]


def _methods(methods: "Sequence[str] | str | None") -> list[str] | None:
    if methods is None:
        return None
    if isinstance(methods, str):
        methods = [m.strip() for m in methods.split(",")]
    names = list(methods)
    if not names or any(not isinstance(m, str) or not m.strip() for m in names):
        raise ValueError(f"methods: expected method names such as 'constrained/ipopt', got {methods!r}")
    return [m.strip() for m in names]


def _typed(cls: type[Options], options: Any, values: Mapping[str, Any], what: str) -> Options | None:
    """A typed options instance given as ``options=`` (checked: its class, no keywords beside it), or None."""
    if options is None:
        return None
    if values:
        raise ValueError(f"options: give the options of {what} either as one {cls.__name__} or as keywords, "
                         f"not both (got options= and {', '.join(sorted(values))})")
    if not isinstance(options, cls):
        raise ValueError(f"options: expected a {cls.__name__} (the options of {what}), got {type(options).__name__}")
    return options


def _path(value: Any, what: str) -> Path:
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value):
        raise ValueError(f"{what}: expected a path, got {value!r}")
    return Path(value)


def compare(problem: "str | os.PathLike | ProblemDefinition", scenario: str | None = None,
            methods: "Sequence[str] | str | None" = None, steps: int | None = None, jit: "bool | str | None" = "auto",
            *, feasibility_tol: float = 1e-6, progress: bool = True, out: "str | os.PathLike | None" = None,
            c_timing: bool = False, cache_dir: "str | os.PathLike | None" = None) -> Result:
    """Run every applicable formulation × solver of ``problem`` head to head on one scenario.

    problem: a built-in name (``"furuta"``), a path to a problem file, or a ProblemDefinition;
    scenario: its name (None: the problem's default); methods: names or 'formulation/solver'
    (None: the problem's list, else every applicable pair); steps: receding-horizon steps to
    replay (None: the scenario's, 50); jit: "auto" (default) compiles a method only where its
    expected solves make up for its compile time (estimated from its first solve in CasADi's
    virtual machine; a library already in the compile cache always loads), True every method's
    functions where a C compiler exists, False none (every method in the virtual machine), None
    each method's own solver options; cache_dir: where the persistent compile cache lives
    (default ``$WORKBENCH_CACHE`` or ``~/.cache/ocp-workbench``; the comparison's config and
    headline name it); feasibility_tol: the violation below which a step counts as
    feasible; progress: a progress bar; out: also save the report folder there; c_timing: also
    export every exportable method as standalone C and report its time per solve measured in C
    (``c_time_median_s``; needs a C compiler).
    Returns a :class:`~workbench.experiments.compare.comparison.Comparison` (``.summary`` is the
    ``--json`` dict, ``.rows`` one :class:`~workbench.report.comparison_text.MethodRow` per
    method, ``.records`` every solve), or, for a problem with a head-to-head of its own
    (arm7-ik), that run's Result.
    """
    from workbench.core.fastcall import compiler_available
    from workbench.experiments.compare.comparison import compare as run_compare

    definition = load_problem(problem)
    if scenario is not None and not isinstance(scenario, str):
        raise ValueError(f"scenario: expected a name, got {scenario!r}")
    names = _methods(methods)
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if jit is not None and not isinstance(jit, bool) and jit != "auto":
        raise ValueError(f"jit: expected 'auto', True, False or None, got {jit!r}")
    if cache_dir is not None:
        cache_dir = _path(cache_dir, "cache_dir")
        if cache_dir.exists() and not cache_dir.is_dir():
            raise ValueError(f"cache_dir: {str(cache_dir)!r} exists and is not a folder")
    if not (isinstance(feasibility_tol, (int, float)) and math.isfinite(feasibility_tol) and feasibility_tol > 0):
        raise ValueError(f"feasibility_tol: must be a finite number > 0, got {feasibility_tol!r}")
    if out is not None:
        check_output_folder(out)
    if not isinstance(c_timing, bool):
        raise ValueError(f"c_timing: expected True or False, got {c_timing!r}")
    if c_timing:
        from workbench.export.build import why_not_buildable
        if why_not_buildable():
            raise ValueError(f"c_timing: cannot build C here: {why_not_buildable()}")
        if definition.compare is not None:
            raise ValueError(f"c_timing: problem {definition.name!r} runs a head-to-head of its own, without exportable methods")
    jit_on = jit if jit is None or jit is False else ("auto" if jit == "auto" else True)
    if jit_on is not None and jit_on is not False and not compiler_available():
        jit_on = False  # nothing can be compiled here: every method in the virtual machine (the headline says so)
    if definition.compare is not None:  # a head-to-head of its own (not formulation × solver): on or off
        result = definition.compare(scenario=scenario, methods=names, steps=steps, jit=jit_on is True,
                                    progress=progress)
    else:
        result = run_compare(definition, scenario=scenario, methods=names, steps=steps, progress=progress, jit=jit_on,
                             feasibility_tol=feasibility_tol, c_timing=c_timing, cache_dir=cache_dir)
    if out is not None:
        result.save(out)
    return result


def run_experiment(name: str, options: Options | None = None, *, out: "str | os.PathLike | None" = None,
                   progress: bool = True, figures: bool = True, **values: Any) -> ExperimentResult:
    """Run the experiment ``name`` (``workbench list`` shows them).

    options: its options as one instance of its options dataclass
    (``wb.list_experiments()[name].options``), or None; values: the same options as keywords
    instead (an unknown name is a ValueError that lists the known ones; values are checked
    before anything runs); out: save the result folder there (log, configuration, figures,
    report; also the work folder of a resumable run inside); progress: progress bars; figures:
    False draws none (the result's ``figures`` is empty, its folder has no PNGs; otherwise they
    are drawn from the result's data when first used or saved). Returns an :class:`~workbench.experiments.result.ExperimentResult`
    whose ``summary`` is exactly the JSON of ``workbench simulate NAME --json``.
    """
    from workbench.experiments.run import run_named_experiment

    experiment = find_experiment(name)
    typed = _typed(experiment.options, options, values, f"experiment {experiment.name!r}")
    return run_named_experiment(name, out=out, progress=progress, figures=figures, typed=typed, **values)


def experiment_options(name: str) -> str:
    """The options of experiment ``name``: one line each, with default, unit and documentation."""
    from workbench.experiments.options import describe_options
    return describe_options(find_experiment(name).options)


def list_problems() -> list[ProblemDefinition]:
    """The built-in problems (``workbench compare NAME``), sorted by name, each with its scenarios."""
    from workbench.experiments.problems import list_problems as problems
    return problems()


def list_experiments() -> dict[str, Any]:
    """name → :class:`~workbench.experiments.experiment.Experiment` (description, section, its
    options dataclass ``options``) for every registered experiment, sorted by name."""
    from workbench.experiments.problems import all_experiments
    return dict(sorted(all_experiments().items()))


def list_studies() -> dict[str, Any]:
    """name → :class:`~workbench.experiments.grid.study.StudyDefinition` (description, methods,
    conditions, its options dataclass ``options``) for every registered grid study, sorted by name."""
    from workbench.experiments.grid.study import all_studies
    return dict(sorted(all_studies().items()))


def run_study(name: str, options: Options | None = None, *, out: "str | os.PathLike | None" = None,
              progress: bool = True, **values: Any) -> Result:
    """Run (or resume) the grid study ``name`` (``workbench list`` shows them) in ``out``
    (default results/study-NAME): every finished case is stored at once, so a second call
    recomputes nothing that finished. options: one instance of the study's options dataclass
    (``wb.list_studies()[name].options``), or values: its fields as keywords (methods,
    conditions, seeds, workers, fresh and its case options); progress: a progress bar. Returns a
    :class:`~workbench.experiments.grid.results.StudyResult` whose summary is the study.json
    dict. Ctrl-C stops it at once: a :class:`~workbench.experiments.grid.runner.GridInterrupted`
    (a KeyboardInterrupt) says how to resume."""
    from workbench.experiments.grid.study import find_study
    from workbench.experiments.run import run_named_study

    study = find_study(name)
    typed = _typed(study.options, options, values, f"study {study.name!r}")
    return run_named_study(name, out=out, progress=progress, typed=typed, **values)


def identify(model: str, log: "str | os.PathLike", options: IdentifyOptions | None = None, *, progress: bool = True,
             **values: Any) -> IdentificationResult:
    """Identify ``model``'s parameters (an identifiable model: robot3, vdp) from the visited
    points of a saved run's ``log`` (a run folder or a .nc/.npz log) by the thesis' PSO (5.2)
    and, optionally, the library baselines (``workbench identify``). options: an
    :class:`IdentifyOptions`, or values: its fields as keywords (parameters, method, samples,
    iterations, particles, c4, seed, bounds); progress: a progress bar. Returns an
    :class:`~workbench.experiments.identification.from_log.IdentificationResult` whose summary
    is exactly the JSON of ``workbench identify --json``."""
    from workbench.experiments.identification.from_log import identify_from_log

    if not isinstance(model, str) or not model:
        raise ValueError(f"model: expected the name of an identifiable model, got {model!r}")
    path = _path(log, "log")
    typed = _typed(IdentifyOptions, options, values, "identify")
    return identify_from_log(model, path, progress=progress, **(typed.to_dict() if typed is not None else values))


def run_sweep(spec: Any, *, out: "str | os.PathLike | None" = None, scheduler: str | None = None,
              workers: int | None = None, serial: bool = False, progress: bool = True,
              retry_failed: bool = False, executor: str | None = None, report: bool = True) -> Result:
    """Run (or resume) a sweep: ``spec`` is a path to a sweep file (TOML), its text, a mapping
    or a loaded spec (:func:`plan_sweep` ``.spec``). Every finished run is stored at once under
    OUT/runs, so a second call recomputes nothing that finished. out: its folder (None: the
    file's ``[sweep] out``, else results/sweep-NAME); scheduler: address of a Dask scheduler
    (more than one machine); workers: local worker processes (1: in this process);
    serial: in this process; executor: "serial" | "processes" | "dask" (None: dask on a
    scheduler, else processes; dask without a scheduler starts a LocalCluster); progress: a
    progress bar; retry_failed: rerun the runs stored with status "error"; report: render the
    sweep's report once every run finished. Ctrl-C returns at once with ``interrupted`` set.
    Returns a :class:`~workbench.experiments.grid.results.SweepResult` (folder, runs done,
    computed, errors); :func:`load_sweep` reads the results as one table."""
    from workbench.experiments.grid.sweep import run_sweep as run_grid

    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    if out is not None:
        check_output_folder(out)
    return run_grid(spec, out=out, scheduler=scheduler, workers=workers, serial=serial, progress=progress,
                    retry_failed=retry_failed, executor=executor, report=bool(report))


def plan_sweep(spec: Any, out: "str | os.PathLike | None" = None) -> Any:
    """A sweep before it runs (``workbench sweep --dry-run``): ``spec`` as for :func:`run_sweep`
    (parsed and checked here, nothing runs); out: its folder (None: the file's ``[sweep] out``,
    else results/sweep-NAME). Returns a :class:`~workbench.experiments.grid.sweep.SweepPlan`:
    ``.spec`` (name, kind, runs), ``.folder``, and ``.runs()`` → (id, run, already stored) per run."""
    from workbench.experiments.grid.sweep import plan_sweep as plan

    if out is not None:
        check_output_folder(out)
    return plan(spec, out)


def load_sweep(folder: "str | os.PathLike", level: str = "run") -> Any:
    """The finished runs of a sweep folder as one pandas DataFrame: one row per run (``level="run"``,
    the cost gaps recomputed across the methods of each grid point) or per step (``"step"``)."""
    from workbench.report.readers import load_sweep as load

    return load(_path(folder, "folder"), level)  # checks that it is a sweep folder and the level


def render_report(folder: "str | os.PathLike") -> Path:
    """Regenerate the report (report.md and a self-contained report.html) of a saved folder —
    compare, simulate, study, sweep or reproduce — from its files alone, never recomputing a run.
    Returns the Markdown path."""
    from workbench.report.renderers import render
    return render(_path(folder, "folder"))


def reproduce(size: str = "quick", only: "Sequence[str] | str | None" = None, *, progress: bool = True,
              out: "str | os.PathLike | None" = None) -> Result:
    """Every claim the thesis makes about its experiments against what the workbench measures: ``summary["rows"]``
    = [{"experiment", "claim", "thesis", "ours", "verdict", "reading", "command"}], one per reading of a claim,
    verdict ∈ {"holds", "fails", "not testable as set up"} (a claim whose readings disagree "depends on reading").
    size: "tiny" | "quick" (≤ 10 min on 2 cores) | "full" (the thesis' setups); only: experiment names (None:
    all); progress: a progress bar; out: also save the result folder (with its report) there."""
    from workbench.experiments.thesis.reproduce import reproduce as run_claims

    if out is not None:
        check_output_folder(out)
    result = run_claims(size, only, progress=progress)
    if out is not None:
        result.save(out)
    return result


def observe_closed_loops(before: "Callable[[Any], None] | None" = None) -> Any:
    """A context manager: every closed loop run inside its ``with`` block (by any experiment, in
    this process), in order — ``with wb.observe_closed_loops() as loops: wb.run_experiment(…)``.
    Each entry has ``plant``, ``controller``, ``stepper`` (the name of the loop that runs it,
    "python" or "compiled") and ``log`` (its RunLog once it returned). before(entry), if given,
    is called once the stepper is chosen, before anything is built or timed (where a profiler
    wraps the plant's or the controller's methods)."""
    from workbench.loop.simulate import watch

    if before is not None and not callable(before):
        raise ValueError(f"before: expected a callable (entry) -> None, got {type(before).__name__}")
    return watch(before)


def machine_info() -> dict[str, Any]:
    """This machine and the library versions a timing depends on (Python, platform, processor,
    CPU count, casadi, numpy, scipy, osqp, pandas, the load average now)."""
    from workbench.experiments.compare.comparison import machine_info as info
    return info()


def jit_available() -> bool:
    """Whether a C compiler exists, i.e. whether ``jit=True`` compiles (else every method runs
    in CasADi's virtual machine)."""
    from workbench.core.fastcall import compiler_available
    return bool(compiler_available())


def compile_log() -> list[dict[str, Any]]:
    """Every Function compiled (or loaded from the compile cache) in this process, in order: its
    name, mode ("compiled", "cached", "memory"), flags, sizes and times, as dicts."""
    import dataclasses

    from workbench.core.compile import COMPILE_LOG
    return [dataclasses.asdict(c) for c in COMPILE_LOG]


def write_json(path: "str | os.PathLike", data: Any) -> Path:
    """Write ``data`` to the file ``path`` as JSON, atomically (the file appears whole or not at
    all; NaN → null, numpy → Python), as every result file is written. path: a file name in an
    existing, writable folder. Returns the path."""
    from workbench.core.io import atomic_write_json

    target = _path(path, "path")
    if target.is_dir():
        raise ValueError(f"path: {str(target)!r} is a folder; give a file name such as out.json")
    parent = target.absolute().parent
    if not parent.is_dir():
        raise ValueError(f"path: the folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"path: the folder {str(parent)!r} is not writable")
    return atomic_write_json(target, data)


def export(problem: "str | os.PathLike | ProblemDefinition", method: str, out: "str | os.PathLike",
           scenario: str | None = None, *, steps: int | None = None, name: str | None = None, build: bool = True,
           repeats: int = 1) -> Any:
    """Export ``method`` of ``problem`` as standalone C into the folder ``out``: ``<name>.h`` (one
    entry point ``<name>_solve``, sizes, work-space and status macros, the documented input
    layout), the generated solver with a static work space, ``main.c``, a ``Makefile``,
    ``instances.csv`` (the scenario's replayed instances with the warm starts the Python solve
    used), ``python_solutions.csv`` and ``README.md``; with ``build`` (a C compiler and make
    present) it builds ``out/<name>_example``, runs it on the instances and checks every control,
    status and iteration count against the Python solve.

    problem: a built-in name, a path to a problem file, or a ProblemDefinition; method: one of its
    methods ("embedded/riccati-newton", or a name matching exactly one) whose solve is one CasADi
    Function (newton-compiled, riccati-newton; others raise ValueError with the reason); scenario:
    its name (None: the default); steps: instances to record (None: the scenario's); name: the C
    prefix (None: problem_solver); repeats: timed solves per instance in C. Returns an
    :class:`~workbench.export.ExportResult` (C and Python-side time per solve, the check).
    """
    from workbench.experiments.compare.deploy import export_method
    from workbench.export import check_name

    definition = load_problem(problem)
    if not isinstance(method, str) or not method.strip():
        raise ValueError(f"method: expected a method name such as 'embedded/riccati-newton', got {method!r}")
    if scenario is not None and not isinstance(scenario, str):
        raise ValueError(f"scenario: expected a name, got {scenario!r}")
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if name is not None:
        check_name(name)
    if not isinstance(build, bool):
        raise ValueError(f"build: expected True or False, got {build!r}")
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats: must be a positive integer, got {repeats!r}")
    check_output_folder(out)
    return export_method(definition, method.strip(), out, scenario=scenario, steps=steps, name=name, build=build,
                         repeats=repeats)


def list_collections() -> dict[str, Any]:
    """name → :class:`~workbench.experiments.compare.collection.ProblemCollection` (its
    ``entries``: problem, scenario, horizon, steps, source) for every problem collection the
    built-in problems declare (``workbench benchmark COLLECTION``), sorted by name."""
    from workbench.experiments.compare.benchmark import list_collections as collections
    return collections()


def benchmark(collection: str = "standard", problems: "Sequence[str | os.PathLike] | str | os.PathLike" = (),
              methods: "Sequence[str] | str | None" = None, size: str = "quick", *,
              out: "str | os.PathLike | None" = None, jit: bool | None = None, workers: int | None = 1,
              scheduler: str | None = None, executor: str | None = None, progress: bool = True,
              report: bool = True) -> Any:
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
    out: the folder (None: results/benchmark-COLLECTION-SIZE) — a rerun resumes there, stored
    problems are not recomputed; jit: JIT for every method (None: the size's, off for tiny);
    workers: local worker processes (1: in this process, the default, so no two problems are
    timed at once); scheduler: a Dask scheduler address; executor: "serial" | "processes" |
    "dask"; progress: a progress bar; report: render report.md/report.html.
    Returns a :class:`~workbench.experiments.compare.benchmark.BenchmarkResult` whose summary is
    ``benchmark.json`` (rows, "profiles": {metric: {method: [[τ, ρ], …]}}, "solved_rule", …).
    Ctrl-C stops it at once: a :class:`~workbench.experiments.grid.runner.GridInterrupted` says
    how to resume.
    """
    from workbench.core.fastcall import compiler_available
    from workbench.experiments.compare.benchmark import run_benchmark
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
    if out is not None:
        check_output_folder(out)
    if jit is None:
        from workbench.experiments.compare.collection import SIZES
        jit = SIZES[size].jit
    return run_benchmark(collection, [os.fspath(f) for f in files], _methods(methods), size, out=out,
                         jit=bool(jit) and compiler_available(), workers=workers, scheduler=scheduler,
                         executor=executor, progress=progress, report=report)
