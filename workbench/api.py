"""The Python API under the CLI: everything ``workbench …`` does, callable from a script or a notebook.

    import workbench as wb
    comp = wb.compare("furuta")                                  # -> Comparison
    comp.summary                                                 # == workbench compare furuta --json
    res = wb.run_experiment("furuta-adaptive-rhc", compare_adaptive=True, steps=1000)
    res.summary, res.log, res.figures                            # -> ExperimentResult
    res.save("results/far")                                      # log, config, figures, report

Every function checks its arguments before computing (a ``ValueError`` naming the argument);
options of an experiment are the fields of its options dataclass
(``wb.experiment_options("furuta-adaptive-rhc")`` lists them with their documentation).
"""
from __future__ import annotations

import os
from typing import Any, Sequence

from workbench.experiments.problems import ProblemDefinition, find_experiment, load_problem
from workbench.experiments.result import ExperimentResult, Result, check_output_folder

__all__ = ["compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options", "export"]


def _methods(methods: "Sequence[str] | str | None") -> list[str] | None:
    if methods is None:
        return None
    if isinstance(methods, str):
        methods = [m.strip() for m in methods.split(",")]
    names = list(methods)
    if not names or any(not isinstance(m, str) or not m.strip() for m in names):
        raise ValueError(f"methods: expected method names such as 'constrained/ipopt', got {methods!r}")
    return [m.strip() for m in names]


def compare(problem: "str | os.PathLike | ProblemDefinition", scenario: str | None = None,
            methods: "Sequence[str] | str | None" = None, steps: int | None = None, jit: bool = True, *,
            feasibility_tol: float = 1e-6, progress: bool = True, out: "str | os.PathLike | None" = None,
            c_timing: bool = False) -> Result:
    """Run every applicable formulation × solver of ``problem`` head to head on one scenario.

    problem: a built-in name (``"furuta"``), a path to a problem file, or a ProblemDefinition;
    scenario: its name (None: the problem's default); methods: names or 'formulation/solver'
    (None: the problem's list, else every applicable pair); steps: receding-horizon steps to
    replay (None: the scenario's, 50); jit: JIT-compile every method's functions where a C
    compiler exists (False: every method in CasADi's virtual machine); feasibility_tol: the
    violation below which a step counts as feasible; out: also save the report folder there;
    c_timing: also export every exportable method as standalone C and report its time per solve
    measured in C (``c_time_median_s``; needs a C compiler and make). Returns a :class:`~workbench.experiments.compare.comparison.Comparison` (``.summary`` is the ``--json``
    dict), or, for a problem with a head-to-head of its own (arm7-ik), that run's Result.
    """
    import math

    from workbench.core.fastcall import compiler_available
    from workbench.experiments.compare.comparison import compare as run_compare

    definition = load_problem(problem)
    if scenario is not None and not isinstance(scenario, str):
        raise ValueError(f"scenario: expected a name, got {scenario!r}")
    names = _methods(methods)
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    if not isinstance(jit, bool):
        raise ValueError(f"jit: expected True or False, got {jit!r}")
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
    jit_on = jit and compiler_available()
    if definition.compare is not None:
        result = definition.compare(scenario=scenario, methods=names, steps=steps, jit=jit_on, progress=progress)
    else:
        result = run_compare(definition, scenario=scenario, methods=names, steps=steps, progress=progress, jit=jit_on,
                             feasibility_tol=feasibility_tol, c_timing=c_timing)
    if out is not None:
        result.save(out)
    return result


def run_experiment(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True, figures: bool = True,
                   **options: Any) -> ExperimentResult:
    """Run the experiment ``name`` (``workbench list`` shows them) with ``options``.

    options: fields of the experiment's options dataclass (an unknown name is a ValueError that
    lists the known ones; values are checked before anything runs); out: save the result folder
    there (log, configuration, figures, report); progress: progress bars; figures: make the
    thesis' figures. Returns an :class:`~workbench.experiments.result.ExperimentResult` whose
    ``summary`` is exactly the JSON of ``workbench simulate NAME --json``.
    """
    from workbench.experiments.run import run_named_experiment
    return run_named_experiment(name, out=out, progress=progress, figures=figures, **options)


def experiment_options(name: str) -> str:
    """The options of experiment ``name``: one line each, with default, unit and documentation."""
    from workbench.experiments.options import describe_options
    return describe_options(find_experiment(name).options)


def run_study(name: str, *, out: "str | os.PathLike | None" = None, progress: bool = True,
              **options: Any) -> Result:
    """Run (or resume) the grid study ``name`` (``workbench list`` shows them) in ``out``
    (default results/study-NAME): every finished case is stored at once, so a second call
    recomputes nothing that finished. options: the study's options dataclass fields (methods,
    conditions, seeds, workers, fresh and its case options). Returns a Result whose summary is
    the study.json dict. Ctrl-C stops it at once: a
    :class:`~workbench.experiments.grid.runner.GridInterrupted` (a KeyboardInterrupt) says how to resume."""
    from workbench.experiments.run import run_named_study
    return run_named_study(name, out=out, progress=progress, **options)


def run_sweep(spec: Any, *, out: "str | os.PathLike | None" = None, scheduler: str | None = None,
              workers: int | None = None, serial: bool = False, progress: bool = True,
              retry_failed: bool = False, executor: str | None = None) -> Any:
    """Run (or resume) a sweep: ``spec`` is a path to a sweep file (TOML), its text, a mapping
    or a loaded spec. Every finished run is stored at once under OUT/runs, so a second call
    recomputes nothing that finished. scheduler: address of a Dask scheduler (more than one
    machine); workers: local worker processes (1: in this process); serial: in this process;
    executor: "serial" | "processes" | "dask" (None: dask on a scheduler, else processes; dask
    without a scheduler starts a LocalCluster). Ctrl-C returns at once with ``interrupted`` set.
    Returns the outcome (folder, runs done, computed, errors);
    ``workbench.experiments.grid.sweep.load_sweep(folder)`` reads the results as one table."""
    from workbench.experiments.grid.sweep import run_sweep as run_grid

    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    if out is not None:
        check_output_folder(out)
    return run_grid(spec, out=out, scheduler=scheduler, workers=workers, serial=serial, progress=progress,
                    retry_failed=retry_failed, executor=executor)


def reproduce(size: str = "quick", only: "Sequence[str] | str | None" = None, *, progress: bool = True,
              out: "str | os.PathLike | None" = None) -> Result:
    """Every claim the thesis makes about its experiments against what the workbench measures:
    ``summary["rows"]`` = [{"experiment", "claim", "thesis", "ours", "verdict", "reading",
    "command"}], verdict ∈ {"holds", "fails", "depends on reading"}. size: "tiny" | "quick"
    (≤ 10 min on 2 cores) | "full" (the thesis' setups); only: experiment names."""
    from workbench.experiments.thesis.reproduce import reproduce as run_claims

    if out is not None:
        check_output_folder(out)
    result = run_claims(size, only, progress=progress)
    if out is not None:
        result.save(out)
    return result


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
