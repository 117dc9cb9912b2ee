"""A comparison's solutions and records: Comparison.solutions (xarray), solutions.nc, the per-step
records of --json, the gap reference (successful at violation ≤ 1e-9), no NaN reported as a cost,
jit="auto" with a persistent compile cache (--cache-dir) and the compile budget."""
from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pandas as pd
import pytest
import xarray as xr

import workbench as wb
from workbench.core.compile import compile_budget, compile_function, estimate_compile_time
from workbench.experiments.compare.records import add_cost_gaps, json_records, summarise
from workbench_problems.examples import point_robot

METHODS = ["constrained/ipopt", "embedded/riccati-newton", "embedded/gradient-descent"]


def _robot_definition(horizon: int = 8) -> wb.ProblemDefinition:
    def build():
        prob = point_robot.build(horizon=horizon)
        return prob
    return wb.ProblemDefinition("robot-small", "point robot, short horizon",
                                {"default": wb.Scenario("default", "HL 8", build, steps=3)})


@pytest.fixture(scope="module")
def comparison():
    return wb.compare(_robot_definition(), methods=METHODS, jit=False, progress=False)


def test_solutions_hold_every_returned_trajectory(comparison):
    ds, prob = comparison.solutions, point_robot.build(horizon=8)
    assert isinstance(ds, xr.Dataset)
    assert dict(ds.sizes) == {"method": 3, "step": 3, "stage": 8, "state": 4, "control": 2}
    assert list(ds.state.values) == ["x", "y", "dx", "dy"] and list(ds.method.values) == METHODS
    rec = comparison.records
    for name in METHODS:
        for k in range(3):
            r = rec[(rec.method == name) & (rec.step == k)].iloc[0]
            sel = ds.sel({"method": name, "step": k})  # a dim named "method": sel() takes it as a dict
            assert float(sel.cost) == pytest.approx(r.cost) and bool(sel.success) == r.success
            assert float(sel.violation) == r.max_violation and str(sel.status.values) == r.status
            assert int(sel.iterations) == r.iterations and float(sel.solve_time_s) == r.wall_time_s
            assert np.all(np.isnan(sel.u.values[prob.n_controls:]))  # no control at the last `order` points
    # stage 0 is each instance's initial state, the same for every method; step 0 starts at the initial_state
    x0 = ds.x.sel(stage=0).values
    assert np.allclose(x0, x0[:1]) and np.allclose(x0[0, 0], prob.start_state())
    # the last stage is (q(HL), q̇(M+1)): q(HL) = q(M+1) + Δt q̇(M+1)
    x = ds.x.sel({"method": "constrained/ipopt", "step": 0}).values
    assert np.allclose(x[-1, :2], x[-2, :2] + prob.dt * x[-2, 2:]) and np.allclose(x[-1, 2:], x[-2, 2:])


def test_the_returned_trajectory_checks_against_the_problems_own_constraints(comparison):
    """The README's example: the obstacle and the force box on a method's returned trajectory, read from
    Comparison.solutions alone."""
    ds = comparison.solutions.sel({"method": "embedded/riccati-newton"})
    q, u = ds.x.sel(state=["x", "y"]).values, ds.u.values
    clearance = np.sum((q[:, 1:] - point_robot.CENTRE) ** 2, axis=-1) - point_robot.RADIUS ** 2  # q(2..HL)
    assert bool(ds.success.all()) and clearance.min() >= -1e-6
    assert np.nanmax(np.abs(u)) <= point_robot.F_MAX + 1e-6
    assert clearance.min() < 1e-3  # the obstacle is active: the check is not vacuous


def test_saved_folder_and_json_carry_the_solutions_and_the_records(comparison, tmp_path):
    folder = comparison.save(tmp_path / "cmp")
    with xr.open_dataset(folder / "solutions.nc") as saved:
        assert np.allclose(saved.x.values, comparison.solutions.x.values, equal_nan=True)
        assert list(saved.status.values.ravel()) == list(comparison.solutions.status.values.ravel())
    summary = json.loads((folder / "summary.json").read_text())
    assert set(summary["records"]) == set(METHODS)
    first = summary["records"]["constrained/ipopt"][0]
    assert set(first) == {"step", "success", "status", "cost", "violation", "iterations", "solve_time_s", "cost_gap"}
    assert len(summary["records"]["embedded/riccati-newton"]) == 3
    assert summary["results"][0]["failure"] == "" and "gap_reference_relaxed_steps" in summary["results"][0]
    failing = next(r for r in comparison.rows if r.method == "embedded/gradient-descent")
    assert failing.success_rate == 0 and failing.failure.endswith("(3 of 3 steps)")
    assert "failures:" in comparison.text() and "embedded/gradient-descent: " in comparison.text()


def _records(rows):
    return pd.DataFrame([{"method": m, "step": k, "success": ok, "status": "s", "message": "", "max_abs_control": 0.0,
                          "cost": c, "max_violation": v, "iterations": 1, "wall_time_s": 1e-3, "solver_time_s": 1e-3}
                         for m, k, ok, c, v in rows])


def test_gap_reference_is_the_best_strictly_feasible_success():
    rec = add_cost_gaps(_records([
        ("relaxed", 0, True, 0.999999, 5e-8),   # succeeded 2e-6 outside a wall: below the true optimum
        ("exact", 0, True, 1.0, 1e-12),
        ("failed", 0, False, 0.5, 1e-12),       # failures never serve as reference
        ("relaxed", 1, True, 2.0, 5e-8),        # no method at ≤ 1e-9: the best successful one, said so
        ("exact", 1, True, 2.1, 3e-8),
        ("relaxed", 2, False, np.nan, 0.0),     # nobody succeeded: no gap, no NaN as a cost
        ("exact", 2, False, 3.0, 0.0)]))
    ref = rec.set_index(["method", "step"])
    assert ref.loc[("exact", 0), "cost_gap"] == 0 and ref.loc[("relaxed", 0), "cost_gap"] == pytest.approx(-1e-6)
    assert ref.loc[("exact", 0), "gap_reference"] == "strict"
    assert ref.loc[("exact", 1), "gap_reference"] == "successful"
    assert ref.loc[("exact", 1), "cost_gap"] == pytest.approx(0.05)
    assert ref.loc[("exact", 2), "gap_reference"] == "none" and math.isnan(ref.loc[("exact", 2), "cost_gap"])

    class R:
        def __init__(self, name):
            self.method, self.nlp, self.build_time = wb.Method(name, "ipopt", label=name), _Label(), 0.0
    rows = {r.method: r for r in summarise(rec, [R("relaxed"), R("exact")])}
    assert rows["exact"].gap_reference_relaxed_steps == 1 and rows["relaxed"].cost_median == pytest.approx(1.5)
    records = json_records(rec)
    assert records["relaxed"][2]["cost"] is None and records["relaxed"][2]["cost_gap"] is None
    assert json.dumps(records)  # strict JSON: no NaN anywhere


class _Label:
    def label(self):
        return "constrained"


def test_jit_auto_builds_where_it_pays_and_names_the_cache(tmp_path):
    comp = wb.compare(_robot_definition(), methods=METHODS[:2], steps=2, progress=False, cache_dir=tmp_path / "cc")
    assert comp.config["jit"] == "auto" and comp.config["compile_cache"] == str(tmp_path / "cc")
    how = {m["name"]: m["jit"] for m in comp.config["methods"]}
    assert all(h.startswith(("vm", "auto: vm", "compiled")) and "auto" in h for h in how.values()), how
    assert "JIT auto (" in comp.text() and str(tmp_path / "cc") in comp.text().splitlines()[0]
    assert all(r.success_rate == 1 for r in comp.rows)
    with pytest.raises(ValueError, match="jit: expected 'auto', True, False or None"):
        wb.compare(_robot_definition(), jit="sometimes")


def test_compile_budget_compiles_only_what_fits_and_always_loads_the_cache(tmp_path):
    x = ca.SX.sym("x", 3)
    fn = ca.Function("budget_probe", [x], [ca.sin(x) * ca.dot(x, x)])
    with compile_budget(0.0) as log:
        same, info = compile_function(fn, cache=tmp_path)
    assert same is fn and info.mode == "vm" and "more than the 0.0 s its solves would save" in info.reason
    assert log == [info] and not list(tmp_path.glob("*.so"))  # no C generated, nothing compiled
    compiled, first = compile_function(fn, cache=tmp_path)
    assert first.mode in ("compiled", "memory") and float(compiled(np.ones(3))[0]) == pytest.approx(3 * np.sin(1.0))
    with compile_budget(0.0):
        _, again = compile_function(fn, cache=tmp_path)
    assert again.mode in ("cached", "memory")  # a cached library always loads, whatever the budget
    assert estimate_compile_time(2_000_000, ("-O1",), tmp_path) > estimate_compile_time(20_000, ("-O1",), tmp_path)


def test_cli_cache_dir_and_jit_flags(tmp_path, capsys):
    from workbench.cli.main import main
    code = main(["compare", "cartpole", "--methods", "constrained/ipopt", "--steps", "1", "--no-jit", "--quiet",
                 "--cache-dir", str(tmp_path / "cache"), "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0 and "JIT off for every method" in out
    assert (tmp_path / "out" / "solutions.nc").is_file()


def test_the_readme_example_runs_and_checks_what_it_says(monkeypatch, tmp_path):
    """The README's general optimal-control example, executed as written (its compile cache in tmp)."""
    from pathlib import Path
    import re
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", readme, flags=re.S) if "comp.solutions.sel" in b)
    monkeypatch.setenv("WORKBENCH_CACHE", str(tmp_path))
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)  # its asserts are the check
    assert set(scope["comp"].solutions.method.values) == {"constrained/ipopt", "embedded/riccati-newton",
                                                          "embedded/newton-compiled"}
