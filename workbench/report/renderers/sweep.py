"""Renderer of a sweep folder (``workbench sweep``)."""
from __future__ import annotations

import json
from pathlib import Path


from workbench.report.document import (Document, fmt, machine_table,
                                       read_config, us)
from workbench.metrics.comparison import timing_distribution
from workbench.report.renderers.registry import register_renderer
from workbench.report.figures.render import folder_figures
from workbench.report.figures.sweep import sweep_axis
from workbench.report.readers import load_sweep
from workbench.report.renderers.comparison import _solver_options


def render_sweep(folder: str | Path) -> Path:
    """Report of a sweep folder (``workbench sweep``): runs table, timing and cost gap vs the axes."""
    folder = Path(folder)
    cfg = read_config(folder)
    table = load_sweep(folder)
    steps = load_sweep(folder, level="step")
    doc = Document(f"Sweep: {cfg['name']}")
    if cfg.get("description"):
        doc.para(cfg["description"])
    n_ok = int((table["status"] == "ok").sum()) if not table.empty else 0
    doc.bullets([f"runs: {len(table)} finished of {cfg.get('runs_total', '?')} in the grid ({n_ok} ok)",
                 f"run kind: {cfg.get('run_kind')}; options {json.dumps(cfg.get('options', {}))}",
                 f"execution (last invocation): {_execution(cfg.get('execution'))}; with several workers the runs "
                 "ran concurrently, so absolute times include any contention between them — compare methods "
                 "within one sweep, not across machines",
                 "cost gap: recomputed across the methods of the sweep that solved the same instance sequence "
                 "(same problem, scenario, horizon, dt, steps, seed)"])
    if not table.empty and cfg.get("run_kind") == "compare":
        ok = table[table["status"] == "ok"]
        doc.heading("Runs")
        cols = [c for c in ("problem", "scenario", "method", "horizon", "dt", "steps", "seed") if c in table]
        doc.table(cols + ["status", "success", "median [µs]", "p95 [µs]", "min [µs]", "solver's own median [µs]",
                          "iterations", "gap median", "gap max", "max violation", "run [s]"],
                  [[fmt(r.get(c), "{:g}") if isinstance(r.get(c), float) else str(r.get(c)) for c in cols]
                   + [str(r["status"]), fmt(r.get("success_rate"), "{:.0%}"), us(r.get("solve_time_median_s")),
                      us(r.get("solve_time_p95_s")), us(r.get("solve_time_min_s")),
                      us(r.get("solver_time_median_s")), fmt(r.get("iterations_median"), "{:.0f}"),
                      fmt(r.get("cost_gap_median"), "{:.2g}"), fmt(r.get("cost_gap_max"), "{:.2g}"),
                      fmt(r.get("max_violation"), "{:.2g}"), fmt(r.get("elapsed_s"), "{:.2f}")]
                   for r in table.to_dict("records")])
        bad = table[table["status"] != "ok"]
        if not bad.empty:
            doc.para("Runs that did not produce a result:")
            doc.bullets([f"{r['method']} HL={r.get('horizon')}: {r['status']} — {r.get('error') or r.get('reason')}"
                         for r in bad.to_dict("records")])
        if not steps.empty:
            doc.heading("Timing distributions per method (all steps of all runs)")
            tt = timing_distribution(steps.sort_values("method", kind="stable"))
            doc.table(["method", "n", "end-to-end median [µs]", "p95", "min", "solver's own median [µs]", "p95", "min"],
                      [[r["method"], r["n"], us(r["wall_median_s"]), us(r["wall_p95_s"]), us(r["wall_min_s"])]
                       + ([us(r["solver_median_s"]), us(r["solver_p95_s"]), us(r["solver_min_s"])]
                          if r["solver_reports_own_time"] else ["= end-to-end*", "", ""])
                       for r in tt.to_dict("records")])
            if not tt["solver_reports_own_time"].all():
                doc.para("* the solver reported no time of its own (its result carries the end-to-end time).")
        axis = sweep_axis(ok) if not ok.empty else None
        figures = folder_figures(folder, ("sweep",), {
            "sweep_time": f"Median solve time (bars: min…p95) against {axis}",
            "sweep_gap": f"Median cost gap and max violation against {axis}"})
        if figures:
            doc.heading("Figures")
            for name, caption, png in figures:
                doc.figure(name, caption, png)
        first = next((r for r in _iter_run_files(folder) if r.get("config", {}).get("methods")), None)
        if first is not None:
            methods = {}
            for rec in _iter_run_files(folder):
                for m in rec.get("config", {}).get("methods", []):
                    methods.setdefault(m["name"], m)
            _solver_options(doc, list(methods.values()))
    elif not table.empty:
        doc.heading("Runs")
        skip = {"id", "kind", "error", "reason"}
        cols = [c for c in table.columns if c not in skip]
        doc.table(cols, [[fmt(r[c], "{:.4g}") if isinstance(r[c], float) else str(r[c]) for c in cols]
                         for r in table.to_dict("records")])
    src = (folder / "sweep.toml").read_text() if (folder / "sweep.toml").is_file() else cfg.get("source", "")
    if src:
        doc.heading("Sweep file")
        doc.code(src, "toml")
    machine_table(doc, cfg.get("machine"), "recorded by the sweep's driver; each run records its worker's in runs/*.json")
    return doc.write(folder)


def _execution(ex: dict | None) -> str:
    if not ex:
        return "not recorded"
    if ex.get("mode") == "serial":
        return "serial, in the driver's process"
    if ex.get("mode") == "scheduler":
        return f"existing dask scheduler {ex.get('scheduler')}"
    return f"dask LocalCluster of {ex.get('workers')} processes ({ex.get('start_method')})"


def _iter_run_files(folder: Path):
    for p in sorted((folder / "runs").glob("*.json")):
        if not p.name.startswith("."):
            yield json.loads(p.read_text())


register_renderer("sweep")(render_sweep)
