"""A receding-horizon problem on the modified van der Pol oscillator of thesis §3.5, eq. (3.38),
Table 3.7, with the §3.5 force limit Q_max = 300 N.

The thesis controls this oscillator with an adaptive PID under saturation (experiment
``vdp-saturation``); here an RHC optimises the force over HL = 10 points of Δt = 0.01 s to track
the big-amplitude nominal q^N = 1.0 sin(5 t) m of that experiment with |Q| ≤ Q_max — the
motion needs more than Q_max at its turning points (that is why §3.5 saturates), so the bound
is active. The exact model's drag c·sign(q̇)·q̇² = c|q̇|q̇ is continuously differentiable (its
curvature jumps at q̇ = 0). Costs: ((q − q^N)/1e-3)² per point and 1e-6 (Q / 1 N)² per control.
"""
from __future__ import annotations

import numpy as np

from workbench import HorizonProblem, ProblemDefinition, Scenario, costs
from workbench_problems.vdp import AMPLITUDES, CONTROL_3_5, OMEGA, make_model

HORIZON, DT = 10, 0.01


def build(force_max: float | None = CONTROL_3_5["Q_max"], horizon: int = HORIZON, dt: float = DT) -> HorizonProblem:
    amplitude = AMPLITUDES["big"]

    def state_cost(q, q_ref):
        return costs.quadratic(q - q_ref, 1e-3)

    def control_cost(u):
        return costs.quadratic(u, 1.0, 1e-6)

    return HorizonProblem(make_model(), horizon, dt, state_cost, control_cost, variant="exact",
                          control_bounds=None if force_max is None else (-force_max, force_max),
                          reference=lambda t: np.array([amplitude * np.sin(OMEGA * t)]), name=f"vdp-HL{horizon}")


PROBLEM = ProblemDefinition(
    name="vdp-rhc",
    description="Modified van der Pol (3.38) tracking 1.0 sin(5t) over HL = 10 with |Q| ≤ 300 N (§3.5's limit)",
    scenarios={
        "default": Scenario("default", f"|Q| ≤ {CONTROL_3_5['Q_max']:g} N (active), HL = {HORIZON}, Δt = {DT:g} s",
                            build, steps=20),
        "unbounded": Scenario("unbounded", "the same without the force limit", lambda: build(None), steps=20),
    },
)
