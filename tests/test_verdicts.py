"""One Verdict type and one set of judge combinators: the margin rule, readings, missing runs —
and judges that are pure functions of numbers, so each is tested on synthetic numbers on both
sides of its threshold (the comparison's convergence, a study's claims, the thesis audit's)."""
from __future__ import annotations

import math

import pytest

from workbench.experiments.compare.verdict import comparison_verdict, converged
from workbench.experiments.grid.claims import EachOf, FirstCompleted, GrowsMost, Outperforms, judge_claims
from workbench.experiments.thesis import judges
from workbench.experiments.thesis.claims import CLAIMS
from workbench.experiments.thesis.reproduce import ROW_VERDICT, VERDICTS
from workbench.experiments.verdicts import (DEPENDS, FAILS, HOLDS, MARGIN, MISSING, NOT_TESTABLE, Verdict, all_hold,
                                            better, over_readings)


def test_a_verdict_is_one_of_five_outcomes_with_its_reason_and_numbers():
    v = Verdict.check(True, "f = 140", "≈ = within (120, 160)", f=140.0)
    assert (v.outcome, v.holds, v.decided, v.numbers) == (HOLDS, True, True, {"f": 140.0})
    assert Verdict.check(False).holds is False
    untestable = Verdict.not_testable("the setup has no such signal")
    assert untestable.outcome == NOT_TESTABLE and untestable.holds is None and not untestable.decided
    assert Verdict.missing().reason == "missing runs" and Verdict.missing().outcome == MISSING
    with pytest.raises(ValueError, match="outcome: expected one of holds, fails"):
        Verdict("maybe")
    # a thesis row: missing reads "fails", the other outcomes as they are; the strings are the JSON's
    assert ROW_VERDICT == {HOLDS: "holds", FAILS: "fails", DEPENDS: "depends on reading", MISSING: "fails",
                           NOT_TESTABLE: NOT_TESTABLE}
    assert VERDICTS[:3] == ("holds", "fails", "depends on reading")


def test_the_margin_rule_is_five_percent():
    assert MARGIN == 1.05
    assert better(1.0, 1.06) and not better(1.0, 1.04) and not better(1.0, 1.05)
    assert better(1.0, 2.0, margin=1.5) and not better(1.0, 1.4, margin=1.5)
    from workbench.metrics.margin import tie
    from workbench.report.document import speed_ratio
    assert tie(1.0, 1.04) and tie(1.04, 1.0) and not tie(1.0, 1.06)  # the reports' "as fast" is the same rule
    assert speed_ratio(1.0, 1.04) == "as fast" and speed_ratio(1.0, 1.06) == "1.06× faster"


def test_readings_combine_into_holds_fails_or_depends():
    assert over_readings({"a": True, "b": True}).outcome == HOLDS
    assert over_readings({"a": False, "b": False}).outcome == FAILS
    mixed = over_readings({"a": True, "b": False}, "measured", " (the threshold)")
    assert mixed.outcome == DEPENDS and mixed.reading == "a: holds; b: fails (the threshold)"
    assert mixed.readings == {"a": HOLDS, "b": FAILS} and mixed.reason == "measured"
    assert over_readings({}).outcome == MISSING  # nothing to judge is not a vacuous "holds"
    assert over_readings({"a": True, "b": Verdict.missing()}).outcome == MISSING
    assert all_hold([Verdict.check(True), Verdict.check(True)]).outcome == HOLDS
    assert all_hold([Verdict.check(True), Verdict.check(False)]).outcome == FAILS
    assert all_hold([Verdict.check(True), Verdict.not_testable("no")]).outcome == MISSING
    assert all_hold([]).outcome == FAILS


@pytest.mark.parametrize("judge, below, above", [
    (lambda x: judges.above(x, 1.05, "G_β / G"), 1.04, 1.06),                          # costlier = > 5 % slower
    (lambda x: judges.below(x, 1.0, "single / sequential"), 1.01, 0.99),              # cheaper = ratio < 1
    (lambda x: judges.within([-x, 0.0], -0.5e-3, 0.5e-3, "error"), 0.51e-3, 0.49e-3),  # within 0.5 mm
    (lambda x: judges.within([x], 5.0, 20.0, "rate"), 4.9, 19.9),                     # between 5 and 20 rad/s
    (lambda x: judges.comparable([x, 1.0], [1.0, 1.0], 0.2, "rms"), 1.21, 1.19),      # within 20 % per joint
    (lambda x: judges.ratio_at_least(x, 1.0, 2.0, "time"), 1.99, 2.01),               # 2× cheaper or more
    (lambda x: judges.each_at_most_fraction([x, x], [1.0, 1.0], 0.1, "rms"), 0.11, 0.09),  # 10× below
    (lambda x: judges.below(x, 0.01, "worst", strict=False), 0.011, 0.009),           # every parameter within 1 %
    (lambda x: judges.better_everywhere({"mae": 1.0}, {"b": {"mae": x}}), 1.04, 1.06),  # the margin rule
])
def test_a_judge_is_a_function_of_numbers_on_both_sides_of_its_threshold(judge, below, above):
    assert isinstance(judge(above), Verdict) and judge(below).outcome == FAILS and judge(above).outcome == HOLDS
    assert judge(above).reason and judge(below).reason


def test_a_reading_whose_runs_failed_or_cannot_be_judged_is_missing_and_its_row_fails():
    from workbench.experiments.thesis.reproduce import judge
    reading = next(r for c in CLAIMS for r in c.readings if r.runs == ("toy",))
    failed = judge(reading, {}, {"toy": "RuntimeError: boom"})
    assert failed.outcome == MISSING and failed.reason == "run failed: RuntimeError: boom"
    unreadable = judge(reading, {"toy": type("R", (), {"summary": {}})()}, {})
    assert unreadable.outcome == MISSING and unreadable.reason.startswith("could not judge: KeyError")
    assert ROW_VERDICT[failed.outcome] == "fails"
    assert judges.ordering(None, 1.0, "x").outcome == NOT_TESTABLE   # a run stopped: nothing to order
    assert judges.claim_outcome([HOLDS, NOT_TESTABLE]) == HOLDS and judges.claim_outcome([HOLDS, FAILS]) == DEPENDS


def test_every_thesis_reading_judges_measured_numbers_into_a_verdict():
    assert len(CLAIMS) == 29 and all(c.readings and all(callable(r.evaluate) for r in c.readings) for c in CLAIMS)
    claim = next(c for c in CLAIMS if c.claim == "G_β (β = 1.1) is costlier")
    reading = next(r for r in claim.readings if r.runs == ("toy",))
    variants = {"single": {"correction_time_per_iteration_s": 1e-5, "corrections_per_iteration": 0.7,
                           "time_per_iteration_ratio_to_sequential": 0.5},
                "single-beta-1.1": {"correction_time_per_iteration_s": 1.2e-5, "corrections_per_iteration": 1.2,
                                    "time_per_iteration_ratio_to_sequential": 0.5}}
    toy = type("R", (), {"summary": {"variants": variants}})
    verdict = reading.evaluate({"toy": toy})
    assert verdict.outcome == HOLDS and "G_β / G 1.2 > 1.05" in verdict.reason and "G_β 1.2;" in verdict.reason
    variants["single-beta-1.1"]["correction_time_per_iteration_s"] = 1.04e-5   # within the 5 % margin: a tie
    assert reading.evaluate({"toy": toy}).outcome == FAILS


def test_a_comparison_judges_convergence_with_the_same_verdicts():
    rows = [{"method": "a", "success_rate": 1.0, "max_violation": 1e-9, "solve_time_median_s": 2e-5,
             "cost_gap_median": 0.0},
            {"method": "b", "success_rate": 0.9, "max_violation": 1e-9, "solve_time_median_s": 1e-5},
            {"method": "c", "success_rate": None, "max_violation": None, "solve_time_median_s": 1e-6}]
    assert [converged(r, 1e-6).outcome for r in rows] == [HOLDS, FAILS, MISSING]
    assert converged({**rows[0], "max_violation": 2e-6}, 1e-6).holds is False
    assert comparison_verdict(rows, 1e-6) == {"fastest": "a", "ratio_vs_constrained_ipopt": None, "cost_gap": 0.0,
                                              "failed": ["b", "c"]}


def _summary(values: dict, methods, conditions) -> dict:
    """A study summary with ``values[(condition, method)] = mae_q`` (mse_q, mae_qd the same; None: all diverged)."""
    agg: dict = {}
    for (cond, method), v in values.items():
        stats = {k: {"mean": v} for k in ("mae_q", "mse_q", "mae_qd")}
        agg.setdefault("true", {}).setdefault(cond, {})[method] = {"runs": 1, "diverged": int(v is None), **stats}
    return {"methods": list(methods), "conditions": list(conditions), "aggregate": agg}


def test_study_claims_are_data_judged_on_the_aggregate():
    each = EachOf("k", ("u1", "u2"))
    first = FirstCompleted(("p1", "p2"))
    claims = (Outperforms("one", winner=each, rivals=(first, "x"), conditions=("c0",)),
              Outperforms("all", winner="x", rivals=(first,), conditions=("c1", "c2")),
              GrowsMost("grows", subject=each, rivals=("x",), baseline="c0", conditions=("c1",), metric="mae_qd",
                        label="MAE"),
              Outperforms("not run", winner="x", rivals=("p1",), conditions=("c9",)))
    values = {("c0", "u1"): 1.0, ("c0", "u2"): 2.0, ("c0", "p1"): 3.0, ("c0", "p2"): 3.0, ("c0", "x"): 1.5,
              ("c1", "u1"): 4.0, ("c1", "u2"): 0.5, ("c1", "p1"): None, ("c1", "p2"): 3.0, ("c1", "x"): 1.0,
              ("c2", "u1"): 4.0, ("c2", "u2"): 2.0, ("c2", "p1"): 3.0, ("c2", "p2"): 3.0, ("c2", "x"): 2.9}
    rows = judge_claims(claims, _summary(values, ("u1", "u2", "p1", "p2", "x"), ("c0", "c1", "c2")), ("true",))
    # per EachOf method, every claim in order; "not run" (none of its conditions ran) is left out
    assert [(r["claim"], r.get("k"), r["holds"]) for r in rows] == [
        ("one", "u1", True), ("all", None, False), ("grows", "u1", True), ("one", "u2", False), ("grows", "u2", False)]
    # FirstCompleted skipped p1 (all of c1 diverged); "all" fails on c2: 2.9 is not 5 % below 3.0
    assert rows[1]["reason"] == "c2 mae_q: x 2.9 vs p2 3; c2 mse_q: x 2.9 vs p2 3" and rows[0]["reason"].startswith("u1: MAE 1, MSE 1; p2:")
    # a subject the study did not run: missing; a rival it did not run: left out of the comparison
    lone = judge_claims(claims[:2], _summary(values, ("u1", "p2"), ("c0", "c1", "c2")), ("true",))
    assert [(r["claim"], r["holds"], r["reason"]) for r in lone][1] == ("all", None, "missing runs")
    assert lone[0]["holds"] is True and "x" not in lone[0]["reason"]
    assert math.isclose(MARGIN, 1.05)
