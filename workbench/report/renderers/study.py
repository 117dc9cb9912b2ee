"""Renderer of a study folder (study.json, study.md, runs/, figures)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from workbench.report.document import (Document, fmt, machine_table, folder_title,
                                       read_json)
from workbench.metrics.comparison import timing_distribution
from workbench.report.figures.render import folder_figures
from workbench.report.renderers.registry import register_renderer


def render_study(folder: str | Path) -> Path:
    """Report of a study folder (:mod:`workbench.experiments.grid.study`: study.md, study.json, runs/*.json,
    figures): the study's own tables, the per-case wall-time distribution per controller, the
    figures study.json names (drawn from runs/), and the versions."""
    folder = Path(folder)
    summary = read_json(folder / "study.json")
    doc = Document(f"Study: {summary.get('study') or summary.get('name') or folder_title(folder)}")
    if (folder / "study.md").is_file():
        doc.add_markdown((folder / "study.md").read_text(), folder)
    cases = []
    for p in sorted((folder / "runs").glob("*.json")) if (folder / "runs").is_dir() else []:
        if not p.name.startswith("."):
            rec = read_json(p)
            case = rec.get("case", {})
            cases.append({"method": case.get("method", "?"), "wall_time_s": rec.get("wall_time"),
                          "solver_time_s": rec.get("sim_wall_time")})
    if cases:
        table = pd.DataFrame(cases).dropna(subset=["wall_time_s"]).sort_values("method", kind="stable")
        if not table.empty:
            doc.heading("Wall time per case")
            doc.para("One row per method over its cases: the whole case (end to end) beside the closed-loop "
                     "simulation alone, as the study recorded them.")
            tt = timing_distribution(table)
            doc.table(["method", "cases", "case median [s]", "p95", "min", "simulation median [s]", "p95", "min"],
                      [[r["method"], r["n"], fmt(r["wall_median_s"], "{:.3f}"), fmt(r["wall_p95_s"], "{:.3f}"),
                        fmt(r["wall_min_s"], "{:.3f}"), fmt(r["solver_median_s"], "{:.3f}"),
                        fmt(r["solver_p95_s"], "{:.3f}"), fmt(r["solver_min_s"], "{:.3f}")]
                       for r in tt.to_dict("records")])
    shown = {b[1] for b in doc.blocks if b[0] == "fig"}  # a study.md of an older folder embeds its own
    figures = [f for f in folder_figures(folder) if f[0] not in shown]
    if figures:
        doc.heading("Figures")
        for name, caption, png in figures:
            doc.figure(name, caption, png)
    machine_table(doc, summary.get("machine"))
    return doc.write(folder)


register_renderer("study")(render_study)
