"""Figures of the identification experiments (thesis chapter 5): the online run of §5.1.2
(tracking, phase plane, second derivatives, the controller's model over time) and the offline
run of §5.2 (tracking errors of every run, the PSO's convergence)."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from workbench.report.figures import new_figure
from workbench.report.figures.registry import register_figures

__all__ = ["online_identification_figure", "offline_identification_figures", "draw_online", "draw_offline"]


@register_figures("pso-online")
def draw_online(data) -> dict[str, Any]:
    """§5.1.2 from a saved online-PSO run: logs ``log`` (with ``theta_model``), ``ctc`` and
    ``adaptive_ctc``; the true parameters of the summary; the combinations over time
    (combinations.csv) and their exact values (details.json); settle from the options."""
    truth = data.summary["true_parameters"]
    exact = {n: v["exact"] for n, v in data.artifact("details.json")["combinations"].items()}
    combinations = data.artifact("combinations.csv")
    fig = online_identification_figure(data.logs["log"], data.logs["ctc"], data.logs["adaptive_ctc"],
                                       float(data.config["options"]["settle"]), list(truth), list(truth.values()),
                                       {n: np.asarray(combinations[n], float) for n in exact}, exact)
    return {data.config["experiment"].replace("-", "_"): fig}


@register_figures("pso-offline")
def draw_offline(data) -> dict[str, Any]:
    """§5.2 from a saved offline-PSO run: its logs titled by config ``log_titles`` (label → title),
    the PSO's history (pso_history.csv: iteration, cost and one column per parameter) and the
    true parameters of the summary."""
    truth = data.summary["true_parameters"]
    logs = {title: data.logs[label] for label, title in data.config["log_titles"].items()}
    history = data.artifact("pso_history.csv")
    return offline_identification_figures(logs, np.asarray(history["cost"], float),
                                          np.asarray(history[list(truth)], float), list(truth), list(truth.values()))


def online_identification_figure(log, ctc, adaptive, settle: float, names: Sequence[str], truth: Sequence[float],
                                 combinations: Mapping[str, np.ndarray], exact: Mapping[str, float]):
    """§5.1.2, cf. Figs. 5.1–5.4: the online run (``log``, signals ``theta_model`` and the FPI
    second derivatives) beside the CTC / adaptive CTC runs with the final model; the model's
    parameters ``names`` relative to ``truth``, and the parameter combinations the dynamics
    depend on (name → values over the run's time) relative to their ``exact`` values."""
    t = log.time
    fig, axes = new_figure(3, 2, figsize=(13, 10))
    axes[0, 0].plot(t, log["q_nominal"][:, 0], "k--", lw=0.8, label="q^N")
    axes[0, 0].plot(t, log["q"][:, 0], lw=0.8, label="q")
    axes[0, 0].set(title="tracking (cf. Fig. 5.1)", xlabel="t [s]", ylabel="q [m]")
    axes[0, 0].legend(fontsize=7)
    for label, lg in (("online RFPT + PSO", log), ("CTC, identified", ctc), ("adaptive CTC, identified", adaptive)):
        axes[0, 1].plot(lg.time, (lg["q_nominal"] - lg["q"])[:, 0], lw=0.7, label=label)
    axes[0, 1].axvline(settle, color="grey", lw=0.5)
    axes[0, 1].set(title="tracking error", xlabel="t [s]", ylabel="q^N − q [m]", ylim=(-0.2, 0.2))
    axes[0, 1].legend(fontsize=7)
    axes[1, 0].plot(log["q_nominal"][:, 0], log["qd_nominal"][:, 0], "k--", lw=0.8, label="nominal")
    axes[1, 0].plot(log["q"][:, 0], log["qd"][:, 0], lw=0.6, label="realized")
    axes[1, 0].set(title="phase trajectory (cf. Fig. 5.2)", xlabel="q [m]", ylabel="q̇ [m/s]")
    axes[1, 0].legend(fontsize=7)
    for name in ("qdd_desired", "qdd_deformed", "qdd_real"):
        axes[1, 1].plot(t, log[name][:, 0], lw=0.6, label=name)
    axes[1, 1].set(title="second derivatives (cf. Fig. 5.4)", xlabel="t [s]", ylabel="[m/s²]")
    axes[1, 1].legend(fontsize=7)
    theta = log["theta_model"]
    truth = np.asarray(truth, float)
    for i, n in enumerate(names):
        axes[2, 0].semilogy(t, theta[:, i] / truth[i], lw=0.8, label=f"{n}/{n}_exact")
    axes[2, 0].set(title="controller's model parameters / exact (cf. Fig. 5.3)", xlabel="t [s]")
    axes[2, 0].legend(fontsize=7)
    for n, values in combinations.items():
        axes[2, 1].semilogy(t, np.asarray(values, float) / exact[n], lw=0.8, label=f"{n} / exact")
    axes[2, 1].set(title="combinations that the dynamics depend on / exact", xlabel="t [s]")
    axes[2, 1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def offline_identification_figures(logs: Mapping[str, Any], history_cost: np.ndarray, history_x: np.ndarray,
                                   names: Sequence[str], truth: Sequence[float]) -> dict[str, Any]:
    """§5.2: ``tracking_errors`` (q^N − q of every run in ``logs``, title → log) and
    ``pso_convergence`` (best cost and best estimate vs ``truth`` per iteration — ``history_cost``,
    ``history_x``: one row per iteration — cf. Figs. 5.28/5.29)."""
    figures = {}
    fig, axes = new_figure(len(logs), 1, figsize=(10, 2.6 * len(logs)), sharex=True)
    for ax, (label, log) in zip(np.atleast_1d(axes), logs.items()):
        e = log["q_nominal"] - log["q"]
        for j in range(e.shape[1]):
            ax.plot(log.time, e[:, j], lw=0.8, label=f"e{j + 1}")
        ax.set(title=label, ylabel="q^N − q [rad]")
        ax.legend(loc="upper right", fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.tight_layout()
    figures["tracking_errors"] = fig
    fig, axes = new_figure(1, 2, figsize=(12, 4))
    axes[0].semilogy(np.maximum(history_cost, 1e-300))
    axes[0].set(title="PSO (5.2): best cost (cf. Fig. 5.28)", xlabel="iteration", ylabel="Σ|q̈^pred − q̈^obs|")
    rel = (np.asarray(history_x, float) - np.asarray(truth, float)) / np.asarray(truth, float)
    for i, n in enumerate(names):
        axes[1].plot(rel[:, i] * 100, label=n)
    axes[1].set(title="best estimate vs original (cf. Fig. 5.29)", xlabel="iteration", ylabel="relative error [%]",
                ylim=(-30, 30))
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    figures["pso_convergence"] = fig
    return figures
