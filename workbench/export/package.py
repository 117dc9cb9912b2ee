"""Write an exported solve into a folder, build it, run it on the recorded instances and check it
against the Python solve of the same instances.

:func:`export_solve` takes what the caller recorded — the instances (NLP parameter vector p and
the warm start w0 the Python solve started from) and the Python results — so the C program
solves exactly what Python solved. The folder gets ``<name>.h``, ``<name>.c``, ``<name>_casadi.c``
(CasADi's code generator, the same options as :mod:`workbench.core.compile`), ``main.c``,
``Makefile``, ``README.md``, ``instances.csv``, ``python_solutions.csv`` and ``export.json``
(configuration and check, written last); building adds the objects, ``<name>_example`` and
``solutions.csv``. Every file is written atomically.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Sequence

import casadi as ca
import numpy as np

from workbench.core.compile import FAST_FLAGS, cache_dir, generate_source
from workbench.core.formulations.base import NLP
from workbench.core.io import atomic_write_json, atomic_write_text
from workbench.core.solvers import SOLVERS, SolveResult
from workbench.export import build as tools
from workbench.export.function import check_exportable, result_function, solve_function
from workbench.export.layout import InputLayout
from workbench.export.result import ExportResult
from workbench.export.example import main_c, makefile
from workbench.export.sources import header, readme, work_sizes, wrapper

__all__ = ["export_solve", "c_timing", "check_name"]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_name(name: str) -> str:
    """``name`` if it is a C identifier (the prefix of every exported symbol), else ValueError."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(f"name: must be a C identifier (letters, digits, _; not starting with a digit), got {name!r}")
    return name


def _csv(columns: list[str], rows: Sequence[Sequence]) -> str:
    def cell(v) -> str:
        return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)
    return ",".join(columns) + "\n" + "".join(",".join(cell(v) for v in row) + "\n" for row in rows)


def _python_rows(results: Sequence[SolveResult]) -> list[list]:
    return [[*np.asarray(r.w, float).tolist(), r.status, int(r.success), int(r.iterations),
             int(r.extra.get("outer_iterations", 0)), float(r.cost), float(r.max_violation), r.wall_time * 1e6]
            for r in results]


_ENTRY_SUFFIXES = ("work", "work_bytes", "incref", "decref", "checkout", "release", "n_in", "n_out", "default_in",
                   "name_in", "name_out", "sparsity_in", "sparsity_out", "alloc_mem", "init_mem", "free_mem")


def rename_entry(source: str, old: str, new: str) -> str:
    """``source`` with the exported symbols of the Function ``old`` (``old``, ``old_work``, …)
    named ``new``: the code itself is unchanged."""
    suffixes = "|".join(_ENTRY_SUFFIXES)
    return re.sub(rf"\b{re.escape(old)}(?=(?:_(?:{suffixes}))?\b)", new, source)


def _python_source(results: Sequence[SolveResult]) -> str | None:
    """The C the Python side compiled for these solves (its cache file), where it is known."""
    key = (results[0].extra.get("compile") or {}).get("key") if results else None
    path = cache_dir() / f"{key}.c" if key else None
    return path.read_text() if path is not None and path.is_file() else None


def _solver_doc(solver: str, options: dict) -> str:
    limits = ", ".join(f"{k}={v:g}" for k, v in options.items()
                       if isinstance(v, (int, float)) and not isinstance(v, bool) and ("tol" in k or "max" in k))
    return f"solver {solver!r} ({limits})"


def export_solve(nlp: NLP, solver: str, solver_options: dict, instances: Sequence[tuple[np.ndarray, np.ndarray]],
                 python: Sequence[SolveResult], out: "str | Path", *, name: str, method: str, problem: str,
                 scenario: str, command: str, build: bool = True, repeats: int = 1) -> ExportResult:
    """Export ``solver`` (with ``solver_options``) on ``nlp`` to the folder ``out`` as ``<name>_solve``;
    ``instances`` = [(p, w0), …] with ``python`` the Python results of those solves. With
    ``build`` (and a C compiler and make) the example is built, run ``repeats`` times per instance
    and its solutions checked against ``python``."""
    check_name(name)
    check_exportable(nlp, solver, method)
    if len(instances) != len(python) or not instances:
        raise ValueError(f"instances: expected one Python result per instance, got {len(instances)} instances and "
                         f"{len(python)} results")
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    lay = InputLayout.of(nlp)
    options = {**SOLVERS.get(solver).options, **solver_options}
    flags = tuple(options.get("flags", FAST_FLAGS))
    solve = solve_function(nlp, solver, options)
    result_fn = result_function(nlp, solve, f"{name}_result")
    python_side = generate_source(solve)
    solve_source = rename_entry(python_side, solve.name(), f"{name}_casadi")
    result_source = generate_source(result_fn)
    sizes = work_sizes(solve_source, f"{name}_casadi", solve).union(work_sizes(result_source, f"{name}_result", result_fn))
    compiled = _python_source(python)
    about = {"method": method, "problem": problem, "scenario": scenario, "command": command, "casadi": ca.__version__,
             "solver_doc": _solver_doc(solver, options), "feasibility_tol": nlp.feasibility_tol, "flags": list(flags),
             "instances": len(instances)}
    texts = {f"{name}_casadi.c": solve_source, f"{name}_result.c": result_source, f"{name}.h": header(name, lay, sizes, about),
             f"{name}.c": wrapper(name, lay, solve.n_out(), solve.nnz_out(1)),
             "main.c": main_c(name, lay.has_previous_control), "Makefile": makefile(name, flags), "README.md": readme(name, lay, sizes, about),
             "instances.csv": _csv(lay.input_columns(), [lay.input_row(p, w0) for p, w0 in instances]),
             "python_solutions.csv": _csv(lay.control_columns() + ["status", "success", "iterations", "outer_iterations",
                                                                    "cost", "max_violation", "time_us"],
                                          _python_rows(python))}
    for file, text in texts.items():
        atomic_write_text(folder / file, text)
    wall = np.array([r.wall_time for r in python], float)
    result = ExportResult(str(folder), name, problem, scenario, method, solver, list(flags), len(instances),
                          lay.config(), {"arg": sizes.arg, "res": sizes.res, "iw": sizes.iw, "w": sizes.w},
                          sizes.bytes, command, float(np.quantile(wall, 0.5)), float(np.quantile(wall, 0.95)),
                          files=sorted(texts) + ["export.json"],
                          same_source_as_python=None if compiled is None else compiled == python_side)
    if build:
        _build_and_check(result, folder.resolve(), lay, repeats)
    else:
        result.build_note = "build=False (run make in the folder)"
    atomic_write_json(folder / "export.json", {"kind": "export", "config": {**about, "solver_options": options,
                                                                           "layout": lay.config()},
                                               "result": result.to_json()})
    return result


def _build_and_check(result: ExportResult, folder: Path, lay: InputLayout, repeats: int) -> None:
    why = tools.why_not_buildable()
    if why:
        result.build_note = why
        return
    binary, how = tools.build(folder, result.name, tuple(result.flags))
    result.built, result.build_note = True, f"built with {how}"
    result.c_time_median_s, result.c_time_p95_s, _ = tools.run_example(folder, result.name, repeats)
    worst, status, its = tools.compare_solutions(tools.read_solutions(folder / "solutions.csv"),
                                                 tools.read_solutions(folder / "python_solutions.csv"), lay.n_controls)
    result.max_control_difference, result.status_mismatches, result.iteration_mismatches = worst, status, its
    result.needed_libraries = tools.linked_libraries(binary)
    objects = [f"{result.name}.o", f"{result.name}_casadi.o", f"{result.name}_result.o"]
    result.allocation_symbols = tools.allocation_symbols([folder / o for o in objects])
    result.files += [f"{result.name}_example", "solutions.csv", "main.o", *objects]


def c_timing(nlp: NLP, solver: str, solver_options: dict, instances: Sequence[tuple[np.ndarray, np.ndarray]],
             python: Sequence[SolveResult], *, method: str, problem: str, scenario: str,
             repeats: int = 1) -> ExportResult:
    """:func:`export_solve` into a temporary folder (removed afterwards): the C time per solve and
    the check, for a comparison's column."""
    with tempfile.TemporaryDirectory(prefix="workbench-export-") as tmp:
        res = export_solve(nlp, solver, solver_options, instances, python, tmp, name="solver", method=method,
                           problem=problem, scenario=scenario, command="workbench compare --c-timing", build=True,
                           repeats=repeats)
    res.folder = ""
    return res
