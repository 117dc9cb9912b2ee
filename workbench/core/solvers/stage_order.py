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

__all__ = ["StageOrdered", "stage_ordered", "needs_stages", "certified_result", "kkt_error"]

@dataclass
class StageOrdered:
    """z = w[order], g_z = the constraints in stage order (the dynamics rows of g and the
    inequality rows of h, each after the stage it belongs to), with their bounds lbg_z/ubg_z
    (0 for the dynamics, (−inf, 0] for h); sizes per stage as the structure options want them."""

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
    lbg: np.ndarray
    ubg: np.ndarray

    def to_w(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, float).reshape(-1)[self.inverse]

    def to_z(self, w: np.ndarray) -> np.ndarray:
        return np.asarray(w, float).reshape(-1)[self.order]


def _stage_of(lay: StageLayout, n_w: int) -> np.ndarray:
    """The stage of each entry of w."""
    stage = np.full(n_w, -1)
    for k in range(lay.N + 1):
        stage[list(lay.x[k]) + list(lay.u[k])] = k
    return stage


def stage_structure(nlp: NLP) -> tuple[list[list[int]] | None, str]:
    """The stage of every inequality row (h row j → stage k when it reads (x_k, u_k) only), or
    (None, the reason) when the NLP is not stage-wise: a row of h, or a term of the Lagrangian's
    Hessian, couples two stages (e.g. a control-rate term R(u_k − u_{k−1}), or a path constraint
    c(x(k+1), u(k)) on a state and the control that produced it). Computed once per NLP from the
    sparsity patterns."""
    def build():
        lay = nlp.stages
        stage = _stage_of(lay, nlp.n_w)
        rows: list[list[int]] = [[] for _ in range(lay.N + 1)]
        if nlp.n_h:
            Jh = ca.jacobian(nlp.h, nlp.w).sparsity()
            r, c = Jh.get_triplet()
            touched: dict[int, set] = {}
            for i, j in zip(r, c):
                touched.setdefault(i, set()).add(int(stage[j]))
            for i in range(nlp.n_h):
                ks = touched.get(i, {lay.N})
                if len(ks) > 1:
                    return None, (f"inequality row {i} reads the variables of stages {sorted(ks)}: a path, rate or "
                                  f"last-point constraint on a state and the control of another stage")
                rows[ks.pop()].append(i)
        lam, mu = ca.SX.sym("lam", nlp.n_g), ca.SX.sym("mu", nlp.n_h)
        lag = nlp.f + (ca.dot(lam, nlp.g) if nlp.n_g else 0) + (ca.dot(mu, nlp.h) if nlp.n_h else 0)
        H = ca.hessian(lag, nlp.w)[0].sparsity()
        for i, j in zip(*H.get_triplet()):
            if stage[i] != stage[j]:
                return None, (f"the Hessian of the Lagrangian couples stages {min(stage[i], stage[j])} and "
                              f"{max(stage[i], stage[j])} (a cost term on two stages' variables, e.g. a control-rate "
                              f"cost R(u_k − u_(k−1)))")
        return rows, ""
    return nlp.function("stage_structure", build)


def needs_stages(nlp: NLP) -> tuple[bool, str]:
    """applies_to of a structure-exploiting solver: a multiple-shooting NLP with a StageLayout whose
    cost, dynamics and inequality rows are stage-wise (:func:`stage_structure`)."""
    if nlp.stages is None:
        return False, "needs the stage structure of multiple shooting (the constrained formulation)"
    rows, why = stage_structure(nlp)
    if rows is None:
        return False, f"not stage-wise: {why}"
    return True, ""


def stage_ordered(nlp: NLP) -> StageOrdered:
    """The permuted NLP (built once per NLP and cached on it)."""
    def build() -> StageOrdered:
        lay: StageLayout = nlp.stages
        order, rows = lay.variable_order(), lay.constraint_order()
        if sorted(order.tolist()) != list(range(nlp.n_w)) or sorted(rows.tolist()) != list(range(nlp.n_g)):
            raise ValueError("stages: the StageLayout must cover every variable and constraint exactly once")
        h_rows, why = stage_structure(nlp)
        if h_rows is None:
            raise ValueError(f"stages: {why}")
        inverse = np.empty_like(order)
        inverse[order] = np.arange(order.size)
        z = ca.SX.sym("z", nlp.n_w)
        fgh = ca.Function("fgh", [nlp.w, nlp.p], [nlp.f, nlp.g, nlp.h])
        f, g, h = fgh(z[inverse.tolist()], nlp.p)
        N = lay.N
        parts, lbg, ubg, ng = [], [], [], []
        for k in range(N + 1):  # dyn_k (k < N), then the path rows of g and the h rows of stage k
            dyn = list(lay.dynamics[k]) if k < N else []
            path = list(lay.path[k])
            parts += [g[dyn + path] if dyn or path else ca.SX(0, 1), h[h_rows[k]] if h_rows[k] else ca.SX(0, 1)]
            lbg += [np.zeros(len(dyn) + len(path)), np.full(len(h_rows[k]), -np.inf)]
            ubg += [np.zeros(len(dyn) + len(path) + len(h_rows[k]))]
            ng.append(len(path) + len(h_rows[k]))
        nx = [len(lay.x[k]) for k in range(N + 1)]
        nu = [len(lay.u[k]) for k in range(N + 1)]
        return StageOrdered(z, f, ca.vertcat(*parts), order, inverse, rows, N, nx, nu, ng,
                            nlp.lbw[order], nlp.ubw[order], np.concatenate(lbg), np.concatenate(ubg))
    return nlp.function("stage_ordered", build)


def kkt_error(nlp: NLP, so: StageOrdered, sol: dict, p, lbz, ubz, lbg, ubg) -> float:
    """The KKT error of a primal-dual point (z, λ_g, λ_x) of the stage-ordered NLP with the given
    bounds, as IPOPT measures it: max(‖∇f + J_gᵀλ_g + λ_x‖∞ / s_d, primal infeasibility,
    max |λ_i|·slack_i), s_d = max(1, mean |λ| / 100) (CasADi's sign convention: λ > 0 on an active
    upper bound, < 0 on a lower one; a multiplier of the wrong sign counts in full)."""
    def build():
        lam = ca.SX.sym("lam_g", so.g.numel())
        return ca.Function("kkt", [so.z, nlp.p, lam], [ca.gradient(so.f + ca.dot(lam, so.g), so.z), so.g])
    fn = nlp.function("stage_kkt", build)
    z, lg, lx = (np.asarray(sol[k], float).ravel() for k in ("x", "lam_g", "lam_x"))
    grad, g = (np.asarray(v, float).ravel() for v in fn(z, p, lg))
    lam = np.concatenate([lg, lx])
    s_d = max(1.0, float(np.mean(np.abs(lam))) / 100.0) if lam.size else 1.0
    err = [float(np.max(np.abs(grad + lx), initial=0.0)) / s_d]
    for v, lam_v, lo, hi in ((g, lg, lbg, ubg), (z, lx, lbz, ubz)):
        up = np.where(np.isfinite(hi), hi - v, np.inf)
        dn = np.where(np.isfinite(lo), v - lo, np.inf)
        err.append(float(np.max(np.maximum(-up, -dn), initial=0.0)))
        pos, neg = np.maximum(lam_v, 0.0), np.maximum(-lam_v, 0.0)
        err.append(float(np.max(np.where(pos > 0, pos * np.where(np.isfinite(up), up, 1.0), 0.0), initial=0.0)))
        err.append(float(np.max(np.where(neg > 0, neg * np.where(np.isfinite(dn), dn, 1.0), 0.0), initial=0.0)))
    return max(err)


def certified_result(nlp: NLP, name: str, so: StageOrdered, sol: dict | None, stats: dict, p, wall: float,
                     w0=None) -> SolveResult:
    """A SolveResult whose success needs the solver's own success flag (a missing one is a
    failure) AND a true violation ≤ ``nlp.feasibility_tol``, the project's rule for every solver.
    ``sol`` None: the solver raised (``stats`` says how); the start ``w0`` is reported."""
    tol = nlp.feasibility_tol
    w = so.to_w(np.asarray(sol["x"])) if sol is not None else np.asarray(w0, float).reshape(-1)
    status = str(stats.get("return_status", "missing status"))
    ok = stats.get("success") is True
    res = finish(nlp, name, w, p, success=ok, status=status, message=str(stats.get("message", status)),
                 iterations=int(stats.get("iter_count", 0)), wall_time=wall,
                 solver_time=float(stats.get("t_wall_total", wall)), cost=None if sol is None else float(sol["f"]))
    if res.success and not res.max_violation <= tol:
        res.success, res.status = False, "infeasible"
        res.message = f"{status}, but max violation {res.max_violation:.3g} > {tol:g}"
    return res
