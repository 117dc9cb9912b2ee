"""Figures of a head-to-head comparison: solve-time distributions, cost gap and violation per
step, and the optimised trajectories."""
from __future__ import annotations

import re

import numpy as np
import pandas as pd

from workbench.report.document import fig_bytes
from workbench.report.figures import new_figure

__all__ = ["timing_figure", "cost_violation_figure", "trajectory_figure"]


def timing_figure(records: pd.DataFrame, methods: list[str], unit: str = "RHC step") -> bytes:
    fig, ax = new_figure(figsize=(9, 0.6 * len(methods) + 1.6))
    pos, data, colors = [], [], []
    for i, m in enumerate(methods):
        d = records[records["method"] == m]
        w = d["wall_time_s"].to_numpy(dtype=float)
        own = "solver_time_s" in d and bool(np.any(np.isfinite(d["solver_time_s"]) & (d["solver_time_s"] != w)))
        for off, col, c in ((-0.18 if own else 0.0, "wall_time_s", "C0"), (0.18, "solver_time_s", "C1")):
            if col == "solver_time_s" and not own:
                continue  # the solver has no clock of its own: its "own" time is the end-to-end time
            v = d[col].to_numpy(dtype=float) * 1e6
            v = v[np.isfinite(v) & (v > 0)]
            if v.size:
                pos.append(i + 1 + off)
                data.append(v)
                colors.append(c)
    if data:
        bp = ax.boxplot(data, positions=pos, vert=False, widths=0.3, showfliers=True, patch_artist=True)
        for patch, c in zip(bp["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.5)
    ax.set_yticks(range(1, len(methods) + 1), methods)
    ax.set_ylim(len(methods) + 0.6, 0.4)  # first method on top, as in the tables
    ax.set_xscale("log")
    ax.set_xlabel(f"time per {unit} [µs] (log scale)")
    ax.set_title("Solve time per method: end-to-end call (blue), the solver's own time (orange) where it reports one",
                 fontsize=10)
    return fig_bytes(fig)


def cost_violation_figure(records: pd.DataFrame, methods: list[str]) -> bytes:
    fig, axes = new_figure(2, 1, figsize=(9, 6), sharex=True)
    for m in methods:
        d = records[records["method"] == m]
        axes[0].semilogy(d["step"], np.maximum(d["cost_gap"].abs(), 1e-18), ".-", label=m, ms=3)
        axes[1].semilogy(d["step"], np.maximum(d["max_violation"], 1e-18), ".-", label=m, ms=3)
    axes[0].set_ylabel("|cost gap| (floored at 1e-18)")
    axes[1].set_ylabel("max violation (floored at 1e-18)")
    axes[1].set_xlabel("step")
    axes[0].legend(fontsize=7, loc="best")
    return fig_bytes(fig)


def trajectory_figure(traj: pd.DataFrame) -> bytes:
    qcols = [c for c in traj.columns if re.fullmatch(r"q\d+", c)]
    fig, axes = new_figure(len(qcols), 1, figsize=(9, 2.6 * len(qcols)), sharex=True, squeeze=False)
    for j, c in enumerate(qcols):
        ax = axes[j, 0]
        for m, d in traj.groupby("method", sort=False):
            style = dict(color="k", lw=2.5, alpha=0.35) if str(m).startswith("reference") else dict(lw=1)
            ax.plot(d["t"], d[c], label=m, **style)
        ax.set_ylabel(f"{c} [rad or m]")
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title("Optimised q(2) of each step against the reference q^N")
    return fig_bytes(fig)
