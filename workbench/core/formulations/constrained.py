"""Formulation "constrained": multiple shooting, the Euler defects as equality constraints.

Eq. (3.26): minimise Σ Φ(q^o(ℓ), F(ℓ)) subject to (x(i+1) − x(i))/Δt − f(x(i), F(i)) = 0,
by varying the controls F(1..M) *and* the states x(2..M+1). The defects are scaled by Δt
(x(i+1) − x(i) − Δt·f = 0), which has the same solution set. A Lagrange multiplier per
defect is what IPOPT and SQP compute; the sequential reduced gradient uses one Gram–Schmidt
column per defect instead.

A :class:`~workbench.core.problem.StaticProblem` enters directly: w = x, g = (g_1..g_K).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.formulations.base import (FORMULATIONS, NLP, Formulation, StageLayout, control_bounds,
                   horizon_controls, rollout_function, trajectory_outputs)


def static_nlp(problem: StaticProblem, formulation: str, g_of, options: dict, folded: bool = False) -> NLP:
    """Shared by both constrained formulations of a static problem; ``g_of(g)`` folds the g_k
    (``folded``: into one row G)."""
    x, theta, f, g = problem.symbols()
    dfun = ca.Function("defects", [x, theta], [g])
    n = problem.n
    return NLP(
        formulation=formulation, problem=problem, w=x, p=theta, f=f, g=g_of(g),
        lbw=np.full(n, -np.inf), ubw=np.full(n, np.inf), defects=dfun,
        decode=ca.Function("decode", [x, theta], [x]),
        guess_from_controls=lambda U, p: np.asarray(U, float).reshape(-1),
        default_guess=lambda p: problem.x0.copy(), options=options, feasibility_tol=problem.feasibility_tol,
        folded_constraint=folded,
    )


def shooting_parts(problem: HorizonProblem):
    """Symbols shared by the multiple-shooting formulations: w = [vec U; vec X(2..M+1)];
    the state bounds are bounds on X, the path constraints the inequality rows h."""
    m = problem.model
    M = problem.n_controls
    U, us = horizon_controls(problem)
    Xv = ca.SX.sym("X", m.nx, M)
    p = ca.SX.sym("p", problem.n_parameters)
    x1, qref, pm = problem.unpack_symbols(p)
    xs = [x1] + [Xv[:, i] for i in range(M)]
    defects = ca.vertcat(*[xs[i + 1] - m.euler_step(xs[i], us[i], pm, problem.dt) for i in range(M)])
    w = ca.vertcat(ca.vec(U), ca.vec(Xv))
    f = problem.objective(problem.positions(xs), us, qref, xs)
    lbu, ubu = control_bounds(problem)
    lbw = np.concatenate([lbu, np.tile(problem.lbx, M)])
    ubw = np.concatenate([ubu, np.tile(problem.ubx, M)])
    h = problem.path_rows(xs, us, pm)
    decode = ca.Function("decode", [w, p], trajectory_outputs(problem, xs, U), ["w", "p"], ["q", "qd", "u"])
    roll = rollout_function(problem)

    def guess_from_controls(Uval, pval):
        Uval = np.asarray(Uval, float).reshape(m.nu, M, order="F")
        X = np.asarray(roll(Uval, pval))
        return np.concatenate([Uval.reshape(-1, order="F"), X[:, 1:].reshape(-1, order="F")])

    def default_guess(pval):
        return guess_from_controls(np.zeros((m.nu, M)), pval)

    return w, p, f, defects, lbw, ubw, decode, guess_from_controls, default_guess, h


def shooting_layout(problem: HorizonProblem) -> StageLayout:
    """The stages of w = [vec U; vec X(2..M+1)], g = the defects in order (see shooting_parts)."""
    m, M = problem.model, problem.n_controls
    nx, nu = m.nx, m.nu
    x = [()] + [tuple(range(nu * M + k * nx, nu * M + (k + 1) * nx)) for k in range(M)]
    u = [tuple(range(k * nu, (k + 1) * nu)) for k in range(M)] + [()]
    dyn = [tuple(range(k * nx, (k + 1) * nx)) for k in range(M)]
    return StageLayout(tuple(x), tuple(u), tuple(dyn), tuple(() for _ in range(M + 1)))


@FORMULATIONS.register("constrained")
class Constrained(Formulation):
    """Multiple shooting with K = nx·M Euler defects as equality constraints (eq. 3.26)."""

    options: dict = {}

    @classmethod
    def build(cls, problem, **options) -> NLP:
        if isinstance(problem, StaticProblem):
            return static_nlp(problem, cls.name, lambda g: g, options)
        w, p, f, d, lbw, ubw, decode, gfc, dg, h = shooting_parts(problem)
        return NLP(cls.name, problem, w, p, f, d, lbw, ubw, ca.Function("defects", [w, p], [d]),
                   decode, gfc, dg, options, h=h, feasibility_tol=problem.feasibility_tol,
                   stages=shooting_layout(problem), dynamics_defects=True)
