"""A horizon problem cut into stages: the pieces a Riccati recursion runs over.

The objective of :class:`~workbench.core.problem.HorizonProblem` (eq. 3.27) with the Euler
roll-out x_{k+1} = F(x_k, u_k) = x_k + Δt·f(x_k, u_k) (x_0 = x(1) given) is

    J(U) = Σ_{k=0}^{M−1} L(x_k, u_k, q^N_k, p; a_k, b_k) + T(x_M, q^N_{M..}, p; a_M),
    L = a_k·Φ^q(q(x_k), q^N_k) + b_k·Φ^F(u_k),

a_k = 1 where grid point k is a costed point (k ≥ order), b_k = 1 where u_k is penalised
(control_points "all", or "paired": k ≥ order); T holds the last point(s): Φ^q(q(x_M), q^N_M)
(if M ≥ order), for a second-order model Φ^q(q_M + Δt·q̇_M, q^N_{M+1}) of the kinematic
last position q(HL), and the problem's terminal cost Φ^T(q(HL), q̇(M+1), q^N(HL)) where it has one. Each piece is one small SX Function of one stage, so a solver built on
them (map/mapaccum) has a size independent of the horizon. ``tests/test_riccati_newton.py``
checks that the stage sum equals the formulation's J.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench.core.problem import HorizonProblem

__all__ = ["StageFunctions", "stage_functions"]


@dataclass(frozen=True)
class StageFunctions:
    """dynamics (x, u, p_model) -> x⁺; stage_cost (x, u, q^N_k, p_model, a, b) -> L;
    terminal_cost (x_M, q^N window of the last ``order`` points (nq × order), p_model, a_M) -> T;
    a, b: the per-stage weights (length M); a_terminal: a_M; inequalities (x_k, u_k, p_model) ->
    h_k ≤ 0, the rows of stage k in the embedded NLP's h: the n_path path constraints
    c(x_{k+1}, u_k) and the n_state_bounds finite state bounds of x_{k+1} = F(x_k, u_k). The NLP's
    h stacks [c_0 … c_{M−1}; sb_0 … sb_{M−1}] (HorizonProblem.path_rows, state_bound_rows)."""

    dynamics: ca.Function
    stage_cost: ca.Function
    terminal_cost: ca.Function
    a: np.ndarray
    b: np.ndarray
    a_terminal: float
    inequalities: ca.Function
    n_path: int
    n_state_bounds: int
    nx: int
    nu: int
    nq: int
    n_model_parameters: int
    M: int
    order: int


def stage_functions(problem: HorizonProblem) -> StageFunctions:
    """The stage decomposition of ``problem``'s embedded objective (see the module docstring)."""
    m = problem.model
    nx, nu, nq, npm, M, order = m.nx, m.nu, m.nq, m.n_parameters, problem.n_controls, problem.order
    x, u, r, pm = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("r", nq), ca.SX.sym("pm", npm)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    dynamics = ca.Function("stage_dynamics", [x, u, pm], [m.euler_step(x, u, pm, problem.dt)],
                           ["x", "u", "pm"], ["x_next"])
    L = a * problem.state_cost(m.position(x), r)
    if problem.control_cost is not None:
        L = L + b * problem.control_cost(u)
    stage_cost = ca.Function("stage_cost", [x, u, r, pm, a, b], [L], ["x", "u", "r", "pm", "a", "b"], ["L"])
    R = ca.SX.sym("R", nq, order)
    T = a * problem.state_cost(m.position(x), R[:, 0])
    q_last = x[:nq] + problem.dt * x[nq:] if order == 2 else x  # q(HL)
    if order == 2:
        T = T + problem.state_cost(q_last, R[:, 1])
    if problem.terminal_cost is not None:  # Φ^T(q(HL), q̇(M+1), q^N(HL))
        T = T + problem.terminal_cost(q_last, x[nq:] if order == 2 else ca.SX(0, 1), R[:, order - 1])
    terminal_cost = ca.Function("terminal_cost", [x, R, pm, a], [T], ["x", "R", "pm", "a"], ["T"])
    xn = m.euler_step(x, u, pm, problem.dt)
    qn, qdn = (xn[:nq], xn[nq:]) if order == 2 else (xn, ca.SX(0, 1))
    c = problem.stage_constraints(qn, qdn, u, pm)
    sb = problem.state_bound_rows([x, xn])  # the rows of x_{k+1} only (it skips its first state)
    inequalities = ca.Function("stage_inequalities", [x, u, pm], [ca.vertcat(c, sb)], ["x", "u", "pm"], ["h"])
    ks = np.arange(M)
    a_k = (ks >= order).astype(float)
    first = order if problem.control_points == "paired" else 0
    b_k = (ks >= first).astype(float)
    return StageFunctions(dynamics, stage_cost, terminal_cost, a_k, b_k, float(M >= order), inequalities,
                          int(c.numel()), int(sb.numel()), nx, nu, nq, npm, M, order)
