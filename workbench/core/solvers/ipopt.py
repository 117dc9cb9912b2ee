"""IPOPT through CasADi ``nlpsol`` — Lagrange multipliers, interior point, exact Hessian."""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_nlpsol
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer, finish


def solver_stats(solver: ca.Function) -> dict:
    """nlpsol stats, or a record of why there are none: CasADi's Sqpmethod.stats() has been seen
    to raise ("basic_string: construction from null") after some QP failures; the result is then
    reported as not certified instead of crashing a comparison or a closed loop."""
    try:
        return solver.stats()
    except RuntimeError as exc:
        return {"success": False, "return_status": f"stats_unavailable ({str(exc).splitlines()[-1].strip()})"}


def nlpsol_problem(nlp: NLP) -> tuple[dict, np.ndarray, np.ndarray]:
    """The nlpsol problem dict with g = [g; h] and its bounds lbg = [0; −inf], ubg = [0; 0]
    (equalities, then the inequalities h ≤ 0); without h exactly (g, 0, 0)."""
    g, lbg, ubg = nlp.g, np.zeros(nlp.n_g), np.zeros(nlp.n_g)
    if nlp.n_h:
        g = ca.vertcat(nlp.g, nlp.h)
        lbg = np.concatenate([lbg, np.full(nlp.n_h, -np.inf)])
        ubg = np.concatenate([ubg, np.zeros(nlp.n_h)])
    return {"x": nlp.w, "p": nlp.p, "f": nlp.f, "g": g}, lbg, ubg


def nlpsol_stats_result(nlp: NLP, name: str, sol: dict, stats: dict, w0, p, wall: float) -> SolveResult:
    w = np.asarray(sol["x"]).reshape(-1)
    status = str(stats.get("return_status", "unknown"))
    # a missing status (stats_unavailable, unknown) is never a success
    ok = bool(stats.get("success", False)) and not status.startswith(("stats_unavailable", "unknown"))
    return finish(nlp, name, w, p, success=ok, status=status, message=status,
                  iterations=int(stats.get("iter_count", 0)), wall_time=wall,
                  solver_time=float(stats.get("t_wall_total", wall)), cost=float(sol["f"]))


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
            sol = self._solver(x0=w0, p=p, lbx=nlp.lbw, ubx=nlp.ubw, lbg=self._lbg, ubg=self._ubg)
        return nlpsol_stats_result(nlp, self.name, sol, solver_stats(self._solver), w0, p, t.elapsed)
