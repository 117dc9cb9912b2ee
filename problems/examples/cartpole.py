"""Cart-pole: an underactuated model (two coordinates, one force) through ``input_matrix``.

Coordinates q = (x [m], θ [rad], θ = 0 upright), control F [N] on the cart only, B = [1; 0]:

    (M + m) ẍ + m l cos θ θ̈ − m l sin θ θ̇² + b ẋ = F
    m l cos θ ẍ + m l² θ̈ − m g l sin θ          = 0

The horizon problem (one RHC step): keep the pole up while the cart follows
x^N(t) = 0.3 sin(2t) (θ^N = 0), with the force bounded, |F| ≤ F_max = 2 N. The bound is active
at the optimum (the unbounded optimum pushes ≈ 5 N at the start), so every method must handle it;
the underactuation means the pole can only be moved through the cart. Costs:
Σ ((x − x^N)/0.05)² + ((θ − θ^N)/0.05)² per point and 1e-3·(F/1 N)² per control: tracking to
centimetres and hundredths of a radian is worth more than a newton of force, yet the force term keeps
the optimum unique when the bound is not active.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench import HorizonProblem, Model, ProblemDefinition, Scenario, costs

PARAMETERS = {"M": (1.0, "cart mass [kg]"), "m": (0.2, "pole mass [kg]"), "l": (0.5, "pole length to its centre of mass [m]"),
              "b": (0.1, "cart viscous friction [N·s/m]"), "g": (9.81, "gravitational acceleration [m·s⁻²]")}
F_MAX = 2.0
HORIZON, DT = 12, 0.05


def inverse_dynamics(q, qd, qdd, p):
    s, c = ca.sin(q[1]), ca.cos(q[1])
    return [(p["M"] + p["m"]) * qdd[0] + p["m"] * p["l"] * c * qdd[1] - p["m"] * p["l"] * s * qd[1] ** 2 + p["b"] * qd[0],
            p["m"] * p["l"] * c * qdd[0] + p["m"] * p["l"] ** 2 * qdd[1] - p["m"] * p["g"] * p["l"] * s]


def make_model() -> Model:
    return Model.from_inverse_dynamics("cartpole", ["x", "theta"], PARAMETERS, inverse_dynamics, controls=["F"],
                                       input_matrix=[[1.0], [0.0]])


def nominal(t: float) -> np.ndarray:
    return np.array([0.3 * np.sin(2 * t), 0.0])


def build(force_max: float | None = F_MAX, horizon: int = HORIZON, dt: float = DT) -> HorizonProblem:
    def state_cost(q, q_ref):
        return costs.quadratic(q - q_ref, 0.05)

    def control_cost(u):
        return costs.quadratic(u, 1.0, 1e-3)

    bounds = None if force_max is None else (-force_max, force_max)
    return HorizonProblem(make_model(), horizon, dt, state_cost, control_cost, control_bounds=bounds,
                          reference=nominal, name=f"cartpole-HL{horizon}")


PROBLEM = ProblemDefinition(
    name="cartpole",
    description="Underactuated cart-pole (B = [1; 0]) balancing while the cart tracks a sinusoid, |F| ≤ 2 N",
    scenarios={
        "default": Scenario("default", f"|F| ≤ {F_MAX:g} N (active), HL = {HORIZON}, Δt = {DT:g} s", build, steps=5),
        "unbounded": Scenario("unbounded", "the same without the force bound", lambda: build(None), steps=5),
    },
)
