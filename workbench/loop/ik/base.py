"""The pieces every per-step IK method shares, and the Moore–Penrose baseline.

* the thesis settings: Table 2.2 (:data:`TABLE_2_2`, §2.2) and §3.4.1 (:data:`TABLE_3_6_RHC`,
  :data:`RELAXED`);
* :class:`JointLimitCost` — the §2.2.2 joint-limit cost C(ξ, ξ̇);
* :class:`NominalTrajectory` — the nominal joint motions ξ^N(t) of §2.2.3 and §3.4;
* :class:`IKMethod` — a per-step method as a controller of the closed-loop driver, returning
  ξ̇(k) as a :class:`StepResult`;
* :class:`PseudoinverseIK` — the Moore–Penrose baseline (2.5): min Σ ξ̇² s.t. ẋ = J(ξ)ξ̇.

Reading (stated, selectable): the thesis does not say how the per-step target ẋ of §2.2 is
formed. Default ``target="next-pose"``: ẋ moves the tool from the *actual* pose to the nominal
pose at t_{k+1} in one step (first order, with (2.14) for the orientation) — a kinematic
feedback that keeps the error from drifting. ``target="feedforward"``: ẋ = J(ξ^N)ξ̇^N, the
nominal twist without feedback.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, asdict
from typing import Callable

import casadi as ca
import numpy as np

from workbench.core import costs
from workbench.blocks.kinematics import SerialChain, twist_to_goal

__all__ = ["TABLE_2_2", "TABLE_3_6_RHC", "RELAXED", "LOWER_FACTORS", "JointLimitCost", "NominalTrajectory", "StepResult", "IKMethod",
           "PseudoinverseIK"]

#: readings of the printed lower-limit factor of §2.2.2 (see JointLimitCost)
LOWER_FACTORS = ("symmetric", "as-printed")
# Table 2.2: reduced-gradient and cost-function parameters.
TABLE_2_2 = {"mu": 5e-4, "a1": 1e-1, "a2": 1e-4, "max_steps": 500, "fd_step": 1e-3,
             "safe_range": 0.8, "rate_scale": 5e-2, "P_distance": 1.5, "P_rate": 4.0,
             "C": (1.0, 6.0, 1.0, 8.0, 2.0, 8.0, 1.0)}
# §3.4.1: RHC IK settings (basic), and the relaxed setting.
TABLE_3_6_RHC = {"dt": 1e-3, "horizon": 3, "mu": 1e-4, "max_steps": 300, "a2_min": 1e-6, "a2_max": 1e-4,
                 "a2_factor": 1.2, "delta_x": 1e-3, "P_X": 3.0, "P_qd_out": 4.0, "P_qd_in": 4.0,
                 "delta_qd": 0.8}
RELAXED = {"delta_x": 1e-2, "delta_qd": 0.4}


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a finite number > 0, got {value}")
    return value


# ====================================================================== §2.2.2 cost
@dataclass(frozen=True)
class JointLimitCost:
    """The §2.2.2 cost C(ξ, ξ̇) = Σ_i C_i(ξ_i, ξ̇_i):

        C_i = C_i |ξ̇_i/Δ̇_i|^Ṗ_i · (1 + (|ξ_i| − Δ_i)/δ_i)^P_i   if ξ_i is outside the safe range
                                                                  [−Δ_i, Δ_i] and ξ̇_i points outward,
        C_i = C_i |ξ̇_i/Δ̇_i|^Ṗ_i                                  otherwise
    (turning back to the safe range carries no extra punishment).

    Reading (stated): the printed factor is (1 + (ξ_i − Δξ)/Δ_i)^P_i; Δξ is read as the
    safe-range bound Δ_i and the denominator δ_i = ``limit_width`` defaults to Δ_i too, so the
    factor is 1 at the bound (continuous) and (ξ_i/Δ_i)^P_i outside. A smaller ``limit_width``
    punishes harder. ξ is the current joint position (a parameter of the step), ξ̇ the variable.

    ``lower_factor``: the §2.2.2 lower-limit case is printed as (1 + (−ξ_i + Δξ)/Δ_i)^P_i, not the
    mirror image (1 + (−ξ_i − Δξ)/Δ_i)^P_i of the upper one. ``"symmetric"`` (default) uses the
    mirror image (continuous at both bounds); ``"as-printed"`` takes the printed sign with Δξ = Δ_i,
    so the factor jumps from 1 to 3^P_i (≈ 5.2) where a joint leaves the range at its *lower* bound
    and not at its upper one — the asymmetry §2.2.3 observes ("big jump ... when the realized
    trajectory for any joint hits the lower permitted limits", none at joint 2's upper limit).
    """

    weights: tuple = TABLE_2_2["C"]
    safe_range: float = TABLE_2_2["safe_range"]
    rate_scale: float = TABLE_2_2["rate_scale"]
    P_distance: float = TABLE_2_2["P_distance"]
    P_rate: float = TABLE_2_2["P_rate"]
    limit_width: float | None = None
    lower_factor: str = "symmetric"

    def __post_init__(self) -> None:
        if self.lower_factor not in LOWER_FACTORS:
            raise ValueError(f"lower_factor: expected one of {', '.join(LOWER_FACTORS)}, got {self.lower_factor!r}")
        for name in ("safe_range", "rate_scale", "P_distance", "P_rate"):
            _positive(name, getattr(self, name))
        if self.limit_width is not None:
            _positive("limit_width", self.limit_width)
        w = tuple(float(c) for c in self.weights)
        if any(not (math.isfinite(c) and c > 0) for c in w):
            raise ValueError(f"weights: every C_i must be > 0, got {self.weights}")
        object.__setattr__(self, "weights", w)

    def expression(self, q, qdot) -> ca.SX:
        n = qdot.numel()
        if len(self.weights) != n:
            raise ValueError(f"weights: expected {n} cost parameters C_i, got {len(self.weights)}")
        width = self.limit_width or self.safe_range
        smoothing = 0.0 if self.P_rate >= 2 else costs.SMOOTHING
        total = 0
        for i in range(n):
            rate_term = costs.abs_power(qdot[i] / self.rate_scale, self.P_rate, smoothing)
            up = ca.logic_and(q[i] > self.safe_range, qdot[i] > 0)
            down = ca.logic_and(q[i] < -self.safe_range, qdot[i] < 0)
            upper = (1 + (q[i] - self.safe_range) / width) ** self.P_distance
            sign = 1.0 if self.lower_factor == "as-printed" else -1.0   # (−ξ ± Δξ)/Δ_i, see the docstring
            lower = (1 + (-q[i] + sign * self.safe_range) / width) ** self.P_distance
            factor = ca.if_else(up, upper, ca.if_else(down, lower, 1))
            total = total + self.weights[i] * rate_term * factor
        return total


# ====================================================================== trajectories
@dataclass(frozen=True)
class NominalTrajectory:
    """Nominal joint motion ξ^N(t), mapped to the Cartesian reference by the forward kinematics.

    kind:
      "simple"   ξ^N = ξ_start + Ampl·t                       (§2.2.3)
      "complex"  ξ^N = ξ_start + 10·Ampl·sin(Ω t)             (§2.2.3, element-wise)
      "sine"     ξ^N = ξ_start + Ampl·sin(Ω t)                (the §3.4 fast / slow motions)
      "stopping" ξ^N = ξ_start + Ampl·(1 − exp(−t/τ))         (§3.4: approaches a fixed pose)
    """

    kind: str
    amplitude: tuple
    omega: tuple | None = None
    q_start: tuple = (0.0,) * 7
    tau: float = 0.3

    def __post_init__(self) -> None:
        if self.kind not in ("simple", "complex", "sine", "stopping"):
            raise ValueError(f"kind: expected simple, complex, sine or stopping, got {self.kind!r}")
        a = np.asarray(self.amplitude, float).reshape(-1)
        q0 = np.asarray(self.q_start, float).reshape(-1)
        if a.size != q0.size or not np.all(np.isfinite(a)) or not np.all(np.isfinite(q0)):
            raise ValueError(f"amplitude/q_start: expected {q0.size} finite values each, got {a.size}")
        if self.kind in ("complex", "sine"):
            if self.omega is None or np.asarray(self.omega, float).size != a.size:
                raise ValueError(f"omega: the {self.kind} trajectory needs {a.size} frequencies Ω [rad/s]")
        if self.kind == "stopping":
            _positive("tau", self.tau)

    def __call__(self, t: float) -> np.ndarray:
        a, q0 = np.asarray(self.amplitude, float), np.asarray(self.q_start, float)
        if self.kind == "simple":
            return q0 + a * t
        if self.kind == "complex":
            return q0 + 10 * a * np.sin(np.asarray(self.omega) * t)
        if self.kind == "sine":
            return q0 + a * np.sin(np.asarray(self.omega) * t)
        return q0 + a * (1 - math.exp(-t / self.tau))

    def rate(self, t: float) -> np.ndarray:
        """ξ̇^N(t)."""
        a = np.asarray(self.amplitude, float)
        if self.kind == "simple":
            return a.copy()
        w = np.asarray(self.omega, float) if self.omega is not None else None
        if self.kind == "complex":
            return 10 * a * w * np.cos(w * t)
        if self.kind == "sine":
            return a * w * np.cos(w * t)
        return a * math.exp(-t / self.tau) / self.tau

    def config(self) -> dict:
        return asdict(self)


# ====================================================================== per-step methods
@dataclass
class StepResult:
    qdot: np.ndarray
    solve_time: float
    iterations: int = 0
    status: str = "ok"
    constraint: float = float("nan")  # G or the twist residual norm
    extra: dict = field(default_factory=dict)


class IKMethod:
    """A per-step IK method as a controller of :func:`workbench.loop.simulate.simulate`:
    ``step(t, measurement)`` solves at the measured joint position (:meth:`solve`) and returns
    ξ̇ with the signals solve_time, solve_iterations, solve_status (text) and, where the method
    has them, constraint (G) and step_size (α2) — see :data:`workbench.loop.signals.SIGNALS`."""

    name = "ik"
    has_constraint = True  # the method reports G of its step

    def reset(self) -> None:
        pass

    def solve(self, q: np.ndarray, t: float) -> StepResult:
        raise NotImplementedError

    def step(self, t: float, measurement) -> tuple[np.ndarray, dict]:
        res = self.solve(measurement.q, t)
        sig = {"solve_time": res.solve_time, "solve_iterations": float(res.iterations), "solve_status": res.status}
        if self.has_constraint:
            sig["constraint"] = res.constraint
        if "a2" in res.extra:
            sig["step_size"] = res.extra["a2"]
        return res.qdot, sig


class _TwistTarget:
    """The per-step target ẋ of the §2.2 methods (see the module docstring)."""

    def __init__(self, chain: SerialChain, trajectory: Callable[[float], np.ndarray], dt: float, target: str,
                 rate: Callable[[float], np.ndarray] | None = None):
        if target not in ("next-pose", "feedforward"):
            raise ValueError(f"target: expected 'next-pose' or 'feedforward', got {target!r}")
        if target == "feedforward" and rate is None:
            raise ValueError("target: 'feedforward' needs the nominal rates ξ̇^N (a NominalTrajectory)")
        self.chain, self.trajectory, self.dt, self.target, self.rate = chain, trajectory, dt, target, rate

    def __call__(self, q: np.ndarray, t: float) -> np.ndarray:
        if self.target == "feedforward":
            qn = self.trajectory(t)
            return self.chain.jacobian(qn) @ self.rate(t)
        r, O = self.chain.pose(q)
        r_goal, O_goal = self.chain.pose(self.trajectory(t + self.dt))
        return twist_to_goal(r, O, r_goal, O_goal, self.dt)


class PseudoinverseIK(IKMethod):
    """Moore–Penrose baseline (2.5): ξ̇ = J⁺ẋ, the minimum-norm joint rates."""

    name = "pseudoinverse"

    def __init__(self, chain: SerialChain, trajectory, dt: float, target: str = "next-pose"):
        self.chain = chain
        self.twist = _TwistTarget(chain, trajectory, dt, target, getattr(trajectory, "rate", None))

    def config(self) -> dict:
        return {"method": self.name, "target": self.twist.target}

    def solve(self, q: np.ndarray, t: float) -> StepResult:
        xdot = self.twist(q, t)
        t0 = time.perf_counter()
        J = self.chain.jacobian(q)
        qdot = np.linalg.pinv(J) @ xdot
        elapsed = time.perf_counter() - t0
        return StepResult(qdot, elapsed, 1, "ok", float(np.sum((J @ qdot - xdot) ** 2)))
