"""Closed-loop runs of the Furuta pendulum (thesis §3.3.1 and §3.3.1.1) on the model of
:mod:`workbench_problems.furuta`.

``furuta-adaptive-rhc``: embedded-dynamics RHC on the heavy model (×2, Table 3.2), HL = 6,
Δt = 1e-3 s, 4000 steps, cost (3.29) with C_q = 1, Δq = 1e-3, P_q = 3 and the force penalty
C_F = 1000 (``penalty=1000``) or none (default, C_F = 0); hypothetical-model mode; the
optimized trajectory (q^O, q̇^O, q̈^O) is tracked on the exact plant by Dineva's FPI (3.20)
with F(x) = 0.5x + D, D = 0.3, A = −2, PID kinematic block Λ = 12 (3.3), approximate model ×0.5.
Non-adaptive = the same CTC without deformation.

``furuta-lugre``: as above with LuGre friction (3.30, Table 3.3) in the plant on both joints
(option ``lugre_joints``), cost C_q = 5, Δq = 1e-5, P_q = 4, C_F = 2, ΔF = 0.01, P_F = 1;
D = 0.15, A = −5, Λ = 15.

Readings: the force penalty acts on every decision force u(1..M) (``control_points="all"``,
default) or only on u(ℓ), ℓ ≥ 3, as (3.27) is literally written (``paired``). The nominal
trajectory is the one of :func:`workbench_problems.furuta.nominal` (the thesis shows it only in figures).
"""
from __future__ import annotations

from dataclasses import dataclass

from workbench import ClosedLoopExperiment, ClosedLoopRun, HorizonProblem, RHCLoop, RHCOptions, costs, option
from workbench.blocks import TABLE_3_3, AdaptiveTracker, ComputedTorque, Dineva, KinematicBlock, LuGreFriction, Plant
from workbench_problems.furuta import COST_3_3_1, DT, HORIZON, READINGS, build, make_model, nominal

COST_LUGRE = {"C_q": 5.0, "delta_q": 1e-5, "P_q": 4.0, "C_F": 2.0, "delta_F": 0.01, "P_F": 1.0}


@dataclass(frozen=True, kw_only=True)
class FurutaRHCOptions(RHCOptions):
    """§3.3.1: heavy-model embedded RHC tracked by Dineva's FPI (3.20) on the exact plant."""

    steps: int = option(4000, "number of control steps", low=1)
    jit: bool = option(True, "JIT-compile the solver's functions where the cost has a force penalty (the solver then "
                       "needs many iterations per cycle; elsewhere the solver's default); off: never")
    horizon: int = option(HORIZON, "horizon length HL", low=2)
    dt: float = option(DT, "time step Δt", unit="s", low=0.0, low_open=True)
    reading: str = option("energy-consistent", "reading of eq. (3.28) (see problems/furuta.py)",
                          choices=READINGS)
    control_points: str = option("all", "force penalty on every u(1..M) (all) or only on u(ℓ), ℓ ≥ 3 (paired: (3.27) "
                                 "literally)", choices=("all", "paired"))
    Lambda: float = option(12.0, "Λ of the PID kinematic block (3.3)", unit="1/s", low=0.0, low_open=True)
    D: float = option(0.3, "D of F(x) = 0.5x + D in Dineva's deformation (3.20)")
    A: float = option(-2.0, "A of Dineva's deformation (3.20)")
    penalty: float = option(0.0, "C_F of the force penalty Φ^F (thesis: 0 or 1000)", low=0.0)


@dataclass(frozen=True, kw_only=True)
class FurutaLuGreOptions(FurutaRHCOptions):
    """§3.3.1.1: as furuta-adaptive-rhc with LuGre friction (3.30, Table 3.3) in the plant."""

    Lambda: float = option(15.0, "Λ of the PID kinematic block (3.3)", unit="1/s", low=0.0, low_open=True)
    D: float = option(0.15, "D of F(x) = 0.5x + D in Dineva's deformation (3.20)")
    A: float = option(-5.0, "A of Dineva's deformation (3.20)")
    penalty: float = option(0.0, "unused here: the §3.3.1.1 cost has its own force term (C_F = 2)", low=0.0, cli=False)
    lugre_joints: tuple[int, ...] = option((0, 1), "joints with LuGre friction", choices=(0, 1))
    lugre: bool = option(True, "LuGre friction in the plant (off: for reference)")


def lugre_problem(reading: str = "energy-consistent", horizon: int = HORIZON, dt: float = DT,
                  control_points: str = "all") -> HorizonProblem:
    """§3.3.1.1 horizon problem: (3.29) with C_q = 5, Δq = 1e-5, P_q = 4, C_F = 2, ΔF = 0.01, P_F = 1."""
    c = COST_LUGRE
    model = make_model(reading)

    def state_cost(q, q_ref):
        return costs.quadratic_inside_power_outside(q_ref - q, c["delta_q"], c["P_q"], c["C_q"])

    def control_cost(u):
        return costs.power(u, c["delta_F"], c["P_F"], c["C_F"])

    return HorizonProblem(model, horizon, dt, state_cost, control_cost, variant="heavy",
                          control_points=control_points, reference=nominal, name=f"furuta-lugre-HL{horizon}")


def _make_run(lugre: bool):
    def make(opts: FurutaRHCOptions, adaptive: bool) -> ClosedLoopRun:
        if lugre:
            problem = lugre_problem(opts.reading, opts.horizon, opts.dt, opts.control_points)
            scenario = "lugre" if opts.lugre else "lugre-off"
        else:
            problem = build(penalty=opts.penalty, control_points=opts.control_points, reading=opts.reading,
                            horizon=opts.horizon, dt=opts.dt)
            scenario = "penalized" if opts.penalty else "default"
        penalized = lugre or bool(opts.penalty)
        model = problem.model
        x0 = problem.start_state(0.0, nominal)
        kin = KinematicBlock(opts.Lambda, opts.dt, model.nq, "PID")
        deformation = Dineva(A=opts.A, D=opts.D, slope=0.5) if adaptive else None
        tracker = AdaptiveTracker(kin, ComputedTorque(model, "tracking"), deformation)
        disturbances = []
        if lugre and opts.lugre:
            disturbances.append(LuGreFriction.from_table(TABLE_3_3, joints=list(opts.lugre_joints)))
        plant = Plant(model, opts.dt, "exact", disturbances=disturbances)
        # compiled where the cost has a force penalty (many iterations per cycle); jit off: never
        jit = (True if penalized else None) if opts.jit else False
        controller = RHCLoop(problem, tracker, x0, nominal=nominal, jit=jit)
        cost = COST_LUGRE if lugre else {**COST_3_3_1, "C_F": opts.penalty}
        return ClosedLoopRun(scenario, plant, controller, x0, opts.steps,
                             {"cost": cost, "nominal": "q1 = 0.5 sin 2t, q2 = 0.3 sin 3t"})
    return make


EXPERIMENTS = [
    ClosedLoopExperiment(
        "furuta-adaptive-rhc",
        "§3.3.1: heavy-model embedded RHC (HL 6, dt 1e-3, 4000 steps) tracked by Dineva's FPI (D 0.3, A -2, Λ 12) "
        "with the ×0.5 model; penalty 1000 for the force penalty",
        options=FurutaRHCOptions, section="§3.3.1", make_run=_make_run(False)),
    ClosedLoopExperiment(
        "furuta-lugre",
        "§3.3.1.1: as furuta-adaptive-rhc with LuGre friction (Table 3.3) in the plant, cost C_q 5, Δq 1e-5, P_q 4, "
        "C_F 2, ΔF 0.01; D 0.15, A -5, Λ 15",
        options=FurutaLuGreOptions, section="§3.3.1.1", make_run=_make_run(True)),
]
