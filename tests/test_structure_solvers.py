"""fatrop and SQP/HPIPM on the stage-ordered constrained NLP; the do-mpc peer.

Each is checked against constrained/IPOPT on the original layout (an independent solver of the
same NLP), with and without control bounds, and for honest failure flags.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from workbench.core.formulations import build_nlp
from workbench.core.solvers import SOLVERS, solve
from workbench.core.solvers import do_mpc as do_mpc_solver
from workbench.core.solvers.stage_order import stage_ordered
from workbench_problems import furuta

from test_riccati_newton import furuta_with_control_cost, instance


def test_stage_layout_permutes_without_changing_the_nlp():
    prob = furuta_with_control_cost(9)
    nlp = build_nlp(prob, "constrained")
    so = stage_ordered(nlp)
    assert so.N == prob.n_controls and so.nx == [0] + [4] * so.N and so.nu == [2] * so.N + [0]
    assert sorted(so.order) == list(range(nlp.n_w)) and sorted(so.rows) == list(range(nlp.n_g))
    w = np.random.default_rng(0).normal(size=nlp.n_w)
    p = instance(prob)
    f0, g0 = ca.Function("a", [nlp.w, nlp.p], [nlp.f, nlp.g])(w, p)
    f1, g1 = ca.Function("b", [so.z, nlp.p], [so.f, so.g])(so.to_z(w), p)
    assert float(f0) == pytest.approx(float(f1), rel=1e-14)
    assert np.allclose(np.asarray(g0).ravel()[so.rows], np.asarray(g1).ravel(), rtol=0, atol=1e-14)
    assert np.array_equal(so.to_w(so.to_z(w)), w)


@pytest.mark.parametrize("solver", ["fatrop", "sqp-hpipm"])
@pytest.mark.parametrize("bounded", [False, True])
def test_reaches_the_ipopt_optimum(solver, bounded):
    free = furuta_with_control_cost(12)
    p = instance(free)
    prob = free
    if bounded:
        limit = 0.6 * float(np.max(np.abs(solve(build_nlp(free, "constrained"), "ipopt", p=p).u)))
        prob = furuta_with_control_cost(12, bounds=(-limit, limit))
    nlp = build_nlp(prob, "constrained")
    ref = solve(nlp, "ipopt", p=p)
    r = solve(nlp, solver, p=p)
    assert ref.success and r.success, r.message
    assert abs(r.cost - ref.cost) <= 1e-6 * abs(ref.cost)
    # fatrop relaxes bounds a little (≈ 7e-8 here; it has no bound_relax_factor option): the
    # violation, bounds included, is within the feasibility tolerance that decides success
    assert r.max_violation <= nlp.feasibility_tol
    if bounded:
        assert np.all(np.abs(r.u) <= limit + nlp.feasibility_tol)
        assert np.any(np.isclose(np.abs(ref.u), limit, atol=1e-6))


def test_fatrop_keeps_a_one_sided_wall():
    """A one-sided state bound (x ≤ 1, below: none) active at the optimum: fatrop's own bound
    relaxation must not let it breach the wall and report a cost below the true optimum. The
    bounds handed over are tightened on the finite side only."""
    from workbench import HorizonProblem, Model, costs
    from workbench.core.solvers.fatrop import BOUND_RELAX, tightened_bounds

    lo, hi = tightened_bounds(np.array([-np.inf, 0.0, -2.0]), np.array([1.0, np.inf, 2.0]))
    assert lo[0] == -np.inf and hi[1] == np.inf
    assert hi[0] == 1.0 - BOUND_RELAX and lo[1] == BOUND_RELAX and (lo[2], hi[2]) == (-2.0 + 2 * BOUND_RELAX, 2.0 - 2 * BOUND_RELAX)
    model = Model.from_state_space("wall", ["x"], ["u"], {"a": (0.1, "leak [1/s]")}, lambda x, u, p: [-p["a"] * x[0] + u[0]])
    prob = HorizonProblem(model, 8, 0.1, lambda x, r: costs.quadratic(x - r, 0.1), lambda u: costs.quadratic(u, 1.0, 1e-2),
                          reference=lambda t: np.array([2.0]), state_bounds=([-np.inf], [1.0]))
    nlp = build_nlp(prob, "constrained")
    p = prob.pack(np.array([0.5]), prob.reference_window(None, 0.0))
    ref, r = solve(nlp, "ipopt", p=p), solve(nlp, "fatrop", p=p)
    assert ref.success and r.success, r.message
    assert np.max(ref.q) == pytest.approx(1.0, abs=1e-9)       # the wall is active
    assert np.max(r.q) <= 1.0 + 1e-12                            # and fatrop stays behind it
    assert r.cost >= ref.cost * (1 - 1e-9)                       # so its cost is not below the optimum
    assert abs(r.cost - ref.cost) <= 1e-8 * ref.cost


@pytest.mark.parametrize("solver", ["fatrop", "sqp-hpipm"])
def test_iteration_limit_is_a_failure(solver):
    prob = furuta_with_control_cost(12)
    nlp = build_nlp(prob, "constrained")
    r = solve(nlp, solver, p=instance(prob), max_iter=1, w0=np.full(nlp.n_w, 0.3))
    assert not r.success


@pytest.mark.parametrize("solver", ["fatrop", "sqp-hpipm"])
def test_needs_the_stage_structure(solver):
    prob = furuta_with_control_cost(6)
    for formulation in ("embedded", "single-constraint"):
        ok, why = SOLVERS.get(solver).applies_to(build_nlp(prob, formulation))
        assert not ok and "stage structure" in why


def test_do_mpc_is_not_applicable_without_do_mpc(monkeypatch):
    monkeypatch.setattr(do_mpc_solver, "do_mpc_available", lambda: False)
    ok, why = SOLVERS.get("do-mpc").applies_to(build_nlp(furuta.build(), "constrained"))
    assert not ok and "not installed" in why


def test_do_mpc_solves_the_same_problem_up_to_its_discretisation():
    pytest.importorskip("do_mpc")
    prob = furuta_with_control_cost(8)
    p = instance(prob)
    nlp = build_nlp(prob, "constrained")
    ref = solve(nlp, "ipopt", p=p)
    r = solve(nlp, "do-mpc", p=p)
    assert r.success, r.message
    assert r.max_violation <= 1e-10  # the workbench's Euler roll-out of do-mpc's controls
    # collocation of ẋ = f instead of Euler: a different but close optimum, never a lower J
    assert ref.cost <= r.cost <= 1.05 * ref.cost
