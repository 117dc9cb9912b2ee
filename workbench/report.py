"""Comparison reports: a folder with the raw records, the configuration, figures and Markdown.

``save_comparison(comp, folder)`` writes the data (atomically); ``render_comparison(folder)``
regenerates report.md and the figures from those files alone, so ``workbench report FOLDER``
never recomputes anything.
"""
from __future__ import annotations

import io
import json
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from .io import atomic_write_bytes, atomic_write_json, atomic_write_text

__all__ = ["save_comparison", "render_comparison", "render"]


def save_comparison(comp, folder: str | Path, render_figures: bool = True) -> Path:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_json(folder / "config.json", {"kind": "comparison", **comp.config})
    atomic_write_json(folder / "summary.json", comp.to_json() | {"summary": comp.summary})
    atomic_write_text(folder / "records.csv", comp.records.to_csv(index=False))
    if not comp.trajectories.empty:
        atomic_write_text(folder / "trajectories.csv", comp.trajectories.to_csv(index=False))
    render_comparison(folder, figures=render_figures)
    return folder


def _fig_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(fig)
    return buf.getvalue()


def _figures(folder: Path, records: pd.DataFrame, traj: pd.DataFrame | None) -> list[tuple[str, str]]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    methods = list(dict.fromkeys(records["method"]))
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(methods) + 1.5))
    data = [records.loc[records["method"] == m, "wall_time_s"].to_numpy() * 1e6 for m in methods]
    ax.boxplot(data, vert=False, showfliers=True)
    ax.set_yticks(range(1, len(methods) + 1), methods)
    ax.set_xscale("log")
    ax.set_xlabel("solve time per RHC step [µs] (log scale)")
    ax.set_title("Solve-time distribution per method")
    atomic_write_bytes(folder / "solve_time.png", _fig_bytes(fig))
    out.append(("solve_time.png", "Solve-time distribution per method"))

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for m in methods:
        d = records[records["method"] == m]
        axes[0].semilogy(d["step"], np.maximum(d["cost_gap"].abs(), 1e-18), ".-", label=m, ms=3)
        axes[1].semilogy(d["step"], np.maximum(d["max_violation"], 1e-18), ".-", label=m, ms=3)
    axes[0].set_ylabel("|cost gap| (floored at 1e-18)")
    axes[1].set_ylabel("max violation (floored at 1e-18)")
    axes[1].set_xlabel("step")
    axes[0].legend(fontsize=7, loc="best")
    atomic_write_bytes(folder / "cost_violation.png", _fig_bytes(fig))
    out.append(("cost_violation.png", "Cost gap and true constraint violation per step"))

    if traj is not None and not traj.empty:
        qcols = [c for c in traj.columns if c.startswith("q")]
        fig, axes = plt.subplots(len(qcols), 1, figsize=(9, 2.6 * len(qcols)), sharex=True, squeeze=False)
        for j, c in enumerate(qcols):
            ax = axes[j, 0]
            for m, d in traj.groupby("method", sort=False):
                style = dict(color="k", lw=2.5, alpha=0.35) if m.startswith("reference") else dict(lw=1)
                ax.plot(d["t"], d[c], label=m, **style)
            ax.set_ylabel(f"{c} [rad or m]")
        axes[-1, 0].set_xlabel("t [s]")
        axes[0, 0].legend(fontsize=7)
        axes[0, 0].set_title("Optimised q(2) of each step against the reference q^N")
        atomic_write_bytes(folder / "trajectories.png", _fig_bytes(fig))
        out.append(("trajectories.png", "Optimised trajectories against the reference"))
    return out


def _fmt(v, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    return fmt.format(v)


def render_comparison(folder: str | Path, figures: bool = True) -> Path:
    """(Re)generate report.md and the PNG figures of a saved comparison folder."""
    folder = Path(folder)
    cfg_path = folder / "config.json"
    if not cfg_path.is_file():
        raise ValueError(f"report: {folder} has no config.json (not a saved run)")
    cfg = json.loads(cfg_path.read_text())
    summary = json.loads((folder / "summary.json").read_text())["summary"]
    records = pd.read_csv(folder / "records.csv")
    traj = pd.read_csv(folder / "trajectories.csv") if (folder / "trajectories.csv").is_file() else None
    figs = _figures(folder, records, traj) if figures else []

    lines = [f"# Head-to-head comparison: {cfg['problem']} / {cfg['scenario']}", "",
             f"{cfg.get('scenario_description', '')}", "", *([cfg["scenario_notes"], ""] if cfg.get("scenario_notes") else []),
             f"- steps: {cfg['steps']} ({cfg['instance_generation']}); every method solves exactly these instances",
             "- warm start: each method shifts its own previous controls (states by Euler roll-out)",
             f"- cost gap: (J − J_best)/max(|J_best|, 1), J_best = lowest cost with violation ≤ {cfg['feasibility_tol']:g}",
             "- times: end-to-end solve call (build time apart); solver's own time where it reports one", "",
             "| method | success | median [µs] | p95 [µs] | min [µs] | solver's own median [µs] | iterations | cost median | gap median | gap max | max violation | median max\\|u\\| | build [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        lines.append("| " + " | ".join([
            s["method"], _fmt(s["success_rate"], "{:.0%}"), _fmt(s["solve_time_median_s"] * 1e6, "{:.1f}"),
            _fmt(s["solve_time_p95_s"] * 1e6, "{:.1f}"), _fmt(s["solve_time_min_s"] * 1e6, "{:.1f}"),
            _fmt(s["solver_time_median_s"] * 1e6, "{:.1f}"), _fmt(s["iterations_median"], "{:.0f}"),
            _fmt(s["cost_median"], "{:.6g}"), _fmt(s["cost_gap_median"], "{:.2g}"), _fmt(s["cost_gap_max"], "{:.2g}"),
            _fmt(s["max_violation"], "{:.2g}"), _fmt(s.get("max_abs_control_median"), "{:.3g}"),
            _fmt(s["build_time_s"], "{:.2f}")]) + " |")
    ref = next((s for s in summary if s["method"] in ("constrained/ipopt",)), None)
    if ref and ref["solve_time_median_s"] > 0:
        lines += ["", "Median solve time relative to constrained/ipopt (measured in this run, one process):", ""]
        for s in summary:
            lines.append(f"- {s['method']}: {ref['solve_time_median_s'] / s['solve_time_median_s']:.2f}× as fast")
    if cfg.get("not_applicable"):
        lines += ["", "Not applicable:", ""] + [f"- {x['method']}: {x['reason']}" for x in cfg["not_applicable"]]
    failures = records[~records["success"].astype(bool)]
    if not failures.empty:
        lines += ["", "Failures (status counts):", ""]
        for (m, st), n in failures.groupby(["method", "status"]).size().items():
            lines.append(f"- {m}: {st} × {n}")
    lines += ["", "## Setup", "", "```json", json.dumps(cfg["problem_setup"], indent=2), "```", "",
              "## Solver options", ""]
    for m in cfg["methods"]:
        lines.append(f"- **{m['name']}**: formulation options {m['formulation_options'] or '{}'}; "
                     f"solver options {m['effective_solver_options']}")
    mi = cfg["machine"]
    lines += ["", "## Machine", "", f"Python {mi['python']}, CasADi {mi['casadi']}, NumPy {mi['numpy']}, SciPy {mi['scipy']}, "
              f"OSQP {mi['osqp']}; {mi['platform']}; {mi['cpu_count']} CPUs; load average {mi.get('load_average')}", ""]
    for name, caption in figs:
        lines += [f"![{caption}]({name})", ""]
    lines += [f"_generated {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} from the files in this folder_"]
    atomic_write_text(folder / "report.md", "\n".join(lines) + "\n")
    return folder / "report.md"


def render(folder: str | Path) -> Path:
    """Regenerate the report of any saved folder (dispatch on config.json's ``kind``)."""
    folder = Path(folder)
    cfg_path = folder / "config.json"
    if not cfg_path.is_file():
        raise ValueError(f"report: {folder} has no config.json (not a saved run)")
    kind = json.loads(cfg_path.read_text()).get("kind")
    if kind == "comparison":
        return render_comparison(folder)
    raise ValueError(f"report: no renderer for a folder of kind {kind!r}")
