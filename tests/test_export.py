"""Standalone C of a compiled solve (``workbench export``): built with make, run on the recorded
instances and compared with the Python solve of the same instances — every control to 1e-10,
status and iteration counts equal; the binary links libc and libm only and its solver objects
need no allocator. The builds are skipped only where no C compiler (or make) exists."""
from __future__ import annotations

import json

import re
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import workbench as wb
from workbench.cli.main import main
from workbench.core.formulations import build_nlp
from workbench.core.solvers import prepared
from workbench.experiments.compare.comparison import replay_instances
from workbench.experiments.compare.deploy import record_solves
from workbench.export import CHECK_TOLERANCE, export_function
from workbench.export.build import build, compare_solutions, read_solutions, run_example, why_not_buildable
from workbench.export.function import RESULT_STATUS
from workbench.export.layout import InputLayout

NO_BUILD = why_not_buildable()
needs_c = pytest.mark.skipif(NO_BUILD is not None, reason=f"cannot build C here: {NO_BUILD}")

# A user's own problem file: a horizontal pendulum with a torque limit (control bounds) and a
# speed limit |q̇| ≤ 2 rad/s (a path constraint, two rows), both active along the swing.
PENDULUM = textwrap.dedent('''
    import casadi as ca
    import numpy as np

    from workbench.core import costs
    from workbench.core.model import Model
    from workbench.core.problem import HorizonProblem
    from workbench.experiments.problems import Method, ProblemDefinition, Scenario

    TAU_MAX, SPEED_MAX = 1.0, 2.0


    def inverse_dynamics(q, qd, qdd, p):
        return [p["m"] * p["l"] ** 2 * qdd[0] + p["b"] * qd[0]]


    def build():
        model = Model.from_inverse_dynamics("pendulum", ["q"], {"m": (1.0, "mass [kg]"), "l": (0.5, "length [m]"),
                                                              "b": (0.1, "damping [N·m·s]")},
                                            inverse_dynamics, controls=["tau"])
        return HorizonProblem(model, 8, 0.05, lambda q, r: costs.quadratic(q - r, 0.05),
                              lambda u: costs.quadratic(u, 1.0, 1e-2), control_bounds=(-TAU_MAX, TAU_MAX),
                              path_constraints=lambda q, qd, u, p: [qd[0] - SPEED_MAX, -qd[0] - SPEED_MAX],
                              reference=lambda t: [np.sin(3 * t)], name="pendulum-limits")


    PROBLEM = ProblemDefinition(
        "pendulum-limits", "horizontal pendulum, |tau| <= 1 N·m, |dq/dt| <= 2 rad/s",
        {"default": Scenario("default", "tracks sin 3t from t0 = 0.6 s", build, steps=10, t0=0.6)},
        methods=[Method("constrained", "ipopt"), Method("embedded", "newton-compiled"),
                 Method("embedded", "riccati-newton")])
''')


@pytest.fixture(scope="module")
def pendulum_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("user") / "pendulum_limits.py"
    path.write_text(PENDULUM)
    return path


def _check_folder(res, folder, bound=None):
    name = res.name
    assert res.built and res.matches, res.text()
    assert res.max_control_difference <= CHECK_TOLERANCE
    assert res.status_mismatches == 0 and res.iteration_mismatches == 0
    assert res.same_source_as_python is True  # the C the Python side compiled, not a look-alike
    assert set(res.needed_libraries) <= {"libc.so.6", "libm.so.6"} and "libc.so.6" in res.needed_libraries
    assert res.allocation_symbols == []  # nm -u of the solver objects: no malloc/free family
    for f in (f"{name}.h", f"{name}.c", f"{name}_casadi.c", "main.c", "Makefile", "README.md", "instances.csv",
              "python_solutions.csv", "solutions.csv", f"{name}_example", "export.json"):
        assert (folder / f).is_file(), f
    h = (folder / f"{name}.h").read_text()
    P = name.upper()
    assert f"int {name}_solve(const double *x0, const double *reference, const double *params," in h
    assert f"}} {name}_info;" in h
    for macro in ("N_X0", "N_REFERENCE", "N_PARAMS", "N_WARM", "N_CONTROLS", "SZ_ARG", "SZ_RES", "SZ_IW", "SZ_W",
                  "WORK_BYTES"):
        assert re.search(rf"#define {P}_{macro}\b", h), macro
    assert "malloc" not in (folder / f"{name}_casadi.c").read_text()
    lay = res.layout
    inst = pd.read_csv(folder / "instances.csv")
    assert list(inst.columns[:lay["nx"]]) == [f"x0[{i}]" for i in range(lay["nx"])]
    assert "q_ref[3][0]" in inst.columns and f"p[{next(iter(lay['parameters']))}]" in inst.columns
    assert inst.columns[-1] == f"warm[{lay['nu'] * lay['stages'] - 1}]" and len(inst) == res.instances
    c, py = pd.read_csv(folder / "solutions.csv"), pd.read_csv(folder / "python_solutions.csv")
    u = [f"u[{i}]" for i in range(lay["nu"] * lay["stages"])]
    assert np.max(np.abs(c[u].to_numpy() - py[u].to_numpy())) <= CHECK_TOLERANCE
    assert (c["status"] == py["status"]).all() and (c["iterations"] == py["iterations"]).all()
    assert res.c_time_median_s > 0 and res.python_time_median_s > 0
    assert "median" in res.text() and "per solve" in res.text()
    return c, py


@needs_c
@pytest.mark.parametrize("solver", ["riccati-newton", "newton-compiled"])
def test_furuta_exports_builds_and_reproduces_the_python_solve(tmp_path, solver):
    t0 = time.perf_counter()
    res = wb.export("furuta", f"embedded/{solver}", tmp_path, steps=8)
    elapsed = time.perf_counter() - t0
    c, py = _check_folder(res, tmp_path)
    assert (py["status"] == "converged").all() and py["success"].all()
    assert res.name == f"furuta_{solver.replace('-', '_')}" and res.instances == 8
    print(f"furuta {solver}: export + build + check {elapsed:.1f} s")


@needs_c
def test_a_user_problem_with_control_bounds_and_a_path_constraint_exports(tmp_path, pendulum_file):
    """The augmented-Lagrangian outer loop is part of the exported C: both limits active, the
    same controls, statuses and (inner and outer) iteration counts as Python. (newton-compiled's
    projected outer loop goes through C in the comparison's C-timing test below.)"""
    res = wb.export(str(pendulum_file), "riccati-newton", tmp_path, name="pendulum")
    c, py = _check_folder(res, tmp_path)
    assert (c["outer_iterations"] > 1).any()  # the outer loop ran, more than once somewhere
    assert np.isclose(py[[f"u[{i}]" for i in range(6)]].abs().to_numpy().max(), 1.0)  # torque limit active
    assert py["success"].mean() >= 0.8
    # where make is missing the Makefile's recipes run directly: the same binary, the same solutions
    for f in ("pendulum_example", "solutions.csv", "main.o", "pendulum.o", "pendulum_casadi.o", "pendulum_result.o"):
        (tmp_path / f).unlink()
    binary, how = build(tmp_path, "pendulum", tuple(res.flags), use_make=False)
    assert "directly" in how and binary.is_file()
    run_example(tmp_path, "pendulum")
    assert compare_solutions(read_solutions(tmp_path / "solutions.csv"), py, 6) == (0.0, 0, 0)


@needs_c
def test_a_problem_with_control_rates_takes_the_previous_control(tmp_path):
    """The reactor (control-rate cost, state bounds: the AL outer loop is in the Function): the
    entry point takes u_prev between params and warm_start, instances.csv carries it (the
    control the replay applied, so it differs between instances) and C reproduces Python."""
    res = wb.export("cstr", "embedded/riccati-newton", tmp_path, steps=3)
    c, py = _check_folder(res, tmp_path)
    name, P = res.name, res.name.upper()
    h = (tmp_path / f"{name}.h").read_text()
    assert re.search(rf"const double \*params,\s+const double \*u_prev,\s+const double \*warm_start,", h)
    assert f"#define {P}_N_U_PREV 2" in h and f"#define {P}_DEFAULT_U_PREV {{18.0, -4500.0}}" in h
    assert "control j (0 = F, 1 = Q_dot) applied last" in h
    assert "scaled: u/control_scale with control_scale = [10.0, 10000.0]" in h  # warm start and controls are ũ
    inst = pd.read_csv(tmp_path / "instances.csv")
    cols = list(inst.columns)
    assert cols[cols.index("u_prev[0]") - 1] == "p[cA0]" and cols[cols.index("u_prev[1]") + 1] == "warm[0]"
    assert inst.loc[0, "u_prev[0]"] == 18.0 and inst["u_prev[0]"].nunique() == 3  # the applied control
    assert "`u_prev[j]`" in (tmp_path / "README.md").read_text() and res.layout["previous_control"] == [18.0, -4500.0]
    assert (py["status"] == "converged").all() and py["success"].all() and (c["outer_iterations"] >= 1).all()


def test_the_exported_function_reads_the_result_as_the_python_solver(pendulum_file):
    """Without a compiler: the exported Function (solve + result reading) in CasADi's VM gives
    the Python solve's controls, status and iterations (both jit=False)."""
    definition = wb.load_problem(pendulum_file)
    scen = definition.scenario()
    prob = scen.build()
    nlp = build_nlp(prob, "embedded")
    ps = replay_instances(prob, scen, 4)
    for solver in ("riccati-newton", "newton-compiled"):
        instances, results = record_solves(nlp, prepared(nlp, solver, jit=False), ps)
        fn = export_function(nlp, solver, {"jit": False})
        for (p, w0), r in zip(instances, results):
            n_x, n_r = prob.model.nx, prob.model.nq * prob.horizon
            u, info = fn(p[:n_x], p[n_x:n_x + n_r], p[n_x + n_r:], w0)
            info = np.asarray(info).ravel()
            assert np.array_equal(np.asarray(u).ravel(), r.w)
            assert int(info[2]) == r.iterations and int(info[3]) == r.extra.get("outer_iterations", 0)
            assert RESULT_STATUS[int(info[0])] == r.status and bool(info[1]) == r.success


def test_the_exported_function_takes_u_prev_where_the_problem_has_control_rates():
    """Without a compiler: the reactor's exported Function has the input u_prev (after params)
    and, given the u(0) of each recorded instance, gives the Python solve's controls; the same
    instance with another u(0) gives other controls (the input is used)."""
    scen = wb.load_problem("cstr").scenario()
    prob = scen.build()
    nlp = build_nlp(prob, "embedded")
    instances, results = record_solves(nlp, prepared(nlp, "riccati-newton", jit=False), replay_instances(prob, scen, 2))
    fn = export_function(nlp, "riccati-newton", {"jit": False})
    assert fn.name_in() == ["x0", "reference", "params", "u_prev", "warm_start"]
    lay = InputLayout.of(nlp)
    for (p, w0), r in zip(instances, results):
        x0, ref, params, u_prev = lay.split(p)
        assert np.array_equal(u_prev, p[prob.parameter_slices["previous_control"]])
        u, info = fn(x0, ref, params, u_prev, w0)
        assert np.array_equal(np.asarray(u).ravel(), r.w) and int(np.asarray(info).ravel()[2]) == r.iterations
    other = np.asarray(fn(x0, ref, params, u_prev + [20.0, 2000.0], w0)[0]).ravel()
    assert np.max(np.abs(other - r.w)) > 1e-3
    with pytest.raises(ValueError, match=r"expected \d+ entries \[x0; reference; params; u_prev\]"):
        lay.split(p[:-1])


def test_the_cli_writes_the_folder_and_prints_the_times(tmp_path, capsys):
    out = tmp_path / "furuta"
    assert main(["export", "furuta", "--method", "embedded/riccati-newton", "--out", str(out), "--steps", "3",
                 "--no-build"]) == 0
    text = capsys.readouterr().out
    assert "furuta_riccati_newton_solve (3 instances)" in text and "not built" in text
    assert "Python: median" in text and "per solve" in text
    assert len(pd.read_csv(out / "instances.csv")) == 3 and not (out / "furuta_riccati_newton_example").exists()
    assert "## Build and run" in (out / "README.md").read_text()


def test_methods_whose_solve_is_not_one_function_are_refused_with_the_reason(tmp_path):
    with pytest.raises(ValueError, match="not one CasADi Function.*exportable: newton-compiled, riccati-newton"):
        wb.export("furuta", "embedded/ipopt", tmp_path)
    with pytest.raises(ValueError, match="not a method of 'furuta'; the exportable ones: .*riccati-newton"):
        wb.export("furuta", "embedded/newton", tmp_path)
    with pytest.raises(ValueError, match="name: must be a C identifier"):
        wb.export("furuta", "riccati-newton", tmp_path, name="3-x")
    with pytest.raises(ValueError, match="steps"):
        wb.export("furuta", "riccati-newton", tmp_path, steps=0)
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="is a file"):
        wb.export("furuta", "riccati-newton", tmp_path / "file")
    assert main(["export", "furuta", "--method", "constrained/ipopt", "--out", str(tmp_path)]) == 2


def test_the_comparison_json_is_unchanged_unless_c_timing_is_asked():
    comp = wb.compare("cartpole", methods="embedded/newton-compiled", steps=2, progress=False, jit=False)
    assert all(not any(k.startswith("c_") for k in r) for r in comp.summary["results"])
    assert "c_timing" not in comp.config and "t_C" not in comp.text()


@needs_c
def test_the_comparison_reports_the_c_time_of_exportable_methods(pendulum_file, tmp_path):
    comp = wb.compare(str(pendulum_file), methods="constrained/ipopt,embedded/newton-compiled", steps=4,
                      progress=False, c_timing=True, out=tmp_path / "cmp")
    rows = {r["method"]: r for r in comp.summary["results"]}
    assert rows["constrained/ipopt"]["c_time_median_s"] is None
    assert rows["embedded/newton-compiled"]["c_time_median_s"] > 0
    row = next(r for r in comp.rows if r.method == "embedded/newton-compiled")
    assert row.c_timing["c_max_control_difference"] <= CHECK_TOLERANCE
    saved = json.loads((tmp_path / "cmp" / "summary.json").read_text())["summary"]
    assert [wb.MethodRow.from_dict(r).c_timing for r in saved] == [r.c_timing for r in comp.rows]  # read back
    assert "t_C [µs]" in comp.text()
    assert "C median [µs]" in (tmp_path / "cmp" / "report.md").read_text()
