"""The whole safeguarded Newton solve of an unconstrained (or box-constrained) NLP as ONE
symbolic CasADi Function, for :mod:`workbench.core.solvers.newton_compiled` (which compiles and
calls it) and the compiled control cycle (:mod:`workbench.loop.compiled`).

:func:`whole_solve_function`: K Newton steps as nested branches — the Newton direction by an
unrolled sparse Cholesky of ∇²J (the Cauchy step where ∇²J is not positive definite), Armijo
backtracking as nested branches (:func:`_line_search`), the gtol / xtol / decrement tests;
``(w0, p) -> (w, info)``. :func:`bounded_whole_solve_function`: the same for lbw ≤ w ≤ ubw by
projected Newton (Bertsekas 1982), searching on the projected arc (:func:`_projected_line_search`,
which riccati-newton shares). For riccati-newton also: :func:`_feedback_line_search` (its
closed-loop trials) and :func:`_first_then` (a different first step, then nested steps). The
info codes: :data:`_STATUS`, :data:`_CRITERION`.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.linalg import cholesky_solve, sparse_cholesky
from workbench.core.solvers.gradient_newton import _unconstrained_only

__all__ = ["whole_solve_function", "bounded_whole_solve_function", "box_projection"]


_STATUS = {0: "max_iter", 1: "converged", 2: "converged", 3: "stalled", 4: "converged"}
_CRITERION = {1: "gtol", 2: "xtol", 4: "decrement"}


def _cholesky_directions(n: int, pd_tol: float, cauchy_radius: float,
                         sparsity: ca.Sparsity | None = None) -> ca.Function:
    """(g, H, w) -> (d_newton, positive_definite, d_cauchy), all in SX: the Cholesky of H
    unrolled over H's structural pattern (:func:`workbench.core.linalg.sparse_cholesky`; dense
    when ``sparsity`` is None)."""
    sp = sparsity if sparsity is not None else ca.Sparsity.dense(n, n)
    g = ca.SX.sym("g", n)
    H = ca.SX.sym("H", sp)
    w = ca.SX.sym("w", n)
    scale = ca.SX(0)
    for i in range(n):
        scale = ca.fmax(scale, ca.fabs(H[i, i]))
    tol = pd_tol * scale  # pd_tol = 0: strictly positive pivots, as LAPACK's potrf
    order, L, pd = sparse_cholesky(H, tol)
    d_newton = cholesky_solve(order, L, -g)
    gg = ca.dot(g, g)
    gHg = ca.dot(g, ca.mtimes(H, g))
    radius = cauchy_radius * (1 + ca.norm_2(w))
    capped = radius / ca.fmax(ca.sqrt(gg), 1e-300)  # a step of length ≤ radius along −g
    along = ca.if_else(gHg > 0, ca.fmin(gg / ca.fmax(gHg, 1e-300), capped), capped)
    d_cauchy = -along * g
    return ca.Function("newton_directions", [g, H, w], [d_newton, pd, d_cauchy])



def _skip_like(fn: ca.Function) -> ca.Function:
    """The branch of a line search that does not run: (w, d, J0, slope, p, *E0) -> (w, J0, 0, *E0)."""
    args = [ca.MX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    return ca.Function(fn.name() + "_skip", args, [args[0], args[2], ca.MX(0), *args[5:]])


def _line_search(f_J: ca.Function, n: int, n_p: int, armijo: float, backtracks: int) -> ca.Function:
    """Armijo backtracking t = 1, ½, …, ½^(backtracks−1) along d as nested branches:
    (w, d, J0, slope, p) -> (w + t·d, J(w + t·d), 1) for the first accepted t, or (w, J0, 0).
    Trial i+1 is evaluated only in the branch where trial i was rejected (NaN is rejected)."""
    w, d, J0, slope, p = (ca.MX.sym("w", n), ca.MX.sym("d", n), ca.MX.sym("J0"), ca.MX.sym("slope"),
                          ca.MX.sym("p", n_p))
    chain = None
    for i in reversed(range(backtracks)):
        t = 0.5 ** i
        wt = w + t * d
        Jt = f_J(wt, p)
        accept = ca.logic_and(Jt <= J0 + armijo * t * slope, Jt == Jt)  # Jt == Jt: not NaN
        if chain is None:
            outs = [ca.if_else(accept, wt, w), ca.if_else(accept, Jt, J0), accept]
        else:
            wa, Ja = ca.MX.sym("wt", n), ca.MX.sym("Jt")
            args = [w, d, J0, slope, p, wa, Ja]
            later = ca.Function(f"backtrack_{i + 1}", args, chain(w, d, J0, slope, p))
            took = ca.Function(f"accepted_{i}", args, [wa, Ja, ca.MX(1)])
            outs = ca.Function.conditional(f"trial_{i}_if", [later], took)(accept, w, d, J0, slope, p, wt, Jt)
        chain = ca.Function(f"line_search_{i}", [w, d, J0, slope, p], list(outs), ["w", "d", "J0", "slope", "p"],
                            ["w_out", "J_out", "accepted"])
    return chain


def _nested_steps(step: ca.Function, n: int, K: int) -> ca.Function:
    """K Newton steps z -> step(z) as nested branches: step k+1 runs only in the branch where
    step k left the solve unfinished (z[n] = done == 0), so a solve that finishes after two
    steps costs two steps and a branch, not K − 2 skipped ones."""
    z, p = ca.MX.sym("z", step.sparsity_in(0)), ca.MX.sym("p", step.sparsity_in(1))
    chain = ca.Function("newton_steps_1", [z, p], [step(z, p)])
    for k in range(2, K + 1):
        zn = step(z, p)
        rest = ca.Function.conditional(f"newton_more_{k}", [chain], ca.Function(f"newton_done_{k}", [z, p], [z]))
        chain = ca.Function(f"newton_steps_{k}", [z, p], [rest(zn[n], zn, p)])
    return chain


def _first_then(first: ca.Function, step: ca.Function, n: int, K: int) -> ca.Function:
    """K steps: ``first``, then — in the branch taken only while the solve is unfinished
    (z[n] = done == 0) — K − 1 steps of ``step`` as :func:`_nested_steps`."""
    z, p = ca.MX.sym("z", first.sparsity_in(0)), ca.MX.sym("p", first.sparsity_in(1))
    z1 = first(z, p)
    if K == 1:
        return ca.Function("newton_steps_1", [z, p], [z1])
    rest = ca.Function.conditional("newton_rest", [_nested_steps(step, n, K - 1)],
                                   ca.Function("newton_done", [z, p], [z]))
    return ca.Function(f"newton_steps_{K}", [z, p], [rest(z1[n], z1, p)])


def _feedback_line_search(f_fb: ca.Function, n: int, nK: int, M: int, nX: int, n_p: int, armijo: float,
                          backtracks: int) -> ca.Function:
    """Armijo backtracking α = 1, ½, … along the closed-loop roll-outs of ``f_fb`` (w, f, K, X, α,
    p) -> (J, Û, X̂), as nested branches like the open-loop search, with the open-loop search's
    signature and the feedforward f and gains K last: (w, d, J0, g, p, X, f, K) -> (Û, J(Û), 1,
    X̂) for the first accepted α, or (w, J0, 0, X). Accepted when J(Û) ≤ J0 + σ·min(α gᵀd,
    gᵀ(Û − w)) — the Armijo test along the Newton direction d and along the chord Û − w the
    feedback bends it into (the stricter of the two) — and J(Û) < J0: where
    rounding makes gᵀd ≥ 0 (an unstable roll-out's ∇J), a trial that does not decrease J is
    not a step."""
    w, d, J0, g, p = ca.MX.sym("w", n), ca.MX.sym("d", n), ca.MX.sym("J0"), ca.MX.sym("g", n), ca.MX.sym("p", n_p)
    X0, f, K = ca.MX.sym("X", nX), ca.MX.sym("f", n), ca.MX.sym("K", nK, M)
    ins, names = [w, d, J0, g, p, X0, f, K], ["w", "d", "J0", "g", "p", "X", "f", "K"]
    slope = ca.dot(g, d)
    chain = None
    for i in reversed(range(backtracks)):
        alpha = 0.5 ** i
        Jt, Ut, Xt = f_fb(w, f, K, X0, alpha, p)
        accept = ca.logic_and(Jt <= J0 + armijo * ca.fmin(alpha * slope, ca.dot(g, Ut - w)), Jt < J0)
        if chain is None:
            outs = [ca.if_else(accept, Ut, w), ca.if_else(accept, Jt, J0), accept, ca.if_else(accept, Xt, X0)]
        else:
            wa, Ja, Xa = ca.MX.sym("wt", n), ca.MX.sym("Jt"), ca.MX.sym("Xt", nX)
            args = [*ins, wa, Ja, Xa]
            later = ca.Function(f"fbacktrack_{i + 1}", args, chain.call(ins))
            took = ca.Function(f"faccepted_{i}", args, [wa, Ja, ca.MX(1), Xa])
            outs = ca.Function.conditional(f"ftrial_{i}_if", [later], took).call([accept, *ins, Ut, Jt, Xt])
        chain = ca.Function(f"feedback_search_{i}", ins, list(outs), names, ["w_out", "J_out", "accepted", "X_out"])
    return chain


def whole_solve_function(nlp: NLP, max_iter: int = 20, gtol: float = 1e-9, xtol: float = 1e-12,
                         armijo: float = 1e-4, backtracks: int = 20, pd_tol: float = 0.0,
                         cauchy_radius: float = 1.0, ftol: float = 1e-14, name: str = "newton_solve",
                         with_trajectories: bool = True, hessian: str = "every-step",
                         with_stationarity: bool = True) -> ca.Function:
    """The K-step safeguarded Newton solve of an unconstrained NLP as one MX Function
    ``(w0, p) -> (w, info[, q, qd, u])`` with info = [J, converged, steps, code, ‖∇J‖∞,
    max_violation, finite] (code 0 max_iter, 1 gtol, 2 xtol, 3 stalled, 4 Newton decrement): the
    scalars in one vector, so reading them costs one conversion. With ``with_trajectories`` the
    trajectories (``nlp.decode`` at w*) come out of the same call; the violation is that of
    ``nlp.defects`` (0 for the embedded formulation) — what ``solvers.base.finish`` would compute
    with a second Function call. ``with_stationarity`` False: ‖∇J‖∞ at a result the last step
    did not test is not evaluated (NaN; one gradient less — the compiled cycle does not log it)."""
    ok, why = _unconstrained_only(nlp)
    if not ok:
        raise ValueError(f"nlp: newton-compiled {why}")
    if hessian not in ("every-step", "once-per-solve"):
        raise ValueError(f"hessian: expected 'every-step' or 'once-per-solve', got {hessian!r}")
    n, n_p = nlp.n_w, int(nlp.p.numel())
    grad = ca.gradient(nlp.f, nlp.w)
    hess = ca.hessian(nlp.f, nlp.w)[0]
    sp_H = hess.sparsity()  # structural zeros (SCARA: joint 1 decouples) are skipped by the Cholesky
    hess_nz = ca.vertcat(*hess.nonzeros()) if sp_H.nnz() else ca.SX(0, 1)
    nnz = sp_H.nnz()
    f_J = ca.Function("cost", [nlp.w, nlp.p], [nlp.f])
    f_Jg = ca.Function("cost_grad", [nlp.w, nlp.p], [nlp.f, grad])
    # ∇²J is by far the costliest piece (SCARA HL = 12: ≈75k SX nodes against ≈4k for ∇J), so
    # it is evaluated only in steps that will use it, i.e. when ‖∇J‖∞ > gtol. It travels as
    # its nonzeros (pattern sp_H).
    f_H = ca.Function.conditional("hess_if", [ca.Function("cost_hess", [nlp.w, nlp.p], [hess_nz])],
                                  ca.Function("cost_hess_skip", [nlp.w, nlp.p], [ca.DM.zeros(nnz)]))
    Hk = ca.SX.sym("H", nnz)
    f_H_kept = ca.Function.conditional("hess_kept_if", [ca.Function("cost_hess", [nlp.w, nlp.p, Hk], [hess_nz])],
                                       ca.Function("cost_hess_kept", [nlp.w, nlp.p, Hk], [Hk]))
    gs, Hs, ws = ca.SX.sym("g", n), ca.SX.sym("H", sp_H), ca.SX.sym("w", n)
    directions = ca.Function.conditional(  # the unrolled Cholesky, skipped in converged steps too
        "directions_if", [_cholesky_directions(n, pd_tol, cauchy_radius, sp_H)],
        ca.Function("directions_skip", [gs, Hs, ws], [ca.SX.zeros(n), ca.SX(0), ca.SX.zeros(n)]))

    # Backtracking t = 1, ½, … as nested branches: trial i+1 lives inside the branch taken only
    # when trial i is rejected, so an accepted first trial costs one branch, not ``backtracks``
    # skipped ones (measured on SCARA HL = 12: each skipped branch cost ≈ 0.3 µs in C).
    line_search = _line_search(f_J, n, n_p, armijo, int(backtracks))
    ls_skip = _skip_like(line_search)
    search = ca.Function.conditional("line_search_if", [line_search], ls_skip)

    # One Newton step on the state z = [w; done; steps; code; J(w); ‖∇J(w)‖∞ or NaN if unknown],
    # evaluated only while not done.
    # With hessian="once-per-solve" z also carries [have ∇²J; vec(∇²J)] (chord steps).
    reuse = hessian == "once-per-solve"
    z, pm = ca.MX.sym("z", n + 5 + (1 + nnz if reuse else 0)), ca.MX.sym("p", n_p)
    w = z[:n]
    J0, g = f_Jg(w, pm)
    gn0 = ca.mmax(ca.fabs(g))
    conv = gn0 <= gtol
    if reuse:
        have, H_prev = z[n + 5], z[n + 6:]
        H = f_H_kept(ca.fmax(conv, have), w, pm, H_prev)
    else:
        H = f_H(conv, w, pm)
    dN, pd, dC = directions(conv, g, ca.MX(sp_H, H), w)
    # A Newton step below xtol·(1 + ‖w‖) ends the solve at w, before the search (w, J and
    # ‖∇J‖∞ are known there). The Newton decrement λ² = gᵀH⁻¹g — the decrease the quadratic
    # model still promises — is tested too, but its step is taken: it is the quadratic
    # convergence step (the decrement certifies J to ftol, w only to ≈ √ftol before it).
    small = ca.logic_and(pd, ca.norm_2(dN) <= xtol * (1 + ca.norm_2(w)))
    flat = ca.logic_and(pd, -ca.dot(g, dN) / 2 <= ftol * ca.fmax(ca.fabs(J0), 1))
    stop = ca.logic_or(conv, small)
    # Newton trials (skipped when not positive definite), then Cauchy / gradient trials where
    # Newton gave no decrease; the branch index is 0 where the search runs.
    wN, JN, newton_ok = search(ca.fmax(1 - pd, stop), w, dN, J0, ca.dot(g, dN), pm)
    wC, JC, cauchy_ok = search(ca.fmax(newton_ok, stop), w, dC, J0, ca.dot(g, dC), pm)
    accepted = ca.logic_and(1 - stop, ca.fmax(newton_ok, cauchy_ok))
    st = ca.vertcat(ca.if_else(newton_ok, wN, wC), ca.if_else(newton_ok, JN, JC))
    stalled = ca.logic_and(1 - stop, 1 - accepted)
    code = ca.if_else(conv, 1, ca.if_else(small, 2, ca.if_else(flat, 4, ca.if_else(stalled, 3, 0))))
    w_next = ca.if_else(accepted, st[:n], w)
    z_next = ca.vertcat(w_next, code > 0, z[n + 1] + accepted, code,
                        ca.if_else(accepted, st[n], J0), ca.if_else(accepted, np.nan, gn0))
    if reuse:
        z_next = ca.vertcat(z_next, ca.fmax(have, 1 - conv), H)
    step_eval = ca.Function("newton_step", [z, pm], [z_next])

    # J and ‖∇J‖∞ at the result: known (not NaN) where the last step did not move w.
    wf, Jf, gf = ca.SX.sym("w", n), ca.SX.sym("J"), ca.SX.sym("gn")
    pf = ca.SX.sym("p", n_p)
    Jv, gv = f_Jg(wf, pf)
    final = ca.Function.conditional("final_if", [ca.Function("final", [wf, pf, Jf, gf], [Jv, ca.mmax(ca.fabs(gv))])],
                                    ca.Function("final_known", [wf, pf, Jf, gf], [Jf, gf]))

    w_in, p_in = ca.MX.sym("w0", n), ca.MX.sym("p", n_p)
    zk = ca.vertcat(w_in, 0, 0, 0, np.nan, np.nan, *([0, ca.DM.zeros(nnz)] if reuse else []))
    zk = _nested_steps(step_eval, n, int(max_iter))(zk, p_in)
    w_out = zk[:n]
    code_out = zk[n + 2]
    if with_stationarity:
        J_out, gnorm = final(zk[n + 4] < np.inf, w_out, p_in, zk[n + 3], zk[n + 4])
    else:  # J(w) is carried by every step; only ‖∇J‖∞ would need the gradient again
        J_out, gnorm = zk[n + 3], zk[n + 4]
    converged = ca.logic_or(ca.logic_or(ca.logic_or(code_out == 1, code_out == 2), code_out == 4), gnorm <= gtol)
    d = nlp.defects(w_out, p_in)
    violation = ca.mmax(ca.fabs(d)) if d.numel() else ca.MX(0)
    # NaN/inf anywhere → 0 (a sum propagates both; fmax-based reductions would skip NaN)
    finite = ca.fabs(J_out) + ca.sum1(ca.fabs(w_out)) < np.inf
    info = ca.vertcat(J_out, converged, zk[n + 1], code_out, gnorm, violation, finite)
    outs, names = [w_out, info], ["w", "info"]
    if with_trajectories and nlp.is_horizon:  # what a SolveResult needs, from the same call
        outs += [ca.densify(o) for o in nlp.decode(w_out, p_in)]
        names += ["q", "qd", "u"]
    return ca.Function(name, [w_in, p_in], outs, ["w0", "p"], names)

def _projected_line_search(f_J: ca.Function, n: int, n_p: int, armijo: float, backtracks: int,
                           project: Callable[[ca.MX], ca.MX]) -> ca.Function:
    """Armijo backtracking on the projected arc w(t) = P(w + t·d), accepted when
    J(w(t)) ≤ J0 + armijo·gᵀ(w(t) − w) (P the identity: :func:`_line_search`'s test), as nested
    branches like :func:`_line_search`: (w, d, J0, g, p) -> (w(t), J(w(t)), 1) for the first
    accepted t, or (w, J0, 0). ``project`` maps an MX point onto the feasible box (the box
    here, the per-stage control box in riccati-newton). Where ``f_J`` has further outputs
    (riccati-newton's roll-out X), they pass through: the search takes their values at w last,
    (w, d, J0, g, p, *E0), and returns them at the accepted point, (w(t), J, 1, *E(t)), or E0."""
    w, d, J0, g, p = (ca.MX.sym("w", n), ca.MX.sym("d", n), ca.MX.sym("J0"), ca.MX.sym("g", n), ca.MX.sym("p", n_p))
    E0 = [ca.MX.sym(f"e{j}", f_J.sparsity_out(j)) for j in range(1, f_J.n_out())]
    ins, names = [w, d, J0, g, p, *E0], ["w", "d", "J0", "g", "p", *(f"e{j}" for j in range(len(E0)))]
    chain = None
    for i in reversed(range(backtracks)):
        t = 0.5 ** i
        wt = project(w + t * d)
        Jt, *Et = f_J.call([wt, p])
        accept = ca.logic_and(Jt <= J0 + armijo * ca.dot(g, wt - w), Jt == Jt)
        if chain is None:
            outs = [ca.if_else(accept, wt, w), ca.if_else(accept, Jt, J0), accept,
                    *(ca.if_else(accept, et, e0) for et, e0 in zip(Et, E0))]
        else:
            wa, Ja = ca.MX.sym("wt", n), ca.MX.sym("Jt")
            Ea = [ca.MX.sym(f"et{j}", e.sparsity()) for j, e in enumerate(E0)]
            args = [*ins, wa, Ja, *Ea]
            later = ca.Function(f"pbacktrack_{i + 1}", args, chain.call(ins))
            took = ca.Function(f"paccepted_{i}", args, [wa, Ja, ca.MX(1), *Ea])
            outs = ca.Function.conditional(f"ptrial_{i}_if", [later], took).call([accept, *ins, wt, Jt, *Et])
        chain = ca.Function(f"pline_search_{i}", ins, list(outs), names,
                            ["w_out", "J_out", "accepted", *(f"e{j}_out" for j in range(len(E0)))])
    return chain


def box_projection(lb: np.ndarray, ub: np.ndarray) -> Callable[[ca.MX], ca.MX]:
    """P(v) = min(max(v, lb), ub) on MX, for :func:`_projected_line_search`."""
    lo, hi = ca.DM(lb), ca.DM(ub)
    return lambda v: ca.fmin(ca.fmax(v, lo), hi)


def bounded_whole_solve_function(nlp: NLP, max_iter: int = 20, gtol: float = 1e-9, xtol: float = 1e-12,
                                 armijo: float = 1e-4, backtracks: int = 20, pd_tol: float = 0.0,
                                 cauchy_radius: float = 1.0, ftol: float = 1e-14, eps_active: float = 1e-8,
                                 name: str = "projected_newton_solve") -> ca.Function:
    """:func:`whole_solve_function` for a box lbw ≤ w ≤ ubw: projected Newton (Bertsekas 1982,
    :mod:`workbench.core.solvers.bounded`) as one MX Function ``(w0, p) -> (w, info)`` with the
    same info vector; ``‖∇J‖∞`` there is the projected gradient ‖w − P(w − ∇J)‖∞. The Newton
    system is H with the ε-active rows and columns replaced by the identity (same unrolled
    Cholesky over H's pattern plus the diagonal); the active variables take their projected
    gradient step; every trial is projected and accepted by Armijo on the projected arc. The
    Cauchy fallback is the same masked construction along the free gradient. No h here: the
    augmented-Lagrangian outer loop calls this Function with [p; λ; ρ]."""
    if nlp.n_g or nlp.n_h:
        raise ValueError("nlp: the projected whole solve takes a box-constrained NLP without g and h")
    n, n_p = nlp.n_w, int(nlp.p.numel())
    lb, ub = np.asarray(nlp.lbw, float), np.asarray(nlp.ubw, float)
    lo, hi = ca.DM(lb), ca.DM(ub)
    grad = ca.gradient(nlp.f, nlp.w)
    hess = ca.hessian(nlp.f, nlp.w)[0]
    sp_H = hess.sparsity() + ca.Sparsity.diag(n)  # the identity rows of the active set need the diagonal
    hess = ca.project(hess, sp_H)
    hess_nz = ca.vertcat(*hess.nonzeros())
    nnz = sp_H.nnz()
    f_J = ca.Function("cost", [nlp.w, nlp.p], [nlp.f])
    f_Jg = ca.Function("cost_grad", [nlp.w, nlp.p], [nlp.f, grad])
    f_H = ca.Function.conditional("hess_if", [ca.Function("cost_hess", [nlp.w, nlp.p], [hess_nz])],
                                  ca.Function("cost_hess_skip", [nlp.w, nlp.p], [ca.DM.zeros(nnz)]))
    # masking: H̃ = diag(f) H diag(f) + diag(a), g̃ = f∘g, in SX over the pattern sp_H
    Hs, msk = ca.SX.sym("H", sp_H), ca.SX.sym("free", n)
    rows, cols = sp_H.get_triplet()
    nz = Hs.nonzeros()  # once: each call builds the whole list (3028 calls took 28 s on the 21-state chain)
    masked = [nz[k] * msk[r] * msk[c] + (1 - msk[r] if r == c else 0) for k, (r, c) in enumerate(zip(rows, cols))]
    f_mask = ca.Function("mask_hessian", [Hs, msk], [ca.SX(sp_H, ca.vertcat(*masked))])
    gs, ws = ca.SX.sym("g", n), ca.SX.sym("w", n)
    directions = ca.Function.conditional(
        "directions_if", [_cholesky_directions(n, pd_tol, cauchy_radius, sp_H)],
        ca.Function("directions_skip", [gs, ca.SX.sym("H", sp_H), ws], [ca.SX.zeros(n), ca.SX(0), ca.SX.zeros(n)]))
    line_search = _projected_line_search(f_J, n, n_p, armijo, int(backtracks), box_projection(lb, ub))
    search = ca.Function.conditional("pline_search_if", [line_search], _skip_like(line_search))

    z, pm = ca.MX.sym("z", n + 5), ca.MX.sym("p", n_p)
    w = z[:n]
    J0, g = f_Jg(w, pm)
    pg = w - ca.fmin(ca.fmax(w - g, lo), hi)
    pgn = ca.mmax(ca.fabs(pg))
    conv = pgn <= gtol
    eps = ca.fmin(eps_active, pgn)
    act = ca.logic_or(ca.logic_and(w <= lo + eps, g > 0), ca.logic_and(w >= hi - eps, g < 0))
    free = 1 - act
    H = f_H(conv, w, pm)
    Ht = f_mask(ca.MX(sp_H, H), free)
    gt = free * g
    dN0, pd, dC0 = directions(conv, gt, Ht, w)
    d_act = -act * pg
    dN, dC = dN0 + d_act, dC0 + d_act
    act_still = ca.mmax(ca.fabs(d_act)) <= gtol  # the active part is stationary
    small = ca.logic_and(ca.logic_and(pd, act_still), ca.norm_2(dN0) <= xtol * (1 + ca.norm_2(w)))
    flat = ca.logic_and(ca.logic_and(pd, act_still), -ca.dot(gt, dN0) / 2 <= ftol * ca.fmax(ca.fabs(J0), 1))
    stop = ca.logic_or(conv, small)  # the step test before the search, as the unbounded solve
    wN, JN, newton_ok = search(ca.fmax(1 - pd, stop), w, dN, J0, g, pm)
    wC, JC, cauchy_ok = search(ca.fmax(newton_ok, stop), w, dC, J0, g, pm)
    accepted = ca.logic_and(1 - stop, ca.fmax(newton_ok, cauchy_ok))
    st = ca.vertcat(ca.if_else(newton_ok, wN, wC), ca.if_else(newton_ok, JN, JC))
    stalled = ca.logic_and(1 - stop, 1 - accepted)
    code = ca.if_else(conv, 1, ca.if_else(small, 2, ca.if_else(flat, 4, ca.if_else(stalled, 3, 0))))
    w_next = ca.if_else(accepted, st[:n], w)
    z_next = ca.vertcat(w_next, code > 0, z[n + 1] + accepted, code,
                        ca.if_else(accepted, st[n], J0), ca.if_else(accepted, np.nan, pgn))
    step_eval = ca.Function("pnewton_step", [z, pm], [z_next])

    wf, Jf, gf = ca.SX.sym("w", n), ca.SX.sym("J"), ca.SX.sym("gn")
    pf = ca.SX.sym("p", n_p)
    Jv, gv = f_Jg(wf, pf)
    pgv = ca.mmax(ca.fabs(wf - ca.fmin(ca.fmax(wf - gv, ca.SX(lo)), ca.SX(hi))))
    final = ca.Function.conditional("final_if", [ca.Function("final", [wf, pf, Jf, gf], [Jv, pgv])],
                                    ca.Function("final_known", [wf, pf, Jf, gf], [Jf, gf]))
    w_in, p_in = ca.MX.sym("w0", n), ca.MX.sym("p", n_p)
    w_start = ca.fmin(ca.fmax(w_in, lo), hi)
    zk = ca.vertcat(w_start, 0, 0, 0, np.nan, np.nan)
    zk = _nested_steps(step_eval, n, int(max_iter))(zk, p_in)
    w_out = zk[:n]
    code_out = zk[n + 2]
    J_out, gnorm = final(zk[n + 4] < np.inf, w_out, p_in, zk[n + 3], zk[n + 4])
    converged = ca.logic_or(ca.logic_or(ca.logic_or(code_out == 1, code_out == 2), code_out == 4), gnorm <= gtol)
    finite = ca.fabs(J_out) + ca.sum1(ca.fabs(w_out)) < np.inf
    info = ca.vertcat(J_out, converged, zk[n + 1], code_out, gnorm, 0, finite)
    return ca.Function(name, [w_in, p_in], [w_out, info], ["w0", "p"], ["w", "info"])
