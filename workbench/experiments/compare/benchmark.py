"""``workbench benchmark``: every applicable method on every problem of a collection, on the
grid runner, judged as solver benchmarks are — performance profiles (Dolan & Moré 2002),
solved counts, shifted geometric means, speed ratios with bootstrap intervals — under a timing
protocol written into the report (:mod:`.protocol`).

A benchmark folder (default ``results/benchmark-<collection>-<size>``) holds ``config.json``
(kind "benchmark": the collection, the size, the problems, how the grid ran), ``runs/<problem>.json``
(one problem's every solve, written the moment it finishes — an interrupted benchmark resumes
without recomputing them), and, once every problem finished, ``benchmark.json`` (the summary:
exactly the JSON of ``--json``), ``records.csv`` (every solve) and the report.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import pandas as pd

from workbench.core.io import atomic_write_json, atomic_write_text, to_jsonable
from workbench.core.problem import HorizonProblem
from workbench.experiments.compare.benchmark_summary import solves_frame, summarise_benchmark
from workbench.experiments.compare.collection import (COLLECTIONS, NO_COLLECTION, CollectionEntry, SIZES, Size,
                                                      entry_key)
from workbench.experiments.compare.comparison import machine_info, select_methods
from workbench.experiments.compare.protocol import NOISE_METHOD, all_pairs, resolve_problem, time_problem
from workbench.experiments.folders import adopt_folder, claim_folder
from workbench.experiments.grid.results import FolderResult
from workbench.experiments.grid.runner import GridInterrupted, Task, make_executor, run_grid
from workbench.experiments.problems import load_builtins
from workbench.report.benchmark_text import BenchmarkRow, benchmark_text, rows_from

__all__ = ["BenchmarkResult", "run_benchmark", "plan_problems", "list_collections", "benchmark_folder"]


@dataclass
class BenchmarkResult(FolderResult):
    """What :func:`workbench.benchmark` returns.

    collection, size: what ran; folder: where config.json, runs/, benchmark.json, records.csv
    and the report are; summary: exactly ``benchmark.json`` (and ``--json``) — collection,
    size, methods, problems, rows, not_applicable, solved_rule, profiles ({metric: {method:
    [[τ, ρ], …]}}), profiles_by_kind, problem_counts, solved_counts, shifted_geometric_means,
    speed_ratios, noise, protocol, verdict, errors, execution, machine, command; rows: one
    :class:`~workbench.report.benchmark_text.BenchmarkRow` per (problem, method).
    """

    collection: str = ""
    size: str = ""
    rows: list[BenchmarkRow] = field(default_factory=list)

    def text(self) -> str:
        return benchmark_text(self.summary)

    @property
    def profiles(self) -> dict[str, Any]:
        """{metric: {method: [[τ, ρ(τ)], …]}} over every problem of the run."""
        return self.summary["profiles"]


def list_collections() -> dict[str, Any]:
    """name → :class:`~workbench.experiments.compare.collection.ProblemCollection`, sorted by name."""
    load_builtins()
    return dict(sorted(COLLECTIONS.items()))


def benchmark_folder(collection: str, size: str, out: str | os.PathLike | None = None) -> Path:
    return Path(out) if out is not None else Path("results") / f"benchmark-{collection}-{size}"


def _entries(collection: str, files: Sequence[str], size: Size) -> list[CollectionEntry]:
    if collection == NO_COLLECTION:
        entries: list[CollectionEntry] = []
    else:
        entries = [e for e in COLLECTIONS.get(collection).entries if size.name in e.sizes]
    for f in files:
        path = Path(f)
        if path.suffix != ".py" or not path.is_file():
            raise ValueError(f"problems: {str(f)!r} is not a problem file (.py)")
        entries.append(CollectionEntry(str(path.resolve()), source=f"problem file {f}", sizes=tuple(SIZES)))
    if not entries:
        raise ValueError(f"collection {collection!r} at size {size.name!r} has no problems (give --problems FILE...)")
    return entries


def plan_problems(collection: str, files: Sequence[str], size: Size, methods: Sequence[str] | None,
                  jit: bool | None) -> list[dict[str, Any]]:
    """Every problem of the run, built once here so that a bad entry (an unknown problem or
    scenario, a horizon on a static problem) is a ValueError before anything is timed: its name,
    metadata and the payload its grid run gets."""
    if methods:
        select_methods(all_pairs(), methods)  # an unknown name is a ValueError now, not in every run
    out, seen = [], set()
    for entry in _entries(collection, files, size):
        try:
            definition, scen, problem = resolve_problem({"problem": entry.problem, "scenario": entry.scenario,
                                                         "horizon": entry.horizon})
        except ValueError as exc:
            raise ValueError(f"collection {collection!r}: {entry.name()}: {exc}") from None
        horizon = isinstance(problem, HorizonProblem)
        name = entry.name(definition.name, scen.name)
        if name in seen:
            raise ValueError(f"problems: {name} is in the run twice")
        seen.add(name)
        full = entry.steps or (scen.steps if horizon else 5)
        steps = full if size.steps is None else min(size.steps if horizon else size.repeats, full)
        spec = {"name": name, "problem": entry.problem, "scenario": scen.name, "horizon": entry.horizon,
                "steps": steps, "rounds": size.rounds, "warmup": size.warmup,
                "methods": list(methods) if methods else None, "jit": jit, "skip": dict(entry.skip),
                "limit_s": size.limit_s}
        out.append({"name": name, "key": entry_key(name), "problem": definition.name, "scenario": scen.name,
                    "horizon": problem.horizon if horizon else None, "steps": steps,
                    "kind": "horizon" if horizon else "static",
                    "system": problem.model.name if horizon else problem.name,
                    "constrained": bool(problem.has_constraints) if horizon else problem.n_constraints > 0,
                    "source": entry.source, "thesis": entry.thesis, "file": entry.problem.endswith(".py"),
                    "spec": spec})
    keys = [p["key"] for p in out]
    if len(set(keys)) != len(keys):
        raise ValueError("problems: two problems of the run have the same file name; rename one")
    return out


def _protocol(size: Size, jit: bool | None, execution: dict[str, Any]) -> dict[str, Any]:
    return {
        "instances": "the same for every method: a horizon problem's receding-horizon instances are generated once "
                     "by the scenario's reference method (hypothetical-model mode) and replayed; a static problem is "
                     "solved repeatedly from its start point",
        "warm_start": "each method starts every pass at instance 0 from its default guess and then shifts its own "
                      "previous solution, so every pass and every round sees the same warm starts",
        "warmup_solves": size.warmup, "warmup": "untimed solves of instance 0 per method before any timing, excluded",
        "rounds": size.rounds,
        "interleaving": "round by round: in round r every method solves the whole sequence, in the listed order "
                        "rotated by r, so slow drifts of the machine fall on every method alike (never step by step, "
                        "which evicts a fast solver's caches)",
        "noise": f"{NOISE_METHOD} (else the first method) timed over the same instances before the first and after "
                 "the last round: the drift between the two is the noise estimate",
        "clock": "time.perf_counter around the end-to-end solve call; build and JIT compilation timed apart (build_s)",
        "same_process": "all methods of a problem run in one process (one grid run per problem)",
        "time_limit_s": size.limit_s,
        "time_limit": "a solve longer than the limit fails (status time_limit) and its method solves nothing more on "
                      "that problem (as public solver benchmarks count a timeout)",
        "jit": f"{jit}: for every method whose solver offers it, except above the horizon its solver class declares "
               "as the largest worth compiling (jit_max_horizon); each method's effective options are in runs/",
        "execution": execution,
        "load": "the load average is recorded at the start and the end of every problem (runs/<problem>.json)",
    }


def _command(collection: str, files: Sequence[str], methods: Sequence[str] | None, size: str, jit_default: bool,
             jit: bool | None) -> str:
    parts = ["workbench benchmark", collection]
    if files:
        parts.append("--problems " + " ".join(str(f) for f in files))
    if methods:
        parts.append("--methods " + ",".join(methods))
    parts.append(f"--size {size}")
    if jit is not None and bool(jit) != jit_default:
        parts.append("--jit" if jit else "--no-jit")
    return " ".join(parts)


def run_benchmark(collection: str = "standard", problems: Sequence[str] = (), methods: Sequence[str] | None = None,
                  size: str = "quick", *, out: str | os.PathLike | None = None, jit: bool | None = None,
                  workers: int | None = 1, scheduler: str | None = None, executor: str | None = None,
                  progress: bool = True, report: bool = True, stop_after: int | None = None,
                  overwrite: bool = False) -> BenchmarkResult:
    """Run (or resume) a benchmark; see :func:`workbench.benchmark` for the arguments. The folder
    is the benchmark's own (:mod:`workbench.experiments.folders`, owner ("benchmark",
    collection)): rerun on it, the benchmark resumes; a folder of another run is refused unless
    ``overwrite`` (replaced whole)."""
    sz = SIZES[size]
    jit_used = sz.jit if jit is None else bool(jit)
    plan = plan_problems(collection, problems, sz, methods, jit_used)
    runner = make_executor(executor, workers=workers, scheduler=scheduler)
    folder = benchmark_folder(collection, size, out)
    adopt_folder(folder, "benchmark", collection, name_key="collection")  # a folder from before owners
    with claim_folder(folder, "out", overwrite=overwrite, owner=("benchmark", collection)) as folder:
        return _run_claimed(folder, collection, problems, methods, size, sz, jit, jit_used, plan, runner, out,
                            progress, report, stop_after)


def _run_claimed(folder: Path, collection: str, problems: Sequence[str], methods: Sequence[str] | None, size: str,
                 sz: Size, jit: bool | None, jit_used: bool, plan: list[dict], runner: Any, out: Any, progress: bool,
                 report: bool, stop_after: int | None) -> BenchmarkResult:
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    execution = runner.execution()
    command = _command(collection, problems, methods, size, sz.jit, jit)
    config = {"kind": "benchmark", "figures": ["benchmark"], "collection": collection, "size": size, "methods": list(methods) if methods else None,
              "problem_files": [str(p) for p in problems], "jit": jit_used, "execution": execution,
              "protocol": _protocol(sz, jit_used, execution), "problems": [{k: v for k, v in p.items() if k != "spec"}
                                                                          for p in plan],
              "machine": machine_info(), "command": command}
    atomic_write_json(folder / "config.json", config)
    tasks = [Task(p["key"], p["spec"]) for p in plan]
    t0 = time.perf_counter()
    grid = run_grid(tasks, time_problem, folder, executor=runner, limit=stop_after, progress=progress,
                    reuse=lambda task, record: record.get("spec") == task.payload and record.get("status") == "ok",
                    is_error=lambda record: record.get("status") != "ok", desc=f"benchmark {collection}")
    if grid.interrupted or len(grid.records) < len(tasks):
        raise GridInterrupted(grid, f"run the same command again ({command}{f' --out {out}' if out else ''})")
    records = {p["name"]: grid.records[p["key"]] for p in plan}
    errors = [{"problem": n, "error": r.get("error")} for n, r in records.items() if r.get("status") != "ok"]
    done = [p for p in plan if records[p["name"]].get("status") == "ok"]
    meta = [{k: v for k, v in p.items() if k not in ("spec", "key")} for p in plan]
    summary = {"collection": collection, "size": size, "problems": meta}
    summary.update(summarise_benchmark(done, records, sz.resamples))
    summary["not_applicable"] = [{"problem": p["name"], **na} for p in done for na in records[p["name"]]["not_applicable"]]
    summary.update(protocol=config["protocol"], errors=errors, execution=execution, machine=config["machine"],
                   computed=grid.computed, reused=grid.reused, wall_time_s=time.perf_counter() - t0, command=command)
    frames = [solves_frame(p["name"], records[p["name"]]) for p in done]
    atomic_write_text(folder / "records.csv", (pd.concat(frames) if frames else pd.DataFrame()).to_csv(index=False))
    summary = to_jsonable(summary)  # exactly benchmark.json (NaN → null)
    atomic_write_json(folder / "benchmark.json", summary)
    result = BenchmarkResult("benchmark", summary, config, folder=folder, collection=collection, size=size,
                             rows=rows_from(summary["rows"]))
    if report:
        from workbench.report.renderers import render
        render(folder)
    return result
