"""Parameter sweeps: a grid of comparison (or experiment) runs on the resumable grid runner.

A sweep file (TOML) names a grid; every point of it is one *run*, a plain JSON-serialisable
dict. Workers rebuild the problem from that dict (CasADi objects are never shipped), so the
same file runs serially, on local worker processes, or on any ``dask.distributed`` scheduler
(:mod:`workbench.experiments.grid`)::

    [sweep]
    name = "furuta-horizon"
    kind = "compare"            # or "experiment" (a `workbench simulate` experiment per run)
    jit = false                 # JIT for every method of every run (compare kind)
    feasibility_tol = 1e-6      # cost-gap yardstick (compare kind)
    out = "results/sweep-furuta-horizon"   # optional

    [grid]                      # or [[grid]] several times: the union of the products
    problem = ["furuta"]
    scenario = ["default"]
    method = ["constrained/ipopt", "embedded/gradient-newton"]   # a bare name expands to its methods
    horizon = [4, 6, 8, 12]     # HL; absent = the scenario's own
    dt = [1e-3]                 # Δt [s]; absent = the scenario's own
    seed = [0]                  # compare kind: a replicate index (the comparison is deterministic)
    steps = [50]                # replayed receding-horizon steps (repeats for a static problem)

For ``kind = "experiment"`` the grid holds ``experiment = [NAME, ...]`` and any of that
experiment's own options as axes (e.g. ``noise``, ``amplitude``, ``seed``, ``method``); an
``[args]`` table gives fixed options. Each run writes its files into ``OUT/runs/<id>/``
(for a remote cluster that folder must be on a filesystem the workers share). On a remote
cluster the workers need the workbench installed, and a problem given by path must exist at
that path on every worker.

Results: ``OUT/runs/<id>.json`` holds one finished run with its full configuration (the run
dict, the comparison config with solver options and machine, per-step records), written
atomically by the driver the moment the run completes; ``OUT/index.json`` lists them, and
``OUT/config.json`` says how the sweep ran (``execution``: serial, processes, local-cluster or
scheduler). Re-running the same command skips every run whose file exists, so an interrupted
sweep (Ctrl-C, a killed driver or worker) resumes without recomputing or losing anything; the
local workers die with the driver. A run that raised is stored with status "error" (rerun it
with ``retry_failed``); a run lost to the infrastructure (a worker killed again and again, a lost
connection) is not stored and is rerun next time.
"""
from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import platform
import socket
import time
import tomllib
import traceback
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from workbench.core.io import atomic_write_json, atomic_write_text, to_jsonable
from workbench.experiments.grid import Task, default_start_method, make_executor, run_grid
from workbench.report.readers import finished_runs as _finished, load_sweep, sweep_dataset

__all__ = ["SweepSpec", "SweepOutcome", "load_spec", "expand_runs", "run_id", "run_one", "run_sweep",
           "load_sweep", "sweep_dataset", "default_start_method", "COMPARE_AXES"]

COMPARE_AXES = ("problem", "scenario", "method", "horizon", "dt", "seed", "steps")
SWEEP_KEYS = {"name", "description", "kind", "out", "jit", "feasibility_tol"}
TOP_KEYS = {"sweep", "grid", "args"}
KINDS = ("compare", "experiment")


@dataclass
class SweepSpec:
    """A parsed, validated sweep file: its name, kind, options and the expanded runs."""

    name: str
    kind: str
    runs: list[dict[str, Any]]
    options: dict[str, Any] = field(default_factory=dict)
    out: str | None = None
    description: str = ""
    source: str = ""

    def config(self) -> dict[str, Any]:
        return {"kind": "sweep", "name": self.name, "run_kind": self.kind, "description": self.description,
                "options": self.options, "runs_total": len(self.runs), "source": self.source}


@dataclass
class SweepOutcome:
    """What one invocation did: ``total`` runs in the grid, ``skipped`` (already on disk),
    ``computed`` now, ``errors`` (runs that raised, stored), ``lost`` (infrastructure failures,
    not stored, rerun next time), ``wall_time_s`` of this invocation."""

    folder: Path
    total: int
    skipped: int
    computed: int
    errors: int
    lost: int
    wall_time_s: float
    interrupted: bool = False


# ----------------------------------------------------------------------------- parsing
def _as_list(key: str, value: Any) -> list:
    if isinstance(value, list):
        if not value:
            raise ValueError(f"{key}: the list of values is empty")
        return value
    if isinstance(value, dict):
        raise ValueError(f"{key}: expected a value or a list of values, got a table")
    return [value]


def _check_int(key: str, v: Any, least: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < least:
        raise ValueError(f"{key}: expected an integer >= {least}, got {v!r}")
    return int(v)


def _check_dt(key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"{key}: expected a finite number > 0 [s], got {v!r}")
    return float(v)


def load_spec(source: str | os.PathLike | Mapping[str, Any]) -> SweepSpec:
    """Parse and validate a sweep: a path to a TOML file, TOML text, or the parsed mapping.

    Every problem, scenario, method, horizon and experiment option is checked here, before any
    run starts; a bad entry raises ValueError naming its key (e.g. ``grid.horizon``).
    """
    text = ""
    if isinstance(source, Mapping):
        data = dict(source)
    else:
        path = Path(source) if not (isinstance(source, str) and "\n" in source) else None
        if path is not None and path.suffix == ".toml":
            if not path.is_file():
                raise ValueError(f"sweep: no such file {str(path)!r}")
            text = path.read_text()
        else:
            text = str(source)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"sweep: not valid TOML ({exc})") from None
    for key in data:
        if key not in TOP_KEYS:
            raise ValueError(f"{key}: unknown table; a sweep file has [sweep], [grid] (or [[grid]]) and [args]")
    head = data.get("sweep", {})
    if not isinstance(head, dict):
        raise ValueError("sweep: expected a table [sweep]")
    for key in head:
        if key not in SWEEP_KEYS:
            raise ValueError(f"sweep.{key}: unknown key; known: {', '.join(sorted(SWEEP_KEYS))}")
    name = head.get("name")
    if not isinstance(name, str) or not name.strip() or "/" in name:
        raise ValueError(f"sweep.name: expected a non-empty name without '/', got {name!r}")
    kind = head.get("kind", "compare")
    if kind not in KINDS:
        raise ValueError(f"sweep.kind: expected one of {KINDS}, got {kind!r}")
    options: dict[str, Any] = {}
    if "jit" in head:
        if not isinstance(head["jit"], bool):
            raise ValueError(f"sweep.jit: expected true or false, got {head['jit']!r}")
        options["jit"] = head["jit"]
    if "feasibility_tol" in head:
        tol = head["feasibility_tol"]
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol > 0:
            raise ValueError(f"sweep.feasibility_tol: expected a number > 0, got {tol!r}")
        options["feasibility_tol"] = float(tol)
    out = head.get("out")
    if out is not None and not isinstance(out, str):
        raise ValueError(f"sweep.out: expected a folder path, got {out!r}")
    grids = data.get("grid")
    if grids is None:
        raise ValueError("grid: missing; a sweep needs a [grid] table")
    grids = [grids] if isinstance(grids, dict) else grids
    if not isinstance(grids, list) or not all(isinstance(g, dict) for g in grids):
        raise ValueError("grid: expected a [grid] table or [[grid]] tables")
    args = data.get("args", {})
    if not isinstance(args, dict):
        raise ValueError("args: expected a table [args]")
    if kind == "compare" and args:
        raise ValueError(f"args.{next(iter(args))}: [args] is for kind = \"experiment\" only")
    runs: list[dict[str, Any]] = []
    for i, grid in enumerate(grids):
        label = "grid" if len(grids) == 1 else f"grid[{i}]"
        expanded = _expand_compare(grid, label, options) if kind == "compare" else _expand_experiment(grid, label, args)
        runs.extend(r for r in expanded if r not in runs)
    return SweepSpec(name=name, kind=kind, runs=runs, options=options, out=out,
                     description=str(head.get("description", "")), source=text)


def _expand_compare(grid: dict, label: str, options: dict) -> list[dict]:
    from workbench.experiments.catalog import load_problem
    from workbench.experiments.compare import default_methods, select_methods
    from workbench.core.problem import HorizonProblem

    for key in grid:
        if key not in COMPARE_AXES:
            raise ValueError(f"{label}.{key}: unknown axis; known: {', '.join(COMPARE_AXES)}")
    if "problem" not in grid:
        raise ValueError(f"{label}.problem: missing; name at least one problem")
    axes = {k: _as_list(f"{label}.{k}", grid[k]) for k in grid}
    horizons = [_check_int(f"{label}.horizon", v, 1) for v in axes.get("horizon", [None]) if v is not None] or [None]
    dts = [_check_dt(f"{label}.dt", v) for v in axes.get("dt", [None]) if v is not None] or [None]
    steps = [_check_int(f"{label}.steps", v, 1) for v in axes.get("steps", [None]) if v is not None] or [None]
    seeds = [_check_int(f"{label}.seed", v, 0) for v in axes.get("seed", [0])]
    runs = []
    for prob_name in axes["problem"]:
        if not isinstance(prob_name, str):
            raise ValueError(f"{label}.problem: expected names, got {prob_name!r}")
        try:
            definition = load_problem(prob_name)
        except ValueError as exc:
            raise ValueError(f"{label}.problem: {exc}") from None
        scenarios = axes.get("scenario", [definition.default_scenario])
        for scen_name in scenarios:
            try:
                scen = definition.scenario(scen_name)
            except ValueError as exc:
                raise ValueError(f"{label}.scenario: {exc}") from None
            problem = scen.build()
            if not isinstance(problem, HorizonProblem) and (horizons != [None] or dts != [None]):
                bad = "horizon" if horizons != [None] else "dt"
                raise ValueError(f"{label}.{bad}: problem {prob_name!r} / scenario {scen_name!r} is static "
                                 f"(no horizon); put it in its own [[grid]] without {bad}")
            if isinstance(problem, HorizonProblem):
                for h in horizons:
                    if h is not None:
                        try:
                            dataclasses.replace(problem, horizon=h, name="")
                        except ValueError as exc:
                            raise ValueError(f"{label}.horizon: {exc}") from None
            try:
                methods = select_methods(definition.methods or default_methods(), axes.get("method"))
            except ValueError as exc:
                raise ValueError(f"{label}.{exc}") from None
            for m, h, dt, st, seed in itertools.product(methods, horizons, dts, steps, seeds):
                run = {"kind": "compare", "problem": prob_name, "scenario": scen.name, "method": m.name,
                       "horizon": h, "dt": dt, "steps": st, "seed": seed, **options}
                runs.append(run)
    return runs


#: keys of a run's options that say how it runs, not what it computes (the CLI flags of old)
CONTEXT_KEYS = {"figures": ("figures", True), "no_figures": ("figures", False), "progress": ("progress", True),
                "no_progress": ("progress", False), "quiet": ("progress", False)}


def _split_context(options: Mapping[str, Any]) -> tuple[dict, dict]:
    """(experiment options, run context keywords) of a run's options."""
    opts, context = {}, {}
    for key, value in options.items():
        if key in CONTEXT_KEYS:
            if not isinstance(value, bool):
                raise ValueError(f"{key}: expected true or false, got {value!r}")
            name, sense = CONTEXT_KEYS[key]
            context[name] = value if sense else not value
        else:
            opts[key] = value
    return opts, context


def _check_options(experiment, options: Mapping[str, Any], where: Mapping[str, str]) -> None:
    """The experiment's options dataclass checks a run's options now, not on a worker an hour later."""
    try:
        experiment.options.create(_split_context(options)[0])
    except ValueError as exc:
        key = str(exc).split(":", 1)[0]
        raise ValueError(f"{where.get(key, key)}: {str(exc).split(':', 1)[-1].strip()}") from None


def _expand_experiment(grid: dict, label: str, fixed: dict) -> list[dict]:
    from workbench.experiments.catalog import find_experiment

    if "experiment" not in grid:
        raise ValueError(f"{label}.experiment: missing; name at least one experiment")
    axes = {k: _as_list(f"{label}.{k}", grid[k]) for k in grid}
    runs = []
    for name in axes["experiment"]:
        try:
            exp = find_experiment(name)
        except ValueError as exc:
            raise ValueError(f"{label}.experiment: {exc}") from None
        keys = [k for k in axes if k != "experiment"]
        where = {**{k: f"args.{k}" for k in fixed}, **{k: f"{label}.{k}" for k in keys}}
        for values in itertools.product(*(axes[k] for k in keys)):
            opts = {**fixed, **dict(zip(keys, values))}
            _check_options(exp, opts, where)
            runs.append({"kind": "experiment", "experiment": name, "options": opts})
    return runs


def expand_runs(source) -> list[dict[str, Any]]:
    """The run dicts of a sweep (path, TOML text, mapping or SweepSpec)."""
    return (source if isinstance(source, SweepSpec) else load_spec(source)).runs


def run_id(run: Mapping[str, Any]) -> str:
    """A stable id: a hash of the run dict's canonical JSON (so a resumed sweep finds its runs)."""
    text = json.dumps(to_jsonable(dict(run)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- one run (worker side)
def run_one(run: Mapping[str, Any], out: str | None = None) -> dict[str, Any]:
    """Worker entry point: rebuild the problem from the plain ``run`` dict, run it, return a
    JSON-serialisable record. Exceptions of the run are caught and returned as status "error"
    (with the traceback), so a bad run is data, not a crashed sweep."""
    run = dict(run)
    t0 = time.perf_counter()
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    record: dict[str, Any] = {"id": run_id(run), "run": run, "started_utc": started,
                              "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        if run.get("kind") == "compare":
            record.update(_run_compare(run))
        elif run.get("kind") == "experiment":
            record.update(_run_experiment(run, out))
        else:
            raise ValueError(f"kind: unknown run kind {run.get('kind')!r}")
    except Exception as exc:  # noqa: BLE001 — stored with its traceback, reported by the driver
        record.update(status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
    record["elapsed_s"] = time.perf_counter() - t0
    record["finished_utc"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return to_jsonable(record)


def _run_compare(run: dict) -> dict[str, Any]:
    from workbench.experiments.catalog import load_problem
    from workbench.experiments.compare import compare

    definition = load_problem(run["problem"])
    scen = definition.scenario(run["scenario"])
    horizon, dt = run.get("horizon"), run.get("dt")

    def build():
        problem = scen.build()
        changes = {k: v for k, v in (("horizon", horizon), ("dt", dt)) if v is not None}
        return dataclasses.replace(problem, **changes, name="") if changes else problem

    local = dataclasses.replace(definition, scenarios={scen.name: dataclasses.replace(scen, build=build)},
                                default_scenario=scen.name)
    kwargs = {"feasibility_tol": run["feasibility_tol"]} if "feasibility_tol" in run else {}
    comp = compare(local, scen.name, methods=[run["method"]], steps=run.get("steps"), progress=False,
                   jit=run.get("jit"), **kwargs)
    if not comp.rows:
        reason = comp.skipped[0]["reason"] if comp.skipped else "not applicable"
        return {"status": "not-applicable", "reason": reason, "config": comp.config}
    summary = dict(comp.rows[0])
    # Gaps within one single-method run are trivially 0; load_sweep recomputes them across methods.
    summary.pop("cost_gap_median", None), summary.pop("cost_gap_max", None)
    records = comp.records.drop(columns=["cost_gap"], errors="ignore")
    return {"status": "ok", "summary": summary, "config": comp.config,
            "records": records.to_dict(orient="list")}


def _run_experiment(run: dict, out: str | None) -> dict[str, Any]:
    from workbench.experiments.run import run_named_experiment as run_experiment

    folder = Path(out) if out else Path("results") / f"sweep-run-{run_id(run)}"
    options, context = _split_context(run.get("options", {}))
    context["progress"] = False  # a worker has no terminal
    result = run_experiment(run["experiment"], out=folder, **context, **options)
    return {"status": "ok", "summary": to_jsonable(result.summary), "files": str(folder)}


# ----------------------------------------------------------------------------- driver
def _write_index(folder: Path, spec: SweepSpec, done: dict[str, dict]) -> None:
    rows = []
    for run in spec.runs:
        rid = run_id(run)
        rec = done.get(rid)
        rows.append({"id": rid, "status": rec["status"] if rec else "pending", "file": f"runs/{rid}.json",
                     **{k: v for k, v in run.items() if k != "kind"}})
    atomic_write_json(folder / "index.json", {"name": spec.name, "total": len(rows),
                                              "finished": sum(r["status"] != "pending" for r in rows), "runs": rows})


def _sweep_work(payload: tuple[dict, str]) -> dict[str, Any]:
    """Grid worker entry point: one run into its own folder (see :func:`run_one`)."""
    run, out = payload
    return run_one(run, out)


def run_sweep(source, out: str | os.PathLike | None = None, scheduler: str | None = None,
              workers: int | None = None, serial: bool = False, progress: bool = True,
              retry_failed: bool = False, stop_after: int | None = None,
              on_result: Callable[[dict], None] | None = None, start_method: str | None = None,
              report: bool = True, executor: str | None = None) -> SweepOutcome:
    """Run (or resume) a sweep on the grid runner (:mod:`workbench.experiments.grid`); every
    finished run is written at once to ``OUT/runs/<id>.json``.

    Executors: ``serial`` (``serial=True``, or one worker: in this process, the reference path:
    same function, same records), ``processes`` (default: ``workers`` local processes, default
    the CPU count) or ``dask`` (``scheduler``: the address of an existing ``dask.distributed``
    scheduler, the way to more than one machine; without one a LocalCluster of ``workers``).
    ``start_method``: how local workers start (default :func:`default_start_method`).
    ``stop_after`` stops after that many runs of this invocation (a controlled interruption, for
    tests and for chunked work). ``report``: render the sweep report (report.md/.html) once every
    run has finished. Ctrl-C returns at once with ``interrupted`` set (nothing half-written kept).
    """
    spec = source if isinstance(source, SweepSpec) else load_spec(source)
    folder = Path(out or spec.out or Path("results") / f"sweep-{spec.name}")
    runner = make_executor("serial" if serial else executor, workers=workers, scheduler=scheduler,
                           start_method=start_method)
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    atomic_write_json(folder / "config.json", {**spec.config(), "execution": runner.execution(), "machine": _machine()})
    if spec.source:
        atomic_write_text(folder / "sweep.toml", spec.source)
    t_start = time.perf_counter()
    done = _finished(folder)
    _write_index(folder, spec, done)
    tasks = [Task(run_id(r), (r, str((folder / "runs" / run_id(r)).resolve()))) for r in spec.runs]

    def stored(task: Task, record: dict) -> bool:
        return not (retry_failed and record.get("status") == "error")

    def finished(task: Task, record: dict) -> None:
        done[task.key] = record
        _write_index(folder, spec, done)
        if on_result is not None:
            on_result(record)

    try:
        grid = run_grid(tasks, _sweep_work, folder, executor=runner, reuse=stored, stored=done, limit=stop_after,
                        is_error=lambda record: record.get("status") == "error", on_result=finished,
                        progress=progress, desc=f"sweep {spec.name}")
    finally:
        _write_index(folder, spec, done)
    outcome = SweepOutcome(folder, grid.total, grid.reused, grid.computed, grid.errors, grid.lost,
                           time.perf_counter() - t_start, grid.interrupted)
    if report and not outcome.interrupted and all(t.key in done for t in tasks):
        try:
            from workbench.report.renderers import render
            render(folder)
        except Exception as exc:  # noqa: BLE001 — the data are safe; say why the report is missing
            print(f"sweep: report not rendered ({type(exc).__name__}: {exc})")
    return outcome


def _machine() -> dict[str, Any]:
    from importlib.metadata import PackageNotFoundError, version

    import casadi

    def ver(name: str) -> str | None:  # without importing dask (≈ 1.7 s) where it does not run
        try:
            return version(name)
        except PackageNotFoundError:
            return None
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu_count": os.cpu_count(),
            "host": socket.gethostname(), "casadi": casadi.__version__, "numpy": np.__version__,
            "pandas": pd.__version__, "dask": ver("dask"), "distributed": ver("distributed")}
