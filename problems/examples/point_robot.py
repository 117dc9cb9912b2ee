"""Point robot around a circular obstacle: a path constraint, a terminal cost and — scenario
"terminal" — terminal constraints.

The planar point-mass motion-planning problem of the trajectory-optimisation literature (e.g.
J. Schulman et al., "Motion planning with sequential convex optimization and convex collision
checking", Int. J. Robotics Research 33(9), 2014): a damped point mass, m q̈ + c q̇ = u,
q = (x, y) [m], u = (F_x, F_y) [N], |F| ≤ 5 N per axis, moves from rest at the origin to the goal
(3, 0) around a disc of radius 0.5 m centred at (1.5, 0.15):

    r² − ‖q − q_c‖² ≤ 0 at every position q(2..HL) (a path constraint on q alone),

cost 0.01‖u‖² per control and the terminal cost 10‖q(HL) − q_goal‖² + ‖q̇(M+1)‖². Scenario
"terminal" asks in addition to arrive: ‖q(HL) − q_goal‖ ≤ 0.1 m and ‖q̇(M+1)‖ ≤ 0.25 m/s as
terminal constraints c_T ≤ 0. The disc sits above the straight line, so the way below it is the
shorter one and every method started from rest finds that side.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import workbench as wb

PARAMETERS = {"m": (1.0, "mass [kg]"), "c": (0.2, "viscous damping [N·s/m]")}
GOAL = np.array([3.0, 0.0])
CENTRE, RADIUS = np.array([1.5, 0.15]), 0.5
F_MAX = 5.0
HORIZON, DT = 20, 0.1


def make_model() -> wb.Model:
    return wb.Model.from_inverse_dynamics("point-robot", ["x", "y"], PARAMETERS,
                                          lambda q, qd, qdd, p: p["m"] * qdd + p["c"] * qd)


def obstacle(q, qd, u, p):
    return RADIUS ** 2 - ca.sumsqr(q - CENTRE)


def arrive(q, qd, q_ref, p):
    return [ca.sumsqr(q - GOAL) - 0.1 ** 2, ca.sumsqr(qd) - 0.25 ** 2]


def build(terminal: bool = False, horizon: int = HORIZON) -> wb.HorizonProblem:
    return wb.HorizonProblem(
        make_model(), horizon, DT, name=f"point-robot-HL{horizon}", initial_state=np.zeros(4),
        control_cost=lambda u: 0.01 * ca.sumsqr(u), control_bounds=(-F_MAX, F_MAX), path_constraints=obstacle,
        terminal_cost=lambda q, qd, q_ref: 10 * ca.sumsqr(q - GOAL) + ca.sumsqr(qd),
        terminal_constraints=arrive if terminal else None)


PROBLEM = wb.ProblemDefinition(
    name="point-robot",
    description="Point mass from rest to (3, 0) around a disc (path constraint), terminal cost; "
                "scenario terminal: arrive within 0.1 m at ≤ 0.25 m/s (terminal constraints)",
    scenarios={
        "default": wb.Scenario("default", f"obstacle, |F| ≤ {F_MAX:g} N, terminal cost, HL = {HORIZON}, "
                                          f"Δt = {DT:g} s", build, steps=3),
        "terminal": wb.Scenario("terminal", "the same with the terminal constraints", lambda: build(terminal=True),
                                steps=3),
    },
)
