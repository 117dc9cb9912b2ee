"""An IK run on the one closed-loop driver :func:`workbench.loop.simulate.simulate`.

Per control step k (t_k = kΔt) every IK method returns ξ̇(k) and the arm moves by Euler,
ξ(k+1) = ξ(k) + Δt ξ̇(k) — the same update for all, so they can be compared head to head. The
methods are controllers on a :class:`~workbench.blocks.plant.KinematicPlant` (x = ξ, control ξ̇);
:class:`TaskSpace` is its observer, measuring the pose errors ((2.14) for the orientation) and
singularity indicators after each step, and :func:`run_ik` returns that run as the IK log dict
the summaries and figures read.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from workbench.blocks.kinematics import SerialChain, orientation_error
from workbench.blocks.plant import KinematicPlant
from workbench.loop.ik.base import _positive
from workbench.loop.log import RunLog

__all__ = ["TaskSpace", "simulate_ik", "ik_log", "run_ik"]


class TaskSpace:
    """Observer of an IK run (``simulate(..., observer=TaskSpace(chain, trajectory))``): after
    each step, at t_{k+1}, the reached pose against the nominal one — q_next, q_nominal_next,
    r, r_nominal, position_error (r^N − r) [m], orientation_error ((2.14) components),
    manipulability √det(JJᵀ) and sigma_min σ_min(J) (:data:`workbench.loop.signals.TASK_SPACE`)."""

    def __init__(self, chain: SerialChain, trajectory: Callable[[float], np.ndarray]) -> None:
        self.chain, self.trajectory = chain, trajectory

    def __call__(self, k: int, t: float, plant) -> dict:
        chain, q = self.chain, plant.q
        qn = self.trajectory(t)
        r, O = chain.pose(q)
        rn, On = chain.pose(qn)
        sv = np.linalg.svd(chain.jacobian(q), compute_uv=False)
        return {"q_next": q, "q_nominal_next": qn, "r": r, "r_nominal": rn, "position_error": rn - r,
                "orientation_error": orientation_error(On, O), "manipulability": float(np.prod(sv)),
                "sigma_min": float(sv[-1])}


def simulate_ik(ik_method, chain: SerialChain, trajectory: Callable[[float], np.ndarray], steps: int, dt: float,
                q_start: Sequence[float] | None = None, progress: bool | str = True) -> RunLog:
    """``steps`` control steps of an IK method along the nominal joint trajectory through the
    one closed-loop driver: the IK method is the controller of a :class:`KinematicPlant` (start:
    ξ^N(0) or ``q_start``), :class:`TaskSpace` its observer."""
    from workbench.loop.simulate import simulate

    dt = _positive("dt", dt)
    q = chain.check_q(trajectory(0.0) if q_start is None else q_start, "q_start")
    plant = KinematicPlant([f"q{i + 1}" for i in range(chain.n)], dt, q)
    return simulate(plant, ik_method, steps, q, observer=TaskSpace(chain, trajectory), progress=progress,
                    config={"method": getattr(ik_method, "name", "ik")})


def ik_log(log: RunLog, ik_method: str = "ik") -> dict:
    """The IK log dict of a :func:`simulate_ik` run, one entry per step on the time axis after
    the step: t (= t_k + Δt), q (ξ(k+1)), qdot, q_nominal (ξ^N(t_{k+1})), r, r_nominal,
    position_error [m], orientation_error, manipulability, sigma_min, solve_time, iterations,
    status, constraint (NaN where the IK method has none), a2 (α2; NaN for the §2.2 methods), method (the
    IK method's name) and
    ``stopped`` (why the run stopped, "" where it completed)."""
    S, n = log.signals, log.steps

    def get(name: str, width: int | None = None) -> np.ndarray:
        if name in S:
            return S[name]
        return np.full(n if width is None else (n, width), np.nan)
    nq = len(log.coordinates)
    out = {"t": log.time + log.dt, "q": get("q_next", nq), "qdot": get("qdot", nq),
           "q_nominal": get("q_nominal_next", nq), "r": get("r", 3), "r_nominal": get("r_nominal", 3), "position_error": get("position_error", 3),
           "orientation_error": get("orientation_error", 3), "manipulability": get("manipulability"),
           "sigma_min": get("sigma_min"), "solve_time": get("solve_time"),
           "iterations": get("solve_iterations").astype(int) if "solve_iterations" in S else np.zeros(n, int),
           "status": [str(s) for s in S.get("solve_status", [])], "constraint": get("constraint"),
           "a2": get("step_size")}
    stop = log.stop
    out["stopped"] = "" if stop is None else f"{stop['reason']} in {stop['signal']!r} at step {stop['step']}"
    out["method"] = ik_method
    out["dt"] = log.dt
    return out


def run_ik(ik_method, chain: SerialChain, trajectory: Callable[[float], np.ndarray], steps: int, dt: float,
           q_start: Sequence[float] | None = None, progress: bool = True, label: str = "") -> dict:
    """Run ``steps`` control steps of an IK method along the nominal joint trajectory
    (:func:`simulate_ik`) and return its IK log dict (:func:`ik_log`). A non-finite rate or
    state stops the run with ``log["stopped"]`` set and keeps what was logged."""
    import warnings

    name = getattr(ik_method, "name", "ik")
    with warnings.catch_warnings():  # the driver's stop warning: here the stop is reported in log["stopped"]
        warnings.filterwarnings("ignore", message="simulation stopped", category=RuntimeWarning)
        log = simulate_ik(ik_method, chain, trajectory, steps, dt, q_start, (label or name) if progress else False)
    return ik_log(log, name)
