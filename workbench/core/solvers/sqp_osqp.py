"""SQP with OSQP QP subproblems: CasADi ``nlpsol('sqpmethod')`` with ``qpsol='osqp'``."""
from __future__ import annotations


from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_nlpsol
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer
from workbench.core.solvers.ipopt import (call_solver, nlpsol_problem, nlpsol_stats_result, no_status,
                                           sqp_stats_explained)


@SOLVERS.register("sqp-osqp")
class SqpOsqp(Solver):
    """Sequential quadratic programming, exact Hessian, each QP solved by OSQP.

    Tolerances are CasADi sqpmethod's absolute ``tol_pr`` / ``tol_du``; OSQP runs with tight
    eps so the QP accuracy does not limit the outer iteration. Bounds go to the QP as bounds,
    path constraints h ≤ 0 as linearised rows with bounds (−inf, 0].

    Globalisation. CasADi 3.8's sqpmethod has no ``globalization`` switch: its backtracking line
    search on the ℓ1 merit function is always on, with ``max_iter_ls`` (default 3) trials.
    What made it diverge on small nonconvex NLPs (objective → −1e46 on min −(x₁⁴ + x₂⁴) s.t.
    ‖x‖² = 1, tests/test_constraints.py) was the convexification: ``eigen-clip`` lifts the
    negative eigenvalues of the Lagrangian Hessian to the margin 1e-7, so the QP step along such
    a direction is ≈ 1e7 times the gradient and three merit trials cannot bring it back. The
    default is therefore ``convexify = "eigen-reflect"`` (|λ|: the curvature keeps its size)
    with ``max_iter_ls = 20`` trials; ``"eigen-clip"``, ``"regularize"`` and ``False`` (none)
    remain selectable. A missing status (``stats_unavailable``) is always a failure, and, as for
    every solver, success also needs the violation within the problem's feasibility tolerance.

    CasADi 3.8.2's convexification can end a solve without a status (``stats()`` raises
    "basic_string: construction from null", seen after the first iteration on the torque-limited
    two-link arm, problems/examples/two_link.py, on the stirred-tank reactor and on the hanging
    chain, with eigen-reflect and eigen-clip alike). With ``fallback`` (default) such a solve is
    repeated once from the same start without convexification — the line search stays — and the
    result says so (``extra["fallback"]``): on the two-link arm of notebook 00 the repeat converges
    at every step. Its own status then decides; where it ends without a status again, or OSQP
    raises on an indefinite QP ("not quasidefinite"), the solve fails with that status
    (``stats_unavailable (…)``, ``solver_error (…)``), never an exception. (A third attempt with
    ``"regularize"`` was measured: on the chain it crawled through 200 iterations in 219 s to a
    point 6e-6 off the optimum, uncertified — so there is none.) ``max_iter`` is 50: where
    exact-Hessian SQP has not converged by then it is crawling, and stops with that status. A QP
    subproblem OSQP does not solve within ``osqp_max_iter`` iterations (4000) stops the SQP there —
    its step would be a guess — with the status ``solver_error (its QP subproblem was not solved …)``;
    on the chain the first QP used to run into OSQP's 20000-iteration cap (3.2 s), and the repeat
    without convexification ran 50 such iterations (63 s per solve) without certifying anything.
    """

    options = {"max_iter": 50, "tol_pr": 1e-8, "tol_du": 1e-8, "osqp_eps": 1e-10, "osqp_max_iter": 4000,
               "convexify": "eigen-reflect", "max_iter_ls": 20, "fallback": True, "jit": False}

    def __init__(self, **options) -> None:
        super().__init__(**options)
        c = self.opts["convexify"]
        if c is True:
            self.opts["convexify"] = "eigen-reflect"
        elif c not in (False, None, "eigen-reflect", "eigen-clip", "regularize"):
            raise ValueError(f"convexify: expected 'eigen-reflect', 'eigen-clip', 'regularize' or False, got {c!r}")
        if isinstance(self.opts["max_iter_ls"], bool) or int(self.opts["max_iter_ls"]) < 0:
            raise ValueError(f"max_iter_ls: must be an integer >= 0, got {self.opts['max_iter_ls']!r}")

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if nlp.folded_constraint:
            return False, "G = Σ|g|^β has a vanishing gradient on its zero set; the linearised QP constraint is void"
        return True, ""

    def prepare(self, nlp: NLP) -> None:
        def build(convexify):
            o = self.opts
            opts = {
                "qpsol": "osqp", "max_iter": int(o["max_iter"]), "tol_pr": o["tol_pr"], "tol_du": o["tol_du"],
                "print_header": False, "print_iteration": False, "print_status": False, "print_time": False,
                "error_on_fail": False, "record_time": True,
                "qpsol_options": {"error_on_fail": True, "osqp": {"verbose": False, "eps_abs": o["osqp_eps"],
                                  "eps_rel": o["osqp_eps"], "max_iter": int(o["osqp_max_iter"]), "polish": False}},
                "max_iter_ls": int(o["max_iter_ls"]),
            }
            if convexify:
                opts["convexify_strategy"] = convexify
            prob, lbg, ubg = nlpsol_problem(nlp)
            # jit: the NLP Functions nlpsol uses, compiled and cached on disk (workbench.core.compile)
            return compiled_nlpsol("sqp_osqp_solver", "sqpmethod", prob, opts, jit=bool(o["jit"])), lbg, ubg
        key = f"sqp:{sorted(self.opts.items(), key=lambda kv: kv[0])}"
        self._solver, self._lbg, self._ubg = nlp.function(key, lambda: build(self.opts["convexify"]))
        # the fallback solvers are built on their first use only (outside the timed calls)
        self._fallbacks = []
        if self.opts["fallback"]:
            for conv in (None,):
                if conv != self.opts["convexify"]:
                    self._fallbacks.append((conv, lambda conv=conv: nlp.function(f"{key}:{conv}", lambda: build(conv))[0]))

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        args = dict(x0=w0, p=p, lbx=nlp.lbw, ubx=nlp.ubw, lbg=self._lbg, ubg=self._ubg)
        with Timer() as t:
            sol, stats = call_solver(self._solver, **args)
        wall, tried, last = t.elapsed, [], self.opts["convexify"]
        for conv, make in self._fallbacks:
            if not no_status(stats):
                break
            tried.append(f"{stats['return_status']} with convexify={last}")
            last = conv or "none"
            solver = make()
            with Timer() as t2:
                sol, stats = call_solver(solver, **args)
            wall += t2.elapsed
            stats = {**stats, "t_wall_total": stats.get("t_wall_total", t2.elapsed) + t.elapsed}
        res = nlpsol_stats_result(nlp, self.name, sol, sqp_stats_explained(stats, str(last)), w0, p, wall)
        if tried:
            res.extra["fallback"] = f"repeated with convexify={last} after: " + "; ".join(tried)
            res.message = f"{res.message} (convexify={last}, after {'; '.join(tried)})"
        return res
