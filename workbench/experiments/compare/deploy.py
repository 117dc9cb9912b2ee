"""Deploy one method of a comparison: record its solves of the scenario's replayed instances and
export it as standalone C (:mod:`workbench.export`), checked against those solves.

The instances are the comparison's (:func:`replay_instances`: the scenario's reference method in
hypothetical-model mode) and the warm starts are the comparison's too — each step starts from
the shift of the method's own previous controls — so the C program solves exactly what
``workbench compare`` timed, and ``python_solutions.csv`` holds those Python solves.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.formulations.base import NLP
from workbench.core.problem import HorizonProblem
from workbench.core.solvers import SOLVERS, SolveResult, prepared
from workbench.experiments.compare.comparison import build_scenario, default_methods, replay_instances, select_methods
from workbench.experiments.problems import Method, ProblemDefinition, load_problem
from workbench.export import ExportResult, check_name, export_solve, exportable
from workbench.export.sources import c_identifier
from workbench.loop.warmstart import shift

__all__ = ["export_method", "record_solves"]


def record_solves(nlp: NLP, run, ps: Sequence[np.ndarray]) -> tuple[list[tuple[np.ndarray, np.ndarray]],
                                                                    list[SolveResult]]:
    """Solve the instances ``ps`` in order as the comparison does (warm start: the shift of the
    previous finite controls, else the formulation's default guess); ([(p, w0)], [results])."""
    instances, results, U = [], [], None
    for p in ps:
        w0 = nlp.guess_from_controls(shift(U), p) if U is not None and np.all(np.isfinite(U)) else nlp.default_guess(p)
        res = run(w0, p)
        instances.append((np.array(p, float), np.array(w0, float)))
        results.append(res)
        U = res.u
    return instances, results


def _one_method(definition: ProblemDefinition, name: str) -> Method:
    methods = definition.methods or default_methods()
    if not any(name in (m.name, f"{m.formulation}/{m.solver}", m.formulation, m.solver) for m in methods):
        candidates = [m.name for m in methods if exportable(m.solver)[0]]
        raise ValueError(f"method: {name!r} is not a method of {definition.name!r}; the exportable ones: "
                         f"{', '.join(candidates) or 'none'}")
    hits = select_methods(methods, [name])
    if len(hits) != 1:
        raise ValueError(f"method: {name!r} matches {len(hits)} methods of {definition.name!r} "
                         f"({', '.join(m.name for m in hits)}); name one")
    return hits[0]


def export_method(problem: "str | os.PathLike | ProblemDefinition", method: str, out: "str | os.PathLike",
                  scenario: str | None = None, steps: int | None = None, name: str | None = None,
                  build: bool = True, repeats: int = 1, command: str = "") -> ExportResult:
    """Export ``method`` of ``problem`` on ``scenario`` into the folder ``out`` (see the module
    docstring); ``steps`` instances (default: the scenario's), symbols prefixed ``name``
    (default: problem_solver). ValueError before any solve where the method cannot be exported."""
    definition = load_problem(problem)
    scen = definition.scenario(scenario)
    m = _one_method(definition, method)
    ok, why = exportable(m.solver)
    if not ok:
        raise ValueError(f"method {m.name!r} cannot be exported: {why}")
    prob = build_scenario(definition, scen)
    if not isinstance(prob, HorizonProblem):
        raise ValueError(f"problem {definition.name!r}, scenario {scen.name!r}: export needs a horizon problem "
                         "(its inputs are x0, the reference window and the model parameters)")
    ok, why = FORMULATIONS.get(m.formulation).applies_to(prob)
    if not ok:
        raise ValueError(f"method {m.name!r} cannot be exported: {why}")
    nlp = build_nlp(prob, m.formulation, **m.formulation_options)
    ok, why = SOLVERS.get(m.solver).applies_to(nlp)
    if not ok:
        raise ValueError(f"method {m.name!r} cannot be exported: {why}")
    name = check_name(name if name is not None else c_identifier(f"{definition.name}_{m.solver}"))
    run = prepared(nlp, m.solver, **m.solver_options)
    ps = replay_instances(prob, scen, int(steps or scen.steps))
    instances, results = record_solves(nlp, run, ps)
    command = command or (f"workbench export {definition.name} --scenario {scen.name} --method {m.name} "
                          f"--out {Path(out)}")
    return export_solve(nlp, m.solver, dict(m.solver_options), instances, results, out, name=name, method=m.name,
                        problem=definition.name, scenario=scen.name, command=command, build=build, repeats=repeats)
