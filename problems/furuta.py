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

Scenarios. The thesis' §3.3.1 problem without force penalty ("thesis") is square — 2·(HL − 2) = 8
controls for 8 costed coordinates — so every method tracks exactly (J ≈ 0) in one iteration; with
the thesis' C_F = 1000 |F/1e-3|¹ ("penalized") the optimum applies almost no force. Neither says
anything about the methods. The default ("tradeoff") keeps Φ^q of (3.29) and adds a quadratic
effort term Φ^F = C_F (F/ΔF)² with C_F = 1e-2, ΔF = 1 N·m on every decision force, starting
mid-motion (t0 = 0.3 s, where tracking needs ≈ 0.15 N·m). Why these weights: over the 5 ms
horizon a force F moves q by ≈ F·t²/(2·J) ≈ 2.5e-4·F rad, so with Δq = 1e-3 rad the tracking
value of a 0.1 N·m force is ≈ 1e-4; C_F = 1e-2 prices that force at the same 1e-4. Measured
(IPOPT, t0 = 0.3): tracking 1.5e-4 + effort 0.9e-4, max|F| = 0.068 N·m against 0.152 N·m
unpenalised — a real trade (C_F = 1e-4 tracks almost exactly, C_F = 1 applies ≈ 1 % of the force).
"""
from __future__ import annotations

import numpy as np

from workbench import HorizonProblem, Method, Model, ProblemDefinition, Scenario, costs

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


TRADEOFF = {"C_F": 1e-2, "delta_F": 1.0, "P_F": 2.0, "t0": 0.3}


def build(penalty: float = 0.0, control_points: str = "all", reading: str = "energy-consistent",
          horizon: int = HORIZON, dt: float = DT, variant: str = "heavy", effort: float | None = None) -> HorizonProblem:
    """The §3.3.1 horizon problem on the heavy model: Φ^q of (3.29) (C_q = 1, Δq = 1e-3 rad,
    P_q = 3) plus, when ``penalty`` = C_F > 0, Φ^F = C_F|F/ΔF|^P_F (ΔF = 1e-3 N·m, P_F = 1), or,
    when ``effort`` = C_F is given, the quadratic effort C_F (F/1 N·m)² of the "tradeoff" scenario."""
    c = COST_3_3_1
    model = make_model(reading)

    def state_cost(q, q_ref):
        return costs.quadratic_inside_power_outside(q_ref - q, c["delta_q"], c["P_q"], c["C_q"])

    control_cost = None
    if penalty and effort is not None:
        raise ValueError("penalty/effort: give the thesis' |F| penalty or the quadratic effort, not both")
    if penalty:
        def control_cost(u):
            return costs.power(u, c["delta_F"], c["P_F"], penalty)
    elif effort is not None:
        def control_cost(u):
            return costs.power(u, TRADEOFF["delta_F"], TRADEOFF["P_F"], effort)

    return HorizonProblem(model, horizon, dt, state_cost, control_cost, variant=variant,
                          control_points=control_points, reference=nominal, name=f"furuta-HL{horizon}")


RG_HORIZON = {"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True, "a2_min": 1e-12, "a2_max": 1e-3,
              "gtol": 1e-6, "max_iter": 300}

_TRADEOFF = Scenario(
    "tradeoff", f"(3.29) tracking + effort C_F (F/1 N·m)², C_F = {TRADEOFF['C_F']:g}, from t0 = {TRADEOFF['t0']:g} s",
    lambda: build(effort=TRADEOFF["C_F"]), t0=TRADEOFF["t0"],
    notes="The optimum trades tracking against effort: at t0 = 0.3 s IPOPT applies max|F| ≈ 0.07 N·m "
          "(0.15 N·m unpenalised) for J ≈ 1.5e-4 tracking + 0.9e-4 effort.")

PROBLEM = ProblemDefinition(
    name="furuta",
    description="Furuta pendulum (3.28), heavy model ×2 for the RHC, cost (3.29), HL = 6, dt = 1e-3 s",
    scenarios={
        "tradeoff": _TRADEOFF,
        "default": _TRADEOFF,  # the name `workbench compare furuta` uses: the informative scenario
        "thesis": Scenario("thesis", "§3.3.1 without force penalty (C_F = 0): square, every method reaches J ≈ 0",
                           build),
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
        Method("constrained", "fatrop"),
        Method("constrained", "sqp-hpipm"),
        Method("embedded", "riccati-newton"),
        Method("constrained", "do-mpc", label="do-mpc (collocation + IPOPT)"),
    ],
)
