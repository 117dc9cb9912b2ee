"""The Python API under the CLI: the same runs, the same JSON; typed options; results that save."""
from __future__ import annotations

import json

import pytest

import workbench as wb
from workbench.cli.main import main
from workbench.core.io import to_jsonable


def _same_but_timings(a, b, path=""):
    """Equal dicts/lists, timings aside."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            # timings, and what is decided by timings (the verdict's fastest method and ratio), aside
            if not any(t in k for t in ("time", "wall", "build", "elapsed", "verdict")):
                _same_but_timings(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_but_timings(x, y, f"{path}[{i}]")
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_compare_summary_is_what_the_cli_writes(tmp_path):
    comp = wb.compare("toy", steps=3, jit=False, progress=False)
    js = tmp_path / "toy.json"
    assert main(["compare", "toy", "--steps", "3", "--no-jit", "--quiet", "--no-report", "--json", str(js)]) == 0
    _same_but_timings(to_jsonable(comp.summary), json.loads(js.read_text()))
    assert set(comp.summary) == {"problem", "scenario", "steps", "results", "not_applicable", "feasibility_tol",
                                 "records", "verdict"}
    assert [len(v) for v in comp.summary["records"].values()] == [3] * len(comp.rows)  # one list per method
    assert {"fastest", "ratio_vs_constrained_ipopt", "cost_gap", "failed"} == set(comp.summary["verdict"])


def test_run_experiment_summary_is_what_simulate_writes(tmp_path):
    res = wb.run_experiment("furuta-adaptive-rhc", steps=60, compare_adaptive=True, progress=False, figures=False)
    js = tmp_path / "far.json"
    assert main(["simulate", "furuta-adaptive-rhc", "--steps", "60", "--compare-adaptive", "--quiet", "--no-report",
                 "--no-figures", "--json", str(js)]) == 0
    _same_but_timings(to_jsonable(res.summary), json.loads(js.read_text()))
    assert set(res.logs) == {"adaptive", "non_adaptive"} and res.log is res.logs["adaptive"]
    assert res.log.steps == 60 and res.options.steps == 60 and res.options.compare_adaptive
    assert 3 <= len(res.text().splitlines()) <= 15


def test_unknown_option_names_it_and_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"stepz: not an option of experiment 'furuta-adaptive-rhc' \(did you mean "
                                         r"'steps'\?\); known: .*compare_adaptive"):
        wb.run_experiment("furuta-adaptive-rhc", stepz=3)
    text = wb.experiment_options("furuta-adaptive-rhc")
    assert "steps = 4000: number of control steps" in text and "dt = 0.001 [s]" in text


def test_a_saved_result_carries_its_configuration_and_report(tmp_path):
    res = wb.run_experiment("vdp-saturation", steps=300, progress=False)
    folder = res.save(tmp_path / "sat")
    cfg = json.loads((folder / "config.json").read_text())
    assert cfg["kind"] == "simulation" and cfg["options"]["steps"] == 300 and cfg["options"]["antiwindup"] is True
    assert json.loads((folder / "summary.json").read_text()) == json.loads(json.dumps(to_jsonable(res.summary)))
    assert {"log_adaptive.nc", "metrics.json", "table.txt", "report.md", "report.html"} <= {p.name for p in folder.iterdir()}
    assert any(p.name.startswith("adaptive_") and p.suffix == ".png" for p in folder.iterdir())
