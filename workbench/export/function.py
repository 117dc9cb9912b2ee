"""The exported solve: the very Function the Python solver compiles, and its result read in C.

Two CasADi Functions make one exported solve:

* ``solve`` = ``SOLVERS.get(solver).solve_function(nlp, options)``: ``(w0, p) -> (w, info, …)``,
  the whole solve the solver itself compiles and calls (the augmented-Lagrangian outer loop
  included where the NLP has rows h, :mod:`workbench.core.solvers.al_whole_solve`). The export
  writes the same C source :mod:`workbench.core.compile` compiles for the Python side
  (:func:`workbench.core.compile.generate_source`) and the Makefile compiles it with the same
  flags, so C and Python run the same machine code;
* ``result`` = :func:`result_function`: ``(w, p, info) -> [status, success, iterations,
  outer_iterations, cost, max_violation]`` — what the Python side reads from the call, written
  symbolically as the solvers read it: the status (:data:`RESULT_STATUS`; "non_finite" first,
  then converged / max_iter / stalled, the outer loop's own), the violation of
  :func:`violation_expression` (defects, h⁺, bounds) and success = the stopping test held, cost
  and controls are finite and the violation is within the problem's ``feasibility_tol`` (else
  status "infeasible", as :func:`workbench.core.solvers.base.finish`). The cost is J at the
  result (not L_ρ).

:func:`export_function` composes both into ``(x0, reference, params, warm_start) -> (controls,
info)`` — ``(x0, reference, params, u_prev, warm_start)`` with control rates —, the C entry
point's signature, for use from Python (and tests without a compiler).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP, violation_expression
from workbench.core.solvers import SOLVERS
from workbench.core.solvers.al_whole_solve import RESULT_STATUS, inner_status
from workbench.export.layout import InputLayout

__all__ = ["INFO_FIELDS", "RESULT_STATUS", "exportable", "exportable_solvers", "check_exportable", "solve_function",
           "result_function", "export_function"]

#: The entries of the result, in order (the C struct <name>_info has the same fields).
INFO_FIELDS = ("status", "success", "iterations", "outer_iterations", "cost", "max_violation")
_CODE = {name: code for code, name in enumerate(RESULT_STATUS)}


def exportable_solvers() -> list[str]:
    """The registered solvers whose whole solve is one CasADi Function (``solve_function``)."""
    return [name for name in SOLVERS.names() if callable(getattr(SOLVERS.get(name), "solve_function", None))]


def exportable(solver: str) -> tuple[bool, str]:
    """(True, "") where the solve of ``solver`` is one CasADi Function, else (False, the reason)."""
    if callable(getattr(SOLVERS.get(solver), "solve_function", None)):
        return True, ""
    return False, (f"the solve of {solver!r} is not one CasADi Function (its iterations run in Python or inside a "
                   f"solver library), so there is no C to export; exportable: {', '.join(exportable_solvers())}")


def check_exportable(nlp: NLP, solver: str, method: str) -> None:
    """ValueError naming ``method`` and the reason where ``solver`` on ``nlp`` cannot be exported."""
    ok, why = exportable(solver)
    if ok:
        ok, why = SOLVERS.get(solver).applies_to(nlp)
    if not ok:
        raise ValueError(f"method {method!r} cannot be exported: {why}")
    InputLayout.of(nlp)  # a static problem: ValueError with the reason


def solve_function(nlp: NLP, solver: str, options: dict) -> ca.Function:
    """The Function ``solver`` compiles for ``nlp`` with ``options`` (its defaults filled in)."""
    cls = SOLVERS.get(solver)
    return cls.solve_function(nlp, {**cls.options, **options})


def result_function(nlp: NLP, solve: ca.Function, name: str = "result") -> ca.Function:
    """``(w, p, info) -> [status, success, iterations, outer_iterations, cost, max_violation]``
    for the info vector of ``solve`` (see the module docstring)."""
    n_p = int(nlp.p.numel())
    w, p, info = ca.MX.sym("w", nlp.n_w), ca.MX.sym("p", n_p), ca.MX.sym("info", solve.nnz_out(1))
    if nlp.n_h:  # the AL Function's info: [converged, inner iterations, status, outer, V, ρ]
        ok, iterations, code, outer = info[0], info[1], info[2], info[3]
        cost = ca.Function("cost", [nlp.w, nlp.p], [nlp.f])(w, p)
    else:  # a whole solve's info: [J, converged, steps, code, stationarity, violation, finite]
        ok, code = inner_status(info)
        iterations, outer, cost = info[2], ca.MX(0), info[0]
    violation = ca.Function("violation", [nlp.w, nlp.p], [violation_expression(nlp)])(w, p)
    w_finite = ca.sum1(ca.fabs(w)) < np.inf  # NaN or inf anywhere → 0
    cost_finite = ca.fabs(cost) < np.inf
    feasible = violation <= nlp.feasibility_tol
    success = ca.logic_and(ca.logic_and(ca.logic_and(ok, w_finite), cost_finite), feasible)
    code = ca.if_else(ca.logic_and(ca.logic_and(ok, w_finite), 1 - feasible), _CODE["infeasible"], code)
    out = ca.vertcat(code, success, iterations, outer, cost, violation)
    return ca.Function(name, [w, p, info], [out], ["w", "p", "info"], ["result"])


def export_function(nlp: NLP, solver: str, options: dict, name: str = "exported_solve") -> ca.Function:
    """``(x0, reference, params[, u_prev], warm_start) -> (controls, info)``: ``solve`` then
    ``result`` (``u_prev`` only with control rates)."""
    lay = InputLayout.of(nlp)
    solve = solve_function(nlp, solver, options)
    result = result_function(nlp, solve)
    inputs = {"x0": ca.MX.sym("x0", lay.nx), "reference": ca.MX.sym("reference", lay.n_reference),
              "params": ca.MX.sym("params", lay.n_params)}
    if lay.has_previous_control:
        inputs["u_prev"] = ca.MX.sym("u_prev", lay.n_previous)
    p = ca.vertcat(*inputs.values())  # the order of HorizonProblem.pack
    inputs["warm_start"] = warm = ca.MX.sym("warm_start", lay.n_controls)
    out = solve(warm, p)
    return ca.Function(name, list(inputs.values()), [out[0], result(out[0], p, out[1])], list(inputs),
                       ["controls", "info"])
