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
from typing import Any, Sequence

import casadi as ca
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.experiments.problems import Method, ProblemDefinition, Scenario
from workbench.core.formulations import FORMULATIONS, build_nlp
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core.io import atomic_write_json, atomic_write_text
from workbench.core.solvers import SOLVERS, prepared
from workbench.experiments.result import Result
from workbench.experiments.compare.verdict import comparison_verdict
from workbench.report.document import duration, speed_ratio
from workbench.loop.warmstart import shift as _shift  # the receding horizon's warm start, written once

__all__ = ["Comparison", "compare", "default_methods", "select_methods", "replay_instances"]

FEASIBILITY_TOL = 1e-6


@dataclass
class Comparison(Result):
    """What :func:`workbench.compare` returns: per-step ``records``, one row per method
    (``rows``), the ``trajectories`` of every method, the full ``config``, and ``summary`` —
    exactly the JSON of ``workbench compare --json``. ``save(folder)`` writes the report folder
    (report.md, report.html with the figures, records.csv, summary.json, config.json)."""

    records: pd.DataFrame = field(default_factory=pd.DataFrame)
    rows: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[dict[str, str]] = field(default_factory=list)
    trajectories: pd.DataFrame = field(default_factory=pd.DataFrame)

    @classmethod
    def of(cls, config: dict[str, Any], records: pd.DataFrame, rows: list[dict[str, Any]],
           skipped: list[dict[str, str]], trajectories: pd.DataFrame) -> "Comparison":
        comp = cls("comparison", {}, config, records=records, rows=rows, skipped=skipped, trajectories=trajectories)
        comp.summary = comp.to_json()
        return comp

    def table(self) -> str:
        """Plain-text table of the per-method rows, with each method's tolerances."""
        lines = self.table_rows() + ["", f"tolerances (feasible: max violation <= {self.config['feasibility_tol']:g}):"]
        for m in self.config["methods"]:
            tol = {k: v for k, v in m["effective_solver_options"].items()
                   if any(t in k for t in ("tol", "eps", "max_iter")) and isinstance(v, (int, float))}
            lines.append(f"  {m['name']}: " + ", ".join(f"{k}={v:g}" for k, v in tol.items()))
        return "\n".join(lines)

    def table_rows(self) -> list[str]:
        """The ranking table (what ``workbench compare`` prints), one line per method."""
        cols = [("method", "{}", 46), ("success", "{:.0%}", 8), ("t_med [µs]", "{:.1f}", 11), ("t_p95 [µs]", "{:.1f}", 11),
                ("iter", "{:.0f}", 6), ("cost_med", "{:.4g}", 11), ("gap_med", "{:.2g}", 9), ("max_viol", "{:.2g}", 9)]
        head = " ".join(f"{c[0]:>{c[2]}}" if i else f"{c[0]:<{c[2]}}" for i, c in enumerate(cols))
        lines = [head, "-" * len(head)]
        for s in self.rows:
            vals = [s["method"], s["success_rate"], s["solve_time_median_s"] * 1e6, s["solve_time_p95_s"] * 1e6,
                    s["iterations_median"], s["cost_median"], s["cost_gap_median"], s["max_violation"]]
            cells = []
            for i, ((_, fmt, w), v) in enumerate(zip(cols, vals)):
                txt = "nan" if v is None or (isinstance(v, float) and not np.isfinite(v)) else fmt.format(v)
                cells.append(f"{txt:<{w}}" if i == 0 else f"{txt:>{w}}")
            lines.append(" ".join(cells))
        return lines + self.not_applicable_lines()

    def not_applicable_lines(self) -> list[str]:
        """The pairs ``applies_to`` ruled out, one line per reason (a user's problem without a
        method list tries every pair, and most are ruled out for one of a few reasons)."""
        by_reason: dict[str, list[str]] = {}
        for sk in self.skipped:
            by_reason.setdefault(sk["reason"], []).append(sk["method"])
        if not by_reason:
            return []
        lines = [f"not applicable ({len(self.skipped)} {'pair' if len(self.skipped) == 1 else 'pairs'}):"]
        for reason, methods in by_reason.items():
            lines.append(f"  {', '.join(methods)} — {reason}")
        return lines

    def to_json(self) -> dict[str, Any]:
        """The machine-readable summary of ``--json`` (keys fixed by the core issue)."""
        keys = ["formulation", "solver", "success_rate", "solve_time_median_s", "solve_time_p95_s",
                "iterations_median", "cost_median", "cost_gap_median", "max_violation"]
        results = [{**{k: s[k] for k in keys}, "method": s["method"], "solver_time_median_s": s["solver_time_median_s"],
                    "build_time_s": s["build_time_s"]} for s in self.rows]
        out = {"problem": self.config["problem"], "scenario": self.config["scenario"], "steps": self.config["steps"],
               "results": results, "not_applicable": self.skipped,
               "feasibility_tol": self.config["feasibility_tol"]}
        if self.config.get("problem_kind") == "horizon" or results:
            out["verdict"] = comparison_verdict(results, self.config["feasibility_tol"])
        return out

    def verdict_line(self) -> str:
        """One line: the fastest converged method, its speed-up over constrained/IPOPT, its cost
        gap, and the methods that failed."""
        v = self.summary.get("verdict")
        if not v:
            return ""
        if v["fastest"] is None:
            head = "verdict: no method converged on every step"
        else:
            t = {r["method"]: r["solve_time_median_s"] for r in self.rows}
            ref = t.get("constrained/ipopt")
            if not ref:
                ratio = "constrained/ipopt did not run"
            elif v["ratio_vs_constrained_ipopt"] is None:  # a speed-up over a failed reference means nothing
                ratio = "constrained/ipopt did not converge: no speed-up stated"
            else:
                ratio = speed_ratio(t[v["fastest"]], ref)
                if ratio not in ("as fast", "n/a"):
                    ratio = f"{ratio} than constrained/ipopt"
            gap = "n/a" if v["cost_gap"] is None else f"{v['cost_gap']:.1e}"
            head = (f"verdict: fastest converged method {v['fastest']} ({duration(t[v['fastest']])} per solve, "
                    f"{ratio}, cost gap {gap})")
        failed = f"; failed: {', '.join(v['failed'])}" if v["failed"] else "; every method converged"
        return head + failed

    def _write(self, folder: Path) -> None:
        atomic_write_json(folder / "config.json", {"kind": "comparison", **self.config})
        atomic_write_text(folder / "records.csv", self.records.to_csv(index=False))
        if not self.trajectories.empty:
            atomic_write_text(folder / "trajectories.csv", self.trajectories.to_csv(index=False))
        atomic_write_json(folder / "summary.json", self.summary | {"summary": self.rows})

    def text(self) -> str:
        head = (f"{self.config['problem']} / {self.config['scenario']}: {self.config['steps']} steps, JIT "
                f"{'on' if self.config.get('jit') else 'off'} for every method")
        lines = [head, "", *self.table_rows()]
        verdict = self.verdict_line()
        return "\n".join(lines + ([verdict] if verdict else []))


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
            progress: bool = True, jit: bool | None = None) -> Comparison:
    """Run every applicable method of ``definition`` on one scenario, interleaved step by step.

    ``jit`` (True/False) sets JIT compilation for *every* method whose solver offers it, so no
    method is compared compiled against another interpreted; None keeps the methods' own options.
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
        runners.append({"method": m, "nlp": nlp, "run": run, "build_time": time.perf_counter() - t0, "U": None})

    t_gen = time.perf_counter()
    ps = replay_instances(problem, scen, n_steps) if horizon else [problem.parameter_values()] * n_steps
    gen_time = time.perf_counter() - t_gen

    rows, traj = [], []
    bar = tqdm(total=n_steps * len(runners), desc=f"compare {definition.name}", disable=not progress, unit="solve")
    for r in runners:
        for k, p in enumerate(ps):
            nlp = r["nlp"]
            if horizon and r["U"] is not None and np.all(np.isfinite(r["U"])):
                w0 = nlp.guess_from_controls(_shift(r["U"]), p)
            else:
                w0 = nlp.default_guess(p)
            res = r["run"](w0, p)
            if horizon:
                r["U"] = res.u
                traj.append({"method": r["method"].name, "step": k, "t": scen.t0 + (k + 1) * problem.dt,
                             **{f"q{j + 1}": float(res.q[j, 1]) for j in range(problem.model.nq)}})
            rows.append({"method": r["method"].name, "step": k, "success": res.success, "status": res.status,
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
    config = {
        "problem": definition.name, "scenario": scen.name, "scenario_description": scen.description,
        "scenario_notes": scen.notes,
        "problem_kind": "horizon" if horizon else "static", "steps": n_steps, "feasibility_tol": feasibility_tol,
        "jit": jit,
        "instance_generation": (f"{scen.reference_method.name}, hypothetical-model mode, {gen_time:.2f} s" if horizon
                                else f"{n_steps} repeated solves from the start point"),
        "problem_setup": describe_problem(problem),
        "methods": [r["method"].config() | {"effective_solver_options": _solver_opts(r)} for r in runners],
        "not_applicable": skipped,
        "machine": machine_info(),
    }
    return Comparison.of(config, records, summary, skipped, trajectories)


def _solver_opts(runner) -> dict:
    cls = SOLVERS.get(runner["method"].solver)
    return {**cls.options, **runner["method"].solver_options}


def add_cost_gaps(records: pd.DataFrame, tol: float) -> pd.DataFrame:
    records = records.copy()
    feasible = (records["max_violation"] <= tol) & np.isfinite(records["cost"])
    best = records[feasible].groupby("step")["cost"].min()
    jb = records["step"].map(best)
    records["cost_gap"] = (records["cost"] - jb) / np.maximum(np.abs(jb), 1.0)
    return records


def summarise(records: pd.DataFrame, runners: list[dict]) -> list[dict[str, Any]]:
    out = []
    for r in runners:
        m = r["method"]
        d = records[records["method"] == m.name]
        out.append({
            "method": m.name, "formulation": r["nlp"].label(), "solver": m.solver,
            "success_rate": float(d["success"].mean()),
            "solve_time_median_s": float(d["wall_time_s"].median()),
            "solve_time_p95_s": float(d["wall_time_s"].quantile(0.95)),
            "solve_time_min_s": float(d["wall_time_s"].min()),
            "solver_time_median_s": float(d["solver_time_s"].median()),
            "iterations_median": float(d["iterations"].median()),
            "cost_median": float(d["cost"].median()),
            "cost_gap_median": float(d["cost_gap"].median()) if d["cost_gap"].notna().any() else float("nan"),
            "cost_gap_max": float(d["cost_gap"].max()) if d["cost_gap"].notna().any() else float("nan"),
            "max_violation": float(d["max_violation"].max()),
            "build_time_s": float(r["build_time"]),
            "max_abs_control_median": float(d["max_abs_control"].median()),
        })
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

