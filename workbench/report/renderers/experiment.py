"""Renderer of a generic experiment folder: its JSON results as tables, configuration, figures."""
from __future__ import annotations

import json
from pathlib import Path


from workbench.report.document import (TOLERANCE_KEYS, Document, cell, flatten, machine_table, folder_title,
                                       read_config, read_json)
from workbench.report.figures.render import folder_figures
from workbench.report.renderers.registry import register_renderer


def render_experiment(folder: str | Path) -> Path:
    """Generic report of an experiment folder without RunLogs (e.g. inverse kinematics, which saves
    NumPy archives): every JSON file as a table of its scalar and short-list entries, the configuration
    as JSON, and the figures its configuration names, drawn from the folder's files (embedded)."""
    folder = Path(folder)
    files = sorted(p for p in folder.glob("*.json") if not p.name.startswith(".") and p.name != "config.json")
    cfg = read_config(folder) if (folder / "config.json").is_file() else {}
    doc = Document(f"Experiment: {cfg.get('experiment') or folder_title(folder)}")
    for p in files:
        data = read_json(p)
        flat = flatten(data) if isinstance(data, dict) else {"value": data}
        doc.heading(p.stem.replace("_", " ").capitalize())
        doc.table(["quantity", "value"], [[k, cell(v)] for k, v in flat.items()])
    timing = {k: v for k, v in flatten(cfg).items() if TOLERANCE_KEYS.search(k)}
    if timing:
        doc.heading("Solver options and tolerances")
        doc.table(["option", "value"], [[k, cell(v)] for k, v in timing.items()])
    if cfg:
        doc.heading("Configuration")
        doc.code(json.dumps(cfg, indent=2, default=str), "json")
    machine_table(doc, cfg.get("machine"))
    figures = folder_figures(folder)
    if figures:
        doc.heading("Figures")
        for name, caption, png in figures:
            doc.figure(name, caption, png)
    return doc.write(folder)


register_renderer("experiment")(render_experiment)
