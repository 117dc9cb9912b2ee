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
* **Same yardstick.** Violation is the true max |defect| of the underlying problem (bounds, path
  and terminal constraints included, in the user's units); the cost gap of a method at a step is
  (J − J_ref)/max(|J_ref|, 1), with J_ref the lowest cost among the methods that succeeded at
  that step with a violation ≤ 1e-9 (else the lowest successful cost, and the row says so:
  :mod:`workbench.experiments.compare.records`).
* **Same build rules.** ``jit`` True/False compiles every method or none; ``"auto"`` (the
  default of :func:`workbench.compare`) compiles a method only where its solves pay for the
  compile time (:mod:`workbench.experiments.compare.builds`); a build never counts in a solve.
"""
from __future__ import annotations

import itertools
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import casadi as ca
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.experiments.problems import Method, ProblemDefinition, Scenario
from workbench.core.compile import cache_location
from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.io import atomic_write_json, atomic_write_text, atomic_write_with
from workbench.core.solvers import SOLVERS, prepared
from workbench.experiments.compare.builds import Runner, build_runners, check_jit
from workbench.experiments.compare.records import (add_cost_gaps, json_records, solutions_dataset, step_record,
                                                   summarise)
from workbench.export import c_timing as time_in_c, exportable
from workbench.experiments.budget import check_resources, estimate_compare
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
    the ``trajectories`` of every method, every returned solution (``solutions``: an
    ``xarray.Dataset`` with ``x`` (method, step, stage, state), ``u`` (method, step, stage,
    control) and per (method, step) ``cost``, ``violation``, ``success``, ``iterations``,
    ``status``, ``solve_time_s``; :func:`~workbench.experiments.compare.records.solutions_dataset`
    says which grid point each stage is), the full ``config``, and ``summary`` — exactly the JSON
    of ``workbench compare --json``, the per-step records included ("records": one list per
    method). ``save(folder)`` writes the report folder (report.md, report.html with the figures,
    records.csv, solutions.nc, summary.json, config.json). Its text comes from
    :mod:`workbench.report.comparison_text`, as the report's does."""

    records: pd.DataFrame = field(default_factory=pd.DataFrame)
    rows: list[MethodRow] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)
    trajectories: pd.DataFrame = field(default_factory=pd.DataFrame)
    solutions: Any = None

    @classmethod
    def of(cls, config: dict[str, Any], records: pd.DataFrame, rows: Sequence[MethodRow],
           skipped: list[dict[str, str]], trajectories: pd.DataFrame, solutions: Any = None) -> "Comparison":
        rows = list(rows)
        bad = [r for r in rows if not isinstance(r, MethodRow)]
        if bad:
            raise TypeError(f"rows: expected MethodRow objects (MethodRow.from_dict reads a dict), got "
                            f"{type(bad[0]).__name__}")
        comp = cls("comparison", {}, config, ("comparison",), records=records, rows=rows, skipped=skipped,
                   trajectories=trajectories, solutions=solutions)
        comp.summary = comp.to_json()
        return comp

    def table(self) -> str:
        """Plain-text table of the per-method rows, with each method's tolerances."""
        return "\n".join(ranking_table(self.rows) + not_applicable_lines(self.skipped) + [""]
                         + tolerance_lines(self.config))

    def to_json(self) -> dict[str, Any]:
        """The machine-readable summary of ``--json``: problem, scenario, steps, one
        :meth:`~workbench.report.comparison_text.MethodRow.result` per method ("results"),
        "not_applicable", feasibility_tol, the per-step records ("records": method → one
        {step, success, status, cost, violation, iterations, solve_time_s, cost_gap} per step, a
        cost that is not a finite number as null) and, for a horizon problem or any result, the
        verdict."""
        results = [r.result() for r in self.rows]
        out = {"problem": self.config["problem"], "scenario": self.config["scenario"], "steps": self.config["steps"],
               "results": results, "not_applicable": self.skipped,
               "feasibility_tol": self.config["feasibility_tol"],
               "records": json_records(self.records) if not self.records.empty else {}}
        if self.config.get("problem_kind") == "horizon" or results:
            out["verdict"] = comparison_verdict(results, self.config["feasibility_tol"])
        return out

    def verdict_line(self) -> str:
        """One line: the fastest converged method, its speed-up over constrained/IPOPT, its cost
        gap, and the methods that failed."""
        return verdict_line(self.summary.get("verdict"), self.rows)

    def data(self) -> Any:
        """What its figures (the set ``comparison``) draw from: the records and the trajectories."""
        from workbench.report.figures.data import ResultData
        return ResultData(self.summary, {"kind": self.kind, **self.config}, {},
                          {"records.csv": self.records, "trajectories.csv": self.trajectories})

    def _write(self, folder: Path) -> None:
        atomic_write_json(folder / "config.json", {"kind": "comparison", **self.config})
        atomic_write_text(folder / "records.csv", self.records.to_csv(index=False))
        if not self.trajectories.empty:
            atomic_write_text(folder / "trajectories.csv", self.trajectories.to_csv(index=False))
        if self.solutions is not None:
            atomic_write_with(folder / "solutions.nc", self.solutions.to_netcdf)
        atomic_write_json(folder / "summary.json", self.summary | {"summary": [r.as_dict() for r in self.rows]})

    def text(self) -> str:
        return comparison_text(self.config, self.rows, self.skipped, self.summary.get("verdict"))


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
            progress: bool = True, jit: "bool | str | None" = None, c_timing: bool = False,
            cache_dir: "str | Path | None" = None, force: bool = False) -> Comparison:
    """Run every applicable method of ``definition`` on one scenario, each over the replayed steps.

    ``jit``: True/False compiles *every* method whose solver offers it, or none, so no method is
    compared compiled against another interpreted; ``"auto"`` compiles a method only where its
    solves pay for the compile time (:mod:`workbench.experiments.compare.builds`); None keeps the
    methods' own options. ``cache_dir``: the compile cache to use (default: where
    :func:`workbench.core.compile.cache_dir` says; the comparison's config records it).
    ``c_timing``: also export every exportable method of a horizon problem as standalone C
    (:mod:`workbench.export`), run it on the same instances and warm starts and add its time per
    solve measured in C (``c_time_median_s``, ``c_time_p95_s``, ``c_max_control_difference``; None
    for the other methods) to the rows — without it the rows are unchanged; under ``jit="auto"`` it
    compiles every method, since the exported C is checked against the compiled solves. ``force``:
    run even where the sizes exceed what the machine holds (:mod:`workbench.experiments.budget`).
    """
    jit = check_jit(jit)
    if c_timing and jit == "auto":  # the solves checked against the exported C are the compiled ones
        jit = True
    scen = definition.scenario(scenario)
    problem = build_scenario(definition, scen)
    candidates = select_methods(definition.methods or default_methods(), methods)
    if steps is not None and (int(steps) != steps or steps < 1):
        raise ValueError(f"steps: must be a positive integer, got {steps!r}")
    horizon = isinstance(problem, HorizonProblem)
    n_steps = int(steps or (scen.steps if horizon else repeats))
    check_resources(estimate_compare(f"compare {definition.name}", n_steps, len(candidates),
                                     problem.horizon if horizon else None,
                                     problem.model.nu if horizon else 1,
                                     problem.n_parameters if horizon else 0), force)

    with cache_location(cache_dir) as cache:
        t_gen = time.perf_counter()
        ps = replay_instances(problem, scen, n_steps) if horizon else [problem.parameter_values()] * n_steps
        gen_time = time.perf_counter() - t_gen
        skipped = []
        listed = {m.formulation for m in candidates}
        for name in FORMULATIONS.names():  # a formulation the problem rules out is named, with the reason
            ok, why = FORMULATIONS.get(name).applies_to(problem)
            if name not in listed and not ok and not methods:
                skipped.append({"method": f"{name}/*", "reason": why})
        runners, ruled_out = build_runners(problem, candidates, ps, jit, progress, definition.name)
        skipped += ruled_out
        rows, traj, results = [], [], []
        bar = tqdm(total=n_steps * len(runners), desc=f"compare {definition.name}", disable=not progress, unit="solve")
        for r in runners:
            results.append([])
            for k, p in enumerate(ps):
                nlp = r.nlp
                if k == 0 and r.first is not None:  # the auto mode's probe: this very solve, kept
                    w0, res = r.first
                else:
                    if horizon and r.U is not None and np.all(np.isfinite(r.U)):
                        w0 = nlp.guess_from_controls(_shift(r.U), p)
                    else:
                        w0 = nlp.default_guess(p)
                    res = r.run(w0, p)
                if c_timing:
                    r.solves.append(((p, w0), res))
                results[-1].append(res)
                if horizon:
                    r.U = res.u
                    traj.append({"method": r.method.name, "step": k, "t": scen.t0 + (k + 1) * problem.dt,
                                 **{f"q{j + 1}": float(res.q[j, 1]) for j in range(problem.model.nq)}})
                rows.append(step_record(r.method.name, k, res))
                bar.update()
        bar.close()
        records = add_cost_gaps(pd.DataFrame(rows))
        summary_rows = summarise(records, runners)
        if c_timing:
            add_c_times(summary_rows, runners, definition.name, scen.name, horizon)
    trajectories = pd.DataFrame()
    if horizon and traj:
        ref = [] if problem.reference is None else [
            {"method": "reference q^N", "step": k, "t": scen.t0 + (k + 1) * problem.dt,
             **{f"q{j + 1}": float(v) for j, v in enumerate(problem.reference(scen.t0 + (k + 1) * problem.dt))}}
            for k in range(n_steps)]
        trajectories = pd.DataFrame(ref + traj)
    config = {
        "problem": definition.name, "scenario": scen.name, "scenario_description": scen.description,
        "scenario_notes": scen.notes,
        "problem_kind": "horizon" if horizon else "static", "steps": n_steps, "feasibility_tol": feasibility_tol,
        "jit": jit, "compile_cache": str(cache),
        "instance_generation": (f"{scen.reference_method.name}, hypothetical-model mode, {gen_time:.2f} s" if horizon
                                else f"{n_steps} repeated solves from the start point"),
        "problem_setup": describe_problem(problem),
        "methods": [r.method.config() | {"effective_solver_options": _solver_opts(r), "jit": r.jit} for r in runners],
        "not_applicable": skipped,
        "machine": machine_info(),
    }
    if c_timing:
        config["c_timing"] = True
    solutions = solutions_dataset(problem, [r.method.name for r in runners], results, records,
                                  {"problem": definition.name, "scenario": scen.name,
                                   "dt": problem.dt if horizon else 0.0, "feasibility_tol": feasibility_tol})
    return Comparison.of(config, records, summary_rows, skipped, trajectories, solutions)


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
    """The options the method's solver ran with (its defaults, those it takes on this NLP, the method's)."""
    solver = getattr(runner.run, "solver", None)
    if solver is not None and hasattr(solver, "opts"):
        return dict(solver.opts)
    cls = SOLVERS.get(runner.method.solver)
    return {**cls.options, **cls.defaults_for(runner.nlp), **runner.method.solver_options}


def describe_problem(problem) -> dict[str, Any]:
    if isinstance(problem, StaticProblem):
        return {"type": "StaticProblem", "name": problem.name, "variables": list(problem.variables),
                "constraints": problem.n_constraints, "parameters": problem.parameters, "x0": problem.x0.tolist(),
                "description": problem.description}
    m = problem.model

    def box(lo, hi, has):
        return [np.where(np.isfinite(lo), lo, None).tolist(), np.where(np.isfinite(hi), hi, None).tolist()] if has else None
    return {"type": "HorizonProblem", "name": problem.name, "model": m.name, "variant": problem.variant,
            "parameters": m.parameter_dict(problem.variant), "horizon": problem.horizon, "dt": problem.dt,
            "controls_per_horizon": problem.n_controls, "control_points": problem.control_points,
            "control_bounds": box(problem.lbu, problem.ubu, problem.has_bounds),
            "state_bounds": box(problem.lbx, problem.ubx, problem.has_state_bounds),
            "control_rate_bounds": box(problem.lbdu, problem.ubdu, problem.has_rate_bounds),
            "terms": [t for t in ("state_cost", "control_cost", "stage_cost", "control_rate_cost", "terminal_cost",
                                  "path_constraints", "terminal_constraints") if getattr(problem, t) is not None],
            "initial_state": None if problem.initial_state is None or callable(problem.initial_state)
            else np.asarray(problem.initial_state).tolist(),
            "previous_control": problem.u_previous.tolist() if problem.has_control_rates else None,
            "state_scale": problem.state_scales.tolist() if problem.is_scaled else None,
            "control_scale": problem.control_scales.tolist() if problem.is_scaled else None}


def machine_info() -> dict[str, Any]:
    import os
    import osqp
    import scipy
    return {"python": platform.python_version(), "platform": platform.platform(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "casadi": ca.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "osqp": getattr(osqp, "__version__", "?"), "pandas": pd.__version__,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}

