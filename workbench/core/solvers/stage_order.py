"""The NLP in stage order, for solvers that detect optimal-control structure (fatrop, HPIPM).

Riccati-based interior-point solvers factor the KKT system stage by stage; they need the
variables as [x_0 u_0 x_1 u_1 … x_N] and the constraints as [dyn_0 path_0 dyn_1 … path_N]
(fatrop's and CasADi's HPIPM interface's block layout). The formulation keeps its own layout
and annotates it (:class:`~workbench.core.formulations.base.StageLayout`); this module permutes
w and g once, symbolically, and maps solutions back. Not a solver: no registration here.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP, StageLayout
from workbench.core.solvers.base import SolveResult, finish

__all__ = ["StageOrdered", "stage_ordered", "needs_stages", "certified_result"]

@dataclass
class StageOrdered:
    """z = w[order], g_z = g[rows]; sizes per stage as the structure options want them."""

    z: ca.SX
    f: ca.SX
    g: ca.SX
    order: np.ndarray
    inverse: np.ndarray
    rows: np.ndarray
    N: int
    nx: list[int]
    nu: list[int]
    ng: list[int]
    lbz: np.ndarray
    ubz: np.ndarray

    def to_w(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, float).reshape(-1)[self.inverse]

    def to_z(self, w: np.ndarray) -> np.ndarray:
        return np.asarray(w, float).reshape(-1)[self.order]


def needs_stages(nlp: NLP) -> tuple[bool, str]:
    """applies_to of a structure-exploiting solver: a multiple-shooting NLP with a StageLayout."""
    if nlp.stages is None:
        return False, "needs the stage structure of multiple shooting (the constrained formulation)"
    if nlp.n_h:
        return False, ("path constraints on (x(k+1), u(k)) couple two stages of the solver's layout; not mapped "
                       "yet (state bounds and control bounds are)")
    return True, ""


def stage_ordered(nlp: NLP) -> StageOrdered:
    """The permuted NLP (built once per NLP and cached on it)."""
    def build() -> StageOrdered:
        lay: StageLayout = nlp.stages
        order, rows = lay.variable_order(), lay.constraint_order()
        if sorted(order.tolist()) != list(range(nlp.n_w)) or sorted(rows.tolist()) != list(range(nlp.n_g)):
            raise ValueError("stages: the StageLayout must cover every variable and constraint exactly once")
        inverse = np.empty_like(order)
        inverse[order] = np.arange(order.size)
        z = ca.SX.sym("z", nlp.n_w)
        fg = ca.Function("fg", [nlp.w, nlp.p], [nlp.f, nlp.g])
        f, g = fg(z[inverse.tolist()], nlp.p)
        N = lay.N
        nx = [len(lay.x[k]) for k in range(N + 1)]
        nu = [len(lay.u[k]) for k in range(N + 1)]
        ng = [len(lay.path[k]) for k in range(N + 1)]
        return StageOrdered(z, f, g[rows.tolist()], order, inverse, rows, N, nx, nu, ng,
                            nlp.lbw[order], nlp.ubw[order])
    return nlp.function("stage_ordered", build)


def certified_result(nlp: NLP, name: str, so: StageOrdered, sol: dict, stats: dict, p, wall: float) -> SolveResult:
    """A SolveResult whose success needs the solver's own success flag (a missing one is a
    failure) AND a true violation ≤ ``nlp.feasibility_tol``, the project's rule for every solver."""
    tol = nlp.feasibility_tol
    w = so.to_w(np.asarray(sol["x"]))
    status = str(stats.get("return_status", "missing status"))
    ok = stats.get("success") is True
    res = finish(nlp, name, w, p, success=ok, status=status, message=status,
                 iterations=int(stats.get("iter_count", 0)), wall_time=wall,
                 solver_time=float(stats.get("t_wall_total", wall)), cost=float(sol["f"]))
    if res.success and not res.max_violation <= tol:
        res.success, res.status = False, "infeasible"
        res.message = f"{status}, but max violation {res.max_violation:.3g} > {tol:g}"
    return res
