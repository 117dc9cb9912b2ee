"""§3.4: the receding-horizon IK (§3.4.1 settings, basic and relaxed).

ξ̇(1..HL−1) over the horizon are the variables, ξ(i+1) = ξ(i) + Δt ξ̇(i), cost
Φ = Σ Φ^X + Σ Φ^U on the model function F (3.37); built as a core
:class:`~workbench.core.problem.HorizonProblem` on a first-order kinematic model (ẋ = u) with
the "embedded" formulation, minimised by the thesis' gradient descent with adaptive α2
(×1.2 when ‖∇Φ‖ fell, ÷1.2 when it grew, kept in [1e-6, 1e-4], ≤ 300 steps, stop at
‖∇Φ‖ ≤ 1e-4). Gradients are exact (CasADi AD); the thesis used finite differences δq = 1e-3.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, asdict

import casadi as ca
import numpy as np

from workbench.core import costs
from workbench.core.fastcall import compiler_available
from workbench.core.formulations import build_nlp
from workbench.blocks.kinematics import SerialChain, skew_part_components
from workbench.core.model import Model
from workbench.core.problem import HorizonProblem
from workbench.core.solvers.gradient_newton import derivative_functions
from workbench.loop.ik.base import RELAXED, TABLE_3_6_RHC, IKMethod, StepResult
from workbench.loop.warmstart import fall_back, shift

#: halvings of a step that would raise Φ above Φ(warm start) (see RecedingHorizonIK._descend)
BACKTRACKS = 60

__all__ = ["RHCSettings", "power_in_out", "kinematic_model", "rhc_horizon_problem", "RecedingHorizonIK"]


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
        """q̇ ← q̇ − α2∇Φ; α2 ×1.2 if ‖∇Φ‖ fell, ÷1.2 if it grew, within [a2_min, a2_max].

        Safeguard (not in the thesis): a step is taken only if Φ stays finite and at most Φ of
        the warm start, else it is halved (up to :data:`BACKTRACKS` times; α2 itself is not
        changed). The iterates then stay in the bounded level set {Φ ≤ Φ(warm start)} (Φ^U
        grows without bound in q̇), so a descent whose fixed α2 is too large for the problem's
        curvature — Δt ≫ 1e-3, where Φ^X's curvature grows as (Δt/Δx)² — cannot blow up: it
        ends ``converged``, ``max_iter`` or ``line_search_failed`` at a finite point no worse
        than its start. Where every step of α2 keeps Φ ≤ Φ(warm start) the iterates are the
        thesis' unchanged."""
        s = self.settings
        f, g = self._fg(w, p)
        # copies: the buffered Function reuses its output arrays, and a trial step evaluates it again
        f_start, g = float(np.asarray(f).reshape(-1)[0]), np.array(g, dtype=float).reshape(-1)
        gn = float(np.linalg.norm(g))
        if not (np.isfinite(f_start) and np.isfinite(gn)):
            return w, 0, "non_finite"
        for it in range(int(s.max_steps)):
            if gn <= s.mu:
                return w, it, "converged"
            step = self.a2
            for _ in range(BACKTRACKS + 1):
                trial = w - step * g
                f, g_trial = self._fg(trial, p)
                f, g_trial = float(np.asarray(f).reshape(-1)[0]), np.array(g_trial, dtype=float).reshape(-1)
                gn_new = float(np.linalg.norm(g_trial))
                if np.isfinite(gn_new) and f <= f_start:  # NaN fails the comparison
                    break
                step *= 0.5
            else:
                return w, it, "line_search_failed"
            w, g = trial, g_trial
            self.a2 = min(self.a2 * s.a2_factor, s.a2_max) if gn_new < gn else max(self.a2 / s.a2_factor, s.a2_min)
            gn = gn_new
        return w, int(s.max_steps), "max_iter"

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
