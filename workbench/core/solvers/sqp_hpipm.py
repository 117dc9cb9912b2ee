"""SQP with HPIPM QP subproblems: CasADi ``nlpsol('sqpmethod')`` with ``qpsol='hpipm'``.

HPIPM solves each QP by a Riccati-based interior point over the stages (O(N) per QP); it needs
the QP in stage order with its block structure (N, nx, nu, ng), which the stage-ordered
constrained NLP gives (:mod:`workbench.core.solvers.stage_order`). The Lagrangian Hessian is
made positive definite block by block (``convexify_strategy = "eigen-clip"``: the Hessian of
multiple shooting is block diagonal in stage order, so the clipping is per stage and O(N)).
Measured on Furuta HL = 25: with "regularize" instead, SQP crawled (‖d‖ ≈ 1e-5 per iteration,
100 iterations without converging); with eigen-clip it converges in 1–2 iterations.
"""
from __future__ import annotations

from workbench.core.compile import compiled_nlpsol
from workbench.core.formulations.base import NLP
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer
from workbench.core.solvers.ipopt import call_solver
from workbench.core.solvers.stage_order import certified_result, needs_stages, stage_ordered


@SOLVERS.register("sqp-hpipm")
class SqpHpipm(Solver):
    """Sequential quadratic programming, exact (eigen-clipped) Hessian, each QP by HPIPM.

    Tolerances are sqpmethod's absolute ``tol_pr`` / ``tol_du``; HPIPM's residual limits
    (``res_*_max`` = hpipm_tol) match them (1e-8): measured on Furuta HL = 50, with 1e-10 HPIPM
    ran to its iteration limit in every QP (15.7 ms per QP against 0.25 ms) for the same solution.
    Success: sqpmethod's own success flag AND the true violation ≤ the problem's feasibility_tol.
    A solve that ends without a status (measured on the 21-state chain: at once, every step) is a
    failure whose message says so (:func:`~workbench.core.solvers.ipopt.solver_stats`). Its QP
    subproblems do not stop the solve when HPIPM reports one unsolved (measured on Furuta HL = 12:
    stopping there lost steps the SQP then converges on), unlike sqp-osqp's.
    """

    options = {"max_iter": 200, "tol_pr": 1e-8, "tol_du": 1e-8, "hpipm_tol": 1e-8, "hpipm_max_iter": 200,
               "jit": False}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return needs_stages(nlp)

    def prepare(self, nlp: NLP) -> None:
        def build():
            o = self.opts
            so = stage_ordered(nlp)
            tol = float(o["hpipm_tol"])
            qp = {"N": so.N, "nx": so.nx, "nu": so.nu, "ng": so.ng, "error_on_fail": False,
                  "hpipm": {"mode": "robust", "iter_max": int(o["hpipm_max_iter"]), "res_g_max": tol,
                            "res_b_max": tol, "res_d_max": tol, "res_m_max": tol}}
            opts = {"qpsol": "hpipm", "qpsol_options": qp, "max_iter": int(o["max_iter"]), "tol_pr": o["tol_pr"],
                    "tol_du": o["tol_du"], "convexify_strategy": "eigen-clip", "print_header": False,
                    "print_iteration": False, "print_status": False, "print_time": False, "error_on_fail": False,
                    "record_time": True}
            solver = compiled_nlpsol("sqp_hpipm_solver", "sqpmethod", {"x": so.z, "p": nlp.p, "f": so.f, "g": so.g},
                                     opts, jit=bool(o["jit"]))
            return so, solver
        self._so, self._solver = nlp.function(f"sqp-hpipm:{sorted(self.opts.items())}", build)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        so = self._so
        with Timer() as t:
            sol, stats = call_solver(self._solver, x0=so.to_z(w0), p=p, lbx=so.lbz, ubx=so.ubz, lbg=so.lbg, ubg=so.ubg)
        return certified_result(nlp, self.name, so, sol, stats, p, t.elapsed, w0)
