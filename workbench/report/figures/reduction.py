"""Figure of the reduced-gradient variants of one static problem (thesis §2.1.1, cf. Figs. 2.1,
2.2, 2.5): cost and reduced-gradient norm per iteration, drawn from the run's history table and
the reference optimum of its summary."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

from workbench.report.figures import new_figure
from workbench.report.figures.registry import register_figures

__all__ = ["reduction_figure", "draw_reduction"]


@register_figures("reduction")
def draw_reduction(data) -> dict:
    """The figure of a reduction experiment, from history.csv and the reference optimum of its
    summary (config ``reference_solver``: the key ``reference_SOLVER``; ``title``)."""
    solver = data.config["reference_solver"]
    history = data.artifact("history.csv").to_dict("records")
    fig = reduction_figure(history, data.summary[f"reference_{solver}"]["cost"], solver.upper(),
                           data.config.get("title", ""))
    return {data.config["experiment"].replace("-", "_"): fig}


def reduction_figure(history: Sequence[Mapping[str, Any]], reference_cost: float, reference_label: str,
                     title: str = ""):
    """Two panels over the reduced-gradient iterations: f and ‖reduced gradient‖ (log scale), one
    line per variant in the order of ``history`` (rows {variant, iteration, cost,
    reduced_gradient_norm}, as history.csv), the reference optimum dashed."""
    fig, axes = new_figure(1, 2, figsize=(11, 4))
    variants: dict[str, list[Mapping[str, Any]]] = {}
    for row in history:
        variants.setdefault(str(row["variant"]), []).append(row)
    for label, rows in variants.items():
        iterations = [r["iteration"] for r in rows]
        axes[0].plot(iterations, [r["cost"] for r in rows], label=label)
        axes[1].semilogy(iterations, [r["reduced_gradient_norm"] for r in rows], label=label)
    axes[0].axhline(reference_cost, color="k", lw=0.8, ls="--", label=f"{reference_label} optimum")
    axes[0].set_xlabel("reduced-gradient iteration"), axes[0].set_ylabel("f")
    axes[1].set_xlabel("reduced-gradient iteration"), axes[1].set_ylabel("‖reduced gradient‖")
    axes[0].legend(fontsize=8), axes[1].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
