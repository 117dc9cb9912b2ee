"""Figures of a benchmark: performance profiles on a log₂ τ axis (over all problems and per kind),
and the per-problem speed ratios with their bootstrap intervals — the figure set "benchmark",
drawn from the folder's ``benchmark.json``. Every method is drawn with :func:`.style.method_style`."""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from workbench.report.figures import new_figure
from workbench.report.figures.registry import register_figures
from workbench.report.figures.style import method_style

__all__ = ["profile_figure", "ratio_figure", "draw_benchmark", "KIND_TITLES"]

KIND_TITLES = {"all": "all problems", "horizon": "horizon problems (receding-horizon instances)",
               "static": "static NLPs"}
CAPTIONS = {"profiles": f"Performance profiles over {KIND_TITLES['all']}: solve time, iterations, build time",
            "profiles_horizon": f"Performance profiles over the {KIND_TITLES['horizon']}",
            "profiles_static": f"Performance profiles over the {KIND_TITLES['static']}",
            "speed_ratios": "Speed ratio of the best embedded method per problem, bootstrap 95 % intervals"}
LABELS = {"solve_time_median_s": "solve time (median per problem)", "iterations_median": "iterations (median per problem)",
          "build_s": "build time"}


@register_figures("benchmark", CAPTIONS)
def draw_benchmark(data) -> dict:
    """The profiles (all problems, then each kind) and the speed ratios of a benchmark.json."""
    s = data.artifact("benchmark.json")
    n = s["problem_counts"]
    out = {"profiles": profile_figure(s["profiles"], LABELS, f"{s['collection']}: {KIND_TITLES['all']}", n["all"])}
    for kind, prof in s.get("profiles_by_kind", {}).items():
        out[f"profiles_{kind}"] = profile_figure(prof, LABELS, f"{s['collection']}: {KIND_TITLES[kind]}", n[kind])
    done = [r for r in s.get("speed_ratios", []) if r.get("ratio") is not None]
    if done:
        out["speed_ratios"] = ratio_figure(done)
    return out


def _step(points: Sequence[Sequence[float]], tau_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The right-continuous step function of stored breakpoints, drawn out to ``tau_max``."""
    t = [p[0] for p in points] + [tau_max]
    r = [p[1] for p in points] + [points[-1][1]]
    return np.log2(np.asarray(t, dtype=float)), np.asarray(r, dtype=float)


def profile_figure(profiles: Mapping[str, Mapping[str, Sequence[Sequence[float]]]], labels: Mapping[str, str],
                   title: str, n_problems: int):
    """One panel per metric: ρ_s(τ) against log₂ τ for every method, one legend for all panels."""
    metrics = [m for m in labels if m in profiles]
    fig, axes = new_figure(1, len(metrics), figsize=(5.2 * len(metrics), 4.6), squeeze=False)
    methods = list(dict.fromkeys(s for m in metrics for s in profiles[m]))
    for ax, metric in zip(axes[0], metrics):
        finite = [p[0] for pts in profiles[metric].values() for p in pts if math.isfinite(p[0])]
        tau_max = max(2.0, 1.25 * max(finite, default=1.0))
        for s in methods:
            pts = profiles[metric].get(s)
            if not pts:
                continue
            x, y = _step(pts, tau_max)
            style = method_style(s)
            ax.step(x, y, where="post", color=style["color"], linestyle=style["linestyle"], lw=1.4)
            ax.plot(x[:-1], y[:-1], linestyle="none", marker=style["marker"], color=style["color"], ms=5)
        ax.set_xlim(0, math.log2(tau_max))
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("log₂ τ  (within a factor τ of the best method)")
        ax.set_title(labels[metric], fontsize=10)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"ρ(τ): share of the {n_problems} problems solved within τ × best")
    handles = []
    for s in methods:
        st = method_style(s)
        line, = axes[0][0].plot([], [], color=st["color"], linestyle=st["linestyle"], marker=st["marker"], label=s)
        handles.append(line)
    fig.legend(handles=handles, loc="lower center", ncol=min(4, max(1, len(methods))), fontsize=8,
               bbox_to_anchor=(0.5, -0.02 - 0.035 * math.ceil(len(methods) / 4)))
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def ratio_figure(ratios: Sequence[Mapping[str, Any]]):
    """Per problem and baseline: the speed ratio of the best embedded method (log scale) with its
    bootstrap 95 % interval; the marker and colour are the baseline's method style."""
    done = [r for r in ratios if r.get("ratio") is not None]
    problems = list(dict.fromkeys(r["problem"] for r in done))
    baselines = list(dict.fromkeys(r["baseline"] for r in done))
    fig, ax = new_figure(figsize=(9, 0.55 * max(len(problems), 1) + 1.8))
    for j, b in enumerate(baselines):
        st = method_style(b)
        rows = [r for r in done if r["baseline"] == b]
        y = np.array([problems.index(r["problem"]) for r in rows], dtype=float) + (j - (len(baselines) - 1) / 2) * 0.25
        x = np.array([r["ratio"] for r in rows])
        lo = x - np.array([r["ci95"][0] for r in rows])
        hi = np.array([r["ci95"][1] for r in rows]) - x
        ax.errorbar(x, y, xerr=[np.clip(lo, 0, None), np.clip(hi, 0, None)], linestyle="none", marker=st["marker"],
                    color=st["color"], capsize=3, label=f"over {b}")
    ax.axvline(1.0, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_yticks(range(len(problems)), [f"{p}\n({next(r['faster'] for r in done if r['problem'] == p)})"
                                         for p in problems], fontsize=7)
    ax.set_ylim(len(problems) - 0.5, -0.5)
    ax.set_xlabel("speed ratio: median baseline time / median time of the best embedded method (> 1: faster)")
    ax.set_title("Best embedded method per problem against the baselines, bootstrap 95 % intervals", fontsize=10)
    if baselines:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return fig
