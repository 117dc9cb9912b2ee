"""Parameter sweeps: a grid of comparison (or experiment) runs on the resumable grid runner.

A sweep file (TOML) names a grid; every point of it is one *run*, a plain JSON-serialisable
dict. Workers rebuild the problem from that dict (CasADi objects are never shipped), so the
same file runs serially, on local worker processes, or on any ``dask.distributed`` scheduler
(:mod:`workbench.experiments.grid.runner`)::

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

import os
import platform
import socket
import time
import traceback
import dataclasses
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from workbench.core.io import atomic_write_json, atomic_write_text, to_jsonable
from workbench.experiments.budget import check_resources
from workbench.experiments.folders import adopt_folder, claim_folder
from workbench.experiments.grid.results import SweepResult
from workbench.experiments.grid.runner import Task, default_start_method, make_executor, run_grid
from workbench.experiments.grid.sweep_spec import COMPARE_AXES, SweepSpec, _split_context, expand_runs, load_spec, run_id
from workbench.report.readers import finished_runs as _finished, load_sweep, sweep_dataset

__all__ = ["SweepSpec", "SweepResult", "SweepPlan", "plan_sweep", "sweep_folder", "load_spec", "expand_runs", "run_id", "run_one", "run_sweep",
           "load_sweep", "sweep_dataset", "default_start_method", "COMPARE_AXES"]


@dataclass(frozen=True)
class SweepPlan:
    """A sweep before it runs: its spec, its folder and the ids of the runs already stored there."""

    spec: SweepSpec
    folder: Path
    done: frozenset[str]

    def runs(self) -> list[tuple[str, dict[str, Any], bool]]:
        """(id, run, already stored) for every run of the grid, in order."""
        return [(run_id(r), r, run_id(r) in self.done) for r in self.spec.runs]


def sweep_folder(spec: SweepSpec, out: str | os.PathLike | None = None) -> Path:
    """Where a sweep's results go: ``out``, else the file's ``[sweep] out``, else results/sweep-NAME."""
    return Path(out or spec.out or Path("results") / f"sweep-{spec.name}")


def plan_sweep(source, out: str | os.PathLike | None = None, problem_files: Sequence[str] = ()) -> SweepPlan:
    """The runs of a sweep (a file, its text, a mapping or a spec) and which of them are stored in
    its folder (a run record that reads back whole: an empty or foreign file is not a run done)."""
    spec = source if isinstance(source, SweepSpec) else load_spec(source, problem_files)
    folder = sweep_folder(spec, out)
    return SweepPlan(spec, folder, frozenset(_finished(folder, quiet=True)))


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
    from workbench.experiments.problems import load_problem
    from workbench.experiments.compare.comparison import compare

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
    summary = comp.rows[0].as_dict()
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
    # the run's own folder: its record (runs/<id>.json) says whether it finished, so a rerun replaces it
    result = run_experiment(run["experiment"], out=folder, overwrite=True, **context, **options)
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
              report: bool = True, executor: str | None = None, problem_files: Sequence[str] = (),
              overwrite: bool = False, force: bool = False) -> SweepResult:
    """Run (or resume) a sweep on the grid runner (:mod:`workbench.experiments.grid.runner`); every
    finished run is written at once to ``OUT/runs/<id>.json``.

    Executors: ``serial`` (``serial=True``, or one worker: in this process, the reference path:
    same function, same records), ``processes`` (default: ``workers`` local processes, default
    the CPU count) or ``dask`` (``scheduler``: the address of an existing ``dask.distributed``
    scheduler, the way to more than one machine; without one a LocalCluster of ``workers``).
    ``start_method``: how local workers start (default :func:`default_start_method`).
    ``stop_after`` stops after that many runs of this invocation (a controlled interruption, for
    tests and for chunked work). ``report``: render the sweep report (report.md/.html) once every
    run has finished. Ctrl-C returns at once with ``interrupted`` set (nothing half-written kept).
    The folder is the sweep's own (:mod:`workbench.experiments.folders`): rerun on it, the sweep
    resumes; a folder of another run is refused unless ``overwrite`` (replaced whole).
    ``problem_files``: problem files the sweep file may name (:func:`load_spec`); ``force``: run
    sizes past what the machine holds (:mod:`workbench.experiments.budget`).
    """
    spec = source if isinstance(source, SweepSpec) else load_spec(source, problem_files)
    folder = sweep_folder(spec, out)
    runner = make_executor("serial" if serial else executor, workers=workers, scheduler=scheduler,
                           start_method=start_method)
    check_resources(estimate_sweep(spec), force)
    adopt_folder(folder, "sweep", spec.name)  # a folder from before owners
    with claim_folder(folder, "out", overwrite=overwrite, owner=("sweep", spec.name)) as folder:
        return _run_claimed(spec, folder, runner, retry_failed, stop_after, on_result, progress, report)


def estimate_sweep(spec: SweepSpec) -> Any:
    """What the sweep's runs need together (:mod:`workbench.experiments.budget`): the sum of its
    runs' estimates (a comparison's steps and horizon, an experiment's sizes)."""
    from workbench.experiments.budget import Estimate, estimate_compare, estimate_options

    memory = seconds = 0.0
    for run in spec.runs:
        if run["kind"] == "compare":
            one = estimate_compare("", int(run.get("steps") or 50), 1, run.get("horizon"), 1, 0)
        else:
            one = estimate_options(_split_context(run.get("options", {}))[0], "")
        memory, seconds = max(memory, one.memory_bytes), seconds + one.seconds
    return Estimate(f"sweep {spec.name!r}", memory, seconds, f"{len(spec.runs)} runs", "grid")


def _run_claimed(spec: SweepSpec, folder: Path, runner: Any, retry_failed: bool, stop_after: int | None,
                 on_result: Callable[[dict], None] | None, progress: bool, report: bool) -> SweepResult:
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
    outcome = SweepResult.of(spec.name, folder, grid.total, grid.reused, grid.computed, grid.errors, grid.lost,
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
