"""Figures of a closed-loop run: the thesis' tracking, error, force, acceleration, adaptation,
solve-time, friction and anti-windup plots, one panel per joint where it applies."""
from __future__ import annotations

from typing import Any, Callable

from workbench.loop.signals import symbol
from workbench.report.figures import new_figure
from workbench.report.figures.registry import register_figures

__all__ = ["closed_loop_figures", "draw_closed_loop"]


@register_figures("closed-loop")
def draw_closed_loop(data) -> dict[str, Any]:
    """The figures of every closed-loop log of a result (``LABEL_tracking``, ``LABEL_errors``, …),
    titled by the experiment (config ``experiment``), the log's scenario and its label."""
    name = data.config.get("experiment", "")
    out: dict[str, Any] = {}
    for label, log in data.logs.items():
        title = f"{name} {log.config.get('scenario', '')} ({label.replace('_', '-')})"
        out.update({f"{label}_{what}": fig for what, fig in closed_loop_figures(log, title).items()})
    return out


def closed_loop_figures(log, title: str) -> dict[str, Any]:
    """The thesis' figures of one closed-loop run (a :class:`~workbench.loop.simulate.RunLog`):
    tracking, errors, forces, accelerations, adaptation, solve time, and (when logged) friction z
    and the anti-windup signals; name → Figure (empty for an empty log)."""
    if log.steps == 0:
        return {}
    t = log.time
    names = log.coordinates
    nq = len(names)
    S = log.signals
    figures: dict[str, Any] = {}

    def save(fig, what: str) -> None:
        fig.suptitle(f"{title}: {what}")
        fig.tight_layout()
        figures[what] = fig

    def per_joint(what: str, draw: Callable) -> None:
        """One panel per joint, ``draw(ax, j)`` plots into it; labelled, legend where any, saved."""
        fig, axes = new_figure(nq, 1, figsize=(8, 2.2 * nq + 0.6), sharex=True, squeeze=False)
        for j, ax in enumerate(axes[:, 0]):
            draw(ax, j)
            ax.set_ylabel(names[j])
            if ax.get_legend_handles_labels()[0]:  # a log may carry none of the signals
                ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("t [s]")
        save(fig, what)

    def tracking(ax, j):
        ax.plot(t, S["q_nominal"][:, j], "k--", lw=1, label=symbol("q_nominal"))
        if "q_optimized" in S:
            ax.plot(t, S["q_optimized"][:, j], lw=1, label=symbol("q_optimized"))
        if "q_smoothed" in S:
            ax.plot(t, S["q_smoothed"][:, j], lw=1, label=symbol("q_smoothed"))
        ax.plot(t, S["q"][:, j], lw=1, label=symbol("q"))

    def errors(ax, j):
        if "q_optimized" in S:
            ax.plot(t, S["q_nominal"][:, j] - S["q_optimized"][:, j], lw=1, label="$q^N - q^O$")
            ax.plot(t, S["q_optimized"][:, j] - S["q"][:, j], lw=1, label="$q^O - q$")
            if "q_smoothed" in S:
                ax.plot(t, S["q_smoothed"][:, j] - S["q"][:, j], lw=1, label="$q^{Os} - q$ (tracked)")
        else:
            ax.plot(t, S["q_nominal"][:, j] - S["q"][:, j], lw=1, label="$q^N - q$")

    def forces(ax, j):
        if "force_optimized" in S:
            ax.plot(t, S["force_optimized"][:, j], lw=1, label=f"{symbol('force_optimized')} (optimization)")
        if "force_computed" in S:
            ax.plot(t, S["force_computed"][:, j], lw=0.8, alpha=0.7, label=symbol("force_computed"))
        ax.plot(t, S["force_applied"][:, j], lw=1, label=f"{symbol('force_applied')} exerted")
        if "friction_force" in S:
            ax.plot(t, S["friction_force"][:, j], lw=0.8, label=symbol("friction_force"))

    def accelerations(ax, j):
        for key in ("qdd_nominal", "qdd_optimized", "qdd_smoothed", "qdd_desired", "qdd_deformed", "qdd_real"):
            if key in S:
                ax.plot(t, S[key][:, j], lw=0.8, label=symbol(key))

    for what, draw in (("tracking", tracking), ("errors", errors), ("forces", forces),
                       ("accelerations", accelerations)):
        per_joint(what, draw)

    if "adaptation" in S:
        fig, ax = new_figure(figsize=(8, 2.6))
        ax.plot(t, S["adaptation"], lw=0.8)
        ax.set_ylabel("adaptation signal")
        ax.set_xlabel("t [s]")
        save(fig, "adaptation")

    if "solve_time" in S:
        fig, (a1, a2) = new_figure(1, 2, figsize=(9, 2.8))
        a1.plot(t, 1e3 * S["solve_time"], lw=0.6)
        a1.set_xlabel("t [s]")
        a1.set_ylabel("solve time [ms]")
        a2.hist(1e3 * S["solve_time"], bins=50)
        a2.set_xlabel("solve time [ms]")
        save(fig, "solve_time")

    if "friction_z" in S:
        fig, axes = new_figure(nq, 2, figsize=(9, 2.2 * nq + 0.6), squeeze=False)
        for j in range(nq):
            axes[j, 0].plot(t, S["friction_force"][:, j], lw=0.8)
            axes[j, 0].set_ylabel(f"F friction {names[j]}")
            axes[j, 1].plot(S["qd"][:, j], S["friction_z"][:, j], lw=0.8)
            axes[j, 1].set_xlabel(f"velocity {names[j]}")
            axes[j, 1].set_ylabel("z")
        save(fig, "friction")

    if "error_integral" in S and "weight" in S:
        fig, (a1, a2) = new_figure(1, 2, figsize=(9, 2.8))
        a1.plot(t, S["error_integral"], lw=0.8)
        a1.set_ylabel(symbol("error_integral"))
        a1.set_xlabel("t [s]")
        a2.plot(t, S["weight"], lw=0.8)
        a2.set_ylabel(symbol("weight"))
        a2.set_xlabel("t [s]")
        save(fig, "integral_weight")
    return figures
