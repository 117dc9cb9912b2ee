"""Solver "newton-compiled": the whole Newton solve of the embedded NLP as ONE compiled Function.

The constraint-free formulation (eq. 3.27) leaves min_U J(U; p) with the Euler roll-out inside
J, so a solve is a fixed, branch-light sequence of gradient/Hessian evaluations — exactly what
can live in C. This solver expresses ``max_iter`` = K safeguarded Newton steps as one CasADi
Function ``(w0, p) -> (w*, J*, converged, steps, code, ‖∇J(w*)‖∞)``, code-generates and
compiles it (:mod:`workbench.core.compile`, cached on disk) and calls it through a
:class:`~workbench.core.fastcall.BufferedFunction`, so a solve is one ≈1 µs Python→C crossing plus
the mathematics.

One step k (step k+1 sits in the ``Switch`` branch taken only while the solve is unfinished, so
finished steps cost nothing):

1. J, g = ∇J at w_k (exact AD); finished ("converged") if ‖g‖∞ ≤ gtol; otherwise H = ∇²J
   (exact AD; evaluated only here, so a converged step costs a gradient, not a Hessian);
2. Cholesky of H, unrolled in C over H's sparsity pattern (:func:`workbench.core.linalg.sparse_cholesky`);
   where a pivot is ≤ pd_tol·max|diag H| (default pd_tol = 0: any non-positive pivot, as
   LAPACK's potrf and so "gradient-newton") the Hessian is taken as
   not positive definite (the thesis' reason for its gradient phase, §3.3.2). A relative
   tolerance would misfire on badly scaled costs such as (3.31) with C_q = (1, 2e6, 1, 1);
3. Newton direction d_N = −H⁻¹g (H positive definite), Armijo backtracking
   t = 1, ½, … (``backtracks`` trials, nested: each evaluated only if the previous failed);
4. otherwise — or if no Newton trial decreases J — the Cauchy step d_C = −(gᵀg / gᵀHg)·g
   (the minimiser of the quadratic model along −g), its length capped at
   cauchy_radius·(1 + ‖w‖) (also where gᵀHg ≤ 0), with the same backtracking;
5. finished ("converged") when the Newton step is below xtol·(1 + ‖w‖), or when the Newton
   decrement λ²/2 = gᵀH⁻¹g/2 — the decrease the quadratic model still promises — is below
   ftol·max(|J|, 1), i.e. below the rounding of J itself (ftol = 1e-14). The latter is what
   certifies optima on the smoothed kink of the |F| penalty (eq. 3.29 with P_F = 1), where
   ‖∇J‖∞ stays ≈ 1e3 at the minimiser because ∇²J ≈ 1e15 there; ``criterion`` in the result's
   ``extra`` says which test held. Finished ("stalled") when neither direction decreases J.

Bounds and path constraints: a box lbw ≤ w ≤ ubw switches to :func:`bounded_whole_solve_function`
(projected Newton, one compiled Function as well); inequality rows h ≤ 0 are handled by the
augmented-Lagrangian outer loop of :mod:`workbench.core.solvers.bounded`, written as one Function
around the projected solve (:mod:`workbench.core.solvers.al_whole_solve`: λ, ρ enter it as
parameters [p; λ; ρ], at most al_max_outer outer iterations), so a solve is still one compiled
call — and one Function :mod:`workbench.export` can write as C (:meth:`NewtonCompiled.solve_function`).
Without bounds and h the Function below is built exactly as before.

``converged`` is true only if ‖∇J(w*)‖∞ ≤ gtol or the Newton step criterion held; otherwise
the result has success=False (status "max_iter" or "stalled") — never hidden. With the same
gtol/xtol the optimum is the one "gradient-newton" reaches by its Python loop.
"""
from __future__ import annotations

import time
from functools import lru_cache

import casadi as ca
import numpy as np

from workbench.core.compile import FAST_FLAGS, compile_function, persistent_function
from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations.base import NLP
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish
from workbench.core.solvers.al_whole_solve import RESULT_STATUS, al_solve_function
from workbench.core.solvers.bounded import AL_OPTIONS, augmented_nlp, check_al_options, needs_bounded_path
from workbench.core.solvers.gradient_newton import _unconstrained_only
from workbench.core.solvers.newton_whole_solve import (_CRITERION, _STATUS, bounded_whole_solve_function,
                                                      whole_solve_function)

__all__ = ["NewtonCompiled", "whole_solve_function"]


@lru_cache(maxsize=1)
def _builder_source() -> str:
    """The source of the modules that build the whole-solve Function: a kept Function is stale
    when any of them changed."""
    import inspect
    import sys
    names = ("workbench.core.solvers.newton_compiled", "workbench.core.solvers.newton_whole_solve",
             "workbench.core.solvers.al_whole_solve", "workbench.core.solvers.bounded", "workbench.core.linalg")
    return "\n".join(inspect.getsource(sys.modules[n]) for n in names if n in sys.modules)


def check_newton_options(o: dict, positive: tuple[str, ...]) -> None:
    """The option checks the compiled Newton solvers share: max_iter and backtracks positive
    integers, the ``positive`` keys finite and > 0, pd_tol finite and ≥ 0, the AL options."""
    for key in ("max_iter", "backtracks", "rti_steps"):
        if isinstance(o[key], bool) or int(o[key]) != o[key] or o[key] < 1:
            raise ValueError(f"{key}: must be a positive integer, got {o[key]!r}")
    for key in positive:
        if not (np.isfinite(o[key]) and o[key] > 0):
            raise ValueError(f"{key}: must be a finite number > 0, got {o[key]!r}")
    if not (np.isfinite(o["pd_tol"]) and o["pd_tol"] >= 0):
        raise ValueError(f"pd_tol: must be a finite number >= 0, got {o['pd_tol']!r}")
    check_al_options(o)


def newton_steps(o: dict) -> int:
    """K of the whole solve: ``rti_steps`` in the real-time iteration, else ``max_iter``."""
    return int(o["rti_steps"] if o["rti"] else o["max_iter"])


def check_rti(o: dict, nlp: NLP) -> None:
    """The real-time iteration is a fixed number of Newton steps; an NLP with rows h needs the
    augmented-Lagrangian outer loop, which is not: ValueError before anything is built."""
    if o["rti"] and nlp.n_h:
        raise ValueError("rti: the real-time iteration (a fixed number of Newton steps) does not cover path "
                         "constraints or state bounds, whose augmented-Lagrangian outer loop runs until feasible; "
                         "use rti=False")


@SOLVERS.register("newton-compiled")
class NewtonCompiled(Solver):
    """K = max_iter safeguarded Newton steps (Cauchy fallback where ∇²J is not positive
    definite, Armijo backtracking) on the embedded NLP, as one compiled CasADi Function.

    Options: max_iter (K), gtol (‖∇J‖∞), xtol (Newton step), ftol (Newton decrement relative
    to |J|), armijo, backtracks, pd_tol, hessian ("every-step": Newton; "once-per-solve": ∇²J
    at the first step only, chord steps after it — the same optimum, since the gradient stays
    exact, for one Hessian per solve; measured on SCARA set 1 it needed 4 steps instead of 2 and
    was ≈3× slower, so it is off by default),
    cauchy_radius; jit (True: compile to C with ``flags`` and cache on disk; False: the same
    Function in CasADi's virtual machine); rti (the real-time iteration: exactly ``rti_steps``
    Newton steps per call, default 1, from the warm start — the shifted previous solution in
    a receding horizon, as acados' SQP-RTI; the status of a call no convergence test ended is
    "rti", stopped by design, not success, with its stationarity and violation reported).
    Compile time is kept in ``extra["compile"]`` of each result and never counted in a solve;
    ``solver_time`` is the compiled call alone, ``wall_time`` the whole run up to result
    assembly. The violation and trajectories of the result come out of the same compiled call
    (no second Function call as in ``finish``).
    """

    #: the whole solve is one Function, so compiling it removes the VM's interpretation of every
    #: step (measured on the 21-state chain: riccati-newton ≈ 0.24 s per solve in the VM, ≈ 10× less compiled)
    jit_speedup = 10.0

    options = {"max_iter": 20, "gtol": 1e-9, "xtol": 1e-12, "ftol": 1e-14, "armijo": 1e-4, "backtracks": 20,
               "pd_tol": 0.0, "cauchy_radius": 1.0, "hessian": "every-step", "jit": True, "flags": FAST_FLAGS,
               "rti": False, "rti_steps": 1, **AL_OPTIONS}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return _unconstrained_only(nlp)

    def __init__(self, **options) -> None:
        super().__init__(**options)
        o = self.opts
        check_newton_options(o, ("gtol", "xtol", "ftol", "armijo", "cauchy_radius"))
        if o["hessian"] not in ("every-step", "once-per-solve"):
            raise ValueError(f"hessian: expected 'every-step' or 'once-per-solve', got {o['hessian']!r}")

    def key(self) -> str:
        return f"newton-compiled:{sorted((k, str(v)) for k, v in self.opts.items())}"

    @classmethod
    def whole_solve(cls, nlp: NLP, options: dict, with_trajectories: bool = True,
                    with_stationarity: bool = True) -> ca.Function:
        """The whole solve with ``options`` (defaults filled in), uncompiled — the hook through
        which :mod:`workbench.loop.compiled` puts a solver's whole solve into its cycle."""
        o = {**cls.options, **options}
        return whole_solve_function(nlp, newton_steps(o), o["gtol"], o["xtol"], o["armijo"], int(o["backtracks"]),
                                    o["pd_tol"], o["cauchy_radius"], o["ftol"], with_trajectories=with_trajectories,
                                    hessian=o["hessian"], with_stationarity=with_stationarity)

    @classmethod
    def inner_solve(cls, nlp: NLP, o: dict, with_trajectories: bool = True) -> ca.Function:
        """The Newton solve of ``nlp`` with the options ``o`` (defaults filled in): projected
        (:func:`bounded_whole_solve_function`) on the augmented subproblem (p → [p; λ; ρ]) where
        there is a box or h, else :meth:`whole_solve`."""
        if not needs_bounded_path(nlp):
            return cls.whole_solve(nlp, o, with_trajectories)
        return bounded_whole_solve_function(augmented_nlp(nlp), newton_steps(o), o["gtol"], o["xtol"],
                                            o["armijo"], int(o["backtracks"]), o["pd_tol"], o["cauchy_radius"],
                                            o["ftol"], o["eps_active"])

    @classmethod
    def solve_function(cls, nlp: NLP, options: dict) -> ca.Function:
        """The whole solve as the ONE Function this solver compiles and calls (and
        :mod:`workbench.export` writes as C): :meth:`inner_solve`, inside the
        augmented-Lagrangian outer loop (:func:`al_solve_function`, at most al_max_outer
        iterations) where the NLP has inequality rows h."""
        o = {**cls.options, **options}
        if not nlp.n_h:
            return cls.inner_solve(nlp, o)
        return al_solve_function(nlp, cls.inner_solve(nlp, o, with_trajectories=False), o)

    #: keep the built solve Function in the compile cache (:func:`~workbench.core.compile.persistent_function`):
    #: the dense Hessian's unrolled Cholesky makes its construction slow on large problems
    persist_symbolic = True

    def symbolic(self, nlp: NLP) -> tuple[ca.Function, float]:
        """(the uncompiled solve Function, its build time [s]), built once per NLP and option set
        whatever ``jit`` and ``flags`` say, so a compiled build after a VM one reuses it; with
        ``persist_symbolic`` loaded from the compile cache where an earlier run built it (keyed by
        the NLP's expressions and bounds, the options and the source of the modules that build it)."""
        opts = sorted((k, str(v)) for k, v in self.opts.items() if k not in ("jit", "flags"))
        key = f"{self.name}:symbolic:{opts}"

        def build():
            t0 = time.perf_counter()
            if not self.persist_symbolic:
                return self.solve_function(nlp, self.opts), time.perf_counter() - t0
            expressions = ca.Function("nlp", [nlp.w, nlp.p], [nlp.f, nlp.h, nlp.g])
            identity = "\n".join([expressions.serialize(), repr(nlp.lbw.tolist()), repr(nlp.ubw.tolist()),
                                   repr(nlp.h_scale.tolist()), self.name, repr(opts), _builder_source()])
            fn, _ = persistent_function(f"{self.name}_solve", identity, lambda: self.solve_function(nlp, self.opts))
            return fn, time.perf_counter() - t0
        return nlp.function(key, build)

    def prepare(self, nlp: NLP) -> None:
        check_rti(self.opts, nlp)

        def build():
            o = self.opts
            fn, build_time = self.symbolic(nlp)
            info = {"mode": "vm", "symbolic_time": build_time}
            if o["jit"]:
                fn, ci = compile_function(fn, tuple(o["flags"]))
                info.update(mode=ci.mode, key=ci.key, codegen_time=ci.codegen_time, compile_time=ci.compile_time,
                            load_time=ci.load_time, reason=ci.reason)
            return BufferedFunction(fn), info
        self._fn, self.compile_info = nlp.function(self.key(), build)
        self._label = nlp.label()

    def _run_bounded(self, nlp: NLP, w0, p) -> SolveResult:
        """Box and/or h: the compiled projected solve, inside the AL outer loop when h exists
        (both one compiled call)."""
        tic = time.perf_counter()
        fn = self._fn
        fn.args[0][:] = w0
        fn.args[1][:] = p
        t = time.perf_counter()
        fn._eval()
        solver_time = time.perf_counter() - t
        if nlp.n_h:
            ok, its, code, outer, measure, rho = fn.outputs[1].tolist()
            status, ok = RESULT_STATUS[int(code)], bool(ok)
            extra = {"outer_iterations": int(outer), "multipliers": fn.outputs[2].copy(), "rho": rho,
                     "al_measure": measure}
        else:
            J, conv, its, code, gn, _, finite = fn.outputs[1].tolist()
            status = "non_finite" if not finite else ("converged" if conv else _STATUS.get(int(code), "max_iter"))
            ok = bool(conv) and bool(finite)
            extra = {"stationarity": gn, "rti": bool(self.opts["rti"])}
            if self.opts["rti"] and status == "max_iter":
                status = "rti"
        w = fn.outputs[0].copy()
        msg = {"converged": "converged (projected gradient / augmented Lagrangian tests)",
               "max_iter": f"not converged within {self.opts['max_iter']} Newton steps",
               "rti": (f"real-time iteration: stopped by design after {newton_steps(self.opts)} Newton step(s); "
                       f"projected-gradient stationarity {extra.get('stationarity', float('nan')):.3g}"),
               "max_outer": f"augmented Lagrangian not converged within {self.opts['al_max_outer']} outer iterations",
               "stalled": "stalled: no decrease along the projected Newton or Cauchy direction",
               "non_finite": "non-finite cost or controls"}.get(status, status)
        return finish(nlp, self.name, w, p, success=ok, status=status, message=msg, iterations=int(its),
                      wall_time=time.perf_counter() - tic, solver_time=solver_time, compile=self.compile_info, **extra)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        if needs_bounded_path(nlp):
            return self._run_bounded(nlp, w0, p)
        return self._run_whole(nlp, w0, p)

    def _run_whole(self, nlp: NLP, w0, p) -> SolveResult:
        """One call of the whole-solve Function; the result from its outputs."""
        tic = time.perf_counter()
        fn = self._fn
        fn.args[0][:] = w0
        fn.args[1][:] = p
        t_call = time.perf_counter()
        fn._eval()
        solver_time = time.perf_counter() - t_call
        out = fn.outputs
        w = out[0].copy()
        J, conv, steps, code, gn, viol, finite = out[1].tolist()
        converged, it, code, finite = conv != 0.0, int(steps), int(code), finite != 0.0
        wall = time.perf_counter() - tic
        if not finite:
            status, msg = "non_finite", "non-finite cost or controls"
        elif converged:
            status, msg = "converged", "converged"
        else:
            status = _STATUS.get(code, "max_iter")
            if status == "max_iter" and self.opts["rti"]:
                status, msg = "rti", (f"real-time iteration: stopped by design after {newton_steps(self.opts)} Newton "
                                      f"step(s); stationarity ‖∇J‖∞ = {gn:.3g}, violation {viol:.3g}")
            elif status == "max_iter":
                msg = f"not converged within {self.opts['max_iter']} Newton steps (‖∇J‖∞ = {gn:.3g})"
            else:
                msg = f"stalled: no decrease along the Newton or Cauchy direction (‖∇J‖∞ = {gn:.3g})"
        # The result is assembled from the same call's outputs (violation and trajectories were
        # evaluated in C by nlp.defects / nlp.decode at w*), the same quantities solvers.base.finish
        # computes with a second Function call.
        res = SolveResult(success=converged and finite and viol <= nlp.feasibility_tol, status=status, message=msg, cost=J,
                          max_violation=viol, iterations=it, wall_time=wall, w=w,
                          formulation=self._label, solver=self.name, solver_time=solver_time,
                          extra={"gradient_norm": gn, "stationarity": gn,
                                 "criterion": _CRITERION.get(code, "gtol" if converged else "none"),
                                 "compile": self.compile_info, "rti": bool(self.opts["rti"])})
        if nlp.is_horizon:
            res.q, res.qd, res.u = out[2].copy(), out[3].copy(), out[4].copy()
        else:
            res.x = w.copy()
        return res
