"""Renderer of a benchmark folder (``workbench benchmark``): the verdict and the performance
profiles first, then the solved counts and shifted geometric means, the speed ratios with their
intervals, the problems, the timing protocol with the noise estimate; the options, every row,
the machine and the methods that did not run in collapsed sections. Everything is read from
``benchmark.json`` and ``config.json`` — nothing is recomputed."""
from __future__ import annotations

import json
import math
from pathlib import Path

from workbench.report.benchmark_text import METRICS, SHIFTS, rows_from, solved_table, value_text, verdict_line
from workbench.report.document import Document, duration, fmt, machine_table, read_config, read_json
from workbench.report.figures.benchmark import KIND_TITLES
from workbench.report.figures.render import folder_figures
from workbench.report.renderers.registry import register_renderer


def _duration(v) -> str:
    return "n/a" if v is None or not math.isfinite(float(v)) else duration(float(v))


def _grouped_reasons(items: list[dict]) -> list[str]:
    by: dict[str, list[str]] = {}
    for na in items:
        by.setdefault(na["reason"], []).append(f"{na['problem']} {na['method']}")
    return [f"{reason}: {', '.join(sorted(set(who)))}" for reason, who in by.items()]


@register_renderer("benchmark")
def render_benchmark(folder: str | Path) -> Path:
    """(Re)generate report.md, report.html and the figures of a benchmark folder."""
    folder = Path(folder)
    cfg = read_config(folder)
    if not (folder / "benchmark.json").is_file():
        done = sum(1 for p in (folder / "runs").glob("*.json")) if (folder / "runs").is_dir() else 0
        raise ValueError(f"report: {folder} is an unfinished benchmark ({done} of {len(cfg.get('problems', []))} "
                         f"problems stored in runs/); run the same command again to resume: {cfg.get('command', '')}")
    s = read_json(folder / "benchmark.json")
    rows = rows_from(s["rows"])
    n = s["problem_counts"]
    doc = Document(f"Solver benchmark: {s['collection']} ({s['size']})")
    doc.para(f"{n['all']} problems ({n['horizon']} horizon, {n['static']} static), {len(s['methods'])} methods; "
             f"every applicable method solves every problem's replayed instances. Regenerate: `{s['command']}`.")
    doc.para(f"**{verdict_line(s)[0].upper() + verdict_line(s)[1:]}**")

    doc.heading("Performance profiles")
    doc.para("ρ(τ): the share of problems a method solved within a factor τ of the best method on that problem "
             f"(Dolan & Moré 2002), over log₂ τ; ρ(1) is the share where it was the best, ρ at the right edge the "
             f"share it solved. Solved: {s['solved_rule']}.")
    figures = {name: (caption, png) for name, caption, png in folder_figures(folder, default=("benchmark",))}
    for name in ("profiles.png", "profiles_horizon.png", "profiles_static.png"):
        if name in figures:
            doc.figure(name, *figures[name])

    doc.heading("Solved problems and shifted geometric means")
    doc.para("Shifted geometric mean (Π(t + σ))^{1/n} − σ over the problems each method solved, with the shift σ "
             "stated per column (" + ", ".join(f"{METRICS[m][0]}: σ = {value_text(m, SHIFTS[m]) if METRICS[m][1] else SHIFTS[m]}"
                                               for m in METRICS) + "); read it beside the solved count — a method that "
             "solves fewer problems may have a smaller mean over them.")
    for kind in ("all", "horizon", "static"):
        if n.get(kind):
            doc.para(f"{KIND_TITLES[kind][0].upper() + KIND_TITLES[kind][1:]}:")
            doc.table(*solved_table(s, kind))

    doc.heading("Speed ratios with their uncertainty")
    done = [r for r in s.get("speed_ratios", []) if r.get("ratio") is not None]
    doc.para("Per horizon problem, the fastest embedded method that solved it against each baseline: median baseline "
             "time / median embedded time over the per-instance times (each the median of the rounds), with a "
             f"percentile bootstrap 95 % interval ({done[0]['resamples'] if done else '—'} resamples of the "
             "instances, pairs kept).")
    if done:
        if "speed_ratios.png" in figures:
            doc.figure("speed_ratios.png", *figures["speed_ratios.png"])
        doc.table(["problem", "best embedded", "baseline", "ratio", "95 % interval", "instances"],
                  [[r["problem"], r["faster"], r["baseline"], f"{r['ratio']:.3g}×",
                    f"{r['ci95'][0]:.3g}–{r['ci95'][1]:.3g}", r["instances"]] for r in done])
    missing = [r for r in s.get("speed_ratios", []) if r.get("ratio") is None]
    if missing:
        doc.para("No ratio where either side did not solve the problem:")
        doc.bullets([f"{r['problem']} vs {r['baseline']}: {r['reason']}" for r in missing])

    doc.heading("Problems")
    best = {}
    for r in rows:
        if r.solved and (r.problem not in best or r.solve_time_median_s < best[r.problem].solve_time_median_s):
            best[r.problem] = r
    doc.table(["problem", "kind", "system", "constrained", "HL", "instances", "source", "fastest solver (median)"],
              [[p["name"], p["kind"], p["system"], "yes" if p["constrained"] else "no", p["horizon"] or "-", p["steps"],
                p["source"] or "-", f"{best[p['name']].method} ({_duration(best[p['name']].solve_time_median_s)})"
                if p["name"] in best else "none solved it"] for p in s["problems"]])

    doc.heading("Timing protocol")
    proto = s["protocol"]
    doc.bullets([f"{k.replace('_', ' ')}: {v}" for k, v in proto.items() if k not in ("execution",)]
                + [f"grid execution: {json.dumps(proto.get('execution'))}"])
    noise = s.get("noise", {})
    if noise.get("per_problem"):
        doc.para(f"Noise estimate: {noise['rule']}. Median |drift − 1| = {fmt(noise['median_abs_change'], '{:.1%}')}, "
                 f"largest {fmt(noise['max_abs_change'], '{:.1%}')}: differences between methods smaller than that are "
                 "not resolved by this run.")
        doc.table(["problem", "method", "start median", "end median", "drift"],
                  [[p["problem"], p["method"], _duration(p["start_median_s"]), _duration(p["end_median_s"]),
                    fmt(p["drift"], "{:.3f}")] for p in noise["per_problem"]])

    with doc.collapsed(f"All {len(rows)} rows (problem × method)"):
        doc.table(["problem", "method", "success", "median", "p95", "iter", "gap median", "max viol", "build", "status"],
                  [[r.problem, r.method, fmt(r.success_rate, "{:.0%}"), _duration(r.solve_time_median_s),
                    _duration(r.solve_time_p95_s), fmt(r.iterations_median, "{:g}"), fmt(r.cost_gap_median, "{:.2g}"),
                    fmt(r.max_violation, "{:.2g}"), _duration(r.build_s), ", ".join(f"{k} × {v}" for k, v in r.status_counts.items())] for r in rows])
    if s.get("not_applicable"):
        with doc.collapsed(f"Methods not run on a problem ({len(s['not_applicable'])} pairs, ratio ∞ there)"):
            doc.bullets(_grouped_reasons(s["not_applicable"]))
    if s.get("errors"):
        with doc.collapsed(f"Problems whose run raised ({len(s['errors'])})"):
            doc.bullets([f"{e['problem']}: {e['error']}" for e in s["errors"]])
    with doc.collapsed("Options: methods, sizes, execution"):
        doc.code(json.dumps({k: cfg.get(k) for k in ("collection", "size", "methods", "problem_files", "jit",
                                                     "execution", "command")}, indent=2, ensure_ascii=False), "json")
    with doc.collapsed("Machine and library versions"):
        machine_table(doc, s.get("machine"), "recorded by the run")
    return doc.write(folder)
