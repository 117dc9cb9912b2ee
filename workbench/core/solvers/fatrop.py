"""fatrop (CasADi ``nlpsol('fatrop')``): an interior-point method whose KKT systems are solved
by a Riccati recursion over the stages, so a solve costs O(N) in the horizon, not O(N³).

The constrained NLP is handed over in stage order (:mod:`workbench.core.solvers.stage_order`)
with the structure given explicitly (``structure_detection = "manual"``: N = M controls,
nx = [0, nx, …, nx] since x(1) is a parameter, nu = [nu, …, nu, 0], ng = the path constraints
per stage: the stage-wise inequality rows, :func:`~workbench.core.solvers.stage_order.stage_structure`),
so no detection heuristic can misread it.
"""
from __future__ import annotations

import numpy as np

from workbench.core.compile import compiled_nlpsol
from workbench.core.formulations.base import NLP
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer
from workbench.core.solvers.ipopt import call_solver
from workbench.core.solvers.stage_order import certified_result, kkt_error, needs_stages, stage_ordered


#: fatrop relaxes every bound by this factor × max(1, |b|) (as IPOPT's default bound_relax_factor;
#: measured: 1.5e-8 beyond a bound of 1.5) and CasADi's interface has no option to switch it off.
BOUND_RELAX = 1e-8


def tightened_bounds(lb: np.ndarray, ub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bounds handed to fatrop: finite ones moved inwards by its relaxation, so the relaxed
    bounds are the problem's own (where a box is too narrow for that, it is left as it is)."""
    lo, hi = lb.copy(), ub.copy()
    # the scale of a side is its own magnitude: a one-sided bound (the other side infinite) always
    # has room, where max(|lo|, |hi|) = ∞ would compare ∞ with ∞ and leave it untightened
    scale = np.maximum(1.0, np.maximum(np.where(np.isfinite(lo), np.abs(lo), 0.0),
                                       np.where(np.isfinite(hi), np.abs(hi), 0.0)))
    room = hi - lo > 2 * BOUND_RELAX * scale
    fin_lo, fin_hi = np.isfinite(lo) & room, np.isfinite(hi) & room
    lo[fin_lo] += BOUND_RELAX * np.maximum(1.0, np.abs(lo[fin_lo]))
    hi[fin_hi] -= BOUND_RELAX * np.maximum(1.0, np.abs(hi[fin_hi]))
    return lo, hi


@SOLVERS.register("fatrop")
class Fatrop(Solver):
    """fatrop with the exact Lagrangian Hessian on the stage-ordered constrained NLP.

    Options: tol (fatrop's KKT tolerance, IPOPT's 1e-10), acceptable_tol (fatrop has no acceptable
    level of its own: where it stops short of tol — measured on the point robot with terminal
    constraints, dual infeasibility stalled at 1.3e-8 after 31 iterations, status 1 — the KKT error
    of its primal-dual point is evaluated exactly (:func:`~workbench.core.solvers.stage_order.kkt_error`)
    and accepted at ≤ acceptable_tol = 1e-6, IPOPT's default acceptable level (there: 9.6e-8, the
    cost 1e-10 from IPOPT's); the status then says so), max_iter, mu_init
    (initial barrier parameter),
    jit (the NLP Functions compiled and cached on disk, :func:`workbench.core.compile.compiled_nlpsol`).
    Bounds — and the inequality rows h ≤ 0 of each stage — are handed over tightened by fatrop's
    own relaxation (:func:`tightened_bounds`), so they hold at its solution. Success: fatrop's own success flag AND the true violation ≤ the
    problem's feasibility_tol.
    """

    options = {"tol": 1e-10, "acceptable_tol": 1e-6, "max_iter": 1000, "mu_init": 1e-1, "jit": False}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return needs_stages(nlp)

    def prepare(self, nlp: NLP) -> None:
        def build():
            o = self.opts
            so = stage_ordered(nlp)
            opts = {"structure_detection": "manual", "N": so.N, "nx": so.nx, "nu": so.nu, "ng": so.ng,
                    "fatrop": {"tol": float(o["tol"]), "max_iter": int(o["max_iter"]), "mu_init": float(o["mu_init"]),
                               "print_level": 0},
                    "print_time": False, "error_on_fail": False, "record_time": True}
            solver = compiled_nlpsol("fatrop_solver", "fatrop", {"x": so.z, "p": nlp.p, "f": so.f, "g": so.g}, opts,
                                     jit=bool(o["jit"]))
            return so, solver, tightened_bounds(so.lbz, so.ubz), tightened_bounds(so.lbg, so.ubg)
        self._so, self._solver, (self._lbz, self._ubz), (self._lbg, self._ubg) = nlp.function(
            f"fatrop:{sorted(self.opts.items())}", build)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        so = self._so
        with Timer() as t:
            sol, stats = call_solver(self._solver, x0=so.to_z(w0), p=p, lbx=self._lbz, ubx=self._ubz, lbg=self._lbg, ubg=self._ubg)
        if sol is not None and stats.get("success") is not True:
            err = kkt_error(nlp, so, sol, p, so.lbz, so.ubz, so.lbg, so.ubg)  # the problem's own bounds
            if err <= self.opts["acceptable_tol"]:
                stats = {**stats, "success": True, "return_status": (
                    f"acceptable (fatrop status {stats.get('return_status')}; KKT error {err:.1e} <= acceptable_tol "
                    f"{self.opts['acceptable_tol']:g})")}
        return certified_result(nlp, self.name, so, sol, stats, p, t.elapsed, w0)
