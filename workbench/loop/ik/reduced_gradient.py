"""§2.2: the single-constraint reduced-gradient IK step (Table 2.2 settings).

The joint-limit cost of §2.2.2 under the single constraint G(ξ̇) = Σ_k (J(ξ)ξ̇ − ẋ)_k² = 0
((2.11) squared), solved by the *core*: a parametrised :class:`~workbench.core.problem.StaticProblem`
(θ = [ξ; ẋ]), ``build_nlp(..., "single-constraint")`` and the core "reduced-gradient" solver
(Newton–Raphson (2.12) + Gram–Schmidt reduced gradient (2.13)) with α1 = 0.1, α2 = 1e-4,
μ = 5e-4, ≤ 500 steps. The per-step target ẋ: :class:`workbench.loop.ik.base._TwistTarget`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, asdict

import casadi as ca
import numpy as np

from workbench.blocks.kinematics import SerialChain
from workbench.core.fastcall import compiler_available
from workbench.core.formulations import build_nlp
from workbench.core.problem import StaticProblem
from workbench.core.solvers import prepared
from workbench.loop.ik.base import TABLE_2_2, IKMethod, JointLimitCost, StepResult, _TwistTarget

__all__ = ["ReducedGradientSettings", "reduced_gradient_step_problem", "ReducedGradientIK"]


@dataclass(frozen=True)
class ReducedGradientSettings:
    """Table 2.2: Newton–Raphson α1 (2.12) until G ≤ μ; reduced gradient α2 (2.13) until
    ‖∇̃C‖ ≤ μ; both stopped after ``max_steps``. ``adaptive_step`` (off by default, not in §2.2)
    applies the §3.4 ×1.2/÷1.2 rule to α2 within [a2_min, a2_max]. ``polish`` (default): once the
    reduced gradient meets μ on a point whose defects exceed 1e-6, a least-squares Newton polish
    puts it on the surface (the core solver's honest stop); ``polish=False`` is the thesis' step as
    printed: it ends at G ≤ μ ("it was stopped when a small value of G, i.e. G ≤ μ = 5e-4").
    ``gradients``: "exact" or "finite-difference" with Table 2.2's δx = ``fd_step``."""

    a1: float = TABLE_2_2["a1"]
    a2: float = TABLE_2_2["a2"]
    mu: float = TABLE_2_2["mu"]
    max_steps: int = TABLE_2_2["max_steps"]
    adaptive_step: bool = False
    a2_min: float = 1e-6
    a2_max: float = 1e-4
    jit: bool | None = None  # None: JIT-compile where a C compiler exists (speed only, same numbers)
    polish: bool = True
    gradients: str = "exact"
    fd_step: float = TABLE_2_2["fd_step"]

    def solver_options(self) -> dict:
        jit = compiler_available() if self.jit is None else bool(self.jit)
        return {"a1": self.a1, "a2": self.a2, "eps": self.mu, "gtol": self.mu, "max_iter": int(self.max_steps),
                "max_corrections": int(self.max_steps), "adaptive_step": self.adaptive_step,
                "a2_min": self.a2_min, "a2_max": self.a2_max, "jit": jit, "polish": bool(self.polish),
                "gradients": self.gradients, "fd_step": float(self.fd_step)}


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
    while α2·12·C_i·ξ̇_i²/Δ̇⁴ < 2, i.e. |ξ̇_i| ≲ 0.036 rad/s for C_i = 8, ≲ 0.042 for C_i = 6 and
    ≲ 0.1 for C_i = 1 (Δ̇ = 0.05); faster motions — above ≈ 0.04 rad/s on the heavily weighted
    joints — make the iteration diverge along the null space of J.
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
