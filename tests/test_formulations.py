"""The equivalence test every transcription must pass: constrained, single-constraint and
embedded formulations of one horizon problem, each solved to convergence, agree."""
import casadi as ca
import numpy as np
import pytest

import workbench as wb
from workbench import costs
from workbench_problems.furuta import build


def _instance(prob, t0=0.3):
    return prob.pack(prob.start_state(t0), prob.reference_window(None, t0))


@pytest.mark.parametrize("penalty", [0.0, 1000.0])
def test_formulations_agree_on_furuta(penalty):
    prob = build(penalty=penalty)
    p = _instance(prob)
    results = {}
    for form, solver in [("constrained", "ipopt"), ("constrained", "sqp-osqp"), ("embedded", "ipopt"),
                         ("embedded", "gradient-newton"), ("embedded", "sqp-osqp")]:
        r = wb.solve(wb.build_nlp(prob, form), solver, p=p)
        if not (penalty and solver == "sqp-osqp"):
            assert r.success, (form, solver, r.message)
        # With the |F| penalty (P_F = 1, smoothed) the optimum sits in the rounded kink, where
        # sqpmethod's absolute tol_du (1e-8) is unreachable against gradients of ~1e6: it may stop
        # with Search_Direction_Becomes_Too_Small — at the same cost, which is what is asserted.
        assert r.max_violation < 1e-8
        results[(form, solver)] = r
    ref = results[("constrained", "ipopt")]
    for key, r in results.items():
        assert abs(r.cost - ref.cost) <= 1e-6 * max(1.0, abs(ref.cost)), key
        np.testing.assert_allclose(r.q, ref.q, atol=1e-7, err_msg=str(key))
    if penalty:
        # C_F = 1000 over a 5 ms horizon: the optimum applies almost no force and accepts the
        # tracking error instead (why the penalised case is not the default scenario).
        assert ref.cost > 1e-6 and np.max(np.abs(ref.u)) < 1e-6
    else:
        assert ref.cost < 1e-12  # a square system: the unpenalised horizon is tracked exactly


def test_single_constraint_reduced_gradient_reaches_the_same_optimum_on_a_small_horizon():
    """Sequential (K columns) and single (one column) reduced gradient on a pendulum horizon."""
    model = wb.Model.from_inverse_dynamics(
        "pendulum", ["q"], {"m": 1.0, "g": 9.81, "l": 1.0},
        lambda q, qd, qdd, p: [p["m"] * p["l"] ** 2 * qdd[0] + p["m"] * p["g"] * p["l"] * ca.sin(q[0])])
    prob = wb.HorizonProblem(model, 4, 0.05, lambda q, qr: costs.quadratic(qr - q, 0.1),
                             lambda u: costs.quadratic(u, 10.0), reference=lambda t: [0.5 * np.sin(t)])
    p = prob.pack(prob.start_state(), prob.reference_window(None, 0.0))
    ref = wb.solve(wb.build_nlp(prob, "constrained"), "ipopt", p=p)
    opts = dict(a1=1.0, a2=1e-3, eps=1e-12, gtol=1e-7, adaptive_step=True, a2_min=1e-6, a2_max=1e-1, max_iter=5000)
    seq = wb.solve(wb.build_nlp(prob, "constrained"), "reduced-gradient", p=p, **opts)
    assert seq.success and seq.extra["mode"] == "sequential"
    assert seq.cost == pytest.approx(ref.cost, rel=1e-6)
    assert seq.max_violation < 1e-10
    single = wb.solve(wb.build_nlp(prob, "single-constraint"), "reduced-gradient", p=p,
                      **{**opts, "eps": 1e-20, "gtol": 1e-5})
    assert single.extra["mode"] == "single"
    # G = Σ g² only reaches |G| ≤ eps: the true violation is about sqrt(eps), and reported as such.
    # (With eps = 1e-14, |g| ≈ 1e-7 and the infeasibility noise in f stalls the descent 24 % above
    # the optimum — the documented trap; eps = 1e-20 is needed on this problem.)
    assert 1e-12 < single.max_violation < 1e-9
    assert single.cost == pytest.approx(ref.cost, rel=1e-3)


def test_embedded_trajectories_are_the_euler_rollout_of_the_model():
    prob = build()
    p = _instance(prob)
    nlp = wb.build_nlp(prob, "embedded")
    U = np.random.default_rng(0).normal(scale=0.05, size=(2, prob.n_controls))
    q, qd, u = (np.asarray(v) for v in nlp.decode(U.reshape(-1, order="F"), p))
    model, pv = prob.model, prob.default_parameters
    x = prob.start_state(0.3)
    for i in range(prob.n_controls):
        np.testing.assert_allclose(q[:, i], x[:2], atol=1e-14)
        x = x + prob.dt * np.asarray(model.xdot(x, U[:, i], pv)).ravel()
    np.testing.assert_allclose(q[:, -2], x[:2], atol=1e-14)
    np.testing.assert_allclose(q[:, -1], x[:2] + prob.dt * x[2:], atol=1e-14)


def test_control_bounds_are_respected_and_agree():
    prob = build(penalty=0.0)
    prob = wb.HorizonProblem(prob.model, prob.horizon, prob.dt, prob.state_cost, variant="heavy",
                             control_bounds=(-5e-4, 5e-4), reference=prob.reference)
    p = _instance(prob, t0=0.0)
    # J* ≈ 1.5e-9 is below IPOPT's default absolute tol (1e-10 on its scaled NLP), where it stops
    # 6 % above the optimum: its tolerance is set below the optimum's size, so the runs can agree
    a = wb.solve(wb.build_nlp(prob, "constrained"), "ipopt", p=p, tol=1e-16)
    b = wb.solve(wb.build_nlp(prob, "embedded"), "ipopt", p=p, tol=1e-16)
    assert a.success and b.success
    assert np.max(np.abs(a.u)) <= 5e-4 + 1e-8 and np.max(np.abs(b.u)) <= 5e-4 + 1e-8
    assert a.cost > 1e-12  # the bounds bind: without them this instance is tracked exactly (J ≈ 1e-28)
    assert a.cost == pytest.approx(b.cost, rel=1e-8)
    # the Newton family projects onto the box: the same optimum, bounds exact
    c = wb.solve(wb.build_nlp(prob, "embedded"), "gradient-newton", p=p)
    assert c.success and np.max(np.abs(c.u)) <= 5e-4
    assert c.cost == pytest.approx(a.cost, rel=1e-6)


def test_first_order_model_goes_through_all_formulations():
    model = wb.Model.from_state_space("tank", ["h"], ["u"], {"a": 0.5},
                                      lambda x, u, p: [-p["a"] * ca.sqrt(x[0] ** 2 + 1) + u[0]])
    prob = wb.HorizonProblem(model, 5, 0.1, lambda q, qr: costs.quadratic(qr - q), lambda u: costs.quadratic(u, 10.0),
                             reference=lambda t: [1.0 + t])
    p = prob.pack([1.0], prob.reference_window(None, 0.0))
    costs_ = [wb.solve(wb.build_nlp(prob, f), s, p=p).cost for f, s in
              [("constrained", "ipopt"), ("embedded", "gradient-newton"), ("embedded", "ipopt")]]
    assert max(costs_) - min(costs_) < 1e-9 * max(1, abs(costs_[0]))


def test_failing_solver_returns_success_false_with_a_message():
    from workbench_problems.toy import build as toy
    r = wb.solve(wb.build_nlp(toy(), "constrained"), "ipopt", max_iter=1)
    assert not r.success and "Maximum_Iterations" in r.message
    prob = build(penalty=1000.0)
    p = _instance(prob)
    g = wb.solve(wb.build_nlp(prob, "embedded"), "gradient-newton", p=p, max_iter=1, w0=np.full(8, 0.1))
    assert not g.success and "not converged" in g.message
    d = wb.solve(wb.build_nlp(prob, "embedded"), "gradient-descent", p=p, max_iter=5, w0=np.full(8, 0.1))
    assert not d.success and d.iterations == 5


def test_step_stop_is_the_thesis_stopping_limit_in_minimum_seeking():
    """Table 3.5's α_min read as the smallest accepted damped Newton step (after the transition):
    a larger limit stops earlier, at a less precise minimum (§3.3.2 II), and says so."""
    prob = build(penalty=1000.0)
    p = _instance(prob)
    nlp = wb.build_nlp(prob, "embedded")
    full = wb.solve(nlp, "gradient-newton", p=p, w0=np.full(8, 0.1))
    early = wb.solve(nlp, "gradient-newton", p=p, w0=np.full(8, 0.1), step_stop=0.1)
    assert full.status == "converged"
    assert early.status == "step_limit" and early.success and "step_stop" in early.message
    assert early.iterations < full.iterations and early.cost > full.cost
