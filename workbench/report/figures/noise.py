"""Figures of noisy tracking runs (thesis §4.5.2, Figs. 4.10–4.21): per condition the position
and velocity errors on the true state, the error on each controller's estimate and the phase
trajectory (from a study's stored runs); and the four panels of one run from its log."""
from __future__ import annotations

import re
from typing import Any

import numpy as np

from workbench.report.figures import new_figure
from workbench.report.figures.style import method_style
from workbench.report.figures.registry import register_figures

__all__ = ["condition_error_figures", "tracking_run_figure", "draw_conditions", "draw_tracking_run"]


@register_figures("condition-errors")
def draw_conditions(data) -> dict[str, Any]:
    """Per condition the error panels of the first seed's traced runs of a study (its stored run
    records: a study folder's runs/, or a study experiment's runs.json), zoomed after the runs'
    transient."""
    runs = data.runs()
    if not runs:
        return {}
    first = runs[0]
    transient = float(first.get("transient", first["case"].get("transient", 0.0)))
    return condition_error_figures(runs, transient)


@register_figures("tracking-run")
def draw_tracking_run(data) -> dict[str, Any]:
    """The four panels of one tracking run (``run``) from its log, titled and zoomed by the
    configuration's ``title`` and ``transient``."""
    return {"run": tracking_run_figure(data.logs["log"], data.config["title"], float(data.config["transient"]))}


def _zoom(ax, peaks: list[float]) -> None:
    if peaks and np.isfinite(max(peaks)) and max(peaks) > 0:
        ax.set_ylim(-1.2 * max(peaks), 1.2 * max(peaks))


def condition_error_figures(results: list[dict], transient: float) -> dict[str, Any]:
    """One figure per condition (``errors-<condition>``) over the first seed's runs that carry a
    ``trace`` (the records of :func:`workbench.experiments.closed_loop.tracking.run_tracking`); the error axes zoom on the
    completed runs after ``transient``/2 (a diverged run would hide them)."""
    by_cond: dict[str, list[dict]] = {}
    for res in results:
        if "trace" in res and res["case"]["seed"] == min(r["case"]["seed"] for r in results
                                                         if r["case"]["condition"] == res["case"]["condition"]):
            by_cond.setdefault(res["case"]["condition"], []).append(res)
    figures = {}
    for cond, runs in by_cond.items():
        fig, axes = new_figure(2, 2, figsize=(12, 8))
        for res in sorted(runs, key=lambda r: r["case"]["method"]):
            tr = {k: np.asarray(v, dtype=float) for k, v in res["trace"].items()}
            lab = res["case"]["method"] + (" (diverged)" if res.get("diverged") else "")
            st = method_style(res["case"]["method"])  # a method's colour and line style in every figure
            st = {"color": st["color"], "linestyle": st["linestyle"]}
            axes[0, 0].plot(tr["t"], tr["q_nominal"] - tr["q"], label=lab, lw=0.8, **st)
            axes[0, 1].plot(tr["t"], tr["qd_nominal"] - tr["qd"], label=lab, lw=0.8, **st)
            axes[1, 0].plot(tr["t"], tr["q_nominal"] - tr["q_estimated"], label=lab, lw=0.8, **st)
            axes[1, 1].plot(tr["q"], tr["qd"], label=lab, lw=0.8, **st)
        axes[1, 1].plot(tr["q_nominal"], tr["qd_nominal"], "k--", lw=0.8, label="nominal")
        for lim, key in ((axes[1, 1].set_xlim, "q_nominal"), (axes[1, 1].set_ylim, "qd_nominal")):
            lo, hi = float(np.min(tr[key])), float(np.max(tr[key]))
            lim(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo))  # the nominal range: diverged runs leave it
        axes[0, 0].set(title=f"{cond}: position error q^N − q (true)", xlabel="t [s]", ylabel="[m]")
        axes[0, 1].set(title="velocity error q̇^N − q̇ (true)", xlabel="t [s]", ylabel="[m/s]")
        axes[1, 0].set(title="position error on the controller's estimate q^N − q̂", xlabel="t [s]", ylabel="[m]")
        axes[1, 1].set(title="phase trajectory (true state)", xlabel="q [m]", ylabel="q̇ [m/s]")
        for ax in axes.flat:
            ax.grid(alpha=0.3)
        for ax, (a, b) in ((axes[0, 0], ("q_nominal", "q")), (axes[0, 1], ("qd_nominal", "qd")),
                           (axes[1, 0], ("q_nominal", "q_estimated"))):
            peaks = []
            for r in runs:
                t = np.asarray(r["trace"]["t"])
                if not r.get("diverged") and np.any(t >= transient / 2):
                    peaks.append(np.max(np.abs(np.asarray(r["trace"][a]) - np.asarray(r["trace"][b]))[t >= transient / 2]))
            _zoom(ax, peaks)
        axes[0, 0].legend(fontsize=7)
        fig.tight_layout()
        figures[f"errors-{re.sub(r'[^A-Za-z0-9.+-]+', '_', cond)}"] = fig
    return figures


def tracking_run_figure(log, title: str, transient: float):
    """The four panels of one run: q^N, q and q̂; the position and velocity errors on the true
    state and on the estimate (zoomed after ``transient``); the phase trajectory."""
    fig, axes = new_figure(2, 2, figsize=(12, 8))
    t = log.time
    axes[0, 0].plot(t, log["q_nominal"][:, 0], "k--", lw=0.8, label="q^N")
    axes[0, 0].plot(t, log["q"][:, 0], lw=0.8, label="q (true)")
    axes[0, 0].plot(t, log["q_estimated"][:, 0], lw=0.8, label="q̂ (estimate)")
    axes[0, 0].set(title=title, xlabel="t [s]", ylabel="q [m]")
    axes[0, 1].plot(t, (log["q_nominal"] - log["q"])[:, 0], lw=0.8, label="q^N − q (true)")
    axes[0, 1].plot(t, (log["q_nominal"] - log["q_estimated"])[:, 0], lw=0.8, label="q^N − q̂ (estimate)")
    axes[0, 1].set(title="position tracking error", xlabel="t [s]", ylabel="[m]")
    axes[1, 0].plot(t, (log["qd_nominal"] - log["qd"])[:, 0], lw=0.8, label="q̇^N − q̇ (true)")
    axes[1, 0].plot(t, (log["qd_nominal"] - log["qd_estimated"])[:, 0], lw=0.8, label="q̇^N − q̂̇ (estimate)")
    axes[1, 0].set(title="velocity tracking error", xlabel="t [s]", ylabel="[m/s]")
    axes[1, 1].plot(log["q_nominal"][:, 0], log["qd_nominal"][:, 0], "k--", lw=0.8, label="nominal")
    axes[1, 1].plot(log["q"][:, 0], log["qd"][:, 0], lw=0.8, label="true")
    axes[1, 1].set(title="phase trajectory", xlabel="q [m]", ylabel="q̇ [m/s]")
    sel = t >= float(transient)
    for ax, (nominal, true, estimate) in ((axes[0, 1], ("q_nominal", "q", "q_estimated")),
                                          (axes[1, 0], ("qd_nominal", "qd", "qd_estimated"))):
        if np.any(sel):
            _zoom(ax, [np.max(np.abs(log[nominal] - log[true])[sel]), np.max(np.abs(log[nominal] - log[estimate])[sel])])
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
