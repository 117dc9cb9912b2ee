"""Per-RHC-solve timing of every formulation × solver, side by side in one process.

Not a test. Run:  python benchmarks/rhc_step.py [--steps 200] [--json PATH] [--no-jit]

For Furuta HL = 6 (scenarios "default", C_F = 0, and "penalized", C_F = 1000) and, once
SCARA HL = 12 (its scenarios), this replays the same sequence of
RHC instances to every method with :func:`workbench.compare` (same instances, same
warm start from each method's own shifted solution, build/compile time measured apart, cost gap
against the best feasible cost of the step) and adds the whole-solve compiled solver
"embedded/newton-compiled". JIT is switched on for every method that offers it (IPOPT's and
the Python-loop solvers' CasADi Functions too), so no method is compared compiled against
interpreted; ``--no-jit`` runs all in the virtual machine instead.

Reported per method: median, p95 and max of the solve time over the *warm-started* steps
(k ≥ 1), the cold start (k = 0, default guess) apart, the solver's own time (IPOPT
``t_wall_total``; for newton-compiled the compiled call alone), and the ratio of the median to
constrained + IPOPT's median measured in the same run. A shared, loaded machine inflates the
tails (p95, max) far more than medians: the load average is printed and stored.

JSON (``--json``): {"rows": [{"problem", "scenario", "formulation", "solver", "median_s", "p95_s",
"max_s", "cold_start_s", "solver_time_median_s", "ratio_vs_constrained_ipopt", "cost_gap_median",
"cost_gap_max", "success_rate", "iterations_median", "build_time_s"}], "machine": {...}, "compile": [...]}
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workbench as wb  # noqa: E402
from workbench import Method, load_problem  # noqa: E402

REFERENCE = "constrained/ipopt"
COMPILED = Method("embedded", "newton-compiled")

#: (problem, scenario) pairs benchmarked by default; SCARA
#: (set 1 without and with the Δ_u = 500 force penalty; set 2, HL = 24, only on request with
#: --scenario set2: its exact Hessian takes many minutes to compile).
CASES = [("furuta", "default"), ("furuta", "penalized"), ("scara", "default"), ("scara", "delta-u-500")]


def scenarios_of(problem: str, scenario: str | None) -> list[str]:
    definition = load_problem(problem)
    if scenario is not None:
        return [scenario]
    return list(definition.scenarios)


def bench_case(problem: str, scenario: str, steps: int, jit: bool, methods: list[str] | None,
               extra_solver_options: dict | None = None) -> list[dict]:
    """One compare() run of every method (+ newton-compiled) on one scenario → JSON rows."""
    definition = load_problem(problem)
    base = list(definition.methods or [])
    if not any(m.formulation == "embedded" and m.solver == "newton-compiled" for m in base):
        base.append(dataclasses.replace(COMPILED, solver_options=dict(extra_solver_options or {})))
    if not any(m.name == REFERENCE for m in base):
        base.insert(0, Method("constrained", "ipopt"))
    definition = dataclasses.replace(definition, methods=base)
    comp = wb.compare(definition, scenario=scenario, methods=methods, steps=steps, progress=False, jit=jit)
    rec = comp.records
    rows = []
    by_method = {s.method: s for s in comp.rows}
    warm = {m: rec[(rec["method"] == m) & (rec["step"] >= 1)] for m in by_method}
    ref_median = float(np.median(warm[REFERENCE]["wall_time_s"])) if REFERENCE in warm and len(warm[REFERENCE]) else np.nan
    for name, s in by_method.items():
        d = warm[name] if len(warm[name]) else rec[rec["method"] == name]
        cold = rec[(rec["method"] == name) & (rec["step"] == 0)]["wall_time_s"]
        t = d["wall_time_s"].to_numpy()
        gaps = d["cost_gap"].to_numpy()
        rows.append({
            "problem": problem, "scenario": scenario, "method": name,
            "formulation": s.formulation, "solver": s.solver,
            "median_s": float(np.median(t)), "p95_s": float(np.percentile(t, 95)), "max_s": float(np.max(t)),
            "cold_start_s": float(cold.iloc[0]) if len(cold) else float("nan"),
            "solver_time_median_s": float(np.median(d["solver_time_s"])),
            "ratio_vs_constrained_ipopt": ref_median / float(np.median(t)),
            "cost_gap_median": float(np.nanmedian(gaps)) if np.isfinite(gaps).any() else float("nan"),
            "cost_gap_max": float(np.nanmax(gaps)) if np.isfinite(gaps).any() else float("nan"),
            "success_rate": float(d["success"].mean()), "iterations_median": float(d["iterations"].median()),
            "max_violation": float(d["max_violation"].max()), "build_time_s": s.build_time_s, "jit": jit,
            "steps": int(steps),
        })
    return rows


def print_rows(rows: list[dict]) -> None:
    head = (f"{'method':44s} {'median µs':>10s} {'p95 µs':>9s} {'max µs':>9s} {'cold µs':>9s} {'solver µs':>9s} "
            f"{'× vs IPOPT':>10s} {'gap_med':>8s} {'gap_max':>8s} {'ok':>5s} {'iter':>5s}")
    key = None
    for r in rows:
        if (r["problem"], r["scenario"]) != key:
            key = (r["problem"], r["scenario"])
            print(f"\n{r['problem']} / {r['scenario']} ({r['steps']} replayed RHC steps, jit={r['jit']})")
            print(head)
            print("-" * len(head))
        print(f"{r['method']:44s} {r['median_s'] * 1e6:10.1f} {r['p95_s'] * 1e6:9.1f} {r['max_s'] * 1e6:9.1f} "
              f"{r['cold_start_s'] * 1e6:9.1f} {r['solver_time_median_s'] * 1e6:9.1f} "
              f"{r['ratio_vs_constrained_ipopt']:9.1f}× {r['cost_gap_median']:8.1e} {r['cost_gap_max']:8.1e} "
              f"{r['success_rate']:5.0%} {r['iterations_median']:5.0f}")


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="replayed RHC steps per method (default 200)")
    ap.add_argument("--problems", default="furuta,scara", help="comma-separated problems (default furuta,scara)")
    ap.add_argument("--scenario", default=None, help="only this scenario (default: furuta default+penalized, "
                                                      "scara default+delta-u-500)")
    ap.add_argument("--methods", default=None, help="comma-separated subset of methods (default: all applicable)")
    ap.add_argument("--no-jit", action="store_true", help="every method in CasADi's virtual machine")
    ap.add_argument("--compiled-options", default="{}",
                    help='JSON options of embedded/newton-compiled, e.g. \'{"hessian": "once-per-solve"}\'')
    ap.add_argument("--json", default=None, help="write the rows as JSON here")
    args = ap.parse_args(argv)
    if args.steps < 2:
        raise ValueError("--steps: need at least 2 (step 0 is the cold start)")
    wanted = [p.strip() for p in args.problems.split(",") if p.strip()]
    methods = [m.strip() for m in args.methods.split(",")] if args.methods else None
    try:
        compiled_options = json.loads(args.compiled_options)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--compiled-options: not valid JSON ({exc})") from None
    load0 = os.getloadavg()
    print(f"load average at start {load0} on {os.cpu_count()} cores — tails (p95, max) suffer most from load")
    rows: list[dict] = []
    for problem, scenario in CASES:
        if problem not in wanted:
            continue
        if args.scenario and scenario != CASES[[c[0] for c in CASES].index(problem)][1]:
            continue  # --scenario: run it once per problem
        scens = [args.scenario] if args.scenario else ([scenario] if scenario else scenarios_of(problem, None))
        for scen in scens:
            case_rows = bench_case(problem, scen, args.steps, not args.no_jit, methods, compiled_options)
            print_rows(case_rows)
            rows.extend(case_rows)
    out = {"rows": rows, "machine": wb.machine_info(load0),
           "compile": wb.compile_log()}
    if args.json:
        wb.write_json(args.json, out)
        print(f"\nwrote {args.json}")
    return out


if __name__ == "__main__":
    main()
