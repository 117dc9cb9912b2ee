"""Chapter 4's systems as data: the modified van der Pol oscillator with quadratic drag (3.38)
with **Table 4.1** (§4.4) and the van der Pol oscillator (4.21) with **Table 4.3** (§4.5), each
with an ``exact`` variant (the plant) and an ``approximate`` one (the controllers' inverse model
and the UKF's process model (4.10)).

Table 4.1 lists both an "excitation d" [N·m⁻³·s] and a "separator a" [m] next to a "damping b"
[N·s·m⁻¹], which (3.38) as printed, m q̈ = −k q − b(q² − d) q̇ − c sign(q̇) q̇² + Q, cannot all
use. Two readings, selectable:

- ``units`` (default): every Table 4.1 entry with its printed unit,
  m q̈ = −k q − b q̇ − d (q² − a²) q̇ − c sign(q̇) q̇² + Q;
- ``as-printed``: (3.38) literally with d as the separator [m²], b as the van der Pol
  coefficient; a is unused.
"""
from __future__ import annotations

import casadi as ca

from workbench import Model

# Table 4.3 (§4.5): exact / approximate van der Pol (4.21)
TABLE_4_3 = {
    "m": (1.0, "mass [kg]"),
    "k": (100.0, "spring stiffness [N·m⁻¹]"),
    "b": (0.6, "van der Pol damping [N·m⁻³·s]"),
    "a": (1.5, "separator [m]"),
}
TABLE_4_3_APPROXIMATE = {"m": 1.3, "k": 120.0, "b": 0.8, "a": 1.7}

# Table 4.1 (§4.4): exact / approximate modified van der Pol with quadratic drag (3.38)
TABLE_4_1 = {
    "m": (20.0, "mass [kg]"),
    "k": (100.0, "stiffness [N·m⁻¹]"),
    "b": (3.0, "damping [N·s·m⁻¹]"),
    "d": (2.5, "excitation [N·m⁻³·s] (reading 'units'); separator [m²] (reading 'as-printed')"),
    "a": (1.5, "separator [m] (unused in reading 'as-printed')"),
    "c": (6.0, "drag coefficient [N·m⁻²·s²]"),
}
TABLE_4_1_APPROXIMATE = {"m": 10.0, "k": 400.0, "b": 2.1, "d": 2.0, "a": 1.2, "c": 3.0}
DRAG_READINGS = ("units", "as-printed")


def build_vdp_model() -> Model:
    """Van der Pol (4.21) — the same equation as (5.1b), written once in problems/vdp_pso.py —
    with Table 4.3's values, variants ``exact`` and ``approximate``."""
    from workbench_problems.vdp_pso import inverse_dynamics as vdp_inverse_dynamics
    return Model.from_inverse_dynamics("vdp_4_21", ["q"], TABLE_4_3, vdp_inverse_dynamics, controls=["u"],
                                       variants={"approximate": TABLE_4_3_APPROXIMATE})


def drag_inverse_dynamics(reading: str = "units"):
    """Q of (3.38) under a reading of Table 4.1 (module docstring)."""
    if reading not in DRAG_READINGS:
        raise ValueError(f"reading: expected one of {DRAG_READINGS}, got {reading!r}")

    def u(q, qd, qdd, p):
        drag = p["c"] * ca.sign(qd[0]) * qd[0] ** 2
        if reading == "units":
            damping = p["b"] * qd[0] + p["d"] * (q[0] ** 2 - p["a"] ** 2) * qd[0]
        else:
            damping = p["b"] * (q[0] ** 2 - p["d"]) * qd[0]
        return [p["m"] * qdd[0] + p["k"] * q[0] + damping + drag]
    return u


def build_drag_model(reading: str = "units") -> Model:
    """Modified van der Pol with quadratic drag (3.38), Table 4.1, variants ``exact``/``approximate``."""
    return Model.from_inverse_dynamics(f"vdp_drag_3_38_{reading.replace('-', '_')}", ["q"], TABLE_4_1, drag_inverse_dynamics(reading),
                                       controls=["Q"], variants={"approximate": TABLE_4_1_APPROXIMATE})
