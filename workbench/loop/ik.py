"""Differential inverse kinematics of a redundant serial chain, three methods per control step.

* :class:`PseudoinverseIK` — the Moore–Penrose baseline (2.5): min Σ ξ̇² s.t. ẋ = J(ξ)ξ̇.
* :class:`ReducedGradientIK` — §2.2: the joint-limit cost of §2.2.2 under the single constraint
  G(ξ̇) = Σ_k (J(ξ)ξ̇ − ẋ)_k² = 0, solved by the *core*: a parametrised
  :class:`~workbench.core.problem.StaticProblem` (θ = [ξ; ẋ]), ``build_nlp(..., "single-constraint")``
  and the core "reduced-gradient" solver (Newton–Raphson (2.12) + Gram–Schmidt reduced gradient
  (2.13)) with the Table 2.2 settings α1 = 0.1, α2 = 1e-4, μ = 5e-4, ≤ 500 steps.
* :class:`RecedingHorizonIK` — §3.4: ξ̇(1..HL−1) over the horizon are the variables,
  ξ(i+1) = ξ(i) + Δt ξ̇(i), cost Φ = Σ Φ^X + Σ Φ^U on the model function F (3.37); built as a
  core :class:`~workbench.core.problem.HorizonProblem` on a first-order kinematic model (ẋ = u) with
  the "embedded" formulation, minimised by the thesis' gradient descent with adaptive α2
  (×1.2 when ‖∇Φ‖ fell, ÷1.2 when it grew, kept in [1e-6, 1e-4], ≤ 300 steps, stop at
  ‖∇Φ‖ ≤ 1e-4). Gradients are exact (CasADi AD); the thesis used finite differences δq = 1e-3.

Per control step k (t_k = kΔt) every method returns ξ̇(k) and the arm moves by Euler,
ξ(k+1) = ξ(k) + Δt ξ̇(k) — the same update for all, so they can be compared head to head. The
methods are controllers of the one closed-loop driver :func:`workbench.loop.simulate.simulate`
on a :class:`~workbench.blocks.plant.KinematicPlant` (x = ξ, control ξ̇); :class:`TaskSpace`
is its observer, measuring the pose errors and singularity indicators after each step, and
:func:`run_ik` returns that run as the IK log dict the summaries and figures read.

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
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from workbench.core import costs
from workbench.core.formulations import build_nlp
from workbench.blocks.kinematics import SerialChain, orientation_error, skew_part_components, twist_to_goal
from workbench.blocks.plant import KinematicPlant
from workbench.core.model import Model
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.fastcall import compiler_available
from workbench.core.solvers import prepared
from workbench.core.solvers.gradient_newton import derivative_functions
from workbench.loop.log import RunLog
from workbench.loop.warmstart import fall_back, shift

__all__ = ["JointLimitCost", "ReducedGradientSettings", "RHCSettings", "NominalTrajectory",
           "IKMethod", "PseudoinverseIK", "ReducedGradientIK", "RecedingHorizonIK", "TaskSpace", "simulate_ik",
           "ik_log", "run_ik", "TABLE_2_2", "TABLE_3_6_RHC"]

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
    """

    weights: tuple = TABLE_2_2["C"]
    safe_range: float = TABLE_2_2["safe_range"]
    rate_scale: float = TABLE_2_2["rate_scale"]
    P_distance: float = TABLE_2_2["P_distance"]
    P_rate: float = TABLE_2_2["P_rate"]
    limit_width: float | None = None

    def __post_init__(self) -> None:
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
            outward = ca.logic_or(ca.logic_and(q[i] > self.safe_range, qdot[i] > 0),
                                  ca.logic_and(q[i] < -self.safe_range, qdot[i] < 0))
            factor = ca.if_else(outward, (1 + (ca.fabs(q[i]) - self.safe_range) / width) ** self.P_distance, 1)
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


@dataclass(frozen=True)
class ReducedGradientSettings:
    """Table 2.2: Newton–Raphson α1 (2.12) until G ≤ μ; reduced gradient α2 (2.13) until
    ‖∇̃C‖ ≤ μ; both stopped after ``max_steps``. ``adaptive_step`` (off by default, not in §2.2)
    applies the §3.4 ×1.2/÷1.2 rule to α2 within [a2_min, a2_max]."""

    a1: float = TABLE_2_2["a1"]
    a2: float = TABLE_2_2["a2"]
    mu: float = TABLE_2_2["mu"]
    max_steps: int = TABLE_2_2["max_steps"]
    adaptive_step: bool = False
    a2_min: float = 1e-6
    a2_max: float = 1e-4
    jit: bool | None = None  # None: JIT-compile where a C compiler exists (speed only, same numbers)

    def solver_options(self) -> dict:
        jit = compiler_available() if self.jit is None else bool(self.jit)
        return {"a1": self.a1, "a2": self.a2, "eps": self.mu, "gtol": self.mu, "max_iter": int(self.max_steps),
                "max_corrections": int(self.max_steps), "adaptive_step": self.adaptive_step,
                "a2_min": self.a2_min, "a2_max": self.a2_max, "jit": jit}


def reduced_gradient_step_problem(chain: SerialChain, cost: JointLimitCost, q=None, xdot=None) -> StaticProblem:
    """One §2.2 step as a static problem: variables ξ̇, parameters θ = [ξ (n); ẋ (6)];
    minimise C(ξ, ξ̇) (§2.2.2) s.t. J(ξ)ξ̇ − ẋ = 0 (2.11). ``q``/``xdot`` set the default θ."""
    n = chain.n
    q = np.zeros(n) if q is None else chain.check_q(q)
    xdot = np.zeros(6) if xdot is None else np.asarray(xdot, float).reshape(6)
    J_fun = chain.jacobian_function

    def objective(x, th):
        return cost.expression(th[:n], x)

    def constraints(x, th):
        return ca.mtimes(J_fun(th[:n]), x) - th[n:n + 6]

    names = [f"q{i + 1}" for i in range(n)] + [f"xdot{k + 1}" for k in range(6)]
    return StaticProblem(f"{chain.name}-ik-step", [f"qd{i + 1}" for i in range(n)], objective, constraints,
                         x0=np.zeros(n), parameters=dict(zip(names, np.concatenate([q, xdot]))),
                         description="differential IK step, §2.2.2 cost, constraint (2.11)")


class ReducedGradientIK(IKMethod):
    """§2.2: single-constraint reduced gradient through the core (built once, reused per step).

    Warm start: the previous step's ξ̇ (zero at the first step, the arm starts at rest). A step
    whose solver returns non-finite values falls back to the pseudoinverse solution — not to its
    warm start as the horizon methods do (:mod:`workbench.loop.warmstart`): ξ̇ of the last step
    would not realise this step's ẋ — and is logged
    (status ``fallback:<solver status>``); ``max_iter`` (500 steps without meeting μ) is the
    normal, thesis-conform stop and keeps the solution. A result whose constraint measure G
    exceeds ``fallback_factor``·μ (the Newton–Raphson projection lost the surface) also falls back.

    Stability (derived, stated): the fixed step α2 = 1e-4 on the Ṗ = 4 rate term is stable only
    while α2·12·C_i·ξ̇_i²/Δ̇⁴ < 2, i.e. |ξ̇_i| ≲ 0.036 rad/s for C_i = 8 and ≲ 0.1 for C_i = 1
    (Δ̇ = 0.05); faster motions make the iteration diverge along the null space of J.
    """

    name = "reduced-gradient"
    fallback_factor = 100.0

    def __init__(self, chain: SerialChain, trajectory, dt: float, cost: JointLimitCost | None = None,
                 settings: ReducedGradientSettings | None = None, target: str = "next-pose"):
        self.chain, self.cost = chain, cost or JointLimitCost()
        self.settings = settings or ReducedGradientSettings()
        self.twist = _TwistTarget(chain, trajectory, dt, target, getattr(trajectory, "rate", None))
        self.problem = reduced_gradient_step_problem(chain, self.cost)
        self.nlp = build_nlp(self.problem, "single-constraint")
        self.run = prepared(self.nlp, "reduced-gradient", **self.settings.solver_options())
        self.reset()

    def reset(self) -> None:
        self.previous = np.zeros(self.chain.n)

    def config(self) -> dict:
        return {"method": self.name, "formulation": self.nlp.label(), "solver": "reduced-gradient",
                "solver_options": self.settings.solver_options(), "cost": asdict(self.cost),
                "target": self.twist.target}

    def solve(self, q: np.ndarray, t: float) -> StepResult:
        xdot = self.twist(q, t)
        theta = np.concatenate([q, xdot])
        t0 = time.perf_counter()
        res = self.run(self.previous, theta)
        elapsed = time.perf_counter() - t0
        qdot, status = res.x, res.status
        G = float(np.sum((self.chain.jacobian(q) @ qdot - xdot) ** 2)) if np.all(np.isfinite(qdot)) else float("nan")
        ok = bool(np.all(np.isfinite(qdot)) and np.isfinite(G) and G <= self.fallback_factor * self.settings.mu)
        if not ok:  # the pseudoinverse step replaces it (see the class docstring)
            qdot = np.linalg.pinv(self.chain.jacobian(q)) @ xdot
            status = f"fallback:{res.status}"
            G = float(np.sum((self.chain.jacobian(q) @ qdot - xdot) ** 2))
        self.previous = qdot.copy()
        return StepResult(qdot, elapsed, res.iterations, status, G,
                          {"max_violation": res.max_violation, "corrections": res.extra.get("corrections", 0)})


@dataclass(frozen=True)
class RHCSettings:
    """§3.4.1 settings: Δt, HL, Φ^X (Δx, P_X), Φ^U (Δq̇, P_q̇out, P_q̇in) and the adaptive
    gradient descent (μ, ≤ max_steps, α2 ∈ [a2_min, a2_max], factor 1.2)."""

    horizon: int = TABLE_3_6_RHC["horizon"]
    delta_x: float = TABLE_3_6_RHC["delta_x"]
    P_X: float = TABLE_3_6_RHC["P_X"]
    delta_qd: float = TABLE_3_6_RHC["delta_qd"]
    P_qd_out: float = TABLE_3_6_RHC["P_qd_out"]
    P_qd_in: float = TABLE_3_6_RHC["P_qd_in"]
    mu: float = TABLE_3_6_RHC["mu"]
    max_steps: int = TABLE_3_6_RHC["max_steps"]
    a2_min: float = TABLE_3_6_RHC["a2_min"]
    a2_max: float = TABLE_3_6_RHC["a2_max"]
    a2_factor: float = TABLE_3_6_RHC["a2_factor"]
    a2_start: float = TABLE_3_6_RHC["a2_min"]
    orientation: str = "absolute"
    jit: bool | None = None  # None: JIT-compile where a C compiler exists (speed only, same numbers)

    def __post_init__(self) -> None:
        if self.orientation not in ("absolute", "relative"):
            raise ValueError(f"orientation: expected 'absolute' (3.37) or 'relative' (2.14), got {self.orientation!r}")
        if int(self.horizon) < 2:
            raise ValueError(f"horizon: HL must be >= 2, got {self.horizon}")

    @classmethod
    def relaxed(cls, **overrides) -> "RHCSettings":
        """§3.4.1 relaxed setting: Δx = 1e-2, Δq̇ = 0.4 (P_X = 3 kept)."""
        return cls(**{**RELAXED, **overrides})


def power_in_out(z, P_in: float, P_out: float):
    """Σ |z|^P_in where |z| ≤ 1 and |z|^P_out outside (Φ^U of §3.4; Φ^X has P_in = 2)."""
    inside = costs.abs_power(z, P_in, 0.0 if P_in >= 2 else costs.SMOOTHING)
    outside = costs.abs_power(z, P_out, 0.0 if P_out >= 2 else costs.SMOOTHING)
    return ca.sum1(ca.vec(ca.if_else(z * z > 1, outside, inside)))


def kinematic_model(chain: SerialChain) -> Model:
    """First-order model ξ̇ = u: the joint rates are the controls of the §3.4 horizon."""
    return Model.from_state_space(f"{chain.name}_kinematic".replace("-", "_"), [f"q{i + 1}" for i in range(chain.n)],
                                  [f"qd{i + 1}" for i in range(chain.n)], {}, lambda x, u, p: u)


def rhc_horizon_problem(chain: SerialChain, settings: RHCSettings, dt: float) -> HorizonProblem:
    """§3.4 as a core HorizonProblem: x(1) = ξ(1), controls ξ̇(1..HL−1), costed ξ(2..HL).

    Φ^X_j(i) acts on X^N(i) − X^O(i) = F(ξ^N(i)) − F(ξ(i)) (3.37): the reference window passed
    to the problem is the *nominal joint* motion ξ^N, whose image F(ξ^N) is the Cartesian
    reference (the thesis builds X^N that way).

    ``orientation="absolute"`` (default, the thesis) compares the skew parts O^A of the two
    orientations (3.37). Trap (measured, stated): O^A = sin θ·(axis entries) loses sensitivity
    when the tool is rotated by ≈ 90° from the home orientation, so Φ^X stops seeing orientation
    errors there; ``"relative"`` uses the skew part of O^N·Oᵀ (2.14) instead, which is
    sensitive at any orientation."""
    F, pose = chain.model_function, chain.pose_function
    s = settings

    def state_cost(q, q_nominal):
        if s.orientation == "absolute":  # X^N − X^O with X = F(q) of (3.37)
            error = F(q_nominal) - F(q)
        else:  # (2.14): skew part of O^N·Oᵀ, and r^N − r
            r, O = pose(q)
            rn, On = pose(q_nominal)
            M = ca.mtimes(On, O.T)
            error = ca.vertcat(*skew_part_components(M), rn - r)
        return power_in_out(error / s.delta_x, 2.0, s.P_X)

    def control_cost(qdot):
        return power_in_out(qdot / s.delta_qd, s.P_qd_in, s.P_qd_out)

    return HorizonProblem(kinematic_model(chain), s.horizon, dt, state_cost, control_cost,
                          name=f"{chain.name}-rhc-ik-HL{s.horizon}")


class RecedingHorizonIK(IKMethod):
    """§3.4: receding-horizon IK; the next start is ξ(2), the applied rate ξ̇(1).

    Warm start: the previous optimised ξ̇(2..HL−1) shifted by one, the last repeated
    (:func:`~workbench.loop.warmstart.shift`; zeros at the first step: the arm starts at rest).
    A descent that ends non-finite falls back to that warm start (status ``fallback:…``) with α2
    as before the step. α2 is carried from step to step (Fig. 3.31 shows its variation).
    """

    name = "receding-horizon"
    has_constraint = False  # no hard constraint: G is not part of the method

    def __init__(self, chain: SerialChain, trajectory, dt: float = TABLE_3_6_RHC["dt"],
                 settings: RHCSettings | None = None):
        self.chain, self.trajectory, self.dt = chain, trajectory, float(dt)
        self.settings = settings or RHCSettings()
        self.problem = rhc_horizon_problem(chain, self.settings, self.dt)
        self.nlp = build_nlp(self.problem, "embedded")
        jit = compiler_available() if self.settings.jit is None else bool(self.settings.jit)
        _, self._fg, _ = derivative_functions(self.nlp, jit)
        self.M = self.problem.n_controls
        self.reset()

    def reset(self) -> None:
        self.U = np.zeros((self.chain.n, self.M))
        self.a2 = float(self.settings.a2_start)

    def config(self) -> dict:
        return {"method": self.name, "formulation": self.nlp.label(), "solver": "adaptive gradient descent (§3.4)",
                "settings": asdict(self.settings), "dt": self.dt}

    def _descend(self, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, int, str]:
        """q̇ ← q̇ − α2∇Φ; α2 ×1.2 if ‖∇Φ‖ fell, ÷1.2 if it grew, within [a2_min, a2_max]."""
        s = self.settings
        _, g = self._fg(w, p)
        g = np.asarray(g).reshape(-1)
        gn = float(np.linalg.norm(g))
        for it in range(int(s.max_steps)):
            if not np.isfinite(gn):
                return w, it, "non_finite"
            if gn <= s.mu:
                return w, it, "converged"
            w = w - self.a2 * g
            _, g = self._fg(w, p)
            g = np.asarray(g).reshape(-1)
            gn_new = float(np.linalg.norm(g))
            self.a2 = min(self.a2 * s.a2_factor, s.a2_max) if gn_new < gn else max(self.a2 / s.a2_factor, s.a2_min)
            gn = gn_new
        return w, int(s.max_steps), "max_iter" if np.isfinite(gn) else "non_finite"

    def solve(self, q: np.ndarray, t: float) -> StepResult:
        window = self.problem.reference_window(self.trajectory, t)
        p = self.problem.pack(q, window)
        w0 = shift(self.U).reshape(-1, order="F")
        a2_before = self.a2
        t0 = time.perf_counter()
        w, iterations, status = self._descend(w0, p)
        elapsed = time.perf_counter() - t0
        ok = bool(np.all(np.isfinite(w)))
        w = fall_back(ok, w, w0)  # a non-finite descent: the shifted previous solution
        if not ok:
            status, self.a2 = f"fallback:{status}", a2_before
        self.U = w.reshape(self.chain.n, self.M, order="F")
        return StepResult(self.U[:, 0].copy(), elapsed, iterations, status, float("nan"), {"a2": self.a2})


# ====================================================================== closed run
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


def simulate_ik(method, chain: SerialChain, trajectory: Callable[[float], np.ndarray], steps: int, dt: float,
                q_start: Sequence[float] | None = None, progress: bool | str = True) -> RunLog:
    """``steps`` control steps of an IK method along the nominal joint trajectory through the
    one closed-loop driver: the method is the controller of a :class:`KinematicPlant` (start:
    ξ^N(0) or ``q_start``), :class:`TaskSpace` its observer."""
    from workbench.loop.simulate import simulate

    dt = _positive("dt", dt)
    q = chain.check_q(trajectory(0.0) if q_start is None else q_start, "q_start")
    plant = KinematicPlant([f"q{i + 1}" for i in range(chain.n)], dt, q)
    return simulate(plant, method, steps, q, observer=TaskSpace(chain, trajectory), progress=progress,
                    config={"method": getattr(method, "name", "ik")})


def ik_log(log: RunLog, method: str = "ik") -> dict:
    """The IK log dict of a :func:`simulate_ik` run, one entry per step on the time axis after
    the step: t (= t_k + Δt), q (ξ(k+1)), qdot, q_nominal (ξ^N(t_{k+1})), r, r_nominal,
    position_error [m], orientation_error, manipulability, sigma_min, solve_time, iterations,
    status, constraint (NaN where the method has none), a2 (α2; NaN for the §2.2 methods), and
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
    out["method"] = method
    out["dt"] = log.dt
    return out


def run_ik(method, chain: SerialChain, trajectory: Callable[[float], np.ndarray], steps: int, dt: float,
           q_start: Sequence[float] | None = None, progress: bool = True, label: str = "") -> dict:
    """Run ``steps`` control steps of an IK method along the nominal joint trajectory
    (:func:`simulate_ik`) and return its IK log dict (:func:`ik_log`). A non-finite rate or
    state stops the run with ``log["stopped"]`` set and keeps what was logged."""
    import warnings

    name = getattr(method, "name", "ik")
    with warnings.catch_warnings():  # the driver's stop warning: here the stop is reported in log["stopped"]
        warnings.filterwarnings("ignore", message="simulation stopped", category=RuntimeWarning)
        log = simulate_ik(method, chain, trajectory, steps, dt, q_start, (label or name) if progress else False)
    return ik_log(log, name)
