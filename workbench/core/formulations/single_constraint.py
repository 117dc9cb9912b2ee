"""Formulation "single-constraint": all defects folded into one G = Σ|g_i|^β = 0 (§2.1).

Same variables as "constrained"; g_i = 0 ∀i ⇔ G = 0, so a single multiplier (or a single
Gram–Schmidt column) suffices. β = 2 by default; β = 1.1 is the thesis' G_β.

Numerical trap (stated, not hidden): for β = 2, ∇G = 2Σ g_i∇g_i vanishes on the surface, so
a Newton–Raphson projection on G only reaches the tolerance μ, never exact feasibility; the
true violation max|g_i| is reported by every solver through ``NLP.defects``. For β < 2,
|g|^β is evaluated as (g² + ε²)^(β/2) − ε^β with ε = ``smoothing`` (default 1e-12) so that
its derivative exists at g = 0.

Bounds and path constraints are carried unchanged (bounds in lbw/ubw, path constraints as the
inequality rows h ≤ 0); only the equality defects are folded.
"""
from __future__ import annotations

import casadi as ca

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
        w, p, f, d, lbw, ubw, decode, gfc, dg, h = shooting_parts(problem)
        G = fold(d, beta, options["smoothing"])
        return NLP(cls.name, problem, w, p, f, G, lbw, ubw, ca.Function("defects", [w, p], [d]),
                   decode, gfc, dg, opts, h=h, feasibility_tol=problem.feasibility_tol, folded_constraint=True)
