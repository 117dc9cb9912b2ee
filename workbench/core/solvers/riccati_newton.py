"""Solver "riccati-newton": the exact Newton step of the embedded (single-shooting) NLP by a
backward Riccati recursion over the stages — O(HL) per step, and a build independent of HL.

The Newton step d = −(∇²J)⁻¹∇J of J(U) = Σ_k L(x_k, u_k) + T(x_M), x_{k+1} = F(x_k, u_k)
(:mod:`workbench.core.stagewise`) is the solution of the linear-quadratic problem

    min_δU  Σ_k [½ δz_kᵀ ∇²H_k δz_k + ∇L_kᵀ δz_k] + ½ δx_Mᵀ ∇²T δx_M + ∇Tᵀ δx_M,
    δx_{k+1} = A_k δx_k + B_k δu_k,  δx_0 = 0,  δz_k = (δx_k, δu_k),

with A_k = ∂F/∂x, B_k = ∂F/∂u and H_k = L_k + λ_{k+1}ᵀF_k the stage Hamiltonian at the adjoint
λ_k = ∇_x L_k + A_kᵀλ_{k+1}, λ_M = ∇T (Dunn & Bertsekas, "Efficient dynamic programming
implementations of Newton's method for unconstrained optimal control problems", JOTA 63, 1989;
the second-order terms λᵀ∇²F are what separates it from Gauss–Newton/iLQR). The LQ problem is
solved by the Riccati recursion (s_M, S_M) = (∇T, ∇²T),

    Q_x = ∇_x L + Aᵀs,  Q_u = ∇_u L + Bᵀs,  Q_xx = ∇²_xx H + AᵀSA,  Q_uu = ∇²_uu H + BᵀSB,
    Q_ux = ∇²_ux H + BᵀSA,  k = −Q_uu⁻¹Q_u,  K = −Q_uu⁻¹Q_ux,  s ← Q_x + KᵀQ_u,  S ← Q_xx + KᵀQ_ux,

and a forward sweep δu_k = k_k + K_k δx_k. ∇²J ≻ 0 exactly when every Q_uu ≻ 0 (they are the
successive Schur complements of ∇²J), so the unrolled Cholesky of each nu × nu Q_uu is the
positive-definiteness test "newton-compiled" makes on the whole n × n Hessian.

Everything else is "newton-compiled"'s (:mod:`workbench.core.solvers.newton_compiled`): the same
safeguards (Cauchy step along −∇J where ∇²J is not positive definite, its curvature ∇Jᵀ∇²J∇J
from one more linear forward sweep; Armijo backtracking as nested branches), the same stopping
rules (‖∇J‖∞ ≤ gtol, Newton step ≤ xtol·(1 + ‖w‖), Newton decrement ≤ ftol·max(|J|, 1),
stalled), the same result vector and the same honest success flag. Every per-stage piece is a
small SX Function swept by ``mapaccum``, so the whole solve is one MX Function whose graph does
not depend on HL; CasADi chains the sweeps in base-10 blocks (10, 100, … stages), so its C code —
and compile time — grows with the number of decimal digits of M, not with M (the dense Hessian
of "newton-compiled" grows with HL²).

Control bounds (the only bounds the embedded NLP has today) by projection (projected Newton,
Bertsekas 1982): ε-active set A = {i: w_i ≤ l_i + ε, ∇J_i > 0}
∪ {i: w_i ≥ u_i − ε, ∇J_i < 0} with ε = min(eps_active, ‖w − P(w − ∇J)‖∞); the Riccati
recursion runs with the active controls fixed (their rows/columns of Q_uu replaced by the
identity), the active ones take a gradient step, and the line search runs on the projected arc
P(w + t·d) with Armijo on J(P(w + td)) ≤ J + σ∇Jᵀ(P(w + td) − w). The stationarity measure is
then ‖w − P(w − ∇J)‖∞ (= ‖∇J‖∞ without bounds). Without bounds none of this is built.
Inequality rows h ≤ 0 (path constraints c(x_{k+1}, u_k) and the state bounds of the roll-out)
by the augmented Lagrangian of :mod:`workbench.core.solvers.bounded` (PHR, the same
outer loop as newton-compiled): each stage's rows h_k(x_k, u_k) — x_{k+1} = F(x_k, u_k) — add
(‖max(0, λ_k + ρh_k)‖² − ‖λ_k‖²)/2ρ to its stage cost, λ_k and ρ enter the Function as stage data
(p → [p; λ; ρ]), so the Riccati recursion solves each AL subproblem exactly as the plain one.
"""
from __future__ import annotations


import casadi as ca
import numpy as np

from workbench.core.compile import compile_function
from workbench.core.fastcall import BufferedFunction
from workbench.core.formulations.base import NLP
from workbench.core.linalg import cholesky_solve, sparse_cholesky
from workbench.core.problem import HorizonProblem
from workbench.core.solvers.base import SOLVERS, Solver, SolveResult
from workbench.core.solvers.bounded import AL_OPTIONS
from workbench.core.solvers.newton_compiled import NewtonCompiled, check_newton_options
from workbench.core.solvers.newton_whole_solve import _nested_steps, _projected_line_search
from workbench.core.stagewise import StageFunctions, stage_functions

__all__ = ["RiccatiNewton", "whole_solve_function"]


def _applies(nlp: NLP) -> tuple[bool, str]:
    if not nlp.controls_only or not nlp.is_horizon:
        return False, "needs the embedded formulation of a horizon problem (its stages)"
    if nlp.n_g:
        return False, "needs an NLP without equality constraints"
    return True, ""


def _stage_pieces(st: StageFunctions, masked: bool, pd_tol: float, al: bool):
    """The per-stage SX Functions: roll-out, adjoint, Riccati, forward sweep, terminal derivatives.
    Each stage function takes the stage data e = [λ_k; ρ] last (empty without rows h): with
    ``al`` the stage cost is L + (‖max(0, λ_k + ρh_k)‖² − ‖λ_k‖²)/2ρ, stage k's share of the
    augmented Lagrangian of :func:`workbench.core.solvers.bounded.augmented_nlp`."""
    nx, nu, nq, npm = st.nx, st.nu, st.nq, st.n_model_parameters
    x, u, r, pm = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("r", 2 * nq), ca.SX.sym("pm", npm)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    nh = st.n_stage_rows
    e = ca.SX.sym("e", nh + 1 if al else 0)
    Jc = ca.SX.sym("J")
    F = st.dynamics(x, u, pm)
    L = st.stage_cost(x, u, r, pm, a, b)
    if al:
        lam_k, rho = e[:nh], e[nh]
        L = L + (ca.sumsqr(ca.fmax(0, lam_k + rho * st.inequalities(x, u, pm))) - ca.sumsqr(lam_k)) / (2 * rho)
    roll = ca.Function("stage_roll", [ca.vertcat(x, Jc), u, r, pm, a, b, e], [ca.vertcat(F, Jc + L), x])

    A, B = ca.jacobian(F, x), ca.jacobian(F, u)
    lx, lu = ca.gradient(L, x), ca.gradient(L, u)
    lam = ca.SX.sym("lam", nx)
    adjoint = ca.Function("stage_adjoint", [lam, x, u, r, pm, a, b, e], [lx + A.T @ lam, lu + B.T @ lam])

    s, Sv = ca.SX.sym("s", nx), ca.SX.sym("S", nx * nx)
    S = ca.reshape(Sv, nx, nx)
    mask = ca.SX.sym("mask", nu)
    z = ca.vertcat(x, u)
    Hz = ca.hessian(L + ca.dot(lam, F), z)[0]
    Qx, Qu = lx + A.T @ s, lu + B.T @ s
    Qxx = Hz[:nx, :nx] + A.T @ S @ A
    Quu = Hz[nx:, nx:] + B.T @ S @ B
    Qux = Hz[nx:, :nx] + B.T @ S @ A
    if masked:  # fixed (active) controls: δu_j = 0 — identity rows/columns, no gradient
        Quu = (mask @ mask.T) * Quu + ca.diag(1 - mask)
        Qu = mask * Qu
        Qux = ca.diag(mask) @ Qux
    scale = ca.SX(0)
    for i in range(nu):
        scale = ca.fmax(scale, ca.fabs(Quu[i, i]))
    order, Lc, pd = sparse_cholesky(Quu, pd_tol * scale)
    k = cholesky_solve(order, Lc, -Qu)
    K = ca.horzcat(*[cholesky_solve(order, Lc, -Qux[:, j]) for j in range(nx)])
    S_new = Qxx + K.T @ Qux
    carry = ca.vertcat(lam, s, Sv)
    riccati = ca.Function(
        "stage_riccati", [carry, x, u, r, pm, a, b, mask, e],
        [ca.vertcat(lx + A.T @ lam, Qx + K.T @ Qu, ca.vec((S_new + S_new.T) / 2)),
         ca.vec(A), ca.vec(B), ca.vec(Hz), k, ca.vec(K), lu + B.T @ lam, pd])

    dxN, dxC, quad = ca.SX.sym("dxN", nx), ca.SX.sym("dxC", nx), ca.SX.sym("quad")
    Av, Bv, Hv = ca.SX.sym("A", nx * nx), ca.SX.sym("B", nx * nu), ca.SX.sym("Hz", (nx + nu) ** 2)
    kv, Kv, gc = ca.SX.sym("k", nu), ca.SX.sym("K", nu * nx), ca.SX.sym("gc", nu)
    Am, Bm, Hm, Km = (ca.reshape(Av, nx, nx), ca.reshape(Bv, nx, nu), ca.reshape(Hv, nx + nu, nx + nu),
                      ca.reshape(Kv, nu, nx))
    du = kv + Km @ dxN
    zc = ca.vertcat(dxC, gc)
    forward = ca.Function(
        "stage_forward", [ca.vertcat(dxN, dxC, quad), Av, Bv, Hv, kv, Kv, gc],
        [ca.vertcat(Am @ dxN + Bm @ du, Am @ dxC + Bm @ gc, quad + ca.dot(zc, Hm @ zc)), du])

    R = ca.SX.sym("R", nq, st.order)
    aM = ca.SX.sym("aM")
    nt = st.n_terminal_rows
    eT = ca.SX.sym("eT", nt + 1 if al and nt else 0)  # [λ_T; ρ] of the last point's rows
    T = st.terminal_cost(x, R, pm, aM)
    if al and nt:
        lam_T, rho = eT[:nt], eT[nt]
        T = T + (ca.sumsqr(ca.fmax(0, lam_T + rho * st.terminal_inequalities(x, R, pm))) - ca.sumsqr(lam_T)) / (2 * rho)
    Tx = ca.gradient(T, x)
    terminal = ca.Function("terminal", [x, R, pm, aM, eT], [T, Tx, ca.vec(ca.hessian(T, x)[0])])
    return roll, adjoint, riccati, forward, terminal


def whole_solve_function(nlp: NLP, max_iter: int = 20, gtol: float = 1e-9, xtol: float = 1e-12,
                         armijo: float = 1e-4, backtracks: int = 20, pd_tol: float = 0.0,
                         cauchy_radius: float = 1.0, ftol: float = 1e-14, eps_active: float = 1e-8,
                         name: str = "riccati_newton_solve", with_trajectories: bool = True) -> ca.Function:
    """K = max_iter Riccati–Newton steps as one MX Function ``(w0, p) -> (w, info[, q, qd, u])``,
    info = [J, converged, steps, code, stationarity, max_violation, finite] exactly as
    :func:`workbench.core.solvers.newton_whole_solve.whole_solve_function` (code 0 max_iter, 1 gtol,
    2 xtol, 3 stalled, 4 Newton decrement); so the compiled closed loop can run either."""
    ok, why = _applies(nlp)
    if not ok:
        raise ValueError(f"nlp: riccati-newton {why}")
    prob: HorizonProblem = nlp.problem
    st = stage_functions(prob)
    nx, nu, nq, M, order = st.nx, st.nu, st.nq, st.M, st.order
    n, n_p = nlp.n_w, int(nlp.p.numel())
    lb, ub = np.asarray(nlp.lbw, float), np.asarray(nlp.ubw, float)
    bounded = bool(np.any(np.isfinite(lb)) or np.any(np.isfinite(ub)))
    al = nlp.n_h > 0  # rows h ≤ 0: the function solves the AL subproblem, p → [p; λ; ρ]
    n_model = n_p
    if al:
        if nlp.n_h != M * st.n_stage_rows + st.n_terminal_rows:
            raise ValueError(f"nlp: {nlp.n_h} rows h, but the stages give {M} × {st.n_stage_rows} + "
                             f"{st.n_terminal_rows}: not the embedded formulation's h")
        n_p = n_p + nlp.n_h + 1
    roll, adjoint, riccati, forward, terminal = _stage_pieces(st, bounded, pd_tol, al)
    roll_M, fwd_M = roll.mapaccum("roll_out", M), forward.mapaccum("forward_sweep", M)
    adj_M, ric_M = adjoint.mapaccum("adjoint_sweep", M), riccati.mapaccum("riccati_sweep", M)
    rev = list(range(M - 1, -1, -1))
    a_row, b_row = ca.DM(st.a).T, ca.DM(st.b).T
    a_rev, b_rev = ca.DM(st.a[rev]).T, ca.DM(st.b[rev]).T

    def unpack(w, p):
        """U, the stage state s_0, the stage references RS = [q^N_k; q^N_{k+1}] (2nq × M) and the
        terminal window RT (nq × order), p_model, the stage data E = [λ_k; ρ] (columns k; 0 rows
        without h) and the terminal data ET = [λ_T; ρ] (empty without terminal rows)."""
        U = ca.reshape(w, nu, M)
        pn = p[:n_model]
        QR = st.references(pn)
        RS, RT = ca.vertcat(QR[:, :M], QR[:, 1:M + 1]), QR[:, M:M + order]
        pm = st.model_parameters(pn)
        ET = ca.MX(0, 1)
        if al:
            lam, rho = p[n_model:n_model + nlp.n_h], p[n_p - 1]
            ns = st.n_stage_rows
            E = ca.vertcat(ca.reshape(lam[:ns * M], ns, M), ca.repmat(rho, 1, M))
            if st.n_terminal_rows:
                ET = ca.vertcat(lam[ns * M:], rho)
        else:
            E = ca.MX(0, M)
        return U, st.initial(pn), RS, RT, pm, E, ET

    def rollout(w, p):
        """(J, X = [s_0 .. s_M], U, RS, RT, pm, PM, E, ET) by one forward sweep."""
        U, s0, RS, RT, pm, E, ET = unpack(w, p)
        PM = ca.repmat(pm, 1, M)
        carry, Xb = roll_M(ca.vertcat(s0, 0), U, RS, PM, a_row, b_row, E)
        xM = carry[:nx, M - 1]
        T = terminal(xM, RT, pm, st.a_terminal, ET)[0]
        return carry[nx, M - 1] + T, ca.horzcat(Xb, xM), U, RS, RT, pm, PM, E, ET

    def project(w):
        return ca.fmin(ca.fmax(w, lb), ub) if bounded else w

    # (w, p) -> J;  (w, p) -> (J, ∇J, X) by the adjoint sweep
    w_s, p_s = ca.MX.sym("w", n), ca.MX.sym("p", n_p)
    J_s, X_s, U_s, RS_s, RT_s, pm_s, PM_s, E_s, ET_s = rollout(w_s, p_s)
    f_J = ca.Function("cost", [w_s, p_s], [J_s])
    _, Tx, _ = terminal(X_s[:, M], RT_s, pm_s, st.a_terminal, ET_s)
    _, G_rev = adj_M(Tx, X_s[:, rev], U_s[:, rev], RS_s[:, rev], PM_s, a_rev, b_rev, E_s[:, rev])
    f_Jg = ca.Function("cost_grad", [w_s, p_s], [J_s, ca.vec(G_rev[:, rev]), X_s])

    # (w, p, X, g, mask) -> (d_newton, positive_definite, d_cauchy): Riccati + forward sweep
    Xd, gd, maskd = ca.MX.sym("X", nx, M + 1), ca.MX.sym("g", n), ca.MX.sym("mask", n)
    U_d, _, RS_d, RT_d, pm_d, E_d, ET_d = unpack(w_s, p_s)
    PM_d = ca.repmat(pm_d, 1, M)
    _, TxM, TxxM = terminal(Xd[:, M], RT_d, pm_d, st.a_terminal, ET_d)
    Mk = ca.reshape(maskd, nu, M)
    _, Av, Bv, Hv, kv, Kv, _, pdv = ric_M(ca.vertcat(TxM, TxM, TxxM), Xd[:, rev], U_d[:, rev], RS_d[:, rev], PM_d,
                                          a_rev, b_rev, Mk[:, rev], E_d[:, rev])
    gc = maskd * gd  # the free part of the gradient: the Cauchy direction's support
    fw, duN = fwd_M(ca.DM.zeros(2 * nx + 1), Av[:, rev], Bv[:, rev], Hv[:, rev], kv[:, rev], Kv[:, rev],
                    ca.reshape(gc, nu, M))
    dxC_M = fw[nx:2 * nx, M - 1]
    gHg = fw[2 * nx, M - 1] + ca.dot(dxC_M, ca.reshape(TxxM, nx, nx) @ dxC_M)
    active_step = -(1 - maskd) * gd  # active controls: a gradient step (clipped by the projection)
    dN = ca.vec(duN) + active_step
    pd = ca.mmin(pdv)
    gg = ca.dot(gc, gc)
    radius = cauchy_radius * (1 + ca.norm_2(w_s))
    capped = radius / ca.fmax(ca.sqrt(gg), 1e-300)
    along = ca.if_else(gHg > 0, ca.fmin(gg / ca.fmax(gHg, 1e-300), capped), capped)
    dC = -along * gc + active_step
    directions = ca.Function("riccati_directions", [w_s, p_s, Xd, gd, maskd], [dN, pd, dC])
    directions_if = ca.Function.conditional(
        "directions_if", [directions],
        ca.Function("directions_skip", [w_s, p_s, Xd, gd, maskd], [ca.MX.zeros(n), ca.MX(0), ca.MX.zeros(n)]))

    search = ca.Function.conditional("line_search_if", [_projected_line_search(f_J, n, n_p, armijo, int(backtracks),
                                                                               project)],
                                     _skip_search(n, n_p))

    # One step on z = [w; done; steps; code; J(w); stationarity or NaN], as newton-compiled.
    zz, pz = ca.MX.sym("z", n + 5), ca.MX.sym("p", n_p)
    w = zz[:n]
    J0, g, X = f_Jg(w, pz)
    if bounded:
        pg = w - project(w - g)
        gn0 = ca.mmax(ca.fabs(pg))
        eps = ca.fmin(eps_active, gn0)
        active = ca.logic_or(ca.logic_and(w <= lb + eps, g > 0), ca.logic_and(w >= ub - eps, g < 0))
        mask = 1 - active
    else:
        gn0 = ca.mmax(ca.fabs(g))
        mask = ca.MX.ones(n)
    conv = gn0 <= gtol
    dN, pd, dC = directions_if(conv, w, pz, X, g, mask)
    wN, JN, newton_ok = search(ca.fmax(1 - pd, conv), w, dN, J0, g, pz)
    wC, JC, cauchy_ok = search(ca.fmax(newton_ok, conv), w, dC, J0, g, pz)
    accepted = ca.fmax(newton_ok, cauchy_ok)
    small = ca.logic_and(ca.logic_and(pd, newton_ok), ca.norm_2(dN) <= xtol * (1 + ca.norm_2(w)))
    flat = ca.logic_and(pd, -ca.dot(g, dN) / 2 <= ftol * ca.fmax(ca.fabs(J0), 1))
    stalled = ca.logic_and(1 - conv, 1 - accepted)
    code = ca.if_else(conv, 1, ca.if_else(small, 2, ca.if_else(flat, 4, ca.if_else(stalled, 3, 0))))
    w_next = ca.if_else(conv, w, ca.if_else(newton_ok, wN, wC))
    J_next = ca.if_else(conv, J0, ca.if_else(newton_ok, JN, JC))
    z_next = ca.vertcat(w_next, code > 0, zz[n + 1] + (1 - conv) * accepted, code, J_next,
                        ca.if_else(conv, gn0, ca.if_else(accepted, np.nan, gn0)))
    step_eval = ca.Function("riccati_newton_step", [zz, pz], [z_next])

    wf, Jf, gf, pf = ca.MX.sym("w", n), ca.MX.sym("J"), ca.MX.sym("gn"), ca.MX.sym("p", n_p)
    Jv, gv, _ = f_Jg(wf, pf)
    stat = ca.mmax(ca.fabs(wf - project(wf - gv))) if bounded else ca.mmax(ca.fabs(gv))
    final = ca.Function.conditional("final_if", [ca.Function("final", [wf, pf, Jf, gf], [Jv, stat])],
                                    ca.Function("final_known", [wf, pf, Jf, gf], [Jf, gf]))

    w_in, p_in = ca.MX.sym("w0", n), ca.MX.sym("p", n_p)
    zk = _nested_steps(step_eval, n, int(max_iter))(ca.vertcat(project(w_in), 0, 0, 0, np.nan, np.nan), p_in)
    w_out, code_out = zk[:n], zk[n + 2]
    J_out, gnorm = final(code_out == 1, w_out, p_in, zk[n + 3], zk[n + 4])
    converged = ca.logic_or(ca.logic_or(ca.logic_or(code_out == 1, code_out == 2), code_out == 4), gnorm <= gtol)
    d = nlp.defects(w_out, p_in[:n_model])
    violation = ca.mmax(ca.fabs(d)) if d.numel() else ca.MX(0)
    finite = ca.fabs(J_out) + ca.sum1(ca.fabs(w_out)) < np.inf
    info = ca.vertcat(J_out, converged, zk[n + 1], code_out, gnorm, violation, finite)
    outs, names = [w_out, info], ["w", "info"]
    if with_trajectories:  # q, qd, u as nlp.decode gives them, from one more roll-out
        Xo, Uo = rollout(w_out, p_in)[1:3]
        Xo = st.states.map(M + 1)(Xo)  # the user's units
        Uo = ca.diag(ca.DM(prob.control_scales)) @ Uo if prob.is_scaled else Uo
        if order == 2:
            Q = ca.horzcat(Xo[:nq, :], Xo[:nq, M] + prob.dt * Xo[nq:, M])
            QD = Xo[nq:, :]
        else:
            Q, QD = Xo, ca.MX(0, 0)
        outs += [Q, QD, Uo]
        names += ["q", "qd", "u"]
    return ca.Function(name, [w_in, p_in], outs, ["w0", "p"], names)


def _skip_search(n: int, n_p: int) -> ca.Function:
    """The branch of a line search that does not run: (w, d, J0, g, p) -> (w, J0, 0)."""
    w, d, J0, g, p = ca.MX.sym("w", n), ca.MX.sym("d", n), ca.MX.sym("J0"), ca.MX.sym("g", n), ca.MX.sym("p", n_p)
    return ca.Function("line_search_skip", [w, d, J0, g, p], [w, J0, ca.MX(0)])


@SOLVERS.register("riccati-newton")
class RiccatiNewton(NewtonCompiled):
    """K = max_iter Newton steps of the embedded NLP, each by a Riccati recursion over the stages
    (see the module docstring), as one CasADi Function: compiled (jit=True, ``flags``, cached on
    disk) or in CasADi's virtual machine (jit=False). Options as "newton-compiled" (max_iter,
    gtol, xtol, ftol, armijo, backtracks, pd_tol, cauchy_radius, jit, flags) and its
    augmented-Lagrangian ones (eps_active: ε₀ of the active set; al_rho0, al_rho_max, al_tol,
    al_max_outer). Build and compile time grow with log10 HL only;
    they are kept in ``extra["compile"]`` and never counted in a solve."""

    persist_symbolic = False  # its build is fast (≈ 1 s at any HL) and rests on the problem's stage functions

    options = {k: NewtonCompiled.options[k] for k in ("max_iter", "gtol", "xtol", "ftol", "armijo", "backtracks",
                                                      "pd_tol", "cauchy_radius", "jit", "flags", *AL_OPTIONS)}

    @classmethod
    def applies_to(cls, nlp: NLP) -> tuple[bool, str]:
        return _applies(nlp)

    def __init__(self, **options) -> None:
        Solver.__init__(self, **options)
        check_newton_options(self.opts, ("gtol", "xtol", "ftol", "armijo", "cauchy_radius", "eps_active"))

    def key(self) -> str:
        return f"riccati-newton:{sorted((k, str(v)) for k, v in self.opts.items())}"

    @classmethod
    def whole_solve(cls, nlp: NLP, options: dict, with_trajectories: bool = True) -> ca.Function:
        """The whole solve with ``options`` (defaults filled in) — the hook of the compiled loop."""
        o = {**cls.options, **options}
        return whole_solve_function(nlp, int(o["max_iter"]), o["gtol"], o["xtol"], o["armijo"], int(o["backtracks"]),
                                    o["pd_tol"], o["cauchy_radius"], o["ftol"], o["eps_active"],
                                    with_trajectories=with_trajectories)

    @classmethod
    def inner_solve(cls, nlp: NLP, o: dict, with_trajectories: bool = True) -> ca.Function:
        """The staged solve itself: the box is projected inside it, p → [p; λ; ρ] where h exists."""
        return cls.whole_solve(nlp, o, with_trajectories)

    def run(self, nlp: NLP, w0, p) -> SolveResult:
        if nlp.n_h:  # the AL outer loop (one compiled Function) around the staged subproblem solve
            return self._run_bounded(nlp, w0, p)
        return self._run_whole(nlp, w0, p)  # the box alone is projected inside the Function

    def prepare(self, nlp: NLP) -> None:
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
