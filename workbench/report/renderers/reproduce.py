"""Renderer of a ``workbench reproduce`` folder: one row per thesis claim, with the verdict."""
from __future__ import annotations

import json
from pathlib import Path

from workbench.report.document import Document, machine_table, read_config, read_json
from workbench.report.renderers.registry import register_renderer

MARK = {"holds": "holds", "fails": "**fails**", "depends on reading": "depends on reading",
        "not testable as set up": "not testable as set up"}


@register_renderer("reproduce")
def render_reproduce(folder: str | Path) -> Path:
    folder = Path(folder)
    cfg = read_config(folder)
    summary = read_json(folder / "summary.json")
    rows = summary["rows"]
    doc = Document(f"The thesis' claims against the workbench ({summary['size']} size)")
    counts = {v: sum(r["verdict"] == v for r in rows) for v in MARK}
    untestable = counts["not testable as set up"]
    doc.para(f"{len(rows)} claims: {counts['holds']} hold, {counts['fails']} fail, {counts['depends on reading']} "
             "depend on how an ambiguous setup is read" + (f", {untestable} cannot be tested as set up" if untestable
                                                            else "") +
             ". Every number was measured by the runs of this report; the command of each row reproduces it.")
    doc.table(["experiment", "claim", "thesis", "ours", "verdict", "reading"],
              [[r["experiment"], r["claim"], r["thesis"], r["ours"], MARK[r["verdict"]], r["reading"]] for r in rows])
    doc.heading("Commands")
    doc.bullets([f"{r['experiment']} — {r['claim']}: `{r['command']}`" for r in rows])
    if cfg.get("errors"):
        doc.heading("Runs that raised")
        doc.bullets([f"{k}: {v}" for k, v in cfg["errors"].items()])
    doc.heading("Run times")
    doc.table(["run", "experiment", "options", "wall time [s]"],
              [[k, v["name"], json.dumps(v["options"]), f"{cfg['run_times_s'].get(k, float('nan')):.1f}"]
               for k, v in cfg.get("runs", {}).items()])
    machine_table(doc, cfg.get("machine"))
    return doc.write(folder)
