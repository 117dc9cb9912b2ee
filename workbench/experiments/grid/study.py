"""Grid studies: methods × conditions × seeds, on the one resumable grid runner (:mod:`.grid`).

A problem module declares its studies (``STUDIES = [StudyDefinition(...)]``, registered by the
problem loader, or ``register_study(...)``); ``workbench study NAME`` and :func:`workbench.run_study`
run one:

* every case (one method, one condition, one seed) is a plain dict handed to the study's
  ``run_case(case) -> dict`` by an executor of :mod:`.grid` (local processes by default, this
  process for one worker, Dask on a ``scheduler``); a tqdm bar counts finished cases;
* each finished case is written atomically to ``OUT/runs/<key>.json`` at once, so an interrupted
  study resumes without recomputing (a stored case is reused only if its case dict is identical);
  Ctrl-C stops it at once with one line saying how to resume (:class:`~.grid.GridInterrupted`);
* the results are aggregated over seeds (mean, standard deviation, min, max) per method ×
  condition × error measure, written as ``OUT/study.json`` and ``OUT/study.md`` beside the
  thesis' values; the study's ``claims`` are judged on that aggregate
  (:func:`~workbench.experiments.grid.claims.judge_claims`) and its ``figures`` — names of
  registered figure sets — are drawn from the stored runs when the folder's report is rendered.

``run_case`` returns ``{"metrics": {error_on: {metric: value}}, "filter_failures": int,
"diverged": bool, ...}`` where ``error_on`` names the signal the errors were measured on
(for chapter 4: ``"true"`` plant state or the controller's own ``"estimate"``).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from workbench.core.io import atomic_write_json, atomic_write_text, to_jsonable
from workbench.experiments.experiment import STUDIES, register_study
from workbench.experiments.grid.claims import judge_claims
from workbench.experiments.grid.runner import GridInterrupted, Task, make_executor, run_grid
from workbench.experiments.options import Options, option

__all__ = ["StudyDefinition", "StudyOptions", "STUDIES", "register_study", "all_studies", "find_study", "case_key",
           "run_case_task", "run_study", "aggregate", "markdown_tables", "estimate_study"]


@dataclass
class StudyDefinition:
    """A named grid study.

    methods: default method names; conditions: {label: dict merged into each case};
    seeds: default number of seeds (0, 1, …); deterministic_conditions: labels whose runs do
    not depend on the seed (run once, with seed 0); base_case: defaults merged into every case;
    run_case: module-level function (picklable) case -> result dict; metrics: metric names;
    error_measures: the ``error_on`` keys; thesis: {condition: {method: {metric: value}}} (the
    values printed beside ours; a method key may stand for a family, see ``thesis_key``);
    thesis_key(method) -> key in ``thesis`` (or None); figures: names of registered figure sets
    (:data:`workbench.report.figures.registry.FIGURES`) drawn from the study folder's runs;
    claims: what the study claims about its aggregate, as data
    (:mod:`workbench.experiments.grid.claims`), judged into ``verdicts``; options: the study's
    options dataclass (a :class:`StudyOptions`), whose case-level values ``case_options(options)
    -> dict`` merges into ``base_case``. ``methods`` is the grid's first axis (the JSON's
    "methods", ``--methods``): for a tracking study, the controllers it compares.
    """

    name: str
    description: str
    methods: Sequence[str]
    conditions: dict[str, dict]
    run_case: Callable[[dict], dict]
    seeds: int = 5
    deterministic_conditions: Sequence[str] = ()
    base_case: dict = field(default_factory=dict)
    metrics: Sequence[str] = ("mae_q", "mse_q", "mae_qd", "mse_qd")
    error_measures: Sequence[str] = ("true", "estimate")
    thesis: dict = field(default_factory=dict)
    thesis_key: Callable[[str], str | None] = lambda method: None
    figures: Sequence[str] = ()
    claims: Sequence[Any] = ()
    options: type["StudyOptions"] | None = None
    case_options: Callable[[Any], dict] = lambda options: {}
    known_methods: Sequence[str] = ()


@dataclass(frozen=True, kw_only=True)
class StudyOptions(Options):
    """Options every grid study shares (the grid itself; the case options are the study's own)."""

    methods: tuple[str, ...] | None = option(None, "subset of the study's methods (None: its default list)")
    conditions: tuple[str, ...] | None = option(None, "subset of the study's conditions (None: all)")
    seeds: int | None = option(None, "seeds per noisy condition, 0, 1, … (None: the study's default)", low=1)
    workers: int | None = option(None, "worker processes (None: all local cores; 1: in this process)", low=1)
    scheduler: str | None = option(None, "address of a Dask scheduler to run the cases on, e.g. tcp://HOST:8786 "
                                   "(None: local processes)")
    fresh: bool = option(False, "recompute the runs already stored in OUT/runs")


def all_studies() -> dict[str, StudyDefinition]:
    """Every registered study (the built-in problem modules register theirs)."""
    return dict(STUDIES.items())


def find_study(name: str) -> StudyDefinition:
    studies = all_studies()
    if not isinstance(name, str) or name not in studies:
        raise ValueError(f"study: unknown study {name!r}; known: {', '.join(sorted(studies)) or 'none'}")
    return studies[name]


def case_key(case: dict) -> str:
    """A file-name-safe key: method, condition, seed and a hash of the whole case."""
    digest = hashlib.sha1(json.dumps(to_jsonable(case), sort_keys=True).encode()).hexdigest()[:10]
    condition = re.sub(r"[^A-Za-z0-9.+-]+", "_", str(case["condition"]))
    return f"{case['method']}__{condition}__s{case['seed']}__{digest}"


def run_case_task(task: dict) -> dict:
    """Worker entry point (any executor): run one case of the study ``task["study"]``; an
    exception of the case is recorded, never takes the study down."""
    definition = find_study(task["study"])
    case = task["case"]
    tic = time.perf_counter()
    try:
        result = definition.run_case(case)
    except Exception as exc:  # noqa: BLE001
        result = {"error": f"{type(exc).__name__}: {exc}", "diverged": True, "filter_failures": 0, "metrics": {}}
    result["case"] = case
    result["wall_time"] = time.perf_counter() - tic
    return result


def estimate_study(study: StudyDefinition, opts: Any) -> Any:
    """The resources a run of ``study`` with options ``opts`` needs (:mod:`workbench.experiments.budget`):
    its cases (methods × conditions × seeds, a deterministic condition once) × one case's work."""
    from workbench.experiments.budget import Estimate, estimate_options

    methods = len(opts.methods or study.methods)
    conditions = list(opts.conditions or study.conditions)
    seeds = int(opts.seeds or study.seeds)
    cases = methods * sum(1 if c in study.deterministic_conditions else seeds for c in conditions)
    one = estimate_options(opts, f"study {study.name!r}", exclude=("seeds",))
    return Estimate(one.what, one.memory_bytes + 2e3 * cases, one.seconds * cases,
                    f"{cases} cases ({methods} methods × {len(conditions)} conditions × {seeds} seeds) × {one.counted}",
                    "seeds" if seeds > methods * len(conditions) else one.field)


def build_cases(study: StudyDefinition, methods: Sequence[str], conditions: Sequence[str], seeds: int,
                options: dict | None = None) -> list[dict]:
    for what, names in (("methods", methods), ("conditions", conditions)):
        twice = sorted({n for n in names if list(names).count(n) > 1})
        if twice:
            raise ValueError(f"{what}: given twice: {', '.join(map(str, twice))}; name each once")
    unknown = [m for m in methods if study.known_methods and m not in study.known_methods]
    if unknown:
        raise ValueError(f"methods: unknown {unknown}; known: {list(study.known_methods)}")
    bad = [c for c in conditions if c not in study.conditions]
    if bad:
        raise ValueError(f"conditions: unknown {bad}; known: {list(study.conditions)}")
    if int(seeds) < 1:
        raise ValueError(f"seeds: must be ≥ 1, got {seeds}")
    cases = []
    for cond in conditions:
        seed_list = [0] if cond in study.deterministic_conditions else list(range(int(seeds)))
        for method in methods:
            for seed in seed_list:
                cases.append({**study.base_case, **(options or {}), **study.conditions[cond],
                              "study": study.name, "method": method, "condition": cond, "seed": seed})
    return cases


def run_study(study: StudyDefinition, out: Path, methods: Sequence[str] | None = None,
              conditions: Sequence[str] | None = None, seeds: int | None = None, workers: int | None = None,
              options: dict | None = None, fresh: bool = False, progress: bool = True,
              scheduler: str | None = None) -> dict:
    """Run (or resume) the grid; returns the summary dict also written to OUT/study.json.

    workers: local worker processes (None: the CPU count; 1: in this process); scheduler: a
    Dask scheduler's address instead. Ctrl-C raises :class:`~workbench.experiments.grid.runner.GridInterrupted`
    (a KeyboardInterrupt whose message says how to resume) once the finished cases are stored."""
    out = Path(out)
    methods = list(methods or study.methods)
    conditions = list(conditions or study.conditions)
    cases = build_cases(study, methods, conditions, seeds or study.seeds, options)
    tasks = [Task(case_key(case), {"study": study.name, "case": case}) for case in cases]
    workers = max(1, int(workers or os.cpu_count() or 1))
    executor = make_executor(workers=workers, scheduler=scheduler)
    from workbench.report.schemas import STUDY_RUN

    grid = run_grid(tasks, run_case_task, out, executor=executor, progress=progress, desc=f"study {study.name}",
                    reuse=lambda task, stored: not fresh and stored.get("case") == to_jsonable(task.payload["case"]),
                    is_error=lambda record: "error" in record, schema=STUDY_RUN)
    if grid.interrupted:
        raise GridInterrupted(grid)
    results = [grid.records[t.key] for t in tasks if t.key in grid.records]
    summary = summarize(study, results, methods, conditions)
    summary.update({"computed": grid.computed, "reused": grid.reused, "workers": workers,
                    "wall_time_s": grid.wall_time_s, "out": str(out)})
    if grid.lost:  # cases the infrastructure lost (a worker died each time): not in the tables, rerun on resume
        summary["lost"] = grid.lost
    if study.claims:
        summary["verdicts"] = judge_claims(study.claims, summary, study.error_measures)
    summary["figures"] = list(study.figures)
    summary["case_keys"] = [t.key for t in tasks if t.key in grid.records]  # its runs/ files, what the figures draw
    atomic_write_json(out / "study.json", summary)
    atomic_write_text(out / "study.md", markdown_tables(study, summary))
    return summary


def _stats(values: list[float]) -> dict:
    arr = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if arr.size == 0:
        return {"mean": None, "std": None, "min": None, "max": None, "n": 0}
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if arr.size > 1 else 0.0,
            "min": float(arr.min()), "max": float(arr.max()), "n": int(arr.size)}


def aggregate(study: StudyDefinition, results: list[dict]) -> dict:
    """{error_on: {condition: {method: {metric: stats}}}} over seeds (diverged runs excluded and counted)."""
    table: dict = {}
    for err in study.error_measures:
        for res in results:
            case = res["case"]
            cell = table.setdefault(err, {}).setdefault(case["condition"], {}).setdefault(
                case["method"], {"_values": {m: [] for m in study.metrics}, "diverged": 0, "runs": 0,
                                 "filter_failures": 0})
            cell["runs"] += 1
            cell["filter_failures"] += int(res.get("filter_failures") or 0)
            if res.get("diverged"):
                cell["diverged"] += 1
                continue
            vals = res.get("metrics", {}).get(err, {})
            for m in study.metrics:
                cell["_values"][m].append(vals.get(m))
    for err, by_cond in table.items():
        for cond, by_method in by_cond.items():
            for method, cell in by_method.items():
                values = cell.pop("_values")
                for m in study.metrics:
                    cell[m] = _stats(values[m])
    return table


def summarize(study: StudyDefinition, results: list[dict], methods: Sequence[str], conditions: Sequence[str]) -> dict:
    rows = []
    for res in sorted(results, key=lambda r: (conditions.index(r["case"]["condition"]) if r["case"]["condition"] in conditions else 99,
                                               methods.index(r["case"]["method"]) if r["case"]["method"] in methods else 99,
                                               r["case"]["seed"])):
        case = res["case"]
        for err in study.error_measures:
            vals = res.get("metrics", {}).get(err, {})
            rows.append({"method": case["method"], "noise": case.get("noise"), "amplitude": case.get("amplitude"),
                         "condition": case["condition"], "seed": case["seed"], "error_on": err,
                         **{m: vals.get(m) for m in study.metrics},
                         "filter_failures": int(res.get("filter_failures") or 0),
                         "diverged": bool(res.get("diverged")),
                         **({"error": res["error"]} if "error" in res else {})})
    return {"study": study.name, "description": study.description, "methods": list(methods),
            "conditions": list(conditions), "rows": rows, "aggregate": aggregate(study, results),
            "thesis": study.thesis, "thesis_keys": {m: study.thesis_key(m) for m in methods}}


def _fmt(value: float | None) -> str:
    if value is None:
        return "—"
    return f"{value:.3g}"


def markdown_tables(study: StudyDefinition, summary: dict) -> str:
    """One table per error measure × metric: rows = methods, columns = conditions; each cell the
    mean ± std over seeds and the thesis' value of the method's family beside it."""
    lines = [f"# Study `{study.name}`", "", study.description, ""]
    lines.append(f"Runs: {len(summary['rows']) // max(1, len(study.error_measures))}; computed "
                 f"{summary.get('computed', '?')}, reused {summary.get('reused', '?')}; "
                 f"wall time {summary.get('wall_time_s', float('nan')):.1f} s on {summary.get('workers', '?')} workers.")
    lines.append("Cells: mean ± standard deviation over seeds (min/max in study.json); in brackets the thesis' "
                 "value for the method's family.")
    lines.append("")
    methods, conditions = summary["methods"], summary["conditions"]
    agg = summary["aggregate"]
    for err in study.error_measures:
        for metric in study.metrics:
            lines.append(f"## {metric}, error measured on the {err} {'plant state' if err == 'true' else 'signal'}")
            lines.append("")
            lines.append("| method | " + " | ".join(conditions) + " |")
            lines.append("|---|" + "---|" * len(conditions))
            for m in methods:
                key = summary["thesis_keys"].get(m)
                row = [m]
                for cond in conditions:
                    cell = agg.get(err, {}).get(cond, {}).get(m)
                    if cell is None:
                        row.append("—")
                        continue
                    st = cell[metric]
                    txt = _fmt(st["mean"])
                    if st["n"] > 1:
                        txt += f" ± {_fmt(st['std'])}"
                    if cell["diverged"]:
                        txt += f" ({cell['diverged']}/{cell['runs']} diverged)"
                    if cell["filter_failures"]:
                        txt += f" ({cell['filter_failures']} filter failures)"
                    thesis = study.thesis.get(cond, {}).get(key, {}).get(metric) if key else None
                    if thesis is not None:
                        txt += f" (thesis {_fmt(thesis)})"
                    row.append(txt)
                lines.append("| " + " | ".join(row) + " |")
            lines.append("")
    if summary.get("verdicts"):
        lines.append("## Verdicts on the thesis' claims")
        lines.append("")
        lines.append("| claim | configuration | error on | verdict | reason |")
        lines.append("|---|---|---|---|---|")
        for v in summary["verdicts"]:
            lines.append(f"| {v['claim']} | {v.get('ukf', '')} | {v['error_on']} | "
                         f"{'holds' if v['holds'] else 'does not hold' if v['holds'] is not None else 'n/a'} | {v['reason']} |")
        lines.append("")
    return "\n".join(lines) + "\n"
