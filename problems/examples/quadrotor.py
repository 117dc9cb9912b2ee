"""Planar quadrotor: nonlinear and underactuated (three coordinates, two rotor thrusts).

The model of R. Tedrake, *Underactuated Robotics* (MIT course notes, ch. "Acrobots, Cart-Poles,
and Quadrotors", the planar quadrotor), with its parameters m = 0.486 kg, L = 0.25 m,
I = 0.00383 kg·m² (Drake's ``Quadrotor2D``): coordinates q = (x [m], y [m] up, θ [rad]), thrusts
u = (u₁, u₂) [N] of the two rotors at ±L from the centre,

    m ẍ = −(u₁ + u₂) sin θ,     m ÿ = (u₁ + u₂) cos θ − m g,     I θ̈ = L (u₁ − u₂),

i.e. Q = B(q) u with B = [[−sin θ, −sin θ], [cos θ, cos θ], [L, −L]]: the thrust acts along the
body axis only, so a sideways motion needs a tilt first — the position can only be moved through
the attitude.

The horizon problem (one RHC step, HL = 20, Δt = 0.02 s) tracks a figure eight
x^N = 0.6 sin(2t), y^N = 0.3 sin(4t) (θ^N = 0) with the rotor thrusts bounded,
0 ≤ u_i ≤ 1.1 m g / 2 (each rotor at most 10 % above hover). Tilting into the turns needs more
than that (over 20 replayed steps IPOPT applies up to 2.6 × hover without the bound, and tilts up
to 0.40 rad), so the upper bound is active. Costs:
Σ ((x − x^N)/0.02)² + ((y − y^N)/0.02)² + (θ/0.5)² per point — centimetres matter, the tilt is
free within half a radian — and 1e-2 Σ ((u_i − u_hover)/1 N)² per control, which keeps the
optimum unique when the bounds are not active. Scenario "tilt-limit" adds |θ| ≤ 0.15 rad as a
path constraint (two rows per stage), active too (J ≈ 115 against 5.4).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench import HorizonProblem, Model, ProblemDefinition, Scenario, costs

PARAMETERS = {"m": (0.486, "mass [kg]"), "L": (0.25, "rotor arm: distance of each rotor from the centre [m]"),
              "I": (0.00383, "moment of inertia about the rotor plane's normal [kg·m²]"),
              "g": (9.81, "gravitational acceleration [m·s⁻²]")}
HOVER = PARAMETERS["m"][0] * PARAMETERS["g"][0] / 2  # thrust per rotor in hover [N]
THRUST_MAX = 1.1 * HOVER
TILT_MAX = 0.15
HORIZON, DT = 20, 0.02


def inverse_dynamics(q, qd, qdd, p):
    return [p["m"] * qdd[0], p["m"] * qdd[1] + p["m"] * p["g"], p["I"] * qdd[2]]


def input_matrix(q, p):
    s, c = ca.sin(q[2]), ca.cos(q[2])
    return ca.vertcat(ca.horzcat(-s, -s), ca.horzcat(c, c), ca.horzcat(p["L"], -p["L"]))


def make_model() -> Model:
    return Model.from_inverse_dynamics("planar-quadrotor", ["x", "y", "theta"], PARAMETERS, inverse_dynamics,
                                       controls=["u1", "u2"], input_matrix=input_matrix)


def nominal(t: float) -> np.ndarray:
    return np.array([0.6 * np.sin(2 * t), 0.3 * np.sin(4 * t), 0.0])


def build(thrust_max: float | None = THRUST_MAX, tilt_max: float | None = None, horizon: int = HORIZON,
          dt: float = DT) -> HorizonProblem:
    scale = ca.DM([0.02, 0.02, 0.5])

    def state_cost(q, q_ref):
        return ca.sumsqr((q - q_ref) / scale)

    def control_cost(u):
        return costs.quadratic(u - HOVER, 1.0, 1e-2)

    def tilt(q, qd, u, p):
        return [q[2] - tilt_max, -q[2] - tilt_max]

    return HorizonProblem(make_model(), horizon, dt, state_cost, control_cost,
                          control_bounds=None if thrust_max is None else (0.0, thrust_max),
                          path_constraints=tilt if tilt_max is not None else None, reference=nominal,
                          name=f"quadrotor-HL{horizon}")


PROBLEM = ProblemDefinition(
    name="quadrotor",
    description="Planar quadrotor (Tedrake, Underactuated Robotics) tracking a figure eight, 0 ≤ u ≤ 1.1 × hover",
    scenarios={
        "default": Scenario("default", f"0 ≤ u_i ≤ {THRUST_MAX:.3g} N (active), HL = {HORIZON}, Δt = {DT:g} s", build,
                            steps=20),
        "tilt-limit": Scenario("tilt-limit", f"the same with |θ| ≤ {TILT_MAX:g} rad as a path constraint",
                               lambda: build(tilt_max=TILT_MAX), steps=20),
        "unbounded": Scenario("unbounded", "the same without thrust bounds", lambda: build(None), steps=20),
    },
)
