"""SQP with OSQP QP subproblems: CasADi ``nlpsol('sqpmethod')`` with ``qpsol='osqp'``."""
from __future__ import annotations

import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_nlpsol
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer
from workbench.core.solvers.ipopt import nlpsol_stats_result, solver_stats


@SOLVERS.register("sqp-osqp")
class SqpOsqp(Solver):
    """Sequential quadratic programming, exact Hessian, each QP solved by OSQP.

    Tolerances are CasADi sqpmethod's absolute ``tol_pr`` / ``tol_du``; OSQP runs with tight
    eps so the QP accuracy does not limit the outer iteration.
    """

    options = {"max_iter": 200, "tol_pr": 1e-8, "tol_du": 1e-8, "osqp_eps": 1e-10, "osqp_max_iter": 20000,
               "convexify": True, "jit": False}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if nlp.formulation == "single-constraint":
            return False, "G = Σ|g|^β has a vanishing gradient on its zero set; the linearised QP constraint is void"
        return True, ""

    def prepare(self, nlp: NLP) -> None:
        def build():
            o = self.opts
            opts = {
                "qpsol": "osqp", "max_iter": int(o["max_iter"]), "tol_pr": o["tol_pr"], "tol_du": o["tol_du"],
                "print_header": False, "print_iteration": False, "print_status": False, "print_time": False,
                "error_on_fail": False, "record_time": True,
                "qpsol_options": {"error_on_fail": False, "osqp": {"verbose": False, "eps_abs": o["osqp_eps"],
                                  "eps_rel": o["osqp_eps"], "max_iter": int(o["osqp_max_iter"]), "polish": False}},
            }
            if o["convexify"]:
                opts["convexify_strategy"] = "eigen-clip"
            # jit: the NLP Functions nlpsol uses, compiled and cached on disk (workbench.core.compile)
            return compiled_nlpsol("sqp_osqp_solver", "sqpmethod", {"x": nlp.w, "p": nlp.p, "f": nlp.f, "g": nlp.g}, opts,
                                   jit=bool(o["jit"]))
        self._solver = nlp.function(f"sqp:{sorted(self.opts.items())}", build)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        zeros = np.zeros(nlp.n_g)
        with Timer() as t:
            sol = self._solver(x0=w0, p=p, lbx=nlp.lbw, ubx=nlp.ubw, lbg=zeros, ubg=zeros)
        return nlpsol_stats_result(nlp, self.name, sol, solver_stats(self._solver), w0, p, t.elapsed)
