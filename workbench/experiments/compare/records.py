"""A comparison's per-step records and what is derived from them: the cost gaps against each
step's reference, the per-method rows, every returned solution as an ``xarray.Dataset`` and the
per-step records of ``--json``.

The gap reference of a step is the best cost among the methods that *succeeded* there with a
violation ≤ 1e-9 (:func:`workbench.metrics.comparison.reference_gaps`) — so a method that reports
success on a point a hair outside its constraints (fatrop's own bound relaxation once did, 2e-6
below the optimum) cannot move everyone's gap; where no successful method is that feasible, the
best successful cost is the reference and the row counts those steps
(``gap_reference_relaxed_steps``). A cost that is not
a finite number is never reported as one: it is ``None`` in the JSON and the row's median is over
the finite costs.
"""
from __future__ import annotations

from collections import Counter
from typing import Any, Sequence

import numpy as np
import pandas as pd

from workbench.core.problem import HorizonProblem
from workbench.metrics.comparison import STRICT_VIOLATION, method_statistics, reference_gaps
from workbench.report.comparison_text import MethodRow

__all__ = ["STRICT_VIOLATION", "step_record", "add_cost_gaps", "summarise", "solutions_dataset", "json_records"]



def _finite(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def step_record(method: str, step: int, res) -> dict[str, Any]:
    """One solve's record (a row of ``records``)."""
    return {"method": method, "step": step, "success": bool(res.success), "status": res.status, "message": res.message,
            "max_abs_control": float(np.max(np.abs(res.u))) if res.u is not None and res.u.size else float("nan"),
            "cost": float(res.cost), "max_violation": float(res.max_violation), "iterations": int(res.iterations),
            "wall_time_s": float(res.wall_time), "solver_time_s": float(res.solver_time)}


def add_cost_gaps(records: pd.DataFrame) -> pd.DataFrame:
    """The records with ``cost_gap`` and ``gap_reference`` per step
    (:func:`workbench.metrics.comparison.reference_gaps`)."""
    records = records.copy()
    records["cost_gap"], records["gap_reference"] = reference_gaps(records)
    return records


def _failure(d: pd.DataFrame) -> str:
    """The most common status of a method's failed steps with its message and count ("" if none failed)."""
    failed = d[~d["success"].astype(bool)]
    if failed.empty:
        return ""
    (status, message), n = Counter(zip(failed["status"], failed["message"])).most_common(1)[0]
    text = message if message and message != status else status
    return f"{text} ({n} of {len(d)} steps)"


def summarise(records: pd.DataFrame, runners: Sequence[Any]) -> list[MethodRow]:
    """One row per runner from its per-step records (with their cost gaps)."""
    out = []
    for r in runners:
        m = r.method
        d = records[records["method"] == m.name]
        out.append(MethodRow(
            method=m.name, formulation=r.nlp.label(), solver=m.solver, **method_statistics(d),
            build_time_s=float(r.build_time),
            gap_reference_relaxed_steps=float((d["gap_reference"] == "successful").sum()),
            failure=_failure(d),
        ))
    return out


def json_records(records: pd.DataFrame) -> dict[str, list[dict[str, Any]]]:
    """The per-step records of ``--json``: method → one dict per step (cost None where it is not a
    finite number, gap None where the step has no reference)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for _, row in records.iterrows():
        out.setdefault(row["method"], []).append({
            "step": int(row["step"]), "success": bool(row["success"]), "status": str(row["status"]),
            "cost": _finite(row["cost"]), "violation": _finite(row["max_violation"]),
            "iterations": int(row["iterations"]), "solve_time_s": float(row["wall_time_s"]),
            "cost_gap": _finite(row["cost_gap"]) if pd.notna(row["cost_gap"]) else None})
    return out


def _state_names(problem) -> list[str]:
    m = problem.model
    return list(m.coordinates) + ([f"d{c}" for c in m.coordinates] if m.order == 2 else [])


def solutions_dataset(problem, names: Sequence[str], results: Sequence[Sequence[Any]], records: pd.DataFrame,
                      attrs: dict[str, Any]):
    """Every method's returned solution at every step as one ``xarray.Dataset``.

    ``x`` (method, step, stage, state): the full state at the grid points ℓ = stage + 1 of that
    step's horizon — stage 0 is the instance's initial state x(1), for a second-order model the
    last stage is the last point (q(HL), q̇(M+1)) — in the user's units; ``u`` (method, step, stage,
    control): u(stage + 1), the control applied at that point (NaN at the last ``order`` stages,
    where none is); per (method, step) ``cost`` (NaN where not a finite number), ``violation``,
    ``success``, ``iterations``, ``status``, ``solve_time_s``. A static problem has one stage: x is
    its decision vector, u has no controls. ``results[i][k]`` is method i's SolveResult at step k.
    """
    import xarray as xr

    horizon = isinstance(problem, HorizonProblem)
    n_m, n_k = len(names), len(results[0]) if results else 0
    if horizon:
        m = problem.model
        HL, M, nq = problem.horizon, problem.n_controls, m.nq
        X = np.full((n_m, n_k, HL, m.nx), np.nan)
        U = np.full((n_m, n_k, HL, m.nu), np.nan)
        for i, row in enumerate(results):
            for k, res in enumerate(row):
                if res.q is None:
                    continue
                if problem.order == 2:
                    X[i, k, :, :nq] = res.q.T
                    X[i, k, :, nq:] = res.qd[:, np.minimum(np.arange(HL), M)].T  # q̇(M+1) at the last point
                else:
                    X[i, k] = res.q.T
                U[i, k, :M] = res.u.T
        states, controls = _state_names(problem), list(m.controls)
        stage = np.arange(HL)
    else:
        X = np.array([[np.asarray(res.x, float)[None, :] for res in row] for row in results]).reshape(
            n_m, n_k, 1, problem.n)
        U = np.zeros((n_m, n_k, 1, 0))
        states, controls, stage = list(problem.variables), [], np.arange(1)
    by = {name: records[records["method"] == name].sort_values("step") for name in names}

    def per_step(col, dtype=float):
        return np.array([by[name][col].to_numpy(dtype) for name in names]).reshape(n_m, n_k)

    cost = per_step("cost")
    cost[~np.isfinite(cost)] = np.nan
    ds = xr.Dataset(
        {"x": (("method", "step", "stage", "state"), X), "u": (("method", "step", "stage", "control"), U),
         "cost": (("method", "step"), cost), "violation": (("method", "step"), per_step("max_violation")),
         "success": (("method", "step"), per_step("success", bool)),
         "iterations": (("method", "step"), per_step("iterations", np.int64)),
         "status": (("method", "step"), per_step("status", object).astype(str)),
         "solve_time_s": (("method", "step"), per_step("wall_time_s"))},
        coords={"method": list(names), "step": np.arange(n_k), "stage": stage, "state": states, "control": controls},
        attrs={k: v for k, v in attrs.items() if isinstance(v, (str, int, float))})
    ds["x"].attrs["description"] = ("state at grid point stage + 1 (stage 0: the instance's initial state; order 2: "
                                    "the last stage is (q(HL), q̇(M+1)))")
    ds["u"].attrs["description"] = "control applied at grid point stage + 1 (NaN where none is)"
    return ds
