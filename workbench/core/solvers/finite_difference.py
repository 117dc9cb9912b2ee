"""The thesis' derivative estimate: forward differences of a fixed step (Table 2.1 / Table 2.2
δx = 1e-3, Appendix A's ``gradient("G", x_act)``), as CasADi Functions so that an estimate costs
n + 1 evaluations of the function inside one call — the thesis' cost model, not Python's.

Used by the solvers' ``gradients="finite-difference"`` option (reduced-gradient, gradient-newton);
exact derivatives (CasADi AD) stay the default everywhere.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["forward_difference", "ForwardDifferenceHessian", "GRADIENTS"]

#: the values of the solvers' ``gradients`` option
GRADIENTS = ("exact", "finite-difference")


def forward_difference(fn: ca.Function, n: int, step: float) -> ca.Function:
    """(w, p) -> (fn(w, p), its forward-difference Jacobian [(fn(w + δ e_i, p) − fn(w, p))/δ]_i),
    one Function (n + 1 evaluations of ``fn``, the thesis' gradient estimate with δx = ``step``)."""
    w, p = ca.SX.sym("w", n), ca.SX.sym("p", fn.size1_in(1), fn.size2_in(1))
    base = fn(w, p)
    cols = [(fn(w + step * ca.DM.eye(n)[:, i], p) - base) / step for i in range(n)]
    return ca.Function(f"{fn.name()}_fd", [w, p], [base, ca.horzcat(*cols)])


class ForwardDifferenceHessian:
    """(w, p) -> [J, ∇J, ∇²J] with ∇J a forward-difference estimate and ∇²J forward differences
    of that estimate (symmetrised): n + 1 calls of the estimate, each n + 1 evaluations of J."""

    def __init__(self, fg, n: int, step: float) -> None:
        self.fg, self.n, self.step = fg, n, step

    def __call__(self, w, p) -> list[np.ndarray]:
        w = np.asarray(w, float)
        J, g = (v.copy() for v in self.fg(w, p))
        H = np.empty((self.n, self.n))
        for i in range(self.n):
            wi = w.copy()
            wi[i] += self.step
            H[:, i] = (self.fg(wi, p)[1] - g) / self.step
        return [J, g, 0.5 * (H + H.T)]
