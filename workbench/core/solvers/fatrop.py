"""fatrop (CasADi ``nlpsol('fatrop')``): an interior-point method whose KKT systems are solved
by a Riccati recursion over the stages, so a solve costs O(N) in the horizon, not O(N³).

The constrained NLP is handed over in stage order (:mod:`workbench.core.solvers.stage_order`)
with the structure given explicitly (``structure_detection = "manual"``: N = M controls,
nx = [0, nx, …, nx] since x(1) is a parameter, nu = [nu, …, nu, 0], ng = the path constraints
per stage), so no detection heuristic can misread it.
"""
from __future__ import annotations

import numpy as np

from workbench.core.compile import compiled_nlpsol
from workbench.core.formulations.base import NLP
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer
from workbench.core.solvers.ipopt import solver_stats
from workbench.core.solvers.stage_order import certified_result, needs_stages, stage_ordered


@SOLVERS.register("fatrop")
class Fatrop(Solver):
    """fatrop with the exact Lagrangian Hessian on the stage-ordered constrained NLP.

    Options: tol (fatrop's KKT tolerance; fatrop has no acceptable_tol, so 1e-8, the level IPOPT
    accepts here), max_iter, mu_init (initial barrier parameter),
    jit (the NLP Functions compiled and cached on disk, :func:`workbench.core.compile.compiled_nlpsol`).
    Success: fatrop's own success flag AND the true violation ≤ the problem's feasibility_tol.
    """

    options = {"tol": 1e-8, "max_iter": 1000, "mu_init": 1e-1, "jit": False}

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
            return so, solver
        self._so, self._solver = nlp.function(f"fatrop:{sorted(self.opts.items())}", build)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        so = self._so
        zeros = np.zeros(nlp.n_g)
        with Timer() as t:
            sol = self._solver(x0=so.to_z(w0), p=p, lbx=so.lbz, ubx=so.ubz, lbg=zeros, ubg=zeros)
        return certified_result(nlp, self.name, so, sol, solver_stats(self._solver), p, t.elapsed)
