"""A receding-horizon problem on the 3-DOF robot arm of thesis §5.2.1, eqs. (5.6)–(5.8), Table 5.1.

The thesis identifies and controls this arm with computed-torque controllers (§5.2); here the
same model, heavy in its links (Table 5.1's exact parameters), tracks the §5.2 teaching
trajectory over a horizon of HL = 8 points of Δt = 0.01 s with the joint torques bounded,
|Q_j| ≤ 100 N·m. Without the bound IPOPT applies up to 154 N·m at joint 1 over 20 replayed steps
(37 and 13 N·m at joints 2 and 3), so the bound is active.
Costs: Σ_j ((q_j − q_j^N)/0.01)² per point and 1e-4 Σ_j (Q_j / 1 N·m)² per control.
"""
from __future__ import annotations

from workbench import HorizonProblem, ProblemDefinition, Scenario, costs
from workbench_problems.robot3 import build_model, teaching_trajectory

Q_MAX = 100.0
HORIZON, DT = 8, 0.01


def build(torque_max: float | None = Q_MAX, horizon: int = HORIZON, dt: float = DT) -> HorizonProblem:
    nominal = teaching_trajectory()

    def state_cost(q, q_ref):
        return costs.quadratic(q - q_ref, 0.01)

    def control_cost(u):
        return costs.quadratic(u, 1.0, 1e-4)

    return HorizonProblem(build_model(), horizon, dt, state_cost, control_cost, variant="exact",
                          control_bounds=None if torque_max is None else (-torque_max, torque_max),
                          reference=lambda t: nominal(t)[0], name=f"robot3-HL{horizon}")


PROBLEM = ProblemDefinition(
    name="robot3-rhc",
    description="3-DOF arm of §5.2 (5.6)-(5.8) tracking the teaching trajectory over HL = 8, |Q| ≤ 100 N·m",
    scenarios={
        "default": Scenario("default", f"|Q_j| ≤ {Q_MAX:g} N·m (active), HL = {HORIZON}, Δt = {DT:g} s", build, steps=20),
        "unbounded": Scenario("unbounded", "the same without torque bounds", lambda: build(None), steps=20),
    },
)
