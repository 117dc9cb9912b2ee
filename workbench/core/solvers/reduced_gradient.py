"""Newton–Raphson projection + Gram–Schmidt reduced gradient, no Lagrange multipliers (§2.1).

Columns [∂g_1/∂x | … | ∂g_K/∂x | −∂f/∂x] (eq. 2.3) are orthogonalised left to right; the last
column then is the reduced (negative) gradient, tangent to the constraint surface, and the
multipliers of (2.2) are never formed. A column whose norm becomes tiny is skipped (§2.1).

* On an NLP with the equality rows g_k themselves (multiple shooting, a static problem's g): the
  sequential version, one column per constraint g_k.
* On an NLP with one folded constraint G (``NLP.folded_constraint``): the single reduction, one
  column ∂G/∂x.

Each iteration: reduced-gradient step x ← x + a₂·r, then Newton–Raphson corrections
x ← x − a₁·Jᵀ(JJᵀ)⁻¹c until the constraint measure is within ε (for G: |G| ≤ ε; for the
K-constraint version: max_k |g_k| ≤ ε). The first phase is the same projection from the start
point (the thesis starts the toy problem at the unconstrained minimum). Defaults are Table 2.1;
``adaptive_step`` multiplies a₂ by 1.2 after a decrease of f and divides by 1.2 after an
increase (§3.4), within [a2_min, a2_max]; a step that increases f is then also rejected.

Trap (EXPERIMENTS.md): for G = Σg², ∇G → 0 on the surface, so the projection reaches only
|G| ≤ ε; the true violation max|g_k| is what the result reports.

Termination (success = converged and feasible)
----------------------------------------------
The method's own reduced gradient r is a stationarity measure only for the sequential version
on a feasible point. So convergence is tested on the TRUE problem: the true defects d (all K
of them, ``NLP.defects``) with their full Jacobian J_d,

    r_true = −∇f + J_dᵀ λ̂,  λ̂ = argmin ‖∇f − J_dᵀ λ‖   (the reduced gradient of all K constraints)

and success needs ‖r_true‖ ≤ gtol AND max|d| ≤ the problem's feasibility tolerance. When the
method's own test fires (‖r‖ ≤ gtol) on a point that is not feasible enough — with Table 2.1's
ε = 1e-2 the projection stops at max|g| ≈ 1e-2 — a least-squares Newton polish
w ← w − J_d⁺ d brings it onto the surface and from then on every projection aims at the
feasibility tolerance (``polish``; on by default).

Why the single-constraint reduction degenerates with K > 1 constraints: for
G = Σ|g_i|^β, ∇G = β Σ |g_i|^(β−1) sgn(g_i) ∇g_i → 0 as g → 0 whenever β > 1. (i) The
Newton–Raphson projection on G then converges only linearly (each step removes a fraction
≈ a₁/β of G's residual) and stops at |G| ≤ ε, i.e. max|g| ≈ ε^(1/β). (ii) The one Gram–Schmidt
column n̂ = ∇G/‖∇G‖ = J_dᵀs/‖J_dᵀs‖ (s_i = |g_i|^(β−1) sgn g_i) is set by the *ratios* of the
residuals, not by the constraint surface: it spans one direction of the K-dimensional normal
space, so K − 1 normal components of ∇f stay in r. At the constrained optimum ‖r‖ therefore
does not vanish — it stalls at 1e-1…1e-3 on the toy problem while the point is feasible and
optimal to 1e-6 — and n̂ swings with the residual pattern from step to step. What is done:
the iteration stays the thesis' single reduction (one column: its cost advantage is the point of
it), but stationarity is judged by r_true above (``check_every`` iterations, every one by
default), so a single-constraint run stops, and is reported successful, exactly when its point is
feasible and stationary for the true constraints.

Bounds and folded inequalities
------------------------------
A box lbw ≤ w ≤ ubw on the single reduction (the control bounds the single-constraint
formulation keeps; the sequential version with one column per defect does not take one) is held by
projection, as in Rosen's gradient projection: a variable on its bound whose reduced gradient
points outwards is *fixed* — its Gram–Schmidt rows and its gradient entry are zeroed, so the
reduced gradient is that of the free variables — every step and every Newton–Raphson correction
moves the free variables only and is clipped to the box. Inequality rows c_j ≤ 0 folded into G
(``NLP.folded_inequalities``) are enforced through G alone. Stationarity is then judged on the
true KKT conditions: with the defects d, the rows c that are active (c_j ≥ −10·tol) and μ ≥ 0,

    z = ∇f + J_dᵀλ + J_cᵀμ,   (λ, μ) = argmin ‖z_F‖ over the free variables F (μ ≥ 0),

and the residual is z on F, min(z_i, 0) on variables at a lower bound, max(z_i, 0) at an upper
one; success needs its norm ≤ gtol and the true violation (defects, c⁺, bounds) ≤ the feasibility
tolerance. Without a box and folded rows none of this runs and the iteration is unchanged.

``preset="table-2.1"`` runs the thesis' settings (a₁ = 0.5, a₂ = 1e-3, ε = 1e-2, Table 2.1)
without the polish: the thesis' algorithm as published, with the honest test deciding success;
the result says so in ``extra["preset"]``.

Gradients: exact (CasADi AD) by default. ``gradients="finite-difference"`` estimates ∇f and the
constraint Jacobian (∂g_k/∂x, or ∂G/∂x) the thesis' way, by forward differences of step
``fd_step`` (Table 2.1's "step length for gradient estimation δx" = 1e-3; Appendix A's
``gradient("G", x_act)``) — in the iteration and the Newton–Raphson corrections; the honest
termination test above keeps exact derivatives (it judges, it is not the algorithm).

History per reduced-gradient iteration: ``iteration_time`` (the step of Appendix A: gradients,
Gram–Schmidt, step, norm — before the corrections), ``corrections`` (Newton–Raphson steps that
pulled the point back onto the surface) and ``correction_time`` (their time, Figs. 2.4/2.8).
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_if
from workbench.core.fastcall import BufferedFunction
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish
from workbench.core.solvers.finite_difference import GRADIENTS, forward_difference


def gram_schmidt_reduce(columns: np.ndarray, last: np.ndarray, skip: float = 1e-12) -> np.ndarray:
    """Orthogonalise ``last`` against the columns of ``columns`` (n × K) sequentially (§2.1):
    each column is made orthogonal to the previous ones, then removed from ``last``.
    Columns whose remaining norm is below ``skip`` × their original norm are skipped."""
    basis: list[np.ndarray] = []
    r = last.astype(float, copy=True)
    for k in range(columns.shape[1]):
        a = columns[:, k].astype(float, copy=True)
        n0 = np.linalg.norm(a)
        for b in basis:
            a -= (b @ a) * b
        na = np.linalg.norm(a)
        if na <= skip * max(n0, 1e-300) or na == 0.0:
            continue
        a /= na
        basis.append(a)
        r -= (a @ r) * a
    return r


PRESETS = {"table-2.1": {"a1": 0.5, "a2": 1e-3, "eps": 1e-2, "polish": False}}
#: The defaults on a horizon problem (:meth:`ReducedGradient.defaults_for`): Table 2.1's ε = 1e-2
#: on G leaves defects of ≈ 0.1 and its 20000 fixed a₂ = 1e-3 steps take minutes per RHC step, so
#: a horizon NLP gets a tight projection, the adaptive step of §3.4 and 300 iterations (the
#: settings the Furuta comparison uses).
HORIZON_DEFAULTS = {"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True, "a2_min": 1e-12, "a2_max": 1e-3,
                    "max_iter": 300}


@SOLVERS.register("reduced-gradient")
class ReducedGradient(Solver):
    """Newton–Raphson + Gram–Schmidt reduced gradient (§2.1); Table 2.1 step sizes by default,
    the termination test of the module docstring; ``preset="table-2.1"`` for the thesis as is."""

    options = {"a1": 0.5, "a2": 1e-3, "eps": 1e-2, "gtol": 1e-6, "max_iter": 20000,
               "max_corrections": 1000, "adaptive_step": False, "a2_min": 1e-6, "a2_max": 1e-4, "jit": False,
               "preset": None, "polish": True, "check_every": 1, "polish_steps": 50, "gradients": "exact",
               "fd_step": 1e-3}

    def __init__(self, **options) -> None:
        preset = options.get("preset")
        if preset is not None:
            if preset not in PRESETS:
                raise ValueError(f"preset: unknown preset {preset!r}; known: {sorted(PRESETS)}")
            options = {**PRESETS[preset], **options}
        super().__init__(**options)
        if isinstance(self.opts["check_every"], bool) or int(self.opts["check_every"]) < 1:
            raise ValueError(f"check_every: must be a positive integer, got {self.opts['check_every']!r}")
        if self.opts["gradients"] not in GRADIENTS:
            raise ValueError(f"gradients: expected one of {', '.join(GRADIENTS)}, got {self.opts['gradients']!r}")
        step = self.opts["fd_step"]
        if isinstance(step, bool) or not (isinstance(step, (int, float)) and np.isfinite(step) and step > 0):
            raise ValueError(f"fd_step: must be a finite number > 0, got {step!r}")

    @classmethod
    def defaults_for(cls, nlp: NLP) -> dict:
        return dict(HORIZON_DEFAULTS) if nlp.is_horizon else {}

    @classmethod
    def make(cls, nlp: NLP, **options) -> "ReducedGradient":
        """A preset is the thesis' settings as a whole: it replaces the horizon defaults."""
        return cls(**options) if options.get("preset") is not None else super().make(nlp, **options)

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if nlp.n_g == 0:
            return False, "needs equality constraints (constrained or single-constraint formulation)"
        if nlp.n_h or (nlp.has_bounds and not nlp.folded_constraint):
            return False, ("handles equality constraints only, and bounds on the single reduction (no inequality "
                           "rows; the single-constraint formulation folds them into G): use the constrained "
                           "formulation with ipopt/sqp-osqp, or the embedded one with a Newton-family solver")
        return True, ""

    def prepare(self, nlp: NLP) -> None:
        fd = self.opts["gradients"] == "finite-difference"
        step = float(self.opts["fd_step"])

        def build():
            d = nlp.defects(nlp.w, nlp.p)
            c = nlp.folded_inequalities(nlp.w, nlp.p) if nlp.folded_inequalities is not None else ca.SX(0, 1)
            jit = bool(self.opts["jit"])  # compiled and disk-cached (workbench.core.compile)
            if fd:  # the thesis' estimate: forward differences of f and of g (or G)
                n = nlp.w.numel()
                fg = forward_difference(ca.Function("f", [nlp.w, nlp.p], [nlp.f]), n, step)
                gj = forward_difference(ca.Function("g", [nlp.w, nlp.p], [nlp.g]), n, step)
                fg = ca.Function("f_grad", [nlp.w, nlp.p], [fg(nlp.w, nlp.p)[0], fg(nlp.w, nlp.p)[1].T])
            else:
                fg = ca.Function("f_grad", [nlp.w, nlp.p], [nlp.f, ca.gradient(nlp.f, nlp.w)])
                gj = ca.Function("g_jac", [nlp.w, nlp.p], [nlp.g, ca.jacobian(nlp.g, nlp.w)])
            # the true state (defects, folded rows) is always judged on exact derivatives
            return (BufferedFunction(compiled_if(fg, jit)), BufferedFunction(compiled_if(gj, jit)),
                    BufferedFunction(compiled_if(ca.Function("d_jac", [nlp.w, nlp.p], [d, ca.jacobian(d, nlp.w)]), jit)),
                    BufferedFunction(compiled_if(ca.Function("c_jac", [nlp.w, nlp.p], [c, ca.jacobian(c, nlp.w)]), jit)))
        key = f"reduced-gradient:jit={self.opts['jit']}" + (f":fd={step!r}" if fd else "")
        self._fg, self._gj, self._dj, self._cj = nlp.function(key, build)
        self._lb, self._ub = np.asarray(nlp.lbw, float), np.asarray(nlp.ubw, float)
        self._boxed = bool(nlp.has_bounds)
        self._folded_rows = nlp.folded_inequalities is not None
        self._free = np.ones(nlp.n_w, bool)

    def _clip(self, w: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(w, self._lb), self._ub) if self._boxed else w

    def _pushing_out(self, w: np.ndarray, step: np.ndarray) -> np.ndarray:
        """Variables on a bound that ``step`` would move outwards (the ones to fix)."""
        if not self._boxed:
            return np.zeros(w.size, bool)
        eps = 1e-12 * np.maximum(1.0, np.abs(w))
        return ((w <= self._lb + eps) & (step < 0)) | ((w >= self._ub - eps) & (step > 0))

    def _residuals(self, w, p, tol):
        """The true residual vector [d; c⁺] and its Jacobian (c rows only where violated) and
        max|·| — what the polish drives to zero."""
        d, Jd = self._dj(w, p)
        d, Jd = d.reshape(-1).copy(), Jd.reshape(d.size, -1).copy()
        if self._folded_rows:
            c, Jc = self._cj(w, p)
            c, Jc = c.reshape(-1).copy(), Jc.reshape(c.size, -1).copy()
            viol = c > 0
            d, Jd = np.concatenate([d, c[viol]]), np.vstack([Jd, Jc[viol]])
        return d, Jd, float(np.max(np.abs(d), initial=0.0))

    def _bounded_true_state(self, w, p, gf, tol) -> tuple[float, float]:
        """(KKT residual norm, true violation) with bounds and folded rows (module docstring); the
        residual only where the point is feasible (∞ otherwise: nothing to certify there)."""
        d, Jd = self._dj(w, p)
        d, Jd = d.reshape(-1).copy(), Jd.reshape(d.size, -1).copy()
        viol = float(np.max(np.abs(d), initial=0.0))
        A, lo = Jd, np.full(d.size, -np.inf)
        if self._folded_rows:
            c, Jc = self._cj(w, p)
            c, Jc = c.reshape(-1).copy(), Jc.reshape(c.size, -1).copy()
            viol = max(viol, float(np.max(c, initial=0.0)))
            act = c >= -10 * tol
            A, lo = np.vstack([Jd, Jc[act]]), np.concatenate([lo, np.zeros(int(act.sum()))])
        if self._boxed:
            viol = max(viol, float(np.max(np.maximum(self._lb - w, w - self._ub), initial=0.0)))
        if viol > tol:
            return float("inf"), viol
        at_lo = self._boxed & (w <= self._lb + 1e-12 * np.maximum(1.0, np.abs(w)))
        at_hi = self._boxed & (w >= self._ub - 1e-12 * np.maximum(1.0, np.abs(w)))
        free = ~(at_lo | at_hi)
        mult = np.zeros(A.shape[0])
        if A.shape[0] and free.any():
            mult = np.linalg.lstsq(A[:, free].T, -gf[free], rcond=None)[0]
            if np.any(mult < lo):  # an active row pulls the wrong way: the sign-constrained fit
                from scipy.optimize import lsq_linear
                mult = lsq_linear(A[:, free].T, -gf[free], bounds=(lo, np.full(lo.size, np.inf))).x
        z = gf + A.T @ mult
        res = np.where(free, z, np.where(at_lo, np.minimum(z, 0.0), np.maximum(z, 0.0)))
        return float(np.linalg.norm(res)), viol

    def _true_state(self, w, p, gf) -> tuple[float, float]:
        """(‖r_true‖, max|d|): the reduced gradient of all true constraints, and the violation."""
        d, Jd = self._dj(w, p)
        d, Jd = d.reshape(-1).copy(), Jd.reshape(d.size, -1).copy()
        lam = np.linalg.lstsq(Jd.T, gf, rcond=None)[0]
        return float(np.linalg.norm(gf - Jd.T @ lam)), float(np.max(np.abs(d), initial=0.0))

    def _polish(self, w, p, tol) -> tuple[np.ndarray, int]:
        """Least-squares Newton on the true residuals (defects, violated folded rows): w ← w − J⁺ r
        on the free variables, clipped to the box, until max|r| ≤ tol."""
        for k in range(int(self.opts["polish_steps"])):
            r, J, worst = self._residuals(w, p, tol)
            if worst <= tol:
                return w, k
            J = J * self._free[None, :] if self._boxed else J
            step = -np.linalg.lstsq(J, r, rcond=None)[0]
            fixed = self._pushing_out(w, step)
            if fixed.any():
                step = -np.linalg.lstsq(J * ~fixed[None, :], r, rcond=None)[0]
            w = self._clip(w + step)
        return w, int(self.opts["polish_steps"])

    def _measure(self, c: np.ndarray, single: bool) -> float:
        return float(abs(c[0])) if single else float(np.max(np.abs(c)))

    def _project(self, w, p, single, budget):
        """Newton–Raphson corrections until the constraint measure ≤ ε; returns (w, steps).
        After a polish (``self._tight``) the target is the true feasibility tolerance, reached by
        the least-squares Newton polish on the true defects."""
        a1, eps = self.opts["a1"], self.opts["eps"]
        if getattr(self, "_tight", None) is not None:
            w, k = self._polish(w, p, self._tight)
            return w, k, self._residuals(w, p, self._tight)[2] <= self._tight
        steps = 0
        while steps < budget:
            c, J = self._gj(w, p)
            if self._measure(c, single) <= eps:
                return w, steps, True
            if self._boxed:  # move the free variables only, never across a bound
                J = J * self._free[None, :] if J.ndim == 2 else J * self._free
            for _ in range(2):  # the second pass without the variables the first would push out
                if single:
                    gn = J.reshape(-1)
                    nn = gn @ gn
                    if nn == 0 or not np.isfinite(nn):
                        return w, steps, False
                    step = -a1 * c[0] * gn / nn
                else:
                    step = -a1 * np.linalg.lstsq(J, c, rcond=None)[0]
                fixed = self._pushing_out(w, step)
                if not fixed.any():
                    break
                J = J * ~fixed if single and J.ndim == 1 else J.reshape(-1, w.size) * ~fixed[None, :]
            w = self._clip(w + step)
            steps += 1
        c, _ = self._gj(w, p)
        return w, steps, self._measure(c, single) <= eps

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        o = self.opts
        single = nlp.folded_constraint
        hist = {"cost": [], "reduced_gradient_norm": [], "iteration_time": [], "corrections": [],
                "correction_time": []}
        tol = nlp.feasibility_tol
        self._tight = None
        polished, true_rn, true_viol = 0, float("nan"), float("nan")
        t0 = time.perf_counter()
        bounded_kkt = self._boxed or self._folded_rows  # the true test of the module docstring
        self._free = np.ones(nlp.n_w, bool)
        w, nr_steps, ok_proj = self._project(self._clip(w0.copy()), p, single, int(o["max_corrections"]))
        f_after_projection = float(self._fg(w, p)[0][0])
        a2 = float(o["a2"])
        status, ok = "max_iter", False
        it = 0
        total_corr = 0
        if not ok_proj:
            status = "projection_failed"
        else:
            f_prev = f_after_projection
            for it in range(int(o["max_iter"])):
                ti = time.perf_counter()
                f, gf = self._fg(w, p)
                c, J = self._gj(w, p)
                cols = J.reshape(nlp.n_g, -1).T  # n × K (or n × 1)
                r = gram_schmidt_reduce(cols, -gf)
                if self._boxed:  # fix the variables on a bound that r pushes out, reduce over the others
                    self._free = ~self._pushing_out(w, r)
                    if not self._free.all():
                        r = gram_schmidt_reduce(cols * self._free[:, None], -gf.reshape(-1) * self._free)
                rn = float(np.linalg.norm(r))
                t_red = time.perf_counter() - ti
                hist["cost"].append(float(f[0]))
                hist["reduced_gradient_norm"].append(rn)
                hist["iteration_time"].append(t_red)
                if not np.isfinite(rn):
                    status = "non_finite"
                    break
                if rn <= o["gtol"] or ((single or bounded_kkt) and it % int(o["check_every"]) == 0):
                    gfv = gf.reshape(-1).copy()
                    if bounded_kkt:
                        true_rn, true_viol = self._bounded_true_state(w, p, gfv, tol)
                    else:
                        true_rn, true_viol = self._true_state(w, p, gfv) if single else (rn, float(np.max(np.abs(c))))
                    if true_rn <= o["gtol"] and true_viol <= tol:
                        status, ok = "converged", True
                        break
                    if min(rn, true_rn) <= o["gtol"] and true_viol > tol:
                        if not o["polish"]:
                            status = "infeasible_stop"  # the thesis' test fired on an infeasible point
                            break
                        if self._tight is None:  # onto the surface, and keep projections there from now on
                            self._tight = tol
                            w, k = self._polish(w, p, tol)
                            polished += k
                            f_prev = float(self._fg(w, p)[0][0])
                            continue
                w_try = w + a2 * r
                tc = time.perf_counter()
                w_try, corr, okc = self._project(w_try, p, single, int(o["max_corrections"]))
                hist["correction_time"].append(time.perf_counter() - tc)
                hist["corrections"].append(corr)
                total_corr += corr
                if not okc:
                    status = "projection_failed"
                    break
                if o["adaptive_step"]:
                    f_new = float(self._fg(w_try, p)[0][0])
                    if f_new < f_prev:
                        a2 = min(a2 * 1.2, o["a2_max"])
                    else:
                        # an increase: the step is rejected (w stays) and a2 shrinks, so the adaptive
                        # variant cannot climb. The fixed-step thesis variant has no such guard.
                        a2 = max(a2 / 1.2, o["a2_min"])
                        continue
                    f_prev = f_new
                w = w_try
            else:
                it = int(o["max_iter"])
        wall = time.perf_counter() - t0
        self._tight = None
        msgs = {"converged": "reduced gradient of the true constraints below gtol at a feasible point",
                "infeasible_stop": (f"reduced gradient below gtol, but the violation {true_viol:.3g} exceeds the "
                                    f"feasibility tolerance {tol:g} (no polish)"),
                "max_iter": f"not converged within {o['max_iter']} iterations",
                "projection_failed": f"Newton–Raphson projection did not reach eps = {o['eps']}",
                "non_finite": "non-finite reduced gradient"}
        return finish(nlp, self.name, w, p, success=ok, status=status, message=msgs[status], iterations=it,
                      wall_time=wall, history=hist, projection_steps=nr_steps, corrections=total_corr,
                      cost_after_projection=f_after_projection, mode="single" if single else "sequential",
                      preset=o["preset"] and f"{o['preset']} (thesis settings)", polish_steps=polished,
                      true_reduced_gradient_norm=true_rn, gradients=o["gradients"])
