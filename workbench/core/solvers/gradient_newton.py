"""Gradient descent with adaptive step that hands over to Newton's method (§3.3.2, Thesis II),
and the thesis' plain gradient descent (§3.3.1) — both for an NLP without equality rows (the
embedded formulation's).

Derivatives are exact (CasADi AD): one Function returns J, ∇J and ∇²J, built once per NLP.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_if
from workbench.core.fastcall import BufferedFunction
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, Timer, finish
from workbench.core.solvers.bounded import (AL_OPTIONS, active_set, augmented_lagrangian, augmented_nlp,
                                            check_al_options, clip, needs_bounded_path, projected_gradient)
from workbench.core.solvers.finite_difference import GRADIENTS, ForwardDifferenceHessian, forward_difference
from workbench.core.solvers.minimum_seeking import minimum_seeking

#: values of gradient-newton's ``seeking`` option (see :class:`GradientNewton`)
SEEKINGS = ("armijo", "thesis")


def _unconstrained_only(nlp: NLP) -> tuple[bool, str]:
    """The Newton family needs an NLP without equality constraints (the embedded formulation);
    bounds and inequality rows are handled (:mod:`workbench.core.solvers.bounded`)."""
    if nlp.n_g:
        return False, "needs an unconstrained NLP, no equality constraints (the embedded formulation; bounds and path constraints are handled)"
    return True, ""


def projected_newton(fg, fgh, w, p, lb, ub, o, newton: bool = True) -> dict:
    """Minimise J over the box lb ≤ w ≤ ub from w (:mod:`workbench.core.solvers.bounded`):
    Newton on the free variables where H_FF is positive definite, the Cauchy step along the free
    gradient where it is not (both on the projected Armijo arc), projected gradient steps with
    gradient-newton's adaptive α where neither decreases J (or always, with ``newton=False``). Converged when the projected gradient ‖w − P(w − ∇J)‖∞ ≤ gtol, or the
    free Newton step / decrement is negligible while the active part is stationary."""
    w = clip(np.asarray(w, float), lb, ub)
    alpha = float(o["alpha0"]) if "alpha0" in o else float(o["alpha_max"])
    floor = float(o.get("alpha_min", o["alpha_max"] * o.get("alpha_floor_ratio", 1e-2)))
    newton_steps = gd_steps = cauchy_steps = 0
    status, ok, it = "max_iter", False, 0
    J, g = (float(v[0]) if k == 0 else v.copy() for k, v in enumerate(fg(w, p)))
    while it < int(o["max_iter"]):
        if not np.isfinite(J) or not np.all(np.isfinite(g)):
            status = "non_finite"
            break
        pg = projected_gradient(w, g, lb, ub)
        pgn = float(np.max(np.abs(pg), initial=0.0))
        if pgn <= o["gtol"]:
            status, ok = "converged", True
            break
        it += 1
        act = active_set(w, g, lb, ub, min(o["eps_active"], pgn))
        free = ~act
        d = None
        if newton and free.any():
            H = fgh(w, p)[2]
            HF = H[np.ix_(free, free)]
            is_newton = True
            try:
                np.linalg.cholesky(HF)
                dF = -np.linalg.solve(HF, g[free])
            except np.linalg.LinAlgError:
                is_newton = False
                # ∇²J not positive definite on the free variables: the Cauchy step, the minimiser of
                # the quadratic model along −g (as newton-compiled), capped at ‖w‖ + 1 — a gradient
                # step of the right length where the adaptive α would crawl (an obstacle's AL
                # subproblem is indefinite for many steps)
                gF = g[free]
                curv = float(gF @ HF @ gF)
                cap = (1.0 + np.linalg.norm(w)) / max(np.linalg.norm(gF), 1e-300)
                dF = -(min(float(gF @ gF) / curv, cap) if curv > 0 else cap) * gF
            if dF is not None:
                d = np.zeros_like(w)
                d[free] = dF
                d[act] = -pg[act]
                act_stationary = float(np.max(np.abs(pg[act]), initial=0.0)) <= o["gtol"]
                if is_newton and act_stationary and (np.linalg.norm(dF) <= o["xtol"] * (1 + np.linalg.norm(w))
                                       or 0.5 * float(g[free] @ -dF) <= o["decrement_tol"] * max(abs(J), 1.0)):
                    status, ok = "converged", True
                    break
                step = 1.0
                for _ in range(int(o["backtracks"])):
                    wt = clip(w + step * d, lb, ub)
                    Jn, gn = fg(wt, p)
                    if float(Jn[0]) <= J + o["armijo"] * float(g @ (wt - w)):
                        w, J, g = wt, float(Jn[0]), gn.copy()
                        newton_steps += is_newton
                        cauchy_steps += not is_newton
                        break
                    step *= 0.5
                else:
                    d = None
                if d is not None:
                    continue
        wn = clip(w - alpha * g, lb, ub)
        Jn, gn = fg(wn, p)
        if float(Jn[0]) < J:
            w, J, g = wn, float(Jn[0]), gn.copy()
            alpha = min(alpha * 1.2, o["alpha_max"]) if newton else alpha
        else:
            alpha = max(alpha / (1.2 if newton else 2.0), floor)
        gd_steps += 1
    return {"w": w, "J": J, "converged": ok, "status": status, "iterations": it,
            "newton_steps": newton_steps, "gradient_steps": gd_steps + cauchy_steps}


def run_bounded(solver, nlp: NLP, w0, p, newton: bool) -> SolveResult:
    """gradient-newton / gradient-descent on an NLP with a box and/or h ≤ 0: projected steps,
    an augmented-Lagrangian outer loop for h (:mod:`workbench.core.solvers.bounded`)."""
    o = solver.opts
    inner_nlp = augmented_nlp(nlp)
    _, fg, fgh = derivative_functions(inner_nlp, bool(o["jit"]))
    counts = {"newton_steps": 0, "gradient_steps": 0}
    with Timer() as t:
        if nlp.n_h:
            def inner(w, pe):
                r = projected_newton(fg, fgh, w, pe, nlp.lbw, nlp.ubw, o, newton)
                counts["newton_steps"] += r["newton_steps"]
                counts["gradient_steps"] += r["gradient_steps"]
                return r["w"], r["converged"], r["iterations"], r["status"]
            al = augmented_lagrangian(nlp, inner, w0, p, o)
            w, ok, status, its = al["w"], al["converged"], al["status"], al["inner"]
            extra = {"outer_iterations": al["outer"], "multipliers": al["multipliers"], "rho": al["rho"],
                     "al_measure": al["measure"]}
        else:
            r = projected_newton(fg, fgh, w0, p, nlp.lbw, nlp.ubw, o, newton)
            w, ok, status, its = r["w"], r["converged"], r["status"], r["iterations"]
            counts.update(newton_steps=r["newton_steps"], gradient_steps=r["gradient_steps"])
            extra = {}
    msg = {"converged": "converged (projected gradient / augmented Lagrangian tests)",
           "max_iter": f"not converged within {o['max_iter']} iterations",
           "max_outer": f"augmented Lagrangian not converged within {o['al_max_outer']} outer iterations",
           "non_finite": "non-finite cost or gradient"}.get(status, status)
    return finish(nlp, solver.name, w, p, success=ok, status=status, message=msg, iterations=its,
                  wall_time=t.elapsed, **counts, **extra)


def derivative_functions(nlp: NLP, jit: bool = False,
                         fd_step: float | None = None) -> tuple[BufferedFunction, BufferedFunction, Any]:
    """(J), (J, ∇J) and (J, ∇J, ∇²J) of (w, p) as buffered CasADi Functions, cached on the NLP;
    with ``jit`` compiled to C and cached on disk (:func:`workbench.core.compile.compiled_if`), so a
    second run loads them instead of compiling again. ``fd_step``: the thesis' estimate instead —
    ∇J by forward differences of J (one Function, :mod:`workbench.core.solvers.finite_difference`)
    and ∇²J by forward differences of that estimate (:class:`ForwardDifferenceHessian`)."""
    def symbolic():  # built once per NLP, whatever jit says
        grad = ca.gradient(nlp.f, nlp.w)
        hess = ca.densify(ca.hessian(nlp.f, nlp.w)[0])
        return (ca.Function("J", [nlp.w, nlp.p], [nlp.f]), ca.Function("J_grad", [nlp.w, nlp.p], [nlp.f, grad]),
                ca.Function("J_grad_hess", [nlp.w, nlp.p], [nlp.f, grad, hess]))

    def build():
        if fd_step is not None:
            f = ca.Function("J", [nlp.w, nlp.p], [nlp.f])
            n = nlp.w.numel()
            fd = forward_difference(f, n, fd_step)
            fg = ca.Function("J_grad", [nlp.w, nlp.p], [fd(nlp.w, nlp.p)[0], fd(nlp.w, nlp.p)[1].T])
            fg = BufferedFunction(compiled_if(fg, jit))
            return BufferedFunction(compiled_if(f, jit)), fg, ForwardDifferenceHessian(fg, n, fd_step)
        return tuple(BufferedFunction(compiled_if(fn, jit)) for fn in nlp.function("derivatives:symbolic", symbolic))
    return nlp.function(f"derivatives:jit={jit}" + ("" if fd_step is None else f":fd={fd_step!r}"), build)


@SOLVERS.register("gradient-newton")
class GradientNewton(Solver):
    """Adaptive-step gradient descent (α ×1.2 on decrease, ÷1.2 on increase, within
    [α_min, α_max]) that switches to Newton's method with the exact Hessian wherever ∇²J is
    positive definite; Newton steps use Armijo backtracking. Converged when ‖∇J‖∞ ≤ gtol or
    the Newton step is below xtol·(1 + ‖w‖), or the Newton decrement gᵀ(∇²J)⁻¹g/2 — the predicted
    decrease of J — is below decrement_tol·|J| (Boyd & Vandenberghe §9.5.1). The last test
    certifies optima whose gradient cannot reach gtol in floating point, e.g. forces sitting in
    the smoothed kink of |F| (P_F = 1), where ‖∇J‖ stays ≈ 1e3 at the optimum.

    ``step_stop`` is Table 3.5's α_min, "stopping limit in minimum seeking" (§3.3.2 II: raising
    it to 0.1 gives "a less precise approximation of the local minimum" for less time). Reading:
    the smallest accepted step length of the damped Newton step once the Newton phase has begun
    (at least one Newton step accepted); when the line search would then have to go below it,
    minimum seeking stops there (status "step_limit", counted as a success, as the thesis does).
    Before the transition a failed Newton line search falls back to gradient steps as usual.
    None (default) disables it. ``alpha_min``/``alpha_max`` bound the gradient step.

    ``seeking="thesis"`` runs the thesis' own minimum seeking instead (:func:`minimum_seeking`):
    one step factor α kept across iterations, stopping when α < ``step_stop`` (α_min; 1e-2 when
    not given) — status "alpha_min", counted as the method's own stop (a success, as the thesis
    uses its result) — or at ``max_iter``; no gradient test. ``gradients="finite-difference"``
    estimates ∇J and ∇²J by forward differences of ``fd_step`` (the thesis' derivative
    estimate) in either mode.

    Bounds and path constraints (control/state bounds, c(q, q̇, u) ≤ 0): projected Newton on
    the box and an augmented-Lagrangian outer loop for h (:mod:`workbench.core.solvers.bounded`;
    options ``al_*``, ``eps_active``); ``max_iter`` then counts per inner solve. Without them
    the iteration above runs unchanged."""

    options = {"alpha_max": 1e-2, "alpha_min": 1e-12, "alpha0": 1e-6, "max_iter": 200, "gtol": 1e-9,
               "xtol": 1e-12, "decrement_tol": 1e-14, "armijo": 1e-4, "backtracks": 30, "step_stop": None,
               "jit": False, "seeking": "armijo", "alpha0_seek": 1.0, "gradients": "exact", "fd_step": 1e-3,
               **AL_OPTIONS}
    # In a closed loop each cycle starts warm; where the optimum sits at a kink of the force
    # penalty (|F|-type P_F = 1, or the dead zone ±Δ_u with p_u = 1.5) the Newton steps stall and
    # the default 200 iterations cost ~50 ms (Furuta) to ~1 s (SCARA) per cycle for no measurable
    # change of the trajectory (400 steps of furuta-lugre: RMS q^O − q equal to 3 digits with 30
    # and 200). The thesis capped its gradient descent at 1000 steps.
    cycle_max_iter = 30
    # J, ∇J and the dense ∇²J of the whole horizon in C: HL = 12 (SCARA set 1) compiles in
    # seconds, HL = 24 (set 2) is ~15 MB of C that gcc needs more than ten minutes for
    jit_max_horizon = 12

    def __init__(self, **options) -> None:
        super().__init__(**options)
        check_al_options(self.opts)
        o = self.opts
        if o["seeking"] not in SEEKINGS:
            raise ValueError(f"solver 'gradient-newton': seeking: expected one of {', '.join(SEEKINGS)}, "
                             f"got {o['seeking']!r}")
        if o["gradients"] not in GRADIENTS:
            raise ValueError(f"solver 'gradient-newton': gradients: expected one of {', '.join(GRADIENTS)}, "
                             f"got {o['gradients']!r}")
        if not o["fd_step"] > 0:
            raise ValueError(f"solver 'gradient-newton': fd_step: must be > 0, got {o['fd_step']}")
        if o["seeking"] == "thesis":
            if o["step_stop"] is None:
                o["step_stop"] = 1e-2  # Table 3.5's α_min
            if not 0 < o["step_stop"] < o["alpha0_seek"] <= 1:
                raise ValueError(f"solver 'gradient-newton': seeking 'thesis' needs 0 < step_stop < alpha0_seek ≤ 1, "
                                 f"got step_stop = {o['step_stop']}, alpha0_seek = {o['alpha0_seek']}")

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return _unconstrained_only(nlp)

    def _fd(self) -> float | None:
        return float(self.opts["fd_step"]) if self.opts["gradients"] == "finite-difference" else None

    def prepare(self, nlp: NLP) -> None:
        if needs_bounded_path(nlp):
            if self.opts["seeking"] != "armijo" or self._fd() is not None:
                raise ValueError("solver 'gradient-newton': seeking 'thesis' and finite-difference gradients are for "
                                 "an NLP without bounds or path constraints")
            derivative_functions(augmented_nlp(nlp), bool(self.opts["jit"]))
            return
        self._f, self._fg, self._fgh = derivative_functions(nlp, bool(self.opts["jit"]), self._fd())

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        if needs_bounded_path(nlp):
            return run_bounded(self, nlp, w0, p, newton=True)
        o = self.opts
        if o["seeking"] == "thesis":
            with Timer() as t:
                r = minimum_seeking(self._f, self._fg, self._fgh, w0.copy(), p, o)
            msg = {"alpha_min": f"stopped: α below α_min = {o['step_stop']} (the thesis' stopping limit)",
                   "max_iter": f"not stopped within {o['max_iter']} steps", "non_finite": "non-finite cost or gradient"}
            return finish(nlp, self.name, r["w"], p, success=r["status"] == "alpha_min", status=r["status"],
                          message=msg[r["status"]], iterations=r["iterations"], wall_time=t.elapsed, cost=r["J"],
                          accepted_steps=r["accepted_steps"], rejected_steps=r["rejected_steps"],
                          final_alpha=r["alpha"], gradient_norm=r["gradient_norm"], seeking="thesis",
                          gradients=o["gradients"])
        fg, fgh = self._fg, self._fgh
        w = w0.copy()
        alpha = float(o["alpha0"])
        newton_steps = gd_steps = 0
        status, ok, it = "max_iter", False, 0
        with Timer() as t:
            J, g = (float(v[0]) if k == 0 else v.copy() for k, v in enumerate(fg(w, p)))
            while it < int(o["max_iter"]):
                if not np.isfinite(J) or not np.all(np.isfinite(g)):
                    status = "non_finite"
                    break
                if np.max(np.abs(g), initial=0.0) <= o["gtol"]:
                    status, ok = "converged", True
                    break
                it += 1
                H = fgh(w, p)[2]
                try:
                    np.linalg.cholesky(H)  # raises where ∇²J is not positive definite
                    d = -np.linalg.solve(H, g)
                except np.linalg.LinAlgError:
                    d = None  # ∇²J not positive definite here: gradient phase
                if d is not None:
                    slope = float(g @ d)
                    if (np.linalg.norm(d) <= o["xtol"] * (1 + np.linalg.norm(w))
                            or -0.5 * slope <= o["decrement_tol"] * abs(J)):
                        status, ok = "converged", True
                        break
                    step = 1.0
                    for _ in range(int(o["backtracks"])):
                        Jn, gn = fg(w + step * d, p)
                        if float(Jn[0]) <= J + o["armijo"] * step * slope:
                            w, J, g = w + step * d, float(Jn[0]), gn.copy()
                            newton_steps += 1
                            break
                        step *= 0.5
                        if o["step_stop"] is not None and newton_steps and step < o["step_stop"]:
                            status, ok = "step_limit", True
                            break
                    else:
                        d = None  # no decrease along the Newton direction: take a gradient step
                    if status == "step_limit":
                        break
                    if d is not None:
                        continue
                wn = w - alpha * g
                Jn, gn = fg(wn, p)
                if float(Jn[0]) < J:
                    w, J, g = wn, float(Jn[0]), gn.copy()
                    alpha = min(alpha * 1.2, o["alpha_max"])
                else:
                    alpha = max(alpha / 1.2, o["alpha_min"])
                gd_steps += 1
        msg = {"converged": "converged", "max_iter": f"not converged within {o['max_iter']} iterations",
               "non_finite": "non-finite cost or gradient",
               "step_limit": f"stopped: the Newton line search needed a step below step_stop = {o['step_stop']}"}[status]
        return finish(nlp, self.name, w, p, success=ok, status=status, message=msg, iterations=it,
                      wall_time=t.elapsed, cost=J, newton_steps=newton_steps, gradient_steps=gd_steps)


@SOLVERS.register("gradient-descent")
class GradientDescent(Solver):
    """The thesis' gradient descent (§3.3.1): F ← F − α∇Φ with α = α_max = 1e-8 at most 1000
    steps; where a step does not decrease Φ, α is halved, down to α_max/100. Exact gradients
    (the thesis used finite differences). Converged when ‖∇Φ‖∞ ≤ gtol. With bounds: projected
    gradient steps, with path constraints: the augmented-Lagrangian outer loop
    (:mod:`workbench.core.solvers.bounded`); ``max_iter`` then counts per inner solve."""

    options = {"alpha_max": 1e-8, "alpha_floor_ratio": 1e-2, "max_iter": 1000, "gtol": 1e-9, "jit": False,
               **AL_OPTIONS}
    jit_max_horizon = GradientNewton.jit_max_horizon  # the same whole-horizon derivative Functions

    def __init__(self, **options) -> None:
        super().__init__(**options)
        check_al_options(self.opts)

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return _unconstrained_only(nlp)

    def prepare(self, nlp: NLP) -> None:
        if needs_bounded_path(nlp):
            derivative_functions(augmented_nlp(nlp), bool(self.opts["jit"]))
            return
        self._f, self._fg, _ = derivative_functions(nlp, bool(self.opts["jit"]))

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        if needs_bounded_path(nlp):
            return run_bounded(self, nlp, w0, p, newton=False)
        o = self.opts
        w = w0.copy()
        alpha, floor = o["alpha_max"], o["alpha_max"] * o["alpha_floor_ratio"]
        status, ok = "max_iter", False
        with Timer() as t:
            J, g = self._fg(w, p)
            J, g = float(J[0]), g.copy()
            for it in range(int(o["max_iter"])):
                if not np.isfinite(J):
                    status = "non_finite"
                    break
                if np.max(np.abs(g), initial=0.0) <= o["gtol"]:
                    status, ok = "converged", True
                    break
                wn = w - alpha * g
                Jn, gn = self._fg(wn, p)
                Jn = float(Jn[0])
                if Jn <= J:
                    w, J, g = wn, Jn, gn.copy()
                else:
                    alpha = max(alpha / 2, floor)
            else:
                it = int(o["max_iter"])
        msg = "converged" if ok else ("non-finite cost" if status == "non_finite" else f"not converged within {o['max_iter']} steps")
        return finish(nlp, self.name, w, p, success=ok, status=status, message=msg, iterations=it,
                      wall_time=t.elapsed, cost=J)
