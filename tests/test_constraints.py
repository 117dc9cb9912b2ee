"""Input matrix, bounds / path constraints / terminal cost in every formulation, honest
success, sqp-osqp globalisation, problem files importing neighbours, StaticProblem expressions,
the user examples and the comparison verdict."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pandas as pd
import pytest

import workbench as wb
from workbench.core import costs
from workbench.core.model import Model
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.experiments.problems import load_problem
from workbench.experiments.compare.comparison import compare
from workbench_problems.examples import cartpole


# ---------------------------------------------------------------------- 1. input matrix
def test_underactuated_forward_dynamics_is_H_inverse_of_Bu_minus_h():
    m = cartpole.make_model()
    assert m.nq == 2 and m.nu == 1 and not m.fully_actuated
    q, qd, u = np.array([0.1, 0.4]), np.array([-0.3, 0.7]), np.array([1.5])
    p = m.parameter_values()
    H = np.asarray(m.mass_matrix(q, qd, p))
    h = np.asarray(m.bias(q, qd, p)).reshape(-1)
    B = np.asarray(m.input_matrix(q, p))
    np.testing.assert_allclose(B, [[1.0], [0.0]])
    qdd = np.asarray(m.forward_dynamics(q, qd, u, p)).reshape(-1)
    np.testing.assert_allclose(qdd, np.linalg.solve(H, B @ u - h), rtol=1e-12)
    # and the inverse dynamics reproduce the generalized force B u
    np.testing.assert_allclose(np.asarray(m.inverse_dynamics(q, qd, qdd, p)).reshape(-1), B @ u, atol=1e-12)


def test_input_matrix_as_function_of_q_and_bad_shapes():
    def inv(q, qd, qdd, p):
        return [p["m"] * qdd[0], p["m"] * qdd[1] + q[1]]
    m = Model.from_inverse_dynamics("rot", ["a", "b"], {"m": 2.0}, inv, controls=["u"],
                                    input_matrix=lambda q, p: [[ca.cos(q[0])], [ca.sin(q[0])]])
    qdd = np.asarray(m.forward_dynamics([0.3, 0.0], [0, 0], [1.0], m.parameter_values())).reshape(-1)
    np.testing.assert_allclose(qdd, [np.cos(0.3) / 2, np.sin(0.3) / 2], rtol=1e-12)
    with pytest.raises(ValueError, match="input_matrix: expected shape 2×1"):
        Model.from_inverse_dynamics("x", ["a", "b"], {"m": 2.0}, inv, controls=["u"], input_matrix=[[1.0, 0.0]])
    with pytest.raises(ValueError, match="input_matrix=B"):
        Model.from_inverse_dynamics("x", ["a", "b"], {"m": 2.0}, inv, controls=["u"])
    full = Model.from_inverse_dynamics("x", ["a", "b"], {"m": 2.0}, inv)
    assert full.input_matrix is None and full.fully_actuated


def test_fpi_and_ctc_refuse_an_underactuated_model_square_B_is_inverted():
    from workbench.blocks.control import AdaptiveTracker, ComputedTorque, KinematicBlock
    with pytest.raises(ValueError, match="fully actuated.*nu = 1.*nq = 2"):
        ComputedTorque(cartpole.make_model())

    def inv(q, qd, qdd, p):
        return [p["m"] * qdd[0] + qd[0], p["m"] * qdd[1]]
    B = np.array([[2.0, 1.0], [0.0, 1.0]])
    m = Model.from_inverse_dynamics("geared", ["a", "b"], {"m": 3.0}, inv, input_matrix=B)
    ctc = ComputedTorque(m)
    u = ctc.force([0, 0], [1.0, 0], [0.5, -0.2])
    np.testing.assert_allclose(B @ u, [3 * 0.5 + 1.0, 3 * -0.2], rtol=1e-12)
    tracker = AdaptiveTracker(KinematicBlock(10.0, 1e-3, 2, "PD"), ctc)
    assert tracker.ctc is ctc


def test_plant_takes_the_controls_of_an_underactuated_model():
    from workbench.blocks.plant import Plant
    m = cartpole.make_model()
    plant = Plant(m, 1e-3, x0=[0.0, 0.1, 0.0, 0.0])
    x = plant.step(np.array([1.0]))
    qdd = np.asarray(m.forward_dynamics([0.0, 0.1], [0, 0], [1.0], m.parameter_values())).reshape(-1)
    np.testing.assert_allclose(x[2:], 1e-3 * qdd, rtol=1e-12)
    with pytest.raises(ValueError, match="expected 1 controls"):
        plant.step([1.0, 2.0])


# ---------------------------------------------------------------------- 2. constraints as problem data
def _tank_problem(**kw):
    m = Model.from_state_space("tank", ["x"], ["u"], {"a": 1.0, "b": 2.0}, lambda x, u, p: [-p["a"] * x[0] + p["b"] * u[0]])
    return HorizonProblem(m, 8, 0.1, lambda q, r: costs.quadratic(q - r, 0.1), lambda u: 1e-2 * ca.sumsqr(u),
                          reference=lambda t: [1.0], **kw)


@pytest.mark.parametrize("kind", ["control", "path", "state", "terminal+path"])
def test_every_embedded_solver_meets_the_constrained_ipopt_optimum(kind):
    kw = {"control": {"control_bounds": (-0.3, 0.3)},
          "path": {"path_constraints": lambda q, qd, u, p: [u[0] - 0.25 * p["b"] / 2]},
          "state": {"state_bounds": (-1.0, 0.6)},
          "terminal+path": {"terminal_cost": lambda q, qd, r: 50 * (q[0] - r[0]) ** 2,
                            "path_constraints": lambda q, qd, u, p: [q[0] - 0.7]}}[kind]
    prob = _tank_problem(**kw)
    p = prob.pack([0.0], prob.reference_window(None, 0.0))
    ref = wb.solve(wb.build_nlp(prob, "constrained"), "ipopt", p=p)
    assert ref.success and ref.max_violation <= 1e-8
    free = wb.solve(wb.build_nlp(_tank_problem(), "constrained"), "ipopt", p=p)
    assert free.cost < ref.cost * (1 - 1e-3)  # the constraint is active
    for form, solver, opts in [("embedded", "gradient-newton", {}), ("embedded", "newton-compiled", {"jit": False}),
                               ("embedded", "ipopt", {}), ("embedded", "sqp-osqp", {}), ("constrained", "sqp-osqp", {})]:
        r = wb.solve(wb.build_nlp(prob, form), solver, p=p, **opts)
        assert r.success, (form, solver, r.message)
        assert r.cost == pytest.approx(ref.cost, rel=1e-6), (form, solver)
        assert r.max_violation <= 1e-8, (form, solver)


def test_violation_covers_bounds_and_path_constraints():
    prob = _tank_problem(control_bounds=(-0.3, 0.3), path_constraints=lambda q, qd, u, p: [u[0] - 0.2])
    nlp = wb.build_nlp(prob, "embedded")
    p = prob.pack([0.0], prob.reference_window(None, 0.0))
    from workbench.core.solvers.base import finish
    w = np.full(nlp.n_w, 0.25)
    w[0] = 0.4  # 0.1 above the box, 0.2 above the path limit
    r = finish(nlp, "x", w, p, success=True, status="converged", message="test", iterations=0, wall_time=0.0)
    assert r.max_violation == pytest.approx(0.2)
    assert not r.success and r.status == "infeasible"


def test_constraint_inputs_are_checked_at_the_boundary():
    with pytest.raises(ValueError, match="state_bounds"):
        _tank_problem(state_bounds=(1.0, 0.0))
    with pytest.raises(ValueError, match="path_constraints"):
        _tank_problem(path_constraints=lambda q, qd, u, p: [p["a"] - 2.0])
    with pytest.raises(ValueError, match="feasibility_tol"):
        _tank_problem(feasibility_tol=0.0)
    nlp = wb.build_nlp(_tank_problem(path_constraints=lambda q, qd, u, p: [u[0] - 1.0]), "constrained")
    with pytest.raises(ValueError, match="equality constraints only"):
        wb.solve(nlp, "reduced-gradient", p=np.zeros(int(nlp.p.numel())))


# ---------------------------------------------------------------------- 3. sqp-osqp globalisation
def _quartic_on_circle():
    x = ca.SX.sym("x", 2)
    return StaticProblem("quartic-circle", ["x1", "x2"], -(x[0] ** 4 + x[1] ** 4), [x[0] ** 2 + x[1] ** 2 - 1],
                         x0=[0.9, 0.1], x=x)


def _sin_on_parabola():
    x = ca.SX.sym("x", 2)
    return StaticProblem("sin-parabola", ["x1", "x2"], ca.sin(3 * x[0]) + x[1] ** 2 - x[0] ** 2, [x[1] - x[0] ** 2],
                         x0=[0.3, 0.1], x=x)


@pytest.mark.parametrize("make,f_star", [(_quartic_on_circle, -1.0), (_sin_on_parabola, None)])
def test_sqp_osqp_does_not_diverge_on_small_nonconvex_nlps(make, f_star):
    prob = make()
    nlp = wb.build_nlp(prob, "constrained")
    ref = wb.solve(nlp, "ipopt")
    r = wb.solve(nlp, "sqp-osqp")
    assert r.success, r.message
    assert r.cost == pytest.approx(f_star if f_star is not None else ref.cost, rel=1e-8)
    if make is _quartic_on_circle:  # the former default diverged here (objective → −1e46) …
        old = wb.solve(nlp, "sqp-osqp", convexify="eigen-clip", max_iter_ls=3, max_iter=50)
        # … and says so: diverged, or stopped where its QP went unsolved (a QP OSQP cannot solve stops the SQP)
        assert not old.success and (not np.isfinite(old.cost) or old.cost < -1e6
                                    or old.status.startswith("solver_error ("))


def test_a_missing_status_is_a_failure():
    from workbench.core.solvers.ipopt import nlpsol_stats_result
    prob = _quartic_on_circle()
    nlp = wb.build_nlp(prob, "constrained")
    w = np.array([1.0, 0.0])
    r = nlpsol_stats_result(nlp, "sqp-osqp", {"x": w, "f": -1.0}, {"success": True, "return_status": "stats_unavailable (x)"},
                            w, np.zeros(0), 0.0)
    assert not r.success


# ---------------------------------------------------------------------- 4. problem files, static expressions
def test_static_problem_from_casadi_expressions_matches_the_callable_one():
    from workbench_problems.toy import build
    toy = build()
    x, th = ca.MX.sym("x", 3), ca.MX.sym("th", 4)
    R, a1, a2, a3 = th[0], th[1], th[2], th[3]
    f = a1 * (0.2 * R - x[0]) ** 2 + a2 * (0.3 * R - x[1]) ** 4 + a3 * (0.4 * R - x[2]) ** 6
    g = ca.vertcat(ca.sumsqr(x) - R**2, (x[0] - 0.5 * R) ** 2 + x[1] ** 2 + x[2] ** 2 - R**2)
    expr = StaticProblem("toy-expr", ["x1", "x2", "x3"], f, g, x0=toy.x0, parameters=toy.parameters, x=x, theta=th)
    a = wb.solve(wb.build_nlp(toy, "constrained"), "ipopt")
    b = wb.solve(wb.build_nlp(expr, "constrained"), "ipopt")
    assert b.success and b.cost == pytest.approx(a.cost, rel=1e-10)
    with pytest.raises(ValueError, match="pass x="):
        StaticProblem("bad", ["x1", "x2", "x3"], f, g, x0=toy.x0, parameters=toy.parameters)


def test_a_problem_file_imports_its_neighbour(tmp_path):
    (tmp_path / "my_helper_mod_13.py").write_text("WEIGHT = 3.0\n")
    (tmp_path / "myproblem.py").write_text(
        "from my_helper_mod_13 import WEIGHT\n"
        "from workbench.experiments.problems import ProblemDefinition, Scenario\n"
        "from workbench_problems.toy import build\n"
        "PROBLEM = ProblemDefinition('mine', f'weight {WEIGHT}', {'default': Scenario('default', 'x', build)})\n")
    assert load_problem(str(tmp_path / "myproblem.py")).description == "weight 3.0"


# ---------------------------------------------------------------------- 6. the examples
BOUNDS = {"cartpole": 2.0, "two_link": 0.8, "first_order": 1.5}


@pytest.mark.parametrize("name", ["cartpole", "two_link", "first_order"])
def test_example_every_method_meets_constrained_ipopt_or_reports_failure(name):
    definition = load_problem(name)
    comp = compare(definition, steps=3, progress=False, jit=False)
    rec = comp.records
    ref = rec[rec["method"] == "constrained/ipopt"].set_index("step")
    assert ref["success"].all()
    for method, d in rec.groupby("method"):
        for _, row in d.iterrows():
            j_ref = ref.loc[row["step"], "cost"]
            if row["success"]:
                assert abs(row["cost"] - j_ref) <= 1e-6 * abs(j_ref), (method, row["step"], row["cost"], j_ref)
                assert row["max_violation"] <= 1e-8 and row["max_abs_control"] <= BOUNDS[name] + 1e-8, method
    summary = {s.method: s for s in comp.rows}
    for method in ("embedded/newton-compiled", "embedded/gradient-newton"):
        assert summary[method].success_rate == 1.0, method
    # the bounds are active at the optimum
    assert summary["constrained/ipopt"].max_abs_control_median == pytest.approx(BOUNDS[name], rel=1e-8)


def test_examples_are_discovered_by_name():
    from workbench.experiments.problems import list_problems
    assert {"cartpole", "two-link", "two-tanks"} <= {p.name for p in list_problems()}
    assert load_problem("two-link").name == "two-link" and load_problem("two-tanks").name == "two-tanks"
    assert load_problem("first_order").name == "two-tanks"  # by module name too


# ---------------------------------------------------------------------- 5. furuta default, verdict
def test_furuta_default_scenario_trades_tracking_against_effort():
    definition = load_problem("furuta")
    scen = definition.scenario()
    assert scen is definition.scenarios["tradeoff"] and "thesis" in definition.scenarios
    prob = scen.build()
    p = prob.pack(prob.start_state(scen.t0), prob.reference_window(None, scen.t0))
    r = wb.solve(wb.build_nlp(prob, "constrained"), "ipopt", p=p)
    free = wb.solve(wb.build_nlp(definition.scenarios["thesis"].build(), "constrained"), "ipopt", p=p)
    assert r.success and r.cost > 1e-5  # not trivially J ≈ 0 …
    assert 0.2 < np.max(np.abs(r.u)) / np.max(np.abs(free.u)) < 0.8  # … and neither all nor no force


def test_comparison_verdict():
    from workbench.experiments.compare.verdict import comparison_verdict
    rows = [
        {"method": "constrained/ipopt", "formulation": "constrained", "solver": "ipopt", "success_rate": 1.0,
         "solve_time_median_s": 1e-3, "cost_gap_median": 0.0, "max_violation": 1e-12},
        {"method": "embedded/newton-compiled", "formulation": "embedded", "solver": "newton-compiled",
         "success_rate": 1.0, "solve_time_median_s": 1e-5, "cost_gap_median": 2e-9, "max_violation": 0.0},
        {"method": "embedded/fast-but-infeasible", "formulation": "embedded", "solver": "x", "success_rate": 1.0,
         "solve_time_median_s": 1e-7, "cost_gap_median": -1.0, "max_violation": 1e-2},
        {"method": "single-constraint/reduced-gradient", "formulation": "single-constraint", "solver": "reduced-gradient",
         "success_rate": 0.5, "solve_time_median_s": 1e-2, "cost_gap_median": 1e-3, "max_violation": 1e-9},
    ]
    v = comparison_verdict(rows, 1e-6)
    assert v["fastest"] == "embedded/newton-compiled"
    assert v["ratio_vs_constrained_ipopt"] == pytest.approx(100.0)
    assert v["cost_gap"] == 2e-9
    assert v["failed"] == ["embedded/fast-but-infeasible", "single-constraint/reduced-gradient"]
    assert comparison_verdict(rows[2:], 1e-6)["fastest"] is None
    with pytest.raises(ValueError, match="feasibility_tol"):
        comparison_verdict(rows, 0)
    # the printed line states no speed-up over a constrained/IPOPT that did not converge
    from workbench.experiments.compare.comparison import Comparison, MethodRow
    config = {"problem": "p", "scenario": "s", "steps": 2, "feasibility_tol": 1e-6, "problem_kind": "horizon"}
    full = [dict(r, iterations_median=1, cost_median=1.0, solve_time_p95_s=r["solve_time_median_s"],
                 solver_time_median_s=None, build_time_s=0.0) for r in rows]
    line = Comparison.of(config, pd.DataFrame(), [MethodRow.from_dict(r) for r in full], [], pd.DataFrame()).verdict_line()
    assert "100× faster than constrained/ipopt" in line
    full[0]["success_rate"] = 0.1
    line = Comparison.of(config, pd.DataFrame(), [MethodRow.from_dict(r) for r in full], [], pd.DataFrame()).verdict_line()
    assert "did not converge: no speed-up stated" in line and "faster" not in line
    assert "failed: constrained/ipopt" in line
