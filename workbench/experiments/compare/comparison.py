"""Head-to-head runs of formulations × solvers on one scenario.

Fairness rules (stated in every report):

* **Same problems.** For a horizon problem the sequence of receding-horizon instances
  (initial state x(1) and reference window) is generated once, by the scenario's reference
  method in hypothetical-model mode (the next x(1) is the optimised x(2), §3.3), and replayed
  to every method. A static problem is solved ``repeats`` times from its start point.
* **Same warm start.** Each method starts step k from the shift of *its own* step-(k−1)
  controls, mapped to its decision vector by ``NLP.guess_from_controls`` (states by roll-out).
* **Same clock.** Build time (symbolic derivation, nlpsol creation, JIT) is measured apart and
  never counted in a solve; ``wall_time`` is the end-to-end solve call, ``solver_time`` the
  solver's own figure where it reports one. All methods run in one process, each over the
  whole replayed sequence in turn. (Interleaving the methods step by step was measured to
  slow a 50 µs solver 2–3× — caches evicted by the previous method's solve — which is an
  artefact of the harness, not a property of the method.)
* **Same yardstick.** Violation is the true max |defect| of the underlying problem; the cost
  gap of a method at a step is (J − J_best)/max(|J_best|, 1), with J_best the lowest cost among
  methods whose violation is within ``feasibility_tol`` at that step.
"""
from __future__ import annotations

import itertools
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.experiments.problems import Method, ProblemDefinition, Scenario
from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.io import atomic_write_json, atomic_write_text
from workbench.core.solvers import SOLVERS, prepared
from workbench.export import c_timing as time_in_c, exportable
from workbench.experiments.result import Result
from workbench.experiments.compare.verdict import comparison_verdict
from workbench.report.comparison_text import (C_KEYS, MethodRow, comparison_text, not_applicable_lines,
                                              ranking_table, tolerance_lines, verdict_line)
from workbench.loop.warmstart import shift as _shift  # the receding horizon's warm start, written once

__all__ = ["Comparison", "MethodRow", "Runner", "compare", "default_methods", "select_methods", "replay_instances"]

FEASIBILITY_TOL = 1e-6


@dataclass
class Comparison(Result):
    """What :func:`workbench.compare` returns: per-step ``records``, one
    :class:`~workbench.report.comparison_text.MethodRow` per method (``rows``), the pairs
    ``applies_to`` ruled out (``skipped``: ``{"method", "reason"}``, the JSON's "not_applicable"),
    the ``trajectories`` of every method, the full ``config``, and ``summary`` — exactly the JSON
    of ``workbench compare --json``. ``save(folder)`` writes the report folder (report.md,
    report.html with the figures, records.csv, summary.json, config.json). Its text comes from
    :mod:`workbench.report.comparison_text`, as the report's does."""

    records: pd.DataFrame = field(default_factory=pd.DataFrame)
    rows: list[MethodRow] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)
    trajectories: pd.DataFrame = field(default_factory=pd.DataFrame)

    @classmethod
    def of(cls, config: dict[str, Any], records: pd.DataFrame, rows: Sequence[MethodRow],
           skipped: list[dict[str, str]], trajectories: pd.DataFrame) -> "Comparison":
        rows = list(rows)
        bad = [r for r in rows if not isinstance(r, MethodRow)]
        if bad:
            raise TypeError(f"rows: expected MethodRow objects (MethodRow.from_dict reads a dict), got "
                            f"{type(bad[0]).__name__}")
        comp = cls("comparison", {}, config, records=records, rows=rows, skipped=skipped, trajectories=trajectories)
        comp.summary = comp.to_json()
        return comp

    def table(self) -> str:
        """Plain-text table of the per-method rows, with each method's tolerances."""
        return "\n".join(ranking_table(self.rows) + not_applicable_lines(self.skipped) + [""]
                         + tolerance_lines(self.config))

    def to_json(self) -> dict[str, Any]:
        """The machine-readable summary of ``--json``: problem, scenario, steps, one
        :meth:`~workbench.report.comparison_text.MethodRow.result` per method ("results"),
        "not_applicable", feasibility_tol and, for a horizon problem or any result, the verdict."""
        results = [r.result() for r in self.rows]
        out = {"problem": self.config["problem"], "scenario": self.config["scenario"], "steps": self.config["steps"],
               "results": results, "not_applicable": self.skipped,
               "feasibility_tol": self.config["feasibility_tol"]}
        if self.config.get("problem_kind") == "horizon" or results:
            out["verdict"] = comparison_verdict(results, self.config["feasibility_tol"])
        return out

    def verdict_line(self) -> str:
        """One line: the fastest converged method, its speed-up over constrained/IPOPT, its cost
        gap, and the methods that failed."""
        return verdict_line(self.summary.get("verdict"), self.rows)

    def _write(self, folder: Path) -> None:
        atomic_write_json(folder / "config.json", {"kind": "comparison", **self.config})
        atomic_write_text(folder / "records.csv", self.records.to_csv(index=False))
        if not self.trajectories.empty:
            atomic_write_text(folder / "trajectories.csv", self.trajectories.to_csv(index=False))
        atomic_write_json(folder / "summary.json", self.summary | {"summary": [r.as_dict() for r in self.rows]})

    def text(self) -> str:
        return comparison_text(self.config, self.rows, self.skipped, self.summary.get("verdict"))


@dataclass
class Runner:
    """One method ready to solve: its Method, NLP and prepared solve, the build time (symbolic
    derivation, solver creation, compilation), its last controls U (the next warm start) and, for
    a comparison timed in C, its ((p, w0), result) solves."""

    method: Method
    nlp: Any
    run: Callable[[np.ndarray, np.ndarray], Any]
    build_time: float
    U: np.ndarray | None = None
    solves: list = field(default_factory=list)


def default_methods() -> list[Method]:
    """Every registered formulation × solver pair with default options; peers (solvers with
    ``peer = True``, e.g. do-mpc: their own transcription of the problem) only where a problem
    lists them."""
    return [Method(f, s) for f, s in itertools.product(FORMULATIONS.names(), SOLVERS.names())
            if not getattr(SOLVERS.get(s), "peer", False)]


def select_methods(methods: Sequence[Method], names: Sequence[str] | None) -> list[Method]:
    """Subset by name: exact label, or 'formulation/solver', or a bare formulation or solver name."""
    if not names:
        return list(methods)
    out = []
    for name in names:
        hits = [m for m in methods if name in (m.name, f"{m.formulation}/{m.solver}", m.formulation, m.solver)]
        if not hits:
            raise ValueError(f"methods: {name!r} matches none of: {', '.join(m.name for m in methods)}")
        out.extend(h for h in hits if h not in out)
    return out


def build_scenario(definition: ProblemDefinition, scen: Scenario):
    """The scenario's problem, or a ValueError naming the scenario when building fails or gives
    something that is not a StaticProblem or HorizonProblem."""
    try:
        problem = scen.build()
    except ValueError:
        raise
    except Exception as exc:
        raise ValueError(f"scenario {scen.name!r} of problem {definition.name!r}: building it raised "
                         f"{type(exc).__name__}: {exc}") from None
    if not isinstance(problem, (StaticProblem, HorizonProblem)):
        raise ValueError(f"scenario {scen.name!r} of problem {definition.name!r}: build() returned a "
                         f"{type(problem).__name__}, expected a StaticProblem or a HorizonProblem")
    return problem


def replay_instances(problem: HorizonProblem, scenario: Scenario, steps: int) -> list[np.ndarray]:
    """The NLP parameter vectors of ``steps`` RHC instances, generated once (hypothetical-model
    mode with the scenario's reference method) and replayed to every method."""
    m = scenario.reference_method
    nlp = build_nlp(problem, m.formulation, **m.formulation_options)
    run = prepared(nlp, m.solver, **m.solver_options)
    x1 = problem.start_state(scenario.t0)
    ps, U, u_applied = [], None, None
    for k in range(steps):
        t = scenario.t0 + k * problem.dt
        # u(0) of a problem with control rates: previous_control first, then the control the replay applied
        p = problem.pack(x1, problem.reference_window(None, t),
                         previous_control=u_applied if problem.has_control_rates else None)
        ps.append(p)
        w0 = nlp.default_guess(p) if U is None else nlp.guess_from_controls(_shift(U), p)
        res = run(w0, p)
        if not res.finite:
            raise RuntimeError(f"reference method {m.name} produced non-finite values at step {k}: {res.message}")
        U, u_applied = res.u, res.u[:, 0].copy()
        x1 = np.concatenate([res.q[:, 1], res.qd[:, 1]]) if problem.order == 2 else res.q[:, 1].copy()
    return ps


def compare(definition: ProblemDefinition, scenario: str | None = None, methods: Sequence[str] | None = None,
            steps: int | None = None, repeats: int = 20, feasibility_tol: float = FEASIBILITY_TOL,
            progress: bool = True, jit: bool | None = None, c_timing: bool = False) -> Comparison:
    """Run every applicable method of ``definition`` on one scenario, interleaved step by step.

    ``jit`` (True/False) sets JIT compilation for *every* method whose solver offers it, so no
    method is compared compiled against another interpreted; None keeps the methods' own options.
    ``c_timing``: also export every exportable method of a horizon problem as standalone C
    (:mod:`workbench.export`), run it on the same instances and warm starts and add its time per
    solve measured in C (``c_time_median_s``, ``c_time_p95_s``, ``c_max_control_difference``; None
    for the other methods) to the rows — without it the rows are unchanged.
    """
    scen = definition.scenario(scenario)
    problem = build_scenario(definition, scen)
    candidates = select_methods(definition.methods or default_methods(), methods)
    if steps is not None and (int(steps) != steps or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    horizon = isinstance(problem, HorizonProblem)
    n_steps = int(steps or (scen.steps if horizon else repeats))

    runners, skipped = [], []
    listed = {m.formulation for m in candidates}
    for name in FORMULATIONS.names():  # a formulation the problem rules out is named, with the reason
        ok, why = FORMULATIONS.get(name).applies_to(problem)
        if name not in listed and not ok and not methods:
            skipped.append({"method": f"{name}/*", "reason": why})
    for m in candidates:
        ok, why = FORMULATIONS.get(m.formulation).applies_to(problem)
        if not ok:
            skipped.append({"method": m.name, "reason": why})
            continue
        t0 = time.perf_counter()
        nlp = build_nlp(problem, m.formulation, **m.formulation_options)
        ok, why = SOLVERS.get(m.solver).applies_to(nlp)
        if not ok:
            skipped.append({"method": m.name, "reason": why})
            continue
        if jit is not None and "jit" in SOLVERS.get(m.solver).options:
            m = Method(m.formulation, m.solver, m.formulation_options, {**m.solver_options, "jit": bool(jit)}, m.label)
        run = prepared(nlp, m.solver, **m.solver_options)
        runners.append(Runner(m, nlp, run, time.perf_counter() - t0))

    t_gen = time.perf_counter()
    ps = replay_instances(problem, scen, n_steps) if horizon else [problem.parameter_values()] * n_steps
    gen_time = time.perf_counter() - t_gen

    rows, traj = [], []
    bar = tqdm(total=n_steps * len(runners), desc=f"compare {definition.name}", disable=not progress, unit="solve")
    for r in runners:
        for k, p in enumerate(ps):
            nlp = r.nlp
            if horizon and r.U is not None and np.all(np.isfinite(r.U)):
                w0 = nlp.guess_from_controls(_shift(r.U), p)
            else:
                w0 = nlp.default_guess(p)
            res = r.run(w0, p)
            if c_timing:
                r.solves.append(((p, w0), res))
            if horizon:
                r.U = res.u
                traj.append({"method": r.method.name, "step": k, "t": scen.t0 + (k + 1) * problem.dt,
                             **{f"q{j + 1}": float(res.q[j, 1]) for j in range(problem.model.nq)}})
            rows.append({"method": r.method.name, "step": k, "success": res.success, "status": res.status,
                         "max_abs_control": float(np.max(np.abs(res.u))) if res.u is not None else float("nan"),
                         "cost": res.cost, "max_violation": res.max_violation, "iterations": res.iterations,
                         "wall_time_s": res.wall_time, "solver_time_s": res.solver_time})
            bar.update()
    bar.close()
    records = pd.DataFrame(rows)
    if horizon and traj:
        ref = [{"method": "reference q^N", "step": k, "t": scen.t0 + (k + 1) * problem.dt,
                **{f"q{j + 1}": float(v) for j, v in enumerate(problem.reference(scen.t0 + (k + 1) * problem.dt))}}
               for k in range(n_steps)]
        trajectories = pd.DataFrame(ref + traj)
    else:
        trajectories = pd.DataFrame()
    records = add_cost_gaps(records, feasibility_tol)
    summary = summarise(records, runners)
    if c_timing:
        add_c_times(summary, runners, definition.name, scen.name, horizon)
    config = {
        "problem": definition.name, "scenario": scen.name, "scenario_description": scen.description,
        "scenario_notes": scen.notes,
        "problem_kind": "horizon" if horizon else "static", "steps": n_steps, "feasibility_tol": feasibility_tol,
        "jit": jit,
        "instance_generation": (f"{scen.reference_method.name}, hypothetical-model mode, {gen_time:.2f} s" if horizon
                                else f"{n_steps} repeated solves from the start point"),
        "problem_setup": describe_problem(problem),
        "methods": [r.method.config() | {"effective_solver_options": _solver_opts(r)} for r in runners],
        "not_applicable": skipped,
        "machine": machine_info(),
    }
    if c_timing:
        config["c_timing"] = True
    return Comparison.of(config, records, summary, skipped, trajectories)


def add_c_times(rows: list[MethodRow], runners: Sequence[Runner], problem: str, scenario: str, horizon: bool) -> None:
    """The C time per solve of every exportable method (its solves exported, built and run on the
    same instances and warm starts) into each row's ``c_timing``; None values for the others."""
    for row, r in zip(rows, runners):
        row.c_timing = dict.fromkeys(C_KEYS)
        m = r.method
        if not horizon or not exportable(m.solver)[0] or not r.solves:
            continue
        instances, results = zip(*r.solves)
        res = time_in_c(r.nlp, m.solver, dict(m.solver_options), list(instances), list(results), method=m.name,
                       problem=problem, scenario=scenario)
        row.c_timing = {"c_time_median_s": res.c_time_median_s, "c_time_p95_s": res.c_time_p95_s,
                        "c_max_control_difference": res.max_control_difference}


def _solver_opts(runner: Runner) -> dict:
    cls = SOLVERS.get(runner.method.solver)
    return {**cls.options, **runner.method.solver_options}


def add_cost_gaps(records: pd.DataFrame, tol: float) -> pd.DataFrame:
    records = records.copy()
    feasible = (records["max_violation"] <= tol) & np.isfinite(records["cost"])
    best = records[feasible].groupby("step")["cost"].min()
    jb = records["step"].map(best)
    records["cost_gap"] = (records["cost"] - jb) / np.maximum(np.abs(jb), 1.0)
    return records


def summarise(records: pd.DataFrame, runners: Sequence[Runner]) -> list[MethodRow]:
    """One row per runner from its per-step records (with their cost gaps)."""
    out = []
    for r in runners:
        m = r.method
        d = records[records["method"] == m.name]
        gaps = d["cost_gap"].notna().any()
        out.append(MethodRow(
            method=m.name, formulation=r.nlp.label(), solver=m.solver,
            success_rate=float(d["success"].mean()),
            solve_time_median_s=float(d["wall_time_s"].median()),
            solve_time_p95_s=float(d["wall_time_s"].quantile(0.95)),
            solve_time_min_s=float(d["wall_time_s"].min()),
            solver_time_median_s=float(d["solver_time_s"].median()),
            iterations_median=float(d["iterations"].median()),
            cost_median=float(d["cost"].median()),
            cost_gap_median=float(d["cost_gap"].median()) if gaps else float("nan"),
            cost_gap_max=float(d["cost_gap"].max()) if gaps else float("nan"),
            max_violation=float(d["max_violation"].max()),
            build_time_s=float(r.build_time),
            max_abs_control_median=float(d["max_abs_control"].median()),
        ))
    return out


def describe_problem(problem) -> dict[str, Any]:
    if isinstance(problem, StaticProblem):
        return {"type": "StaticProblem", "name": problem.name, "variables": list(problem.variables),
                "constraints": problem.n_constraints, "parameters": problem.parameters, "x0": problem.x0.tolist(),
                "description": problem.description}
    m = problem.model
    return {"type": "HorizonProblem", "name": problem.name, "model": m.name, "variant": problem.variant,
            "parameters": m.parameter_dict(problem.variant), "horizon": problem.horizon, "dt": problem.dt,
            "controls_per_horizon": problem.n_controls, "control_points": problem.control_points,
            "control_bounds": None if not problem.has_bounds else [problem.lbu.tolist(), problem.ubu.tolist()]}


def machine_info() -> dict[str, Any]:
    import os
    import osqp
    import scipy
    return {"python": platform.python_version(), "platform": platform.platform(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "casadi": ca.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "osqp": getattr(osqp, "__version__", "?"), "pandas": pd.__version__,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}

