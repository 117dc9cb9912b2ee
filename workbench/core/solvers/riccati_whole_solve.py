"""The whole solve of "riccati-newton" (:mod:`workbench.core.solvers.riccati_newton`): the exact Newton step of the embedded (single-shooting) NLP by a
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

One step, in the order the work is done (:func:`whole_solve_function`): the adjoint sweep at
the roll-out X the previous step left (the accepted line-search trial returns it: no second
roll-out) gives ∇J and λ; if ‖∇J‖∞ ≤ gtol the solve ends, else the Riccati sweep (pieces in
:mod:`workbench.core.solvers.riccati_stages`) and the forward sweep give d — except in the first
two steps of a solve without a box, which take ∇J from the Riccati sweep itself (it carries the
adjoint): from a warm start they are rarely the last, so a gradient sweep before them is one
sweep too many. The full step w + d is
tried first (a warm start's step: the exact Newton iterate); where Armijo rejects it, the
trials are closed-loop roll-outs u_k + αk_k + K_k(x̂_k − x_k), α = 1, ½, … — DDP's forward pass,
whose tangent at α = 0 is d: along an unstable roll-out the open-loop trial u + αd runs away,
the feedback does not — accepted by Armijo with a strict decrease. Where the exact step is
not positive definite or finds no decrease: with ``regularize`` (default) the step of DDP's
model (the value gradient s in the second-order dynamics term) with the Levenberg–Marquardt
shift of an indefinite Q_uu (:mod:`~workbench.core.solvers.riccati_stages`); where that fails too
(in an AL subproblem: beside it, the lower J of the two) the Cauchy step along −∇J (curvature
∇Jᵀ∇²J∇J from one more linear forward sweep), projected Armijo search. Stopping rules as
newton-compiled's: ‖∇J‖∞ ≤ gtol, an exact step ≤ xtol·(1 + ‖w‖) (tested before the search),
the Newton decrement ≤ ftol·max(|J|, 1) — summed from the stages as Σ Q_uᵀQ_uu⁻¹Q_u, of an
unshifted exact or DDP model — and stalled; the same result vector and honest success flag.
With ``rti`` the solve is ``rti_steps`` such steps. Every per-stage piece is a small SX Function swept by ``mapaccum``, so the whole solve is one MX Function whose graph does
not depend on HL; CasADi chains the sweeps in base-10 blocks (10, 100, … stages), so its C code —
and compile time — grows with the number of decimal digits of M, not with M (the dense Hessian
of "newton-compiled" grows with HL²).

Control bounds (the only bounds the embedded NLP has today) by projection (projected Newton,
Bertsekas 1982): ε-active set A = {i: w_i ≤ l_i + ε, ∇J_i > 0}
∪ {i: w_i ≥ u_i − ε, ∇J_i < 0} with ε = min(eps_active, ‖w − P(w − ∇J)‖∞); the Riccati
recursion runs with the active controls fixed (their rows/columns of Q_uu replaced by the
identity), the active ones take a gradient step; after the full step the line search runs on
the projected arc P(w + t·d) with Armijo on J(P(w + td)) ≤ J + σ∇Jᵀ(P(w + td) − w), and where
that finds no decrease — open loop, along an unstable roll-out the arc runs away: it left single
shooting of the boxed cart-pole at HL 200 stalled — on the closed-loop roll-outs clamped to the
box, û_k = clip(u_k + αf_k + K_k(x̂_k − x_k)) (box-DDP's forward pass, Tassa, Mansard & Todorov
2014; the active controls' rows of K are zero). The stationarity measure is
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

from workbench.core.formulations.base import NLP
from workbench.core.problem import HorizonProblem
from workbench.core.solvers.newton_whole_solve import (_feedback_line_search, _first_then, _projected_line_search,
                                                      _skip_like)
from workbench.core.solvers.riccati_stages import BLOCK, stage_pieces, sweep
from workbench.core.stagewise import stage_functions

__all__ = ["whole_solve_function", "applies"]


def applies(nlp: NLP) -> tuple[bool, str]:
    if not nlp.controls_only or not nlp.is_horizon:
        return False, "needs the embedded formulation of a horizon problem (its stages)"
    if nlp.n_g:
        return False, "needs an NLP without equality constraints"
    return True, ""


def whole_solve_function(nlp: NLP, max_iter: int = 20, gtol: float = 1e-9, xtol: float = 1e-12,
                         armijo: float = 1e-4, backtracks: int = 20, pd_tol: float = 0.0,
                         cauchy_radius: float = 1.0, ftol: float = 1e-14, eps_active: float = 1e-8,
                         name: str = "riccati_newton_solve", with_trajectories: bool = True,
                         regularize: bool = True, with_stationarity: bool = True,
                         feedback: bool = True) -> ca.Function:
    """K = max_iter Riccati–Newton steps as one MX Function ``(w0, p) -> (w, info[, q, qd, u])``,
    info = [J, converged, steps, code, stationarity, max_violation, finite] exactly as
    :func:`workbench.core.solvers.newton_whole_solve.whole_solve_function` (code 0 max_iter, 1 gtol,
    2 xtol, 3 stalled, 4 Newton decrement); so the compiled closed loop can run either.

    One step (the module docstring has the order): the adjoint sweep at the roll-out the
    previous step left, the gtol test, the Riccati and forward sweeps, the full step, the
    closed-loop trials (``feedback``; with a box after the projected arc, clamped to it), the DDP / Levenberg–Marquardt
    model where the exact one fails (``regularize``), the Cauchy step where both do.
    ``with_stationarity`` False: the stationarity of a result the last step did not test is not
    evaluated (NaN; one adjoint sweep less — the compiled cycle does not log it)."""
    ok, why = applies(nlp)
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
    feedback = bool(feedback)
    sp = stage_pieces(st, bounded, pd_tol, al, bool(regularize))
    roll_M, adj_M = sweep(sp.roll, M, "roll_out", BLOCK), sweep(sp.adjoint, M, "adjoint_sweep", BLOCK)
    ric_M, fwd_M = sp.riccati.mapaccum("riccati_sweep", M), sweep(sp.newton_forward, M, "forward_sweep", BLOCK)
    curv_M = sp.curvature.mapaccum("curvature_sweep", M)
    rev = list(range(M - 1, -1, -1))
    a_row, b_row = ca.DM(st.a).T, ca.DM(st.b).T
    a_rev, b_rev = ca.DM(st.a[rev]).T, ca.DM(st.b[rev]).T
    nX = nx * (M + 1)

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

    def project(w):
        return ca.fmin(ca.fmax(w, lb), ub) if bounded else w

    w_s, p_s, X_s = ca.MX.sym("w", n), ca.MX.sym("p", n_p), ca.MX.sym("X", nX)
    U_s, s0_s, RS_s, RT_s, pm_s, E_s, ET_s = unpack(w_s, p_s)
    PM_s = ca.repmat(pm_s, 1, M)
    term = [RT_s, pm_s, st.a_terminal, ET_s]

    # (w, p) -> (J, vec X): one roll-out
    carry, Xb = roll_M(ca.vertcat(s0_s, 0), U_s, RS_s, PM_s, a_row, b_row, E_s)
    xM = carry[:nx, M - 1]
    f_JX = ca.Function("cost_rollout", [w_s, p_s],
                       [carry[nx, M - 1] + sp.terminal(xM, *term), ca.vec(ca.horzcat(Xb, xM))])

    # (w, p, X) -> (∇J, Λ): the adjoint sweep at a known roll-out; Λ[:, k] = λ_{k+1}
    X = ca.reshape(X_s, nx, M + 1); TxM = sp.terminal_grad(X[:, M], *term)
    C, G_rev = adj_M(TxM, X[:, rev], U_s[:, rev], RS_s[:, rev], PM_s, a_rev, b_rev, E_s[:, rev])
    Lam = ca.horzcat(C[:, rev][:, 1:], TxM) if M > 1 else TxM
    f_g = ca.Function("gradient", [w_s, p_s, X_s], [ca.vec(G_rev[:, rev]), ca.vec(Lam)])

    # (w, p, X, mask, g) -> (d_newton, positive_definite, exact, feedforward, gains, decrement,
    # ∇J, Λ): the Riccati sweep (the adjoint carried along) and the forward sweep
    maskd, gd = ca.MX.sym("mask", n if bounded else 0), ca.MX.sym("g", n)
    Tx_M, Txx_M, Txx_full = sp.terminal_hess(X[:, M], *term)
    Mk = ca.reshape(maskd, nu, M) if bounded else ca.MX(0, M)
    regd = ca.MX.sym("reg", 1 if regularize else 0)
    Cr, Ap, Bp, kv, Kv, pdv, exv, decv, Gr = ric_M(ca.vertcat(Tx_M, Tx_M, Txx_M), X[:, rev], U_s[:, rev], RS_s[:, rev],
                                                   PM_s, a_rev, b_rev, Mk[:, rev], E_s[:, rev], ca.repmat(regd, 1, M))
    _, duN = fwd_M(ca.DM.zeros(nx), Ap[:, rev], Bp[:, rev], kv[:, rev], Kv[:, rev])
    active_step = -(1 - maskd) * gd if bounded else ca.MX.zeros(n)  # active controls: a gradient step
    dN = ca.vec(duN) + active_step
    Lam_r = ca.horzcat(Cr[:nx, rev][:, 1:], Tx_M) if M > 1 else Tx_M  # Λ[:, k] = λ_{k+1}
    args_d, nK = [w_s, p_s, X_s, maskd, gd, regd], nu * nx
    # dense outputs: CasADi 3.8.2's C for a conditional whose branch output is sparser than the other's
    # (Λ without a terminal cost) projects it into an output the caller left NULL — a segfault
    directions = ca.Function("riccati_directions", args_d, [ca.densify(o) for o in (
        dN, ca.mmin(pdv), ca.mmin(exv), ca.vec(kv[:, rev]) + active_step, Kv[:, rev], ca.sum2(decv), ca.vec(Gr[:, rev]),
        ca.vec(Lam_r))])
    directions_if = ca.Function.conditional(
        "directions_if", [directions],
        ca.Function("directions_skip", args_d, [ca.MX.zeros(n), ca.MX(0), ca.MX(0), ca.MX.zeros(n), ca.MX.zeros(nK, M),
                                                ca.MX(0), ca.MX.zeros(n), ca.MX.zeros(nx * M)]))
    Ld = ca.MX.sym("Lam", nx * M)
    Lm = ca.reshape(Ld, nx, M)
    args_d = [w_s, p_s, X_s, Ld, maskd, gd]

    # (w, p, X, Λ, mask, g) -> d_cauchy: −(gᵀg / gᵀ∇²Jg)·g on the free controls, by the curvature sweep
    gc = maskd * gd if bounded else gd
    fwc = curv_M(ca.DM.zeros(nx + 1), X[:, :M], U_s, Lm, RS_s, PM_s, a_row, b_row, E_s, ca.reshape(gc, nu, M))
    dxC = fwc[:nx, M - 1]
    gHg = fwc[nx, M - 1] + ca.dot(dxC, ca.reshape(Txx_full, nx, nx) @ dxC)
    gg = ca.dot(gc, gc)
    radius = cauchy_radius * (1 + ca.norm_2(w_s))
    capped = radius / ca.fmax(ca.sqrt(gg), 1e-300)
    along = ca.if_else(gHg > 0, ca.fmin(gg / ca.fmax(gHg, 1e-300), capped), capped)
    cauchy = ca.Function("cauchy_direction", args_d, [-along * gc + active_step])
    cauchy_if = ca.Function.conditional("cauchy_if", [cauchy],
                                        ca.Function("cauchy_skip", args_d, [ca.MX.zeros(n)]))

    line_search = _projected_line_search(f_JX, n, n_p, armijo, int(backtracks), project)
    search = ca.Function.conditional("line_search_if", [line_search], _skip_like(line_search))
    if feedback:  # the Newton step's trials as closed-loop roll-outs (DDP's forward pass)
        fb_M = sweep(sp.feedback_roll, M, "feedback_roll_out", BLOCK)
        FFs, KKs, als = ca.MX.sym("f", n), ca.MX.sym("K", nK, M), ca.MX.sym("alpha")
        box = [ca.DM(np.reshape(lb, (nu, M), order="F")), ca.DM(np.reshape(ub, (nu, M), order="F"))] if bounded \
            else [ca.MX(0, M), ca.MX(0, M)]
        carry_f, Uf, Xf = fb_M(ca.vertcat(s0_s, 0), U_s, X[:, :M], ca.reshape(FFs, nu, M), KKs, ca.repmat(als, 1, M),
                               RS_s, PM_s, a_row, b_row, E_s, *box)
        xf = carry_f[:nx, M - 1]
        f_fb = ca.Function("feedback_rollout", [w_s, FFs, KKs, X_s, als, p_s],
                           [carry_f[nx, M - 1] + sp.terminal(xf, *term), ca.vec(Uf), ca.vec(ca.horzcat(Xf, xf))])
        full = _projected_line_search(f_JX, n, n_p, armijo, 1, project)
        full_step = ca.Function.conditional("full_step_if", [full], _skip_like(full))
        newton_search = _feedback_line_search(f_fb, n, nK, M, nX, n_p, armijo, int(backtracks))
        skip_args = [ca.MX.sym(newton_search.name_in(i), newton_search.sparsity_in(i)) for i in range(8)]
        newton_search = ca.Function.conditional(
            "feedback_search_if", [newton_search],
            ca.Function("feedback_search_skip", skip_args, [skip_args[0], skip_args[2], ca.MX(0), skip_args[5]]))

    reg0 = [0] if regularize else [ca.MX(0, 1)]

    def trial(skip, w, d, J0, g, pz, Xz, f, K):
        if not feedback:
            return search(skip, w, d, J0, g, pz, Xz)
        # the full step open loop first (a warm start's Newton step: one roll-out, the exact
        # iterate); where it is rejected, the closed-loop trials α = 1, ½, …
        w1, J1, ok1, X1 = full_step(skip, w, d, J0, g, pz, Xz)
        if bounded:  # a box: projected Newton's projected arc (Bertsekas 1982) before the clamped closed-loop trials
            wp, Jp, okp, Xp = search(ca.fmax(skip, ok1), w, d, J0, g, pz, Xz)
            w1, J1, X1 = ca.if_else(ok1, w1, wp), ca.if_else(ok1, J1, Jp), ca.if_else(ok1, X1, Xp)
            ok1 = ca.fmax(ok1, okp)
        wf, Jf, okf, Xf = newton_search(ca.fmax(skip, ok1), w, d, J0, g, pz, Xz, f, K)
        return (ca.if_else(ok1, w1, wf), ca.if_else(ok1, J1, Jf), ca.fmax(ok1, okf), ca.if_else(ok1, X1, Xf))

    def step(fused: bool, name: str) -> ca.Function:
        """One step on z = [w; done; steps; code; J(w); stationarity or NaN; vec X(w)]. ``fused``
        (the first two steps of a solve without a box): ∇J from the Riccati sweep itself, which a
        warm start needs anyway — no gradient sweep; otherwise the gradient sweep first, so a
        converged iterate costs no Riccati sweep."""
        zz, pz = ca.MX.sym("z", n + 5 + nX), ca.MX.sym("p", n_p)
        w, J0, Xz = zz[:n], zz[n + 3], zz[n + 5:]
        if fused:
            mask = ca.MX(0, 1)
            dN, pd, exact, FF, KK, dec, g, Lz = directions(w, pz, Xz, mask, ca.MX.zeros(n), *reg0)
            gn0 = ca.mmax(ca.fabs(g))
            conv = gn0 <= gtol
        else:
            g, Lz = f_g(w, pz, Xz)
            if bounded:
                pg = w - project(w - g)
                gn0 = ca.mmax(ca.fabs(pg))
                eps = ca.fmin(eps_active, gn0)
                active = ca.logic_or(ca.logic_and(w <= lb + eps, g > 0), ca.logic_and(w >= ub - eps, g < 0))
                mask = 1 - active
            else:
                gn0 = ca.mmax(ca.fabs(g))
                mask = ca.MX(0, 1)
            conv = gn0 <= gtol
            dN, pd, exact, FF, KK, dec, _, _ = directions_if(conv, w, pz, Xz, mask, g, *reg0)
        step_tol, dec_tol = xtol * (1 + ca.norm_2(w)), ftol * ca.fmax(ca.fabs(J0), 1)
        # newton-compiled's tests: an exact (unshifted) step below xtol·(1 + ‖w‖) ends the solve
        # at w before the search; a decrement below the rounding of J ends it after the step. The
        # decrement is the stages' Σ Q_uᵀQ_uu⁻¹Q_u (= −∇Jᵀd, without ∇J's rounding)
        certified = ca.logic_and(pd, exact)
        small = ca.logic_and(certified, ca.norm_2(dN) <= step_tol)
        flat = ca.logic_and(certified, dec / 2 <= dec_tol)
        stop = ca.logic_or(conv, small)
        wN, JN, newton_ok, XN = trial(ca.fmax(1 - pd, stop), w, dN, J0, g, pz, Xz, FF, KK)
        need = ca.fmax(newton_ok, stop)  # the exact step is taken, or the solve stops
        if regularize:  # where the exact step is not positive definite or finds no decrease: DDP / Levenberg–Marquardt
            dL, pdL, exL, FFL, KKL, decL, _, _ = directions_if(need, w, pz, Xz, mask, g, 1)
            certL = ca.logic_and(ca.logic_and(pdL, exL), 1 - need)  # an unshifted DDP model, computed
            smallL = ca.logic_and(certL, ca.norm_2(dL) <= step_tol)
            wL, JL, lm_ok, XL = trial(ca.fmax(ca.fmax(need, 1 - pdL), smallL), w, dL, J0, g, pz, Xz, FFL, KKL)
            wN, JN, XN = ca.if_else(newton_ok, wN, wL), ca.if_else(newton_ok, JN, JL), ca.if_else(newton_ok, XN, XL)
            newton_ok = ca.fmax(newton_ok, lm_ok)
            small = ca.logic_or(small, smallL)
            flat = ca.logic_or(flat, ca.logic_and(certL, decL / 2 <= dec_tol))
            stop = ca.logic_or(stop, smallL)
        # the Cauchy step where no Newton step is taken; in an AL subproblem (rows h) also beside the
        # DDP / LM step, the lower J of the two (there the LM shift can make that step crawl)
        need_cauchy = ca.fmax(need if al else newton_ok, stop)
        dC = cauchy_if(need_cauchy, w, pz, Xz, Lz, mask, g)
        wC, JC, cauchy_ok, XC = search(need_cauchy, w, dC, J0, g, pz, Xz)
        accepted = ca.logic_and(1 - stop, ca.fmax(newton_ok, cauchy_ok))
        stalled = ca.logic_and(1 - stop, 1 - accepted)
        code = ca.if_else(conv, 1, ca.if_else(small, 2, ca.if_else(flat, 4, ca.if_else(stalled, 3, 0))))
        take_c = ca.logic_and(cauchy_ok, ca.logic_or(1 - newton_ok, JC < JN))
        w_next = ca.if_else(accepted, ca.if_else(take_c, wC, wN), w)
        J_next = ca.if_else(accepted, ca.if_else(take_c, JC, JN), J0)
        X_next = ca.if_else(accepted, ca.if_else(take_c, XC, XN), Xz)
        z_next = ca.vertcat(w_next, code > 0, zz[n + 1] + accepted, code, J_next,
                            ca.if_else(accepted, np.nan, gn0), X_next)
        return ca.Function(name, [zz, pz], [z_next])

    step_eval = step(False, "riccati_newton_step")
    first_eval = step(not bounded, "riccati_newton_first_step")

    # the stationarity at the result: known (not NaN) where the last step did not move w
    wf, gf, pf, Xf = ca.MX.sym("w", n), ca.MX.sym("gn"), ca.MX.sym("p", n_p), ca.MX.sym("X", nX)
    gv = f_g(wf, pf, Xf)[0]
    stat = ca.mmax(ca.fabs(wf - project(wf - gv))) if bounded else ca.mmax(ca.fabs(gv))
    final = ca.Function.conditional("final_if", [ca.Function("final", [wf, pf, gf, Xf], [stat])],
                                    ca.Function("final_known", [wf, pf, gf, Xf], [gf]))

    w_in, p_in = ca.MX.sym("w0", n), ca.MX.sym("p", n_p)
    w_start = project(w_in)
    J_start, X_start = f_JX(w_start, p_in)
    K = int(max_iter)
    # without a box the second step is fused too: from a warm start the first step is rarely the
    # last, so the second one's gradient sweep before its Riccati sweep is a sweep too many
    steps = (_first_then(first_eval, _first_then(first_eval, step_eval, n, K - 1), n, 2) if K > 2 and not bounded
             else _first_then(first_eval, step_eval, n, K))
    zk = steps(ca.vertcat(w_start, 0, 0, 0, J_start, np.nan, X_start),
                                                               p_in)
    w_out, code_out, J_out, X_out = zk[:n], zk[n + 2], zk[n + 3], zk[n + 5:]
    if with_stationarity:
        gnorm = final(zk[n + 4] < np.inf, w_out, p_in, zk[n + 4], X_out)
    else:
        gnorm = zk[n + 4]
    converged = ca.logic_or(ca.logic_or(ca.logic_or(code_out == 1, code_out == 2), code_out == 4), gnorm <= gtol)
    d = nlp.defects(w_out, p_in[:n_model])
    violation = ca.mmax(ca.fabs(d)) if d.numel() else ca.MX(0)
    finite = ca.fabs(J_out) + ca.sum1(ca.fabs(w_out)) < np.inf
    info = ca.vertcat(J_out, converged, zk[n + 1], code_out, gnorm, violation, finite)
    outs, names = [w_out, info], ["w", "info"]
    if with_trajectories:  # q, qd, u as nlp.decode gives them, from the roll-out the solve ends with
        Xo = st.states.map(M + 1)(ca.reshape(X_out, nx, M + 1))  # the user's units
        if order == 2:
            Q = ca.horzcat(Xo[:nq, :], Xo[:nq, M] + prob.dt * Xo[nq:, M])
            QD = Xo[nq:, :]
        else:
            Q, QD = Xo, ca.MX(0, 0)
        Uo = ca.reshape(w_out, nu, M)
        outs += [Q, QD, ca.diag(ca.DM(prob.control_scales)) @ Uo if prob.is_scaled else Uo]
        names += ["q", "qd", "u"]
    return ca.Function(name, [w_in, p_in], outs, ["w0", "p"], names)
