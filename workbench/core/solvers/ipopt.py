"""IPOPT through CasADi ``nlpsol`` — Lagrange multipliers, interior point, exact Hessian."""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_nlpsol
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer, finish


def solver_stats(solver: ca.Function) -> dict:
    """nlpsol stats, or a record of why there are none: CasADi 3.8's Sqpmethod.stats() raises
    ("basic_string: construction from null is not valid") when the solve ended without a return
    status, which happens when a QP subproblem or the Hessian convexification failed. The result
    is then reported as not certified — status "stats_unavailable (…)", a message saying what went
    wrong — instead of crashing a comparison or a closed loop."""
    try:
        return solver.stats()
    except RuntimeError as exc:
        last = str(exc).splitlines()[-1].strip()
        return {"success": False, "return_status": f"stats_unavailable ({last})",
                "message": (f"stats_unavailable ({last}): CasADi's {solver.class_name()} ended without a return status "
                            f"— a QP subproblem or the Hessian convexification failed; the iteration count is unknown")}


def call_solver(solver: ca.Function, **args) -> tuple[dict | None, dict]:
    """(solution, stats) of one nlpsol call; a solver that raises (an OSQP assertion on a QP that is
    not quasi-definite, an HPIPM structure error) gives (None, stats saying so) instead of an
    exception, so the method fails honestly with that status."""
    try:
        sol = solver(**args)
    except RuntimeError as exc:
        last = str(exc).strip().splitlines()[-1].strip()
        if "conic process failed" in last:  # a QP subproblem without a solution stopped the SQP
            last = "its QP subproblem was not solved (iteration limit or infeasible QP): conic process failed"
        elif "osqp_update_P_A" in last:  # OSQP refuses a QP whose Hessian is indefinite
            last = "OSQP refused a QP whose Hessian is not positive semidefinite (Problem in osqp_update_P_A)"
        return None, {"success": False, "return_status": f"solver_error ({last})",
                      "message": f"solver_error: {solver.class_name()} stopped: {last}"}
    return sol, solver_stats(solver)


def sqp_stats_explained(stats: dict, convexify: str) -> dict:
    """An sqpmethod's missing status, said precisely: its QP subproblems stop the solve when they
    fail (``error_on_fail``), so a solve that ends without a status failed elsewhere — in CasADi
    3.8.2 its Hessian convexification (``convexify``)."""
    if not str(stats.get("return_status", "")).startswith("stats_unavailable"):
        return stats
    where = (f"so its Hessian convexification ({convexify}) failed" if convexify not in (None, False, "none", "None")
             else "and it ran without convexification: the cause is not reported")
    return {**stats, "message": (f"{stats['return_status']}: CasADi's sqpmethod ended without a return status — not a QP "
                                 f"subproblem (those stop the solve with an error), {where}; the iteration count is "
                                 f"unknown")}


def no_status(stats: dict) -> bool:
    """The solve ended without a status of its own (stats missing, or the solver raised)."""
    return str(stats.get("return_status", "")).startswith(("stats_unavailable", "solver_error"))


def nlpsol_problem(nlp: NLP) -> tuple[dict, np.ndarray, np.ndarray]:
    """The nlpsol problem dict with g = [g; h] and its bounds lbg = [0; −inf], ubg = [0; 0]
    (equalities, then the inequalities h ≤ 0); without h exactly (g, 0, 0)."""
    g, lbg, ubg = nlp.g, np.zeros(nlp.n_g), np.zeros(nlp.n_g)
    if nlp.n_h:
        g = ca.vertcat(nlp.g, nlp.h)
        lbg = np.concatenate([lbg, np.full(nlp.n_h, -np.inf)])
        ubg = np.concatenate([ubg, np.zeros(nlp.n_h)])
    return {"x": nlp.w, "p": nlp.p, "f": nlp.f, "g": g}, lbg, ubg


def nlpsol_stats_result(nlp: NLP, name: str, sol: dict | None, stats: dict, w0, p, wall: float) -> SolveResult:
    """The SolveResult of an nlpsol call (``sol`` None: the solver raised; w0 is reported)."""
    w = np.asarray(sol["x"]).reshape(-1) if sol is not None else np.asarray(w0, float).reshape(-1)
    status = str(stats.get("return_status", "unknown"))
    # a missing status (stats_unavailable, solver_error, unknown) is never a success
    ok = bool(stats.get("success", False)) and not (no_status(stats) or status.startswith("unknown"))
    return finish(nlp, name, w, p, success=ok, status=status, message=str(stats.get("message", status)),
                  iterations=int(stats.get("iter_count", 0)), wall_time=wall,
                  solver_time=float(stats.get("t_wall_total", wall)), cost=None if sol is None else float(sol["f"]))


@SOLVERS.register("ipopt")
class Ipopt(Solver):
    """IPOPT (CasADi ``nlpsol('ipopt')``) on the constrained or the embedded NLP.

    Not offered for an NLP with one folded constraint G = Σ|g|^β (``NLP.folded_constraint``): at
    every feasible point ∇G = 0 (β = 2) or is undefined (β < 2), so the constraint qualification
    an interior-point method needs fails.
    Path constraints enter as g rows with bounds (−inf, 0]; on an NLP with bounds or path
    constraints ``bound_relax_factor`` is 0 (IPOPT's default relaxes every bound by
    1e-8·max(1, |b|), more than the 1e-8 the comparisons ask of bounds); other NLPs keep IPOPT's
    defaults.
    """

    options = {"tol": 1e-10, "max_iter": 3000, "acceptable_tol": 1e-8, "print_level": 0,
               "hessian_approximation": "exact", "jit": False}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if nlp.folded_constraint:
            return False, "G = Σ|g|^β has a vanishing gradient on its zero set (no constraint qualification)"
        return True, ""

    def key(self) -> str:
        return f"ipopt:{sorted(self.opts.items())}"

    def prepare(self, nlp: NLP) -> None:
        def build():
            o = self.opts
            ipopt = {"tol": o["tol"], "max_iter": int(o["max_iter"]), "acceptable_tol": o["acceptable_tol"],
                     "print_level": int(o["print_level"]), "hessian_approximation": o["hessian_approximation"],
                     "sb": "yes"}
            if nlp.has_bounds or nlp.n_h:
                ipopt["bound_relax_factor"] = 0.0
            opts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "record_time": True}
            prob, lbg, ubg = nlpsol_problem(nlp)
            # jit: the NLP Functions nlpsol uses, compiled and cached on disk (workbench.core.compile)
            return compiled_nlpsol("ipopt_solver", "ipopt", prob, opts, jit=bool(o["jit"])), lbg, ubg
        self._solver, self._lbg, self._ubg = nlp.function(self.key(), build)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        with Timer() as t:
            sol, stats = call_solver(self._solver, x0=w0, p=p, lbx=nlp.lbw, ubx=nlp.ubw, lbg=self._lbg, ubg=self._ubg)
        return nlpsol_stats_result(nlp, self.name, sol, stats, w0, p, t.elapsed)
