"""Readers of saved folders: a sweep's runs as one table (:func:`load_sweep`) or an xarray
Dataset over its grid axes (:func:`sweep_dataset`)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import pandas as pd

from workbench.metrics.comparison import cost_gaps

__all__ = ["finished_runs", "load_sweep", "sweep_dataset"]


def finished_runs(folder: Path, strict: bool = False, quiet: bool = False) -> dict[str, dict]:
    """id → record of the runs stored in a sweep folder's ``runs/`` that read back whole through
    :data:`~workbench.report.schemas.SWEEP_RUN` under their own name. Anything else (an empty
    file, a foreign one, a record of another shape) is never a finished run: ``strict`` raises a
    ValueError naming the file and the field; otherwise it is left out — a resume recomputes it
    — with one line on stderr (none if ``quiet``)."""
    import sys

    from workbench.core.boundary.schemas import read_json
    from workbench.report.schemas import SWEEP_RUN

    runs = {}
    for path in sorted((Path(folder) / "runs").glob("*.json")):
        if path.name.startswith("."):
            continue
        try:
            rec = read_json(path, SWEEP_RUN, f"{path}")
            if rec["id"] != path.stem:
                raise ValueError(f"{path}: id: {rec['id']!r} is not the file's name")
        except ValueError as exc:
            if strict:
                raise
            if not quiet:
                print(f"sweep: {exc}; not a finished run (it is recomputed)", file=sys.stderr)
            continue
        runs[rec["id"]] = rec
    return runs


def _flat(prefix: str, d: Mapping[str, Any]) -> dict[str, Any]:
    """Scalars of a nested summary as dotted columns (``metrics.true.mae_q``); lists are left out."""
    out = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flat(f"{prefix}{k}.", v))
        elif isinstance(v, (str, int, float, bool)) or v is None:
            out[f"{prefix}{k}"] = v
    return out


def load_sweep(folder: str | os.PathLike, level: str = "run") -> pd.DataFrame:
    """One table of a sweep folder, read from disk alone.

    level="run": one row per finished run — the run's axes (horizon and dt filled with the
    effective values), status, elapsed time and its summary (median/p95/min solve time, the
    solver's own time, iterations, success rate, max violation …) plus ``cost_gap_median`` /
    ``cost_gap_max`` recomputed *across methods* per step: J_best is the lowest cost among the
    methods with violation ≤ feasibility_tol on the same (problem, scenario, horizon, dt, steps,
    seed) instance sequence. level="step": one row per run × RHC step with ``cost_gap``.
    """
    folder = Path(folder)
    if not (folder / "runs").is_dir():
        raise ValueError(f"folder: {folder} is not a sweep folder (no runs/)")
    if level not in ("run", "step"):
        raise ValueError(f"level: expected 'run' or 'step', got {level!r}")
    rows, steps = [], []
    for rid, rec in finished_runs(folder, strict=True).items():
        run = rec.get("run", {})
        base = {"id": rid, **{k: v for k, v in run.items() if k not in ("options",)}}
        base.update(_flat("", run.get("options", {})))
        setup = rec.get("config", {}).get("problem_setup", {}) or {}
        if run.get("kind") == "compare":
            base["horizon"] = setup.get("horizon", base.get("horizon"))
            base["dt"] = setup.get("dt", base.get("dt"))
        row = {**base, "status": rec.get("status"), "elapsed_s": rec.get("elapsed_s"), "error": rec.get("error"),
               "reason": rec.get("reason")}
        for k, v in _flat("", rec.get("summary", {}) or {}).items():
            # the run's own columns win; a summary entry of the same name that differs keeps a prefix
            if k in row and row[k] != v:
                row[f"summary.{k}"] = v
            elif k not in row:
                row[k] = v
        rows.append(row)
        if rec.get("records"):
            df = pd.DataFrame(rec["records"])
            for k, v in base.items():
                if k not in df.columns:
                    df[k] = v
            steps.append(df)
    table = pd.DataFrame(rows)
    step_table = pd.concat(steps, ignore_index=True) if steps else pd.DataFrame()
    if not step_table.empty:
        group = [k for k in ("problem", "scenario", "horizon", "dt", "steps", "seed", "jit", "step")
                 if k in step_table.columns]
        tol = step_table["feasibility_tol"] if "feasibility_tol" in step_table.columns else 1e-6
        tol = pd.Series(tol, index=step_table.index).fillna(1e-6)
        step_table["cost_gap"] = cost_gaps(step_table, tol, by=group)  # None/NaN axes are keys too
        if not table.empty:
            gaps = step_table.groupby("id")["cost_gap"].agg(cost_gap_median="median", cost_gap_max="max")
            table = table.merge(gaps, left_on="id", right_index=True, how="left")
    if level == "step":
        return step_table
    if not table.empty:
        order = [c for c in ("problem", "scenario", "method", "experiment", "horizon", "dt", "steps", "seed")
                 if c in table.columns]
        table = table.sort_values(order, kind="stable", na_position="first").reset_index(drop=True)
    return table


def sweep_dataset(folder: str | os.PathLike, variables: Sequence[str] | None = None):
    """The run table as an ``xarray.Dataset`` over the grid axes (problem, scenario, method,
    horizon, dt, steps, seed) — convenient for ``ds.solve_time_median_s.sel(method=...).plot()``."""
    table = load_sweep(folder)
    if table.empty:
        raise ValueError(f"folder: {folder} has no finished runs")
    dims = [c for c in ("problem", "scenario", "method", "experiment", "horizon", "dt", "steps", "seed")
            if c in table.columns and table[c].notna().all()]
    numeric = [c for c in table.columns if c not in dims and pd.api.types.is_numeric_dtype(table[c])]
    variables = list(variables or numeric)
    return table.set_index(dims)[variables].to_xarray()
