"""Reports regenerated from a saved folder: Markdown + a self-contained HTML file (figures embedded).

``save_comparison(comp, folder)`` writes a comparison's data (atomically) and renders it;
``render(folder)`` regenerates the report of *any* saved folder from its files alone — it never
recomputes a run. The renderer is chosen by the ``kind`` in ``config.json``:

* ``"comparison"`` (``workbench compare``): timing distributions per method (median, p95, min,
  max of the end-to-end solve call beside the solver's own time), iterations, cost gaps,
  violations, solver options and tolerances, machine and library versions, figures;
* ``"sweep"`` (``workbench sweep``): one row per run, timing and cost gap against the grid axes;
* ``"simulation"`` (a ``workbench simulate`` folder of RunLogs: ``NAME.nc`` [+ ``NAME.config.json``],
  no config.json needed): summaries, error metrics, solve-time distribution, the closed-loop figures;
* ``"study"`` (a :mod:`workbench.experiments.study` folder with study.json): its tables, per-case times, figures;
* ``"experiment"`` (any other folder of JSON results, e.g. the IK experiments' NumPy logs): the JSON
  files as tables, the configuration, and the experiment's own figures embedded.

Other modules add theirs with ``@register_renderer("kind")``; a folder may also name its
renderer in config.json as ``"renderer": "package.module:function"``.

Every report is deterministic given the files (PNG figures carry no timestamp); the only
line that changes between two renders is the final ``generated …`` line.
"""
from __future__ import annotations

import base64
import html
import importlib
import io
import json
import platform
import re
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
import pandas as pd

from workbench.core.io import atomic_write_bytes, atomic_write_json, atomic_write_text

__all__ = ["save_comparison", "render_comparison", "render_sweep", "render_simulation", "render_experiment",
           "render_study", "render",
           "register_renderer", "renderers", "detect_kind", "Document", "timing_table"]

GENERATED_PREFIX = "generated "
TOLERANCE_KEYS = re.compile(r"(tol|eps|gtol|xtol|ftol|max_iter|alpha|a1|a2|beta)", re.I)

_RENDERERS: dict[str, Callable[[Path], Path]] = {}


def register_renderer(kind: str) -> Callable[[Callable[[Path], Path]], Callable[[Path], Path]]:
    """Decorator: ``@register_renderer("study") def render_study(folder) -> Path`` (the report path)."""
    def deco(fn: Callable[[Path], Path]) -> Callable[[Path], Path]:
        _RENDERERS[kind] = fn
        return fn
    return deco


def renderers() -> list[str]:
    return sorted(_RENDERERS)


# ----------------------------------------------------------------------------- one content, two formats
@dataclass
class Document:
    """A report as blocks, written both as Markdown (figures as PNG files beside it) and as one
    self-contained HTML file (figures embedded as base64)."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def para(self, text: str) -> None:
        self.blocks.append(("p", text))

    def bullets(self, items: Iterable[str]) -> None:
        self.blocks.append(("ul", list(items)))

    def table(self, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
        self.blocks.append(("table", list(header), [[str(c) for c in r] for r in rows]))

    def code(self, text: str, lang: str = "") -> None:
        self.blocks.append(("code", text, lang))

    def figure(self, name: str, caption: str, png: bytes) -> None:
        self.blocks.append(("fig", name, caption, png))

    def add_markdown(self, text: str, folder: Path | None = None, skip_title: bool = True) -> None:
        """Append a Markdown text written by someone else (headings, tables, lists, code, images,
        paragraphs), so its content appears in both formats; images are read from ``folder``."""
        lines = text.splitlines()
        i, para = 0, []

        def flush() -> None:
            if para:
                self.para(" ".join(para))
                para.clear()
        while i < len(lines):
            line = lines[i].rstrip()
            if not line.strip():
                flush()
            elif line.startswith("```"):
                flush()
                j = i + 1
                while j < len(lines) and not lines[j].startswith("```"):
                    j += 1
                self.code("\n".join(lines[i + 1:j]), line[3:].strip())
                i = j
            elif line.startswith("#"):
                flush()
                level = len(line) - len(line.lstrip("#"))
                if not (skip_title and level == 1):
                    self.heading(line[level:].strip(), min(level + 1, 6))
            elif line.startswith("|"):
                flush()
                rows = []
                while i < len(lines) and lines[i].startswith("|"):
                    cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                    if not all(re.fullmatch(r":?-{2,}:?", c) for c in cells):
                        rows.append(cells)
                    i += 1
                i -= 1
                if rows:
                    self.table(rows[0], rows[1:])
            elif re.match(r"\s*[-*] ", line):
                flush()
                items = []
                while i < len(lines) and re.match(r"\s*[-*] ", lines[i]):
                    items.append(re.sub(r"^\s*[-*] ", "", lines[i]).strip())
                    i += 1
                i -= 1
                self.bullets(items)
            elif (m := re.fullmatch(r"!\[(.*)\]\((.+)\)", line.strip())) and folder is not None \
                    and (folder / m.group(2)).is_file():
                flush()
                self.figure(Path(m.group(2)).name, m.group(1), (folder / m.group(2)).read_bytes())
            else:
                para.append(line.strip())
            i += 1
        flush()

    def markdown(self, footer: str) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b[0] == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "ul":
                out += [f"- {x}" for x in b[1]] + [""]
            elif b[0] == "table":
                out.append("| " + " | ".join(b[1]) + " |")
                out.append("|" + "---|" * len(b[1]))
                out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in b[2]]
                out.append("")
            elif b[0] == "code":
                out += [f"```{b[2]}", b[1].rstrip("\n"), "```", ""]
            elif b[0] == "fig":
                out += [f"![{b[2]}]({b[1]})", ""]
        out.append(f"_{footer}_")
        return "\n".join(out) + "\n"

    def html(self, footer: str) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">", f"<title>{e(self.title)}</title>",
               "<style>body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
               "line-height:1.4}table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1em}"
               "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}td:first-child,th:first-child"
               "{text-align:left}th{background:#f0f0f0}pre{background:#f6f6f6;padding:0.6em;overflow-x:auto;"
               "font-size:0.8em}figure{margin:1em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#444}"
               "</style></head><body>", f"<h1>{e(self.title)}</h1>"]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "ul":
                out.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in b[1]) + "</ul>")
            elif b[0] == "table":
                head = "".join(f"<th>{e(h)}</th>" for h in b[1])
                body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in b[2])
                out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            elif b[0] == "code":
                out.append(f"<pre><code>{e(b[1])}</code></pre>")
            elif b[0] == "fig":
                data = base64.b64encode(b[3]).decode("ascii")
                out.append(f"<figure><img alt=\"{e(b[2])}\" src=\"data:image/png;base64,{data}\">"
                           f"<figcaption>{e(b[2])}</figcaption></figure>")
        out += [f"<p><em>{e(footer)}</em></p>", "</body></html>"]
        return "\n".join(out) + "\n"

    def write(self, folder: Path, stem: str = "report") -> Path:
        """Write STEM.md, STEM.html and the figures' PNG files; returns the Markdown path."""
        for b in self.blocks:
            if b[0] == "fig":
                atomic_write_bytes(folder / b[1], b[3])
        import matplotlib
        footer = (f"{GENERATED_PREFIX}{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} from the files "
                  f"in this folder (matplotlib {matplotlib.__version__})")
        atomic_write_text(folder / f"{stem}.html", self.html(footer))
        return atomic_write_text(folder / f"{stem}.md", self.markdown(footer))


def _inline(text: str) -> str:
    """Minimal Markdown inline → HTML: **bold** and `code` (everything else escaped)."""
    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", t)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", t)


# ----------------------------------------------------------------------------- helpers
def _fig_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


def _figure(nrows: int = 1, ncols: int = 1, **kwargs):
    """A figure drawn on the Agg canvas without pyplot, so rendering a report never switches the
    caller's matplotlib backend (e.g. a notebook's inline backend)."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=kwargs.pop("figsize", None))
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _fmt(v, fmt: str) -> str:
    if v is None or isinstance(v, str):
        return "n/a" if v is None else v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not np.isfinite(f):
        return "n/a"
    return fmt.format(v)


def _us(v) -> str:
    return _fmt(None if v is None else float(v) * 1e6, "{:.1f}")


def _read_config(folder: Path) -> dict[str, Any]:
    path = folder / "config.json"
    if not path.is_file():
        raise ValueError(f"report: {folder} has no config.json (not a saved run)")
    return json.loads(path.read_text())


def timing_table(records: pd.DataFrame, by: str | Sequence[str] = "method") -> pd.DataFrame:
    """Per-group timing distribution of per-step records: n, end-to-end (``wall_time_s``) median,
    p95, min, max and the solver's own (``solver_time_s``) median, p95, min [s], and the share of
    the end-to-end time the solver itself reports (median of solver/wall)."""
    by = [by] if isinstance(by, str) else list(by)
    rows = []
    for key, d in records.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        w = d["wall_time_s"].astype(float)
        s = d["solver_time_s"].astype(float) if "solver_time_s" in d else pd.Series(np.nan, index=d.index)
        own = bool(np.any(np.isfinite(s) & (s != w)))  # a solver without its own clock falls back to wall
        rows.append({**dict(zip(by, key)), "n": len(d), "solver_reports_own_time": own,
                     "wall_median_s": w.median(), "wall_p95_s": w.quantile(0.95),
                     "wall_min_s": w.min(), "wall_max_s": w.max(), "solver_median_s": s.median(),
                     "solver_p95_s": s.quantile(0.95), "solver_min_s": s.min(),
                     "solver_share_median": (s / w).median()})
    return pd.DataFrame(rows)


def _machine_table(doc: Document, machine: dict | None, note: str = "") -> None:
    doc.heading("Machine and library versions")
    if not machine:
        machine = _render_machine()
        note = note or "the run did not record its machine: these are the versions of the rendering machine"
    if note:
        doc.para(note)
    doc.table(["item", "value"], [[k, "n/a" if v is None else v] for k, v in machine.items()])


def _render_machine() -> dict[str, Any]:
    import os

    import casadi
    import scipy
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu_count": os.cpu_count(),
            "casadi": casadi.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "pandas": pd.__version__}


# ----------------------------------------------------------------------------- comparison
def save_comparison(comp, folder: str | Path, render_figures: bool = True) -> Path:
    """Write a :class:`~workbench.experiments.compare.Comparison` (config.json, summary.json, records.csv,
    trajectories.csv) atomically and render its report; returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_json(folder / "config.json", {"kind": "comparison", **comp.config})
    atomic_write_json(folder / "summary.json", comp.to_json() | {"summary": comp.summary})
    atomic_write_text(folder / "records.csv", comp.records.to_csv(index=False))
    if not comp.trajectories.empty:
        atomic_write_text(folder / "trajectories.csv", comp.trajectories.to_csv(index=False))
    render_comparison(folder, figures=render_figures)
    return folder


def _timing_figure(records: pd.DataFrame, methods: list[str], unit: str = "RHC step") -> bytes:
    fig, ax = _figure(figsize=(9, 0.6 * len(methods) + 1.6))
    pos, data, colors = [], [], []
    for i, m in enumerate(methods):
        d = records[records["method"] == m]
        w = d["wall_time_s"].to_numpy(dtype=float)
        own = "solver_time_s" in d and bool(np.any(np.isfinite(d["solver_time_s"]) & (d["solver_time_s"] != w)))
        for off, col, c in ((-0.18 if own else 0.0, "wall_time_s", "C0"), (0.18, "solver_time_s", "C1")):
            if col == "solver_time_s" and not own:
                continue  # the solver has no clock of its own: its "own" time is the end-to-end time
            v = d[col].to_numpy(dtype=float) * 1e6
            v = v[np.isfinite(v) & (v > 0)]
            if v.size:
                pos.append(i + 1 + off)
                data.append(v)
                colors.append(c)
    if data:
        bp = ax.boxplot(data, positions=pos, vert=False, widths=0.3, showfliers=True, patch_artist=True)
        for patch, c in zip(bp["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.5)
    ax.set_yticks(range(1, len(methods) + 1), methods)
    ax.set_ylim(len(methods) + 0.6, 0.4)  # first method on top, as in the tables
    ax.set_xscale("log")
    ax.set_xlabel(f"time per {unit} [µs] (log scale)")
    ax.set_title("Solve time per method: end-to-end call (blue), the solver's own time (orange) where it reports one",
                 fontsize=10)
    return _fig_bytes(fig)


def _cost_violation_figure(records: pd.DataFrame, methods: list[str]) -> bytes:
    fig, axes = _figure(2, 1, figsize=(9, 6), sharex=True)
    for m in methods:
        d = records[records["method"] == m]
        axes[0].semilogy(d["step"], np.maximum(d["cost_gap"].abs(), 1e-18), ".-", label=m, ms=3)
        axes[1].semilogy(d["step"], np.maximum(d["max_violation"], 1e-18), ".-", label=m, ms=3)
    axes[0].set_ylabel("|cost gap| (floored at 1e-18)")
    axes[1].set_ylabel("max violation (floored at 1e-18)")
    axes[1].set_xlabel("step")
    axes[0].legend(fontsize=7, loc="best")
    return _fig_bytes(fig)


def _trajectory_figure(traj: pd.DataFrame) -> bytes:
    qcols = [c for c in traj.columns if re.fullmatch(r"q\d+", c)]
    fig, axes = _figure(len(qcols), 1, figsize=(9, 2.6 * len(qcols)), sharex=True, squeeze=False)
    for j, c in enumerate(qcols):
        ax = axes[j, 0]
        for m, d in traj.groupby("method", sort=False):
            style = dict(color="k", lw=2.5, alpha=0.35) if str(m).startswith("reference") else dict(lw=1)
            ax.plot(d["t"], d[c], label=m, **style)
        ax.set_ylabel(f"{c} [rad or m]")
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title("Optimised q(2) of each step against the reference q^N")
    return _fig_bytes(fig)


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
    cfg = _read_config(folder)
    summary = json.loads((folder / "summary.json").read_text())["summary"]
    records = pd.read_csv(folder / "records.csv")
    traj = pd.read_csv(folder / "trajectories.csv") if (folder / "trajectories.csv").is_file() else None
    methods = list(dict.fromkeys(records["method"]))
    unit = "RHC step" if cfg.get("problem_kind", "horizon") == "horizon" else "solve"

    doc = Document(f"Head-to-head comparison: {cfg['problem']} / {cfg['scenario']}")
    if cfg.get("scenario_description"):
        doc.para(cfg["scenario_description"])
    doc.bullets([
        f"steps: {cfg['steps']} ({cfg['instance_generation']}); every method solves exactly these instances",
        "warm start: each method shifts its own previous controls (states by Euler roll-out)",
        f"cost gap: (J − J_best)/max(|J_best|, 1), J_best = lowest cost with violation ≤ {cfg['feasibility_tol']:g}",
        "times: end-to-end solve call (build time apart); the solver's own time where it reports one",
        f"JIT: {cfg.get('jit')!s} for every method whose solver offers it"])

    tt = timing_table(records)
    own = dict(zip(tt["method"], tt["solver_reports_own_time"]))
    doc.heading("Summary")
    doc.table(["method", "success", "median [µs]", "p95 [µs]", "min [µs]", "solver's own median [µs]", "iterations",
               "cost median", "gap median", "gap max", "max violation", "build [s]"],
              [[s["method"], _fmt(s["success_rate"], "{:.0%}"), _us(s["solve_time_median_s"]),
                _us(s["solve_time_p95_s"]), _us(s.get("solve_time_min_s")),
                _us(s["solver_time_median_s"]) if own.get(s["method"], True) else "= end-to-end*",
                _fmt(s["iterations_median"], "{:.0f}"), _fmt(s["cost_median"], "{:.6g}"),
                _fmt(s["cost_gap_median"], "{:.2g}"), _fmt(s.get("cost_gap_max"), "{:.2g}"),
                _fmt(s["max_violation"], "{:.2g}"), _fmt(s["build_time_s"], "{:.2f}")] for s in summary])
    ref = next((s for s in summary if s["method"] == "constrained/ipopt"), None)
    if ref and ref["solve_time_median_s"] and ref["solve_time_median_s"] > 0:
        doc.para("Median solve time relative to constrained/ipopt (measured in this run, one process):")
        doc.bullets([f"{s['method']}: {ref['solve_time_median_s'] / s['solve_time_median_s']:.2f}× as fast"
                     for s in summary if s["solve_time_median_s"]])

    doc.heading("Timing distributions")
    doc.para(f"Per {unit}, over all {cfg['steps']} instances. End-to-end = the whole solve call from Python "
             "(argument conversion, solver, result decoding); solver's own = the time the solver reports for "
             "itself (n/a where it reports none); share = median of own/end-to-end.")
    doc.table(["method", "n", "end-to-end median [µs]", "p95", "min", "max", "solver's own median [µs]", "p95",
               "min", "share"],
              [[r["method"], r["n"], _us(r["wall_median_s"]), _us(r["wall_p95_s"]), _us(r["wall_min_s"]),
                _us(r["wall_max_s"])] + (
                   [_us(r["solver_median_s"]), _us(r["solver_p95_s"]), _us(r["solver_min_s"]),
                    _fmt(r["solver_share_median"], "{:.0%}")] if r["solver_reports_own_time"]
                   else ["= end-to-end*", "", "", ""]) for r in tt.to_dict("records")])
    if not tt["solver_reports_own_time"].all():
        doc.para("* the solver reported no time of its own for these methods (its result carries the "
                 "end-to-end time), so no split between solver and call overhead can be shown.")

    doc.heading("Cost gaps and violations")
    gap_rows = []
    for m in methods:
        d = records[records["method"] == m]
        feas = int((d["max_violation"] <= cfg["feasibility_tol"]).sum())
        gap_rows.append([m, f"{feas}/{len(d)}", _fmt(d["max_violation"].median(), "{:.2g}"),
                         _fmt(d["max_violation"].max(), "{:.2g}"), _fmt(d["cost_gap"].median(), "{:.2g}"),
                         _fmt(d["cost_gap"].quantile(0.95), "{:.2g}"), _fmt(d["cost_gap"].max(), "{:.2g}")])
    doc.table(["method", f"feasible (≤ {cfg['feasibility_tol']:g})", "violation median", "violation max",
               "gap median", "gap p95", "gap max"], gap_rows)
    failures = records[~records["success"].astype(bool)]
    if not failures.empty:
        doc.para("Failures (status counts):")
        doc.bullets([f"{m}: {st} × {n}" for (m, st), n in failures.groupby(["method", "status"]).size().items()])
    if cfg.get("not_applicable"):
        doc.para("Not applicable:")
        doc.bullets([f"{x['method']}: {x['reason']}" for x in cfg["not_applicable"]])

    _solver_options(doc, cfg["methods"])
    doc.heading("Setup")
    doc.code(json.dumps(cfg["problem_setup"], indent=2), "json")
    _machine_table(doc, cfg.get("machine"), "recorded by the run")
    if figures:
        doc.heading("Figures")
        doc.figure("solve_time.png", "Solve-time distribution per method (end-to-end and solver's own)",
                   _timing_figure(records, methods, unit))
        doc.figure("cost_violation.png", "Cost gap and true constraint violation per step",
                   _cost_violation_figure(records, methods))
        if traj is not None and not traj.empty:
            doc.figure("trajectories.png", "Optimised trajectories against the reference", _trajectory_figure(traj))
    return doc.write(folder)


register_renderer("comparison")(render_comparison)


# ----------------------------------------------------------------------------- sweep
def render_sweep(folder: str | Path) -> Path:
    """Report of a sweep folder (``workbench sweep``): runs table, timing and cost gap vs the axes."""
    from workbench.experiments.sweep import load_sweep

    folder = Path(folder)
    cfg = _read_config(folder)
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
                  [[_fmt(r.get(c), "{:g}") if isinstance(r.get(c), float) else str(r.get(c)) for c in cols]
                   + [str(r["status"]), _fmt(r.get("success_rate"), "{:.0%}"), _us(r.get("solve_time_median_s")),
                      _us(r.get("solve_time_p95_s")), _us(r.get("solve_time_min_s")),
                      _us(r.get("solver_time_median_s")), _fmt(r.get("iterations_median"), "{:.0f}"),
                      _fmt(r.get("cost_gap_median"), "{:.2g}"), _fmt(r.get("cost_gap_max"), "{:.2g}"),
                      _fmt(r.get("max_violation"), "{:.2g}"), _fmt(r.get("elapsed_s"), "{:.2f}")]
                   for r in table.to_dict("records")])
        bad = table[table["status"] != "ok"]
        if not bad.empty:
            doc.para("Runs that did not produce a result:")
            doc.bullets([f"{r['method']} HL={r.get('horizon')}: {r['status']} — {r.get('error') or r.get('reason')}"
                         for r in bad.to_dict("records")])
        if not steps.empty:
            doc.heading("Timing distributions per method (all steps of all runs)")
            tt = timing_table(steps.sort_values("method", kind="stable"))
            doc.table(["method", "n", "end-to-end median [µs]", "p95", "min", "solver's own median [µs]", "p95", "min"],
                      [[r["method"], r["n"], _us(r["wall_median_s"]), _us(r["wall_p95_s"]), _us(r["wall_min_s"])]
                       + ([_us(r["solver_median_s"]), _us(r["solver_p95_s"]), _us(r["solver_min_s"])]
                          if r["solver_reports_own_time"] else ["= end-to-end*", "", ""])
                       for r in tt.to_dict("records")])
            if not tt["solver_reports_own_time"].all():
                doc.para("* the solver reported no time of its own (its result carries the end-to-end time).")
        axis = next((a for a in ("horizon", "dt", "steps", "seed") if a in ok and ok[a].nunique() > 1), None)
        if axis is not None and not ok.empty:
            doc.heading("Figures")
            doc.figure("sweep_time.png", f"Median solve time (bars: min…p95) against {axis}",
                       _sweep_figure(ok, axis, "solve_time", "median solve time [µs]"))
            doc.figure("sweep_gap.png", f"Median cost gap and max violation against {axis}",
                       _sweep_figure(ok, axis, "gap", "|cost gap| median / max violation (floored at 1e-18)"))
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
        doc.table(cols, [[_fmt(r[c], "{:.4g}") if isinstance(r[c], float) else str(r[c]) for c in cols]
                         for r in table.to_dict("records")])
    src = (folder / "sweep.toml").read_text() if (folder / "sweep.toml").is_file() else cfg.get("source", "")
    if src:
        doc.heading("Sweep file")
        doc.code(src, "toml")
    _machine_table(doc, cfg.get("machine"), "recorded by the sweep's driver; each run records its worker's in runs/*.json")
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


def _sweep_figure(ok: pd.DataFrame, axis: str, what: str, ylabel: str) -> bytes:
    fig, ax = _figure(figsize=(8, 4))
    group = [c for c in ("problem", "scenario", "method") if c in ok and ok[c].nunique() > 1] or ["method"]
    for key, d in ok.groupby(group, sort=False):
        d = d.sort_values(axis)
        label = " / ".join(map(str, key if isinstance(key, tuple) else (key,)))
        x = d[axis].astype(float)
        if what == "solve_time":
            y = d["solve_time_median_s"] * 1e6
            lo = y - d["solve_time_min_s"] * 1e6
            hi = d["solve_time_p95_s"] * 1e6 - y
            ax.errorbar(x, y, yerr=[lo.clip(lower=0), hi.clip(lower=0)], marker="o", capsize=3, label=label)
        else:
            line, = ax.plot(x, np.maximum(d["cost_gap_median"].abs(), 1e-18), "o-", label=f"{label} gap")
            ax.plot(x, np.maximum(d["max_violation"], 1e-18), "x--", color=line.get_color(), label=f"{label} violation")
    ax.set_yscale("log")
    ax.set_xlabel(axis)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return _fig_bytes(fig)


register_renderer("sweep")(render_sweep)


# ----------------------------------------------------------------------------- simulation
def _simulation_logs(folder: Path) -> list[str]:
    """Names of the RunLogs in a folder: every NAME.nc (NAME.config.json beside it is optional)."""
    return sorted(p.stem for p in folder.glob("*.nc") if not p.name.startswith("."))


def render_simulation(folder: str | Path) -> Path:
    """Report of a ``workbench simulate`` folder: every ``NAME.nc`` log (with NAME.config.json,
    written by :func:`workbench.loop.log.save_log`), summary.json / metrics.json when present,
    the solve-time distribution and the closed-loop figures (regenerated from the logs)."""
    from workbench.loop.log import load_log

    folder = Path(folder)
    names = _simulation_logs(folder)
    if not names:
        raise ValueError(f"report: {folder} has no simulation logs (NAME.nc + NAME.config.json)")
    summary = json.loads((folder / "summary.json").read_text()) if (folder / "summary.json").is_file() else {}
    metrics = json.loads((folder / "metrics.json").read_text()) if (folder / "metrics.json").is_file() else {}
    logs = {n: load_log(folder, n) for n in names}
    first = next(iter(logs.values()))
    title = first.config.get("experiment") or folder.name
    doc = Document(f"Closed-loop simulation: {title}")
    doc.bullets([f"{n}: {lg.config.get('scenario', '')} ({lg.config.get('variant', '')}), {lg.steps} steps of "
                 f"dt = {lg.dt:g} s, status {lg.status}" + (f" — stopped: {lg.stop}" if lg.stop else "")
                 + f", wall time {lg.wall_time:.2f} s" for n, lg in logs.items()])

    labels = {n.removeprefix("log_") for n in names}
    if summary and all(isinstance(v, dict) for v in summary.values()) and set(summary) <= labels:
        summaries = {k: _flatten(v) for k, v in summary.items()}  # one column per variant (adaptive, …)
    else:
        summaries = {"value": _flatten(summary)} if summary else {}
    if summaries:
        doc.heading("Summary")
        keys = list(dict.fromkeys(k for s in summaries.values() for k in s))
        doc.table(["quantity"] + list(summaries), [[k] + [_cell(s.get(k)) for s in summaries.values()] for k in keys])

    doc.heading("Solve and step times")
    rows = []
    for n, lg in logs.items():
        for sig, label in (("solve_time", "RHC solve (end-to-end)"), ("solver_time", "solver's own")):
            if sig in lg.signals:
                rows.append(_dist_row(f"{n}: {label}", np.asarray(lg.signals[sig], float).ravel()))
        if lg.step_time is not None:
            rows.append(_dist_row(f"{n}: whole control step", np.asarray(lg.step_time, float).ravel()))
    if rows:
        doc.table(["signal", "n", "median [µs]", "p95 [µs]", "min [µs]", "max [µs]", "total [s]"], rows)
    else:
        doc.para("No per-step timing signals were logged.")
    if metrics:
        doc.heading("Error metrics")
        per = metrics if all(isinstance(v, dict) for v in metrics.values()) else {"run": metrics}
        flat = {label: _flatten(m) for label, m in per.items()}
        keys = list(dict.fromkeys(k for f in flat.values() for k in f))
        doc.table(["metric"] + list(flat), [[k] + [_cell(f.get(k)) for f in flat.values()] for k in keys])
    doc.heading("Configuration (solver and controller options)")
    for n, lg in logs.items():
        doc.para(f"**{n}**")
        doc.code(json.dumps(lg.config, indent=2, default=str), "json")
    _machine_table(doc, first.config.get("machine"))

    try:
        from workbench.experiments.closed_loop import plot_log
    except ImportError:  # pragma: no cover - the closed-loop module is part of the package
        plot_log = None
    figs = []
    if plot_log is not None:
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            for n, lg in logs.items():
                label = n.removeprefix("log_")
                for p in plot_log(lg, Path(tmp), f"{label}_", f"{title} {lg.config.get('scenario', '')} ({label})"):
                    figs.append((p.name, p.stem.replace("_", " "), p.read_bytes()))
    if figs:
        doc.heading("Figures")
        for name, caption, data in figs:
            doc.figure(name, caption, data)
    return doc.write(folder)


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _cell(v) -> str:
    if isinstance(v, float):
        return _fmt(v, "{:.4g}")
    if isinstance(v, list):
        return "[" + ", ".join(_cell(x) for x in v) + "]"
    return "n/a" if v is None else str(v)


def _dist_row(label: str, v: np.ndarray) -> list[str]:
    v = v[np.isfinite(v)]
    if not v.size:
        return [label, "0", "n/a", "n/a", "n/a", "n/a", "n/a"]
    return [label, str(v.size), _us(np.median(v)), _us(np.percentile(v, 95)), _us(v.min()), _us(v.max()),
            _fmt(float(v.sum()), "{:.3f}")]


register_renderer("simulation")(render_simulation)


def render_experiment(folder: str | Path) -> Path:
    """Generic report of an experiment folder without RunLogs (e.g. inverse kinematics, which saves
    NumPy archives): every JSON file as a table of its scalar and short-list entries, the configuration
    as JSON, and the figures the experiment saved (embedded)."""
    folder = Path(folder)
    files = sorted(p for p in folder.glob("*.json") if not p.name.startswith(".") and p.name != "config.json")
    cfg = json.loads((folder / "config.json").read_text()) if (folder / "config.json").is_file() else {}
    doc = Document(f"Experiment: {cfg.get('experiment') or folder.name}")
    for p in files:
        data = json.loads(p.read_text())
        flat = _flatten(data) if isinstance(data, dict) else {"value": data}
        doc.heading(p.stem.replace("_", " ").capitalize())
        doc.table(["quantity", "value"], [[k, _cell(v)] for k, v in flat.items()])
    timing = {k: v for k, v in _flatten(cfg).items() if TOLERANCE_KEYS.search(k)}
    if timing:
        doc.heading("Solver options and tolerances")
        doc.table(["option", "value"], [[k, _cell(v)] for k, v in timing.items()])
    if cfg:
        doc.heading("Configuration")
        doc.code(json.dumps(cfg, indent=2, default=str), "json")
    _machine_table(doc, cfg.get("machine"))
    pngs = sorted(folder.glob("*.png"))
    if pngs:
        doc.heading("Figures")
        for p in pngs:
            doc.figure(p.name, p.stem.replace("_", " ").replace("-", " "), p.read_bytes())
    return doc.write(folder)


register_renderer("experiment")(render_experiment)


def render_study(folder: str | Path) -> Path:
    """Report of a study folder (:mod:`workbench.experiments.study`: study.md, study.json, runs/*.json,
    figures): the study's own tables, the per-case wall-time distribution per method, every
    figure embedded, and the versions."""
    folder = Path(folder)
    summary = json.loads((folder / "study.json").read_text())
    doc = Document(f"Study: {summary.get('study') or summary.get('name') or folder.name}")
    if (folder / "study.md").is_file():
        doc.add_markdown((folder / "study.md").read_text(), folder)
    cases = []
    for p in sorted((folder / "runs").glob("*.json")) if (folder / "runs").is_dir() else []:
        if not p.name.startswith("."):
            rec = json.loads(p.read_text())
            case = rec.get("case", {})
            cases.append({"method": case.get("method", "?"), "wall_time_s": rec.get("wall_time"),
                          "solver_time_s": rec.get("sim_wall_time")})
    if cases:
        table = pd.DataFrame(cases).dropna(subset=["wall_time_s"]).sort_values("method", kind="stable")
        if not table.empty:
            doc.heading("Wall time per case")
            doc.para("One row per method over its cases: the whole case (end to end) beside the closed-loop "
                     "simulation alone, as the study recorded them.")
            tt = timing_table(table)
            doc.table(["method", "cases", "case median [s]", "p95", "min", "simulation median [s]", "p95", "min"],
                      [[r["method"], r["n"], _fmt(r["wall_median_s"], "{:.3f}"), _fmt(r["wall_p95_s"], "{:.3f}"),
                        _fmt(r["wall_min_s"], "{:.3f}"), _fmt(r["solver_median_s"], "{:.3f}"),
                        _fmt(r["solver_p95_s"], "{:.3f}"), _fmt(r["solver_min_s"], "{:.3f}")]
                       for r in tt.to_dict("records")])
    shown = {b[1] for b in doc.blocks if b[0] == "fig"}
    extra = [p for p in sorted(folder.glob("*.png")) if p.name not in shown]
    if extra:
        doc.heading("Figures")
        for p in extra:
            doc.figure(p.name, p.stem.replace("_", " ").replace("-", " "), p.read_bytes())
    _machine_table(doc, summary.get("machine"))
    return doc.write(folder)


register_renderer("study")(render_study)


# ----------------------------------------------------------------------------- dispatch
def detect_kind(folder: str | Path) -> str:
    """The kind of a saved folder: config.json's ``kind``, else "simulation" for a folder of logs."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"report: no such folder {str(folder)!r}")
    if (folder / "config.json").is_file():
        kind = json.loads((folder / "config.json").read_text()).get("kind")
        if kind:
            return kind
    if (folder / "study.json").is_file():
        return "study"
    if _simulation_logs(folder):
        return "simulation"
    if any(folder.glob("*.json")):
        return "experiment"
    raise ValueError(f"report: {folder} has no config.json with a 'kind', no simulation logs and no JSON results "
                     "(not a saved run)")


def render(folder: str | Path) -> Path:
    """Regenerate the report of any saved folder (dispatch on its kind); returns the Markdown path."""
    folder = Path(folder)
    kind = detect_kind(folder)
    fn = _RENDERERS.get(kind)
    if fn is None and (folder / "config.json").is_file():
        spec = json.loads((folder / "config.json").read_text()).get("renderer")
        if isinstance(spec, str) and ":" in spec:
            mod, name = spec.split(":", 1)
            fn = getattr(importlib.import_module(mod), name)
    if fn is None:
        try:  # a module named after the kind may register its renderer on import
            importlib.import_module(f"workbench.{kind}")
        except ImportError:
            pass
        fn = _RENDERERS.get(kind)
    if fn is None:
        raise ValueError(f"report: no renderer for a folder of kind {kind!r}; known: {', '.join(renderers())}")
    return fn(folder)
