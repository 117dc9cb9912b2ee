"""A comparison's rows are typed, its JSON is made from them, and its text is written once: the
terminal and a report regenerated from disk render the same rows the same way."""
from __future__ import annotations

import dataclasses
import json
import math

import pytest

from workbench.core.io import to_jsonable
from workbench.experiments.compare.comparison import compare
from workbench.experiments.problems import load_problem
from workbench.report.comparison_text import (RESULT_KEYS, MethodRow, not_applicable, ranking_table, rows_of,
                                              summary_table, verdict_line)

ROW = {"method": "embedded/x", "formulation": "embedded", "solver": "x", "success_rate": 1.0,
       "solve_time_median_s": 2e-5, "solve_time_p95_s": 3e-5, "solve_time_min_s": 1e-5, "solver_time_median_s": None,
       "iterations_median": 2.0, "cost_median": 0.5, "cost_gap_median": None, "cost_gap_max": None,
       "max_violation": 0.0, "build_time_s": 0.1, "max_abs_control_median": 1.0}


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    comp = compare(load_problem("toy"), steps=2, progress=False, jit=False)
    return comp, comp.save(tmp_path_factory.mktemp("toy") / "toy")


def test_the_json_is_made_from_the_typed_rows(toy):
    comp, folder = toy
    assert all(isinstance(r, MethodRow) for r in comp.rows)
    assert comp.summary["results"] == [r.result() for r in comp.rows]
    saved = json.loads((folder / "summary.json").read_text())
    # the contract: the "results" keys in their order; summary.json's rows are the fields, in order
    assert [list(r) for r in saved["results"]] == [list(RESULT_KEYS)] * len(comp.rows)
    fields = [f.name for f in dataclasses.fields(MethodRow) if f.name != "c_timing"]  # C keys only when timed in C
    assert [list(r) for r in saved["summary"]] == [fields] * len(comp.rows)
    same = [to_jsonable(r.as_dict()) for r in rows_of(saved["summary"])]
    assert same == [to_jsonable(r.as_dict()) for r in comp.rows]  # read back: the same rows (NaN → null → NaN)


def test_terminal_and_report_say_the_same(toy):
    comp, folder = toy
    back = rows_of(json.loads((folder / "summary.json").read_text())["summary"])
    assert ranking_table(back) == ranking_table(comp.rows)
    text, md = comp.text(), (folder / "report.md").read_text()
    assert "\n".join(ranking_table(comp.rows)) in text
    line = comp.verdict_line()
    assert line.startswith("verdict: fastest converged method") and line in text
    assert "V" + line[1:] in md  # the report states the same verdict
    title, items = not_applicable(comp.skipped)
    assert title == "not applicable (1 pair):" and items == ["embedded/* — a static problem has no dynamics to embed "
                                                             "in the cost"]
    assert all(f"  {i}" in text and f"- {i}" in md for i in items)


def test_a_missing_number_reads_back_as_nan_and_renders_as_such():
    row = MethodRow.from_dict(ROW)
    assert math.isnan(row.cost_gap_median) and math.isnan(row.solver_time_median_s)
    assert ranking_table([row])[2].split()[-2:] == ["—", "0"]  # a number that does not exist is a dash, never "nan"
    header, cells = summary_table([row], {"embedded/x": True})
    assert cells[0][header.index("gap median")] == "n/a" and cells[0][header.index("solver's own median [µs]")] == "n/a"
    old = {k: v for k, v in ROW.items() if k not in ("solve_time_min_s", "cost_gap_max")}  # a folder saved earlier
    assert math.isnan(MethodRow.from_dict(old).solve_time_min_s)


def test_a_row_that_is_not_a_row_is_named():
    with pytest.raises(ValueError, match="method missing"):
        MethodRow.from_dict({k: v for k, v in ROW.items() if k != "method"})
    with pytest.raises(ValueError, match="'embedded/x': cost_median is not a number: 'cheap'"):
        MethodRow.from_dict({**ROW, "cost_median": "cheap"})


def test_verdict_line_without_a_reference_or_a_winner():
    row = MethodRow.from_dict(ROW)
    v = {"fastest": "embedded/x", "ratio_vs_constrained_ipopt": None, "cost_gap": None, "failed": []}
    assert verdict_line(v, [row]) == ("verdict: fastest converged method embedded/x (20 µs per solve, "
                                      "constrained/ipopt did not run, cost gap n/a); every method converged")
    none = {"fastest": None, "ratio_vs_constrained_ipopt": None, "cost_gap": None, "failed": ["embedded/x"]}
    assert verdict_line(none, [row]) == "verdict: no method converged on every step; failed: embedded/x"
    assert verdict_line(None, [row]) == ""
