"""Furuta pendulum, thesis eq. (3.28), Tables 3.1 (exact) and 3.2 (heavy ×2 for optimisation,
×0.5 for tracking), cost (3.29) with the §3.3.1 values.

Readings of (3.28)
------------------
As typeset, the second row contains "q̇1·m2·L1·l2·cos² q2" where the Lagrangian gives
q̈1·m2·L1·l2·cos q2 (so H is not symmetric as printed), and its centrifugal term has J2xx and
J2yy swapped relative to the first row's Coriolis term. The default ``energy-consistent``
reading is the Lagrangian model (symmetric H, the standard Furuta model of the thesis' ref.
[97]); ``as-printed`` is selectable and is a scenario of its own.

The nominal trajectory is shown only in figures; here q1^N = 0.5 sin 2t, q2^N = 0.3 sin 3t [rad].
"""
from __future__ import annotations

import numpy as np

from workbench.core import costs
from workbench.experiments.catalog import Method, ProblemDefinition, Scenario
from workbench.core.model import Model
from workbench.core.problem import HorizonProblem

TABLE_3_1 = {
    "b1": (1e-4, "viscous damping of joint 1 [N·m·s]"),
    "b2": (2.8e-4, "viscous damping of joint 2 [N·m·s]"),
    "m1": (0.300, "mass of arm 1 [kg]"),
    "m2": (0.24, "mass of arm 2 [kg]"),
    "L1": (0.278, "length of arm 1 [m]"),
    "L2": (0.300, "length of arm 2 [m]"),
    "l1": (0.150, "distance of arm 1's centre of mass [m]"),
    "l2": (0.148, "distance of arm 2's centre of mass [m]"),
    "J1zz": (1.3e-2, "moment of inertia of arm 1 about z [kg·m²]"),
    "J2xx": (1.2e-2, "moment of inertia of arm 2 about x [kg·m²]"),
    "J2yy": (2.48e-2, "moment of inertia of arm 2 about y [kg·m²]"),
    "J2zz": (2.48e-2, "moment of inertia of arm 2 about z [kg·m²]"),
    "g": (9.81, "gravitational acceleration [m·s⁻²]"),
}
# Table 3.2: masses, inertias and damping scaled; lengths and g unchanged.
SCALED = ["b1", "b2", "m1", "m2", "J1zz", "J2xx", "J2yy", "J2zz"]
COST_3_3_1 = {"C_q": 1.0, "delta_q": 1e-3, "P_q": 3.0, "C_F": 1000.0, "delta_F": 1e-3, "P_F": 1.0}
HORIZON, DT = 6, 1e-3
READINGS = ("energy-consistent", "as-printed")


def inverse_dynamics(reading: str = "energy-consistent"):
    if reading not in READINGS:
        raise ValueError(f"reading: expected one of {', '.join(READINGS)}, got {reading!r}")
    import casadi as ca

    def u(q, qd, qdd, p):
        s2, c2 = ca.sin(q[1]), ca.cos(q[1])
        m2L1l2 = p["m2"] * p["L1"] * p["l2"]
        a = p["J1zz"] + p["m1"] * p["l1"] ** 2 + p["m2"] * p["L1"] ** 2 + (p["J2yy"] + p["m2"] * p["l2"] ** 2) * s2**2 \
            + p["J2xx"] * c2**2
        row1 = (qdd[0] * a + qdd[1] * m2L1l2 * c2 - m2L1l2 * s2 * qd[1] ** 2
                + qd[0] * qd[1] * ca.sin(2 * q[1]) * (p["m2"] * p["l2"] ** 2 + p["J2yy"] - p["J2xx"]) + p["b1"] * qd[0])
        if reading == "energy-consistent":
            coupling = qdd[0] * m2L1l2 * c2
            centrifugal = 0.5 * qd[0] ** 2 * ca.sin(2 * q[1]) * (-p["m2"] * p["l2"] ** 2 - p["J2yy"] + p["J2xx"])
        else:
            coupling = qd[0] * m2L1l2 * c2**2
            centrifugal = 0.5 * qd[0] ** 2 * ca.sin(2 * q[1]) * (-p["m2"] * p["l2"] ** 2 - p["J2xx"] + p["J2yy"])
        row2 = (coupling + qdd[1] * (p["m2"] * p["l2"] ** 2 + p["J2zz"]) + centrifugal + p["b2"] * qd[1]
                + p["g"] * p["m2"] * p["l2"] * s2)
        return [row1, row2]
    return u


def make_model(reading: str = "energy-consistent") -> Model:
    """The Furuta model (3.28) with variants exact / heavy (×2) / tracking (×0.5), Table 3.2."""
    model = Model.from_inverse_dynamics(f"furuta-{reading}" if reading != "energy-consistent" else "furuta",
                                        ["q1", "q2"], TABLE_3_1, inverse_dynamics(reading), controls=["F1", "F2"])
    model.scaled_variant("heavy", 2.0, SCALED)
    model.scaled_variant("tracking", 0.5, SCALED)
    return model


def nominal(t: float) -> np.ndarray:
    """q^N(t): q1 = 0.5 sin 2t, q2 = 0.3 sin 3t [rad] (a reading: the thesis shows only figures)."""
    return np.array([0.5 * np.sin(2 * t), 0.3 * np.sin(3 * t)])


def build(penalty: float = 0.0, control_points: str = "all", reading: str = "energy-consistent",
          horizon: int = HORIZON, dt: float = DT, variant: str = "heavy") -> HorizonProblem:
    """The §3.3.1 horizon problem on the heavy model: Φ^q of (3.29) (C_q = 1, Δq = 1e-3 rad,
    P_q = 3) plus, when ``penalty`` = C_F > 0, Φ^F = C_F|F/ΔF|^P_F (ΔF = 1e-3 N·m, P_F = 1)."""
    c = COST_3_3_1
    model = make_model(reading)

    def state_cost(q, q_ref):
        return costs.quadratic_inside_power_outside(q_ref - q, c["delta_q"], c["P_q"], c["C_q"])

    control_cost = None
    if penalty:
        def control_cost(u):
            return costs.power(u, c["delta_F"], c["P_F"], penalty)

    return HorizonProblem(model, horizon, dt, state_cost, control_cost, variant=variant,
                          control_points=control_points, reference=nominal, name=f"furuta-HL{horizon}")


RG_HORIZON = {"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True, "a2_min": 1e-12, "a2_max": 1e-3,
              "gtol": 1e-6, "max_iter": 300}

PROBLEM = ProblemDefinition(
    name="furuta",
    description="Furuta pendulum (3.28), heavy model ×2 for the RHC, cost (3.29), HL = 6, dt = 1e-3 s",
    scenarios={
        "default": Scenario("default", "§3.3.1 without force penalty (C_F = 0)", build),
        "penalized": Scenario("penalized", "§3.3.1 with the force penalty C_F = 1000 on every decision force",
                              lambda: build(penalty=COST_3_3_1["C_F"]),
                              notes="With C_F = 1000, ΔF = 1e-3 N·m, P_F = 1 over a 5 ms horizon, a converged "
                                    "optimiser applies almost no force (see the max|u| column): the tracking "
                                    "error costs less than any force, so q^o drifts away from q^N."),
        "penalized-literal": Scenario(
            "penalized-literal", "C_F = 1000 read literally from (3.27): Φ^F only on F(ℓ), ℓ ≥ 3",
            lambda: build(penalty=COST_3_3_1["C_F"], control_points="paired")),
        "as-printed": Scenario("as-printed", "eq. (3.28) exactly as typeset (non-symmetric H), C_F = 0",
                               lambda: build(reading="as-printed")),
    },
    methods=[
        Method("constrained", "ipopt"),
        Method("constrained", "sqp-osqp"),
        Method("constrained", "reduced-gradient", solver_options=RG_HORIZON,
               label="constrained/reduced-gradient (sequential)"),
        Method("single-constraint", "reduced-gradient", solver_options=RG_HORIZON),
        Method("embedded", "ipopt"),
        Method("embedded", "sqp-osqp"),
        Method("embedded", "gradient-newton"),
        Method("embedded", "newton-compiled"),
        Method("embedded", "gradient-descent"),
    ],
)
