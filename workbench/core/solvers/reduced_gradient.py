"""Newton–Raphson projection + Gram–Schmidt reduced gradient, no Lagrange multipliers (§2.1).

Columns [∂g_1/∂x | … | ∂g_K/∂x | −∂f/∂x] (eq. 2.3) are orthogonalised left to right; the last
column then is the reduced (negative) gradient, tangent to the constraint surface, and the
multipliers of (2.2) are never formed. A column whose norm becomes tiny is skipped (§2.1).

* On the "constrained" NLP: the sequential version, one column per constraint g_k.
* On the "single-constraint" NLP: the single reduction, one column ∂G/∂x.

Each iteration: reduced-gradient step x ← x + a₂·r, then Newton–Raphson corrections
x ← x − a₁·Jᵀ(JJᵀ)⁻¹c until the constraint measure is within ε (for G: |G| ≤ ε; for the
K-constraint version: max_k |g_k| ≤ ε). The first phase is the same projection from the start
point (the thesis starts the toy problem at the unconstrained minimum). Defaults are Table 2.1;
``adaptive_step`` multiplies a₂ by 1.2 after a decrease of f and divides by 1.2 after an
increase (§3.4), within [a2_min, a2_max]; a step that increases f is then also rejected.

Trap (EXPERIMENTS.md): for G = Σg², ∇G → 0 on the surface, so the projection reaches only
|G| ≤ ε; the true violation max|g_k| is what the result reports.
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.compile import compiled_if
from workbench.core.fastcall import BufferedFunction
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult, finish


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


@SOLVERS.register("reduced-gradient")
class ReducedGradient(Solver):
    """Newton–Raphson + Gram–Schmidt reduced gradient (§2.1); Table 2.1 defaults."""

    options = {"a1": 0.5, "a2": 1e-3, "eps": 1e-2, "gtol": 1e-6, "max_iter": 20000,
               "max_corrections": 1000, "adaptive_step": False, "a2_min": 1e-6, "a2_max": 1e-4, "jit": False}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        if nlp.n_g == 0:
            return False, "needs equality constraints (constrained or single-constraint formulation)"
        if nlp.has_bounds:
            return False, "does not handle variable bounds"
        return True, ""

    def prepare(self, nlp: NLP) -> None:
        def build():
            grad = ca.gradient(nlp.f, nlp.w)
            jac = ca.jacobian(nlp.g, nlp.w)
            jit = bool(self.opts["jit"])  # compiled and disk-cached (workbench.core.compile)
            return (BufferedFunction(compiled_if(ca.Function("f_grad", [nlp.w, nlp.p], [nlp.f, grad]), jit)),
                    BufferedFunction(compiled_if(ca.Function("g_jac", [nlp.w, nlp.p], [nlp.g, jac]), jit)))
        self._fg, self._gj = nlp.function(f"reduced-gradient:jit={self.opts['jit']}", build)

    def _measure(self, c: np.ndarray, single: bool) -> float:
        return float(abs(c[0])) if single else float(np.max(np.abs(c)))

    def _project(self, w, p, single, budget):
        """Newton–Raphson corrections until the constraint measure ≤ ε; returns (w, steps)."""
        a1, eps = self.opts["a1"], self.opts["eps"]
        steps = 0
        while steps < budget:
            c, J = self._gj(w, p)
            if self._measure(c, single) <= eps:
                return w, steps, True
            if single:
                gn = J.reshape(-1)
                nn = gn @ gn
                if nn == 0 or not np.isfinite(nn):
                    return w, steps, False
                w = w - a1 * c[0] * gn / nn
            else:
                w = w - a1 * np.linalg.lstsq(J, c, rcond=None)[0]
            steps += 1
        c, _ = self._gj(w, p)
        return w, steps, self._measure(c, single) <= eps

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        o = self.opts
        single = nlp.n_g == 1 and nlp.formulation == "single-constraint"
        hist = {"cost": [], "reduced_gradient_norm": [], "iteration_time": [], "corrections": []}
        t0 = time.perf_counter()
        w, nr_steps, ok_proj = self._project(w0.copy(), p, single, int(o["max_corrections"]))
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
                rn = float(np.linalg.norm(r))
                t_red = time.perf_counter() - ti
                hist["cost"].append(float(f[0]))
                hist["reduced_gradient_norm"].append(rn)
                hist["iteration_time"].append(t_red)
                if not np.isfinite(rn):
                    status = "non_finite"
                    break
                if rn <= o["gtol"]:
                    status, ok = "converged", True
                    break
                w_try = w + a2 * r
                w_try, corr, okc = self._project(w_try, p, single, int(o["max_corrections"]))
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
        msgs = {"converged": "reduced gradient below gtol",
                "max_iter": f"not converged within {o['max_iter']} iterations",
                "projection_failed": f"Newton–Raphson projection did not reach eps = {o['eps']}",
                "non_finite": "non-finite reduced gradient"}
        return finish(nlp, self.name, w, p, success=ok, status=status, message=msgs[status], iterations=it,
                      wall_time=wall, history=hist, projection_steps=nr_steps, corrections=total_corr,
                      cost_after_projection=f_after_projection, mode="single" if single else "sequential")
