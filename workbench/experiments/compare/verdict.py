"""The verdict of a comparison: which converged method was fastest, how it compares with the
reference method constrained/IPOPT, and which methods failed — a pure function of the per-method
rows of ``Comparison.to_json()["results"]``. Whether a method converged is a
:class:`~workbench.experiments.verdicts.Verdict` (:func:`converged`), as every judgement is."""
from __future__ import annotations

import math
from typing import Any, Sequence

from workbench.experiments.verdicts import Verdict, finite

__all__ = ["comparison_verdict", "converged", "REFERENCE"]

REFERENCE = ("constrained", "ipopt")


def _num(row: dict, key: str) -> float:
    v = row.get(key)
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def converged(row: dict, feasibility_tol: float) -> Verdict:
    """A method converged: every step succeeded and no step was infeasible (max violation ≤ the
    tolerance); missing where its row has no success rate or violation."""
    rate, violation = _num(row, "success_rate"), _num(row, "max_violation")
    if not finite(rate) or math.isnan(violation):
        return Verdict.missing(f"{row.get('method')}: no success rate or violation recorded")
    return Verdict.check(rate == 1.0 and violation <= feasibility_tol,
                         f"{row.get('method')}: success rate {rate:.0%}, max violation {violation:.2g}",
                         f"converged = every step succeeded, violation ≤ {feasibility_tol:g}",
                         success_rate=rate, max_violation=violation)


def _is_reference(row: dict) -> bool:
    form = str(row.get("formulation", "")).split("(")[0]
    return (form, row.get("solver")) == REFERENCE or row.get("method") == "/".join(REFERENCE)


def comparison_verdict(results: Sequence[dict[str, Any]], feasibility_tol: float) -> dict[str, Any]:
    """{"fastest", "ratio_vs_constrained_ipopt", "cost_gap", "failed": [...]} from compare rows.

    * fastest: the method (its ``method`` label) with the lowest median solve time among the
      converged ones (success_rate = 1 and max_violation ≤ ``feasibility_tol``); None if none.
    * ratio_vs_constrained_ipopt: median time of constrained/IPOPT ÷ that of the fastest (the
      speed-up; > 1 means faster than IPOPT); None when IPOPT did not run or did not converge.
    * cost_gap: the fastest method's median cost gap (``cost_gap_median``) to the best feasible cost.
    * failed: the methods that did not converge (any failed step, or a violation above the
      tolerance), in the order given.
    """
    tol = float(feasibility_tol)
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"feasibility_tol: must be a finite number > 0, got {feasibility_tol!r}")
    rows = list(results)
    for i, r in enumerate(rows):
        if not isinstance(r, dict) or "method" not in r:
            raise ValueError(f"results[{i}]: expected a dict with at least 'method', got {r!r}")
    verdicts = [converged(r, tol) for r in rows]
    ok = [r for r, v in zip(rows, verdicts) if v.holds and math.isfinite(_num(r, "solve_time_median_s"))]
    failed = [r["method"] for r, v in zip(rows, verdicts) if not v.holds]
    if not ok:
        return {"fastest": None, "ratio_vs_constrained_ipopt": None, "cost_gap": None, "failed": failed}
    best = min(ok, key=lambda r: _num(r, "solve_time_median_s"))
    ref = next((r for r in ok if _is_reference(r)), None)
    t_best = _num(best, "solve_time_median_s")
    ratio = None
    if ref is not None and t_best > 0:
        ratio = _num(ref, "solve_time_median_s") / t_best
    gap = _num(best, "cost_gap_median")
    return {"fastest": best["method"], "ratio_vs_constrained_ipopt": ratio,
            "cost_gap": gap if math.isfinite(gap) else None, "failed": failed}
