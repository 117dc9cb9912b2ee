"""Closed-loop runs of the Furuta pendulum (thesis §3.3.1 and §3.3.1.1) on the model of
:mod:`workbench.problems.furuta`.

``furuta-adaptive-rhc``: embedded-dynamics RHC on the heavy model (×2, Table 3.2), HL = 6,
Δt = 1e-3 s, 4000 steps, cost (3.29) with C_q = 1, Δq = 1e-3, P_q = 3 and the force penalty
C_F = 1000 (``--penalty 1000``) or none (default, C_F = 0); hypothetical-model mode; the
optimized trajectory (q^O, q̇^O, q̈^O) is tracked on the exact plant by Dineva's FPI (3.20)
with F(x) = 0.5x + D, D = 0.3, A = −2, PID kinematic block Λ = 12 (3.3), approximate model ×0.5.
Non-adaptive = the same CTC without deformation.

``furuta-lugre``: as above with LuGre friction (3.30, Table 3.3) in the plant on both joints
(``--lugre-joints`` to choose), cost C_q = 5, Δq = 1e-5, P_q = 4, C_F = 2, ΔF = 0.01, P_F = 1;
D = 0.15, A = −5, Λ = 15.

Readings: the force penalty acts on every decision force u(1..M) (``--control-points all``,
default) or only on u(ℓ), ℓ ≥ 3, as (3.27) is literally written (``paired``). The nominal
trajectory is the one of :func:`workbench.problems.furuta.nominal` (the thesis shows it only in figures).
"""
from __future__ import annotations

import argparse
import json


from workbench.problems.furuta import COST_3_3_1, DT, HORIZON, build, make_model, nominal
from workbench.core import costs
from workbench.experiments.catalog import Experiment
from workbench.experiments.closed_loop import ClosedLoopRun, add_common_arguments, add_rhc_arguments, run_experiment
from workbench.blocks.control import AdaptiveTracker, ComputedTorque, Dineva, KinematicBlock
from workbench.blocks.plant import TABLE_3_3, LuGreFriction, Plant
from workbench.core.problem import HorizonProblem
from workbench.loop.rhc import RecedingHorizon, RHCTracking

# Per-cycle iteration budget of the gradient→Newton solver. With the |F|-type penalty (P_F = 1) the
# optimum has forces at the smoothed kink of |F| where Newton steps stall; the core default (200)
# then costs ~50 ms per cycle for no measurable change of the trajectory (checked on 400 steps of
# furuta-lugre: RMS q^O − q equal to 3 digits with 30 and 200). The thesis capped its GD at 1000 steps.
NEWTON_BUDGET = 30
COST_LUGRE = {"C_q": 5.0, "delta_q": 1e-5, "P_q": 4.0, "C_F": 2.0, "delta_F": 0.01, "P_F": 1.0}


def _arguments(lugre: bool):
    def add(parser: argparse.ArgumentParser) -> None:
        add_common_arguments(parser, 4000)
        add_rhc_arguments(parser)
        parser.add_argument("--solver-options", default="{}", help="JSON dict of solver options")
        parser.add_argument("--max-iter", type=int, default=None,
                            help=f"per-cycle iteration budget (default: {NEWTON_BUDGET} for gradient-newton, "
                                 "the solver's own default otherwise, e.g. 1000 for gradient-descent)")
        parser.add_argument("--no-jit", action="store_true",
                            help="no JIT compilation of J, ∇J, ∇²J (by default they are compiled when the cost "
                                 "has a force penalty, where the solver needs many iterations per cycle)")
        parser.add_argument("--horizon", type=int, default=HORIZON, help=f"HL (default {HORIZON})")
        parser.add_argument("--dt", type=float, default=DT, help=f"Δt [s] (default {DT:g})")
        parser.add_argument("--reading", choices=["energy-consistent", "as-printed"], default="energy-consistent",
                            help="reading of eq. (3.28) (see workbench/problems/furuta.py)")
        parser.add_argument("--control-points", choices=["all", "paired"], default="all",
                            help="force penalty on every u(1..M) (all) or only on u(l), l >= 3 (paired, 3.27 literally)")
        parser.add_argument("--Lambda", type=float, default=15.0 if lugre else 12.0, help="Λ of the PID block (3.3)")
        parser.add_argument("--D", type=float, default=0.15 if lugre else 0.3, help="D of F(x) = 0.5x + D (3.20)")
        parser.add_argument("--A", type=float, default=-5.0 if lugre else -2.0, help="A of Dineva's deformation (3.20)")
        if lugre:
            parser.add_argument("--lugre-joints", default="0,1", help="joints with LuGre friction (default both: 0,1)")
            parser.add_argument("--no-lugre", action="store_true", help="switch the friction off (for reference)")
        else:
            parser.add_argument("--penalty", type=float, default=0.0,
                                help="C_F of the force penalty (thesis: 0 or 1000; default 0)")
    return add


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
    def make(args: argparse.Namespace, adaptive: bool) -> ClosedLoopRun:
        if lugre:
            problem = lugre_problem(args.reading, args.horizon, args.dt, args.control_points)
            scenario = "lugre" if not args.no_lugre else "lugre-off"
        else:
            problem = build(penalty=args.penalty, control_points=args.control_points, reading=args.reading,
                            horizon=args.horizon, dt=args.dt)
            scenario = "penalized" if args.penalty else "default"
        try:
            solver_options = json.loads(args.solver_options)
        except json.JSONDecodeError as exc:
            raise ValueError(f"--solver-options: not valid JSON ({exc})") from None
        if args.max_iter is not None:
            solver_options["max_iter"] = args.max_iter
        elif args.solver == "gradient-newton":
            solver_options.setdefault("max_iter", NEWTON_BUDGET)
        penalized = lugre or bool(getattr(args, "penalty", 0.0))
        if args.solver in ("gradient-newton", "gradient-descent") and penalized and not args.no_jit:
            solver_options.setdefault("jit", True)
        model = problem.model
        x0 = problem.initial_state(nominal, 0.0)
        rhc = RecedingHorizon(problem, args.formulation, args.solver, solver_options, mode=args.mode)
        kin = KinematicBlock(args.Lambda, args.dt, model.nq, "PID")
        deformation = Dineva(A=args.A, D=args.D, slope=0.5) if adaptive else None
        tracker = AdaptiveTracker(kin, ComputedTorque(model, "tracking"), deformation)
        disturbances = []
        if lugre and not args.no_lugre:
            joints = [int(j) for j in str(args.lugre_joints).split(",") if j.strip()]
            disturbances.append(LuGreFriction.from_table(TABLE_3_3, joints=joints))
        plant = Plant(model, args.dt, "exact", disturbances=disturbances)
        controller = RHCTracking(rhc, tracker, smoother=None, x0=x0, nominal=nominal, apply=args.apply)
        cost = COST_LUGRE if lugre else {**COST_3_3_1, "C_F": getattr(args, "penalty", 0.0)}
        return ClosedLoopRun(scenario, plant, controller, x0, args.steps,
                             {"cost": cost, "nominal": "q1 = 0.5 sin 2t, q2 = 0.3 sin 3t"})
    return make


def _run(name: str, lugre: bool):
    return lambda args: run_experiment(args, name, _make_run(lugre))


EXPERIMENTS = [
    Experiment("furuta-adaptive-rhc",
               "§3.3.1: heavy-model embedded RHC (HL 6, dt 1e-3, 4000 steps) tracked by Dineva's FPI "
               "(D 0.3, A -2, Λ 12) with the ×0.5 model; --penalty 1000 for the force penalty",
               _run("furuta-adaptive-rhc", False), _arguments(False)),
    Experiment("furuta-lugre",
               "§3.3.1.1: as furuta-adaptive-rhc with LuGre friction (Table 3.3) in the plant, cost C_q 5, "
               "Δq 1e-5, P_q 4, C_F 2, ΔF 0.01; D 0.15, A -5, Λ 15",
               _run("furuta-lugre", True), _arguments(True)),
]
