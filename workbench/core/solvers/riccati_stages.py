"""The per-stage SX Functions of "riccati-newton" (:mod:`workbench.core.solvers.riccati_newton`).

One stage k of the embedded objective (:mod:`workbench.core.stagewise`), x_{k+1} = F(x_k, u_k),
J = Σ_k L_k + T(x_M), gives the pieces the sweeps of a Newton step run over (``mapaccum``); x_k
is the stage state (scaled, with the previous control where the problem has control rates), u_k
the scaled control, r_k = [q^N_k; q^N_{k+1}]:

* ``roll``: ([x_k; J], u_k, …) -> ([x_{k+1}; J + L_k], x_k) — the roll-out and its cost;
* ``adjoint``: (λ_{k+1}, x_k, u_k, …) -> (λ_k, ∇_{u_k}J) with λ_k = ∇_x L + A_kᵀλ_{k+1};
* ``riccati``: ([λ_{k+1}; s_{k+1}; S_{k+1}], x_k, u_k, …, mask_k, e_k, reg) -> ([λ_k; s_k; S_k], A_k,
  B_k, k_k, vec K_k, pd_k, exact_k, −Q_uᵀk_k, ∇_{u_k}J): the Riccati recursion of the Newton step
  (Dunn & Bertsekas 1989) with the stage Hessian ∇²_zz H_k of H_k = L_k + λ_{k+1}ᵀF_k, the adjoint
  carried along (so the first step of a solve needs no gradient sweep of its own: the Riccati
  sweep returns ∇J); pd_k: the (shifted) Q_uu is positive definite, exact_k: it was
  without a shift; Σ_k −Q_uᵀk_k = Σ_k Q_uᵀQ_uu⁻¹Q_u is the model's decrement λ² = −∇Jᵀd, summed
  from the stages (where ∇J itself is the open-loop gradient an unstable roll-out inflates);
* ``newton_forward``: (δx_k, A_k, B_k, k_k, vec K_k) -> (δx_{k+1}, δu_k = k_k + K_k δx_k);
* ``feedback_roll``: ([x̂_k; J], u_k, x_k, f_k, vec K_k, α, …) -> ([x̂_{k+1}; J + L_k], û_k, x̂_k)
  with û_k = u_k + α f_k + K_k(x̂_k − x_k): the trial point of the closed-loop line search (the
  forward pass of DDP): the Riccati gains feed back the deviation of the new roll-out from the
  old one, so a trial does not run away along an unstable roll-out the way the open-loop trial
  u + α d does; its tangent at α = 0 is the Newton direction (x̂ − x = α δx + O(α²)); with a box
  (``masked``) û_k is clamped to the stage's bounds (lo_k, hi_k), the last two inputs — the
  forward pass of box-DDP (Tassa, Mansard & Todorov 2014);
* ``curvature``: ([δx_k; q], x_k, u_k, λ_{k+1}, …, v_k) -> ([A δx_k + B v_k; q + zᵀ∇²H_k z]),
  z = (δx_k, v_k): vᵀ∇²J v along a direction v by one linear forward sweep (the Cauchy step's
  curvature, needed only where the Newton step is not taken);
* ``terminal`` T, ``terminal_grad`` ∇T, ``terminal_hess`` (∇T, ∇²T lower, vec ∇²T), of (x_M, q^N
  window, p, a_M, e_T) with e_T = [λ^AL_T; ρ] of the terminal rows (their AL share in T): each sweep
  evaluates only the derivatives it uses. S travels as its lower triangle (:func:`lower`).

A_k and B_k travel from the Riccati to the forward sweep as their *non-constant structural
nonzeros* only (:func:`packed`): the Euler step x + Δt·f makes A_k = I + Δt·∂f/∂x, whose identity
and Δt entries are constants of the forward function, and SCARA's B_k has 10 nonzeros of 32. The
SX Functions are built with common-subexpression elimination (``cse``).

Regularisation (``regularize``): the Riccati stage takes a flag ``reg``. With reg = 0 it is the
exact Newton step of J(U) (the adjoint λ in ∇²_zz H_k). Where that step is not positive
definite or finds no decrease, the caller runs the sweep again with reg = 1: the second-order
dynamics term with the value gradient s_{k+1} of the recursion instead of λ (differential dynamic
programming's V_x·F_zz, Mayne 1966 — quadratically convergent as Newton, and bounded where λ,
the sensitivity of J to x_k through the open-loop roll-out, grows exponentially along an
unstable one), and where a Q_uu is still not positive definite the Levenberg–Marquardt shift
Q_uu + μ_k I, μ_k = max_i(Σ_{j≠i}|Q_ij| − Q_ii) + :data:`LM_FLOOR`·max|diag Q_uu| (strictly
diagonally dominant: positive definite, so the step is the exact step of a positive-definite
model and a descent direction). The Newton tests (step size, decrement) certify only exact steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from workbench.core.linalg import cholesky_solve, sparse_cholesky
from workbench.core.stagewise import StageFunctions

__all__ = ["StagePieces", "stage_pieces", "dominance_shift", "packed", "lower", "symmetric", "n_lower", "sweep", "LM_FLOOR", "BLOCK"]

_CSE = {"cse": True}
#: Stages per SX block in the sweeps of the small stage Functions (roll-out, adjoint, forward):
#: a mapaccum call per stage costs about as much as their few hundred instructions.
BLOCK = 5
#: The Levenberg–Marquardt shift's floor, relative to max|diag Q_uu| of the stage: large enough
#: that the gains K = −Q̃_uu⁻¹Q_ux of a shifted stage stay of the order of the unshifted ones.
LM_FLOOR = 1e-3


def n_lower(n: int) -> int:
    """Entries of the lower triangle of an n × n matrix."""
    return n * (n + 1) // 2


def lower(Mx):
    """The lower triangle of a square matrix, column by column: S travels as n(n+1)/2 numbers
    and only one triangle of S_k = Q_xx + KᵀQ_ux is computed (the other is its mirror)."""
    n = Mx.shape[0]
    return ca.vertcat(*[Mx[i, j] for j in range(n) for i in range(j, n)])


def symmetric(v, n: int):
    """The symmetric n × n matrix of the lower-triangle entries ``v`` (:func:`lower`'s order)."""
    idx, k = {}, 0
    for j in range(n):
        for i in range(j, n):
            idx[(i, j)] = idx[(j, i)] = k
            k += 1
    return ca.vertcat(*[ca.horzcat(*[v[idx[(i, j)]] for j in range(n)]) for i in range(n)])


def dominance_shift(Quu: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(max_i(Σ_{j≠i}|Q_ij| − Q_ii), max_i|Q_ii|): a shift of Q_uu by more than the first makes it
    strictly diagonally dominant, hence positive definite (Gershgorin); the second is its scale."""
    nu = Quu.shape[0]
    scale, excess = ca.SX(0), ca.SX(0)
    for i in range(nu):
        scale = ca.fmax(scale, ca.fabs(Quu[i, i]))
    for i in range(nu):
        row = sum(ca.fabs(Quu[i, j]) for j in range(nu) if j != i)
        excess = ca.fmax(excess, row - Quu[i, i])
    return excess, scale


def packed(expr: ca.SX, name: str) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(values, symbols, rebuilt) for a sparse SX matrix: ``values`` the non-constant
    structural nonzeros of ``expr`` (what travels between Functions), ``symbols`` SX symbols
    of the same length, ``rebuilt`` the matrix with those symbols where ``expr`` has them and
    its constants elsewhere (so a Function of ``rebuilt`` folds the constants in)."""
    sp = expr.sparsity()
    nz = expr.nonzeros()
    free = [i for i, e in enumerate(nz) if not e.is_constant()]
    sym = ca.SX.sym(name, len(free))
    entries = list(nz)
    for j, i in enumerate(free):
        entries[i] = sym[j]
    rebuilt = ca.SX(sp, ca.vertcat(*entries)) if entries else ca.SX(sp)
    values = ca.vertcat(*[nz[i] for i in free]) if free else ca.SX(0, 1)
    return values, sym, rebuilt


@dataclass(frozen=True)
class StagePieces:
    """The stage Functions (see the module docstring) and the packed sizes of A_k, B_k."""

    roll: ca.Function
    adjoint: ca.Function
    riccati: ca.Function
    newton_forward: ca.Function
    feedback_roll: ca.Function
    curvature: ca.Function
    terminal: ca.Function
    terminal_grad: ca.Function
    terminal_hess: ca.Function
    n_A: int
    n_B: int


def stage_pieces(st: StageFunctions, masked: bool, pd_tol: float, al: bool, regularize: bool) -> StagePieces:
    """The per-stage SX Functions. Each takes the stage data e = [λ^AL_k; ρ] last (empty without
    rows h): with ``al`` the stage cost is L + (‖max(0, λ^AL_k + ρh_k)‖² − ‖λ^AL_k‖²)/2ρ, stage k's
    share of the augmented Lagrangian of :func:`workbench.core.solvers.bounded.augmented_nlp`.
    ``masked``: the Riccati stage takes a mask (1 free, 0 fixed control), the fixed controls
    get identity rows/columns of Q_uu and no gradient (projected Newton)."""
    nx, nu, nq, npm = st.nx, st.nu, st.nq, st.n_model_parameters
    x, u, r, pm = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("r", 2 * nq), ca.SX.sym("pm", npm)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    nh = st.n_stage_rows
    e = ca.SX.sym("e", nh + 1 if al else 0)
    Jc = ca.SX.sym("J")
    F = st.dynamics(x, u, pm)
    L = st.stage_cost(x, u, r, pm, a, b)
    if al and nh:  # (with terminal rows alone e = [ρ]: the stages carry no AL term)
        lam_k, rho = e[:nh], e[nh]
        L = L + (ca.sumsqr(ca.fmax(0, lam_k + rho * st.inequalities(x, u, pm))) - ca.sumsqr(lam_k)) / (2 * rho)
    data = [r, pm, a, b]
    roll = ca.Function("stage_roll", [ca.vertcat(x, Jc), u, *data, e], [ca.vertcat(F, Jc + L), x], _CSE)

    A, B = ca.jacobian(F, x), ca.jacobian(F, u)
    lx, lu = ca.gradient(L, x), ca.gradient(L, u)
    lam = ca.SX.sym("lam", nx)  # λ_{k+1}
    adjoint = ca.Function("stage_adjoint", [lam, x, u, *data, e], [lx + A.T @ lam, lu + B.T @ lam], _CSE)

    z = ca.vertcat(x, u)
    Hz = ca.hessian(L + ca.dot(lam, F), z)[0]
    s, Sv = ca.SX.sym("s", nx), ca.SX.sym("S", n_lower(nx))
    S = symmetric(Sv, nx)
    mask = ca.SX.sym("mask", nu if masked else 0)
    reg = ca.SX.sym("reg", 1 if regularize else 0)
    # the second-order dynamics term: the adjoint λ (exact Newton) or, with reg = 1, the value
    # gradient s_{k+1} (DDP's V_x·F_zz: bounded where λ grows along an unstable roll-out)
    Hr = ca.hessian(L + ca.dot(lam * (1 - reg[0]) + s * reg[0], F), z)[0] if regularize else Hz
    Qx, Qu = lx + A.T @ s, lu + B.T @ s
    Qxx = Hr[:nx, :nx] + A.T @ S @ A
    Quu = Hr[nx:, nx:] + B.T @ S @ B
    Qux = Hr[nx:, :nx] + B.T @ S @ A
    if masked:  # fixed (active) controls: δu_j = 0 — identity rows/columns, no gradient
        Quu = (mask @ mask.T) * Quu + ca.diag(1 - mask)
        Qu = mask * Qu
        Qux = ca.diag(mask) @ Qux
    excess, scale = dominance_shift(Quu)
    order, Lc, pd = sparse_cholesky(Quu, pd_tol * scale)
    exact = pd
    if regularize:  # reg = 1: the Gershgorin shift where Q_uu is not positive definite
        shift = ca.if_else(ca.logic_or(pd, reg[0] == 0), 0, ca.fmax(excess, 0) + LM_FLOOR * ca.fmax(scale, 1e-300))
        order, Lc, pd = sparse_cholesky(Quu + shift * ca.SX.eye(nu), 0.0)
    k = cholesky_solve(order, Lc, -Qu)
    K = ca.horzcat(*[cholesky_solve(order, Lc, -Qux[:, j]) for j in range(nx)])
    S_new = Qxx + K.T @ Qux
    A_vals, A_sym, A_m = packed(A, "A")
    B_vals, B_sym, B_m = packed(B, "B")
    riccati = ca.Function(
        "stage_riccati", [ca.vertcat(lam, s, Sv), x, u, *data, mask, e, reg],
        [ca.vertcat(lx + A.T @ lam, Qx + K.T @ Qu, lower(S_new)), A_vals, B_vals, k, ca.vec(K), pd, exact,
         -ca.dot(Qu, k), lu + B.T @ lam], _CSE)

    dx, kv, Kv = ca.SX.sym("dx", nx), ca.SX.sym("k", nu), ca.SX.sym("K", nu * nx)
    du = kv + ca.reshape(Kv, nu, nx) @ dx
    newton_forward = ca.Function("stage_forward", [dx, A_sym, B_sym, kv, Kv], [A_m @ dx + B_m @ du, du], _CSE)

    xo, ff, alpha = ca.SX.sym("x_old", nx), ca.SX.sym("f", nu), ca.SX.sym("alpha")
    lo, hi = ca.SX.sym("lo", nu if masked else 0), ca.SX.sym("hi", nu if masked else 0)
    u_hat = u + alpha * ff + ca.reshape(Kv, nu, nx) @ (x - xo)
    if masked:  # a box: the trial control clamped to it (the forward pass of box-DDP, Tassa et al. 2014)
        u_hat = ca.fmin(ca.fmax(u_hat, lo), hi)
    F_hat, L_hat = ca.substitute([F, L], [u], [u_hat])
    feedback_roll = ca.Function("stage_feedback_roll", [ca.vertcat(x, Jc), u, xo, ff, Kv, alpha, *data, e, lo, hi],
                                [ca.vertcat(F_hat, Jc + L_hat), u_hat, x], _CSE)

    quad, v = ca.SX.sym("quad"), ca.SX.sym("v", nu)
    zc = ca.vertcat(dx, v)
    curvature = ca.Function("stage_curvature", [ca.vertcat(dx, quad), x, u, lam, *data, e, v],
                            [ca.vertcat(A @ dx + B @ v, quad + ca.dot(zc, Hz @ zc))], _CSE)

    R = ca.SX.sym("R", nq, st.order)
    aM = ca.SX.sym("aM")
    nt = st.n_terminal_rows
    eT = ca.SX.sym("eT", nt + 1 if al and nt else 0)  # [λ^AL_T; ρ] of the last point's rows
    T = st.terminal_cost(x, R, pm, aM)
    if al and nt:
        lam_T, rho = eT[:nt], eT[nt]
        T = T + (ca.sumsqr(ca.fmax(0, lam_T + rho * st.terminal_inequalities(x, R, pm))) - ca.sumsqr(lam_T)) / (2 * rho)
    Tx = ca.gradient(T, x)
    tin = [x, R, pm, aM, eT]
    terminal = ca.Function("terminal", tin, [T], _CSE)
    terminal_grad = ca.Function("terminal_grad", tin, [Tx], _CSE)
    Txx = ca.hessian(T, x)[0]
    terminal_hess = ca.Function("terminal_hess", tin, [Tx, lower(Txx), ca.vec(Txx)], _CSE)
    return StagePieces(roll, adjoint, riccati, newton_forward, feedback_roll, curvature, terminal, terminal_grad,
                       terminal_hess, int(A_vals.numel()), int(B_vals.numel()))


def _block(f: ca.Function, B: int, name: str) -> ca.Function:
    """B stages of ``f`` inlined into one SX Function: (c0, inputs × B) -> (c_B, carries × B,
    outputs × B), the columns of a stage's inputs and outputs side by side as mapaccum has them."""
    c = c0 = ca.SX.sym("c0", f.sparsity_in(0))
    ins = [ca.SX.sym(f"in{i}", f.size1_in(i), B) for i in range(1, f.n_in())]
    carries, outs = [], [[] for _ in range(f.n_out() - 1)]
    for k in range(B):
        r = f.call([c, *(v[:, k] for v in ins)])
        c = r[0]
        carries.append(c)
        for j, o in enumerate(r[1:]):
            outs[j].append(o)
    return ca.Function(name, [c0, *ins], [c, ca.horzcat(*carries), *(ca.horzcat(*o) for o in outs)], _CSE)


def sweep(f: ca.Function, M: int, name: str, block: int = 1) -> ca.Function:
    """``f.mapaccum(name, M)`` — (c0, inputs with M columns) -> (the carry after every stage,
    outputs with M columns) — with ``block`` stages per call of an inlined SX block (the same
    operations: bit for bit the same results; fewer calls where f is small)."""
    n_blk, rem = divmod(M, block) if block > 1 else (0, M)
    if n_blk == 0:
        return f.mapaccum(name, M)
    c0 = ca.MX.sym("c0", f.sparsity_in(0))
    ins = [ca.MX.sym(f"in{i}", f.size1_in(i), M) for i in range(1, f.n_in())]
    main = _block(f, block, f"{name}_block{block}").mapaccum(f"{name}_blocks", n_blk)
    _, C, *O = main(c0, *(v[:, :n_blk * block] for v in ins))
    if rem:
        _, Cr, *Or = _block(f, rem, f"{name}_block{rem}")(C[:, -1], *(v[:, n_blk * block:] for v in ins))
        C, O = ca.horzcat(C, Cr), [ca.horzcat(a, b) for a, b in zip(O, Or)]
    return ca.Function(name, [c0, *ins], [C, *O])
