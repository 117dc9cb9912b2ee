"""Renderer of a closed-loop folder (``workbench simulate``): logs, summaries, figures."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from workbench.report.document import Document, cell, dist_row, flatten, machine_table, folder_title, read_json
from workbench.report.figures.render import folder_figures
from workbench.report.renderers.registry import register_renderer


def simulation_logs(folder: Path) -> list[str]:
    """Names of the RunLogs in a folder: every NAME.nc (NAME.config.json beside it is optional)."""
    return sorted(p.stem for p in folder.glob("*.nc") if not p.name.startswith("."))


def render_simulation(folder: str | Path) -> Path:
    """Report of a ``workbench simulate`` folder: every ``NAME.nc`` log (with NAME.config.json,
    written by :func:`workbench.loop.log.save_log`), summary.json / metrics.json when present,
    the solve-time distribution and the figures its configuration names (drawn from the logs and
    files; a folder that names none: the closed-loop figures of its logs)."""
    from workbench.loop.log import load_log

    folder = Path(folder)
    names = simulation_logs(folder)
    if not names:
        raise ValueError(f"report: {folder} has no simulation logs (NAME.nc + NAME.config.json)")
    summary = read_json(folder / "summary.json") if (folder / "summary.json").is_file() else {}
    metrics = read_json(folder / "metrics.json") if (folder / "metrics.json").is_file() else {}
    logs = {n: load_log(folder, n) for n in names}
    first = next(iter(logs.values()))
    title = first.config.get("experiment") or folder_title(folder)
    doc = Document(f"Closed-loop simulation: {title}")
    doc.bullets([f"{n}: {lg.config.get('scenario', '')} ({lg.config.get('variant', '')}), {lg.steps} steps of "
                 f"dt = {lg.dt:g} s, status {lg.status}" + (f" — stopped: {lg.stop}" if lg.stop else "")
                 + f", wall time {lg.wall_time:.2f} s" for n, lg in logs.items()])

    labels = {n.removeprefix("log_") for n in names}
    if summary and all(isinstance(v, dict) for v in summary.values()) and set(summary) <= labels:
        summaries = {k: flatten(v) for k, v in summary.items()}  # one column per variant (adaptive, …)
    else:
        summaries = {"value": flatten(summary)} if summary else {}
    if summaries:
        doc.heading("Summary")
        keys = list(dict.fromkeys(k for s in summaries.values() for k in s))
        doc.table(["quantity"] + list(summaries), [[k] + [cell(s.get(k)) for s in summaries.values()] for k in keys])

    doc.heading("Solve and step times")
    rows = []
    for n, lg in logs.items():
        for sig, label in (("solve_time", "RHC solve (end-to-end)"), ("solver_time", "solver's own")):
            if sig in lg.signals:
                rows.append(dist_row(f"{n}: {label}", np.asarray(lg.signals[sig], float).ravel()))
        if lg.step_time is not None:
            rows.append(dist_row(f"{n}: whole control step", np.asarray(lg.step_time, float).ravel()))
    if rows:
        doc.table(["signal", "n", "median [µs]", "p95 [µs]", "min [µs]", "max [µs]", "total [s]"], rows)
    else:
        doc.para("No per-step timing signals were logged.")
    if metrics:
        doc.heading("Error metrics")
        per = metrics if all(isinstance(v, dict) for v in metrics.values()) else {"run": metrics}
        flat = {label: flatten(m) for label, m in per.items()}
        keys = list(dict.fromkeys(k for f in flat.values() for k in f))
        doc.table(["metric"] + list(flat), [[k] + [cell(f.get(k)) for f in flat.values()] for k in keys])
    doc.heading("Configuration (solver and controller options)")
    for n, lg in logs.items():
        doc.para(f"**{n}**")
        doc.code(json.dumps(lg.config, indent=2, default=str), "json")
    machine_table(doc, first.config.get("machine"))

    figs = folder_figures(folder, default=("closed-loop",))  # drawn now from the logs and files
    if figs:
        doc.heading("Figures")
        for name, caption, data in figs:
            doc.figure(name, caption, data)
    return doc.write(folder)


register_renderer("simulation")(render_simulation)
