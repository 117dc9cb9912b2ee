"""Formulation "single-constraint": all defects folded into one G = Σ|g_i|^β = 0 (§2.1).

Same variables as "constrained"; g_i = 0 ∀i ⇔ G = 0, so a single multiplier (or a single
Gram–Schmidt column) suffices. β = 2 by default; β = 1.1 is the thesis' G_β.

Numerical trap (stated, not hidden): for β = 2, ∇G = 2Σ g_i∇g_i vanishes on the surface, so
a Newton–Raphson projection on G only reaches the tolerance μ, never exact feasibility; the
true violation max|g_i| is reported by every solver through ``NLP.defects``. For β < 2,
|g|^β is evaluated as (g² + ε²)^(β/2) − ε^β with ε = ``smoothing`` (default 1e-12) so that
its derivative exists at g = 0.

Inequalities are folded too: every inequality row c_j ≤ 0 of the horizon problem — the path,
rate, last-point and terminal rows and the state bounds of X (scaled, as the constrained
formulation's rows) — enters the one measure as max(0, c_j)^β, so

    G = Σ_i |g_i|^β + Σ_j max(0, c_j)^β = 0   ⇔   every defect zero and every row satisfied.

Only the control bounds stay bounds on w (the reduced gradient keeps them by projection); the NLP
has no h. ``NLP.folded_inequalities`` returns the c_j in the user's units, so the reported
violation covers them as it covers the defects.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.costs import abs_power
from workbench.core.problem import StaticProblem
from workbench.core.formulations.base import FORMULATIONS, NLP, Formulation
from workbench.core.formulations.constrained import shooting_parts, static_nlp


def fold(g: ca.SX, beta: float, smoothing: float) -> ca.SX:
    """G = Σ|g_i|^β."""
    if beta == 2:
        return ca.sumsqr(g)
    return ca.sum1(abs_power(g, beta, smoothing))


@FORMULATIONS.register("single-constraint")
class SingleConstraint(Formulation):
    """One aggregated constraint G = Σ|g_i|^β = 0."""

    options = {"beta": 2.0, "smoothing": 1e-12}

    @classmethod
    def applies_to(cls, problem) -> tuple[bool, str]:
        from workbench.core.problem import StaticProblem
        if isinstance(problem, StaticProblem) and problem.n_constraints == 0:
            return False, "the problem has no constraints to fold into one"
        return True, ""

    @classmethod
    def build(cls, problem, **options) -> NLP:
        try:
            beta = float(options["beta"])
        except (TypeError, ValueError):
            raise ValueError(f"beta: the single-constraint exponent must be a number in (1, 2], got "
                             f"{options['beta']!r}") from None
        if not 1 < beta <= 2:
            raise ValueError(f"beta: the single-constraint exponent must be in (1, 2], got {beta}")
        opts = {"beta": beta} if beta != 2 else {}
        if isinstance(problem, StaticProblem):
            return static_nlp(problem, cls.name, lambda g: fold(g, beta, options["smoothing"]), opts, folded=True)
        sp = shooting_parts(problem)
        w, p = sp["w"], sp["p"]
        nu_M = problem.model.nu * problem.n_controls
        lbw, ubw = sp["lbw"].copy(), sp["ubw"].copy()
        # the state bounds of X̃ become rows (x̃ − ub̃ ≤ 0, lb̃ − x̃ ≤ 0); the control box stays
        lo, hi = np.isfinite(lbw[nu_M:]), np.isfinite(ubw[nu_M:])
        xw = w[nu_M:]
        sxw = sp["w_scale"][nu_M:]
        bound_rows = [xw[j] - ubw[nu_M + j] for j in np.flatnonzero(hi)] + \
                     [lbw[nu_M + j] - xw[j] for j in np.flatnonzero(lo)]
        rows = ca.vertcat(sp["h"], *bound_rows)
        scale = np.concatenate([sp["h_scale"], sxw[hi], sxw[lo]])
        lbw[nu_M:], ubw[nu_M:] = -np.inf, np.inf
        G = fold(sp["g"], beta, options["smoothing"])
        if rows.numel():
            G = G + ca.sum1(ca.fmax(0, rows) ** 2 if beta == 2 else ca.fmax(0, rows) ** beta)
        folded = ca.Function("folded_inequalities", [w, p], [rows * ca.DM(scale)])
        return NLP(cls.name, problem, w, p, sp["f"], G, lbw, ubw, ca.Function("defects", [w, p], [sp["d"]]),
                   sp["decode"], sp["guess_from_controls"], sp["default_guess"], opts,
                   feasibility_tol=problem.feasibility_tol, folded_constraint=True, w_scale=sp["w_scale"],
                   folded_inequalities=folded if rows.numel() else None)
