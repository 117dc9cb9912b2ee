"""Solver "riccati-newton": the exact Newton step of the embedded (single-shooting) NLP by a
backward Riccati recursion over the stages — O(HL) per step, a build independent of HL — as one
CasADi Function (:mod:`workbench.core.solvers.riccati_whole_solve`, its stage pieces in
:mod:`~workbench.core.solvers.riccati_stages`), with the gap-tolerant multiple-shooting phase of
:mod:`~workbench.core.solvers.riccati_gaps` for cold starts (option ``shooting``).
"""
from __future__ import annotations

import dataclasses
import time

import casadi as ca

from workbench.core.compile import compile_function
from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations.base import NLP
from workbench.core.solvers import riccati_gaps
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult
from workbench.core.solvers.bounded import AL_OPTIONS
from workbench.core.solvers.newton_compiled import NewtonCompiled, check_newton_options, check_rti, newton_steps
from workbench.core.solvers.riccati_whole_solve import applies, whole_solve_function

__all__ = ["RiccatiNewton", "whole_solve_function", "SHOOTING"]

#: the values of option ``shooting`` (see :class:`RiccatiNewton`)
SHOOTING = ("single", "multiple", "auto")


@SOLVERS.register("riccati-newton")
class RiccatiNewton(NewtonCompiled):
    """K = max_iter Newton steps of the embedded NLP, each by a Riccati recursion over the stages
    (see the module docstring), as one CasADi Function: compiled (jit=True, ``flags``, cached on
    disk) or in CasADi's virtual machine (jit=False). Options as "newton-compiled" (max_iter,
    gtol, xtol, ftol, armijo, backtracks, pd_tol, cauchy_radius, jit, flags, rti, rti_steps) and
    its augmented-Lagrangian ones (eps_active: ε₀ of the active set; al_rho0, al_rho_max, al_tol,
    al_max_outer); regularize (default True: the Levenberg–Marquardt shift of a stage's Q_uu
    where it is not positive definite, :mod:`workbench.core.solvers.riccati_stages`; False: the
    Cauchy step there, as newton-compiled); shooting ("single": the single-shooting solve
    alone; "multiple": the gap-tolerant multiple-shooting phase of
    :mod:`~workbench.core.solvers.riccati_gaps` from w0, then the single-shooting solve from its
    controls; "auto", the default: the single-shooting solve, and where it does not succeed the
    same restart from w0 — the iterations and time of both attempts are counted; the phase
    covers problems without rows h (a control box by log-barrier problems), elsewhere "auto" is
    "single"). Build and
    compile time grow with log10 HL only; they are kept in ``extra["compile"]`` and never
    counted in a solve."""

    persist_symbolic = False  # its build is fast (≈ 1 s at any HL) and rests on the problem's stage functions

    options = {**{k: NewtonCompiled.options[k] for k in ("max_iter", "gtol", "xtol", "ftol", "armijo", "backtracks",
                                                         "pd_tol", "cauchy_radius", "jit", "flags", "rti", "rti_steps",
                                                         *AL_OPTIONS)},
               "regularize": True, "shooting": "auto"}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return applies(nlp)

    def __init__(self, **options) -> None:
        Solver.__init__(self, **options)
        check_newton_options(self.opts, ("gtol", "xtol", "ftol", "armijo", "cauchy_radius", "eps_active"))
        if self.opts["shooting"] not in SHOOTING:
            raise ValueError(f"solver 'riccati-newton': option shooting: expected one of {list(SHOOTING)}, "
                             f"got {self.opts['shooting']!r}")

    def key(self) -> str:
        return f"riccati-newton:{sorted((k, str(v)) for k, v in self.opts.items())}"

    @classmethod
    def whole_solve(cls, nlp: NLP, options: dict, with_trajectories: bool = True,
                    with_stationarity: bool = True) -> ca.Function:
        """The whole solve with ``options`` (defaults filled in) — the hook of the compiled loop."""
        o = {**cls.options, **options}
        return whole_solve_function(nlp, newton_steps(o), o["gtol"], o["xtol"], o["armijo"], int(o["backtracks"]),
                                    o["pd_tol"], o["cauchy_radius"], o["ftol"], o["eps_active"],
                                    with_trajectories=with_trajectories, regularize=bool(o["regularize"]),
                                    with_stationarity=with_stationarity)

    @classmethod
    def inner_solve(cls, nlp: NLP, o: dict, with_trajectories: bool = True) -> ca.Function:
        """The staged solve itself: the box is projected inside it, p → [p; λ; ρ] where h exists."""
        return cls.whole_solve(nlp, o, with_trajectories)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        if nlp.n_h:  # the AL outer loop (one compiled Function) around the staged subproblem solve
            return self._run_bounded(nlp, w0, p)
        if self._gaps is None:
            return self._run_whole(nlp, w0, p)  # the box alone is projected inside the Function
        tic = time.perf_counter()
        first = None
        if self.opts["shooting"] == "auto":
            first = self._run_whole(nlp, w0, p)
            if first.success:
                first.extra["shooting"] = {"mode": "single", "restarted": False}
                return first
        phase = riccati_gaps.gap_tolerant_phase(self._gaps, w0, p, int(self.opts["max_iter"]))
        res = self._run_whole(nlp, phase.w, p)
        res.iterations += phase.iterations + (first.iterations if first is not None else 0)
        res.wall_time = time.perf_counter() - tic
        res.solver_time = res.wall_time
        res.extra["shooting"] = {"mode": "multiple", "restarted": first is not None,
                                 "gap_phase_iterations": phase.iterations, "gap_phase_status": phase.status,
                                 "gap_phase_gap": phase.gap}
        if not res.success:
            res.message = (f"{res.message} (after the gap-tolerant multiple-shooting phase: {phase.status}, "
                           f"{phase.iterations} step(s), gaps ‖d‖∞ = {phase.gap:.3g}"
                           + (f"; the single-shooting solve before it: {first.status})" if first is not None else ")"))
        return res

    def _gap_functions(self, nlp: NLP):
        """The gap-tolerant phase's Functions where ``shooting`` asks for it and it applies (else None)."""
        o = self.opts
        ok, why = riccati_gaps.applies(nlp)
        if o["shooting"] == "multiple":
            if o["rti"]:
                raise ValueError("shooting='multiple': the real-time iteration is a fixed number of single-shooting "
                                 "Newton steps; use shooting='single' (or 'auto') with rti=True")
            if not ok:
                raise ValueError(f"shooting='multiple': {why}; use shooting='single' or 'auto'")
        if o["shooting"] == "single" or o["rti"] or not ok:
            return None

        def build():
            fns = riccati_gaps.gap_functions(nlp)
            wrap = (lambda f: compile_function(f, tuple(o["flags"]))[0]) if o["jit"] else (lambda f: f)
            return dataclasses.replace(fns, **{k: BufferedFunction(wrap(getattr(fns, k)))
                                               for k in ("rollout", "merit", "direction")})
        return nlp.function(f"{self.key()}:gaps", build)

    def prepare(self, nlp: NLP) -> None:
        check_rti(self.opts, nlp)
        self._gaps = self._gap_functions(nlp)

        def build():
            o = self.opts
            fn, symbolic_time = self.symbolic(nlp)  # built once, whatever jit says
            info = {"mode": "vm", "symbolic_time": symbolic_time}
            if o["jit"]:
                fn, ci = compile_function(fn, tuple(o["flags"]))
                info.update(mode=ci.mode, key=ci.key, codegen_time=ci.codegen_time, compile_time=ci.compile_time,
                            load_time=ci.load_time, reason=ci.reason)
            return BufferedFunction(fn), info
        self._fn, self.compile_info = nlp.function(self.key(), build)
        self._label = nlp.label()
