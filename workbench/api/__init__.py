"""The Python API under the CLI: everything ``workbench …`` does, callable from a script or a notebook.

    import workbench as wb
    comp = wb.compare("furuta")                                  # -> Comparison
    comp.summary                                                 # == workbench compare furuta --json
    comp.rows                                                    # one MethodRow per method
    res = wb.run_experiment("furuta-adaptive-rhc", compare_adaptive=True, steps=1000)
    res.summary, res.log, res.figures                            # -> ExperimentResult
    res.save("results/far")                                      # log, config, figures, report

Every function checks its arguments before computing (a ``ValueError`` naming the argument),
and the sizes of the run against what the machine holds (refused past a limit unless
``force=True``: :mod:`workbench.experiments.budget`); a results folder ``out`` is new or empty,
or replaced whole with ``overwrite=True``, and held by one run at a time
(:mod:`workbench.experiments.folders`); Ctrl-C ends any of them as a KeyboardInterrupt, with
nothing of the interrupted step stored (:mod:`workbench.core.boundary.interrupt`);
options of an experiment are the fields of its options dataclass
(``wb.experiment_options("furuta-adaptive-rhc")`` lists them with their documentation), given
as keywords or as one typed instance (``options=``). The command line (:mod:`workbench.cli`) and
the benchmarks call only the functions here and the names of :mod:`workbench`. The grid-runner
entry points (studies, sweeps, the benchmark) are written in :mod:`workbench.api.grids`, the
argument checks every function shares in :mod:`workbench.api.arguments`; every public name is
exported here.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Sequence

from workbench.api.arguments import (flag, check_json_file, method_names, no_folder, path_argument, results_folder,
                                    typed_options)
from workbench.api.grids import benchmark, list_collections, load_sweep, plan_sweep, run_study, run_sweep
from workbench.core.boundary.interrupt import interruptible
from workbench.experiments.folders import check_output_folder, claim_folder
from workbench.experiments.identification.from_log import IdentificationResult, IdentifyOptions
from workbench.experiments.options import Options
from workbench.experiments.problems import ProblemDefinition, find_experiment, load_problem
from workbench.experiments.result import ExperimentResult, Result

__all__ = ["compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options",
           "list_problems", "list_experiments", "list_studies", "identify", "IdentifyOptions", "render_report",
           "plan_sweep", "load_sweep", "observe_closed_loops", "machine_info", "jit_available", "compile_log",
           "write_json", "check_output_folder", "check_json_file", "export", "benchmark", "list_collections"]


@interruptible
def compare(problem: "str | os.PathLike | ProblemDefinition", scenario: str | None = None,
            methods: "Sequence[str] | str | None" = None, steps: int | None = None, jit: "bool | str | None" = "auto",
            *, feasibility_tol: float = 1e-6, progress: bool = True, out: "str | os.PathLike | None" = None,
            c_timing: bool = False, cache_dir: "str | os.PathLike | None" = None, overwrite: bool = False,
            force: bool = False) -> Result:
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
    (``c_time_median_s``; needs a C compiler); overwrite: replace a folder ``out`` that holds
    files (else refused); force: run sizes past what the machine holds.
    Returns a :class:`~workbench.experiments.compare.comparison.Comparison` (``.summary`` is the
    ``--json`` dict, ``.rows`` one :class:`~workbench.report.comparison_text.MethodRow` per
    method, ``.records`` every solve), or, for a problem with a head-to-head of its own
    (arm7-ik), that run's Result.
    """
    from workbench.core.fastcall import compiler_available
    from workbench.experiments.compare.comparison import compare as run_compare

    out = results_folder(out, overwrite)  # before the problem file is loaded: it cannot move the folder
    flag(force, "force")
    if scenario is not None and (not isinstance(scenario, str) or not scenario.strip()):
        raise ValueError(f"scenario: expected a name, got {scenario!r}")
    names = method_names(methods)
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if jit is not None and not isinstance(jit, bool) and jit != "auto":
        raise ValueError(f"jit: expected 'auto', True, False or None, got {jit!r}")
    if cache_dir is not None:
        cache_dir = path_argument(cache_dir, "cache_dir")
        if cache_dir.exists() and not cache_dir.is_dir():
            raise ValueError(f"cache_dir: {str(cache_dir)!r} exists and is not a folder")
    if isinstance(feasibility_tol, bool) or not (isinstance(feasibility_tol, (int, float))
                                                 and math.isfinite(feasibility_tol) and feasibility_tol > 0):
        raise ValueError(f"feasibility_tol: must be a finite number > 0, got {feasibility_tol!r}")
    flag(c_timing, "c_timing")
    definition = load_problem(problem)
    if c_timing:
        from workbench.export.build import why_not_buildable
        if why_not_buildable():
            raise ValueError(f"c_timing: cannot build C here: {why_not_buildable()}")
        if definition.compare is not None:
            raise ValueError(f"c_timing: problem {definition.name!r} runs a head-to-head of its own, without exportable methods")
    if definition.compare is not None and feasibility_tol != 1e-6:
        raise ValueError(f"feasibility_tol: problem {definition.name!r} runs a head-to-head of its own, which has no "
                         "feasibility tolerance to set")
    jit_on = jit if jit is None or jit is False else ("auto" if jit == "auto" else True)
    if jit_on is not None and jit_on is not False and not compiler_available():
        jit_on = False  # nothing can be compiled here: every method in the virtual machine (the headline says so)
    with claim_folder(out, overwrite=overwrite) if out is not None else no_folder():
        if definition.compare is not None:  # a head-to-head of its own (not formulation × solver): on or off
            from workbench.experiments.budget import check_resources, estimate_compare
            check_resources(estimate_compare(f"compare {definition.name}", int(steps or 1), len(names or [1, 2, 3])),
                            force)
            result = definition.compare(scenario=scenario, methods=names, steps=steps, jit=jit_on is True,
                                        progress=progress)
        else:
            result = run_compare(definition, scenario=scenario, methods=names, steps=steps, progress=progress,
                                 jit=jit_on, feasibility_tol=feasibility_tol, c_timing=c_timing, cache_dir=cache_dir,
                                 force=force)
        if out is not None:
            result.save(out, overwrite=overwrite)
    return result


@interruptible
def run_experiment(name: str, options: Options | None = None, *, out: "str | os.PathLike | None" = None,
                   progress: bool = True, figures: bool = True, overwrite: bool = False, force: bool = False,
                   **values: Any) -> ExperimentResult:
    """Run the experiment ``name`` (``workbench list`` shows them).

    options: its options as one instance of its options dataclass
    (``wb.list_experiments()[name].options``), or None; values: the same options as keywords
    instead (an unknown name is a ValueError that lists the known ones; values are checked
    before anything runs); out: save the result folder there (log, configuration, figures,
    report; also the work folder of a resumable run inside); progress: progress bars; figures:
    False draws none (the result's ``figures`` is empty, its folder has no PNGs; otherwise they
    are drawn from the result's data when first used or saved); overwrite: replace a folder
    ``out`` that holds another run's files (else refused; an experiment that resumes in its folder
    — one running a study — resumes in a folder of its own); force: run sizes past what the
    machine holds. Returns an :class:`~workbench.experiments.result.ExperimentResult` whose
    ``summary`` is exactly the JSON of ``workbench simulate NAME --json``.
    """
    from workbench.experiments.run import run_named_experiment

    experiment = find_experiment(name)
    owner = ("experiment", experiment.name) if experiment.resumes else None
    out = results_folder(out, overwrite, owner)
    flag(force, "force")
    typed = typed_options(experiment.options, options, values, f"experiment {experiment.name!r}")
    return run_named_experiment(name, out=out, progress=flag(progress, "progress"), figures=flag(figures, "figures"),
                                typed=typed, overwrite=overwrite, force=force, **values)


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


@interruptible
def identify(model: str, log: "str | os.PathLike", options: IdentifyOptions | None = None, *, progress: bool = True,
             force: bool = False, **values: Any) -> IdentificationResult:
    """Identify ``model``'s parameters (an identifiable model: robot3, vdp) from the visited
    points of a saved run's ``log`` (a run folder or a .nc/.npz log) by the thesis' PSO (5.2)
    and, optionally, the library baselines (``workbench identify``). options: an
    :class:`IdentifyOptions`, or values: its fields as keywords (parameters, method, samples,
    iterations, particles, c4, seed, bounds); progress: a progress bar; force: run sizes past
    what the machine holds (swarm × iterations × samples). Returns an
    :class:`~workbench.experiments.identification.from_log.IdentificationResult` whose summary
    is exactly the JSON of ``workbench identify --json``."""
    from workbench.experiments.identification.from_log import identify_from_log

    from workbench.experiments.budget import check_resources, estimate_options

    if not isinstance(model, str) or not model.strip():
        raise ValueError(f"model: expected the name of an identifiable model, got {model!r}")
    path = path_argument(log, "log")
    typed = typed_options(IdentifyOptions, options, values, "identify")
    opts = typed if typed is not None else IdentifyOptions.create(values)
    check_resources(estimate_options(opts, f"identify {model}"), flag(force, "force"))
    return identify_from_log(model, path, progress=flag(progress, "progress"), **opts.to_dict())


def render_report(folder: "str | os.PathLike") -> Path:
    """Regenerate the report (report.md and a self-contained report.html) of a saved folder —
    compare, simulate, study, sweep or reproduce — from its files alone, never recomputing a run.
    Returns the Markdown path."""
    from workbench.report.renderers import render
    return render(path_argument(folder, "folder"))


@interruptible
def reproduce(size: str = "quick", only: "Sequence[str] | str | None" = None, *, progress: bool = True,
              out: "str | os.PathLike | None" = None, overwrite: bool = False) -> Result:
    """Every claim the thesis makes about its experiments against what the workbench measures: ``summary["rows"]``
    = [{"experiment", "claim", "thesis", "ours", "verdict", "reading", "command"}], one per reading of a claim,
    verdict ∈ {"holds", "fails", "not testable as set up"} (a claim whose readings disagree "depends on reading").
    size: "tiny" | "quick" (≤ 10 min on 2 cores) | "full" (the thesis' setups); only: experiment names (None:
    all); progress: a progress bar; out: also save the result folder (with its report) there; overwrite:
    replace a folder ``out`` that holds files (else refused)."""
    from workbench.experiments.thesis.reproduce import reproduce as run_claims

    out = results_folder(out, overwrite)
    with claim_folder(out, overwrite=overwrite) if out is not None else no_folder():
        result = run_claims(size, only, progress=flag(progress, "progress"))
        if out is not None:
            result.save(out, overwrite=overwrite)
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


def machine_info(load_at_start: "Sequence[float] | None" = None) -> dict[str, Any]:
    """This machine and the library versions a timing depends on (Python, platform, processor,
    CPU count, casadi, numpy, scipy, osqp, pandas, the load average now); with
    ``load_at_start`` (``os.getloadavg()`` when a run began) also ``load_average_start`` and
    ``load_average_end`` (now): the load a benchmark's numbers were measured under."""
    import os

    from workbench.experiments.compare.comparison import machine_info as info
    out = info()
    if load_at_start is not None:
        out.update(load_average_start=list(load_at_start), load_average_end=list(os.getloadavg()))
    return out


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

    return atomic_write_json(check_json_file(path_argument(path, "path"), "path"), data)


@interruptible
def export(problem: "str | os.PathLike | ProblemDefinition", method: str, out: "str | os.PathLike",
           scenario: str | None = None, *, steps: int | None = None, name: str | None = None, build: bool = True,
           repeats: int = 1, overwrite: bool = False) -> Any:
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
    prefix (None: problem_solver); repeats: timed solves per instance in C; overwrite: replace a
    folder ``out`` that holds files (else refused). Returns an
    :class:`~workbench.export.ExportResult` (C and Python-side time per solve, the check).
    """
    from workbench.experiments.compare.deploy import export_method
    from workbench.experiments.folders import replace_contents
    from workbench.export import check_name

    if out is None:
        raise ValueError("out: expected a folder path, got None")
    out = results_folder(out, overwrite)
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
    with claim_folder(out, overwrite=overwrite):
        replace_contents(out)  # an export writes (and builds) in its folder: it starts empty
        return export_method(definition, method.strip(), out, scenario=scenario, steps=steps, name=name, build=build,
                             repeats=repeats)
