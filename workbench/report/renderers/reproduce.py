"""Renderer of a ``workbench reproduce`` folder: the claims with their verdict over the readings,
then one row per reading (the setup, the passage, the criterion, the numbers, the verdict)."""
from __future__ import annotations

import json
from pathlib import Path

from workbench.report.document import Document, machine_table, read_config, read_json
from workbench.report.renderers.registry import register_renderer

MARK = {"holds": "holds", "fails": "**fails**", "depends on reading": "depends on reading",
        "not testable as set up": "not testable as set up"}


def claim_verdicts(rows: list[dict]) -> list[tuple[str, str, str, int]]:
    """(experiment, claim, verdict over its readings, number of readings) per claim, in order: the
    common verdict; "depends on reading" where some readings hold and some fail; readings not
    testable as set up are left out unless all are."""
    groups: dict[tuple[str, str], list[str]] = {}
    for r in rows:
        groups.setdefault((r["experiment"], r["claim"]), []).append(r["verdict"])
    out = []
    for (e, c), vs in groups.items():
        testable = [v for v in vs if v != "not testable as set up"]
        if not testable:
            v = "not testable as set up"
        elif len(set(testable)) == 1:
            v = testable[0]
        else:
            v = "depends on reading"
        out.append((e, c, v, len(vs)))
    return out


@register_renderer("reproduce")
def render_reproduce(folder: str | Path) -> Path:
    folder = Path(folder)
    cfg = read_config(folder)
    summary = read_json(folder / "summary.json")
    rows = summary["rows"]
    doc = Document(f"The thesis' claims against the workbench ({summary['size']} size)")
    claims = claim_verdicts(rows)
    counts = {v: sum(c[2] == v for c in claims) for v in MARK}
    doc.para(f"{len(claims)} claims judged under {len(rows)} readings: {counts['holds']} hold, {counts['fails']} fail, "
             f"{counts['depends on reading']} depend on how an ambiguous setup is read, "
             f"{counts['not testable as set up']} are not testable as set up. Every number was measured by the runs "
             "of this report; the command of each row reproduces it.")
    doc.table(["experiment", "claim", "verdict over its readings", "readings"],
              [[e, c, MARK[v], str(n)] for e, c, v, n in claims])
    doc.heading("Readings")
    doc.table(["experiment", "claim", "thesis", "ours", "verdict", "reading"],
              [[r["experiment"], r["claim"], r["thesis"], r["ours"], MARK[r["verdict"]], r["reading"]] for r in rows])
    doc.heading("Commands")
    doc.bullets([f"{r['experiment']} — {r['claim']} — {r['reading'].split(' — ')[0]}: `{r['command']}`"
                 for r in rows])
    if cfg.get("errors"):
        doc.heading("Runs that raised")
        doc.bullets([f"{k}: {v}" for k, v in cfg["errors"].items()])
    doc.heading("Run times")
    doc.table(["run", "experiment", "options", "wall time [s]"],
              [[k, v["name"], json.dumps(v["options"]), f"{cfg['run_times_s'].get(k, float('nan')):.1f}"]
               for k, v in cfg.get("runs", {}).items()])
    machine_table(doc, cfg.get("machine"))
    return doc.write(folder)
