"""Figures of a sweep: solve time and cost gap against a grid axis."""
from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.report.figures import new_figure
from workbench.report.figures.style import method_style
from workbench.report.figures.registry import register_figures

__all__ = ["sweep_figure", "sweep_axis", "draw_sweep"]


def sweep_axis(ok: pd.DataFrame) -> str | None:
    """The grid axis the sweep's figures are drawn against: the first of horizon, dt, steps, seed
    that takes more than one value among the runs that finished ok (None: no such axis)."""
    return next((a for a in ("horizon", "dt", "steps", "seed") if a in ok and ok[a].nunique() > 1), None)


@register_figures("sweep")
def draw_sweep(data) -> dict:
    """Median solve time and cost gap of a comparison sweep against its varying grid axis, from the
    sweep folder's runs (nothing for other sweeps, or without an axis that varies)."""
    from workbench.report.readers import load_sweep

    if data.folder is None or data.config.get("run_kind") != "compare":
        return {}
    table = load_sweep(data.folder)
    ok = table[table["status"] == "ok"] if not table.empty else table
    axis = sweep_axis(ok) if not ok.empty else None
    if axis is None:
        return {}
    return {"sweep_time": sweep_figure(ok, axis, "solve_time", "median solve time [µs]"),
            "sweep_gap": sweep_figure(ok, axis, "gap", "|cost gap| median / max violation (floored at 1e-18)")}


def sweep_figure(ok: pd.DataFrame, axis: str, what: str, ylabel: str) -> bytes:
    fig, ax = new_figure(figsize=(8, 4))
    group = [c for c in ("problem", "scenario", "method") if c in ok and ok[c].nunique() > 1] or ["method"]
    for key, d in ok.groupby(group, sort=False):
        d = d.sort_values(axis)
        label = " / ".join(map(str, key if isinstance(key, tuple) else (key,)))
        x = d[axis].astype(float)
        st = method_style(label)  # the method's own look where the lines are methods
        if what == "solve_time":
            y = d["solve_time_median_s"] * 1e6
            lo = y - d["solve_time_min_s"] * 1e6
            hi = d["solve_time_p95_s"] * 1e6 - y
            ax.errorbar(x, y, yerr=[lo.clip(lower=0), hi.clip(lower=0)], capsize=3, label=label, **st)
        else:
            ax.plot(x, np.maximum(d["cost_gap_median"].abs(), 1e-18), label=f"{label} gap", **st)
            ax.plot(x, np.maximum(d["max_violation"], 1e-18), marker="x", linestyle=(0, (1, 3)), color=st["color"],
                    label=f"{label} violation")
    ax.set_yscale("log")
    ax.set_xlabel(axis)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return fig
