"""The timing protocol of a benchmark, on one problem: every applicable method on the same
replayed instances, warm-ups excluded, methods interleaved round by round, the load recorded,
and a noise estimate — the same method timed at the start and at the end.

One problem is one run of the grid runner (:mod:`workbench.experiments.grid.runner`): the
payload is a plain dict (problem name or file path, scenario, horizon, steps, methods, rounds,
…), rebuilt into CasADi objects in the worker, and the record is plain data — every solve
(method, phase, round, instance, success, status, cost, violation, iterations, times), each
method's build time and options, the methods that do not apply and why, the load average at
the start and the end. All methods of a problem run in one process, so their times are
measured side by side.

Order of the solves (all methods start every pass from their default guess at instance 0 and
shift their own previous solution after that, so every pass sees the same warm starts):

1. warm-up: ``warmup`` solves of instance 0 per method (loads compiled code, fills caches), recorded
   with phase "warmup" and never counted in a row;
A solve longer than the time limit (``limit_s``) fails with status "time_limit", and the method is
then out of this problem (its remaining solves are recorded as "time_limit" without running).

2. noise start: one pass of the noise method (constrained/ipopt where it applies, else the first);
3. ``rounds`` timed rounds; in round r the methods run in the listed order rotated by r, each over
   the whole sequence of instances (a method is never interleaved step by step with another:
   that was measured to evict a fast solver's caches and slow it 2–3×, see
   :mod:`workbench.experiments.compare.comparison`);
4. noise end: the same pass of the noise method again. Its median time at the end over that at
   the start is the run's drift: how much the machine's state changed while the methods ran.
"""
from __future__ import annotations

import dataclasses
import os
import socket
import time
import traceback
from datetime import datetime, timezone
from typing import Any, Sequence

import numpy as np

from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.io import to_jsonable
from workbench.core.problem import HorizonProblem
from workbench.core.solvers import SOLVERS, prepared
from workbench.experiments.compare.comparison import (build_scenario, default_methods, describe_problem, machine_info,
                                                      replay_instances, select_methods)
from workbench.experiments.problems import Method, ProblemDefinition, load_problem
from workbench.loop.warmstart import shift

__all__ = ["benchmark_methods", "all_pairs", "resolve_problem", "time_problem", "NOISE_METHOD", "RECORD_COLUMNS"]

NOISE_METHOD = "constrained/ipopt"
RECORD_COLUMNS = ("method", "phase", "round", "instance", "success", "status", "cost", "max_violation", "iterations",
                  "wall_time_s", "solver_time_s")


def all_pairs() -> list[Method]:
    """Every registered formulation × solver pair, peers included (``--methods`` may name any)."""
    return [Method(f, s) for f in FORMULATIONS.names() for s in SOLVERS.names()]


def benchmark_methods(definition: ProblemDefinition, names: Sequence[str] | None) -> list[Method]:
    """The methods tried on every problem: ``names`` (as for ``compare --methods``, among every
    registered pair) or every non-peer formulation × solver pair; each named 'formulation/solver'
    whatever the problem calls it, with the problem's own options for that pair where it lists
    one (its first), so a method means the same thing on every problem of a profile."""
    universe = select_methods(all_pairs(), names) if names else default_methods()
    own: dict[tuple[str, str], Method] = {}
    for m in definition.methods or []:
        own.setdefault((m.formulation, m.solver), m)
    out = []
    for m in universe:
        o = own.get((m.formulation, m.solver))
        out.append(Method(m.formulation, m.solver, dict(o.formulation_options), dict(o.solver_options)) if o
                   else Method(m.formulation, m.solver))
    return out


def resolve_problem(spec: dict[str, Any]):
    """(definition, scenario, problem) of a payload: the scenario's problem with the entry's
    horizon (a ValueError naming the entry when it cannot be built)."""
    definition = load_problem(spec["problem"])
    if definition.compare is not None:
        raise ValueError(f"problem {definition.name!r} runs a head-to-head of its own (not formulation × solver "
                         "pairs) and cannot join a benchmark")
    scen = definition.scenario(spec.get("scenario"))
    problem = build_scenario(definition, scen)
    horizon = spec.get("horizon")
    if horizon is not None:
        if not isinstance(problem, HorizonProblem):
            raise ValueError(f"horizon: problem {definition.name!r} scenario {scen.name!r} is static; it takes no horizon")
        if horizon != problem.horizon:
            problem = dataclasses.replace(problem, horizon=int(horizon), name="")
    return definition, scen, problem


def _pass(runner: dict, ps: Sequence[np.ndarray], horizon: bool, phase: str, rnd: int, out: list,
          limit: float) -> None:
    """One pass of one method over the instances, from its default guess, shifting its own
    solution; every solve appended to ``out`` as a record. A solve longer than ``limit`` seconds
    fails ("time_limit") and the method solves nothing more on this problem: its later solves
    are recorded as "time_limit" failures without running (as a benchmark's time limit does)."""
    nlp, run, U = runner["nlp"], runner["run"], None
    for k, p in enumerate(ps):
        if runner.get("stopped"):
            out.append((runner["name"], phase, rnd, k, False, "time_limit", np.nan, np.nan, np.nan, np.nan, np.nan))
            continue
        w0 = nlp.guess_from_controls(shift(U), p) if (horizon and U is not None) else nlp.default_guess(p)
        try:
            res = run(w0, p)
        except Exception as exc:  # noqa: BLE001 — a solve that raises is a failed solve, named
            _reraise_interrupt(exc)
            runner.setdefault("errors", []).append(f"{type(exc).__name__}: {exc}"[:300])
            out.append((runner["name"], phase, rnd, k, False, f"error: {type(exc).__name__}", np.nan, np.nan, np.nan,
                        np.nan, np.nan))
            U = None
            continue
        success, status = bool(res.success), str(res.status)
        if res.wall_time > limit:
            success, status, runner["stopped"] = False, "time_limit", True
        U = res.u if (horizon and res.u is not None and np.all(np.isfinite(res.u))) else None
        out.append((runner["name"], phase, rnd, k, success, status, float(res.cost), float(res.max_violation),
                    int(res.iterations), float(res.wall_time), float(res.solver_time)))


def _reraise_interrupt(exc: Exception) -> None:
    """CasADi turns a Ctrl-C inside a call it makes back into Python (a compile during a build, a
    callback) into a RuntimeError naming KeyboardInterrupt: that is an interruption, not a failure."""
    if "KeyboardInterrupt" in f"{type(exc).__name__}: {exc}":
        raise KeyboardInterrupt from None


def _load() -> list[float] | None:
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


def time_problem(spec: dict[str, Any]) -> dict[str, Any]:
    """Grid worker: the timing protocol (module docstring) on the problem of ``spec``; errors
    of the run itself are returned as a record with status "error" and the traceback."""
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t_start = time.perf_counter()
    record: dict[str, Any] = {"spec": dict(spec), "started_utc": started, "worker": f"{socket.gethostname()}:{os.getpid()}",
                              "load_start": _load()}
    try:
        record.update(_time_problem(spec))
        record["status"] = "ok"
    except Exception as exc:  # noqa: BLE001 — stored as data; the benchmark reports it
        record.update(status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=8))
    record["load_end"] = _load()
    record["elapsed_s"] = time.perf_counter() - t_start
    return to_jsonable(record)


def _time_problem(spec: dict[str, Any]) -> dict[str, Any]:
    definition, scen, problem = resolve_problem(spec)
    horizon = isinstance(problem, HorizonProblem)
    jit = spec.get("jit")
    runners, skipped = [], []
    skip = spec.get("skip") or {}
    for m in benchmark_methods(definition, spec.get("methods")):
        if m.name in skip:
            skipped.append({"method": m.name, "reason": f"not run on this problem: {skip[m.name]}", "skipped": True})
            continue
        ok, why = FORMULATIONS.get(m.formulation).applies_to(problem)
        if not ok:
            skipped.append({"method": m.name, "reason": why})
            continue
        try:
            t0 = time.perf_counter()
            nlp = build_nlp(problem, m.formulation, **m.formulation_options)
            ok, why = SOLVERS.get(m.solver).applies_to(nlp)
            if not ok:
                skipped.append({"method": m.name, "reason": why})
                continue
            opts, cls = dict(m.solver_options), SOLVERS.get(m.solver)
            if jit is not None and "jit" in cls.options:  # on for all, but where the solver says its build explodes
                opts["jit"] = bool(jit) and (cls.jit_max_horizon is None or not horizon
                                             or problem.horizon <= cls.jit_max_horizon)
            run = prepared(nlp, m.solver, **opts)
            build = time.perf_counter() - t0
        except Exception as exc:  # noqa: BLE001 — a method that cannot be built fails this problem
            _reraise_interrupt(exc)
            skipped.append({"method": m.name, "reason": f"building it raised {type(exc).__name__}: {exc}"[:300],
                            "error": True})
            continue
        runners.append({"name": m.name, "nlp": nlp, "run": run, "build_s": build,
                        "config": m.config() | {"formulation_label": nlp.label(),
                                                "effective_solver_options": {**SOLVERS.get(m.solver).options, **opts}}})
    steps, limit = int(spec["steps"]), float(spec.get("limit_s", 10.0))
    t_gen = time.perf_counter()
    ps = replay_instances(problem, scen, steps) if horizon else [problem.parameter_values()] * steps
    generation = time.perf_counter() - t_gen
    solves: list[tuple] = []
    for r in runners:  # 1. warm-up: recorded as such, never in a row
        for _ in range(int(spec.get("warmup", 1))):
            _pass(r, ps[:1], horizon, "warmup", -1, solves, limit)
    noise = next((r for r in runners if r["name"] == NOISE_METHOD), runners[0] if runners else None)
    if noise is not None:  # 2. the noise method at the start
        _pass(noise, ps, horizon, "noise-start", -1, solves, limit)
    for rnd in range(int(spec["rounds"])):  # 3. the timed rounds, the order rotated
        k = rnd % len(runners) if runners else 0
        for r in runners[k:] + runners[:k]:
            _pass(r, ps, horizon, "timed", rnd, solves, limit)
    if noise is not None:  # 4. the same pass at the end
        _pass(noise, ps, horizon, "noise-end", -1, solves, limit)
    columns = {c: [s[i] for s in solves] for i, c in enumerate(RECORD_COLUMNS)}
    return {
        "problem": definition.name, "scenario": scen.name, "kind": "horizon" if horizon else "static",
        "system": problem.model.name if horizon else problem.name,
        "constrained": bool(problem.has_constraints) if horizon else problem.n_constraints > 0,
        "horizon": problem.horizon if horizon else None, "steps": steps,
        "instance_generation": (f"{scen.reference_method.name}, hypothetical-model mode, {generation:.2f} s" if horizon
                                else f"{steps} repeated solves from the start point"),
        "problem_setup": describe_problem(problem),
        "methods": [{"method": r["name"], "build_s": r["build_s"], "errors": r.get("errors", [])[:3],
                     "time_limit_hit": bool(r.get("stopped")), **r["config"]} for r in runners],
        "not_applicable": skipped, "noise_method": noise["name"] if noise else None,
        "order": [r["name"] for r in runners], "records": columns, "machine": machine_info(),
    }
