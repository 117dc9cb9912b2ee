"""Renderer of a comparison folder (``workbench compare``)."""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from workbench.report.comparison_text import C_NOTE, not_applicable, rows_of, speed_ratios, summary_table, verdict_line
from workbench.report.document import TOLERANCE_KEYS, Document, fmt, machine_table, read_config, read_json, us
from workbench.metrics.comparison import gap_statistics, timing_distribution
from workbench.report.renderers.registry import register_renderer
from workbench.report.figures.render import folder_figures


def _solver_options(doc: Document, methods: list[dict]) -> None:
    doc.heading("Solver options and tolerances")
    rows = []
    for m in methods:
        opts = m.get("effective_solver_options", m.get("solver_options", {}))
        tols = ", ".join(f"{k}={v}" for k, v in opts.items() if TOLERANCE_KEYS.search(k)) or "-"
        rows.append([m["name"], m["formulation"], json.dumps(m.get("formulation_options") or {}), m["solver"], tols])
    doc.table(["method", "formulation", "formulation options", "solver", "tolerances and limits"], rows)
    doc.code(json.dumps({m["name"]: m.get("effective_solver_options", m.get("solver_options", {})) for m in methods},
                        indent=2), "json")


def render_comparison(folder: str | Path, figures: bool = True) -> Path:
    """(Re)generate report.md, report.html and the PNG figures of a saved comparison folder."""
    folder = Path(folder)
    cfg = read_config(folder)
    saved = read_json(folder / "summary.json")
    rows = rows_of(saved["summary"])
    records = pd.read_csv(folder / "records.csv")
    methods = list(dict.fromkeys(records["method"]))
    unit = "RHC step" if cfg.get("problem_kind", "horizon") == "horizon" else "solve"

    doc = Document(f"Head-to-head comparison: {cfg['problem']} / {cfg['scenario']}")
    verdict = verdict_line(saved.get("verdict"), rows)
    if verdict:  # the answer first, then what it rests on
        doc.para(f"**{verdict[0].upper() + verdict[1:]}**")
    if cfg.get("scenario_description"):
        doc.para(cfg["scenario_description"])
    doc.bullets([
        f"steps: {cfg['steps']} ({cfg['instance_generation']}); every method solves exactly these instances",
        "warm start: each method shifts its own previous controls (states by Euler roll-out)",
        f"cost gap: (J − J_best)/max(|J_best|, 1), J_best = lowest cost with violation ≤ {cfg['feasibility_tol']:g}",
        "times: end-to-end solve call (build time apart); the solver's own time where it reports one",
        f"JIT: {cfg.get('jit')!s} for every method whose solver offers it"])

    tt = timing_distribution(records)
    own = dict(zip(tt["method"], tt["solver_reports_own_time"]))
    doc.heading("Summary")
    doc.table(*summary_table(rows, own))
    if any(r.c_timing is not None for r in rows):  # compare(..., c_timing=True)
        doc.para(C_NOTE)
    ratios = speed_ratios(rows)
    if ratios:
        doc.para("Median solve time relative to constrained/ipopt (measured in this run, one process):")
        doc.bullets(ratios)
    if figures:  # the figures right after the summary, the details after them
        doc.heading("Figures")
        for name, caption, png in folder_figures(folder, default=("comparison",)):
            doc.figure(name, caption, png)

    doc.heading("Timing distributions")
    doc.para(f"Per {unit}, over all {cfg['steps']} instances. End-to-end = the whole solve call from Python "
             "(argument conversion, solver, result decoding); solver's own = the time the solver reports for "
             "itself (n/a where it reports none); share = median of own/end-to-end.")
    doc.table(["method", "n", "end-to-end median [µs]", "p95", "min", "max", "solver's own median [µs]", "p95",
               "min", "share"],
              [[r["method"], r["n"], us(r["wall_median_s"]), us(r["wall_p95_s"]), us(r["wall_min_s"]),
                us(r["wall_max_s"])] + (
                   [us(r["solver_median_s"]), us(r["solver_p95_s"]), us(r["solver_min_s"]),
                    fmt(r["solver_share_median"], "{:.0%}")] if r["solver_reports_own_time"]
                   else ["= end-to-end*", "", "", ""]) for r in tt.to_dict("records")])
    if not tt["solver_reports_own_time"].all():
        doc.para("* the solver reported no time of its own for these methods (its result carries the "
                 "end-to-end time), so no split between solver and call overhead can be shown.")

    doc.heading("Cost gaps and violations")
    gap_rows = []
    for m in methods:
        g = gap_statistics(records[records["method"] == m], cfg["feasibility_tol"])
        gap_rows.append([m, f"{g['feasible']}/{g['solves']}"] + [fmt(g[k], "{:.2g}") for k in (
            "violation_median", "violation_max", "gap_median", "gap_p95", "gap_max")])
    doc.table(["method", f"feasible (≤ {cfg['feasibility_tol']:g})", "violation median", "violation max",
               "gap median", "gap p95", "gap max"], gap_rows)
    failures = records[~records["success"].astype(bool)]
    if not failures.empty:
        doc.para("Failures (status counts):")
        doc.bullets([f"{m}: {st} × {n}" for (m, st), n in failures.groupby(["method", "status"]).size().items()])
    title, items = not_applicable(cfg.get("not_applicable") or [])
    if items:
        doc.para(title[0].upper() + title[1:])
        doc.bullets(items)

    with doc.collapsed("Solver options and tolerances"):
        _solver_options(doc, cfg["methods"])
    with doc.collapsed("Setup of the problem"):
        doc.code(json.dumps(cfg["problem_setup"], indent=2), "json")
    with doc.collapsed("Machine and library versions"):
        machine_table(doc, cfg.get("machine"), "recorded by the run")
    return doc.write(folder)


register_renderer("comparison")(render_comparison)
