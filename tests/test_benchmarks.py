"""The benchmark scripts run and write the JSON their docstrings specify (tiny sizes, virtual
machine; the timings themselves are never tested)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, *args: str) -> None:
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], capture_output=True, text=True,
                         cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]


def test_rhc_step_writes_rows_with_ratios(tmp_path):
    path = tmp_path / "rhc.json"
    _run("rhc_step.py", "--problems", "furuta", "--scenario", "default", "--steps", "3", "--no-jit",
         "--methods", "constrained/ipopt,embedded/gradient-newton,embedded/newton-compiled", "--json", str(path))
    rows = json.loads(path.read_text())["rows"]
    keys = {"problem", "formulation", "solver", "median_s", "p95_s", "ratio_vs_constrained_ipopt", "cost_gap_median"}
    assert rows and all(keys <= set(r) for r in rows)
    methods = {(r["formulation"], r["solver"]) for r in rows}
    assert {("constrained", "ipopt"), ("embedded", "gradient-newton"), ("embedded", "newton-compiled")} <= methods
    ipopt = next(r for r in rows if (r["formulation"], r["solver"]) == ("constrained", "ipopt"))
    for r in rows:  # every ratio is IPOPT's median over the row's, measured in this one run
        assert r["ratio_vs_constrained_ipopt"] == pytest.approx(ipopt["median_s"] / r["median_s"])
    newton = next(r for r in rows if r["solver"] == "newton-compiled")
    assert newton["cost_gap_median"] <= 1e-6  # the fast method reaches the same optimum


def test_closed_loop_writes_runs_with_real_time_factors(tmp_path):
    path = tmp_path / "cl.json"
    _run("closed_loop.py", "--only", "C_F=0", "--steps", "30", "--no-breakdown", "--solver-options",
         '{"jit": false}', "--json", str(path))
    runs = json.loads(path.read_text())["runs"]
    keys = {"scenario", "steps", "wall_time_s", "simulated_time_s", "real_time_factor", "cycle_median_s"}
    assert [r["loop"] for r in runs] == ["python", "compiled"]
    for r in runs:
        assert keys <= set(r) and r["steps"] == 30 and r["status"] == "completed"
        assert r["real_time_factor"] > 0 and abs(r["simulated_time_s"] - 30 * r["dt"]) < 1e-12
    assert runs[1]["max_abs_deviation_q_vs_simulate"] < 1e-9


def test_horizon_scaling_writes_rows_skips_with_reasons_and_plots(tmp_path):
    path = tmp_path / "hs.json"
    _run("horizon_scaling.py", "--furuta-horizons", "6,14", "--scara-horizons", "", "--steps", "2", "--no-jit",
         "--methods", "constrained/ipopt,constrained/fatrop,embedded/newton-compiled,embedded/riccati-newton",
         "--json", str(path))
    out = json.loads(path.read_text())
    keys = {"problem", "horizon", "formulation", "solver", "build_s", "median_s", "p95_s", "cost_gap_median",
            "success_rate"}
    rows = out["rows"]
    assert rows and all(keys <= set(r) for r in rows)
    assert {(r["horizon"], r["solver"]) for r in rows} == {(6, "ipopt"), (6, "fatrop"), (6, "newton-compiled"),
                                                           (6, "riccati-newton"), (14, "ipopt"), (14, "fatrop"),
                                                           (14, "riccati-newton")}
    skipped = [s for s in out["skipped"] if s["method"] == "embedded/newton-compiled"]
    assert [s["horizon"] for s in skipped] == [14] and "up to HL = 12" in skipped[0]["reason"]
    assert all(r["success_rate"] == 1.0 and r["cost_gap_median"] <= 1e-6 for r in rows)
    assert (tmp_path / "hs.png").stat().st_size > 0
    assert "14" in out["summary"]["furuta"]["per_horizon"] or 14 in out["summary"]["furuta"]["per_horizon"]


def test_cold_start_writes_the_rows_of_the_issue(tmp_path):
    path = tmp_path / "cs.json"
    _run("cold_start.py", "--horizons", "8", "--seeds", "2", "--no-jit", "--budget", "30", "--json", str(path))
    out = json.loads(path.read_text())
    keys = {"problem", "horizon", "method", "start", "seeds", "success_rate", "iterations_median",
            "solve_time_median_s"}
    rows = out["rows"]
    assert rows and all(keys <= set(r) for r in rows)
    assert {r["problem"] for r in rows} == {"furuta", "cartpole"} and {r["start"] for r in rows} == {"zeros", "random"}
    assert {"constrained/ipopt", "constrained/fatrop"} <= {r["method"] for r in rows}
    assert all(r["seeds"] == 2 and r["horizon"] == 8 for r in rows)
    riccati = [r for r in rows if r["method"].startswith("embedded/riccati-newton")]
    assert riccati and all(0.0 <= r["success_rate"] <= 1.0 for r in rows)
    assert out["newton_budget"] == 30 and all("(max_iter 30)" in r["method"] for r in riccati)
    assert all(m["solver_options"]["max_iter"] == 30 for m in out["methods"] if m["solver"] == "riccati-newton")
    assert len(out["summary"]) == 4  # two problems × two starts at the one horizon


def test_the_reference_loop_is_compiled_with_the_projects_command():
    """benchmarks/reference_loop.py stands apart from the workbench, but the real-time ratio is
    of the two designs: it must not lose or gain by compiler options."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import reference_loop
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    from workbench.core.compile import CODE_FLAGS, FAST_FLAGS
    assert tuple(reference_loop.FLAGS) == FAST_FLAGS + CODE_FLAGS
