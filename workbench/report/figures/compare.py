"""Figures of a head-to-head comparison: solve-time distributions, cost gap and violation per
step, and the optimised trajectories."""
from __future__ import annotations

import re

import numpy as np
import pandas as pd

from workbench.report.figures import new_figure
from workbench.report.figures.style import method_style
from workbench.report.figures.registry import register_figures

__all__ = ["timing_figure", "cost_violation_figure", "trajectory_figure", "draw_comparison"]

CAPTIONS = {"solve_time": "Solve-time distribution per method (end-to-end and solver's own)",
            "cost_violation": "Cost gap and true constraint violation per step",
            "trajectories": "What separates the methods: deviation of each method's optimised q(2) from "
                            "constrained/IPOPT's, and the tracking error against the reference"}


@register_figures("comparison", CAPTIONS)
def draw_comparison(data) -> dict:
    """The figures of a comparison from its per-step records (records.csv) and, for a horizon
    problem, the optimised trajectories (trajectories.csv)."""
    records = data.artifact("records.csv")
    traj = data.artifact("trajectories.csv")
    methods = list(dict.fromkeys(records["method"]))
    unit = "RHC step" if data.config.get("problem_kind", "horizon") == "horizon" else "solve"
    out = {"solve_time": timing_figure(records, methods, unit), "cost_violation": cost_violation_figure(records, methods)}
    if traj is not None and not traj.empty:
        out["trajectories"] = trajectory_figure(traj)
    return out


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
    return fig


def cost_violation_figure(records: pd.DataFrame, methods: list[str]) -> bytes:
    fig, axes = new_figure(2, 1, figsize=(9, 6), sharex=True)
    for m in methods:
        d = records[records["method"] == m]
        st = method_style(m)
        axes[0].semilogy(d["step"], np.maximum(d["cost_gap"].abs(), 1e-18), label=m, ms=3, lw=1, **st)
        axes[1].semilogy(d["step"], np.maximum(d["max_violation"], 1e-18), label=m, ms=3, lw=1, **st)
    axes[0].set_ylabel("|cost gap| (floored at 1e-18)")
    axes[1].set_ylabel("max violation (floored at 1e-18)")
    axes[1].set_xlabel("step")
    axes[0].legend(fontsize=7, loc="best")
    return fig


def trajectory_figure(traj: pd.DataFrame, reference_method: str = "constrained/ipopt") -> bytes:
    """What separates the methods: per coordinate, |q(2) − q(2) of ``reference_method``| of every
    other method on a log scale (left; floored at 1e-16), and the tracking error q(2) − q^N that
    the common optimum makes (right). The reference trajectory itself is not drawn: it would
    dominate the scale and hide the differences."""
    qcols = [c for c in traj.columns if re.fullmatch(r"q\d+", c)]
    ref_rows = traj[traj["method"].astype(str).str.startswith("reference")]
    methods = [m for m in dict.fromkeys(traj["method"]) if not str(m).startswith("reference")]
    base = reference_method if reference_method in methods else (methods[0] if methods else None)
    fig, axes = new_figure(len(qcols), 2, figsize=(11, 2.6 * len(qcols) + 0.4), sharex=True, squeeze=False)
    by = {m: d.set_index("step") for m, d in traj.groupby("method", sort=False)}
    refd = ref_rows.set_index("step") if not ref_rows.empty else None
    for j, c in enumerate(qcols):
        left, right = axes[j, 0], axes[j, 1]
        for m in methods:
            d = by[m]
            if base is not None and m != base:
                other = by[base].reindex(d.index)
                dev = np.abs(d[c].to_numpy(float) - other[c].to_numpy(float))
                left.semilogy(d["t"], np.maximum(dev, 1e-16), lw=1, label=m, ms=3, markevery=max(1, len(dev) // 10),
                              **method_style(m))
            if refd is not None:
                err = d[c].to_numpy(float) - refd.reindex(d.index)[c].to_numpy(float)
                right.plot(d["t"], err, lw=1, label=m, ms=3, markevery=max(1, len(err) // 10), **method_style(m))
        left.set_ylabel(f"|{c} − {c} of {base}|" if base else c, fontsize=8)
        right.set_ylabel(f"{c} − {c}^N", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    if len(methods) > 1:
        axes[0, 0].legend(fontsize=7)
    if refd is not None:
        axes[0, 1].legend(fontsize=7)
        axes[0, 1].set_title("Tracking error of each method's q(2) against the reference", fontsize=9)
    else:  # a regulation problem: no reference to track
        axes[0, 1].set_title("(no reference q^N: nothing tracked)", fontsize=9)
    axes[0, 0].set_title(f"Deviation of each method's q(2) from {base} (floored at 1e-16)", fontsize=9)
    fig.tight_layout()
    return fig
