"""Stirred-tank reactor: a badly scaled process model, stated in the user's units with
``state_scale``/``control_scale``.

The van de Vusse reaction A → B → C, 2A → D in a jacketed CSTR, after S. Engell and K.-U. Klatt,
"Nonlinear control of a non-minimum-phase CSTR", Proc. American Control Conference 1993, and
K.-U. Klatt and S. Engell, "Gain-scheduling trajectory control of a continuous stirred tank
reactor", Computers & Chemical Engineering 22(4–5), 1998 — with the parameter values of do-mpc's
CSTR example (Lucia et al., J. Process Control 2017). States x = (c_A, c_B [mol/l], T_R, T_K [°C]),
inputs u = (F [1/h], Q̇ [kW]); time in hours:

    ċ_A = F (c_A0 − c_A) − k₁ c_A − k₃ c_A²
    ċ_B = −F c_B + k₁ c_A − k₂ c_B
    Ṫ_R = −(k₁ c_A ΔH_AB + k₂ c_B ΔH_BC + k₃ c_A² ΔH_AD)/(ρ C_p) + F (T_in − T_R) + k_w A_R (T_K − T_R)/(ρ C_p V_R)
    Ṫ_K = (Q̇ + k_w A_R (T_R − T_K))/(m_K C_pK),      k_i = k_i0 exp(−E_i/(T_R + 273.15)).

The states are ~1 and ~100, the inputs ~10 and ~1e4: without scaling a solver sees a Hessian
whose entries span ten orders of magnitude. The problem keeps c_B at 0.6 mol/l from an initial
state (a regulation problem, no reference) with state and input bounds (do-mpc's:
c ∈ [0.1, 2], T ∈ [50, 140] °C, F ∈ [5, 100] 1/h, Q̇ ∈ [−8500, 0] kW) and a control-rate penalty
(without it the optimum does not care how hard the jacket is switched).
"""
from __future__ import annotations

import casadi as ca

import workbench as wb

PARAMETERS = {
    "k1_0": (1.287e12, "pre-exponential factor A→B [1/h]"), "k2_0": (1.287e12, "pre-exponential factor B→C [1/h]"),
    "k3_0": (9.043e9, "pre-exponential factor 2A→D [l/(mol·h)]"), "E1": (9758.3, "activation energy A→B / R [K]"),
    "E2": (9758.3, "activation energy B→C / R [K]"), "E3": (8560.0, "activation energy 2A→D / R [K]"),
    "dH_AB": (4.2, "reaction enthalpy A→B [kJ/mol]"), "dH_BC": (-11.0, "reaction enthalpy B→C [kJ/mol]"),
    "dH_AD": (-41.85, "reaction enthalpy 2A→D [kJ/mol]"), "rho": (0.9342, "density [kg/l]"),
    "Cp": (3.01, "heat capacity of the content [kJ/(kg·K)]"), "Cp_K": (2.0, "heat capacity of the coolant [kJ/(kg·K)]"),
    "A_R": (0.215, "jacket area [m²]"), "V_R": (10.01, "reactor volume [l]"), "m_K": (5.0, "coolant mass [kg]"),
    "T_in": (130.0, "feed temperature [°C]"), "k_w": (4032.0, "heat transfer coefficient [kJ/(h·m²·K)]"),
    "cA0": (5.1, "feed concentration of A [mol/l]"),
}
X0 = [0.8, 0.5, 134.14, 130.0]  # do-mpc's initial state
U_PREVIOUS = [18.0, -4500.0]  # the inputs applied before the first step
C_B_SET = 0.6
STATE_SCALE, CONTROL_SCALE = [1.0, 1.0, 100.0, 100.0], [10.0, 1e4]
HORIZON, DT = 20, 0.005  # 20 points of 18 s


def rhs(x, u, p):
    ca_, cb, TR, TK = x[0], x[1], x[2], x[3]
    F, Q = u[0], u[1]
    k1 = p["k1_0"] * ca.exp(-p["E1"] / (TR + 273.15))
    k2 = p["k2_0"] * ca.exp(-p["E2"] / (TR + 273.15))
    k3 = p["k3_0"] * ca.exp(-p["E3"] / (TR + 273.15))
    heat = -(k1 * ca_ * p["dH_AB"] + k2 * cb * p["dH_BC"] + k3 * ca_ ** 2 * p["dH_AD"]) / (p["rho"] * p["Cp"])
    return [F * (p["cA0"] - ca_) - k1 * ca_ - k3 * ca_ ** 2,
            -F * cb + k1 * ca_ - k2 * cb,
            heat + F * (p["T_in"] - TR) + p["k_w"] * p["A_R"] * (TK - TR) / (p["rho"] * p["Cp"] * p["V_R"]),
            (Q + p["k_w"] * p["A_R"] * (TR - TK)) / (p["m_K"] * p["Cp_K"])]


def make_model() -> wb.Model:
    return wb.Model.from_state_space("cstr", ["c_A", "c_B", "T_R", "T_K"], ["F", "Q_dot"], PARAMETERS, rhs)


def build(scaled: bool = True, horizon: int = HORIZON) -> wb.HorizonProblem:
    return wb.HorizonProblem(
        make_model(), horizon, DT, name=f"cstr-HL{horizon}", initial_state=X0,
        stage_cost=lambda x, u, q_ref, p: 100.0 * (x[1] - C_B_SET) ** 2,
        control_rate_cost=lambda du: 1e-2 * (du[0] / 10.0) ** 2 + 1e-2 * (du[1] / 1e3) ** 2,
        previous_control=U_PREVIOUS,
        state_bounds=([0.1, 0.1, 50.0, 50.0], [2.0, 2.0, 140.0, 140.0]),
        control_bounds=([5.0, -8500.0], [100.0, 0.0]),
        state_scale=STATE_SCALE if scaled else None, control_scale=CONTROL_SCALE if scaled else None)


PROBLEM = wb.ProblemDefinition(
    name="cstr",
    description="Van de Vusse CSTR (Klatt & Engell 1998): keep c_B at 0.6 mol/l, state and input bounds, "
                "states ~1 and ~100, inputs ~10 and ~1e4 (state_scale/control_scale)",
    scenarios={
        "default": wb.Scenario("default", f"scaled variables, HL = {HORIZON}, Δt = {DT:g} h, from do-mpc's x0",
                               build, steps=5),
        "unscaled": wb.Scenario("unscaled", "the same problem without state_scale/control_scale",
                                lambda: build(scaled=False), steps=5),
    },
)
