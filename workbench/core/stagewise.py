"""A horizon problem cut into stages: the pieces a Riccati recursion runs over.

The objective of :class:`~workbench.core.problem.HorizonProblem` with the Euler roll-out
x_{k+1} = x_k + Δt·f(x_k, u_k) (x_0 = x(1) given, u_k = u(k+1), k = 0..M−1) is written over the
*stage state* s_k and the stage control ũ_k, both scaled (s = x/state_scale, ũ = u/control_scale),
where the stage state carries the previous control too when the problem needs it (control rates,
or a second-order model whose last-point path rows read u(M)): s_k = [x̃_k; ũ_{k−1}], ũ_{−1} the
control applied last. Then

    J(U) = Σ_{k=0}^{M−1} L_k(s_k, ũ_k) + T(s_M),
    L_k = a_k·Φ^q(q(x_k), q^N_k) + b_k·Φ^F(u_k) + L(x_{k+1}, u_k, q^N_{k+1}, p) + R(u_k − u_{k−1}),

a_k = 1 where grid point k+1 is a costed point (k ≥ order), b_k = 1 where u_k is penalised
(control_points "all", or "paired": k ≥ order); T holds the last point(s): Φ^q(q(x_M), q^N_M)
(if M ≥ order), for a second-order model Φ^q(q(HL), q^N_{M+1}) of the kinematic last position
q(HL) = q_M + Δt·q̇_M, and the terminal cost Φ^T(q(HL), q̇(M+1), q^N(HL)). The inequality rows
of stage k are those of the pair (x_{k+1}, u_k) and its rate (:func:`point_rows`,
:func:`rate_rows`, x_{k+1} = F(x_k, u_k) substituted), the terminal rows those of the last point
(:func:`last_rows`) — the stage-major order of the embedded formulation's h. Each piece is one
small SX Function of one stage, so a solver built on them (map/mapaccum) has a size independent
of the horizon. ``tests/test_riccati_newton.py`` checks that the stage sum equals the
formulation's J.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.horizon_terms import last_point, last_rows, point_rows, rate_rows
from workbench.core.problem import HorizonProblem

__all__ = ["StageFunctions", "stage_functions"]


@dataclass(frozen=True)
class StageFunctions:
    """dynamics (s, ũ, p_model) -> s⁺; stage_cost (s, ũ, r, p_model, a, b) -> L_k with r =
    [q^N_k; q^N_{k+1}] (2·nq); terminal_cost (s_M, R, p_model, a_M) -> T with R the q^N window
    of the last ``order`` points (nq × order); a, b: the per-stage weights (length M);
    a_terminal: a_M; inequalities (s, ũ, p_model) -> h_k ≤ 0 (n_stage_rows rows, scaled by
    stage_row_scale); terminal_inequalities (s_M, R, p_model) -> h_T ≤ 0 (n_terminal_rows rows,
    terminal_row_scale). From the NLP parameter vector p: initial (p) -> s_0, references (p) ->
    the q^N window (nq × HL), model_parameters (p) -> p_model. states (s) -> x in the user's
    units. nx is the size of the stage state (the model's nx, + nu where it carries the previous
    control); nu, nq, M, order as the problem's."""

    dynamics: ca.Function
    stage_cost: ca.Function
    terminal_cost: ca.Function
    a: np.ndarray
    b: np.ndarray
    a_terminal: float
    inequalities: ca.Function
    terminal_inequalities: ca.Function
    n_stage_rows: int
    n_terminal_rows: int
    stage_row_scale: np.ndarray
    terminal_row_scale: np.ndarray
    initial: ca.Function
    references: ca.Function
    model_parameters: ca.Function
    states: ca.Function
    nx: int
    nu: int
    nq: int
    n_model_parameters: int
    M: int
    order: int

    @property
    def carries_previous_control(self) -> bool:
        return self.nx > self.states.size_out(0)[0]


def stage_functions(problem: HorizonProblem, scaled: bool = True) -> StageFunctions:
    """The stage decomposition of ``problem``'s embedded objective (see the module docstring);
    ``scaled=False`` gives the same pieces in the user's units (a peer with its own scaling)."""
    m = problem.model
    nx, nu, nq, npm, M, order = m.nx, m.nu, m.nq, m.n_parameters, problem.n_controls, problem.order
    sx = problem.state_scales if scaled else np.ones(nx)
    su = problem.control_scales if scaled else np.ones(nu)
    carry = problem.has_control_rates or (order == 2 and _last_rows_read_u(problem))
    ns = nx + (nu if carry else 0)
    s, us, r, pm = ca.SX.sym("s", ns), ca.SX.sym("u", nu), ca.SX.sym("r", 2 * nq), ca.SX.sym("pm", npm)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    x, u = ca.DM(sx) * s[:nx], ca.DM(su) * us  # the user's units
    u_prev = ca.DM(su) * s[nx:] if carry else ca.DM.zeros(nu)
    xn = m.euler_step(x, u, pm, problem.dt)
    s_next = ca.vertcat(xn / ca.DM(sx), us) if carry else xn / ca.DM(sx)
    dynamics = ca.Function("stage_dynamics", [s, us, pm], [s_next], ["x", "u", "pm"], ["x_next"])

    L = 0
    if problem.state_cost is not None:
        L = L + a * problem.state_cost(m.position(x), r[:nq])
    if problem.control_cost is not None:
        L = L + b * problem.control_cost(u)
    if problem.stage_cost is not None:
        L = L + problem.stage_cost(xn, u, r[nq:], problem.parameter_symbols(pm))
    if problem.control_rate_cost is not None:
        L = L + problem.control_rate_cost(u - u_prev)
    stage_cost = ca.Function("stage_cost", [s, us, r, pm, a, b], [ca.SX(L) if not isinstance(L, ca.SX) else L],
                             ["x", "u", "r", "pm", "a", "b"], ["L"])

    R = ca.SX.sym("R", nq, order)
    q_last, qd_last = last_point(problem, x)
    T = 0
    if problem.state_cost is not None:
        T = a * problem.state_cost(m.position(x), R[:, 0])
        if order == 2:
            T = T + problem.state_cost(q_last, R[:, 1])
    if problem.terminal_cost is not None:
        T = T + problem.terminal_cost(q_last, qd_last, R[:, order - 1])
    terminal_cost = ca.Function("terminal_cost", [s, R, pm, a], [ca.SX(T) if not isinstance(T, ca.SX) else T],
                                ["x", "R", "pm", "a"], ["T"])

    c, c_scale = point_rows(problem, xn, u, pm, state_bounds=True)
    rr, r_scale = rate_rows(problem, u - u_prev)
    inequalities = ca.Function("stage_inequalities", [s, us, pm], [ca.vertcat(c, rr)], ["x", "u", "pm"], ["h"])
    ht, t_scale = last_rows(problem, x, u_prev, R[:, order - 1], pm)
    terminal_inequalities = ca.Function("terminal_inequalities", [s, R, pm], [ht], ["x", "R", "pm"], ["h"])

    p = ca.SX.sym("p", problem.n_parameters)
    x1, qref, pmp = problem.unpack_symbols(p)
    s0 = x1 / ca.DM(sx)
    if carry:
        s0 = ca.vertcat(s0, problem.previous_control_symbol(p) / ca.DM(su))
    initial = ca.Function("stage_initial", [p], [s0])
    references = ca.Function("stage_references", [p], [qref])
    model_parameters = ca.Function("stage_model_parameters", [p], [pmp])
    states = ca.Function("stage_states", [s], [ca.DM(sx) * s[:nx]])

    ks = np.arange(M)
    a_k = (ks >= order).astype(float)
    first = order if problem.control_points == "paired" else 0
    b_k = (ks >= first).astype(float)
    return StageFunctions(dynamics, stage_cost, terminal_cost, a_k, b_k, float(M >= order), inequalities,
                          terminal_inequalities, int(c.numel() + rr.numel()), int(ht.numel()),
                          np.concatenate([c_scale, r_scale]), t_scale, initial, references, model_parameters,
                          states, ns, nu, nq, npm, M, order)


def _last_rows_read_u(problem: HorizonProblem) -> bool:
    """Whether the last point's path rows (q(HL), q̇(M+1), u(M)) depend on u(M)."""
    rows = problem.last_point_path_rows
    if not rows:
        return False
    m = problem.model
    q, qd, u = ca.SX.sym("q", m.nq), ca.SX.sym("qd", m.nq), ca.SX.sym("u", m.nu)
    c = problem.stage_constraints(q, qd, u, ca.SX.sym("p", m.n_parameters))
    return bool(ca.depends_on(c[rows], u))
