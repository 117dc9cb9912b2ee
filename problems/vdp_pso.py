"""Van der Pol oscillator of thesis §5.1.1, eq. (5.1), with PSO identification online (§5.1.2).

    q̈ = −(k/m) q − (b/m)(q² − a²) q̇ + u/m          (5.1a)
    u  = m q̈ + k q + b (q² − a²) q̇                  (5.1b)

Exact k = 250 N/m, m = 10 kg, b = 4 N·s/m³, a = 2.5 m; the controller's initial approximate
model k̂ = 120, m̂ = 20, b̂ = 2, â = 1.5. The output depends on the parameters only through
k/m, b/m, a²b/m and 1/m (§5.1.1) — see ``workbench.identification.identifiability``.

Experiment ``vdp-pso-online``: RFPT control (3.14) (Λ = 6 s⁻¹, K_c = 1e6, B_c = −1,
A_c = 0.1/K_c, δt = 1e-3 s) while the thesis' PSO (5.2) (c1 = 1, c2 = 0.2, c3 = 2.1,
c4 = 0 or 2) fits the last 12 visited points; every 30 steps the controller's approximate
model is replaced by the swarm's best.

Where the thesis is silent (named readings, all selectable)
-----------------------------------------------------------
* ``sinusoid``: "amplitude and frequency similar to the free oscillation": q^N = shift +
  2 sin(5 t) [m] — ω = √(k/m) = 5 rad/s, amplitude 2 m from the ranges quoted in §5.1.2.1
  (q ∈ [−2.5, 1.5] for shift −0.5).
* ``growing``: "amplitude and frequency linearly increased in time": q^N = shift +
  A(t) sin(φ(t)), A = A0(1 + α t), φ = ω0 (t + β t²/2) (so the instantaneous frequency is
  ω0(1 + β t)), A0 = 1 m, ω0 = 2.5 rad/s, α = β = 0.1 s⁻¹.
* Duration 10 s; swarm size 16 (= 2⁴, the vertex rule of Fig. 5.23 for n = 4); one PSO
  iteration per control step; bounds [p̂/5, 5 p̂]; see :mod:`workbench.identification.online`.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from workbench.model import Model

EXACT_5_1_1 = {
    "k": (250.0, "spring constant [N·m⁻¹]"),
    "m": (10.0, "inertia of the mass point [kg]"),
    "b": (4.0, "excitation/damping parameter [N·s·m⁻³]"),
    "a": (2.5, "boundary of the excitation region [m]"),
}
APPROXIMATE_5_1_1 = {"k": 120.0, "m": 20.0, "b": 2.0, "a": 1.5}
IDENTIFIED = ("k", "m", "b", "a")
SHIFTS = (-0.5, 0.0, 0.5)

IDENTIFICATION = {
    "aliases": ("vdp", "vdp-pso", "van-der-pol"),
    "identified": IDENTIFIED,
    "initial_variant": "approximate",
    "bounds_factors": (0.2, 5.0),
    # (5.1a) is linear in these combinations (§5.1.1): name -> exponents of (k, m, b, a)
    "combinations": {"k/m": (1, -1, 0, 0), "b/m": (0, -1, 1, 0), "a²b/m": (0, -1, 1, 2), "1/m": (0, -1, 0, 0)},
}


def inverse_dynamics(q, qd, qdd, p):
    """u = m q̈ + k q + b(q² − a²) q̇, eq. (5.1b)."""
    return [p["m"] * qdd[0] + p["k"] * q[0] + p["b"] * (q[0] ** 2 - p["a"] ** 2) * qd[0]]


def build_model() -> Model:
    """The van der Pol oscillator (5.1) with variants ``exact`` and ``approximate`` (§5.1.1)."""
    return Model.from_inverse_dynamics("vdp", ["q"], EXACT_5_1_1, inverse_dynamics, controls=["u"],
                                       variants={"approximate": APPROXIMATE_5_1_1})


def nominal_trajectory(kind: str = "sinusoid", shift: float = 0.0, amplitude: float | None = None,
                       omega: float | None = None, alpha: float = 0.1, beta: float = 0.1) -> Callable[[float], tuple]:
    """q^N(t), q̇^N, q̈^N for ``sinusoid`` or ``growing`` (readings in the module docstring)."""
    if kind == "sinusoid":
        A = 2.0 if amplitude is None else float(amplitude)
        w = 5.0 if omega is None else float(omega)

        def nominal(t: float):
            return (np.array([shift + A * np.sin(w * t)]), np.array([A * w * np.cos(w * t)]),
                    np.array([-A * w * w * np.sin(w * t)]))
    elif kind == "growing":
        A0 = 1.0 if amplitude is None else float(amplitude)
        w0 = 2.5 if omega is None else float(omega)

        def nominal(t: float):
            A, dA = A0 * (1 + alpha * t), A0 * alpha
            phi, dphi, ddphi = w0 * (t + 0.5 * beta * t * t), w0 * (1 + beta * t), w0 * beta
            s, c = np.sin(phi), np.cos(phi)
            q = shift + A * s
            qd = dA * s + A * c * dphi
            qdd = 2 * dA * c * dphi + A * (-s * dphi**2 + c * ddphi)
            return np.array([q]), np.array([qd]), np.array([qdd])
    else:
        raise ValueError(f"trajectory: expected 'sinusoid' or 'growing', got {kind!r}")
    return nominal
