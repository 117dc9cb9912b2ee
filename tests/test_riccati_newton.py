"""riccati-newton: the exact Newton step by a Riccati recursion over the stages.

Checked against independent solutions: constrained/IPOPT (multiple shooting, Lagrange
multipliers) and newton-compiled (the dense Hessian). Runs in CasADi's virtual machine
(jit=False): the same Function the solver compiles, without gcc in the test suite.
"""
from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

from workbench.core import costs
from workbench.core.formulations import build_nlp
from workbench.core.problem import HorizonProblem
from workbench.core.solvers import solve
from workbench.core.solvers.riccati_newton import whole_solve_function
from workbench.core.stagewise import stage_functions
from workbench.core.model import Model
from workbench_problems import furuta


def furuta_with_control_cost(HL: int, bounds=None, control_points: str = "all", **extra) -> HorizonProblem:
    """Furuta (3.28) on the heavy model with a smooth force penalty, so the optimum has J* > 0
    (with C_F = 0 the fully actuated pendulum tracks exactly and J* = 0 at every HL)."""
    c = furuta.COST_3_3_1
    return HorizonProblem(furuta.make_model(), HL, 1e-3,
                          lambda q, r: costs.quadratic_inside_power_outside(r - q, c["delta_q"], c["P_q"], c["C_q"]),
                          lambda u: 1e-3 * ca.sumsqr(u), variant="heavy", control_points=control_points,
                          control_bounds=bounds, reference=furuta.nominal, **extra)


def first_order(HL: int, control_points: str = "all") -> HorizonProblem:
    """Van der Pol ẋ = f(x, u), a first-order model (costed points x(2..HL))."""
    model = Model.from_state_space("vdp", ["x1", "x2"], ["u"], {"mu": 1.0},
                                   lambda x, u, p: [x[1], p["mu"] * (1 - x[0] ** 2) * x[1] - x[0] + u[0]])
    return HorizonProblem(model, HL, 1e-2, lambda q, r: ca.sumsqr(r - q), lambda u: 1e-2 * ca.sumsqr(u),
                          control_points=control_points, reference=lambda t: [np.sin(t), np.cos(t)])


def instance(prob: HorizonProblem, t0: float = 0.1, offset: float = 1e-3) -> np.ndarray:
    """An instance off the reference (x(1) displaced), so the optimum is not trivial."""
    x1 = prob.start_state(t0)
    x1[: prob.model.nq] += offset
    return prob.pack(x1, prob.reference_window(None, t0))


@pytest.mark.parametrize("make, HL, points", [(furuta_with_control_cost, 9, "all"),
                                              (furuta_with_control_cost, 7, "paired"),
                                              (first_order, 8, "all"), (first_order, 5, "paired"),
                                              (lambda HL, control_points: furuta_with_control_cost(
                                                  HL, control_points=control_points,
                                                  terminal_cost=lambda q, qd, r: 10 * ca.sumsqr(q - r) + ca.sumsqr(qd)),
                                               9, "all")])
def test_stage_sum_equals_the_formulation_objective(make, HL, points):
    prob = make(HL, control_points=points)
    nlp = build_nlp(prob, "embedded")
    st = stage_functions(prob)
    rng = np.random.default_rng(0)
    p = instance(prob)
    U = rng.normal(size=(prob.model.nu, prob.n_controls)) * 0.05
    J_nlp = float(ca.Function("J", [nlp.w, nlp.p], [nlp.f])(U.ravel(order="F"), p))
    assert stage_sum(st, U, p) == pytest.approx(J_nlp, rel=1e-12, abs=1e-300)


def stage_sum(st, U, p) -> float:
    """Σ_k L_k(s_k, u_k) + T(s_M) by the stage functions alone (U in the stages' scaled units)."""
    M = U.shape[1]
    s, J = np.asarray(st.initial(p)).ravel(), 0.0
    QR, pm = np.asarray(st.references(p)), np.asarray(st.model_parameters(p)).ravel()
    for k in range(M):
        J += float(st.stage_cost(s, U[:, k], np.concatenate([QR[:, k], QR[:, k + 1]]), pm, st.a[k], st.b[k]))
        s = np.asarray(st.dynamics(s, U[:, k], pm)).ravel()
    return J + float(st.terminal_cost(s, QR[:, M:M + st.order], pm, st.a_terminal))


@pytest.mark.parametrize("HL", [6, 15, 40])
def test_reaches_the_constrained_ipopt_optimum(HL):
    prob = furuta_with_control_cost(HL)
    p = instance(prob)
    r = solve(build_nlp(prob, "embedded"), "riccati-newton", p=p, jit=False)
    ref = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    assert r.success and ref.success, (r.message, ref.message)
    assert ref.cost > 1e-6  # not the trivial J* = 0
    assert abs(r.cost - ref.cost) <= 1e-6 * abs(ref.cost)
    assert np.max(np.abs(r.u - ref.u)) <= 1e-5 * max(1.0, np.max(np.abs(ref.u)))
    assert r.q.shape == ref.q.shape and np.allclose(r.q, ref.q, atol=1e-8)


def test_same_iterates_as_the_dense_newton():
    prob = furuta_with_control_cost(8)
    nlp = build_nlp(prob, "embedded")
    p = instance(prob)
    w0 = np.random.default_rng(1).normal(size=nlp.n_w) * 0.01
    r = solve(nlp, "riccati-newton", w0=w0, p=p, jit=False)
    d = solve(nlp, "newton-compiled", w0=w0, p=p, jit=False)
    assert r.success and d.success
    assert r.iterations == d.iterations
    assert np.max(np.abs(r.w - d.w)) <= 1e-9 * max(1.0, np.max(np.abs(d.w)))


def test_function_size_does_not_grow_with_the_horizon():
    """Build time independent of HL: the whole-solve Function has the same graph at HL = 12 and
    HL = 1002 (the stages are mapaccum sweeps), and its C instructions grow only with the number
    of decimal digits of M (CasADi's mapaccum chains base-10 blocks: 10, 100, 1000 stages), here
    < 6× for a 100× longer horizon — an unrolled roll-out would grow 100×, its Hessian 10⁴×."""
    sizes, code = [], []
    for HL in (12, 1002):
        nlp = build_nlp(furuta_with_control_cost(HL), "embedded")
        fn = whole_solve_function(nlp, max_iter=4, backtracks=4)
        sizes.append(fn.n_nodes())
        cg = ca.CodeGenerator("size_check", {"with_header": False})
        cg.add(fn)
        src = re.sub(r"/\*.*?\*/", "", cg.dump(), flags=re.S)  # comments
        code.append(re.sub(r"static const casadi_(int|real) \w+\[\d+\] = \{.*?\};", "", src, flags=re.S))  # data
    assert sizes[0] == sizes[1]
    assert len(code[1]) < 6 * len(code[0])


def test_control_bounds_by_projection_reach_the_bounded_optimum():
    free = furuta_with_control_cost(12)
    p = instance(free)
    u_free = solve(build_nlp(free, "constrained"), "ipopt", p=p).u
    limit = 0.6 * float(np.max(np.abs(u_free)))
    prob = furuta_with_control_cost(12, bounds=(-limit, limit))
    r = solve(build_nlp(prob, "embedded"), "riccati-newton", p=p, jit=False)
    ref = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    assert ref.success and r.success, r.message
    assert np.sum(np.isclose(np.abs(ref.u), limit, atol=1e-6)) >= 1  # some bounds are active
    assert np.all(np.abs(r.u) <= limit + 1e-12)
    assert abs(r.cost - ref.cost) <= 1e-6 * abs(ref.cost)


def test_the_line_search_carries_it_from_far_away_like_the_dense_newton():
    """The penalised scenario (C_F = 1000, the smoothed |F| kink) from w0 = 0.1 N·m everywhere: far
    from the optimum the full Newton step overshoots (without the Armijo search it diverges); with
    it riccati-newton takes the same iterates as the dense Newton to IPOPT's optimum."""
    prob = furuta.build(penalty=furuta.COST_3_3_1["C_F"])
    nlp = build_nlp(prob, "embedded")
    p = prob.pack(prob.start_state(0.1), prob.reference_window(None, 0.1))
    w0 = np.full(nlp.n_w, 0.1)
    r = solve(nlp, "riccati-newton", w0=w0, p=p, jit=False, max_iter=60)
    d = solve(nlp, "newton-compiled", w0=w0, p=p, jit=False, max_iter=60)
    ref = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    assert r.success and d.success and ref.success, (r.message, d.message)
    assert r.iterations == d.iterations > 5  # a real globalisation path, not a two-step finish
    assert np.max(np.abs(r.w - d.w)) <= 1e-9
    assert abs(r.cost - ref.cost) <= 1e-6 * abs(ref.cost)


def test_not_converged_is_reported_as_failure():
    prob = furuta_with_control_cost(10)
    nlp = build_nlp(prob, "embedded")
    r = solve(nlp, "riccati-newton", w0=np.full(nlp.n_w, 0.5), p=instance(prob), jit=False, max_iter=1)
    assert not r.success and r.status in ("max_iter", "stalled")


def test_bad_options_and_formulations_raise():
    prob = furuta_with_control_cost(6)
    with pytest.raises(ValueError, match="eps_active"):
        solve(build_nlp(prob, "embedded"), "riccati-newton", p=instance(prob), eps_active=-1.0)
    with pytest.raises(ValueError, match="embedded"):
        solve(build_nlp(prob, "constrained"), "riccati-newton", p=instance(prob))


@pytest.mark.parametrize("kind", ["path", "state-bounds"])
def test_path_constraints_and_state_bounds_by_the_staged_augmented_lagrangian(kind):
    """An active path constraint c(x(k+1), u(k)) ≤ 0, or an active state bound, of the embedded
    NLP (its inequality rows h): the same optimum as constrained/IPOPT, feasible to 1e-6."""
    free = furuta_with_control_cost(10)
    p = instance(free)
    ref_free = solve(build_nlp(free, "constrained"), "ipopt", p=p)
    qd1 = ref_free.qd[0, 1:]  # q̇1 along the unconstrained optimum
    cap = float(np.min(qd1) + 0.5 * (np.max(qd1) - np.min(qd1)))  # cuts through it
    if kind == "path":
        prob = furuta_with_control_cost(10, path_constraints=lambda q, qd, u, pd: [qd[0] - cap])
    else:
        prob = furuta_with_control_cost(10, state_bounds=([-np.inf] * 4, [np.inf, np.inf, cap, np.inf]))
    emb = build_nlp(prob, "embedded")
    assert emb.n_h > 0
    r = solve(emb, "riccati-newton", p=p, jit=False)
    ref = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    assert ref.success and r.success, r.message
    assert ref.cost > ref_free.cost * (1 + 1e-6)  # the constraint is active
    assert r.max_violation <= 1e-6
    assert abs(r.cost - ref.cost) <= 1e-6 * abs(ref.cost)


def test_a_terminal_constraint_alone_binds_at_ipopts_optimum():
    """Rows h at the last point only (no path rows): the stages carry no AL term, the terminal
    cost its share; the constraint |q̇(M+1)|² ≤ half its free value binds, and riccati-newton
    reaches constrained/IPOPT's optimum feasible."""
    free = furuta_with_control_cost(12)
    p = free.pack(free.start_state(0.3), free.reference_window(None, 0.3))
    unconstrained = solve(build_nlp(free, "constrained"), "ipopt", p=p)
    lim = 0.5 * float(np.sum(unconstrained.qd[:, -1] ** 2))
    prob = furuta_with_control_cost(12, terminal_constraints=lambda q, qd, r, pm: [ca.sumsqr(qd) - lim])
    ref = solve(build_nlp(prob, "constrained"), "ipopt", p=p)
    r = solve(build_nlp(prob, "embedded"), "riccati-newton", p=p, jit=False)
    assert ref.success and r.success, r.message
    assert abs(r.cost - ref.cost) <= 1e-6 * ref.cost and ref.cost > 100 * unconstrained.cost  # it binds
    assert r.max_violation <= 1e-8 and np.sum(r.qd[:, -1] ** 2) == pytest.approx(lim, rel=1e-6)
