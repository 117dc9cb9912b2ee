"""The cost and the inequality rows of a :class:`~workbench.core.problem.HorizonProblem`, written
once in the user's units and used by every formulation (and, stage by stage, by
:mod:`workbench.core.stagewise`).

Rows are returned *scaled* — each row divided by the nominal magnitude of what it bounds
(state bounds by ``state_scale``, rate bounds by ``control_scale``, the user's path and terminal
rows by 1) — together with that magnitude, so a solver sees rows of comparable size and the
violation is reported in the user's units (row × scale). The points each row belongs to are
those of the :mod:`workbench.core.problem` docstring.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.problem import HorizonProblem

__all__ = ["objective", "point_rows", "rate_rows", "last_rows", "horizon_rows", "last_point"]

Rows = tuple[ca.SX, np.ndarray]  # (rows ≤ 0, each scaled; the scale of each row)


def _join(*parts: Rows) -> Rows:
    rows = [r for r, _ in parts if r.numel()]
    scale = [s for _, s in parts if len(s)]
    return (ca.vertcat(*rows) if rows else ca.SX(0, 1)), (np.concatenate(scale) if scale else np.zeros(0))


def _bound_rows(v, lo: np.ndarray, hi: np.ndarray, scale: np.ndarray) -> Rows:
    """(v − ub)/s ≤ 0 and (lb − v)/s ≤ 0 for the finite entries (upper first, per entry)."""
    rows, sc = [], []
    for j in range(len(lo)):
        if np.isfinite(hi[j]):
            rows.append((v[j] - float(hi[j])) / float(scale[j]))
            sc.append(scale[j])
        if np.isfinite(lo[j]):
            rows.append((float(lo[j]) - v[j]) / float(scale[j]))
            sc.append(scale[j])
    return (ca.vertcat(*rows) if rows else ca.SX(0, 1)), np.asarray(sc, float)


def _split(problem: HorizonProblem, x):
    nq = problem.model.nq
    return (x[:nq], x[nq:]) if problem.order == 2 else (x, ca.SX(0, 1))


def last_point(problem: HorizonProblem, x_last):
    """(q(HL), q̇ there) from the last state x(M+1): q(HL) = q(M+1) + Δt·q̇(M+1), q̇(M+1) (order 1: x, empty)."""
    q, qd = _split(problem, x_last)
    return (q + problem.dt * qd, qd) if problem.order == 2 else (q, qd)


def point_rows(problem: HorizonProblem, x, u, pm, state_bounds: bool = True) -> Rows:
    """The rows of one pair (x(i+1), u(i)): path constraints c(q, q̇, u) (scale 1), then — with
    ``state_bounds`` (formulations whose states are not decision variables) — the finite state
    bounds of x(i+1)."""
    q, qd = _split(problem, x)
    c = problem.stage_constraints(q, qd, u, pm)
    parts = [(c, np.ones(c.numel()))]
    if state_bounds:
        parts.append(_bound_rows(x, problem.lbx, problem.ubx, problem.state_scales))
    return _join(*parts)


def rate_rows(problem: HorizonProblem, du) -> Rows:
    """Control-rate bounds on Δu(i) = u(i) − u(i−1) (scale: control_scale)."""
    return _bound_rows(du, problem.lbdu, problem.ubdu, problem.control_scales)


def last_rows(problem: HorizonProblem, x_last, u_last, q_ref_last, pm) -> Rows:
    """The rows of the last point: for a second-order model the position bounds at q(HL) and the
    q-dependent path rows at (q(HL), q̇(M+1), u(M)); then the terminal constraints
    c_T(q(HL), q̇(M+1), q^N(HL)) (order 1: at x(HL), terminal constraints only)."""
    q, qd = last_point(problem, x_last)
    parts = []
    if problem.order == 2:
        nq = problem.model.nq
        parts.append(_bound_rows(q, problem.lbx[:nq], problem.ubx[:nq], problem.state_scales[:nq]))
        keep = problem.last_point_path_rows
        if keep:
            c = problem.stage_constraints(q, qd, u_last, pm)
            parts.append((c[keep], np.ones(len(keep))))
    c = problem.terminal_rows(q, qd, q_ref_last, pm)
    parts.append((c, np.ones(c.numel())))
    return _join(*parts)


def objective(problem: HorizonProblem, xs: list, us: list, p) -> ca.SX:
    """J of the problem (the HorizonProblem docstring) at the states x(1..M+1) and controls
    u(1..M), all in the user's units; p the NLP parameter vector."""
    _, qref, pm = problem.unpack_symbols(p)
    qs = problem.positions(xs)
    HL, M = problem.horizon, problem.n_controls
    J = 0
    if problem.state_cost is not None:
        for ell in range(problem.order, HL):  # 0-based index of points order+1..HL
            J = J + problem.state_cost(qs[ell], qref[:, ell])
    if problem.control_cost is not None:
        first = problem.order if problem.control_points == "paired" else 0
        for i in range(first, M):
            J = J + problem.control_cost(us[i])
    if problem.stage_cost is not None:
        pd = problem.parameter_symbols(pm)
        for i in range(M):  # pairs (x(i+1), u(i)) with q^N(i+1)
            J = J + problem.stage_cost(xs[i + 1], us[i], qref[:, i + 1], pd)
    if problem.control_rate_cost is not None:
        prev = problem.previous_control_symbol(p)
        for u in us:
            J = J + problem.control_rate_cost(u - prev)
            prev = u
    if problem.terminal_cost is not None:
        q, qd = last_point(problem, xs[-1])
        J = J + problem.terminal_cost(q, qd, qref[:, HL - 1])
    return J


def horizon_rows(problem: HorizonProblem, xs: list, us: list, p, state_bounds: bool) -> Rows:
    """Every inequality row of the horizon, stage by stage: for i = 1..M the rows of the pair
    (x(i+1), u(i)) (:func:`point_rows`) and its rate rows, then the last point's rows
    (:func:`last_rows`). The order is the one :mod:`workbench.core.stagewise` assigns to stages."""
    _, qref, pm = problem.unpack_symbols(p)
    prev = problem.previous_control_symbol(p)
    parts = []
    for i, u in enumerate(us):
        parts.append(point_rows(problem, xs[i + 1], u, pm, state_bounds))
        parts.append(rate_rows(problem, u - prev))
        prev = u
    parts.append(last_rows(problem, xs[-1], us[-1], qref[:, problem.horizon - 1], pm))
    return _join(*parts)
