"""Formulation "embedded": no constraints, the Euler roll-out lives inside the cost (eq. 3.27).

Only the controls F(1..M) are decision variables; the states follow from x(1) by explicit
Euler inside J, so there are no Lagrange multipliers at all (§3.2). Static problems have no
dynamics to embed, so this formulation does not apply to them.

Constraints: control bounds stay bounds on w = vec Ũ (scaled: Ũ = U/control_scale); every
other inequality — the path, rate, last-point and terminal rows and the state bounds of the
rolled-out x(2..M+1)(U) (finite entries, as x − ub ≤ 0 and lb − x ≤ 0) — becomes a row of
h(U) ≤ 0, stage by stage (:func:`workbench.core.horizon_terms.horizon_rows`). IPOPT and SQP take
them natively; the Newton-family solvers project onto the box and treat h by an augmented
Lagrangian (:mod:`workbench.core.solvers.bounded`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.horizon_terms import horizon_rows, objective
from workbench.core.problem import HorizonProblem
from workbench.core.formulations.base import (FORMULATIONS, NLP, Formulation, control_bounds, horizon_controls,
                   trajectory_outputs)


@FORMULATIONS.register("embedded")
class Embedded(Formulation):
    """Controls only; J(U) = Σ Φ(q(ℓ; U), u) with q(ℓ; U) from the Euler roll-out."""

    options: dict = {}

    @classmethod
    def applies_to(cls, problem) -> tuple[bool, str]:
        if not isinstance(problem, HorizonProblem):
            return False, "a static problem has no dynamics to embed in the cost"
        return True, ""

    @classmethod
    def build(cls, problem: HorizonProblem, **options) -> NLP:
        m = problem.model
        M = problem.n_controls
        su = problem.control_scales
        Us, U, us = horizon_controls(problem)
        p = ca.SX.sym("p", problem.n_parameters)
        x1, qref, pm = problem.unpack_symbols(p)
        xs = problem.rollout(x1, us, pm)
        f = objective(problem, xs, us, p)
        h, h_scale = horizon_rows(problem, xs, us, p, state_bounds=True)
        w = ca.vec(Us)
        lbw, ubw = control_bounds(problem)
        decode = ca.Function("decode", [w, p], trajectory_outputs(problem, xs, U), ["w", "p"], ["q", "qd", "u"])
        return NLP(
            cls.name, problem, w, p, f, ca.SX(0, 1), lbw, ubw,
            defects=ca.Function("defects", [w, p], [ca.SX(0, 1)]), decode=decode,
            guess_from_controls=lambda Uv, pv: (np.asarray(Uv, float).reshape(m.nu, M, order="F")
                                                / su[:, None]).reshape(-1, order="F"),
            default_guess=lambda pv: np.zeros(m.nu * M), options=options,
            h=h, feasibility_tol=problem.feasibility_tol, controls_only=True,
            w_scale=np.tile(su, M), h_scale=h_scale,
        )
