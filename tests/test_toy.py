"""Toy problem (2.4), Table 2.1: every applicable method reaches the same local optimum."""
import numpy as np
import pytest
from scipy.optimize import minimize

import workbench as wb
from workbench_problems.toy import RG, build


def independent_optimum():
    """SciPy SLSQP from the same start, as an independent check of IPOPT's f*."""
    R = 5.0
    f = lambda x: (0.2 * R - x[0]) ** 2 + 2 * (0.3 * R - x[1]) ** 4 + 3 * (0.4 * R - x[2]) ** 6  # noqa: E731
    cons = [{"type": "eq", "fun": lambda x: x @ x - R**2},
            {"type": "eq", "fun": lambda x: (x[0] - 0.5 * R) ** 2 + x[1] ** 2 + x[2] ** 2 - R**2}]
    res = minimize(f, [1.0, 1.5, 2.0], constraints=cons, method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    return res.fun, res.x


def test_ipopt_and_sqp_reach_the_independent_optimum():
    prob = build()
    f_star, x_star = independent_optimum()
    for solver in ("ipopt", "sqp-osqp"):
        r = wb.solve(wb.build_nlp(prob, "constrained"), solver)
        assert r.success, r.message
        assert r.cost == pytest.approx(f_star, rel=1e-8)
        np.testing.assert_allclose(r.x, x_star, atol=1e-6)
        assert r.max_violation < 1e-8


@pytest.mark.parametrize("formulation,options", [("constrained", {}), ("single-constraint", {}),
                                                  ("single-constraint", {"beta": 1.1})])
def test_reduced_gradient_with_table_2_1_preset_is_honest(formulation, options):
    prob = build()
    f_star, _ = independent_optimum()
    nlp = wb.build_nlp(prob, formulation, **options)
    r = wb.solve(nlp, "reduced-gradient", preset="table-2.1")
    assert r.extra["preset"].startswith("table-2.1")
    # Newton–Raphson from the unconstrained minimum raises f from 0 to ≈ 137 (thesis: ≈ 140) …
    assert 120 < r.extra["cost_after_projection"] < 160
    # … the reduced gradient then brings it near the constrained optimum (thesis: ≈ 50), within
    # what the stopping tolerance eps = 1e-2 on the constraint measure allows.
    assert r.cost == pytest.approx(f_star, rel=0.02)
    # The reported violation is the true max |g_k|, recomputed here independently.
    x = r.x
    g = [x @ x - 25.0, (x[0] - 2.5) ** 2 + x[1] ** 2 + x[2] ** 2 - 25.0]
    assert r.max_violation == pytest.approx(max(abs(v) for v in g), rel=1e-9)
    assert r.max_violation > 1e-4  # it stops at |G| <= eps, not at feasibility (the documented trap) …
    assert not r.success and r.status == "infeasible_stop"  # … so it does not report success (converged and feasible)


@pytest.mark.parametrize("formulation,options", [("constrained", {}), ("single-constraint", {}),
                                                  ("single-constraint", {"beta": 1.1})])
def test_reduced_gradient_terminates_on_the_true_kkt_test(formulation, options):
    prob = build()
    f_star, _ = independent_optimum()
    r = wb.solve(wb.build_nlp(prob, formulation, **options), "reduced-gradient", **RG)
    assert r.success, r.message
    assert r.max_violation <= 1e-6 and r.extra["true_reduced_gradient_norm"] <= 1e-6
    assert r.cost == pytest.approx(f_star, rel=1e-6)


def test_gram_schmidt_column_is_the_projected_gradient():
    from workbench.core.solvers.reduced_gradient import gram_schmidt_reduce
    rng = np.random.default_rng(0)
    A = rng.normal(size=(6, 3))
    b = rng.normal(size=6)
    r = gram_schmidt_reduce(A, b)
    P = np.eye(6) - A @ np.linalg.pinv(A)
    np.testing.assert_allclose(r, P @ b, atol=1e-12)
    np.testing.assert_allclose(A.T @ r, 0, atol=1e-12)
    # a dependent column is skipped instead of blowing up
    r2 = gram_schmidt_reduce(np.column_stack([A, A[:, 0] * 2]), b)
    np.testing.assert_allclose(r2, r, atol=1e-12)


def test_toy_gram_schmidt_experiment_writes_its_summary(tmp_path):
    import json

    import workbench as wb
    out = wb.run_experiment("toy-gram-schmidt", rounds=1, figures=False, out=tmp_path).summary
    assert set(out["variants"]) == {"sequential", "single", "single-beta-1.1"}
    for v in out["variants"].values():
        assert 120 < v["cost_after_projection"] < 160 and abs(v["cost_gap_to_ipopt"]) < 0.02
        assert v["time_per_iteration_ratio_to_sequential"] > 0
        assert v["corrections_per_iteration"] >= 0 and v["correction_time_per_iteration_s"] >= 0
    fd = wb.run_experiment("toy-gram-schmidt", rounds=1, figures=False, gradients="finite-difference").summary
    assert fd["gradients"] == "finite-difference" and out["gradients"] == "exact"
    assert all(v["gradients"] == "finite-difference" for v in fd["variants"].values())
    assert json.loads((tmp_path / "summary.json").read_text())["experiment"] == "toy-gram-schmidt"
    with pytest.raises(ValueError, match="rounds: must be ≥ 1"):
        wb.run_experiment("toy-gram-schmidt", rounds=0)


def test_forward_difference_gradients_are_the_thesis_estimate():
    import casadi as ca
    from workbench.core.solvers.finite_difference import forward_difference
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 1)
    fn = ca.Function("f", [x, p], [p * x[0] ** 3 + x[1] * x[2]])
    value, jac = forward_difference(fn, 3, 1e-3)([1.0, 2.0, 3.0], 2.0)
    # (f(x + δe_i) − f(x))/δ: exact for the bilinear part, 6x²·… + O(δ) for the cubic
    np.testing.assert_allclose(np.asarray(jac).ravel(), [2 * (3 + 3e-3 + 1e-6), 3.0, 2.0], rtol=1e-9)
    assert float(value) == pytest.approx(8.0)


@pytest.mark.parametrize("formulation,options", [("constrained", {}), ("single-constraint", {"beta": 1.1})])
def test_reduced_gradient_with_finite_differences_records_its_corrections(formulation, options):
    prob = build()
    exact = wb.solve(wb.build_nlp(prob, formulation, **options), "reduced-gradient", preset="table-2.1")
    fd = wb.solve(wb.build_nlp(prob, formulation, **options), "reduced-gradient", preset="table-2.1",
                  gradients="finite-difference", fd_step=1e-3)
    assert fd.extra["gradients"] == "finite-difference" and exact.extra["gradients"] == "exact"
    for r in (exact, fd):
        h = r.history
        assert len(h["correction_time"]) == len(h["corrections"]) > 0
        assert all(t >= 0 for t in h["correction_time"]) and sum(h["corrections"]) == r.extra["corrections"]
        assert 120 < r.extra["cost_after_projection"] < 160
    # the estimate is O(δx) off the exact gradient: the same optimum to the tolerance ε allows, not the same path
    assert fd.cost == pytest.approx(exact.cost, rel=0.02)
    assert fd.extra["cost_after_projection"] != exact.extra["cost_after_projection"]
    with pytest.raises(ValueError, match="gradients"):
        wb.solve(wb.build_nlp(prob, formulation, **options), "reduced-gradient", gradients="central")
    with pytest.raises(ValueError, match="fd_step"):
        wb.solve(wb.build_nlp(prob, formulation, **options), "reduced-gradient", fd_step=0.0)
