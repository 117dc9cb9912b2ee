"""Differential inverse kinematics of a redundant serial chain, three methods per control step.

* :class:`PseudoinverseIK` — the Moore–Penrose baseline (2.5): min Σ ξ̇² s.t. ẋ = J(ξ)ξ̇
  (:mod:`~workbench.loop.ik.base`, with the Table 2.2 / §3.4.1 settings, the §2.2.2 cost and the
  nominal trajectories);
* :class:`ReducedGradientIK` — §2.2: the joint-limit cost of §2.2.2 under the single constraint
  G(ξ̇) = Σ_k (J(ξ)ξ̇ − ẋ)_k² = 0, Newton–Raphson (2.12) + Gram–Schmidt reduced gradient (2.13)
  through the core (:mod:`~workbench.loop.ik.reduced_gradient`);
* :class:`RecedingHorizonIK` — §3.4: ξ̇(1..HL−1) over the horizon, cost Φ = Σ Φ^X + Σ Φ^U on
  the model function F (3.37), adaptive gradient descent (:mod:`~workbench.loop.ik.receding_horizon`).

Per control step k every method returns ξ̇(k) and the arm moves by Euler, ξ(k+1) = ξ(k) + Δt ξ̇(k),
on the one closed-loop driver :func:`workbench.loop.simulate.simulate` (:mod:`~workbench.loop.ik.run`:
:class:`TaskSpace`, :func:`simulate_ik`, :func:`run_ik`). The metrics of a run (jumps, summary,
diagnostics) are :mod:`workbench.metrics.ik`. The methods by
name: :data:`~workbench.loop.ik.methods.IK_METHODS` (:func:`~workbench.loop.ik.methods.make_ik_method`).
"""
from __future__ import annotations

from workbench.loop.ik.base import (RELAXED, TABLE_2_2, TABLE_3_6_RHC, IKMethod, JointLimitCost, NominalTrajectory,
                                    PseudoinverseIK, StepResult)
from workbench.loop.ik.receding_horizon import (RecedingHorizonIK, RHCSettings, kinematic_model, power_in_out,
                                                rhc_horizon_problem)
from workbench.loop.ik.reduced_gradient import ReducedGradientIK, ReducedGradientSettings, reduced_gradient_step_problem
from workbench.loop.ik.run import TaskSpace, ik_log, run_ik, simulate_ik
from workbench.loop.ik.methods import IK_METHODS, make_ik_method

__all__ = ["JointLimitCost", "ReducedGradientSettings", "RHCSettings", "NominalTrajectory",
           "IKMethod", "PseudoinverseIK", "ReducedGradientIK", "RecedingHorizonIK", "TaskSpace", "simulate_ik",
           "ik_log", "run_ik", "TABLE_2_2", "TABLE_3_6_RHC",
           "RELAXED", "StepResult", "power_in_out", "kinematic_model", "rhc_horizon_problem",
           "reduced_gradient_step_problem", "IK_METHODS", "make_ik_method"]
