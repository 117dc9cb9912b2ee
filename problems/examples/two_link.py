"""Planar two-link arm in a vertical plane with torque limits (fully actuated, Q = u).

Point masses m₁, m₂ at the link ends (lengths L₁, L₂), joint damping b, gravity g:
H = [[(m₁+m₂)L₁² + m₂L₂² + 2m₂L₁L₂c₂, m₂L₂² + m₂L₁L₂c₂], [m₂L₂² + m₂L₁L₂c₂, m₂L₂²]],
Coriolis (−m₂L₁L₂s₂(2q̇₁q̇₂ + q̇₂²), m₂L₁L₂s₂q̇₁²), gravity ((m₁+m₂)gL₁cos q₁ + m₂gL₂cos(q₁+q₂),
m₂gL₂cos(q₁+q₂)). The horizon problem tracks q^N = (−π/2 + 0.4 sin 3t, 0.5 sin 4t) with
|τ_j| ≤ 0.8 N·m; accelerating the hanging arm along q^N needs ≈ 1.1 N·m at the first controls
(measured without the limits), so the limits are active.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench import HorizonProblem, Model, ProblemDefinition, Scenario, costs

PARAMETERS = {"m1": (1.0, "mass at the end of link 1 [kg]"), "m2": (1.0, "mass at the end of link 2 [kg]"),
              "L1": (0.5, "length of link 1 [m]"), "L2": (0.5, "length of link 2 [m]"),
              "b": (0.05, "joint damping [N·m·s]"), "g": (9.81, "gravitational acceleration [m·s⁻²]")}
TAU_MAX = 0.8
HORIZON, DT = 10, 0.02


def inverse_dynamics(q, qd, qdd, p):
    m1, m2, L1, L2, b, g = (p[k] for k in ("m1", "m2", "L1", "L2", "b", "g"))
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    h11 = (m1 + m2) * L1**2 + m2 * L2**2 + 2 * m2 * L1 * L2 * c2
    h12 = m2 * L2**2 + m2 * L1 * L2 * c2
    h22 = m2 * L2**2
    g1 = (m1 + m2) * g * L1 * ca.cos(q[0]) + m2 * g * L2 * ca.cos(q[0] + q[1])
    g2 = m2 * g * L2 * ca.cos(q[0] + q[1])
    return [h11 * qdd[0] + h12 * qdd[1] - m2 * L1 * L2 * s2 * (2 * qd[0] * qd[1] + qd[1] ** 2) + b * qd[0] + g1,
            h12 * qdd[0] + h22 * qdd[1] + m2 * L1 * L2 * s2 * qd[0] ** 2 + b * qd[1] + g2]


def make_model() -> Model:
    return Model.from_inverse_dynamics("two-link", ["q1", "q2"], PARAMETERS, inverse_dynamics, controls=["tau1", "tau2"])


def nominal(t: float) -> np.ndarray:
    return np.array([-np.pi / 2 + 0.4 * np.sin(3 * t), 0.5 * np.sin(4 * t)])


def build(tau_max: float | None = TAU_MAX, horizon: int = HORIZON, dt: float = DT) -> HorizonProblem:
    def state_cost(q, q_ref):
        return costs.quadratic(q - q_ref, 0.01)

    def control_cost(u):
        return costs.quadratic(u, 1.0, 1e-3)

    bounds = None if tau_max is None else (-tau_max, tau_max)
    return HorizonProblem(make_model(), horizon, dt, state_cost, control_cost, control_bounds=bounds,
                          reference=nominal, name=f"two-link-HL{horizon}")


PROBLEM = ProblemDefinition(
    name="two-link",
    description="Planar two-link arm under gravity tracking a joint trajectory with |τ| ≤ 0.8 N·m",
    scenarios={
        "default": Scenario("default", f"|τ_j| ≤ {TAU_MAX:g} N·m (active), HL = {HORIZON}, Δt = {DT:g} s", build, steps=5),
        "unbounded": Scenario("unbounded", "the same without torque limits", lambda: build(None), steps=5),
    },
)
