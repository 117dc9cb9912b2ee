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

from workbench.core.horizon_terms import horizon_rows, objective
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


def shooting_parts(problem: HorizonProblem) -> dict:
    """Symbols shared by the multiple-shooting formulations, in scaled variables
    w = [vec Ũ; vec X̃(2..M+1)] (Ũ = U/control_scale, X̃ = X/state_scale): the defects
    d = x(i+1) − x(i) − Δt·f in the user's units and the scaled g = d/state_scale the solver sees;
    the state bounds are bounds on X̃; h the inequality rows of :func:`horizon_rows` (path, rate,
    last-point and terminal rows; scaled, with their scales)."""
    m = problem.model
    M = problem.n_controls
    sx, su = problem.state_scales, problem.control_scales
    Us, U, us = horizon_controls(problem)
    Xs = ca.SX.sym("X", m.nx, M)
    X = ca.diag(ca.DM(sx)) @ Xs if problem.is_scaled else Xs
    p = ca.SX.sym("p", problem.n_parameters)
    x1, qref, pm = problem.unpack_symbols(p)
    xs = [x1] + [X[:, i] for i in range(M)]
    d = ca.vertcat(*[xs[i + 1] - m.euler_step(xs[i], us[i], pm, problem.dt) for i in range(M)])
    w = ca.vertcat(ca.vec(Us), ca.vec(Xs))
    f = objective(problem, xs, us, p)
    lbu, ubu = control_bounds(problem)
    lbw = np.concatenate([lbu, np.tile(problem.lbx / sx, M)])
    ubw = np.concatenate([ubu, np.tile(problem.ubx / sx, M)])
    h, h_scale = horizon_rows(problem, xs, us, p, state_bounds=False)
    decode = ca.Function("decode", [w, p], trajectory_outputs(problem, xs, U), ["w", "p"], ["q", "qd", "u"])
    roll = rollout_function(problem)

    def guess_from_controls(Uval, pval):
        Uval = np.asarray(Uval, float).reshape(m.nu, M, order="F")
        Xv = np.asarray(roll(Uval, pval))[:, 1:]
        return np.concatenate([(Uval / su[:, None]).reshape(-1, order="F"), (Xv / sx[:, None]).reshape(-1, order="F")])

    def default_guess(pval):
        return guess_from_controls(np.zeros((m.nu, M)), pval)

    g = d / ca.DM(np.tile(sx, M)) if problem.is_scaled else d
    return {"w": w, "p": p, "f": f, "d": d, "g": g, "lbw": lbw, "ubw": ubw, "decode": decode,
            "guess_from_controls": guess_from_controls, "default_guess": default_guess, "h": h, "h_scale": h_scale,
            "w_scale": np.concatenate([np.tile(su, M), np.tile(sx, M)])}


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
        sp = shooting_parts(problem)
        w, p = sp["w"], sp["p"]
        return NLP(cls.name, problem, w, p, sp["f"], sp["g"], sp["lbw"], sp["ubw"],
                   ca.Function("defects", [w, p], [sp["d"]]), sp["decode"], sp["guess_from_controls"],
                   sp["default_guess"], options, h=sp["h"], feasibility_tol=problem.feasibility_tol,
                   stages=shooting_layout(problem), dynamics_defects=True, w_scale=sp["w_scale"],
                   h_scale=sp["h_scale"])
