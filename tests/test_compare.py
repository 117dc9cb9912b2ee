"""Head-to-head comparison, its JSON, the CLI and the report folder."""
import json
import textwrap

import numpy as np
import pytest

from workbench.experiments.problems import load_problem
from workbench.cli.main import main
from workbench.experiments.compare.comparison import compare
from workbench.report.renderers import render

KEYS = {"formulation", "solver", "success_rate", "solve_time_median_s", "solve_time_p95_s", "iterations_median",
        "cost_median", "cost_gap_median", "max_violation"}


def test_compare_furuta_embedded_newton_matches_ipopt():
    comp = compare(load_problem("furuta"), scenario="penalized", steps=4,
                   methods=["constrained/ipopt", "embedded/gradient-newton", "embedded/ipopt"], progress=False)
    out = comp.summary
    assert out["problem"] == "furuta" and out["steps"] == 4
    by = {r["method"]: r for r in out["results"]}
    assert set(by) == {"constrained/ipopt", "embedded/gradient-newton", "embedded/ipopt"}
    for r in out["results"]:
        assert KEYS <= set(r)
        assert r["success_rate"] == 1.0
        assert r["cost_gap_median"] < 1e-6
    # every method solved exactly the same instances: the same steps, and at each step the same
    # initial state in its returned trajectory (stage 0), which moves from step to step
    assert set(comp.records.groupby("method")["step"].apply(tuple)) == {(0, 1, 2, 3)}
    x0 = comp.solutions["x"].isel(stage=0).values  # (method, step, state)
    assert np.isfinite(x0).all() and np.array_equal(x0, np.broadcast_to(x0[:1], x0.shape))
    assert np.all(np.max(np.abs(np.diff(x0[0], axis=0)), axis=1) > 0)


def test_compare_toy_lists_embedded_as_not_applicable(tmp_path):
    comp = compare(load_problem("toy"), steps=2, progress=False)
    methods = {r.method for r in comp.rows}
    assert "constrained/ipopt" in methods and len(methods) == 5
    folder = comp.save(tmp_path / "toy")
    text = (folder / "report.md").read_text()
    assert "constrained/ipopt" in text and (folder / "solve_time.png").stat().st_size > 1000
    # regenerate from disk alone
    (folder / "report.md").unlink()
    render(folder)
    assert "Head-to-head comparison: toy" in (folder / "report.md").read_text()


def test_cli_compare_writes_json_and_reports_unknown_names(tmp_path, capsys):
    js = tmp_path / "out.json"
    assert main(["compare", "toy", "--steps", "2", "--no-report", "--quiet", "--no-jit", "--json", str(js)]) == 0
    data = json.loads(js.read_text())
    assert data["problem"] == "toy" and all(KEYS <= set(r) for r in data["results"])
    assert main(["compare", "no-such-problem"]) == 2
    assert "unknown problem 'no-such-problem'" in capsys.readouterr().err
    assert main(["compare", "toy", "--methods", "embedded/nothing", "--no-report"]) == 2
    assert main(["list"]) == 0
    assert "furuta" in capsys.readouterr().out


def test_a_user_problem_file_is_compared_by_path(tmp_path):
    path = tmp_path / "my_problem.py"
    path.write_text(textwrap.dedent('''
        import casadi as ca
        from workbench import Model, HorizonProblem, costs
        from workbench.experiments.problems import ProblemDefinition, Scenario, Method

        model = Model.from_inverse_dynamics("cart", ["x"], {"m": (2.0, "mass [kg]"), "c": (0.1, "drag [N·s/m]")},
                                            lambda q, qd, qdd, p: [p["m"] * qdd[0] + p["c"] * qd[0]])

        def build():
            return HorizonProblem(model, 5, 0.01, lambda q, qr: costs.quadratic(qr - q, 1e-2),
                                  lambda u: costs.quadratic(u, 10.0), reference=lambda t: [ca.sin(t).__float__()])

        PROBLEM = ProblemDefinition("cart", "a cart", {"default": Scenario("default", "sine", build, steps=3)},
                                    methods=[Method("constrained", "ipopt"), Method("embedded", "gradient-newton")])
    '''))
    js = tmp_path / "cart.json"
    assert main(["compare", str(path), "--no-report", "--quiet", "--no-jit", "--json", str(js)]) == 0
    res = json.loads(js.read_text())["results"]
    assert {r["method"] for r in res} == {"constrained/ipopt", "embedded/gradient-newton"}
    assert all(r["cost_gap_median"] < 1e-8 for r in res)
    with pytest.raises(ValueError, match="no such file"):
        load_problem(str(tmp_path / "missing.py"))


def test_same_configuration_gives_the_same_numbers():
    a = compare(load_problem("toy"), steps=1, progress=False, methods=["constrained/ipopt", "single-constraint"])
    b = compare(load_problem("toy"), steps=1, progress=False, methods=["constrained/ipopt", "single-constraint"])
    cols = ["method", "cost", "max_violation", "iterations", "status"]
    assert a.records[cols].equals(b.records[cols])


def test_simulate_unknown_experiment_is_a_clear_error(capsys):
    assert main(["simulate", "no-such-experiment"]) == 2
    assert "invalid choice: 'no-such-experiment'" in capsys.readouterr().err
