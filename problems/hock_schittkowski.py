"""Small static NLPs of the Hock–Schittkowski collection: the equality-constrained ones.

Source: W. Hock and K. Schittkowski, *Test Examples for Nonlinear Programming Codes*, Lecture
Notes in Economics and Mathematical Systems 187, Springer, 1981 (problem numbers, start points
x⁰ and optimal values f* as published there). Only problems with equality constraints and no
bounds are written here — what :class:`workbench.StaticProblem` states (min f(x) s.t. g(x) = 0,
eq. 2.1 of the thesis) — so every static solver of the workbench applies: IPOPT and SQP on the
constrained formulation, the Gram–Schmidt reduced gradient on the constrained (sequential) and
single-constraint formulations. Each problem is one scenario of the problem ``hock-schittkowski``
(``workbench compare hock-schittkowski --scenario hs040``); every solver starts at the published x⁰.

=====  ==  ==  ============
name   n   m   f*
=====  ==  ==  ============
hs006  2   1   0
hs007  2   1   −√3
hs027  3   1   0.04
hs028  3   1   0
hs039  4   2   −1
hs040  4   3   −0.25
hs048  5   2   0
hs077  5   2   0.24150513
hs078  5   3   −2.91970041
hs079  5   3   0.0787768209
=====  ==  ==  ============

The methods are the four static ones with their defaults, the reduced gradient given a budget of
5000 iterations (a Python loop at ≈ 0.2–0.4 ms per iteration: past that it counts as not solving
the problem; with its default 20000 it reaches f* on hs007, hs039, hs040, hs048 and hs078 in
4600–11000 iterations and stops short of the others).
"""
from __future__ import annotations

import math

import casadi as ca

from workbench import Method, ProblemDefinition, Scenario, StaticProblem

R2, R3 = math.sqrt(2.0), math.sqrt(3.0)

# name: (objective, constraints, x0, f*) with x a CasADi column (1-based in the book, 0-based here)
PROBLEMS = {
    "hs006": (lambda x: (1 - x[0]) ** 2,
              lambda x: [10 * (x[1] - x[0] ** 2)],
              (-1.2, 1.0), 0.0),
    "hs007": (lambda x: ca.log(1 + x[0] ** 2) - x[1],
              lambda x: [(1 + x[0] ** 2) ** 2 + x[1] ** 2 - 4],
              (2.0, 2.0), -R3),
    "hs027": (lambda x: 0.01 * (x[0] - 1) ** 2 + (x[1] - x[0] ** 2) ** 2,
              lambda x: [x[0] + x[2] ** 2 + 1],
              (2.0, 2.0, 2.0), 0.04),
    "hs028": (lambda x: (x[0] + x[1]) ** 2 + (x[1] + x[2]) ** 2,
              lambda x: [x[0] + 2 * x[1] + 3 * x[2] - 1],
              (-4.0, 1.0, 1.0), 0.0),
    "hs039": (lambda x: -x[0],
              lambda x: [x[1] - x[0] ** 3 - x[2] ** 2, x[0] ** 2 - x[1] - x[3] ** 2],
              (2.0, 2.0, 2.0, 2.0), -1.0),
    "hs040": (lambda x: -x[0] * x[1] * x[2] * x[3],
              lambda x: [x[0] ** 3 + x[1] ** 2 - 1, x[0] ** 2 * x[3] - x[2], x[3] ** 2 - x[1]],
              (0.8, 0.8, 0.8, 0.8), -0.25),
    "hs048": (lambda x: (x[0] - 1) ** 2 + (x[1] - x[2]) ** 2 + (x[3] - x[4]) ** 2,
              lambda x: [x[0] + x[1] + x[2] + x[3] + x[4] - 5, x[2] - 2 * (x[3] + x[4]) + 3],
              (3.0, 5.0, -3.0, 2.0, -2.0), 0.0),
    "hs077": (lambda x: (x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[2] - 1) ** 2 + (x[3] - 1) ** 4 + (x[4] - 1) ** 6,
              lambda x: [x[0] ** 2 * x[3] + ca.sin(x[3] - x[4]) - 2 * R2, x[1] + x[2] ** 4 * x[3] ** 2 - 8 - R2],
              (2.0, 2.0, 2.0, 2.0, 2.0), 0.24150513),
    "hs078": (lambda x: x[0] * x[1] * x[2] * x[3] * x[4],
              lambda x: [x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2 + x[4] ** 2 - 10, x[1] * x[2] - 5 * x[3] * x[4],
                         x[0] ** 3 + x[1] ** 3 + 1],
              (-2.0, 1.5, 2.0, -1.0, -1.0), -2.91970041),
    "hs079": (lambda x: (x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 2 + (x[2] - x[3]) ** 4
              + (x[3] - x[4]) ** 4,
              lambda x: [x[0] + x[1] ** 2 + x[2] ** 3 - 2 - 3 * R2, x[1] - x[2] ** 2 + x[3] + 2 - 2 * R2,
                         x[0] * x[4] - 2],
              (2.0, 2.0, 2.0, 2.0, 2.0), 0.0787768209),
}
RG_BUDGET = {"max_iter": 5000}
#: the published optimal values f*, for checks
OPTIMA = {name: spec[3] for name, spec in PROBLEMS.items()}


def build(name: str) -> StaticProblem:
    """Problem ``name`` (hs006 … hs079) as a StaticProblem starting at its published x⁰."""
    objective, constraints, x0, f_star = PROBLEMS[name]
    return StaticProblem(name, [f"x{i + 1}" for i in range(len(x0))], lambda x, th: objective(x),
                         lambda x, th: constraints(x), x0=x0,
                         description=f"Hock & Schittkowski (1981) problem {int(name[2:])}, f* = {f_star:.10g}")


def _scenario(name: str) -> Scenario:
    objective, constraints, x0, f_star = PROBLEMS[name]
    return Scenario(name, f"HS {int(name[2:])}: {len(x0)} variables, equality constraints, f* = {f_star:.10g}",
                    lambda: build(name))


PROBLEM = ProblemDefinition(
    name="hock-schittkowski",
    description="Equality-constrained problems of Hock & Schittkowski (1981), each a scenario (static NLPs)",
    scenarios={name: _scenario(name) for name in PROBLEMS},
    default_scenario="hs040",
    methods=[Method("constrained", "ipopt"), Method("constrained", "sqp-osqp"),
             Method("constrained", "reduced-gradient", solver_options=RG_BUDGET),
             Method("single-constraint", "reduced-gradient", solver_options=RG_BUDGET)],
)
