"""A general optimal-control problem on the Euler grid: initial state, stage cost on (x, u), control
rates, terminal constraints, scaling — in every formulation and solver that accepts them.

The three example problems (problems/examples: a badly scaled reactor, a 21-state chain of masses
against a wall, a point robot around an obstacle) are each solved independently here, with plain
``casadi.Opti`` + IPOPT on the same Euler grid written out by hand (none of the workbench's
formulations), and every method's first step is checked against that solve: the exact methods
reach it within 1e-6 relative, their returned trajectories pass an independent feasibility check
(≤ 1e-6), and no method anywhere reports success while infeasible or off the optimum.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import workbench as wb
from workbench.experiments.compare.comparison import replay_instances
from workbench_problems.examples import chain, cstr, point_robot

EXACT = [("constrained", "ipopt"), ("constrained", "fatrop"), ("embedded", "ipopt"), ("embedded", "riccati-newton"),
         ("embedded", "newton-compiled"), ("embedded", "gradient-newton")]


# ---------------------------------------------------------------------- independent solves (plain Opti)
def _ipopt(opti: ca.Opti):
    opti.solver("ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
                          "ipopt.bound_relax_factor": 0.0})
    return opti.solve()


def opti_cstr(horizon: int, previous: np.ndarray) -> float:
    """x(1) = X0, x(i+1) = x(i) + Δt f(x(i), u(i)), i = 1..M; J = Σ 100 (c_B(i+1) − 0.6)² + rate cost;
    bounds on x(2..HL) and u(1..M); variables scaled by hand (T/100, Q̇/1e4) for IPOPT."""
    m = cstr.make_model()
    p = dict(zip(m.parameter_names, m.parameter_values()))
    M = horizon - 1
    opti = ca.Opti()
    Xs, Us = opti.variable(4, M + 1), opti.variable(2, M)
    X = ca.diag(ca.DM(cstr.STATE_SCALE)) @ Xs
    U = ca.diag(ca.DM(cstr.CONTROL_SCALE)) @ Us
    opti.subject_to(X[:, 0] == ca.DM(cstr.X0))
    J, prev = 0, ca.DM(previous)
    for i in range(M):
        opti.subject_to(Xs[:, i + 1] == (X[:, i] + cstr.DT * ca.vertcat(*cstr.rhs(X[:, i], U[:, i], p))) / ca.DM(cstr.STATE_SCALE))
        du = U[:, i] - prev
        J += 100 * (X[1, i + 1] - cstr.C_B_SET) ** 2 + 1e-2 * (du[0] / 10) ** 2 + 1e-2 * (du[1] / 1e3) ** 2
        prev = U[:, i]
        opti.subject_to(opti.bounded([0.1, 0.1, 50, 50], X[:, i + 1], [2, 2, 140, 140]))
        opti.subject_to(opti.bounded([5, -8500], U[:, i], [100, 0]))
    opti.minimize(J)
    opti.set_initial(Xs, ca.repmat(ca.DM(cstr.X0) / ca.DM(cstr.STATE_SCALE), 1, M + 1))
    return float(_ipopt(opti).value(J))


def opti_chain(horizon: int, rates: bool) -> float:
    m = chain.make_model()
    p = dict(zip(m.parameter_names, m.parameter_values()))
    x0 = chain.pushed_state(m, chain.PUSH_RATES if rates else chain.PUSH)
    M = horizon - 1
    opti = ca.Opti()
    X, U = opti.variable(21, M + 1), opti.variable(3, M)
    opti.subject_to(X[:, 0] == x0)
    J, prev = 0, ca.DM.zeros(3)
    for i in range(M):
        opti.subject_to(X[:, i + 1] == X[:, i] + chain.DT * chain.rhs(X[:, i], U[:, i], p))
        end, vel = X[9:12, i + 1], X[12:, i + 1]
        J += 25 * ca.sumsqr(end - chain.P_REF) + ca.sumsqr(vel) + 0.01 * ca.sumsqr(U[:, i])
        for k in range(4):  # the wall: y of every mass ≥ −0.05
            opti.subject_to(X[3 * k + 1, i + 1] >= chain.WALL)
        opti.subject_to(opti.bounded(-1, U[:, i], 1))
        if rates:
            J += ca.sumsqr(U[:, i] - prev)
            opti.subject_to(opti.bounded(-chain.DU_MAX, U[:, i] - prev, chain.DU_MAX))
        prev = U[:, i]
    opti.minimize(J)
    opti.set_initial(X, ca.repmat(ca.DM(x0), 1, M + 1))
    return float(_ipopt(opti).value(J))


def opti_robot(horizon: int, terminal: bool) -> float:
    """Second order: x(i) = [q(i); q̇(i)], i = 1..M+1 (M = HL − 2), q(HL) = q(M+1) + Δt q̇(M+1); the obstacle
    at every position q(2..HL), the terminal cost and constraints at (q(HL), q̇(M+1))."""
    mass, damping = point_robot.PARAMETERS["m"][0], point_robot.PARAMETERS["c"][0]
    M, dt = horizon - 2, point_robot.DT
    opti = ca.Opti()
    Q, V, U = opti.variable(2, M + 1), opti.variable(2, M + 1), opti.variable(2, M)
    opti.subject_to(Q[:, 0] == 0)
    opti.subject_to(V[:, 0] == 0)
    J = 0
    for i in range(M):
        opti.subject_to(Q[:, i + 1] == Q[:, i] + dt * V[:, i])
        opti.subject_to(V[:, i + 1] == V[:, i] + dt * (U[:, i] - damping * V[:, i]) / mass)
        opti.subject_to(opti.bounded(-point_robot.F_MAX, U[:, i], point_robot.F_MAX))
        J += 0.01 * ca.sumsqr(U[:, i])
    q_last = Q[:, M] + dt * V[:, M]
    for q in [Q[:, i] for i in range(1, M + 1)] + [q_last]:
        opti.subject_to(ca.sumsqr(q - point_robot.CENTRE) >= point_robot.RADIUS ** 2)
    J += 10 * ca.sumsqr(q_last - point_robot.GOAL) + ca.sumsqr(V[:, M])
    if terminal:
        opti.subject_to(ca.sumsqr(q_last - point_robot.GOAL) <= 0.1 ** 2)
        opti.subject_to(ca.sumsqr(V[:, M]) <= 0.25 ** 2)
    opti.minimize(J)
    return float(_ipopt(opti).value(J))


# ---------------------------------------------------------------------- independent feasibility of a trajectory
def trajectory_violation(prob: wb.HorizonProblem, res) -> float:
    """Max violation of a returned trajectory (user's units), from q, q̇, u alone: x(1) is the instance's,
    the Euler defects, the control box, the rate bounds, the state bounds at x(2..M+1) and the position
    bounds at q(HL), the path constraints at every pair and — q-dependent rows — at (q(HL), q̇(M+1), u(M)),
    the terminal constraints."""
    m, M, dt = prob.model, prob.n_controls, prob.dt
    pm = dict(zip(m.parameter_names, prob.default_parameters))
    X = np.vstack([res.q[:, :M + 1], res.qd]) if prob.order == 2 else res.q
    U = res.u
    worst = [float(np.max(np.abs(X[:, 0] - prob.start_state())))]
    for i in range(M):
        xn = X[:, i] + dt * np.asarray(m.xdot(X[:, i], U[:, i], prob.default_parameters)).ravel()
        worst.append(float(np.max(np.abs(X[:, i + 1] - xn))))
    worst += [float(np.max(prob.lbu[:, None] - U)), float(np.max(U - prob.ubu[:, None]))]
    dU = np.diff(np.hstack([prob.u_previous[:, None], U]), axis=1)
    if prob.has_rate_bounds:
        worst += [float(np.max(prob.lbdu[:, None] - dU)), float(np.max(dU - prob.ubdu[:, None]))]
    lo, hi = np.nan_to_num(prob.lbx, neginf=-1e300), np.nan_to_num(prob.ubx, posinf=1e300)
    worst += [float(np.max(lo[:, None] - X[:, 1:])), float(np.max(X[:, 1:] - hi[:, None]))]
    nq = m.nq
    q_last, qd_last = (res.q[:, -1], res.qd[:, -1]) if prob.order == 2 else (X[:, -1], np.zeros(0))
    if prob.order == 2:
        worst += [float(np.max(lo[:nq] - q_last)), float(np.max(q_last - hi[:nq]))]
    if prob.path_constraints is not None:
        points = [(X[:nq, i + 1], X[nq:, i + 1], U[:, i]) for i in range(M)]
        if prob.order == 2:
            points.append((q_last, qd_last, U[:, -1]))
        for q, qd, u in points:
            worst.append(_most(prob.path_constraints(q, qd, u, pm)))
    if prob.terminal_constraints is not None:
        worst.append(_most(prob.terminal_constraints(q_last, qd_last, np.zeros(nq), pm)))
    return max(0.0, *worst)


def _most(rows) -> float:
    rows = ca.vertcat(*rows) if isinstance(rows, (list, tuple)) else rows
    return float(np.max(np.asarray(ca.DM(rows))))


# ---------------------------------------------------------------------- the three kinds
KINDS = {
    "cstr": (lambda: cstr.build(horizon=8), lambda: opti_cstr(8, np.array(cstr.U_PREVIOUS))),
    "chain": (lambda: chain.build(horizon=7), lambda: opti_chain(7, rates=False)),
    "chain-rates": (lambda: chain.build(rates=True, horizon=7), lambda: opti_chain(7, rates=True)),
    "robot": (lambda: point_robot.build(), lambda: opti_robot(point_robot.HORIZON, terminal=False)),
    "robot-terminal": (lambda: point_robot.build(terminal=True), lambda: opti_robot(point_robot.HORIZON, terminal=True)),
}


@pytest.fixture(scope="module")
def solved():
    """Every applicable method's first step on each kind, with the independent optimum."""
    out = {}
    for kind, (build, independent) in KINDS.items():
        prob = build()
        p = prob.pack(prob.start_state())
        results = {}
        for f in ("constrained", "single-constraint", "embedded"):
            nlp = wb.build_nlp(prob, f)
            for s in wb.SOLVERS.names():
                if not wb.SOLVERS.get(s).applies_to(nlp)[0] or getattr(wb.SOLVERS.get(s), "peer", False):
                    continue
                results[(f, s)] = wb.solve(nlp, s, p=p, **({"jit": False} if "jit" in wb.SOLVERS.get(s).options else {}))
        out[kind] = (prob, independent(), results)
    return out


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_exact_method_reaches_the_independent_optimum(solved, kind):
    prob, J_star, results = solved[kind]
    assert J_star > 1e-3  # a non-trivial optimum
    exact = [pair for pair in EXACT if pair in results]
    assert {("constrained", "ipopt"), ("embedded", "riccati-newton"), ("embedded", "newton-compiled")} <= set(exact)
    for pair in exact:
        r = results[pair]
        assert r.success, f"{kind}: {pair}: {r.status} {r.message}"
        assert abs(r.cost - J_star) <= 1e-6 * abs(J_star), (kind, pair, r.cost, J_star)
        assert trajectory_violation(prob, r) <= 1e-6, (kind, pair)
        assert abs(trajectory_violation(prob, r) - r.max_violation) <= 1e-8, (kind, pair)  # its own report agrees
    if kind == "chain-rates":  # the rate bounds are active: the check is not vacuous
        dU = np.diff(np.hstack([np.zeros((3, 1)), results[("constrained", "ipopt")].u]), axis=1)
        assert np.max(np.abs(dU)) == pytest.approx(chain.DU_MAX, abs=1e-8)


@pytest.mark.parametrize("kind", list(KINDS))
def test_no_method_reports_a_wrong_success(solved, kind):
    prob, J_star, results = solved[kind]
    assert ("single-constraint", "reduced-gradient") in results  # a row on every constrained problem
    for pair, r in results.items():
        assert np.isfinite(r.cost) or not r.success, pair
        if r.success:
            assert trajectory_violation(prob, r) <= 1e-6, (kind, pair, r.status)
            assert abs(r.cost - J_star) <= 1e-4 * abs(J_star), (kind, pair, r.cost, J_star)


def test_structure_solvers_take_what_is_stage_wise(solved):
    """fatrop maps a path constraint on q alone (the obstacle) and the wall bounds; a rate cost joins
    consecutive stages and is refused with that reason."""
    assert ("constrained", "fatrop") in solved["robot"][2] and ("constrained", "fatrop") in solved["chain"][2]
    why = wb.SOLVERS.get("fatrop").applies_to(wb.build_nlp(cstr.build(horizon=5), "constrained"))[1]
    assert why.startswith("not stage-wise: the Hessian of the Lagrangian couples stages 0 and 1")
    if wb.SOLVERS.get("do-mpc").applies_to(wb.build_nlp(chain.build(horizon=4), "constrained"))[0]:
        why = wb.SOLVERS.get("do-mpc").applies_to(wb.build_nlp(point_robot.build(terminal=True), "constrained"))[1]
        assert why == "the adapter does not hand path constraints, terminal constraints to do-mpc"


# ---------------------------------------------------------------------- which points carry what
def _double_integrator(**kw) -> wb.HorizonProblem:
    model = wb.Model.from_inverse_dynamics("di", ["q"], {"m": 1.0}, lambda q, qd, qdd, p: p["m"] * qdd)
    return wb.HorizonProblem(model, 6, 0.1, initial_state=[0.0, 0.0], control_cost=lambda u: 1e-3 * ca.sumsqr(u),
                             terminal_cost=lambda q, qd, r: 100 * (q[0] - 2.0) ** 2, control_bounds=(-20, 20), **kw)


@pytest.mark.parametrize("how", ["state_bounds", "path_constraints"])
def test_the_last_position_is_bounded_too(how):
    """q ≤ 1 while the terminal cost pulls q(HL) to 2: only the last position q(HL) = q(M+1) + Δt q̇(M+1)
    presses on the bound (the states x(2..M+1) stay below it), and every method keeps it there."""
    kw = {"state_bounds": ([-np.inf, -np.inf], [1.0, np.inf])} if how == "state_bounds" else \
         {"path_constraints": lambda q, qd, u, p: [q[0] - 1.0, qd[0] - 50.0]}
    prob = _double_integrator(**kw)
    p = prob.pack(prob.start_state())
    for f, s in EXACT + [("constrained", "sqp-osqp")]:
        nlp = wb.build_nlp(prob, f)
        if not wb.SOLVERS.get(s).applies_to(nlp)[0]:
            continue
        r = wb.solve(nlp, s, p=p, **({"jit": False} if "jit" in wb.SOLVERS.get(s).options else {}))
        assert r.success, (f, s, r.message)
        assert r.q[0, -1] == pytest.approx(1.0, abs=1e-6), (f, s)     # active at q(HL)
        assert np.all(r.q[0, :-1] < 1.0 - 1e-3), (f, s)                # and only there
        assert trajectory_violation(prob, r) <= 1e-6
    if how == "path_constraints":  # the q̇-only row is not repeated at the last point; the q row is
        assert prob.last_point_path_rows == [0]
        assert wb.build_nlp(prob, "constrained").n_h == 2 * prob.n_controls + 1


def test_stage_cost_and_rates_pair_as_documented():
    """L(x(i+1), u(i), q^N(i+1), p) and R(u(i) − u(i−1)) with u(0) = previous_control, written out by hand
    at a random point and compared with the NLP objective of every formulation."""
    model = wb.Model.from_state_space("lin", ["a", "b"], ["u"], {"k": 0.5},
                                      lambda x, u, p: [x[1], -p["k"] * x[0] + u[0]])
    prob = wb.HorizonProblem(model, 5, 0.2, initial_state=lambda t: [1.0 + t, 0.0], reference=lambda t: [np.sin(t), t],
                             stage_cost=lambda x, u, r, p: (x[0] - r[0]) ** 2 + p["k"] * x[1] * u[0],
                             control_rate_cost=lambda du: 3.0 * du[0] ** 2, previous_control=[0.7],
                             control_scale=2.0, state_scale=[1.0, 4.0])
    x0, U = prob.start_state(0.3), np.array([[0.2, -0.4, 0.9, 0.1]])
    assert np.allclose(x0, [1.3, 0.0])
    p = prob.pack(x0, prob.reference_window(None, 0.3))
    ref = prob.reference_window(None, 0.3)
    xs, J, prev = [x0], 0.0, 0.7
    for i in range(4):
        x = xs[-1]
        xs.append(x + 0.2 * np.array([x[1], -0.5 * x[0] + U[0, i]]))
        J += (xs[-1][0] - ref[0, i + 1]) ** 2 + 0.5 * xs[-1][1] * U[0, i] + 3.0 * (U[0, i] - prev) ** 2
        prev = U[0, i]
    for f in ("constrained", "embedded"):
        nlp = wb.build_nlp(prob, f)
        w = nlp.guess_from_controls(U, p)
        assert float(ca.Function("J", [nlp.w, nlp.p], [nlp.f])(w, p)) == pytest.approx(J, rel=1e-13), f
        assert np.allclose(np.asarray(nlp.decode(w, p)[0]), np.array(xs).T, rtol=1e-13)  # decoded in user units


def test_violations_are_reported_in_the_users_units():
    """A reactor temperature 5 °C above its bound is a violation of 5, not 0.05 (its scaled value)."""
    prob = cstr.build(horizon=4)
    p = prob.pack(prob.start_state())
    for f in ("constrained", "embedded"):
        nlp = wb.build_nlp(prob, f)
        r = wb.solve(nlp, "ipopt", p=p)
        assert r.success
        w = nlp.guess_from_controls(np.array([[5.0] * 3, [-100.0] * 3]), p)
        if f == "constrained":  # T_R of x(3) pushed 5 °C beyond 140
            M = prob.n_controls
            w[2 * M + 4 + 2] = 145.0 / 100.0
        else:  # the feed below its bound by 1 (l/h): scaled, 0.1
            w[0] = 4.0 / 10.0
        from workbench.core.solvers.base import finish
        res = finish(nlp, "probe", w, p, success=True, status="probe", message="", iterations=0, wall_time=0.0)
        assert res.max_violation >= (5.0 if f == "constrained" else 1.0) - 1e-9 and not res.success


def test_scaled_and_unscaled_reach_the_same_optimum():
    scaled, plain = cstr.build(horizon=6), cstr.build(scaled=False, horizon=6)
    a = wb.solve(wb.build_nlp(scaled, "constrained"), "ipopt", p=scaled.pack(scaled.start_state()))
    b = wb.solve(wb.build_nlp(plain, "constrained"), "ipopt", p=plain.pack(plain.start_state()))
    assert a.success and b.success
    assert a.cost == pytest.approx(b.cost, rel=1e-8)
    assert np.allclose(a.u, b.u, rtol=1e-5, atol=1e-6 * np.abs(b.u).max())


def test_the_replay_starts_at_the_initial_state_and_carries_the_applied_control():
    prob = chain.build(rates=True, horizon=5)
    ps = replay_instances(prob, wb.Scenario("s", "", lambda: prob), 3)
    sl = prob.parameter_slices
    assert np.array_equal(ps[0][sl["x1"]], chain.pushed_state(prob.model, chain.PUSH_RATES))
    assert np.array_equal(ps[0][sl["previous_control"]], np.zeros(3))
    nlp = wb.build_nlp(prob, "constrained")
    first = wb.solve(nlp, "ipopt", p=ps[0])
    assert np.allclose(ps[1][sl["previous_control"]], first.u[:, 0], atol=1e-9)
    assert np.allclose(ps[1][sl["x1"]], np.concatenate([first.q[:, 1]]), atol=1e-9)


def test_new_problem_data_is_checked_at_the_boundary():
    model = cstr.make_model()
    base = dict(initial_state=cstr.X0, stage_cost=lambda x, u, r, p: (x[1] - 0.6) ** 2)
    with pytest.raises(ValueError, match="state_scale: nominal magnitudes must be finite and > 0"):
        wb.HorizonProblem(model, 5, 0.01, state_scale=[1, 1, 0, 100], **base)
    with pytest.raises(ValueError, match="control_scale: expected a scalar or 2 nominal magnitudes, got 3"):
        wb.HorizonProblem(model, 5, 0.01, control_scale=[1, 2, 3], **base)
    with pytest.raises(ValueError, match="initial_state: expected 4 values"):
        wb.HorizonProblem(model, 5, 0.01, initial_state=[1, 2], stage_cost=base["stage_cost"])
    with pytest.raises(ValueError, match="previous_control: expected 2 values"):
        wb.HorizonProblem(model, 5, 0.01, previous_control=[1.0], control_rate_cost=lambda du: ca.sumsqr(du), **base)
    with pytest.raises(ValueError, match="stage_cost: must return a scalar"):
        wb.HorizonProblem(model, 5, 0.01, initial_state=cstr.X0, stage_cost=lambda x, u, r, p: x)
    with pytest.raises(ValueError, match="control_rate_bounds: need lower <= upper"):
        wb.HorizonProblem(model, 5, 0.01, control_rate_bounds=(1.0, -1.0), **base)
    with pytest.raises(ValueError, match="terminal_constraints: returned no expression"):
        wb.HorizonProblem(model, 5, 0.01, terminal_constraints=lambda q, qd, r, p: [], **base)
    with pytest.raises(ValueError, match="stage_cost: 'kk' is not a parameter of the model"):
        wb.HorizonProblem(model, 5, 0.01, initial_state=cstr.X0, stage_cost=lambda x, u, r, p: p["kk"] * x[0])
    with pytest.raises(ValueError, match="does not depend on the decision variables"):
        wb.HorizonProblem(model, 5, 0.01, initial_state=cstr.X0)
    prob = wb.HorizonProblem(model, 5, 0.01, **base)
    with pytest.raises(ValueError, match="previous_control: this problem has no control-rate term"):
        prob.pack(cstr.X0, previous_control=[1.0, 2.0])
    no_start = wb.HorizonProblem(model, 5, 0.01, stage_cost=base["stage_cost"])
    with pytest.raises(ValueError, match="neither an initial_state nor a reference"):
        no_start.start_state()


def test_the_examples_are_found_by_name():
    for name, scenarios in (("cstr", ["default", "unscaled"]), ("chain", ["default", "rates"]),
                            ("point-robot", ["default", "terminal"])):
        definition = wb.load_problem(name)
        assert list(definition.scenarios) == scenarios and definition.methods is None  # every method
        assert isinstance(definition.scenario().build(), wb.HorizonProblem)
