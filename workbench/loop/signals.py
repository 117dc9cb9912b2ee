"""The logged signals of the closed loop, written once: name → meaning, unit, plot symbol.

Every stepper of :func:`workbench.loop.simulate.simulate` logs under these names, the figures
(:mod:`workbench.report.figures.closed_loop`) label their curves from :data:`SIGNALS`, and
:meth:`~workbench.loop.log.RunLog.to_dataset` writes meaning and unit into the netCDF attributes.
A controller may log further signals of its own (they are kept, just not described here).

Units: ``[q]`` is the unit of the joint coordinate (rad for a revolute, m for a prismatic joint),
``[Q]`` the unit of its generalized force (N·m or N), ``[x]`` of the Cartesian position (m).

Row times: a row k is logged against t_k = t0 + kΔt. The plant signals are those of the step
from t_k to t_{k+1}; the observer signals (e.g. the IK's task-space quantities) are measured
*after* it, at t_{k+1} (the text says so where it matters).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Signal", "SIGNALS", "MEASURED", "SOLVE", "PLANT", "CYCLE_ROW", "TASK_SPACE", "IK_SIGNALS",
           "describe", "symbol", "solve_row"]


@dataclass(frozen=True)
class Signal:
    """One logged signal: what it is (with the thesis symbol/equation), its unit, its plot label."""

    name: str
    meaning: str
    unit: str
    symbol: str = ""


def _table(*rows: tuple[str, str, str, str]) -> dict[str, Signal]:
    return {name: Signal(name, meaning, unit, sym) for name, meaning, unit, sym in rows}


SIGNALS: dict[str, Signal] = _table(
    # the plant state and what the controller saw of it (sensor → filter)
    ("q", "joint positions of the plant at t_k", "[q]", "$q$"),
    ("qd", "joint velocities of the plant at t_k", "[q]/s", r"$\dot q$"),
    ("q_measured", "q_o: the sensor's reading of q (q itself without a sensor)", "[q]", "$q_o$"),
    ("q_estimated", "q as estimated by the filter (q_o without a filter)", "[q]", r"$\hat q$"),
    ("qd_estimated", "q̇ as estimated by the filter (the exact q̇ without a filter)", "[q]/s", r"$\hat{\dot q}$"),
    # the nominal trajectory
    ("q_nominal", "q^N(t_k), the nominal trajectory", "[q]", "$q^N$"),
    ("qd_nominal", "q̇^N(t_k)", "[q]/s", r"$\dot q^N$"),
    ("qdd_nominal", "q̈^N(t_k)", "[q]/s²", r"$\ddot q^N$"),
    # receding horizon (§3.2–3.3)
    ("q_optimized", "q^O = q(1) of the horizon solved at t_k", "[q]", "$q^O$"),
    ("qd_optimized", "q̇^O = q̇(1) of the horizon", "[q]/s", r"$\dot q^O$"),
    ("qdd_optimized", "q̈^O = f(x(1), u(1)) on the optimization model", "[q]/s²", r"$\ddot q^O$"),
    ("force_optimized", "F^o = u(1), the first optimized force", "[Q]", "$F^o$"),
    ("solve_time", "wall time of the RHC solve (end to end)", "s", ""),
    ("solve_failed", "1 where the solve failed (raised or non-finite) and its warm start was used", "1", ""),
    ("solve_converged", "1 where the solve converged (a failed solve never does)", "1", ""),
    ("solve_iterations", "iterations of the solve", "1", ""),
    ("solve_cost_log10", "log10(1 + J) of the solve (0 where it failed)", "1", ""),
    # third-order smoothing (3.32)
    ("q_smoothed", "q^Os, the smoothed optimized trajectory (3.32)", "[q]", "$q^{Os}$"),
    ("qd_smoothed", "q̇^Os (3.32)", "[q]/s", r"$\dot q^{Os}$"),
    ("qdd_smoothed", "q̈^Os (3.32)", "[q]/s²", r"$\ddot q^{Os}$"),
    # the adaptive tracker (Fig. 3.1)
    ("force", "Q exerted by the tracker (Q_lim with the anti-windup scheme)", "[Q]", "$Q$"),
    ("force_computed", "Q of the approximate model before the sigmoid torque limit", "[Q]", "$Q$ computed"),
    ("qdd_desired", "q̈^Des of the kinematic block (3.3)/(3.4)", "[q]/s²", r"$\ddot q^{Des}$"),
    ("qdd_deformed", "q̈^Def of the deformation (3.14/3.20/Alg. 1)", "[q]/s²", r"$\ddot q^{Def}$"),
    ("qdd_model_input", "q̈̄^Def: what the approximate model received (anti-windup step 3)", "[q]/s²", ""),
    ("error", "tracking error of the kinematic block", "[q]", "$e$"),
    ("error_integral", "e_Int, the error integral of the kinematic block", "[q]·s", "$e_{Int}$"),
    ("weight", "λ, the PID/PD weight of the anti-windup scheme", "1", r"$\lambda$"),
    ("adaptation", "the deformation's adaptation signal (e.g. its rotation angle)", "1", ""),
    # the command and the plant step (3.26/3.27)
    ("force_command", "the control the controller commanded (Q, or u with an input matrix)", "[Q]", "$Q$ command"),
    ("force_applied", "F^a exerted on the plant (after its actuator limit)", "[Q]", "$F^a$"),
    ("qdd_real", "q̈^Real, the plant's realized acceleration over the step", "[q]/s²", r"$\ddot q^{Real}$"),
    ("disturbance_force", "Σ F_dist, the disturbance forces opposing the drive", "[Q]", ""),
    ("friction_z", "LuGre bristle state z (3.30), hidden from the controller", "[q]", "$z$"),
    ("friction_force", "LuGre friction force (3.30b)", "[Q]", "friction"),
    # inverse kinematics on a kinematic plant (§2.2, §3.4): the control is ξ̇
    ("qdot", "ξ̇(k), the joint rates commanded for the step t_k → t_{k+1}", "[q]/s", r"$\dot\xi$"),
    ("solve_status", "status of the per-step IK solve (text)", "", ""),
    ("constraint", "G = Σ (J ξ̇ − ẋ)² of the step (2.11)", "([x]/s)²", "$G$"),
    ("step_size", "α2 of the adaptive gradient descent after the step (§3.4)", "1", r"$\alpha_2$"),
    ("q_next", "ξ(k+1) reached by the step (after the step, t_{k+1})", "[q]", ""),
    ("q_nominal_next", "ξ^N(t_{k+1}) (after the step)", "[q]", ""),
    ("r", "TCP position r(ξ(k+1)) (after the step)", "[x]", "$r$"),
    ("r_nominal", "TCP position of the nominal pose r(ξ^N(t_{k+1}))", "[x]", "$r^N$"),
    ("position_error", "r^N − r (after the step)", "[x]", ""),
    ("orientation_error", "orientation error (2.14) components 12, 13, 23 (after the step)", "1", ""),
    ("manipulability", "√det(J Jᵀ) at ξ(k+1)", "1", ""),
    ("sigma_min", "σ_min(J) at ξ(k+1)", "1", r"$\sigma_{min}$"),
)

#: What the Python stepper logs of the plant state and the controller's view of it, in row order.
MEASURED = ("q", "qd", "q_measured", "q_estimated", "qd_estimated")
#: The solve signals of one RHC cycle, in :func:`solve_row` order.
SOLVE = ("solve_time", "solve_failed", "solve_converged", "solve_iterations", "solve_cost_log10")
#: What a second-order plant logs after its step (plus its hidden state, e.g. friction_z).
PLANT = ("force_applied", "qdd_real", "disturbance_force")
#: The compiled control cycle's ``row`` output, in order; each nq wide except "adaptation" (1).
CYCLE_ROW = ("q", "qd", "q_nominal", "q_optimized", "qd_optimized", "qdd_optimized", "force_optimized",
             "q_smoothed", "qd_smoothed", "qdd_smoothed", "force", "qdd_desired", "qdd_deformed", "error",
             "error_integral", "adaptation")
#: The task-space quantities an IK run measures after each step (see workbench.loop.ik.run.TaskSpace).
TASK_SPACE = ("q_next", "q_nominal_next", "r", "r_nominal", "position_error", "orientation_error",
              "manipulability", "sigma_min")
#: What an IK controller logs per step (constraint and step_size only where the method has them).
IK_SIGNALS = ("solve_time", "solve_iterations", "solve_status", "constraint", "step_size")


def describe(name: str) -> str:
    """'meaning [unit]' of a signal in the table, or the name itself for one that is not."""
    s = SIGNALS.get(name)
    if s is None:
        return name
    return f"{s.meaning} [{s.unit}]" if s.unit else s.meaning


def symbol(name: str) -> str:
    """The plot label of a signal (its symbol, or its name where it has none)."""
    s = SIGNALS.get(name)
    return s.symbol if s is not None and s.symbol else name


def solve_row(seconds: float, failed: bool, converged: bool, iterations: float, cost: float) -> tuple:
    """The :data:`SOLVE` signals of one RHC solve, computed in one place for both steppers.

    The cost is logged as log10(1 + J): costs of 1e12 and more are normal here (C_u = 1e4
    penalties) and must not trip the loop's divergence check; 0 where the solve failed (see
    solve_failed) or J is not a finite number ≥ 0. A failed solve is never converged."""
    ok = not failed
    return (seconds, float(failed), float(bool(converged) and ok), float(iterations),
            math.log10(1.0 + cost) if ok and cost >= 0.0 and math.isfinite(cost) else 0.0)
