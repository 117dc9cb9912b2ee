"""The runs above the core hand back typed results (study, sweep, identification), the API runs an
experiment from typed options, and the pieces the CLI and the benchmarks use check their arguments."""
from __future__ import annotations

import json
import math

import pytest

import workbench as wb

SWEEP = """
[sweep]
name = "tiny"
kind = "compare"
jit = false
[grid]
problem = ["toy"]
scenario = ["default"]
method = ["constrained/ipopt", "constrained/sqp-osqp"]
steps = [2]
"""


def test_run_experiment_from_typed_options_is_the_same_run():
    cls = wb.list_experiments()["vdp-saturation"].options
    typed = wb.run_experiment("vdp-saturation", cls.create(steps=120), progress=False, figures=False)
    keywords = wb.run_experiment("vdp-saturation", steps=120, progress=False, figures=False)
    assert typed.options == keywords.options and typed.options.steps == 120
    untimed = [{k: v for k, v in r.summary.items() if k != "wall_time_s"} for r in (typed, keywords)]
    assert untimed[0] == untimed[1] and untimed[0]["steps"] == 120
    with pytest.raises(ValueError, match="either as one .* or as keywords, not both"):
        wb.run_experiment("vdp-saturation", cls.create(steps=3), steps=4)
    with pytest.raises(ValueError, match="options: expected a .*, got IdentifyOptions"):
        wb.run_experiment("vdp-saturation", wb.IdentifyOptions())


def test_observe_closed_loops_sees_every_loop_before_it_runs():
    seen_before = []
    with wb.observe_closed_loops(lambda call: seen_before.append((call.stepper, call.log))) as loops:
        res = wb.run_experiment("furuta-adaptive-rhc", steps=20, compare_adaptive=True, progress=False, figures=False)
    assert seen_before == [("python", None), ("python", None)]  # called before the loop ran
    assert [c.log for c in loops] == [res.logs["adaptive"], res.logs["non_adaptive"]]
    assert all(c.log.steps == 20 and c.plant is not None and c.controller is not None for c in loops)
    res2 = wb.run_experiment("vdp-saturation", steps=10, progress=False, figures=False)
    assert len(loops) == 2 and res2.log.steps == 10  # outside the block nothing is recorded
    with pytest.raises(ValueError, match="before: expected a callable"):
        wb.observe_closed_loops(3)


def test_a_study_returns_a_typed_result_that_resumes_and_saves(tmp_path):
    study = wb.list_studies()["vdp-filters-vs-ukf"]
    options = study.options.create(methods=("fpi-2",), conditions=("no noise",), seeds=1, workers=1, t_end=0.4,
                                   transient=0.1)
    first = wb.run_study("vdp-filters-vs-ukf", options, out=tmp_path / "s", progress=False)
    assert isinstance(first, wb.StudyResult) and first.study == "vdp-filters-vs-ukf" and first.options == options
    assert first.folder == tmp_path / "s" and (first.computed, first.reused) == (1, 0)
    assert first.summary == json.loads((first.folder / "study.json").read_text())
    cell = first.aggregate["true"]["no noise"]["fpi-2"]
    assert cell["runs"] == 1 and math.isfinite(cell["mae_q"]["mean"])
    again = wb.run_study("vdp-filters-vs-ukf", out=tmp_path / "s", progress=False, **options.to_dict())
    assert (again.computed, again.reused) == (0, 1) and again.aggregate == first.aggregate
    copy = first.save(tmp_path / "copy")
    assert (copy / "study.json").read_text() == (first.folder / "study.json").read_text()
    assert (copy / "report.md").read_text().startswith("# Study: vdp-filters-vs-ukf")


def test_a_sweep_is_planned_run_and_read_through_the_api(tmp_path):
    out = tmp_path / "sw"
    plan = wb.plan_sweep(SWEEP, out=out)
    assert plan.folder == out and [done for _, _, done in plan.runs()] == [False, False]
    res = wb.run_sweep(plan.spec, out=out, serial=True, progress=False, report=False)
    assert isinstance(res, wb.SweepResult) and res.name == "tiny"
    assert (res.total, res.skipped, res.computed, res.errors, res.lost, res.interrupted) == (2, 0, 2, 0, 0, False)
    assert res.summary["computed"] == 2 and res.text().startswith("sweep tiny: 2 runs; 0 already done, 2 computed")
    assert [done for _, _, done in wb.plan_sweep(SWEEP, out=out).runs()] == [True, True]
    table = wb.load_sweep(out)
    assert sorted(table["method"]) == ["constrained/ipopt", "constrained/sqp-osqp"]
    assert (table["success_rate"] == 1.0).all()
    with pytest.raises(ValueError, match="not a sweep folder"):
        wb.load_sweep(tmp_path)


def test_identify_returns_a_typed_result(tmp_path):
    wb.run_experiment("robot3-pso-offline", iterations=5, samples=20, out=tmp_path / "r3", progress=False,
                      figures=False)
    res = wb.identify("robot3", tmp_path / "r3", method="lsq", samples=60, progress=False)
    assert isinstance(res, wb.IdentificationResult) and res.model == "robot3" and res.log.name == "log_teaching.nc"
    assert res.options.method == "lsq" and list(res.methods) == ["lsq"]
    assert max(abs(e) for e in res.summary["relative_errors"].values()) < 1e-6  # exact data: the true parameters
    assert res.identified == res.summary["identified"] and res.identifiability.rank == len(res.identified)
    typed = wb.identify("robot3", tmp_path / "r3", wb.IdentifyOptions(method="lsq", samples=60), progress=False)
    assert typed.summary["identified"] == res.summary["identified"]
    with pytest.raises(ValueError, match="model: expected the name"):
        wb.identify(3, tmp_path)
    with pytest.raises(ValueError, match="log: expected a path"):
        wb.identify("robot3", None)


def test_the_small_helpers_check_their_arguments(tmp_path):
    with pytest.raises(ValueError, match="path: .* is a folder"):
        wb.write_json(tmp_path, {})
    with pytest.raises(ValueError, match="does not exist"):
        wb.write_json(tmp_path / "no" / "x.json", {})
    path = wb.write_json(tmp_path / "x.json", {"a": float("nan")})
    assert json.loads(path.read_text()) == {"a": None}
    with pytest.raises(ValueError, match="no such folder"):
        wb.render_report(tmp_path / "missing")
    with pytest.raises(ValueError, match="jit: expected 'auto', True, False or None"):
        wb.compare("toy", jit="yes")
    assert isinstance(wb.jit_available(), bool) and isinstance(wb.compile_log(), list)
    assert {"python", "casadi", "cpu_count"} <= set(wb.machine_info())
    assert [p.name for p in wb.list_problems()] == sorted(p.name for p in wb.list_problems())
    assert "furuta" in {p.name for p in wb.list_problems()}
