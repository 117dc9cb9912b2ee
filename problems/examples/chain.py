"""Hanging chain of masses: a regulation problem from an initial state (nx = 21), after
L. Wirsching, H. G. Bock and M. Diehl, "Fast NMPC of a chain of masses connected by springs",
Proc. IEEE International Conference on Control Applications (CCA), 2006.

Four masses on springs hang from a fixed point at the origin; the first three move freely
(positions p₁..p₃ ∈ ℝ³, velocities v₁..v₃), the fourth — the free end — is moved by its velocity,
the input u = ṗ₄ ∈ ℝ³. With the spring force F(a, b) = D (1 − L/‖b − a‖)(b − a) and p₀ = 0:

    ṗ_i = v_i,   v̇_i = (F(p_i, p_{i+1}) − F(p_{i−1}, p_i))/m + (0, 0, −g),   i = 1..3,   ṗ₄ = u,

a first-order model with x = (p₁, p₂, p₃, p₄, v₁, v₂, v₃): nx = 21, nu = 3. The chain starts at
rest with its end at p_ref = (1, 0, 0) and is pushed towards a wall (every mass gets a velocity of
0.2 m/s in −y); the controller brings it back to rest. The wall is a one-sided state bound
y_i ≥ −0.05 on every mass (as the wall in the paper's scenario), the end's velocity is bounded,
|u_j| ≤ 1 m/s. Stage cost (on the full state: velocities and the end position jointly with the
input): 25‖p₄ − p_ref‖² + Σ‖v_i‖² + 0.01‖u‖². The scenario "rates" pushes at 0.15 m/s and adds a
control-rate penalty ‖Δu‖² and rate bounds |Δu_j| ≤ 0.01 m/s per step, u(0) = 0 (the chain was at
rest): the end may change its speed only gradually, and the rate bounds are active.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

import workbench as wb

N_FREE = 3  # free masses; the fourth is the controlled end
PARAMETERS = {"m": (0.03, "mass of each ball [kg]"), "D": (1.0, "spring constant [N/m]"),
              "L": (0.033, "rest length of each spring [m]"), "g": (9.81, "gravity [m/s²]")}
P_REF = np.array([1.0, 0.0, 0.0])
WALL = -0.05
U_MAX, DU_MAX = 1.0, 0.01
PUSH, PUSH_RATES = 0.2, 0.15  # the masses' initial speed towards the wall [m/s]: default, "rates"
HORIZON, DT = 20, 0.02


def _spring(a, b, p):
    d = b - a
    return p["D"] * (1 - p["L"] / ca.sqrt(ca.sumsqr(d))) * d


def rhs(x, u, p):
    pos = [ca.DM.zeros(3)] + [x[3 * i:3 * i + 3] for i in range(N_FREE + 1)]
    vel = [x[3 * (N_FREE + 1) + 3 * i:3 * (N_FREE + 1) + 3 * i + 3] for i in range(N_FREE)]
    acc = [(_spring(pos[i], pos[i + 1], p) - _spring(pos[i - 1], pos[i], p)) / p["m"] - ca.vertcat(0, 0, p["g"])
           for i in range(1, N_FREE + 1)]
    return ca.vertcat(*vel, u, *acc)


def make_model() -> wb.Model:
    names = [f"{c}{i}" for i in range(1, N_FREE + 2) for c in "xyz"] + \
            [f"v{c}{i}" for i in range(1, N_FREE + 1) for c in "xyz"]
    return wb.Model.from_state_space("chain", names, ["ux", "uy", "uz"], PARAMETERS, rhs)


def rest_state(model: wb.Model) -> np.ndarray:
    """The chain at rest with its end at P_REF: the free positions where every acceleration vanishes
    (a Newton root of the model's own equations from a sagging line)."""
    pos = ca.SX.sym("pos", 3 * N_FREE)
    x = ca.vertcat(pos, ca.DM(P_REF), ca.DM.zeros(3 * N_FREE))
    acc = model.xdot(x, ca.DM.zeros(3), model.parameter_values())[3 * (N_FREE + 1):]
    solve = ca.rootfinder("rest", "newton", ca.Function("acc", [pos], [acc]), {"abstol": 1e-14})
    guess = np.concatenate([P_REF * (i + 1) / (N_FREE + 1) - [0, 0, 0.2 * np.sin(np.pi * (i + 1) / (N_FREE + 1))]
                            for i in range(N_FREE)])
    return np.concatenate([np.asarray(solve(guess)).ravel(), P_REF, np.zeros(3 * N_FREE)])


def pushed_state(model: wb.Model, speed: float = PUSH) -> np.ndarray:
    """The rest state with every free mass moving at ``speed`` towards the wall (−y)."""
    x0 = rest_state(model)
    x0[3 * (N_FREE + 1) + 1::3] = -speed
    return x0


def stage_cost(x, u, q_ref, p):
    end = x[3 * N_FREE:3 * N_FREE + 3]
    return 25 * ca.sumsqr(end - P_REF) + ca.sumsqr(x[3 * (N_FREE + 1):]) + 0.01 * ca.sumsqr(u)


def build(rates: bool = False, horizon: int = HORIZON) -> wb.HorizonProblem:
    model = make_model()
    lower = np.full(model.nx, -np.inf)
    lower[1:3 * (N_FREE + 1):3] = WALL  # y of every mass, the end included
    extra = {"control_rate_cost": lambda du: ca.sumsqr(du), "control_rate_bounds": (-DU_MAX, DU_MAX)} if rates else {}
    return wb.HorizonProblem(model, horizon, DT, name=f"chain-HL{horizon}",
                             initial_state=pushed_state(model, PUSH_RATES if rates else PUSH),
                             stage_cost=stage_cost, state_bounds=(lower, np.full(model.nx, np.inf)),
                             control_bounds=(-U_MAX, U_MAX), **extra)


PROBLEM = wb.ProblemDefinition(
    name="chain",
    description="Hanging chain of 4 masses (nx = 21, Wirsching, Bock & Diehl 2006) pushed towards a wall "
                "y ≥ −0.05 m, brought back to rest by the velocity of its end, |u| ≤ 1 m/s",
    scenarios={
        "default": wb.Scenario("default", f"from the pushed chain, wall and input bound, HL = {HORIZON}, "
                                          f"Δt = {DT:g} s", build, steps=3),
        "rates": wb.Scenario("rates", f"pushed at {PUSH_RATES:g} m/s, a rate penalty ‖Δu‖² and |Δu| ≤ {DU_MAX:g} m/s "
                                      "per step",
                             lambda: build(rates=True), steps=3),
    },
)
