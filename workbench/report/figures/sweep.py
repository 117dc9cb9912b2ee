"""Figures of a sweep: solve time and cost gap against a grid axis."""
from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.report.document import fig_bytes
from workbench.report.figures import new_figure
from workbench.report.figures.style import method_style

__all__ = ["sweep_figure"]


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
    return fig_bytes(fig)
