"""Metrics of a head-to-head comparison, from its per-step records (one row per method × step:
``method``, ``step``, ``success``, ``cost``, ``max_violation``, ``iterations``, ``wall_time_s``,
``solver_time_s``, ``max_abs_control``).

* :func:`cost_gaps` — the cost gap of every solve, (J − J_best)/max(|J_best|, 1), J_best the
  lowest cost among the solves of the same instance whose violation is within the feasibility
  tolerance (a comparison: the same step; a sweep: the same step of the same grid point);
* :func:`reference_gaps` — a comparison's gaps against each step's reference: the best cost among
  the methods that *succeeded* there at a violation ≤ :data:`STRICT_VIOLATION` (1e-9), so a
  method reporting success a hair outside its constraints cannot move everyone's gap; where no
  successful method is that feasible, the best successful cost ("successful"), else no gap ("none");
* :func:`method_statistics` — the per-method numbers of a comparison row (success rate, solve-time
  median / p95 / min, the solver's own median, iterations, cost and gap medians, worst violation);
* :func:`gap_statistics` — feasible solves, violation and gap distribution of one method;
* :func:`timing_distribution` — per group the end-to-end and the solver's own time distribution.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

__all__ = ["STRICT_VIOLATION", "cost_gaps", "reference_gaps", "method_statistics", "gap_statistics",
           "timing_distribution"]

#: The violation below which a successful solve may serve as a comparison step's gap reference.
STRICT_VIOLATION = 1e-9


def cost_gaps(records: pd.DataFrame, tol: "float | pd.Series", by: Sequence[str] = ("step",)) -> pd.Series:
    """The cost gap of every record against the best feasible cost of its instance — the records
    with equal values in the columns ``by`` (None and NaN are values too); ``tol``: the feasibility
    tolerance (one number, or one per record). NaN where no solve of the instance is feasible."""
    feasible = (records["max_violation"] <= tol) & np.isfinite(records["cost"])
    keys = [records[c].map(repr) for c in by]
    best = records["cost"].where(feasible).groupby(keys).transform("min")
    return (records["cost"] - best) / np.maximum(best.abs(), 1.0)


def reference_gaps(records: pd.DataFrame, by: Sequence[str] = ("step",)) -> tuple[pd.Series, pd.Series]:
    """``(cost_gap, gap_reference)`` of every record: (J − J_ref)/max(|J_ref|, 1) against the best
    successful cost of its instance at violation ≤ :data:`STRICT_VIOLATION` ("strict"), else the
    best successful cost ("successful"), else none ("none", gap NaN); a non-finite J has no gap."""
    finite = np.isfinite(records["cost"])
    ok = records["success"].astype(bool) & finite
    strict = ok & (records["max_violation"] <= STRICT_VIOLATION)
    keys = [records[c].map(repr) for c in by]
    best_strict = records["cost"].where(strict).groupby(keys).transform("min")
    best_ok = records["cost"].where(ok).groupby(keys).transform("min")
    ref = best_strict.fillna(best_ok)
    label = pd.Series(np.where(ref.isna(), "none", np.where(best_strict.isna(), "successful", "strict")),
                      index=records.index)
    gap = ((records["cost"] - ref) / np.maximum(ref.abs(), 1.0)).where(finite)
    return gap, label


def method_statistics(d: pd.DataFrame) -> dict[str, float]:
    """The numbers of one method's row from its records (with their ``cost_gap``): success_rate,
    solve_time_median_s / _p95_s / _min_s (the end-to-end call), solver_time_median_s,
    iterations_median, cost_median, cost_gap_median / cost_gap_max (NaN without any gap),
    max_violation (the worst), max_abs_control_median."""
    gaps = d["cost_gap"].notna().any()
    return {"success_rate": float(d["success"].mean()),
            "solve_time_median_s": float(d["wall_time_s"].median()),
            "solve_time_p95_s": float(d["wall_time_s"].quantile(0.95)),
            "solve_time_min_s": float(d["wall_time_s"].min()),
            "solver_time_median_s": float(d["solver_time_s"].median()),
            "iterations_median": float(d["iterations"].median()),
            "cost_median": float(d["cost"][np.isfinite(d["cost"])].median()),
            "cost_gap_median": float(d["cost_gap"].median()) if gaps else float("nan"),
            "cost_gap_max": float(d["cost_gap"].max()) if gaps else float("nan"),
            "max_violation": float(d["max_violation"].max()),
            "max_abs_control_median": float(d["max_abs_control"].median())}


def gap_statistics(d: pd.DataFrame, tol: float) -> dict[str, float]:
    """One method's feasibility and gap distribution: solves, feasible (violation ≤ ``tol``),
    violation median / max, cost gap median / p95 / max."""
    return {"solves": int(len(d)), "feasible": int((d["max_violation"] <= tol).sum()),
            "violation_median": d["max_violation"].median(), "violation_max": d["max_violation"].max(),
            "gap_median": d["cost_gap"].median(), "gap_p95": d["cost_gap"].quantile(0.95),
            "gap_max": d["cost_gap"].max()}


def timing_distribution(records: pd.DataFrame, by: str | Sequence[str] = "method") -> pd.DataFrame:
    """Per-group timing distribution of per-step records: n, end-to-end (``wall_time_s``) median,
    p95, min, max and the solver's own (``solver_time_s``) median, p95, min [s], and the share of
    the end-to-end time the solver itself reports (median of solver/wall); solver_reports_own_time:
    whether any solve reported a time of its own (a solver without a clock reports the end-to-end)."""
    by = [by] if isinstance(by, str) else list(by)
    rows = []
    for key, d in records.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        w = d["wall_time_s"].astype(float)
        s = d["solver_time_s"].astype(float) if "solver_time_s" in d else pd.Series(np.nan, index=d.index)
        own = bool(np.any(np.isfinite(s) & (s != w)))
        rows.append({**dict(zip(by, key)), "n": len(d), "solver_reports_own_time": own,
                     "wall_median_s": w.median(), "wall_p95_s": w.quantile(0.95),
                     "wall_min_s": w.min(), "wall_max_s": w.max(), "solver_median_s": s.median(),
                     "solver_p95_s": s.quantile(0.95), "solver_min_s": s.min(),
                     "solver_share_median": (s / w).median()})
    return pd.DataFrame(rows)
