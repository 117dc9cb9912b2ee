"""A first-order system written with ``Model.from_state_space``: two coupled tanks.

The model (smooth, so every solver sees exact derivatives):

    ẋ₁ = −a x₁ + k u,        ẋ₂ = a x₁ − c x₂ − d x₂³

(level x₁ of the upper tank fed by the pump u, the lower tank x₂ drained with a nonlinear
outflow). The horizon problem drives x₂ to x₂^N = 1 (x₁^N = 1.2) from empty tanks with the pump
limited to 0 ≤ u ≤ 1.5 and the upper tank to x₁ ≤ 1.3 (a state bound): at the optimum the pump
runs at its limit first, so both bounds matter.
"""
from __future__ import annotations

import numpy as np

from workbench import HorizonProblem, Model, ProblemDefinition, Scenario, costs

PARAMETERS = {"a": (1.0, "upper-tank outflow rate [1/s]"), "k": (2.0, "pump gain [1/s]"),
              "c": (0.5, "lower-tank linear outflow [1/s]"), "d": (0.5, "lower-tank cubic outflow [1/s]")}
U_MAX, X1_MAX = 1.5, 1.3
HORIZON, DT = 15, 0.1


def rhs(x, u, p):
    return [-p["a"] * x[0] + p["k"] * u[0], p["a"] * x[0] - p["c"] * x[1] - p["d"] * x[1] ** 3]


def make_model() -> Model:
    return Model.from_state_space("two-tanks", ["x1", "x2"], ["u"], PARAMETERS, rhs)


def nominal(t: float) -> np.ndarray:
    return np.array([1.2, 1.0]) * (1.0 - np.exp(-3.0 * t))


def build(bounded: bool = True, horizon: int = HORIZON, dt: float = DT) -> HorizonProblem:
    def state_cost(x, x_ref):
        return costs.quadratic(x - x_ref, 0.1)

    def control_cost(u):
        return costs.quadratic(u, 1.0, 1e-2)

    kw = {"control_bounds": (0.0, U_MAX), "state_bounds": ([-np.inf, -np.inf], [X1_MAX, np.inf])} if bounded else {}
    return HorizonProblem(make_model(), horizon, dt, state_cost, control_cost, reference=nominal,
                          name=f"two-tanks-HL{horizon}", **kw)


PROBLEM = ProblemDefinition(
    name="two-tanks",
    description="First-order two-tank system (from_state_space), pump 0 ≤ u ≤ 1.5, upper level x₁ ≤ 1.3",
    scenarios={
        "default": Scenario("default", f"0 ≤ u ≤ {U_MAX:g}, x₁ ≤ {X1_MAX:g}, HL = {HORIZON}, Δt = {DT:g} s", build, steps=5),
        "unbounded": Scenario("unbounded", "the same without bounds", lambda: build(False), steps=5),
    },
)
