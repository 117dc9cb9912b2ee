"""The deliberate breakages of :mod:`run_mutations`: each names a file, a text that must occur
there exactly once, its broken replacement, the tests that must catch it and why it matters."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Mutation", "MUTATIONS"]


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str
    find: str
    replace: str
    tests: tuple[str, ...]
    why: str


MUTATIONS: list[Mutation] = [
    Mutation("fatrop-one-sided-bounds", "workbench/core/solvers/fatrop.py",
             "room = hi - lo > 2 * BOUND_RELAX * scale",
             "room = hi - lo > 2 * BOUND_RELAX * np.maximum(1.0, np.maximum(np.abs(lo), np.abs(hi)))",
             ("tests/test_structure_solvers.py",),
             "fatrop's bound relaxation breaches a one-sided wall and reports a cost below the optimum"),
    Mutation("ukf-process-noise-sigma", "workbench/blocks/filters/ukf.py",
             "var=float(self.sigma_a) ** 2)", "var=float(self.sigma_a))",
             ("tests/test_noise.py",),
             "the standard UKF's process noise takes σ_a as the variance instead of σ_a²"),
    Mutation("riccati-full-step", "workbench/core/solvers/riccati_whole_solve.py",
             "        wN, JN, newton_ok, XN = trial(ca.fmax(1 - pd, stop), w, dN, J0, g, pz, Xz, FF, KK)\n",
             "        wN = project(w + dN); JN, XN = f_JX(wN, pz); newton_ok = ca.MX(1)\n",
             ("tests/test_riccati_newton.py",),
             "riccati-newton without its line search (always the full Newton step)"),
    Mutation("gap-forward-ignores-gaps", "workbench/core/solvers/riccati_gaps.py",
             "@ dx + ca.reshape(Bv, nx, nu) @ du + dk, du]", "@ dx + ca.reshape(Bv, nx, nu) @ du + 0 * dk, du]",
             ("tests/test_riccati_gaps.py",),
             "the gap-tolerant step's forward sweep drops the gaps d_k (the LQ model of a feasible trajectory)"),
    Mutation("gap-filter-accepts-all", "workbench/core/solvers/riccati_gaps.py",
             "    if not all(Jt < Ji - GAMMA * thi or tht < (1 - GAMMA) * thi for Ji, thi in filt):\n",
             "    return True\n    if not all(Jt < Ji - GAMMA * thi or tht < (1 - GAMMA) * thi for Ji, thi in filt):\n",
             ("tests/test_riccati_gaps.py",),
             "the gap-tolerant phase takes any finite trial (no filter: the first step of a fallen roll-out)"),
    # ---- the lead's own list: core, loop, blocks, experiments, metrics
    Mutation("gap-reference-any-success", "workbench/metrics/comparison.py",
             'strict = ok & (records["max_violation"] <= STRICT_VIOLATION)', "strict = ok",
             ("tests/test_comparison_solutions.py",),
             "a success a hair outside the constraints becomes everyone's gap reference"),
    Mutation("sweep-gaps-over-infeasible", "workbench/metrics/comparison.py",
             'feasible = (records["max_violation"] <= tol) & np.isfinite(records["cost"])',
             'feasible = np.isfinite(records["cost"])',
             ("tests/test_metrics.py",),
             "a sweep's cost gaps taken against a cheaper infeasible solve"),
    Mutation("success-without-feasibility", "workbench/core/solvers/base.py",
             "success=bool(success) and math.isfinite(cost) and w_finite and feasible,",
             "success=bool(success) and math.isfinite(cost) and w_finite,",
             ("tests/test_constraints.py",),
             "a solver's own stopping test alone counts as success, feasible or not"),
    Mutation("euler-half-step", "workbench/core/model.py",
             "return x + dt * self._xdot(x, u, p)", "return x + 0.5 * dt * self._xdot(x, u, p)",
             ("tests/test_model.py",),
             "the Euler step of the model (the grid every formulation shares) takes half a step"),
    Mutation("terminal-point-not-advanced", "workbench/core/horizon_terms.py",
             "return (q + problem.dt * qd, qd) if problem.order == 2 else (q, qd)", "return (q, qd)",
             ("tests/test_general_ocp.py",),
             "the last position q(HL) = q(M+1) + Δt q̇(M+1) is taken as q(M+1)"),
    Mutation("warm-start-shifted-backwards", "workbench/loop/warmstart.py",
             "return np.concatenate([U[:, 1:], U[:, -1:]], axis=1)",
             "return np.concatenate([U[:, :1], U[:, :-1]], axis=1)",
             ("tests/test_closed_loop.py",),
             "the receding horizon's warm start shifts the controls the wrong way"),
    Mutation("rfpt-sign", "workbench/blocks/control/fpi.py",
             "(1.0 + self.B_c * self.sigma(self.A_c * (response - desired)))",
             "(1.0 - self.B_c * self.sigma(self.A_c * (response - desired)))",
             ("tests/test_control.py",),
             "RFPT's deformation with the wrong sign of B_c (a repelling fixed point)"),
    Mutation("abstract-rotation-unmoderated", "workbench/blocks/control/fpi.py",
             "return self.qdd_max * np.tanh(transformed[:-1] / self.qdd_max)", "return transformed[:-1]",
             ("tests/test_control.py",),
             "the abstract rotation's output without its q̈_max·tanh moderation"),
    Mutation("anti-windup-weight", "workbench/blocks/control/saturation.py",
             "self.weight = 1.0 - self.sigma(np.abs(np.asarray(Q_lim, float)) / self.Q_max)",
             "self.weight = self.sigma(np.abs(np.asarray(Q_lim, float)) / self.Q_max)",
             ("tests/test_control.py",),
             "anti-windup step 5 weights the adaptation up, not down, near saturation"),
    Mutation("lowpass-coefficient", "workbench/blocks/filters/lowpass.py",
             "[-L**3, -3 * L**2, -3 * L]", "[-L**3, -3 * L**2, -2 * L]",
             ("tests/test_noise.py",),
             "the third-order low pass (Λ + d/dt)³ with a wrong coefficient"),
    Mutation("affine-window-unweighted", "workbench/blocks/filters/affine.py",
             "smoothed = self._weights[k] @ buf[self.n - k:]", "smoothed = buf[self.n - k:].mean(axis=0)",
             ("tests/test_noise.py",),
             "the affine moving window replaced by a plain moving average (a lag at every slope)"),
    Mutation("pso-no-global-pull", "workbench/blocks/identification/pso.py",
             "self.c3 * r3 * (self.best_global - P)", "self.c3 * r3 * (self.best_local - P)",
             ("tests/test_identification.py",),
             "the swarm never pulled toward its global best (5.2)"),
    Mutation("al-multiplier-sign", "workbench/core/solvers/bounded.py",
             "lam = np.maximum(0.0, lam + rho * hv)", "lam = np.maximum(0.0, lam - rho * hv)",
             ("tests/test_constraints.py",),
             "the augmented-Lagrangian multiplier update moves the wrong way"),
    Mutation("margin-rule", "workbench/metrics/margin.py",
             "MARGIN = 1.05", "MARGIN = 1.5",
             ("tests/test_verdicts.py",),
             "a 50 % difference is called a tie (the 5 % rule of every verdict)"),
    Mutation("instances-not-shared", "workbench/experiments/compare/comparison.py",
             "            for k, p in enumerate(ps):\n",
             "            for k, p in enumerate(ps if r is runners[0] else ps[1:] + ps[:1]):\n",
             ("tests/test_compare.py",),
             "methods after the first solve the instances in another order (the same step indices)"),
]
