"""The setups built to make the thesis' claims testable: the thesis' minimum seeking (§3.3.1,
Table 3.5), the SCARA threshold nominal (§3.3.2 III), the §2.2.2 lower-limit factor as printed,
the G ≤ μ stop and the limit events of the IK (§2.2.3), the online-PSO deformation (§5.1.2)."""
import casadi as ca
import numpy as np
import pytest

import workbench as wb


def _rosenbrock():
    prob = wb.StaticProblem("rosenbrock", ["x", "y"], lambda x, th: (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2,
                            lambda x, th: [], x0=[-1.2, 1.0])
    return wb.build_nlp(prob, "constrained")


def test_thesis_minimum_seeking_stops_when_alpha_falls_below_alpha_min():
    nlp = _rosenbrock()
    runs = {a: wb.solve(nlp, "gradient-newton", seeking="thesis", step_stop=a, max_iter=1000) for a in (0.1, 0.01)}
    for a, r in runs.items():
        assert r.status == "alpha_min" and r.success, r.message
        assert r.extra["final_alpha"] < a <= r.extra["final_alpha"] * 1.2 + 1e-15   # stopped at the first α below α_min
        np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-8)
        assert r.iterations == r.extra["accepted_steps"] + r.extra["rejected_steps"]
    # a smaller α_min only adds rejected trial steps at the end: the same accepted path
    assert runs[0.01].extra["accepted_steps"] == runs[0.1].extra["accepted_steps"]
    assert runs[0.01].extra["rejected_steps"] > runs[0.1].extra["rejected_steps"]
    budget = wb.solve(nlp, "gradient-newton", seeking="thesis", step_stop=0.01, max_iter=10)
    assert budget.status == "max_iter" and not budget.success
    with pytest.raises(ValueError, match="seeking"):
        wb.solve(nlp, "gradient-newton", seeking="backtracking")
    with pytest.raises(ValueError, match="step_stop < alpha0_seek"):
        wb.solve(nlp, "gradient-newton", seeking="thesis", step_stop=1.5)


def test_finite_difference_derivatives_are_the_thesis_estimate():
    from workbench.core.solvers.gradient_newton import derivative_functions
    nlp = _rosenbrock()
    _, fg, fgh = derivative_functions(nlp, fd_step=1e-6)
    J, g, H = fgh(np.array([-1.2, 1.0]), np.zeros(0))
    np.testing.assert_allclose(g, [-215.6, -88.0], rtol=1e-4)              # ∇J of Rosenbrock at (−1.2, 1)
    np.testing.assert_allclose(H, [[1330.0, 480.0], [480.0, 200.0]], rtol=1e-3)
    np.testing.assert_allclose(H, H.T)
    r = wb.solve(nlp, "gradient-newton", seeking="thesis", step_stop=0.01, max_iter=1000,
                 gradients="finite-difference", fd_step=1e-6)
    assert r.extra["gradients"] == "finite-difference"
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=2e-3)                 # near, not at: an O(δ) estimate


def test_scara_threshold_nominal_needs_between_495_and_500_on_every_joint():
    from workbench_problems.scara import HEAVY, THRESHOLD_PULSES, make_model, threshold_nominal
    model = make_model()
    p = model.parameter_values("heavy")
    q, qd, qdd = (ca.SX.sym(n, 4) for n in ("q", "qd", "qdd"))
    inverse = ca.Function("F", [q, qd, qdd], [model.inverse_dynamics(q, qd, qdd, p)])
    h, ts = 1e-5, np.arange(0.0, 0.4 + 1e-12, 1e-4)
    F = np.array([np.asarray(inverse(threshold_nominal(t), (threshold_nominal(t + h) - threshold_nominal(t - h)) / (2 * h),
                                     (threshold_nominal(t + h) - 2 * threshold_nominal(t) + threshold_nominal(t - h)) / h**2))
                  .ravel() for t in ts])
    peaks = np.abs(F).max(axis=0)
    assert np.all((peaks > 495.0) & (peaks < 500.0)), peaks   # every joint between the two thresholds
    assert THRESHOLD_PULSES["peak"] == 497.5 and HEAVY["g"] == 10.0
    np.testing.assert_allclose(threshold_nominal(0.0), 0.0)      # from rest at the origin (q̇^N(0) = 0 too)
    r = wb.run_experiment("scara-heavy-rhc", nominal="threshold", steps=5, jit="off", progress=False, figures=False)
    assert r.summary["scenario"].endswith("-threshold") and r.summary["finite"]


def test_printed_lower_limit_factor_jumps_at_the_lower_bound_only():
    from workbench.loop.ik import JointLimitCost
    q, qd = ca.SX.sym("q", 7), ca.SX.sym("qd", 7)
    costs = {k: ca.Function("C", [q, qd], [JointLimitCost(lower_factor=k).expression(q, qd)])
             for k in ("symmetric", "as-printed")}
    rate = np.full(7, 0.01)

    def cost(kind, q2, sign):
        qv = np.zeros(7)
        qv[1] = q2
        return float(costs[kind](qv, sign * rate))
    inside = cost("symmetric", 0.79, -1)
    # leaving the range outward at the lower bound: continuous when symmetric, ×3^1.5 on joint 2's term as printed
    assert cost("symmetric", -0.8001, -1) == pytest.approx(inside, rel=1e-3)
    term = 6.0 * (0.01 / 0.05) ** 4           # C_2 |ξ̇/Δ̇|^4
    assert cost("as-printed", -0.8001, -1) - cost("as-printed", -0.79, -1) == pytest.approx(term * (3 ** 1.5 - 1), rel=1e-3)
    # the upper bound is continuous in both readings; turning back costs nothing extra in both
    for kind in costs:
        assert cost(kind, 0.8001, +1) == pytest.approx(cost(kind, 0.79, +1), rel=1e-3)
        assert cost(kind, -0.9, +1) == pytest.approx(cost(kind, 0.0, +1), rel=1e-12)
    with pytest.raises(ValueError, match="lower_factor"):
        JointLimitCost(lower_factor="mirrored")


def test_limit_events_and_the_thesis_stop_of_an_ik_step():
    from workbench.metrics.ik import limit_events
    from workbench.loop.ik import ReducedGradientSettings
    q = np.zeros((6, 2))
    q[:, 0] = [0.7, 0.79, 0.81, 0.85, 0.7, -0.9]
    q[:, 1] = [0.0, -0.5, -0.81, -0.9, -0.79, -0.85]
    assert limit_events(q, np.zeros_like(q), 0.8) == [
        {"step": 3, "joint": 1, "limit": "upper"}, {"step": 3, "joint": 2, "limit": "lower"},
        {"step": 6, "joint": 1, "limit": "lower"}, {"step": 6, "joint": 2, "limit": "lower"}]
    assert ReducedGradientSettings(polish=False).solver_options()["polish"] is False
    r = wb.run_experiment("arm-ik-reduced-gradient", trajectory="complex-limits", stop="thesis", steps=3,
                          baseline=False, jit=False, progress=False, figures=False)
    diag = r.artifacts["diagnostics.json"]["diagnostics"]["reduced-gradient"]
    assert "converged" not in diag["status_counts"] and diag["limit_events"] == []   # G ≤ μ, not |d| ≤ 1e-6
    assert r.config["polish"] is False and r.config["lower_factor"] == "symmetric"


class _Log:
    def __init__(self, t, des, dfm, finite=True):
        self.time, self.finite, self._s = t, finite, {"qdd_desired": des, "qdd_deformed": dfm}

    def __getitem__(self, k):
        return self._s[k]


def test_relative_deformation_after_the_transient():
    from workbench.metrics.identification import relative_deformation
    t = np.linspace(0.0, 4.0, 401)
    des = np.sin(t)[:, None]
    dfm = des * np.where(t < 2.0, 5.0, 1.1)[:, None]            # big before the transient ends, 10 % after it
    assert relative_deformation(_Log(t, des, dfm), 2.0) == pytest.approx(0.1, rel=1e-9)
    assert relative_deformation(_Log(t, des, dfm), 0.0) > 1.0
    assert relative_deformation(_Log(t, des, dfm, finite=False), 2.0) is None
    assert relative_deformation(_Log(t, des * 0, dfm), 2.0) is None
