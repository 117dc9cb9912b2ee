"""The gap-tolerant (multiple-shooting) phase of "riccati-newton" for cold starts.

Single shooting of an unstable system is badly conditioned far from the solution: a roll-out
from wrong controls runs away exponentially (the cart-pole falls), the open-loop sensitivities
∂x_k/∂U blow up with k, and the Newton step of J(U) computed along that roll-out is poor. The
constrained formulation avoids this by making the states variables: a step may leave gaps
d_k = F(x_k, u_k) − x_{k+1} in the dynamics that the next steps close (Bock & Plitt 1984). This
module is that lifting for the embedded problem, solved by a Riccati recursion over the stages
in O(HL) (the same stage structure as :mod:`workbench.core.solvers.riccati_newton`):

* **The step** (a Newton/SQP step of min J(X, U) s.t. x_{k+1} = F(x_k, u_k), x_0 = s_0): the LQ
  problem with the gaps as the affine term, δx_{k+1} = A_k δx_k + B_k δu_k + d_k, δx_0 = 0. The
  recursion is the Riccati one of the embedded Newton step with the value gradient taken at the
  gap, v_{k+1} = s_{k+1} + S_{k+1} d_k (Crocoddyl's FDDP; Mastalli et al., ICRA 2020):

      Q_x = ∇_x L + Aᵀv,  Q_u = ∇_u L + Bᵀv,  Q_zz = ∇²_zz (L + v̄ᵀF) + [A B]ᵀS[A B],

  with v̄ the value gradient as a constant (DDP's second-order dynamics term, exact at a
  feasible stationary point). Where any Q_uu of that "exact" model is not positive definite
  the sweep is run again with the Gauss–Newton model (v̄ = 0: only ∇²L, which is positive
  semi-definite for the usual quadratic costs); a Q_uu still not positive definite gets the
  diagonal-dominance shift of :mod:`workbench.core.solvers.riccati_stages`, and after a failed
  search a growing Levenberg–Marquardt shift μ·max(1, max|diag Q_uu|)·I.
* **The update is linear** (x_k ← x_k + α δx_k, u_k ← u_k + α δu_k), not a roll-out: the
  iterate may stay infeasible while it converges; after a full step the gaps are those of the
  linearisation, second order in the step.
* **The line search is a filter** (Fletcher & Leyffer 2002; as IPOPT and mim_solvers' SQP):
  a trial (J_t, θ_t), θ = Σ‖d_k‖₁, is accepted when no earlier iterate dominates it — J_t <
  J_i − γθ_i or θ_t < (1 − γ)θ_i for every (J_i, θ_i) in the filter — and, once the iterate
  is nearly feasible (θ ≤ :data:`THETA_SWITCH`) and the step descends J, when J decreases by
  Armijo along it (a step that raises J there is closing the gaps: the filter judges it).
  An ℓ1 merit with a penalty above the multipliers was tried first: on the cart-pole at HL 200
  from a fallen roll-out it cut every step to 1/16 and did not converge in 100 steps; with the
  filter the phase closes the gaps in 5–14 steps, nearly all of them full steps.
* **A control box** l ≤ u ≤ u^max: the phase solves the log-barrier problems
  J − τ Σ [log(u − l) + log(u^max − u)] for a falling τ (from 0.1, τ ← min(τ/5, τ^1.5) each time the current one is solved to within 10τ, down to
  :data:`TAU_MIN`), from w0 pushed inside the box, with the primal-dual curvature Σ = z/s of
  bound multipliers z (started at 1, stepped by the linearised z·s = τ) in Q_uu and the
  fraction-to-the-boundary rule on every step (IPOPT's, Wächter & Biegler 2006); τ is weighted
  by IPOPT's gradient-based objective scaling (max |∂J| at the start → 100), and the
  multipliers start at that scale. At the end the bounds whose multiplier outweighs its slack
  (z > s) are put on the bound: the projected single-shooting Newton starts from that active
  set (without it, it zig-zagged for 100 steps on two of ten cart-pole starts at HL 200).

The phase ends when the gaps are closed (‖d‖∞ ≤ ``gap_tol``) and the step is small
(‖δ‖∞ ≤ ``step_tol``·(1 + ‖U‖∞)) on the last barrier problem (the only one without a box), after ``max_iter`` steps, or when no shift finds an acceptable
trial. Its controls U then start the ordinary single-shooting solve of riccati-newton, which
converges there in a few Newton steps and alone decides success (its stopping tests, at the
roll-out of U: no gap is ever reported as a solution).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.linalg import cholesky_solve, sparse_cholesky
from workbench.core.solvers.riccati_stages import LM_FLOOR, dominance_shift, lower, n_lower, symmetric
from workbench.core.stagewise import stage_functions

__all__ = ["GapFunctions", "gap_functions", "gap_tolerant_phase", "PhaseResult", "THETA_SWITCH"]

#: θ = Σ‖d_k‖₁ below which the filter also asks J to decrease by Armijo (the iterate is then
#: nearly feasible, and a step that only trades cost for a smaller gap is no progress).
THETA_SWITCH = 1e-6
#: the filter's margin γ and the Armijo constant of the nearly feasible iterate
GAMMA, ARMIJO = 1e-5, 1e-4
BACKTRACKS, MU_MAX = 30, 1e6
#: the barrier weight of the first problem, its floor, and the fraction-to-the-boundary factor
#: (IPOPT's mu_init, a τ below which the single-shooting projected Newton takes over, τ_frac)
TAU0, TAU_MIN, FRACTION = 0.1, 1e-9, 0.995
_CSE = {"cse": True}


@dataclass(frozen=True)
class GapFunctions:
    """``rollout`` (w, p) -> X (nx × M+1); ``merit`` (X, w, p, τ) -> (J_τ, θ, gaps nx × M, ‖d‖∞)
    with J_τ = J + τ·(the log barrier of the box); ``direction`` (X, w, gaps, p, τ, Σ, μ, exact) ->
    (δX, δw, ∇J_τᵀδ, all Q_uu positive definite unshifted, the largest |∂J_τ/∂(x, u)|), Σ (nu × M)
    the barrier's curvature."""

    rollout: ca.Function
    merit: ca.Function
    direction: ca.Function
    n_x: int
    M: int
    lb: np.ndarray  # the box of w (±inf where there is none)
    ub: np.ndarray


def applies(nlp: NLP) -> tuple[bool, str]:
    """The phase covers the embedded problem with a control box at most: no rows h."""
    if nlp.n_h:
        return False, "the gap-tolerant phase covers problems without path constraints or state bounds (rows h)"
    return True, ""


def _box(nlp: NLP) -> tuple[np.ndarray, np.ndarray]:
    lb, ub = np.asarray(nlp.lbw, float).reshape(-1), np.asarray(nlp.ubw, float).reshape(-1)
    return lb, ub


def _stage_pieces(st):
    """The per-stage SX Functions: evaluation (L_k, d_k), the Riccati stage with gaps, the
    forward stage δx_{k+1} = Aδx + Bδu + d, the terminal cost with its derivatives. The stage
    data end with the box (l_k, u_k with 0 where infinite, their finiteness masks) and the
    barrier weight τ: L_k − τ Σ_j log(u_kj − l_kj) + log(u^max_kj − u_kj) over the finite bounds."""
    nx, nu, nq, npm = st.nx, st.nu, st.nq, st.n_model_parameters
    x, u, xn = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("x_next", nx)
    r, pm, a, b = ca.SX.sym("r", 2 * nq), ca.SX.sym("pm", npm), ca.SX.sym("a"), ca.SX.sym("b")
    lo, hi, mlo, mhi = (ca.SX.sym(n, nu) for n in ("lo", "hi", "mlo", "mhi"))
    tau = ca.SX.sym("tau")
    data = [r, pm, a, b, lo, hi, mlo, mhi, tau]
    F = st.dynamics(x, u, pm)
    # a masked bound's log is log(1) = 0: no term where the bound is infinite
    barrier = -ca.sum1(mlo * ca.log(mlo * (u - lo) + 1 - mlo)) - ca.sum1(mhi * ca.log(mhi * (hi - u) + 1 - mhi))
    L_plain = st.stage_cost(x, u, r, pm, a, b)
    L = L_plain + tau * barrier
    d = F - xn
    evaluate = ca.Function("gap_stage", [x, u, xn, *data], [L, d, ca.sum1(ca.fabs(d))], _CSE)

    A, B = ca.jacobian(F, x), ca.jacobian(F, u)
    lx, lu = ca.gradient(L, x), ca.gradient(L, u)
    s, Sv, mu, exact = ca.SX.sym("s", nx), ca.SX.sym("S", n_lower(nx)), ca.SX.sym("mu"), ca.SX.sym("exact")
    S = symmetric(Sv, nx)
    v = s + S @ d  # the value gradient at the gap
    vbar = ca.SX.sym("vbar", nx)  # v as a constant in the second-order term
    z = ca.vertcat(x, u)
    # the barrier's curvature is the primal-dual Σ_k = z_l/(u − l) + z_u/(u^max − u) (an input), not τ/s²:
    # after τ falls, τ/s² at the old iterate sends the step into the bound (and the fraction-to-the-
    # boundary rule then cuts it to a sliver); Σ carries the bound multipliers' estimate instead
    sig = ca.SX.sym("sigma", nu)
    H = ca.substitute(ca.hessian(L_plain + exact * ca.dot(vbar, F), z)[0], vbar, v)
    H = H + ca.diagcat(ca.SX.zeros(nx, nx), ca.diag(sig))
    Qx, Qu = lx + A.T @ v, lu + B.T @ v
    Qxx, Quu, Qux = H[:nx, :nx] + A.T @ S @ A, H[nx:, nx:] + B.T @ S @ B, H[nx:, :nx] + B.T @ S @ A
    _, _, pd0 = sparse_cholesky(Quu, 0.0)
    excess, scale = dominance_shift(Quu)
    shift = ca.if_else(pd0, 0, ca.fmax(excess, 0) + LM_FLOOR * ca.fmax(scale, 1e-300)) + mu * ca.fmax(scale, 1)
    order, Lc, _ = sparse_cholesky(Quu + shift * ca.SX.eye(nu), 0.0)
    k = cholesky_solve(order, Lc, -Qu)
    K = ca.horzcat(*[cholesky_solve(order, Lc, -Qux[:, j]) for j in range(nx)])
    riccati = ca.Function("gap_riccati", [ca.vertcat(s, Sv), x, u, xn, *data, sig, mu, exact],
                          [ca.vertcat(Qx + K.T @ Qu, lower(Qxx + K.T @ Qux)), ca.vec(A), ca.vec(B), k, ca.vec(K),
                           pd0, lx, lu], _CSE)

    dx, Av, Bv = ca.SX.sym("dx", nx), ca.SX.sym("A", nx * nx), ca.SX.sym("B", nx * nu)
    kv, Kv, dk = ca.SX.sym("k", nu), ca.SX.sym("K", nu * nx), ca.SX.sym("d", nx)
    du = kv + ca.reshape(Kv, nu, nx) @ dx
    forward = ca.Function("gap_forward", [dx, Av, Bv, kv, Kv, dk],
                          [ca.reshape(Av, nx, nx) @ dx + ca.reshape(Bv, nx, nu) @ du + dk, du], _CSE)
    R, aM = ca.SX.sym("R", nq, st.order), ca.SX.sym("aM")
    T = st.terminal_cost(x, R, pm, aM)
    terminal = ca.Function("gap_terminal", [x, R, pm, aM], [T, ca.gradient(T, x), lower(ca.hessian(T, x)[0])], _CSE)
    step = ca.Function("gap_step", [x, u, pm], [F])
    return evaluate, riccati, forward, terminal, step


def gap_functions(nlp: NLP) -> GapFunctions:
    """The three MX Functions of the phase (see :class:`GapFunctions`), each a sweep over the
    stages (``map`` where they are independent, ``mapaccum`` where they chain)."""
    ok, why = applies(nlp)
    if not ok:
        raise ValueError(f"nlp: {why}")
    st = stage_functions(nlp.problem)
    nx, nu, M, order = st.nx, st.nu, st.M, st.order
    evaluate, riccati, forward, terminal, step = _stage_pieces(st)
    n, n_p = nlp.n_w, int(nlp.p.numel())
    w, p, X = ca.MX.sym("w", n), ca.MX.sym("p", n_p), ca.MX.sym("X", nx, M + 1)
    U = ca.reshape(w, nu, M)
    QR = st.references(p)
    RS, RT = ca.vertcat(QR[:, :M], QR[:, 1:M + 1]), QR[:, M:M + order]
    pm = st.model_parameters(p)
    PM = ca.repmat(pm, 1, M)
    a_row, b_row, aM = ca.DM(st.a).T, ca.DM(st.b).T, st.a_terminal
    lb, ub = _box(nlp)
    box = [ca.DM(np.where(np.isfinite(v), v, 0.0).reshape(nu, M, order="F")) for v in (lb, ub)]
    box += [ca.DM(np.isfinite(v).astype(float).reshape(nu, M, order="F")) for v in (lb, ub)]
    tau = ca.MX.sym("tau")

    s0 = st.initial(p)
    Xr = step.mapaccum("gap_rollout", M)(s0, U, PM)
    rollout = ca.Function("gap_rollout", [w, p], [ca.horzcat(s0, Xr)])

    Lk, D, d1 = evaluate.map(M)(X[:, :M], U, X[:, 1:], RS, PM, a_row, b_row, *box, tau)
    TT = terminal(X[:, M], RT, pm, aM)
    merit = ca.Function("gap_merit", [X, w, p, tau], [ca.sum2(Lk) + TT[0], ca.sum2(d1), D, ca.mmax(ca.fabs(D))])

    Dg, mu, exact, SIG = ca.MX.sym("gaps", nx, M), ca.MX.sym("mu"), ca.MX.sym("exact"), ca.MX.sym("sigma", nu, M)
    rev = list(range(M - 1, -1, -1))
    C, Av, Bv, kv, Kv, pd0, lx, lu = riccati.mapaccum("gap_riccati_sweep", M)(
        ca.vertcat(TT[1], TT[2]), X[:, :M][:, rev], U[:, rev], X[:, 1:][:, rev], RS[:, rev], PM, a_row[:, rev],
        b_row[:, rev], *(v[:, rev] for v in box), tau, SIG[:, rev], mu, exact)
    DX, DU = forward.mapaccum("gap_forward_sweep", M)(ca.DM.zeros(nx), Av[:, rev], Bv[:, rev], kv[:, rev],
                                                        Kv[:, rev], Dg)
    DXf = ca.horzcat(ca.DM.zeros(nx), DX)
    slope = ca.sum1(ca.sum2(lx[:, rev] * DXf[:, :M])) + ca.sum1(ca.sum2(lu[:, rev] * DU)) + ca.dot(TT[1], DX[:, M - 1])
    direction = ca.Function("gap_direction", [X, w, Dg, p, tau, SIG, mu, exact],
                            [DXf, ca.vec(DU), slope, ca.mmin(pd0),
                             ca.fmax(ca.fmax(ca.mmax(ca.fabs(lx)), ca.mmax(ca.fabs(lu))), ca.mmax(ca.fabs(TT[1])))])
    return GapFunctions(rollout, merit, direction, nx, M, lb, ub)


@dataclass
class PhaseResult:
    """The phase's controls and how it ended: ``status`` "closed" (gaps closed, step small),
    "max_iter" or "stalled"; ``gap`` the last ‖d‖∞, ``cost`` the lifted J."""

    w: np.ndarray
    iterations: int
    status: str
    gap: float
    cost: float


def gap_tolerant_phase(fns: GapFunctions, w0: np.ndarray, p: np.ndarray, max_iter: int, gap_tol: float = 1e-9,
                       step_tol: float = 1e-4) -> PhaseResult:
    """At most ``max_iter`` lifted Riccati steps from the roll-out of ``w0`` (module docstring);
    with a control box, from w0 pushed into its interior, on the barrier problems of a falling τ."""
    lb, ub = fns.lb, fns.ub
    boxed = bool(np.isfinite(lb).any() or np.isfinite(ub).any())
    w = _interior(np.asarray(w0, float), lb, ub) if boxed else np.asarray(w0, float).copy()
    tau = TAU0 if boxed else 0.0
    duals = _BoundDuals(lb, ub)
    X = np.array(fns.rollout(w, p)[0]).reshape(fns.n_x, fns.M + 1, order="F")
    J, th, D, dinf = _merit(fns, X, w, p, tau)
    scale = 1.0  # the barrier weight is τ·scale: IPOPT's gradient-based objective scaling, max |∂J| → 100
    if boxed:
        scale = max(1.0, _scalar(fns.direction(X, w, D, p, tau, duals.sigma(w), 0.0, 0.0)[4]) / 100)
        J, th, D, dinf = _merit(fns, X, w, p, tau * scale)
        duals.zl, duals.zu = duals.zl * scale, duals.zu * scale  # 1 in the scaled problem's units
    filt: list[tuple[float, float]] = []
    mu, it = 0.0, 0
    while it < max_iter:
        if not (np.isfinite(J) and np.isfinite(th)):
            return PhaseResult(w, it, "stalled", dinf, J)
        exact = 1.0
        sigma = duals.sigma(w)
        DX, DW, slope, pd, _ = fns.direction(X, w, D, p, tau * scale, sigma, mu, exact)
        if _scalar(pd) < 1 or not np.all(np.isfinite(np.array(DW))):  # the exact model is not convex: Gauss–Newton
            exact = 0.0
            DX, DW, slope, pd, _ = fns.direction(X, w, D, p, tau * scale, sigma, mu, exact)
        DX, DW, slope = np.array(DX).reshape(X.shape, order="F"), np.array(DW).ravel(), _scalar(slope)
        step = max(np.max(np.abs(DW)), np.max(np.abs(DX))) if DW.size else 0.0
        if not np.isfinite(step):
            return PhaseResult(w, it, "stalled", dinf, J)
        if dinf <= max(gap_tol, tau) and step <= max(step_tol * (1 + np.max(np.abs(w), initial=0.0)), 10 * tau):
            if tau * scale <= TAU_MIN:
                return PhaseResult(duals.snap(w) if boxed else w, it, "closed", dinf, J)
            # this barrier problem is solved well enough: the next, smaller τ (IPOPT's superlinear rule)
            tau = max(TAU_MIN / scale, min(0.2 * tau, tau ** 1.5))
            J, th, D, dinf = _merit(fns, X, w, p, tau * scale)
            filt, mu = [], 0.0
            continue
        filt.append((J, th))
        alpha, accepted = _to_boundary(w, DW, lb, ub) if boxed else 1.0, False
        for _ in range(BACKTRACKS):
            Xt, wt = X + alpha * DX, w + alpha * DW
            Jt, tht, Dt, dt = _merit(fns, Xt, wt, p, tau * scale)
            if np.isfinite(Jt) and np.isfinite(tht) and _acceptable(Jt, tht, filt, J, th, alpha * slope):
                accepted = True
                break
            alpha *= 0.5
        it += 1
        if not accepted:  # no trial along this step: a stronger Levenberg–Marquardt shift, a shorter step
            mu = max(10 * mu, 1e-6)
            if mu > MU_MAX:
                return PhaseResult(w, it, "stalled", dinf, J)
            continue
        mu = mu / 10 if mu > 1e-8 else 0.0
        if boxed:
            duals.step(w, DW, tau * scale, wt)
        X, w, J, th, D, dinf = Xt, wt, Jt, tht, Dt, dt
    return PhaseResult(w, it, "max_iter", dinf, J)


class _BoundDuals:
    """The bound multipliers z_l, z_u ≥ 0 of the barrier problems (0 where a bound is infinite):
    started at 1 (IPOPT's default), stepped by the linearised complementarity z·s = τ along each primal step
    (their own fraction-to-the-boundary step), and kept within κ of τ/s as IPOPT does, so that
    Σ = z_l/s_l + z_u/s_u stays a sound curvature for the barrier."""

    KAPPA = 1e10

    def __init__(self, lb: np.ndarray, ub: np.ndarray) -> None:
        self.fl, self.fu = np.isfinite(lb), np.isfinite(ub)
        self.lb, self.ub = np.where(self.fl, lb, 0.0), np.where(self.fu, ub, 0.0)
        self.zl, self.zu = self.fl.astype(float), self.fu.astype(float)  # IPOPT's bound_mult_init_val = 1

    def _slacks(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.where(self.fl, w - self.lb, 1.0), np.where(self.fu, self.ub - w, 1.0)

    def sigma(self, w: np.ndarray) -> np.ndarray:
        sl, su = self._slacks(w)
        return self.zl / sl + self.zu / su

    def snap(self, w: np.ndarray) -> np.ndarray:
        """w with the bounds the multipliers call active (z > s: the multiplier outweighs the
        slack) put on the bound — the active set the projected Newton that follows starts from."""
        sl, su = self._slacks(w)
        out = np.where(self.fl & (self.zl > sl), self.lb, w)
        return np.where(self.fu & (self.zu > su), self.ub, out)

    def step(self, w: np.ndarray, dw: np.ndarray, tau: float, w_new: np.ndarray) -> None:
        sl, su = self._slacks(w)
        dzl = np.where(self.fl, tau / sl - self.zl - self.zl / sl * dw, 0.0)
        dzu = np.where(self.fu, tau / su - self.zu + self.zu / su * dw, 0.0)
        alpha = 1.0
        for z, dz in ((self.zl, dzl), (self.zu, dzu)):
            neg = dz < 0
            if neg.any():
                alpha = min(alpha, float(np.min(FRACTION * z[neg] / -dz[neg])))
        sl, su = self._slacks(w_new)
        self.zl = np.where(self.fl, np.clip(self.zl + alpha * dzl, tau / (self.KAPPA * sl), self.KAPPA * tau / sl), 0.0)
        self.zu = np.where(self.fu, np.clip(self.zu + alpha * dzu, tau / (self.KAPPA * su), self.KAPPA * tau / su), 0.0)


def _interior(w: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """w moved strictly inside the box by IPOPT's bound push: min(κ·max(1, |b|), κ·(u − l)), κ = 1e-2."""
    width = np.where(np.isfinite(lb) & np.isfinite(ub), ub - lb, np.inf)
    push_l = np.minimum(1e-2 * np.maximum(1.0, np.abs(np.where(np.isfinite(lb), lb, 0.0))), 1e-2 * width)
    push_u = np.minimum(1e-2 * np.maximum(1.0, np.abs(np.where(np.isfinite(ub), ub, 0.0))), 1e-2 * width)
    return np.minimum(np.maximum(w, lb + push_l), ub - push_u)


def _to_boundary(w: np.ndarray, dw: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> float:
    """The largest α ≤ 1 that keeps w + α·dw at least 0.5 % of its distance inside each bound
    (the fraction-to-the-boundary rule of interior-point methods, τ_frac = 0.995)."""
    alpha = 1.0
    down, up = (dw < 0) & np.isfinite(lb), (dw > 0) & np.isfinite(ub)
    if down.any():
        alpha = min(alpha, float(np.min(FRACTION * (w[down] - lb[down]) / -dw[down])))
    if up.any():
        alpha = min(alpha, float(np.min(FRACTION * (ub[up] - w[up]) / dw[up])))
    return alpha


def _scalar(v) -> float:
    return float(np.asarray(v).reshape(-1)[0])


def _merit(fns: GapFunctions, X: np.ndarray, w: np.ndarray, p: np.ndarray,
           tau: float) -> tuple[float, float, np.ndarray, float]:
    """(J_τ, θ, gaps, ‖d‖∞) at (X, w), copied out of the Function's buffers."""
    J, th, D, dinf = fns.merit(X, w, p, tau)
    return _scalar(J), _scalar(th), np.array(D).reshape(fns.n_x, fns.M, order="F"), _scalar(dinf)


def _acceptable(Jt: float, tht: float, filt: list[tuple[float, float]], J: float, th: float, slope: float) -> bool:
    """The filter's test of a trial (J_t, θ_t), ``slope`` = α∇Jᵀδ; where the iterate is nearly
    feasible and the step descends J, Armijo on J too (IPOPT's switching condition: there the
    step is to lower J; a step that raises J is one that closes the gaps, judged by the filter)."""
    if not all(Jt < Ji - GAMMA * thi or tht < (1 - GAMMA) * thi for Ji, thi in filt):
        return False
    return th > THETA_SWITCH or slope >= 0.0 or Jt <= J + ARMIJO * slope
